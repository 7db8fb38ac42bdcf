//! A pedestrian makes the ego stop at a crosswalk (mid-block or at an intersection), in one of
//! four ways (weights in the config's `[variants]`), each of which a collision rule or a
//! position rule sees differently:
//! - **waiting at the kerb** (reactive): the pedestrian stands at the zebra's kerb facing the
//!   road; the ego stops for them (their speed is 0: a constant-velocity TTC sees no course),
//!   and they cross once the ego has stopped; a second pedestrian loiters at the same kerb
//!   facing along the sidewalk and is not a cause;
//! - **stepping out from behind a van** at the curb: seen late, a hard brake;
//! - **crossing**: already walking over the zebra when the ego arrives;
//! - **the chain**: a lead car ahead in the ego's lane stops for the pedestrian crossing in
//!   front of it, and the ego stops behind the lead. The ego brakes *for the lead*, yet the
//!   cause is the pedestrian: without them the lead would not have stopped (the lead reacts
//!   to the walker, [`Reaction::StopForWalker`], and is re-simulated with the ego), while
//!   without the lead the ego still meets the pedestrian on the zebra.
//!
//! Any variant may add a pedestrian on the roadway who crossed the same zebra earlier and is
//! past the ego's lane (slowly walking on through the oncoming lane): same place, same
//! category, not a cause. Benchmark v3 adds same-place twins to every variant
//! ([`same_place_twins`]).

use std::f64::consts::FRAC_PI_2;

use crate::agents::{Kind, Motion, Reaction, Role};
use crate::ego::EGO_FRONT;
use crate::scenario::Intent;
use crate::scenario::common::{Builder, Distractors};
use crate::world::{CROSSWALK_DEPTH, Control, Crosswalk};

/// Extra clearance the planner keeps around pedestrians (see `ego.rs`).
pub(crate) const PED_MARGIN: f64 = crate::ego::PEDESTRIAN_MARGIN;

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

/// A pedestrian standing at the kerb of `cw`, facing the road, who crosses once the ego has
/// stopped for them (or has passed).
pub(crate) fn kerb_waiter(b: &mut Builder, cw: Crosswalk, from_right: bool, role: Role) -> usize {
    let hr = b.road.half_road();
    let x = b.uniform(cw.x0 + 0.5, cw.x1 - 0.5);
    let (y, heading) = if from_right {
        (-hr - b.uniform(0.3, 0.7), FRAC_PI_2)
    } else {
        (hr + b.uniform(0.3, 0.7), -FRAC_PI_2)
    };
    let speed = b.uniform(1.1, 1.5);
    let idx = b.add_pedestrian(Some(false), Motion::stationary(x, y, heading), role);
    b.agents[idx].reaction = Reaction::CrossWhenEgoStops {
        speed,
        travel: 2.0 * hr + 1.0,
        zebra_x0: cw.x0,
        zebra_x1: cw.x1,
        give_up_s: 40.0,
        dwell_s: 0.0,
    };
    idx
}

/// A lead car `gap` metres ahead of the ego's front that drives at `speed` and stops for
/// walker `walker`.
fn lead_stopping_for(b: &mut Builder, walker: usize, gap: f64, speed: f64) -> usize {
    let lead = b.add_vehicle(
        Kind::Car,
        Motion::stationary(0.0, 0.0, 0.0),
        Role::Distractor,
    );
    let lane_y = b.road.ego_lane_y();
    let y = lane_y + b.uniform(-0.15, 0.15);
    let x0 = EGO_FRONT + gap + b.agents[lead].length / 2.0;
    b.agents[lead].trajectory = Motion::constant(x0, y, 0.0, speed).sample(b.dt, b.steps);
    b.agents[lead].reaction = Reaction::StopForWalker {
        speed,
        decel: b.uniform(3.0, 4.5),
        yield_to: walker,
        lane_y,
    };
    lead
}

/// Which of the four variants a clip is, from the configured weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Variant {
    Waiting,
    BehindVan,
    Crossing,
    Chain,
}

fn pick_variant(b: &mut Builder) -> Variant {
    let v = &b.cfg.variants;
    let weights = [
        (Variant::Waiting, v.pedestrian_waiting),
        (Variant::BehindVan, v.pedestrian_behind_van),
        (Variant::Crossing, v.pedestrian_crossing),
        (Variant::Chain, v.pedestrian_chain),
    ];
    let total: f64 = weights.iter().map(|w| w.1).sum();
    let mut u = b.uniform(0.0, total);
    for (variant, w) in weights {
        if u < w {
            return variant;
        }
        u -= w;
    }
    Variant::Crossing
}

