//! The JSON API's bodies: what `causeway serve` encodes and the browser decodes, defined once.
//!
//! Why here: the frontend depends only on `causeway-core`, so every type both sides speak lives
//! in this crate (no copies that drift). These are plain serde structs — no I/O, wasm-safe.
//! The server derives its OpenAPI document from the routes, which name these types.
//!
//! Identity: a clip is addressed by [`ClipKey`], an opaque integer the store assigns (stable
//! for as long as its data set is not re-imported with `--replace`).

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::dataset::{Behaviour, Category, Cause, Counterfactual, FrameRange, Scenario, Split};
use crate::ids::{ClipId, TrackId};
use crate::inference::{Operator, TrackScore, WindowRef};
use crate::table::Table;

/// The opaque id of an imported clip, used by every `/api/clips/{id}` route.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema), schema(value_type = i64))]
#[serde(transparent)]
pub struct ClipKey(pub i64);

impl ClipKey {
    /// Parses a path segment: a positive decimal integer.
    pub fn parse(s: &str) -> Option<Self> {
        if s.is_empty() || s.len() > 18 || !s.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        s.parse::<i64>().ok().filter(|k| *k > 0).map(ClipKey)
    }
}

impl fmt::Display for ClipKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

// ---------------------------------------------------------------------------------------------
// Errors

/// Every error response: `{"error": {"code", "message"}}`, plus the current label on a 409.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ErrorBody {
    pub error: ErrorDetail,
    /// A version conflict (409) carries the label as it is now, so the client can show it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current: Option<ReviewLabel>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ErrorDetail {
    /// Stable, machine-readable: `not_found`, `bad_request`, `unauthorized`, `forbidden`,
    /// `csrf`, `version_conflict`, `busy`, `payload_too_large`, `rate_limited`, `internal`, …
    pub code: String,
    /// What happened and what to do, for a person.
    pub message: String,
}

// ---------------------------------------------------------------------------------------------
// Accounts

/// What a user may do. Ordered: each role can do everything the ones before it can.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Read everything, presenter mode.
    Viewer,
    /// + labels and what-if interventions.
    Reviewer,
    /// + users.
    Admin,
}

impl Role {
    pub const ALL: [Role; 3] = [Role::Viewer, Role::Reviewer, Role::Admin];

    pub fn as_str(self) -> &'static str {
        match self {
            Role::Viewer => "viewer",
            Role::Reviewer => "reviewer",
            Role::Admin => "admin",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|r| r.as_str() == s)
    }

    pub fn can_review(self) -> bool {
        self >= Role::Reviewer
    }
}

impl fmt::Display for Role {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Role {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::parse(s).ok_or_else(|| format!("unknown role {s:?} (one of viewer, reviewer, admin)"))
    }
}

/// `GET /api/session`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct SessionInfo {
    /// `None` when nobody is logged in (then only `POST /api/login` is open).
    pub user: Option<String>,
    pub role: Option<Role>,
    /// Single-user local mode: loopback bind and no accounts; the user is `local`.
    pub local_mode: bool,
    /// Send back in `X-CSRF-Token` on every state-changing request.
    pub csrf_token: String,
}

/// `POST /api/login`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct LoginRequest {
    pub username: String,
    pub password: String,
}

/// `GET /api/users` (admin).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct UserInfo {
    pub name: String,
    pub role: Role,
    pub created_at: String,
}

// ---------------------------------------------------------------------------------------------
// Catalogue

