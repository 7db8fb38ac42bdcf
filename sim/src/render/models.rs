//! Shaded multi-part models: vehicles (wheels, body, lights, cabin glass), pedestrians (legs,
//! torso, head), buildings with windows, trees, traffic lights and stop signs. Each model is
//! a few boxes; a box contributes only its camera-facing faces, which never overlap each
//! other, so parts need no sorting beyond "lower and inner parts first".

use crate::agents::{Agent, Kind, Pose};
use crate::appearance::{Rgb, mix, scale};
use crate::camera::{
    BOX_EDGES, CameraModel, MountPose, box_corners, clip_near, clip_solid_points, convex_hull,
};
use crate::render::{Lighting, Shape};
use crate::world::{Building, LightState, Tree};

pub(crate) struct Proj<'a> {
    pub cam: &'a CameraModel,
    pub pose: MountPose,
    pub light: &'a Lighting,
    pub eye: [f64; 3],
}

#[derive(Clone, Copy)]
pub(crate) enum Face {
    Top,
    Left,
    Right,
    Front,
    Rear,
}

impl<'a> Proj<'a> {
    pub fn new(cam: &'a CameraModel, pose: MountPose, light: &'a Lighting) -> Self {
        Self {
            cam,
            pose,
            light,
            eye: cam.centre(pose),
        }
    }

    /// Clips a world-space polygon to the near plane and projects it.
    pub fn poly(&self, pts: &[[f64; 3]]) -> Option<Vec<(f32, f32)>> {
        let cam: Vec<_> = pts.iter().map(|p| self.cam.to_cam(self.pose, *p)).collect();
        let clipped = clip_near(&cam);
        if clipped.len() < 3 {
            return None;
        }
        Some(
            clipped
                .iter()
                .map(|c| {
                    let (u, v) = self.cam.project(*c);
                    (u as f32, v as f32)
                })
                .collect(),
        )
    }

    pub fn push_poly(&self, out: &mut Vec<Shape>, pts: &[[f64; 3]], colour: Rgb, alpha: f32) {
        if let Some(pts) = self.poly(pts) {
            out.push(Shape::Poly { pts, colour, alpha });
        }
    }

    /// Pixel hull of a box's silhouette (near-clipped), empty when entirely behind the camera.
    pub fn box_hull(&self, corners: &[[f64; 3]; 8]) -> Vec<(f64, f64)> {
        let cam: Vec<_> = corners
            .iter()
            .map(|p| self.cam.to_cam(self.pose, *p))
            .collect();
        let pts = clip_solid_points(&cam, &BOX_EDGES);
        convex_hull(pts.iter().map(|c| self.cam.project(*c)).collect())
    }

    pub fn distance(&self, x: f64, y: f64) -> f64 {
        ((x - self.eye[0]).powi(2) + (y - self.eye[1]).powi(2)).sqrt()
    }

    /// Aerial perspective: distant things fade towards the horizon sky.
    pub fn haze(&self, c: Rgb, dist: f64) -> Rgb {
        let k = (1.0 - (-dist / 260.0).exp()) as f32 * 0.55;
        mix(c, self.light.lit(self.light.sky_horizon), k)
    }

    /// Draws the camera-facing faces of an oriented box; `colour(face)` gives each base colour.
    pub fn push_box(
        &self,
        out: &mut Vec<Shape>,
        corners: &[[f64; 3]; 8],
        heading: f64,
        dist: f64,
        colour: impl Fn(Face) -> Rgb,
    ) {
        let (c, s) = (heading.cos(), heading.sin());
        let faces: [(Face, [usize; 4], [f64; 3]); 5] = [
            (Face::Top, [4, 5, 6, 7], [0.0, 0.0, 1.0]),
            (Face::Left, [0, 1, 5, 4], [-s, c, 0.0]),
            (Face::Right, [3, 7, 6, 2], [s, -c, 0.0]),
            (Face::Front, [0, 4, 7, 3], [c, s, 0.0]),
            (Face::Rear, [1, 2, 6, 5], [-c, -s, 0.0]),
        ];
        for (face, idx, n) in faces {
            let centroid = idx.iter().fold([0.0; 3], |acc, &i| {
                [
                    acc[0] + corners[i][0] / 4.0,
                    acc[1] + corners[i][1] / 4.0,
                    acc[2] + corners[i][2] / 4.0,
                ]
            });
            let to_eye = [
                self.eye[0] - centroid[0],
                self.eye[1] - centroid[1],
                self.eye[2] - centroid[2],
            ];
            if n[0] * to_eye[0] + n[1] * to_eye[1] + n[2] * to_eye[2] <= 0.0 {
                continue;
            }
            let pts: Vec<[f64; 3]> = idx.iter().map(|&i| corners[i]).collect();
            let shaded = self.haze(self.light.shade(colour(face), n), dist);
            self.push_poly(out, &pts, shaded, 1.0);
        }
    }

