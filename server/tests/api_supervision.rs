//! Issue 28: `GET /api/models` names what each served model was trained with, from its card:
//! a real `causeway serve` child on a free loopback port, a fresh SQLite file, the shipped
//! reference and pixel-attention models through the real ONNX Runtime.

mod api_support;

use api_support::*;
use serde_json::Value;

fn shipped(name: &str) -> String {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../models")
        .join(name)
        .to_str()
        .expect("utf-8")
        .to_owned()
}

#[tokio::test]
async fn the_model_list_names_the_reference_as_simulator_supervised_and_the_pixel_model_as_weak() {
    let store = Store::new();
    let pixel = shipped("causeway-synth-v2-pixel.onnx");
    let server = Server::start(&store, &["--model", &pixel]);
    let s = server.local_session().await;
    let models = server.get_json(&s, "/api/models").await;
    let by_name = |name: &str| -> Value {
        models
            .as_array()
            .expect("a list")
            .iter()
            .find(|m| m["name"] == name)
            .unwrap_or_else(|| panic!("no {name} in {models}"))
            .clone()
    };
    let reference = by_name("causeway-synth-v2");
    assert_eq!(reference["served"], true);
    assert_eq!(
        reference["supervision"],
        "simulator-supervised (counterfactual records)"
    );
    let pixel = by_name("causeway-synth-v2-pixel");
    assert_eq!(pixel["served"], true);
    assert_eq!(
        pixel["supervision"],
        "weakly supervised (go/stop only); no intervention"
    );
    // What the explorer decodes: core's own type, read back from the words.
    let decoded: Vec<causeway_core::api::ModelInfo> =
        serde_json::from_value(models.clone()).expect("ModelInfo bodies");
    assert!(
        decoded
            .iter()
            .any(|m| m.supervision.is_upper_bound() && m.name == "causeway-synth-v2")
    );
}

/// The v2 and v3 models of one seed were trained on different clips under a similar name: the
/// model list says which benchmark each one was trained on.
#[tokio::test]
async fn the_model_list_says_which_benchmark_each_model_was_trained_on() {
    let store = Store::new();
    let v3 = shipped("causeway-synth-v3.onnx");
    let v2 = shipped("causeway-synth-v2.onnx");
    let server = Server::start(&store, &["--model", &v3, "--model", &v2]);
    let s = server.local_session().await;
    let models = server.get_json(&s, "/api/models").await;
    let summary = |name: &str| -> String {
        models
            .as_array()
            .expect("a list")
            .iter()
            .find(|m| m["name"] == name)
            .unwrap_or_else(|| panic!("no {name} in {models}"))["summary"]
            .as_str()
            .expect("a summary")
            .to_owned()
    };
    assert!(
        summary("causeway-synth-v3").ends_with("(benchmark v3)"),
        "{}",
        summary("causeway-synth-v3")
    );
    assert!(
        summary("causeway-synth-v2").ends_with("(benchmark v2)"),
        "{}",
        summary("causeway-synth-v2")
    );
}

#[tokio::test]
async fn the_openapi_document_describes_supervision_as_words() {
    let store = Store::new();
    let server = Server::start(&store, &[]);
    let s = server.local_session().await;
    let doc = server.get_json(&s, "/api/openapi.json").await;
    let property = &doc["components"]["schemas"]["ModelInfo"]["properties"]["supervision"];
    assert_eq!(property["type"], "string", "{property}");
    assert!(
        property["description"]
            .as_str()
            .is_some_and(|d| d.contains("simulator-supervised")),
        "{property}"
    );
}
