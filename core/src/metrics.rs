//! Risk-object identification metrics: the paper's accuracy at IoU thresholds, RiskBench's
//! per-frame F1 and false-alarm rate, and two of our own (causal faithfulness against the
//! simulator's counterfactuals, and go/stop accuracy). Pure functions over [`Clip`]s and
//! [`WindowResult`]s, so the server's `causeway evaluate` and the browser compute the same
//! numbers. A metric with nothing to count is `None` — never NaN, never a panic.
//!
//! Definitions (every one per scenario, never pooled; `T` is the window length):
//! * **Windows** of a clip: every complete window, `end_frame = T-1 ..= frames-1`.
//! * **Ground-truth sample** (Acc): a window whose last frame lies in the clip's labelled window
//!   and has behaviour `stop`, in a clip with a non-empty ground-truth risk object set, at least
//!   one member of which has a box in that last frame (without one there is nothing to
//!   compare a box with, so the window is no sample).
//! * **Acc_θ** = correct samples / samples. The prediction is the window's `predicted` track;
//!   for the intervention model, when `predicted` is `None`, its top-scored track ([`top_scored`]:
//!   the paper's Algorithm 3 returns `argmax_k P(go | k removed)` for every stop window, with no
//!   threshold), and likewise for every other method: **one ranking rule**, a method that names
//!   nothing (abstains) is still judged by the top of its fallback scores, and its abstentions
//!   show as [`Metrics::coverage`] instead. Correct when IoU(predicted track's box in the last frame,
//!   ground-truth box) > θ; for a `multi_cause` set, when that holds for *any* member. No result,
//!   no score, or a predicted track without a box in the last frame: wrong. Reported Acc@0.5,
//!   Acc@0.75 and mAcc = mean of Acc_θ over θ ∈ {0.50, 0.55, …, 0.95}.
//! * **Flagged** track of a window ([`FlagRule`]), **one rule for every method**: the method
//!   flags its top-ranked object when that object's score passes the method's own documented
//!   test, else nothing. For the intervention model the test is the abstaining decision rule
//!   (factual P(go) ≤ threshold and the top removal's P(go | k removed) above it,
//!   [`crate::decision::abstaining_risk_object`]); for every other method it is its `predicted`
//!   track (each baseline documents when it names one; the attention selector names nothing
//!   where its model says go). At most one track per window is flagged.
//! * **Coverage**: the share of ground-truth samples where the method flagged (named) an
//!   object; [`Metrics::results`] the share that had a result at all.
//! * **F1** (RiskBench): over every (window, track present in the window) pair of the clips with
//!   a ground-truth risk set; positive = a ground-truth risk track in a ground-truth stop window
//!   (last frame labelled and `stop`). TP/FP/FN count flagged vs positive pairs over *all*
//!   windows of those clips, so a flag before the driver reacts is a false positive.
//! * **FA**: over windows with at least one track of clips whose risk set is empty (`go`,
//!   `stop_no_object`): the share where any track is flagged.
//! * **Faithfulness**: over every (stop window, track) pair (last frame labelled and `stop`; the
//!   track present in the window and with a single-track counterfactual record), the share where
//!   the method's answer to "would the ego go without k?" agrees with the record
//!   (`ego_still_stops == false`). The model answers P(go | k removed) > threshold — the factual
//!   P(go) does not enter, since the record is about the world without k; a baseline answers
//!   "k is my predicted track".
//! * **Go/stop accuracy**: over windows with a factual P(go), the share where
//!   `P(go) > threshold` matches the last frame's behaviour being `go`.
//! * **Causal contrast** (methods with a factual P(go) and removal scores: the intervention
//!   model): over the ground-truth samples, the mean change of P(go) when a risk object is
//!   removed (`P(go | k removed) − P(go)`, averaged over the window's scored risk tracks
//!   first) and when a non-risk object is removed (averaged over its scored non-risk tracks);
//!   a window lacking a kind is left out of that mean. A model that answers for the right
//!   reason moves P(go) far more for the cause than for a bystander. The same rule as
//!   `python -m causeway_train evaluate`'s `d_risk` / `d_nonrisk` (docs/metrics.md).
//!
//! A present track is one with a box in at least one frame of the window. Windows without a
//! result are wrong for Acc, count as unflagged for F1/FA, and are skipped by faithfulness and
//! go/stop accuracy; [`Metrics::results`] says how many ground-truth samples had a result.
//!
//! Tallies add (see [`Tally::merge`]) and [`evaluate_per_clip`] keeps one per clip, so the
//! server can resample clips for bootstrap intervals ([`Intervals`]): windows of one clip are
//! strongly correlated, so the clip, not the window, is the unit of resampling.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use serde::{Deserialize, Serialize};

