//! `causeway serve`: the explorer's server — the JSON API and the built frontend.
//!
//! Start-up, in order: check the transport (TLS files, and that a non-loopback address is
//! served over TLS unless `--insecure-http` says otherwise), open the store (synced commits), load each model on its own engine
//! worker thread, decide the auth mode (loopback without accounts = single-user local mode;
//! any other address needs an admin account), start the upload job queue (jobs a killed server
//! left running become interrupted; one worker, `service::jobs`), bind, print one line with the
//! URL, serve until Ctrl-C / SIGTERM, answer what is in flight, stop the running job (it is
//! recorded as interrupted), then join the engine workers. Connections are served by
//! `api::listener` (header-read timeout, connection cap, keep-alive age, TLS), not by
//! `axum::serve`, which has none of those limits.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context as _, bail};
use causeway_core::Operator;

use crate::api::{self, AppState, auth::AuthMode};
use crate::db::{self, Db};
use crate::engine::{Engine, EngineOptions, Runtime, Worker};
use crate::paths;
use crate::service::{Served, Service, jobs};

#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// The database [default: $CAUSEWAY_HOME/causeway.db].
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Address to listen on; port 0 picks a free port (printed on start).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub bind: SocketAddr,
    /// The built frontend [default: frontend/dist found from the current directory up].
    #[arg(long = "static")]
    pub static_dir: Option<PathBuf>,
    /// Models to serve (repeatable; the first is the default) [default: the shipped reference
    /// model and the shipped attention baselines].
    #[arg(long = "model")]
    pub models: Vec<PathBuf>,
    /// Requests the engine queue holds per model before answering 503 Busy.
    #[arg(long, default_value_t = 8)]
    pub queue: usize,
    /// P(go) above this counts as `go`.
    #[arg(long, default_value_t = causeway_core::decision::DEFAULT_THRESHOLD)]
    pub threshold: f32,
    /// The largest video `POST /api/uploads` accepts, in bytes [default:
    /// $CAUSEWAY_MAX_UPLOAD_BYTES, else 2 GiB].
    #[arg(long)]
    pub max_upload_bytes: Option<u64>,
    #[command(flatten)]
    pub limits: Limits,
    #[command(flatten)]
    pub transport: Transport,
}

/// How connections are served: TLS, and the limits on each connection (slowloris; see
/// `api::listener` and docs/security.md).
#[derive(Debug, Clone, clap::Args)]
pub struct Transport {
    /// The TLS certificate chain (PEM: the server's certificate, then intermediates); with
    /// `--tls-key`, the server speaks only https.
    #[arg(long, requires = "tls_key", value_name = "FILE")]
    pub tls_cert: Option<PathBuf>,
    /// The TLS certificate's private key (PEM).
    #[arg(long, requires = "tls_cert", value_name = "FILE")]
    pub tls_key: Option<PathBuf>,
    /// Listen on a non-loopback address over plain HTTP (passwords and session cookies cross
    /// the network in clear): only behind a TLS-terminating proxy or on a network you trust.
    #[arg(long)]
    pub insecure_http: bool,
    /// Mark the session cookie `Secure` without `--tls-cert`: for a reverse proxy that serves
    /// this server to browsers over https.
    #[arg(long)]
    pub secure_cookie: bool,
    /// Seconds a client may take to send a request's head; also how long a kept-alive
    /// connection may wait for its next request, and the TLS handshake's limit.
    #[arg(long, default_value_t = api::listener::DEFAULT_HEADER_READ_TIMEOUT_SECS)]
    pub header_read_timeout_secs: u64,
    /// Connections open at once; more wait in the kernel's backlog until one closes.
    #[arg(long, default_value_t = api::listener::DEFAULT_MAX_CONNECTIONS)]
    pub max_connections: usize,
    /// Seconds a connection may be reused for further requests (then it closes after its
    /// answer); 0: one request per connection.
    #[arg(long, default_value_t = api::listener::DEFAULT_KEEP_ALIVE_SECS)]
    pub keep_alive_secs: u64,
}

