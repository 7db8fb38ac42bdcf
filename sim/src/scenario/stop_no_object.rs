//! The ego stops for a red light (turning yellow ahead of it, or already red) or a stop sign.
//! No object is the cause; cross traffic passes in front while the ego waits, so objects are
//! around but removing any one of them changes nothing. At a red light the ego often queues
//! behind a lead that stopped at the line first: the ego brakes for the lead, yet removing
//! the lead still stops the ego — the cause is the light.

use causeway_core::Cause;

use crate::agents::{Motion, Role};
use crate::ego::EGO_FRONT;
use crate::scenario::Intent;
use crate::scenario::common::{Approach, Builder, Distractors};
use crate::world::{CROSSWALK_DEPTH, Control, LightTiming, STOP_LINE_GAP};

pub(crate) fn build(b: &mut Builder) {
    let hr = b.road.half_road();
    let v0 = b.v0();
    let (control, stop_line, cause, t_block) = if b.chance(0.6) {
        if b.chance(0.5) {
            let t_y = b.uniform(2.0, 4.0);
            let sl = b.arrival(t_y) + b.uniform(30.0, 50.0);
            (
                Control::Light(LightTiming {
                    yellow_at_s: Some(t_y),
                    yellow_s: 3.0,
                    green_at_s: None,
                }),
                sl,
                Cause::TrafficLight,
                t_y,
            )
        } else {
            let sl = EGO_FRONT + 80.0 + v0 * b.uniform(2.0, 4.0);
            (
                Control::Light(LightTiming {
                    yellow_at_s: Some(-10.0),
                    yellow_s: 3.0,
                    green_at_s: None,
                }),
                sl,
                Cause::TrafficLight,
                0.0,
            )
        }
    } else {
        let sl = EGO_FRONT + 80.0 + v0 * b.uniform(2.0, 4.0);
        (Control::StopSign, sl, Cause::StopSign, 0.0)
    };
    // Most red lights turn green again a few seconds after the ego has stopped, so the clip
    // shows the wait and the restart.
    let mut control = control;
    let mut green_at = f64::INFINITY;
    if let Control::Light(timing) = &mut control
        && b.chance(0.65)
    {
        let t_stopped = (stop_line - EGO_FRONT) / v0 + v0 / (2.0 * b.ego.stop_decel);
        green_at = t_stopped.max(t_block + 3.0) + b.uniform(1.5, 4.5);
        timing.green_at_s = Some(green_at);
    }
    let xi = stop_line + STOP_LINE_GAP + CROSSWALK_DEPTH + hr;
    let inter = b.intersection(xi, control);
    let world = b.make_world(Some(inter), None);
    // Cross traffic passing while the ego waits.
    let mut busy = Vec::new();
    let mut passes: Vec<(Approach, f64)> = Vec::new();
    for _ in 0..b.count([1, 3]) {
        let approach = if b.chance(0.5) {
            Approach::Northbound
        } else {
            Approach::Southbound
        };
        let t_at = t_block + b.uniform(4.0, 10.0);
        if t_at > green_at - 1.5 {
            continue; // cross traffic has red by then
        }
        // Same lane, similar speeds: keep them 3 s apart so they never overlap.
        if passes
            .iter()
            .any(|(a, t): &(Approach, f64)| *a == approach && (t - t_at).abs() < 3.0)
        {
            continue;
        }
        passes.push((approach, t_at));
        let speed = b.uniform(8.0, 11.0);
        b.cross_vehicle(xi, approach, 0.0, t_at, speed, Role::Distractor);
        busy.push(approach);
    }
    let red_from_start =
        matches!(control, Control::Light(t) if t.yellow_at_s.is_some_and(|y| y < 0.0));
    if red_from_start && b.chance(b.cfg.variants.queue_at_red_light) {
        let kind = b.distractor_vehicle_kind();
        let lead = b.add_vehicle(kind, Motion::stationary(0.0, 0.0, 0.0), Role::Distractor);
        let l = b.agents[lead].length;
        let x0 = EGO_FRONT + b.uniform(25.0, 40.0) + l / 2.0;
        let rest = stop_line - 0.8 - l / 2.0;
        let speed = v0 + b.uniform(0.0, 1.0);
        let decel = b.uniform(2.0, 3.0);
        let y = b.road.ego_lane_y() + b.uniform(-0.2, 0.2);
        b.agents[lead].trajectory =
            Motion::stop_after(x0, y, 0.0, speed, rest - x0, decel).sample(b.dt, b.steps);
    }
    b.intent = Intent::Control(cause);
    b.add_distractors(
        &world,
        &Distractors {
            busy_approaches: busy,
            ..Distractors::default()
        },
    );
    b.world = Some(world);
}
