//! TLS and the plain-HTTP rule against the real `causeway serve` on loopback: a round trip
//! over TLS with a self-signed certificate made here (rcgen), the session cookie `Secure`
//! under TLS (or with `--secure-cookie`, for an https proxy) and not otherwise, the printed
//! URL `https://`, plain HTTP refused on the TLS port, bad certificate and key files refused
//! with the file and the reason before anything is written, and a non-loopback bind refused
//! over plain HTTP unless `--insecure-http` is given.
//! Every server binds 127.0.0.1; the non-loopback rule is checked before binding, so its test
//! never listens beyond loopback.

mod api_support;

use std::io::{BufRead as _, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::Arc;

use api_support::*;
use rustls::pki_types::{CertificateDer, ServerName};
use tokio::io::{AsyncReadExt as _, AsyncWriteExt as _};

const PASSWORD: &str = "a long enough password";

/// A self-signed certificate for `localhost` and its key, written as PEM into `dir`.
struct SelfSigned {
    der: CertificateDer<'static>,
    cert: std::path::PathBuf,
    key: std::path::PathBuf,
}

fn self_signed(dir: &Path, stem: &str) -> SelfSigned {
    let made = rcgen::generate_simple_self_signed(vec!["localhost".to_owned()])
        .expect("make a self-signed certificate");
    let cert = dir.join(format!("{stem}.crt"));
    let key = dir.join(format!("{stem}.key"));
    std::fs::write(&cert, made.cert.pem()).expect("write the certificate");
    std::fs::write(&key, made.signing_key.serialize_pem()).expect("write the key");
    SelfSigned {
        der: made.cert.der().clone(),
        cert,
        key,
    }
}

/// A `causeway serve` child; killed when dropped.
struct Served {
    child: Child,
    line: String,
    authority: String,
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn serve(store: &Store, extra: &[&str]) -> Served {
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
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start causeway serve");
    let mut line = String::new();
    BufReader::new(child.stdout.take().expect("stdout"))
        .read_line(&mut line)
        .expect("read the server's first line");
    let authority = line
        .split("://")
        .nth(1)
        .and_then(|rest| rest.split('/').next())
        .unwrap_or_else(|| panic!("the server did not say where it listens: {line:?}"))
        .to_owned();
    Served {
        child,
        line,
        authority,
    }
}

fn tls_connector(trusted: &CertificateDer<'static>) -> tokio_rustls::TlsConnector {
    let mut roots = rustls::RootCertStore::empty();
    roots
        .add(trusted.clone())
        .expect("trust the test certificate");
    // The same provider as the server (see `api::listener`).
    #[allow(deprecated)]
    let provider = Arc::new(rustls::crypto::ring::default_provider());
    let mut config = rustls::ClientConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .expect("protocol versions")
        .with_root_certificates(roots)
        .with_no_client_auth();
    // As a browser offers it; the server picks HTTP/1.1 (it speaks no HTTP/2).
    config.alpn_protocols = vec![b"h2".to_vec(), b"http/1.1".to_vec()];
    tokio_rustls::TlsConnector::from(Arc::new(config))
}

/// One HTTP/1.1 request over a fresh TLS connection (`Connection: close`); the whole answer.
async fn over_tls(
    connector: &tokio_rustls::TlsConnector,
    authority: &str,
    request: &str,
) -> String {
    let tcp = tokio::net::TcpStream::connect(authority)
        .await
        .expect("connect");
    let name = ServerName::try_from("localhost").expect("server name");
    let mut tls = connector
        .connect(name, tcp)
        .await
        .expect("the TLS handshake with the self-signed certificate");
    let (_, session) = tls.get_ref();
    assert_eq!(session.alpn_protocol(), Some(&b"http/1.1"[..]));
    tls.write_all(request.as_bytes()).await.expect("send");
    let mut answer = Vec::new();
    tls.read_to_end(&mut answer)
        .await
        .expect("read the answer to the end (the server closes with close_notify)");
    String::from_utf8(answer).expect("a UTF-8 answer")
}

fn login_request(authority: &str) -> String {
    let body = serde_json::json!({"username": "ana", "password": PASSWORD}).to_string();
    format!(
        "POST /api/login HTTP/1.1\r\nHost: {authority}\r\nContent-Type: application/json\r\n\
         Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
}

fn set_cookie(answer: &str) -> String {
    answer
        .split("\r\n\r\n")
        .next()
        .unwrap_or("")
        .lines()
        .find(|l| l.to_ascii_lowercase().starts_with("set-cookie:"))
        .unwrap_or_else(|| panic!("no Set-Cookie in {answer}"))
        .to_owned()
}

#[tokio::test]
async fn a_tls_round_trip_works_and_the_session_cookie_is_secure() {
    let store = Store::new();
    store.add_user("ana", "reviewer", PASSWORD);
    let certificate = self_signed(store.dir.path(), "server");
    let server = serve(
        &store,
        &[
            "--tls-cert",
            certificate.cert.to_str().expect("utf-8"),
            "--tls-key",
            certificate.key.to_str().expect("utf-8"),
        ],
    );
    assert!(
        server.line.contains("https://127.0.0.1:"),
        "the printed URL says https: {:?}",
        server.line
    );
    let connector = tls_connector(&certificate.der);

    let session = over_tls(
        &connector,
        &server.authority,
        &format!(
            "GET /api/session HTTP/1.1\r\nHost: {}\r\nConnection: close\r\n\r\n",
            server.authority
        ),
    )
    .await;
    assert!(session.starts_with("HTTP/1.1 200"), "{session}");
    let body = session.split("\r\n\r\n").nth(1).expect("a body");
    let info: serde_json::Value = serde_json::from_str(body).expect("JSON session info");
    assert_eq!(info["user"], serde_json::Value::Null, "{info}");
    assert_eq!(info["local_mode"], false, "{info}");

    let login = over_tls(
        &connector,
        &server.authority,
        &login_request(&server.authority),
    )
    .await;
    assert!(login.starts_with("HTTP/1.1 200"), "{login}");
    let cookie = set_cookie(&login);
    let attributes: Vec<&str> = cookie.split(';').map(str::trim).collect();
    assert!(attributes.contains(&"Secure"), "{cookie}");
    assert!(attributes.contains(&"HttpOnly"), "{cookie}");
    assert!(attributes.contains(&"SameSite=Strict"), "{cookie}");

    // Plain HTTP to the TLS port gets no HTTP answer.
    let mut plain = tokio::net::TcpStream::connect(&server.authority)
        .await
        .expect("connect");
    plain
        .write_all(
            format!(
                "GET /api/session HTTP/1.1\r\nHost: {}\r\nConnection: close\r\n\r\n",
                server.authority
            )
            .as_bytes(),
        )
        .await
        .expect("send");
    let mut answer = Vec::new();
    let _ = tokio::time::timeout(
        std::time::Duration::from_secs(15),
        plain.read_to_end(&mut answer),
    )
    .await
    .expect("the server closes a plain-HTTP connection on its TLS port");
    assert!(
        !String::from_utf8_lossy(&answer).starts_with("HTTP/1.1 200"),
        "plain HTTP was answered on the TLS port"
    );

    // A client that does not trust the certificate cannot complete the handshake.
    let stranger = rcgen::generate_simple_self_signed(vec!["localhost".to_owned()])
        .expect("another certificate");
    let wrong = tls_connector(stranger.cert.der());
    let tcp = tokio::net::TcpStream::connect(&server.authority)
        .await
        .expect("connect");
    assert!(
        wrong
            .connect(ServerName::try_from("localhost").expect("name"), tcp)
            .await
            .is_err(),
        "a handshake against an untrusted certificate succeeded"
    );
}

#[tokio::test]
async fn without_tls_the_session_cookie_is_not_marked_secure() {
    let store = Store::new();
    store.add_user("ana", "reviewer", PASSWORD);
    let server = serve(&store, &[]);
    assert!(
        server.line.contains("http://127.0.0.1:"),
        "{:?}",
        server.line
    );
    let mut tcp = tokio::net::TcpStream::connect(&server.authority)
        .await
        .expect("connect");
    tcp.write_all(login_request(&server.authority).as_bytes())
        .await
        .expect("send");
    let mut answer = Vec::new();
    tcp.read_to_end(&mut answer).await.expect("read");
    let answer = String::from_utf8(answer).expect("UTF-8");
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    let cookie = set_cookie(&answer);
    assert!(
        !cookie.split(';').any(|a| a.trim() == "Secure"),
        "a cookie over plain HTTP on loopback: {cookie}"
    );
    assert!(cookie.contains("HttpOnly"), "{cookie}");
}

#[tokio::test]
async fn secure_cookie_marks_the_cookie_for_a_proxy_that_serves_https() {
    let store = Store::new();
    store.add_user("ana", "reviewer", PASSWORD);
    let server = serve(&store, &["--secure-cookie"]);
    let mut tcp = tokio::net::TcpStream::connect(&server.authority)
        .await
        .expect("connect");
    tcp.write_all(login_request(&server.authority).as_bytes())
        .await
        .expect("send");
    let mut answer = Vec::new();
    tcp.read_to_end(&mut answer).await.expect("read");
    let answer = String::from_utf8(answer).expect("UTF-8");
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    let cookie = set_cookie(&answer);
    assert!(cookie.split(';').any(|a| a.trim() == "Secure"), "{cookie}");
}

/// Runs `causeway serve` expecting it to refuse; its standard error.
fn refused(args: &[&str], db: &Path) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_causeway"))
        .arg("serve")
        .arg("--db")
        .arg(db)
        .args(args)
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .output()
        .expect("run causeway serve");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "causeway serve {args:?} started: {stdout}"
    );
    assert!(!stdout.contains("explorer at"), "{stdout}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    stderr
}

#[test]
fn bad_certificate_and_key_files_are_refused_with_the_file_and_the_reason() {
    let dir = tempfile::tempdir().expect("tempdir");
    let good = self_signed(dir.path(), "good");
    let other = self_signed(dir.path(), "other");
    let garbage = dir.path().join("garbage.pem");
    std::fs::write(&garbage, "this is not a certificate\n").expect("write");
    let missing = dir.path().join("missing.pem");
    // The store is never created: the files are checked before anything is opened.
    let db = dir.path().join("never-created.db");
    let path = |p: &Path| p.to_str().expect("utf-8").to_owned();

    let cases: [(&Path, &Path, &[&str]); 5] = [
        (
            &missing,
            &good.key,
            &["missing.pem", "cannot read the TLS certificate"],
        ),
        (
            &garbage,
            &good.key,
            &["garbage.pem", "no PEM `CERTIFICATE` block"],
        ),
        (&good.cert, &garbage, &["garbage.pem", "no PEM private key"]),
        // A certificate given as the key: PEM, but no key in it.
        (&good.cert, &good.cert, &["good.crt", "no PEM private key"]),
        (
            &good.cert,
            &other.key,
            &["good.crt", "other.key", "cannot be used together"],
        ),
    ];
    for (cert, key, says) in cases {
        let stderr = refused(
            &[
                "--bind",
                "127.0.0.1:0",
                "--tls-cert",
                &path(cert),
                "--tls-key",
                &path(key),
            ],
            &db,
        );
        for word in says {
            assert!(
                stderr.contains(word),
                "{cert:?} {key:?}: {word:?} not in {stderr}"
            );
        }
        assert!(!db.exists(), "a refused start created the store");
    }

    // One without the other is a usage error.
    let stderr = refused(
        &["--bind", "127.0.0.1:0", "--tls-cert", &path(&good.cert)],
        &db,
    );
    assert!(stderr.contains("--tls-key"), "{stderr}");
}

#[test]
fn a_non_loopback_bind_over_plain_http_needs_insecure_http() {
    let store = Store::new();
    // Refused before binding: nothing ever listens on 0.0.0.0 in this test.
    let stderr = refused(&["--bind", "0.0.0.0:0"], &store.db());
    assert!(
        stderr.contains("refusing to listen on 0.0.0.0:0")
            && stderr.contains("plain HTTP")
            && stderr.contains("--tls-cert")
            && stderr.contains("--insecure-http"),
        "{stderr}"
    );
    // With --insecure-http the transport check passes and the warning is logged; this store
    // has no admin account, so the next check (accounts beyond loopback) still refuses —
    // before binding, which keeps this test on loopback.
    let stderr = refused(&["--bind", "0.0.0.0:0", "--insecure-http"], &store.db());
    assert!(
        !stderr.contains("plain HTTP: passwords"),
        "--insecure-http did not pass the transport check: {stderr}"
    );
    assert!(
        stderr.contains("over plain HTTP (--insecure-http)"),
        "the warning is logged: {stderr}"
    );
    assert!(stderr.contains("without an admin account"), "{stderr}");
}
