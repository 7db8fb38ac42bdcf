//! Letterboxing a frame into the detector's input, and mapping boxes back.
//!
//! Why Ultralytics' rules, to the rounding: a user's exported YOLO was trained and validated on
//! inputs made by Ultralytics' `LetterBox` (scale by `r = min(H/h, W/w)`, up or down, keeping
//! the aspect; `round` the scaled size; centre it with `round(d/2 ∓ 0.1)` pixels of padding of
//! grey 114; then `/255`), so feeding it anything else shifts its boxes. The resize is bilinear
//! with half-pixel centres and no anti-aliasing, OpenCV's `INTER_LINEAR`, rounded back to 8
//! bits as OpenCV does before the `/255`; values can differ from OpenCV's fixed-point arithmetic
//! by one grey level.
//!
//! Why planned: every frame of a clip has the same size, so [`ResizePlan`] computes the source
//! taps once per size, and [`fill_input`] writes the planar `3×H×W` input in one pass over the
//! output pixels, into a buffer the detector keeps — no allocation per frame. When the frame
//! needs no resize (320×180 into the default 320×192: only 6 rows of padding above and below),
//! the pass is a lookup-table copy.

use image::RgbImage;

/// Ultralytics' padding grey.
pub const PAD_VALUE: u8 = 114;

/// Where a source image lands in the detector input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Letterbox {
    /// Source image (width, height).
    pub source: (u32, u32),
    /// Detector input (width, height).
    pub input: (u32, u32),
    /// The scaled image inside the input (width, height).
    pub resized: (u32, u32),
    /// Padding columns on the left.
    pub left: u32,
    /// Padding rows on top.
    pub top: u32,
}

impl Letterbox {
    /// Ultralytics' `LetterBox(new_shape, auto=False, scaleup=True, center=True)` geometry for a
    /// `source` (w, h) image and an `input` (w, h) tensor. Both must be non-empty.
    pub fn new(source: (u32, u32), input: (u32, u32)) -> Self {
        let (sw, sh) = (f64::from(source.0.max(1)), f64::from(source.1.max(1)));
        let (iw, ih) = (input.0.max(1), input.1.max(1));
        let r = f64::min(f64::from(ih) / sh, f64::from(iw) / sw);
        let rw = ((sw * r).round_ties_even() as u32).clamp(1, iw);
        let rh = ((sh * r).round_ties_even() as u32).clamp(1, ih);
        let dw = f64::from(iw - rw) / 2.0;
        let dh = f64::from(ih - rh) / 2.0;
        let left = (dw - 0.1).round_ties_even().max(0.0) as u32;
        let top = (dh - 0.1).round_ties_even().max(0.0) as u32;
        Self {
            source: (source.0.max(1), source.1.max(1)),
            input: (iw, ih),
            resized: (rw, rh),
            left,
            top,
        }
    }

    /// True when the image is copied, not resized.
    pub fn is_copy(&self) -> bool {
        self.resized == self.source
    }

    /// An input-pixel box `[x1, y1, x2, y2]` in source pixels, clamped inside the image.
    /// Each axis uses its own exact scale (resized / source), the inverse of the forward map.
    pub fn to_source(&self, b: [f32; 4]) -> [f32; 4] {
        let sx = self.source.0 as f32 / self.resized.0 as f32;
        let sy = self.source.1 as f32 / self.resized.1 as f32;
        let (l, t) = (self.left as f32, self.top as f32);
        let (w, h) = (self.source.0 as f32, self.source.1 as f32);
        [
            ((b[0] - l) * sx).clamp(0.0, w),
            ((b[1] - t) * sy).clamp(0.0, h),
            ((b[2] - l) * sx).clamp(0.0, w),
            ((b[3] - t) * sy).clamp(0.0, h),
        ]
    }

