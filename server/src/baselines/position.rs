//! The position-rule baseline: a hand-written rule of thumb about *where* causes usually are,
//! with no model of the driver and no notion of time to collision:
//!
//! 1. the first pedestrian (or cyclist) on the roadway ahead — from
//!    [`PositionParams::roadway_right_m`] right of the ego's centre line to
//!    [`PositionParams::roadway_left_m`] left of it (the ego drives in the right lane of a
//!    two-lane road: one lane and a parking strip to its right, two to its left);
//! 2. else the first moving vehicle that crosses the ego's heading (between 45° and 135°
//!    off it) ahead;
//! 3. else the first vehicle ahead in the ego's lane (within
//!    [`PositionParams::lane_half_width_m`] of its centre line).
//!
//! "First" is the smallest distance ahead along the ego's heading.
//!
//! It is here because benchmark v1 was solved by it: on a benchmark where it is strong,
//! "which object is the cause" is a question of category and position, not of causation.
//! It reads the bird's-eye view of the window's last frame (the simulator's exact positions,
//! headings and speeds), so it is an oracle-state baseline like `range` and `ttc`; without a
//! bird's-eye view it abstains. Scores: rule tier (3, 2, 1) plus a closeness term
//! `1 / (1 + ahead / 10 m)`, divided by 4, so a higher tier always wins and within a tier the
//! first. Fallback score, so that it ranks every candidate: an object no rule picks scores
//! `¼ / (1 + d / 10 m)` (`d` its distance from the ego, any direction), at most ¼, below every
//! picked one. Flag rule: it names its top candidate when a rule picked it (score above ¼);
//! when none is picked `predicted` is `None`.

use causeway_core::{BevAgent, Category, Clip, EgoState, WindowRef, WindowResult};

use super::{candidates, frame, result};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionParams {
    /// How far ahead the rules look, metres.
    pub range_m: f64,
    /// "On the roadway": at most this far right of the ego's centre line, metres…
    pub roadway_right_m: f64,
    /// …and at most this far left of it.
    pub roadway_left_m: f64,
    /// "In the ego's lane": this close to its centre line, metres.
    pub lane_half_width_m: f64,
    /// A vehicle slower than this is not "crossing", m/s.
    pub min_crossing_speed_mps: f64,
}

impl Default for PositionParams {
    fn default() -> Self {
        Self {
            range_m: 50.0,
            roadway_right_m: 4.0,
            roadway_left_m: 7.0,
            lane_half_width_m: 1.5,
            min_crossing_speed_mps: 0.5,
        }
    }
}

/// [`position_with`] with [`PositionParams::default`].
pub fn position(clip: &Clip, window: WindowRef) -> WindowResult {
    position_with(clip, window, &PositionParams::default())
}

pub fn position_with(clip: &Clip, window: WindowRef, params: &PositionParams) -> WindowResult {
    let tracks = candidates(clip, window);
    let last = frame(clip, window.end_frame);
    let scores = tracks
        .iter()
        .map(|t| {
            let score = last
                .and_then(|f| {
                    let ego = f.ego.as_ref()?;
                    super::bev_agent(clip, f, t.id).map(|a| (ego, a))
                })
                .map_or(0.0, |(e, a)| rule_score(e, a, params));
            (t.id, score as f32)
        })
        .collect();
    result(clip, window, scores, |top| f64::from(top) > PICKED)
}

/// Scores above this were picked by a rule; the fallback scores are at most this.
const PICKED: f64 = 0.25;

/// The agent's position in the ego's frame: (ahead, left), metres.
fn ego_frame(ego: &EgoState, a: &BevAgent) -> (f64, f64) {
    let (c, s) = (ego.heading_rad.cos(), ego.heading_rad.sin());
    let (dx, dy) = (a.x_m - ego.x_m, a.y_m - ego.y_m);
    (dx * c + dy * s, -dx * s + dy * c)
}

