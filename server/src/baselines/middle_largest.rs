//! The middle-third baseline: the largest box whose centre lies in the middle third of the
//! image's width is the risk object.
//!
//! One of the sceptic's in-path rules: "big and in front of me" — the size shortcut of
//! `largest`, restricted to the ego's path, so a big parked van on the kerb no longer wins. It
//! reads only the boxes, so it is a peer of the model, not an oracle.
//!
//! Score: a box in the middle third scores `½ + ½ a`, any other `½ a` (fallback, so the rule
//! ranks every candidate even when nothing is in the middle third), with `a` the box's area as
//! a share of the image: every middle box above every other, by size within each group. It
//! names its top box always; the evaluation table names it only above a threshold fitted on the
//! train split.

use causeway_core::{Clip, ImageSize, WindowRef, WindowResult};

use super::{area_share, last_boxes, result};

pub fn middle_largest(clip: &Clip, image: ImageSize, window: WindowRef) -> WindowResult {
    let third = image.width as f32 / 3.0;
    let scores = last_boxes(clip, window)
        .into_iter()
        .map(|(id, b)| {
            let centre = (b[0] + b[2]) / 2.0;
            let in_middle = centre >= third && centre <= 2.0 * third;
            let size = area_share(b, image) / 2.0;
            (id, if in_middle { 0.5 + size } else { size })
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
    fn the_largest_box_in_the_middle_third_beats_a_larger_one_outside_it() {
        // Image 320 wide: the middle third is x ∈ [106.7, 213.3].
        let clip = ClipBuilder::new("middle-1")
            .agent(parked(1, 8.0, 3.5).bbox([0.0, 60.0, 100.0, 200.0])) // huge, centre 50
            .agent(parked(2, 30.0, 0.0).bbox([140.0, 90.0, 160.0, 110.0])) // small, centre 150
            .agent(parked(3, 15.0, -3.5).bbox([150.0, 80.0, 200.0, 120.0])) // centre 175, larger
            .build();
        let r = middle_largest(&clip, IMAGE, window(5));
        assert_eq!(r.predicted, Some(TrackId(3)));
        let score = |i: usize| r.scores[i].p_go_removed;
        assert!(
            score(2) > score(1) && score(1) > 0.5 && score(0) < 0.5,
            "{:?}",
            r.scores
        );
    }

    #[test]
    fn with_nothing_in_the_middle_third_it_still_ranks_by_size() {
        let clip = ClipBuilder::new("middle-2")
            .agent(parked(1, 8.0, 3.5).bbox([0.0, 60.0, 100.0, 200.0]))
            .agent(parked(2, 15.0, -3.5).bbox([250.0, 90.0, 300.0, 120.0]))
            .build();
        let r = middle_largest(&clip, IMAGE, window(5));
        assert_eq!(r.predicted, Some(TrackId(1)));
        assert!(r.scores.iter().all(|s| s.p_go_removed < 0.5));
    }
}
