//! Turning a dataset clip into model input, once per clip: every frame decoded, resized to
//! the card's input size (bilinear exactly as Pillow, the training pipeline's resizer:
//! [`super::resample`]) and
//! normalised into a planar `3×H×W` buffer; every track box scaled from the dataset's image
//! size to the input size. Windows and interventions then only copy and mask these buffers.

use std::collections::BTreeMap;
use std::path::Path;

use causeway_core::{Clip, ImageSize, TrackId};

use super::card::ModelCard;
use super::error::{EngineError, Result};

/// A clip ready for the engine.
#[derive(Debug, Clone)]
pub struct PreparedClip {
    clip: Clip,
    width: usize,
    height: usize,
    /// One normalised 3×H×W buffer per frame.
    frames: Vec<Vec<f32>>,
    /// Per track: frame → box at input resolution.
    boxes: BTreeMap<TrackId, BTreeMap<u32, [f32; 4]>>,
}

impl PreparedClip {
    /// Reads the clip's frames from a dataset directory (`root/clips/<id>/<frame.image>`).
    pub fn from_dataset(
        root: &Path,
        clip: Clip,
        image: ImageSize,
        card: &ModelCard,
    ) -> Result<Self> {
        let dir = causeway_core::io::clip_dir(root, &clip.id);
        let mut images = Vec::with_capacity(clip.frames.len());
        for frame in &clip.frames {
            let path = dir.join(&frame.image);
            let decoded = image::open(&path).map_err(|e| EngineError::Frame {
                clip: clip.id.clone(),
                frame: frame.index,
                path: path.clone(),
                reason: e.to_string(),
            })?;
            images.push(decoded);
        }
        Self::from_images(clip, image, images, card)
    }

    /// Builds from already decoded frames, one per `clip.frames` entry, each of size `image`.
    pub fn from_images(
        clip: Clip,
        image: ImageSize,
        images: Vec<image::DynamicImage>,
        card: &ModelCard,
    ) -> Result<Self> {
        let input_err = |reason: String| EngineError::Input {
            clip: clip.id.clone(),
            reason,
        };
        if images.len() != clip.frames.len() {
            return Err(input_err(format!(
                "{} frame images for {} frames",
                images.len(),
                clip.frames.len()
            )));
        }
        if image.width == 0 || image.height == 0 {
            return Err(input_err("the dataset's image size is zero".into()));
        }
        for (position, frame) in clip.frames.iter().enumerate() {
            if frame.index as usize != position {
                return Err(input_err(format!(
                    "frame at position {position} has index {}; indices must be 0-based and contiguous",
                    frame.index
                )));
            }
        }
        let (width, height) = (card.input.width, card.input.height);
        let norm = card.normalisation;
        let mut frames = Vec::with_capacity(images.len());
        for (frame, img) in clip.frames.iter().zip(images) {
            if img.width() != image.width || img.height() != image.height {
                return Err(EngineError::Frame {
                    clip: clip.id.clone(),
                    frame: frame.index,
                    path: frame.image.clone().into(),
                    reason: format!(
                        "image is {}×{}, the data set says {}×{}",
                        img.width(),
                        img.height(),
                        image.width,
                        image.height
                    ),
                });
            }
            let rgb = img.to_rgb8();
            let resized = super::resample::resize_like_pillow(&rgb, width, height);
            let plane = (width * height) as usize;
            let mut buffer = vec![0f32; 3 * plane];
            for (i, pixel) in resized.pixels().enumerate() {
                for c in 0..3 {
                    buffer[c * plane + i] =
                        (f32::from(pixel[c]) * norm.scale - norm.mean[c]) / norm.std[c];
                }
            }
            frames.push(buffer);
        }

        let sx = width as f32 / image.width as f32;
        let sy = height as f32 / image.height as f32;
        let mut boxes = BTreeMap::new();
        for track in &clip.tracks {
            let per_frame: &mut BTreeMap<u32, [f32; 4]> = boxes.entry(track.id).or_default();
            for b in &track.boxes {
                if b.frame as usize >= clip.frames.len() {
                    return Err(input_err(format!(
                        "track {} has a box in frame {}, past the clip's {} frames",
                        track.id,
                        b.frame,
                        clip.frames.len()
                    )));
                }
                let [x1, y1, x2, y2] = b.bbox;
                if ![x1, y1, x2, y2].iter().all(|v| v.is_finite()) {
                    return Err(input_err(format!(
                        "track {} has a non-finite box in frame {}",
                        track.id, b.frame
                    )));
                }
                per_frame.insert(b.frame, [x1 * sx, y1 * sy, x2 * sx, y2 * sy]);
            }
        }

        Ok(Self {
            clip,
            width: width as usize,
            height: height as usize,
            frames,
            boxes,
        })
    }

    pub fn clip(&self) -> &Clip {
        &self.clip
    }

    pub fn frame_count(&self) -> usize {
        self.frames.len()
    }

    /// Input size (W, H).
    pub fn input_size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// The normalised 3×H×W frame.
    pub fn frame(&self, index: usize) -> &[f32] {
        &self.frames[index]
    }

    /// A track's box in a frame, at input resolution.
    pub fn box_at(&self, track: TrackId, frame: u32) -> Option<[f32; 4]> {
        self.boxes.get(&track)?.get(&frame).copied()
    }

    /// Tracks with a box in `frame`, in id order.
    pub fn tracks_in(&self, frame: u32) -> Vec<TrackId> {
        self.boxes
            .iter()
            .filter(|(_, per_frame)| per_frame.contains_key(&frame))
            .map(|(id, _)| *id)
            .collect()
    }
}

/// The grid cells `floor(x1/s) .. ceil(x2/s)` × `floor(y1/s) .. ceil(y2/s)` (end exclusive,
/// clamped to the grid) that a box covers on a grid of `stride`-pixel cells — the contract's
/// rule for the feature map, used with stride 1 for pixel masks so that every operator removes
/// every cell the box touches.
pub(crate) fn covered_cells(
    bbox: [f32; 4],
    stride: f32,
    grid_w: usize,
    grid_h: usize,
) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
    let clamp = |v: f32, max: usize| -> usize {
        if v.is_nan() || v <= 0.0 {
            0
        } else {
            (v as usize).min(max)
        }
    };
    let [x1, y1, x2, y2] = bbox;
    let xs = clamp((x1 / stride).floor(), grid_w)..clamp((x2 / stride).ceil(), grid_w);
    let ys = clamp((y1 / stride).floor(), grid_h)..clamp((y2 / stride).ceil(), grid_h);
    (xs, ys)
}

/// Sets the covered cells of a row-major `grid_h×grid_w` plane to `value`.
pub(crate) fn fill_box(
    plane: &mut [f32],
    grid_w: usize,
    grid_h: usize,
    bbox: [f32; 4],
    stride: f32,
    value: f32,
) {
    let (xs, ys) = covered_cells(bbox, stride, grid_w, grid_h);
    if xs.start >= xs.end {
        return;
    }
    for y in ys {
        plane[y * grid_w + xs.start..y * grid_w + xs.end].fill(value);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_covers_every_cell_it_touches_and_nothing_outside_the_grid() {
        let (xs, ys) = covered_cells([15.0, 0.5, 33.0, 200.0], 16.0, 10, 6);
        assert_eq!(xs, 0..3);
        assert_eq!(ys, 0..6);
        let (xs, _) = covered_cells([-5.0, 0.0, -1.0, 1.0], 1.0, 10, 6);
        assert!(xs.is_empty());
    }
}
