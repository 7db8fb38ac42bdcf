//! The TTC (time-to-collision) baseline: extrapolate the ego and every candidate agent at
//! constant velocity and score each by how soon their footprints first overlap.
//!
//! **This is the collision-based definition of risk that the paper argues against**: "risky" =
//! "on course to hit the ego". It is here to be beaten: it ignores why the driver acts, so it
//! misses a parked car the driver swerves around before any collision course, flags a car that
//! would cross just ahead even though the driver does not react to it, and says nothing when the
//! driver has already slowed so that no course collides.
//!
//! Definition (from the bird's-eye view of the window's last frame):
//! - The ego keeps its heading at the *highest speed it had in the window* — the course it
//!   would have held had it not reacted; the speed of the last frame alone would already
//!   contain the reaction (a stopped ego collides with nothing). Its footprint is the rectangle
//!   [`TtcParams::ego_front_m`] ahead of and [`TtcParams::ego_rear_m`] behind its reference
//!   point, [`TtcParams::ego_width_m`] wide plus a margin on each side: moving, it sweeps a
//!   corridor along its heading.
//! - Each agent keeps its position, heading and speed; its footprint is its length × width
//!   rectangle about its centre.
//! - Time to collision `t` = the first sample time in `0, dt, …, horizon` at which the two
//!   rectangles overlap (separating-axis test). Score = `½ + ½ (1 − t / horizon)`, in `[½, 1]`.
//! - Fallback score, so that the rule ranks every candidate even when nothing collides: an
//!   agent that does not collide within the horizon scores `½ / (1 + d / 10 m)` (below ½),
//!   `d` the closest approach of the two footprints' centres over the horizon.
//! - Flag rule: it names its top candidate when that one collides (top score ≥ ½); when
//!   nothing collides `predicted` is `None`.
//! - Without a bird's-eye view the baseline abstains: every candidate scores 0.

use causeway_core::{BevAgent, Clip, WindowRef, WindowResult};

use super::{candidates, frame, result, window_frames};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TtcParams {
    pub horizon_s: f64,
    pub step_s: f64,
    /// Reference point (rear axle) to front bumper, metres.
    pub ego_front_m: f64,
    /// Reference point to rear bumper, metres.
    pub ego_rear_m: f64,
    pub ego_width_m: f64,
    /// Added to each side of the ego's footprint: a near miss counts as a conflict.
    pub lateral_margin_m: f64,
}

impl Default for TtcParams {
    /// A 4 s horizon sampled every 50 ms; the simulator's ego (3.7 m front, 0.9 m rear, 1.85 m
    /// wide) with a 0.3 m margin.
    fn default() -> Self {
        Self {
            horizon_s: 4.0,
            step_s: 0.05,
            ego_front_m: 3.7,
            ego_rear_m: 0.9,
            ego_width_m: 1.85,
            lateral_margin_m: 0.3,
        }
    }
}

/// [`ttc_with`] with [`TtcParams::default`].
pub fn ttc(clip: &Clip, window: WindowRef) -> WindowResult {
    ttc_with(clip, window, &TtcParams::default())
}

pub fn ttc_with(clip: &Clip, window: WindowRef, params: &TtcParams) -> WindowResult {
    let tracks = candidates(clip, window);
    let last = frame(clip, window.end_frame);
    let ego_speed = window_frames(clip, window)
        .filter_map(|f| f.ego.map(|e| e.speed_mps))
        .filter(|v| v.is_finite())
        .fold(0.0_f64, f64::max);
    let scores = tracks
        .iter()
        .map(|t| {
            let agent = last.and_then(|f| {
                let ego = f.ego.as_ref()?;
                super::bev_agent(clip, f, t.id).map(|a| (ego, a))
            });
            let score = agent.map_or(0.0, |(e, a)| {
                let ego = ego_box(e, ego_speed, params);
                match time_to_collision(&ego, a, params) {
                    Some(t) => COLLIDES + COLLIDES * (1.0 - t / params.horizon_s),
                    None => COLLIDES / (1.0 + closest_approach(&ego, a, params) / FALLBACK_SCALE_M),
                }
            });
            (t.id, score as f32)
        })
        .collect();
    result(clip, window, scores, |top| f64::from(top) >= COLLIDES)
}

/// Scores at or above this collide within the horizon; the fallback scores stay below it.
const COLLIDES: f64 = 0.5;
/// The closest approach at which the fallback score is half of [`COLLIDES`].
const FALLBACK_SCALE_M: f64 = 10.0;

