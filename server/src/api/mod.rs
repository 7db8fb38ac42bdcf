//! The HTTP API of `causeway serve` (axum): JSON under `/api`, the built frontend at `/`.
//!
//! Why it is shaped so: handlers ([`routes`]) are thin doors onto [`crate::service`] — parse,
//! check the role, call, encode — so the API adds no logic the command line lacks. Around
//! them, in order from the outside: a request id on every request and its response (and in
//! every log line of it), tracing, a timeout, gzip, the body limit, then [`auth::authenticate`]
//! (who is asking; CSRF on state-changing requests). Errors are [`error::ApiError`], always
//! JSON: extractor rejections convert to it ([`extract`]), and the answers of the layers
//! themselves (the timeout's 503, a 414 for a target over [`MAX_URI_BYTES`], axum's 405) are
//! rewritten into it just inside the tracing layer. The OpenAPI document is generated from the
//! handlers' annotations ([`ApiDoc`]).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::http::{HeaderName, HeaderValue, Request, StatusCode, header};
use axum::middleware::Next;
use axum::response::{Html, IntoResponse, Response};
use axum::routing::{get, post, put};
use tower_http::compression::CompressionLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::set_header::SetResponseHeaderLayer;
use tower_http::timeout::TimeoutLayer;
use tower_http::trace::{DefaultOnFailure, TraceLayer};
use utoipa::OpenApi;

use crate::service::Service;

pub mod auth;
/// The two-model diff (issue 26, H).
pub mod compare;
pub mod disagreements; // issue 26 item 3
pub mod error;
pub mod extract;
pub mod files;
pub mod listener;
pub mod narrate; // issue 26 item 1 (engineer G): narrated GIF/MP4 export
pub mod preferences; // issue 26 item 5: the caller's key map
pub mod routes;
pub mod uploads;

/// What every handler shares.
#[derive(Debug)]
pub struct AppState {
    pub service: Arc<Service>,
    pub auth: auth::AuthMode,
    /// The login back-off (accounts mode).
    pub login: Arc<auth::LoginGuard>,
    /// The built frontend (`index.html` + wasm), if any.
    pub static_dir: Option<PathBuf>,
    /// The browser reaches the server over https (TLS here, or at a reverse proxy): the
    /// session cookie carries `Secure`.
    pub secure_cookies: bool,
}

#[derive(Debug, OpenApi)]
#[openapi(
    info(
        title = "Causeway",
        description = "Who made the driver stop? Clips, intervention results, live what-if removals and reviewers' labels. Every state-changing request needs the X-CSRF-Token header from GET /api/session."
    ),
    paths(
        auth::session,
        auth::login,
        auth::logout,
        routes::datasets,
        routes::models,
        routes::list_clips,
        routes::clip,
        routes::clip_by_name,
        routes::frame,
        routes::intervene,
        routes::timeline,
        narrate::export_gif, // issue 26 item 1 (engineer G)
        narrate::export_mp4,
        routes::put_label,
        routes::label_history,
        routes::undo_label,
        routes::metrics,
        routes::export,
        routes::list_users,
        routes::add_user,
        routes::remove_user,
        compare::compare,
        compare::compare_clips,
        preferences::get_keys,
        preferences::put_keys,
        preferences::reset_keys,
        uploads::upload,
        uploads::list_jobs,
        uploads::job,
        uploads::cancel_job,
        uploads::retry_job,
        // issue 26 item 3 (engineer I)
        disagreements::queue,
        disagreements::agreement,
        disagreements::get_settings,
        disagreements::put_settings,
        disagreements::status,
        disagreements::list_adjudications,
        disagreements::adjudicate,
    )
)]
pub struct ApiDoc;

async fn openapi() -> axum::Json<utoipa::openapi::OpenApi> {
    axum::Json(ApiDoc::openapi())
}

/// The app's paths a person can bookmark: each is answered with the frontend's `index.html`.
fn is_app_path(path: &str) -> bool {
    path == "/"
        || path == "/clips"
        || path.starts_with("/clips/")
        || path.starts_with("/present/")
        || path == "/login"
        || path == "/queue" // issue 26 item 3
        || path == "/settings"
}

