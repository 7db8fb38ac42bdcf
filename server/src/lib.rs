//! # causeway (the server crate and the `causeway` binary)
//!
//! Everything a user runs: the command line (`cli`), and — as later issues land — the SQLite
//! store, the ONNX Runtime intervention engine and the HTTP API. It depends on
//! `causeway-core` for the vocabulary and on `causeway-sim` for the embedded default data
//! set; nothing depends on it.

pub mod baselines;
pub mod cli;
pub mod db;
pub mod engine;
pub mod evaluation;
pub mod paths;