use crate::dataset::{Behaviour, Clip, Scenario};
use crate::ids::TrackId;
use crate::inference::{WindowRef, WindowResult};

pub use crate::decision::DEFAULT_THRESHOLD;

/// The ten IoU thresholds of mAcc (as COCO's).
pub const IOU_THRESHOLDS: [f32; 10] = [0.50, 0.55, 0.60, 0.65, 0.70, 0.75, 0.80, 0.85, 0.90, 0.95];

/// Intersection over union of two `[x1, y1, x2, y2]` boxes. Disjoint or touching boxes, a
/// zero-area (or inverted) box and any NaN give 0.
pub fn iou(a: [f32; 4], b: [f32; 4]) -> f32 {
    // False for NaN too, which is the point: every NaN path ends in 0.
    let positive = |x: f32| x > 0.0;
    let area = |r: [f32; 4]| {
        let (w, h) = (r[2] - r[0], r[3] - r[1]);
        if positive(w) && positive(h) {
            w * h
        } else {
            0.0
        }
    };
    let (area_a, area_b) = (area(a), area(b));
    if area_a == 0.0 || area_b == 0.0 {
        return 0.0;
    }
    let w = a[2].min(b[2]) - a[0].max(b[0]);
    let h = a[3].min(b[3]) - a[1].max(b[1]);
    if !positive(w) || !positive(h) {
        return 0.0;
    }
    let intersection = w * h;
    let union = area_a + area_b - intersection;
    if !positive(union) {
        return 0.0;
    }
    (intersection / union).clamp(0.0, 1.0)
}

// The decision rule lives in one place ([`crate::decision`]); these names stay for callers.
pub use crate::decision::{abstaining_risk_object as select_risk_object, top_scored};

/// Every complete window of `len` frames of a clip, in order.
pub fn windows(clip: &Clip, len: u32) -> impl Iterator<Item = WindowRef> + '_ {
    let frames = u32::try_from(clip.frames.len()).unwrap_or(u32::MAX);
    let first_end = len.max(1) - 1;
    (first_end..frames).map(move |end_frame| WindowRef {
        end_frame,
        len: len.max(1),
    })
}

/// Is this window a ground-truth sample, one that Acc scores: a stop window of a clip with
/// risk objects whose boxes are drawn at the window's last frame. The table's rule, and the
/// clip view's verdict follows it (`service::clips`), so the two cannot disagree.
pub fn is_ground_truth_sample(clip: &Clip, window: WindowRef) -> bool {
    is_stop_window(clip, window)
        && !clip.risk_objects.is_empty()
        && !clip.risk_boxes_at(window.end_frame).is_empty()
}

/// Is the window's last frame inside the labelled window and a `stop`?
pub fn is_stop_window(clip: &Clip, window: WindowRef) -> bool {
    clip.labelled_window
        .is_some_and(|w| w.contains(window.end_frame))
        && clip
            .frames
            .get(window.end_frame as usize)
            .is_some_and(|f| f.behaviour == Some(Behaviour::Stop))
}

/// Tracks with a box in at least one frame of the window, by id.
pub fn present_tracks(clip: &Clip, window: WindowRef) -> Vec<TrackId> {
    let frames = window.start_frame()..=window.end_frame;
    clip.tracks
        .iter()
        .filter(|t| t.boxes.iter().any(|b| frames.contains(&b.frame)))
        .map(|t| t.id)
        .collect()
}

/// How a method's result says "this track is a risk object" (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "rule")]
pub enum FlagRule {
    /// The intervention model: flags its top removal when the factual pass says stop and that
    /// removal's P(go | removed) says go; frees = P(go | removed) > threshold.
    Intervention { threshold: f32 },
    /// Baselines and the attention selector: flagged = frees = the `predicted` track.
    Predicted,
    /// A go/stop rule that names no object (e.g. the ego-motion rule): only go/stop accuracy
    /// counts, with `factual_p_go > threshold` meaning go.
    GoStop { threshold: f32 },
}

