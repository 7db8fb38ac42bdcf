//! The narrated export of a clip (issue 26, item 1): its real frames with the boxes (ground
//! truth and the model's answer), the risk bars and the Go line of each frame's window and the
//! presenter's plain-words caption, as an animated GIF or an H.264 MP4.
//!
//! Why it is shaped so:
//! * **It narrates what the presenter says.** The words, the order of the steps, the boxes'
//!   roles and the colours come from `causeway_core::narration`, which the explorer's
//!   presenter uses too, so a slide and the screen never disagree. The model's answer is
//!   always worded as the model's, beside the ground truth.
//! * **Two parts, one plan** ([`plan`]): first the clip plays at its own frame rate, each frame
//!   with the window that judges it (the last one ending at or before it); then the judged
//!   window (the clip's verdict frame) is held and stepped through as the presenter steps:
//!   no removal first, then each object removed, most decisive first, each held
//!   [`HOLD_SECONDS`]. A GIF has one picture per shot (the delay holds it); an MP4 is constant
//!   frame rate, so a held shot is repeated for its ticks ([`Shot::ticks`]).
//! * **A fixed layout** ([`Layout`]): the frame scaled to [`FRAME_WIDTH`] px wide, the chart
//!   [`CHART_WIDTH`] px beside it, a title bar above and a caption band below as tall as the
//!   longest caption needs, so every picture of one export has one size (even, for yuv420p).
//!   At 960 px wide the 10 s benchmark clips meet the caps (≤ 5 MB GIF, ≤ 1 MB MP4;
//!   `docs/export.md` has the measured sizes).
//! * **Pure and blocking**: it reads the frames from disk and encodes on the calling thread;
//!   the service runs it under `spawn_blocking` and caches the bytes.

use std::path::PathBuf;

use causeway_core::TrackId;
use causeway_core::api::{ClipDetail, WindowScores};
use causeway_core::decision::window_for_frame;
use causeway_core::narration::{self, Truth};

mod draw;
pub mod encode;
pub mod text;

/// The frame's width in the export, px (a 320 px benchmark frame is drawn at twice its size).
pub const FRAME_WIDTH: u32 = 640;
/// The risk chart's width beside the frame, px.
pub const CHART_WIDTH: u32 = 320;
/// The title bar's height, px.
pub const TITLE_HEIGHT: u32 = 30;
/// How long each step of the judged window is held, seconds.
pub const HOLD_SECONDS: f64 = 2.0;

/// What to encode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    Gif,
    Mp4,
}

impl Format {
    pub fn extension(self) -> &'static str {
        match self {
            Format::Gif => "gif",
            Format::Mp4 => "mp4",
        }
    }

    pub fn content_type(self) -> &'static str {
        match self {
            Format::Gif => "image/gif",
            Format::Mp4 => "video/mp4",
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum NarrateError {
    #[error("clip {clip} has no results for model {model}: nothing to narrate")]
    NoResults { clip: String, model: String },
    #[error("clip {0} has no scored window: nothing to narrate")]
    NoWindows(String),
    #[error("clip {0} has no frames")]
    NoFrames(String),
    #[error("cannot read frame {frame} ({path}): {reason}")]
    Frame {
        frame: u32,
        path: String,
        reason: String,
    },
    #[error(
        "MP4 export needs Debian's ffmpeg on PATH (apt-get install ffmpeg; scripts/setup dev installs it); the GIF export works without it"
    )]
    FfmpegMissing,
    #[error("ffmpeg failed: {0}")]
    Ffmpeg(String),
    #[error("GIF encoding failed: {0}")]
    Gif(String),
    #[error("the export's font or canvas failed: {0}")]
    Canvas(String),
}

/// One picture of the narration.
#[derive(Debug, Clone, PartialEq)]
pub struct Shot {
    /// The clip frame shown (0-based).
    pub frame: u32,
    /// The window whose bars are drawn, an index into the results' windows.
    pub window: usize,
    /// The object this step removes (the judged window's steps), else `None`.
    pub removed: Option<TrackId>,
    /// `Some((k, n))`: step k of n of the judged window; `None` while the clip plays.
    pub step: Option<(usize, usize)>,
    /// The caption under the picture.
    pub caption: String,
    /// How many frame ticks (1 / the clip's fps) it is shown.
    pub ticks: u32,
}

/// The clip's frame rate (the benchmark's 3 fps when the clip says nothing usable).
pub fn fps(d: &ClipDetail) -> f64 {
    if d.fps.is_finite() && d.fps > 0.0 {
        d.fps
    } else {
        3.0
    }
}

