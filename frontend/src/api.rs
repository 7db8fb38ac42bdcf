//! Talking to `causeway serve`: JSON in and out, every body a `causeway_core::api` type.
//!
//! Why it is shaped so: one function per HTTP shape ([`get`], [`send`]) so that the CSRF
//! header, the busy-server retry (503 + `Retry-After`) and the translation of failures into
//! sentences happen in exactly one place. A failure is never blank: [`ApiError`] always has a
//! message a person can act on, and keeps the conflicting label of a 409.

use std::cell::RefCell;
use std::fmt;

use causeway_core::api::{ErrorBody, ReviewLabel};
use gloo_net::http::{Request, Response};
use serde::Serialize;
use serde::de::DeserializeOwned;

thread_local! {
    static CSRF: RefCell<String> = const { RefCell::new(String::new()) };
}

/// Remembers the session's CSRF token (from `GET /api/session`) for state-changing requests.
pub fn set_csrf_token(token: &str) {
    CSRF.with(|c| *c.borrow_mut() = token.to_owned());
}

#[derive(Debug, Clone, PartialEq)]
pub struct ApiError {
    /// HTTP status; 0 when the server could not be reached.
    pub status: u16,
    pub code: String,
    pub message: String,
    /// The label as it is now, on a version conflict.
    pub current: Option<ReviewLabel>,
}

impl ApiError {
    fn network(e: impl fmt::Display) -> Self {
        ApiError {
            status: 0,
            code: "network".into(),
            message: format!(
                "Could not reach the Causeway server ({e}). Is `causeway serve` still running?"
            ),
            current: None,
        }
    }
    pub fn is_conflict(&self) -> bool {
        self.status == 409
    }
}

impl fmt::Display for ApiError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

async fn decode<T: DeserializeOwned>(resp: Response) -> Result<T, ApiError> {
    let status = resp.status();
    let text = resp.text().await.map_err(ApiError::network)?;
    if (200..300).contains(&status) {
        return serde_json::from_str(&text).map_err(|e| ApiError {
            status,
            code: "decode".into(),
            message: format!("The server's answer did not have the expected shape ({e}); is the server the same version as this page?"),
            current: None,
        });
    }
    Err(match serde_json::from_str::<ErrorBody>(&text) {
        Ok(body) => ApiError {
            status,
            code: body.error.code,
            message: body.error.message,
            current: body.current,
        },
        Err(_) => ApiError {
            status,
            code: "http".into(),
            message: format!(
                "The server answered {status} {} without an explanation.",
                resp.status_text()
            ),
            current: None,
        },
    })
}

async fn sleep_ms(ms: i32) {
    let promise = js_sys::Promise::new(&mut |resolve, _| {
        let _ = web_sys::window()
            .map(|w| w.set_timeout_with_callback_and_timeout_and_arguments_0(&resolve, ms));
    });
    let _ = wasm_bindgen_futures::JsFuture::from(promise).await;
}

/// How long a 503 asks us to wait, in milliseconds (1 s when it does not say).
fn retry_after(resp: &Response) -> Option<i32> {
    (resp.status() == 503).then(|| {
        resp.headers()
            .get("retry-after")
            .and_then(|v| v.trim().parse::<i32>().ok())
            .unwrap_or(1)
            .clamp(1, 10)
            * 1000
    })
}

/// `GET url` → `T`.
pub async fn get<T: DeserializeOwned>(url: &str) -> Result<T, ApiError> {
    let resp = Request::get(url).send().await.map_err(ApiError::network)?;
    decode(resp).await
}

// --- Engineer G (issue 26 item 1): a binary download, the presenter's narrated export ------

/// `GET url` → its body's bytes (a GIF, an MP4); a failure is worded as [`get`]'s, from the
/// server's JSON error.
pub async fn get_bytes(url: &str) -> Result<Vec<u8>, ApiError> {
    let resp = Request::get(url).send().await.map_err(ApiError::network)?;
    if (200..300).contains(&resp.status()) {
        return resp.binary().await.map_err(ApiError::network);
    }
    let status = resp.status();
    Err(decode::<serde_json::Value>(resp)
        .await
        .err()
        .unwrap_or_else(|| ApiError {
            status,
            code: "http".into(),
            message: format!("The server answered {status}."),
            current: None,
        }))
}

#[derive(Debug, Clone, Copy)]
pub enum Method {
    Post,
    Put,
    /// `DELETE` (a reset: the key map's, issue 26).
    Delete,
}

/// A state-changing request with a JSON body, the CSRF header, and up to three retries when
/// the server says it is busy.
pub async fn send<B: Serialize, T: DeserializeOwned>(
    method: Method,
    url: &str,
    body: &B,
) -> Result<T, ApiError> {
    let token = CSRF.with(|c| c.borrow().clone());
    let mut attempt = 0;
    loop {
        let builder = match method {
            Method::Post => Request::post(url),
            Method::Put => Request::put(url),
            Method::Delete => Request::delete(url),
        };
        let request = builder
            .header("X-CSRF-Token", &token)
            .json(body)
            .map_err(ApiError::network)?;
        let resp = request.send().await.map_err(ApiError::network)?;
        match retry_after(&resp) {
            Some(wait) if attempt < 3 => {
                attempt += 1;
                sleep_ms(wait).await;
            }
            _ => return decode(resp).await,
        }
    }
}

/// Percent-encodes one query value.
pub fn q(value: &str) -> String {
    crate::route::encode_query(&[("x".into(), value.into())])
        .trim_start_matches("x=")
        .to_owned()
}
