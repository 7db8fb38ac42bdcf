//! Paints one shot of the narration with tiny-skia (the simulator's renderer too): the title
//! bar, the frame with its boxes, the risk chart of the shot's window and the caption band.
//!
//! Why so: the picture must match the presenter's (the same boxes, tags, colours, bars and
//! words) without a browser, on the server, so it is drawn from the same `ClipDetail` with the
//! same `causeway_core::narration` rules; sizes are in output pixels of the fixed
//! [`super::Layout`]. Frames are decoded and scaled once per export, not once per shot.

use causeway_core::TrackId;
use causeway_core::api::{ClipDetail, WindowScores};
use causeway_core::narration::{self, FramedBox};
use tiny_skia::{
    Color, Paint, PathBuilder, Pixmap, PixmapPaint, Rect, Stroke, StrokeDash, Transform,
};

use super::text::{self, Fonts};
use super::{CHART_WIDTH, FRAME_WIDTH, Layout, NarrateError, Shot, Source, TITLE_HEIGHT};

/// Caption text size and line height, px.
const TEXT_PX: f32 = 15.0;
const LINE: f32 = 20.0;
/// The caption band's margins, px.
const PAD: f32 = 12.0;

const INK: [u8; 3] = [0x11, 0x11, 0x11];
const MUTED: [u8; 3] = [0x55, 0x55, 0x55];
const WHITE: [u8; 3] = [0xff, 0xff, 0xff];
/// The truth line's dark red (the presenter's `.truth`).
const TRUTH_INK: [u8; 3] = [0x9b, 0x11, 0x11];
const TITLE_BG: [u8; 3] = [0x22, 0x22, 0x22];
const CHART_BG: [u8; 3] = [0xfa, 0xfa, 0xfa];

fn rgb_of(hex: &str) -> [u8; 3] {
    narration::hex_rgb(hex).unwrap_or([0x77, 0x77, 0x77])
}

fn paint(rgb: [u8; 3]) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(rgb[0], rgb[1], rgb[2], 255);
    p.anti_alias = true;
    p
}

fn fill_rect(pm: &mut Pixmap, x: f32, y: f32, w: f32, h: f32, rgb: [u8; 3]) {
    if let Some(r) = Rect::from_xywh(x, y, w.max(0.5), h.max(0.5)) {
        pm.fill_rect(r, &paint(rgb), Transform::identity(), None);
    }
}

fn stroke_rect(pm: &mut Pixmap, r: [f32; 4], width: f32, rgb: [u8; 3], dash: Option<[f32; 2]>) {
    let Some(rect) = Rect::from_ltrb(r[0], r[1], r[2].max(r[0] + 1.0), r[3].max(r[1] + 1.0)) else {
        return;
    };
    let path = PathBuilder::from_rect(rect);
    let stroke = Stroke {
        width,
        dash: dash.and_then(|[on, off]| StrokeDash::new(vec![on, off], 0.0)),
        ..Stroke::default()
    };
    pm.stroke_path(&path, &paint(rgb), &stroke, Transform::identity(), None);
}

fn line(
    pm: &mut Pixmap,
    a: (f32, f32),
    b: (f32, f32),
    width: f32,
    rgb: [u8; 3],
    dash: Option<[f32; 2]>,
) {
    let mut pb = PathBuilder::new();
    pb.move_to(a.0, a.1);
    pb.line_to(b.0, b.1);
    let Some(path) = pb.finish() else {
        return;
    };
    let stroke = Stroke {
        width,
        dash: dash.and_then(|[on, off]| StrokeDash::new(vec![on, off], 0.0)),
        ..Stroke::default()
    };
    pm.stroke_path(&path, &paint(rgb), &stroke, Transform::identity(), None);
}

/// Paints the shots of one export.
pub(super) struct Painter<'a> {
    d: &'a ClipDetail,
    fonts: &'a Fonts,
    model_line: String,
    /// Every frame of the clip, decoded and scaled to the frame area.
    frames: Vec<Pixmap>,
    layout: Layout,
    headline: Vec<String>,
    threshold: f32,
}

