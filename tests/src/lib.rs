//! # causeway-e2e
//!
//! The harness of the explorer's end-to-end tests: a real `causeway serve` child on a random
//! loopback port with a fresh database, and real headless Chromium driven over WebDriver.
//!
//! Why it is shaped so: the tests must prove the whole path (wasm build, static serving, the
//! JSON API, cookies, CSRF) in the browser users run, so nothing is mocked. Everything that can
//! be missing fails loudly with the command that fixes it — a missing frontend build, binary,
//! ONNX Runtime or chromedriver is an error, never a skipped test. The data set is simulated,
//! imported and scored once per test process ([`template_db`]); each server gets its own copy
//! of that database, so tests cannot see each other's labels. Two more templates add a data
//! set beside it: its tracked twin ([`tracked_template_db`]) and footage without ground truth
//! ([`footage_template_db`], made by [`strip_labels_as_footage`]). Browser tests run one at a time
//! ([`serial`]): the machines are small and timings matter.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail, ensure};
use causeway_core::dataset::Scenario;
use fantoccini::{Client, ClientBuilder, Locator};

/// Evaluates `$check` (an expression of type `anyhow::Result<bool>`, `?` allowed) every
/// 100 ms until it is `Ok(true)`, for up to 15 s; gives `anyhow::Result<()>`. A macro, not a
/// function, so the check can borrow the test's locals across its awaits.
#[macro_export]
macro_rules! eventually {
    ($what:expr, $check:expr) => {{
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(15);
        loop {
            let result: anyhow::Result<bool> = async { $check }.await;
            match result {
                Ok(true) => break Ok::<(), anyhow::Error>(()),
                _ if std::time::Instant::now() > deadline => {
                    break Err(anyhow::anyhow!(
                        "timed out waiting until {}: last check {:?}",
                        $what,
                        result
                    ));
                }
                _ => tokio::time::sleep(std::time::Duration::from_millis(100)).await,
            }
        }
    }};
}

/// Accounts every test server has (password: name + "-password").
pub const REVIEWER: &str = "rita";
pub const REVIEWER2: &str = "rob";
pub const VIEWER: &str = "vera";
/// An admin (issue 26: adjudication and the double-labelling share are theirs).
pub const ADMIN: &str = "ada";

pub fn password(user: &str) -> String {
    format!("{user}-password")
}

/// The workspace root (this crate lives in `tests/`).
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("target"))
}

/// Where screenshots go: `target/e2e-screenshots/` (never committed).
pub fn screenshot_dir() -> PathBuf {
    let dir = target_dir().join("e2e-screenshots");
    let _ = std::fs::create_dir_all(&dir);
    dir
}

/// One browser test at a time (an async lock: it is held across the test's awaits).
pub async fn serial() -> tokio::sync::MutexGuard<'static, ()> {
    static LOCK: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());
    LOCK.lock().await
}

fn newest_mtime(dir: &Path) -> std::time::SystemTime {
    let mut newest = std::time::UNIX_EPOCH;
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = entry.path();
            if p.is_dir() {
                stack.push(p);
            } else if let Ok(m) = entry.metadata().and_then(|m| m.modified()) {
                newest = newest.max(m);
            }
        }
    }
    newest
}

/// The `causeway` binary: `$CAUSEWAY_BIN`, else `target/debug/causeway`, (re)built with cargo
/// when it is missing or older than the server's or core's sources.
pub fn causeway_bin() -> Result<PathBuf> {
    if let Some(bin) = std::env::var_os("CAUSEWAY_BIN") {
        let bin = PathBuf::from(bin);
        ensure!(
            bin.is_file(),
            "CAUSEWAY_BIN={} is not a file",
            bin.display()
        );
        return Ok(bin);
    }
    static BUILT: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    BUILT
        .get_or_init(|| {
            let bin = target_dir().join("debug/causeway");
            let sources = newest_mtime(&workspace().join("server/src"))
                .max(newest_mtime(&workspace().join("core/src")));
            let fresh = bin
                .metadata()
                .and_then(|m| m.modified())
                .is_ok_and(|m| m >= sources);
            if !fresh {
                let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
                eprintln!("e2e: building the causeway binary ({cargo} build -p causeway)");
                let status = Command::new(cargo)
                    .args(["build", "--locked", "-p", "causeway", "--bin", "causeway"])
                    .current_dir(workspace())
                    .status()
                    .map_err(|e| format!("cannot run cargo: {e}"))?;
                if !status.success() {
                    return Err(format!("`cargo build -p causeway` failed ({status})"));
                }
            }
            if bin.is_file() {
                Ok(bin)
            } else {
                Err(format!("{} is missing after the build", bin.display()))
            }
        })
        .clone()
        .map_err(|e| anyhow!(e))
}

