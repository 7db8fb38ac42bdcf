//! `causeway track` against the real binary: a simulated data set with noisy detections in, a
//! contract-valid tracked data set out whose labels still name their own tracks; bad input
//! refused by name with nothing written.

mod import_fixtures;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use causeway_core::{DetectionSource, io};
use causeway_sim::{GenerateOptions, SimConfig};
use import_fixtures::{causeway, stderr, stdout};

/// One small simulated data set with noisy detections, made once per test binary and copied
/// by the tests that edit it.
fn simulated() -> &'static Path {
    static DIR: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &DIR.get_or_init(|| {
        let dir = tempfile::tempdir().expect("temporary directory");
        let root = dir.path().join("sim");
        causeway_sim::generate(
            &root,
            10,
            9_101,
            &SimConfig::default(),
            GenerateOptions {
                name: None,
                preview: false,
                detections: true,
                progress: false,
                test_only: false,
            },
        )
        .expect("simulate");
        (dir, root)
    })
    .1
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("create the copy");
    for entry in std::fs::read_dir(from).expect("read a directory") {
        let entry = entry.expect("a directory entry");
        let target = to.join(entry.file_name());
        if entry.path().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).expect("copy a file");
        }
    }
}

/// Nothing named after `out`, nor any hidden staging directory, is left beside it.
fn assert_nothing_written(out: &Path) {
    assert!(!out.exists(), "{} was created", out.display());
    let parent = out.parent().expect("a parent");
    let leftovers: Vec<_> = std::fs::read_dir(parent)
        .expect("read the parent")
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().contains(".partial-"))
        .map(|e| e.path())
        .collect();
    assert!(leftovers.is_empty(), "left behind: {leftovers:?}");
}

#[test]
fn tracking_the_detections_makes_a_valid_data_set_whose_labels_keep_their_own_tracks() {
    let input = simulated();
    let work = tempfile::tempdir().expect("temporary directory");
    let out = work.path().join("tracked");
    let run = causeway(
        work.path(),
        &[
            "track",
            input.to_str().expect("utf-8 path"),
            "--out",
            out.to_str().expect("utf-8 path"),
            "--from-detections",
        ],
    );
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(stdout(&run).contains("10 clips"), "{}", stdout(&run));

    let report = causeway::cli::validate::validate(&out, true);
    assert!(report.is_ok(), "{:?}", report.problems);

    let before = io::read_manifest(input).expect("input manifest");
    let after = io::read_manifest(&out).expect("output manifest");
    assert_eq!(after.version, causeway_core::FORMAT_VERSION);
    assert_eq!(after.splits, before.splits);
    assert_eq!(after.name, format!("{}+detections", before.name));
    let tracking = after.tracking.as_ref().expect("the tracking provenance");
    assert_eq!(tracking.detections, DetectionSource::Detections);
    assert_eq!(tracking.source_dataset, before.name);

    let mut tracker_boxes = 0;
    for id in before.splits.all() {
        let original = io::read_clip(input, id).expect("input clip");
        let tracked = io::read_clip(&out, id).expect("output clip");
        let truth = tracked
            .ground_truth
            .as_ref()
            .expect("the ground truth kept apart");
        assert_eq!(truth.tracks, original.tracks, "clip {id}");
        assert_eq!(tracked.risk_objects, original.risk_objects);
        assert_eq!(tracked.counterfactuals, original.counterfactuals);
        assert_eq!(tracked.frames, original.frames);
        assert!(!tracked.tracks_are_labelled());
        for track in &tracked.tracks {
            for b in &track.boxes {
                let score = b
                    .score
                    .expect("a tracker box carries its detection's score");
                assert!((0.0..=1.0).contains(&score));
                tracker_boxes += 1;
            }
        }
        // The frames are there (linked or copied), so the data set stands on its own.
        for frame in &tracked.frames {
            assert!(io::clip_dir(&out, id).join(&frame.image).is_file());
        }
        assert!(io::read_detections(&out, id).is_ok(), "clip {id}");
    }
    assert!(tracker_boxes > 0, "the tracker made no box at all");

    // `causeway import` takes it unchanged, and the store gives the ground truth back.
    let db = work.path().join("causeway.db");
    let import = causeway(
        work.path(),
        &[
            "import",
            out.to_str().expect("utf-8 path"),
            "--db",
            db.to_str().expect("utf-8 path"),
        ],
    );
    assert!(import.status.success(), "{}", stderr(&import));
    let rt = import_fixtures::runtime();
    rt.block_on(async {
        let store = causeway::db::Db::open(&db).await.expect("open the store");
        let clips = causeway::db::clips::list(store.pool(), None, None)
            .await
            .expect("list clips");
        for summary in &clips {
            let loaded = causeway::db::clips::load_clip(store.pool(), summary.key)
                .await
                .expect("load a clip")
                .expect("the clip exists");
            let on_disk = io::read_clip(&out, &summary.id).expect("the clip on disk");
            assert_eq!(loaded.clip, on_disk, "clip {} round-trips", summary.id);
        }
        store.close().await;
    });
}

