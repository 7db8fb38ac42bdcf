//! The largest-box baseline: the object with the largest box in the window's last frame is the
//! risk object.
//!
//! It reads only the boxes, what any detector gives, so unlike `range`, `ttc` and `position` it
//! is a peer of the model, not an oracle. It is here because it is the cheapest shortcut a
//! dash-cam benchmark can reward: the nearest object is usually the largest, and the object the
//! driver yields to is often the nearest. A model that only learned "big box ⇒ cause" ties with
//! it; a benchmark where it scores high rewards size, not causes.
//!
//! Score: the box's area as a share of the image, an absolute value (not relative to the
//! window's other boxes), so that one flag threshold on the top score ("a box this large is
//! near enough to stop for") means the same in every window. It names its top box always; the
//! evaluation table names it only above a threshold fitted on the train split.

use causeway_core::{Clip, ImageSize, WindowRef, WindowResult};

use super::{area_share, last_boxes, result};

pub fn largest(clip: &Clip, image: ImageSize, window: WindowRef) -> WindowResult {
    let scores = last_boxes(clip, window)
        .into_iter()
        .map(|(id, b)| (id, area_share(b, image)))
        .collect();
    result(clip, window, scores, |_| true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baselines::test_clips::{ClipBuilder, IMAGE, parked, window};
    use causeway_core::TrackId;

    #[test]
    fn the_largest_box_in_the_last_frame_wins_whatever_its_distance() {
        // Track 1 is the nearest in the bird's-eye view but its box is small (say, a child);
        // track 2 is farther but its box is the largest (a bus).
        let clip = ClipBuilder::new("largest-1")
            .agent(parked(1, 8.0, 3.5).bbox([10.0, 80.0, 20.0, 100.0]))
            .agent(parked(2, 30.0, 0.0).bbox([50.0, 60.0, 130.0, 120.0]))
            .agent(parked(3, 15.0, -3.5).bbox([200.0, 90.0, 240.0, 120.0]))
            .build();
        let r = largest(&clip, IMAGE, window(5));
        assert_eq!(r.predicted, Some(TrackId(2)));
        let image_area = (IMAGE.width * IMAGE.height) as f32;
        assert_eq!(
            r.scores.iter().map(|s| s.p_go_removed).collect::<Vec<_>>(),
            [200.0 / image_area, 4800.0 / image_area, 1200.0 / image_area]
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
        let r = largest(&clip, IMAGE, window(7));
        assert_eq!(r.predicted, Some(TrackId(1)));
        assert_eq!(r.scores.len(), 1);
        let empty = largest(
            &clip,
            IMAGE,
            WindowRef {
                end_frame: 400,
                len: 3,
            },
        );
        assert!(empty.scores.is_empty() && empty.predicted.is_none());
    }
}
