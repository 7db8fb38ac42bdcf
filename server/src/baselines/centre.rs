//! The centre-column baseline: the box nearest the image's centre column is the risk object.
//!
//! One of the sceptic's in-path rules. A forward camera on a car in its lane looks down its own
//! path, so whatever stands in the middle of the image is in the way: a model that never looks
//! at a pixel could learn this from box geometry alone. It reads only the boxes (what any
//! detector gives), so it is a peer of the model, not an oracle.
//!
//! Score: `1 − |box centre x − W/2| / (W/2)` (1 on the centre column, 0 at the image's edge), an
//! absolute value so one flag threshold means the same in every window. It names its top box
//! always; the evaluation table names it only above a threshold fitted on the train split.

use causeway_core::{Clip, ImageSize, WindowRef, WindowResult};

use super::{last_boxes, result};

pub fn centre(clip: &Clip, image: ImageSize, window: WindowRef) -> WindowResult {
    let half = image.width as f32 / 2.0;
    let scores = last_boxes(clip, window)
        .into_iter()
        .map(|(id, b)| {
            let offset = ((b[0] + b[2]) / 2.0 - half).abs();
            let score = if half > 0.0 { 1.0 - offset / half } else { 0.0 };
            (id, score)
        })
        .collect();
    result(clip, window, scores, |_| true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baselines::test_clips::{ClipBuilder, IMAGE, parked, window};
    use causeway_core::TrackId;

    #[test]
    fn the_box_nearest_the_centre_column_wins_whatever_its_size() {
        // Image 320 wide: the centre column is x = 160.
        let clip = ClipBuilder::new("centre-1")
            .agent(parked(1, 8.0, 3.5).bbox([0.0, 60.0, 150.0, 200.0])) // large, centre 75
            .agent(parked(2, 30.0, 0.0).bbox([150.0, 90.0, 166.0, 100.0])) // small, centre 158
            .agent(parked(3, 15.0, -3.5).bbox([230.0, 90.0, 270.0, 120.0])) // centre 250
            .build();
        let r = centre(&clip, IMAGE, window(5));
        assert_eq!(r.predicted, Some(TrackId(2)));
        let scores: Vec<f32> = r.scores.iter().map(|s| s.p_go_removed).collect();
        assert_eq!(
            scores,
            [1.0 - 85.0 / 160.0, 1.0 - 2.0 / 160.0, 1.0 - 90.0 / 160.0]
        );
    }

    #[test]
    fn only_boxes_in_the_last_frame_count() {
        let clip = ClipBuilder::new("centre-2")
            .agent(
                parked(1, 30.0, 0.0)
                    .bbox([150.0, 90.0, 170.0, 100.0])
                    .visible(0..5),
            )
            .agent(parked(2, 15.0, -3.5).bbox([0.0, 90.0, 40.0, 120.0]))
            .build();
        let r = centre(&clip, IMAGE, window(7));
        assert_eq!(r.scores.len(), 1);
        assert_eq!(r.predicted, Some(TrackId(2)));
    }
}
