//! The ego planner's behaviour in isolated situations.

use causeway_core::TrackId;
use causeway_sim::agents::{Agent, Kind, Motion, Role};
use causeway_sim::ego::{EGO_FRONT, EgoParams, simulate};
use causeway_sim::world::{Control, Intersection, LightTiming, RoadLayout, World};

const DT: f64 = 1.0 / 21.0;

fn world(intersection: Option<Intersection>) -> World {
    World {
        road: RoadLayout {
            lane_w: 3.5,
            parking_w: 2.2,
            sidewalk_w: 2.0,
        },
        intersection,
        crosswalks: Vec::new(),
        buildings: Vec::new(),
        trees: Vec::new(),
        asphalt: [0.3; 3],
        sidewalk: [0.5; 3],
        verge: [0.4; 3],
        road_x: (-50.0, 400.0),
    }
}

fn params() -> EgoParams {
    EgoParams {
        desired_speed: 10.0,
        initial_speed: 10.0,
        max_accel: 1.5,
        comfortable_decel: 2.0,
        time_gap: 1.4,
        min_gap: 2.0,
        yield_horizon_s: 3.0,
        reaction_threshold: 0.4,
    }
}

fn vehicle(motion: Motion, steps: usize) -> Agent {
    Agent {
        id: TrackId(1),
        kind: Kind::Car,
        role: Role::Cause,
        length: 4.5,
        width: 1.8,
        height: 1.5,
        colour: [0.5; 3],
        colour2: [0.1; 3],
        skin: [0.8; 3],
        gait_phase: 0.0,
        hazard_lights: false,
        trajectory: motion.sample(DT, steps),
    }
}

#[test]
fn the_ego_stops_before_the_stop_line_of_a_red_light() {
    let light = LightTiming {
        yellow_at_s: Some(-10.0),
        yellow_s: 3.0,
    };
    let w = world(Some(Intersection {
        x: 120.0,
        control: Control::Light(light),
    }));
    let steps = (30.0 / DT) as usize;
    let run = simulate(&w, &[], &[], &params(), DT, steps);
    let last = run.steps.last().expect("steps");
    let line = w.stop_line_x().expect("an intersection has a stop line");
    assert!(last.speed < 0.1, "stopped: {}", last.speed);
    assert!(
        last.x + EGO_FRONT < line && last.x + EGO_FRONT > line - 4.0,
        "front {} before line {line}",
        last.x + EGO_FRONT
    );
    assert!(last.reacting, "standing at a red light is stop");
    assert!(!run.steps[0].reacting, "the light is not heeded from afar");
}

#[test]
fn the_ego_leaves_a_stop_sign_after_a_full_stop() {
    let w = world(Some(Intersection {
        x: 100.0,
        control: Control::StopSign,
    }));
    let steps = (40.0 / DT) as usize;
    let run = simulate(&w, &[], &[], &params(), DT, steps);
    let line = w.stop_line_x().expect("stop line");
    let stopped = run
        .steps
        .iter()
        .position(|s| s.speed < 0.1)
        .expect("the ego stops at the sign");
    assert!(run.steps[stopped].x + EGO_FRONT < line);
    let last = run.steps.last().expect("steps");
    assert!(last.x + EGO_FRONT > line + 5.0, "and then drives on");
    assert!(!last.reacting, "driving on freely is go");
}

#[test]
fn following_a_faster_lead_car_is_go_and_its_braking_is_stop() {
    let w = world(None);
    let lane_y = w.road.ego_lane_y();
    let steps = (14.0 / DT) as usize;
    let mut m = Motion::constant(EGO_FRONT + 40.0 + 2.25, lane_y, 0.0, 11.0);
    m.phases.push(causeway_sim::agents::SpeedPhase {
        at_s: 6.0,
        target: 0.0,
        accel: 3.0,
    });
    let lead = vehicle(m, steps + 200);
    let run = simulate(
        &w,
        std::slice::from_ref(&lead),
        &[false],
        &params(),
        DT,
        steps,
    );
    let before = (5.5 / DT) as usize;
    assert!(
        run.steps[..before].iter().all(|s| !s.reacting),
        "plain following is go"
    );
    assert!(
        run.steps[before..].iter().any(|s| s.reacting),
        "the lead's braking makes the ego stop"
    );
    for (k, s) in run.steps.iter().enumerate() {
        let gap = lead.trajectory.at(k).x - lead.length / 2.0 - (s.x + EGO_FRONT);
        assert!(gap > 0.5, "no collision (gap {gap:.2} at step {k})");
    }
}

#[test]
fn the_ego_deviates_around_a_double_parked_car_and_returns_to_its_lane() {
    let w = world(None);
    let lane_y = w.road.ego_lane_y();
    let steps = (16.0 / DT) as usize;
    let parked = vehicle(Motion::stationary(70.0, lane_y - 0.6, 0.0), steps + 200);
    let run = simulate(
        &w,
        std::slice::from_ref(&parked),
        &[false],
        &params(),
        DT,
        steps,
    );
    let max_offset = run
        .steps
        .iter()
        .map(|s| s.y - lane_y)
        .fold(f64::MIN, f64::max);
    assert!(max_offset > 1.0, "the ego moves over: {max_offset:.2} m");
    let last = run.steps.last().expect("steps");
    assert!(last.x > 80.0, "it passes the parked car");
    assert!((last.y - lane_y).abs() < 0.2, "and returns to its lane");
    assert!(run.steps.iter().any(|s| s.reacting), "deviating is stop");
    // Without the parked car nothing happens.
    let free = simulate(
        &w,
        std::slice::from_ref(&parked),
        &[true],
        &params(),
        DT,
        steps,
    );
    assert!(
        free.steps
            .iter()
            .all(|s| !s.reacting && (s.y - lane_y).abs() < 1e-9)
    );
}
