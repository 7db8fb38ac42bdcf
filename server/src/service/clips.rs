//! The clip list (filters, facets, triage buckets, verdicts) and one clip's detail.
//!
//! A clip's verdict is judged at one window, the *judged window*: the last `stop` frame of the
//! labelled window (the moment the driver is stopping), or the clip's last frame when it has
//! no labelled window. There the abstaining rule ([`causeway_core::decision`]) either names a
//! ground-truth risk object (correct), names another (wrong), or says nothing (abstained; for
//! a clip with no object to blame, saying nothing is correct). Ground truth is the reviewer's
//! label where there is one, else the data set's.
//!
//! The verdict follows the evaluation table's *sample rule* ([`verdict_frame`]): a window whose
//! last frame does not show the labelled risk object is no ground-truth sample for the table,
//! so it is none for a clip's verdict either — the verdict moves to the nearest window of the
//! labelled stop where the cause is visible, and a clip where it never is gets no verdict
//! (the table skips it too). Otherwise a clip would count as wrong for judging a frame where
//! the model could not have seen the cause.

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use causeway_core::api::{
    Bucket, ClipDetail, ClipJudgement, ClipList, ClipListItem, ClipResults, Facets, FrameInfo,
    GroundTruth, LOW_MARGIN, ModelRef, Provenance, ReviewLabel, TrackInfo, Verdict, WindowScores,
};
use causeway_core::metrics::{self, iou};
use causeway_core::{
    Cause, Clip, ClipId, Operator, RemovalSet, Scenario, Split, Track, TrackId, TrackScore,
    WindowRef, WindowResult, decision,
};

use super::label_view::LabelView;
use super::{Error, ModelChoice, Result, Service};
use crate::db::{self, ClipKey, clips::LoadedClip, results::StoredResult};

/// The list's query, as strings: each is parsed here so an error names the parameter.
#[derive(Debug, Clone, Default, serde::Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ClipQuery {
    pub dataset: Option<String>,
    pub split: Option<String>,
    pub scenario: Option<String>,
    pub cause: Option<String>,
    pub model: Option<String>,
    pub operator: Option<String>,
    pub verdict: Option<String>,
    pub iou: Option<String>,
    pub margin_below: Option<String>,
    pub reviewed: Option<String>,
    /// `true`: clips with ground truth (the data set's or a reviewer's); `false`: the "needs a
    /// label" queue.
    pub labelled: Option<String>,
    pub bucket: Option<String>,
    pub sort: Option<String>,
    pub limit: Option<String>,
    pub offset: Option<String>,
}

/// A clip detail as resolved: (clip, the chosen model's sha256, the operator its results are
/// stored under). Normalised so that every spelling of one model (its name, any sha256 prefix
/// in any case) and an omitted operator share one entry (the selector is the client's text).
pub type DetailKey = (ClipKey, Option<String>, Option<Operator>);
/// A built detail with the store fingerprint it was built at.
pub type CachedDetail = (db::results::Fingerprint, Arc<ClipDetail>);

/// An estimate of a detail's bytes in memory, for the detail cache's weigher: frames, boxes
/// and scores dominate (each a few dozen bytes with its share of a `Vec`).
pub fn detail_weight(detail: &ClipDetail) -> u32 {
    let boxes: usize = detail.tracks.iter().map(|t| t.boxes.len()).sum::<usize>()
        + detail
            .ground_truth
            .tracks
            .iter()
            .flatten()
            .map(|t| t.boxes.len())
            .sum::<usize>();
    let scores: usize = detail.results.as_ref().map_or(0, |r| {
        r.windows.iter().map(|w| w.scores.len() + 4).sum::<usize>()
    });
    super::weight(1024 + detail.frames.len() * 128 + boxes * 48 + scores * 24)
}

/// The IoU thresholds a verdict can be judged at: 0, 0.05, …, 1 (COCO's grid, which holds
/// every threshold the literature reports). The list index is cached per threshold, so the
/// threshold is one of these 21 steps; a value off the grid is refused, not rounded, because
/// a verdict at 0.52 is not the verdict at 0.50 and an answer must not pretend to be it.
pub const IOU_STEPS: u8 = 20;

/// Parses `?iou=` onto the grid: the step (0..=20; 0.5 is 10), or a 400 naming the grid.
fn parse_iou_step(value: &Option<String>) -> Result<Option<u8>> {
    let Some(text) = value.as_deref().filter(|v| !v.is_empty()) else {
        return Ok(None);
    };
    let refuse = || {
        Error::bad(
            "iou",
            format!(
                "{text:?} is not one of the thresholds 0, 0.05, 0.10, …, 1 (steps of 0.05, \
                 COCO's grid): verdicts are computed only at those"
            ),
        )
    };
    let x: f64 = text.parse().map_err(|_| refuse())?;
    if !x.is_finite() || !(0.0..=1.0).contains(&x) {
        return Err(refuse());
    }
    let scaled = x * f64::from(IOU_STEPS);
    let step = scaled.round();
    if (scaled - step).abs() > 1e-6 {
        return Err(refuse());
    }
    // In 0..=20 by the range check above.
    Ok(Some(step as u8))
}

/// The IoU threshold of a grid step.
pub fn iou_of_step(step: u8) -> f32 {
    f32::from(step) / f32::from(IOU_STEPS)
}

/// What a cached list index depends on.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct IndexKey {
    sha256: String,
    operator: Operator,
    iou_step: u8,
    /// [`LabelView::digest`]: `None` for the stored ground truth, else one blind reviewer's view.
    view: Option<String>,
}

