//! Boxes and visibility from a [`Scene`].
//!
//! How visibility is computed: a coarse occupancy grid (one cell per `CELL`×`CELL` pixels)
//! is painted with item ids in the scene's drawing order, each item stamping the cells whose
//! centres fall inside its silhouette hull (the convex hull of its near-clipped, projected
//! bounding box). An agent's visibility is the share of its own in-image hull cells that
//! still carry its id at the end — i.e. that no nearer item (agent, tree, pole or building)
//! painted over. This matches what [`crate::render::paint`] drew, up to the grid resolution.

use crate::render::{Owner, Scene};

const CELL: u32 = 2;

/// One agent's image-space appearance in a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentView {
    pub agent: usize,
    /// `[x1, y1, x2, y2]`, clipped to the image.
    pub bbox: [f32; 4],
    pub visibility: f32,
}

fn inside(hull: &[(f64, f64)], p: (f64, f64)) -> bool {
    // Counter-clockwise hull in a y-down frame: consistent sign of the cross products.
    let n = hull.len();
    if n < 3 {
        return false;
    }
    let mut sign = 0.0;
    for i in 0..n {
        let a = hull[i];
        let b = hull[(i + 1) % n];
        let c = (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0);
        if c.abs() < 1e-12 {
            continue;
        }
        if sign == 0.0 {
            sign = c.signum();
        } else if c.signum() != sign {
            return false;
        }
    }
    true
}

fn hull_cells(hull: &[(f64, f64)], gw: u32, gh: u32, mut f: impl FnMut(usize)) {
    if hull.len() < 3 {
        return;
    }
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for &(x, y) in hull {
        x0 = x0.min(x);
        y0 = y0.min(y);
        x1 = x1.max(x);
        y1 = y1.max(y);
    }
    let c = f64::from(CELL);
    let cx0 = ((x0 / c).floor().max(0.0)) as u32;
    let cy0 = ((y0 / c).floor().max(0.0)) as u32;
    let cx1 = ((x1 / c).ceil().min(f64::from(gw))) as u32;
    let cy1 = ((y1 / c).ceil().min(f64::from(gh))) as u32;
    for gy in cy0..cy1 {
        for gx in cx0..cx1 {
            let p = ((f64::from(gx) + 0.5) * c, (f64::from(gy) + 0.5) * c);
            if inside(hull, p) {
                f((gy * gw + gx) as usize);
            }
        }
    }
}

/// Boxes and visibility of every agent that projects into the image.
pub fn agent_views(scene: &Scene) -> Vec<AgentView> {
    let gw = scene.width.div_ceil(CELL);
    let gh = scene.height.div_ceil(CELL);
    let mut grid = vec![u32::MAX; (gw * gh) as usize];
    for (n, item) in scene.items.iter().enumerate() {
        hull_cells(&item.hull, gw, gh, |i| grid[i] = n as u32);
    }
    let (w, h) = (scene.width as f64, scene.height as f64);
    let mut out = Vec::new();
    for (n, item) in scene.items.iter().enumerate() {
        let Owner::Agent(agent) = item.owner else {
            continue;
        };
        if item.hull.len() < 3 {
            continue;
        }
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for &(x, y) in &item.hull {
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x);
            y1 = y1.max(y);
        }
        let (x0, y0, x1, y1) = (x0.max(0.0), y0.max(0.0), x1.min(w), y1.min(h));
        if x1 - x0 < 0.5 || y1 - y0 < 0.5 {
            continue;
        }
        let (mut total, mut seen) = (0u32, 0u32);
        hull_cells(&item.hull, gw, gh, |i| {
            total += 1;
            if grid[i] == n as u32 {
                seen += 1;
            }
        });
        let visibility = if total == 0 {
            0.0
        } else {
            seen as f32 / total as f32
        };
        out.push(AgentView {
            agent,
            bbox: [x0 as f32, y0 as f32, x1 as f32, y1 as f32],
            visibility,
        });
    }
    out.sort_by_key(|v| v.agent);
    out
}