impl std::fmt::Debug for Painter<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Painter")
            .field("clip", &self.d.clip)
            .field("layout", &self.layout)
            .finish_non_exhaustive()
    }
}

impl<'a> Painter<'a> {
    pub(super) fn new(
        d: &'a ClipDetail,
        source: &Source,
        fonts: &'a Fonts,
        shots: &[Shot],
    ) -> Result<Self, NarrateError> {
        let (iw, ih) = (d.image_width.max(1), d.image_height.max(1));
        // Even, for yuv420p.
        let frame_height =
            ((FRAME_WIDTH as f64 * ih as f64 / iw as f64 / 2.0).round() as u32 * 2).max(2);
        let text_width = (FRAME_WIDTH + CHART_WIDTH) as f32 - 2.0 * PAD;
        let measure = |t: &str| text::width(&fonts.regular, TEXT_PX, t);
        let measure_bold = |t: &str| text::width(&fonts.bold, TEXT_PX, t);
        let truth = narration::truth_of(d);
        let headline = text::wrap(
            &narration::truth_headline(d, &truth),
            text_width,
            measure_bold,
        );
        let caption_lines = shots
            .iter()
            .map(|s| text::wrap(&s.caption, text_width, measure).len())
            .max()
            .unwrap_or(1);
        // Headline, caption, a gap and the legend line.
        let band = PAD * 2.0 + (headline.len() + caption_lines) as f32 * LINE + 6.0 + LINE;
        let band_height = band.ceil() as u32;
        let height = (TITLE_HEIGHT + frame_height + band_height).div_ceil(2) * 2;
        let layout = Layout {
            width: FRAME_WIDTH + CHART_WIDTH,
            height,
            frame_height,
            band_height: height - TITLE_HEIGHT - frame_height,
        };
        let mut frames = Vec::with_capacity(source.frames.len());
        for (i, path) in source.frames.iter().enumerate() {
            let fail = |reason: String| NarrateError::Frame {
                frame: i as u32,
                path: path.display().to_string(),
                reason,
            };
            let img = image::open(path)
                .map_err(|e| fail(e.to_string()))?
                .to_rgba8();
            let (w, h) = img.dimensions();
            let size =
                tiny_skia::IntSize::from_wh(w, h).ok_or_else(|| fail("empty image".into()))?;
            // An opaque image: its RGBA is already premultiplied.
            let src = Pixmap::from_vec(img.into_raw(), size)
                .ok_or_else(|| fail("cannot make a canvas of it".into()))?;
            let mut scaled = Pixmap::new(FRAME_WIDTH, frame_height)
                .ok_or_else(|| fail("cannot make the frame canvas".into()))?;
            // A whole-number enlargement (the benchmark's 320 px frames, twice) repeats pixels:
            // as sharp as the source, and blocks of equal pixels are what a GIF's LZW packs
            // best. Any other scale is filtered.
            let quality = if FRAME_WIDTH.is_multiple_of(w) && frame_height == h * (FRAME_WIDTH / w)
            {
                tiny_skia::FilterQuality::Nearest
            } else {
                tiny_skia::FilterQuality::Bilinear
            };
            let transform = Transform::from_scale(
                FRAME_WIDTH as f32 / w as f32,
                frame_height as f32 / h as f32,
            );
            scaled.draw_pixmap(
                0,
                0,
                src.as_ref(),
                &PixmapPaint {
                    quality,
                    ..PixmapPaint::default()
                },
                transform,
                None,
            );
            frames.push(scaled);
        }
        if frames.len() != d.frames.len() {
            return Err(NarrateError::NoFrames(d.clip.to_string()));
        }
        Ok(Self {
            d,
            fonts,
            model_line: source.model_line.clone(),
            frames,
            layout,
            headline,
            threshold: d.results.as_ref().map_or(0.5, |r| r.threshold),
        })
    }

    pub(super) fn layout(&self) -> Layout {
        self.layout
    }

