//! The ego-motion go/stop rule: does the ego move? Read from the frames alone, with no object,
//! no speed log and no simulator state — the floor the driving model's go/stop accuracy must
//! beat (a naive rule on the ego's own speed already agrees with the labels on most frames).
//!
//! Definition: each frame is made grey and shrunk to [`WORK_WIDTH`] pixels wide (sensor noise
//! and JPEG blocks average out, and it is cheap; every [`STRIDE`]-th pixel of the band is
//! compared). A camera moving forward sees the scene
//! expand about the focus of expansion (the image centre for a camera looking along its
//! path); a standing one sees the same pixels. A frame's motion is the expansion that best
//! maps the previous frame onto it in the horizon band (rows [`BAND`] of the image height,
//! the horizon and the road and kerbs just below it): the zoom `z` among [`ZOOMS`] that
//! minimises the band's mean absolute grey-level difference between the frame and the previous
//! one magnified by `z` about the centre, reported as `z − 1`. A window's motion is that of
//! its last frame (the moment the window is judged at). The rule says `go` when it is above a
//! threshold fitted on the train split only (the evaluation table fits and reports it). Its
//! `factual_p_go` is `m / (m + τ)`, above ½ exactly when `m > τ`, so the one go/stop rule of the
//! metrics (P(go) > ½) reads it. It names no object: in the table it has only go/stop accuracy.
//!
//! Why expansion and not the plain frame difference: at 3 fps a moving camera's band
//! decorrelates almost completely from one frame to the next at any speed, so the difference
//! saturates (on the default benchmark's train split it told go from stop on 55 % of windows;
//! the expansion, which grows with speed, on about 68 % of a 40-clip sample; the speed log
//! itself on 75 %). Its honest weaknesses: the labels'
//! `stop` starts when the driver brakes, at full speed, which no speed estimate sees; other
//! movers in the band add apparent motion. Hand-written: a 13-step search over one scale with
//! bilinear sampling, which no kept crate offers as such.
//!
//! Cost, and why profiles are stored: decoding and searching every frame takes about 40 ms of
//! CPU per frame, half a minute for a benchmark's train and test splits. So a clip's profile is
//! computed once and kept in the store under [`algorithm`] (`crate::db::motion`), and the
//! threshold is fitted on a bounded sample of the train split, [`fit_sample`]: at most
//! [`FIT_SAMPLE_CLIPS`] clips, those whose `sha256(FIT_SAMPLE_SEED ‖ clip id)` is smallest — a
//! fixed rule, so every evaluation of a data set fits on the same clips, independent of the
//! order they were imported in; a clip added later joins the sample only if it sorts in.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use causeway_core::{Clip, WindowRef, WindowResult};

/// The horizon band: from this share of the image height to that one.
pub const BAND: (f32, f32) = (0.28, 0.72);
/// Frames are shrunk to this width (keeping their aspect) before they are compared.
pub const WORK_WIDTH: u32 = 160;
/// Every this many pixels in x and in y of the band is compared (the search is the hot loop).
pub const STRIDE: usize = 2;
/// The candidate magnifications between consecutive frames: 1.00, 1.03, …, 1.36.
pub const ZOOMS: [f32; 13] = [
    1.00, 1.03, 1.06, 1.09, 1.12, 1.15, 1.18, 1.21, 1.24, 1.27, 1.30, 1.33, 1.36,
];

/// Bumped whenever a change to this module's code changes the numbers it computes: stored
/// profiles of another revision (or other parameters) are recomputed ([`algorithm`]).
pub const REVISION: u32 = 1;

/// The identity of the computation stored profiles were made by: the [`REVISION`] and every
/// parameter above, so changing either recomputes them rather than reusing stale numbers.
pub fn algorithm() -> String {
    let zooms: Vec<String> = ZOOMS.iter().map(|z| format!("{z:.3}")).collect();
    format!(
        "horizon-band expansion r{REVISION}; band {:.3}-{:.3}; width {WORK_WIDTH}; stride {STRIDE}; zooms {}",
        BAND.0,
        BAND.1,
        zooms.join(",")
    )
}