/// The smallest distance between the two footprints' centres over the sampled horizon.
fn closest_approach(ego: &MovingBox, agent: &BevAgent, p: &TtcParams) -> f64 {
    let agent = agent_box(agent);
    let distance = |t: f64| {
        let (a, b) = (ego.at(t).centre, agent.at(t).centre);
        (a.0 - b.0).hypot(a.1 - b.1)
    };
    if !(p.step_s > 0.0 && p.horizon_s > 0.0) {
        return distance(0.0);
    }
    let steps = (p.horizon_s / p.step_s).ceil() as u32;
    (0..=steps)
        .map(|k| distance((f64::from(k) * p.step_s).min(p.horizon_s)))
        .fold(f64::INFINITY, f64::min)
}

/// An oriented rectangle moving at constant velocity.
#[derive(Debug, Clone, Copy)]
struct MovingBox {
    centre: (f64, f64),
    velocity: (f64, f64),
    heading: f64,
    half_length: f64,
    half_width: f64,
}

impl MovingBox {
    fn at(&self, t: f64) -> Rect {
        Rect {
            centre: (
                self.centre.0 + self.velocity.0 * t,
                self.centre.1 + self.velocity.1 * t,
            ),
            axis: (self.heading.cos(), self.heading.sin()),
            half: (self.half_length, self.half_width),
        }
    }
}

fn ego_box(e: &causeway_core::EgoState, speed: f64, p: &TtcParams) -> MovingBox {
    let (c, s) = (e.heading_rad.cos(), e.heading_rad.sin());
    // The footprint's centre lies (front − rear) / 2 ahead of the reference point.
    let ahead = (p.ego_front_m - p.ego_rear_m) / 2.0;
    MovingBox {
        centre: (e.x_m + ahead * c, e.y_m + ahead * s),
        velocity: (speed * c, speed * s),
        heading: e.heading_rad,
        half_length: (p.ego_front_m + p.ego_rear_m) / 2.0,
        half_width: p.ego_width_m / 2.0 + p.lateral_margin_m,
    }
}

fn agent_box(a: &BevAgent) -> MovingBox {
    let (c, s) = (a.heading_rad.cos(), a.heading_rad.sin());
    MovingBox {
        centre: (a.x_m, a.y_m),
        velocity: (a.speed_mps * c, a.speed_mps * s),
        heading: a.heading_rad,
        half_length: a.length_m / 2.0,
        half_width: a.width_m / 2.0,
    }
}

/// The first sampled time the two footprints overlap, if any within the horizon.
fn time_to_collision(ego: &MovingBox, agent: &BevAgent, p: &TtcParams) -> Option<f64> {
    let agent = agent_box(agent);
    if !(p.step_s > 0.0 && p.horizon_s > 0.0) {
        return None;
    }
    let steps = (p.horizon_s / p.step_s).ceil() as u32;
    (0..=steps)
        .map(|k| (f64::from(k) * p.step_s).min(p.horizon_s))
        .find(|&t| ego.at(t).overlaps(&agent.at(t)))
}

/// An oriented rectangle: centre, unit axis along its length, half length and half width.
#[derive(Debug, Clone, Copy)]
struct Rect {
    centre: (f64, f64),
    axis: (f64, f64),
    half: (f64, f64),
}

impl Rect {
    /// The half-extent of the rectangle's projection on unit vector `n`.
    fn radius_along(&self, n: (f64, f64)) -> f64 {
        let (ux, uy) = self.axis;
        let (vx, vy) = (-uy, ux);
        self.half.0 * (ux * n.0 + uy * n.1).abs() + self.half.1 * (vx * n.0 + vy * n.1).abs()
    }

