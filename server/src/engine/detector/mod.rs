//! The object detector: a user's (or the shipped) ONNX detector run with ONNX Runtime on
//! frames, turned into `core` [`Detection`]s for the tracker (`docs/detector-contract.md`).
//!
//! Why this shape:
//! * Two layouts, because those are what exported detectors really have: Ultralytics'
//!   `[1, 4+C, N]` (boxes and sigmoided class scores before NMS) and the end-to-end
//!   `[1, N, 6]` (NMSed boxes, YOLOv10 / `nms=True` / RT-DETR style). Which one a graph has is
//!   read from its output shape and checked, with the class names (`names` metadata or
//!   [`DetectorConfig::names`]), once in [`Detector::load`]; a graph that passes cannot fail
//!   later for a shape reason, as with the driving model ([`super::contract`]).
//! * Everything but running the graph is Rust and pure: [`letterbox`] (Ultralytics' resize and
//!   padding, and the way back), [`decode`] (both layouts, NMS, the class → category map, the
//!   rider merge), [`metadata`] (Ultralytics' Python-literal metadata). The graph stays what
//!   Ultralytics exports, unmodified, and every step is unit-tested without ONNX Runtime.
//! * Fast enough for detector + tracker ≥ 30 frames/s on two cores at 320×180: the input buffer
//!   and the resize taps are kept between frames (every frame of a clip has one size), the
//!   letterbox is one pass with no allocation, and decoding reads the score rows contiguously.
//! * Its own error type, [`DetectorError`]: every message names the detector file and what it
//!   expected, because the file is usually one a user exported and pointed us at.

pub mod config;
pub mod decode;
pub mod letterbox;
pub mod metadata;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use causeway_core::{Category, Detection, ImageSize};
use image::RgbImage;
use ort::session::Session;
use ort::session::builder::GraphOptimizationLevel;
use ort::value::{TensorElementType, TensorRef, ValueType};
use serde::Serialize;

pub use config::{CategoryNames, DetectorConfig, RiderMerge};
use decode::{ClassMap, Postprocess};
pub use letterbox::Letterbox;
use letterbox::ResizePlan;

use super::card::sha256_hex;
use super::runtime::{Runtime, panic_message};

/// What went wrong, naming the detector file (or the config) and the reason.
#[derive(Debug, thiserror::Error)]
pub enum DetectorError {
    /// The [`DetectorConfig`] is inconsistent.
    #[error("detector config: {0}")]
    Config(String),
    /// The file is unreadable, not ONNX, or not a detector this contract accepts.
    #[error("detector {path}: {reason}")]
    Load { path: PathBuf, reason: String },
    /// Running a detector that loaded fine failed (or the image was unusable).
    #[error("detector {path}: {reason}")]
    Run { path: PathBuf, reason: String },
}

/// The output layout of a detector graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    /// `[1, 4+C, N]`: `cx, cy, w, h` in input pixels, then C sigmoided class scores; no NMS.
    Ultralytics,
    /// `[1, N, 6]`: `x1, y1, x2, y2, score, class` in input pixels, already NMSed.
    EndToEnd,
}

/// Where a value the detector uses came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// The graph itself (a static input size).
    Graph,
    /// The graph's `metadata_props` (`names`, `imgsz`).
    Metadata,
    /// [`DetectorConfig`] (`names`, `default_input`).
    Config,
}

/// What was loaded, for logs, provenance (`tracking.detector_sha256`) and the API.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DetectorInfo {
    pub path: PathBuf,
    /// Lower-case hex SHA-256 of the file's bytes (the bytes that were loaded).
    pub sha256: String,
    pub layout: Layout,
    pub input_name: String,
    pub output_name: String,
    /// The input tensor's width and height (what frames are letterboxed into).
    pub input: ImageSize,
    pub input_from: Source,
    /// Class names in class-index order.
    pub names: Vec<String>,
    pub names_from: Source,
    /// Per class: its category, `None` for a dropped class.
    pub categories: Vec<Option<Category>>,
    /// The names of the dropped classes, each once.
    pub dropped: Vec<String>,
    /// The metadata's `stride`, when present (informational).
    pub stride: Option<u32>,
    /// The metadata's `task`, when present (always `detect` for a loaded detector).
    pub task: Option<String>,
}