    /// Is the vertical face with outward normal `n` through point `p` facing the camera?
    pub fn faces_camera(&self, p: [f64; 3], n: [f64; 2]) -> bool {
        n[0] * (self.eye[0] - p[0]) + n[1] * (self.eye[1] - p[1]) > 0.0
    }
}

/// A rectangle on a vertical face: centre `(x, y)` on the face, horizontal direction `u`,
/// half-width `hu`, heights `z0..z1`, pushed `eps` out along the face normal `n`.
#[allow(clippy::too_many_arguments)]
fn face_rect(x: f64, y: f64, u: [f64; 2], n: [f64; 2], hu: f64, z0: f64, z1: f64) -> [[f64; 3]; 4] {
    let eps = 0.02;
    let (bx, by) = (x + n[0] * eps, y + n[1] * eps);
    [
        [bx - u[0] * hu, by - u[1] * hu, z0],
        [bx + u[0] * hu, by + u[1] * hu, z0],
        [bx + u[0] * hu, by + u[1] * hu, z1],
        [bx - u[0] * hu, by - u[1] * hu, z1],
    ]
}

fn ground_ellipse(x: f64, y: f64, heading: f64, rl: f64, rw: f64) -> Vec<[f64; 3]> {
    let (c, s) = (heading.cos(), heading.sin());
    (0..10)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / 10.0;
            let (u, v) = (a.cos() * rl, a.sin() * rw);
            [x + u * c - v * s, y + u * s + v * c, 0.01]
        })
        .collect()
}

const GLASS: Rgb = [0.09, 0.11, 0.14];
const TYRE: Rgb = [0.04, 0.04, 0.045];

