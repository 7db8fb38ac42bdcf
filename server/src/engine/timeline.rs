//! Reuse across overlapping windows. With stride one frame, frame f belongs to T windows, and
//! the encoder's output for f depends only on f and on the boxes erased in f — named by
//! (track, frame the box comes from), see [`super::inputs`]; a removed track with no box in
//! the window leaves f unchanged. So encoder results are cached by (frame, erased boxes): the
//! timeline encodes each frame about (1 + tracks visible) times instead of T × (1 + candidates),
//! and only the cheap decoder runs per window and removal.
//!
//! For the `feature` operator the cache holds the edited map (edited from the cached plain
//! encoding), so the decoder sees exactly what the window-by-window path gives it.

use std::collections::{HashMap, HashSet};
use std::rc::Rc;
use std::time::Instant;

use causeway_core::{Operator, RemovalSet, WindowRef};

use super::engine::{Batching, Engine};
use super::error::Result;
use super::inputs::{
    FrameRemoval, WindowObjects, edit_feature_map, frame_removals, push_frame_input,
};
use super::preprocess::PreparedClip;

type Key = (u32, Vec<FrameRemoval>);

#[derive(Debug)]
struct EncodedFrame {
    /// C × h × w.
    map: Vec<f32>,
    /// C.
    ego: Vec<f32>,
}

/// Encoder outputs of one clip and one operator, keyed by (frame, visible removed tracks).
#[derive(Debug, Default)]
pub(crate) struct FrameCache {
    entries: HashMap<Key, Rc<EncodedFrame>>,
    dims: Option<(usize, usize, usize)>,
}

impl FrameCache {
    /// Drops frames no later window needs (windows are visited in order).
    pub fn forget_before(&mut self, frame: u32) {
        self.entries.retain(|(f, _), _| *f >= frame);
    }
}

/// The cache keys a window needs: for each removal set, each of its frames.
fn window_keys(clip: &PreparedClip, window: WindowRef, removals: &[RemovalSet]) -> Vec<Vec<Key>> {
    removals
        .iter()
        .map(|r| {
            (window.start_frame()..=window.end_frame)
                .map(|f| (f, frame_removals(clip, window, f, r)))
                .collect()
        })
        .collect()
}

impl Engine {
    /// Encodes what window `plan[at]` is missing and, while that is less than one encoder
    /// batch, what the following windows will need too: small encoder calls cost more per
    /// frame (measured on 2 cores: about 2.5× at batch 1 and 1.4× at batch 8, against 32), and with stride one frame a window
    /// usually misses only its newest frame's variants.
    pub(crate) fn prefetch(
        &mut self,
        clip: &PreparedClip,
        operator: Operator,
        plan: &[(WindowRef, Vec<RemovalSet>)],
        at: usize,
        cache: &mut FrameCache,
    ) -> Result<()> {
        let mut wanted: Vec<Key> = Vec::new();
        let mut seen = HashSet::new();
        for (i, (window, removals)) in plan.iter().enumerate().skip(at) {
            if i > at && wanted.len() >= self.options.encoder_batch {
                break;
            }
            for key in window_keys(clip, *window, removals).into_iter().flatten() {
                if !cache.entries.contains_key(&key) && seen.insert(key.clone()) {
                    wanted.push(key);
                }
            }
        }
        self.fill(clip, operator, wanted.iter(), cache)
    }

