//! The pinhole dash camera. World points go to camera coordinates (x right, y down, z
//! forward), are clipped against a near plane *before* projection (so geometry behind the
//! camera never wraps around into the image), then projected with the intrinsics that
//! `dataset.json` records.

use causeway_core::{Camera, Extrinsics, Intrinsics};

use crate::config::CameraConfig;

/// Points closer than this (metres along the optical axis) are clipped away.
pub const NEAR_M: f64 = 0.3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraModel {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub width: u32,
    pub height: u32,
    pub height_m: f64,
    pub forward_m: f64,
    pub pitch_rad: f64,
}

/// The ego pose the camera is mounted on (rear-axle ground point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MountPose {
    pub x: f64,
    pub y: f64,
    pub heading: f64,
}

/// A camera-space point: x right, y down, z forward (depth).
pub type CamPoint = [f64; 3];

impl CameraModel {
    pub fn from_config(c: &CameraConfig) -> Self {
        let fx = f64::from(c.width) / 2.0 / (c.hfov_deg.to_radians() / 2.0).tan();
        Self {
            fx,
            fy: fx,
            cx: f64::from(c.width) / 2.0,
            cy: f64::from(c.height) / 2.0,
            width: c.width,
            height: c.height,
            height_m: c.height_m,
            forward_m: c.forward_m,
            pitch_rad: c.pitch_deg.to_radians(),
        }
    }

    pub fn contract(&self) -> Camera {
        Camera {
            intrinsics: Intrinsics {
                fx: self.fx,
                fy: self.fy,
                cx: self.cx,
                cy: self.cy,
            },
            extrinsics: Extrinsics {
                height_m: self.height_m,
                forward_m: self.forward_m,
                pitch_deg: self.pitch_rad.to_degrees(),
            },
        }
    }

    /// Camera optical centre in world coordinates.
    pub fn centre(&self, pose: MountPose) -> [f64; 3] {
        [
            pose.x + self.forward_m * pose.heading.cos(),
            pose.y + self.forward_m * pose.heading.sin(),
            self.height_m,
        ]
    }

    pub fn to_cam(&self, pose: MountPose, p: [f64; 3]) -> CamPoint {
        let c = self.centre(pose);
        let (dx, dy, dz) = (p[0] - c[0], p[1] - c[1], p[2] - c[2]);
        let (ch, sh) = (pose.heading.cos(), pose.heading.sin());
        let fwd = dx * ch + dy * sh;
        let left = -dx * sh + dy * ch;
        let up = dz;
        let (cp, sp) = (self.pitch_rad.cos(), self.pitch_rad.sin());
        [-left, -fwd * sp - up * cp, fwd * cp - up * sp]
    }

    /// Projects a camera-space point with `z ≥ NEAR_M` to pixels.
    pub fn project(&self, c: CamPoint) -> (f64, f64) {
        (
            self.cx + self.fx * c[0] / c[2],
            self.cy + self.fy * c[1] / c[2],
        )
    }

    /// Pixel row of the horizon.
    pub fn horizon_v(&self) -> f64 {
        self.cy - self.fy * self.pitch_rad.tan()
    }
}

/// Clips a polygon (camera space) to `z ≥ NEAR_M` (Sutherland–Hodgman against one plane).
pub fn clip_near(poly: &[CamPoint]) -> Vec<CamPoint> {
    let mut out = Vec::with_capacity(poly.len() + 2);
    let n = poly.len();
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        let a_in = a[2] >= NEAR_M;
        let b_in = b[2] >= NEAR_M;
        if a_in {
            out.push(a);
        }
        if a_in != b_in {
            let t = (NEAR_M - a[2]) / (b[2] - a[2]);
            out.push([a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, NEAR_M]);
        }
    }
    out
}

/// Clips every edge of a convex solid (given by corners and edge list) to the near plane and
/// returns the surviving points: their projections bound the solid's image exactly.
pub fn clip_solid_points(corners: &[CamPoint], edges: &[(usize, usize)]) -> Vec<CamPoint> {
    let mut pts: Vec<CamPoint> = corners.iter().copied().filter(|c| c[2] >= NEAR_M).collect();
    for &(i, j) in edges {
        let (a, b) = (corners[i], corners[j]);
        if (a[2] >= NEAR_M) != (b[2] >= NEAR_M) {
            let t = (NEAR_M - a[2]) / (b[2] - a[2]);
            pts.push([a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, NEAR_M]);
        }
    }
    pts
}

/// The 12 edges of a box whose corners are ordered bottom (0..4) then top (4..8), each ring
/// going around.
pub const BOX_EDGES: [(usize, usize); 12] = [
    (0, 1),
    (1, 2),
    (2, 3),
    (3, 0),
    (4, 5),
    (5, 6),
    (6, 7),
    (7, 4),
    (0, 4),
    (1, 5),
    (2, 6),
    (3, 7),
];

/// Corners of an oriented box standing on `z0`: bottom ring then top ring.
pub fn box_corners(
    x: f64,
    y: f64,
    heading: f64,
    length: f64,
    width: f64,
    z0: f64,
    z1: f64,
) -> [[f64; 3]; 8] {
    let (c, s) = (heading.cos(), heading.sin());
    let (hl, hw) = (length / 2.0, width / 2.0);
    let ring = [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw)];
    let mut out = [[0.0; 3]; 8];
    for (i, (a, b)) in ring.iter().enumerate() {
        let px = x + a * c - b * s;
        let py = y + a * s + b * c;
        out[i] = [px, py, z0];
        out[i + 4] = [px, py, z1];
    }
    out
}

/// Convex hull (Andrew's monotone chain) of 2D points, counter-clockwise in pixel space.
/// Hand-written: a dozen lines, and no crate in the tree offers it.
pub fn convex_hull(mut pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut lower: Vec<(f64, f64)> = Vec::new();
    for &p in &pts {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0.0 {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<(f64, f64)> = Vec::new();
    for &p in pts.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0.0 {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}
