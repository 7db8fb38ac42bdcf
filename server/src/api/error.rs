//! The API's one error type and its JSON body `{"error": {"code", "message"}}`. Every handler
//! returns `Result<_, ApiError>`; service errors convert with `?`. A 500 tells the client only
//! that something went wrong and which request id to quote; its cause goes to the log.

use axum::extract::rejection::{PathRejection, QueryRejection};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use causeway_core::api::{ErrorBody, ErrorDetail, ReviewLabel};

use crate::service;

#[derive(Debug)]
pub enum ApiError {
    Service(service::Error),
    /// No session (or an expired one).
    Unauthorized,
    /// Logged in, but the role may not do this.
    Forbidden(String),
    /// A state-changing request without the session's CSRF token.
    Csrf,
    /// Too many failed logins; retry after this many seconds.
    RateLimited(u64),
    /// Wrong user name or password.
    BadLogin,
    PayloadTooLarge(String),
    UnsupportedMediaType,
    NotFound(String),
    /// The request line's target is longer than this many bytes.
    UriTooLong(usize),
    /// The request took longer than this many seconds and was stopped.
    Timeout(u64),
    /// Any other error status, from outside the handlers (axum's routing, tower-http): the
    /// status and a message a person can read.
    Status(StatusCode, String),
}

impl From<service::Error> for ApiError {
    fn from(e: service::Error) -> Self {
        ApiError::Service(e)
    }
}

impl From<anyhow::Error> for ApiError {
    fn from(e: anyhow::Error) -> Self {
        ApiError::Service(service::Error::Internal(e))
    }
}

impl From<QueryRejection> for ApiError {
    fn from(r: QueryRejection) -> Self {
        rejection("query", r.status(), r.body_text())
    }
}

impl From<PathRejection> for ApiError {
    fn from(r: PathRejection) -> Self {
        rejection("path", r.status(), r.body_text())
    }
}

/// An extractor's rejection: the client's mistake names the part of the request, a server
/// error (a route whose handler asks for what the route lacks) is internal.
fn rejection(field: &str, status: StatusCode, text: String) -> ApiError {
    if status.is_server_error() {
        ApiError::Service(service::Error::Internal(anyhow::anyhow!(
            "{field} extractor: {text}"
        )))
    } else {
        ApiError::bad(field, text)
    }
}

impl ApiError {
    pub fn bad(field: impl Into<String>, message: impl Into<String>) -> Self {
        ApiError::Service(service::Error::bad(field, message))
    }
}

fn body(status: StatusCode, code: &str, message: String, current: Option<ReviewLabel>) -> Response {
    let body = ErrorBody {
        error: ErrorDetail {
            code: code.to_owned(),
            message,
        },
        current,
    };
    (status, axum::Json(body)).into_response()
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        use service::Error as S;
        match self {
            ApiError::Service(S::NotFound(m)) | ApiError::NotFound(m) => {
                body(StatusCode::NOT_FOUND, "not_found", m, None)
            }
            ApiError::Service(S::BadRequest { field, message }) => body(
                StatusCode::BAD_REQUEST,
                "bad_request",
                format!("{field}: {message}"),
                None,
            ),
            ApiError::Service(e @ S::Conflict { .. }) => {
                let message =
                    format!("{e}; reload it, then keep theirs or save yours again on top of it");
                let S::Conflict { current } = e else {
                    unreachable!("matched above")
                };
                body(StatusCode::CONFLICT, "version_conflict", message, current)
            }
            ApiError::Service(S::Busy) => {
                let mut r = body(
                    StatusCode::SERVICE_UNAVAILABLE,
                    "busy",
                    "the inference engine is busy; try again in a moment".into(),
                    None,
                );
                r.headers_mut()
                    .insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
                r
            }
            ApiError::Service(S::RateLimited {
                message,
                retry_after_s,
            }) => {
                let mut r = body(StatusCode::TOO_MANY_REQUESTS, "rate_limited", message, None);
                if let Ok(v) = HeaderValue::from_str(&retry_after_s.to_string()) {
                    r.headers_mut().insert(header::RETRY_AFTER, v);
                }
                r
            }
            ApiError::Service(S::Unavailable(m)) => body(
                StatusCode::UNPROCESSABLE_ENTITY,
                "model_not_served",
                m,
                None,
            ),
            ApiError::Service(S::ToolMissing(m)) => {
                body(StatusCode::SERVICE_UNAVAILABLE, "tool_missing", m, None)
            }
            ApiError::Service(S::Internal(cause)) => {
                tracing::error!(error = %format!("{cause:#}"), "internal error");
                body(
                    StatusCode::INTERNAL_SERVER_ERROR,
                    "internal",
                    "something went wrong on the server; it has been logged (quote the x-request-id header)".into(),
                    None,
                )
            }
            ApiError::Unauthorized => body(
                StatusCode::UNAUTHORIZED,
                "unauthorized",
                "log in first (POST /api/login)".into(),
                None,
            ),
            ApiError::Forbidden(m) => body(StatusCode::FORBIDDEN, "forbidden", m, None),
            ApiError::Csrf => body(
                StatusCode::FORBIDDEN,
                "csrf",
                "missing or wrong X-CSRF-Token header: send the csrf_token from GET /api/session"
                    .into(),
                None,
            ),
            ApiError::RateLimited(seconds) => {
                let mut r = body(
                    StatusCode::TOO_MANY_REQUESTS,
                    "rate_limited",
                    format!("too many failed logins; try again in {seconds} s"),
                    None,
                );
                if let Ok(v) = HeaderValue::from_str(&seconds.to_string()) {
                    r.headers_mut().insert(header::RETRY_AFTER, v);
                }
                r
            }
            ApiError::BadLogin => body(
                StatusCode::UNAUTHORIZED,
                "bad_login",
                "wrong user name or password".into(),
                None,
            ),
            ApiError::PayloadTooLarge(m) => {
                body(StatusCode::PAYLOAD_TOO_LARGE, "payload_too_large", m, None)
            }
            ApiError::UnsupportedMediaType => body(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "unsupported_media_type",
                "send the body as JSON with Content-Type: application/json".into(),
                None,
            ),
            ApiError::UriTooLong(max) => body(
                StatusCode::URI_TOO_LONG,
                "uri_too_long",
                format!("the request target is longer than {max} bytes"),
                None,
            ),
            ApiError::Timeout(seconds) => body(
                StatusCode::SERVICE_UNAVAILABLE,
                "timeout",
                format!("the request took longer than {seconds} s and was stopped; try again"),
                None,
            ),
            ApiError::Status(status, message) => {
                let code = status
                    .canonical_reason()
                    .unwrap_or("error")
                    .to_ascii_lowercase()
                    .replace([' ', '-'], "_");
                body(status, &code, message, None)
            }
        }
    }
}

pub type ApiResult<T> = Result<T, ApiError>;