impl FlagRule {
    /// The one track the method flags in this window, if any.
    fn named(self, result: &WindowResult) -> Option<TrackId> {
        match self {
            FlagRule::Intervention { threshold } => crate::decision::abstaining_risk_object(
                result.factual_p_go,
                &result.scores,
                threshold,
            ),
            FlagRule::Predicted => result.predicted,
            FlagRule::GoStop { .. } => None,
        }
    }

    /// The method's answer to "would the ego go without `track`?", if it has one.
    fn frees(self, result: &WindowResult, track: TrackId) -> Option<bool> {
        match self {
            FlagRule::Intervention { threshold } => score_of(result, track).map(|s| s > threshold),
            FlagRule::Predicted => Some(result.predicted == Some(track)),
            FlagRule::GoStop { .. } => None,
        }
    }

    /// Does this rule rank objects at all (everything but a pure go/stop rule)?
    fn ranks(self) -> bool {
        !matches!(self, FlagRule::GoStop { .. })
    }
}

fn score_of(result: &WindowResult, track: TrackId) -> Option<f32> {
    result
        .scores
        .iter()
        .find(|s| s.track == track)
        .map(|s| s.p_go_removed)
}

/// Counts behind the metrics of one scenario; add clips, then read [`Tally::metrics`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Tally {
    /// Clips added.
    #[serde(default)]
    pub clips: u64,
    pub samples: u64,
    pub samples_with_result: u64,
    /// Samples where the method flagged (named) an object.
    #[serde(default)]
    pub named: u64,
    /// Correct samples per threshold of [`IOU_THRESHOLDS`].
    pub correct: [u64; 10],
    pub true_positives: u64,
    pub false_positives: u64,
    pub false_negatives: u64,
    pub fa_windows: u64,
    pub fa_flagged: u64,
    pub faithfulness_pairs: u64,
    pub faithfulness_agree: u64,
    pub go_stop_windows: u64,
    pub go_stop_correct: u64,
    /// Sums of the per-window mean ΔP(go) and the windows counted, for the causal contrast.
    pub d_risk_sum: f64,
    pub d_risk_windows: u64,
    pub d_nonrisk_sum: f64,
    pub d_nonrisk_windows: u64,
}

/// One scenario's metrics, fractions in [0, 1]; `None` where nothing was counted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    pub acc_50: Option<f64>,
    pub acc_75: Option<f64>,
    pub macc: Option<f64>,
    pub precision: Option<f64>,
    pub recall: Option<f64>,
    pub f1: Option<f64>,
    pub false_alarm: Option<f64>,
    pub faithfulness: Option<f64>,
    pub go_stop_accuracy: Option<f64>,
    /// Causal contrast: mean ΔP(go) for removing a risk object, and a non-risk object (in
    /// P(go) units, not fractions of samples).
    pub d_risk: Option<f64>,
    pub d_nonrisk: Option<f64>,
    /// Share of ground-truth samples where the method named (flagged) an object; the rest are
    /// its abstentions, which Acc still ranks by the method's fallback scores.
    pub coverage: Option<f64>,
    /// Share of ground-truth samples that had a result at all (stored inference may be partial).
    #[serde(default)]
    pub results: Option<f64>,
    /// Clip-bootstrap 95 % intervals of the fractions above (filled by the server; empty
    /// when nobody resampled).
    #[serde(default)]
    pub ci95: Intervals,
    /// Clips behind these numbers (the scenario's clips in the split).
    #[serde(default)]
    pub clips: u64,
    pub counts: Tally,
}

/// 95 % intervals `[lo, hi]` of a [`Metrics`]' values, in the same units; `None` where the
/// metric is undefined (or was not resampled).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Intervals {
    pub acc_50: Option<[f64; 2]>,
    pub acc_75: Option<[f64; 2]>,
    pub macc: Option<[f64; 2]>,
    pub f1: Option<[f64; 2]>,
    pub false_alarm: Option<[f64; 2]>,
    pub faithfulness: Option<[f64; 2]>,
    pub go_stop_accuracy: Option<[f64; 2]>,
    pub coverage: Option<[f64; 2]>,
    pub d_risk: Option<[f64; 2]>,
    pub d_nonrisk: Option<[f64; 2]>,
}

