//! A loaded model: its card, its graphs as ONNX Runtime sessions, and thin typed wrappers to
//! run them on flat `f32` buffers. Everything that can be wrong with the files (missing card,
//! wrong hash, not ONNX, wrong inputs) is found here, in [`Model::load`], and nowhere later.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use ort::session::Session;
use ort::session::builder::GraphOptimizationLevel;
use ort::value::TensorRef;

use super::card::{self, GraphRef, ModelCard};
use super::contract::{self, GraphKind, Head};
use super::error::{EngineError, Result};
use super::runtime::{Runtime, panic_message};

/// How sessions are created.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SessionOptions {
    /// ONNX Runtime intra-op threads per session.
    pub intra_threads: usize,
    /// Let idle intra-op threads busy-wait for the next operator. Off by default: a model has
    /// up to three sessions, each with its own pool, and the split pair alternates between
    /// two of them — a spinning idle pool steals the cores the working one needs.
    pub spin: bool,
}

impl Default for SessionOptions {
    fn default() -> Self {
        Self {
            intra_threads: 2,
            spin: false,
        }
    }
}

#[derive(Debug)]
pub struct Model {
    card: ModelCard,
    card_path: PathBuf,
    monolithic_path: PathBuf,
    sha256: String,
    monolithic: Session,
    split: Option<SplitPair>,
    head: Head,
}

#[derive(Debug)]
struct SplitPair {
    encoder: Session,
    decoder: Session,
}

/// What the encoder returns for a batch of B frames, flat in row-major order.
#[derive(Debug, Clone)]
pub struct Encoded {
    /// B × C × h × w.
    pub feature_maps: Vec<f32>,
    /// B × C.
    pub ego_features: Vec<f32>,
    pub channels: usize,
    pub height: usize,
    pub width: usize,
}

/// Logits (and attention, for the attention variants) of a batch.
#[derive(Debug, Clone)]
pub struct Predictions {
    /// B × [go, stop].
    pub logits: Vec<[f32; 2]>,
    /// B × N, when the model has an `attention` output.
    pub attention: Option<Vec<f32>>,
    /// B × T × h × w, when the model has a `pixel_attention` output.
    pub pixel_attention: Option<Vec<f32>>,
}

impl Model {
    /// Loads `NAME.onnx` (or `NAME.card.json`) with its card, verifying every graph's SHA-256
    /// against the card and every graph's inputs and outputs against the ONNX contract.
    pub fn load(runtime: &Runtime, path: &Path, options: SessionOptions) -> Result<Self> {
        let card_path = card::card_path_for(path);
        if !card_path.is_file() {
            return Err(EngineError::Card {
                path: card_path,
                reason: format!(
                    "not found: every model needs its card next to it (for {})",
                    path.display()
                ),
            });
        }
        let card = ModelCard::read(&card_path)?;
        if path != card_path {
            let named = path.file_name().map(|n| n.to_string_lossy().into_owned());
            if named.as_deref() != Some(card.graphs.monolithic.file.as_str()) {
                return Err(EngineError::Card {
                    path: card_path,
                    reason: format!(
                        "its monolithic graph is {}, not {}",
                        card.graphs.monolithic.file,
                        path.display()
                    ),
                });
            }
        }
        let declared = Head::of(&card);

        let (monolithic_path, monolithic, sha256) = open_graph(
            runtime,
            &card_path,
            &card.graphs.monolithic,
            GraphKind::Monolithic,
            &card,
            declared,
            options,
        )?;
        // A graph may expose `attention` even when the card forgets to say so.
        let head = if declared == Head::Logits
            && monolithic.outputs().iter().any(|o| o.name() == "attention")
        {
            contract::check(
                &monolithic,
                GraphKind::Monolithic,
                &card,
                &monolithic_path,
                Head::ObjectAttention,
            )?;
            Head::ObjectAttention
        } else {
            declared
        };
        if head == Head::PixelAttention && card.causality_test.is_none() {
            return Err(EngineError::Card {
                path: card_path,
                reason: "a model with a `pixel_attention` output needs `causality_test.attention_threshold` (docs/model-contract.md)".into(),
            });
        }

        let split = match (&card.graphs.encoder, &card.graphs.decoder) {
            (Some(enc), Some(dec)) => {
                let (_, encoder, _) = open_graph(
                    runtime,
                    &card_path,
                    enc,
                    GraphKind::Encoder,
                    &card,
                    Head::Logits,
                    options,
                )?;
                let (_, decoder, _) = open_graph(
                    runtime,
                    &card_path,
                    dec,
                    GraphKind::Decoder,
                    &card,
                    Head::Logits,
                    options,
                )?;
                Some(SplitPair { encoder, decoder })
            }
            _ => None,
        };

        Ok(Self {
            card,
            card_path,
            monolithic_path,
            sha256,
            monolithic,
            split,
            head,
        })
    }

    pub fn card(&self) -> &ModelCard {
        &self.card
    }

    pub fn card_path(&self) -> &Path {
        &self.card_path
    }

    pub fn monolithic_path(&self) -> &Path {
        &self.monolithic_path
    }

