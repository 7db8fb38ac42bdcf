//! The lead vehicle in the ego's lane brakes (brake lights lit) and stops or crawls — often
//! behind a queue already standing further ahead; the ego follows it down by car-following
//! and waits behind it. The cars of the queue are in-lane vehicles too, but hidden behind
//! the lead and never what the ego reacts to. A pedestrian may stand on the roadway in the
//! parking strip, off the ego's path. A fifth of the clips have a cyclist riding ahead in
//! the lane instead: the ego catches up, brakes and follows it. Benchmark v3 adds cars
//! standing in the oncoming lane, lit like every vehicle with a driver.

use crate::agents::{Kind, Motion, Role, SpeedPhase};
use crate::scenario::Intent;
use crate::scenario::common::{Builder, Distractors};

pub(crate) fn build(b: &mut Builder) {
    if b.chance(b.cfg.variants.cyclist_ahead) {
        return cyclist_ahead(b);
    }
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
    let stops = b.chance(0.85);
    let final_speed = if stops { 0.0 } else { b.uniform(0.5, 1.5) };
    let lane_y = b.road.ego_lane_y();
    let x0 = crate::ego::EGO_FRONT + gap + l / 2.0;
    let mut phases = vec![SpeedPhase {
        at_s: brake_at,
        target: final_speed,
        accel: decel,
    }];
    // The queue moves on again after a while (so the ego's wait ends inside many clips),
    // unless the lead is stuck behind standing cars.
    let queue_ahead = stops && b.chance(b.cfg.variants.lead_joins_queue);
    if stops && !queue_ahead && b.chance(0.7) {
        let stopped_at = brake_at + speed / decel;
        phases.push(SpeedPhase {
            at_s: stopped_at + b.uniform(1.5, 4.0),
            target: b.uniform(6.0, 9.0),
            accel: b.uniform(1.5, 2.2),
        });
    }
    let m = Motion {
        x: x0,
        y: lane_y + b.uniform(-0.2, 0.2),
        heading: 0.0,
        speed,
        phases,
        max_travel_m: None,
    };
    let trajectory = m.sample(b.dt, b.steps);
    // Where the lead comes to rest, if it stops: the queue it joined stands ahead of it.
    let rest_x = trajectory.poses.last().map_or(x0, |p| p.x);
    b.agents[idx].trajectory = trajectory;
    if queue_ahead {
        let mut front = rest_x + l / 2.0;
        for _ in 0..b.rng_range(1, 2) {
            let k = b.distractor_vehicle_kind();
            let q = b.add_vehicle(k, Motion::stationary(0.0, 0.0, 0.0), Role::Distractor);
            let ql = b.agents[q].length;
            let cx = front + b.uniform(2.0, 3.5) + ql / 2.0;
            let y = lane_y + b.uniform(-0.2, 0.2);
            b.agents[q].trajectory = Motion::stationary(cx, y, 0.0).sample(b.dt, b.steps);
            front = cx + ql / 2.0;
        }
    }
    if b.chance(0.7) {
        // In the parking strip around where the lead comes to rest: ahead of the ego while
        // it waits.
        let rest = x0 + speed * brake_at + speed * speed / (2.0 * decel);
        let at = rest + b.uniform(0.0, 20.0);
        b.roadway_bystander(&world, at, at + 4.0);
    }
    b.intent = Intent::Object(idx);
    let mut keep_clear = None;
    if b.v3() {
        // Benchmark v3: traffic stands the other way too — one or two cars waiting in the
        // oncoming lane around where the lead comes to rest, a driver at each wheel and so
        // brake lamps lit (the one lamp rule), off the ego's path.
        let rest = x0 + speed * brake_at + speed * speed / (2.0 * decel);
        let mut front = rest - b.uniform(5.0, 15.0);
        for _ in 0..b.rng_range(1, 2) {
            let k = b.distractor_vehicle_kind();
            let q = b.add_vehicle(k, Motion::stationary(0.0, 0.0, 0.0), Role::Distractor);
            let ql = b.agents[q].length;
            let cx = front + ql / 2.0;
            let y = b.road.oncoming_lane_y() + b.uniform(-0.2, 0.2);
            b.agents[q].trajectory =
                Motion::stationary(cx, y, std::f64::consts::PI).sample(b.dt, b.steps);
            front = cx + ql / 2.0 + b.uniform(2.0, 3.5);
        }
        keep_clear = Some(((rest - 20.0, front + 10.0), (0.0, 30.0)));
    }
    b.add_distractors(
        &world,
        &Distractors {
            oncoming_keep_clear: keep_clear,
            ..Distractors::default()
        },
    );
    b.world = Some(world);
}

/// A cyclist riding ahead in the ego's lane, slower than the ego: the ego catches up, brakes
/// and follows it (it overtakes only standing vehicles).
fn cyclist_ahead(b: &mut Builder) {
    let world = b.make_world(None, None);
    let speed = b.uniform(3.5, 5.5);
    let x = crate::ego::EGO_FRONT + b.uniform(45.0, 70.0);
    let y = b.road.ego_lane_y() + b.uniform(-0.6, 0.0);
    let idx = b.add_cyclist(Motion::constant(x, y, 0.0, speed), Role::Cause);
    b.intent = Intent::Object(idx);
    if b.chance(0.6) {
        let at = x + b.uniform(10.0, 30.0);
        b.roadway_bystander(&world, at, at + 4.0);
    }
    b.add_distractors(&world, &Distractors::default());
    b.world = Some(world);
}