impl Metrics {
    /// The values [`Intervals`] covers, by the same names, in a fixed order.
    pub fn interval_values(&self) -> [Option<f64>; 10] {
        [
            self.acc_50,
            self.acc_75,
            self.macc,
            self.f1,
            self.false_alarm,
            self.faithfulness,
            self.go_stop_accuracy,
            self.coverage,
            self.d_risk,
            self.d_nonrisk,
        ]
    }
}

impl Intervals {
    /// Built from intervals in [`Metrics::interval_values`]' order.
    pub fn from_values(values: [Option<[f64; 2]>; 10]) -> Self {
        let [
            acc_50,
            acc_75,
            macc,
            f1,
            false_alarm,
            faithfulness,
            go_stop_accuracy,
            coverage,
            d_risk,
            d_nonrisk,
        ] = values;
        Intervals {
            acc_50,
            acc_75,
            macc,
            f1,
            false_alarm,
            faithfulness,
            go_stop_accuracy,
            coverage,
            d_risk,
            d_nonrisk,
        }
    }

    /// In [`Metrics::interval_values`]' order.
    pub fn values(&self) -> [Option<[f64; 2]>; 10] {
        [
            self.acc_50,
            self.acc_75,
            self.macc,
            self.f1,
            self.false_alarm,
            self.faithfulness,
            self.go_stop_accuracy,
            self.coverage,
            self.d_risk,
            self.d_nonrisk,
        ]
    }
}

fn ratio(numerator: u64, denominator: u64) -> Option<f64> {
    (denominator > 0).then(|| numerator as f64 / denominator as f64)
}

/// IoU at or above which a tracker's best box stands for a ground-truth risk object in the
/// per-track metrics (F1, the causal contrast); Acc sweeps its own thresholds.
pub const TRACK_MATCH_IOU: f32 = 0.5;

/// The model's tracks that stand for the clip's risk objects at `frame`: `risk` itself when
/// the tracks are the labelled ones, else, for each risk box (`gt_boxes`), the track whose box
/// there overlaps it most, if that IoU is at least [`TRACK_MATCH_IOU`] (one track per risk
/// object, as a detection matches one ground-truth box; a duplicate track is a bystander).
pub fn risk_tracks_at(
    clip: &Clip,
    risk: &BTreeSet<TrackId>,
    gt_boxes: &[[f32; 4]],
    frame: u32,
) -> BTreeSet<TrackId> {
    if clip.tracks_are_labelled() {
        return risk.clone();
    }
    let boxes: Vec<(TrackId, [f32; 4])> = clip
        .tracks
        .iter()
        .filter_map(|t| t.box_at(frame).map(|b| (t.id, b.bbox)))
        .collect();
    gt_boxes
        .iter()
        .filter_map(|g| {
            boxes
                .iter()
                .map(|(id, b)| (*id, iou(*b, *g)))
                .filter(|(_, o)| *o >= TRACK_MATCH_IOU)
                .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
                .map(|(id, _)| id)
        })
        .collect()
}