/// `GET /api/datasets`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct DatasetInfo {
    pub name: String,
    pub clips: u64,
    /// Clips per split.
    #[cfg_attr(feature = "openapi", schema(schema_with = openapi_pairs::split_counts))]
    pub splits: Vec<(Split, u64)>,
    /// The generator that wrote it (`causeway-sim 0.1.0 …`), when the manifest says.
    pub generator: Option<String>,
    pub imported_at: String,
    /// How its tracks were made, when a tracker made them (`causeway track`); `None` = the
    /// data set's own (ground-truth) tracks.
    #[serde(default)]
    #[cfg_attr(feature = "openapi", schema(value_type = Option<Object>))]
    pub tracking: Option<crate::dataset::Tracking>,
    /// Where the frames came from, when the data set is footage (`causeway ingest`).
    #[serde(default)]
    #[cfg_attr(feature = "openapi", schema(value_type = Option<Object>))]
    pub source: Option<crate::dataset::FootageSource>,
    /// Clips with ground truth (the data set's or a reviewer's): labelling progress.
    #[serde(default)]
    pub labelled_clips: u64,
}

/// `GET /api/models`: a model whose results the store holds or the server runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ModelInfo {
    pub name: String,
    pub sha256: String,
    pub variant: String,
    /// Loaded by this server: what-if and timeline requests can be computed.
    pub served: bool,
    /// A newer graph with the same name is served: these results are of a superseded model.
    pub stale: bool,
    /// Attention variant (its scores are attention weights, not interventions).
    pub attention: bool,
    /// Operators with stored results.
    pub operators: Vec<Operator>,
    /// One line from the card: input size, window, what it was trained on.
    pub summary: String,
    /// What its training labels were, in words ("simulator-supervised (counterfactual
    /// records)", "weakly supervised (go/stop only)", "reviewer-supervised (N reviewed clips)",
    /// or "supervision not recorded"): [`crate::supervision::Supervision`] (issue 28).
    #[serde(default)]
    #[cfg_attr(feature = "openapi", schema(value_type = String))]
    pub supervision: crate::supervision::Supervision,
}

// ---------------------------------------------------------------------------------------------
// Clip list

/// A clip's outcome under the selected model × operator at its judged window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The abstaining rule names a ground-truth risk object, or (no object to find) names none.
    Correct,
    /// It names an object that is not a ground-truth risk object.
    Wrong,
    /// It gives no answer where there is an object to find.
    Abstained,
}

impl Verdict {
    pub const ALL: [Verdict; 3] = [Verdict::Correct, Verdict::Wrong, Verdict::Abstained];
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Correct => "correct",
            Verdict::Wrong => "wrong",
            Verdict::Abstained => "abstained",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|v| v.as_str() == s)
    }
}

/// Triage buckets of the clip list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Bucket {
    /// The model blames an object that is not a ground-truth risk object.
    WrongObject,
    /// The top two risk scores are within 0.1 of each other.
    LowMargin,
    /// There is a ground-truth risk object, but no single removal lets the model go.
    NoObjectExplains,
    /// No object is to blame (go / no-object stop), but the model blames one.
    FalseAlarm,
    /// A reviewer's label differs from the data set's ground truth.
    DisagreesWithReview,
}

impl Bucket {
    pub const ALL: [Bucket; 5] = [
        Bucket::WrongObject,
        Bucket::LowMargin,
        Bucket::NoObjectExplains,
        Bucket::FalseAlarm,
        Bucket::DisagreesWithReview,
    ];
    pub fn as_str(self) -> &'static str {
        match self {
            Bucket::WrongObject => "wrong_object",
            Bucket::LowMargin => "low_margin",
            Bucket::NoObjectExplains => "no_object_explains",
            Bucket::FalseAlarm => "false_alarm",
            Bucket::DisagreesWithReview => "disagrees_with_review",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|b| b.as_str() == s)
    }
    /// The bucket in words, for a sidebar.
    pub fn describe(self) -> &'static str {
        match self {
            Bucket::WrongObject => "blames the wrong object",
            Bucket::LowMargin => "two objects nearly tie",
            Bucket::NoObjectExplains => "no single removal explains the stop",
            Bucket::FalseAlarm => "blames an object where none is to blame",
            Bucket::DisagreesWithReview => "reviewer disagrees with the data set",
        }
    }
}

