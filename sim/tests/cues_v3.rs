//! Benchmark v3's pixel cues are large enough to see at the model's input size (320×180, the
//! default frame), measured on painted pixels as the lamp and pedestrian tests in
//! `geometry.rs` are: a turn signal on a car waiting at a corner 30 m ahead, the heading of a
//! pedestrian at the kerb 20 m ahead (facing the road or along the sidewalk), and v3's one
//! brake-lamp rule (a car standing from the start with a driver is lit, a parked one dark).

use std::f64::consts::FRAC_PI_2;

use causeway_core::TrackId;
use causeway_sim::agents::{Agent, Kind, Lamps, Motion, Reaction, Role};
use causeway_sim::camera::{CameraModel, MountPose};
use causeway_sim::render::{Lighting, brake_lamps_lit, build_scene, paint};
use causeway_sim::world::{RoadLayout, World};

fn world() -> World {
    World {
        road: RoadLayout {
            lane_w: 3.5,
            parking_w: 2.2,
            sidewalk_w: 2.0,
        },
        intersection: None,
        crosswalks: Vec::new(),
        buildings: Vec::new(),
        trees: Vec::new(),
        asphalt: [0.3; 3],
        sidewalk: [0.5; 3],
        verge: [0.4; 3],
        road_x: (-50.0, 300.0),
    }
}

/// Dusk (brightness 0.6, the darkest default): self-luminous lamps must still read.
fn lighting() -> Lighting {
    Lighting {
        brightness: 0.6,
        tint: [1.0; 3],
        sun: [0.0, 0.0, 1.0],
        sky_top: [0.3, 0.5, 0.8],
        sky_horizon: [0.8, 0.8, 0.9],
        noise: 0.0,
        noise_seed: 0,
    }
}

fn agent(kind: Kind, x: f64, y: f64, heading: f64, size: (f64, f64, f64)) -> Agent {
    Agent {
        id: TrackId(1),
        kind,
        role: Role::Distractor,
        length: size.0,
        width: size.1,
        height: size.2,
        colour: [0.55, 0.55, 0.58],
        colour2: [0.2, 0.2, 0.25],
        skin: [0.8, 0.65, 0.55],
        gait_phase: 0.0,
        hazard_lights: false,
        lamps: Lamps::Driver,
        turn_signal: false,
        facing_cue: false,
        trajectory: Motion::stationary(x, y, heading).sample(0.05, 10),
        reaction: Reaction::Scripted,
    }
}

fn painted(agents: &[Agent]) -> (Vec<u8>, u32) {
    let cfg = causeway_sim::SimConfig::default();
    let cam = CameraModel::from_config(&cfg.camera);
    assert_eq!((cam.width, cam.height), (320, 180), "the model input");
    let w = world();
    let pose = MountPose {
        x: 0.0,
        y: w.road.ego_lane_y(),
        heading: 0.0,
    };
    let scene = build_scene(&cam, pose, &w, agents, 5, 0.0, &lighting());
    (paint(&scene, &lighting(), 0), cam.width)
}

/// (column, row) of the pixels `keep` accepts.
fn pixels(rgb: &[u8], width: u32, keep: impl Fn(&[u8]) -> bool) -> Vec<(u32, u32)> {
    rgb.chunks(3)
        .enumerate()
        .filter(|(_, p)| keep(p))
        .map(|(i, _)| (i as u32 % width, i as u32 / width))
        .collect()
}

fn widest_row(px: &[(u32, u32)]) -> usize {
    (0..180)
        .map(|r| px.iter().filter(|p| p.1 == r).count())
        .max()
        .unwrap_or(0)
}

fn amber(p: &[u8]) -> bool {
    p[0] > 200 && (110..=200).contains(&p[1]) && p[2] < 80
}

fn brake_red(p: &[u8]) -> bool {
    p[0] > 200 && p[1] < 80 && p[2] < 80
}

#[test]
fn a_turn_signal_on_a_car_waiting_at_a_corner_30_m_ahead_is_several_amber_pixels() {
    let forward = causeway_sim::SimConfig::default().camera.forward_m;
    let hr = world().road.half_road();
    // Waiting on the cross street's right-hand approach, nose to the junction.
    let mut car = agent(
        Kind::Car,
        forward + 30.0,
        -(hr + 3.5 + 2.3),
        FRAC_PI_2,
        (4.5, 1.8, 1.5),
    );
    let (dark, width) = painted(std::slice::from_ref(&car));
    car.turn_signal = true;
    let (lit, _) = painted(std::slice::from_ref(&car));
    let before = pixels(&dark, width, amber);
    let after = pixels(&lit, width, amber);
    assert!(before.is_empty(), "no amber without a signal: {before:?}");
    assert!(
        after.len() >= 6 && widest_row(&after) >= 3,
        "the signal at 30 m is {} amber pixels, {} px at its widest",
        after.len(),
        widest_row(&after)
    );
}

#[test]
fn a_pedestrian_at_the_kerb_20_m_ahead_facing_the_road_looks_unlike_one_facing_along_it() {
    let forward = causeway_sim::SimConfig::default().camera.forward_m;
    let hr = world().road.half_road();
    let at_kerb = |heading: f64| Agent {
        facing_cue: true,
        ..agent(
            Kind::Adult,
            forward + 20.0,
            -(hr + 0.5),
            heading,
            (0.35, 0.5, 1.75),
        )
    };
    let (facing_road, width) = painted(&[at_kerb(FRAC_PI_2)]);
    for along in [0.0, std::f64::consts::PI] {
        let (facing_along, _) = painted(&[at_kerb(along)]);
        let differ: Vec<(u32, u32)> = facing_road
            .chunks(3)
            .zip(facing_along.chunks(3))
            .enumerate()
            .filter(|(_, (a, b))| {
                a.iter()
                    .zip(*b)
                    .any(|(p, q)| (i16::from(*p) - i16::from(*q)).abs() > 24)
            })
            .map(|(i, _)| (i as u32 % width, i as u32 / width))
            .collect();
        println!(
            "facing the road vs along ({along:.2} rad): {} pixels differ",
            differ.len()
        );
        assert!(
            differ.len() >= 6,
            "facing the road and facing along ({along:.2} rad) differ in {} pixels",
            differ.len()
        );
    }
}

#[test]
fn under_v3_a_car_standing_with_a_driver_shows_brake_lamps_and_a_parked_one_does_not() {
    let forward = causeway_sim::SimConfig::default().camera.forward_m;
    let lane_y = world().road.ego_lane_y();
    // Standing in the ego's lane 25 m ahead from the start: a queued car (v3: lit), a parked
    // car (dark), and the same car under the v2 rule (dark: it never drove).
    let queued = agent(Kind::Car, forward + 25.0, lane_y, 0.0, (4.5, 1.8, 1.5));
    let parked = Agent {
        lamps: Lamps::Parked,
        ..queued.clone()
    };
    let v2 = Agent {
        lamps: Lamps::AfterDriving,
        ..queued.clone()
    };
    assert!(brake_lamps_lit(&queued, 5));
    assert!(!brake_lamps_lit(&parked, 5) && !brake_lamps_lit(&v2, 5));
    let (lit, width) = painted(std::slice::from_ref(&queued));
    let (dark, _) = painted(std::slice::from_ref(&parked));
    let red = pixels(&lit, width, brake_red);
    assert!(
        red.len() >= 6 && widest_row(&red) >= 2,
        "a queued car's brake lamps at 25 m are {} red pixels",
        red.len()
    );
    assert!(pixels(&dark, width, brake_red).is_empty(), "parked: dark");
}