/// At most this many train clips are read to fit the threshold (see [`fit_sample`]). Why
/// 240: on the default benchmark's train split (488 clips) the fit on the first 120 of the
/// sample's order landed one grid step below the whole split's (0.075 against 0.105); on 180,
/// 240 and 360 it matched it. The first evaluation decodes these and the evaluated split.
pub const FIT_SAMPLE_CLIPS: usize = 240;
/// The seed of the fit sample's order.
pub const FIT_SAMPLE_SEED: &str = "causeway ego-motion fit sample 1";

/// The train clips the threshold is fitted on: all of them when there are at most
/// [`FIT_SAMPLE_CLIPS`], else the [`FIT_SAMPLE_CLIPS`] whose `sha256(FIT_SAMPLE_SEED ‖ clip
/// id)` sorts first (deterministic, spread over scenarios like a random draw), in the order
/// given.
pub fn fit_sample(train: &[Clip]) -> Vec<&Clip> {
    use sha2::{Digest, Sha256};
    if train.len() <= FIT_SAMPLE_CLIPS {
        return train.iter().collect();
    }
    let mut ranked: Vec<([u8; 32], usize)> = train
        .iter()
        .enumerate()
        .map(|(i, clip)| {
            let mut hasher = Sha256::new();
            hasher.update(FIT_SAMPLE_SEED.as_bytes());
            hasher.update(clip.id.as_str().as_bytes());
            (hasher.finalize().into(), i)
        })
        .collect();
    ranked.sort_unstable();
    let mut chosen: Vec<usize> = ranked[..FIT_SAMPLE_CLIPS].iter().map(|(_, i)| *i).collect();
    chosen.sort_unstable();
    chosen.into_iter().map(|i| &train[i]).collect()
}

/// The P(go) above which the rule's result means go (its `factual_p_go` is built so that this
/// is exactly "motion above the fitted threshold").
pub const P_GO_THRESHOLD: f32 = 0.5;

/// Per frame of the clip (in `clip.frames` order), its expansion from the previous frame
/// (see the module doc); `None` for the first. `root` is the data set's directory (frames are
/// `root/clips/<id>/<frame.image>`). An unreadable frame is an error naming its file.
pub fn motion_profile(root: &Path, clip: &Clip) -> anyhow::Result<Vec<Option<f32>>> {
    let dir = causeway_core::io::clip_dir(root, &clip.id);
    let paths: Vec<PathBuf> = clip.frames.iter().map(|f| dir.join(&f.image)).collect();
    motion_profile_of(&paths)
}

/// [`motion_profile`] of frames given by their paths, in order.
pub fn motion_profile_of(paths: &[PathBuf]) -> anyhow::Result<Vec<Option<f32>>> {
    let mut previous: Option<(&Path, image::GrayImage)> = None;
    let mut profile = Vec::with_capacity(paths.len());
    for path in paths {
        let band = work_frame(path)?;
        profile.push(match &previous {
            None => None,
            Some((previous_path, previous_band)) => {
                anyhow::ensure!(
                    previous_band.dimensions() == band.dimensions(),
                    "{}: {}×{} pixels, but the previous frame {} has {}×{}: frames of one clip must have one size",
                    path.display(),
                    band.width(),
                    band.height(),
                    previous_path.display(),
                    previous_band.width(),
                    previous_band.height()
                );
                Some(expansion(previous_band, &band))
            }
        });
        previous = Some((path, band));
    }
    Ok(profile)
}

/// One frame, grey and shrunk to [`WORK_WIDTH`].
fn work_frame(path: &Path) -> anyhow::Result<image::GrayImage> {
    let decoded = image::ImageReader::open(path)
        .with_context(|| format!("cannot open frame {}", path.display()))?
        .with_guessed_format()
        .with_context(|| format!("cannot read frame {}", path.display()))?
        .decode()
        .with_context(|| format!("cannot decode frame {}", path.display()))?;
    let grey = decoded.to_luma8();
    let (width, height) = grey.dimensions();
    anyhow::ensure!(
        width > 0 && height > 0,
        "frame {} has no pixels",
        path.display()
    );
    let work_width = WORK_WIDTH.min(width);
    let work_height =
        ((u64::from(height) * u64::from(work_width)) / u64::from(width)).max(1) as u32;
    Ok(image::imageops::thumbnail(&grey, work_width, work_height))
}