    /// A source-pixel box in input pixels (the forward map; for tests and overlays).
    pub fn to_input(&self, b: [f32; 4]) -> [f32; 4] {
        let sx = self.resized.0 as f32 / self.source.0 as f32;
        let sy = self.resized.1 as f32 / self.source.1 as f32;
        let (l, t) = (self.left as f32, self.top as f32);
        [b[0] * sx + l, b[1] * sy + t, b[2] * sx + l, b[3] * sy + t]
    }
}

/// One output pixel's two source taps along an axis and the weight of the second.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Tap {
    i0: usize,
    i1: usize,
    w: f32,
}

/// The source taps of every resized column and row, for one [`Letterbox`].
#[derive(Debug, Clone, PartialEq)]
pub struct ResizePlan {
    letterbox: Letterbox,
    columns: Vec<Tap>,
    rows: Vec<Tap>,
}

impl ResizePlan {
    pub fn new(letterbox: Letterbox) -> Self {
        let (columns, rows) = if letterbox.is_copy() {
            (Vec::new(), Vec::new())
        } else {
            (
                taps(letterbox.source.0, letterbox.resized.0),
                taps(letterbox.source.1, letterbox.resized.1),
            )
        };
        Self {
            letterbox,
            columns,
            rows,
        }
    }

    pub fn letterbox(&self) -> &Letterbox {
        &self.letterbox
    }
}

/// OpenCV's `INTER_LINEAR` taps: centre `(d + 0.5)·src/dst − 0.5`, clamped at both ends.
fn taps(src: u32, dst: u32) -> Vec<Tap> {
    let last = src.saturating_sub(1) as usize;
    let scale = f64::from(src) / f64::from(dst);
    (0..dst)
        .map(|d| {
            let f = (f64::from(d) + 0.5) * scale - 0.5;
            let floor = f.floor();
            let (i0, w) = if floor < 0.0 {
                (0, 0.0)
            } else if floor as usize >= last {
                (last, 0.0)
            } else {
                (floor as usize, f - floor)
            };
            Tap {
                i0,
                i1: (i0 + 1).min(last),
                w: w as f32,
            }
        })
        .collect()
}

/// `v / 255` for every byte, as `f32` (what Ultralytics' `im.float() / 255` gives).
pub fn unit_lut() -> [f32; 256] {
    let mut lut = [0.0f32; 256];
    for (v, slot) in lut.iter_mut().enumerate() {
        *slot = v as f32 / 255.0;
    }
    lut
}