/// The margin below which a clip is in [`Bucket::LowMargin`].
pub const LOW_MARGIN: f32 = 0.1;

/// One row of `GET /api/clips`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ClipListItem {
    pub id: ClipKey,
    pub dataset: String,
    pub clip: ClipId,
    pub scenario: Scenario,
    pub split: Split,
    /// The effective cause (the reviewer's where there is a label); `None` while the clip has
    /// no ground truth at all (footage nobody has labelled yet).
    pub cause: Option<Cause>,
    /// The clip has ground truth: the data set's own, or a reviewer's label. Clips without it
    /// get no verdict and count in no metric; they wait in the "needs a label" queue.
    pub labelled: bool,
    /// `None` when the selected model × operator has no results for the clip yet.
    pub verdict: Option<Verdict>,
    /// Top-two risk score gap at the judged window.
    pub margin: Option<f32>,
    pub factual_p_go: Option<f32>,
    /// The abstaining rule's answer at the judged window.
    pub predicted: Option<TrackId>,
    /// The effective ground truth (the reviewer's label where there is one).
    pub risk_objects: Vec<TrackId>,
    pub reviewed: bool,
    pub buckets: Vec<Bucket>,
    /// URL of a frame to show in a grid.
    pub thumbnail: String,
}

// --- Clip names (issue 25: the explorer's URLs name a clip by data set and name) ---------------

/// `GET /api/datasets/{dataset}/clips/{name}`: which store key a clip's name stands for, so a
/// bookmark of `/clips/{dataset}/{name}` outlives the store's integer keys.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ClipRef {
    pub id: ClipKey,
    pub dataset: String,
    pub clip: ClipId,
}

/// How many clips of the filtered set (before paging) have each value.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Facets {
    #[cfg_attr(feature = "openapi", schema(schema_with = openapi_pairs::value_counts))]
    pub scenario: Vec<(String, u64)>,
    #[cfg_attr(feature = "openapi", schema(schema_with = openapi_pairs::value_counts))]
    pub split: Vec<(String, u64)>,
    #[cfg_attr(feature = "openapi", schema(schema_with = openapi_pairs::value_counts))]
    pub cause: Vec<(String, u64)>,
    #[cfg_attr(feature = "openapi", schema(schema_with = openapi_pairs::value_counts))]
    pub verdict: Vec<(String, u64)>,
    #[cfg_attr(feature = "openapi", schema(schema_with = openapi_pairs::value_counts))]
    pub reviewed: Vec<(String, u64)>,
    #[cfg_attr(feature = "openapi", schema(schema_with = openapi_pairs::value_counts))]
    pub bucket: Vec<(String, u64)>,
    /// `labelled` / `needs_label` counts.
    #[serde(default)]
    #[cfg_attr(feature = "openapi", schema(schema_with = openapi_pairs::value_counts))]
    pub labelled: Vec<(String, u64)>,
}

/// `GET /api/clips`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ClipList {
    pub items: Vec<ClipListItem>,
    /// Clips matching the filter, before `limit` / `offset`.
    pub total: u64,
    pub facets: Facets,
    /// The model × operator the verdicts are of.
    pub model: Option<ModelRef>,
    pub operator: Operator,
}

/// A model named by its graph.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ModelRef {
    pub name: String,
    pub sha256: String,
}