/// Every clip of every data set with its verdict under one model × operator.
#[derive(Debug)]
pub struct ClipIndex {
    fingerprint: db::results::Fingerprint,
    rows: Vec<ClipListItem>,
}

impl ClipIndex {
    /// How many rows it holds (the list cache's weight).
    pub fn rows(&self) -> usize {
        self.rows.len()
    }
}

/// Parses an operator parameter.
pub fn parse_operator(field: &str, value: Option<&str>) -> Result<Option<Operator>> {
    value
        .filter(|v| !v.is_empty())
        .map(|v| v.parse::<Operator>().map_err(|e| Error::bad(field, e)))
        .transpose()
}

fn parse_with<T>(
    field: &str,
    value: &Option<String>,
    parse: impl Fn(&str) -> Option<T>,
    expected: &str,
) -> Result<Option<T>> {
    match value.as_deref().filter(|v| !v.is_empty()) {
        None => Ok(None),
        Some(v) => parse(v)
            .map(Some)
            .ok_or_else(|| Error::bad(field, format!("{v:?} is not one of {expected}"))),
    }
}

fn enum_parse<T: serde::de::DeserializeOwned>(s: &str) -> Option<T> {
    serde_json::from_value(serde_json::Value::String(s.to_owned())).ok()
}

fn parse_f32(field: &str, value: &Option<String>, range: (f32, f32)) -> Result<Option<f32>> {
    match value.as_deref().filter(|v| !v.is_empty()) {
        None => Ok(None),
        Some(v) => match v.parse::<f32>() {
            Ok(x) if x.is_finite() && x >= range.0 && x <= range.1 => Ok(Some(x)),
            _ => Err(Error::bad(
                field,
                format!("{v:?} is not a number in [{}, {}]", range.0, range.1),
            )),
        },
    }
}

fn parse_u64(field: &str, value: &Option<String>, max: u64) -> Result<Option<u64>> {
    match value.as_deref().filter(|v| !v.is_empty()) {
        None => Ok(None),
        Some(v) => match v.parse::<u64>() {
            Ok(x) if x <= max => Ok(Some(x)),
            _ => Err(Error::bad(
                field,
                format!("{v:?} is not a whole number up to {max}"),
            )),
        },
    }
}

/// The frame a clip is judged at ([`decision::judged_frame`]).
pub fn judged_frame(clip: &Clip) -> u32 {
    decision::judged_frame(clip.labelled_window, clip.frames.len(), |f| {
        clip.frames.get(f as usize).and_then(|fr| fr.behaviour)
    })
}

/// The frame a clip is judged at once a reviewer's label is its ground truth: the label's
/// window (and, on footage without go/stop, the behaviour it implies) where it marks one.
pub fn judged_frame_labelled(clip: &Clip, label: Option<&ReviewLabel>) -> u32 {
    match label {
        Some(l)
            if l.state.window.is_some() || clip.frames.iter().any(|f| f.behaviour.is_none()) =>
        {
            let mut effective = clip.clone();
            crate::evaluation::apply_label(&mut effective, &l.state);
            judged_frame(&effective)
        }
        _ => judged_frame(clip),
    }
}

/// Is the window ending at `end_frame` a ground-truth sample of the evaluation table
/// ([`metrics::is_ground_truth_sample`], the very test `Tally::add_clip` applies): its last
/// frame is a `stop` inside the labelled window, the clip has risk objects, and one of them has
/// a box there.
/// `clip` is the clip with its effective ground truth ([`crate::evaluation::apply_label`]).
pub fn is_ground_truth_sample(clip: &Clip, end_frame: u32) -> bool {
    metrics::is_ground_truth_sample(clip, WindowRef { end_frame, len: 1 })
}

/// The window end a clip's verdict reads, by the table's sample rule: for a clip with risk
/// objects, the scored window end (`ends`) that is a ground-truth sample and lies nearest
/// before `labelled_frame` (the labelled window's judged frame), else the nearest after it;
/// `None` when no scored window is a sample (the table skips such a clip: no verdict). A clip
/// without risk objects (a light, a sign, nothing) is judged at `labelled_frame` itself: there
/// the question is only whether the model blames an object, which the table counts as a false
/// alarm in any window.
pub fn verdict_frame(
    effective: &Clip,
    labelled_frame: u32,
    ends: impl IntoIterator<Item = u32>,
) -> Option<u32> {
    if effective.risk_objects.is_empty() {
        return Some(labelled_frame);
    }
    let samples: Vec<u32> = ends
        .into_iter()
        .filter(|&f| is_ground_truth_sample(effective, f))
        .collect();
    samples
        .iter()
        .copied()
        .filter(|&f| f <= labelled_frame)
        .max()
        .or_else(|| {
            samples
                .iter()
                .copied()
                .filter(|&f| f > labelled_frame)
                .min()
        })
}

/// The clip with a reviewer's label applied as its ground truth (as the table applies it).
fn effective_clip<'c>(clip: &'c Clip, label: Option<&ReviewLabel>) -> std::borrow::Cow<'c, Clip> {
    match label {
        Some(l) => {
            let mut effective = clip.clone();
            crate::evaluation::apply_label(&mut effective, &l.state);
            std::borrow::Cow::Owned(effective)
        }
        None => std::borrow::Cow::Borrowed(clip),
    }
}

/// The effective ground truth of a clip: the reviewer's label, else the data set's.
pub fn effective_risk(clip: &Clip, label: Option<&ReviewLabel>) -> Vec<TrackId> {
    match label {
        Some(l) => l.state.risk_objects.clone(),
        None => clip.risk_objects.clone(),
    }
}