    fn window(&self, shot: &Shot) -> Option<&WindowScores> {
        self.d.results.as_ref()?.windows.get(shot.window)
    }

    /// The whole picture of one shot.
    pub(super) fn paint(&self, shot: &Shot) -> Result<Pixmap, NarrateError> {
        let l = self.layout;
        let mut pm = Pixmap::new(l.width, l.height)
            .ok_or_else(|| NarrateError::Canvas("cannot make the picture".into()))?;
        pm.fill(Color::WHITE);
        self.title(&mut pm, shot);
        if let Some(frame) = self.frames.get(shot.frame as usize) {
            pm.draw_pixmap(
                0,
                TITLE_HEIGHT as i32,
                frame.as_ref(),
                &PixmapPaint::default(),
                Transform::identity(),
                None,
            );
        }
        let w = self.window(shot);
        let predicted = w.and_then(|w| w.abstaining_risk_object);
        let boxes = narration::boxes_at(self.d, shot.frame, predicted, shot.removed);
        self.boxes(&mut pm, &boxes);
        if let Some(w) = w {
            self.chart(&mut pm, w, shot.removed);
        }
        self.band(&mut pm, shot);
        Ok(pm)
    }

    fn title(&self, pm: &mut Pixmap, shot: &Shot) {
        let width = self.layout.width as f32;
        fill_rect(pm, 0.0, 0.0, width, TITLE_HEIGHT as f32, TITLE_BG);
        let scenario = serde_json::to_value(self.d.scenario)
            .ok()
            .and_then(|v| v.as_str().map(|s| s.replace('_', " ")))
            .unwrap_or_default();
        let left = format!(
            "{} · {scenario} · frame {} / {}",
            self.d.clip,
            shot.frame + 1,
            self.d.frames.len()
        );
        text::draw(pm, &self.fonts.bold, 14.0, 10.0, 20.0, WHITE, &left);
        let right = match shot.step {
            Some((k, n)) => format!("judged · step {k} / {n} · {}", self.model_line),
            None => format!("playing · {}", self.model_line),
        };
        // The model line names the model, its supervision and the operator, all of which must
        // stay readable: a smaller size when it would run into the clip's name.
        let lw = text::width(&self.fonts.bold, 14.0, &left);
        let size = if lw + text::width(&self.fonts.regular, 13.0, &right) + 30.0 > width {
            11.0
        } else {
            13.0
        };
        let rw = text::width(&self.fonts.regular, size, &right);
        text::draw(
            pm,
            &self.fonts.regular,
            size,
            width - rw - 10.0,
            20.0,
            [0xdd, 0xdd, 0xdd],
            &right,
        );
    }

