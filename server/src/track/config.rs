//! Every knob of the tracker in one serialisable struct, so a run can record exactly what it
//! tracked with and a TOML/JSON file can change it without a rebuild.
//!
//! ByteTrack's parameters are per *frame* and were chosen for MOT17 at 30 fps; our clips run
//! at about 3 fps (the driving model's rate, ~30 frames a clip). So the one time-based
//! parameter is given in seconds ([`TrackerConfig::max_time_lost_s`]) and turned into frames
//! by the fps the tracker is built with; the association and motion defaults were re-tuned
//! for 3 fps. The numbers behind each default are in its doc comment: IDF1 (and HOTA) of
//! the tracker on `causeway simulate --detections` output, 40 clips each of seeds 123 and 99
//! (not the benchmark seeds), measured with the `#[ignore]`d `track::tests::sim`.

use serde::{Deserialize, Serialize};

/// The tracker's parameters. `Default` is the tuned 3 fps configuration; every field can be
/// left out of a serialised config (it then takes its default), and an unknown field is an
/// error so a typo is not silently ignored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackerConfig {
    /// Detections scoring at least this are *high* and take part in the first association
    /// and in births. Default 0.5, ByteTrack's `track_thresh` (0.6 measured the same).
    pub track_high_thresh: f32,
    /// Detections scoring at least this (and under `track_high_thresh`) are *low*: used only
    /// to continue already tracked tracks (ByteTrack's second association); anything below is
    /// dropped. Default 0.1, ByteTrack's hard-coded low bound.
    pub low_thresh: f32,
    /// A leftover high detection starts a new (unconfirmed) track only when it scores at
    /// least this. Default 0.6 = `track_high_thresh + 0.1`, ByteTrack's `det_thresh` (0.7:
    /// IDF1 −0.008 on seed 123, equal on seed 99).
    pub new_track_thresh: f32,
    /// First association (tracked + lost tracks × high detections): the largest accepted
    /// cost, cost = 1 − IoU (fused with the score when `fuse_score`). ByteTrack uses 0.8 at
    /// 30 fps. Default 0.9 (IoU·score > 0.1): at 3 fps objects move a large part of their
    /// width between frames. Measured on simulated clips (seeds 123 and 99, 40 clips each, with
    /// the other defaults): IDF1 0.725 / 0.689 at 0.85, 0.734 / 0.705 at 0.9, 0.716 / 0.692 at
    /// 0.95 (looser thresholds start stealing other objects' detections).
    pub match_thresh: f32,
    /// Second association (still unmatched *tracked* tracks × low detections), cost = 1 − IoU
    /// without score fusion. Default 0.5, ByteTrack's value: low detections are the ones most
    /// likely to be clutter, so they must overlap the prediction well. (On the simulator few
    /// true detections score under 0.5, and 0.5 vs 0.8 made no measurable difference.)
    pub second_match_thresh: f32,
    /// Unconfirmed tracks (born on the previous frame) × leftover high detections, cost as in
    /// the first association. ByteTrack uses 0.7. Default 0.9: a newborn track has no
    /// velocity yet, so at 3 fps a moving object's second box is often far from its first;
    /// `new_track_thresh` and the one-frame confirmation window keep clutter out instead.
    /// Measured: IDF1 0.670 at 0.7, 0.698 at 0.9 (seed 123, before the other 3 fps changes).
    pub unconfirmed_match_thresh: f32,
    /// Multiply IoU by the detection score before the first and unconfirmed associations
    /// (ByteTrack's `fuse_score`, on unless `mot20`). Default true (off: IDF1 −0.005).
    pub fuse_score: bool,
    /// Grow both boxes by this fraction of their own width and height on each side before
    /// computing association IoU (the "buffered IoU" of C-BIoU, Yang et al. 2023); 0 is plain
    /// ByteTrack. Default 0.5: at 3 fps the median ground-truth IoU of one box with the same
    /// object's box on the next frame is 0.55 and a quarter of them are under 0.16, so a
    /// prediction that is a little off often does not overlap at all; the buffer turns that
    /// into a graded cost. Measured (seed 123, ByteTrack's velocity noise): IDF1 0.577 at 0,
    /// 0.613 at 0.3, 0.643 at 0.5, 0.649 at 1.0, with more id switches past 0.5; with the
    /// tuned defaults 0.4 / 0.5 / 0.7 gave 0.725 / 0.734 / 0.723. Clamped to [0, 2].
    pub iou_buffer: f32,
    /// The buffer used for unconfirmed tracks, which have no velocity estimate yet, so
    /// their prediction is just the birth box. Default 1.0 (0.5: IDF1 0.729 / 0.701, 1.0:
    /// 0.734 / 0.705, 2.0: 0.730 on seed 123 with more id switches). Clamped to [0, 2].
    pub unconfirmed_iou_buffer: f32,
    /// Optionally reject a pair whose detection is implausible under the track's Kalman
    /// prediction: squared Mahalanobis distance of the detection's (cx, cy, a, h) above this
    /// is rejected (9.4877 is the 95 % chi-square quantile for 4 degrees of freedom, as in
    /// DeepSORT). Default `None`, as ByteTrack: measured, the gate *hurts* at 3 fps (IDF1
    /// 0.632 with 9.4877, 0.688 with 30, against 0.734 without, seed 123), because the
    /// aspect-ratio noise is tiny and real 3 fps motion is far from constant velocity.
    pub mahalanobis_gate: Option<f32>,
    /// A track unmatched for more than this many seconds is removed; until then it is kept
    /// *lost* and may be re-identified by the first association. ByteTrack keeps 30 frames at
    /// 30 fps (1 s). Default 3.0 s, 9 frames at 3 fps: on the simulator, where a third of
    /// ground-truth boxes have no detection (missed, occluded), IDF1 was 0.698 at 1 s,
    /// 0.727 at 2 s, 0.734 at 3 s, 0.733 at 4 s (seed 123; seed 99 alike). At least one frame
    /// at any fps.
    pub max_time_lost_s: f32,
    /// Detections with a smaller area (pixels²) are dropped before association. ByteTrack
    /// filters its *output* with 10 px² at ~1080p; our simulated images are 320×180, where the
    /// smallest ground-truth box is 2×4 px, so default 4.0 drops only degenerate boxes.
    pub min_box_area: f32,
    /// A track gets an id (and is reported) only once it was matched to a detection on at
    /// least this many frames. Default 2: a track seen once is usually a false positive (a
    /// birth needs a second match to be confirmed anyway, except on the first frame, where
    /// ByteTrack confirms at once). 3 removes a third of the id switches but loses more true
    /// boxes (IDF1 0.730 vs 0.734, seed 123).
    pub min_hits: u32,
    /// Associate detections only with tracks of the same category (and only treat tracks of
    /// one category as duplicates). Default true: our categories come from a class mapping,
    /// and a vehicle must not continue as a pedestrian (off: IDF1 0.724 vs 0.734 and 141 vs
    /// 120 id switches, seed 123).
    pub same_category: bool,
    /// After each frame, a tracked and a lost track whose boxes overlap with IoU above this
    /// are duplicates and the younger one is dropped (ByteTrack's `remove_duplicate_stracks`,
    /// cost < 0.15). Default 0.85.
    pub duplicate_iou: f32,
    /// Kalman process/measurement noise, position part, as a fraction of the box height.
    /// Default 1/20, ByteTrack's `_std_weight_position` (0.03: same IDF1, 0.08: −0.005).
    pub std_weight_position: f32,
    /// Kalman process noise, velocity part, as a fraction of the box height per frame.
    /// ByteTrack's 1/160 is per 1/30 s; a frame at 3 fps is ten times longer, so velocity
    /// changes far more from one frame to the next and the filter must adapt faster.
    /// Default 0.1 (IDF1 seed 123 / 99: 0.723 / 0.686 at 0.05, 0.734 / 0.705 at 0.1,
    /// 0.735 / 0.707 at 0.2; 1/160 with the other defaults loses about 0.05).
    pub std_weight_velocity: f32,
    /// Which box a track reports for a matched frame. Default `Detection`: the detector's own
    /// box, which is what downstream code (the intervention engine masks these boxes) can
    /// check against the image; `Filtered` reports the Kalman posterior, as ByteTrack's
    /// `tlwh` does. Measured on the simulator the detection box is closer to the truth at
    /// 3 fps (seed 123: IDF1 0.734 vs 0.715, HOTA 0.537 vs 0.502; seed 99 alike): with a
    /// third of a second between frames the posterior lags real motion by more than the
    /// detector jitters.
    pub output_box: OutputBox,
}

