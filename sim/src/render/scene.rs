//! World → [`Scene`]: ground layers and depth-ordered items for one frame.
//!
//! Ordering: items are drawn far-to-near by ground distance from the camera, except
//! buildings. A building is a large box beside the road, so its distance says little about
//! what it hides; instead a building is drawn just after the nearest item it hides (an item is
//! hidden when the camera→item ground segment crosses the building's footprint) and before
//! everything else. Buildings that hide nothing are drawn first, far-to-near.

use crate::agents::{Agent, Kind, Lamps};
use crate::appearance::Rgb;
use crate::camera::{CameraModel, MountPose};
use crate::render::models::{self, Proj};
use crate::render::{Lighting, Shape};
use crate::world::{CROSSWALK_DEPTH, Control, World};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Owner {
    Agent(usize),
    Building(usize),
    Prop,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Item {
    pub owner: Owner,
    /// Sort key, larger = drawn earlier.
    pub depth: f64,
    pub shapes: Vec<Shape>,
    /// Silhouette hull in pixels (convex, counter-clockwise); empty when not in front.
    pub hull: Vec<(f64, f64)>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub width: u32,
    pub height: u32,
    pub horizon_v: f64,
    pub ground: Vec<Shape>,
    /// In drawing order.
    pub items: Vec<Item>,
}

fn ground_quad(x0: f64, x1: f64, y0: f64, y1: f64) -> [[f64; 3]; 4] {
    [[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]]
}

/// Segment–rectangle intersection in the ground plane (slab method).
pub(crate) fn segment_hits_rect(a: (f64, f64), b: (f64, f64), r: (f64, f64, f64, f64)) -> bool {
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, d, lo, hi) in [(a.0, b.0 - a.0, r.0, r.1), (a.1, b.1 - a.1, r.2, r.3)] {
        if d.abs() < 1e-12 {
            if p < lo || p > hi {
                return false;
            }
        } else {
            let (mut ta, mut tb) = ((lo - p) / d, (hi - p) / d);
            if ta > tb {
                std::mem::swap(&mut ta, &mut tb);
            }
            t0 = t0.max(ta);
            t1 = t1.min(tb);
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

#[allow(clippy::too_many_arguments)]
pub fn build_scene(
    cam: &CameraModel,
    pose: MountPose,
    world: &World,
    agents: &[Agent],
    step: usize,
    t: f64,
    light: &Lighting,
) -> Scene {
    let proj = Proj::new(cam, pose, light);
    let mut ground = Vec::with_capacity(64);
    let road = world.road;
    let hr = road.half_road();
    let sw = road.sidewalk_w;
    let (rx0, rx1) = world.road_x;
    let view_x0 = pose.x - 5.0;
    let view_x1 = pose.x + 260.0;
    let lit = |c: Rgb| light.lit(c);

    // The verge (everything that is not road) below the horizon.
    let hz = cam.horizon_v().max(-10.0) as f32;
    let (w, h) = (cam.width as f32, cam.height as f32);
    if hz < h {
        ground.push(Shape::Poly {
            pts: vec![
                (-1.0, hz),
                (w + 1.0, hz),
                (w + 1.0, h + 1.0),
                (-1.0, h + 1.0),
            ],
            colour: lit(world.verge),
            alpha: 1.0,
        });
    }
    let far = 300.0;
    let mut push =
        |pts: &[[f64; 3]], colour: Rgb| proj.push_poly(&mut ground, pts, lit(colour), 1.0);
    let x_lo = rx0.max(view_x0);
    let x_hi = rx1.min(view_x1);
    // Sidewalks (with a lighter curb edge), cut by the cross street.
    let mut spans = vec![(x_lo, x_hi)];
    if let Some(i) = world.intersection {
        spans = vec![(x_lo, (i.x - hr).max(x_lo)), ((i.x + hr).min(x_hi), x_hi)];
    }
    let curb = crate::appearance::scale(world.sidewalk, 1.15);
    for &(a, b) in &spans {
        if b - a < 0.1 {
            continue;
        }
        for side in [1.0, -1.0] {
            let (y0, y1) = if side > 0.0 {
                (hr, hr + sw)
            } else {
                (-hr - sw, -hr)
            };
            push(&ground_quad(a, b, y0, y1), world.sidewalk);
            let (c0, c1) = if side > 0.0 {
                (hr, hr + 0.2)
            } else {
                (-hr - 0.2, -hr)
            };
            push(&ground_quad(a, b, c0, c1), curb);
        }
    }
    if let Some(i) = world.intersection {
        for (a, b) in [(i.x - hr - sw, i.x - hr), (i.x + hr, i.x + hr + sw)] {
            push(&ground_quad(a, b, hr, far), world.sidewalk);
            push(&ground_quad(a, b, -far, -hr), world.sidewalk);
        }
        push(&ground_quad(i.x - hr, i.x + hr, -far, far), world.asphalt);
    }
    push(&ground_quad(x_lo, x_hi, -hr, hr), world.asphalt);
    // Worn wheel paths and the darker oil strip between them: the cue that reads "road".
    let worn = crate::appearance::scale(world.asphalt, 0.96);
    let oil = crate::appearance::scale(world.asphalt, 0.93);
    for lane_y in [road.ego_lane_y(), road.oncoming_lane_y()] {
        for off in [-0.85, 0.85] {
            push(
                &ground_quad(
                    x_lo,
                    x_hi.min(pose.x + 150.0),
                    lane_y + off - 0.3,
                    lane_y + off + 0.3,
                ),
                worn,
            );
        }
        push(
            &ground_quad(x_lo, x_hi.min(pose.x + 150.0), lane_y - 0.2, lane_y + 0.2),
            oil,
        );
    }

    // Markings.
    let paint_white: Rgb = [0.86, 0.86, 0.82];
    let paint_yellow: Rgb = [0.85, 0.68, 0.15];
    let mark_x1 = x_hi.min(pose.x + 140.0);
    let in_junction = |x: f64| {
        world
            .intersection
            .is_some_and(|i| (x - i.x).abs() < hr + CROSSWALK_DEPTH)
    };
    let mut x = (x_lo / 9.0).floor() * 9.0;
    while x < mark_x1 {
        if !in_junction(x) && !in_junction(x + 3.0) {
            push(&ground_quad(x, x + 3.0, -0.06, 0.06), paint_yellow);
        }
        x += 9.0;
    }
    for &(a, b) in &spans {
        let b = b.min(mark_x1);
        if b - a < 0.1 {
            continue;
        }
        for y in [-road.lane_w, road.lane_w] {
            push(&ground_quad(a, b, y - 0.05, y + 0.05), paint_white);
        }
    }
    for cw in &world.crosswalks {
        let mut y = -hr + 0.5;
        while y + 0.5 <= hr {
            push(&ground_quad(cw.x0, cw.x1, y, y + 0.5), paint_white);
            y += 1.0;
        }
    }
    if let (Some(sl), Some(_)) = (world.stop_line_x(), world.intersection) {
        push(&ground_quad(sl, sl + 0.4, -road.lane_w, 0.0), paint_white);
    }
    if let Some(i) = world.intersection {
        // The cross street's centre line and its crosswalks.
        for (y0, y1) in [
            (hr + CROSSWALK_DEPTH + 1.0, far),
            (-far, -hr - CROSSWALK_DEPTH - 1.0),
        ] {
            push(&ground_quad(i.x - 0.06, i.x + 0.06, y0, y1), paint_yellow);
        }
        for (y0, y1) in [(hr, hr + CROSSWALK_DEPTH), (-hr - CROSSWALK_DEPTH, -hr)] {
            let mut xs = i.x - hr + 0.5;
            while xs + 0.5 <= i.x + hr {
                push(&ground_quad(xs, xs + 0.5, y0, y1), paint_white);
                xs += 1.0;
            }
        }
    }

    // Solid items.
    let mut items: Vec<Item> = Vec::with_capacity(agents.len() + world.trees.len() + 8);
    for (idx, a) in agents.iter().enumerate() {
        let p = a.trajectory.at(step);
        if p.x < pose.x - 30.0 || p.x > pose.x + 220.0 {
            continue;
        }
        let (shapes, hull) = match a.kind {
            Kind::Adult | Kind::Child => {
                let p0 = a.trajectory.at(0);
                let travelled = ((p.x - p0.x).powi(2) + (p.y - p0.y).powi(2)).sqrt();
                models::pedestrian(&proj, a, p, travelled)
            }
            Kind::Cyclist => models::cyclist(&proj, a, p),
            _ => {
                let braking = brake_lamps_lit(a, step);
                models::vehicle(&proj, a, p, braking)
            }
        };
        items.push(Item {
            owner: Owner::Agent(idx),
            depth: proj.distance(p.x, p.y),
            shapes,
            hull,
        });
    }
    for tr in &world.trees {
        if tr.x < pose.x - 10.0 || tr.x > pose.x + 200.0 {
            continue;
        }
        let (shapes, hull) = models::tree(&proj, tr);
        items.push(Item {
            owner: Owner::Prop,
            depth: proj.distance(tr.x, tr.y),
            shapes,
            hull,
        });
    }
    if let Some(i) = world.intersection {
        match i.control {
            Control::Light(timing) => {
                let state = timing.state(t);
                for (x, y) in [(i.x - hr - 0.6, -hr - 0.8), (i.x + hr + 0.8, hr + 0.8)] {
                    let (shapes, hull) = models::traffic_light(&proj, x, y, state);
                    items.push(Item {
                        owner: Owner::Prop,
                        depth: proj.distance(x, y),
                        shapes,
                        hull,
                    });
                }
            }
            Control::StopSign => {
                let (x, y) = (i.x - hr - CROSSWALK_DEPTH - 0.3, -hr - 0.6);
                let (shapes, hull) = models::stop_sign(&proj, x, y);
                items.push(Item {
                    owner: Owner::Prop,
                    depth: proj.distance(x, y),
                    shapes,
                    hull,
                });
            }
            Control::None => {}
        }
    }
    let eye = (proj.eye[0], proj.eye[1]);
    let targets: Vec<((f64, f64), f64)> = items
        .iter()
        .map(|it| {
            let pos = match it.owner {
                Owner::Agent(i) => {
                    let p = agents[i].trajectory.at(step);
                    (p.x, p.y)
                }
                _ => (f64::NAN, f64::NAN),
            };
            (pos, it.depth)
        })
        .collect();
    let prop_positions: Vec<(f64, f64)> = world.trees.iter().map(|t| (t.x, t.y)).collect();
    for (bi, b) in world.buildings.iter().enumerate() {
        if b.x1 < pose.x - 20.0 || b.x0 > pose.x + 230.0 {
            continue;
        }
        let rect = (b.x0, b.x1, b.y0, b.y1);
        let mut hides: Option<f64> = None;
        for (pos, depth) in &targets {
            if pos.0.is_finite() && segment_hits_rect(eye, *pos, rect) {
                hides = Some(hides.map_or(*depth, |d: f64| d.min(*depth)));
            }
        }
        for pos in &prop_positions {
            if segment_hits_rect(eye, *pos, rect) {
                let d = proj.distance(pos.0, pos.1);
                hides = Some(hides.map_or(d, |h: f64| h.min(d)));
            }
        }
        let own = proj.distance(eye.0.clamp(b.x0, b.x1), eye.1.clamp(b.y0, b.y1));
        let depth = match hides {
            Some(d) => d - 1e-3,
            None => 1e6 + own,
        };
        let (shapes, hull) = models::building(&proj, b);
        items.push(Item {
            owner: Owner::Building(bi),
            depth,
            shapes,
            hull,
        });
    }
    items.sort_by(|a, b| b.depth.total_cmp(&a.depth));
    Scene {
        width: cam.width,
        height: cam.height,
        horizon_v: cam.horizon_v(),
        ground,
        items,
    }
}

/// Are vehicle `a`'s brake lamps lit at planner step `step`? By its [`Lamps`] rule:
/// decelerating, or standing — after having driven (v2), always with a driver (v3) — and
/// never when parked (v3). One function for the renderer and the tests' lamp-only rule.
pub fn brake_lamps_lit(a: &Agent, step: usize) -> bool {
    let p = a.trajectory.at(step);
    let before = a.trajectory.at(step.saturating_sub(1));
    let decelerating = before.speed - p.speed > 0.01;
    match a.lamps {
        Lamps::Parked => false,
        Lamps::Driver => decelerating || p.speed < 0.05,
        Lamps::AfterDriving => {
            decelerating
                || (p.speed < 0.05
                    && a.trajectory.poses[..step.min(a.trajectory.poses.len())]
                        .iter()
                        .any(|q| q.speed > 0.5))
        }
    }
}