/// The ticks a step of the judged window is held.
pub fn hold_ticks(d: &ClipDetail) -> u32 {
    ((HOLD_SECONDS * fps(d)).round() as u32).max(1)
}

/// The shots of a clip's narration: every frame once, then the judged window's steps held.
pub fn plan(d: &ClipDetail) -> Result<Vec<Shot>, NarrateError> {
    let results = d.results.as_ref().ok_or_else(|| NarrateError::NoResults {
        clip: d.clip.to_string(),
        model: "selected".into(),
    })?;
    if results.windows.is_empty() {
        return Err(NarrateError::NoWindows(d.clip.to_string()));
    }
    if d.frames.is_empty() {
        return Err(NarrateError::NoFrames(d.clip.to_string()));
    }
    let truth = narration::truth_of(d);
    let index_of = |w: &WindowScores| {
        results
            .windows
            .iter()
            .position(|x| x.window == w.window)
            .unwrap_or(0)
    };
    let at = |frame: u32| {
        window_for_frame(&results.windows, |w| w.window.end_frame, frame).map_or(0, index_of)
    };
    let mut shots = Vec::new();
    for f in 0..d.frames.len() as u32 {
        let wi = at(f);
        let w = &results.windows[wi];
        shots.push(Shot {
            frame: f,
            window: wi,
            removed: None,
            step: None,
            caption: playing_caption(d, w, f, results.threshold, &truth),
            ticks: 1,
        });
    }
    let judged = results.judgement.frame.min(d.frames.len() as u32 - 1);
    let wi = at(judged);
    let w = &results.windows[wi];
    let steps = narration::steps(w);
    let n = steps.len();
    for (k, step) in steps.into_iter().enumerate() {
        shots.push(Shot {
            frame: judged,
            window: wi,
            removed: step,
            step: Some((k + 1, n)),
            caption: narration::step_caption(d, w, results.threshold, step, &truth),
            ticks: hold_ticks(d),
        });
    }
    Ok(shots)
}

/// While the clip plays: the window's factual pass and the model's answer beside the label.
/// Frames before the first window ends are shown with the first window, and say so.
fn playing_caption(
    d: &ClipDetail,
    w: &WindowScores,
    frame: u32,
    threshold: f32,
    truth: &Truth,
) -> String {
    let early = if w.window.end_frame > frame {
        format!(
            "(The model's first answer needs {} frames; shown: the window ending at frame {}.) ",
            w.window.len,
            w.window.end_frame + 1
        )
    } else {
        String::new()
    };
    format!(
        "{early}{} {}",
        narration::factual_caption(w.factual_p_go, threshold),
        narration::model_vs_label(d, w.abstaining_risk_object, truth)
    )
}

/// The size of every picture of one export.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    pub width: u32,
    pub height: u32,
    /// The frame area's height (the frame scaled to [`FRAME_WIDTH`]).
    pub frame_height: u32,
    /// The caption band's height.
    pub band_height: u32,
}

/// Where the clip's frame images are and what to call the model in the title.
#[derive(Debug, Clone)]
pub struct Source {
    /// One path per frame of the clip, in order.
    pub frames: Vec<PathBuf>,
    /// "model-name · conv-mask".
    pub model_line: String,
}

/// Renders and encodes the narration of `d` (its results must be the selected model's).
pub fn export(d: &ClipDetail, source: &Source, format: Format) -> Result<Vec<u8>, NarrateError> {
    let shots = plan(d)?;
    let fonts = text::Fonts::load().map_err(|e| NarrateError::Canvas(e.to_string()))?;
    let painter = draw::Painter::new(d, source, &fonts, &shots)?;
    let layout = painter.layout();
    let fps = fps(d);
    match format {
        Format::Gif => encode::gif(layout, fps, &shots, |shot| painter.paint(shot)),
        Format::Mp4 => encode::mp4(layout, fps, &shots, |shot| painter.paint(shot)),
    }
}

/// The first picture of an export as a PNG (for tests and a poster image).
pub fn first_picture_png(d: &ClipDetail, source: &Source) -> Result<Vec<u8>, NarrateError> {
    let shots = plan(d)?;
    let fonts = text::Fonts::load().map_err(|e| NarrateError::Canvas(e.to_string()))?;
    let painter = draw::Painter::new(d, source, &fonts, &shots)?;
    painter
        .paint(&shots[0])?
        .encode_png()
        .map_err(|e| NarrateError::Canvas(e.to_string()))
}
