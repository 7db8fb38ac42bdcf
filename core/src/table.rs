//! The evaluation table: every method × scenario on one split of one data set. Plain data, in
//! core so that `causeway evaluate --json`, the `/api/metrics` route and the browser's overview
//! screen are one struct, encoded by the server and decoded by the frontend.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::dataset::{Scenario, Split, Tracking};
use crate::inference::Operator;
use crate::metrics::Metrics;
use crate::tracking_metrics::{TrackingOptions, TrackingSummary};

/// One method's row of metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodRow {
    /// e.g. `causeway-synth-v2 conv-mask`, `attention (causeway-synth-v2-attention)`, `random`.
    pub method: String,
    pub kind: MethodKind,
    /// A baseline that reads the simulator's exact bird's-eye state, which a real system would
    /// have to estimate: an upper bound for a perception stack, not a peer.
    #[serde(default)]
    pub oracle_state: bool,
    pub model_sha256: Option<String>,
    pub operator: Option<Operator>,
    /// When the method flags (names) an object, in words: the one flag rule of
    /// docs/metrics.md applied to this method (e.g. its fitted threshold). Empty in old tables.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub flag_rule: String,
    /// The threshold fitted on the train split behind `flag_rule` (a rule baseline's top
    /// score, or the ego-motion rule's frame difference), when there is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fitted_threshold: Option<f64>,
    /// What a learned method was trained with, in words (issue 28): "simulator-supervised
    /// (counterfactual records)", "weakly supervised (go/stop only)", …; "rule (no trained model)"
    /// for a rule baseline. "supervision not recorded" in tables written before it was.
    #[serde(default)]
    pub supervision: crate::supervision::Supervision,
    /// Every scenario's metrics; each carries its clip-bootstrap `ci95` intervals and `clips`.
    pub scenarios: BTreeMap<Scenario, Metrics>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MethodKind {
    Intervention,
    Attention,
    Baseline,
}

/// The whole evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table {
    pub dataset: String,
    pub split: Split,
    pub window_len: u32,
    pub threshold: f32,
    /// Scenarios with clips in the split, in [`Scenario::ALL`] order.
    pub scenarios: Vec<Scenario>,
    /// Clips per scenario.
    pub clips: BTreeMap<Scenario, usize>,
    pub methods: Vec<MethodRow>,
    /// A tracker's data set: how its tracks were made and how well they follow the labels'
    /// own tracks. `None` when the tracks are the ground truth.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tracking: Option<TrackingSection>,
    /// Why some methods are not in `methods` (e.g. the oracle-state baselines on footage,
    /// which has no simulator state to read); said under the table.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

/// The tracker's tracks against the ground truth's (`causeway track`'s output).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackingSection {
    /// How the tracks were made (the manifest's `tracking`).
    pub provenance: Tracking,
    /// What counted (which ground-truth boxes are ignored, as distractors).
    pub options: TrackingOptions,
    /// HOTA, MOTA, IDF1 and their parts per scenario, over the split's clips.
    pub scenarios: BTreeMap<Scenario, TrackingSummary>,
    /// The same over every clip of the split.
    pub all: TrackingSummary,
}