pub(crate) fn build(b: &mut Builder) {
    let variant = pick_variant(b);
    if variant == Variant::Chain {
        return chain(b);
    }
    let t_arr = b.uniform(6.0, 8.0);
    let cw = crosswalk_world(b, t_arr);
    let from_right = b.chance(0.5);
    let cause = if variant == Variant::Waiting {
        let c = kerb_waiter(b, cw, from_right, Role::Cause);
        let loiter_right = b.chance(0.5);
        b.kerb_loiterer(cw, loiter_right);
        c
    } else if variant == Variant::BehindVan {
        // A van or bus parked at the curb before the crosswalk hides a pedestrian who steps
        // out in front of it: seen late, a hard brake.
        let kind = if b.chance(0.3) { Kind::Bus } else { Kind::Suv };
        let van = b.add_vehicle(kind, Motion::stationary(0.0, 0.0, 0.0), Role::Distractor);
        let (l, w) = (b.agents[van].length, b.agents[van].width);
        let hr = b.road.half_road();
        let van_front = cw.x0 - b.uniform(5.0, 9.0);
        let van_y = -hr + w / 2.0 + 0.15;
        b.agents[van].trajectory =
            Motion::stationary(van_front - l / 2.0, van_y, 0.0).sample(b.dt, b.steps);
        b.park(van);
        let speed = b.uniform(1.3, 1.8);
        let x = van_front + b.uniform(0.5, 0.9);
        // The ego's front is 13–22 m short of the pedestrian's path when they enter it.
        let v0 = b.v0();
        let t_conflict = (x - b.uniform(13.0, 22.0) - crate::ego::EGO_FRONT) / v0;
        crosser(b, x, true, t_conflict, speed, 0.9, Some(false), Role::Cause)
    } else {
        let child = b.chance(b.cfg.appearance.child_share);
        let speed = if child {
            b.uniform(0.9, 1.2)
        } else {
            b.uniform(1.1, 1.6)
        };
        let t_conflict = t_arr + b.uniform(-1.5, 0.3);
        let x = (cw.x0 + cw.x1) / 2.0 + b.uniform(-0.8, 0.8);
        crosser(
            b,
            x,
            from_right,
            t_conflict,
            speed,
            0.0,
            Some(child),
            Role::Cause,
        )
    };
    b.intent = Intent::Object(cause);
    bystanders(b, cw, true);
}

/// The chain: the ego follows the lead in its lane at a steady speed below its own desired
/// one, at IDM's equilibrium gap (plain car following, `go`); the lead meets a walker who
/// steps onto its lane when its front is 12–20 m short of the zebra, stops, and the ego stops
/// behind it. Following closely matters: without the lead the ego reaches the zebra while the
/// walker is still in its lane, so the lead alone is not a cause.
fn chain(b: &mut Builder) {
    let v0 = b.v0();
    let speed = v0 * b.uniform(0.72, 0.85);
    b.ego.initial_speed = speed;
    // IDM at rest relative to the lead: a_max·(1 − (v/v0)⁴) = a_max·(s*/s)², s* = s0 + v·T.
    let s_star = b.ego.min_gap + speed * b.ego.time_gap;
    let gap = 1.05 * s_star / (1.0 - (speed / v0).powi(4)).sqrt();
    let lead_len = 4.5; // about a car's length, for timing only
    let x0 = EGO_FRONT + gap + lead_len / 2.0;
    let t_conflict = b.uniform(3.5, 6.0);
    let cw_x0 = x0 + lead_len / 2.0 + speed * t_conflict + b.uniform(12.0, 20.0);
    let t_arr = (cw_x0 - EGO_FRONT) / v0;
    let cw = crosswalk_world(b, t_arr);
    // Mostly from the far kerb: a walker from the right may have left the ego's lane by the
    // time an ego without the lead would arrive, which makes the lead a second cause (such
    // proposals are redrawn).
    let from_right = b.chance(0.3);
    let speed_walk = b.uniform(0.9, 1.3);
    let x = (cw.x0 + cw.x1) / 2.0 + b.uniform(-0.6, 0.6);
    let walker = crosser(
        b,
        x,
        from_right,
        t_conflict,
        speed_walk,
        0.0,
        Some(false),
        Role::Cause,
    );
    lead_stopping_for(b, walker, gap, speed);
    b.intent = Intent::Object(walker);
    bystanders(b, cw, false);
}

