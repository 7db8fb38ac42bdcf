//! Boxes, projection, occlusion and the near plane.

mod common;

use causeway_core::{Scenario, TrackId};
use causeway_sim::agents::{Agent, Kind, Motion, Role};
use causeway_sim::camera::{CameraModel, MountPose};
use causeway_sim::clip::simulate_clip;
use causeway_sim::occlusion::agent_views;
use causeway_sim::render::{Lighting, build_scene};
use causeway_sim::world::{RoadLayout, World};

fn empty_world() -> World {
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

fn lighting() -> Lighting {
    Lighting {
        brightness: 1.0,
        tint: [1.0; 3],
        sun: [0.0, 0.0, 1.0],
        sky_top: [0.3, 0.5, 0.8],
        sky_horizon: [0.8, 0.8, 0.9],
        noise: 0.0,
        noise_seed: 0,
    }
}

fn car(id: u32, x: f64, y: f64, length: f64, width: f64, height: f64) -> Agent {
    Agent {
        id: TrackId(id),
        kind: Kind::Car,
        role: Role::Distractor,
        length,
        width,
        height,
        colour: [0.5; 3],
        colour2: [0.1; 3],
        skin: [0.8; 3],
        gait_phase: 0.0,
        hazard_lights: false,
        lamps: causeway_sim::agents::Lamps::AfterDriving,
        turn_signal: false,
        facing_cue: false,
        trajectory: Motion::stationary(x, y, 0.0).sample(0.05, 10),
        reaction: causeway_sim::agents::Reaction::Scripted,
    }
}

#[test]
fn every_box_lies_inside_the_image() {
    let cfg = common::small_config();
    let (w, h) = (cfg.camera.width as f32, cfg.camera.height as f32);
    for (i, scenario) in Scenario::SIMULATED.into_iter().enumerate() {
        let out = causeway_sim::clip::generate_clip(&cfg, 21, i, scenario, Default::default())
            .expect("clip");
        for t in &out.clip.tracks {
            for b in &t.boxes {
                let [x1, y1, x2, y2] = b.bbox;
                assert!(
                    0.0 <= x1 && x1 < x2 && x2 <= w && 0.0 <= y1 && y1 < y2 && y2 <= h,
                    "box {:?} of track {}",
                    b.bbox,
                    t.id
                );
                assert!((0.0..=1.0).contains(&b.visibility));
                assert!(
                    b.visibility >= 0.25 && y2 - y1 >= 4.0,
                    "present boxes are visible and big enough"
                );
            }
        }
    }
}

#[test]
fn a_visible_objects_box_centre_is_the_projection_of_its_centre() {
    let cfg = common::small_config();
    let cam = CameraModel::from_config(&cfg.camera);
    for (i, scenario) in Scenario::SIMULATED.into_iter().enumerate() {
        let (acc, _) = simulate_clip(&cfg, 22, i, scenario).expect("clip");
        let mut checked = 0;
        for (f, views) in acc.views.iter().enumerate() {
            let k = acc.frame_steps[f];
            let s = acc.run.steps[k];
            let pose = MountPose {
                x: s.x,
                y: s.y,
                heading: s.heading,
            };
            for v in views {
                let [x1, y1, x2, y2] = v.bbox;
                let inside = x1 > 1.0
                    && y1 > 1.0
                    && x2 < cam.width as f32 - 1.0
                    && y2 < cam.height as f32 - 1.0;
                if !inside || y2 - y1 < 6.0 {
                    continue;
                }
                let a = &acc.spec.agents[v.agent];
                let p = a.trajectory.at(k);
                let c = cam.to_cam(pose, [p.x, p.y, a.height / 2.0]);
                let (u, vv) = cam.project(c);
                let (bw, bh) = ((x2 - x1) as f64, (y2 - y1) as f64);
                let (cx, cy) = (((x1 + x2) / 2.0) as f64, ((y1 + y2) / 2.0) as f64);
                assert!(
                    (u - cx).abs() <= 0.2 * bw + 1.5,
                    "x: projected {u:.1} vs box centre {cx:.1} (w {bw:.1})"
                );
                assert!(
                    (vv - cy).abs() <= 0.2 * bh + 1.5,
                    "y: projected {vv:.1} vs box centre {cy:.1} (h {bh:.1})"
                );
                checked += 1;
            }
        }
        assert!(
            checked > 0,
            "{}: some boxes were checked",
            scenario.as_str()
        );
    }
}

#[test]
fn an_object_fully_behind_a_nearer_one_is_hidden() {
    let cfg = common::small_config();
    let cam = CameraModel::from_config(&cfg.camera);
    let world = empty_world();
    let lane_y = world.road.ego_lane_y();
    // A van 12 m ahead in the ego lane, a small car 35 m ahead right behind it.
    let agents = vec![
        car(1, 12.0, lane_y, 5.0, 2.0, 2.2),
        car(2, 35.0, lane_y, 4.2, 1.7, 1.4),
    ];
    let pose = MountPose {
        x: 0.0,
        y: lane_y,
        heading: 0.0,
    };
    let scene = build_scene(&cam, pose, &world, &agents, 0, 0.0, &lighting());
    let views = agent_views(&scene);
    let near = views
        .iter()
        .find(|v| v.agent == 0)
        .expect("near van in view");
    let far = views
        .iter()
        .find(|v| v.agent == 1)
        .expect("far car projects into the image");
    assert!(
        near.visibility > 0.95,
        "nothing hides the near van: {}",
        near.visibility
    );
    assert!(
        far.visibility < 0.25,
        "the far car is hidden: {}",
        far.visibility
    );
    // Moved to the far curb, out of the van's shadow, the far car is fully visible again.
    let far_curb = world.road.half_road() - 1.0;
    let agents = vec![
        car(1, 12.0, lane_y, 5.0, 2.0, 2.2),
        car(2, 35.0, far_curb, 4.2, 1.7, 1.4),
    ];
    let scene = build_scene(&cam, pose, &world, &agents, 0, 0.0, &lighting());
    let far = agent_views(&scene)
        .into_iter()
        .find(|v| v.agent == 1)
        .expect("far car in view");
    assert!(
        far.visibility > 0.9,
        "an unoccluded car is visible: {}",
        far.visibility
    );
}

#[test]
fn objects_behind_the_camera_get_no_box() {
    let cfg = common::small_config();
    let cam = CameraModel::from_config(&cfg.camera);
    let world = empty_world();
    let lane_y = world.road.ego_lane_y();
    let agents = vec![
        car(1, -10.0, lane_y, 4.5, 1.8, 1.5),
        car(2, 3.5, lane_y + 3.0, 4.5, 1.8, 1.5),
    ];
    let pose = MountPose {
        x: 0.0,
        y: lane_y,
        heading: 0.0,
    };
    let scene = build_scene(&cam, pose, &world, &agents, 0, 0.0, &lighting());
    let views = agent_views(&scene);
    assert!(
        views.iter().all(|v| v.agent != 0),
        "a car behind the ego is not boxed"
    );
    // A car beside the camera, straddling the near plane, is clipped, not wrapped around.
    if let Some(v) = views.iter().find(|v| v.agent == 1) {
        assert!(v.bbox[0] >= 0.0 && v.bbox[2] <= cam.width as f32);
    }
}

/// The height in pixels, at a `width`×`height` model input, of an upright object `tall`
/// metres high standing `distance` metres ahead of the default camera.
fn pixels_tall(width: u32, height: u32, tall: f64, distance: f64) -> f64 {
    let mut cfg = causeway_sim::SimConfig::default().camera;
    cfg.width = width;
    cfg.height = height;
    let cam = CameraModel::from_config(&cfg);
    let pose = MountPose {
        x: 0.0,
        y: 0.0,
        heading: 0.0,
    };
    let x = cam.forward_m + distance;
    let (_, top) = cam.project(cam.to_cam(pose, [x, 0.0, tall]));
    let (_, bottom) = cam.project(cam.to_cam(pose, [x, 0.0, 0.0]));
    bottom - top
}

#[test]
fn at_a_320_by_180_model_input_causes_lights_and_signs_are_legible() {
    let cfg = causeway_sim::SimConfig::default().camera;
    assert!(
        cfg.width >= 320 && cfg.height >= 180,
        "the default frames are at least the model input"
    );
    // The smallest pedestrian a scenario makes (a 1.2 m child) at 20 m.
    let child = pixels_tall(320, 180, 1.2, 20.0);
    assert!(child >= 12.0, "a child at 20 m is {child:.1} px tall");
    // A lit signal lamp (0.3 m) at 30 m, and a stop sign (0.8 m) at 30 m.
    let lamp = pixels_tall(320, 180, 2.0 * causeway_sim::render::LAMP_RADIUS_M, 30.0);
    assert!(lamp >= 2.0, "a lamp at 30 m is {lamp:.2} px across");
    let sign = pixels_tall(320, 180, 0.8, 30.0);
    assert!(sign >= 5.0, "a stop sign at 30 m is {sign:.1} px across");
}

#[test]
fn pixel_limits_scale_with_the_resolution() {
    let (w1, h1) = causeway_sim::clip::min_box(180);
    let (w2, h2) = causeway_sim::clip::min_box(360);
    assert!((w2 - 2.0 * w1).abs() < 1e-6 && (h2 - 2.0 * h1).abs() < 1e-6);
    // The same scene at twice the resolution gives the same visibilities, to the grid.
    let cfg = common::small_config();
    let (acc, _) = simulate_clip(&cfg, 23, 0, Scenario::CrossingPedestrian).expect("clip");
    let mut big = cfg.camera.clone();
    big.width *= 2;
    big.height *= 2;
    let cam = CameraModel::from_config(&big);
    let k = acc.frame_steps[acc.frame_steps.len() / 2];
    let s = acc.run.steps[k];
    let pose = MountPose {
        x: s.x,
        y: s.y,
        heading: s.heading,
    };
    let scene = build_scene(
        &cam,
        pose,
        &acc.spec.world,
        &acc.spec.agents,
        k,
        0.0,
        &lighting(),
    );
    let views_big = agent_views(&scene);
    let views_small = &acc.views[acc.frame_steps.len() / 2];
    for v in views_small.iter().filter(|v| v.bbox[3] - v.bbox[1] > 10.0) {
        let b = views_big
            .iter()
            .find(|b| b.agent == v.agent)
            .expect("seen at both sizes");
        assert!(
            (b.visibility - v.visibility).abs() < 0.2,
            "agent {}: visibility {} vs {}",
            v.agent,
            v.visibility,
            b.visibility
        );
        assert!((b.bbox[3] - 2.0 * v.bbox[3]).abs() < 3.0, "boxes scale");
    }
}

#[test]
fn a_braking_or_queued_car_shows_brake_lights_and_a_parked_one_does_not() {
    let cfg = common::small_config();
    let cam = CameraModel::from_config(&cfg.camera);
    let world = empty_world();
    let lane_y = world.road.ego_lane_y();
    let has_brake_lamps = |agent: &Agent, step: usize| {
        let pose = MountPose {
            x: 0.0,
            y: lane_y,
            heading: 0.0,
        };
        let scene = build_scene(
            &cam,
            pose,
            &world,
            std::slice::from_ref(agent),
            step,
            0.0,
            &lighting(),
        );
        scene.items.iter().flat_map(|it| &it.shapes).any(|s| {
            matches!(s, causeway_sim::render::Shape::Poly { colour, .. }
                if *colour == causeway_sim::render::BRAKE_LAMP)
        })
    };
    let mut lead = car(1, 25.0, lane_y, 4.5, 1.8, 1.5);
    lead.trajectory = Motion::stop_after(25.0, lane_y, 0.0, 8.0, 12.0, 3.0).sample(0.05, 200);
    assert!(!has_brake_lamps(&lead, 1), "cruising: no brake lights");
    let braking = lead
        .trajectory
        .poses
        .windows(2)
        .position(|w| w[1].speed < w[0].speed - 0.05)
        .expect("it brakes")
        + 2;
    assert!(has_brake_lamps(&lead, braking), "braking: brake lights");
    assert!(
        has_brake_lamps(&lead, 190),
        "standing in traffic: brake lights"
    );
    let parked = car(2, 25.0, lane_y, 4.5, 1.8, 1.5);
    assert!(!has_brake_lamps(&parked, 5), "parked: none");
}

/// Pixels of `painted` that differ from `background` by more than `tol` in any channel, as
/// (column, row) pairs.
fn changed_pixels(painted: &[u8], background: &[u8], width: u32, tol: i16) -> Vec<(u32, u32)> {
    painted
        .chunks(3)
        .zip(background.chunks(3))
        .enumerate()
        .filter(|(_, (a, b))| {
            a.iter()
                .zip(*b)
                .any(|(p, q)| (*p as i16 - *q as i16).abs() > tol)
        })
        .map(|(i, _)| (i as u32 % width, i as u32 / width))
        .collect()
}

#[test]
fn rendered_at_320_by_180_a_child_at_20_m_is_12_px_tall_and_a_lit_lamp_at_30_m_2_px_wide() {
    // Measured on painted pixels, not on the projection: what the model actually receives.
    let cfg = causeway_sim::SimConfig::default();
    let cam = CameraModel::from_config(&cfg.camera);
    assert_eq!(
        (cam.width, cam.height),
        (320, 180),
        "the default frame is the model input"
    );
    let world = empty_world();
    let pose = MountPose {
        x: 0.0,
        y: world.road.ego_lane_y(),
        heading: 0.0,
    };
    let paint = |world: &World, agents: &[Agent]| {
        let scene = build_scene(&cam, pose, world, agents, 0, 0.0, &lighting());
        causeway_sim::render::paint(&scene, &lighting(), 0)
    };
    let empty = paint(&world, &[]);
    let child = Agent {
        kind: Kind::Child,
        length: 0.3,
        width: 0.4,
        height: 1.2,
        ..car(1, cfg.camera.forward_m + 20.0, pose.y + 1.0, 0.3, 0.4, 1.2)
    };
    let changed = changed_pixels(&paint(&world, &[child]), &empty, cam.width, 12);
    let rows: Vec<u32> = changed.iter().map(|p| p.1).collect();
    let tall = rows.iter().max().unwrap_or(&0) - rows.iter().min().unwrap_or(&0) + 1;
    assert!(tall >= 12, "a child at 20 m covers {tall} rows");

    // A red light whose near signal head is 30 m ahead of the camera.
    let hr = world.road.half_road();
    let mut junction = world.clone();
    junction.intersection = Some(causeway_sim::world::Intersection {
        x: cfg.camera.forward_m + 30.0 + 0.24 + hr + 0.6,
        control: causeway_sim::world::Control::Light(causeway_sim::world::LightTiming {
            yellow_at_s: Some(-10.0),
            yellow_s: 3.0,
            green_at_s: None,
        }),
    });
    let painted = paint(&junction, &[]);
    let lamp: Vec<(u32, u32)> = painted
        .chunks(3)
        .enumerate()
        .filter(|(_, p)| p[0] > 170 && p[1] < 90 && p[2] < 90)
        .map(|(i, _)| (i as u32 % cam.width, i as u32 / cam.width))
        .filter(|p| p.1 < cam.height / 2)
        .collect();
    let widest_row = (0..cam.height)
        .map(|r| lamp.iter().filter(|p| p.1 == r).count())
        .max()
        .unwrap_or(0);
    assert!(
        widest_row >= 2,
        "the lit red lamp at 30 m is {widest_row} px wide ({} red pixels)",
        lamp.len()
    );
}