#[test]
fn a_detections_file_with_a_box_outside_the_image_is_refused_and_nothing_is_written() {
    let work = tempfile::tempdir().expect("temporary directory");
    let input = work.path().join("sim");
    copy_dir(simulated(), &input);
    let manifest = io::read_manifest(&input).expect("manifest");
    let id = manifest.splits.all().next().expect("a clip").clone();
    let mut detections = io::read_detections(&input, &id).expect("detections");
    let first = detections
        .frames
        .iter_mut()
        .find(|f| !f.detections.is_empty())
        .expect("a frame with a detection");
    first.detections[0].bbox[2] = manifest.image.width as f32 + 50.0;
    io::write_detections(&input, &id, &detections).expect("write the broken detections");

    let out = work.path().join("tracked");
    let run = causeway(
        work.path(),
        &[
            "track",
            input.to_str().expect("utf-8 path"),
            "--out",
            out.to_str().expect("utf-8 path"),
            "--from-detections",
        ],
    );
    assert!(!run.status.success());
    let err = stderr(&run);
    assert!(
        err.contains(&format!("clips/{id}/detections.json")) && err.contains("outside the image"),
        "{err}"
    );
    assert!(err.contains("nothing was written"), "{err}");
    assert_nothing_written(&out);
}

#[test]
fn a_graph_that_is_not_a_detector_is_refused_by_name_and_nothing_is_written() {
    let work = tempfile::tempdir().expect("temporary directory");
    let out = work.path().join("tracked");
    let driving_model = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/causeway-synth-v2.onnx"
    );
    let run = causeway(
        work.path(),
        &[
            "track",
            simulated().to_str().expect("utf-8 path"),
            "--out",
            out.to_str().expect("utf-8 path"),
            "--detector",
            driving_model,
        ],
    );
    assert!(!run.status.success());
    let err = stderr(&run);
    assert!(err.contains("causeway-synth-v2.onnx"), "{err}");
    assert!(
        err.contains("expected"),
        "the message names what was expected: {err}"
    );
    assert_nothing_written(&out);
}

#[test]
fn an_output_directory_that_is_not_empty_is_left_alone() {
    let work = tempfile::tempdir().expect("temporary directory");
    let out = work.path().join("tracked");
    std::fs::create_dir_all(&out).expect("create --out");
    std::fs::write(out.join("keep.txt"), b"mine").expect("a file of the user's");
    let run = causeway(
        work.path(),
        &[
            "track",
            simulated().to_str().expect("utf-8 path"),
            "--out",
            out.to_str().expect("utf-8 path"),
            "--from-detections",
        ],
    );
    assert!(!run.status.success());
    assert!(stderr(&run).contains("not empty"), "{}", stderr(&run));
    assert_eq!(
        std::fs::read(out.join("keep.txt")).expect("the file is still there"),
        b"mine"
    );
    assert_eq!(std::fs::read_dir(&out).expect("read --out").count(), 1);
}