/// The shown tracks that stand for the data set's risk objects at the judged frame: the risk
/// set itself when the shown tracks are the labelled ones (`metrics::risk_tracks_at`).
pub fn shown_risk_tracks(clip: &Clip) -> Vec<TrackId> {
    if clip.tracks_are_labelled() {
        return clip.risk_objects.clone();
    }
    let frame = judged_frame(clip);
    let risk = clip.risk_objects.iter().copied().collect();
    causeway_core::metrics::risk_tracks_at(clip, &risk, &clip.risk_boxes_at(frame), frame)
        .into_iter()
        .collect()
}

/// Does the reviewer's label disagree with the data set's ground truth? The label names shown
/// tracks, so on a tracked clip it is compared with the tracks that stand for the ground
/// truth's risk objects at the judged frame ([`shown_risk_tracks`]), never with its own ids.
/// On a clip without ground truth the label is all there is: it disagrees with nothing.
pub fn disagrees(clip: &Clip, label: &ReviewLabel) -> bool {
    if !clip.is_labelled() {
        return false;
    }
    let mut dataset = shown_risk_tracks(clip);
    dataset.sort_unstable();
    let mut reviewed = label.state.risk_objects.clone();
    reviewed.sort_unstable();
    dataset != reviewed
}

/// The tracks a clip's effective ground truth names: a reviewer labels the tracks the explorer
/// shows (`tracks`); the data set's risk set names its label tracks (`Clip::label_tracks`).
fn truth_tracks<'c>(clip: &'c Clip, label: Option<&ReviewLabel>) -> &'c [Track] {
    match label {
        Some(_) => &clip.tracks,
        None => clip.label_tracks(),
    }
}

/// Is `predicted` a ground-truth risk object at `frame`, by identity (when the truth names the
/// shown tracks: a reviewer's label, or a clip whose tracks are its labels') or box IoU above
/// `iou_at`?
fn matches_truth(
    clip: &Clip,
    frame: u32,
    predicted: TrackId,
    truth: &[TrackId],
    label: Option<&ReviewLabel>,
    iou_at: f32,
) -> bool {
    let same_space = label.is_some() || clip.tracks_are_labelled();
    if same_space && truth.contains(&predicted) {
        return true;
    }
    let truth_tracks = truth_tracks(clip, label);
    let box_in = |tracks: &[Track], t: TrackId| {
        tracks
            .iter()
            .find(|tr| tr.id == t)
            .and_then(|tr| tr.box_at(frame))
            .map(|b| b.bbox)
    };
    let Some(pred) = box_in(&clip.tracks, predicted) else {
        return false;
    };
    truth
        .iter()
        .filter_map(|t| box_in(truth_tracks, *t))
        .any(|gt| iou(pred, gt) > iou_at)
}

/// A clip's verdict and triage buckets at its judged window, against its ground truth (the
/// model's own numbers there are the window result's, and are listed with or without one).
#[derive(Debug, Clone, PartialEq)]
pub struct Judgement {
    pub verdict: Verdict,
    pub buckets: Vec<Bucket>,
}

pub fn judge(
    clip: &Clip,
    result: &WindowResult,
    truth: &[TrackId],
    label: Option<&ReviewLabel>,
    iou_at: f32,
    threshold: f32,
) -> Judgement {
    let frame = result.window.end_frame;
    let predicted = result.predicted;
    let margin = decision::margin(&result.scores);
    let verdict = match (truth.is_empty(), predicted) {
        (true, None) => Verdict::Correct,
        (true, Some(_)) => Verdict::Wrong,
        (false, None) => Verdict::Abstained,
        (false, Some(p)) if matches_truth(clip, frame, p, truth, label, iou_at) => Verdict::Correct,
        (false, Some(_)) => Verdict::Wrong,
    };
    let mut buckets = Vec::new();
    if !truth.is_empty() && verdict == Verdict::Wrong {
        buckets.push(Bucket::WrongObject);
    }
    if margin.is_some_and(|m| m < LOW_MARGIN) && result.scores.len() >= 2 {
        buckets.push(Bucket::LowMargin);
    }
    let factual_stops = result
        .factual_p_go
        .is_some_and(|p| !decision::says_go(p, threshold));
    let none_frees = !result
        .scores
        .iter()
        .any(|s| decision::says_go(s.p_go_removed, threshold));
    if !truth.is_empty() && factual_stops && none_frees {
        buckets.push(Bucket::NoObjectExplains);
    }
    if truth.is_empty() && predicted.is_some() {
        buckets.push(Bucket::FalseAlarm);
    }
    if label.is_some_and(|l| disagrees(clip, l)) {
        buckets.push(Bucket::DisagreesWithReview);
    }
    Judgement { verdict, buckets }
}

/// A clip's judged window and judgement, shared by the list and the detail so that both say
/// the same: the window the sample rule picks ([`verdict_frame`]) on a labelled clip, judged by
/// `judge_window`; on an unlabelled clip the window of the judged frame (its numbers are shown)
/// and no judgement.
fn judge_clip<'w, W, J>(
    clip: &Clip,
    label: Option<&ReviewLabel>,
    windows: &'w [W],
    judged_frame: u32,
    end_of: impl Fn(&W) -> u32 + Copy,
    judge_window: impl FnOnce(&W) -> J,
) -> (Option<&'w W>, Option<J>) {
    let labelled = clip.is_labelled() || label.is_some();
    if !labelled {
        return (
            decision::window_for_frame(windows, end_of, judged_frame),
            None,
        );
    }
    let effective = effective_clip(clip, label);
    let frame = verdict_frame(&effective, judged_frame, windows.iter().map(end_of));
    // A sample frame is a window's own end; a clip without risk objects keeps the usual
    // lookup (the last window ending at or before its judged frame).
    let window = frame.and_then(|f| decision::window_for_frame(windows, end_of, f));
    (window, window.map(judge_window))
}

