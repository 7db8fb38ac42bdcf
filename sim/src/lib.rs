//! # causeway-sim
//!
//! A deterministic driving-scenario simulator that writes dash-cam clips with exact
//! counterfactual ground truth, in the `causeway_core` dataset layout.
//!
//! Why it is shaped so:
//! - **Labels come from the planner, not from the scenario script.** Non-ego agents follow
//!   scripted trajectories ([`agents`]), independent of each other and of the ego; the ego is
//!   a reactive IDM planner ([`ego`]) whose per-step state *is* the go/stop label. Removing an
//!   agent and re-simulating ([`counterfactual`]) therefore answers "would the driver have
//!   stopped without it?" exactly, and the risk set is read off those answers.
//! - **Scenarios only propose.** Each builder ([`scenario`]) draws a world with a meant
//!   cause and distractors; [`clip`] simulates it and redraws (deterministically) when the
//!   outcome disagrees with the intent, so no clip is mislabelled.
//! - **One scene, two consumers.** A frame is laid out once as projected shapes in drawing
//!   order ([`render`]); the rasteriser and the occlusion grid ([`occlusion`]) both read it,
//!   so boxes and visibility agree with the pixels.
//! - **Determinism.** Every clip has its own ChaCha stream seeded from (seed, clip index);
//!   nothing depends on time, thread scheduling or hash order, so the same seed and config
//!   give byte-identical output while clips are generated in parallel.
//!
//! Entry points: [`SimConfig`] (TOML, [`DEFAULT_CONFIG_TOML`]) and [`generate`].

pub mod agents;
pub mod appearance;
pub mod camera;
pub mod clip;
pub mod config;
pub mod counterfactual;
pub mod dataset;
pub mod detections;
pub mod ego;
pub mod occlusion;
pub mod preview;
pub mod render;
pub mod scenario;
pub mod world;

pub use config::{DEFAULT_CONFIG_TOML, Generation, SimConfig};
pub use dataset::{BenchReport, GenerateOptions, Summary, bench, generate};