    /// Separating-axis test: two convex rectangles overlap unless one of their four edge
    /// normals separates them. Hand-written because it is six lines and a geometry crate
    /// would be a dependency for one test.
    fn overlaps(&self, other: &Rect) -> bool {
        let d = (
            other.centre.0 - self.centre.0,
            other.centre.1 - self.centre.1,
        );
        let axes = [
            self.axis,
            (-self.axis.1, self.axis.0),
            other.axis,
            (-other.axis.1, other.axis.0),
        ];
        axes.iter().all(|&n| {
            let distance = (d.0 * n.0 + d.1 * n.1).abs();
            distance <= self.radius_along(n) + other.radius_along(n)
        })
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_2;

    use super::*;
    use crate::baselines::range;
    use crate::baselines::test_clips::{ClipBuilder, moving, parked, window};
    use causeway_core::TrackId;

    /// Ego at 10 m/s along +x; track 1 crosses from the right at 5 m/s and reaches the ego's
    /// lane as the ego does (about 2.5 s after frame 0); track 2 is parked on the shoulder, nearer.
    fn crossing_and_parked() -> Clip {
        ClipBuilder::new("ttc-1")
            .agent(moving(1, 30.0, -15.0, FRAC_PI_2, 5.0))
            .agent(parked(2, 12.0, -4.0))
            .build()
    }

    #[test]
    fn a_crossing_agent_on_a_collision_course_beats_a_nearer_parked_car() {
        let clip = crossing_and_parked();
        let w = window(2);
        assert_eq!(
            range::range(&clip, w).predicted,
            Some(TrackId(2)),
            "range picks the nearer car"
        );
        let r = ttc(&clip, w);
        assert_eq!(r.predicted, Some(TrackId(1)));
        let score = |id| {
            r.scores
                .iter()
                .find(|s| s.track == TrackId(id))
                .map(|s| s.p_go_removed)
        };
        // The parked car is off the ego's path: only its fallback score (closest approach).
        let s2 = score(2).unwrap_or(1.0);
        assert!(s2 > 0.0 && s2 < 0.5, "{s2}");
        // At frame 2 (t = 0.67 s) the collision is about 1.9 s away: score ≈ ½ + ½ (1 − 1.9 / 4).
        let s1 = score(1).unwrap_or(0.0);
        assert!((0.72..0.8).contains(&s1), "{s1}");
    }

    #[test]
    fn a_sooner_collision_scores_higher() {
        let clip = crossing_and_parked();
        let early = ttc(&clip, window(2)).scores[0].p_go_removed;
        let later_clip = ClipBuilder::new("ttc-2")
            .agent(moving(1, 40.0, -20.0, FRAC_PI_2, 5.0))
            .build();
        let later = ttc(&later_clip, window(2)).scores[0].p_go_removed;
        assert!(early > later && later > 0.0, "{early} {later}");
    }

    #[test]
    fn a_parked_car_in_the_lane_ahead_is_a_conflict_once_within_the_horizon() {
        // 60 m ahead at 10 m/s: out of the 4 s horizon at frame 0, inside it by frame 11.
        let clip = ClipBuilder::new("ttc-3")
            .agent(parked(1, 60.0, 0.0))
            .build();
        assert_eq!(ttc(&clip, window(2)).predicted, None);
        assert_eq!(ttc(&clip, window(11)).predicted, Some(TrackId(1)));
    }

    #[test]
    fn when_nothing_collides_nothing_is_predicted() {
        let clip = ClipBuilder::new("ttc-4")
            .agent(parked(1, 12.0, -4.0))
            .agent(moving(2, 30.0, 3.5, std::f64::consts::PI, 10.0)) // oncoming, own lane
            .build();
        let r = ttc(&clip, window(4));
        assert_eq!(r.scores.len(), 2);
        assert!(
            r.scores.iter().all(|s| s.p_go_removed < 0.5),
            "{:?}",
            r.scores
        );
        assert_eq!(r.predicted, None);
        // It still ranks, by closest approach: the oncoming car passes 3.5 m from the ego's
        // centre line, the kerb car (already beside the ego) is 4 m off and falling behind.
        assert!(
            r.scores[1].p_go_removed > r.scores[0].p_go_removed,
            "{:?}",
            r.scores
        );
    }

    #[test]
    fn the_ego_keeps_its_highest_speed_in_the_window() {
        // Braking to 0 in the last frame does not hide the car it is braking for.
        let mut clip = ClipBuilder::new("ttc-5")
            .agent(parked(1, 25.0, 0.0))
            .build();
        clip.frames[5]
            .ego
            .as_mut()
            .expect("simulated frames have an ego")
            .speed_mps = 0.0;
        assert_eq!(ttc(&clip, window(5)).predicted, Some(TrackId(1)));
    }

    #[test]
    fn without_a_birds_eye_view_the_baseline_abstains() {
        let clip = ClipBuilder::new("ttc-6")
            .without_bev()
            .agent(moving(1, 30.0, -15.0, FRAC_PI_2, 5.0))
            .build();
        let r = ttc(&clip, window(2));
        assert_eq!(r.scores.len(), 1);
        assert_eq!(r.predicted, None);
    }

    #[test]
    fn rectangles_overlap_only_when_no_axis_separates_them() {
        let rect = |x: f64, y: f64, heading: f64| Rect {
            centre: (x, y),
            axis: (heading.cos(), heading.sin()),
            half: (2.0, 1.0),
        };
        let a = rect(0.0, 0.0, 0.0);
        assert!(a.overlaps(&rect(3.9, 0.0, 0.0)));
        assert!(!a.overlaps(&rect(4.1, 0.0, 0.0)));
        assert!(a.overlaps(&rect(0.0, 2.9, FRAC_PI_2)));
        assert!(!a.overlaps(&rect(0.0, 3.1, FRAC_PI_2)));
        // Diagonal: the axis-aligned bounds overlap in both cases; only the first truly touches.
        let diagonal = -std::f64::consts::FRAC_PI_4;
        assert!(a.overlaps(&rect(2.8, 1.6, diagonal)));
        assert!(!a.overlaps(&rect(3.0, 2.0, diagonal)));
    }
}
