//! Who is asking, and may they? Sessions, CSRF, roles and login rate limits.
//!
//! Two modes, fixed at start-up ([`AuthMode`]):
//! * **Local**: bound to a loopback address with no accounts in the store. The user is
//!   `local` with the reviewer role. A CSRF token (random per server start) is still required
//!   on every state-changing request, so a web page on another origin cannot write to a
//!   reviewer's localhost: it cannot read the token (no CORS), and a form cannot send a header.
//! * **Accounts**: every route but `GET /api/session`, `POST /api/login` and the OpenAPI
//!   document needs a session cookie (`HttpOnly`, `SameSite=Strict`); each session has its own
//!   CSRF token. Logout deletes the session row.
//!
//! The middleware [`authenticate`] puts a [`Caller`] in the request's extensions; handlers
//! ask it for a role with [`Caller::require`].
//!
//! Logins ([`LoginGuard`]) back off exponentially per (user name, client address) pair, never
//! per account or per address alone, so nobody can lock another person out by failing on
//! purpose (docs/security.md has the policy and its numbers). Why it is shaped so:
//! * **Check and record are one critical section per pair**: a lock (one of a fixed set of
//!   stripes, so the locks take bounded memory whatever names are tried) is held from reading
//!   the pair's failures to writing the attempt, so concurrent attempts are counted one after
//!   another instead of all reading the same count. Not a `BEGIN IMMEDIATE` transaction: that
//!   would hold the store's one write lock for the length of an argon2 check and stall every
//!   writer (labels, results) behind a login flood.
//! * **The section runs in its own task**, so a client that disconnects mid-check cannot drop
//!   the lock before its attempt is written.
//! * **The password check itself** runs on the bounded pool of [`users::PasswordWork`].
//! * **The client's address** is the TCP peer, or — only when the peer is a proxy named with
//!   `--trusted-proxy` — the right-most `X-Forwarded-For` entry that is not a trusted proxy.
//!   IPv6 addresses count by their /64 (one host usually holds a whole /64).

use std::hash::BuildHasher as _;
use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;
use std::time::Duration;

use axum::extract::{ConnectInfo, Request, State};
use axum::http::{HeaderMap, HeaderValue, Method, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use causeway_core::api::{LoginRequest, Role, SessionInfo};

use super::AppState;
use super::error::{ApiError, ApiResult};
use super::extract::ApiJson;
use crate::db::users;
use crate::service;

pub const SESSION_COOKIE: &str = "causeway_session";
pub const CSRF_HEADER: &str = "x-csrf-token";

/// The login back-off of one (user name, address) pair: after `k ≥ free_failures` failures
/// since the pair's last success (in the last `forget_after_hours`), its next attempt is not
/// even checked until `base · 2^(k − free_failures)`, at most `max`, after the last failure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BackoffPolicy {
    pub free_failures: u32,
    pub base: Duration,
    pub max: Duration,
    pub forget_after_hours: u32,
}

impl BackoffPolicy {
    /// The defaults documented in docs/security.md.
    pub const DEFAULT: BackoffPolicy = BackoffPolicy {
        free_failures: 5,
        base: Duration::from_secs(10),
        max: Duration::from_secs(15 * 60),
        forget_after_hours: 24,
    };

    /// How long after its last failure a pair with `failures` failures must wait.
    pub fn wait_after(&self, failures: u32) -> Duration {
        if failures < self.free_failures {
            return Duration::ZERO;
        }
        let doublings = (failures - self.free_failures).min(31);
        self.base
            .checked_mul(1u32 << doublings)
            .unwrap_or(self.max)
            .min(self.max)
    }
}

impl Default for BackoffPolicy {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// How many locks the login attempts of all pairs share (a pair always takes the same one).
const LOGIN_STRIPES: usize = 256;

/// Serialises each pair's login attempts and applies the [`BackoffPolicy`] (see the module
/// doc).
#[derive(Debug)]
pub struct LoginGuard {
    policy: BackoffPolicy,
    trusted_proxies: Vec<IpAddr>,
    stripes: Box<[tokio::sync::Mutex<()>]>,
    /// Random per process, so nobody can choose a name that shares a victim's stripe.
    hasher: std::collections::hash_map::RandomState,
}

/// What one login attempt came to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LoginOutcome {
    /// The password is right: the account.
    Verified { user_id: i64, role: Role },
    /// The password was checked and is wrong (or the name unknown).
    Wrong,
    /// Not checked: the pair is backing off for `seconds` more, until `until`.
    Wait {
        failures: u32,
        seconds: u64,
        until: String,
    },
}

