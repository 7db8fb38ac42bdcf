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
        stop_decel: 2.5,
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
        lamps: causeway_sim::agents::Lamps::AfterDriving,
        turn_signal: false,
        facing_cue: false,
        trajectory: motion.sample(DT, steps),
        reaction: causeway_sim::agents::Reaction::Scripted,
    }
}

#[test]
fn the_ego_stops_before_the_stop_line_of_a_red_light() {
    let light = LightTiming {
        yellow_at_s: Some(-10.0),
        yellow_s: 3.0,
        green_at_s: None,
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

fn pedestrian(motion: Motion, steps: usize) -> Agent {
    Agent {
        kind: Kind::Adult,
        length: 0.35,
        width: 0.5,
        height: 1.75,
        ..vehicle(motion, steps)
    }
}

fn zebra_world(x0: f64) -> World {
    let mut w = world(None);
    w.crosswalks
        .push(causeway_sim::world::Crosswalk { x0, x1: x0 + 3.5 });
    w
}

#[test]
fn the_ego_stops_for_a_pedestrian_waiting_at_a_zebra_who_then_crosses_and_it_drives_on() {
    let w = zebra_world(60.0);
    let hr = w.road.half_road();
    let steps = (25.0 / DT) as usize;
    let mut ped = pedestrian(
        Motion::stationary(61.5, -hr - 0.4, std::f64::consts::FRAC_PI_2),
        steps,
    );
    ped.reaction = causeway_sim::agents::Reaction::CrossWhenEgoStops {
        speed: 1.3,
        travel: 2.0 * hr + 1.0,
        zebra_x0: 60.0,
        zebra_x1: 63.5,
        give_up_s: 60.0,
        dwell_s: 0.0,
    };
    let run = simulate(
        &w,
        std::slice::from_ref(&ped),
        &[false],
        &params(),
        DT,
        steps,
    );
    let stopped = run
        .steps
        .iter()
        .position(|s| s.speed < 0.5)
        .expect("the ego comes to a full stop");
    assert!(run.steps[stopped].x + EGO_FRONT < 60.0, "before the zebra");
    assert!(run.steps[stopped].reacting);
    let walked = run.realised[0]
        .as_ref()
        .expect("a reactive agent is realised");
    assert_eq!(walked.at(0).speed, 0.0, "the pedestrian waits at first");
    assert!(
        walked.at(stopped + 5).speed > 0.0,
        "and crosses once the ego stopped"
    );
    let last = run.steps.last().expect("steps");
    assert!(
        last.x > 70.0 && !last.reacting,
        "the ego drives on after they crossed"
    );
    // The same pedestrian facing along the sidewalk is no reason to stop.
    let mut loiterer = ped.clone();
    loiterer.trajectory = Motion::stationary(61.5, -hr - 0.4, 0.0).sample(DT, steps);
    loiterer.reaction = causeway_sim::agents::Reaction::Scripted;
    let run = simulate(&w, &[loiterer], &[false], &params(), DT, steps);
    assert!(run.steps.iter().all(|s| !s.reacting));
}

#[test]
fn a_car_from_the_left_on_a_collision_course_gives_way_and_the_ego_drives_on() {
    let xi = 80.0;
    let w = world(Some(Intersection {
        x: xi,
        control: Control::None,
    }));
    let hr = w.road.half_road();
    let steps = (16.0 / DT) as usize;
    // At 9 m/s from y = 60 its front would reach the ego lane at ~6.5 s; the ego gets there
    // at ~7.5 s.
    let mut car = vehicle(
        Motion::stationary(xi - 1.75, 60.0, -std::f64::consts::FRAC_PI_2),
        steps,
    );
    let stop_y = hr + causeway_sim::world::CROSSWALK_DEPTH + 1.0 + car.length / 2.0;
    car.reaction = causeway_sim::agents::Reaction::YieldToEgo {
        speed: 9.0,
        decel: 2.0,
        stop_travel: 60.0 - stop_y,
        clear_x: xi - 1.75 + 1.0 + 1.0,
    };
    let run = simulate(
        &w,
        std::slice::from_ref(&car),
        &[false],
        &params(),
        DT,
        steps,
    );
    assert!(
        run.steps.iter().all(|s| !s.reacting),
        "the ego has priority"
    );
    let realised = run.realised[0].as_ref().expect("realised");
    let min_y = realised.poses.iter().map(|p| p.y).fold(f64::MAX, f64::min);
    let waited = realised.poses.iter().any(|p| p.speed == 0.0);
    assert!(waited, "it stopped at its line");
    assert!(min_y < 0.0, "and went on after the ego passed");
    // The same car from the right has priority: the ego yields to it.
    let mut from_right = vehicle(
        Motion::constant(xi + 1.75, -75.0, std::f64::consts::FRAC_PI_2, 9.0),
        steps,
    );
    from_right.reaction = causeway_sim::agents::Reaction::Scripted;
    let run = simulate(&w, &[from_right], &[false], &params(), DT, steps);
    assert!(run.steps.iter().any(|s| s.reacting));
}

#[test]
fn a_lead_that_stopped_in_front_is_waited_behind_not_overtaken() {
    let w = world(None);
    let lane_y = w.road.ego_lane_y();
    let steps = (20.0 / DT) as usize;
    let lead = vehicle(
        Motion::stop_after(EGO_FRONT + 35.0, lane_y, 0.0, 10.0, 30.0, 3.0),
        steps + 200,
    );
    let run = simulate(
        &w,
        std::slice::from_ref(&lead),
        &[false],
        &params(),
        DT,
        steps,
    );
    assert!(
        run.steps.iter().all(|s| (s.y - lane_y).abs() < 1e-9),
        "the ego stays in its lane"
    );
    let last = run.steps.last().expect("steps");
    assert!(last.speed < 0.1 && last.reacting, "and waits, standing");
}

#[test]
fn a_pedestrian_stepping_out_from_behind_a_van_is_reacted_to_only_once_seen() {
    let w = world(None);
    let hr = w.road.half_road();
    let steps = (12.0 / DT) as usize;
    let van = Agent {
        id: TrackId(2),
        length: 5.2,
        width: 2.0,
        height: 2.2,
        ..vehicle(Motion::stationary(57.0, -hr + 1.15, 0.0), steps)
    };
    // In the parking strip just past the van's front; starts walking into the road at 3.3 s,
    // when the ego is close enough to need a firm brake at once.
    let mut walk = Motion::stationary(60.3, -hr + 0.5, std::f64::consts::FRAC_PI_2);
    walk.phases.push(causeway_sim::agents::SpeedPhase {
        at_s: 3.3,
        target: 1.5,
        accel: 1.5,
    });
    let ped = pedestrian(walk, steps);
    let agents = [van, ped];
    let first_reaction = |removed: &[bool]| {
        simulate(&w, &agents, removed, &params(), DT, steps)
            .steps
            .iter()
            .position(|s| s.reacting)
    };
    let seen_late = first_reaction(&[false, false]).expect("the ego reacts to the pedestrian");
    let seen_early = first_reaction(&[true, false]).expect("without the van too");
    assert!(
        seen_late > seen_early + 3,
        "the van delays the reaction: step {seen_late} vs {seen_early}"
    );
    let run = simulate(&w, &agents, &[false, false], &params(), DT, steps);
    assert!(
        run.influencers[0],
        "the van is an influencer: it hid the pedestrian"
    );
}
