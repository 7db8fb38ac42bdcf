//! The lowest-box baseline: the box whose bottom edge is lowest in the image is the risk object.
//!
//! One of the sceptic's in-path rules. On a flat road an object's ground contact (its box's
//! bottom edge) is lower in the image the nearer it is, so this is "the nearest object" read
//! from the boxes alone (`range` without a bird's-eye view falls back to the same cue). It
//! reads only the boxes, so it is a peer of the model, not an oracle.
//!
//! Score: the box's bottom `y` over the image height (1 at the image's bottom edge), an
//! absolute value so one flag threshold means the same in every window. It names its top box
//! always; the evaluation table names it only above a threshold fitted on the train split.

use causeway_core::{Clip, ImageSize, WindowRef, WindowResult};

use super::{last_boxes, result};

pub fn lowest(clip: &Clip, image: ImageSize, window: WindowRef) -> WindowResult {
    let height = image.height as f32;
    let scores = last_boxes(clip, window)
        .into_iter()
        .map(|(id, b)| (id, if height > 0.0 { b[3] / height } else { 0.0 }))
        .collect();
    result(clip, window, scores, |_| true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baselines::test_clips::{ClipBuilder, IMAGE, parked, window};
    use causeway_core::TrackId;

    #[test]
    fn the_box_with_the_lowest_bottom_edge_wins() {
        let clip = ClipBuilder::new("lowest-1")
            .agent(parked(1, 8.0, 3.5).bbox([10.0, 20.0, 200.0, 150.0]))
            .agent(parked(2, 30.0, 0.0).bbox([150.0, 170.0, 160.0, 180.0]))
            .agent(parked(3, 15.0, -3.5).bbox([230.0, 90.0, 270.0, 120.0]))
            .build();
        let r = lowest(&clip, IMAGE, window(5));
        assert_eq!(r.predicted, Some(TrackId(2)));
        let scores: Vec<f32> = r.scores.iter().map(|s| s.p_go_removed).collect();
        assert_eq!(scores, [150.0 / 240.0, 180.0 / 240.0, 120.0 / 240.0]);
    }

    #[test]
    fn a_window_without_boxes_names_nothing() {
        let clip = ClipBuilder::new("lowest-2")
            .agent(parked(1, 8.0, 3.5).visible(0..3))
            .build();
        let r = lowest(&clip, IMAGE, window(9));
        assert!(r.scores.is_empty() && r.predicted.is_none());
    }
}