/// The box a track reports for a frame where it was matched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutputBox {
    /// The matched detection's box, unchanged (clamped to the image when its size is known).
    Detection,
    /// The Kalman filter's posterior box after the update with that detection.
    Filtered,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        Self {
            track_high_thresh: 0.5,
            low_thresh: 0.1,
            new_track_thresh: 0.6,
            match_thresh: 0.9,
            second_match_thresh: 0.5,
            unconfirmed_match_thresh: 0.9,
            fuse_score: true,
            iou_buffer: 0.5,
            unconfirmed_iou_buffer: 1.0,
            mahalanobis_gate: None,
            max_time_lost_s: 3.0,
            min_box_area: 4.0,
            min_hits: 2,
            same_category: true,
            duplicate_iou: 0.85,
            std_weight_position: 1.0 / 20.0,
            std_weight_velocity: 0.1,
            output_box: OutputBox::Detection,
        }
    }
}

impl TrackerConfig {
    /// ByteTrack's published defaults (MOT17, 30 fps) in this struct's terms: thresholds
    /// 0.5 / 0.1 / 0.6, first-match cost 0.8, unconfirmed 0.7, no IoU buffer, a 1 s buffer,
    /// velocity noise 1/160. For footage near 30 fps, and for comparison.
    pub fn bytetrack() -> Self {
        Self {
            match_thresh: 0.8,
            unconfirmed_match_thresh: 0.7,
            iou_buffer: 0.0,
            unconfirmed_iou_buffer: 0.0,
            max_time_lost_s: 1.0,
            std_weight_velocity: 1.0 / 160.0,
            ..Self::default()
        }
    }

    /// `max_time_lost_s` in frames at `fps`: rounded, at least 1. A non-finite or
    /// non-positive fps or time counts as one frame.
    pub fn max_time_lost_frames(&self, fps: f64) -> u32 {
        let frames = f64::from(self.max_time_lost_s) * fps;
        if frames.is_finite() && frames >= 1.0 {
            // Bounded above so the cast cannot saturate into nonsense; 1e6 frames is hours.
            frames.round().min(1.0e6) as u32
        } else {
            1
        }
    }
}
