//! The one decision rule: which object made the driver stop, given P(go) with each object
//! removed. The engine, the store, `causeway evaluate`, the API and the browser all call these
//! functions, so a number and the verdict drawn from it can never disagree between screens.
//!
//! Two named outputs, after the paper:
//! * [`paper_risk_object`] — the paper's rule: the arg max over P(go | k removed), always an
//!   answer when there is at least one object;
//! * [`abstaining_risk_object`] — the same arg max, but no answer when the factual pass
//!   already says `go`, or when no single removal reaches `go`.
//!
//! `go` means P(go) strictly above the threshold ([`says_go`]); a value exactly at the
//! threshold is a `stop`. Ties in the arg max go to the lowest track id, so results are
//! reproducible.

use crate::dataset::{Behaviour, FrameRange};
use crate::ids::TrackId;
use crate::inference::TrackScore;

/// The go/stop threshold on P(go) everyone uses unless told otherwise.
pub const DEFAULT_THRESHOLD: f32 = 0.5;

/// Does a P(go) mean `go`? Strictly above the threshold; NaN is never `go`.
pub fn says_go(p_go: f32, threshold: f32) -> bool {
    p_go > threshold
}

/// The highest score (the lowest track id on a tie); NaN scores never win.
pub fn top_scored(scores: &[TrackScore]) -> Option<TrackId> {
    scores
        .iter()
        .filter(|s| !s.p_go_removed.is_nan())
        .fold(None::<TrackScore>, |best, s| match best {
            Some(b) if b.p_go_removed > s.p_go_removed => Some(b),
            Some(b) if b.p_go_removed == s.p_go_removed && b.track <= s.track => Some(b),
            _ => Some(*s),
        })
        .map(|s| s.track)
}

/// The paper's risk object: the object whose removal raises P(go) the most.
pub fn paper_risk_object(scores: &[TrackScore]) -> Option<TrackId> {
    top_scored(scores)
}

/// The abstaining rule: the paper's arg max, unless the factual pass already says `go` or no
/// single removal reaches `go` (then `None`). A missing factual P(go) does not abstain by
/// itself (baselines have none).
pub fn abstaining_risk_object(
    factual_p_go: Option<f32>,
    scores: &[TrackScore],
    threshold: f32,
) -> Option<TrackId> {
    if factual_p_go.is_some_and(|p| says_go(p, threshold)) {
        return None;
    }
    let best = top_scored(scores)?;
    scores
        .iter()
        .any(|s| s.track == best && says_go(s.p_go_removed, threshold))
        .then_some(best)
}

/// The attention selector's risk object (the paper's attention baseline): the most attended
/// object, with no answer where its model already says `go` — the same gate as the
/// intervention model's abstaining rule, so the two are compared on the same windows.
pub fn attention_risk_object(
    factual_p_go: Option<f32>,
    weights: &[TrackScore],
    threshold: f32,
) -> Option<TrackId> {
    if factual_p_go.is_some_and(|p| says_go(p, threshold)) {
        return None;
    }
    top_scored(weights)
}

/// The gap between the two highest scores (the only score when there is one object): how
/// sure the arg max is. `None` without scores.
pub fn margin(scores: &[TrackScore]) -> Option<f32> {
    let mut values: Vec<f32> = scores
        .iter()
        .map(|s| s.p_go_removed)
        .filter(|p| !p.is_nan())
        .collect();
    values.sort_by(|a, b| b.total_cmp(a));
    match values.as_slice() {
        [] => None,
        [only] => Some(*only),
        [first, second, ..] => Some(first - second),
    }
}

/// The frame a clip is judged at — its verdict, the presenter's frame, the browser's first
/// frame: the last `stop` frame of the labelled window (the moment the driver is stopping),
/// else the labelled window's end, else (no labelled window) the clip's last frame.
/// `behaviour_at(f)` is frame `f`'s behaviour.
pub fn judged_frame(
    labelled: Option<FrameRange>,
    frame_count: usize,
    behaviour_at: impl Fn(u32) -> Option<Behaviour>,
) -> u32 {
    let last = frame_count.saturating_sub(1) as u32;
    match labelled {
        Some(w) => (w.start..=w.end.min(last))
            .rev()
            .find(|&f| behaviour_at(f) == Some(Behaviour::Stop))
            .unwrap_or(w.end.min(last)),
        None => last,
    }
}