// ---------------------------------------------------------------------------------------------
// One clip

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct FrameInfo {
    pub index: u32,
    pub timestamp_s: f64,
    /// `/api/clips/{id}/frames/{index}`.
    pub url: String,
    /// The data set's go/stop for the frame; `None` on a clip without ground truth.
    pub behaviour: Option<Behaviour>,
    /// The ego's measured speed; `None` where nothing measured it (footage).
    pub ego_speed_mps: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct TrackInfo {
    pub id: TrackId,
    pub category: Category,
    /// One per frame where the track is visible: `[x1, y1, x2, y2]` in image pixels.
    pub boxes: Vec<crate::dataset::TrackBox>,
}

/// The data set's own ground truth (never edited; reviewers' labels are separate).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct GroundTruth {
    pub risk_objects: Vec<TrackId>,
    /// `None`: the data set has no labels for this clip (footage); only a reviewer's label
    /// can give it ground truth.
    pub cause: Option<Cause>,
    /// Simulated clips: what the ego would have done without each track (or group).
    pub counterfactuals: Vec<Counterfactual>,
    /// The labels' own tracks, when a tracker made the clip's `tracks`: then `risk_objects`
    /// and `counterfactuals` name these, not the shown tracks (their ids are another space).
    #[serde(default)]
    pub tracks: Option<Vec<TrackInfo>>,
    /// The shown tracks that stand for the risk objects at the judged frame: `risk_objects`
    /// itself when the shown tracks are the labelled ones, else the tracker's track that best
    /// covers each risk box there (IoU ≥ 0.5; none when no track covers it).
    #[serde(default)]
    pub risk_tracks: Vec<TrackId>,
}

/// One window's intervention result, as the model produced it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct WindowScores {
    pub window: WindowRef,
    pub factual_p_go: f32,
    /// P(go | track removed) for every track of the window's last frame, by track id (the
    /// pixel-attention baseline: for the tracks its causality test examined). For the
    /// attention selector: the attention weight of each object.
    pub scores: Vec<TrackScore>,
    /// The paper's rule: arg max over `scores`.
    pub risk_object: Option<TrackId>,
    /// The abstaining rule: `risk_object`, unless the factual pass already says go or no
    /// single removal reaches go.
    pub abstaining_risk_object: Option<TrackId>,
}

/// Where a set of numbers came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Provenance {
    pub model: ModelRef,
    pub operator: Operator,
    pub engine_version: String,
    /// When the earliest of these numbers was computed (ISO-8601 UTC).
    pub computed_at: String,
}

/// The results of one model × operator on a clip's windows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ClipResults {
    pub provenance: Provenance,
    /// A newer graph of the same model name is served: these numbers are of a superseded one.
    pub stale: bool,
    pub attention: bool,
    pub threshold: f32,
    pub windows: Vec<WindowScores>,
    /// The clip's verdict under these results, by the clip list's rule (engineer E, issue 25).
    #[serde(default)]
    pub judgement: ClipJudgement,
}

/// How a clip is judged (issue 25): the frame whose window the verdict reads, the verdict and
/// the margin there — the same values as the clip list's, so the clip view can say why a
/// clip counts as wrong. Frames are 0-based indices, as everywhere in the API.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ClipJudgement {
    /// The frame whose window the verdict judges.
    pub frame: u32,
    /// The frame the labelled window alone points at (`decision::judged_frame`); differs from
    /// `frame` when the labelled cause is not visible there and the evaluation table's sample
    /// rule moved the verdict to the nearest window where it is.
    pub labelled_frame: u32,
    /// `false`: nobody said why the driver stopped (no data-set label, no review): no verdict.
    pub labelled: bool,
    /// `None` on an unlabelled clip, or where no scored window is a ground-truth sample (the
    /// labelled cause is never visible in a stop window: the table skips the clip too).
    pub verdict: Option<Verdict>,
    pub margin: Option<f32>,
    /// The abstaining rule's answer in the judged window.
    pub predicted: Option<TrackId>,
}