    /// SHA-256 of the monolithic graph: the model's identity in stored results.
    pub fn sha256(&self) -> &str {
        &self.sha256
    }

    pub fn name(&self) -> &str {
        &self.card.name
    }

    pub fn has_split_pair(&self) -> bool {
        self.split.is_some()
    }

    /// What the monolithic graph returns besides logits.
    pub fn head(&self) -> Head {
        self.head
    }

    /// True for the object-attention selector (an `attention` output per object).
    pub fn has_attention(&self) -> bool {
        self.head == Head::ObjectAttention
    }

    /// True for the pixel-attention + causality-test baseline (a `pixel_attention` output).
    pub fn has_pixel_attention(&self) -> bool {
        self.head == Head::PixelAttention
    }

    /// True when a window's stored factual pass is all a plan can name in advance (both
    /// attention baselines; [`super::engine::plan_removals`]).
    pub fn plans_factual_only(&self) -> bool {
        self.head != Head::Logits
    }

    pub fn window_frames(&self) -> usize {
        self.card.window.frames as usize
    }

    /// Runs the monolithic graph. `frames`: B×T×3×H×W, `masks`: B×T×1×H×W, `boxes`: B×T×N×4,
    /// `obj_valid`: B×N.
    pub fn run_monolithic(
        &mut self,
        batch: usize,
        objects: usize,
        frames: &[f32],
        masks: &[f32],
        boxes: &[f32],
        obj_valid: &[f32],
    ) -> Result<Predictions> {
        let (t, h, w) = self.dims();
        let err = self.run_error("monolithic");
        let head = self.head;
        let (fh, fw) = self.card.feature_size();
        if batch == 0 {
            // Never run B = 0: ONNX Runtime's LSTM aborts the process on an empty batch.
            return Ok(Predictions {
                logits: Vec::new(),
                attention: (head == Head::ObjectAttention).then(Vec::new),
                pixel_attention: (head == Head::PixelAttention).then(Vec::new),
            });
        }
        check_len(&err, "frames", frames, batch * t * 3 * h * w)?;
        check_len(&err, "masks", masks, batch * t * h * w)?;
        check_len(&err, "boxes", boxes, batch * t * objects * 4)?;
        check_len(&err, "obj_valid", obj_valid, batch * objects)?;
        let outputs = self
            .monolithic
            .run(ort::inputs![
                "frames" => TensorRef::from_array_view(([batch, t, 3, h, w], frames)).map_err(&err)?,
                "masks" => TensorRef::from_array_view(([batch, t, 1, h, w], masks)).map_err(&err)?,
                "boxes" => TensorRef::from_array_view(([batch, t, objects, 4], boxes)).map_err(&err)?,
                "obj_valid" => TensorRef::from_array_view(([batch, objects], obj_valid)).map_err(&err)?,
            ])
            .map_err(&err)?;
        let logits = read_logits(&outputs, batch).map_err(&err)?;
        let read = |name: &str, want: usize, shape: &str| -> Result<Vec<f32>> {
            let (_, values) = outputs[name].try_extract_tensor::<f32>().map_err(&err)?;
            if values.len() != want {
                return Err(err(ort::Error::new(format!(
                    "{name} has {} values, expected {shape} = {want}",
                    values.len()
                ))));
            }
            Ok(values.to_vec())
        };
        let attention = match head {
            Head::ObjectAttention => Some(read("attention", batch * objects, "B×N")?),
            _ => None,
        };
        let pixel_attention = match head {
            Head::PixelAttention => Some(read("pixel_attention", batch * t * fh * fw, "B×T×h×w")?),
            _ => None,
        };
        Ok(Predictions {
            logits,
            attention,
            pixel_attention,
        })
    }

    /// Runs the encoder on B frames: `frames` B×3×H×W, `masks` B×1×H×W.
    pub fn run_encoder(&mut self, batch: usize, frames: &[f32], masks: &[f32]) -> Result<Encoded> {
        let (_, h, w) = self.dims();
        let err = self.run_error("encoder");
        if batch == 0 {
            let c = self.card.feature_channels as usize;
            let (fh, fw) = self.card.feature_size();
            return Ok(Encoded {
                feature_maps: Vec::new(),
                ego_features: Vec::new(),
                channels: c,
                height: fh,
                width: fw,
            });
        }
        check_len(&err, "frame", frames, batch * 3 * h * w)?;
        check_len(&err, "mask", masks, batch * h * w)?;
        let split = self
            .split
            .as_mut()
            .ok_or_else(|| err(ort::Error::new("this model has no split pair")))?;
        let outputs = split
            .encoder
            .run(ort::inputs![
                "frame" => TensorRef::from_array_view(([batch, 3, h, w], frames)).map_err(&err)?,
                "mask" => TensorRef::from_array_view(([batch, 1, h, w], masks)).map_err(&err)?,
            ])
            .map_err(&err)?;
        let (shape, maps) = outputs["feature_map"]
            .try_extract_tensor::<f32>()
            .map_err(&err)?;
        let [_, c, fh, fw] = shape[..] else {
            return Err(err(ort::Error::new("feature_map is not rank 4")));
        };
        let (_, ego) = outputs["ego_feature"]
            .try_extract_tensor::<f32>()
            .map_err(&err)?;
        Ok(Encoded {
            feature_maps: maps.to_vec(),
            ego_features: ego.to_vec(),
            channels: c as usize,
            height: fh as usize,
            width: fw as usize,
        })
    }

