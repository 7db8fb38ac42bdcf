//! Multi-object tracking metrics: HOTA (with DetA, AssA, LocA), CLEAR MOT (MOTA, MOTP, ID
//! switches) and the identity metrics (IDF1, IDP, IDR), for scoring a tracker's tracks against
//! a clip's ground-truth tracks. `docs/metrics.md` ("Tracking metrics") is the prose.
//!
//! Why it is shaped so:
//! * **TrackEval is the definition.** Every number is what TrackEval (`trackeval==1.3.0`,
//!   `MotChallenge2DBox` with the `HOTA`, `CLEAR` and `Identity` metrics) reports for the same
//!   boxes, to the last digits: the same IoU formula in float64 on the boxes a MOTChallenge text
//!   file would hold (`x, y, w, h`, so `x2 = x + (x2 − x)`), the same α grid
//!   (`np.arange(0.05, 0.99, 0.05)`), the same ε-tolerant comparisons, the same per-frame
//!   Hungarian matchings, and the same tie-breaking among equally good matchings (see
//!   [`linear_sum_assignment`]). `server/tests/tracking_metrics_parity.rs` checks this against
//!   TrackEval and py-motmetrics on simulated clips. That is also why the IoU here is float64 and
//!   not [`crate::metrics::iou`] (float32): a one-ulp difference flips `IoU ≥ α` on boxes that
//!   sit on a threshold, and the numbers would stop agreeing with the reference.
//! * **Per category.** A ground-truth track and a predicted track can only match when their
//!   categories agree: each category of a clip is evaluated as its own TrackEval sequence, and
//!   [`TrackingTally::summary`] combines them by summing counts (TrackEval's detection-averaged
//!   `COMBINED_SEQ`). [`TrackingOptions::class_agnostic`] evaluates all categories as one class;
//!   [`TrackingTally::class_averaged_summary`] gives the per-class mean instead.
//! * **A tally, not a score.** Metrics are ratios of sums over frames and clips, and a mean of
//!   per-clip ratios is not the ratio of the sums. So a clip yields a [`TrackingTally`] of the
//!   integer counts and float sums TrackEval combines sequences with (per α for HOTA); tallies
//!   [`merge`](TrackingTally::merge) over clips (per scenario, per data set: the caller's
//!   choice) and are finalised once by [`TrackingTally::summary`]. A ratio with nothing to
//!   count is `None`, never NaN.
//! * **Distractors.** The simulator labels heavily occluded and tiny objects that no detector
//!   could see. [`TrackingOptions`] can mark ground-truth boxes below a height or visibility as
//!   ignored; a prediction that the MOTChallenge preprocessing matches to an ignored box (IoU ≥
//!   0.5, Hungarian over all ground truth of the frame) is dropped with it, neither TP nor FP.
//!   Off by default.
//! * Nothing here panics or produces NaN, whatever the boxes (NaN, inverted, zero-sized: IoU 0),
//!   duplicate ids (a track id's first box in a frame wins) or empty inputs.

use std::cmp::Ordering;
use std::collections::{BTreeMap, BTreeSet};

use serde::{Deserialize, Serialize};

use crate::dataset::{Category, Track, TrackBox};

/// Number of HOTA localisation thresholds α.
pub const ALPHA_COUNT: usize = 19;
/// CLEAR MOT's IoU threshold for a match (TrackEval's `THRESHOLD`).
pub const CLEAR_THRESHOLD: f64 = 0.5;
/// The identity metrics' IoU threshold for a potential match.
pub const IDENTITY_THRESHOLD: f64 = 0.5;
/// The IoU at which MOTChallenge's preprocessing takes a prediction for an ignored box.
pub const DISTRACTOR_THRESHOLD: f64 = 0.5;

/// `np.finfo('float').eps`, TrackEval's tolerance in its threshold comparisons.
const EPS: f64 = f64::EPSILON;

/// HOTA's α grid: 0.05, 0.10, …, 0.95, computed as `np.arange(0.05, 0.99, 0.05)` does
/// (`0.05 + i · 0.05`, so the third is 0.15000000000000002 as in TrackEval).
pub fn hota_alphas() -> [f64; ALPHA_COUNT] {
    std::array::from_fn(|i| 0.05 + i as f64 * 0.05)
}

/// How to evaluate. The default: per category, every ground-truth box counts.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackingOptions {
    /// Let a ground-truth and a predicted track match whatever their categories (one class).
    pub class_agnostic: bool,
    /// Ignore ground-truth boxes less than this many pixels high (`y2 − y1`).
    pub min_gt_height: Option<f32>,
    /// Ignore ground-truth boxes with a visibility below this.
    pub min_gt_visibility: Option<f32>,
}

impl TrackingOptions {
    /// Is this ground-truth box ignored (a distractor)? A NaN height or visibility counts as
    /// below any threshold.
    pub fn ignores(&self, b: &TrackBox) -> bool {
        let below =
            |value: f32, min: f32| matches!(value.partial_cmp(&min), None | Some(Ordering::Less));
        let height = b.bbox[3] - b.bbox[1];
        self.min_gt_height.is_some_and(|min| below(height, min))
            || self
                .min_gt_visibility
                .is_some_and(|min| below(b.visibility, min))
    }
}