/// Serves the built frontend: a file of it, or `index.html` for an app path.
async fn frontend(
    axum::extract::State(state): axum::extract::State<Arc<AppState>>,
    uri: axum::http::Uri,
) -> Response {
    let path = uri.path();
    let Some(dir) = state
        .static_dir
        .as_ref()
        .filter(|d| d.join("index.html").is_file())
    else {
        return if is_app_path(path) {
            Html(files::NO_FRONTEND).into_response()
        } else {
            error::ApiError::NotFound(format!("no such page {path:?}")).into_response()
        };
    };
    let file = if is_app_path(path) {
        Some(dir.join("index.html"))
    } else {
        // Only plain file names directly inside the build directory (wasm, js, css, icons).
        let name = path.trim_start_matches('/');
        (!name.is_empty()
            && !name.contains('/')
            && !name.starts_with('.')
            && name
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b"._-".contains(&b)))
        .then(|| dir.join(name))
    };
    let Some(file) = file.filter(|f| f.is_file()) else {
        return error::ApiError::NotFound(format!("no such page {path:?}")).into_response();
    };
    let content_type = match file.extension().and_then(|e| e.to_str()) {
        Some("html") => "text/html; charset=utf-8",
        Some("js") => "text/javascript",
        Some("wasm") => "application/wasm",
        Some("css") => "text/css",
        Some("svg") => "image/svg+xml",
        Some("png") => "image/png",
        Some("ico") => "image/x-icon",
        _ => "application/octet-stream",
    };
    match tokio::fs::read(&file).await {
        Ok(bytes) => {
            let cache = if content_type.starts_with("text/html") {
                "no-cache"
            } else {
                "public, max-age=300"
            };
            (
                StatusCode::OK,
                [
                    (header::CONTENT_TYPE, content_type),
                    (header::CACHE_CONTROL, cache),
                ],
                bytes,
            )
                .into_response()
        }
        Err(_) => error::ApiError::NotFound(format!("no such page {path:?}")).into_response(),
    }
}

async fn api_not_found(uri: axum::http::Uri) -> error::ApiError {
    error::ApiError::NotFound(format!("no API route {}", uri.path()))
}

/// The longest request target (path and query) accepted; longer ones get a JSON 414 here,
/// before hyper's own bare 414 at 64 KiB.
pub const MAX_URI_BYTES: usize = 8 * 1024;

/// The default for how long a request may take before it is answered 503 `timeout`;
/// `CAUSEWAY_REQUEST_TIMEOUT_SECS` overrides it (the tests use a short one).
pub const REQUEST_TIMEOUT_SECS: u64 = 60;

fn request_timeout_secs() -> u64 {
    std::env::var("CAUSEWAY_REQUEST_TIMEOUT_SECS")
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok())
        .filter(|&s| s > 0)
        .unwrap_or(REQUEST_TIMEOUT_SECS)
}

async fn refuse_long_uris(request: Request<axum::body::Body>, next: Next) -> Response {
    let len = request
        .uri()
        .path_and_query()
        .map_or(request.uri().path().len(), |pq| pq.as_str().len());
    if len > MAX_URI_BYTES {
        return error::ApiError::UriTooLong(MAX_URI_BYTES).into_response();
    }
    next.run(request).await
}

/// Gives every error answer that is not already JSON (the timeout's bare 503, axum's 405 and
/// plain-text rejections) the one error shape, keeping the headers that say what to do next.
async fn json_errors(timeout_secs: u64, response: Response) -> Response {
    let status = response.status();
    if !(status.is_client_error() || status.is_server_error()) {
        return response;
    }
    let content_type = response
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .map(|v| {
            v.split(';')
                .next()
                .unwrap_or("")
                .trim()
                .to_ascii_lowercase()
        });
    if content_type.as_deref() == Some("application/json") {
        return response;
    }
    let (parts, body) = response.into_parts();
    let error = if status == StatusCode::SERVICE_UNAVAILABLE && content_type.is_none() {
        // Only the timeout layer answers 503 without a body (a busy engine answers JSON).
        error::ApiError::Timeout(timeout_secs)
    } else {
        let plain = content_type.as_deref() == Some("text/plain")
            && !parts.headers.contains_key(header::CONTENT_ENCODING);
        let text = if plain {
            axum::body::to_bytes(body, 4096)
                .await
                .ok()
                .and_then(|b| String::from_utf8(b.to_vec()).ok())
                .map(|t| t.trim().to_owned())
                .filter(|t| !t.is_empty())
        } else {
            None
        };
        let message = text.unwrap_or_else(|| match status {
            StatusCode::METHOD_NOT_ALLOWED => "this route does not take that method".to_owned(),
            _ => status.canonical_reason().unwrap_or("error").to_owned(),
        });
        error::ApiError::Status(status, message)
    };
    let mut out = error.into_response();
    for name in [header::ALLOW, header::RETRY_AFTER, header::WWW_AUTHENTICATE] {
        if let Some(v) = parts.headers.get(&name) {
            out.headers_mut().insert(name, v.clone());
        }
    }
    out
}

/// What a page of this server may load and who may frame it. Scripts come only from this
/// origin (the explorer starts from `/start.js`, no inline script), WebAssembly may be
/// compiled, styles may be inline (Leptos sets `style` attributes), images may be `data:` or
/// `blob:` URLs (the presenter's PNG export draws through a canvas), and no other site may
/// frame the explorer (clickjacking).
pub const CONTENT_SECURITY_POLICY: &str = "default-src 'self'; script-src 'self' 'wasm-unsafe-eval'; \
     style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; connect-src 'self'; \
     object-src 'none'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'";

