//! Rendering a frame with tiny-skia by the painter's algorithm: sky gradient, then ground
//! layers (verge, sidewalks, asphalt, markings), then solid items far-to-near (buildings,
//! trees, poles, agents). A frame is first built as a [`Scene`] of projected 2D shapes; the
//! same scene feeds both the rasteriser ([`paint`]) and the occlusion grid
//! ([`crate::occlusion`]), so the visibility we record is the visibility we drew.

mod models;
mod scene;

pub use models::{BRAKE_LAMP, LAMP_RADIUS_M, TURN_SIGNAL};
pub(crate) use scene::segment_hits_rect;
pub use scene::{Owner, Scene, brake_lamps_lit, build_scene};

use tiny_skia::{
    Color, FillRule, GradientStop, LinearGradient, Paint, PathBuilder, Pixmap, Point, Shader,
    SpreadMode, Transform,
};

use crate::appearance::Rgb;

/// Per-clip lighting: global brightness and tint, a sun direction for face shading, sky
/// colours and sensor noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lighting {
    pub brightness: f32,
    pub tint: Rgb,
    /// Unit vector towards the sun, world frame.
    pub sun: [f64; 3],
    pub sky_top: Rgb,
    pub sky_horizon: Rgb,
    pub noise: f32,
    pub noise_seed: u64,
}

impl Lighting {
    /// Applies brightness and tint to a base colour.
    pub fn lit(&self, c: Rgb) -> Rgb {
        [
            c[0] * self.brightness * self.tint[0],
            c[1] * self.brightness * self.tint[1],
            c[2] * self.brightness * self.tint[2],
        ]
    }

    /// Lambert shading with a strong ambient term (urban light is mostly diffuse).
    pub fn shade(&self, c: Rgb, normal: [f64; 3]) -> Rgb {
        let ndl = (normal[0] * self.sun[0] + normal[1] * self.sun[1] + normal[2] * self.sun[2])
            .max(0.0) as f32;
        let k = 0.55 + 0.5 * ndl;
        self.lit([c[0] * k, c[1] * k, c[2] * k])
    }
}

/// A filled 2D primitive in pixel coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    Poly {
        pts: Vec<(f32, f32)>,
        colour: Rgb,
        alpha: f32,
    },
    Circle {
        c: (f32, f32),
        r: f32,
        colour: Rgb,
    },
}

fn to_color(c: Rgb, alpha: f32) -> Color {
    Color::from_rgba(
        c[0].clamp(0.0, 1.0),
        c[1].clamp(0.0, 1.0),
        c[2].clamp(0.0, 1.0),
        alpha.clamp(0.0, 1.0),
    )
    .unwrap_or(Color::BLACK)
}

fn polygon_area(pts: &[(f32, f32)]) -> f32 {
    let n = pts.len();
    (0..n)
        .map(|i| {
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum::<f32>()
        / 2.0
}

pub fn fill_shape(pixmap: &mut Pixmap, shape: &Shape) {
    let mut paint = Paint {
        anti_alias: true,
        ..Paint::default()
    };
    match shape {
        Shape::Poly { pts, colour, alpha } => {
            // Degenerate (edge-on) faces: tiny-skia refuses them, and they cover nothing.
            if pts.len() < 3 || polygon_area(pts).abs() < 0.02 {
                return;
            }
            let mut pb = PathBuilder::with_capacity(pts.len() + 1, pts.len());
            pb.move_to(pts[0].0, pts[0].1);
            for p in &pts[1..] {
                pb.line_to(p.0, p.1);
            }
            pb.close();
            if let Some(path) = pb.finish() {
                paint.set_color(to_color(*colour, *alpha));
                pixmap.fill_path(
                    &path,
                    &paint,
                    FillRule::Winding,
                    Transform::identity(),
                    None,
                );
            }
        }
        Shape::Circle { c, r, colour } => {
            if *r < 0.2 {
                return;
            }
            if let Some(path) = PathBuilder::from_circle(c.0, c.1, *r) {
                paint.set_color(to_color(*colour, 1.0));
                pixmap.fill_path(
                    &path,
                    &paint,
                    FillRule::Winding,
                    Transform::identity(),
                    None,
                );
            }
        }
    }
}

/// Rasterises a scene to tightly packed RGB8.
pub fn paint(scene: &Scene, lighting: &Lighting, frame_salt: u64) -> Vec<u8> {
    let (w, h) = (scene.width, scene.height);
    let Some(mut pixmap) = Pixmap::new(w, h) else {
        return vec![0; (w * h * 3) as usize];
    };
    let horizon = scene.horizon_v as f32;
    let sky = LinearGradient::new(
        Point::from_xy(0.0, horizon.min(h as f32) - h as f32 * 0.6),
        Point::from_xy(0.0, horizon.max(1.0)),
        vec![
            GradientStop::new(0.0, to_color(lighting.lit(lighting.sky_top), 1.0)),
            GradientStop::new(1.0, to_color(lighting.lit(lighting.sky_horizon), 1.0)),
        ],
        SpreadMode::Pad,
        Transform::identity(),
    )
    .unwrap_or(Shader::SolidColor(to_color(
        lighting.lit(lighting.sky_horizon),
        1.0,
    )));
    let sky_paint = Paint {
        shader: sky,
        ..Paint::default()
    };
    // The sky only needs to cover what the ground (drawn next) leaves open.
    let sky_h = (horizon + 2.0).clamp(1.0, h as f32);
    if let Some(rect) = tiny_skia::Rect::from_xywh(0.0, 0.0, w as f32, sky_h) {
        pixmap.fill_rect(rect, &sky_paint, Transform::identity(), None);
    }
    for shape in &scene.ground {
        fill_shape(&mut pixmap, shape);
    }
    for item in &scene.items {
        for shape in &item.shapes {
            fill_shape(&mut pixmap, shape);
        }
    }
    let mut rgb = Vec::with_capacity((w * h * 3) as usize);
    let amp = lighting.noise.round().max(0.0) as i32;
    let span = (2 * amp + 1) as u64;
    let mut state = lighting.noise_seed ^ frame_salt.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    for px in pixmap.pixels() {
        // xorshift64*: cheap integer per-pixel sensor noise, deterministic from the clip seed.
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        let r = state.wrapping_mul(0x2545_F491_4F6C_DD1D);
        let n = ((r >> 32) % span) as i32 - amp;
        for ch in [px.red(), px.green(), px.blue()] {
            rgb.push((i32::from(ch) + n).clamp(0, 255) as u8);
        }
    }
    rgb
}

/// Encodes RGB8 as JPEG at a fixed quality (the encoder is deterministic).
pub fn encode_jpeg(rgb: &[u8], width: u32, height: u32, quality: u8) -> anyhow::Result<Vec<u8>> {
    let mut out = Vec::with_capacity(rgb.len() / 8);
    let encoder = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, quality);
    image::ImageEncoder::write_image(encoder, rgb, width, height, image::ExtendedColorType::Rgb8)?;
    Ok(out)
}
