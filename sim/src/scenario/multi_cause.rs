//! A group of pedestrians crosses together: while any one of them is still on the ego's path
//! the ego must wait, so no single removal frees it — only removing the whole group does.

use crate::agents::Role;
use crate::scenario::Intent;
use crate::scenario::common::{Builder, Distractors};
use crate::scenario::crossing_pedestrian::{crosser, crosswalk_world};

pub(crate) fn build(b: &mut Builder) {
    let t_arr = b.uniform(6.0, 8.0);
    let cw = crosswalk_world(b, t_arr);
    let n = b.rng_range(3, 5);
    let from_right = b.chance(0.5);
    let speed = b.uniform(1.05, 1.4);
    let t_conflict = t_arr + b.uniform(-1.2, 0.0);
    let mut group = Vec::with_capacity(n);
    for k in 0..n {
        let x = b.uniform(cw.x0 + 0.4, cw.x1 - 0.4);
        // Spread along the walk so the members do not all hide behind each other.
        let shift = (k as f64 - (n as f64 - 1.0) / 2.0) * 0.75 + b.uniform(-0.15, 0.15);
        let v = speed + b.uniform(-0.05, 0.05);
        group.push(crosser(
            b,
            x,
            from_right,
            t_conflict,
            v,
            shift,
            None,
            Role::Cause,
        ));
    }
    b.intent = Intent::Group(group);
    let world = b.world.take().expect("crosswalk_world sets the world");
    b.add_distractors(&world, &Distractors::default());
    b.world = Some(world);
}