/// A loaded detector. [`Detector::detect`] takes `&mut self`: it reuses its input buffer, and
/// an ONNX Runtime session runs one call at a time.
pub struct Detector {
    session: Session,
    info: DetectorInfo,
    config: DetectorConfig,
    classes: ClassMap,
    post: Postprocess,
    input: Vec<f32>,
    plan: Option<ResizePlan>,
    lut: [f32; 256],
}

impl std::fmt::Debug for Detector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Detector")
            .field("info", &self.info)
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

impl Detector {
    /// Loads and checks a detector graph (`docs/detector-contract.md`). Every reason it can be
    /// refused is found here: unreadable or not ONNX, not one `[1, 3, H, W]` float input, an
    /// output in neither layout, no or inconsistent class names, no name that maps to a
    /// category, a `task` other than `detect`.
    pub fn load(
        runtime: &Runtime,
        path: &Path,
        config: DetectorConfig,
    ) -> Result<Self, DetectorError> {
        config.validate().map_err(DetectorError::Config)?;
        let fail = |reason: String| DetectorError::Load {
            path: path.to_owned(),
            reason,
        };
        let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read: {e}")))?;
        let sha256 = sha256_hex(&bytes);
        let session = open_session(runtime, &bytes, config.intra_threads).map_err(&fail)?;

        let facts = GraphFacts::of(&session).map_err(&fail)?;
        let plan = inspect(&facts, &config).map_err(&fail)?;
        let (classes, dropped) = config.class_map(&plan.names).map_err(&fail)?;
        if !dropped.is_empty() {
            tracing::info!(
                detector = %path.display(),
                dropped = %config::quoted(&dropped),
                "detector classes that map to no category are dropped"
            );
        }
        let info = DetectorInfo {
            path: path.to_owned(),
            sha256,
            layout: plan.layout,
            input_name: plan.input_name,
            output_name: plan.output_name,
            input: plan.input,
            input_from: plan.input_from,
            names: plan.names,
            names_from: plan.names_from,
            categories: classes.categories.clone(),
            dropped,
            stride: plan.stride,
            task: plan.task,
        };
        let post = config.postprocess(info.layout == Layout::EndToEnd);
        let input = vec![0.0; 3 * (info.input.width * info.input.height) as usize];
        Ok(Self {
            session,
            info,
            config,
            classes,
            post,
            input,
            plan: None,
            lut: letterbox::unit_lut(),
        })
    }

    pub fn info(&self) -> &DetectorInfo {
        &self.info
    }

    pub fn config(&self) -> &DetectorConfig {
        &self.config
    }

    /// The detections in one RGB image, in its own pixels, highest score first.
    pub fn detect(&mut self, image: &RgbImage) -> Result<Vec<Detection>, DetectorError> {
        let fail = |reason: String| DetectorError::Run {
            path: self.info.path.clone(),
            reason,
        };
        if image.width() == 0 || image.height() == 0 {
            return Err(fail(format!(
                "the image is empty ({}×{})",
                image.width(),
                image.height()
            )));
        }
        let input_size = (self.info.input.width, self.info.input.height);
        let plan = match self.plan.take() {
            Some(p) if p.letterbox().source == image.dimensions() => p,
            _ => ResizePlan::new(Letterbox::new(image.dimensions(), input_size)),
        };
        let letterbox = *plan.letterbox();
        letterbox::fill_input(image, &plan, &self.lut, &mut self.input).map_err(&fail)?;
        self.plan = Some(plan);

        let (w, h) = (input_size.0 as usize, input_size.1 as usize);
        let tensor = TensorRef::from_array_view(([1usize, 3, h, w], &self.input[..]))
            .map_err(|e| fail(e.to_string()))?;
        let outputs = self
            .session
            .run(ort::inputs![self.info.input_name.as_str() => tensor])
            .map_err(|e| fail(format!("running the graph failed: {e}")))?;
        let name = self.info.output_name.as_str();
        let value = outputs
            .get(name)
            .ok_or_else(|| fail(format!("the graph returned no output \"{name}\"")))?;
        let (shape, values) = value
            .try_extract_tensor::<f32>()
            .map_err(|e| fail(format!("output \"{name}\": {e}")))?;
        let classes = self.info.names.len();
        let candidates = match self.info.layout {
            Layout::Ultralytics => {
                if shape.len() != 3 || shape[0] != 1 || shape[1] != 4 + classes as i64 {
                    return Err(fail(format!(
                        "output \"{name}\" came back as {}; expected [1, {}, N]",
                        format_dims(shape, &[]),
                        4 + classes
                    )));
                }
                decode::decode_ultralytics(values, classes, self.config.score_threshold)
            }
            Layout::EndToEnd => {
                if shape.len() != 3 || shape[0] != 1 || shape[2] != 6 {
                    return Err(fail(format!(
                        "output \"{name}\" came back as {}; expected [1, N, 6]",
                        format_dims(shape, &[])
                    )));
                }
                decode::decode_end_to_end(values, classes, self.config.score_threshold)
            }
        }
        .map_err(|e| fail(format!("output \"{name}\": {e}")))?;
        drop(outputs);
        Ok(decode::postprocess(
            candidates,
            &self.classes,
            &self.post,
            &letterbox,
        ))
    }
}

