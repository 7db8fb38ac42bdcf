//! Text on a tiny-skia pixmap: DejaVu Sans rasterised by `ab_glyph`.
//!
//! Why so: tiny-skia draws paths but no text. `ab_glyph` (a kept crate: TrueType outlines to
//! coverage, with kerning) rasterises the glyphs, and the font is DejaVu Sans as the `dejavu`
//! crate bundles it (Bitstream Vera licence, free to embed), so the export draws the same
//! letters on every machine and never depends on a system font being installed. Only the
//! coverage blend into the pixmap is written here: a few lines over the crate's per-pixel
//! callback.

use ab_glyph::{Font as _, FontRef, PxScale, ScaleFont as _, point};
use tiny_skia::Pixmap;

/// The two weights the export writes in.
#[derive(Debug)]
pub struct Fonts {
    pub regular: FontRef<'static>,
    pub bold: FontRef<'static>,
}

impl Fonts {
    /// The bundled DejaVu Sans (regular and bold). Fails only if the bundled files were not
    /// fonts, which the tests would show at once.
    pub fn load() -> Result<Self, ab_glyph::InvalidFont> {
        Ok(Self {
            regular: FontRef::try_from_slice(dejavu::sans::regular())?,
            bold: FontRef::try_from_slice(dejavu::sans::bold())?,
        })
    }
}

/// How wide `text` is at `px` pixels.
pub fn width(font: &FontRef<'_>, px: f32, text: &str) -> f32 {
    let scaled = font.as_scaled(PxScale::from(px));
    let mut caret = 0.0;
    let mut last = None;
    for ch in text.chars() {
        let id = scaled.glyph_id(ch);
        if let Some(prev) = last {
            caret += scaled.kern(prev, id);
        }
        caret += scaled.h_advance(id);
        last = Some(id);
    }
    caret
}

/// Draws `text` with its baseline at `(x, baseline)` in `rgb`, blending each glyph's coverage
/// into the (opaque) pixmap.
pub fn draw(
    pixmap: &mut Pixmap,
    font: &FontRef<'_>,
    px: f32,
    x: f32,
    baseline: f32,
    rgb: [u8; 3],
    text: &str,
) {
    let scaled = font.as_scaled(PxScale::from(px));
    let (w, h) = (pixmap.width() as i32, pixmap.height() as i32);
    let data = pixmap.data_mut();
    let mut caret = x;
    let mut last = None;
    for ch in text.chars() {
        let id = scaled.glyph_id(ch);
        if let Some(prev) = last {
            caret += scaled.kern(prev, id);
        }
        let glyph = id.with_scale_and_position(px, point(caret, baseline));
        caret += scaled.h_advance(id);
        last = Some(id);
        let Some(outlined) = font.outline_glyph(glyph) else {
            continue;
        };
        let bounds = outlined.px_bounds();
        outlined.draw(|gx, gy, coverage| {
            let (px, py) = (
                bounds.min.x as i32 + gx as i32,
                bounds.min.y as i32 + gy as i32,
            );
            if px < 0 || py < 0 || px >= w || py >= h {
                return;
            }
            let a = coverage.clamp(0.0, 1.0);
            let at = ((py * w + px) * 4) as usize;
            for (c, &target) in rgb.iter().enumerate() {
                let old = f32::from(data[at + c]);
                data[at + c] = (old + (f32::from(target) - old) * a).round() as u8;
            }
            data[at + 3] = 255;
        });
    }
}

/// Wraps `text` into lines no wider than `max` by `measure`, at word boundaries (a word wider
/// than `max` stands alone on its line).
pub fn wrap(text: &str, max: f32, measure: impl Fn(&str) -> f32) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        let trial = if line.is_empty() {
            word.to_owned()
        } else {
            format!("{line} {word}")
        };
        if measure(&trial) > max && !line.is_empty() {
            lines.push(std::mem::replace(&mut line, word.to_owned()));
        } else {
            line = trial;
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bundled_font_draws_visible_text() {
        let fonts = Fonts::load().expect("the bundled font");
        let mut pixmap = Pixmap::new(120, 30).expect("pixmap");
        pixmap.fill(tiny_skia::Color::WHITE);
        draw(
            &mut pixmap,
            &fonts.bold,
            18.0,
            4.0,
            22.0,
            [0, 0, 0],
            "Go 91 %",
        );
        let dark = pixmap.data().chunks(4).filter(|p| p[0] < 100).count();
        assert!(dark > 50, "{dark} dark pixels");
        assert!(width(&fonts.regular, 18.0, "Go 91 %") > 40.0);
    }

    #[test]
    fn long_text_wraps_at_word_boundaries() {
        let lines = wrap("aa bb cc dd", 5.0, |t| t.len() as f32);
        assert_eq!(lines, ["aa bb", "cc dd"]);
    }
}