/// `GET /api/clips/{id}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ClipDetail {
    pub id: ClipKey,
    pub dataset: String,
    pub clip: ClipId,
    pub scenario: Scenario,
    pub split: Split,
    pub fps: f64,
    pub image_width: u32,
    pub image_height: u32,
    pub frames: Vec<FrameInfo>,
    pub tracks: Vec<TrackInfo>,
    pub labelled_window: Option<FrameRange>,
    pub ground_truth: GroundTruth,
    /// How the shown tracks were made, when a tracker made them; `None` = ground truth.
    #[serde(default)]
    #[cfg_attr(feature = "openapi", schema(value_type = Option<Object>))]
    pub tracking: Option<crate::dataset::Tracking>,
    pub label: Option<ReviewLabel>,
    /// The selected model × operator (`?model=&operator=`, default: the first served model,
    /// conv-mask); `None` when it has no results for this clip and none could be computed.
    pub results: Option<ClipResults>,
    /// Every model × operator with stored results for this clip.
    #[cfg_attr(feature = "openapi", schema(schema_with = openapi_pairs::models_and_operators))]
    pub available: Vec<(ModelRef, Operator)>,
    /// The model's window length T (frames per window).
    pub window_len: u32,
    /// Why this clip's pictures cannot be shown, in plain words, when its frame files are not
    /// on disk (for example `causeway demo` keeps only the test split's frames); `None` when
    /// they are there. The boxes, labels and stored results are still shown.
    #[serde(default)]
    pub frames_missing: Option<String>,
}

// ---------------------------------------------------------------------------------------------
// What-if and timeline

/// `POST /api/clips/{id}/interventions`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct InterventionRequest {
    /// A model's name or sha256 (prefix of ≥ 6); default: the first served model.
    #[serde(default)]
    pub model: Option<String>,
    #[serde(default)]
    pub operator: Option<Operator>,
    pub window_end: u32,
    /// Any set of tracks of the clip; empty = the factual pass.
    pub removed: Vec<TrackId>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct InterventionResponse {
    pub p_go: f32,
    pub factual_p_go: f32,
    /// Served from the store's cache, not computed now.
    pub cached: bool,
    /// Time to answer (the forward passes, when computed).
    pub elapsed_ms: f64,
    pub removed: Vec<TrackId>,
    pub window: WindowRef,
    pub model: ModelRef,
    pub operator: Operator,
}

/// `GET /api/clips/{id}/timeline`: P(go) per window over the whole clip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Timeline {
    pub model: ModelRef,
    pub operator: Operator,
    pub windows: Vec<WindowScores>,
    /// Every number came from the store (nothing was computed for this request).
    pub cached: bool,
    pub elapsed_ms: f64,
}

// ---------------------------------------------------------------------------------------------
// Labels

/// Why the driver stopped, in a reviewer's words: the data set's own [`Cause`] (one
/// vocabulary, so a reviewer's label exports as a data set's ground truth unchanged).
pub type LabelCause = Cause;

/// The editable part of a label.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct LabelState {
    /// Tracks that made the driver stop (sorted, no duplicates); empty when no object did.
    pub risk_objects: Vec<TrackId>,
    pub cause: LabelCause,
    /// The frames (inclusive) where the driver stops, as the reviewer marked them on the
    /// scrubber. `None` keeps the data set's labelled window; on a clip without ground truth
    /// (footage nobody labelled) a label whose cause is not `none` must mark one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<FrameRange>,
    pub ambiguous: bool,
    pub comment: String,
}

/// A clip's current review label.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ReviewLabel {
    #[serde(flatten)]
    pub state: LabelState,
    /// 1 for the first save; each change adds one.
    pub version: u32,
    pub reviewer: String,
    pub updated_at: String,
}

/// `PUT /api/clips/{id}/label`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct LabelUpdate {
    pub risk_objects: Vec<TrackId>,
    pub cause: LabelCause,
    /// See [`LabelState::window`].
    #[serde(default)]
    pub window: Option<FrameRange>,
    #[serde(default)]
    pub ambiguous: bool,
    #[serde(default)]
    pub comment: String,
    /// The version this edit was based on: 0 for a clip never labelled.
    pub version: u32,
}

/// The answer to a label save or undo.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct LabelSaved {
    pub version: u32,
    pub label: ReviewLabel,
}

