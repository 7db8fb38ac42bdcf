//! `causeway serve`: the explorer's server — the JSON API and the built frontend.
//!
//! Start-up, in order: open the store (synced commits), load each model on its own engine
//! worker thread, decide the auth mode (loopback without accounts = single-user local mode;
//! any other address needs an admin account), bind, print one line with the URL, serve until
//! Ctrl-C / SIGTERM, answer what is in flight, then join the engine workers.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context as _, bail};
use causeway_core::Operator;

use crate::api::{self, AppState, auth::AuthMode};
use crate::db::{self, Db};
use crate::engine::{Engine, EngineOptions, Runtime, Worker};
use crate::paths;
use crate::service::{Served, Service};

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
}

/// The baselines shipped beside the reference model (in `models/`), each with the removal
/// operator it is scored with: the object-attention selector reads only its factual pass's
/// weights (stored under `conv-mask`); Kim & Canny's causality test masks RGB pixels.
pub const SHIPPED_BASELINES: [(&str, Operator); 2] = [
    ("causeway-synth-v2-attention.onnx", Operator::ConvMask),
    ("causeway-synth-v2-pixel.onnx", Operator::RgbMask),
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
    let service = Arc::new(Service::new(db, served, args.threshold).await?);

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
        static_dir: static_dir.clone(),
    });
    let app = api::router(state);
    tracing::info!(
        db = %db_path.display(),
        models = %models.iter().map(|m| m.display().to_string()).collect::<Vec<_>>().join(", "),
        frontend = %static_dir.as_ref().map_or("none".into(), |d| d.display().to_string()),
        mode = match auth { AuthMode::Local { .. } => "local (single user)", AuthMode::Accounts => "accounts" },
        "serving"
    );
    // The one line a person (or a test) needs: where to point the browser.
    println!("causeway: explorer at http://{address}/ (Ctrl-C stops it)");

    // Warm the clip cache in the background so the first page is quick.
    let warm = service.clone();
    tokio::spawn(async move {
        if let Err(e) = warm.all_datasets().await {
            tracing::warn!(error = %e, "could not preload the data sets");
        }
    });

    axum::serve(
        listener,
        app.into_make_service_with_connect_info::<SocketAddr>(),
    )
    .with_graceful_shutdown(shutdown_signal())
    .await
    .context("the server stopped with an error")?;

    tracing::info!("shutting down: answering what is in flight, then stopping the engines");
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
