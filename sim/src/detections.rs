//! `--detections`: what an off-the-shelf detector would output for each frame — the ground
//! truth boxes without ids, jittered, some missed (more often when small or occluded), plus
//! false positives. Seeded from its own per-clip stream, so turning it on changes nothing else.

use causeway_core::{Category, Clip, Detection, Detections, FrameDetections};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::config::DetectionsConfig;

/// Standard normal sample (Box–Muller); rand 0.9 without rand_distr has no normal.
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-12);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

pub fn detect(
    clip: &Clip,
    cfg: &DetectionsConfig,
    width: u32,
    height: u32,
    rng: &mut ChaCha8Rng,
) -> Detections {
    let (w, h) = (f64::from(width), f64::from(height));
    // Pixel sizes are defined at 180 px of image height and scale with the resolution.
    let px = h / 180.0;
    let frames = clip
        .frames
        .iter()
        .map(|frame| {
            let mut detections = Vec::new();
            for track in &clip.tracks {
                let Some(b) = track.box_at(frame.index) else {
                    continue;
                };
                let (bw, bh) = (
                    f64::from(b.bbox[2] - b.bbox[0]),
                    f64::from(b.bbox[3] - b.bbox[1]),
                );
                let small = (12.0 * px / bh.max(1.0)).min(1.0) * 0.25;
                let hidden = (1.0 - f64::from(b.visibility)) * 0.35;
                if rng.random::<f64>() < (cfg.miss_rate + small + hidden).min(0.95) {
                    continue;
                }
                let j = cfg.jitter;
                let cx = f64::from(b.bbox[0] + b.bbox[2]) / 2.0 + normal(rng) * j * bw;
                let cy = f64::from(b.bbox[1] + b.bbox[3]) / 2.0 + normal(rng) * j * bh;
                let sw = bw * (1.0 + normal(rng) * j).max(0.3);
                let sh = bh * (1.0 + normal(rng) * j).max(0.3);
                if let Some(bbox) = clamp_box(
                    cx - sw / 2.0,
                    cy - sh / 2.0,
                    cx + sw / 2.0,
                    cy + sh / 2.0,
                    w,
                    h,
                ) {
                    let score = (0.55 + 0.4 * f64::from(b.visibility) + normal(rng) * 0.05)
                        .clamp(0.05, 0.99);
                    detections.push(Detection {
                        bbox,
                        category: track.category,
                        score: ((score * 1000.0).round() / 1000.0) as f32,
                    });
                }
            }
            let fp_count = poisson(rng, cfg.false_positives_per_frame);
            for _ in 0..fp_count {
                let bh = rng.random_range(6.0 * px..40.0 * px);
                let ped = rng.random::<f64>() < 0.4;
                let bw = if ped {
                    bh * 0.4
                } else {
                    bh * rng.random_range(1.0..1.8)
                };
                let x = rng.random_range(0.0..(w - bw).max(1.0));
                let y = rng.random_range((h * 0.35)..(h - bh).max(h * 0.35 + 1.0));
                if let Some(bbox) = clamp_box(x, y, x + bw, y + bh, w, h) {
                    detections.push(Detection {
                        bbox,
                        category: if ped {
                            Category::Pedestrian
                        } else {
                            Category::Vehicle
                        },
                        score: (rng.random_range(50..600) as f32) / 1000.0,
                    });
                }
            }
            // Detectors emit by score, not by identity.
            detections.sort_by(|a, b| b.score.total_cmp(&a.score));
            FrameDetections {
                frame: frame.index,
                detections,
            }
        })
        .collect();
    Detections { frames }
}

fn clamp_box(x0: f64, y0: f64, x1: f64, y1: f64, w: f64, h: f64) -> Option<[f32; 4]> {
    let r = |v: f64| ((v * 100.0).round() / 100.0) as f32;
    let (x0, y0, x1, y1) = (
        x0.clamp(0.0, w),
        y0.clamp(0.0, h),
        x1.clamp(0.0, w),
        y1.clamp(0.0, h),
    );
    (x1 - x0 >= 1.0 && y1 - y0 >= 1.0).then(|| [r(x0), r(y0), r(x1), r(y1)])
}

fn poisson(rng: &mut ChaCha8Rng, lambda: f64) -> usize {
    // Knuth's method: fine for the small rates used here.
    let l = (-lambda).exp();
    let mut k = 0;
    let mut p = 1.0;
    loop {
        p *= rng.random::<f64>();
        if p <= l || k > 50 {
            return k;
        }
        k += 1;
    }
}
