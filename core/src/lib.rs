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

pub mod agreement; // issue 26 item 3: Cohen's kappa, disagreement queue bodies
pub mod api;
pub mod dataset;
pub mod decision;
// Issue 26 items 4–5 (engineer J): flip frames and the remappable key map.
pub mod flips;
pub mod ids;
pub mod inference;
pub mod io;
pub mod keymap;
pub mod metrics;
// Issue 26 item 1 (engineer G): the presenter's words, shared with the narrated export.
pub mod narration;
/// Two models on the same clips: fixed / broken / still wrong, McNemar (issue 26, H).
pub mod paired;
/// A model's supervision, named for what it is (issue 28 item 1, engineer S).
pub mod supervision;
pub mod table;
pub mod tracking_metrics;
pub mod validate;

pub use dataset::*;
pub use ids::{ClipId, IdError, TrackId};
pub use inference::{Operator, RemovalSet, TrackScore, WindowRef, WindowResult};
pub use tracking_metrics::{
    TrackingOptions, TrackingSummary, TrackingTally, evaluate_clip, evaluate_clip_with,
};