/// HOTA's sums for one class, per α (index `a` is α = [`hota_alphas`]`()[a]`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HotaTally {
    pub tp: [u64; ALPHA_COUNT],
    #[serde(rename = "fn")]
    pub fn_: [u64; ALPHA_COUNT],
    pub fp: [u64; ALPHA_COUNT],
    /// Σ IoU of the true positives.
    pub loc_sum: [f64; ALPHA_COUNT],
    /// Σ over (gt id, predicted id) pairs of TPA · A(pair), A = TPA / (TPA + FNA + FPA): AssA's
    /// numerator, so that AssA = `ass_a_sum / TP`.
    pub ass_a_sum: [f64; ALPHA_COUNT],
    /// Σ TPA · TPA / |gt id|: AssRe's numerator.
    pub ass_re_sum: [f64; ALPHA_COUNT],
    /// Σ TPA · TPA / |predicted id|: AssPr's numerator.
    pub ass_pr_sum: [f64; ALPHA_COUNT],
}

/// CLEAR MOT's counts for one class.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClearTally {
    pub tp: u64,
    #[serde(rename = "fn")]
    pub fn_: u64,
    pub fp: u64,
    pub id_switches: u64,
    /// Mostly tracked (> 80 % of its boxes matched), partly tracked (≥ 20 %), mostly lost.
    pub mt: u64,
    pub pt: u64,
    pub ml: u64,
    /// Fragmentations: times a ground-truth track's matched run restarts.
    pub frag: u64,
    /// Σ IoU of the matches (MOTP's numerator).
    pub motp_sum: f64,
}

/// The identity metrics' counts for one class.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentityTally {
    pub idtp: u64,
    pub idfn: u64,
    pub idfp: u64,
}

/// Everything one class (category) contributes, summed over the clips merged into it.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassTally {
    /// `None` for a class-agnostic evaluation ([`TrackingOptions::class_agnostic`]).
    pub category: Option<Category>,
    /// Clips in which the class had a ground-truth or predicted track.
    pub sequences: u64,
    /// Ground-truth and predicted boxes and ids that were evaluated (after ignoring).
    pub gt_dets: u64,
    pub pred_dets: u64,
    pub gt_ids: u64,
    pub pred_ids: u64,
    pub hota: HotaTally,
    pub clear: ClearTally,
    pub identity: IdentityTally,
}

/// The sums behind every tracking metric, per class, for one clip or many.
/// `classes` is sorted by category (`None` first) with one entry per category.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackingTally {
    pub classes: Vec<ClassTally>,
}

/// The finalised metrics. Ratios are in `[0, 1]` (MOTA and MODA ≤ 1, possibly negative) and
/// `None` where there is nothing to count; counts are sums.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TrackingSummary {
    /// Mean over α of √(DetA_α · AssA_α). `None` without any box at all.
    pub hota: Option<f64>,
    /// Mean over α of TP / (TP + FN + FP).
    pub deta: Option<f64>,
    /// Mean over α of AssA_α (0 at an α without TP). `None` without any TP.
    pub assa: Option<f64>,
    /// Mean over α of the TPs' mean IoU (1 at an α without TP, as TrackEval). `None`
    /// without any TP.
    pub loca: Option<f64>,
    pub detre: Option<f64>,
    pub detpr: Option<f64>,
    pub assre: Option<f64>,
    pub asspr: Option<f64>,
    /// (TP − FP − IDSW) / ground-truth boxes. `None` without ground truth.
    pub mota: Option<f64>,
    /// (TP − FP) / ground-truth boxes.
    pub moda: Option<f64>,
    /// Mean IoU of the CLEAR matches (TrackEval's MOTP; py-motmetrics reports 1 − this).
    pub motp: Option<f64>,
    pub idf1: Option<f64>,
    pub idp: Option<f64>,
    pub idr: Option<f64>,
    pub tp: u64,
    #[serde(rename = "fn")]
    pub fn_: u64,
    pub fp: u64,
    pub id_switches: u64,
    pub mt: u64,
    pub pt: u64,
    pub ml: u64,
    pub frag: u64,
    pub idtp: u64,
    pub idfn: u64,
    pub idfp: u64,
    pub gt_dets: u64,
    pub pred_dets: u64,
    pub gt_ids: u64,
    pub pred_ids: u64,
}

/// [`evaluate_clip_with`] with the default options: per category, no box ignored.
pub fn evaluate_clip(gt: &[Track], pred: &[Track]) -> TrackingTally {
    evaluate_clip_with(gt, pred, &TrackingOptions::default())
}

/// The tally of one clip: `gt` the ground-truth tracks, `pred` the tracker's. Frames are the
/// boxes' own `frame` numbers; a frame without boxes contributes nothing to any metric, so the
/// clip's frame count is not needed.
pub fn evaluate_clip_with(
    gt: &[Track],
    pred: &[Track],
    options: &TrackingOptions,
) -> TrackingTally {
    let mut tally = TrackingTally::default();
    tally.add_clip(gt, pred, options);
    tally
}

