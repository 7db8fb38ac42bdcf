//! A generated data set follows the contract: it validates, every split holds every scenario.

mod common;

use causeway_core::Scenario;
use causeway_sim::{GenerateOptions, generate};

#[test]
fn a_generated_dataset_passes_the_validator() {
    let cfg = common::small_config();
    let dir = tempfile::tempdir().expect("temp dir");
    let summary = generate(
        dir.path(),
        14,
        3,
        &cfg,
        GenerateOptions {
            detections: true,
            ..Default::default()
        },
    )
    .expect("generates");
    assert_eq!(summary.clips, 14);
    let frames = cfg.clip.frames as usize;
    assert_eq!(summary.frames, 14 * frames);
    let report = causeway_core::validate::validate_dataset(dir.path());
    assert!(report.is_ok(), "{:#?}", report.problems);
    let det = causeway_core::io::read_detections(dir.path(), &causeway_sim::clip::clip_id(0))
        .expect("detections readable");
    assert_eq!(det.frames.len(), frames);
    // The summary's stop statistics count what was written.
    let written: Vec<causeway_core::Clip> = (0..14)
        .map(|i| {
            causeway_core::io::read_clip(dir.path(), &causeway_sim::clip::clip_id(i))
                .expect("clip readable")
        })
        .collect();
    let windows: Vec<_> = written.iter().filter_map(|c| c.labelled_window).collect();
    assert_eq!(summary.stops.stop_clips, windows.len());
    assert_eq!(
        summary.stops.end_on_last_frame,
        windows
            .iter()
            .filter(|w| w.end as usize == frames - 1)
            .count()
    );
    assert!(summary.stops.resumed <= summary.stops.full_stops);
    assert!(summary.stops.full_stops <= summary.stops.stop_clips);
}

#[test]
fn every_split_holds_every_scenario() {
    let cfg = causeway_sim::SimConfig::default();
    let scenarios = causeway_sim::dataset::assign_scenarios(700, 7, &cfg);
    let splits = causeway_sim::dataset::split(&scenarios);
    for (name, ids) in [
        ("train", &splits.train),
        ("val", &splits.val),
        ("test", &splits.test),
    ] {
        for s in Scenario::SIMULATED {
            let has = ids.iter().any(|id| {
                let i: usize = id
                    .as_str()
                    .trim_start_matches("clip-")
                    .parse()
                    .expect("numbered id");
                scenarios[i] == s
            });
            assert!(has, "{name} has {}", s.as_str());
        }
    }
    assert_eq!(
        splits.train.len() + splits.val.len() + splits.test.len(),
        700
    );
}

/// `--test-only` (the sealed final test) changes the manifest's splits and nothing else: the
/// same clips, every one in `test`, and every other file byte for byte what a standard set has.
#[test]
fn a_test_only_set_is_the_standard_set_with_every_clip_in_test() {
    let cfg = common::small_config();
    let (standard, test_only) = (
        tempfile::tempdir().expect("temp dir"),
        tempfile::tempdir().expect("temp dir"),
    );
    for (dir, test_only) in [(&standard, false), (&test_only, true)] {
        let opts = GenerateOptions {
            test_only,
            ..Default::default()
        };
        generate(dir.path(), 21, 5, &cfg, opts).expect("generates");
        let report = causeway_core::validate::validate_dataset(dir.path());
        assert!(report.is_ok(), "{:#?}", report.problems);
    }
    let read = |dir: &tempfile::TempDir| {
        causeway_core::io::read_manifest(dir.path()).expect("manifest readable")
    };
    let (a, b) = (read(&standard), read(&test_only));
    assert!(!a.splits.train.is_empty() && !a.splits.val.is_empty());
    assert!(b.splits.train.is_empty() && b.splits.val.is_empty());
    let mut all: Vec<_> = [a.splits.train, a.splits.val, a.splits.test.clone()].concat();
    all.sort();
    assert_eq!(b.splits.test, all);
    assert_ne!(
        a.splits.test, all,
        "the standard set holds clips back from test"
    );

    let files = |dir: &tempfile::TempDir| -> Vec<(std::path::PathBuf, Vec<u8>)> {
        let mut out = Vec::new();
        let mut stack = vec![dir.path().to_path_buf()];
        while let Some(d) = stack.pop() {
            for entry in std::fs::read_dir(&d).expect("read a directory") {
                let path = entry.expect("a directory entry").path();
                if path.is_dir() {
                    stack.push(path);
                } else if path.file_name() != Some(std::ffi::OsStr::new("dataset.json")) {
                    let bytes = std::fs::read(&path).expect("read a file");
                    out.push((
                        path.strip_prefix(dir.path())
                            .expect("under the set")
                            .to_path_buf(),
                        bytes,
                    ));
                }
            }
        }
        out.sort();
        out
    };
    let (fa, fb) = (files(&standard), files(&test_only));
    assert!(fa.len() > 21, "clips and frames were written");
    assert!(fa == fb, "a clip file differs between the two sets");
}