fn open_session(runtime: &Runtime, bytes: &[u8], threads: usize) -> Result<Session, String> {
    let built = catch_unwind(AssertUnwindSafe(|| -> Result<Session, String> {
        Session::builder(runtime.environment())
            .map_err(|e| e.to_string())?
            .with_optimization_level(GraphOptimizationLevel::Level3)
            .map_err(|e| e.to_string())?
            .with_intra_threads(threads)
            .map_err(|e| e.to_string())?
            .with_config_entry("session.intra_op.allow_spinning", "0")
            .map_err(|e| e.to_string())?
            .commit_from_memory(bytes)
            .map_err(|e| e.to_string())
    }));
    match built {
        Ok(Ok(session)) => Ok(session),
        Ok(Err(reason)) => Err(format!("not an ONNX model ONNX Runtime can load: {reason}")),
        Err(panic) => Err(format!(
            "ONNX Runtime panicked while loading: {}",
            panic_message(&panic)
        )),
    }
}

/// One declared input or output, as far as the contract cares.
#[derive(Debug, Clone, PartialEq)]
struct TensorFacts {
    name: String,
    /// `None` when it is not a tensor.
    ty: Option<TensorElementType>,
    /// −1 for a dynamic dimension.
    dims: Vec<i64>,
    /// The dynamic dimensions' names, where the graph gives them.
    symbols: Vec<String>,
}

impl TensorFacts {
    fn of(name: &str, dtype: &ValueType) -> Self {
        match dtype {
            ValueType::Tensor {
                ty,
                shape,
                dimension_symbols,
            } => Self {
                name: name.to_owned(),
                ty: Some(*ty),
                dims: shape.to_vec(),
                symbols: dimension_symbols.to_vec(),
            },
            _ => Self {
                name: name.to_owned(),
                ty: None,
                dims: Vec::new(),
                symbols: Vec::new(),
            },
        }
    }

    fn describe(&self) -> String {
        let ty = match self.ty {
            Some(TensorElementType::Float32) => "float32".to_owned(),
            Some(TensorElementType::Float16) => "float16".to_owned(),
            Some(t) => format!("{t:?}").to_lowercase(),
            None => return "not a tensor".to_owned(),
        };
        format!("{ty} {}", format_dims(&self.dims, &self.symbols))
    }
}

/// `[1, 3, 640, 640]`; a dynamic dimension shows its name (`batch`) or `?`.
fn format_dims(dims: &[i64], symbols: &[String]) -> String {
    let parts: Vec<String> = dims
        .iter()
        .enumerate()
        .map(|(i, d)| {
            if *d >= 0 {
                d.to_string()
            } else {
                symbols
                    .get(i)
                    .filter(|s| !s.is_empty())
                    .cloned()
                    .unwrap_or_else(|| "?".into())
            }
        })
        .collect();
    format!("[{}]", parts.join(", "))
}

/// The raw `metadata_props` values the contract reads.
#[derive(Debug, Clone, Default, PartialEq)]
struct Metadata {
    names: Option<String>,
    imgsz: Option<String>,
    stride: Option<String>,
    task: Option<String>,
}

#[derive(Debug, Clone, PartialEq)]
struct GraphFacts {
    inputs: Vec<TensorFacts>,
    outputs: Vec<TensorFacts>,
    metadata: Metadata,
}

