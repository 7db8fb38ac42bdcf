//! No interaction: the ego cruises past distractors (a faster car ahead, parked cars,
//! pedestrians, oncoming traffic, cars waiting at a green intersection, a car from the left
//! that gives way to the ego at an uncontrolled one).

use crate::agents::{Motion, Role};
use crate::scenario::Intent;
use crate::scenario::common::{Builder, Distractors};
use crate::world::{Control, LightTiming};

pub(crate) fn build(b: &mut Builder) {
    let world = if b.chance(0.5) {
        let t = b.uniform(2.0, 8.0);
        let xi = b.arrival(t) + 10.0;
        let control = if b.chance(0.6) {
            Control::Light(LightTiming {
                yellow_at_s: None,
                yellow_s: 3.0,
                green_at_s: None,
            })
        } else {
            Control::None
        };
        let inter = b.intersection(xi, control);
        b.make_world(Some(inter), None)
    } else {
        b.make_world(None, None)
    };
    if let Some(i) = world.intersection
        && i.control == Control::None
        && b.chance(0.6)
    {
        // A car from the left on a collision course that gives way: TTC flags it, the ego
        // (with priority) drives on.
        let t = (i.x - crate::ego::EGO_FRONT) / b.v0() + b.uniform(-1.0, 1.0);
        b.yielding_cross_car(i.x, t.max(1.5));
    }
    if b.chance(0.4) {
        // A car ahead in the ego lane that pulls away: present, big, and not a cause.
        let kind = b.distractor_vehicle_kind();
        let v = b.v0() + b.uniform(2.5, 4.0);
        let x = crate::ego::EGO_FRONT + b.uniform(35.0, 60.0);
        let y = b.road.ego_lane_y() + b.uniform(-0.2, 0.2);
        b.add_vehicle(kind, Motion::constant(x, y, 0.0, v), Role::Distractor);
    }
    b.intent = Intent::Go;
    b.add_distractors(&world, &Distractors::default());
    b.world = Some(world);
}