    /// P(go) for each removal set on a window through the split pair, filling `cache` with
    /// whatever encodings are missing.
    pub(crate) fn decode_window(
        &mut self,
        clip: &PreparedClip,
        window: WindowRef,
        operator: Operator,
        objects: &WindowObjects,
        removals: &[RemovalSet],
        cache: &mut FrameCache,
    ) -> Result<Vec<[f32; 2]>> {
        let keys = window_keys(clip, window, removals);
        self.fill(clip, operator, keys.iter().flatten(), cache)?;
        let Some(dims) = cache.dims else {
            return Ok(Vec::new());
        };

        let groups: Vec<usize> = match self.options.batching {
            Batching::Batched => vec![removals.len()],
            Batching::Sequential => vec![1; removals.len()],
        };
        let mut p = Vec::with_capacity(removals.len());
        let mut next = 0;
        for size in groups.into_iter().filter(|s| *s > 0) {
            let (mut maps, mut ego, mut boxes, mut valid) =
                (Vec::new(), Vec::new(), Vec::new(), Vec::new());
            for i in next..next + size {
                for key in &keys[i] {
                    // `fill` just inserted every key; a miss would be a bug in this module.
                    let encoded = cache.entries.get(key).ok_or_else(|| {
                        super::error::EngineError::Worker(format!(
                            "frame cache lost frame {}",
                            key.0
                        ))
                    })?;
                    maps.extend_from_slice(&encoded.map);
                    ego.extend_from_slice(&encoded.ego);
                }
                boxes.extend_from_slice(&objects.boxes);
                valid.extend(objects.valid_for(&removals[i]));
            }
            let run_started = Instant::now();
            let logits =
                self.model
                    .run_decoder(size, objects.len(), dims, &maps, &ego, &boxes, &valid)?;
            self.stats.decoder += run_started.elapsed();
            self.stats.rows_decoded += size as u64;
            p.extend(logits);
            next += size;
        }
        Ok(p)
    }

    /// Encodes every key not yet in the cache, at most `encoder_batch` frames per call.
    fn fill<'k>(
        &mut self,
        clip: &PreparedClip,
        operator: Operator,
        keys: impl Iterator<Item = &'k Key>,
        cache: &mut FrameCache,
    ) -> Result<()> {
        let mut seen = HashSet::new();
        let missing: Vec<Key> = keys
            .filter(|k| !cache.entries.contains_key(*k) && seen.insert((*k).clone()))
            .cloned()
            .collect();
        if missing.is_empty() {
            return Ok(());
        }
        // What the encoder itself must see: for `feature`, the plain frame of each key.
        let to_encode: Vec<Key> = if operator == Operator::Feature {
            let mut plain: Vec<Key> = missing
                .iter()
                .map(|(f, _)| (*f, Vec::new()))
                .filter(|k| !cache.entries.contains_key(k))
                .collect();
            plain.sort_unstable();
            plain.dedup();
            plain
        } else {
            missing.clone()
        };

        // Equal chunks of at most `encoder_batch`: per-frame cost falls with batch size, so
        // 33 frames go as 17 + 16, not 32 + 1.
        let calls = to_encode.len().div_ceil(self.options.encoder_batch);
        let per_call = to_encode.len().div_ceil(calls.max(1)).max(1);
        for chunk in to_encode.chunks(per_call) {
            let (mut frames, mut masks) = (Vec::new(), Vec::new());
            for (frame, removed) in chunk {
                push_frame_input(clip, *frame, removed, operator, &mut frames, &mut masks);
            }
            let run_started = Instant::now();
            let out = self.model.run_encoder(chunk.len(), &frames, &masks)?;
            self.stats.encoder += run_started.elapsed();
            self.stats.frames_encoded += chunk.len() as u64;
            let dims = (out.channels, out.height, out.width);
            cache.dims = Some(dims);
            let map_len = dims.0 * dims.1 * dims.2;
            for (i, key) in chunk.iter().enumerate() {
                let entry = EncodedFrame {
                    map: out.feature_maps[i * map_len..(i + 1) * map_len].to_vec(),
                    ego: out.ego_features[i * dims.0..(i + 1) * dims.0].to_vec(),
                };
                cache.entries.insert(key.clone(), Rc::new(entry));
            }
        }

        if operator == Operator::Feature {
            let stride = self.model.card().feature_stride as f32;
            let dims = cache.dims.unwrap_or((0, 0, 0));
            for key in missing.iter().filter(|(_, removed)| !removed.is_empty()) {
                let Some(plain) = cache.entries.get(&(key.0, Vec::new())) else {
                    continue;
                };
                let mut map = plain.map.clone();
                let mut ego = plain.ego.clone();
                edit_feature_map(clip, &key.1, stride, dims, &mut map, &mut ego);
                cache
                    .entries
                    .insert(key.clone(), Rc::new(EncodedFrame { map, ego }));
            }
        }
        Ok(())
    }
}