impl TrackingTally {
    /// Adds one clip (see [`evaluate_clip_with`]).
    pub fn add_clip(&mut self, gt: &[Track], pred: &[Track], options: &TrackingOptions) {
        let classes: BTreeSet<Option<Category>> = gt
            .iter()
            .chain(pred)
            .map(|t| (!options.class_agnostic).then_some(t.category))
            .collect();
        for class in classes {
            let sequence = Sequence::build(&of_class(gt, class), &of_class(pred, class), options);
            let mut tally = ClassTally {
                category: class,
                sequences: 1,
                gt_dets: sequence.gt_dets(),
                pred_dets: sequence.pred_dets(),
                gt_ids: sequence.gt_ids as u64,
                pred_ids: sequence.pred_ids as u64,
                ..ClassTally::default()
            };
            sequence.hota(&mut tally.hota);
            sequence.clear(&mut tally.clear);
            sequence.identity(&mut tally.identity);
            self.merge_class(&tally);
        }
    }

    /// Adds another tally (other clips) to this one.
    pub fn merge(&mut self, other: &TrackingTally) {
        for class in &other.classes {
            self.merge_class(class);
        }
    }

    fn merge_class(&mut self, class: &ClassTally) {
        match self
            .classes
            .binary_search_by(|c| c.category.cmp(&class.category))
        {
            Ok(i) => {
                if let Some(mine) = self.classes.get_mut(i) {
                    mine.add(class);
                }
            }
            Err(i) => self.classes.insert(i, class.clone()),
        }
    }

    /// Nothing was evaluated (no track in any clip).
    pub fn is_empty(&self) -> bool {
        self.classes.is_empty()
    }

    /// The metrics over every class and clip: counts summed, as TrackEval combines sequences
    /// (and its detection-averaged class combination).
    pub fn summary(&self) -> TrackingSummary {
        let mut all = ClassTally::default();
        for class in &self.classes {
            all.add(class);
        }
        all.summary()
    }

    /// The metrics of each class (category; `None` when class-agnostic), in `classes` order.
    pub fn per_class(&self) -> Vec<(Option<Category>, TrackingSummary)> {
        self.classes
            .iter()
            .map(|c| (c.category, c.summary()))
            .collect()
    }

    /// Every ratio the mean of the classes' ratios (over the classes where it is defined),
    /// counts summed: TrackEval's class-averaged combination, except that a class where a
    /// ratio has nothing to count is left out of its mean rather than counted as 0.
    pub fn class_averaged_summary(&self) -> TrackingSummary {
        let per: Vec<TrackingSummary> = self.classes.iter().map(ClassTally::summary).collect();
        let mean = |f: fn(&TrackingSummary) -> Option<f64>| {
            let values: Vec<f64> = per.iter().filter_map(f).collect();
            (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
        };
        TrackingSummary {
            hota: mean(|s| s.hota),
            deta: mean(|s| s.deta),
            assa: mean(|s| s.assa),
            loca: mean(|s| s.loca),
            detre: mean(|s| s.detre),
            detpr: mean(|s| s.detpr),
            assre: mean(|s| s.assre),
            asspr: mean(|s| s.asspr),
            mota: mean(|s| s.mota),
            moda: mean(|s| s.moda),
            motp: mean(|s| s.motp),
            idf1: mean(|s| s.idf1),
            idp: mean(|s| s.idp),
            idr: mean(|s| s.idr),
            ..self.summary()
        }
    }
}

impl ClassTally {
    fn add(&mut self, o: &ClassTally) {
        let add = |a: &mut u64, b: u64| *a = a.saturating_add(b);
        let add_all = |a: &mut [u64; ALPHA_COUNT], b: &[u64; ALPHA_COUNT]| {
            a.iter_mut()
                .zip(b)
                .for_each(|(a, b)| *a = a.saturating_add(*b));
        };
        let add_f = |a: &mut [f64; ALPHA_COUNT], b: &[f64; ALPHA_COUNT]| {
            a.iter_mut().zip(b).for_each(|(a, b)| *a += b);
        };
        add(&mut self.sequences, o.sequences);
        add(&mut self.gt_dets, o.gt_dets);
        add(&mut self.pred_dets, o.pred_dets);
        add(&mut self.gt_ids, o.gt_ids);
        add(&mut self.pred_ids, o.pred_ids);
        let (h, oh) = (&mut self.hota, &o.hota);
        add_all(&mut h.tp, &oh.tp);
        add_all(&mut h.fn_, &oh.fn_);
        add_all(&mut h.fp, &oh.fp);
        add_f(&mut h.loc_sum, &oh.loc_sum);
        add_f(&mut h.ass_a_sum, &oh.ass_a_sum);
        add_f(&mut h.ass_re_sum, &oh.ass_re_sum);
        add_f(&mut h.ass_pr_sum, &oh.ass_pr_sum);
        let (c, oc) = (&mut self.clear, &o.clear);
        add(&mut c.tp, oc.tp);
        add(&mut c.fn_, oc.fn_);
        add(&mut c.fp, oc.fp);
        add(&mut c.id_switches, oc.id_switches);
        add(&mut c.mt, oc.mt);
        add(&mut c.pt, oc.pt);
        add(&mut c.ml, oc.ml);
        add(&mut c.frag, oc.frag);
        c.motp_sum += oc.motp_sum;
        let (i, oi) = (&mut self.identity, &o.identity);
        add(&mut i.idtp, oi.idtp);
        add(&mut i.idfn, oi.idfn);
        add(&mut i.idfp, oi.idfp);
    }