/// Writes `image`, letterboxed by `plan`, into `out` as planar RGB `3×H×W` in [0, 1]. `out`
/// must hold `3·W·H` values and `image` must have the plan's source size.
pub fn fill_input(
    image: &RgbImage,
    plan: &ResizePlan,
    lut: &[f32; 256],
    out: &mut [f32],
) -> Result<(), String> {
    let lb = &plan.letterbox;
    let (iw, ih) = (lb.input.0 as usize, lb.input.1 as usize);
    let plane = iw * ih;
    if out.len() != 3 * plane {
        return Err(format!(
            "input buffer holds {} values, 3×{ih}×{iw} needs {}",
            out.len(),
            3 * plane
        ));
    }
    if image.dimensions() != lb.source {
        return Err(format!(
            "image is {}×{}, the plan is for {}×{}",
            image.width(),
            image.height(),
            lb.source.0,
            lb.source.1
        ));
    }
    out.fill(lut[usize::from(PAD_VALUE)]);
    let (r_plane, rest) = out.split_at_mut(plane);
    let (g_plane, b_plane) = rest.split_at_mut(plane);
    let src = image.as_raw();
    let sw = lb.source.0 as usize;
    let (rw, rh) = (lb.resized.0 as usize, lb.resized.1 as usize);
    let (left, top) = (lb.left as usize, lb.top as usize);

    if lb.is_copy() {
        for y in 0..rh {
            let row = &src[y * sw * 3..(y + 1) * sw * 3];
            let start = (top + y) * iw + left;
            let r = &mut r_plane[start..start + rw];
            let g = &mut g_plane[start..start + rw];
            let b = &mut b_plane[start..start + rw];
            for (x, px) in row.chunks_exact(3).enumerate() {
                r[x] = lut[usize::from(px[0])];
                g[x] = lut[usize::from(px[1])];
                b[x] = lut[usize::from(px[2])];
            }
        }
        return Ok(());
    }

    for (y, ty) in plan.rows.iter().enumerate() {
        let row0 = &src[ty.i0 * sw * 3..(ty.i0 + 1) * sw * 3];
        let row1 = &src[ty.i1 * sw * 3..(ty.i1 + 1) * sw * 3];
        let start = (top + y) * iw + left;
        let r = &mut r_plane[start..start + rw];
        let g = &mut g_plane[start..start + rw];
        let b = &mut b_plane[start..start + rw];
        for (x, tx) in plan.columns.iter().enumerate() {
            let (a, c) = (tx.i0 * 3, tx.i1 * 3);
            let mut px = [0u8; 3];
            for (ch, slot) in px.iter_mut().enumerate() {
                let p00 = f32::from(row0[a + ch]);
                let p01 = f32::from(row0[c + ch]);
                let p10 = f32::from(row1[a + ch]);
                let p11 = f32::from(row1[c + ch]);
                let upper = p00 + (p01 - p00) * tx.w;
                let lower = p10 + (p11 - p10) * tx.w;
                let v = upper + (lower - upper) * ty.w;
                *slot = (v + 0.5).clamp(0.0, 255.0) as u8;
            }
            r[x] = lut[usize::from(px[0])];
            g[x] = lut[usize::from(px[1])];
            b[x] = lut[usize::from(px[2])];
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    #[test]
    fn geometry_follows_ultralytics() {
        // Our frames into the default input: no resize, 6 rows above and below.
        let lb = Letterbox::new((320, 180), (320, 192));
        assert_eq!(lb.resized, (320, 180));
        assert_eq!((lb.left, lb.top), (0, 6));
        assert!(lb.is_copy());
        // 640×640: scaled up by 2, 140 rows above and below.
        let lb = Letterbox::new((320, 180), (640, 640));
        assert_eq!(lb.resized, (640, 360));
        assert_eq!((lb.left, lb.top), (0, 140));
        // 1280×720 into 640×640: scaled down by 2.
        let lb = Letterbox::new((1280, 720), (640, 640));
        assert_eq!(lb.resized, (640, 360));
        assert_eq!(lb.top, 140);
        // Portrait: padding left and right; an odd total puts the extra column on the right.
        let lb = Letterbox::new((90, 160), (320, 192));
        assert_eq!(lb.resized, (108, 192));
        assert_eq!((lb.left, lb.top), (106, 0));
        let lb = Letterbox::new((100, 100), (321, 100));
        assert_eq!((lb.resized, lb.left), ((100, 100), 110)); // 221 / 2 = 110.5 → 110 | 111
        // Python's round halves to even: 1 × 2.5 = 2.5 → 2 rows (not 3).
        let lb = Letterbox::new((2, 1), (5, 5));
        assert_eq!(lb.resized, (5, 2));
        assert_eq!(lb.top, 1); // 3 / 2 = 1.5: round(1.4) = 1 above, round(1.6) = 2 below
    }

    #[test]
    fn inverse_undoes_forward_and_clamps() {
        for (src, input) in [
            ((320, 180), (320, 192)),
            ((160, 90), (320, 192)),
            ((1280, 720), (640, 640)),
            ((90, 160), (320, 192)),
            ((333, 211), (256, 320)),
        ] {
            let lb = Letterbox::new(src, input);
            let b = [10.0, 20.0, 50.5, 70.25];
            let back = lb.to_source(lb.to_input(b));
            for (x, y) in back.iter().zip(b) {
                assert!(
                    (x - y).abs() < 1e-3,
                    "{src:?} → {input:?}: {back:?} vs {b:?}"
                );
            }
        }
        let lb = Letterbox::new((320, 180), (320, 192));
        assert_eq!(
            lb.to_source([-5.0, 0.0, 400.0, 200.0]),
            [0.0, 0.0, 320.0, 180.0]
        );
        assert_eq!(
            lb.to_source([10.0, 16.0, 20.0, 26.0]),
            [10.0, 10.0, 20.0, 20.0]
        );
    }

    fn filled(image: &RgbImage, input: (u32, u32)) -> Vec<f32> {
        let plan = ResizePlan::new(Letterbox::new(image.dimensions(), input));
        let mut out = vec![f32::NAN; 3 * (input.0 * input.1) as usize];
        fill_input(image, &plan, &unit_lut(), &mut out).expect("fills");
        out
    }

    #[test]
    fn copy_pads_with_grey_and_keeps_pixels() {
        let mut image = RgbImage::from_pixel(4, 2, Rgb([10, 20, 30]));
        image.put_pixel(3, 1, Rgb([255, 0, 128]));
        let out = filled(&image, (4, 4)); // 1 row above, 1 below
        let plane = 16;
        let pad = 114.0 / 255.0;
        for x in 0..4 {
            assert_eq!(out[x], pad);
            assert_eq!(out[12 + x], pad);
            assert_eq!(out[2 * plane + 12 + x], pad);
        }
        assert_eq!(out[4], 10.0 / 255.0);
        assert_eq!(out[plane + 4], 20.0 / 255.0);
        assert_eq!(out[2 * plane + 4], 30.0 / 255.0);
        assert_eq!(out[8 + 3], 1.0);
        assert_eq!(out[plane + 8 + 3], 0.0);
        assert_eq!(out[2 * plane + 8 + 3], 128.0 / 255.0);
        assert!(out.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn resize_is_bilinear_with_half_pixel_centres() {
        // 2×1 → 4×2 (r = 2): OpenCV gives 0, 64, 191, 255 per row for [0, 255]
        // (taps at −0.25 → clamped, 0.25, 0.75, 1.25 → clamped).
        let mut image = RgbImage::new(2, 1);
        image.put_pixel(1, 0, Rgb([255, 255, 255]));
        let out = filled(&image, (4, 2));
        let got: Vec<u8> = out[..8].iter().map(|v| (v * 255.0).round() as u8).collect();
        assert_eq!(got, [0, 64, 191, 255, 0, 64, 191, 255]);
        // A constant image stays constant at any scale, the padding grey around it.
        let image = RgbImage::from_pixel(7, 3, Rgb([200, 100, 50]));
        let out = filled(&image, (16, 16));
        let lb = Letterbox::new((7, 3), (16, 16));
        let plane = 256;
        for y in 0..16usize {
            for x in 0..16usize {
                let inside = (lb.top as usize..(lb.top + lb.resized.1) as usize).contains(&y)
                    && (lb.left as usize..(lb.left + lb.resized.0) as usize).contains(&x);
                let want = if inside {
                    [200.0, 100.0, 50.0]
                } else {
                    [114.0; 3]
                };
                for (c, w) in want.iter().enumerate() {
                    assert_eq!(
                        out[c * plane + y * 16 + x],
                        w / 255.0,
                        "({x}, {y}) channel {c}"
                    );
                }
            }
        }
    }

    #[test]
    fn size_mismatches_are_errors() {
        let image = RgbImage::new(4, 2);
        let plan = ResizePlan::new(Letterbox::new((4, 2), (4, 4)));
        let mut short = vec![0.0; 10];
        assert!(fill_input(&image, &plan, &unit_lut(), &mut short).is_err());
        let other = RgbImage::new(5, 2);
        let mut out = vec![0.0; 48];
        assert!(fill_input(&other, &plan, &unit_lut(), &mut out).is_err());
    }
}