/// The URL of a clip's frame image.
pub fn frame_url(key: ClipKey, index: u32) -> String {
    format!("/api/clips/{key}/frames/{index}")
}

/// Turns stored passes of one clip into per-window scores (factual, single removals, both
/// decision rules). For an attention model the scores are the attention weights.
pub fn window_scores(
    passes: &HashMap<WindowRef, HashMap<RemovalSet, StoredResult>>,
    attention: bool,
    threshold: f32,
) -> Vec<WindowScores> {
    let mut windows: Vec<WindowScores> = passes
        .iter()
        .filter_map(|(window, by_removal)| {
            let factual = by_removal.get(&RemovalSet::factual())?;
            let mut scores: Vec<TrackScore> = if attention {
                factual
                    .attention
                    .clone()
                    .unwrap_or_default()
                    .into_iter()
                    .map(|(track, w)| TrackScore {
                        track,
                        p_go_removed: w,
                    })
                    .collect()
            } else {
                by_removal
                    .iter()
                    .filter_map(|(removed, r)| match removed.tracks() {
                        [track] => Some(TrackScore {
                            track: *track,
                            p_go_removed: r.p_go,
                        }),
                        _ => None,
                    })
                    .collect()
            };
            scores.sort_by_key(|s| s.track);
            let abstaining = if attention {
                decision::attention_risk_object(Some(factual.p_go), &scores, threshold)
            } else {
                decision::abstaining_risk_object(Some(factual.p_go), &scores, threshold)
            };
            Some(WindowScores {
                window: *window,
                factual_p_go: factual.p_go,
                risk_object: decision::paper_risk_object(&scores),
                abstaining_risk_object: abstaining,
                scores,
            })
        })
        .collect();
    windows.sort_by_key(|w| (w.window.end_frame, w.window.len));
    windows
}

/// Provenance of a clip's stored passes: the factual rows' engine and the earliest time.
fn provenance(
    passes: &HashMap<WindowRef, HashMap<RemovalSet, StoredResult>>,
    model: &ModelRef,
    operator: Operator,
) -> Option<Provenance> {
    let factual: Vec<&StoredResult> = passes
        .values()
        .filter_map(|p| p.get(&RemovalSet::factual()))
        .collect();
    let first = factual.first()?;
    let computed_at = factual
        .iter()
        .filter_map(|r| r.created_at.clone())
        .min()
        .unwrap_or_default();
    Some(Provenance {
        model: model.clone(),
        operator,
        engine_version: first.engine_version.clone(),
        computed_at,
    })
}

impl Service {
    /// The clip list judged against the stored ground truth (what every caller sees who is no
    /// clip's blind second reviewer).
    pub async fn list_clips(&self, q: &ClipQuery) -> Result<ClipList> {
        self.list_clips_as(q, &LabelView::truth()).await
    }