impl LoginGuard {
    pub fn new(policy: BackoffPolicy, trusted_proxies: Vec<IpAddr>) -> Self {
        Self {
            policy,
            trusted_proxies,
            stripes: (0..LOGIN_STRIPES)
                .map(|_| tokio::sync::Mutex::new(()))
                .collect(),
            hasher: std::collections::hash_map::RandomState::new(),
        }
    }

    pub fn policy(&self) -> BackoffPolicy {
        self.policy
    }

    /// The client behind a connection from `peer` (see the module doc).
    pub fn client_address(&self, peer: IpAddr, headers: &HeaderMap) -> IpAddr {
        if !self.trusted_proxies.contains(&peer) {
            return peer;
        }
        // Each proxy appends the address it was reached from, so the right-most entry that no
        // trusted proxy wrote is the client; an unreadable entry ends the walk (anything left
        // of it may be forged).
        let entries: Vec<&str> = headers
            .get_all("x-forwarded-for")
            .iter()
            .filter_map(|v| v.to_str().ok())
            .flat_map(|v| v.split(','))
            .map(str::trim)
            .collect();
        let mut client = peer;
        for entry in entries.iter().rev() {
            match entry.parse::<IpAddr>() {
                Ok(ip) => {
                    client = ip;
                    if !self.trusted_proxies.contains(&ip) {
                        break;
                    }
                }
                Err(_) => break,
            }
        }
        client
    }

    /// Checks one password for `username` from `address` under the back-off, recording the
    /// attempt when it was checked.
    pub async fn attempt(
        &self,
        pool: &sqlx::SqlitePool,
        username: &str,
        password: &str,
        address: &str,
    ) -> Result<LoginOutcome, users::PasswordError> {
        let stripe = self.hasher.hash_one((username, address)) as usize % self.stripes.len();
        let _pair = self.stripes[stripe].lock().await;
        let standing =
            users::pair_failures(pool, username, address, self.policy.forget_after_hours).await?;
        let wait = self.policy.wait_after(standing.failures).as_secs_f64();
        let remaining = wait - standing.since_last_s.unwrap_or(f64::INFINITY);
        if remaining > 0.0 {
            let seconds = remaining.ceil() as u64;
            return Ok(LoginOutcome::Wait {
                failures: standing.failures,
                seconds,
                until: users::time_after(pool, seconds).await?,
            });
        }
        let verified = users::verify(pool, username, password).await?;
        users::record_attempt(pool, username, address, verified.is_some()).await?;
        Ok(match verified {
            Some((user_id, role)) => LoginOutcome::Verified { user_id, role },
            None => LoginOutcome::Wrong,
        })
    }
}

/// How an address counts for the back-off: IPv4 as is (an IPv4-mapped IPv6 address too), IPv6
/// by its /64.
pub fn pair_address(ip: IpAddr) -> String {
    match ip {
        IpAddr::V4(v4) => v4.to_string(),
        IpAddr::V6(v6) => match v6.to_ipv4_mapped() {
            Some(v4) => v4.to_string(),
            None => {
                let s = v6.segments();
                let prefix = std::net::Ipv6Addr::new(s[0], s[1], s[2], s[3], 0, 0, 0, 0);
                format!("{prefix}/64")
            }
        },
    }
}

#[derive(Debug, Clone)]
pub enum AuthMode {
    /// The single local user; the CSRF token of this server run, and the `Host` values that
    /// name the bound loopback address (`127.0.0.1:PORT`, `localhost:PORT`, …): any other
    /// Host is a DNS-rebinding page talking to this port under its own name.
    Local {
        csrf_token: String,
        hosts: Vec<String>,
    },
    Accounts,
}

/// The caller of a request.
#[derive(Debug, Clone)]
pub enum Caller {
    Anonymous,
    User {
        name: String,
        role: Role,
        csrf_token: String,
        /// The session cookie's token (for logout); `None` in local mode.
        session: Option<String>,
    },
}

impl Caller {
    /// The user's name if they may act with `role`; 401 for nobody, 403 for too low a role.
    pub fn require(&self, role: Role) -> ApiResult<&str> {
        match self {
            Caller::Anonymous => Err(ApiError::Unauthorized),
            Caller::User {
                name, role: has, ..
            } if *has >= role => Ok(name),
            Caller::User { role: has, .. } => Err(ApiError::Forbidden(format!(
                "a {has} may not do this; it needs the {role} role"
            ))),
        }
    }
    /// Who pays for computation this caller triggers: a viewer from their compute budget;
    /// reviewers, admins and the local user are trusted to compute.
    pub fn payer(&self) -> service::whatif::Payer<'_> {
        match self {
            Caller::User {
                role: Role::Reviewer | Role::Admin,
                ..
            } => service::whatif::Payer::Trusted,
            Caller::User { name, .. } => service::whatif::Payer::Viewer(name),
            // Never reaches a computing route (they need a role); if one did, it would share
            // one budget rather than go free.
            Caller::Anonymous => service::whatif::Payer::Viewer(""),
        }
    }
}

