//! A wrong model file is refused when it loads, with the file and the reason — never later.

mod engine_support;

use std::path::{Path, PathBuf};

use causeway::engine::card::sha256_hex;
use causeway::engine::{Engine, EngineError, EngineOptions};
use engine_support::{reference_model, runtime};

/// A copy of the reference model's files in a temporary directory, with its card as JSON to
/// edit.
struct ModelCopy {
    dir: tempfile::TempDir,
    card: serde_json::Value,
}

impl ModelCopy {
    fn new() -> Self {
        let source = reference_model();
        let source_dir = source.parent().expect("models dir");
        let dir = tempfile::tempdir().expect("temp dir");
        let card_path = source_dir.join("causeway-synth-v2.card.json");
        let card: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&card_path).expect("card")).expect("card JSON");
        for role in ["monolithic", "encoder", "decoder"] {
            let file = card["graphs"][role]["file"].as_str().expect("graph file");
            std::fs::copy(source_dir.join(file), dir.path().join(file)).expect("copy graph");
        }
        Self { dir, card }
    }

    fn path(&self, file: &str) -> PathBuf {
        self.dir.path().join(file)
    }

    fn write_card(&self) -> PathBuf {
        let path = self.path("causeway-synth-v2.card.json");
        std::fs::write(&path, serde_json::to_vec_pretty(&self.card).expect("JSON"))
            .expect("write card");
        self.path("causeway-synth-v2.onnx")
    }

    fn set_graph(&mut self, role: &str, file: &str) {
        let sha = sha256_hex(&std::fs::read(self.path(file)).expect("graph bytes"));
        self.card["graphs"][role]["file"] = file.into();
        self.card["graphs"][role]["sha256"] = sha.into();
    }
}

fn load(path: &Path) -> EngineError {
    Engine::load(&runtime(), path, EngineOptions::default()).expect_err("must be refused")
}

#[test]
fn the_unchanged_copy_loads_so_the_failures_below_are_the_edits() {
    let copy = ModelCopy::new();
    let path = copy.write_card();
    let engine = Engine::load(&runtime(), &path, EngineOptions::default()).expect("loads");
    assert!(engine.model().has_split_pair());
    assert_eq!(engine.model().sha256().len(), 64);
}

#[test]
fn a_text_file_renamed_onnx_is_refused_as_not_an_onnx_graph() {
    let mut copy = ModelCopy::new();
    std::fs::write(copy.path("causeway-synth-v2.onnx"), "this is not a model\n").expect("write");
    copy.set_graph("monolithic", "causeway-synth-v2.onnx");
    let err = load(&copy.write_card());
    let message = err.to_string();
    assert!(matches!(err, EngineError::Model { .. }), "{message}");
    assert!(
        message.contains("causeway-synth-v2.onnx"),
        "names the file: {message}"
    );
    assert!(
        message.contains("not a loadable ONNX graph"),
        "says why: {message}"
    );
}

#[test]
fn a_graph_with_the_wrong_inputs_is_refused_naming_the_missing_input() {
    let mut copy = ModelCopy::new();
    // The encoder is a real ONNX graph, but its inputs are `frame` and `mask`.
    copy.set_graph("monolithic", "causeway-synth-v2.encoder.onnx");
    copy.write_card();
    let err = load(&copy.path("causeway-synth-v2.card.json"));
    let message = err.to_string();
    assert!(
        message.contains("causeway-synth-v2.encoder.onnx"),
        "names the file: {message}"
    );
    assert!(message.contains("ONNX contract"), "{message}");
    assert!(message.contains("missing input `frames`"), "{message}");
}

#[test]
fn a_split_pair_listed_the_wrong_way_round_is_refused() {
    let mut copy = ModelCopy::new();
    copy.set_graph("encoder", "causeway-synth-v2.decoder.onnx");
    copy.set_graph("decoder", "causeway-synth-v2.encoder.onnx");
    let message = load(&copy.write_card()).to_string();
    assert!(message.contains("encoder graph"), "{message}");
    assert!(message.contains("missing input `frame`"), "{message}");
}

#[test]
fn a_card_with_the_wrong_sha256_is_refused() {
    let mut copy = ModelCopy::new();
    copy.card["graphs"]["decoder"]["sha256"] = "0".repeat(64).into();
    let err = load(&copy.write_card());
    let message = err.to_string();
    assert!(matches!(err, EngineError::Card { .. }), "{message}");
    assert!(message.contains("sha256 mismatch"), "{message}");
    assert!(
        message.contains("causeway-synth-v2.decoder.onnx"),
        "{message}"
    );
}

#[test]
fn a_model_without_its_card_is_refused() {
    let copy = ModelCopy::new();
    let message = load(&copy.path("causeway-synth-v2.onnx")).to_string();
    assert!(message.contains("causeway-synth-v2.card.json"), "{message}");
    assert!(message.contains("not found"), "{message}");
}

#[test]
fn a_card_that_breaks_the_contract_is_refused_with_the_field() {
    let mut copy = ModelCopy::new();
    copy.card["class_order"] = serde_json::json!(["stop", "go"]);
    let message = load(&copy.write_card()).to_string();
    assert!(message.contains("class_order"), "{message}");

    let mut copy = ModelCopy::new();
    copy.card["input"]["width"] = 161.into();
    let message = load(&copy.write_card()).to_string();
    assert!(
        message.contains("axis 4") && message.contains("161"),
        "a card that disagrees with the graph: {message}"
    );
}

#[test]
fn the_feature_operator_needs_the_split_pair() {
    let mut copy = ModelCopy::new();
    copy.card["graphs"]
        .as_object_mut()
        .expect("graphs")
        .remove("encoder");
    copy.card["graphs"]
        .as_object_mut()
        .expect("graphs")
        .remove("decoder");
    let path = copy.write_card();
    let mut engine =
        Engine::load(&runtime(), &path, EngineOptions::default()).expect("monolithic only loads");
    let clip = engine_support::prepared(&engine);
    let err = engine
        .window(&clip, 2, causeway_core::Operator::Feature)
        .expect_err("feature without split pair");
    assert!(err.to_string().contains("split pair"), "{err}");
    // The pixel operators still work, window by window.
    engine
        .timeline(&clip, causeway_core::Operator::ConvMask)
        .expect("conv-mask without split pair");
}
