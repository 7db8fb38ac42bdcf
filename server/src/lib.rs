//! # causeway (the server crate and the `causeway` binary)
//!
//! Everything a user runs: the command line (`cli`), the SQLite store (`db`), the ONNX Runtime
//! intervention engine (`engine`), the async service layer both doors share (`service`) and
//! the HTTP API (`api`). It depends on
//! `causeway-core` for the vocabulary and on `causeway-sim` for the embedded default data
//! set; nothing depends on it.

pub mod api;
pub mod baselines;
pub mod cli;
pub mod db;
pub mod engine;
pub mod evaluation;
pub mod export;
pub mod ingest;
// Issue 26 item 1 (engineer G): the narrated GIF/MP4 export of a clip.
pub mod narrate;
pub mod paths;
pub mod service;
pub mod track;
