//! A car crosses the ego's path at an uncontrolled intersection; the ego yields.

use crate::agents::Role;
use crate::scenario::Intent;
use crate::scenario::common::{Approach, Builder, Distractors};
use crate::world::Control;

pub(crate) fn build(b: &mut Builder) {
    let t_arr = b.uniform(6.0, 8.0);
    let xi = b.arrival(t_arr) + b.road.lane_w;
    let inter = b.intersection(xi, Control::None);
    let world = b.make_world(Some(inter), None);
    let (band_lo, band_hi) = b.ego_band();
    let t_conflict = t_arr + b.uniform(-1.0, 0.3);
    let speed = b.uniform(6.0, 11.0);
    let approach = if b.chance(0.5) {
        Approach::Northbound
    } else {
        Approach::Southbound
    };
    let y_at = match approach {
        Approach::Northbound => band_lo,
        Approach::Southbound => band_hi,
    };
    let cause = b.cross_vehicle(xi, approach, y_at, t_conflict, speed, Role::Cause);
    b.intent = Intent::Object(cause);
    b.add_distractors(
        &world,
        &Distractors {
            busy_approaches: vec![approach],
            ..Distractors::default()
        },
    );
    b.world = Some(world);
}