#[test]
fn evaluate_scores_tracked_boxes_by_iou_and_reports_tracking_side_by_side() {
    let input = simulated();
    let work = tempfile::tempdir().expect("temporary directory");
    let out = work.path().join("tracked");
    let db = work.path().join("causeway.db");
    let path = |p: &Path| p.to_str().expect("utf-8 path").to_owned();
    let run = causeway(
        work.path(),
        &[
            "track",
            &path(input),
            "--out",
            &path(&out),
            "--from-detections",
        ],
    );
    assert!(run.status.success(), "{}", stderr(&run));
    for dir in [input, out.as_path()] {
        let import = causeway(work.path(), &["import", &path(dir), "--db", &path(&db)]);
        assert!(import.status.success(), "{}", stderr(&import));
    }
    let source = io::read_manifest(input).expect("manifest").name;
    let tracked = format!("{source}+detections");
    // No model results are stored: the baselines alone make the table.
    let evaluate = causeway(
        work.path(),
        &[
            "evaluate",
            "--db",
            &path(&db),
            "--split",
            "train",
            "--dataset",
            &source,
            "--dataset",
            &tracked,
            "--json",
        ],
    );
    assert!(evaluate.status.success(), "{}", stderr(&evaluate));
    let tables: Vec<causeway_core::table::Table> =
        serde_json::from_str(&stdout(&evaluate)).expect("an array of tables");
    assert_eq!(tables.len(), 2);
    assert_eq!(tables[0].dataset, source);
    assert!(
        tables[0].tracking.is_none(),
        "ground-truth tracks have no tracking section"
    );
    let section = tables[1]
        .tracking
        .as_ref()
        .expect("the tracker's data set is judged");
    let all = &section.all;
    assert!(all.gt_dets > 0 && all.pred_dets > 0, "{all:?}");
    for value in [all.hota, all.mota, all.idf1] {
        let v = value.expect("defined with boxes on both sides");
        assert!(v.is_finite() && v <= 1.0, "{all:?}");
    }
    // On ground-truth tracks a box either is the risk object's or is far from it, so the
    // thresholds agree; on a tracker's boxes they part: Acc@0.75 falls below Acc@0.5.
    let largest = |t: &causeway_core::table::Table| {
        t.methods
            .iter()
            .find(|m| m.method == "largest")
            .expect("the largest-box baseline")
            .scenarios
            .values()
            .filter_map(|m| Some((m.acc_50?, m.acc_75?)))
            .collect::<Vec<_>>()
    };
    assert!(
        !largest(&tables[0]).is_empty(),
        "the split has scored samples"
    );
    assert!(
        largest(&tables[0]).iter().all(|(a, b)| a == b),
        "{:?}",
        largest(&tables[0])
    );
    assert!(
        largest(&tables[1]).iter().any(|(a, b)| b < a),
        "{:?}",
        largest(&tables[1])
    );
    // The baselines that read the simulator's state by track id cannot run on a tracker's.
    let names = |t: &causeway_core::table::Table| {
        t.methods
            .iter()
            .map(|m| m.method.clone())
            .collect::<Vec<_>>()
    };
    assert!(names(&tables[0]).contains(&"ttc".to_owned()));
    assert!(
        tables[1].methods.iter().all(|m| !m.oracle_state),
        "{:?}",
        names(&tables[1])
    );
    // The text form prints the sources side by side.
    let text = causeway(
        work.path(),
        &[
            "evaluate",
            "--db",
            &path(&db),
            "--split",
            "train",
            "--dataset",
            &source,
            "--dataset",
            &tracked,
        ],
    );
    let text = stdout(&text);
    assert!(
        text.contains("tracker on detections") && text.contains("HOTA"),
        "{text}"
    );
}