impl Tally {
    /// Adds every window of `clip`; `result` looks a window's result up.
    pub fn add_clip<'r>(
        &mut self,
        clip: &Clip,
        window_len: u32,
        rule: FlagRule,
        result: impl Fn(WindowRef) -> Option<&'r WindowResult>,
    ) {
        let risk: BTreeSet<TrackId> = clip.risk_objects.iter().copied().collect();
        // Counterfactual records name label tracks; a tracker's ids are another space, so
        // faithfulness is judged only where the model's tracks are the labelled ones.
        let freed: HashMap<TrackId, bool> = if clip.tracks_are_labelled() {
            clip.counterfactuals
                .iter()
                .filter_map(|c| match c.removed.as_slice() {
                    [track] => Some((*track, !c.ego_still_stops)),
                    _ => None,
                })
                .collect()
        } else {
            HashMap::new()
        };
        let tracks: HashMap<TrackId, &crate::dataset::Track> =
            clip.tracks.iter().map(|t| (t.id, t)).collect();

        self.clips += 1;
        for window in windows(clip, window_len) {
            let found = result(window);
            let stop_window = is_stop_window(clip, window);
            let present = present_tracks(clip, window);
            let gt_boxes = clip.risk_boxes_at(window.end_frame);
            // The model's tracks that stand for a risk object in this window: the risk ids
            // themselves, or the tracker's track that best covers each risk box.
            let risk_here = risk_tracks_at(clip, &risk, &gt_boxes, window.end_frame);
            // The one flag rule: at most one track, the method's named one.
            let named = found.and_then(|r| rule.named(r));

            // Acc: ground-truth samples. A risk object no track covers still counts: the
            // sample is the ground truth's, the prediction is whatever track the method chose.
            if rule.ranks() && is_ground_truth_sample(clip, window) {
                self.samples += 1;
                if let Some(found) = found {
                    self.samples_with_result += 1;
                    if named.is_some() {
                        self.named += 1;
                    }
                    // Only the intervention model's scores are P(go | k removed).
                    if let FlagRule::Intervention { .. } = rule {
                        self.add_contrast(found, &risk_here);
                    }
                    // One ranking rule: the named track, else the top of the fallback scores.
                    let predicted_box = found
                        .predicted
                        .or(named)
                        .or_else(|| top_scored(&found.scores))
                        .and_then(|t| tracks.get(&t)?.box_at(window.end_frame))
                        .map(|b| b.bbox);
                    if let Some(predicted_box) = predicted_box {
                        let best = gt_boxes
                            .iter()
                            .map(|g| iou(predicted_box, *g))
                            .fold(0.0f32, f32::max);
                        for (count, theta) in self.correct.iter_mut().zip(IOU_THRESHOLDS) {
                            if best > theta {
                                *count += 1;
                            }
                        }
                    }
                }
            }

            let flagged = |t: TrackId| named == Some(t);
            if !rule.ranks() {
                // A go/stop rule flags nothing: F1 and FA say nothing about it.
            } else if !risk.is_empty() {
                // F1 over (window, present track) pairs.
                for &t in &present {
                    let positive = stop_window && risk_here.contains(&t);
                    match (flagged(t), positive) {
                        (true, true) => self.true_positives += 1,
                        (true, false) => self.false_positives += 1,
                        (false, true) => self.false_negatives += 1,
                        (false, false) => {}
                    }
                }
            } else if !present.is_empty() {
                self.fa_windows += 1;
                if present.iter().any(|&t| flagged(t)) {
                    self.fa_flagged += 1;
                }
            }

            if let Some(found) = found {
                if stop_window {
                    for &t in &present {
                        if let (Some(&should), Some(says)) = (freed.get(&t), rule.frees(found, t)) {
                            self.faithfulness_pairs += 1;
                            if should == says {
                                self.faithfulness_agree += 1;
                            }
                        }
                    }
                }
                // An unlabelled clip's frames have no behaviour: its go/stop counts nowhere.
                if let (Some(p), Some(behaviour)) = (
                    found.factual_p_go,
                    clip.frames
                        .get(window.end_frame as usize)
                        .and_then(|f| f.behaviour),
                ) {
                    let threshold = match rule {
                        FlagRule::Intervention { threshold } | FlagRule::GoStop { threshold } => {
                            threshold
                        }
                        FlagRule::Predicted => DEFAULT_THRESHOLD,
                    };
                    self.go_stop_windows += 1;
                    if (p > threshold) == (behaviour == Behaviour::Go) {
                        self.go_stop_correct += 1;
                    }
                }
            }
        }
    }

    /// Adds another tally's counts (e.g. another clip's): every metric is a ratio of sums, so
    /// the merged tally's metrics are those of the union.
    pub fn merge(&mut self, other: &Tally) {
        self.clips += other.clips;
        self.samples += other.samples;
        self.samples_with_result += other.samples_with_result;
        self.named += other.named;
        for (mine, theirs) in self.correct.iter_mut().zip(other.correct) {
            *mine += theirs;
        }
        self.true_positives += other.true_positives;
        self.false_positives += other.false_positives;
        self.false_negatives += other.false_negatives;
        self.fa_windows += other.fa_windows;
        self.fa_flagged += other.fa_flagged;
        self.faithfulness_pairs += other.faithfulness_pairs;
        self.faithfulness_agree += other.faithfulness_agree;
        self.go_stop_windows += other.go_stop_windows;
        self.go_stop_correct += other.go_stop_correct;
        self.d_risk_sum += other.d_risk_sum;
        self.d_risk_windows += other.d_risk_windows;
        self.d_nonrisk_sum += other.d_nonrisk_sum;
        self.d_nonrisk_windows += other.d_nonrisk_windows;
    }

    /// One sample's causal contrast: the window's mean ΔP(go) over its risk and its
    /// non-risk tracks (only a result with a factual P(go) has one).
    fn add_contrast(&mut self, found: &WindowResult, risk: &BTreeSet<TrackId>) {
        let Some(factual) = found.factual_p_go else {
            return;
        };
        let mean_delta = |is_risk: bool| {
            let deltas: Vec<f64> = found
                .scores
                .iter()
                .filter(|s| risk.contains(&s.track) == is_risk)
                .map(|s| f64::from(s.p_go_removed) - f64::from(factual))
                .filter(|d| d.is_finite())
                .collect();
            (!deltas.is_empty()).then(|| deltas.iter().sum::<f64>() / deltas.len() as f64)
        };
        if let Some(d) = mean_delta(true) {
            self.d_risk_sum += d;
            self.d_risk_windows += 1;
        }
        if let Some(d) = mean_delta(false) {
            self.d_nonrisk_sum += d;
            self.d_nonrisk_windows += 1;
        }
    }

    pub fn metrics(&self) -> Metrics {
        let acc = |i: usize| ratio(self.correct[i], self.samples);
        let macc = (self.samples > 0).then(|| {
            self.correct
                .iter()
                .map(|&c| c as f64 / self.samples as f64)
                .sum::<f64>()
                / IOU_THRESHOLDS.len() as f64
        });
        let precision = ratio(
            self.true_positives,
            self.true_positives + self.false_positives,
        );
        let recall = ratio(
            self.true_positives,
            self.true_positives + self.false_negatives,
        );
        // F1 = 2TP / (2TP + FP + FN): defined whenever there is a positive or a flag, and 0
        // (not undefined) when the method flags nothing but there were positives.
        let f1 = ratio(
            2 * self.true_positives,
            2 * self.true_positives + self.false_positives + self.false_negatives,
        );
        Metrics {
            acc_50: acc(0),
            acc_75: acc(5),
            macc,
            precision,
            recall,
            f1,
            false_alarm: ratio(self.fa_flagged, self.fa_windows),
            faithfulness: ratio(self.faithfulness_agree, self.faithfulness_pairs),
            go_stop_accuracy: ratio(self.go_stop_correct, self.go_stop_windows),
            d_risk: (self.d_risk_windows > 0).then(|| self.d_risk_sum / self.d_risk_windows as f64),
            d_nonrisk: (self.d_nonrisk_windows > 0)
                .then(|| self.d_nonrisk_sum / self.d_nonrisk_windows as f64),
            coverage: ratio(self.named, self.samples),
            results: ratio(self.samples_with_result, self.samples),
            ci95: Intervals::default(),
            clips: self.clips,
            counts: self.clone(),
        }
    }
}

