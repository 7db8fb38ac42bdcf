//! The accept loop of `causeway serve`: TCP (or TLS over TCP) connections, each served by
//! hyper's HTTP/1.1 connection with the limits a slow or greedy client must not get around.
//!
//! Why hand-rolled rather than `axum::serve`: `axum::serve` sets none of the limits that stop
//! slowloris — it has no header-read timeout, no cap on connections and no TLS — and hyper's
//! own connection builder has them. So this module does what `axum::serve` does (accept, wrap
//! the socket, hand every request to the router with its peer address, shut down gracefully)
//! plus:
//! * **A header-read timeout** ([`ListenerConfig::header_read_timeout`]): hyper closes a
//!   connection whose request head has not fully arrived in time. The same timer runs while a
//!   kept-alive connection waits for its next request, so it is also the idle keep-alive
//!   limit. Under TLS the handshake gets the same time.
//! * **A cap on open connections** ([`ListenerConfig::max_connections`]): a permit of one
//!   semaphore is taken *before* accepting, so at the cap new connections wait in the kernel's
//!   backlog instead of costing a file descriptor each; every permit comes back when its
//!   connection ends, whatever ends it.
//! * **A keep-alive age** ([`ListenerConfig::keep_alive`]): a connection older than this
//!   answers the request in flight and closes; `None` answers one request per connection.
//! * **TLS** ([`load_tls`]): rustls with the `ring` provider, the certificate chain and key
//!   from PEM files, ALPN `http/1.1`.
//!
//! HTTP/1.1 only: the explorer and the API need nothing of HTTP/2, and hyper's HTTP/2 server
//! has no header-read timeout, so a second protocol would need a second set of defences.
//!
//! Graceful shutdown, as `axum::serve` does it: stop accepting, let every connection answer
//! what is in flight (idle ones close at once), and return when the last has closed — which is
//! when all the semaphore's permits are back.

use std::future::Future;
use std::net::SocketAddr;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context as _, anyhow, bail};
use axum::Router;
use axum::extract::ConnectInfo;
use hyper::body::Incoming;
use hyper_util::rt::{TokioIo, TokioTimer};
use rustls::pki_types::pem::PemObject as _;
use rustls::pki_types::{CertificateDer, PrivateKeyDer};
use tokio::io::{AsyncRead, AsyncWrite};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{Semaphore, watch};
use tower::ServiceExt as _;

/// The default header-read timeout (and idle keep-alive limit), in seconds.
pub const DEFAULT_HEADER_READ_TIMEOUT_SECS: u64 = 10;
/// The default cap on open connections: well under the usual 1,024 open files a process may
/// hold, leaving room for the store, the models and the frames being read.
pub const DEFAULT_MAX_CONNECTIONS: usize = 512;
/// The default age after which a kept-alive connection closes once its answer is sent.
pub const DEFAULT_KEEP_ALIVE_SECS: u64 = 120;

/// The limits on every connection (the `causeway serve` flags of the same names).
#[derive(Clone)]
pub struct ListenerConfig {
    /// How long a client may take to send a request's head (and, on a kept-alive connection,
    /// to start its next request; under TLS, to finish the handshake).
    pub header_read_timeout: Duration,
    /// Connections open at once; more wait in the kernel's backlog.
    pub max_connections: usize,
    /// How long a connection may be reused; `None`: one request per connection.
    pub keep_alive: Option<Duration>,
    /// TLS, if on.
    pub tls: Option<Arc<rustls::ServerConfig>>,
}

impl std::fmt::Debug for ListenerConfig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ListenerConfig")
            .field("header_read_timeout", &self.header_read_timeout)
            .field("max_connections", &self.max_connections)
            .field("keep_alive", &self.keep_alive)
            .field("tls", &self.tls.is_some())
            .finish()
    }
}

