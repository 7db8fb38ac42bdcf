//! Flip frames (issue 26 item 4): the frames where removing one object flips the model's
//! go / stop decision, read from the stored per-window numbers and nothing else.
//!
//! Why it is shaped so: the clip view's flip lane, its `N` / `Shift+N` jumps and the server's
//! tests must agree on one definition, so it lives here, pure and wasm-safe, next to
//! [`crate::decision`] whose [`says_go`] it reuses (go is P(go) strictly above the threshold;
//! exactly at it is stop).
//!
//! **The definition.** A window ending at frame `f` has a flip for object `k` when both its
//! factual P(go) and P(go | `k` removed) are finite numbers and they fall on opposite sides of
//! the threshold: `says_go(factual) != says_go(removed)`. The flip is marked at `f`, the frame
//! the window's numbers are shown at (the timeline's x). Both directions count: stop → go (the
//! object is why the model stops) and go → stop (removing it would make the model stop).
//! Results of the attention selector hold attention weights, not P(go) with an object removed,
//! so they have no flips ([`clip_flips`] returns none for them).

use crate::api::{ClipResults, WindowScores};
use crate::decision::says_go;
use crate::ids::TrackId;

/// One object whose removal flips one window's decision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flip {
    /// The window's last frame (0-based), where the flip is marked.
    pub frame: u32,
    pub track: TrackId,
    pub factual_p_go: f32,
    pub p_go_removed: f32,
}

impl Flip {
    /// The removal turns stop into go (the object is why the model stops); otherwise it
    /// turns go into stop.
    pub fn to_go(&self) -> bool {
        self.p_go_removed > self.factual_p_go
    }
    /// ΔP(go) = P(go | removed) − factual P(go).
    pub fn delta(&self) -> f32 {
        self.p_go_removed - self.factual_p_go
    }
}

/// The flips of one window, in the window's score order.
pub fn window_flips(window: &WindowScores, threshold: f32) -> Vec<Flip> {
    let factual = window.factual_p_go;
    if !factual.is_finite() {
        return Vec::new();
    }
    let factual_go = says_go(factual, threshold);
    window
        .scores
        .iter()
        .filter(|s| s.p_go_removed.is_finite())
        .filter(|s| says_go(s.p_go_removed, threshold) != factual_go)
        .map(|s| Flip {
            frame: window.window.end_frame,
            track: s.track,
            factual_p_go: factual,
            p_go_removed: s.p_go_removed,
        })
        .collect()
}

/// Every flip of a clip's windows, by frame, then track id.
pub fn flips(windows: &[WindowScores], threshold: f32) -> Vec<Flip> {
    let mut out: Vec<Flip> = windows
        .iter()
        .flat_map(|w| window_flips(w, threshold))
        .collect();
    out.sort_by_key(|f| (f.frame, f.track));
    out
}

/// The flips of one model × operator's results on a clip: none for attention weights.
pub fn clip_flips(results: &ClipResults) -> Vec<Flip> {
    if results.attention {
        return Vec::new();
    }
    flips(&results.windows, results.threshold)
}

/// The frames with at least one flip (any object), ascending, each once.
pub fn flip_frames(flips: &[Flip]) -> Vec<u32> {
    let mut frames: Vec<u32> = flips.iter().map(|f| f.frame).collect();
    frames.sort_unstable();
    frames.dedup();
    frames
}

/// The flip frame after `current` (`forward`) or before it; `None` when there is none that
/// way (the jump does not wrap: landing on the first flip again would read as "no more").
pub fn next_flip_frame(frames: &[u32], current: u32, forward: bool) -> Option<u32> {
    if forward {
        frames.iter().copied().find(|&f| f > current)
    } else {
        frames.iter().rev().copied().find(|&f| f < current)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inference::{TrackScore, WindowRef};

    fn window(end_frame: u32, factual: f32, scores: &[(u32, f32)]) -> WindowScores {
        WindowScores {
            window: WindowRef { end_frame, len: 3 },
            factual_p_go: factual,
            scores: scores
                .iter()
                .map(|&(t, p)| TrackScore {
                    track: TrackId(t),
                    p_go_removed: p,
                })
                .collect(),
            risk_object: None,
            abstaining_risk_object: None,
        }
    }

    #[test]
    fn a_flip_is_a_removal_on_the_other_side_of_the_threshold_in_either_direction() {
        let windows = [
            // Stop; removing 2 reaches go, removing 3 does not.
            window(2, 0.2, &[(2, 0.7), (3, 0.4)]),
            // Go; removing 3 makes it stop.
            window(4, 0.8, &[(2, 0.9), (3, 0.1)]),
            // Stop, nothing reaches go.
            window(3, 0.1, &[(2, 0.3)]),
        ];
        let f = flips(&windows, 0.5);
        let got: Vec<(u32, u32, bool)> =
            f.iter().map(|f| (f.frame, f.track.0, f.to_go())).collect();
        assert_eq!(got, [(2, 2, true), (4, 3, false)]);
        assert_eq!(flip_frames(&f), [2, 4]);
        assert!((f[0].delta() - 0.5).abs() < 1e-6);
    }

    #[test]
    fn exactly_at_the_threshold_is_stop_and_nan_is_no_score() {
        // 0.5 is stop (decision::says_go), so 0.2 → 0.5 is no flip; 0.5 → 0.51 is one.
        let windows = [
            window(1, 0.2, &[(1, 0.5), (2, f32::NAN)]),
            window(2, 0.5, &[(1, 0.51)]),
            window(3, f32::NAN, &[(1, 0.9)]),
        ];
        let f = flips(&windows, 0.5);
        assert_eq!(f.len(), 1);
        assert_eq!((f[0].frame, f[0].track), (2, TrackId(1)));
    }

    #[test]
    fn the_jumps_go_to_the_next_or_previous_flip_frame_and_stop_at_the_ends() {
        let frames = [3, 7, 11];
        assert_eq!(next_flip_frame(&frames, 0, true), Some(3));
        assert_eq!(next_flip_frame(&frames, 3, true), Some(7));
        assert_eq!(next_flip_frame(&frames, 11, true), None);
        assert_eq!(next_flip_frame(&frames, 8, false), Some(7));
        assert_eq!(next_flip_frame(&frames, 3, false), None);
        assert_eq!(next_flip_frame(&[], 3, true), None);
    }
}
