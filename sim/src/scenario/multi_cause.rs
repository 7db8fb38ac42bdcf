//! A group of pedestrians crosses one after another: the members step onto the zebra spread
//! out in time (from both kerbs), so while the ego waits for one the next is already on its
//! way. Removing any single member leaves another that still stops the ego, only removing the
//! whole group frees it, and every member alone would still stop the ego — the group is
//! minimal (checked in [`crate::clip`]).

use crate::agents::Role;
use crate::scenario::Intent;
use crate::scenario::common::{Builder, Distractors};
use crate::scenario::crossing_pedestrian::{crosser, crosswalk_world};

pub(crate) fn build(b: &mut Builder) {
    let t_arr = b.uniform(6.0, 8.0);
    let cw = crosswalk_world(b, t_arr);
    let n = b.rng_range(2, 4);
    let mut t_conflict = t_arr + b.uniform(-1.2, -0.2);
    let mut group = Vec::with_capacity(n);
    for _ in 0..n {
        let x = b.uniform(cw.x0 + 0.4, cw.x1 - 0.4);
        let from_right = b.chance(0.5);
        let v = b.uniform(1.0, 1.5);
        group.push(crosser(
            b,
            x,
            from_right,
            t_conflict,
            v,
            0.0,
            None,
            Role::Cause,
        ));
        t_conflict += b.uniform(1.0, 2.0);
    }
    b.intent = Intent::Group(group);
    let world = b.world.take().expect("crosswalk_world sets the world");
    b.add_distractors(&world, &Distractors::default());
    b.world = Some(world);
}