/// A vehicle; returns its shapes and silhouette hull.
/// `braking`: the brake lights are lit (decelerating, or held standing in traffic).
pub(crate) fn vehicle(
    proj: &Proj,
    a: &Agent,
    p: Pose,
    braking: bool,
) -> (Vec<Shape>, Vec<(f64, f64)>) {
    let mut out = Vec::with_capacity(24);
    let dist = proj.distance(p.x, p.y);
    let (l, w, h) = (a.length, a.width, a.height);
    let (c, s) = (p.heading.cos(), p.heading.sin());
    let fwd = [c, s];
    let left = [-s, c];
    let shadow = ground_ellipse(p.x, p.y, p.heading, l * 0.56, w * 0.62);
    proj.push_poly(&mut out, &shadow, [0.0, 0.0, 0.0], 0.45);
    // Wheels first: the body hides their upper half.
    let wheel_r = if a.kind == Kind::Bus { 0.5 } else { 0.33 };
    for (fx, side) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        let ax = fx * (l / 2.0 - wheel_r * 2.3);
        let ay = side * (w / 2.0 - 0.13);
        let (wx, wy) = (p.x + ax * c - ay * s, p.y + ax * s + ay * c);
        let corners = box_corners(wx, wy, p.heading, wheel_r * 2.0, 0.25, 0.0, wheel_r * 2.0);
        proj.push_box(&mut out, &corners, p.heading, dist, |_| TYRE);
    }
    let clearance = if a.kind == Kind::Bus { 0.45 } else { 0.28 };
    let body_top = match a.kind {
        Kind::Bus => h,
        Kind::Suv => h * 0.60,
        _ => h * 0.56,
    };
    let body = box_corners(p.x, p.y, p.heading, l, w, clearance, body_top);
    let col = a.colour;
    proj.push_box(&mut out, &body, p.heading, dist, |f| match f {
        Face::Top => scale(col, 1.04),
        Face::Front | Face::Rear => scale(col, 0.93),
        _ => col,
    });
    // Lights and grille on whichever end faces the camera.
    let tail = if braking {
        BRAKE_LAMP
    } else if a.hazard_lights {
        [1.0, 0.55, 0.08]
    } else {
        [0.55, 0.04, 0.04]
    };
    for (end, n, lamp) in [(1.0, fwd, [0.95, 0.93, 0.82]), (-1.0, [-c, -s], tail)] {
        let (ex, ey) = (p.x + end * c * l / 2.0, p.y + end * s * l / 2.0);
        if !proj.faces_camera([ex, ey, 0.5], n) {
            continue;
        }
        let lit_brakes = end < 0.0 && braking;
        // Brake lights are larger and self-luminous (not dimmed at dusk), so they read at
        // a distance.
        let lamp_z = if lit_brakes {
            (body_top - 0.36, body_top - 0.06)
        } else {
            (body_top - 0.28, body_top - 0.1)
        };
        let lamp_w = if lit_brakes { 0.3 } else { 0.16 };
        for side in [1.0, -1.0] {
            let off = side * (w / 2.0 - 0.24);
            let q = face_rect(
                ex + left[0] * off,
                ey + left[1] * off,
                left,
                n,
                lamp_w,
                lamp_z.0,
                lamp_z.1,
            );
            let colour = if lit_brakes {
                lamp
            } else {
                proj.haze(proj.light.lit(lamp), dist)
            };
            proj.push_poly(&mut out, &q, colour, 1.0);
        }
        if end > 0.0 && a.kind != Kind::Bus {
            let q = face_rect(ex, ey, left, n, w * 0.22, clearance + 0.12, lamp_z.0 - 0.02);
            proj.push_poly(
                &mut out,
                &q,
                proj.haze(proj.light.lit([0.05, 0.05, 0.06]), dist),
                1.0,
            );
        }
    }
    if a.turn_signal {
        // The left turn signal (benchmark v3's cue of a driver about to pull out): a lamp at
        // the left-front corner and a repeater along the left flank, both self-luminous and
        // enlarged like brake lamps, so they read at the model's input size. Hazard lights are
        // both rear corners; this is one side, front and flank.
        let (fx, fy) = (p.x + c * l / 2.0, p.y + s * l / 2.0);
        if proj.faces_camera([fx, fy, 0.5], fwd) {
            let off = w / 2.0 - 0.22;
            let q = face_rect(
                fx + left[0] * off,
                fy + left[1] * off,
                left,
                fwd,
                0.22,
                body_top - 0.34,
                body_top - 0.04,
            );
            proj.push_poly(&mut out, &q, TURN_SIGNAL, 1.0);
        }
        let (sx, sy) = (p.x + left[0] * w / 2.0, p.y + left[1] * w / 2.0);
        if proj.faces_camera([sx, sy, 0.5], left) {
            let along = l / 2.0 - 0.55;
            let q = face_rect(
                sx + fwd[0] * along,
                sy + fwd[1] * along,
                fwd,
                left,
                0.4,
                body_top - 0.3,
                body_top - 0.04,
            );
            proj.push_poly(&mut out, &q, TURN_SIGNAL, 1.0);
        }
    }
    if a.kind == Kind::Bus {
        // A window band along the sides and the windscreen.
        for side in [1.0, -1.0] {
            let n = [left[0] * side, left[1] * side];
            let (fx, fy) = (p.x + n[0] * w / 2.0, p.y + n[1] * w / 2.0);
            if proj.faces_camera([fx, fy, h / 2.0], n) {
                let q = face_rect(fx, fy, fwd, n, l / 2.0 - 0.6, h * 0.55, h * 0.86);
                proj.push_poly(&mut out, &q, proj.haze(proj.light.lit(GLASS), dist), 1.0);
            }
        }
        let (fx, fy) = (p.x + c * l / 2.0, p.y + s * l / 2.0);
        if proj.faces_camera([fx, fy, h / 2.0], fwd) {
            let q = face_rect(fx, fy, left, fwd, w / 2.0 - 0.15, h * 0.5, h * 0.9);
            proj.push_poly(&mut out, &q, proj.haze(proj.light.lit(GLASS), dist), 1.0);
        }
    } else {
        let (cab_len, cab_off) = if a.kind == Kind::Suv {
            (0.70, -0.08)
        } else {
            (0.50, -0.06)
        };
        let (cx, cy) = (p.x + c * cab_off * l, p.y + s * cab_off * l);
        let (cl, cw) = (l * cab_len, w * 0.88);
        let cab = box_corners(cx, cy, p.heading, cl, cw, body_top, h);
        proj.push_box(&mut out, &cab, p.heading, dist, |f| match f {
            Face::Top => scale(col, 1.02),
            _ => scale(col, 0.9),
        });
        // Windows inset in the cabin faces, so pillars and roof keep the body colour.
        let glass = proj.haze(
            proj.light.lit(mix(GLASS, proj.light.sky_horizon, 0.28)),
            dist,
        );
        let (z0, z1) = (body_top + 0.05, h - 0.07);
        for (n, half_depth, u, hu) in [
            (left, cw / 2.0, fwd, cl / 2.0 * 0.86),
            ([-left[0], -left[1]], cw / 2.0, fwd, cl / 2.0 * 0.86),
            (fwd, cl / 2.0, left, cw / 2.0 * 0.84),
            ([-c, -s], cl / 2.0, left, cw / 2.0 * 0.84),
        ] {
            let (fx, fy) = (cx + n[0] * half_depth, cy + n[1] * half_depth);
            if proj.faces_camera([fx, fy, (z0 + z1) / 2.0], n) {
                let q = face_rect(fx, fy, u, n, hu, z0, z1);
                proj.push_poly(&mut out, &q, glass, 1.0);
            }
        }
    }
    let hull_box = box_corners(p.x, p.y, p.heading, l, w, 0.0, h);
    (out, proj.box_hull(&hull_box))
}