impl GraphFacts {
    fn of(session: &Session) -> Result<Self, String> {
        let meta = session
            .metadata()
            .map_err(|e| format!("cannot read its metadata: {e}"))?;
        Ok(Self {
            inputs: session
                .inputs()
                .iter()
                .map(|o| TensorFacts::of(o.name(), o.dtype()))
                .collect(),
            outputs: session
                .outputs()
                .iter()
                .map(|o| TensorFacts::of(o.name(), o.dtype()))
                .collect(),
            metadata: Metadata {
                names: meta.custom("names"),
                imgsz: meta.custom("imgsz"),
                stride: meta.custom("stride"),
                task: meta.custom("task"),
            },
        })
    }
}

/// What [`inspect`] found the graph to be.
#[derive(Debug, Clone, PartialEq)]
struct GraphPlan {
    layout: Layout,
    input_name: String,
    output_name: String,
    input: ImageSize,
    input_from: Source,
    names: Vec<String>,
    names_from: Source,
    stride: Option<u32>,
    task: Option<String>,
}

const EXPECTED_INPUT: &str = "one input float32 [1, 3, H, W] (RGB in [0, 1])";
const EXPECTED_OUTPUT: &str = "[1, 4+C, N] (Ultralytics) or [1, N, 6] (end-to-end)";