/// `POST /api/clips/{id}/label/undo`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct UndoRequest {
    /// The current version (the one to undo).
    pub version: u32,
}

/// One row of `GET /api/clips/{id}/label/history`, oldest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct LabelChange {
    /// The version this change produced.
    pub version: u32,
    pub reviewer: String,
    pub at: String,
    /// `set` or `undo`.
    pub action: String,
    pub before: Option<LabelState>,
    pub after: LabelState,
}

// ---------------------------------------------------------------------------------------------
// Metrics and export

/// `GET /api/metrics`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct MetricsResponse {
    #[cfg_attr(feature = "openapi", schema(value_type = Object))]
    pub table: Table,
    /// Clips of the split whose ground truth was replaced by a reviewer's label.
    pub overridden_clips: u64,
    /// Reviewed clips of the split, and how many of those disagree with the data set.
    pub reviewed_clips: u64,
    pub disagreeing_clips: u64,
    pub total_clips: u64,
    /// Clips of the split without ground truth (nobody labelled them): counted in no metric.
    #[serde(default)]
    pub unlabelled_clips: u64,
}

/// One row of `GET /api/export?format=json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ExportRow {
    pub dataset: String,
    pub clip: ClipId,
    pub scenario: Scenario,
    /// The data set's ground truth, for comparison.
    pub dataset_risk_objects: Vec<TrackId>,
    /// The reviewer's label, if any.
    pub label: Option<ReviewLabel>,
}

// ---------------------------------------------------------------------------------------------
// Uploads and jobs

/// Where a background job stands. A job moves `queued` → `running` → `done` | `failed` |
/// `cancelled`; a job the server was killed under (or stopped under) is `interrupted`.
/// `failed`, `cancelled` and `interrupted` jobs can be retried (back to `queued`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum JobState {
    /// Waiting for the one worker.
    Queued,
    /// Being worked on now.
    Running,
    /// Finished: its clips are imported.
    Done,
    /// Stopped by an error ([`JobInfo::error`] says which and why); nothing was imported.
    Failed,
    /// Stopped by a user; nothing was imported.
    Cancelled,
    /// The server stopped while it ran; nothing was imported, a retry resumes it.
    Interrupted,
}

impl JobState {
    pub const ALL: [JobState; 6] = [
        JobState::Queued,
        JobState::Running,
        JobState::Done,
        JobState::Failed,
        JobState::Cancelled,
        JobState::Interrupted,
    ];

    /// The word the API and the store use.
    pub fn as_str(self) -> &'static str {
        match self {
            JobState::Queued => "queued",
            JobState::Running => "running",
            JobState::Done => "done",
            JobState::Failed => "failed",
            JobState::Cancelled => "cancelled",
            JobState::Interrupted => "interrupted",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|state| state.as_str() == s)
    }

    /// Queued or running: the job may still change (and may be cancelled).
    pub fn is_active(self) -> bool {
        matches!(self, JobState::Queued | JobState::Running)
    }

    /// A retry may queue it again.
    pub fn can_retry(self) -> bool {
        matches!(
            self,
            JobState::Failed | JobState::Cancelled | JobState::Interrupted
        )
    }
}

impl fmt::Display for JobState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// How far a job has come: `done` of `total` in `stage`. `total` may be an estimate (a
/// video's frame count before it is decoded) and is 0 when nothing is counted yet.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct JobProgress {
    /// What the job is doing: `upload`, then ingest's own stages (`probe`, `frames`, `clips`,
    /// …), then `import`; empty before it starts.
    pub stage: String,
    pub done: u64,
    pub total: u64,
    /// The latest step in words (from the ingest, or the job's own summary when it ends).
    pub message: String,
}