/// The built frontend; fails with the command that builds it. `$CAUSEWAY_E2E_STATIC` names
/// another built copy to serve instead (as `$CAUSEWAY_BIN` names another binary): a build
/// kept aside while `frontend/src` is being edited, which the staleness check would refuse.
pub fn frontend_dist() -> Result<PathBuf> {
    if let Some(dir) = std::env::var_os("CAUSEWAY_E2E_STATIC") {
        let dist = PathBuf::from(dir);
        ensure!(
            dist.join("index.html").is_file() && dist.join("frontend_bg.wasm").is_file(),
            "CAUSEWAY_E2E_STATIC={} has no index.html / frontend_bg.wasm",
            dist.display()
        );
        return Ok(dist);
    }
    let dist = workspace().join("frontend/dist");
    ensure!(
        dist.join("index.html").is_file() && dist.join("frontend_bg.wasm").is_file(),
        "the explorer is not built ({} has no index.html / frontend_bg.wasm): run scripts/build-frontend",
        dist.display()
    );
    let sources = newest_mtime(&workspace().join("frontend/src"));
    let built = dist
        .join("frontend_bg.wasm")
        .metadata()
        .and_then(|m| m.modified())?;
    ensure!(
        built >= sources,
        "frontend/dist is older than frontend/src: run scripts/build-frontend"
    );
    Ok(dist)
}