impl Default for Transport {
    /// The flags' defaults.
    fn default() -> Self {
        Self {
            tls_cert: None,
            tls_key: None,
            insecure_http: false,
            secure_cookie: false,
            header_read_timeout_secs: api::listener::DEFAULT_HEADER_READ_TIMEOUT_SECS,
            max_connections: api::listener::DEFAULT_MAX_CONNECTIONS,
            keep_alive_secs: api::listener::DEFAULT_KEEP_ALIVE_SECS,
        }
    }
}

/// Whether `bind` may be served over plain HTTP: a loopback address may (nothing crosses a
/// network), any other only with `--insecure-http`, and then the answer is the warning to log.
/// Checked before anything is opened or bound.
pub fn plain_http_warning(
    bind: SocketAddr,
    tls: bool,
    insecure_http: bool,
) -> anyhow::Result<Option<String>> {
    if tls || bind.ip().is_loopback() {
        return Ok(None);
    }
    if !insecure_http {
        bail!(
            "refusing to listen on {bind} (not a loopback address) over plain HTTP: passwords \
             and session cookies would cross the network in clear. Give --tls-cert FILE \
             --tls-key FILE, or --insecure-http if a TLS-terminating proxy or a network you \
             trust stands in between"
        );
    }
    Ok(Some(format!(
        "serving {bind} over plain HTTP (--insecure-http): anyone who can see the traffic can \
         read passwords and take over sessions"
    )))
}

/// The listener's limits and TLS the flags ask for (reads and checks the PEM files).
pub fn listener_config(args: &Transport) -> anyhow::Result<api::listener::ListenerConfig> {
    let tls = match (&args.tls_cert, &args.tls_key) {
        (Some(cert), Some(key)) => Some(api::listener::load_tls(cert, key)?),
        (None, None) => None,
        _ => bail!("--tls-cert and --tls-key go together"),
    };
    api::listener::ListenerConfig {
        header_read_timeout: std::time::Duration::from_secs(args.header_read_timeout_secs),
        max_connections: args.max_connections,
        keep_alive: (args.keep_alive_secs > 0)
            .then(|| std::time::Duration::from_secs(args.keep_alive_secs)),
        tls,
    }
    .validated()
}

/// What one client may cost the server: password checks, the login back-off, the trusted
/// proxies that name clients, viewers' compute budgets (docs/security.md).
#[derive(Debug, Clone, clap::Args)]
pub struct Limits {
    /// Password checks (argon2) that may run at once, on the blocking pool [default: half the
    /// cores, at least 1; at most the cores].
    #[arg(long)]
    pub password_workers: Option<usize>,
    /// Failed logins a (user name, address) pair may make before it backs off.
    #[arg(long, default_value_t = api::auth::BackoffPolicy::DEFAULT.free_failures)]
    pub login_free_failures: u32,
    /// The first back-off, in seconds; it doubles with each further failure.
    #[arg(long, default_value_t = api::auth::BackoffPolicy::DEFAULT.base.as_secs())]
    pub login_backoff_secs: u64,
    /// The longest back-off, in seconds.
    #[arg(long, default_value_t = api::auth::BackoffPolicy::DEFAULT.max.as_secs())]
    pub login_backoff_max_secs: u64,
    /// A reverse proxy whose `X-Forwarded-For` names the client (repeatable); without one,
    /// the client is the connection's peer.
    #[arg(long = "trusted-proxy")]
    pub trusted_proxies: Vec<std::net::IpAddr>,
    /// Forward passes a viewer's compute budget holds (what a viewer's requests may make the
    /// engine compute at once).
    #[arg(long, default_value_t = crate::service::whatif::BudgetConfig::DEFAULT.burst_passes)]
    pub viewer_compute_burst: u32,
    /// Forward passes a viewer's budget refills per minute.
    #[arg(long, default_value_t = crate::service::whatif::BudgetConfig::DEFAULT.passes_per_minute)]
    pub viewer_compute_per_minute: u32,
}