    /// `GET /api/clips`: the list as one caller may see it (see [`super::label_view`]).
    pub async fn list_clips_as(&self, q: &ClipQuery, view: &LabelView) -> Result<ClipList> {
        let split: Option<Split> = parse_with("split", &q.split, enum_parse, "train, val, test")?;
        let scenario = parse_with(
            "scenario",
            &q.scenario,
            Scenario::parse,
            "the scenario names",
        )?;
        let cause: Option<Cause> = parse_with(
            "cause",
            &q.cause,
            enum_parse,
            "object, traffic_light, stop_sign, other, none",
        )?;
        let verdict = parse_with(
            "verdict",
            &q.verdict,
            Verdict::parse,
            "correct, wrong, abstained",
        )?;
        let bucket = parse_with(
            "bucket",
            &q.bucket,
            Bucket::parse,
            "wrong_object, low_margin, no_object_explains, false_alarm, disagrees_with_review",
        )?;
        let reviewed = parse_with(
            "reviewed",
            &q.reviewed,
            |s| match s {
                "true" => Some(true),
                "false" => Some(false),
                _ => None,
            },
            "true, false",
        )?;
        let labelled = parse_with(
            "labelled",
            &q.labelled,
            |s| match s {
                "true" => Some(true),
                "false" => Some(false),
                _ => None,
            },
            "true, false",
        )?;
        let iou_step = parse_iou_step(&q.iou)?.unwrap_or(IOU_STEPS / 2);
        let margin_below = parse_f32("margin_below", &q.margin_below, (0.0, 1.0))?;
        let limit = parse_u64("limit", &q.limit, 1000)?.unwrap_or(100) as usize;
        let offset = parse_u64("offset", &q.offset, u64::MAX >> 1)?.unwrap_or(0) as usize;
        let operator = parse_operator("operator", q.operator.as_deref())?;
        let sort = q.sort.as_deref().unwrap_or("clip");
        let (descending, sort_key) = match sort.strip_prefix('-') {
            Some(rest) => (true, rest),
            None => (false, sort),
        };
        if !matches!(
            sort_key,
            "clip" | "margin" | "p_go" | "scenario" | "uncertain"
        ) {
            return Err(Error::bad(
                "sort",
                format!(
                    "{sort:?} is not one of clip, margin, p_go, scenario, uncertain (prefix '-' to reverse)"
                ),
            ));
        }
        let dataset = q.dataset.as_deref().filter(|d| !d.is_empty());

        let choice = self.choose_model(q.model.as_deref()).await.ok();
        let operator = choice
            .as_ref()
            .map_or(operator.unwrap_or(Operator::ConvMask), |c| {
                c.operator(operator)
            });
        let index = self
            .index(choice.as_ref(), operator, iou_step, view)
            .await?;
        if let Some(name) = dataset
            && !index.rows.iter().any(|r| r.dataset == name)
        {
            let known = db::datasets::list(self.db().pool()).await?;
            if !known.iter().any(|d| d.name == name) {
                return Err(Error::bad(
                    "dataset",
                    format!("no data set is called {name:?}"),
                ));
            }
        }

        // Each facet counts the clips that pass every other filter, as a sidebar expects.
        #[derive(Clone, Copy, PartialEq)]
        enum Facet {
            Scenario,
            Split,
            Cause,
            Verdict,
            Reviewed,
            Labelled,
            Bucket,
            None,
        }
        let passes = |r: &ClipListItem, except: Facet| {
            dataset.is_none_or(|d| r.dataset == d)
                && (except == Facet::Split || split.is_none_or(|s| r.split == s))
                && (except == Facet::Scenario || scenario.is_none_or(|s| r.scenario == s))
                && (except == Facet::Cause || cause.is_none_or(|c| r.cause == Some(c)))
                && (except == Facet::Verdict || verdict.is_none_or(|v| r.verdict == Some(v)))
                && (except == Facet::Reviewed || reviewed.is_none_or(|v| r.reviewed == v))
                && (except == Facet::Labelled || labelled.is_none_or(|v| r.labelled == v))
                && (except == Facet::Bucket || bucket.is_none_or(|b| r.buckets.contains(&b)))
                && margin_below.is_none_or(|m| r.margin.is_some_and(|x| x < m))
        };
        let count = |except: Facet, value: &dyn Fn(&ClipListItem) -> Vec<String>| {
            let mut counts: BTreeMap<String, u64> = BTreeMap::new();
            for row in index.rows.iter().filter(|r| passes(r, except)) {
                for v in value(row) {
                    *counts.entry(v).or_default() += 1;
                }
            }
            counts.into_iter().collect::<Vec<_>>()
        };
        let facets = Facets {
            scenario: count(Facet::Scenario, &|r| vec![api_text(&r.scenario)]),
            split: count(Facet::Split, &|r| vec![api_text(&r.split)]),
            cause: count(Facet::Cause, &|r| {
                vec![
                    r.cause
                        .map_or_else(|| "unlabelled".to_owned(), |c| api_text(&c)),
                ]
            }),
            verdict: count(Facet::Verdict, &|r| {
                vec![r.verdict.map_or("no result", |v| v.as_str()).to_owned()]
            }),
            reviewed: count(Facet::Reviewed, &|r| vec![r.reviewed.to_string()]),
            bucket: count(Facet::Bucket, &|r| {
                r.buckets.iter().map(|b| b.as_str().to_owned()).collect()
            }),
            labelled: count(Facet::Labelled, &|r| {
                vec![
                    if r.labelled {
                        "labelled"
                    } else {
                        "needs_label"
                    }
                    .to_owned(),
                ]
            }),
        };
        let mut items: Vec<&ClipListItem> = index
            .rows
            .iter()
            .filter(|r| passes(r, Facet::None))
            .collect();
        let total = items.len() as u64;
        let nan_last = |x: Option<f32>| x.unwrap_or(f32::INFINITY);
        match sort_key {
            "margin" => items.sort_by(|a, b| nan_last(a.margin).total_cmp(&nan_last(b.margin))),
            "p_go" => {
                items.sort_by(|a, b| nan_last(a.factual_p_go).total_cmp(&nan_last(b.factual_p_go)))
            }
            "scenario" => items.sort_by_key(|r| (r.scenario, r.dataset.clone(), r.clip.clone())),
            // Least sure first: the factual P(go) nearest the decision threshold; clips the
            // model has not scored yet come last.
            "uncertain" => {
                let threshold = self.threshold();
                let doubt =
                    |r: &ClipListItem| nan_last(r.factual_p_go.map(|p| (p - threshold).abs()));
                items.sort_by(|a, b| doubt(a).total_cmp(&doubt(b)));
            }
            _ => {}
        }
        if descending {
            items.reverse();
        }
        Ok(ClipList {
            items: items
                .into_iter()
                .skip(offset)
                .take(limit)
                .cloned()
                .collect(),
            total,
            facets,
            model: choice.map(|c| c.model),
            operator,
        })
    }