/// The window a frame is judged by: the last one ending at or before it, else the first.
pub fn window_for_frame<T>(windows: &[T], end_frame: impl Fn(&T) -> u32, frame: u32) -> Option<&T> {
    windows
        .iter()
        .filter(|w| end_frame(w) <= frame)
        .max_by_key(|w| end_frame(w))
        .or_else(|| windows.iter().min_by_key(|w| end_frame(w)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scores(values: &[(u32, f32)]) -> Vec<TrackScore> {
        values
            .iter()
            .map(|&(track, p)| TrackScore {
                track: TrackId(track),
                p_go_removed: p,
            })
            .collect()
    }

    #[test]
    fn a_p_go_exactly_at_the_threshold_is_a_stop() {
        assert!(!says_go(0.5, 0.5));
        assert!(says_go(0.500_001, 0.5));
        assert!(!says_go(f32::NAN, 0.5));
    }

    #[test]
    fn the_paper_rule_always_answers_with_the_arg_max() {
        let s = scores(&[(1, 0.2), (2, 0.4), (3, 0.3)]);
        assert_eq!(paper_risk_object(&s), Some(TrackId(2)));
        assert_eq!(paper_risk_object(&[]), None);
    }

    #[test]
    fn ties_go_to_the_lowest_track_id_whatever_the_order() {
        let s = scores(&[(7, 0.6), (3, 0.6), (5, 0.1)]);
        assert_eq!(paper_risk_object(&s), Some(TrackId(3)));
        let reversed: Vec<_> = s.iter().rev().copied().collect();
        assert_eq!(paper_risk_object(&reversed), Some(TrackId(3)));
    }

    #[test]
    fn nan_scores_never_win() {
        let s = scores(&[(1, f32::NAN), (2, 0.3)]);
        assert_eq!(paper_risk_object(&s), Some(TrackId(2)));
    }

    #[test]
    fn the_abstaining_rule_says_nothing_when_the_factual_pass_already_goes() {
        let s = scores(&[(1, 0.9)]);
        assert_eq!(abstaining_risk_object(Some(0.51), &s, 0.5), None);
        assert_eq!(abstaining_risk_object(Some(0.5), &s, 0.5), Some(TrackId(1)));
    }

    #[test]
    fn the_abstaining_rule_says_nothing_when_no_removal_reaches_go() {
        let s = scores(&[(1, 0.5), (2, 0.45)]);
        assert_eq!(abstaining_risk_object(Some(0.1), &s, 0.5), None);
        assert_eq!(paper_risk_object(&s), Some(TrackId(1)));
    }

    #[test]
    fn the_abstaining_rule_answers_the_arg_max_when_it_reaches_go() {
        let s = scores(&[(1, 0.55), (2, 0.95)]);
        assert_eq!(abstaining_risk_object(Some(0.1), &s, 0.5), Some(TrackId(2)));
        assert_eq!(abstaining_risk_object(None, &s, 0.5), Some(TrackId(2)));
    }

    #[test]
    fn the_attention_selector_is_gated_by_the_factual_pass_like_the_model() {
        let w = scores(&[(1, 0.2), (2, 0.8)]);
        assert_eq!(attention_risk_object(Some(0.7), &w, 0.5), None);
        assert_eq!(attention_risk_object(Some(0.3), &w, 0.5), Some(TrackId(2)));
    }

    #[test]
    fn a_clip_is_judged_at_the_last_stop_frame_of_its_labelled_window() {
        use Behaviour::{Go, Stop};
        let b = [Go, Go, Stop, Stop, Go, Go];
        let at = |f: u32| b.get(f as usize).copied();
        let w = |start, end| Some(FrameRange { start, end });
        assert_eq!(
            judged_frame(w(1, 4), b.len(), at),
            3,
            "the driver resumes at 4"
        );
        assert_eq!(
            judged_frame(w(0, 1), b.len(), at),
            1,
            "no stop: the window's end"
        );
        assert_eq!(
            judged_frame(w(2, 40), b.len(), at),
            3,
            "a window past the clip is clamped"
        );
        assert_eq!(
            judged_frame(None, b.len(), at),
            5,
            "no labelled window: the last frame"
        );
        assert_eq!(judged_frame(None, 0, at), 0);
    }

    #[test]
    fn a_frame_is_judged_by_the_last_window_ending_at_or_before_it() {
        let ends = [2u32, 3, 4, 5];
        let pick = |frame| window_for_frame(&ends, |e| *e, frame).copied();
        assert_eq!(pick(4), Some(4));
        assert_eq!(pick(9), Some(5));
        assert_eq!(pick(0), Some(2), "before the first window: the first");
        assert_eq!(window_for_frame(&[] as &[u32], |e| *e, 3), None);
    }

    #[test]
    fn the_margin_is_the_gap_between_the_two_best_scores() {
        let s = scores(&[(1, 0.25), (2, 0.75), (3, 0.5)]);
        assert_eq!(margin(&s), Some(0.25));
        assert_eq!(margin(&scores(&[(1, 0.4)])), Some(0.4));
        assert_eq!(margin(&[]), None);
    }
}
