//! Pillow's bilinear resize, bit for bit: the training pipeline resizes every frame with
//! `PIL.Image.resize(size, BILINEAR)` (models/), so the engine must feed the model exactly
//! those pixels or the P(go) it shows is not the one the model produces on training-time
//! inputs.
//!
//! Why hand-written: the `image` crate's `FilterType::Triangle` is the same filter but
//! computes in f32 and rounds once; Pillow precomputes per-output-pixel weights in f64,
//! quantises them to 22-bit fixed point and rounds to 8 bits after each of its two passes
//! (horizontal, then vertical). The two disagree by ±1 on about 15 % of the pixels of a
//! 320×180 → 160×96 resize, which moved P(go) by up to 0.03. No crate reproduces Pillow's
//! arithmetic, so this module does, following `libImaging/Resample.c` (Pillow 13): the
//! coefficient rule (`precompute_coeffs`), their quantisation (`normalize_coeffs_8bpc`) and
//! the two passes with `clip8`. `tests/resample.rs` checks it against Pillow's own output.

use image::RgbImage;

/// Fixed-point precision of Pillow's 8-bit resampling weights.
const PRECISION_BITS: u32 = 32 - 8 - 2;

/// The triangle ("bilinear") filter, support 1.
fn bilinear(x: f64) -> f64 {
    let x = x.abs();
    if x < 1.0 { 1.0 - x } else { 0.0 }
}

/// Per output pixel along one axis: the first input index and the quantised weights.
struct Coefficients {
    first: Vec<usize>,
    weights: Vec<Vec<i32>>,
}

/// Pillow's `precompute_coeffs` + `normalize_coeffs_8bpc` for `in_size` → `out_size`.
fn coefficients(in_size: usize, out_size: usize) -> Coefficients {
    let scale = in_size as f64 / out_size as f64;
    let filter_scale = scale.max(1.0);
    let support = filter_scale; // the bilinear filter's support (1) times the scale
    let mut first = Vec::with_capacity(out_size);
    let mut weights = Vec::with_capacity(out_size);
    for xx in 0..out_size {
        let center = (xx as f64 + 0.5) * scale;
        // C's (int) cast: truncation towards zero, then clamped, as Pillow does.
        let xmin = ((center - support + 0.5) as i64).max(0) as usize;
        let xmax = ((center + support + 0.5) as i64).min(in_size as i64) as usize;
        let count = xmax.saturating_sub(xmin);
        let raw: Vec<f64> = (0..count)
            .map(|x| bilinear((x as f64 + xmin as f64 - center + 0.5) / filter_scale))
            .collect();
        let total: f64 = raw.iter().sum();
        let fixed = raw
            .iter()
            .map(|w| {
                let w = if total != 0.0 { w / total } else { *w };
                let scaled = w * f64::from(1u32 << PRECISION_BITS);
                // (int)(±0.5 + w·2^22): round half away from zero, as Pillow.
                (if w < 0.0 { scaled - 0.5 } else { scaled + 0.5 }) as i32
            })
            .collect();
        first.push(xmin);
        weights.push(fixed);
    }
    Coefficients { first, weights }
}

/// Pillow's `clip8`: the accumulator back to 8 bits (arithmetic shift, then clamp).
fn clip8(acc: i32) -> u8 {
    (acc >> PRECISION_BITS).clamp(0, 255) as u8
}

/// One of Pillow's passes: resamples `src` along x (`horizontal`) or y with `c`, rounding
/// each output to 8 bits.
fn pass(src: &RgbImage, c: &Coefficients, horizontal: bool) -> RgbImage {
    let (w, h) = src.dimensions();
    let n = c.first.len() as u32;
    let (across, mut out) = if horizontal {
        (h, RgbImage::new(n, h))
    } else {
        (w, RgbImage::new(w, n))
    };
    for (o, (first, weights)) in c.first.iter().zip(&c.weights).enumerate() {
        for a in 0..across {
            let mut acc = [1i32 << (PRECISION_BITS - 1); 3];
            for (i, weight) in weights.iter().enumerate() {
                let along = (first + i) as u32;
                let p = if horizontal {
                    src.get_pixel(along, a)
                } else {
                    src.get_pixel(a, along)
                };
                for ch in 0..3 {
                    acc[ch] += i32::from(p[ch]) * weight;
                }
            }
            let (x, y) = if horizontal {
                (o as u32, a)
            } else {
                (a, o as u32)
            };
            out.put_pixel(x, y, image::Rgb(acc.map(clip8)));
        }
    }
    out
}

/// Resizes `src` to `width`×`height` exactly as Pillow's `Image.resize(…, BILINEAR)` does
/// (no `box`, no `reducing_gap`): a horizontal pass when the width changes, then a vertical
/// pass when the height does, each rounding to 8 bits.
pub fn resize_like_pillow(src: &RgbImage, width: u32, height: u32) -> RgbImage {
    let (w0, h0) = src.dimensions();
    let horizontal = if width != w0 {
        pass(src, &coefficients(w0 as usize, width as usize), true)
    } else {
        src.clone()
    };
    if height == h0 {
        return horizontal;
    }
    pass(
        &horizontal,
        &coefficients(h0 as usize, height as usize),
        false,
    )
}