fn cookie(headers: &HeaderMap, name: &str) -> Option<String> {
    headers
        .get_all(header::COOKIE)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(';'))
        .filter_map(|pair| pair.trim().split_once('='))
        .find(|(k, _)| *k == name)
        .map(|(_, v)| v.to_owned())
}

/// Routes open to anyone (they decide for themselves).
fn is_public(method: &Method, path: &str) -> bool {
    matches!(
        (method, path),
        (&Method::GET, "/api/session")
            | (&Method::POST, "/api/login")
            | (&Method::GET, "/api/openapi.json")
    ) || !path.starts_with("/api/")
}

/// Resolves the caller, refuses anonymous requests to private routes (401) and
/// state-changing requests without the right CSRF token (403).
pub async fn authenticate(
    State(state): State<Arc<AppState>>,
    mut request: Request,
    next: Next,
) -> Response {
    let caller = match &state.auth {
        AuthMode::Local { csrf_token, hosts } => {
            if let Err(refusal) = check_local_origin(request.headers(), request.method(), hosts) {
                return refusal.into_response();
            }
            Caller::User {
                name: "local".into(),
                role: Role::Reviewer,
                csrf_token: csrf_token.clone(),
                session: None,
            }
        }
        AuthMode::Accounts => match cookie(request.headers(), SESSION_COOKIE) {
            None => Caller::Anonymous,
            Some(token) => match users::session_user(state.service.db().pool(), &token).await {
                Ok(Some(user)) => Caller::User {
                    name: user.name,
                    role: user.role,
                    csrf_token: user.csrf_token,
                    session: Some(token),
                },
                Ok(None) => Caller::Anonymous,
                Err(e) => return ApiError::from(e).into_response(),
            },
        },
    };
    let path = request.uri().path().to_owned();
    let method = request.method().clone();
    if !is_public(&method, &path) {
        let Caller::User { csrf_token, .. } = &caller else {
            return ApiError::Unauthorized.into_response();
        };
        let changes_state = !matches!(method, Method::GET | Method::HEAD | Method::OPTIONS);
        if changes_state {
            let sent = request
                .headers()
                .get(CSRF_HEADER)
                .and_then(|v| v.to_str().ok());
            if !sent.is_some_and(|s| constant_time_eq(s.as_bytes(), csrf_token.as_bytes())) {
                return ApiError::Csrf.into_response();
            }
        }
    }
    request.extensions_mut().insert(caller);
    next.run(request).await
}

/// The `Host` values under which a server bound to `address` (a loopback address) may be
/// reached: the address itself and, for the usual loopback, `localhost`, with the port.
pub fn local_hosts(address: std::net::SocketAddr) -> Vec<String> {
    let port = address.port();
    let mut hosts = vec![match address {
        std::net::SocketAddr::V4(a) => format!("{}:{port}", a.ip()),
        std::net::SocketAddr::V6(a) => format!("[{}]:{port}", a.ip()),
    }];
    if address.ip().is_loopback() {
        hosts.push(format!("localhost:{port}"));
    }
    hosts
}

/// Local mode's defence against DNS rebinding and cross-site writes: the `Host` must name the
/// bound loopback address, and a state-changing request must come from this server's own
/// origin (`Origin`, else `Referer`), which every browser sends on a cross-site or rebound
/// page's POST or PUT and cannot be forged by the page.
fn check_local_origin(
    headers: &axum::http::HeaderMap,
    method: &Method,
    hosts: &[String],
) -> Result<(), ApiError> {
    let host = headers
        .get(axum::http::header::HOST)
        .and_then(|v| v.to_str().ok())
        .map(str::to_ascii_lowercase);
    let named = |h: &str| hosts.iter().any(|allowed| allowed.eq_ignore_ascii_case(h));
    match host.as_deref() {
        Some(h) if named(h) => {}
        Some(h) => {
            return Err(ApiError::Forbidden(format!(
                "this local server answers only to {}; the request named host {h:?} (a page \
                 on another site reaching it through DNS rebinding is refused)",
                hosts.join(", ")
            )));
        }
        None => {
            return Err(ApiError::Forbidden(
                "the request names no Host; this local server answers only requests to its own address"
                    .into(),
            ));
        }
    }
    if matches!(*method, Method::GET | Method::HEAD | Method::OPTIONS) {
        return Ok(());
    }
    let origin = headers
        .get(axum::http::header::ORIGIN)
        .and_then(|v| v.to_str().ok())
        .map(str::to_owned)
        .or_else(|| {
            let referer = headers
                .get(axum::http::header::REFERER)
                .and_then(|v| v.to_str().ok())?;
            let rest = referer.strip_prefix("http://")?;
            Some(format!("http://{}", rest.split('/').next().unwrap_or("")))
        });
    let own = origin
        .as_deref()
        .and_then(|o| o.strip_prefix("http://"))
        .is_some_and(named);
    if own {
        Ok(())
    } else {
        Err(ApiError::Forbidden(format!(
            "a change to this local server must come from its own page ({}); this request's \
             origin is {}",
            hosts
                .iter()
                .map(|h| format!("http://{h}"))
                .collect::<Vec<_>>()
                .join(" or "),
            origin
                .as_deref()
                .unwrap_or("not given (no Origin or Referer)")
        )))
    }
}