/// Same-role distractors around the zebra, then the street's usual ones.
fn bystanders(b: &mut Builder, cw: Crosswalk, late_crosser: bool) {
    let world = b.world.take().expect("crosswalk_world sets the world");
    let v3 = b.v3();
    if b.chance(if v3 { 0.9 } else { 0.6 }) {
        // A pedestrian who crossed the same zebra earlier, from the right, slowly: past the
        // ego's lane long before the ego is near, still on the roadway while it waits.
        let hr = b.road.half_road();
        let x = b.uniform(cw.x0 + 0.3, cw.x1 - 0.3);
        let speed = b.uniform(0.75, 1.0);
        let t_cleared = b.uniform(0.5, 2.0);
        let (_, band_hi) = b.ego_band();
        let exit_y = band_hi + 0.2 + PED_MARGIN;
        let start = t_cleared - (exit_y + hr + 0.5) / speed;
        let m = b.walker(x, -hr - 0.5, FRAC_PI_2, speed, start, 2.0 * hr + 1.2);
        b.add_pedestrian(None, m, Role::Distractor);
    }
    if b.chance(if v3 { 0.8 } else { 0.5 }) {
        // Someone standing in the street at the zebra's near edge, facing along the road
        // (stepped off the kerb, talking on the phone): on the roadway, in front of the
        // waiting ego, not crossing.
        let hr = b.road.half_road();
        let x = cw.x0 - b.uniform(0.4, 1.2);
        let y = -hr + b.uniform(0.4, 0.9);
        let heading = if b.chance(0.5) {
            0.0
        } else {
            std::f64::consts::PI
        };
        b.add_pedestrian(None, Motion::stationary(x, y, heading), Role::Distractor);
    }
    if v3 {
        same_place_twins(b, cw, late_crosser);
    }
    b.add_distractors(
        &world,
        &Distractors {
            no_parking: vec![(cw.x0 - 16.0, cw.x1 + 3.0)],
            ..Distractors::default()
        },
    );
    b.world = Some(world);
}

/// Share of v3 crossing-pedestrian clips with a pedestrian who has just crossed from the far
/// kerb and stands at the near one, back to the road ([`same_place_twins`]).
const JUST_CROSSED_SHARE: f64 = 0.8;

/// Benchmark v3's same-place twins of the cause, in every variant: a pedestrian at the same
/// zebra's kerb facing along the sidewalk (a waiting crosser faces the road: the pixels tell
/// them apart, the box does not); someone who has just crossed from the far kerb and stands
/// at the near one with their back to the road (round 2); and — except in the chain, whose
/// ego is slower — a pedestrian who steps onto the zebra from either kerb while the ego waits,
/// so late that without the cause the ego would have been through before they came: on the
/// zebra where a crossing cause walks, not a cause.
fn same_place_twins(b: &mut Builder, cw: Crosswalk, late_crosser: bool) {
    let right = b.chance(0.5);
    b.kerb_loiterer(cw, right);
    if b.chance(JUST_CROSSED_SHARE) {
        // Round 2: someone who crossed from the far kerb before the ego came and steps up onto
        // the near kerb, then stands there with their back to the road — where a kerb waiter
        // from the right stands facing it. The box is the same; which way they face (and, while
        // they still walk, which way they go) is in the pixels.
        let hr = b.road.half_road();
        let x = b.uniform(cw.x0 + 0.3, cw.x1 - 0.3);
        let speed = b.uniform(0.75, 1.0);
        let t_cleared = b.uniform(0.3, 1.2);
        let (band_lo, _) = b.ego_band();
        let exit_y = band_lo - 0.2 - PED_MARGIN;
        let start = t_cleared - (hr + 0.5 - exit_y) / speed;
        let m = b.walker(x, hr + 0.5, -FRAC_PI_2, speed, start, 2.0 * hr + 1.2);
        b.add_pedestrian(None, m, Role::Distractor);
    }
    if late_crosser && b.chance(0.8) {
        let t_free_clear = (cw.x1 + crate::ego::EGO_REAR) / b.v0();
        // They wait a step back from the kerb, beyond the planner's kerb reach (so not yet
        // "about to cross"), and reach the kerb only after a free ego has passed the zebra.
        // Round 2: from either kerb. From the near (right) kerb they are in the ego's lane a
        // step after leaving it — in front of the waiting ego, where a crossing cause walks
        // (round 1 had the cause alone in the ego's lane in 97 % of such windows, and a
        // last-frame box rule found it there). Their walk to the lane is shorter, so they set
        // off sooner: still after a free ego's rear has passed the zebra.
        let from_right = b.chance(0.5);
        let delay = if from_right {
            b.uniform(3.0, 4.5)
        } else {
            b.uniform(5.5, 7.5)
        };
        let t_conflict = t_free_clear + delay;
        let speed = b.uniform(1.1, 1.5);
        let x = b.uniform(cw.x0 + 0.4, cw.x1 - 0.4);
        let step_back = crate::ego::KERB_REACH_M - 0.1;
        let y_shift = if from_right { -step_back } else { step_back };
        crosser(
            b,
            x,
            from_right,
            t_conflict,
            speed,
            y_shift,
            Some(false),
            Role::Distractor,
        );
    }
}