/// Metrics of one method per scenario over `clips`, looking results up by (clip, window).
/// Scenarios without clips are absent.
pub fn evaluate(
    clips: &[Clip],
    results: &[WindowResult],
    window_len: u32,
    rule: FlagRule,
) -> BTreeMap<Scenario, Metrics> {
    evaluate_per_clip(clips, results, window_len, rule)
        .into_iter()
        .map(|(s, per_clip)| {
            let mut all = Tally::default();
            for tally in &per_clip {
                all.merge(tally);
            }
            (s, all.metrics())
        })
        .collect()
}

/// One tally per clip, per scenario (in `clips` order): what a clip bootstrap resamples.
pub fn evaluate_per_clip(
    clips: &[Clip],
    results: &[WindowResult],
    window_len: u32,
    rule: FlagRule,
) -> BTreeMap<Scenario, Vec<Tally>> {
    let by_window: HashMap<(&str, WindowRef), &WindowResult> = results
        .iter()
        .map(|r| ((r.clip.as_str(), r.window), r))
        .collect();
    let mut tallies: BTreeMap<Scenario, Vec<Tally>> = BTreeMap::new();
    for clip in clips {
        let mut tally = Tally::default();
        tally.add_clip(clip, window_len, rule, |w| {
            by_window.get(&(clip.id.as_str(), w)).copied()
        });
        tallies.entry(clip.scenario).or_default().push(tally);
    }
    tallies
}
