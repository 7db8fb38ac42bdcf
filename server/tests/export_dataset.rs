//! `causeway export --format dataset` on the real binary and a real SQLite file: reviewers'
//! labels become the exported clips' ground truth (also on footage that had none), the result
//! passes `causeway validate`, and `models/` takes one training step on it unchanged.
//!
//! The training step needs `models/.venv` (`scripts/setup train`); it fails, never skips,
//! when the venv is missing.

mod import_fixtures;

use std::path::{Path, PathBuf};

use causeway::db::{self, Db};
use causeway_core::api::{LabelCause, LabelState};
use causeway_core::{Behaviour, Cause, ClipId, FrameRange, Scenario, Split, TrackId, io};
use causeway_sim::{GenerateOptions, SimConfig};
use import_fixtures::{causeway, run_ok, stderr};

fn simulate(root: &Path, clips: usize, seed: u64) {
    causeway_sim::generate(
        root,
        clips,
        seed,
        &SimConfig::default(),
        GenerateOptions {
            name: None,
            preview: false,
            detections: false,
            progress: false,
            test_only: false,
        },
    )
    .expect("simulate");
}

/// Rewrites a simulated data set as footage nobody labelled (version 3): no cause, no
/// behaviour, no window, no risk objects, no counterfactuals, no ego, no bird's-eye view, no
/// camera — what `causeway ingest` writes for a video without a speed log.
fn strip_to_footage(root: &Path, name: &str) {
    let mut manifest = io::read_manifest(root).expect("read the manifest");
    manifest.name = name.to_owned();
    manifest.camera = None;
    manifest.generator = None;
    for id in manifest.splits.all() {
        let mut clip = io::read_clip(root, id).expect("read a clip");
        clip.scenario = Scenario::Footage;
        clip.cause = None;
        clip.labelled_window = None;
        clip.risk_objects.clear();
        clip.counterfactuals.clear();
        for f in &mut clip.frames {
            f.behaviour = None;
            f.ego = None;
            f.bev.clear();
        }
        io::write_clip(root, &clip).expect("write a clip");
    }
    io::write_manifest(root, &manifest).expect("write the manifest");
}

async fn label(db: &Db, dataset: &str, clip: &ClipId, state: LabelState) {
    let saved = db::reviews::save_label(db.pool(), dataset, clip, &state, 0, "ana")
        .await
        .expect("save a label");
    assert!(
        matches!(saved, db::reviews::Saved::Saved(_)),
        "the label was not saved: {saved:?}"
    );
}

fn state(cause: LabelCause, risk: &[u32], window: Option<FrameRange>) -> LabelState {
    LabelState {
        risk_objects: risk.iter().map(|&t| TrackId(t)).collect(),
        cause,
        window,
        ambiguous: false,
        comment: String::new(),
    }
}

#[test]
fn reviewed_footage_exports_with_the_reviewers_labels_as_its_ground_truth() {
    let home = tempfile::tempdir().expect("temporary directory");
    let root = home.path().join("footage");
    simulate(&root, 6, 4_242);
    strip_to_footage(&root, "my-drive");
    let db_path = home.path().join("causeway.db");
    let db_arg = db_path.to_str().expect("utf-8 path");
    run_ok(
        home.path(),
        &["import", root.to_str().expect("utf-8 path"), "--db", db_arg],
    );

    let manifest = io::read_manifest(&root).expect("manifest");
    let ids: Vec<ClipId> = manifest.splits.all().cloned().collect();
    let first = io::read_clip(&root, &ids[0]).expect("a clip");
    let track = first.tracks[0].id;
    let window = FrameRange { start: 4, end: 9 };
    db::block_on(async {
        let db = Db::open(&db_path).await.expect("open the store");
        label(
            &db,
            "my-drive",
            &ids[0],
            state(LabelCause::Object, &[track.0], Some(window)),
        )
        .await;
        label(&db, "my-drive", &ids[1], state(LabelCause::None, &[], None)).await;
    })
    .expect("runtime");

    let out = home.path().join("reviewed");
    let printed = run_ok(
        home.path(),
        &[
            "export",
            "--format",
            "dataset",
            "--out",
            out.to_str().expect("utf-8 path"),
            "--db",
            db_arg,
        ],
    );
    assert!(
        printed.contains("exported 2 reviewed clips")
            && printed.contains("4 clips without a review"),
        "{printed}"
    );
    run_ok(
        home.path(),
        &["validate", out.to_str().expect("utf-8 path")],
    );

    let exported = io::read_manifest(&out).expect("exported manifest");
    assert_eq!(exported.name, "my-drive-reviewed");
    assert_eq!(exported.splits.all().count(), 2);
    let stopped = io::read_clip(&out, &ids[0]).expect("the labelled clip");
    assert_eq!(stopped.cause, Some(Cause::Object));
    assert_eq!(stopped.risk_objects, vec![track]);
    assert_eq!(stopped.labelled_window, Some(window));
    for f in &stopped.frames {
        let expected = if window.contains(f.index) {
            Behaviour::Stop
        } else {
            Behaviour::Go
        };
        assert_eq!(f.behaviour, Some(expected), "frame {}", f.index);
        assert!(
            out.join("clips")
                .join(ids[0].as_str())
                .join(&f.image)
                .is_file(),
            "frame {} was not written",
            f.index
        );
    }
    let went = io::read_clip(&out, &ids[1]).expect("the clip labelled 'nothing'");
    assert_eq!(went.cause, Some(Cause::None));
    assert!(
        went.frames
            .iter()
            .all(|f| f.behaviour == Some(Behaviour::Go))
    );
    assert!(!out.join("clips").join(ids[2].as_str()).exists());
}

