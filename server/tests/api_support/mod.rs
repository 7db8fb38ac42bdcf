//! A real `causeway serve` for the API tests: a fresh SQLite file with a small imported data
//! set, the shipped reference model through the real ONNX Runtime, the binary as a child
//! process on a free loopback port. Nothing is mocked.

#![allow(dead_code)] // each test crate uses a different part

use std::io::{BufRead as _, BufReader, Write as _};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use causeway_core::Split;
use serde_json::Value;

#[path = "../import_fixtures/mod.rs"]
pub mod import_fixtures;
use import_fixtures::*;

/// The crossing clips of the fixture data set (each: 5 frames, tracks 1–3, risk object 1).
pub const CROSSING: [&str; 6] = ["clip-a", "clip-b", "clip-c", "clip-d", "clip-e", "clip-f"];

pub fn reference_model() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/causeway-synth-v2.onnx")
}

/// A directory with the fixture data set imported into `causeway.db`.
pub struct Store {
    pub dir: tempfile::TempDir,
}

impl Store {
    pub fn new() -> Self {
        let dir = tempfile::tempdir().expect("tempdir");
        let data = dir.path().join("data");
        let crossing: Vec<_> = CROSSING.iter().map(|n| crossing_clip(n)).collect();
        let cruise = cruise_clip("cruise-a");
        let mut clips: Vec<(Split, &causeway_core::Clip)> =
            crossing.iter().map(|c| (Split::Test, c)).collect();
        clips.push((Split::Test, &cruise));
        write_dataset(&data, "fixture", &clips);
        let out = causeway(
            dir.path(),
            &[
                "import",
                data.to_str().expect("utf-8 path"),
                "--db",
                &db_arg(dir.path()),
            ],
        );
        assert!(out.status.success(), "import failed: {}", stderr(&out));
        Store { dir }
    }

    pub fn db(&self) -> PathBuf {
        self.dir.path().join("causeway.db")
    }

    pub fn data(&self) -> PathBuf {
        self.dir.path().join("data")
    }