/// The contract's checks on a graph's declared inputs, outputs and metadata.
fn inspect(facts: &GraphFacts, config: &DetectorConfig) -> Result<GraphPlan, String> {
    let meta = &facts.metadata;
    let task = meta.task.as_deref().map(metadata::parse_task);
    if let Some(task) = &task
        && task != "detect"
    {
        return Err(format!(
            "its metadata says task \"{task}\"; only \"detect\" graphs are detectors"
        ));
    }

    // The input.
    let [input] = &facts.inputs[..] else {
        return Err(format!(
            "has {} inputs ({}); expected {EXPECTED_INPUT}",
            facts.inputs.len(),
            facts
                .inputs
                .iter()
                .map(|t| format!("\"{}\"", t.name))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    };
    let bad_input = || {
        format!(
            "input \"{}\" is {}; expected {EXPECTED_INPUT}",
            input.name,
            input.describe()
        )
    };
    if input.ty != Some(TensorElementType::Float32) {
        return Err(bad_input());
    }
    let [batch, channels, h, w] = input.dims[..] else {
        return Err(bad_input());
    };
    if !matches!(batch, 1 | -1) || !matches!(channels, 3 | -1) || h == 0 || w == 0 {
        return Err(bad_input());
    }
    let imgsz = match &meta.imgsz {
        Some(text) => Some(
            metadata::parse_imgsz(text)
                .map_err(|e| format!("its metadata `imgsz` {text:?} is unusable: {e}"))?,
        ),
        None => None,
    };
    let (input_size, input_from) = if h > 0 && w > 0 {
        (
            ImageSize {
                width: w as u32,
                height: h as u32,
            },
            Source::Graph,
        )
    } else {
        let (fallback, from) = match imgsz {
            Some((ih, iw)) => (
                ImageSize {
                    width: iw,
                    height: ih,
                },
                Source::Metadata,
            ),
            None => (config.default_input, Source::Config),
        };
        (
            ImageSize {
                width: if w > 0 { w as u32 } else { fallback.width },
                height: if h > 0 { h as u32 } else { fallback.height },
            },
            from,
        )
    };

    // The names (needed to tell the layouts apart when the shape alone cannot).
    let (names, names_from) = match (&config.names, &meta.names) {
        (Some(given), _) => (given.clone(), Source::Config),
        (None, Some(text)) => (
            metadata::parse_names(text).map_err(|e| {
                format!(
                    "its metadata `names` is not a list of class names ({e}); give them in DetectorConfig.names"
                )
            })?,
            Source::Metadata,
        ),
        (None, None) => {
            return Err(
                "has no class names: no `names` in its metadata and none given (DetectorConfig.names)"
                    .into(),
            );
        }
    };

    // The output: the first one (Ultralytics' `output0`).
    let Some(output) = facts.outputs.first() else {
        return Err(format!("has no outputs; expected {EXPECTED_OUTPUT}"));
    };
    let bad_output = || {
        if output.ty == Some(TensorElementType::Float32) {
            format!(
                "output \"{}\" has shape {}; expected {EXPECTED_OUTPUT}",
                output.name,
                format_dims(&output.dims, &output.symbols)
            )
        } else {
            format!(
                "output \"{}\" is {}; expected float32 {EXPECTED_OUTPUT}",
                output.name,
                output.describe()
            )
        }
    };
    if output.ty != Some(TensorElementType::Float32) {
        return Err(bad_output());
    }
    let [b, d1, d2] = output.dims[..] else {
        return Err(bad_output());
    };
    if !matches!(b, 1 | -1) {
        return Err(bad_output());
    }
    // A last axis of 6 is end-to-end, even when [1, 4+C, 6] would also fit: an Ultralytics
    // head has at least 21 anchors (strides 8, 16, 32 at 32×32), while an end-to-end graph
    // may well keep 4 + C boxes (the fixture keeps 7 for its 3 classes).
    let layout = if d2 == 6 {
        Layout::EndToEnd
    } else if d1 >= 5 {
        Layout::Ultralytics
    } else {
        return Err(bad_output());
    };
    if layout == Layout::Ultralytics && names.len() as i64 != d1 - 4 {
        return Err(format!(
            "has {} class names ({} {}) but output \"{}\" {} has 4+C rows with C = {}",
            names.len(),
            match names_from {
                Source::Config => "DetectorConfig.names:",
                _ => "metadata `names`:",
            },
            config::quoted(&names),
            output.name,
            format_dims(&output.dims, &output.symbols),
            d1 - 4
        ));
    }
    Ok(GraphPlan {
        layout,
        input_name: input.name.clone(),
        output_name: output.name.clone(),
        input: input_size,
        input_from,
        names,
        names_from,
        stride: meta.stride.as_deref().and_then(metadata::parse_stride),
        task,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tensor(name: &str, dims: &[i64]) -> TensorFacts {
        TensorFacts {
            name: name.into(),
            ty: Some(TensorElementType::Float32),
            dims: dims.to_vec(),
            symbols: vec![String::new(); dims.len()],
        }
    }

    fn facts(input: &[i64], output: &[i64], names: Option<&str>) -> GraphFacts {
        GraphFacts {
            inputs: vec![tensor("images", input)],
            outputs: vec![tensor("output0", output)],
            metadata: Metadata {
                names: names.map(Into::into),
                imgsz: None,
                stride: Some("32".into()),
                task: Some("detect".into()),
            },
        }
    }

    const COCO4: &str = "{0: 'person', 1: 'bicycle', 2: 'car', 3: 'dog'}";
    const OURS: &str = "{0: 'vehicle', 1: 'pedestrian', 2: 'cyclist'}";

    #[test]
    fn ultralytics_layout_from_a_static_graph() {
        let plan = inspect(
            &facts(&[1, 3, 192, 320], &[1, 8, 1260], Some(COCO4)),
            &DetectorConfig::default(),
        )
        .expect("a detector");
        assert_eq!(plan.layout, Layout::Ultralytics);
        assert_eq!(
            (plan.input, plan.input_from),
            (
                ImageSize {
                    width: 320,
                    height: 192
                },
                Source::Graph
            )
        );
        assert_eq!(plan.names, ["person", "bicycle", "car", "dog"]);
        assert_eq!(plan.stride, Some(32));
        assert_eq!(plan.task.as_deref(), Some("detect"));
    }

    #[test]
    fn end_to_end_layout_and_dynamic_sizes() {
        let mut f = facts(&[-1, 3, -1, -1], &[-1, 300, 6], Some(OURS));
        f.metadata.imgsz = Some("[256, 320]".into());
        let plan = inspect(&f, &DetectorConfig::default()).expect("a detector");
        assert_eq!(plan.layout, Layout::EndToEnd);
        assert_eq!(
            (plan.input, plan.input_from),
            (
                ImageSize {
                    width: 320,
                    height: 256
                },
                Source::Metadata
            )
        );
        f.metadata.imgsz = None;
        let plan = inspect(&f, &DetectorConfig::default()).expect("a detector");
        assert_eq!(
            (plan.input, plan.input_from),
            (
                ImageSize {
                    width: 320,
                    height: 192
                },
                Source::Config
            )
        );
        // [1, 7, 6] with 3 names fits both layouts: a last axis of 6 is end-to-end.
        let f = facts(&[1, 3, 64, 64], &[1, 7, 6], Some(OURS));
        let plan = inspect(&f, &DetectorConfig::default()).expect("a detector");
        assert_eq!(plan.layout, Layout::EndToEnd);
        let f = facts(&[1, 3, 64, 64], &[-1, -1, 6], Some(OURS));
        let plan = inspect(&f, &DetectorConfig::default()).expect("a detector");
        assert_eq!(plan.layout, Layout::EndToEnd);
        let f = facts(&[1, 3, 64, 64], &[1, 7, -1], Some(OURS));
        let plan = inspect(&f, &DetectorConfig::default()).expect("a detector");
        assert_eq!(plan.layout, Layout::Ultralytics);
    }

    #[test]
    fn wrong_shapes_are_refused_naming_the_tensor_and_the_expected_shape() {
        let err = inspect(
            &facts(&[1, 3, 192, 320], &[1, 10], Some(OURS)),
            &DetectorConfig::default(),
        )
        .expect_err("not a detector");
        assert_eq!(
            err,
            "output \"output0\" has shape [1, 10]; expected [1, 4+C, N] (Ultralytics) or [1, N, 6] (end-to-end)"
        );
        let mut f = facts(&[1, 3, 192, 320], &[1, 3, 7], Some(OURS));
        f.outputs[0].symbols = vec!["batch".into(), String::new(), String::new()];
        f.outputs[0].dims[0] = -1;
        let err = inspect(&f, &DetectorConfig::default()).expect_err("refused");
        assert!(err.contains("[batch, 3, 7]"), "{err}");

        let err = inspect(
            &facts(&[1, 5, 3, 192, 320], &[1, 7, 100], Some(OURS)),
            &DetectorConfig::default(),
        )
        .expect_err("5-D input");
        assert_eq!(
            err,
            "input \"images\" is float32 [1, 5, 3, 192, 320]; expected one input float32 [1, 3, H, W] (RGB in [0, 1])"
        );
        let mut f = facts(&[1, 3, 640, 640], &[1, 7, 8400], Some(OURS));
        f.inputs[0].ty = Some(TensorElementType::Float16);
        let err = inspect(&f, &DetectorConfig::default()).expect_err("half");
        assert!(err.contains("float16 [1, 3, 640, 640]"), "{err}");
        let mut f = facts(&[1, 3, 640, 640], &[1, 7, 8400], Some(OURS));
        f.inputs.push(tensor("orig_target_sizes", &[1, 2]));
        let err = inspect(&f, &DetectorConfig::default()).expect_err("two inputs");
        assert!(
            err.starts_with("has 2 inputs (\"images\", \"orig_target_sizes\")"),
            "{err}"
        );
        let mut f = facts(&[1, 3, 640, 640], &[1, 7, 8400], Some(OURS));
        f.outputs[0].ty = Some(TensorElementType::Int64);
        assert!(
            inspect(&f, &DetectorConfig::default())
                .expect_err("int output")
                .contains("int64 [1, 7, 8400]")
        );
    }

    #[test]
    fn names_must_exist_and_match_the_class_count() {
        let config = DetectorConfig::default();
        let err =
            inspect(&facts(&[1, 3, 192, 320], &[1, 7, 1260], None), &config).expect_err("no names");
        assert!(err.contains("no class names"), "{err}");
        let err = inspect(
            &facts(&[1, 3, 192, 320], &[1, 8, 1260], Some(OURS)),
            &config,
        )
        .expect_err("3 names, 4 classes");
        assert!(
            err.contains("has 3 class names") && err.contains("C = 4"),
            "{err}"
        );
        let err = inspect(
            &facts(&[1, 3, 192, 320], &[1, 7, 1260], Some("{0: 'a', 2: 'b'}")),
            &config,
        )
        .expect_err("bad names");
        assert!(err.contains("metadata `names`"), "{err}");
        // Given names win over (even unusable) metadata.
        let given = DetectorConfig {
            names: Some(vec!["car".into(), "person".into(), "bicycle".into()]),
            ..DetectorConfig::default()
        };
        let plan = inspect(
            &facts(&[1, 3, 192, 320], &[1, 7, 1260], Some("{0: 'a', 2: 'b'}")),
            &given,
        )
        .expect("given names");
        assert_eq!(plan.names_from, Source::Config);
    }

    #[test]
    fn other_tasks_are_refused() {
        let mut f = facts(&[1, 3, 640, 640], &[1, 116, 8400], Some(COCO4));
        f.metadata.task = Some("segment".into());
        let err = inspect(&f, &DetectorConfig::default()).expect_err("segmentation");
        assert!(err.contains("task \"segment\""), "{err}");
    }
}
