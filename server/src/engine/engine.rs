//! [`Engine`]: a loaded model plus the intervention procedure (the paper's Algorithm 2) on
//! windows, what-if removal sets and whole-clip timelines.
//!
//! Two evaluation paths, which must agree (to 1e-5, tested):
//! * monolithic, window by window — the reference, and the only path for what-if queries on a
//!   model without a split pair;
//! * split pair with reuse ([`super::timeline`]) — each (frame, visible removed tracks)
//!   encoded once for all T windows that contain the frame.
//!
//! The `feature` operator always uses the split pair (it edits the encoder's feature map).
//!
//! The two attention baselines run window by window on the monolithic graph: the object
//! attention selector needs only the factual pass; the pixel-attention baseline's causality
//! test removes only the objects its factual attention map attends ([`attended`]).

use std::path::Path;
use std::time::{Duration, Instant};

use causeway_core::{
    Clip, ClipId, Operator, RemovalSet, TrackId, TrackScore, WindowRef, WindowResult, decision,
};

use super::error::{EngineError, Result};
use super::inputs::{WindowObjects, frame_removals, push_frame_input};
use super::model::{Model, Predictions, SessionOptions};
use super::preprocess::{PreparedClip, covered_cells};
use super::runtime::Runtime;
use super::timeline::FrameCache;

/// How the removals of one window reach the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Batching {
    /// One call with B = number of removal sets (factual + one per track).
    Batched,
    /// One call per removal set (B = 1).
    Sequential,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineOptions {
    /// P(go) strictly above this counts as `go` (for the factual run and for a removal;
    /// [`causeway_core::decision::says_go`]).
    pub threshold: f32,
    pub batching: Batching,
    /// Most frames per encoder call when filling the timeline cache.
    pub encoder_batch: usize,
    pub session: SessionOptions,
}

impl Default for EngineOptions {
    fn default() -> Self {
        Self {
            threshold: 0.5,
            batching: Batching::Batched,
            encoder_batch: 32,
            session: SessionOptions::default(),
        }
    }
}

/// The engine version stored with every result (provenance). `resize pillow` marks results
/// whose frames were resized exactly as Pillow does ([`super::resample`]); rows without it
/// came from the earlier f32 triangle resize (P(go) within about 0.05 of today's).
pub const ENGINE_VERSION: &str = concat!(
    "causeway ",
    env!("CARGO_PKG_VERSION"),
    " ort 2.0.0-rc.15 onnxruntime 1.31.1 resize pillow"
);

#[derive(Debug)]
pub struct Engine {
    pub(crate) model: Model,
    pub(crate) options: EngineOptions,
    pub(crate) stats: EngineStats,
}

/// Work counters since the engine was loaded (or [`Engine::reset_stats`]): what reuse saves.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EngineStats {
    /// Frames that went through the encoder (inside the monolithic graph or the split encoder).
    pub frames_encoded: u64,
    /// Removal sets that went through the temporal decoder (one row each).
    pub rows_decoded: u64,
    /// Time inside ONNX Runtime: the monolithic graph, the split encoder, the split decoder.
    pub monolithic: Duration,
    pub encoder: Duration,
    pub decoder: Duration,
}

