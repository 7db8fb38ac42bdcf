//! Baselines for risk object identification: pure functions of a clip and a window, returning
//! the same [`WindowResult`] as the intervention model so that one evaluation serves all.
//!
//! - [`random`]: a reproducible coin per track, the floor every method must beat.
//! - [`largest`]: the largest box in the last frame is the risk object — boxes only, no
//!   simulator state: the size shortcut a dash-cam benchmark must not reward.
//! - [`range`]: the nearest object is the risk object.
//! - [`position`]: a rule of thumb on category and position (a pedestrian on the roadway,
//!   else a crossing vehicle, else the car in the lane) — the shortcut a benchmark must not
//!   reward.
//! - [`centre`], [`lowest`], [`middle_largest`]: the sceptic's in-path rules on the boxes alone
//!   (the box nearest the image's centre column, the lowest box, the largest box in the middle
//!   third): what a model that never looks at a pixel could learn about where causes sit.
//! - [`ego_motion`]: a go/stop rule from the frames alone (how much the horizon band changes
//!   between the window's frames), the floor for the model's go/stop accuracy.
//! - [`ttc`]: the object with the shortest time to collision under constant velocities is the
//!   risk object. This is the *collision-based* definition of risk that the paper argues
//!   against: it asks "what would hit the ego?", not "what made the driver stop?", so it misses a
//!   pedestrian the driver yields to before any collision course exists and cannot tell a cause
//!   from a bystander on a similar trajectory.
//!
//! Common rules (why they are shaped so): a window is judged at its last frame, the moment the
//! paper's windows are about, so only tracks with a box in `window.end_frame` are candidates;
//! `scores` lists every candidate in track-id order with a score in `[0, 1]`, higher = more
//! likely the cause; every candidate gets a score (a rule that picks nothing still ranks by
//! its fallback score, so Acc judges every method by its top-ranked box); `predicted` is the
//! top score (the lowest track id on a tie, so results are reproducible) when the baseline
//! names it, else `None`. When a baseline names its top box is its documented flag rule
//! (docs/metrics.md): `random` by a fair coin, `ttc` and `position` when their own rule picks
//! something; the box-geometry rules (`largest`, `range`, `centre`, `lowest`,
//! `middle_largest`) name their top box always here, and the evaluation table replaces that
//! by a threshold on the top score fitted on the train split. Every score is an absolute
//! criterion value (not relative to the window's other boxes), so one threshold means the
//! same in every window.
//! `factual_p_go` is `None`: baselines have no model of the driver. Each baseline has a
//! `fn(&Clip, WindowRef) -> WindowResult` form with default parameters, for the evaluation
//! table's list, and a parameterised form.
//!
//! Range, position and TTC read the simulator's bird's-eye view, which names the *label*
//! tracks. On a clip whose tracks a tracker made (`Clip::tracks_are_labelled` false) a tracker
//! id means nothing there, so [`bev_agent`] finds no agent and those baselines abstain (range
//! falls back to image geometry) instead of reading another object's state.

use causeway_core::{
    BevAgent, Clip, Frame, ImageSize, Track, TrackId, TrackScore, WindowRef, WindowResult,
};

pub mod centre;
pub mod ego_motion;
pub mod largest;
pub mod lowest;
pub mod middle_largest;
pub mod position;
pub mod random;
pub mod range;
pub mod ttc;

pub use centre::centre;
pub use largest::largest;
pub use lowest::lowest;
pub use middle_largest::middle_largest;
pub use position::{PositionParams, position, position_with};
pub use random::{random, random_seeded};
pub use range::range;
pub use ttc::{TtcParams, ttc, ttc_with};

#[cfg(test)]
mod test_clips;

/// Tracks with a box in the window's last frame, in track-id order.
pub(crate) fn candidates(clip: &Clip, window: WindowRef) -> Vec<&Track> {
    let mut tracks: Vec<&Track> = clip
        .tracks
        .iter()
        .filter(|t| t.boxes.iter().any(|b| b.frame == window.end_frame))
        .collect();
    tracks.sort_by_key(|t| t.id);
    tracks
}

/// The bird's-eye agent of a track in `frame`: `None` when the frame has none, or when the
/// clip's tracks are a tracker's (their ids are not the view's).
pub(crate) fn bev_agent<'c>(clip: &Clip, frame: &'c Frame, track: TrackId) -> Option<&'c BevAgent> {
    if !clip.tracks_are_labelled() {
        return None;
    }
    frame.bev.iter().find(|a| a.id == track)
}

/// The frame with this index, if the clip has it.
pub(crate) fn frame(clip: &Clip, index: u32) -> Option<&Frame> {
    clip.frames.iter().find(|f| f.index == index)
}

/// Frames of the window that the clip has (a window reaching before frame 0 is cut there).
pub(crate) fn window_frames(clip: &Clip, window: WindowRef) -> impl Iterator<Item = &Frame> {
    let start = (u64::from(window.end_frame) + 1).saturating_sub(u64::from(window.len));
    clip.frames
        .iter()
        .filter(move |f| u64::from(f.index) >= start && f.index <= window.end_frame)
}

/// The boxes of the window's candidates in its last frame, in track-id order.
pub(crate) fn last_boxes(clip: &Clip, window: WindowRef) -> Vec<(TrackId, [f32; 4])> {
    candidates(clip, window)
        .iter()
        .filter_map(|t| Some((t.id, t.box_at(window.end_frame)?.bbox)))
        .collect()
}

/// A box's area as a share of the image (0 for a degenerate box or image, never NaN).
pub(crate) fn area_share(b: [f32; 4], image: ImageSize) -> f32 {
    let image_area = image.width as f32 * image.height as f32;
    let area = (b[2] - b[0]).max(0.0) * (b[3] - b[1]).max(0.0);
    if image_area > 0.0 && area.is_finite() {
        area / image_area
    } else {
        0.0
    }
}

/// Builds the result: scores clamped to `[0, 1]` (NaN becomes 0), `predicted` the top score
/// (the lowest track id on a tie) when `names(top score)` holds, else `None`.
pub(crate) fn result(
    clip: &Clip,
    window: WindowRef,
    scores: Vec<(TrackId, f32)>,
    names: impl Fn(f32) -> bool,
) -> WindowResult {
    let mut scores: Vec<TrackScore> = scores
        .into_iter()
        .map(|(track, s)| TrackScore {
            track,
            p_go_removed: if s.is_nan() { 0.0 } else { s.clamp(0.0, 1.0) },
        })
        .collect();
    scores.sort_by_key(|s| s.track);
    let mut best: Option<&TrackScore> = None;
    for s in &scores {
        if best.is_none_or(|b| s.p_go_removed > b.p_go_removed) {
            best = Some(s);
        }
    }
    let predicted = best.filter(|b| names(b.p_go_removed)).map(|b| b.track);
    WindowResult {
        clip: clip.id.clone(),
        window,
        factual_p_go: None,
        scores,
        predicted,
    }
}

/// Names the top-scored track when its score is above `threshold` (the evaluation table's
/// fitted flag rule for the box-geometry baselines), else nothing; scores are kept.
pub fn name_above(result: &mut WindowResult, threshold: f64) {
    result.predicted = causeway_core::metrics::top_scored(&result.scores).filter(|t| {
        result
            .scores
            .iter()
            .any(|s| s.track == *t && f64::from(s.p_go_removed) > threshold)
    });
}