    /// TrackEval's `_compute_final_fields` of HOTA, CLEAR and Identity on the summed counts.
    pub fn summary(&self) -> TrackingSummary {
        let h = &self.hota;
        let c = &self.clear;
        let id = &self.identity;
        let ratio = |num: f64, den: f64| num / den.max(1.0);
        let per_alpha =
            |f: &dyn Fn(usize) -> f64| mean(&std::array::from_fn::<f64, ALPHA_COUNT, _>(f));
        let tp = |a: usize| h.tp[a] as f64;
        let deta_a = |a: usize| ratio(tp(a), tp(a) + h.fn_[a] as f64 + h.fp[a] as f64);
        let assa_a = |a: usize| ratio(h.ass_a_sum[a], tp(a));
        // Saturating: a deserialised tally may hold anything.
        let total = |xs: &[u64]| xs.iter().fold(0u64, |s, x| s.saturating_add(*x));
        let any_box = total(&[h.tp[0], h.fn_[0], h.fp[0]]) > 0;
        let any_gt = total(&[h.tp[0], h.fn_[0]]) > 0;
        let any_pred = total(&[h.tp[0], h.fp[0]]) > 0;
        // TP only shrinks as α grows (the same matching, a stricter mask).
        let any_tp = h.tp[0] > 0;
        let some = |cond: bool, f: &dyn Fn(usize) -> f64| cond.then(|| per_alpha(f));

        let any_clear_gt = total(&[c.tp, c.fn_]) > 0;
        let gt_dets = c.tp as f64 + c.fn_ as f64;
        let (idtp, idfn, idfp) = (id.idtp as f64, id.idfn as f64, id.idfp as f64);
        TrackingSummary {
            hota: some(any_box, &|a| (deta_a(a) * assa_a(a)).sqrt()),
            deta: some(any_box, &deta_a),
            assa: some(any_tp, &assa_a),
            loca: some(any_tp, &|a| h.loc_sum[a].max(1e-10) / tp(a).max(1e-10)),
            detre: some(any_gt, &|a| ratio(tp(a), tp(a) + h.fn_[a] as f64)),
            detpr: some(any_pred, &|a| ratio(tp(a), tp(a) + h.fp[a] as f64)),
            assre: some(any_tp, &|a| ratio(h.ass_re_sum[a], tp(a))),
            asspr: some(any_tp, &|a| ratio(h.ass_pr_sum[a], tp(a))),
            mota: any_clear_gt
                .then(|| ratio(c.tp as f64 - c.fp as f64 - c.id_switches as f64, gt_dets)),
            moda: any_clear_gt.then(|| ratio(c.tp as f64 - c.fp as f64, gt_dets)),
            motp: (c.tp > 0).then(|| ratio(c.motp_sum, c.tp as f64)),
            idf1: (total(&[id.idtp, id.idfn, id.idfp]) > 0)
                .then(|| ratio(idtp, idtp + 0.5 * idfp + 0.5 * idfn)),
            idp: (total(&[id.idtp, id.idfp]) > 0).then(|| ratio(idtp, idtp + idfp)),
            idr: (total(&[id.idtp, id.idfn]) > 0).then(|| ratio(idtp, idtp + idfn)),
            tp: c.tp,
            fn_: c.fn_,
            fp: c.fp,
            id_switches: c.id_switches,
            mt: c.mt,
            pt: c.pt,
            ml: c.ml,
            frag: c.frag,
            idtp: id.idtp,
            idfn: id.idfn,
            idfp: id.idfp,
            gt_dets: self.gt_dets,
            pred_dets: self.pred_dets,
            gt_ids: self.gt_ids,
            pred_ids: self.pred_ids,
        }
    }
}

/// `np.mean`: numpy's pairwise sum, divided by the length.
fn mean(values: &[f64]) -> f64 {
    np_sum(values) / values.len().max(1) as f64
}

/// numpy's sum of a contiguous float64 array (`pairwise_sum_DOUBLE`, which `ndarray.sum` uses
/// along a contiguous axis): below 8 elements in order, up to 128 with eight interleaved
/// accumulators, above that split in halves (at a multiple of 8).
fn np_sum(a: &[f64]) -> f64 {
    let n = a.len();
    if n < 8 {
        a.iter().fold(0.0, |s, x| s + x)
    } else if n <= 128 {
        let mut r = [0.0; 8];
        r.copy_from_slice(&a[..8]);
        let blocks = n - n % 8;
        for chunk in a[8..blocks].chunks_exact(8) {
            for (acc, x) in r.iter_mut().zip(chunk) {
                *acc += x;
            }
        }
        let mut res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for x in &a[blocks..] {
            res += x;
        }
        res
    } else {
        let half = n / 2;
        let half = half - half % 8;
        np_sum(&a[..half]) + np_sum(&a[half..])
    }
}

/// A box as TrackEval reads it from a MOTChallenge line: `x, y, w, h` in float64, then
/// `x2 = x + w`, `y2 = y + h`.
fn mot_box(b: [f32; 4]) -> [f64; 4] {
    let (x, y) = (f64::from(b[0]), f64::from(b[1]));
    let (w, h) = (f64::from(b[2]) - x, f64::from(b[3]) - y);
    [x, y, x + w, y + h]
}

/// TrackEval's `_calculate_box_ious` for one pair of `[x1, y1, x2, y2]` boxes: 0 where either
/// area or the union is ≤ ε, and for any non-finite coordinate.
fn box_iou(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    if !a.iter().chain(b).all(|v| v.is_finite()) {
        return 0.0;
    }
    let iw = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let ih = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    let intersection = iw * ih;
    let area_a = (a[2] - a[0]) * (a[3] - a[1]);
    let area_b = (b[2] - b[0]) * (b[3] - b[1]);
    let union = area_a + area_b - intersection;
    if area_a <= EPS || area_b <= EPS || union <= EPS {
        return 0.0;
    }
    intersection / union
}

/// Row-major IoU matrix, rows `gt`, columns `pred`.
fn similarity(gt: &[[f64; 4]], pred: &[[f64; 4]]) -> Vec<f64> {
    gt.iter()
        .flat_map(|g| pred.iter().map(move |p| box_iou(g, p)))
        .collect()
}

/// Minimum-cost assignment of a `rows × cols` row-major cost matrix: `min(rows, cols)`
/// (row, column) pairs sorted by row. `None` when the matrix has a NaN or −∞ entry, when no
/// complete assignment has a finite cost, or when `cost.len() != rows · cols`.
///
/// Written by hand rather than taken from a crate, as a line-by-line port of SciPy 1.17's
/// `linear_sum_assignment` (`rectangular_lsap.cpp`: Crouse's shortest augmenting path, the
/// Jonker–Volgenant family), because TrackEval and py-motmetrics call SciPy's, and where several
/// matchings are equally good (identical IoUs are common with synthetic boxes), which one is
/// returned changes MOTA, IDSW and HOTA's TP counts. A port returns SciPy's choice; `pathfinding`'s
/// Kuhn–Munkres (the one the tracker uses) needs integer weights and breaks ties its own way,
/// and `lapjv` wants a square matrix and another `ndarray`.
pub fn linear_sum_assignment(
    cost: &[f64],
    rows: usize,
    cols: usize,
) -> Option<Vec<(usize, usize)>> {
    if rows.checked_mul(cols) != Some(cost.len()) {
        return None;
    }
    if rows == 0 || cols == 0 {
        return Some(Vec::new());
    }
    if cost.iter().any(|c| c.is_nan() || *c == f64::NEG_INFINITY) {
        return None;
    }
    // A tall matrix is solved transposed, as SciPy does.
    let transpose = cols < rows;
    let (nr, nc) = if transpose {
        (cols, rows)
    } else {
        (rows, cols)
    };
    let c: Vec<f64> = if transpose {
        let mut t = vec![0.0; nr * nc];
        for i in 0..rows {
            for j in 0..cols {
                t[j * rows + i] = cost[i * cols + j];
            }
        }
        t
    } else {
        cost.to_vec()
    };

    const NONE: usize = usize::MAX;
    let mut u = vec![0.0; nr];
    let mut v = vec![0.0; nc];
    let mut shortest = vec![f64::INFINITY; nc];
    let mut path = vec![NONE; nc];
    let mut col4row = vec![NONE; nr];
    let mut row4col = vec![NONE; nc];
    let mut sr = vec![false; nr];
    let mut sc = vec![false; nc];
    let mut remaining = vec![0usize; nc];

    for cur in 0..nr {
        // augmenting_path(): the shortest augmenting path from row `cur`.
        let mut min_val = 0.0;
        let mut num_remaining = nc;
        for (it, r) in remaining.iter_mut().enumerate() {
            // Reverse order, so that a constant matrix gives the identity (SciPy #11602).
            *r = nc - it - 1;
        }
        sr.fill(false);
        sc.fill(false);
        shortest.fill(f64::INFINITY);
        let mut i = cur;
        let sink = loop {
            let mut index = NONE;
            let mut lowest = f64::INFINITY;
            sr[i] = true;
            for (it, &j) in remaining[..num_remaining].iter().enumerate() {
                let r = min_val + c[i * nc + j] - u[i] - v[j];
                if r < shortest[j] {
                    path[j] = i;
                    shortest[j] = r;
                }
                // Among equal minima prefer a free column (a new sink), as SciPy does.
                if shortest[j] < lowest || (shortest[j] == lowest && row4col[j] == NONE) {
                    lowest = shortest[j];
                    index = it;
                }
            }
            min_val = lowest;
            if min_val == f64::INFINITY || index == NONE {
                return None;
            }
            let j = remaining[index];
            sc[j] = true;
            num_remaining -= 1;
            remaining[index] = remaining[num_remaining];
            if row4col[j] == NONE {
                break j;
            }
            i = row4col[j];
        };

        // Update the dual variables.
        u[cur] += min_val;
        for i in 0..nr {
            if sr[i] && i != cur {
                u[i] += min_val - shortest[col4row[i]];
            }
        }
        for j in 0..nc {
            if sc[j] {
                v[j] -= min_val - shortest[j];
            }
        }

        // Augment the previous solution along the path.
        let mut j = sink;
        loop {
            let i = path[j];
            row4col[j] = i;
            std::mem::swap(&mut col4row[i], &mut j);
            if i == cur {
                break;
            }
        }
    }

    let mut pairs: Vec<(usize, usize)> = if transpose {
        (0..nr).map(|t| (col4row[t], t)).collect()
    } else {
        (0..nr).map(|i| (i, col4row[i])).collect()
    };
    pairs.sort_unstable();
    Some(pairs)
}

/// Maximum-score matching: [`linear_sum_assignment`] of the negated scores (as TrackEval calls
/// `linear_sum_assignment(-score)`); no pairs if the solver refuses the matrix.
fn max_assignment(score: &[f64], rows: usize, cols: usize) -> Vec<(usize, usize)> {
    let negated: Vec<f64> = score.iter().map(|s| -s).collect();
    linear_sum_assignment(&negated, rows, cols).unwrap_or_default()
}

/// One frame after preprocessing: contiguous id indices and their IoUs.
#[derive(Debug)]
struct SeqFrame {
    gt: Vec<usize>,
    pred: Vec<usize>,
    /// `gt.len() × pred.len()`, row-major.
    sim: Vec<f64>,
}

impl SeqFrame {
    fn sim(&self, i: usize, j: usize) -> f64 {
        self.sim[i * self.pred.len() + j]
    }
}

/// One class of one clip as TrackEval's `get_preprocessed_seq_data` leaves it: distractors
/// and the predictions on them removed, ids relabelled `0..n` in increasing id order, the
/// frames with any box in increasing frame order.
#[derive(Debug)]
struct Sequence {
    frames: Vec<SeqFrame>,
    gt_ids: usize,
    pred_ids: usize,
}

/// A frame's boxes before preprocessing: (track id, box, ignored).
#[derive(Debug, Default)]
struct RawFrame {
    gt: Vec<(u32, [f64; 4], bool)>,
    pred: Vec<(u32, [f64; 4])>,
}

impl Sequence {
    fn build(gt: &[&Track], pred: &[&Track], options: &TrackingOptions) -> Sequence {
        let mut raw: BTreeMap<u32, RawFrame> = BTreeMap::new();
        for t in gt {
            for b in &t.boxes {
                let ignored = options.ignores(b);
                raw.entry(b.frame)
                    .or_default()
                    .gt
                    .push((t.id.0, mot_box(b.bbox), ignored));
            }
        }
        for t in pred {
            for b in &t.boxes {
                raw.entry(b.frame)
                    .or_default()
                    .pred
                    .push((t.id.0, mot_box(b.bbox)));
            }
        }
        for f in raw.values_mut() {
            // Rows in id order (the order the MOT files are written in); an id's first box in
            // a frame wins (stable sort, then dedup keeps the first).
            f.gt.sort_by_key(|d| d.0);
            f.gt.dedup_by_key(|d| d.0);
            f.pred.sort_by_key(|d| d.0);
            f.pred.dedup_by_key(|d| d.0);
            remove_distractors(f);
        }
        let gt_index: BTreeMap<u32, usize> =
            index_of(raw.values().flat_map(|f| f.gt.iter().map(|d| d.0)));
        let pred_index: BTreeMap<u32, usize> =
            index_of(raw.values().flat_map(|f| f.pred.iter().map(|d| d.0)));
        let frames = raw
            .into_values()
            .filter(|f| !f.gt.is_empty() || !f.pred.is_empty())
            .map(|f| {
                let gt_boxes: Vec<[f64; 4]> = f.gt.iter().map(|d| d.1).collect();
                let pred_boxes: Vec<[f64; 4]> = f.pred.iter().map(|d| d.1).collect();
                SeqFrame {
                    gt: f
                        .gt
                        .iter()
                        .filter_map(|d| gt_index.get(&d.0).copied())
                        .collect(),
                    pred: f
                        .pred
                        .iter()
                        .filter_map(|d| pred_index.get(&d.0).copied())
                        .collect(),
                    sim: similarity(&gt_boxes, &pred_boxes),
                }
            })
            .collect();
        Sequence {
            frames,
            gt_ids: gt_index.len(),
            pred_ids: pred_index.len(),
        }
    }

