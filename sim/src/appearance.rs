//! Colours and sizes. Appearance is drawn independently of an agent's role, from the same
//! ranges for causes and distractors, so that a model cannot learn "the red car is the cause".

use rand::Rng;

use crate::config::AppearanceConfig;

/// Linear RGB in `[0, 1]`.
pub type Rgb = [f32; 3];

/// The fleet colour names the config may use, as base body colours.
pub fn named_colour(name: &str) -> Option<Rgb> {
    Some(match name {
        "white" => [0.90, 0.90, 0.88],
        "black" => [0.07, 0.07, 0.08],
        "grey" => [0.42, 0.43, 0.45],
        "silver" => [0.68, 0.69, 0.71],
        "blue" => [0.12, 0.22, 0.50],
        "red" => [0.62, 0.08, 0.07],
        "green" => [0.12, 0.33, 0.18],
        "beige" => [0.72, 0.65, 0.50],
        "yellow" => [0.85, 0.70, 0.12],
        _ => return None,
    })
}

/// Picks an index with probability proportional to `weights` (all ≥ 0, sum > 0).
pub fn weighted_index<R: Rng>(rng: &mut R, weights: &[f64]) -> usize {
    let total: f64 = weights.iter().sum();
    let mut x = rng.random::<f64>() * total;
    for (i, w) in weights.iter().enumerate() {
        if x < *w {
            return i;
        }
        x -= w;
    }
    weights.len().saturating_sub(1)
}

pub fn vehicle_colour<R: Rng>(rng: &mut R, cfg: &AppearanceConfig) -> Rgb {
    let names: Vec<&String> = cfg.vehicle_colours.keys().collect();
    let weights: Vec<f64> = cfg.vehicle_colours.values().copied().collect();
    let base = names
        .get(weighted_index(rng, &weights))
        .and_then(|n| named_colour(n))
        .unwrap_or([0.5, 0.5, 0.5]);
    jitter(rng, base, 0.06)
}

/// Clothing: mostly muted, sometimes bright.
pub fn clothing_colour<R: Rng>(rng: &mut R) -> Rgb {
    const PALETTE: [Rgb; 10] = [
        [0.10, 0.10, 0.12],
        [0.20, 0.22, 0.35],
        [0.45, 0.45, 0.47],
        [0.80, 0.80, 0.78],
        [0.55, 0.12, 0.10],
        [0.15, 0.30, 0.20],
        [0.60, 0.50, 0.35],
        [0.85, 0.60, 0.15],
        [0.25, 0.40, 0.65],
        [0.35, 0.20, 0.30],
    ];
    let base = PALETTE[rng.random_range(0..PALETTE.len())];
    jitter(rng, base, 0.08)
}

pub fn skin_colour<R: Rng>(rng: &mut R) -> Rgb {
    const TONES: [Rgb; 5] = [
        [0.93, 0.78, 0.66],
        [0.82, 0.62, 0.48],
        [0.66, 0.46, 0.33],
        [0.45, 0.30, 0.21],
        [0.30, 0.20, 0.14],
    ];
    TONES[rng.random_range(0..TONES.len())]
}

pub fn facade_colour<R: Rng>(rng: &mut R) -> Rgb {
    const FACADES: [Rgb; 8] = [
        [0.72, 0.66, 0.58],
        [0.60, 0.40, 0.32],
        [0.80, 0.78, 0.72],
        [0.50, 0.50, 0.52],
        [0.66, 0.56, 0.44],
        [0.45, 0.33, 0.28],
        [0.85, 0.82, 0.70],
        [0.38, 0.42, 0.46],
    ];
    let base = FACADES[rng.random_range(0..FACADES.len())];
    jitter(rng, base, 0.05)
}

pub fn jitter<R: Rng>(rng: &mut R, c: Rgb, amount: f32) -> Rgb {
    let mut out = c;
    for ch in &mut out {
        *ch = (*ch + rng.random_range(-amount..=amount)).clamp(0.0, 1.0);
    }
    out
}

pub fn scale(c: Rgb, k: f32) -> Rgb {
    [c[0] * k, c[1] * k, c[2] * k]
}

pub fn mix(a: Rgb, b: Rgb, t: f32) -> Rgb {
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
    ]
}