#[test]
fn a_reviewer_who_disagrees_with_the_simulator_wins_and_the_story_it_contradicts_is_dropped() {
    let home = tempfile::tempdir().expect("temporary directory");
    let root = home.path().join("sim");
    simulate(&root, 8, 77);
    let db_path = home.path().join("causeway.db");
    let db_arg = db_path.to_str().expect("utf-8 path");
    run_ok(
        home.path(),
        &["import", root.to_str().expect("utf-8 path"), "--db", db_arg],
    );
    let manifest = io::read_manifest(&root).expect("manifest");
    let clips: Vec<_> = manifest
        .splits
        .all()
        .map(|id| io::read_clip(&root, id).expect("a clip"))
        .collect();
    let object_clip = clips
        .iter()
        .find(|c| c.cause == Some(Cause::Object) && c.risk_objects.len() == 1)
        .expect("an object clip");
    let other_clip = clips
        .iter()
        .find(|c| c.id != object_clip.id && c.cause == Some(Cause::Object))
        .expect("a second object clip");
    db::block_on(async {
        let db = Db::open(&db_path).await.expect("open the store");
        // Agrees with the data set: kept as it is, counterfactuals and all.
        let agree = state(
            LabelCause::Object,
            &object_clip
                .risk_objects
                .iter()
                .map(|t| t.0)
                .collect::<Vec<_>>(),
            None,
        );
        label(&db, &manifest.name, &object_clip.id, agree).await;
        // Says a light stopped the driver: no longer a scripted object scene.
        label(
            &db,
            &manifest.name,
            &other_clip.id,
            state(LabelCause::TrafficLight, &[], None),
        )
        .await;
    })
    .expect("runtime");
    let out = home.path().join("reviewed");
    run_ok(
        home.path(),
        &[
            "export",
            "--out",
            out.to_str().expect("utf-8 path"),
            "--db",
            db_arg,
        ],
    );
    run_ok(
        home.path(),
        &["validate", out.to_str().expect("utf-8 path")],
    );
    let kept = io::read_clip(&out, &object_clip.id).expect("the agreeing clip");
    assert_eq!(kept.scenario, object_clip.scenario);
    assert_eq!(kept.counterfactuals, object_clip.counterfactuals);
    assert_eq!(kept.frames, object_clip.frames);
    let changed = io::read_clip(&out, &other_clip.id).expect("the disagreeing clip");
    assert_eq!(changed.cause, Some(Cause::TrafficLight));
    assert_eq!(changed.scenario, Scenario::Footage);
    assert!(changed.risk_objects.is_empty() && changed.counterfactuals.is_empty());

    // Nothing is written over an existing data set, and nothing half-written is left.
    let again = causeway(
        home.path(),
        &[
            "export",
            "--out",
            out.to_str().expect("utf-8 path"),
            "--db",
            db_arg,
        ],
    );
    assert!(!again.status.success());
    assert!(
        stderr(&again).contains("exists and is not empty"),
        "{}",
        stderr(&again)
    );
}

#[test]
fn an_export_with_no_reviewed_clip_writes_nothing_and_says_why() {
    let home = tempfile::tempdir().expect("temporary directory");
    let root = home.path().join("sim");
    simulate(&root, 3, 5);
    let db_path = home.path().join("causeway.db");
    let db_arg = db_path.to_str().expect("utf-8 path");
    run_ok(
        home.path(),
        &["import", root.to_str().expect("utf-8 path"), "--db", db_arg],
    );
    let out = home.path().join("reviewed");
    let failed = causeway(
        home.path(),
        &[
            "export",
            "--out",
            out.to_str().expect("utf-8 path"),
            "--db",
            db_arg,
        ],
    );
    assert!(!failed.status.success());
    assert!(
        stderr(&failed).contains("has no clip a reviewer labelled"),
        "{}",
        stderr(&failed)
    );
    assert!(!out.exists());
}