    /// Adds an account with `causeway user add` (password on standard input).
    pub fn add_user(&self, name: &str, role: &str, password: &str) {
        let mut child = Command::new(env!("CARGO_BIN_EXE_causeway"))
            .args(["user", "add", name, "--role", role, "--db"])
            .arg(self.db())
            .env("RUST_LOG", "warn")
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("run causeway user add");
        child
            .stdin
            .take()
            .expect("stdin")
            .write_all(format!("{password}\n").as_bytes())
            .expect("write the password");
        let out = child.wait_with_output().expect("user add finishes");
        assert!(
            out.status.success(),
            "user add failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

fn db_arg(dir: &Path) -> String {
    dir.join("causeway.db").to_string_lossy().into_owned()
}

/// A running `causeway serve`, killed when dropped.
pub struct Server {
    pub child: Child,
    pub base: String,
    pub http: reqwest::Client,
}

impl Server {
    /// Starts a server on the store with the reference model; `extra` adds arguments.
    pub fn start(store: &Store, extra: &[&str]) -> Self {
        Self::start_with_env(store, extra, &[])
    }

    /// As [`Server::start`], with these environment variables set for the server.
    pub fn start_with_env(store: &Store, extra: &[&str], env: &[(&str, &str)]) -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_causeway"))
            .arg("serve")
            .arg("--db")
            .arg(store.db())
            .args(["--bind", "127.0.0.1:0", "--model"])
            .arg(reference_model())
            .arg("--static")
            .arg(store.dir.path().join("no-frontend"))
            .args(extra)
            .env("RUST_LOG", "warn")
            .envs(env.iter().copied())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start causeway serve");
        let stdout = child.stdout.take().expect("stdout");
        let mut line = String::new();
        BufReader::new(stdout)
            .read_line(&mut line)
            .expect("read the server's first line");
        let base = line
            .split("http://")
            .nth(1)
            .and_then(|rest| rest.split('/').next())
            .map(|host| format!("http://{host}"))
            .unwrap_or_else(|| panic!("the server did not say where it listens: {line:?}"));
        Server {
            child,
            base,
            http: reqwest::Client::builder()
                .timeout(Duration::from_secs(60))
                .build()
                .expect("http client"),
        }
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// Kills the process at once (SIGKILL), as a crash would.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.kill();
    }
}

/// A client's view of one session: its cookie (if logged in) and CSRF token.
#[derive(Clone, Debug, Default)]
pub struct Session {
    pub cookie: Option<String>,
    pub csrf: String,
}

impl Server {
    /// The local-mode session (no login): its CSRF token from `GET /api/session`.
    pub async fn local_session(&self) -> Session {
        let info: Value = self
            .http
            .get(self.url("/api/session"))
            .send()
            .await
            .expect("session")
            .json()
            .await
            .expect("session json");
        Session {
            cookie: None,
            csrf: info["csrf_token"].as_str().expect("csrf token").to_owned(),
        }
    }

    /// Logs in; panics unless it works.
    pub async fn login(&self, user: &str, password: &str) -> Session {
        let response = self
            .http
            .post(self.url("/api/login"))
            .json(&serde_json::json!({"username": user, "password": password}))
            .send()
            .await
            .expect("login");
        assert_eq!(response.status(), 200, "login as {user}");
        let cookie = response
            .headers()
            .get("set-cookie")
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.split(';').next())
            .expect("a session cookie")
            .to_owned();
        let info: Value = response.json().await.expect("json");
        Session {
            cookie: Some(cookie),
            csrf: info["csrf_token"].as_str().expect("csrf").to_owned(),
        }
    }

    /// A request with the session's cookie and CSRF token, from the server's own page (its
    /// `Origin`, as a browser sends it on a POST or PUT).
    pub fn request(
        &self,
        session: &Session,
        method: reqwest::Method,
        path: &str,
    ) -> reqwest::RequestBuilder {
        let mut r = self
            .http
            .request(method, self.url(path))
            .header("origin", &self.base)
            .header("x-csrf-token", &session.csrf);
        if let Some(c) = &session.cookie {
            r = r.header("cookie", c);
        }
        r
    }

    /// GET as JSON, asserting 200.
    pub async fn get_json(&self, session: &Session, path: &str) -> Value {
        let r = self
            .request(session, reqwest::Method::GET, path)
            .send()
            .await
            .expect("get");
        let status = r.status();
        let body = r.text().await.expect("body");
        assert_eq!(status, 200, "GET {path}: {body}");
        serde_json::from_str(&body).expect("json body")
    }

    /// The API id of a fixture clip.
    pub async fn clip_id(&self, session: &Session, clip: &str) -> i64 {
        let list = self.get_json(session, "/api/clips?limit=100").await;
        list["items"]
            .as_array()
            .expect("items")
            .iter()
            .find(|i| i["clip"] == clip)
            .and_then(|i| i["id"].as_i64())
            .unwrap_or_else(|| panic!("clip {clip} is not listed"))
    }
}

/// Sends `head` (a request line and headers, without the blank line that ends them) then
/// `body` over a plain TCP connection, leaves the connection open, and reads one response:
/// (status, lower-cased headers, body). For requests reqwest will not send, such as a body
/// that stops short of its Content-Length.
pub fn raw_request(base: &str, head: &str, body: &[u8]) -> (u16, Vec<(String, String)>, String) {
    use std::io::Read as _;
    let addr = base.trim_start_matches("http://");
    let mut stream = std::net::TcpStream::connect(addr).expect("connect");
    stream
        .set_read_timeout(Some(Duration::from_secs(30)))
        .expect("a read timeout");
    let mut request = format!("{head}\r\n\r\n").into_bytes();
    request.extend_from_slice(body);
    stream.write_all(&request).expect("send the request");
    let mut buf = Vec::new();
    let mut chunk = [0u8; 4096];
    let text = loop {
        let n = stream.read(&mut chunk).expect("a response within 30 s");
        buf.extend_from_slice(&chunk[..n]);
        let text = String::from_utf8_lossy(&buf).into_owned();
        if let Some(end) = text.find("\r\n\r\n") {
            let length = text[..end]
                .lines()
                .find_map(|l| {
                    let (k, v) = l.split_once(':')?;
                    if k.eq_ignore_ascii_case("content-length") {
                        v.trim().parse::<usize>().ok()
                    } else {
                        None
                    }
                })
                .unwrap_or(0);
            if buf.len() >= end + 4 + length || n == 0 {
                break text;
            }
        }
        assert!(
            n > 0,
            "the connection closed before a whole response: {text:?}"
        );
    };
    let (head, body) = text.split_once("\r\n\r\n").expect("a response head");
    let mut lines = head.lines();
    let status = lines
        .next()
        .and_then(|l| l.split(' ').nth(1))
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("a status line: {head:?}"));
    let headers = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(k, v)| (k.trim().to_ascii_lowercase(), v.trim().to_owned()))
        .collect();
    (status, headers, body.to_owned())
}

/// Asserts an error response: status and stable code.
pub async fn assert_error(response: reqwest::Response, status: u16, code: &str) -> Value {
    assert_eq!(response.status(), status, "status");
    let body: Value = response.json().await.expect("an error body is JSON");
    assert_eq!(body["error"]["code"], code, "error code in {body}");
    assert!(
        body["error"]["message"]
            .as_str()
            .is_some_and(|m| !m.is_empty()),
        "a message a person can read: {body}"
    );
    body
}
