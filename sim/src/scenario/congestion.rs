//! The lead vehicle in the ego's lane slows down and stops (a jam ahead); the ego follows
//! it down by car-following.

use crate::agents::{Kind, Motion, Role, SpeedPhase};
use crate::scenario::Intent;
use crate::scenario::common::{Builder, Distractors};

pub(crate) fn build(b: &mut Builder) {
    let world = b.make_world(None, None);
    let kind = if b.chance(0.1) {
        Kind::Bus
    } else if b.chance(0.3) {
        Kind::Suv
    } else {
        Kind::Car
    };
    let idx = b.add_vehicle(kind, Motion::stationary(0.0, 0.0, 0.0), Role::Cause);
    let l = b.agents[idx].length;
    let v0 = b.v0();
    // Far enough that following it is not yet braking (IDM's desired gap is s0 + v·T).
    let desired_gap = b.ego.min_gap + v0 * b.ego.time_gap;
    let gap = b.uniform(25.0, 40.0).max(1.8 * desired_gap);
    let speed = v0 + b.uniform(0.5, 1.5);
    let brake_at = b.uniform(2.0, 4.0);
    let decel = b.uniform(2.5, 4.0);
    let final_speed = if b.chance(0.6) {
        0.0
    } else {
        b.uniform(0.5, 1.5)
    };
    let m = Motion {
        x: crate::ego::EGO_FRONT + gap + l / 2.0,
        y: b.road.ego_lane_y() + b.uniform(-0.2, 0.2),
        heading: 0.0,
        speed,
        phases: vec![SpeedPhase {
            at_s: brake_at,
            target: final_speed,
            accel: decel,
        }],
        max_travel_m: None,
    };
    b.agents[idx].trajectory = m.sample(b.dt, b.steps);
    b.intent = Intent::Object(idx);
    b.add_distractors(&world, &Distractors::default());
    b.world = Some(world);
}