    fn gt_dets(&self) -> u64 {
        self.frames.iter().map(|f| f.gt.len() as u64).sum()
    }

    fn pred_dets(&self) -> u64 {
        self.frames.iter().map(|f| f.pred.len() as u64).sum()
    }

    /// TrackEval's `HOTA.eval_sequence`, accumulating its sums into `out`.
    fn hota(&self, out: &mut HotaTally) {
        let alphas = hota_alphas();
        let mut gt_count = vec![0.0f64; self.gt_ids];
        let mut pred_count = vec![0.0f64; self.pred_ids];
        // Σ over frames of the per-frame normalised similarity, per (gt id, pred id).
        let mut potential: BTreeMap<(usize, usize), f64> = BTreeMap::new();
        for f in &self.frames {
            let (rows, cols) = (f.gt.len(), f.pred.len());
            if rows > 0 && cols > 0 {
                // similarity.sum(1): numpy's pairwise sum of each contiguous row;
                // similarity.sum(0): rows added in order, except for a single column, which
                // numpy reduces as a contiguous vector.
                let row_sum: Vec<f64> = (0..rows)
                    .map(|i| 0.0 + np_sum(&f.sim[i * cols..(i + 1) * cols]))
                    .collect();
                let col_sum: Vec<f64> = if cols == 1 {
                    vec![0.0 + np_sum(&f.sim)]
                } else {
                    (0..cols)
                        .map(|j| (0..rows).fold(0.0, |s, i| s + f.sim(i, j)))
                        .collect()
                };
                for (i, &g) in f.gt.iter().enumerate() {
                    for (j, &p) in f.pred.iter().enumerate() {
                        let s = f.sim(i, j);
                        let denom = col_sum[j] + row_sum[i] - s;
                        if denom > EPS && s != 0.0 {
                            *potential.entry((g, p)).or_insert(0.0) += s / denom;
                        }
                    }
                }
            }
            f.gt.iter().for_each(|&g| gt_count[g] += 1.0);
            f.pred.iter().for_each(|&p| pred_count[p] += 1.0);
        }
        let alignment = |g: usize, p: usize| {
            let pm = potential.get(&(g, p)).copied().unwrap_or(0.0);
            pm / (gt_count[g] + pred_count[p] - pm)
        };

        let mut matches: BTreeMap<(usize, usize), [u32; ALPHA_COUNT]> = BTreeMap::new();
        for f in &self.frames {
            let (rows, cols) = (f.gt.len() as u64, f.pred.len() as u64);
            if rows == 0 || cols == 0 {
                for a in 0..ALPHA_COUNT {
                    out.fp[a] += cols;
                    out.fn_[a] += rows;
                }
                continue;
            }
            let score: Vec<f64> =
                f.gt.iter()
                    .enumerate()
                    .flat_map(|(i, &g)| f.pred.iter().enumerate().map(move |(j, &p)| (i, j, g, p)))
                    .map(|(i, j, g, p)| alignment(g, p) * f.sim(i, j))
                    .collect();
            let pairs = max_assignment(&score, f.gt.len(), f.pred.len());
            for (a, alpha) in alphas.iter().enumerate() {
                let matched: Vec<(usize, usize)> = pairs
                    .iter()
                    .copied()
                    .filter(|&(i, j)| f.sim(i, j) >= alpha - EPS)
                    .collect();
                let n = matched.len() as u64;
                out.tp[a] += n;
                out.fn_[a] += rows - n;
                out.fp[a] += cols - n;
                if n > 0 {
                    out.loc_sum[a] += matched.iter().fold(0.0, |s, &(i, j)| s + f.sim(i, j));
                    for &(i, j) in &matched {
                        matches
                            .entry((f.gt[i], f.pred[j]))
                            .or_insert([0; ALPHA_COUNT])[a] += 1;
                    }
                }
            }
        }
        for (&(g, p), counts) in &matches {
            for (a, &count) in counts.iter().enumerate() {
                if count == 0 {
                    continue;
                }
                let m = f64::from(count);
                let (gc, pc) = (gt_count[g], pred_count[p]);
                out.ass_a_sum[a] += m * (m / (gc + pc - m).max(1.0));
                out.ass_re_sum[a] += m * (m / gc.max(1.0));
                out.ass_pr_sum[a] += m * (m / pc.max(1.0));
            }
        }
    }