/// A pedestrian with a walking gait; `travelled` (metres) drives the leg swing.
pub(crate) fn pedestrian(
    proj: &Proj,
    a: &Agent,
    p: Pose,
    travelled: f64,
) -> (Vec<Shape>, Vec<(f64, f64)>) {
    let mut out = Vec::with_capacity(14);
    let dist = proj.distance(p.x, p.y);
    let h = a.height;
    let (c, s) = (p.heading.cos(), p.heading.sin());
    let shadow = ground_ellipse(p.x, p.y, p.heading, 0.35, 0.3);
    proj.push_poly(&mut out, &shadow, [0.0, 0.0, 0.0], 0.35);
    let stride = if p.speed > 0.05 { 0.28 * h / 1.75 } else { 0.0 };
    let phase = a.gait_phase + travelled / (0.75 * h / 1.75) * std::f64::consts::PI;
    let leg_h = 0.47 * h;
    // Far leg first.
    let mut legs = [(1.0, phase.sin()), (-1.0, -phase.sin())];
    let eye_side = -(proj.eye[0] - p.x) * s + (proj.eye[1] - p.y) * c;
    if eye_side > 0.0 {
        legs.reverse();
    }
    let legs = legs.map(|(side, swing)| (-side, swing));
    for (side, swing) in legs {
        let lat = side * a.width * 0.17;
        let fwd = swing * stride;
        let (lx, ly) = (p.x + fwd * c - lat * s, p.y + fwd * s + lat * c);
        let leg = box_corners(lx, ly, p.heading, 0.16, 0.15, 0.0, leg_h);
        let col = a.colour2;
        proj.push_box(&mut out, &leg, p.heading, dist, |_| col);
    }
    // Which way the camera sees them: > 0 from behind, < 0 from the front, ~0 side-on.
    let (ex, ey) = (p.x - proj.eye[0], p.y - proj.eye[1]);
    let seen_from_behind = (ex * c + ey * s) / (ex * ex + ey * ey).sqrt().max(1e-6);
    let backpack = |out: &mut Vec<Shape>| {
        // Benchmark v3's facing cue: a backpack in a colour unlike the top, on the back
        // (drawn before the torso when the camera sees the front, so the torso hides it).
        let (bx, by) = (p.x - 0.2 * c, p.y - 0.2 * s);
        let pack = box_corners(bx, by, p.heading, 0.18, a.width * 0.7, 0.5 * h, 0.8 * h);
        let col = [
            1.0 - a.colour[0],
            1.0 - a.colour[1] * 0.8,
            1.0 - a.colour[2],
        ];
        proj.push_box(out, &pack, p.heading, dist, |_| col);
    };
    if a.facing_cue && seen_from_behind < 0.0 {
        backpack(&mut out);
    }
    let torso = box_corners(p.x, p.y, p.heading, 0.27, a.width * 0.78, leg_h, 0.83 * h);
    let col = a.colour;
    proj.push_box(&mut out, &torso, p.heading, dist, |_| col);
    if a.facing_cue && seen_from_behind >= 0.0 {
        backpack(&mut out);
    }
    let head_c = proj.cam.to_cam(proj.pose, [p.x, p.y, 0.91 * h]);
    if head_c[2] > crate::camera::NEAR_M {
        let (u, v) = proj.cam.project(head_c);
        let r = 0.075 * h * proj.cam.fy / head_c[2];
        let skin = proj.haze(proj.light.shade(a.skin, [0.0, 0.0, 0.6]), dist);
        let hair = proj.haze(proj.light.shade([0.12, 0.09, 0.07], [0.0, 0.0, 0.6]), dist);
        let face = if a.facing_cue && seen_from_behind > 0.5 {
            hair // the back of the head
        } else {
            skin
        };
        out.push(Shape::Circle {
            c: (u as f32, v as f32),
            r: r as f32,
            colour: face,
        });
        if a.facing_cue && seen_from_behind.abs() <= 0.5 {
            // Side-on: hair over the back half of the head.
            let (bu, _) = proj.cam.project(
                proj.cam
                    .to_cam(proj.pose, [p.x - 0.06 * c, p.y - 0.06 * s, 0.92 * h]),
            );
            out.push(Shape::Circle {
                c: (bu as f32, v as f32 - 0.15 * r as f32),
                r: (0.8 * r) as f32,
                colour: hair,
            });
        }
    }
    let hull_box = box_corners(p.x, p.y, p.heading, 0.4, a.width, 0.0, h);
    (out, proj.box_hull(&hull_box))
}

