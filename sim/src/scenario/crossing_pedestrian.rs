//! A pedestrian walks over a crosswalk (mid-block or at an intersection) in front of the ego;
//! the ego yields.

use std::f64::consts::FRAC_PI_2;

use crate::agents::Role;
use crate::scenario::Intent;
use crate::scenario::common::{Builder, Distractors};
use crate::world::{CROSSWALK_DEPTH, Control, Crosswalk};

/// Extra clearance the planner keeps around pedestrians (see `ego.rs`).
pub(crate) const PED_MARGIN: f64 = 0.5;

/// Places a crosswalk whose near edge the ego would reach at `t_arr`; returns the world
/// (already set on the builder) and the crosswalk.
pub(crate) fn crosswalk_world(b: &mut Builder, t_arr: f64) -> Crosswalk {
    let hr = b.road.half_road();
    let x0 = b.arrival(t_arr);
    if b.chance(0.5) {
        let cw = Crosswalk {
            x0,
            x1: x0 + b.uniform(3.0, 4.0),
        };
        let world = b.make_world(None, Some(cw));
        b.world = Some(world);
        cw
    } else {
        let xi = x0 + CROSSWALK_DEPTH + hr;
        let inter = b.intersection(xi, Control::None);
        let world = b.make_world(Some(inter), None);
        b.world = Some(world);
        Crosswalk {
            x0,
            x1: x0 + CROSSWALK_DEPTH,
        }
    }
}

/// A walker who enters the ego's path band at `t_conflict`, from the right (`from_right`) or
/// the left curb, at lateral offset `x` on the crosswalk and `y_shift` along the walk.
#[allow(clippy::too_many_arguments)]
pub(crate) fn crosser(
    b: &mut Builder,
    x: f64,
    from_right: bool,
    t_conflict: f64,
    speed: f64,
    y_shift: f64,
    child: Option<bool>,
    role: Role,
) -> usize {
    let hr = b.road.half_road();
    let (band_lo, band_hi) = b.ego_band();
    let half = 0.2 + PED_MARGIN;
    let (curb_y, heading, entry_y) = if from_right {
        (-hr - 0.5 + y_shift, FRAC_PI_2, band_lo - half)
    } else {
        (hr + 0.5 + y_shift, -FRAC_PI_2, band_hi + half)
    };
    let dist = (entry_y - curb_y).abs();
    let start = t_conflict - dist / speed - 0.3;
    let travel = 2.0 * hr + 1.2 - y_shift * if from_right { 1.0 } else { -1.0 };
    let m = b.walker(x, curb_y, heading, speed, start, travel);
    b.add_pedestrian(child, m, role)
}

pub(crate) fn build(b: &mut Builder) {
    let t_arr = b.uniform(6.0, 8.0);
    let cw = crosswalk_world(b, t_arr);
    let child = b.chance(b.cfg.appearance.child_share);
    let speed = if child {
        b.uniform(0.9, 1.2)
    } else {
        b.uniform(1.1, 1.6)
    };
    let from_right = b.chance(0.5);
    let t_conflict = t_arr + b.uniform(-1.5, 0.3);
    let x = (cw.x0 + cw.x1) / 2.0 + b.uniform(-0.8, 0.8);
    let cause = crosser(
        b,
        x,
        from_right,
        t_conflict,
        speed,
        0.0,
        Some(child),
        Role::Cause,
    );
    b.intent = Intent::Object(cause);
    let world = b.world.take().expect("crosswalk_world sets the world");
    b.add_distractors(&world, &Distractors::default());
    b.world = Some(world);
}