    /// The presenter's boxes, in output pixels: each track in its colour with its number; the
    /// ground truth red and solid with "GT"; the model's answer green and dashed with "pred";
    /// a removed object crossed out in white.
    fn boxes(&self, pm: &mut Pixmap, boxes: &[FramedBox]) {
        let s = FRAME_WIDTH as f32 / self.d.image_width.max(1) as f32;
        let sy = self.layout.frame_height as f32 / self.d.image_height.max(1) as f32;
        let (fw, fh) = (FRAME_WIDTH as f32, self.layout.frame_height as f32);
        let top = TITLE_HEIGHT as f32;
        let (tw, th) = (36.0f32, 17.0f32);
        for b in boxes {
            let [x1, y1, x2, y2] = [
                b.bbox[0] * s,
                b.bbox[1] * sy + top,
                b.bbox[2] * s,
                b.bbox[3] * sy + top,
            ];
            if let Some(position) = b.colour_position {
                let colour = narration::track_rgb(position);
                stroke_rect(pm, [x1, y1, x2, y2], 2.0, colour, None);
                let tag_w = 6.0 + 7.5 * b.tag.chars().count() as f32;
                fill_rect(pm, x1, y2 - 14.0, tag_w, 14.0, colour);
                text::draw(
                    pm,
                    &self.fonts.bold,
                    11.0,
                    x1 + 3.0,
                    y2 - 3.0,
                    [0, 0, 0],
                    &b.tag,
                );
            }
            if b.removed {
                line(pm, (x1, y1), (x2, y2), 2.5, WHITE, None);
                line(pm, (x2, y1), (x1, y2), 2.5, WHITE, None);
            }
            if b.gt {
                let red = rgb_of(narration::GT_RED);
                stroke_rect(pm, [x1 - 3.0, y1 - 3.0, x2 + 3.0, y2 + 3.0], 3.0, red, None);
                let label = if b.own_gt() {
                    b.tag.replace("gt ", "GT ")
                } else {
                    "GT".to_owned()
                };
                let w = tw.max(8.0 + 8.0 * label.chars().count() as f32);
                let tx = x1.max(0.0).min(fw - w);
                let ty = (y1 - th - 3.0).max(top);
                fill_rect(pm, tx, ty, w, th, red);
                text::draw(
                    pm,
                    &self.fonts.bold,
                    12.0,
                    tx + 4.0,
                    ty + 13.0,
                    WHITE,
                    &label,
                );
            }
            if b.pred {
                let green = rgb_of(narration::PRED_GREEN);
                stroke_rect(
                    pm,
                    [x1 - 6.0, y1 - 6.0, x2 + 6.0, y2 + 6.0],
                    3.0,
                    green,
                    Some([8.0, 5.0]),
                );
                let tx = (x2 - tw).max(0.0).min(fw - tw);
                let ty = if y2 + 8.0 + th <= top + fh {
                    y2 + 8.0
                } else {
                    (y1 - th - 8.0).max(top)
                };
                fill_rect(pm, tx, ty, tw, th, green);
                text::draw(
                    pm,
                    &self.fonts.bold,
                    12.0,
                    tx + 3.0,
                    ty + 13.0,
                    WHITE,
                    "pred",
                );
            }
        }
    }

