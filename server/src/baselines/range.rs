//! The range baseline: the nearest object is the risk object.
//!
//! With a bird's-eye view in the window's last frame (every candidate in it), distance is the
//! Euclidean distance from the ego's reference point to the agent's footprint centre, and the
//! score is `1 / (1 + d / 10 m)` (1 at contact, ½ at 10 m). Without one (real-world data), it
//! falls back to image geometry: on a flat road an object's ground contact (its box's bottom
//! edge) is lower in the image the nearer it is, so the score is the box's bottom `y` divided by
//! the largest bottom `y` of any box in the clip (a bound on the image height that needs no
//! manifest). Mixing the two scales in one window would make scores incomparable, so a window
//! uses BEV for all its candidates or for none.

use causeway_core::{BevAgent, Clip, TrackId, WindowRef, WindowResult};

use super::{candidates, frame, result};

/// The distance at which the BEV score is ½.
pub const HALF_SCORE_DISTANCE_M: f64 = 10.0;

pub fn range(clip: &Clip, window: WindowRef) -> WindowResult {
    let tracks = candidates(clip, window);
    let last = frame(clip, window.end_frame);
    let bev: Option<Vec<(TrackId, f32)>> = last.and_then(|f| {
        tracks
            .iter()
            .map(|t| {
                let agent: &BevAgent = super::bev_agent(clip, f, t.id)?;
                // Footage has no ego pose: the baseline abstains as it does without a BEV.
                let ego = f.ego.as_ref()?;
                let d = (agent.x_m - ego.x_m).hypot(agent.y_m - ego.y_m);
                Some((t.id, (1.0 / (1.0 + d / HALF_SCORE_DISTANCE_M)) as f32))
            })
            .collect()
    });
    let scores = match bev {
        Some(scores) => scores,
        None => {
            let lowest = clip
                .tracks
                .iter()
                .flat_map(|t| &t.boxes)
                .map(|b| b.bbox[3])
                .filter(|y| y.is_finite())
                .fold(0.0_f32, f32::max);
            tracks
                .iter()
                .filter_map(|t| {
                    let b = t.box_at(window.end_frame)?;
                    let score = if lowest > 0.0 {
                        b.bbox[3] / lowest
                    } else {
                        0.0
                    };
                    Some((t.id, score))
                })
                .collect()
        }
    };
    result(clip, window, scores, |_| true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baselines::test_clips::{ClipBuilder, parked, window};

    #[test]
    fn the_nearest_object_in_the_birds_eye_view_wins() {
        let clip = ClipBuilder::new("range-1")
            .ego_speed(0.0)
            .agent(parked(1, 30.0, 0.0))
            .agent(parked(2, 8.0, 3.5))
            .agent(parked(3, 15.0, -3.5))
            .build();
        let r = range(&clip, window(5));
        assert_eq!(r.predicted, Some(TrackId(2)));
        let score = |id| {
            r.scores
                .iter()
                .find(|s| s.track == TrackId(id))
                .map(|s| s.p_go_removed)
        };
        assert!(score(2) > score(3) && score(3) > score(1), "{:?}", r.scores);
        let d2 = 8.0_f64.hypot(3.5);
        assert!((f64::from(score(2).unwrap_or(0.0)) - 1.0 / (1.0 + d2 / 10.0)).abs() < 1e-6);
    }

    #[test]
    fn distance_is_measured_from_where_the_ego_is_at_the_last_frame() {
        // The ego drives past track 1 (at 5 m) towards track 2 (at 40 m): by frame 11 (t = 3.7 s,
        // x = 36.7 m) track 2 is the nearer.
        let clip = ClipBuilder::new("range-2")
            .agent(parked(1, 5.0, 3.5))
            .agent(parked(2, 40.0, 3.5))
            .build();
        assert_eq!(range(&clip, window(2)).predicted, Some(TrackId(1)));
        assert_eq!(range(&clip, window(11)).predicted, Some(TrackId(2)));
    }

    #[test]
    fn without_a_birds_eye_view_the_lowest_box_in_the_image_wins() {
        let clip = ClipBuilder::new("range-3")
            .without_bev()
            .agent(parked(1, 30.0, 0.0).bbox([10.0, 80.0, 40.0, 100.0]))
            .agent(parked(2, 8.0, 3.5).bbox([50.0, 100.0, 90.0, 150.0]))
            .agent(parked(3, 15.0, -3.5).bbox([200.0, 90.0, 230.0, 120.0]))
            .build();
        let r = range(&clip, window(5));
        assert_eq!(r.predicted, Some(TrackId(2)));
        assert_eq!(
            r.scores.iter().map(|s| s.p_go_removed).collect::<Vec<_>>(),
            [100.0 / 150.0, 1.0, 120.0 / 150.0]
        );
    }

    #[test]
    fn only_tracks_visible_in_the_last_frame_are_candidates() {
        let clip = ClipBuilder::new("range-4")
            .agent(parked(1, 30.0, 0.0))
            .agent(parked(2, 8.0, 3.5).visible(0..5))
            .build();
        let r = range(&clip, window(7));
        assert_eq!(
            r.scores.iter().map(|s| s.track).collect::<Vec<_>>(),
            [TrackId(1)]
        );
        assert_eq!(r.predicted, Some(TrackId(1)));
    }

    #[test]
    fn a_window_without_visible_tracks_predicts_nothing() {
        let clip = ClipBuilder::new("range-5")
            .agent(parked(1, 8.0, 3.5).visible(0..3))
            .build();
        let r = range(&clip, window(9));
        assert!(r.scores.is_empty());
        assert_eq!(r.predicted, None);
        // A window past the clip's end is empty too, not a panic.
        assert_eq!(
            range(
                &clip,
                WindowRef {
                    end_frame: 400,
                    len: 3
                }
            )
            .predicted,
            None
        );
    }
}