impl Default for Limits {
    /// The flags' defaults.
    fn default() -> Self {
        let login = api::auth::BackoffPolicy::DEFAULT;
        let budget = crate::service::whatif::BudgetConfig::DEFAULT;
        Self {
            password_workers: None,
            login_free_failures: login.free_failures,
            login_backoff_secs: login.base.as_secs(),
            login_backoff_max_secs: login.max.as_secs(),
            trusted_proxies: Vec::new(),
            viewer_compute_burst: budget.burst_passes,
            viewer_compute_per_minute: budget.passes_per_minute,
        }
    }
}

/// The login back-off the flags ask for.
pub fn backoff_policy(args: &Limits) -> anyhow::Result<api::auth::BackoffPolicy> {
    if args.login_free_failures == 0 {
        bail!("--login-free-failures must be at least 1 (one typo must not make anyone wait)");
    }
    if args.login_backoff_secs == 0 || args.login_backoff_max_secs < args.login_backoff_secs {
        bail!(
            "--login-backoff-secs {} and --login-backoff-max-secs {}: give a first back-off of at \
             least 1 s and a longest one no shorter",
            args.login_backoff_secs,
            args.login_backoff_max_secs
        );
    }
    Ok(api::auth::BackoffPolicy {
        free_failures: args.login_free_failures,
        base: std::time::Duration::from_secs(args.login_backoff_secs),
        max: std::time::Duration::from_secs(args.login_backoff_max_secs),
        ..api::auth::BackoffPolicy::DEFAULT
    })
}

/// The environment variable that sets the upload cap when `--max-upload-bytes` does not.
pub const MAX_UPLOAD_ENV: &str = "CAUSEWAY_MAX_UPLOAD_BYTES";

/// The upload cap: the flag, else the environment variable, else 2 GiB.
pub fn max_upload_bytes(flag: Option<u64>) -> anyhow::Result<u64> {
    let cap = match (flag, std::env::var(MAX_UPLOAD_ENV)) {
        (Some(n), _) => n,
        (None, Ok(text)) => text
            .trim()
            .parse::<u64>()
            .with_context(|| format!("{MAX_UPLOAD_ENV}={text:?} is not a number of bytes"))?,
        (None, Err(_)) => jobs::DEFAULT_MAX_UPLOAD_BYTES,
    };
    if cap == 0 {
        bail!("the upload cap must be at least 1 byte (--max-upload-bytes / {MAX_UPLOAD_ENV})");
    }
    Ok(cap)
}

/// The baselines shipped beside the reference model (in `models/`), each with the removal
/// operator it is scored with: the object-attention selector reads only its factual pass's
/// weights (stored under `conv-mask`); Kim & Canny's causality test masks RGB pixels; the
/// box-only learned model (issue 24) reads no pixels, so `conv-mask` is its list removal.
pub const SHIPPED_BASELINES: [(&str, Operator); 3] = [
    ("causeway-synth-v2-attention.onnx", Operator::ConvMask),
    ("causeway-synth-v2-pixel.onnx", Operator::RgbMask),
    ("causeway-synth-v2-boxes.onnx", Operator::ConvMask),
];

/// The shipped baselines that are present beside the reference model, with their operators.
pub fn shipped_baselines() -> Vec<(PathBuf, Operator)> {
    let reference = paths::default_model();
    SHIPPED_BASELINES
        .iter()
        .map(|(file, operator)| (reference.with_file_name(file), *operator))
        .filter(|(path, _)| path.is_file())
        .collect()
}

/// The models served when none are named: the reference, then the shipped baselines.
pub fn default_models() -> Vec<PathBuf> {
    std::iter::once(paths::default_model())
        .chain(shipped_baselines().into_iter().map(|(path, _)| path))
        .collect()
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    runtime.block_on(serve(args))
}