    /// TrackEval's `CLEAR.eval_sequence`: per frame, a Hungarian matching at IoU ≥ 0.5 that
    /// first keeps the previous frame's pairs (a bonus of 1000), then maximises the IoU sum.
    fn clear(&self, out: &mut ClearTally) {
        let n = self.gt_ids;
        let mut gt_count = vec![0u64; n];
        let mut matched_count = vec![0u64; n];
        let mut frag_count = vec![0u64; n];
        // The predicted id a gt id was last matched to (any frame before: IDSW)…
        let mut prev_pred: Vec<Option<usize>> = vec![None; n];
        // …and the one it was matched to in the last frame with both kinds of box (the
        // matching bonus). TrackEval does not reset it on frames with only one kind.
        let mut prev_step: Vec<Option<usize>> = vec![None; n];
        for f in &self.frames {
            let (rows, cols) = (f.gt.len(), f.pred.len());
            if rows == 0 {
                out.fp += cols as u64;
                continue;
            }
            if cols == 0 {
                out.fn_ += rows as u64;
                f.gt.iter().for_each(|&g| gt_count[g] += 1);
                continue;
            }
            let score: Vec<f64> = (0..rows)
                .flat_map(|i| (0..cols).map(move |j| (i, j)))
                .map(|(i, j)| {
                    let s = f.sim(i, j);
                    if s < CLEAR_THRESHOLD - EPS {
                        0.0
                    } else if prev_step[f.gt[i]] == Some(f.pred[j]) {
                        1000.0 + s
                    } else {
                        s
                    }
                })
                .collect();
            let pairs: Vec<(usize, usize)> = max_assignment(&score, rows, cols)
                .into_iter()
                .filter(|&(i, j)| score[i * cols + j] > EPS)
                .collect();
            for &(i, j) in &pairs {
                let (g, p) = (f.gt[i], f.pred[j]);
                if prev_pred[g].is_some_and(|q| q != p) {
                    out.id_switches += 1;
                }
            }
            f.gt.iter().for_each(|&g| gt_count[g] += 1);
            let was_tracked: Vec<bool> = prev_step.iter().map(Option::is_some).collect();
            prev_step.fill(None);
            for &(i, j) in &pairs {
                let (g, p) = (f.gt[i], f.pred[j]);
                matched_count[g] += 1;
                prev_pred[g] = Some(p);
                prev_step[g] = Some(p);
                if !was_tracked[g] {
                    frag_count[g] += 1;
                }
            }
            let m = pairs.len() as u64;
            out.tp += m;
            out.fn_ += rows as u64 - m;
            out.fp += cols as u64 - m;
            out.motp_sum += pairs.iter().fold(0.0, |s, &(i, j)| s + f.sim(i, j));
        }
        let (mut mt, mut pt_or_mt) = (0u64, 0u64);
        for (&count, &matched) in gt_count.iter().zip(&matched_count) {
            if count > 0 {
                let tracked = matched as f64 / count as f64;
                mt += u64::from(tracked > 0.8);
                pt_or_mt += u64::from(tracked >= 0.2);
            }
        }
        out.mt += mt;
        out.pt += pt_or_mt - mt;
        out.ml += n as u64 - pt_or_mt;
        out.frag += frag_count
            .iter()
            .filter(|&&c| c > 0)
            .map(|c| c - 1)
            .sum::<u64>();
    }

