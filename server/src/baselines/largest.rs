//! The largest-box baseline: the object with the largest box in the window's last frame is the
//! risk object.
//!
//! It reads only the boxes, what any detector gives, so unlike `range`, `ttc` and `position` it
//! is a peer of the model, not an oracle. It is here because it is the cheapest shortcut a
//! dash-cam benchmark can reward: the nearest object is usually the largest, and the object the
//! driver yields to is often the nearest. A model that only learned "big box ⇒ cause" ties with
//! it; a benchmark where it scores high rewards size, not causes.
//!
//! Score: the box's area over the largest candidate's area in that frame (1 for the largest),
//! so scores compare within a window.

use causeway_core::{Clip, TrackId, WindowRef, WindowResult};

use super::{candidates, result};

pub fn largest(clip: &Clip, window: WindowRef) -> WindowResult {
    let areas: Vec<(TrackId, f32)> = candidates(clip, window)
        .iter()
        .filter_map(|t| {
            let b = t.box_at(window.end_frame)?.bbox;
            let area = (b[2] - b[0]).max(0.0) * (b[3] - b[1]).max(0.0);
            Some((t.id, if area.is_finite() { area } else { 0.0 }))
        })
        .collect();
    let top = areas.iter().map(|(_, a)| *a).fold(0.0_f32, f32::max);
    let scores = areas
        .into_iter()
        .map(|(id, a)| (id, if top > 0.0 { a / top } else { 0.0 }))
        .collect();
    result(clip, window, scores, true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baselines::test_clips::{ClipBuilder, parked, window};

    #[test]
    fn the_largest_box_in_the_last_frame_wins_whatever_its_distance() {
        // Track 1 is the nearest in the bird's-eye view but its box is small (say, a child);
        // track 2 is farther but its box is the largest (a bus).
        let clip = ClipBuilder::new("largest-1")
            .agent(parked(1, 8.0, 3.5).bbox([10.0, 80.0, 20.0, 100.0]))
            .agent(parked(2, 30.0, 0.0).bbox([50.0, 60.0, 130.0, 120.0]))
            .agent(parked(3, 15.0, -3.5).bbox([200.0, 90.0, 240.0, 120.0]))
            .build();
        let r = largest(&clip, window(5));
        assert_eq!(r.predicted, Some(TrackId(2)));
        assert_eq!(
            r.scores.iter().map(|s| s.p_go_removed).collect::<Vec<_>>(),
            [200.0 / 4800.0, 1.0, 1200.0 / 4800.0]
        );
        assert_eq!(r.factual_p_go, None);
    }

    #[test]
    fn only_tracks_visible_in_the_last_frame_are_candidates_and_none_predicts_nothing() {
        let clip = ClipBuilder::new("largest-2")
            .agent(parked(1, 30.0, 0.0).bbox([10.0, 80.0, 20.0, 100.0]))
            .agent(
                parked(2, 8.0, 3.5)
                    .bbox([0.0, 0.0, 300.0, 170.0])
                    .visible(0..5),
            )
            .build();
        let r = largest(&clip, window(7));
        assert_eq!(r.predicted, Some(TrackId(1)));
        assert_eq!(r.scores.len(), 1);
        let empty = largest(
            &clip,
            WindowRef {
                end_frame: 400,
                len: 3,
            },
        );
        assert!(empty.scores.is_empty() && empty.predicted.is_none());
    }
}