/// The magnification among [`ZOOMS`] that best maps `previous` onto `current` in the band,
/// minus 1 (ties to the smaller).
fn expansion(previous: &image::GrayImage, current: &image::GrayImage) -> f32 {
    let (width, height) = current.dimensions();
    let (cx, cy) = (width as f32 / 2.0, height as f32 / 2.0);
    let top = (BAND.0 * height as f32).floor() as u32;
    let bottom = ((BAND.1 * height as f32).ceil() as u32).clamp(top + 1, height);
    let mut best = (f32::INFINITY, ZOOMS[0]);
    for zoom in ZOOMS {
        let mut total = 0.0f32;
        for y in (top..bottom).step_by(STRIDE) {
            for x in (0..width).step_by(STRIDE) {
                let source_x = cx + (x as f32 + 0.5 - cx) / zoom - 0.5;
                let source_y = cy + (y as f32 + 0.5 - cy) / zoom - 0.5;
                let here = f32::from(current.get_pixel(x, y).0[0]);
                total += (here - bilinear(previous, source_x, source_y)).abs();
            }
        }
        if total < best.0 {
            best = (total, zoom);
        }
    }
    best.1 - 1.0
}

/// The grey level at a fractional position (clamped to the image).
fn bilinear(image: &image::GrayImage, x: f32, y: f32) -> f32 {
    let (width, height) = image.dimensions();
    let x = x.clamp(0.0, (width - 1) as f32);
    let y = y.clamp(0.0, (height - 1) as f32);
    let (x0, y0) = (x.floor() as u32, y.floor() as u32);
    let (x1, y1) = ((x0 + 1).min(width - 1), (y0 + 1).min(height - 1));
    let (fx, fy) = (x - x0 as f32, y - y0 as f32);
    let at = |x: u32, y: u32| f32::from(image.get_pixel(x, y).0[0]);
    let top = at(x0, y0) * (1.0 - fx) + at(x1, y0) * fx;
    let bottom = at(x0, y1) * (1.0 - fx) + at(x1, y1) * fx;
    top * (1.0 - fy) + bottom * fy
}

/// A window's motion: its last frame's (`None` for a window of one frame, which has no
/// previous frame inside it, or past the clip's end).
pub fn window_motion(profile: &[Option<f32>], window: WindowRef) -> Option<f32> {
    if window.len < 2 {
        return None;
    }
    profile.get(window.end_frame as usize).copied().flatten()
}

