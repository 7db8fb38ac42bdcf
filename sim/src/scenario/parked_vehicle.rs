//! A vehicle stands double-parked in the ego's lane; the ego slows down and deviates around
//! it through the (clear) oncoming lane. Hazard lights are as common on it as on cars parked
//! at the curb. Same-role distractors: a car further ahead in the ego lane driving away, and
//! a pedestrian on the roadway in the parking strip, off the ego's path, and a car parked at
//! the curb right before it (double parking happens beside the parked row).

use rand::Rng;

use crate::agents::{Kind, Motion, Role};
use crate::scenario::Intent;
use crate::scenario::common::{Builder, Distractors};

pub(crate) fn build(b: &mut Builder) {
    let t_arr = b.uniform(5.5, 7.5);
    let world = b.make_world(None, None);
    let kind = match b.rng.random_range(0..10) {
        0..=5 => Kind::Car,
        6..=8 => Kind::Suv,
        _ => Kind::Bus,
    };
    let idx = b.add_vehicle(kind, Motion::stationary(0.0, 0.0, 0.0), Role::Cause);
    let l = b.agents[idx].length;
    let x = b.arrival(t_arr) + l / 2.0;
    let y = b.road.ego_lane_y() - b.uniform(0.2, 1.1);
    let heading = b.uniform(-0.06, 0.06);
    b.agents[idx].trajectory = Motion::stationary(x, y, heading).sample(b.dt, b.steps);
    // The same share as cars parked at the curb: hazard lights do not give the cause away.
    b.agents[idx].hazard_lights = b.chance(0.15);
    b.park(idx);
    if b.chance(0.7) {
        // Double parking happens beside the parked row: a car at the curb just before it.
        let kind = if b.chance(0.8) { Kind::Car } else { Kind::Suv };
        let c = b.add_vehicle(kind, Motion::stationary(0.0, 0.0, 0.0), Role::Distractor);
        let (cl, cw) = (b.agents[c].length, b.agents[c].width);
        let hr = b.road.half_road();
        let cx = x - l / 2.0 + b.uniform(-4.0, 1.0) - cl / 2.0;
        let cy = -hr + cw / 2.0 + b.uniform(0.1, 0.3);
        b.agents[c].trajectory = Motion::stationary(cx, cy, 0.0).sample(b.dt, b.steps);
        b.agents[c].hazard_lights = b.chance(0.15);
        b.park(c);
    }
    if b.chance(0.4) {
        let kind = b.distractor_vehicle_kind();
        let v = b.v0() + b.uniform(1.0, 3.0);
        let ahead = x + l / 2.0 + b.uniform(35.0, 60.0);
        let y = b.road.ego_lane_y() + b.uniform(-0.2, 0.2);
        b.add_vehicle(kind, Motion::constant(ahead, y, 0.0, v), Role::Distractor);
    }
    if b.chance(0.6) {
        let near = x - l / 2.0 - b.uniform(14.0, 30.0);
        b.roadway_bystander(&world, near - 4.0, near);
    }
    b.intent = Intent::Object(idx);
    b.add_distractors(
        &world,
        &Distractors {
            no_parking: vec![(x - l / 2.0 - 12.0, x + l / 2.0 + 10.0)],
            oncoming_keep_clear: Some((
                (x - l / 2.0 - 30.0, x + l / 2.0 + 15.0),
                (t_arr - 4.0, t_arr + 9.0),
            )),
            ..Distractors::default()
        },
    );
    b.world = Some(world);
}