impl Engine {
    pub fn load(runtime: &Runtime, model: &Path, options: EngineOptions) -> Result<Self> {
        if !(options.threshold.is_finite() && (0.0..=1.0).contains(&options.threshold)) {
            return Err(EngineError::Model {
                path: model.to_owned(),
                reason: format!("threshold {} is not in [0, 1]", options.threshold),
            });
        }
        let model = Model::load(runtime, model, options.session)?;
        Ok(Self {
            model,
            options: EngineOptions {
                encoder_batch: options.encoder_batch.max(1),
                ..options
            },
            stats: EngineStats::default(),
        })
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The model itself, for contract-level calls ([`Model::run_monolithic`] and friends).
    pub fn model_mut(&mut self) -> &mut Model {
        &mut self.model
    }

    pub fn options(&self) -> &EngineOptions {
        &self.options
    }

    pub fn stats(&self) -> EngineStats {
        self.stats
    }

    pub fn reset_stats(&mut self) {
        self.stats = EngineStats::default();
    }

    pub fn set_batching(&mut self, batching: Batching) {
        self.options.batching = batching;
    }

    /// The windows of a clip: one per end frame from T−1 on (none for a clip shorter than T).
    pub fn windows(&self, clip: &PreparedClip) -> Vec<WindowRef> {
        let t = self.model.window_frames();
        (t.saturating_sub(1)..clip.frame_count())
            .map(|end| WindowRef {
                end_frame: end as u32,
                len: t as u32,
            })
            .collect()
    }

    /// The removal sets [`Engine::timeline_passes`] will evaluate for each window of `clip`,
    /// known from the clip's tracks alone (no images): lets a caller skip cached work.
    pub fn planned_removals(&self, clip: &Clip) -> Vec<(WindowRef, Vec<RemovalSet>)> {
        plan_removals(
            clip,
            self.model.window_frames(),
            self.model.plans_factual_only(),
        )
    }

    /// Checks that `end_frame` names a full window of the clip.
    pub fn window_ref(&self, clip: &PreparedClip, end_frame: u32) -> Result<WindowRef> {
        let t = self.model.window_frames() as u32;
        if end_frame + 1 < t || end_frame as usize >= clip.frame_count() {
            return Err(EngineError::Input {
                clip: clip.clip().id.clone(),
                reason: format!(
                    "no window ends at frame {end_frame}: windows of {t} frames end at frames {}..={} of this clip",
                    t.saturating_sub(1),
                    clip.frame_count() as i64 - 1
                ),
            });
        }
        Ok(WindowRef { end_frame, len: t })
    }

    /// Logits `[go, stop]` for each removal set on one window (what-if queries), window by
    /// window: the monolithic graph for the pixel operators, the split pair for `feature`.
    pub fn logits(
        &mut self,
        clip: &PreparedClip,
        end_frame: u32,
        operator: Operator,
        removals: &[RemovalSet],
    ) -> Result<Vec<[f32; 2]>> {
        let window = self.window_ref(clip, end_frame)?;
        self.check_operator(operator)?;
        let objects = WindowObjects::new(clip, window);
        if operator == Operator::Feature {
            let mut cache = FrameCache::default();
            return self.decode_window(clip, window, operator, &objects, removals, &mut cache);
        }
        self.monolithic(clip, window, operator, &objects, removals)
    }

    /// P(go) for each removal set on one window; see [`Engine::logits`].
    pub fn p_go(
        &mut self,
        clip: &PreparedClip,
        end_frame: u32,
        operator: Operator,
        removals: &[RemovalSet],
    ) -> Result<Vec<f32>> {
        Ok(self
            .logits(clip, end_frame, operator, removals)?
            .iter()
            .map(p_go_of)
            .collect())
    }

    /// Every forward pass of the intervention procedure on one window: factual, then each
    /// track of the window's last frame removed alone. For the attention variant: the factual
    /// pass with its attention weights.
    pub fn window_passes(
        &mut self,
        clip: &PreparedClip,
        end_frame: u32,
        operator: Operator,
    ) -> Result<WindowPasses> {
        let started = Instant::now();
        let window = self.window_ref(clip, end_frame)?;
        if self.model.has_attention() {
            return self.attention_passes(clip, window);
        }
        if self.model.has_pixel_attention() {
            return self.causality_test_passes(clip, window, operator);
        }
        let removals = removal_sets(&clip.tracks_in(end_frame));
        let logits = self.logits(clip, end_frame, operator, &removals)?;
        Ok(WindowPasses {
            window,
            removals,
            logits,
            attention: None,
            elapsed: started.elapsed(),
        })
    }

    /// [`Engine::window_passes`] for every window of the clip (stride one frame), reusing
    /// per-frame encoder work across overlapping windows through the split pair; window by
    /// window when the model has no split pair. A window's `elapsed` is the time spent while
    /// it was being evaluated (its decoder calls and the encodings it was first to need).
    pub fn timeline_passes(
        &mut self,
        clip: &PreparedClip,
        operator: Operator,
    ) -> Result<Vec<WindowPasses>> {
        if self.model.plans_factual_only() || !self.model.has_split_pair() {
            return self.timeline_passes_window_by_window(clip, operator);
        }
        self.check_operator(operator)?;
        let mut cache = FrameCache::default();
        let plan: Vec<(WindowRef, Vec<RemovalSet>)> = self
            .windows(clip)
            .into_iter()
            .map(|w| (w, removal_sets(&clip.tracks_in(w.end_frame))))
            .collect();
        let mut passes = Vec::new();
        for (at, (window, removals)) in plan.iter().enumerate() {
            let started = Instant::now();
            cache.forget_before(window.start_frame());
            self.prefetch(clip, operator, &plan, at, &mut cache)?;
            let objects = WindowObjects::new(clip, *window);
            let logits =
                self.decode_window(clip, *window, operator, &objects, removals, &mut cache)?;
            passes.push(WindowPasses {
                window: *window,
                removals: removals.clone(),
                logits,
                attention: None,
                elapsed: started.elapsed(),
            });
        }
        Ok(passes)
    }

    /// [`Engine::window_passes`] for every window, each evaluated on its own (no reuse): the
    /// reference the reusing timeline is checked against.
    pub fn timeline_passes_window_by_window(
        &mut self,
        clip: &PreparedClip,
        operator: Operator,
    ) -> Result<Vec<WindowPasses>> {
        self.windows(clip)
            .into_iter()
            .map(|w| self.window_passes(clip, w.end_frame, operator))
            .collect()
    }

    /// The intervention procedure on one window as a result: factual P(go), P(go | k removed)
    /// for every track k in the window's last frame, and the predicted risk object (for the
    /// attention variant: attention weights as scores).
    pub fn window(
        &mut self,
        clip: &PreparedClip,
        end_frame: u32,
        operator: Operator,
    ) -> Result<WindowResult> {
        let threshold = self.options.threshold;
        Ok(self
            .window_passes(clip, end_frame, operator)?
            .to_result(&clip.clip().id, threshold))
    }

    /// Results for every window of the clip, with reuse ([`Engine::timeline_passes`]).
    pub fn timeline(
        &mut self,
        clip: &PreparedClip,
        operator: Operator,
    ) -> Result<Vec<WindowResult>> {
        let passes = self.timeline_passes(clip, operator)?;
        Ok(self.results(clip, &passes))
    }

    /// Results for every window, window by window (no reuse).
    pub fn timeline_window_by_window(
        &mut self,
        clip: &PreparedClip,
        operator: Operator,
    ) -> Result<Vec<WindowResult>> {
        let passes = self.timeline_passes_window_by_window(clip, operator)?;
        Ok(self.results(clip, &passes))
    }

    fn results(&self, clip: &PreparedClip, passes: &[WindowPasses]) -> Vec<WindowResult> {
        passes
            .iter()
            .map(|p| p.to_result(&clip.clip().id, self.options.threshold))
            .collect()
    }

    /// The window's factual pass on the monolithic graph with every output it has (the
    /// attention baselines read theirs from it).
    fn factual_pass(
        &mut self,
        clip: &PreparedClip,
        window: WindowRef,
        operator: Operator,
        objects: &WindowObjects,
    ) -> Result<Predictions> {
        let (frames, masks, boxes, valid) =
            self.monolithic_batch(clip, window, operator, objects, &[RemovalSet::factual()]);
        let out = self
            .model
            .run_monolithic(1, objects.len(), &frames, &masks, &boxes, &valid)?;
        self.stats.frames_encoded += u64::from(window.len);
        self.stats.rows_decoded += 1;
        Ok(out)
    }

    /// The attention variant's factual pass and its weights for the window's objects.
    fn attention_passes(&mut self, clip: &PreparedClip, window: WindowRef) -> Result<WindowPasses> {
        let started = Instant::now();
        let objects = WindowObjects::new(clip, window);
        let out = self.factual_pass(clip, window, Operator::ConvMask, &objects)?;
        let removals = vec![RemovalSet::factual()];
        let weights = out.attention.unwrap_or_default();
        let attention = objects
            .tracks
            .iter()
            .zip(weights.iter().chain(std::iter::repeat(&0.0)))
            .map(|(t, w)| (*t, *w))
            .collect();
        Ok(WindowPasses {
            window,
            removals,
            logits: out.logits,
            attention: Some(attention),
            elapsed: started.elapsed(),
        })
    }

    /// The pixel-attention baseline's passes: the factual one, whose attention map says which
    /// objects to test ([`attended`]), then one removal per tested object.
    fn causality_test_passes(
        &mut self,
        clip: &PreparedClip,
        window: WindowRef,
        operator: Operator,
    ) -> Result<WindowPasses> {
        self.check_operator(operator)?;
        let started = Instant::now();
        let objects = WindowObjects::new(clip, window);
        let out = self.factual_pass(clip, window, operator, &objects)?;
        let card = self.model.card();
        let (fh, fw) = card.feature_size();
        let threshold = card
            .causality_test
            .map_or(0.0, |test| test.attention_threshold);
        let maps = out.pixel_attention.unwrap_or_default();
        let last = maps.len().saturating_sub(fh * fw);
        let last_boxes: Vec<(TrackId, [f32; 4])> = objects
            .tracks
            .iter()
            .filter_map(|t| clip.box_at(*t, window.end_frame).map(|b| (*t, b)))
            .collect();
        let mut tested = attended(
            &maps[last..],
            (fh, fw),
            card.feature_stride as f32,
            &last_boxes,
            threshold,
        );
        if tested.is_empty() {
            // A filter that leaves nothing would answer nothing: test every object (as
            // `evaluate.py`, `causality_tested`).
            tested = objects.tracks.clone();
        }
        let removals = removal_sets(&tested);
        let mut logits = out.logits;
        logits.extend(self.monolithic(clip, window, operator, &objects, &removals[1..])?);
        Ok(WindowPasses {
            window,
            removals,
            logits,
            attention: None,
            elapsed: started.elapsed(),
        })
    }

    fn check_operator(&self, operator: Operator) -> Result<()> {
        if operator == Operator::Feature && !self.model.has_split_pair() {
            return Err(EngineError::Unsupported {
                model: self.model.name().to_owned(),
                operator,
                reason: "needs the split pair (encoder + decoder graphs), which this model's card does not list".into(),
            });
        }
        Ok(())
    }

    /// Inputs of the monolithic graph for a batch of removal sets.
    fn monolithic_batch(
        &self,
        clip: &PreparedClip,
        window: WindowRef,
        operator: Operator,
        objects: &WindowObjects,
        removals: &[RemovalSet],
    ) -> (Vec<f32>, Vec<f32>, Vec<f32>, Vec<f32>) {
        let (mut frames, mut masks, mut boxes, mut valid) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for removal in removals {
            for frame in window.start_frame()..=window.end_frame {
                let removed = frame_removals(clip, window, frame, removal);
                push_frame_input(clip, frame, &removed, operator, &mut frames, &mut masks);
            }
            boxes.extend_from_slice(&objects.boxes);
            valid.extend(objects.valid_for(removal));
        }
        (frames, masks, boxes, valid)
    }

    fn monolithic(
        &mut self,
        clip: &PreparedClip,
        window: WindowRef,
        operator: Operator,
        objects: &WindowObjects,
        removals: &[RemovalSet],
    ) -> Result<Vec<[f32; 2]>> {
        let groups: Vec<&[RemovalSet]> = match self.options.batching {
            Batching::Batched => vec![removals],
            Batching::Sequential => removals.chunks(1).collect(),
        };
        let mut p = Vec::with_capacity(removals.len());
        for group in groups.into_iter().filter(|g| !g.is_empty()) {
            let (frames, masks, boxes, valid) =
                self.monolithic_batch(clip, window, operator, objects, group);
            let run_started = Instant::now();
            let out = self.model.run_monolithic(
                group.len(),
                objects.len(),
                &frames,
                &masks,
                &boxes,
                &valid,
            )?;
            self.stats.monolithic += run_started.elapsed();
            self.stats.frames_encoded += (group.len() * window.len as usize) as u64;
            self.stats.rows_decoded += group.len() as u64;
            p.extend(out.logits);
        }
        Ok(p)
    }
}

/// The tracks whose box covers a cell of `map` (one frame's attention, row-major `h × w`
/// cells of `stride` pixels) with attention ≥ `threshold`, in the given order: the objects
/// Kim & Canny's causality test examines (the paper's re-implementation filters detections by
/// attention; `evaluate.py`'s `attended` is the same rule).
pub fn attended(
    map: &[f32],
    (h, w): (usize, usize),
    stride: f32,
    boxes: &[(TrackId, [f32; 4])],
    threshold: f32,
) -> Vec<TrackId> {
    if map.len() != h * w {
        return Vec::new();
    }
    boxes
        .iter()
        .filter(|(_, bbox)| {
            let (xs, ys) = covered_cells(*bbox, stride, w, h);
            ys.flat_map(|y| xs.clone().map(move |x| y * w + x))
                .any(|cell| map[cell] >= threshold)
        })
        .map(|(track, _)| *track)
        .collect()
}

/// The removal sets of every window of `clip` for a model with `window_frames` frames per
/// window: the factual pass and one single-track removal per track of the window's last frame.
/// With `factual_only` (the attention baselines, [`Model::plans_factual_only`]): the factual
/// pass alone, since the selector needs no other and the causality test's removals depend on
/// what the factual pass attends. Known from the tracks alone, so callers can look up what is
/// cached before decoding a frame.
pub fn plan_removals(
    clip: &Clip,
    window_frames: usize,
    factual_only: bool,
) -> Vec<(WindowRef, Vec<RemovalSet>)> {
    (window_frames.saturating_sub(1)..clip.frames.len())
        .map(|end| {
            let window = WindowRef {
                end_frame: end as u32,
                len: window_frames as u32,
            };
            let removals = if factual_only {
                vec![RemovalSet::factual()]
            } else {
                let mut present: Vec<TrackId> = clip
                    .tracks
                    .iter()
                    .filter(|tr| tr.box_at(end as u32).is_some())
                    .map(|tr| tr.id)
                    .collect();
                present.sort_unstable();
                removal_sets(&present)
            };
            (window, removals)
        })
        .collect()
}

/// Factual first, then one single-track removal per candidate.
pub(crate) fn removal_sets(candidates: &[TrackId]) -> Vec<RemovalSet> {
    std::iter::once(RemovalSet::factual())
        .chain(candidates.iter().map(|t| RemovalSet::single(*t)))
        .collect()
}

/// P(go) = softmax(logits)[go], computed stably.
pub fn p_go_of(logits: &[f32; 2]) -> f32 {
    1.0 / (1.0 + (logits[1] - logits[0]).exp())
}

/// Every forward pass of one window — what the store keeps, one row per removal set.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowPasses {
    pub window: WindowRef,
    /// Factual first, then one single-track removal per track of the last frame (id order).
    pub removals: Vec<RemovalSet>,
    /// `[go, stop]` per removal set.
    pub logits: Vec<[f32; 2]>,
    /// Attention variant only: the weight of each object of the window (the last frame's
    /// tracks).
    pub attention: Option<Vec<(TrackId, f32)>>,
    pub elapsed: Duration,
}

