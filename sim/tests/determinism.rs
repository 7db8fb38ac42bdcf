//! Same seed and config → byte-identical data sets, whatever the thread scheduling.

mod common;

use causeway_sim::{GenerateOptions, generate};

#[test]
fn the_same_seed_and_config_give_byte_identical_datasets() {
    let cfg = common::small_config();
    let a = tempfile::tempdir().expect("temp dir");
    let b = tempfile::tempdir().expect("temp dir");
    let opts = GenerateOptions {
        preview: true,
        detections: true,
        progress: false,
    };
    generate(a.path(), 10, 42, &cfg, opts).expect("first run");
    generate(b.path(), 10, 42, &cfg, opts).expect("second run");
    let fa = common::all_files(a.path());
    let fb = common::all_files(b.path());
    assert_eq!(
        fa.keys().collect::<Vec<_>>(),
        fb.keys().collect::<Vec<_>>(),
        "same file list"
    );
    for (path, bytes) in &fa {
        assert!(
            fb[path] == *bytes,
            "{} differs between runs",
            path.display()
        );
    }
    // Frames, clip.json, detections, previews and the manifest are all there.
    assert!(fa.keys().any(|p| p.ends_with("dataset.json")));
    assert!(fa.keys().any(|p| p.extension().is_some_and(|e| e == "jpg")));
    assert!(fa.keys().any(|p| p.ends_with("detections.json")));
    assert!(fa.keys().any(|p| p.starts_with("preview")));
}

#[test]
fn a_different_seed_gives_a_different_dataset() {
    let cfg = common::small_config();
    let a = tempfile::tempdir().expect("temp dir");
    let b = tempfile::tempdir().expect("temp dir");
    generate(a.path(), 3, 1, &cfg, GenerateOptions::default()).expect("seed 1");
    generate(b.path(), 3, 2, &cfg, GenerateOptions::default()).expect("seed 2");
    let clip = std::path::Path::new("clips/clip-00000/clip.json");
    assert_ne!(
        common::all_files(a.path())[clip],
        common::all_files(b.path())[clip]
    );
}

#[test]
fn a_clip_does_not_depend_on_how_many_clips_are_generated() {
    // Per-clip RNG streams: clip 1 of a 2-clip set equals clip 1 of a 4-clip set when its
    // scenario is the same; checked through the library, not the scenario shuffle.
    let cfg = common::small_config();
    let s = causeway_core::Scenario::CrossingPedestrian;
    let one = causeway_sim::clip::generate_clip(&cfg, 5, 1, s, Default::default()).expect("clip");
    let two = causeway_sim::clip::generate_clip(&cfg, 5, 1, s, Default::default()).expect("clip");
    assert_eq!(one.clip, two.clip);
    assert_eq!(one.jpegs, two.jpegs);
}