/// Compares secrets without an early exit on the first differing byte.
fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// `GET /api/session`.
#[utoipa::path(get, path = "/api/session", tag = "session",
    responses((status = 200, description = "who is asking, in which mode, with the CSRF token", body = SessionInfo)))]
pub async fn session(
    State(state): State<Arc<AppState>>,
    axum::Extension(caller): axum::Extension<Caller>,
) -> axum::Json<SessionInfo> {
    let local_mode = matches!(state.auth, AuthMode::Local { .. });
    axum::Json(match caller {
        Caller::Anonymous => SessionInfo {
            user: None,
            role: None,
            local_mode,
            csrf_token: String::new(),
        },
        Caller::User {
            name,
            role,
            csrf_token,
            ..
        } => SessionInfo {
            user: Some(name),
            role: Some(role),
            local_mode,
            csrf_token,
        },
    })
}

/// `POST /api/login`.
#[utoipa::path(post, path = "/api/login", tag = "session", request_body = LoginRequest,
    responses((status = 200, description = "logged in; the session cookie is set", body = SessionInfo),
              (status = 401, description = "wrong user name or password", body = causeway_core::api::ErrorBody),
              (status = 429, description = "this user name has failed too often from this address: the pair backs off; see Retry-After and the message for when", body = causeway_core::api::ErrorBody),
              (status = 503, description = "too many logins are being checked at once; see Retry-After", body = causeway_core::api::ErrorBody)))]
pub async fn login(
    State(state): State<Arc<AppState>>,
    ConnectInfo(peer): ConnectInfo<SocketAddr>,
    headers: HeaderMap,
    ApiJson(body): ApiJson<LoginRequest>,
) -> ApiResult<Response> {
    if matches!(state.auth, AuthMode::Local { .. }) {
        return Err(ApiError::bad(
            "username",
            "this server runs in single-user local mode: there is nobody to log in as",
        ));
    }
    let pool = state.service.db().pool().clone();
    let address = pair_address(state.login.client_address(peer.ip(), &headers));
    let guard = state.login.clone();
    let (username, password) = (body.username.clone(), body.password);
    let attempt = {
        let (pool, address) = (pool.clone(), address.clone());
        // Its own task: the pair's lock is held until the attempt is written, whatever the
        // client does meanwhile.
        tokio::spawn(async move { guard.attempt(&pool, &username, &password, &address).await })
    };
    let outcome = match attempt.await {
        Ok(Ok(outcome)) => outcome,
        Ok(Err(users::PasswordError::Busy { .. })) => {
            let mut r = ApiError::Status(
                axum::http::StatusCode::SERVICE_UNAVAILABLE,
                "too many logins are being checked at once; try again in a moment".into(),
            )
            .into_response();
            r.headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
            return Ok(r);
        }
        Ok(Err(users::PasswordError::Internal(e))) => return Err(e.into()),
        Err(e) => return Err(anyhow::anyhow!("the login check stopped: {e}").into()),
    };
    let (user_id, role) = match outcome {
        LoginOutcome::Verified { user_id, role } => (user_id, role),
        LoginOutcome::Wrong => return Err(ApiError::BadLogin),
        LoginOutcome::Wait {
            failures,
            seconds,
            until,
        } => {
            return Err(ApiError::Service(service::Error::RateLimited {
                message: format!(
                    "{failures} failed logins in a row for {:?} from this address: its next \
                     attempt from here is checked after {until} (in {seconds} s); other \
                     addresses are not held back",
                    body.username
                ),
                retry_after_s: seconds,
            }));
        }
    };
    let (token, csrf_token) = users::create_session(&pool, user_id).await?;
    let cookie = format!(
        "{SESSION_COOKIE}={token}; {}; Max-Age={}",
        cookie_attributes(state.secure_cookies),
        users::SESSION_HOURS * 3600
    );
    let mut response = axum::Json(SessionInfo {
        user: Some(body.username),
        role: Some(role),
        local_mode: false,
        csrf_token,
    })
    .into_response();
    response.headers_mut().insert(
        header::SET_COOKIE,
        HeaderValue::from_str(&cookie).map_err(anyhow::Error::from)?,
    );
    Ok(response)
}

