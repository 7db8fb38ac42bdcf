//! The ego stops for a red light (turning yellow ahead of it, or already red) or a stop sign.
//! No object is the cause; cross traffic passes in front while the ego waits, so objects are
//! around but removing any one of them changes nothing.

use causeway_core::Cause;

use crate::agents::Role;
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