impl ListenerConfig {
    /// Refuses limits that would make the server unusable.
    pub fn validated(self) -> anyhow::Result<Self> {
        if self.header_read_timeout.is_zero() {
            bail!("--header-read-timeout-secs must be at least 1");
        }
        if self.max_connections == 0 {
            bail!("--max-connections must be at least 1");
        }
        // The semaphore's permits are a u32 when taken all at once at shutdown.
        if u32::try_from(self.max_connections).is_err()
            || self.max_connections > Semaphore::MAX_PERMITS
        {
            bail!(
                "--max-connections {} is more than a process can hold",
                self.max_connections
            );
        }
        Ok(self)
    }
}

/// Reads a TLS certificate chain and its private key from PEM files into a rustls server
/// configuration (ring provider, TLS 1.2 and 1.3, ALPN `http/1.1`). Every error names the file
/// and says what is wrong with it.
pub fn load_tls(cert_path: &Path, key_path: &Path) -> anyhow::Result<Arc<rustls::ServerConfig>> {
    let cert_bytes = std::fs::read(cert_path)
        .with_context(|| format!("cannot read the TLS certificate {}", cert_path.display()))?;
    let certs = CertificateDer::pem_slice_iter(&cert_bytes)
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| {
            anyhow!(
                "the TLS certificate {} is not valid PEM: {e}",
                cert_path.display()
            )
        })?;
    if certs.is_empty() {
        bail!(
            "the TLS certificate {} holds no PEM `CERTIFICATE` block (give the server's \
             certificate, then any intermediates, in PEM)",
            cert_path.display()
        );
    }
    let key_bytes = std::fs::read(key_path)
        .with_context(|| format!("cannot read the TLS key {}", key_path.display()))?;
    let key = PrivateKeyDer::from_pem_slice(&key_bytes).map_err(|e| match e {
        rustls::pki_types::pem::Error::NoItemsFound => anyhow!(
            "the TLS key {} holds no PEM private key (`PRIVATE KEY`, `RSA PRIVATE KEY` or \
             `EC PRIVATE KEY` block)",
            key_path.display()
        ),
        e => anyhow!("the TLS key {} is not valid PEM: {e}", key_path.display()),
    })?;
    // The `ring` provider, deprecated since rustls 0.23.48 because it offers no post-quantum
    // key exchange (X25519MLKEM768): browsers then agree on X25519 or P-256, which is what
    // protects a LAN session today. The alternative, aws-lc-rs, builds the large aws-lc C
    // library (aws-lc-sys, whose build wants cmake on some targets); ring needs only `cc`.
    #[allow(deprecated)]
    let provider = Arc::new(rustls::crypto::ring::default_provider());
    let mut config = rustls::ServerConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .context("the TLS library offers no protocol version")?
        .with_no_client_auth()
        .with_single_cert(certs, key)
        .map_err(|e| {
            anyhow!(
                "the TLS certificate {} and key {} cannot be used together: {e}",
                cert_path.display(),
                key_path.display()
            )
        })?;
    config.alpn_protocols = vec![b"http/1.1".to_vec()];
    Ok(Arc::new(config))
}

