//! A car (a quarter of the time a cyclist) from the ego's right crosses at an uncontrolled intersection; it has priority (the
//! rule of the right), so the ego yields. Often a second car comes from the left on a
//! constant-velocity collision course — the course a TTC rule flags — but it must give way,
//! brakes to its line and waits for the ego: not a cause. A pedestrian may stand on the
//! roadway in the parking strip beyond the junction, off the ego's path. Benchmark v3
//! ([`build_v3`]) makes the cause a car told from its look-alikes only by its turn signal.

use std::f64::consts::FRAC_PI_2;

use crate::agents::{Kind, Motion, Reaction, Role};
use crate::scenario::Intent;
use crate::scenario::common::{Approach, Builder, Distractors};
use crate::world::{CROSSWALK_DEPTH, Control};

pub(crate) fn build(b: &mut Builder) {
    if b.v3() {
        return build_v3(b);
    }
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

/// Share of v3 clips whose cause is a signalling car. Above a half because a waiting ego
/// makes long stop windows and the crossing cause short ones: near this share both kinds
/// weigh alike among the scored windows.
const SIGNALLING_SHARE: f64 = 0.75;

/// How long the ego has stood at its line before the signalling car turns, seconds (drawn in
/// this range). A clip is 10 s with its onset at frame 3–6, and the ego stands at the earliest
/// 1.5 s after the onset, so a dwell of 8.5 s or more keeps the pull-out after the last frame:
/// a signaller that moved inside the stop would be named by its motion alone (round 1 of the
/// v3 notes, `models/results/v3/notes.md`: box-only 79–90 % on such windows).
const SIGNALLER_DWELL_S: (f64, f64) = (8.5, 10.0);

/// Where the corner car's nose stands, metres from the ego road's kerb (drawn in this range):
/// crept into the cross street's crosswalk, as drivers do at a junction they cannot see into.
/// Round 1 had both corner cars side by side at the line; from the ego's camera the car in
/// the lane (nearer the ego) then hid the one by the kerb in most windows, and whichever stayed
/// visible was usually the cause (notes.md). With the kerb-side car a car length further
/// forward, the rays to it pass in front of the lane car, so both are seen
/// (`sim/tests/crossing_vehicle_v3.rs`). Setting the lane car back instead does not work: at
/// the ego's line a car set back leaves the 75° image on the right.
const CORNER_NOSE_FROM_KERB_M: (f64, f64) = (0.4, 1.2);

/// Benchmark v3: the cause is told from its look-alikes by a pixel cue, not by its box. Every
/// clip has a car standing at the right-hand corner of the cross street, nose to the junction,
/// a driver at the wheel (brake lamps lit), crept into the crosswalk. In 75 % of the clips a
/// second car waits beside it at the line,
/// and one of the two — either — has its left turn signal on: about to turn across the ego's
/// path, and having priority, it is the cause; the ego stops at its line. The signaller first
/// waits out the traffic of its own street (the cars from the ego's left that stream through
/// in front of the waiting ego, too late to matter to a free ego) and pulls out only after the
/// ego has waited [`SIGNALLER_DWELL_S`] — after the clip's last frame — so inside the labelled
/// stop both corner cars stand still and only the signal tells them apart
/// ([`Reaction::CrossWhenEgoStops`]). In the others nobody signals and the cause is a car (or
/// cyclist) crossing from the right, past the corner car. So the corner car is the cause in
/// some clips and not in others, and which of two waiting cars matters is written only in
/// their lamps.
fn build_v3(b: &mut Builder) {
    let t_arr = b.uniform(6.0, 8.0);
    let xi = b.arrival(t_arr) + b.road.lane_w;
    let inter = b.intersection(xi, Control::None);
    let world = b.make_world(Some(inter), None);
    let hr = b.road.half_road();
    let (band_lo, band_hi) = b.ego_band();
    let lane_w = b.road.lane_w;
    let signalling = b.chance(SIGNALLING_SHARE);
    let strip_x = |w: f64, b: &mut Builder| xi + hr - w / 2.0 - b.uniform(0.1, 0.3);
    let corner_nose = b.uniform(CORNER_NOSE_FROM_KERB_M.0, CORNER_NOSE_FROM_KERB_M.1);
    let corner = waiting_car(b, strip_x, corner_nose);
    let cause = if signalling {
        let at_line = CROSSWALK_DEPTH + b.uniform(-0.5, 1.0);
        let beside = waiting_car(
            b,
            |_, b: &mut Builder| xi + lane_w / 2.0 + b.uniform(-0.2, 0.2),
            at_line,
        );
        let signaller = if b.chance(0.5) { corner } else { beside };
        let l = b.agents[signaller].length;
        b.agents[signaller].role = Role::Cause;
        b.roles[signaller] = Role::Cause;
        b.agents[signaller].turn_signal = true;
        b.agents[signaller].reaction = Reaction::CrossWhenEgoStops {
            speed: b.uniform(5.0, 7.0),
            travel: 2.0 * (hr + CROSSWALK_DEPTH) + l + 10.0,
            zebra_x0: world.stop_line_x().unwrap_or(xi - hr),
            zebra_x1: xi + hr,
            give_up_s: 40.0,
            dwell_s: b.uniform(SIGNALLER_DWELL_S.0, SIGNALLER_DWELL_S.1),
        };
        // Cross traffic from the left passes in front of the waiting ego, seen side-on in
        // the junction as a crossing cause is, yet 3.5 s or more after a free ego would have
        // been through: without the signalling car it never meets the ego.
        let t_free_clear = (xi + hr - crate::ego::EGO_FRONT + crate::ego::EGO_REAR) / b.v0();
        let mut t_left = t_free_clear + b.uniform(1.5, 2.5);
        for _ in 0..b.rng_range(1, 3) {
            t_left += b.uniform(2.0, 3.0);
            let speed = b.uniform(6.0, 9.0);
            b.cross_vehicle(
                xi,
                Approach::Southbound,
                band_hi,
                t_left,
                speed,
                Role::Distractor,
            );
        }
        signaller
    } else {
        let t_conflict = t_arr + b.uniform(-1.0, 0.3);
        let crossing = if b.chance(b.cfg.variants.crossing_cyclist) {
            let speed = b.uniform(4.0, 6.5);
            let idx = b.add_cyclist(Motion::stationary(0.0, 0.0, 0.0), Role::Cause);
            let cl = b.agents[idx].length;
            let cx = xi + lane_w / 2.0 + b.uniform(-0.5, 0.8);
            let y0 = band_lo - cl / 2.0 - speed * t_conflict;
            b.agents[idx].trajectory =
                Motion::constant(cx, y0, FRAC_PI_2, speed).sample(b.dt, b.steps);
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
        if b.chance(b.cfg.variants.yielding_car) {
            let t_course = t_arr + b.uniform(-2.5, 0.5);
            b.yielding_cross_car(xi, t_course.max(1.5));
        } else {
            // A bus or van waiting on the cross street from the left, at its line: near,
            // large, a driver at the wheel, and it gives way.
            let kind = if b.chance(0.5) { Kind::Bus } else { Kind::Suv };
            let bus = b.add_vehicle(kind, Motion::stationary(0.0, 0.0, 0.0), Role::Distractor);
            let bl = b.agents[bus].length;
            let by = hr + CROSSWALK_DEPTH + 1.0 + bl / 2.0;
            b.agents[bus].trajectory =
                Motion::stationary(xi - lane_w / 2.0, by, -FRAC_PI_2).sample(b.dt, b.steps);
        }
        crossing
    };
    // An oncoming car waiting beyond the junction to turn left across the ego's path (it must
    // give way): standing, lamps lit, and half the time signalling — a lit signal alone does
    // not name the cause.
    let turner = b.add_vehicle(
        Kind::Car,
        Motion::stationary(0.0, 0.0, 0.0),
        Role::Distractor,
    );
    let tl = b.agents[turner].length;
    let turner_x = xi + hr + CROSSWALK_DEPTH + b.uniform(0.5, 2.0) + tl / 2.0;
    let turner_y = b.road.oncoming_lane_y() + b.uniform(-0.3, 0.1);
    b.agents[turner].trajectory =
        Motion::stationary(turner_x, turner_y, std::f64::consts::PI).sample(b.dt, b.steps);
    b.agents[turner].turn_signal = b.chance(0.5);
    // Round 2: more standing cars with a driver (lamps lit), so that "a lit car" names no one
    // once the signaller stands still through the stop: a car queued behind the turner (70 %),
    // and one stopped at the kerb beyond the junction on the right (someone being dropped off).
    let mut oncoming_clear_to = turner_x + tl;
    let mut no_parking = Vec::new();
    if b.chance(0.7) {
        let queued = b.add_vehicle(
            Kind::Car,
            Motion::stationary(0.0, 0.0, 0.0),
            Role::Distractor,
        );
        let ql = b.agents[queued].length;
        let qx = turner_x + tl / 2.0 + b.uniform(1.5, 3.0) + ql / 2.0;
        let qy = b.road.oncoming_lane_y() + b.uniform(-0.3, 0.1);
        b.agents[queued].trajectory =
            Motion::stationary(qx, qy, std::f64::consts::PI).sample(b.dt, b.steps);
        oncoming_clear_to = qx + ql;
    }
    {
        let kind = if b.chance(0.3) { Kind::Suv } else { Kind::Car };
        let stopped = b.add_vehicle(kind, Motion::stationary(0.0, 0.0, 0.0), Role::Distractor);
        let (sl, sw) = (b.agents[stopped].length, b.agents[stopped].width);
        let sx = xi + hr + CROSSWALK_DEPTH + b.uniform(2.0, 8.0) + sl / 2.0;
        b.agents[stopped].trajectory =
            Motion::stationary(sx, -hr + sw / 2.0 + 0.2, 0.0).sample(b.dt, b.steps);
        no_parking.push((sx - sl / 2.0 - 3.0, sx + sl / 2.0 + 3.0));
    }
    // A van standing at the near left corner, across the road before the junction: nearer and
    // larger than either car while the ego waits at its line.
    let van = b.add_vehicle(
        Kind::Suv,
        Motion::stationary(0.0, 0.0, 0.0),
        Role::Distractor,
    );
    let (vl, vw) = (b.agents[van].length, b.agents[van].width);
    let vx = xi - hr - CROSSWALK_DEPTH - b.uniform(1.0, 4.0) - vl / 2.0;
    b.agents[van].trajectory =
        Motion::stationary(vx, hr - vw / 2.0 - 0.2, std::f64::consts::PI).sample(b.dt, b.steps);
    // Round 2: a delivery van with its driver in the cab (lamps lit, like every standing car
    // with a driver), no longer parked and dark: one more lit car that is no cause.
    if b.chance(0.6) {
        let beyond = xi + hr + CROSSWALK_DEPTH + b.uniform(2.0, 15.0);
        b.roadway_bystander(&world, beyond, beyond + 4.0);
    }
    b.intent = Intent::Object(cause);
    b.add_distractors(
        &world,
        &Distractors {
            busy_approaches: vec![Approach::Northbound, Approach::Southbound],
            oncoming_keep_clear: Some(((xi - hr - 10.0, oncoming_clear_to), (0.0, 30.0))),
            no_parking,
        },
    );
    b.world = Some(world);
}

/// A car standing on the cross street's right-hand approach, nose to the junction `nose`
/// metres from the ego road's kerb (the line is [`CROSSWALK_DEPTH`] back), at `x(width)`: a
/// driver waiting (brake lamps lit under v3), no signal yet.
fn waiting_car(b: &mut Builder, x: impl Fn(f64, &mut Builder) -> f64, nose: f64) -> usize {
    let hr = b.road.half_road();
    let kind = if b.chance(0.3) { Kind::Suv } else { Kind::Car };
    let idx = b.add_vehicle(kind, Motion::stationary(0.0, 0.0, 0.0), Role::Distractor);
    let (l, w) = (b.agents[idx].length, b.agents[idx].width);
    let x = x(w, b);
    let y = -(hr + nose + l / 2.0);
    b.agents[idx].trajectory = Motion::stationary(x, y, FRAC_PI_2).sample(b.dt, b.steps);
    idx
}