/// `POST /api/logout`: ends the session on the server.
#[utoipa::path(post, path = "/api/logout", tag = "session", responses((status = 204, description = "logged out; the session cookie is cleared")))]
pub async fn logout(
    State(state): State<Arc<AppState>>,
    axum::Extension(caller): axum::Extension<Caller>,
) -> ApiResult<Response> {
    caller.require(Role::Viewer)?;
    if let Caller::User {
        session: Some(token),
        ..
    } = &caller
    {
        users::delete_session(state.service.db().pool(), token).await?;
    }
    let mut response = axum::http::StatusCode::NO_CONTENT.into_response();
    let cleared = format!(
        "{SESSION_COOKIE}=; {}; Max-Age=0",
        cookie_attributes(state.secure_cookies)
    );
    response.headers_mut().insert(
        header::SET_COOKIE,
        HeaderValue::from_str(&cleared).map_err(anyhow::Error::from)?,
    );
    Ok(response)
}

/// The session cookie's attributes: never readable by scripts, never sent cross-site, and —
/// when the browser reaches the server over https (`--tls-cert`, or a TLS-terminating proxy
/// with `--secure-cookie`) — never sent over plain HTTP, so a network attacker cannot make
/// the browser leak it to an `http://` address.
fn cookie_attributes(secure: bool) -> &'static str {
    if secure {
        "HttpOnly; Secure; SameSite=Strict; Path=/"
    } else {
        "HttpOnly; SameSite=Strict; Path=/"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_back_off_is_free_then_doubles_from_the_base_up_to_the_cap() {
        let policy = BackoffPolicy::DEFAULT;
        let waits: Vec<u64> = (0..14).map(|k| policy.wait_after(k).as_secs()).collect();
        assert_eq!(
            waits,
            [0, 0, 0, 0, 0, 10, 20, 40, 80, 160, 320, 640, 900, 900]
        );
        assert_eq!(policy.wait_after(u32::MAX), policy.max, "no overflow");
    }

    #[test]
    fn an_address_counts_as_itself_and_ipv6_by_its_slash_64() {
        let ip = |s: &str| s.parse::<IpAddr>().expect("an address");
        assert_eq!(pair_address(ip("192.0.2.7")), "192.0.2.7");
        assert_eq!(pair_address(ip("::ffff:192.0.2.7")), "192.0.2.7");
        assert_eq!(
            pair_address(ip("2001:db8:1:2:aaaa::1")),
            pair_address(ip("2001:db8:1:2:bbbb::9"))
        );
        assert_eq!(pair_address(ip("2001:db8:1:2::5")), "2001:db8:1:2::/64");
        assert_ne!(
            pair_address(ip("2001:db8:1:2::1")),
            pair_address(ip("2001:db8:1:3::1"))
        );
    }

    #[test]
    fn forwarded_for_is_read_only_from_a_trusted_proxy_and_from_the_right() {
        let ip = |s: &str| s.parse::<IpAddr>().expect("an address");
        let guard = LoginGuard::new(BackoffPolicy::DEFAULT, vec![ip("10.0.0.1"), ip("10.0.0.2")]);
        let mut headers = HeaderMap::new();
        headers.insert(
            "x-forwarded-for",
            HeaderValue::from_static("6.6.6.6, 203.0.113.9, 10.0.0.2"),
        );
        // Through two trusted proxies: the client is the entry the outer one wrote.
        assert_eq!(
            guard.client_address(ip("10.0.0.1"), &headers),
            ip("203.0.113.9")
        );
        // Not from a trusted proxy: the header is the client's own word, ignored.
        assert_eq!(
            guard.client_address(ip("192.0.2.1"), &headers),
            ip("192.0.2.1")
        );
        headers.insert(
            "x-forwarded-for",
            HeaderValue::from_static("203.0.113.9, garbage"),
        );
        assert_eq!(
            guard.client_address(ip("10.0.0.1"), &headers),
            ip("10.0.0.1"),
            "an unreadable entry ends the walk at the proxy"
        );
    }
}
