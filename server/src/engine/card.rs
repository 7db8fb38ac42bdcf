//! The model card (`NAME.card.json`, `docs/model-contract.md`): the only description of a model
//! the engine trusts. Read leniently (unknown fields such as `metrics` or `training_data` are
//! kept as free JSON, because the trainer adds to them), checked strictly where the engine
//! depends on a value: sizes, the class order and the normalisation.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use sha2::{Digest, Sha256};

use super::error::{EngineError, Result};

#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ModelCard {
    pub name: String,
    #[serde(default)]
    pub variant: Option<String>,
    pub input: InputSize,
    pub window: WindowSpec,
    pub normalisation: Normalisation,
    pub class_order: Vec<String>,
    #[serde(default)]
    pub opset: Option<u32>,
    pub feature_stride: u32,
    pub feature_channels: u32,
    pub graphs: Graphs,
    #[serde(default)]
    pub outputs: Vec<String>,
    /// The pixel-attention baseline's causality test (models with a `pixel_attention` output).
    #[serde(default)]
    pub causality_test: Option<CausalityTest>,
    /// Everything else (training data, command, metrics), kept for provenance displays.
    #[serde(flatten)]
    pub extra: serde_json::Map<String, serde_json::Value>,
}

/// Which objects the pixel-attention baseline puts to the causality test: those whose box, in
/// the window's last frame, covers a feature-map cell whose attention reaches the threshold.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct CausalityTest {
    pub attention_threshold: f32,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub struct InputSize {
    pub width: u32,
    pub height: u32,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct WindowSpec {
    pub frames: u32,
    /// The frame rate windows were sampled at in training (`null` when the trainer did not
    /// record it).
    #[serde(default)]
    pub fps: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct Normalisation {
    pub scale: f32,
    pub mean: [f32; 3],
    pub std: [f32; 3],
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Graphs {
    pub monolithic: GraphRef,
    #[serde(default)]
    pub encoder: Option<GraphRef>,
    #[serde(default)]
    pub decoder: Option<GraphRef>,
}

#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
pub struct GraphRef {
    /// File name relative to the card's directory.
    pub file: String,
    /// Lower-case hex SHA-256 of the file's bytes.
    pub sha256: String,
}

impl ModelCard {
    /// Reads and checks a card file.
    pub fn read(path: &Path) -> Result<Self> {
        let fail = |reason: String| EngineError::Card {
            path: path.to_owned(),
            reason,
        };
        let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read: {e}")))?;
        let card: ModelCard =
            serde_json::from_slice(&bytes).map_err(|e| fail(format!("invalid model card: {e}")))?;
        card.check().map_err(fail)?;
        Ok(card)
    }

    fn check(&self) -> std::result::Result<(), String> {
        if self.input.width == 0 || self.input.height == 0 {
            return Err("input.width and input.height must be positive".into());
        }
        if self.window.frames == 0 {
            return Err("window.frames must be positive".into());
        }
        if self
            .window
            .fps
            .is_some_and(|fps| fps.is_nan() || fps <= 0.0)
        {
            return Err("window.fps must be positive".into());
        }
        if self.class_order != ["go", "stop"] {
            return Err(format!(
                "class_order must be [\"go\", \"stop\"] (the contract), found {:?}",
                self.class_order
            ));
        }
        let n = &self.normalisation;
        if !(n.scale.is_finite() && n.scale > 0.0)
            || n.std.iter().any(|s| !(s.is_finite() && *s > 0.0))
        {
            return Err("normalisation.scale and every normalisation.std must be positive".into());
        }
        if let Some(test) = &self.causality_test
            && !(0.0..=1.0).contains(&test.attention_threshold)
        {
            return Err(format!(
                "causality_test.attention_threshold must be in [0, 1], found {}",
                test.attention_threshold
            ));
        }
        if self.feature_stride == 0 || self.feature_channels == 0 {
            return Err("feature_stride and feature_channels must be positive".into());
        }
        if self.graphs.encoder.is_some() != self.graphs.decoder.is_some() {
            return Err(
                "graphs.encoder and graphs.decoder come as a pair: give both or neither".into(),
            );
        }
        for graph in self.graph_refs() {
            if graph.1.file.contains('/') || graph.1.file.contains('\\') || graph.1.file == ".." {
                return Err(format!(
                    "graphs.{}.file must be a file name next to the card",
                    graph.0
                ));
            }
            if graph.1.sha256.len() != 64 || !graph.1.sha256.bytes().all(|b| b.is_ascii_hexdigit())
            {
                return Err(format!(
                    "graphs.{}.sha256 is not a 64-digit hex SHA-256",
                    graph.0
                ));
            }
        }
        Ok(())
    }

    fn graph_refs(&self) -> impl Iterator<Item = (&'static str, &GraphRef)> {
        [
            Some(("monolithic", &self.graphs.monolithic)),
            self.graphs.encoder.as_ref().map(|g| ("encoder", g)),
            self.graphs.decoder.as_ref().map(|g| ("decoder", g)),
        ]
        .into_iter()
        .flatten()
    }

    /// Feature-map size (h, w) the encoder produces: input size / stride, rounded up like a
    /// stride-s convolution stack with padding.
    pub fn feature_size(&self) -> (usize, usize) {
        let s = self.feature_stride;
        (
            self.input.height.div_ceil(s) as usize,
            self.input.width.div_ceil(s) as usize,
        )
    }
}

/// The card that belongs to a graph: `NAME.onnx` → `NAME.card.json`; a `.card.json` path is
/// taken as is.
pub fn card_path_for(model: &Path) -> PathBuf {
    let name = model
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    if name.ends_with(".card.json") {
        return model.to_owned();
    }
    let stem = name.strip_suffix(".onnx").unwrap_or(&name);
    model.with_file_name(format!("{stem}.card.json"))
}

/// A graph file's bytes, checked against the card's SHA-256. Reading once and hashing the same
/// bytes that are then loaded means the hash is of what actually runs.
pub fn read_verified(card_path: &Path, graph: &GraphRef) -> Result<(PathBuf, Vec<u8>)> {
    let dir = card_path.parent().unwrap_or_else(|| Path::new("."));
    let path = dir.join(&graph.file);
    let bytes = std::fs::read(&path).map_err(|e| EngineError::Model {
        path: path.clone(),
        reason: format!("cannot read (named by {}): {e}", card_path.display()),
    })?;
    let actual = sha256_hex(&bytes);
    if !actual.eq_ignore_ascii_case(&graph.sha256) {
        return Err(EngineError::Card {
            path: card_path.to_owned(),
            reason: format!(
                "sha256 mismatch for {}: the card says {}, the file is {actual}",
                path.display(),
                graph.sha256
            ),
        });
    }
    Ok((path, bytes))
}

pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
