//! The graph side of the ONNX contract (`docs/model-contract.md`), checked once when a model
//! loads: every expected input and output by name, element type and rank, and every fixed
//! dimension the card determines. A graph that passes cannot fail later for a shape reason,
//! so inference errors are about the data, not the model.

use std::path::Path;

use ort::session::Session;
use ort::value::{TensorElementType, ValueType};

use super::card::ModelCard;
use super::error::{EngineError, Result};

/// One dimension of a tensor as the contract states it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dim {
    /// Any size (B, N, and sizes the card does not fix).
    Any,
    /// Must be this size when the graph declares it statically.
    Fixed(i64),
}

#[derive(Debug, Clone)]
pub struct TensorSpec {
    pub name: &'static str,
    pub dims: Vec<Dim>,
}

/// Which of the three graphs a file is meant to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GraphKind {
    Monolithic,
    Encoder,
    Decoder,
}

impl GraphKind {
    pub fn as_str(self) -> &'static str {
        match self {
            GraphKind::Monolithic => "monolithic",
            GraphKind::Encoder => "encoder",
            GraphKind::Decoder => "decoder",
        }
    }
}

/// The inputs and outputs the contract requires of a graph kind under this card.
pub fn spec(kind: GraphKind, card: &ModelCard) -> (Vec<TensorSpec>, Vec<TensorSpec>) {
    use Dim::{Any, Fixed};
    let t = Fixed(i64::from(card.window.frames));
    let h = Fixed(i64::from(card.input.height));
    let w = Fixed(i64::from(card.input.width));
    let c = Fixed(i64::from(card.feature_channels));
    let s = |name, dims: &[Dim]| TensorSpec {
        name,
        dims: dims.to_vec(),
    };
    match kind {
        GraphKind::Monolithic => (
            vec![
                s("frames", &[Any, t, Fixed(3), h, w]),
                s("masks", &[Any, t, Fixed(1), h, w]),
                s("boxes", &[Any, t, Any, Fixed(4)]),
                s("obj_valid", &[Any, Any]),
            ],
            vec![s("logits", &[Any, Fixed(2)])],
        ),
        GraphKind::Encoder => (
            vec![
                s("frame", &[Any, Fixed(3), h, w]),
                s("mask", &[Any, Fixed(1), h, w]),
            ],
            vec![
                s("feature_map", &[Any, c, Any, Any]),
                s("ego_feature", &[Any, c]),
            ],
        ),
        GraphKind::Decoder => (
            vec![
                s("feature_maps", &[Any, t, c, Any, Any]),
                s("ego_features", &[Any, t, c]),
                s("boxes", &[Any, t, Any, Fixed(4)]),
                s("obj_valid", &[Any, Any]),
            ],
            vec![s("logits", &[Any, Fixed(2)])],
        ),
    }
}

/// What a monolithic graph returns besides its logits, as the card's `outputs` names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Head {
    /// Logits only: the intervention models.
    Logits,
    /// `attention` [B, N]: the object-level attention selector (Wang et al.).
    ObjectAttention,
    /// `pixel_attention` [B, T, h, w]: the pixel-attention + causality-test baseline (Kim &
    /// Canny), one weight per feature-map cell and frame.
    PixelAttention,
}

impl Head {
    /// The head a card's `outputs` declare.
    pub fn of(card: &ModelCard) -> Self {
        if card.outputs.iter().any(|o| o == "pixel_attention") {
            Head::PixelAttention
        } else if card.outputs.iter().any(|o| o == "attention") {
            Head::ObjectAttention
        } else {
            Head::Logits
        }
    }

    /// The extra output's contract under this card, if the head has one.
    pub fn spec(self, card: &ModelCard) -> Option<TensorSpec> {
        let (h, w) = card.feature_size();
        match self {
            Head::Logits => None,
            Head::ObjectAttention => Some(TensorSpec {
                name: "attention",
                dims: vec![Dim::Any, Dim::Any],
            }),
            Head::PixelAttention => Some(TensorSpec {
                name: "pixel_attention",
                dims: vec![
                    Dim::Any,
                    Dim::Fixed(i64::from(card.window.frames)),
                    Dim::Fixed(h as i64),
                    Dim::Fixed(w as i64),
                ],
            }),
        }
    }
}

/// Checks a loaded session against the contract. Extra inputs are refused (the engine could
/// not feed them); extra outputs are allowed (they are simply not fetched).
pub fn check(
    session: &Session,
    kind: GraphKind,
    card: &ModelCard,
    path: &Path,
    head: Head,
) -> Result<()> {
    let fail = |reason: String| EngineError::Model {
        path: path.to_owned(),
        reason: format!(
            "does not match the ONNX contract for the {} graph (docs/model-contract.md): {reason}",
            kind.as_str()
        ),
    };
    let (inputs, mut outputs) = spec(kind, card);
    outputs.extend(head.spec(card));
    let declared_inputs: Vec<(&str, &ValueType)> = session
        .inputs()
        .iter()
        .map(|o| (o.name(), o.dtype()))
        .collect();
    let declared_outputs: Vec<(&str, &ValueType)> = session
        .outputs()
        .iter()
        .map(|o| (o.name(), o.dtype()))
        .collect();

    for spec in &inputs {
        check_one(spec, &declared_inputs, "input").map_err(fail)?;
    }
    for (name, _) in &declared_inputs {
        if !inputs.iter().any(|s| s.name == *name) {
            return Err(fail(format!(
                "unexpected input `{name}` (expected exactly {})",
                names(&inputs)
            )));
        }
    }
    for spec in &outputs {
        check_one(spec, &declared_outputs, "output").map_err(fail)?;
    }
    Ok(())
}

fn names(specs: &[TensorSpec]) -> String {
    specs
        .iter()
        .map(|s| format!("`{}`", s.name))
        .collect::<Vec<_>>()
        .join(", ")
}

fn check_one(
    spec: &TensorSpec,
    declared: &[(&str, &ValueType)],
    role: &str,
) -> std::result::Result<(), String> {
    let Some((_, dtype)) = declared.iter().find(|(name, _)| *name == spec.name) else {
        return Err(format!(
            "missing {role} `{}` (the graph has {})",
            spec.name,
            declared
                .iter()
                .map(|(n, _)| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    };
    let ValueType::Tensor { ty, shape, .. } = dtype else {
        return Err(format!("{role} `{}` is not a tensor", spec.name));
    };
    if *ty != TensorElementType::Float32 {
        return Err(format!(
            "{role} `{}` is {ty:?}, expected float32",
            spec.name
        ));
    }
    if shape.len() != spec.dims.len() {
        return Err(format!(
            "{role} `{}` has rank {}, expected {}",
            spec.name,
            shape.len(),
            spec.dims.len()
        ));
    }
    for (axis, (have, want)) in shape.iter().zip(&spec.dims).enumerate() {
        if let Dim::Fixed(want) = want
            && *have >= 0
            && have != want
        {
            return Err(format!(
                "{role} `{}` has size {have} on axis {axis}, the card implies {want}",
                spec.name
            ));
        }
    }
    Ok(())
}
