//! The on-disk format written by `core::io` reads back to the same values, byte-stable.

mod common;

use causeway_core::io;
use common::*;

#[test]
fn a_dataset_written_with_core_io_reads_back_equal() {
    let dataset = Dataset::valid();
    let dir = dataset.write();
    let root = dir.path();
    assert_eq!(
        io::read_manifest(root).expect("read manifest"),
        dataset.manifest
    );
    for clip in &dataset.clips {
        assert_eq!(&io::read_clip(root, &clip.id).expect("read clip"), clip);
    }
    for (clip, dets) in &dataset.detections {
        assert_eq!(
            &io::read_detections(root, clip).expect("read detections"),
            dets
        );
    }
}

#[test]
fn writing_what_was_read_gives_the_same_bytes() {
    let dataset = Dataset::valid();
    let first = dataset.write();
    let read_back = Dataset {
        manifest: io::read_manifest(first.path()).expect("read manifest"),
        clips: dataset
            .clips
            .iter()
            .map(|c| io::read_clip(first.path(), &c.id).expect("read clip"))
            .collect(),
        detections: dataset.detections.clone(),
    };
    let second = read_back.write();
    for file in [
        "dataset.json",
        "clips/clip-00001/clip.json",
        "clips/clip-00002/clip.json",
    ] {
        let a = std::fs::read(first.path().join(file)).expect("first copy");
        let b = std::fs::read(second.path().join(file)).expect("second copy");
        assert!(a == b, "{file} differs after a read/write round trip");
    }
}

#[test]
fn optional_fields_are_left_out_when_empty_and_read_back_as_empty() {
    let dataset = Dataset::valid();
    let dir = dataset.write();
    let text =
        std::fs::read_to_string(dir.path().join("clips/clip-00002/clip.json")).expect("read");
    // The go clip has no labelled window: the key is absent, not null.
    assert!(!text.contains("labelled_window"), "{text}");
    let mut clip = go_clip();
    clip.counterfactuals.clear();
    for f in &mut clip.frames {
        f.bev.clear();
    }
    let json = serde_json::to_string(&clip).expect("serialise");
    assert!(
        !json.contains("counterfactuals") && !json.contains("\"bev\""),
        "{json}"
    );
    let back: causeway_core::Clip = serde_json::from_str(&json).expect("parse");
    assert_eq!(back, clip);
}