    /// TrackEval's `Identity.eval_sequence`: IDTP is the best one-to-one assignment of gt ids
    /// to predicted ids by the number of frames in which the two overlap with IoU ≥ 0.5.
    fn identity(&self, out: &mut IdentityTally) {
        let mut overlap: BTreeMap<(usize, usize), u64> = BTreeMap::new();
        for f in &self.frames {
            for (i, &g) in f.gt.iter().enumerate() {
                for (j, &p) in f.pred.iter().enumerate() {
                    if f.sim(i, j) >= IDENTITY_THRESHOLD {
                        *overlap.entry((g, p)).or_insert(0) += 1;
                    }
                }
            }
        }
        // Only ids with a potential match can add to IDTP; an exact integer problem, so the
        // smaller matrix has the same optimum as TrackEval's padded one.
        let rows = index_of(overlap.keys().map(|k| k.0));
        let cols = index_of(overlap.keys().map(|k| k.1));
        let mut score = vec![0.0; rows.len() * cols.len()];
        for (&(g, p), &count) in &overlap {
            if let (Some(&i), Some(&j)) = (rows.get(&g), cols.get(&p)) {
                score[i * cols.len() + j] = count as f64;
            }
        }
        let idtp: u64 = max_assignment(&score, rows.len(), cols.len())
            .iter()
            .map(|&(i, j)| score[i * cols.len() + j] as u64)
            .sum();
        out.idtp += idtp;
        out.idfn += self.gt_dets().saturating_sub(idtp);
        out.idfp += self.pred_dets().saturating_sub(idtp);
    }
}

/// MOTChallenge's distractor preprocessing of one frame: match predictions to every
/// ground-truth box at IoU ≥ 0.5 (Hungarian on IoU), drop the predictions matched to an
/// ignored box, then the ignored boxes.
fn remove_distractors(f: &mut RawFrame) {
    if f.gt.iter().any(|d| d.2) && !f.pred.is_empty() {
        let gt_boxes: Vec<[f64; 4]> = f.gt.iter().map(|d| d.1).collect();
        let pred_boxes: Vec<[f64; 4]> = f.pred.iter().map(|d| d.1).collect();
        let score: Vec<f64> = similarity(&gt_boxes, &pred_boxes)
            .into_iter()
            .map(|s| {
                if s < DISTRACTOR_THRESHOLD - EPS {
                    0.0
                } else {
                    s
                }
            })
            .collect();
        let cols = f.pred.len();
        let mut drop = vec![false; cols];
        for (i, j) in max_assignment(&score, f.gt.len(), cols) {
            if score[i * cols + j] > EPS && f.gt[i].2 {
                drop[j] = true;
            }
        }
        let mut keep = drop.iter().map(|d| !d);
        f.pred.retain(|_| keep.next().unwrap_or(true));
    }
    f.gt.retain(|d| !d.2);
}

/// The tracks of a class (`None`: all).
fn of_class(tracks: &[Track], class: Option<Category>) -> Vec<&Track> {
    tracks
        .iter()
        .filter(|t| class.is_none_or(|c| t.category == c))
        .collect()
}

/// `0..n` in increasing value order (TrackEval's id relabelling).
fn index_of<T: Ord>(values: impl Iterator<Item = T>) -> BTreeMap<T, usize> {
    let set: BTreeSet<T> = values.collect();
    set.into_iter().enumerate().map(|(i, v)| (v, i)).collect()
}