fn run(bin: &Path, args: &[&str], stdin: Option<&str>) -> Result<String> {
    let mut child = Command::new(bin)
        .args(args)
        .stdin(if stdin.is_some() {
            Stdio::piped()
        } else {
            Stdio::null()
        })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("cannot start {}", bin.display()))?;
    if let (Some(text), Some(mut pipe)) = (stdin, child.stdin.take()) {
        pipe.write_all(text.as_bytes())?;
    }
    let out = child.wait_with_output()?;
    ensure!(
        out.status.success(),
        "`causeway {}` failed ({}):\n{}",
        args.join(" "),
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// A simulated, imported and scored database with three accounts, made once per process.
pub fn template_db() -> Result<PathBuf> {
    template().map(|t| t.db)
}

/// The template database plus a second data set: the same clips with a tracker's tracks
/// (`causeway track --from-detections` over the simulator's noisy detections), imported and
/// scored beside the first. Made once per process, from [`template_db`]'s simulation.
pub fn tracked_template_db() -> Result<PathBuf> {
    static DB: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    DB.get_or_init(|| make_tracked_template().map_err(|e| format!("{e:#}")))
        .clone()
        .map_err(|e| anyhow!(e))
}

/// The template database plus a data set of footage nobody has labelled
/// (a few of the simulated clips' frames encoded as one MP4 by [`encode_as_video`], then
/// `causeway ingest`ed without a speed log), imported and scored beside
/// the simulated one. Made once per process, from [`template_db`]'s simulation.
pub fn footage_template_db() -> Result<PathBuf> {
    static DB: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    DB.get_or_init(|| make_footage_template().map_err(|e| format!("{e:#}")))
        .clone()
        .map_err(|e| anyhow!(e))
}

/// The name [`footage_template_db`]'s unlabelled data set is imported under.
pub const FOOTAGE_DATASET: &str = "e2e-footage-unlabelled";

/// How many clips [`footage_template_db`]'s unlabelled data set has.
pub const FOOTAGE_CLIPS: usize = 4;

/// Encodes the first `clips` clips of the paper's benchmark scenarios (clips with objects to
/// blame) of the simulated data set at `src` into one H.264 MP4 at `video`, with Debian's
/// ffmpeg: their 3 fps frames one after another, each held for ten 30 fps video frames, as a
/// dash cam would have recorded the drive. `causeway ingest` then cuts it back into clips.
pub fn encode_as_video(src: &Path, clips: usize, video: &Path) -> Result<()> {
    use causeway_core::io;
    let manifest = io::read_manifest(src).with_context(|| format!("{}", src.display()))?;
    let frames = video.with_extension("frames");
    std::fs::create_dir_all(&frames)?;
    let (mut kept, mut n) = (0, 0u32);
    for id in manifest.splits.all() {
        if kept == clips {
            break;
        }
        let clip = io::read_clip(src, id)?;
        if !Scenario::BENCHMARK.contains(&clip.scenario) {
            continue;
        }
        for frame in &clip.frames {
            let from = io::clip_dir(src, id).join(&frame.image);
            std::fs::copy(&from, frames.join(format!("{n:06}.jpg")))
                .with_context(|| format!("copying {}", from.display()))?;
            n += 1;
        }
        kept += 1;
    }
    ensure!(
        kept == clips,
        "{} has only {kept} clips of the benchmark scenarios; {clips} wanted",
        src.display()
    );
    let out = Command::new("ffmpeg")
        .args(["-loglevel", "error", "-y", "-framerate"])
        .arg(manifest.fps.to_string())
        .arg("-i")
        .arg(frames.join("%06d.jpg"))
        .args(["-r", "30", "-c:v", "libx264", "-pix_fmt", "yuv420p"])
        .arg(video)
        .output()
        .context("running ffmpeg (scripts/setup dev installs Debian's)")?;
    ensure!(
        out.status.success(),
        "ffmpeg could not encode {}: {}",
        video.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(&frames)?;
    Ok(())
}

fn make_footage_template() -> Result<PathBuf> {
    let bin = causeway_bin()?;
    let base = template()?;
    let dir = tempfile::Builder::new()
        .prefix("causeway-e2e-footage-")
        .tempdir()?
        .keep();
    let footage = dir.join("footage");
    let db = dir.join("template.db");
    let started = Instant::now();
    std::fs::copy(&base.db, &db)?;
    // A real video without a speed log, through the real `causeway ingest` (the shipped
    // detector and ByteTrack): frames and tracks, no ground truth.
    let video = dir.join("drive.mp4");
    encode_as_video(&base.data, FOOTAGE_CLIPS, &video)?;
    run(
        &bin,
        &[
            "ingest",
            &video.to_string_lossy(),
            "--out",
            &footage.to_string_lossy(),
            "--name",
            FOOTAGE_DATASET,
        ],
        None,
    )?;
    run(&bin, &["validate", &footage.to_string_lossy()], None)?;
    import_and_score(&bin, &footage, &db)?;
    eprintln!(
        "e2e: unlabelled footage data set made, imported and scored in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    Ok(db)
}

#[derive(Debug, Clone)]
struct Template {
    /// The simulated data set (with `detections.json`).
    data: PathBuf,
    db: PathBuf,
}

fn template() -> Result<Template> {
    static T: OnceLock<Result<Template, String>> = OnceLock::new();
    T.get_or_init(|| make_template().map_err(|e| format!("{e:#}")))
        .clone()
        .map_err(|e| anyhow!(e))
}

fn make_template() -> Result<Template> {
    let bin = causeway_bin()?;
    ensure!(
        std::env::var_os("ORT_DYLIB_PATH").is_some_and(|p| Path::new(&p).is_file()),
        "ORT_DYLIB_PATH must name ONNX Runtime's shared library: run scripts/setup runtime and export ORT_DYLIB_PATH (scripts/test does both)"
    );
    let dir = tempfile::Builder::new()
        .prefix("causeway-e2e-")
        .tempdir()?
        .keep();
    let data = dir.join("data");
    let db = dir.join("template.db");
    let started = Instant::now();
    // 20 clips of seed 7: the shipped model gets some right, some wrong and abstains on some
    // (the tests need each kind), and the set is a prefix of the default benchmark. The noisy
    // detections come from their own random stream (the clips are the same without them):
    // the tracked data set of `tracked_template_db` is made from them.
    let clips = std::env::var("CAUSEWAY_E2E_CLIPS").unwrap_or_else(|_| "20".into());
    run(
        &bin,
        &[
            "simulate",
            "--out",
            &data.to_string_lossy(),
            "--clips",
            &clips,
            "--seed",
            "7",
            "--detections",
        ],
        None,
    )?;
    run(
        &bin,
        &[
            "import",
            &data.to_string_lossy(),
            "--db",
            &db.to_string_lossy(),
        ],
        None,
    )?;
    run(&bin, &["infer", "--db", &db.to_string_lossy()], None)?;
    add_accounts(&bin, &db)?;
    eprintln!(
        "e2e: data set of {clips} clips simulated, imported and scored in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    Ok(Template { data, db })
}

/// The test accounts ([`REVIEWER`], [`REVIEWER2`], [`VIEWER`], [`ADMIN`]) in `db`.
fn add_accounts(bin: &Path, db: &Path) -> Result<()> {
    for (user, role) in [
        (REVIEWER, "reviewer"),
        (REVIEWER2, "reviewer"),
        (VIEWER, "viewer"),
        (ADMIN, "admin"),
    ] {
        run(
            bin,
            &[
                "user",
                "add",
                user,
                "--role",
                role,
                "--db",
                &db.to_string_lossy(),
            ],
            Some(&format!("{}\n", password(user))),
        )?;
    }
    Ok(())
}

/// The template's simulated data set in a fresh database scored on its test split only, as
/// the demo's store is: the train and val splits have no result of any model. Made once per
/// process, from [`template_db`]'s simulation.
pub fn partly_scored_template_db() -> Result<PathBuf> {
    static DB: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    DB.get_or_init(|| make_partly_scored_template().map_err(|e| format!("{e:#}")))
        .clone()
        .map_err(|e| anyhow!(e))
}

fn make_partly_scored_template() -> Result<PathBuf> {
    let bin = causeway_bin()?;
    let base = template()?;
    let dir = tempfile::Builder::new()
        .prefix("causeway-e2e-partly-")
        .tempdir()?
        .keep();
    let db = dir.join("template.db");
    let db_text = db.to_string_lossy();
    run(
        &bin,
        &["import", &base.data.to_string_lossy(), "--db", &db_text],
        None,
    )?;
    run(&bin, &["infer", "--db", &db_text, "--split", "test"], None)?;
    add_accounts(&bin, &db)?;
    Ok(db)
}

/// Imports a second data set into a copy of the template database and scores its clips with
/// the shipped model (the template's own results are already stored, so only the new clips
/// are computed).
fn import_and_score(bin: &Path, data: &Path, db: &Path) -> Result<()> {
    let db = db.to_string_lossy();
    run(bin, &["import", &data.to_string_lossy(), "--db", &db], None)?;
    run(bin, &["infer", "--db", &db], None)?;
    Ok(())
}

fn make_tracked_template() -> Result<PathBuf> {
    let bin = causeway_bin()?;
    let base = template()?;
    let dir = tempfile::Builder::new()
        .prefix("causeway-e2e-tracked-")
        .tempdir()?
        .keep();
    let tracked = dir.join("tracked");
    let db = dir.join("template.db");
    let started = Instant::now();
    std::fs::copy(&base.db, &db)?;
    run(
        &bin,
        &[
            "track",
            &base.data.to_string_lossy(),
            "--out",
            &tracked.to_string_lossy(),
            "--from-detections",
        ],
        None,
    )?;
    import_and_score(&bin, &tracked, &db)?;
    eprintln!(
        "e2e: tracked data set made, imported and scored in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    Ok(db)
}

/// A running `causeway serve` on a random loopback port, killed on drop.
#[derive(Debug)]
pub struct Server {
    child: Child,
    pub url: String,
    _dir: tempfile::TempDir,
}

impl Server {
    /// A server on a copy of [`template_db`].
    pub fn start() -> Result<Server> {
        Self::start_on(&template_db()?)
    }

    /// A server on a copy of [`tracked_template_db`]: the simulated data set and its tracked
    /// twin.
    pub fn start_tracked() -> Result<Server> {
        Self::start_on(&tracked_template_db()?)
    }

    /// A server on a copy of [`footage_template_db`]: the simulated data set and footage
    /// nobody has labelled ([`FOOTAGE_DATASET`]).
    pub fn start_footage() -> Result<Server> {
        Self::start_on(&footage_template_db()?)
    }

    /// A server on a copy of [`partly_scored_template_db`]: only the test split is scored.
    pub fn start_partly_scored() -> Result<Server> {
        Self::start_on(&partly_scored_template_db()?)
    }

    fn start_on(template: &Path) -> Result<Server> {
        let bin = causeway_bin()?;
        let dist = frontend_dist()?;
        let dir = tempfile::tempdir()?;
        let db = dir.path().join("causeway.db");
        std::fs::copy(template, &db)?;
        let mut child = Command::new(&bin)
            .args([
                "serve",
                "--db",
                &db.to_string_lossy(),
                "--bind",
                "127.0.0.1:0",
                "--static",
                &dist.to_string_lossy(),
            ])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .context("cannot start causeway serve")?;
        let stdout = child.stdout.take().context("no stdout")?;
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if let Some(rest) = line.strip_prefix("causeway: explorer at ") {
                    let url = rest
                        .split_whitespace()
                        .next()
                        .unwrap_or_default()
                        .trim_end_matches('/')
                        .to_owned();
                    let _ = tx.send(url);
                }
            }
        });
        let url = match rx.recv_timeout(Duration::from_secs(60)) {
            Ok(url) => url,
            Err(_) => {
                let _ = child.kill();
                bail!("causeway serve did not print its address within 60 s");
            }
        };
        Ok(Server {
            child,
            url,
            _dir: dir,
        })
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn free_port() -> Result<u16> {
    Ok(TcpListener::bind("127.0.0.1:0")?.local_addr()?.port())
}

/// Headless Chromium under its own chromedriver, both gone on [`Browser::close`] or drop.
#[derive(Debug)]
pub struct Browser {
    driver: Child,
    pub client: Client,
    _profile: tempfile::TempDir,
    /// Window minus viewport, in pixels.
    chrome: (u32, u32),
}

const CHROMEDRIVER: &str = "/usr/bin/chromedriver";
const CHROMIUM: &str = "/usr/bin/chromium";

impl Browser {
    pub async fn start() -> Result<Browser> {
        ensure!(
            Path::new(CHROMEDRIVER).is_file() && Path::new(CHROMIUM).is_file(),
            "headless Chromium is missing: apt-get install -y chromium chromium-driver (.ci/run does)"
        );
        let port = free_port()?;
        let mut driver = Command::new(CHROMEDRIVER)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .context("cannot start chromedriver")?;
        let deadline = Instant::now() + Duration::from_secs(20);
        while !driver_ready(port) {
            if Instant::now() > deadline {
                let _ = driver.kill();
                bail!("chromedriver did not answer on port {port} within 20 s");
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        let profile = tempfile::tempdir()?;
        let mut caps = serde_json::Map::new();
        caps.insert(
            "goog:chromeOptions".into(),
            serde_json::json!({
                "binary": CHROMIUM,
                "args": [
                    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                    "--disable-background-networking", "--disable-component-update", "--disable-sync",
                    "--disable-dev-shm-usage", "--window-size=1280,720", "--hide-scrollbars",
                    format!("--user-data-dir={}", profile.path().display()),
                ]
            }),
        );
        let client = ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
            .capabilities(caps)
            .connect(&format!("http://127.0.0.1:{port}"))
            .await
            .context("cannot open a Chromium session")?;
        // --window-size is the window's: make the *viewport* 1280×720, the layout's target.
        let chrome = client
            .execute("return [window.outerWidth - window.innerWidth, window.outerHeight - window.innerHeight]", vec![])
            .await?;
        let dw = chrome[0].as_u64().unwrap_or(0) as u32;
        let dh = chrome[1].as_u64().unwrap_or(0) as u32;
        client.set_window_size(1280 + dw, 720 + dh).await?;
        Ok(Browser {
            driver,
            client,
            _profile: profile,
            chrome: (dw, dh),
        })
    }

    /// Resizes the window so that the *viewport* is `width × height` (the tests start at
    /// 1280×720, the layout's target; the style guide wants 1920×1080 and ~800 px wide too).
    pub async fn set_viewport(&self, width: u32, height: u32) -> Result<()> {
        let (dw, dh) = self.chrome;
        self.client.set_window_size(width + dw, height + dh).await?;
        Ok(())
    }

    pub async fn close(mut self) -> Result<()> {
        let _ = self.client.clone().close().await;
        let _ = self.driver.kill();
        let _ = self.driver.wait();
        Ok(())
    }

    /// Saves a PNG of the page under `target/e2e-screenshots/NAME.png`.
    pub async fn screenshot(&self, name: &str) -> Result<PathBuf> {
        let png = self.client.screenshot().await?;
        let path = screenshot_dir().join(format!("{name}.png"));
        std::fs::write(&path, png)?;
        Ok(path)
    }

    /// Waits (up to 15 s) for an element to exist.
    pub async fn wait_for(&self, css: &str) -> Result<fantoccini::elements::Element> {
        self.client
            .wait()
            .at_most(Duration::from_secs(15))
            .for_element(Locator::Css(css))
            .await
            .with_context(|| format!("no element {css:?} appeared within 15 s"))
    }

    /// The text of an element, once it exists (up to 15 s, as [`Browser::wait_for`]).
    pub async fn text_of(&self, css: &str) -> Result<String> {
        Ok(self.wait_for(css).await?.text().await?)
    }

    /// Logs in through the login page.
    pub async fn log_in(&self, server: &Server, user: &str) -> Result<()> {
        self.client.goto(&format!("{}/login", server.url)).await?;
        self.wait_for("input[name=username]")
            .await?
            .send_keys(user)
            .await?;
        self.wait_for("input[name=password]")
            .await?
            .send_keys(&password(user))
            .await?;
        self.wait_for("button[type=submit]").await?.click().await?;
        let who = self.wait_for("[data-testid=who]").await?;
        let text = who.text().await?;
        ensure!(
            text.contains(user),
            "after logging in the header says {text:?}"
        );
        Ok(())
    }

    /// A key press as the page sees it (a `keydown` on the body, bubbling to `window`).
    pub async fn press(&self, key: &str, code: &str, shift: bool) -> Result<()> {
        self.client
            .execute(
                "document.body.dispatchEvent(new KeyboardEvent('keydown', {key: arguments[0], code: arguments[1], shiftKey: arguments[2], bubbles: true, cancelable: true}))",
                vec![key.into(), code.into(), shift.into()],
            )
            .await?;
        Ok(())
    }

    /// `fetch(url, init)` from the page (its cookies, its origin): `(status, body as JSON)`.
    pub async fn fetch(
        &self,
        url: &str,
        init: serde_json::Value,
    ) -> Result<(u16, serde_json::Value)> {
        let script = r#"
            const [url, init, done] = arguments;
            fetch(url, init).then(async r => done([r.status, await r.text()])).catch(e => done([0, String(e)]));
        "#;
        let v = self
            .client
            .execute_async(script, vec![url.into(), init])
            .await?;
        let status = v[0].as_u64().unwrap_or(0) as u16;
        let body = v[1].as_str().unwrap_or_default();
        Ok((
            status,
            serde_json::from_str(body).unwrap_or(serde_json::Value::String(body.to_owned())),
        ))
    }

    pub async fn get_json<T: serde::de::DeserializeOwned>(&self, url: &str) -> Result<T> {
        let (status, body) = self.fetch(url, serde_json::json!({})).await?;
        ensure!(status == 200, "GET {url} answered {status}: {body}");
        Ok(serde_json::from_value(body)?)
    }
}

fn driver_ready(port: u16) -> bool {
    let Ok(mut s) = TcpStream::connect(("127.0.0.1", port)) else {
        return false;
    };
    let _ = s.set_read_timeout(Some(Duration::from_secs(2)));
    if s.write_all(
        format!("GET /status HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n\r\n")
            .as_bytes(),
    )
    .is_err()
    {
        return false;
    }
    let mut buf = String::new();
    let _ = s.read_to_string(&mut buf);
    buf.contains("\"ready\"")
}