#[test]
fn a_non_empty_output_directory_is_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("keep.txt"), "mine").expect("write");
    let err = generate(
        dir.path(),
        1,
        0,
        &common::small_config(),
        GenerateOptions::default(),
    )
    .expect_err("refused");
    assert!(format!("{err:#}").contains("not empty"), "{err:#}");
    assert!(dir.path().join("keep.txt").exists(), "nothing was deleted");
}

/// The two benchmarks of one seed are other clips, so they are named apart: both can be
/// imported into one database (a data set is found by name, and other content under a taken
/// name is refused). Benchmark v2 keeps the name it always had.
#[test]
fn benchmark_v2_and_v3_of_one_seed_have_different_names() {
    use causeway_sim::Generation;
    let mut config = causeway_sim::SimConfig::default();
    let scenarios = causeway_sim::dataset::assign_scenarios(14, 7, &config);
    let v2 = causeway_sim::dataset::manifest(7, &config, &scenarios);
    config.generation = Generation::V3;
    let v3 = causeway_sim::dataset::manifest(7, &config, &scenarios);
    assert_eq!(v2.name, "causeway-sim-seed7");
    assert_eq!(v3.name, "causeway-sim-v3-seed7");
}

/// A set drawn under another configuration carries that configuration's label beside the
/// seed, so it never takes the default set's name; a label with characters a name should not
/// hold is tidied, and one with nothing left falls back to the seed-only name.
#[test]
fn a_set_under_another_configuration_is_named_after_it() {
    use causeway_sim::Generation;
    use causeway_sim::dataset::dataset_name_under_config;
    assert_eq!(
        dataset_name_under_config(99, Generation::V3, "shifted"),
        "causeway-sim-v3-shifted-seed99"
    );
    assert_eq!(
        dataset_name_under_config(98, Generation::V2, "shifted wide.v2"),
        "causeway-sim-shifted-wide-v2-seed98"
    );
    assert_eq!(
        dataset_name_under_config(5, Generation::V3, "..."),
        "causeway-sim-v3-seed5"
    );
}

/// The name asked for is the one the manifest carries; one that is blank or holds a slash is
/// refused before a frame is drawn, naming the name.
#[test]
fn generate_writes_the_name_it_is_given_and_refuses_a_bad_one() {
    let cfg = common::small_config();
    let dir = tempfile::tempdir().expect("temp dir");
    generate(
        dir.path(),
        2,
        4,
        &cfg,
        GenerateOptions {
            name: Some("dusk-camera-seed4".to_string()),
            ..Default::default()
        },
    )
    .expect("generates");
    let manifest = causeway_core::io::read_manifest(dir.path()).expect("manifest");
    assert_eq!(manifest.name, "dusk-camera-seed4");
    for bad in ["", "  ", "a/b", " padded"] {
        let out = tempfile::tempdir().expect("temp dir");
        let err = generate(
            out.path(),
            2,
            4,
            &cfg,
            GenerateOptions {
                name: Some(bad.to_string()),
                ..Default::default()
            },
        )
        .expect_err("refused");
        assert!(format!("{err:#}").contains("data set name"), "{err:#}");
        let written = std::fs::read_dir(out.path()).expect("read dir").count();
        assert_eq!(written, 0, "nothing drawn for the bad name {bad:?}");
    }
}

/// What a card records as its training data's generator names the benchmark back, for every
/// generation the simulator draws; anything else names none.
#[test]
fn a_generator_string_names_its_benchmark() {
    use causeway_sim::Generation;
    use causeway_sim::dataset::{benchmark_of_generator, generator_version_of};
    for generation in [Generation::V2, Generation::V3] {
        let recorded = format!("causeway-sim {}", generator_version_of(generation));
        assert_eq!(
            benchmark_of_generator(&recorded),
            Some(generation.as_str()),
            "{recorded}"
        );
    }
    assert_eq!(benchmark_of_generator("causeway-sim 0.1.0+v3"), Some("v3"));
    for other in [
        "causeway-sim 0.1.0",
        "bdd100k 1.0+v2",
        "causeway-sim 0.1.0+vx",
        "",
    ] {
        assert_eq!(benchmark_of_generator(other), None, "{other:?}");
    }
}