/// `GET /api/jobs/{id}`: one background job (today: ingesting an uploaded video).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct JobInfo {
    pub id: i64,
    /// What it does: `ingest_video` (an uploaded video ingested and imported).
    pub kind: String,
    /// The uploaded file's name, as the browser sent it.
    pub file_name: String,
    pub file_bytes: u64,
    /// What ffprobe says the upload is (size, length, frame rate), checked before it was queued.
    pub media: String,
    pub state: JobState,
    pub progress: JobProgress,
    /// Someone asked to cancel it; a running job stops at its next frame.
    pub cancel_requested: bool,
    /// Why it failed: what failed and why, for a person.
    pub error: Option<String>,
    /// The data set its clips are imported as (made from the file's name and the job id).
    pub dataset: String,
    /// Clips imported, once done.
    pub clips: Option<u64>,
    pub created_by: String,
    pub created_at: String,
    pub started_at: Option<String>,
    pub finished_at: Option<String>,
}

/// `GET /api/jobs`: the queue, newest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct JobList {
    pub jobs: Vec<JobInfo>,
    /// The largest upload the server accepts, in bytes (`causeway serve --max-upload-bytes`).
    pub max_upload_bytes: u64,
}

// ---- Two models on the same clips (issue 26, engineer H) ----

/// One clip under models A and B: each one's verdict, answer and P(go) at its judged window
/// (the clip list's, [`ClipListItem`]), and how B's verdict relates to A's
/// ([`crate::paired::PairedClass`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ClipDiff {
    pub id: ClipKey,
    pub dataset: String,
    pub clip: ClipId,
    pub scenario: Scenario,
    pub split: Split,
    pub verdict_a: Option<Verdict>,
    pub verdict_b: Option<Verdict>,
    /// `None` unless both models have a verdict (scored, with ground truth to judge by).
    pub class: Option<crate::paired::PairedClass>,
    /// B names another risk object than A (or one where A names none, or none where A does),
    /// whatever the verdicts; `false` unless both models scored the clip.
    pub changed_object: bool,
    pub predicted_a: Option<TrackId>,
    pub predicted_b: Option<TrackId>,
    /// Each model's factual P(go) at its judged window.
    pub p_go_a: Option<f32>,
    pub p_go_b: Option<f32>,
    /// |P(go) of B − P(go) of A| at the judged window; `None` unless both scored the clip.
    pub delta_p_go: Option<f32>,
}

/// One row of the paired table: the clips of a scenario (or all of them) with a verdict under
/// both models, and McNemar's test on the discordant ones.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct PairedRow {
    /// `None`: every scenario together.
    pub scenario: Option<Scenario>,
    #[serde(flatten)]
    pub counts: crate::paired::PairedCounts,
    pub mcnemar: crate::paired::McNemar,
}

/// `GET /api/compare`: models A and B on the clips of one split.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ModelComparison {
    pub a: ModelRef,
    pub b: ModelRef,
    /// The operator each model's results are read under (an attention model has only its
    /// factual pass, stored under conv-mask).
    pub operator_a: Operator,
    pub operator_b: Operator,
    pub dataset: Option<String>,
    pub split: Split,
    /// Every clip of the data set(s) and split, in the store's order.
    pub clips: Vec<ClipDiff>,
    /// One row per scenario with at least one clip, in scenario order.
    pub scenarios: Vec<PairedRow>,
    pub all: PairedRow,
}

/// `GET /api/compare/clips`: the clip list of model A (every `/api/clips` filter applies to
/// A's verdicts), each clip with its diff against model B, and the `changed` facet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ComparedClips {
    /// A's page; its facets count A's filtered clips before the `changed` choice.
    pub list: ClipList,
    /// The diff of each item of `list.items`, in the same order.
    pub diffs: Vec<ClipDiff>,
    /// `fixed`, `broken`, `still_wrong`, `changed_object`: how many of the filtered clips
    /// (before the `changed` choice) are in each; a clip may count in a class and in
    /// `changed_object`.
    #[cfg_attr(feature = "openapi", schema(schema_with = openapi_pairs::value_counts))]
    pub changed: Vec<(String, u64)>,
    pub b: ModelRef,
    pub operator_b: Operator,
}