/// The whole application.
pub fn router(state: Arc<AppState>) -> Router {
    let request_id = HeaderName::from_static("x-request-id");
    let timeout_secs = request_timeout_secs();
    let api = Router::new()
        .route("/session", get(auth::session))
        .route("/login", post(auth::login))
        .route("/logout", post(auth::logout))
        .route("/openapi.json", get(openapi))
        .route("/datasets", get(routes::datasets))
        .route("/models", get(routes::models))
        .route("/clips", get(routes::list_clips))
        .route("/clips/{id}", get(routes::clip))
        .route(
            "/datasets/{dataset}/clips/{name}",
            get(routes::clip_by_name),
        )
        .route("/clips/{id}/frames/{n}", get(routes::frame))
        .route("/clips/{id}/interventions", post(routes::intervene))
        .route("/clips/{id}/timeline", get(routes::timeline))
        // issue 26 item 1 (engineer G): the narrated export
        .route("/clips/{id}/export.gif", get(narrate::export_gif))
        .route("/clips/{id}/export.mp4", get(narrate::export_mp4))
        .route("/clips/{id}/label", put(routes::put_label))
        .route("/clips/{id}/label/history", get(routes::label_history))
        .route("/clips/{id}/label/undo", post(routes::undo_label))
        .route("/metrics", get(routes::metrics))
        .route("/export", get(routes::export))
        .route("/compare", get(compare::compare))
        .route("/compare/clips", get(compare::compare_clips))
        .route("/users", get(routes::list_users).post(routes::add_user))
        .route("/users/{name}", axum::routing::delete(routes::remove_user))
        // Issue 26 item 5 (engineer J): the caller's key map.
        .route(
            "/preferences/keys",
            get(preferences::get_keys)
                .put(preferences::put_keys)
                .delete(preferences::reset_keys),
        )
        .route("/jobs", get(uploads::list_jobs))
        .route("/jobs/{id}", get(uploads::job))
        .route("/jobs/{id}/cancel", post(uploads::cancel_job))
        .route("/jobs/{id}/retry", post(uploads::retry_job))
        // issue 26 item 3 (engineer I): disagreement queue, adjudication, κ, double labelling
        .route("/disagreements", get(disagreements::queue))
        .route("/agreement", get(disagreements::agreement))
        .route(
            "/settings/double-labelling",
            get(disagreements::get_settings).put(disagreements::put_settings),
        )
        .route("/clips/{id}/double-label", get(disagreements::status))
        .route(
            "/clips/{id}/adjudications",
            get(disagreements::list_adjudications),
        )
        .route("/clips/{id}/adjudication", post(disagreements::adjudicate))
        .fallback(api_not_found);
    Router::new()
        .nest("/api", api)
        .fallback(frontend)
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            auth::authenticate,
        ))
        .layer(DefaultBodyLimit::max(extract::MAX_JSON_BYTES))
        .layer(CompressionLayer::new())
        .layer(TimeoutLayer::with_status_code(
            StatusCode::SERVICE_UNAVAILABLE,
            Duration::from_secs(timeout_secs),
        ))
        // Added after the layers above, so it has none of them (axum layers the routes present
        // when `layer` is called): no JSON body limit and no request timeout, because a video
        // of up to the upload cap streams for minutes (its cap is checked as bytes arrive);
        // it gets its own authentication, and everything below.
        .route(
            "/api/uploads",
            post(uploads::upload)
                .layer(DefaultBodyLimit::disable())
                .layer(axum::middleware::from_fn_with_state(
                    state.clone(),
                    auth::authenticate,
                )),
        )
        .layer(axum::middleware::map_response(move |r: Response| {
            json_errors(timeout_secs, r)
        }))
        .layer(axum::middleware::from_fn(refuse_long_uris))
        .layer(
            TraceLayer::new_for_http()
                // Internal errors are logged with their cause where they happen; a 503 Busy is
                // the queue doing its job. Neither needs a second, louder line.
                .on_failure(DefaultOnFailure::new().level(tracing::Level::DEBUG))
                .make_span_with(|request: &Request<_>| {
                let id = request
                    .headers()
                    .get("x-request-id")
                    .and_then(|v| v.to_str().ok())
                    .unwrap_or("-");
                tracing::info_span!("request", id, method = %request.method(), path = %request.uri().path())
            }),
        )
        // Headers on every answer: the CSP, no framing, no MIME sniffing, no referrer; and an
        // answer that says nothing of caching (every API answer but frames, which set their
        // own) is not stored, so labels and exports do not linger in a shared cache.
        .layer(SetResponseHeaderLayer::overriding(
            header::CONTENT_SECURITY_POLICY,
            HeaderValue::from_static(CONTENT_SECURITY_POLICY),
        ))
        .layer(SetResponseHeaderLayer::overriding(
            header::X_FRAME_OPTIONS,
            HeaderValue::from_static("DENY"),
        ))
        .layer(SetResponseHeaderLayer::overriding(
            header::X_CONTENT_TYPE_OPTIONS,
            HeaderValue::from_static("nosniff"),
        ))
        .layer(SetResponseHeaderLayer::overriding(
            header::REFERRER_POLICY,
            HeaderValue::from_static("no-referrer"),
        ))
        .layer(SetResponseHeaderLayer::if_not_present(
            header::CACHE_CONTROL,
            HeaderValue::from_static("no-store"),
        ))
        .layer(PropagateRequestIdLayer::new(request_id.clone()))
        .layer(SetRequestIdLayer::new(request_id, MakeRequestUuid))
        .with_state(state)
}