fn venv_python() -> PathBuf {
    let python = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/.venv/bin/python");
    assert!(
        python.is_file(),
        "{} is missing: run `scripts/setup train` (the export → training test needs it)",
        python.display()
    );
    python
}

/// The loop closes: footage labelled by a reviewer, exported, trains in `models/` unchanged
/// (one optimiser step of a tiny model with the weakly supervised scheme).
#[test]
fn models_take_a_training_step_on_an_exported_reviewed_set() {
    let home = tempfile::tempdir().expect("temporary directory");
    let root = home.path().join("footage");
    simulate(&root, 8, 31_337);
    // The simulator's own labels, written as if a reviewer had made them on footage.
    let truth: Vec<_> = {
        let manifest = io::read_manifest(&root).expect("manifest");
        manifest
            .splits
            .all()
            .map(|id| io::read_clip(&root, id).expect("a clip"))
            .collect()
    };
    strip_to_footage(&root, "drive");
    let db_path = home.path().join("causeway.db");
    let db_arg = db_path.to_str().expect("utf-8 path");
    run_ok(
        home.path(),
        &["import", root.to_str().expect("utf-8 path"), "--db", db_arg],
    );
    db::block_on(async {
        let db = Db::open(&db_path).await.expect("open the store");
        for clip in &truth {
            let cause = clip.cause.expect("simulated clips are labelled");
            let window = clip.labelled_window.filter(|_| cause != Cause::None);
            let risk: Vec<u32> = clip.risk_objects.iter().map(|t| t.0).collect();
            label(&db, "drive", &clip.id, state(cause, &risk, window)).await;
        }
    })
    .expect("runtime");
    let out = home.path().join("reviewed");
    let printed = run_ok(
        home.path(),
        &[
            "export",
            "--out",
            out.to_str().expect("utf-8 path"),
            "--resplit",
            "0.5,0.5,0",
            "--db",
            db_arg,
        ],
    );
    assert!(printed.contains("exported 8 reviewed clips"), "{printed}");
    let exported = io::read_manifest(&out).expect("exported manifest");
    assert!(
        !exported.splits.train.is_empty() && !exported.splits.val.is_empty(),
        "both splits need clips: {:?}",
        exported.splits
    );
    assert!(exported.splits.test.is_empty());
    for clip in &truth {
        assert!(
            matches!(
                exported.splits.split_of(&clip.id),
                Some(Split::Train | Split::Val)
            ),
            "{} is in no training split",
            clip.id
        );
    }

    let run = home.path().join("run");
    let python = venv_python();
    let trained = std::process::Command::new(&python)
        .current_dir(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models"))
        .args([
            "-m",
            "causeway_train",
            "train",
            "--data",
            out.to_str().expect("utf-8 path"),
            "--out",
            run.to_str().expect("utf-8 path"),
            "--scheme",
            "paper",
            "--epochs",
            "1",
            "--batch-size",
            "2",
            "--max-steps",
            "1",
            "--threads",
            "1",
            "--log-every",
            "1",
            "--input-width",
            "64",
            "--input-height",
            "32",
            "--width",
            "8",
            "--blocks",
            "1,1,1",
            "--hidden",
            "12",
            "--roi-size",
            "4",
            "--roi-channels",
            "5",
        ])
        .output()
        .expect("run the trainer");
    assert!(
        trained.status.success(),
        "training on the export failed:\n{}\n{}",
        String::from_utf8_lossy(&trained.stdout),
        String::from_utf8_lossy(&trained.stderr)
    );
    let config: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("config.json")).expect("config"))
            .expect("config JSON");
    let used = &config["data"]["clips"];
    assert_eq!(
        used["train"].as_u64().unwrap_or(0) + used["val"].as_u64().unwrap_or(0),
        8,
        "the trainer read every exported clip: {used}"
    );
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("metrics.json")).expect("metrics"))
            .expect("metrics JSON");
    assert_eq!(metrics["steps"], 1, "{metrics}");
    let log = std::fs::read_to_string(run.join("log.jsonl")).expect("training log");
    let step = log
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).expect("a log line"))
        .find(|r| r["kind"] == "step")
        .expect("a training step was logged");
    assert!(step["loss"].as_f64().is_some_and(f64::is_finite), "{step}");
    assert!(run.join("model.safetensors").is_file());
}