    /// The list index for a model × operator, rebuilt when the store changed.
    async fn index(
        &self,
        choice: Option<&ModelChoice>,
        operator: Operator,
        iou_step: u8,
        view: &LabelView,
    ) -> Result<Arc<ClipIndex>> {
        let fingerprint = self.fingerprint().await?;
        let key = IndexKey {
            sha256: choice.map(|c| c.model.sha256.clone()).unwrap_or_default(),
            operator,
            iou_step,
            view: view.digest(),
        };
        if let Some(index) = self.list_cache.get(&key)
            && index.fingerprint == fingerprint
        {
            return Ok(index);
        }
        let iou_at = iou_of_step(iou_step);
        let mut rows = Vec::new();
        let labels: HashMap<(String, ClipId), ReviewLabel> = view
            .apply(db::reviews::all_labels(self.db().pool(), None).await?, None)
            .into_iter()
            .map(|(d, c, l)| ((d, c), l))
            .collect();
        for dataset in self.all_datasets().await? {
            let results = match choice {
                Some(c) if c.attention => {
                    db::results::attention_results(
                        self.db().pool(),
                        dataset.id,
                        &c.model.sha256,
                        None,
                        self.threshold(),
                    )
                    .await?
                }
                Some(c) => {
                    db::results::window_results(
                        self.db().pool(),
                        dataset.id,
                        &c.model.sha256,
                        operator,
                        None,
                        self.threshold(),
                    )
                    .await?
                }
                None => Vec::new(),
            };
            let mut by_clip: HashMap<&ClipId, Vec<WindowResult>> = HashMap::new();
            for r in &results {
                by_clip.entry(&r.clip).or_default().push(r.clone());
            }
            for loaded in &dataset.clips {
                let clip = &loaded.clip;
                let label = labels.get(&(dataset.name.clone(), clip.id.clone()));
                let truth = effective_risk(clip, label);
                // Without ground truth (footage nobody labelled) there is nothing to judge the
                // model's answer against: no verdict, no bucket, until someone labels it.
                let labelled = clip.is_labelled() || label.is_some();
                let judged_frame = judged_frame_labelled(clip, label);
                let windows = by_clip.get(&clip.id).map(Vec::as_slice).unwrap_or_default();
                let (judged_window, judged) = judge_clip(
                    clip,
                    label,
                    windows,
                    judged_frame,
                    |r| r.window.end_frame,
                    |r| judge(clip, r, &truth, label, iou_at, self.threshold()),
                );
                rows.push(ClipListItem {
                    id: loaded.key,
                    dataset: dataset.name.clone(),
                    clip: clip.id.clone(),
                    scenario: clip.scenario,
                    split: loaded.split,
                    cause: label.map(|l| l.state.cause).or(clip.cause),
                    labelled,
                    verdict: judged.as_ref().map(|j| j.verdict),
                    margin: judged_window.and_then(|r| decision::margin(&r.scores)),
                    factual_p_go: judged_window.and_then(|r| r.factual_p_go),
                    predicted: judged_window.and_then(|r| r.predicted),
                    risk_objects: truth,
                    reviewed: label.is_some(),
                    buckets: judged.map(|j| j.buckets).unwrap_or_else(|| {
                        label
                            .filter(|l| disagrees(clip, l))
                            .map(|_| vec![Bucket::DisagreesWithReview])
                            .unwrap_or_default()
                    }),
                    thumbnail: frame_url(loaded.key, judged_frame),
                });
            }
        }
        let index = Arc::new(ClipIndex { fingerprint, rows });
        self.list_cache.insert(key, index.clone());
        Ok(index)
    }

    /// `GET /api/clips/{id}`: the clip with its ground truth, label and the selected model ×
    /// operator's results (scored now when there are none and the model is served).
    pub async fn clip_detail(
        &self,
        key: ClipKey,
        model: Option<&str>,
        operator: Option<Operator>,
        payer: super::whatif::Payer<'_>,
    ) -> Result<Arc<ClipDetail>> {
        // The key names what the selector resolves to, so spellings of one model share it.
        let resolved = match self.choose_model(model).await {
            Ok(choice) => Some((choice.model.sha256.clone(), choice.operator(operator))),
            Err(Error::Unavailable(_)) if model.is_none() => None,
            Err(e) => return Err(e),
        };
        let cache_key: DetailKey = match resolved {
            Some((sha256, operator)) => (key, Some(sha256), Some(operator)),
            None => (key, None, None),
        };
        let before = self.fingerprint().await?;
        if let Some((fingerprint, detail)) = self.detail_cache.get(&cache_key)
            && fingerprint == before
        {
            return Ok(detail);
        }
        let detail = Arc::new(self.build_clip_detail(key, model, operator, payer).await?);
        // Cache only what nothing changed under: a detail that scored its clip is rebuilt on
        // the next request, against the new fingerprint.
        if self.fingerprint().await? == before {
            self.detail_cache
                .insert(cache_key, (before, detail.clone()));
        }
        Ok(detail)
    }

    /// The detail's judgement: the list's verdict and margin at the list's default IoU (0.5),
    /// by the same rule ([`judge_clip`]).
    pub(crate) fn detail_judgement(
        &self,
        clip: &Clip,
        label: Option<&ReviewLabel>,
        windows: &[WindowScores],
    ) -> ClipJudgement {
        let labelled_frame = judged_frame_labelled(clip, label);
        let truth = effective_risk(clip, label);
        let iou_at = iou_of_step(IOU_STEPS / 2);
        let as_result = |w: &WindowScores| WindowResult {
            clip: clip.id.clone(),
            window: w.window,
            factual_p_go: Some(w.factual_p_go),
            scores: w.scores.clone(),
            predicted: w.abstaining_risk_object,
        };
        let (window, judged) = judge_clip(
            clip,
            label,
            windows,
            labelled_frame,
            |w| w.window.end_frame,
            |w| judge(clip, &as_result(w), &truth, label, iou_at, self.threshold()),
        );
        ClipJudgement {
            frame: window.map_or(labelled_frame, |w| w.window.end_frame),
            labelled_frame,
            labelled: clip.is_labelled() || label.is_some(),
            verdict: judged.map(|j| j.verdict),
            margin: window.and_then(|w| decision::margin(&w.scores)),
            predicted: window.and_then(|w| w.abstaining_risk_object),
        }
    }