// ---- OpenAPI schemas of the two-element arrays (issue 27, engineer A) ----

/// The OpenAPI schemas of the `(value, count)` pairs and `(model, operator)` pairs the API
/// sends as two-element JSON arrays (serde's encoding of a tuple). utoipa's own tuple schema
/// closes the array with `items: false`, which is valid OpenAPI 3.1 but which client
/// generators (openapi-python-client) refuse; `minItems = maxItems = 2` says the same.
#[cfg(feature = "openapi")]
mod openapi_pairs {
    use utoipa::openapi::RefOr;
    use utoipa::openapi::schema::{
        Array, ArrayBuilder, KnownFormat, ObjectBuilder, Schema, SchemaFormat, Type,
    };

    use super::{ModelRef, Operator, Split};

    fn pair(first: RefOr<Schema>, second: RefOr<Schema>) -> RefOr<Schema> {
        ArrayBuilder::new()
            .prefix_items([first, second])
            .min_items(Some(2))
            .max_items(Some(2))
            .build()
            .into()
    }

    fn count() -> RefOr<Schema> {
        ObjectBuilder::new()
            .schema_type(Type::Integer)
            .format(Some(SchemaFormat::KnownFormat(KnownFormat::Int64)))
            .minimum(Some(0))
            .build()
            .into()
    }

    /// A type's own schema, inlined: utoipa's `prefix_items` takes no `$ref`.
    fn inline<T: utoipa::PartialSchema>() -> RefOr<Schema> {
        T::schema()
    }

    /// `[[value, clips], …]`: how many clips have each value.
    pub fn value_counts() -> Array {
        let value = ObjectBuilder::new().schema_type(Type::String).build();
        ArrayBuilder::new()
            .items(pair(value.into(), count()))
            .description(Some(
                "`[value, clips]` pairs: how many clips have each value.",
            ))
            .build()
    }

    /// `[[split, clips], …]`.
    pub fn split_counts() -> Array {
        ArrayBuilder::new()
            .items(pair(inline::<Split>(), count()))
            .description(Some("Clips per split: `[split, clips]` pairs."))
            .build()
    }

    /// `[[model, operator], …]`.
    pub fn models_and_operators() -> Array {
        ArrayBuilder::new()
            .items(pair(inline::<ModelRef>(), inline::<Operator>()))
            .description(Some(
                "Every model × operator with stored results for this clip: `[model, operator]` pairs.",
            ))
            .build()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clip_key_is_a_positive_integer_and_nothing_else() {
        assert_eq!(ClipKey::parse("42"), Some(ClipKey(42)));
        for bad in [
            "",
            "0",
            "-1",
            "1.5",
            "..",
            "1e3",
            "99999999999999999999",
            " 1",
        ] {
            assert_eq!(ClipKey::parse(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn a_label_round_trips_with_its_state_flattened() {
        let label = ReviewLabel {
            state: LabelState {
                risk_objects: vec![TrackId(3)],
                cause: LabelCause::Object,
                window: None,
                ambiguous: false,
                comment: "the van".into(),
            },
            version: 2,
            reviewer: "ana".into(),
            updated_at: "2026-12-15T10:00:00Z".into(),
        };
        let json = serde_json::to_value(&label).expect("encode");
        assert_eq!(json["risk_objects"], serde_json::json!([3]));
        assert_eq!(json["cause"], "object");
        let back: ReviewLabel = serde_json::from_value(json).expect("decode");
        assert_eq!(back, label);
    }

    #[test]
    fn roles_are_ordered_by_what_they_may_do() {
        assert!(Role::Admin.can_review());
        assert!(Role::Reviewer.can_review());
        assert!(!Role::Viewer.can_review());
        assert_eq!("admin".parse::<Role>(), Ok(Role::Admin));
        assert!("root".parse::<Role>().is_err());
    }
}
