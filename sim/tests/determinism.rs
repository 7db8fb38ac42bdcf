//! Same seed and config → byte-identical data sets, whatever the thread count; a small data
//! set is a prefix of a large one.

mod common;

use causeway_sim::{GenerateOptions, generate};

/// Generates a data set on a dedicated rayon pool of `threads` threads.
fn generate_on(
    threads: usize,
    dir: &std::path::Path,
    clips: usize,
    seed: u64,
    opts: GenerateOptions,
) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| generate(dir, clips, seed, &common::small_config(), opts))
        .expect("generates");
}

#[test]
fn two_runs_on_different_thread_counts_give_byte_identical_datasets() {
    let a = tempfile::tempdir().expect("temp dir");
    let b = tempfile::tempdir().expect("temp dir");
    let opts = GenerateOptions {
        name: None,
        preview: true,
        detections: true,
        progress: false,
        test_only: false,
    };
    // One thread generates the clips in index order; three interleave them.
    generate_on(1, a.path(), 8, 42, opts.clone());
    generate_on(3, b.path(), 8, 42, opts);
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
fn a_small_dataset_is_a_prefix_of_a_large_one() {
    let small = tempfile::tempdir().expect("temp dir");
    let large = tempfile::tempdir().expect("temp dir");
    generate_on(2, small.path(), 4, 8, GenerateOptions::default());
    generate_on(2, large.path(), 13, 8, GenerateOptions::default());
    let fs = common::all_files(small.path());
    let fl = common::all_files(large.path());
    let clip_files: Vec<_> = fs.keys().filter(|p| p.starts_with("clips")).collect();
    assert!(clip_files.len() >= 4 * 2, "clip.json and frames of 4 clips");
    for path in clip_files {
        assert!(
            fl.get(path) == fs.get(path),
            "{} differs between the 4-clip and the 13-clip set",
            path.display()
        );
    }
    let scenarios_small = causeway_sim::dataset::assign_scenarios(4, 8, &common::small_config());
    let scenarios_large = causeway_sim::dataset::assign_scenarios(13, 8, &common::small_config());
    assert_eq!(scenarios_small[..], scenarios_large[..4]);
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
