//! Boxes and visibility from a [`Scene`].
//!
//! How visibility is computed: a coarse occupancy grid (one cell per `CELL`×`CELL` pixels)
//! is painted with item ids in the scene's drawing order, each item stamping the cells whose
//! centres fall inside its silhouette hull (the convex hull of its near-clipped, projected
//! bounding box). An agent's visibility is the share of its own in-image hull cells that
//! still carry its id at the end — i.e. that no nearer item (agent, tree, pole or building)
//! painted over. This matches what [`crate::render::paint`] drew, up to the grid resolution.

use crate::render::{Owner, Scene};

/// Grid cell size at 180 px of image height; it scales with the resolution.
const CELL_AT_180: f64 = 2.0;

fn cell_size(height: u32) -> u32 {
    ((CELL_AT_180 * f64::from(height) / 180.0).round() as u32).max(1)
}

/// One agent's image-space appearance in a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentView {
    pub agent: usize,
    /// `[x1, y1, x2, y2]`, clipped to the image.
    pub bbox: [f32; 4],
    pub visibility: f32,
}

/// Calls `f` with every grid cell whose centre lies inside the convex `hull`, row by row:
/// each row of a convex polygon is one span, found from the edges crossing the row centre.
fn hull_cells(hull: &[(f64, f64)], cell: u32, gw: u32, gh: u32, mut f: impl FnMut(usize)) {
    let n = hull.len();
    if n < 3 {
        return;
    }
    let (mut y0, mut y1) = (f64::MAX, f64::MIN);
    for &(_, y) in hull {
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let c = f64::from(cell);
    let gy0 = ((y0 / c - 0.5).ceil().max(0.0)) as u32;
    let gy1 = ((y1 / c - 0.5).floor().min(f64::from(gh) - 1.0)).max(-1.0) as i64;
    for gy in gy0 as i64..=gy1 {
        let yc = (gy as f64 + 0.5) * c;
        let (mut xl, mut xr) = (f64::MAX, f64::MIN);
        for i in 0..n {
            let (a, b) = (hull[i], hull[(i + 1) % n]);
            if (a.1 <= yc && b.1 >= yc) || (b.1 <= yc && a.1 >= yc) {
                let x = if (b.1 - a.1).abs() < 1e-12 {
                    xl = xl.min(a.0.min(b.0));
                    a.0.max(b.0)
                } else {
                    a.0 + (yc - a.1) / (b.1 - a.1) * (b.0 - a.0)
                };
                xl = xl.min(x);
                xr = xr.max(x);
            }
        }
        if xl > xr {
            continue;
        }
        let gx0 = ((xl / c - 0.5).ceil().max(0.0)) as i64;
        let gx1 = ((xr / c - 0.5).floor().min(f64::from(gw) - 1.0)) as i64;
        for gx in gx0..=gx1 {
            f((gy as u32 * gw + gx as u32) as usize);
        }
    }
}

/// Boxes and visibility of every agent that projects into the image.
pub fn agent_views(scene: &Scene) -> Vec<AgentView> {
    let cell = cell_size(scene.height);
    let gw = scene.width.div_ceil(cell);
    let gh = scene.height.div_ceil(cell);
    let mut grid = vec![u32::MAX; (gw * gh) as usize];
    for (n, item) in scene.items.iter().enumerate() {
        hull_cells(&item.hull, cell, gw, gh, |i| grid[i] = n as u32);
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
        hull_cells(&item.hull, cell, gw, gh, |i| {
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
