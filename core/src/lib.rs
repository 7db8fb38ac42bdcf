//! # causeway-core
//!
//! The vocabulary every other part of Causeway speaks: identifiers, the on-disk dataset
//! contract (`dataset.json` + `clips/<id>/clip.json` + frames), its reader, writer and
//! validator, the inference result types and the evaluation metrics.
//!
//! Why it is shaped so: the simulator writes this contract, the Python trainer reads it, the
//! server imports it and the wasm frontend displays it. So this crate depends on no other
//! Causeway crate and on nothing that cannot compile to `wasm32-unknown-unknown`. File I/O
//! lives in [`io`], which the frontend simply does not call.

pub mod api;
pub mod dataset;
pub mod decision;
pub mod ids;
pub mod inference;
pub mod io;
pub mod metrics;
pub mod table;
pub mod tracking_metrics;
pub mod validate;

pub use dataset::*;
pub use ids::{ClipId, IdError, TrackId};
pub use inference::{Operator, RemovalSet, TrackScore, WindowRef, WindowResult};
pub use tracking_metrics::{
    TrackingOptions, TrackingSummary, TrackingTally, evaluate_clip, evaluate_clip_with,
};
