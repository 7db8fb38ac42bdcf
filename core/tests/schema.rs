//! `docs/dataset.schema.json` says what the serde types in core accept: realistic documents
//! validate, broken ones do not, and for every object the schema's `required` list is exactly
//! the set of keys serde cannot do without (and unknown keys are refused by both).

mod common;

use serde::de::DeserializeOwned;
use serde_json::{Value, json};

use causeway_core::{Clip, DatasetManifest, Detections};
use common::*;

fn schema() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/dataset.schema.json");
    let text = std::fs::read_to_string(path).expect("docs/dataset.schema.json is readable");
    serde_json::from_str(&text).expect("the schema is JSON")
}

/// The way `docs/dataset-format.md` tells the Python trainer to do it: the whole schema with a
/// root `$ref` to one of its `$defs`.
fn validator(def: &str) -> jsonschema::Validator {
    let mut schema = schema();
    schema
        .as_object_mut()
        .expect("the schema is an object")
        .insert("$ref".into(), json!(format!("#/$defs/{def}")));
    jsonschema::validator_for(&schema).expect("the schema compiles")
}

fn schema_errors(def: &str, instance: &Value) -> Vec<String> {
    validator(def)
        .iter_errors(instance)
        .map(|e| format!("{}: {e}", e.instance_path()))
        .collect()
}

fn to_value(v: &impl serde::Serialize) -> Value {
    serde_json::to_value(v).expect("serialise")
}

#[test]
fn the_hand_built_manifest_clips_and_detections_satisfy_the_schema() {
    let dataset = Dataset::valid();
    assert_eq!(
        schema_errors("manifest", &to_value(&dataset.manifest)),
        Vec::<String>::new()
    );
    for clip in &dataset.clips {
        assert_eq!(
            schema_errors("clip", &to_value(clip)),
            Vec::<String>::new(),
            "{}",
            clip.id
        );
    }
    for (_, dets) in &dataset.detections {
        assert_eq!(
            schema_errors("detections", &to_value(dets)),
            Vec::<String>::new()
        );
    }
}

#[test]
fn a_clip_without_its_optional_fields_satisfies_the_schema() {
    let mut clip = go_clip();
    clip.counterfactuals.clear();
    for f in &mut clip.frames {
        f.bev.clear();
    }
    let mut manifest = manifest();
    manifest.generator = None;
    assert_eq!(
        schema_errors("clip", &to_value(&clip)),
        Vec::<String>::new()
    );
    assert_eq!(
        schema_errors("manifest", &to_value(&manifest)),
        Vec::<String>::new()
    );
}

fn serde_accepts<T: DeserializeOwned>(v: &Value) -> bool {
    serde_json::from_value::<T>(v.clone()).is_ok()
}

/// Broken documents: serde refuses each, and so must the schema.
#[test]
fn documents_that_serde_refuses_the_schema_refuses_too() {
    let clip = to_value(&crossing_clip());
    let manifest = to_value(&manifest());
    let set = |doc: &Value, pointer: &str, value: Value| {
        let mut doc = doc.clone();
        *doc.pointer_mut(pointer).expect("the fixture has this path") = value;
        doc
    };
    let clip_cases = [
        ("a bad clip id", set(&clip, "/id", json!("a/b"))),
        (
            "an unknown scenario",
            set(&clip, "/scenario", json!("rain")),
        ),
        (
            "a three-number box",
            set(&clip, "/tracks/0/boxes/0/bbox", json!([1.0, 2.0, 3.0])),
        ),
        (
            "a negative track id",
            set(&clip, "/risk_objects/0", json!(-1)),
        ),
        (
            "a fractional frame index",
            set(&clip, "/frames/0/index", json!(0.5)),
        ),
        (
            "an unknown behaviour",
            set(&clip, "/frames/1/behaviour", json!("slow")),
        ),
        (
            "an unknown category",
            set(&clip, "/tracks/1/category", json!("truck")),
        ),
        (
            "a string speed",
            set(&clip, "/frames/0/ego/speed_mps", json!("fast")),
        ),
        (
            "a null counterfactual list",
            set(&clip, "/counterfactuals", Value::Null),
        ),
    ];
    for (what, doc) in clip_cases {
        assert!(!serde_accepts::<Clip>(&doc), "serde accepts {what}");
        assert!(
            !validator("clip").is_valid(&doc),
            "the schema accepts {what}"
        );
    }
    let manifest_cases = [
        ("another format", set(&manifest, "/format", json!("kitti"))),
        (
            "a split that is not a list",
            set(&manifest, "/splits/train", json!("clip-00001")),
        ),
        (
            "a negative seed",
            set(&manifest, "/generator/seed", json!(-7)),
        ),
        (
            "a width past u32",
            set(&manifest, "/image/width", json!(4294967296u64)),
        ),
    ];
    for (what, doc) in manifest_cases {
        // The format name is checked by the validator, not serde (a String field); the schema
        // pins it with `const`.
        if what != "another format" {
            assert!(
                !serde_accepts::<DatasetManifest>(&doc),
                "serde accepts {what}"
            );
        }
        assert!(
            !validator("manifest").is_valid(&doc),
            "the schema accepts {what}"
        );
    }
}

