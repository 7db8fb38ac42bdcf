//! The two encoders of the narrated export.
//!
//! * **GIF** through the `gif` crate (a kept encoder; image-rs's own): each shot is one GIF
//!   frame with its delay (its ticks at the clip's frame rate), all indexed into one global
//!   palette of 255 colours that NeuQuant (`color_quant`, the quantiser the `gif` crate itself
//!   uses) learns from a sample of the pictures, plus one reserved transparent index. Pixels
//!   equal to the previous picture's are written transparent over the kept previous frame, so
//!   what does not change between shots (the title, the chart of a window that lasts, the
//!   legend, a still background) costs next to nothing: that is what holds a 10 s clip under
//!   5 MB. One palette (not one per picture) is what keeps those kept pixels right: with a
//!   palette per picture, NeuQuant's guess at the transparent colour could swallow a real
//!   colour, and kept pixels carried another picture's rounding (stripes in the bars).
//! * **MP4** through Debian's ffmpeg (`ffmpeg` on PATH, libx264): raw RGBA pictures on its
//!   standard input at the clip's frame rate, a held shot repeated for its ticks (constant
//!   frame rate), encoded H.264 yuv420p with `+faststart` (the index up front, so a browser or
//!   a slide plays it while it loads). `+faststart` rewrites the file after encoding, so ffmpeg
//!   writes to a temporary file, never a pipe.

use std::io::Write as _;
use std::process::{Command, Stdio};

use tiny_skia::Pixmap;

use super::{Layout, NarrateError, Shot};

/// NeuQuant's sampling factor (1 best … 30 fastest): 10 is the crate's default balance.
const GIF_QUANTISER_SPEED: i32 = 10;
/// x264's constant rate factor: 28 keeps a 10 s narration of the benchmark under 1 MB and
/// the captions sharp.
const X264_CRF: &str = "28";

/// The delay of a shot in a GIF, hundredths of a second.
fn delay_cs(ticks: u32, fps: f64) -> u16 {
    (f64::from(ticks) * 100.0 / fps)
        .round()
        .clamp(2.0, f64::from(u16::MAX)) as u16
}

/// The palette's transparent index (NeuQuant learns the other 255).
const TRANSPARENT: u8 = 255;
/// How many pictures the palette is learnt from (spread over the export).
const PALETTE_SAMPLES: usize = 8;

pub fn gif(
    layout: Layout,
    fps: f64,
    shots: &[Shot],
    paint: impl Fn(&Shot) -> Result<Pixmap, NarrateError>,
) -> Result<Vec<u8>, NarrateError> {
    let (w, h) = (
        u16::try_from(layout.width).map_err(|_| NarrateError::Gif("too wide".into()))?,
        u16::try_from(layout.height).map_err(|_| NarrateError::Gif("too tall".into()))?,
    );
    if shots.is_empty() {
        return Err(NarrateError::Gif("nothing to encode".into()));
    }
    // The palette, from pictures spread over the export (the playing part and the steps).
    let stride = shots.len().div_ceil(PALETTE_SAMPLES).max(1);
    let mut sample = Vec::new();
    for shot in shots.iter().step_by(stride).chain(shots.last()) {
        sample.extend_from_slice(paint(shot)?.data());
    }
    let quantiser = color_quant::NeuQuant::new(GIF_QUANTISER_SPEED, 255, &sample);
    drop(sample);
    let mut palette = quantiser.color_map_rgb();
    palette.resize(256 * 3, 0);
    let fail = |e: gif::EncodingError| NarrateError::Gif(e.to_string());
    let mut out = Vec::new();
    {
        let mut encoder = gif::Encoder::new(&mut out, w, h, &palette).map_err(fail)?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(fail)?;
        let mut previous: Option<Pixmap> = None;
        for shot in shots {
            let picture = paint(shot)?;
            let indices: Vec<u8> = match &previous {
                Some(prev) => picture
                    .data()
                    .chunks_exact(4)
                    .zip(prev.data().chunks_exact(4))
                    .map(|(px, old)| {
                        if px == old {
                            TRANSPARENT
                        } else {
                            quantiser.index_of(px) as u8
                        }
                    })
                    .collect(),
                None => picture
                    .data()
                    .chunks_exact(4)
                    .map(|px| quantiser.index_of(px) as u8)
                    .collect(),
            };
            let frame = gif::Frame {
                width: w,
                height: h,
                buffer: std::borrow::Cow::Owned(indices),
                transparent: Some(TRANSPARENT),
                delay: delay_cs(shot.ticks, fps),
                dispose: gif::DisposalMethod::Keep,
                ..gif::Frame::default()
            };
            encoder.write_frame(&frame).map_err(fail)?;
            previous = Some(picture);
        }
    }
    Ok(out)
}

pub fn mp4(
    layout: Layout,
    fps: f64,
    shots: &[Shot],
    paint: impl Fn(&Shot) -> Result<Pixmap, NarrateError>,
) -> Result<Vec<u8>, NarrateError> {
    let dir = tempfile::Builder::new()
        .prefix("causeway-export-")
        .tempdir()
        .map_err(|e| NarrateError::Ffmpeg(format!("cannot make a temporary folder: {e}")))?;
    let out = dir.path().join("narration.mp4");
    let size = format!("{}x{}", layout.width, layout.height);
    let rate = format!("{fps}");
    let mut child = Command::new("ffmpeg")
        .args(["-hide_banner", "-loglevel", "error", "-y"])
        .args([
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgba",
            "-s",
            &size,
            "-framerate",
            &rate,
        ])
        .args(["-i", "pipe:0"])
        .args(["-c:v", "libx264", "-preset", "medium", "-crf", X264_CRF])
        .args(["-pix_fmt", "yuv420p", "-movflags", "+faststart", "-an"])
        .arg(&out)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => NarrateError::FfmpegMissing,
            _ => NarrateError::Ffmpeg(format!("cannot start ffmpeg: {e}")),
        })?;
    let mut stdin = child
        .stdin
        .take()
        .ok_or_else(|| NarrateError::Ffmpeg("no standard input".into()))?;
    // Pictures are painted here and written as they are made; ffmpeg's error output is small
    // (`-loglevel error`), so it cannot fill its pipe while this writes.
    let mut written = Ok(());
    for shot in shots {
        let picture = match paint(shot) {
            Ok(p) => p,
            Err(e) => {
                written = Err(e);
                break;
            }
        };
        let mut broken = false;
        for _ in 0..shot.ticks.max(1) {
            if let Err(e) = stdin.write_all(picture.data()) {
                written = Err(NarrateError::Ffmpeg(format!("ffmpeg stopped reading: {e}")));
                broken = true;
                break;
            }
        }
        if broken {
            break;
        }
    }
    drop(stdin);
    let finished = child
        .wait_with_output()
        .map_err(|e| NarrateError::Ffmpeg(format!("cannot wait for ffmpeg: {e}")))?;
    if !finished.status.success() {
        return Err(NarrateError::Ffmpeg(format!(
            "{} — {}",
            finished.status,
            String::from_utf8_lossy(&finished.stderr).trim()
        )));
    }
    written?;
    std::fs::read(&out).map_err(|e| NarrateError::Ffmpeg(format!("cannot read its output: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shot_is_held_for_its_ticks_at_the_clips_rate() {
        assert_eq!(delay_cs(1, 3.0), 33);
        assert_eq!(delay_cs(6, 3.0), 200);
        assert_eq!(delay_cs(1, 1000.0), 2);
    }
}