    /// Runs the decoder: `feature_maps` B×T×C×h×w, `ego` B×T×C, `boxes` B×T×N×4,
    /// `obj_valid` B×N.
    #[allow(clippy::too_many_arguments)]
    pub fn run_decoder(
        &mut self,
        batch: usize,
        objects: usize,
        map_dims: (usize, usize, usize),
        feature_maps: &[f32],
        ego: &[f32],
        boxes: &[f32],
        obj_valid: &[f32],
    ) -> Result<Vec<[f32; 2]>> {
        let (t, _, _) = self.dims();
        let (c, fh, fw) = map_dims;
        let err = self.run_error("decoder");
        if batch == 0 {
            return Ok(Vec::new());
        }
        check_len(&err, "feature_maps", feature_maps, batch * t * c * fh * fw)?;
        check_len(&err, "ego_features", ego, batch * t * c)?;
        check_len(&err, "boxes", boxes, batch * t * objects * 4)?;
        check_len(&err, "obj_valid", obj_valid, batch * objects)?;
        let split = self
            .split
            .as_mut()
            .ok_or_else(|| err(ort::Error::new("this model has no split pair")))?;
        let outputs = split
            .decoder
            .run(ort::inputs![
                "feature_maps" => TensorRef::from_array_view(([batch, t, c, fh, fw], feature_maps)).map_err(&err)?,
                "ego_features" => TensorRef::from_array_view(([batch, t, c], ego)).map_err(&err)?,
                "boxes" => TensorRef::from_array_view(([batch, t, objects, 4], boxes)).map_err(&err)?,
                "obj_valid" => TensorRef::from_array_view(([batch, objects], obj_valid)).map_err(&err)?,
            ])
            .map_err(&err)?;
        read_logits(&outputs, batch).map_err(&err)
    }

    fn run_error(&self, graph: &'static str) -> impl Fn(ort::Error) -> EngineError + use<> {
        let name = self.card.name.clone();
        move |e| EngineError::Run {
            model: name.clone(),
            graph,
            reason: e.to_string(),
        }
    }

    /// (T, H, W) from the card.
    fn dims(&self) -> (usize, usize, usize) {
        (
            self.card.window.frames as usize,
            self.card.input.height as usize,
            self.card.input.width as usize,
        )
    }
}

fn check_len(
    err: &impl Fn(ort::Error) -> EngineError,
    name: &str,
    data: &[f32],
    want: usize,
) -> Result<()> {
    if data.len() == want {
        Ok(())
    } else {
        Err(err(ort::Error::new(format!(
            "input `{name}` has {} values, its shape needs {want}",
            data.len()
        ))))
    }
}

fn read_logits(
    outputs: &ort::session::SessionOutputs<'_>,
    batch: usize,
) -> ort::Result<Vec<[f32; 2]>> {
    let (_, values) = outputs["logits"].try_extract_tensor::<f32>()?;
    if values.len() != batch * 2 {
        return Err(ort::Error::new(format!(
            "logits has {} values, expected B×2 = {}",
            values.len(),
            batch * 2
        )));
    }
    Ok(values.chunks_exact(2).map(|p| [p[0], p[1]]).collect())
}

/// Reads, verifies and opens one graph; returns its path, session and SHA-256.
fn open_graph(
    runtime: &Runtime,
    card_path: &Path,
    graph: &GraphRef,
    kind: GraphKind,
    card: &ModelCard,
    head: Head,
    options: SessionOptions,
) -> Result<(PathBuf, Session, String)> {
    let (path, bytes) = card::read_verified(card_path, graph)?;
    let fail = |reason: String| EngineError::Model {
        path: path.clone(),
        reason,
    };
    let built = catch_unwind(AssertUnwindSafe(
        || -> std::result::Result<Session, String> {
            let mut builder = Session::builder(runtime.environment())
                .map_err(|e| e.to_string())?
                .with_optimization_level(GraphOptimizationLevel::Level3)
                .map_err(|e| e.to_string())?
                .with_intra_threads(options.intra_threads)
                .map_err(|e| e.to_string())?
                .with_config_entry(
                    "session.intra_op.allow_spinning",
                    if options.spin { "1" } else { "0" },
                )
                .map_err(|e| e.to_string())?;
            builder
                .commit_from_memory(&bytes)
                .map_err(|e| e.to_string())
        },
    ));
    let session = match built {
        Ok(Ok(session)) => session,
        Ok(Err(reason)) => return Err(fail(format!("not a loadable ONNX graph: {reason}"))),
        Err(panic) => {
            return Err(fail(format!(
                "ONNX Runtime panicked while loading: {}",
                panic_message(&panic)
            )));
        }
    };
    contract::check(&session, kind, card, &path, head)?;
    Ok((path, session, graph.sha256.to_ascii_lowercase()))
}