fn rule_score(f: &EgoState, a: &BevAgent, p: &PositionParams) -> f64 {
    let (ahead, left) = ego_frame(f, a);
    let fallback = PICKED / (1.0 + ahead.hypot(left) / 10.0);
    if ahead <= 0.0 || ahead > p.range_m {
        return fallback;
    }
    let closeness = 1.0 / (1.0 + ahead / 10.0);
    let relative = (a.heading_rad - f.heading_rad).sin().abs();
    let tier = match a.category {
        Category::Pedestrian | Category::Cyclist
            if left >= -p.roadway_right_m && left <= p.roadway_left_m =>
        {
            3.0
        }
        Category::Vehicle | Category::Cyclist
            if relative >= std::f64::consts::FRAC_1_SQRT_2
                && a.speed_mps >= p.min_crossing_speed_mps =>
        {
            2.0
        }
        Category::Vehicle if left.abs() <= p.lane_half_width_m => 1.0,
        _ => return fallback,
    };
    (tier + closeness) / 4.0
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_2;

    use super::*;
    use crate::baselines::test_clips::{ClipBuilder, moving, parked, pedestrian, window};
    use causeway_core::TrackId;

    #[test]
    fn a_pedestrian_on_the_roadway_beats_a_crossing_car_and_a_car_in_the_lane() {
        let clip = ClipBuilder::new("pos-1")
            .agent(parked(1, 20.0, 0.0))
            .agent(moving(2, 40.0, -15.0, FRAC_PI_2, 8.0))
            .agent(pedestrian(3, 45.0, 3.0, 0.0, 0.0))
            .build();
        assert_eq!(position(&clip, window(2)).predicted, Some(TrackId(3)));
    }

    #[test]
    fn a_crossing_car_beats_a_nearer_car_in_the_lane_and_a_pedestrian_on_the_sidewalk() {
        let clip = ClipBuilder::new("pos-2")
            .agent(parked(1, 20.0, 0.0))
            .agent(moving(2, 40.0, -15.0, FRAC_PI_2, 8.0))
            .agent(pedestrian(3, 25.0, -6.0, FRAC_PI_2, 0.0))
            .build();
        assert_eq!(position(&clip, window(2)).predicted, Some(TrackId(2)));
    }

    #[test]
    fn the_nearest_car_in_the_lane_is_the_last_resort_and_nothing_else_is_picked() {
        let clip = ClipBuilder::new("pos-3")
            .agent(parked(1, 30.0, 0.0))
            .agent(parked(2, 20.0, 0.5))
            .agent(parked(3, 12.0, -3.5)) // at the curb, not in the lane
            .agent(parked(4, -8.0, 0.0)) // behind
            .build();
        let r = position(&clip, window(0));
        assert_eq!(r.predicted, Some(TrackId(2)));
        let unpicked: Vec<TrackId> = r
            .scores
            .iter()
            .filter(|s| f64::from(s.p_go_removed) <= PICKED)
            .map(|s| s.track)
            .collect();
        assert_eq!(unpicked, [TrackId(3), TrackId(4)]);
        // Unpicked objects still rank, by distance: the car 8 m behind above the kerb car
        // 12.5 m away.
        assert!(
            r.scores[3].p_go_removed > r.scores[2].p_go_removed && r.scores[2].p_go_removed > 0.0,
            "{:?}",
            r.scores
        );
    }

    #[test]
    fn with_nothing_on_the_rules_or_without_a_birds_eye_view_it_abstains() {
        let clip = ClipBuilder::new("pos-4")
            .agent(parked(1, 12.0, -3.5))
            .build();
        assert_eq!(position(&clip, window(2)).predicted, None);
        let clip = ClipBuilder::new("pos-5")
            .without_bev()
            .agent(parked(1, 20.0, 0.0))
            .build();
        assert_eq!(position(&clip, window(2)).predicted, None);
    }
}
