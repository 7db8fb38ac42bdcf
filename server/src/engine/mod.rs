//! The intervention engine: ONNX Runtime (via `ort`, library loaded at run time) running the
//! driving model of `docs/model-contract.md` on dataset clips, with objects removed by one of
//! three operators (`core::Operator`), to answer *who made the driver stop?*.
//!
//! Shape, from the bottom up:
//! * [`runtime`] finds and loads the ONNX Runtime library, refusing a bad one with a reason;
//! * [`card`] + [`contract`] + [`model`] load a model and check it against its card and the
//!   contract, so a wrong file fails at load time, not mid-run;
//! * [`preprocess`] turns a clip into normalised input buffers once; [`inputs`] applies an
//!   operator to them;
//! * [`Engine`] runs windows, what-if queries and whole-clip timelines ([`timeline`] reuses
//!   per-frame encoder results across overlapping windows);
//! * [`worker`] puts an engine on its own thread behind a bounded queue for async callers;
//! * [`detector`] runs an object detector (Ultralytics or end-to-end ONNX export) on frames, for
//!   the tracker: `docs/detector-contract.md`.
//!
//! The engine knows nothing of the database: it takes clips and returns `core` result types;
//! the `infer` command stores them.

pub mod card;
pub mod contract;
pub mod detector;
#[allow(clippy::module_inception)]
mod engine;
pub mod error;
mod inputs;
pub mod model;
pub mod preprocess;
pub mod resample;
pub mod runtime;
mod timeline;
pub mod worker;

pub use card::ModelCard;
pub use detector::{Detector, DetectorConfig, DetectorError, DetectorInfo};
pub use engine::{
    Batching, ENGINE_VERSION, Engine, EngineOptions, EngineStats, WindowPasses, attended, p_go_of,
    plan_removals,
};
pub use error::EngineError;
pub use model::{Model, SessionOptions};
pub use preprocess::PreparedClip;
pub use runtime::Runtime;
pub use worker::{LoadedModel, Request, Response, Worker, WorkerHandle};
