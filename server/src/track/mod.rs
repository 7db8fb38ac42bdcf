//! The tracker of the perception front end: per-frame detections in (no identities), tracks
//! out, ByteTrack (Zhang et al. 2022) as in its reference `BYTETracker`.
//!
//! Why ByteTrack: our detections come from an off-the-shelf detector (or the simulator's
//! imitation of one), without appearance embeddings, so a motion + IoU tracker is what fits;
//! ByteTrack's one idea, continuing tracks with *low*-score detections instead of throwing
//! them away, is exactly the partly-occluded case that matters for a risk object stepping
//! out from behind a parked car.
//!
//! Shape:
//! * [`config`]: every parameter in one serialisable [`TrackerConfig`], defaults tuned for
//!   our 3 fps clips (ByteTrack's own are [`TrackerConfig::bytetrack`]);
//! * `kalman`: the constant-velocity box filter (hand-written, see there why);
//! * `matching`: IoU costs and the thresholded optimal assignment (`pathfinding`'s
//!   Kuhn–Munkres);
//! * [`tracker`]: the streaming [`ByteTracker`], one `update` per frame, whose steps are
//!   named after ByteTrack's;
//! * [`track_clip`] / [`track_detections`]: a whole clip at once, returning
//!   `causeway_core::Track`s plus the per-box detection scores.
//!
//! Output boxes are the matched detections' boxes by default (`OutputBox`); a frame where a
//! track was not matched has no box (lost tracks are not extrapolated). `visibility` is not
//! observable by a tracker and is written as 1.0.

pub mod config;
mod kalman;
mod matching;
pub mod tracker;

#[cfg(test)]
mod tests;

pub use config::{OutputBox, TrackerConfig};
pub use tracker::{ActiveTrack, ByteTracker, TrackedObject};

use causeway_core::{Detection, Detections, ImageSize};

/// Track a whole clip. `frames` are `(frame index, detections)` in increasing frame order;
/// frames without detections may be left out. `image`, when given, clamps every box to the
/// image. Returns the confirmed tracks with at least `config.min_hits` matched frames, ids 1,
/// 2, … in birth order (see [`tracker`] for the one exception).
pub fn track_clip(
    config: &TrackerConfig,
    fps: f64,
    image: Option<ImageSize>,
    frames: &[(u32, Vec<Detection>)],
) -> Vec<TrackedObject> {
    let mut tracker = new_tracker(config, fps, image);
    for (frame, detections) in frames {
        tracker.update(*frame, detections);
    }
    tracker.finish()
}

/// [`track_clip`] over a clip's `detections.json` contents.
pub fn track_detections(
    config: &TrackerConfig,
    fps: f64,
    image: Option<ImageSize>,
    detections: &Detections,
) -> Vec<TrackedObject> {
    let mut tracker = new_tracker(config, fps, image);
    for f in &detections.frames {
        tracker.update(f.frame, &f.detections);
    }
    tracker.finish()
}

fn new_tracker(config: &TrackerConfig, fps: f64, image: Option<ImageSize>) -> ByteTracker {
    let tracker = ByteTracker::new(config.clone(), fps);
    match image {
        Some(image) => tracker.with_image(image),
        None => tracker,
    }
}