#[test]
fn an_explicit_null_for_an_optional_object_is_accepted_by_both() {
    let mut clip = to_value(&go_clip());
    clip["labelled_window"] = Value::Null;
    assert!(serde_accepts::<Clip>(&clip));
    assert!(
        validator("clip").is_valid(&clip),
        "{:?}",
        schema_errors("clip", &clip)
    );
}

/// For the object at `at` in `doc`: removing each key is refused by serde exactly when the
/// schema object at `schema_at` lists it as required; adding an unknown key is refused by both.
fn required_keys_match_serde<T: DeserializeOwned>(
    def: &str,
    doc: &Value,
    at: &str,
    schema_at: &str,
) {
    let schema = schema();
    let object_schema = schema.pointer(schema_at).expect("schema path exists");
    let required: Vec<&str> = object_schema["required"]
        .as_array()
        .map(|r| r.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    let keys: Vec<String> = doc
        .pointer(at)
        .and_then(Value::as_object)
        .expect("instance path is an object")
        .keys()
        .cloned()
        .collect();
    for key in &keys {
        let mut changed = doc.clone();
        changed
            .pointer_mut(at)
            .and_then(Value::as_object_mut)
            .expect("object")
            .remove(key);
        let serde_needs_it = !serde_accepts::<T>(&changed);
        assert_eq!(
            serde_needs_it,
            required.contains(&key.as_str()),
            "{at}/{key}: serde {} it, the schema {} it",
            if serde_needs_it {
                "requires"
            } else {
                "does not require"
            },
            if required.contains(&key.as_str()) {
                "requires"
            } else {
                "does not require"
            },
        );
        assert_eq!(
            validator(def).is_valid(&changed),
            !serde_needs_it,
            "{at}/{key}"
        );
    }
    for key in &required {
        assert!(
            keys.iter().any(|k| k == key),
            "{schema_at} requires {key}, which serde never writes"
        );
    }
    let mut extra = doc.clone();
    extra
        .pointer_mut(at)
        .and_then(Value::as_object_mut)
        .expect("object")
        .insert("zzz_unknown".into(), json!(1));
    assert!(
        !serde_accepts::<T>(&extra),
        "serde accepts an unknown key at {at}"
    );
    assert!(
        !validator(def).is_valid(&extra),
        "the schema accepts an unknown key at {at}"
    );
}

#[test]
fn every_manifest_object_has_the_same_required_keys_in_schema_and_serde() {
    let doc = to_value(&manifest());
    for (at, schema_at) in [
        ("", "/$defs/manifest"),
        ("/image", "/$defs/image_size"),
        ("/camera", "/$defs/camera"),
        ("/camera/intrinsics", "/$defs/camera/properties/intrinsics"),
        ("/camera/extrinsics", "/$defs/camera/properties/extrinsics"),
        ("/splits", "/$defs/splits"),
        ("/generator", "/$defs/generator"),
    ] {
        required_keys_match_serde::<DatasetManifest>("manifest", &doc, at, schema_at);
    }
}

#[test]
fn every_clip_object_has_the_same_required_keys_in_schema_and_serde() {
    let doc = to_value(&crossing_clip());
    for (at, schema_at) in [
        ("", "/$defs/clip"),
        ("/labelled_window", "/$defs/frame_range"),
        ("/frames/0", "/$defs/frame"),
        ("/frames/0/ego", "/$defs/frame/properties/ego"),
        ("/frames/0/bev/0", "/$defs/bev_agent"),
        ("/tracks/0", "/$defs/track"),
        ("/tracks/0/boxes/0", "/$defs/track/properties/boxes/items"),
        ("/counterfactuals/0", "/$defs/counterfactual"),
    ] {
        required_keys_match_serde::<Clip>("clip", &doc, at, schema_at);
    }
}

#[test]
fn every_detections_object_has_the_same_required_keys_in_schema_and_serde() {
    let doc = to_value(&crossing_detections());
    for (at, schema_at) in [
        ("", "/$defs/detections"),
        ("/frames/0", "/$defs/detections/properties/frames/items"),
        (
            "/frames/0/detections/0",
            "/$defs/detections/properties/frames/items/properties/detections/items",
        ),
    ] {
        required_keys_match_serde::<Detections>("detections", &doc, at, schema_at);
    }
}

#[test]
fn a_tracked_data_set_satisfies_the_schema() {
    let mut dataset = Dataset::valid();
    tracked(&mut dataset);
    dataset.manifest.tracking = Some(causeway_core::Tracking {
        detections: causeway_core::DetectionSource::Detector,
        detector: Some("causeway-detector-v1".into()),
        detector_sha256: Some("0".repeat(64)),
        tracker: "bytetrack".into(),
        config: json!({"track_high_thresh": 0.5}),
        source_dataset: "synth".into(),
    });
    assert_eq!(
        schema_errors("manifest", &to_value(&dataset.manifest)),
        Vec::<String>::new()
    );
    for clip in &dataset.clips {
        assert_eq!(schema_errors("clip", &to_value(clip)), Vec::<String>::new());
    }
}
