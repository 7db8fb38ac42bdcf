//! The service layer's one error type. Each variant is a kind of answer a caller can act on;
//! the HTTP layer maps each to a status and a stable code (`api::error`), the command line
//! prints it. `Internal` carries the cause for the log, never for the client.

use causeway_core::api::ReviewLabel;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Something named in the request does not exist (`what` says which, in words).
    #[error("{0}")]
    NotFound(String),
    /// The request is malformed; `field` names the part that is wrong.
    #[error("{field}: {message}")]
    BadRequest { field: String, message: String },
    /// A label edit based on a version that is no longer current.
    #[error("the label was changed by someone else (now version {})", .current.as_ref().map_or(0, |l| l.version))]
    Conflict { current: Option<ReviewLabel> },
    /// The engine's queue is full: try again shortly.
    #[error("the inference engine is busy; try again in a moment")]
    Busy,
    /// The caller has spent a budget (failed logins, a viewer's computation): the message
    /// says what and until when; try again after `retry_after_s` seconds.
    #[error("{message}")]
    RateLimited { message: String, retry_after_s: u64 },
    /// The request needs a model this server does not run.
    #[error("{0}")]
    Unavailable(String),
    /// The request needs a program this machine lacks (ffmpeg for the MP4 export): the
    /// message names it and how to install it.
    #[error("{0}")]
    ToolMissing(String),
    #[error(transparent)]
    Internal(#[from] anyhow::Error),
}

impl Error {
    pub fn bad(field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::BadRequest {
            field: field.into(),
            message: message.into(),
        }
    }
}

impl From<crate::engine::EngineError> for Error {
    fn from(e: crate::engine::EngineError) -> Self {
        match e {
            crate::engine::EngineError::Input { clip, reason } => {
                Error::bad("window_end", format!("clip {clip}: {reason}"))
            }
            other => Error::Internal(anyhow::Error::new(other)),
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;