    async fn build_clip_detail(
        &self,
        key: ClipKey,
        model: Option<&str>,
        operator: Option<Operator>,
        payer: super::whatif::Payer<'_>,
    ) -> Result<ClipDetail> {
        let (dataset, index) = self.clip(key).await?;
        let loaded: &LoadedClip = &dataset.clips[index];
        let clip = &loaded.clip;
        let label = db::reviews::get_label(self.db().pool(), &dataset.name, &clip.id).await?;
        let choice = match self.choose_model(model).await {
            Ok(c) => Some(c),
            Err(Error::Unavailable(_)) if model.is_none() => None,
            Err(e) => return Err(e),
        };
        let frames_missing = frames_missing(loaded).await;
        let mut results = None;
        let mut window_len = 3;
        if let Some(choice) = &choice {
            let operator = choice.operator(operator);
            let mut passes =
                super::scoring::stored_by_window(self.db(), key, &choice.model.sha256, operator)
                    .await?;
            // Without its frames a clip cannot be scored: show what is stored (and say why
            // the pictures are missing) instead of failing the whole view.
            if passes.is_empty()
                && frames_missing.is_none()
                && let Some(served) = &choice.served
            {
                match self.score_clip(loaded, served, operator, payer).await {
                    Ok(_) | Err(Error::Busy) => {}
                    Err(e) => return Err(e),
                }
                passes = super::scoring::stored_by_window(
                    self.db(),
                    key,
                    &choice.model.sha256,
                    operator,
                )
                .await?;
            }
            if let Some(served) = &choice.served {
                window_len = served.handle.model().window_frames as u32;
            }
            if let Some(provenance) = provenance(&passes, &choice.model, operator) {
                let windows = window_scores(&passes, choice.attention, self.threshold());
                if let Some(w) = windows.first() {
                    window_len = w.window.len;
                }
                let judgement = self.detail_judgement(clip, label.as_ref(), &windows);
                results = Some(ClipResults {
                    provenance,
                    stale: choice.stale,
                    attention: choice.attention,
                    threshold: self.threshold(),
                    windows,
                    judgement,
                });
            }
        }
        let registered = db::runs::list_models(self.db().pool()).await?;
        let available = db::results::clip_methods(self.db().pool(), key)
            .await?
            .into_iter()
            .map(|(sha, op)| {
                let name = registered.iter().find(|m| m.sha256 == sha).map_or_else(
                    || sha.get(..12).unwrap_or(&sha).to_owned(),
                    |m| m.name.clone(),
                );
                (ModelRef { name, sha256: sha }, op)
            })
            .collect();
        Ok(ClipDetail {
            id: key,
            dataset: dataset.name.clone(),
            clip: clip.id.clone(),
            scenario: clip.scenario,
            split: loaded.split,
            fps: loaded.fps,
            image_width: loaded.image_size.width,
            image_height: loaded.image_size.height,
            frames: clip
                .frames
                .iter()
                .map(|f| FrameInfo {
                    index: f.index,
                    timestamp_s: f.timestamp_s,
                    url: frame_url(key, f.index),
                    behaviour: f.behaviour,
                    ego_speed_mps: f.ego.map(|e| e.speed_mps),
                })
                .collect(),
            tracks: clip.tracks.iter().map(track_info).collect(),
            labelled_window: clip.labelled_window,
            ground_truth: GroundTruth {
                risk_objects: clip.risk_objects.clone(),
                cause: clip.cause,
                counterfactuals: clip.counterfactuals.clone(),
                tracks: clip
                    .ground_truth
                    .as_ref()
                    .map(|gt| gt.tracks.iter().map(track_info).collect()),
                risk_tracks: shown_risk_tracks(clip),
            },
            tracking: dataset.tracking.clone(),
            label,
            results,
            available,
            window_len,
            frames_missing,
        })
    }
}

fn track_info(t: &Track) -> TrackInfo {
    TrackInfo {
        id: t.id,
        category: t.category,
        boxes: t.boxes.clone(),
    }
}

/// An enum value as the API spells it (`crossing_vehicle`, `test`), for facet keys.
fn api_text<T: serde::Serialize>(value: &T) -> String {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::String(s)) => s,
        Ok(other) => other.to_string(),
        Err(_) => String::new(),
    }
}

// --- Clip names (issue 25) ------------------------------------------------------------------

impl Service {
    /// `GET /api/datasets/{dataset}/clips/{name}`: the store key of clip `name` of data set
    /// `dataset`. A name that is not a valid clip id can name no clip, so it is a 404 too
    /// (never a 400: the explorer only asks what a URL it was given means).
    pub async fn clip_by_name(
        &self,
        dataset: &str,
        name: &str,
    ) -> Result<causeway_core::api::ClipRef> {
        let Some(row) = db::datasets::find(self.db().pool(), dataset).await? else {
            return Err(Error::NotFound(format!(
                "no data set named {dataset:?} is imported"
            )));
        };
        let missing = || Error::NotFound(format!("data set {dataset:?} has no clip {name:?}"));
        let clip = ClipId::parse(name).map_err(|_| missing())?;
        let key = db::clips::find(self.db().pool(), row.id, &clip)
            .await?
            .ok_or_else(missing)?;
        Ok(causeway_core::api::ClipRef {
            id: key,
            dataset: row.name,
            clip,
        })
    }
}

/// Why `loaded`'s pictures cannot be shown, when its first frame's file is not on disk: the
/// demo's own words when it removed them ([`crate::paths::FRAMES_REMOVED`] in the data set),
/// else the missing path. One `stat` per detail (the detail is cached).
async fn frames_missing(loaded: &LoadedClip) -> Option<String> {
    let first = loaded.clip.frames.first()?;
    let path = causeway_core::io::clip_dir(&loaded.root, &loaded.clip.id).join(&first.image);
    if tokio::fs::metadata(&path).await.is_ok() {
        return None;
    }
    let marker = loaded.root.join(crate::paths::FRAMES_REMOVED);
    Some(match tokio::fs::read_to_string(&marker).await {
        Ok(text) => format!(
            "The pictures of this {} clip are not on disk. {}",
            loaded.split.as_str(),
            text.split_whitespace().collect::<Vec<_>>().join(" ")
        ),
        Err(_) => format!(
            "The pictures of this clip are not on disk: {} is missing.",
            path.display()
        ),
    })
}