/// The whole server; returns after a clean shutdown.
pub async fn serve(args: Args) -> anyhow::Result<()> {
    let db_path = args.db.clone().unwrap_or_else(paths::default_db);
    // Transport first: a refused bind or a bad certificate stops before anything is opened.
    let listener_config = listener_config(&args.transport)?;
    let tls = listener_config.tls.is_some();
    if let Some(warning) = plain_http_warning(args.bind, tls, args.transport.insecure_http)? {
        tracing::warn!("{warning}");
    }
    let login_policy = backoff_policy(&args.limits)?;
    let viewer_budget = crate::service::whatif::BudgetConfig {
        burst_passes: args.limits.viewer_compute_burst,
        passes_per_minute: args.limits.viewer_compute_per_minute,
    }
    .validated()?;
    db::users::configure_password_workers(
        args.limits
            .password_workers
            .unwrap_or_else(db::users::default_password_workers),
    )?;
    let db = Db::open_durable(&db_path).await?;

    let users = db::users::count_users(db.pool()).await?;
    let loopback = args.bind.ip().is_loopback();
    let mut auth = if loopback && users == 0 {
        AuthMode::Local {
            csrf_token: db::users::random_token(),
            hosts: Vec::new(),
        }
    } else {
        if !loopback && db::users::count_admins(db.pool()).await? == 0 {
            bail!(
                "refusing to listen on {} (not a loopback address) without an admin account: add one with `causeway user add NAME --role admin`",
                args.bind
            );
        }
        AuthMode::Accounts
    };

    let models = if args.models.is_empty() {
        default_models()
    } else {
        args.models.clone()
    };
    let ort = Runtime::load_default()?;
    let mut workers = Vec::new();
    let mut served = Vec::new();
    for path in &models {
        let (runtime, model_path) = (ort.clone(), path.clone());
        let options = EngineOptions {
            threshold: args.threshold,
            ..EngineOptions::default()
        };
        let worker = Worker::spawn(args.queue, move || {
            Engine::load(&runtime, &model_path, options)
        })
        .with_context(|| format!("cannot load model {}", path.display()))?;
        let handle = worker.handle();
        let card = &handle.model().card;
        served.push(Served {
            name: card.name.clone(),
            variant: card.variant.clone().unwrap_or_default(),
            handle,
        });
        workers.push(worker);
    }
    let service = Arc::new(Service::new(db.clone(), served, args.threshold).await?);
    service.configure_viewer_budget(viewer_budget)?;
    // Uploads: jobs a killed server left running become interrupted, then one worker runs
    // the queue (see `service::jobs`).
    let jobs = jobs::Jobs::start(
        jobs::JobsConfig {
            uploads: paths::causeway_home().join("uploads"),
            max_upload_bytes: max_upload_bytes(args.max_upload_bytes)?,
            detector: None,
        },
        db,
    )
    .await?;
    service.attach_jobs(jobs.clone());
    let job_worker = tokio::spawn(jobs.clone().run_worker(service.clone()));

    let static_dir = args.static_dir.clone().or_else(paths::default_frontend_dir);
    let listener = tokio::net::TcpListener::bind(args.bind)
        .await
        .with_context(|| format!("cannot listen on {}", args.bind))?;
    let address = listener.local_addr().context("no local address")?;
    // Local mode answers only requests that name this loopback address (see `auth`).
    if let AuthMode::Local { hosts, .. } = &mut auth {
        *hosts = api::auth::local_hosts(address);
    }
    let state = Arc::new(AppState {
        service: service.clone(),
        auth: auth.clone(),
        login: Arc::new(api::auth::LoginGuard::new(
            login_policy,
            args.limits.trusted_proxies.clone(),
        )),
        static_dir: static_dir.clone(),
        secure_cookies: tls || args.transport.secure_cookie,
    });
    let app = api::router(state);
    tracing::info!(
        db = %db_path.display(),
        models = %models.iter().map(|m| m.display().to_string()).collect::<Vec<_>>().join(", "),
        frontend = %static_dir.as_ref().map_or("none".into(), |d| d.display().to_string()),
        mode = match auth { AuthMode::Local { .. } => "local (single user)", AuthMode::Accounts => "accounts" },
        tls,
        limits = ?listener_config,
        "serving"
    );
    // The one line a person (or a test) needs: where to point the browser.
    let scheme = if tls { "https" } else { "http" };
    println!("causeway: explorer at {scheme}://{address}/ (Ctrl-C stops it)");

    // `login_attempts` gains a row per password checked; rows past the back-off's window count
    // for nothing, so they are deleted at start and then hourly.
    let prune_pool = service.db().pool().clone();
    let forget_after_hours = login_policy.forget_after_hours;
    tokio::spawn(async move {
        let mut hourly = tokio::time::interval(std::time::Duration::from_secs(3600));
        loop {
            hourly.tick().await;
            match db::users::prune_login_attempts(&prune_pool, forget_after_hours).await {
                Ok(0) => {}
                Ok(rows) => tracing::info!(rows, "pruned old login attempts"),
                Err(e) => tracing::warn!(error = %e, "could not prune old login attempts"),
            }
        }
    });

    // Warm the clip cache in the background so the first page is quick.
    let warm = service.clone();
    tokio::spawn(async move {
        if let Err(e) = warm.all_datasets().await {
            tracing::warn!(error = %e, "could not preload the data sets");
        }
    });

    // Our own accept loop, not `axum::serve`: it has the header-read timeout, the connection
    // cap, the keep-alive age and TLS (`api::listener`).
    api::listener::serve(listener, app, listener_config, shutdown_signal())
        .await
        .context("the server stopped with an error")?;

    tracing::info!("shutting down: answering what is in flight, then stopping the engines");
    // A running job stops at its next frame and is recorded as interrupted (retry resumes).
    jobs.stop();
    if let Err(e) = job_worker.await {
        tracing::warn!(error = %e, "the job worker stopped abnormally");
    }
    drop(service);
    for worker in workers {
        worker.join();
    }
    Ok(())
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        () = ctrl_c => {},
        () = terminate => {},
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser as _;

    #[derive(Debug, clap::Parser)]
    struct Flags {
        #[command(flatten)]
        transport: Transport,
    }

    #[test]
    fn the_transport_flags_default_to_the_documented_limits() {
        let parsed = Flags::try_parse_from(["serve"]).expect("no flags parse");
        let default = Transport::default();
        for t in [&parsed.transport, &default] {
            assert_eq!(t.header_read_timeout_secs, 10);
            assert_eq!(t.max_connections, 512);
            assert_eq!(t.keep_alive_secs, 120);
            assert!(t.tls_cert.is_none() && t.tls_key.is_none());
            assert!(!t.insecure_http && !t.secure_cookie);
        }
        let config = listener_config(&parsed.transport).expect("the defaults are valid");
        assert_eq!(
            config.header_read_timeout,
            std::time::Duration::from_secs(10)
        );
        assert_eq!(config.max_connections, 512);
        assert_eq!(config.keep_alive, Some(std::time::Duration::from_secs(120)));
        assert!(config.tls.is_none());
        let once = Flags::try_parse_from(["serve", "--keep-alive-secs", "0"]).expect("parse");
        assert_eq!(
            listener_config(&once.transport).expect("valid").keep_alive,
            None
        );
        assert!(
            Flags::try_parse_from(["serve", "--tls-key", "k.pem"]).is_err(),
            "a key without a certificate"
        );
    }

    #[test]
    fn plain_http_beyond_loopback_needs_insecure_http_and_then_warns() {
        let at = |s: &str| s.parse::<SocketAddr>().expect("address");
        for loopback in ["127.0.0.1:8080", "[::1]:8080", "127.0.0.2:0"] {
            assert_eq!(
                plain_http_warning(at(loopback), false, false).expect("allowed"),
                None
            );
        }
        for beyond in ["0.0.0.0:8080", "192.168.1.5:8080", "[::]:8080"] {
            let refused = plain_http_warning(at(beyond), false, false)
                .expect_err("plain HTTP beyond loopback")
                .to_string();
            assert!(refused.contains(beyond), "{refused}");
            assert!(refused.contains("--insecure-http"), "{refused}");
            let warning = plain_http_warning(at(beyond), false, true)
                .expect("allowed with --insecure-http")
                .expect("with a warning");
            assert!(warning.contains("plain HTTP"), "{warning}");
            assert_eq!(
                plain_http_warning(at(beyond), true, false).expect("TLS"),
                None
            );
        }
    }
}