    /// The risk chart (the paper's Fig. 5) of one window: a bar per scored object in its
    /// colour, the Go line (P(go) with no removal) solid black, the threshold dashed.
    fn chart(&self, pm: &mut Pixmap, w: &WindowScores, removed: Option<TrackId>) {
        let (x0, y0) = (FRAME_WIDTH as f32, TITLE_HEIGHT as f32);
        let (cw, ch) = (CHART_WIDTH as f32, self.layout.frame_height as f32);
        fill_rect(pm, x0, y0, cw, ch, CHART_BG);
        let (left, right, top, bottom) = (x0 + 36.0, x0 + cw - 30.0, y0 + 62.0, y0 + ch - 34.0);
        let y = |p: f32| bottom - p.clamp(0.0, 1.0) * (bottom - top);
        let bold = &self.fonts.bold;
        let regular = &self.fonts.regular;
        text::draw(
            pm,
            bold,
            14.0,
            x0 + 10.0,
            y0 + 20.0,
            INK,
            "P(go | object removed)",
        );
        let start = w.window.end_frame + 1 - w.window.len.min(w.window.end_frame + 1);
        text::draw(
            pm,
            regular,
            12.0,
            x0 + 10.0,
            y0 + 37.0,
            MUTED,
            &format!("window: frames {}–{}", start + 1, w.window.end_frame + 1),
        );
        text::draw(
            pm,
            regular,
            12.0,
            x0 + 10.0,
            y0 + 52.0,
            MUTED,
            &format!(
                "black: Go (no removal) {} · dashed: threshold {}",
                narration::percent(f64::from(w.factual_p_go)),
                self.threshold
            ),
        );
        line(
            pm,
            (left, top),
            (left, bottom),
            1.0,
            [0x44, 0x44, 0x44],
            None,
        );
        line(
            pm,
            (left, bottom),
            (right, bottom),
            1.0,
            [0x44, 0x44, 0x44],
            None,
        );
        for t in [0.0f32, 0.25, 0.5, 0.75, 1.0] {
            text::draw(
                pm,
                regular,
                11.0,
                x0 + 6.0,
                y(t) + 4.0,
                MUTED,
                &format!("{t}"),
            );
        }
        let n = w.scores.len().max(1) as f32;
        let slot = (right - left) / n;
        let bw = (slot * 0.7).min(44.0);
        let ids: Vec<TrackId> = self.d.tracks.iter().map(|t| t.id).collect();
        for (i, sc) in w.scores.iter().enumerate() {
            let x = left + i as f32 * slot + (slot - bw) / 2.0;
            let p = if sc.p_go_removed.is_finite() {
                sc.p_go_removed
            } else {
                0.0
            };
            let colour = ids
                .iter()
                .position(|&t| t == sc.track)
                .map_or([0x77, 0x77, 0x77], narration::track_rgb);
            fill_rect(pm, x, y(p), bw, bottom - y(p), colour);
            if removed == Some(sc.track) {
                stroke_rect(pm, [x, y(p), x + bw, bottom], 3.0, [0, 0, 0], None);
            }
            text::draw(pm, regular, 11.0, x, y(p) - 4.0, INK, &format!("{p:.2}"));
            let label = sc.track.to_string();
            let lw = text::width(regular, 11.0, &label);
            text::draw(
                pm,
                regular,
                11.0,
                x + (bw - lw) / 2.0,
                bottom + 14.0,
                INK,
                &label,
            );
        }
        if w.scores.is_empty() {
            text::draw(
                pm,
                regular,
                12.0,
                left + 8.0,
                y(0.5) - 8.0,
                MUTED,
                "no object scored in this window",
            );
        }
        line(
            pm,
            (left, y(self.threshold)),
            (right, y(self.threshold)),
            1.0,
            [0x55, 0x55, 0x55],
            Some([6.0, 4.0]),
        );
        line(
            pm,
            (left, y(w.factual_p_go)),
            (right, y(w.factual_p_go)),
            3.0,
            [0, 0, 0],
            None,
        );
        text::draw(
            pm,
            bold,
            11.0,
            right + 4.0,
            y(w.factual_p_go) + 4.0,
            INK,
            "Go",
        );
        text::draw(
            pm,
            regular,
            11.0,
            left,
            bottom + 28.0,
            MUTED,
            "object (track number)",
        );
    }

    /// The truth line, the shot's caption and the legend.
    fn band(&self, pm: &mut Pixmap, shot: &Shot) {
        let width = self.layout.width as f32;
        let top = (TITLE_HEIGHT + self.layout.frame_height) as f32;
        let mut y = top + PAD + TEXT_PX;
        for l in &self.headline {
            text::draw(pm, &self.fonts.bold, TEXT_PX, PAD, y, TRUTH_INK, l);
            y += LINE;
        }
        let measure = |t: &str| text::width(&self.fonts.regular, TEXT_PX, t);
        for l in text::wrap(&shot.caption, width - 2.0 * PAD, measure) {
            text::draw(pm, &self.fonts.regular, TEXT_PX, PAD, y, INK, &l);
            y += LINE;
        }
        // The legend sits at the band's foot, whatever this caption's length.
        let ly = self.layout.height as f32 - PAD;
        let red = rgb_of(narration::GT_RED);
        let green = rgb_of(narration::PRED_GREEN);
        stroke_rect(pm, [PAD, ly - 11.0, PAD + 22.0, ly + 1.0], 3.0, red, None);
        let mut x = PAD + 30.0;
        let gt = "GT: the ground truth's risk object";
        text::draw(pm, &self.fonts.regular, 13.0, x, ly, MUTED, gt);
        x += text::width(&self.fonts.regular, 13.0, gt) + 24.0;
        stroke_rect(
            pm,
            [x, ly - 11.0, x + 22.0, ly + 1.0],
            3.0,
            green,
            Some([6.0, 4.0]),
        );
        x += 30.0;
        text::draw(
            pm,
            &self.fonts.regular,
            13.0,
            x,
            ly,
            MUTED,
            "pred: the object the model blames (its answer, not a fact)",
        );
    }
}