/// A cyclist: two wheels, a frame, a rider leaning forward (legs, torso, head).
pub(crate) fn cyclist(proj: &Proj, a: &Agent, p: Pose) -> (Vec<Shape>, Vec<(f64, f64)>) {
    let mut out = Vec::with_capacity(12);
    let dist = proj.distance(p.x, p.y);
    let h = a.height;
    let (c, s) = (p.heading.cos(), p.heading.sin());
    let shadow = ground_ellipse(p.x, p.y, p.heading, a.length * 0.5, 0.3);
    proj.push_poly(&mut out, &shadow, [0.0, 0.0, 0.0], 0.35);
    let half = a.length / 2.0 - 0.35;
    for end in [-1.0, 1.0] {
        let (wx, wy) = (p.x + end * half * c, p.y + end * half * s);
        let wheel = box_corners(wx, wy, p.heading, 0.68, 0.06, 0.0, 0.68);
        proj.push_box(&mut out, &wheel, p.heading, dist, |_| TYRE);
    }
    let frame = box_corners(p.x, p.y, p.heading, 2.0 * half, 0.08, 0.35, 0.62);
    let trim = a.colour2;
    proj.push_box(&mut out, &frame, p.heading, dist, |_| trim);
    let legs = box_corners(
        p.x - 0.1 * c,
        p.y - 0.1 * s,
        p.heading,
        0.3,
        0.28,
        0.3,
        0.55 * h,
    );
    proj.push_box(&mut out, &legs, p.heading, dist, |_| scale(trim, 0.6));
    let (tx, ty) = (p.x + 0.05 * c, p.y + 0.05 * s);
    let torso = box_corners(tx, ty, p.heading, 0.42, a.width * 0.7, 0.55 * h, 0.86 * h);
    let col = a.colour;
    proj.push_box(&mut out, &torso, p.heading, dist, |_| col);
    let head_c = proj
        .cam
        .to_cam(proj.pose, [p.x + 0.2 * c, p.y + 0.2 * s, 0.93 * h]);
    if head_c[2] > crate::camera::NEAR_M {
        let (u, v) = proj.cam.project(head_c);
        let r = 0.07 * h * proj.cam.fy / head_c[2];
        let skin = proj.haze(proj.light.shade(a.skin, [0.0, 0.0, 0.6]), dist);
        out.push(Shape::Circle {
            c: (u as f32, v as f32),
            r: r as f32,
            colour: skin,
        });
    }
    let hull_box = box_corners(p.x, p.y, p.heading, a.length, a.width, 0.0, h);
    (out, proj.box_hull(&hull_box))
}