#[cfg(test)]
mod tests {
    use causeway_core::{
        Behaviour, Category, EgoState, Frame, FrameRange, GroundTruthTracks, TrackBox,
    };

    use super::*;

    fn track(id: u32, bbox: [f32; 4]) -> Track {
        Track {
            id: TrackId(id),
            category: Category::Vehicle,
            boxes: (0..3)
                .map(|frame| TrackBox {
                    frame,
                    bbox,
                    visibility: 1.0,
                    score: None,
                })
                .collect(),
        }
    }

    /// A tracked clip: the ground truth's risk track 1 sits at [10,10,30,30]; the tracker's
    /// track 1 (same number, another object) is far away, its track 2 covers the risk box.
    fn tracked_clip() -> Clip {
        Clip {
            id: ClipId::parse("tracked").expect("clip id"),
            scenario: Scenario::CrossingVehicle,
            cause: Some(Cause::Object),
            labelled_window: Some(FrameRange { start: 0, end: 2 }),
            risk_objects: vec![TrackId(1)],
            frames: (0..3)
                .map(|index| Frame {
                    index,
                    timestamp_s: f64::from(index) / 3.0,
                    image: format!("frames/{index:06}.jpg"),
                    ego: Some(EgoState {
                        speed_mps: 0.0,
                        yaw_rate_rps: 0.0,
                        x_m: 0.0,
                        y_m: 0.0,
                        heading_rad: 0.0,
                    }),
                    behaviour: Some(Behaviour::Stop),
                    bev: Vec::new(),
                })
                .collect(),
            tracks: vec![
                track(1, [200.0, 10.0, 220.0, 30.0]),
                track(2, [11.0, 10.0, 31.0, 30.0]),
            ],
            counterfactuals: Vec::new(),
            ground_truth: Some(GroundTruthTracks {
                tracks: vec![track(1, [10.0, 10.0, 30.0, 30.0])],
            }),
        }
    }

    fn predicting(track: u32) -> WindowResult {
        WindowResult {
            clip: ClipId::parse("tracked").expect("clip id"),
            window: WindowRef {
                end_frame: 2,
                len: 3,
            },
            factual_p_go: Some(0.1),
            scores: vec![
                TrackScore {
                    track: TrackId(1),
                    p_go_removed: if track == 1 { 0.9 } else { 0.2 },
                },
                TrackScore {
                    track: TrackId(2),
                    p_go_removed: if track == 2 { 0.9 } else { 0.2 },
                },
            ],
            predicted: Some(TrackId(track)),
        }
    }

    #[test]
    fn on_a_tracked_clip_the_verdict_compares_boxes_never_ids() {
        let clip = tracked_clip();
        let truth = effective_risk(&clip, None);
        let same_number = judge(&clip, &predicting(1), &truth, None, 0.5, 0.5);
        assert_eq!(same_number.verdict, Verdict::Wrong);
        let covering = judge(&clip, &predicting(2), &truth, None, 0.5, 0.5);
        assert_eq!(covering.verdict, Verdict::Correct);
        assert_eq!(shown_risk_tracks(&clip), vec![TrackId(2)]);
    }

    /// A 10-frame clip stopping in frames 4–9 whose risk object (track 5) is visible in frames
    /// 0–6 only: the labelled window's judged frame (9) does not show it.
    fn cause_leaves_the_frame() -> Clip {
        let mut clip = tracked_clip();
        clip.ground_truth = None;
        clip.labelled_window = Some(FrameRange { start: 4, end: 9 });
        clip.frames = (0..10)
            .map(|index| Frame {
                behaviour: Some(if index >= 4 {
                    Behaviour::Stop
                } else {
                    Behaviour::Go
                }),
                index,
                ..clip.frames[0].clone()
            })
            .collect();
        let mut risk = track(5, [10.0, 10.0, 30.0, 30.0]);
        risk.boxes = (0..=6)
            .map(|frame| TrackBox {
                frame,
                ..risk.boxes[0]
            })
            .collect();
        clip.tracks = vec![risk, track(6, [100.0, 10.0, 130.0, 30.0])];
        clip.risk_objects = vec![TrackId(5)];
        clip
    }

    #[test]
    fn the_verdict_skips_windows_where_the_labelled_cause_is_not_visible() {
        let clip = cause_leaves_the_frame();
        assert_eq!(judged_frame(&clip), 9);
        // Frames 7–9 do not show track 5: the nearest earlier sample is frame 6.
        assert_eq!(verdict_frame(&clip, 9, 2..10), Some(6));
        // Frames before the stop are no samples (they are `go`): nothing earlier than 4.
        assert!(!is_ground_truth_sample(&clip, 3));
        assert_eq!(verdict_frame(&clip, 3, 2..10), Some(4));
        // Scored only where the cause is out of view: no sample, no verdict (as the table).
        assert_eq!(verdict_frame(&clip, 9, 7..10), None);
        // A reviewer who names track 6 (visible everywhere) is judged at the labelled frame.
        let mut relabelled = clip.clone();
        relabelled.tracks[1].boxes = (0..10)
            .map(|frame| TrackBox {
                frame,
                ..relabelled.tracks[1].boxes[0]
            })
            .collect();
        relabelled.risk_objects = vec![TrackId(6)];
        assert_eq!(verdict_frame(&relabelled, 9, 2..10), Some(9));
    }

    #[test]
    fn a_clip_without_risk_objects_is_judged_at_its_labelled_frame() {
        let mut clip = cause_leaves_the_frame();
        clip.risk_objects.clear();
        clip.cause = Some(Cause::TrafficLight);
        assert_eq!(verdict_frame(&clip, 9, 7..10), Some(9));
    }
}
