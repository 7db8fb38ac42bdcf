//! Building one window's model inputs for a removal set, per operator. This is where the
//! operators differ; everything above (windows, timelines, batching) is operator-blind.
//!
//! A window follows the trainer (`models/src/causeway_train/dataset.py`, `clip_windows`)
//! exactly, since the model only knows windows built that way. Its object list is the tracks
//! with a box in the window's *last* frame, in id order. In a window frame where such a track
//! has no box, it takes the box of the nearest window frame that has one (ties: the later
//! frame). Removing a track zeroes that (possibly borrowed) box in every window frame — the
//! trainer's `remove_object` — so what a removal does to frame f is named by the frames its
//! boxes came from: [`FrameRemoval`], the frame cache's key. A removed track stays in the list
//! with `obj_valid = 0` (the contract's "dropped, or equivalently marked invalid") so that
//! every removal of a window shares one N and one batch.
//!
//! `rgb-mask` "zero" means 0 *after* normalisation, i.e. the data set's mean colour: the value
//! the convolutions already see as padding, so the removed region carries no signal. Painting
//! black (−mean/std after normalisation, about −2) would instead show the model a dark object.

use causeway_core::{Operator, RemovalSet, TrackId, WindowRef};

use super::preprocess::{PreparedClip, fill_box};

/// The object list of one window.
#[derive(Debug, Clone)]
pub(crate) struct WindowObjects {
    pub tracks: Vec<TrackId>,
    /// T × N × 4, input-resolution pixels.
    pub boxes: Vec<f32>,
}

impl WindowObjects {
    pub fn new(clip: &PreparedClip, window: WindowRef) -> Self {
        let tracks = clip.tracks_in(window.end_frame);
        let mut boxes = Vec::with_capacity(window.len as usize * tracks.len() * 4);
        for f in window.start_frame()..=window.end_frame {
            for track in &tracks {
                let filled = window_box(clip, *track, window, f).map(|(b, _)| b);
                boxes.extend_from_slice(&filled.unwrap_or([0.0; 4]));
            }
        }
        Self { tracks, boxes }
    }

    pub fn len(&self) -> usize {
        self.tracks.len()
    }

    /// `obj_valid` for one removal set: 0 for removed tracks.
    pub fn valid_for(&self, removal: &RemovalSet) -> Vec<f32> {
        self.tracks
            .iter()
            .map(|t| if removal.contains(*t) { 0.0 } else { 1.0 })
            .collect()
    }
}

/// A track's box in `frame` as the window sees it, with the frame it came from: its own box,
/// else the nearest window frame's (ties: the later); `None` if it has none in the window.
pub(crate) fn window_box(
    clip: &PreparedClip,
    track: TrackId,
    window: WindowRef,
    frame: u32,
) -> Option<([f32; 4], u32)> {
    if let Some(b) = clip.box_at(track, frame) {
        return Some((b, frame));
    }
    (window.start_frame()..=window.end_frame)
        .filter_map(|p| clip.box_at(track, p).map(|b| (b, p)))
        .min_by_key(|(_, p)| (p.abs_diff(frame), std::cmp::Reverse(*p)))
}

/// One removed track's box in a frame, named by (track, frame the box comes from).
pub(crate) type FrameRemoval = (TrackId, u32);

/// What removing `removal` does to `frame` of `window`: the boxes to erase there. Equal
/// values give equal frame inputs, whatever the window.
pub(crate) fn frame_removals(
    clip: &PreparedClip,
    window: WindowRef,
    frame: u32,
    removal: &RemovalSet,
) -> Vec<FrameRemoval> {
    removal
        .tracks()
        .iter()
        .filter_map(|t| window_box(clip, *t, window, frame).map(|(_, source)| (*t, source)))
        .collect()
}

/// Appends one frame's image (3×H×W) and mask (1×H×W) with the `removed` boxes taken out by a
/// pixel-space operator. The `feature` operator does not touch pixels: it gets the plain frame.
pub(crate) fn push_frame_input(
    clip: &PreparedClip,
    frame: u32,
    removed: &[FrameRemoval],
    operator: Operator,
    frames_out: &mut Vec<f32>,
    masks_out: &mut Vec<f32>,
) {
    let (w, h) = clip.input_size();
    let plane = w * h;
    let image_start = frames_out.len();
    frames_out.extend_from_slice(clip.frame(frame as usize));
    let mask_start = masks_out.len();
    masks_out.resize(mask_start + plane, 1.0);
    for (track, source) in removed {
        let Some(bbox) = clip.box_at(*track, *source) else {
            continue;
        };
        match operator {
            Operator::ConvMask => fill_box(&mut masks_out[mask_start..], w, h, bbox, 1.0, 0.0),
            Operator::RgbMask => {
                for c in 0..3 {
                    let channel = image_start + c * plane;
                    fill_box(
                        &mut frames_out[channel..channel + plane],
                        w,
                        h,
                        bbox,
                        1.0,
                        0.0,
                    );
                }
            }
            Operator::Feature => {}
        }
    }
}

/// The `feature` operator on one encoded frame: zero the covered cells of every removed
/// track's box on all channels of the feature map (C×h×w) and recompute the ego feature as the
/// edited map's mean. Returns whether anything changed (when not, the encoder's own ego
/// feature is kept, so an empty removal is exactly the factual split-pair run).
pub(crate) fn edit_feature_map(
    clip: &PreparedClip,
    removed: &[FrameRemoval],
    stride: f32,
    dims: (usize, usize, usize),
    map: &mut [f32],
    ego: &mut [f32],
) -> bool {
    let (c, fh, fw) = dims;
    let plane = fh * fw;
    let mut changed = false;
    for (track, source) in removed {
        if let Some(bbox) = clip.box_at(*track, *source) {
            for channel in 0..c {
                fill_box(
                    &mut map[channel * plane..(channel + 1) * plane],
                    fw,
                    fh,
                    bbox,
                    stride,
                    0.0,
                );
            }
            changed = true;
        }
    }
    if changed && plane > 0 {
        for channel in 0..c {
            let sum: f32 = map[channel * plane..(channel + 1) * plane].iter().sum();
            ego[channel] = sum / plane as f32;
        }
    }
    changed
}