pub(crate) fn building(proj: &Proj, b: &Building) -> (Vec<Shape>, Vec<(f64, f64)>) {
    let mut out = Vec::with_capacity(64);
    let (cx, cy) = ((b.x0 + b.x1) / 2.0, (b.y0 + b.y1) / 2.0);
    let corners = box_corners(cx, cy, 0.0, b.x1 - b.x0, b.y1 - b.y0, 0.0, b.height);
    let nx = proj.eye[0].clamp(b.x0, b.x1);
    let ny = proj.eye[1].clamp(b.y0, b.y1);
    let dist = proj.distance(nx, ny);
    let col = b.colour;
    proj.push_box(&mut out, &corners, 0.0, dist, |f| match f {
        Face::Top => scale(col, 0.8),
        _ => col,
    });
    if dist < 110.0 {
        // Windows on the faces that look at the camera: the two facing the road matter.
        // (outward normal, face centre x, y, horizontal direction, half width)
        #[allow(clippy::type_complexity)]
        let faces: [([f64; 2], f64, f64, [f64; 2], f64); 4] = [
            ([0.0, 1.0], cx, b.y1, [1.0, 0.0], (b.x1 - b.x0) / 2.0),
            ([0.0, -1.0], cx, b.y0, [1.0, 0.0], (b.x1 - b.x0) / 2.0),
            ([-1.0, 0.0], b.x0, cy, [0.0, 1.0], (b.y1 - b.y0) / 2.0),
            ([1.0, 0.0], b.x1, cy, [0.0, 1.0], (b.y1 - b.y0) / 2.0),
        ];
        for (n, fx, fy, u, half) in faces {
            if !proj.faces_camera([fx, fy, 2.0], n) {
                continue;
            }
            let glass = proj.haze(proj.light.shade(b.window_colour, [n[0], n[1], 0.0]), dist);
            let shop = proj.haze(
                proj.light
                    .shade(scale(b.window_colour, 0.7), [n[0], n[1], 0.0]),
                dist,
            );
            let floors = ((b.height - 1.0) / b.floor_h).floor() as usize;
            let cols = ((2.0 * half - 1.0) / 3.2).floor().max(0.0) as usize;
            if cols == 0 {
                continue;
            }
            let start = -(cols as f64 - 1.0) * 1.6;
            // Ground floor: wide shop windows.
            let q = face_rect(fx, fy, u, n, half - 1.2, 0.5, b.floor_h * 0.8);
            proj.push_poly(&mut out, &q, shop, 1.0);
            for fl in 1..floors.min(8) {
                let z0 = fl as f64 * b.floor_h + 0.9;
                for ci in 0..cols.min(14) {
                    let off = start + ci as f64 * 3.2;
                    let q = face_rect(fx + u[0] * off, fy + u[1] * off, u, n, 0.7, z0, z0 + 1.4);
                    proj.push_poly(&mut out, &q, glass, 1.0);
                }
            }
        }
    }
    (out, proj.box_hull(&corners))
}

pub(crate) fn tree(proj: &Proj, t: &Tree) -> (Vec<Shape>, Vec<(f64, f64)>) {
    let mut out = Vec::with_capacity(4);
    let dist = proj.distance(t.x, t.y);
    let trunk = box_corners(t.x, t.y, 0.0, 0.28, 0.28, 0.0, t.trunk_h + t.canopy_r * 0.5);
    proj.push_box(&mut out, &trunk, 0.0, dist, |_| [0.30, 0.22, 0.15]);
    let mut hull_pts = Vec::new();
    let centre = proj
        .cam
        .to_cam(proj.pose, [t.x, t.y, t.trunk_h + t.canopy_r]);
    if centre[2] > crate::camera::NEAR_M + t.canopy_r {
        let (u, v) = proj.cam.project(centre);
        let r = t.canopy_r * proj.cam.fy / centre[2];
        let dark = proj.haze(proj.light.lit(scale(t.colour, 0.75)), dist);
        let bright = proj.haze(proj.light.shade(t.colour, proj.light.sun), dist);
        out.push(Shape::Circle {
            c: (u as f32, v as f32),
            r: r as f32,
            colour: dark,
        });
        let (su, sv) = (proj.light.sun[1] * -0.25 * r, -0.25 * r);
        out.push(Shape::Circle {
            c: ((u + su) as f32, (v + sv) as f32),
            r: (r * 0.7) as f32,
            colour: bright,
        });
        for i in 0..8 {
            let a = i as f64 * std::f64::consts::TAU / 8.0;
            hull_pts.push((u + r * a.cos(), v + r * a.sin()));
        }
    }
    let mut hull = proj.box_hull(&trunk);
    hull_pts.append(&mut hull);
    (out, convex_hull(hull_pts))
}

