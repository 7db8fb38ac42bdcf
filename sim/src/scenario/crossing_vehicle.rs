//! A car (a quarter of the time a cyclist) from the ego's right crosses at an uncontrolled intersection; it has priority (the
//! rule of the right), so the ego yields. Often a second car comes from the left on a
//! constant-velocity collision course — the course a TTC rule flags — but it must give way,
//! brakes to its line and waits for the ego: not a cause. A pedestrian may stand on the
//! roadway in the parking strip beyond the junction, off the ego's path.

use std::f64::consts::FRAC_PI_2;

use crate::agents::{Motion, Role};
use crate::scenario::Intent;
use crate::scenario::common::{Approach, Builder, Distractors};
use crate::world::Control;

pub(crate) fn build(b: &mut Builder) {
    let t_arr = b.uniform(6.0, 8.0);
    let xi = b.arrival(t_arr) + b.road.lane_w;
    let inter = b.intersection(xi, Control::None);
    let world = b.make_world(Some(inter), None);
    let (band_lo, _) = b.ego_band();
    let t_conflict = t_arr + b.uniform(-1.0, 0.3);
    let cause = if b.chance(b.cfg.variants.crossing_cyclist) {
        // A cyclist from the right: the same priority, a fifth of the size.
        let speed = b.uniform(4.0, 6.5);
        let m = Motion::constant(0.0, 0.0, FRAC_PI_2, speed);
        let idx = b.add_cyclist(m, Role::Cause);
        let l = b.agents[idx].length;
        let x = xi + b.road.lane_w / 2.0 + b.uniform(-0.5, 0.8);
        let y0 = band_lo - l / 2.0 - speed * t_conflict;
        b.agents[idx].trajectory = Motion::constant(x, y0, FRAC_PI_2, speed).sample(b.dt, b.steps);
        idx
    } else {
        let speed = b.uniform(6.0, 11.0);
        b.cross_vehicle(
            xi,
            Approach::Northbound,
            band_lo,
            t_conflict,
            speed,
            Role::Cause,
        )
    };
    let mut busy = vec![Approach::Northbound];
    if b.chance(b.cfg.variants.yielding_car) {
        let t_course = t_conflict + b.uniform(-2.0, 0.5);
        b.yielding_cross_car(xi, t_course.max(1.5));
        busy.push(Approach::Southbound);
    }
    if b.chance(0.6) {
        // Beyond the junction, in the parking strip: ahead of the ego while it waits.
        let hr = b.road.half_road();
        let beyond = xi + hr + crate::world::CROSSWALK_DEPTH + b.uniform(2.0, 15.0);
        b.roadway_bystander(&world, beyond, beyond + 4.0);
    }
    b.intent = Intent::Object(cause);
    b.add_distractors(
        &world,
        &Distractors {
            busy_approaches: busy,
            ..Distractors::default()
        },
    );
    b.world = Some(world);
}