impl WindowPasses {
    pub fn p_go(&self) -> Vec<f32> {
        self.logits.iter().map(p_go_of).collect()
    }

    /// The window's result: intervention scores and [`decide`]; for the attention variant,
    /// attention weights as scores and the most attended track (the paper's attention
    /// baseline, which does not look at P(go)).
    pub fn to_result(&self, clip: &ClipId, threshold: f32) -> WindowResult {
        let p = self.p_go();
        let factual = self
            .removals
            .iter()
            .position(RemovalSet::is_factual)
            .and_then(|i| p.get(i).copied());
        let (scores, predicted) = match &self.attention {
            Some(weights) => {
                let scores: Vec<TrackScore> = weights
                    .iter()
                    .map(|(track, w)| TrackScore {
                        track: *track,
                        p_go_removed: *w,
                    })
                    .collect();
                let predicted = decision::attention_risk_object(factual, &scores, threshold);
                (scores, predicted)
            }
            None => {
                let scores: Vec<TrackScore> = self
                    .removals
                    .iter()
                    .zip(&p)
                    .filter_map(|(r, p)| match r.tracks() {
                        [track] => Some(TrackScore {
                            track: *track,
                            p_go_removed: *p,
                        }),
                        _ => None,
                    })
                    .collect();
                let predicted = factual
                    .and_then(|f| decision::abstaining_risk_object(Some(f), &scores, threshold));
                (scores, predicted)
            }
        };
        WindowResult {
            clip: clip.clone(),
            window: self.window,
            factual_p_go: factual,
            scores,
            predicted,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_causality_test_keeps_the_objects_on_an_attended_cell() {
        // 2 × 4 cells of 16 px; one cell holds the attention.
        let mut map = vec![0.001f32; 8];
        map[7] = 0.5; // row 1, column 3
        let boxes = [
            (TrackId(1), [0.0, 0.0, 10.0, 10.0]),     // cell (0, 0): 0.001
            (TrackId(2), [40.0, 20.0, 60.0, 30.0]),   // cells (1, 2..4): reaches 0.5
            (TrackId(3), [100.0, 40.0, 120.0, 60.0]), // off the map: no cell
            (TrackId(4), [30.0, 0.0, 50.0, 10.0]),    // cells (0, 1..4): 0.001
        ];
        assert_eq!(
            attended(&map, (2, 4), 16.0, &boxes, 0.002),
            vec![TrackId(2)]
        );
        assert_eq!(
            attended(&map, (2, 4), 16.0, &boxes, 0.001),
            vec![TrackId(1), TrackId(2), TrackId(4)]
        );
        assert!(
            attended(&map[..4], (2, 4), 16.0, &boxes, 0.0).is_empty(),
            "a wrong-sized map attends nothing"
        );
    }

    #[test]
    fn p_go_is_the_softmax_of_the_go_logit() {
        assert!((p_go_of(&[0.0, 0.0]) - 0.5).abs() < 1e-7);
        let [go, stop] = [2.0f32, -1.0];
        let want = go.exp() / (go.exp() + stop.exp());
        assert!((p_go_of(&[go, stop]) - want).abs() < 1e-6);
        assert_eq!(p_go_of(&[-200.0, 200.0]), 0.0, "stable at extreme logits");
    }
}