/// A lit brake lamp.
pub const BRAKE_LAMP: [f32; 3] = [1.0, 0.08, 0.06];
/// A lit turn signal (amber).
pub const TURN_SIGNAL: [f32; 3] = [1.0, 0.62, 0.04];

/// Radius of a signal lamp, metres.
pub const LAMP_RADIUS_M: f64 = 0.15;

/// A signal facing −x (towards the approaching ego), its head at `z_head`.
pub(crate) fn traffic_light(
    proj: &Proj,
    x: f64,
    y: f64,
    state: LightState,
) -> (Vec<Shape>, Vec<(f64, f64)>) {
    let mut out = Vec::with_capacity(8);
    let dist = proj.distance(x, y);
    let pole = box_corners(x, y, 0.0, 0.14, 0.14, 0.0, 4.6);
    proj.push_box(&mut out, &pole, 0.0, dist, |_| [0.2, 0.2, 0.22]);
    let head = box_corners(x - 0.1, y, 0.0, 0.25, 0.44, 3.5, 4.7);
    proj.push_box(&mut out, &head, 0.0, dist, |_| [0.08, 0.08, 0.08]);
    for (i, (lamp, on)) in [
        ([1.0, 0.12, 0.08], state == LightState::Red),
        ([1.0, 0.75, 0.1], state == LightState::Yellow),
        ([0.2, 1.0, 0.45], state == LightState::Green),
    ]
    .into_iter()
    .enumerate()
    {
        let z = 4.45 - 0.36 * i as f64;
        let c = proj.cam.to_cam(proj.pose, [x - 0.24, y, z]);
        if c[2] > crate::camera::NEAR_M && proj.eye[0] < x {
            let (u, v) = proj.cam.project(c);
            // 0.3 m lamps (the common 300 mm signal head).
            let r = LAMP_RADIUS_M * proj.cam.fy / c[2];
            // A lit lamp stays bright at dusk: it is a light source.
            let colour = if on { lamp } else { scale(lamp, 0.18) };
            out.push(Shape::Circle {
                c: (u as f32, v as f32),
                r: r as f32,
                colour,
            });
        }
    }
    let hull = convex_hull(
        proj.box_hull(&pole)
            .into_iter()
            .chain(proj.box_hull(&head))
            .collect(),
    );
    (out, hull)
}

pub(crate) fn stop_sign(proj: &Proj, x: f64, y: f64) -> (Vec<Shape>, Vec<(f64, f64)>) {
    let mut out = Vec::with_capacity(4);
    let dist = proj.distance(x, y);
    let pole = box_corners(x, y, 0.0, 0.07, 0.07, 0.0, 2.1);
    proj.push_box(&mut out, &pole, 0.0, dist, |_| [0.55, 0.56, 0.58]);
    if proj.eye[0] < x {
        for (r, colour) in [(0.40, [0.95, 0.95, 0.95]), (0.34, [0.75, 0.05, 0.05])] {
            let oct: Vec<[f64; 3]> = (0..8)
                .map(|i| {
                    let a = (i as f64 + 0.5) * std::f64::consts::TAU / 8.0;
                    [x - 0.06, y + r * a.cos(), 2.4 + r * a.sin()]
                })
                .collect();
            let lit = proj.haze(proj.light.shade(colour, [-1.0, 0.0, 0.0]), dist);
            proj.push_poly(&mut out, &oct, lit, 1.0);
        }
    }
    let sign_box = box_corners(x, y, 0.0, 0.1, 0.8, 0.0, 2.8);
    (out, proj.box_hull(&sign_box))
}