/// The rule's result for one window: `factual_p_go = m / (m + τ)` (see the module doc), no
/// scores, nothing named; `None` without a motion value.
pub fn go_stop(
    clip: &Clip,
    window: WindowRef,
    motion: Option<f32>,
    threshold: f32,
) -> Option<WindowResult> {
    let m = motion.filter(|m| m.is_finite())?;
    let p_go = if threshold > 0.0 {
        m / (m + threshold)
    } else if m > threshold {
        1.0
    } else {
        0.0
    };
    Some(WindowResult {
        clip: clip.id.clone(),
        window,
        factual_p_go: Some(p_go),
        scores: Vec::new(),
        predicted: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baselines::test_clips::{ClipBuilder, window};

    /// Writes frames of a ring pattern magnified by `zooms[i]` about the centre: a camera
    /// driving towards it (zoom > 1 from frame to frame) or standing (zoom 1).
    fn write_frames(dir: &Path, zooms: &[f32]) {
        std::fs::create_dir_all(dir.join("frames")).expect("frames dir");
        let mut scale = 1.0f32;
        for (i, zoom) in zooms.iter().enumerate() {
            scale *= zoom;
            let img = image::RgbImage::from_fn(320, 180, |x, y| {
                let (dx, dy) = ((x as f32 - 160.0) / scale, (y as f32 - 90.0) / scale);
                let v = if ((dx.hypot(dy) / 6.0) as u32).is_multiple_of(2) {
                    220
                } else {
                    30
                };
                image::Rgb([v, v, v])
            });
            img.save(dir.join(format!("frames/{i:06}.png")))
                .expect("save");
        }
    }

    fn png_clip(frames: usize) -> Clip {
        let mut clip = ClipBuilder::new("motion-1").build();
        clip.frames.truncate(frames);
        for (i, f) in clip.frames.iter_mut().enumerate() {
            f.image = format!("frames/{i:06}.png");
        }
        clip
    }

    #[test]
    fn a_moving_camera_has_motion_and_a_standing_one_has_none() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let clip = png_clip(6);
        write_frames(
            &causeway_core::io::clip_dir(tmp.path(), &clip.id),
            &[1.0, 1.15, 1.15, 1.0, 1.0, 1.0],
        );
        let profile = motion_profile(tmp.path(), &clip).expect("readable frames");
        assert_eq!(profile[0], None);
        // The search's grid is 0.03 wide: the true 0.15 is found within one step.
        let near = |m: Option<f32>, want: f32| m.is_some_and(|m| (m - want).abs() <= 0.031);
        assert!(
            near(profile[1], 0.15) && near(profile[2], 0.15),
            "{profile:?}"
        );
        assert!(
            near(profile[4], 0.0) && near(profile[5], 0.0),
            "{profile:?}"
        );
        let moving = window_motion(&profile, window(2)).expect("motion");
        let standing = window_motion(&profile, window(5)).expect("motion");
        let go = go_stop(&clip, window(2), Some(moving), 0.05).expect("a result");
        let stop = go_stop(&clip, window(5), Some(standing), 0.05).expect("a result");
        assert!(go.factual_p_go.is_some_and(|p| p > 0.5));
        assert!(stop.factual_p_go.is_some_and(|p| p <= 0.5));
        assert!(go.scores.is_empty() && go.predicted.is_none());
    }

    #[test]
    fn the_fit_sample_is_bounded_and_the_same_whatever_the_order() {
        let clips: Vec<Clip> = (0..300)
            .map(|i| ClipBuilder::new(&format!("c{i:04}")).build())
            .collect();
        let ids = |sample: Vec<&Clip>| -> Vec<String> {
            let mut ids: Vec<String> = sample.iter().map(|c| c.id.to_string()).collect();
            ids.sort();
            ids
        };
        let sample = ids(fit_sample(&clips));
        assert_eq!(sample.len(), FIT_SAMPLE_CLIPS);
        let mut reversed = clips.clone();
        reversed.reverse();
        assert_eq!(ids(fit_sample(&reversed)), sample);
        // Not simply the first clips by id: the hash spreads the sample over the split.
        assert!(sample.iter().any(|id| id.as_str() >= "c0200"), "{sample:?}");
        let few = &clips[..FIT_SAMPLE_CLIPS - 1];
        assert_eq!(fit_sample(few).len(), few.len());
        assert!(algorithm().contains(&format!("r{REVISION}")));
    }

    #[test]
    fn a_missing_or_broken_frame_is_an_error_naming_the_file() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let clip = png_clip(3);
        let dir = causeway_core::io::clip_dir(tmp.path(), &clip.id);
        write_frames(&dir, &[1.0, 1.1, 1.0]);
        std::fs::write(dir.join("frames/000001.png"), b"not a png").expect("write");
        let err = format!(
            "{:#}",
            motion_profile(tmp.path(), &clip).expect_err("broken")
        );
        assert!(err.contains("000001.png"), "{err}");
        let err = format!(
            "{:#}",
            motion_profile(&tmp.path().join("nowhere"), &clip).expect_err("missing")
        );
        assert!(err.contains("000000.png"), "{err}");
    }
}
