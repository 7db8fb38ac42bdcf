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

use std::net::SocketAddr;
use std::sync::Arc;

use axum::extract::{ConnectInfo, Request, State};
use axum::http::{HeaderMap, HeaderValue, Method, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use causeway_core::api::{LoginRequest, Role, SessionInfo};

use super::AppState;
use super::error::{ApiError, ApiResult};
use super::extract::ApiJson;
use crate::db::users;

pub const SESSION_COOKIE: &str = "causeway_session";
pub const CSRF_HEADER: &str = "x-csrf-token";
/// Failed logins allowed per account, and per address, in [`LOCKOUT_MINUTES`].
pub const MAX_FAILURES_PER_ACCOUNT: i64 = 5;
pub const MAX_FAILURES_PER_ADDRESS: i64 = 20;
pub const LOCKOUT_MINUTES: u32 = 15;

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
              (status = 429, description = "too many failed logins; see Retry-After", body = causeway_core::api::ErrorBody)))]
pub async fn login(
    State(state): State<Arc<AppState>>,
    ConnectInfo(address): ConnectInfo<SocketAddr>,
    ApiJson(body): ApiJson<LoginRequest>,
) -> ApiResult<Response> {
    if matches!(state.auth, AuthMode::Local { .. }) {
        return Err(ApiError::bad(
            "username",
            "this server runs in single-user local mode: there is nobody to log in as",
        ));
    }
    let pool = state.service.db().pool();
    let ip = address.ip().to_string();
    let (by_account, by_address) =
        users::recent_failures(pool, &body.username, &ip, LOCKOUT_MINUTES).await?;
    if by_account >= MAX_FAILURES_PER_ACCOUNT || by_address >= MAX_FAILURES_PER_ADDRESS {
        return Err(ApiError::RateLimited(u64::from(LOCKOUT_MINUTES) * 60));
    }
    let verified = users::verify(pool, &body.username, &body.password).await?;
    users::record_attempt(pool, &body.username, &ip, verified.is_some()).await?;
    let Some((user_id, role)) = verified else {
        return Err(ApiError::BadLogin);
    };
    let (token, csrf_token) = users::create_session(pool, user_id).await?;
    let cookie = format!(
        "{SESSION_COOKIE}={token}; HttpOnly; SameSite=Strict; Path=/; Max-Age={}",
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
    response.headers_mut().insert(
        header::SET_COOKIE,
        HeaderValue::from_static("causeway_session=; HttpOnly; SameSite=Strict; Path=/; Max-Age=0"),
    );
    Ok(response)
}