/// Serves `app` on `listener` with `config`'s limits until `shutdown` completes, then waits
/// for the open connections to answer what is in flight.
pub async fn serve(
    listener: TcpListener,
    app: Router,
    config: ListenerConfig,
    shutdown: impl Future<Output = ()>,
) -> anyhow::Result<()> {
    let config = config.validated()?;
    let permits = Arc::new(Semaphore::new(config.max_connections));
    let tls = config.tls.clone().map(tokio_rustls::TlsAcceptor::from);
    // Every connection watches this; `true` means "finish what is in flight and close".
    let (stopping_tx, stopping_rx) = watch::channel(false);
    let mut shutdown = std::pin::pin!(shutdown);
    loop {
        // A permit first, so at the cap a new connection waits in the backlog (no descriptor).
        let permit = tokio::select! {
            permit = permits.clone().acquire_owned() => permit.context("the connection cap was closed")?,
            () = &mut shutdown => break,
        };
        let (stream, peer) = tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok(accepted) => accepted,
                // As `axum::serve` does: a connection reset before it was accepted is the
                // client's business; anything else (out of descriptors) is not fatal either,
                // but waits a moment rather than spin.
                Err(e) if matches!(
                    e.kind(),
                    std::io::ErrorKind::ConnectionAborted
                        | std::io::ErrorKind::ConnectionReset
                        | std::io::ErrorKind::ConnectionRefused
                ) => {
                    tracing::debug!(error = %e, "a connection went away before it was accepted");
                    continue;
                }
                Err(e) => {
                    tracing::warn!(error = %e, "cannot accept a connection");
                    drop(permit);
                    tokio::select! {
                        () = tokio::time::sleep(Duration::from_secs(1)) => continue,
                        () = &mut shutdown => break,
                    }
                }
            },
            () = &mut shutdown => break,
        };
        if let Err(e) = stream.set_nodelay(true) {
            tracing::debug!(error = %e, "cannot set TCP_NODELAY");
        }
        let app = app.clone();
        let config = config.clone();
        let tls = tls.clone();
        let stopping = stopping_rx.clone();
        tokio::spawn(async move {
            // Held until the connection ends, however it ends.
            let _permit = permit;
            serve_stream(stream, peer, app, &config, tls, stopping).await;
        });
    }
    drop(listener);
    let _ = stopping_tx.send(true);
    // Every connection holds one permit until it has closed.
    let all = u32::try_from(config.max_connections).unwrap_or(u32::MAX);
    let _all_closed = permits
        .acquire_many(all)
        .await
        .context("the connection cap was closed")?;
    Ok(())
}

/// One accepted connection: the TLS handshake (bounded by the header-read timeout), then
/// HTTP/1.1 until the client closes, a limit closes it, or the server stops.
async fn serve_stream(
    stream: TcpStream,
    peer: SocketAddr,
    app: Router,
    config: &ListenerConfig,
    tls: Option<tokio_rustls::TlsAcceptor>,
    stopping: watch::Receiver<bool>,
) {
    match tls {
        None => serve_http(stream, peer, app, config, stopping).await,
        Some(acceptor) => {
            match tokio::time::timeout(config.header_read_timeout, acceptor.accept(stream)).await {
                Ok(Ok(stream)) => serve_http(stream, peer, app, config, stopping).await,
                Ok(Err(e)) => tracing::debug!(%peer, error = %e, "TLS handshake failed"),
                Err(_) => tracing::debug!(%peer, "TLS handshake timed out"),
            }
        }
    }
}

async fn serve_http<S>(
    stream: S,
    peer: SocketAddr,
    app: Router,
    config: &ListenerConfig,
    mut stopping: watch::Receiver<bool>,
) where
    S: AsyncRead + AsyncWrite + Unpin + Send + 'static,
{
    // Every request carries its peer, as `into_make_service_with_connect_info` would give it
    // (the login back-off counts by it).
    let service = hyper::service::service_fn(move |mut request: hyper::Request<Incoming>| {
        request.extensions_mut().insert(ConnectInfo(peer));
        app.clone().oneshot(request)
    });
    let mut builder = hyper::server::conn::http1::Builder::new();
    builder
        .timer(TokioTimer::new())
        .header_read_timeout(config.header_read_timeout)
        .keep_alive(config.keep_alive.is_some());
    let connection = builder.serve_connection(TokioIo::new(stream), service);
    let mut connection = std::pin::pin!(connection);
    // Without keep-alive hyper closes after the first answer by itself: no age to watch.
    let aging = config.keep_alive.is_some();
    let age_limit = tokio::time::sleep(config.keep_alive.unwrap_or_default());
    let mut age_limit = std::pin::pin!(age_limit);
    let mut closing = false;
    loop {
        tokio::select! {
            result = connection.as_mut() => {
                if let Err(e) = result {
                    // Timeouts, resets and malformed requests: the client's doing, not ours.
                    tracing::debug!(%peer, error = %e, "connection closed");
                }
                return;
            }
            () = &mut age_limit, if aging && !closing => {
                closing = true;
                connection.as_mut().graceful_shutdown();
            }
            changed = stopping.changed(), if !closing => {
                if changed.is_err() || *stopping.borrow() {
                    closing = true;
                    connection.as_mut().graceful_shutdown();
                }
            }
        }
    }
}
