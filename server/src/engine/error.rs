//! The engine's one error type. Every variant names the file or the thing it is about and the
//! reason, because most of these reach a user who pointed the command at the wrong file.

use std::path::PathBuf;

use causeway_core::{ClipId, Operator};

#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// The ONNX Runtime shared library could not be found or loaded.
    #[error("ONNX Runtime library {path}: {reason}")]
    Runtime { path: PathBuf, reason: String },

    /// A model card is unreadable or inconsistent with itself.
    #[error("model card {path}: {reason}")]
    Card { path: PathBuf, reason: String },

    /// A graph file is unreadable, not ONNX, or does not match the ONNX contract
    /// (`docs/model-contract.md`).
    #[error("model {path}: {reason}")]
    Model { path: PathBuf, reason: String },

    /// The operator needs a graph this model does not ship (e.g. `feature` needs the split pair).
    #[error("model {model}: operator {operator} {reason}", operator = .operator.as_str())]
    Unsupported {
        model: String,
        operator: Operator,
        reason: String,
    },

    /// A frame image could not be read or decoded.
    #[error("clip {clip}, frame {frame} ({path}): {reason}")]
    Frame {
        clip: ClipId,
        frame: u32,
        path: PathBuf,
        reason: String,
    },

    /// The clip or window asked for does not fit the model or the clip.
    #[error("clip {clip}: {reason}")]
    Input { clip: ClipId, reason: String },

    /// ONNX Runtime failed while running a graph that had loaded fine.
    #[error("model {model}: running the {graph} graph failed: {reason}")]
    Run {
        model: String,
        graph: &'static str,
        reason: String,
    },

    /// The worker thread is gone (it panicked or was shut down).
    #[error("inference worker: {0}")]
    Worker(String),
}

pub type Result<T, E = EngineError> = std::result::Result<T, E>;
