//! `causeway ingest` on real video: a simulated clip encoded to H.264 MP4 here with Debian's
//! ffmpeg (not with ingest's own helpers), its ego speed written as the CSV a user would give;
//! the real detector (ONNX Runtime) and tracker; the contract's validator on the result.
//! Also: the unlabelled path, resume and its refusal, bad input writing nothing, cancelling,
//! frame folders, and the go/stop rule measured against the simulator on a small set.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use causeway::ingest::ego_speed::{SpeedRule, measure_agreement};
use causeway::ingest::{
    IngestControl, IngestOptions, IngestSummary, SourceKind, ingest, is_cancelled,
};
use causeway_core::{Behaviour, Cause, Clip, Scenario, io};
use causeway_sim::{GenerateOptions, SimConfig};

/// The agreement floor for the rule on the test's small simulated set (14 clips, seed 2323):
/// measured 0.940 there (the naive threshold: 0.888) with `causeway bench --ego-speed-labels`;
/// four points below, so a worse rule fails while a set this small keeps the check stable.
const AGREEMENT_FLOOR: f64 = 0.90;

struct Fixture {
    _dir: tempfile::TempDir,
    sim: PathBuf,
    /// The chosen simulated clip (one whose ego stops) and its encoded video and speed log.
    clip: Clip,
    mp4: PathBuf,
    csv: PathBuf,
    frames: PathBuf,
}

/// One simulated data set, one of its stopping clips encoded as a 30 fps H.264 MP4 and its
/// ego speed as a CSV; made once per test binary.
fn fixture() -> &'static Fixture {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let dir = tempfile::tempdir().expect("temporary directory");
        let sim = dir.path().join("sim");
        causeway_sim::generate(
            &sim,
            14,
            2_323,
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
        let manifest = io::read_manifest(&sim).expect("manifest");
        let clip = manifest
            .splits
            .all()
            .map(|id| io::read_clip(&sim, id).expect("clip"))
            .find(|c| c.scenario == Scenario::CrossingVehicle)
            .expect("a crossing_vehicle clip");
        let frames = io::clip_dir(&sim, &clip.id).join(io::FRAMES_DIR);
        let mp4 = dir.path().join("drive.mp4");
        // The simulator's 3 fps frames shown as a 30 fps H.264 video (each frame held for ten).
        let encode = Command::new("ffmpeg")
            .args(["-nostdin", "-v", "error", "-y", "-framerate"])
            .arg(manifest.fps.to_string())
            .arg("-i")
            .arg(frames.join("%06d.jpg"))
            .args(["-r", "30", "-c:v", "libx264", "-pix_fmt", "yuv420p"])
            .arg(&mp4)
            .output()
            .expect("run ffmpeg (apt-get install ffmpeg)");
        assert!(
            encode.status.success(),
            "{}",
            String::from_utf8_lossy(&encode.stderr)
        );
        let csv = dir.path().join("drive.csv");
        let mut text = String::from("time_s,speed_mps\n");
        for frame in &clip.frames {
            let ego = frame.ego.expect("a simulated frame has the ego");
            text.push_str(&format!("{},{}\n", frame.timestamp_s, ego.speed_mps));
        }
        std::fs::write(&csv, text).expect("write the speed log");
        Fixture {
            _dir: dir,
            sim,
            clip,
            mp4,
            csv,
            frames,
        }
    })
}

fn quiet() -> impl Fn(causeway::ingest::IngestProgress) + Sync {
    |_| {}
}

fn run(sources: &[PathBuf], out: &Path, options: &IngestOptions) -> anyhow::Result<IngestSummary> {
    let cancel = AtomicBool::new(false);
    let progress = quiet();
    ingest(
        sources,
        out,
        options,
        &IngestControl {
            progress: &progress,
            cancel: &cancel,
        },
    )
}

fn causeway(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_causeway"))
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .expect("run the causeway binary")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// `causeway validate DIR` on the real binary.
fn assert_valid(dir: &Path) {
    let check = causeway(&["validate", dir.to_str().expect("utf-8 path")]);
    assert!(
        check.status.success(),
        "causeway validate {}:\n{}{}",
        dir.display(),
        text(&check.stdout),
        text(&check.stderr)
    );
}

fn clips(dir: &Path) -> Vec<Clip> {
    let manifest = io::read_manifest(dir).expect("manifest");
    manifest
        .splits
        .all()
        .map(|id| io::read_clip(dir, id).expect("clip"))
        .collect()
}

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary directory")
}

#[test]
fn a_video_with_a_speed_log_becomes_a_valid_speed_labelled_data_set() {
    let f = fixture();
    let work = tempdir();
    let out = work.path().join("footage");
    let options = IngestOptions {
        ego_speed: vec![f.csv.clone()],
        ..IngestOptions::default()
    };
    let summary = run(std::slice::from_ref(&f.mp4), &out, &options).expect("ingest");
    assert_eq!(summary.clips_written, 1, "{summary}");
    assert_eq!(summary.labelled_clips, 1);
    assert_eq!(summary.frames, 30, "10 s at the model's 3 fps");
    assert_valid(&out);

    let manifest = io::read_manifest(&out).expect("manifest");
    assert_eq!(manifest.name, "footage");
    assert_eq!(manifest.fps, 3.0);
    assert!(manifest.camera.is_none());
    let source = manifest.source.as_ref().expect("source");
    assert_eq!(
        (source.kind.as_str(), source.labels.as_str()),
        ("video", "ego_speed")
    );
    let tracking = manifest.tracking.as_ref().expect("tracking");
    assert_eq!(tracking.detector.as_deref(), Some("causeway-detector-v1"));
    assert_eq!(tracking.source_dataset, "footage");

    let [clip] = clips(&out).try_into().expect("one clip");
    assert_eq!(clip.id.as_str(), "drive-t0000s");
    assert_eq!(clip.scenario, Scenario::Footage);
    assert!(clip.ground_truth.is_none() && clip.risk_objects.is_empty());
    assert!(clip.frames.iter().all(|fr| fr.ego.is_none()));
    // The simulated clip stops, so the speed labels have a window and leave the cause to a
    // reviewer.
    assert_eq!(clip.cause, None);
    let window = clip.labelled_window.expect("a labelled window");
    assert_eq!(
        clip.frames[window.start as usize].behaviour,
        Some(Behaviour::Stop)
    );
    let agree = clip
        .frames
        .iter()
        .zip(&f.clip.frames)
        .filter(|(ours, sim)| ours.behaviour == sim.behaviour)
        .count();
    assert!(
        agree as f64 >= 0.9 * f.clip.frames.len() as f64,
        "{agree} of {} frames agree with the simulator",
        f.clip.frames.len()
    );
    // The detector saw the simulated road users.
    assert!(!clip.tracks.is_empty(), "no tracks");
    assert!(
        clip.tracks
            .iter()
            .flat_map(|t| &t.boxes)
            .all(|b| b.score.is_some())
    );
}

#[test]
fn without_a_speed_log_the_clips_are_unlabelled_and_valid() {
    let f = fixture();
    let work = tempdir();
    let out = work.path().join("plain");
    let run = causeway(&[
        "ingest",
        f.mp4.to_str().expect("utf-8 path"),
        "--out",
        out.to_str().expect("utf-8 path"),
        "--clip-seconds",
        "4",
        "--max-width",
        "160",
        "--split",
        "val",
    ]);
    assert!(run.status.success(), "{}", text(&run.stderr));
    assert!(
        text(&run.stdout).contains("3 clips written (0 with go/stop labels)"),
        "{}",
        text(&run.stdout)
    );
    assert_valid(&out);
    let manifest = io::read_manifest(&out).expect("manifest");
    assert_eq!((manifest.image.width, manifest.image.height), (160, 90));
    assert_eq!(manifest.splits.val.len(), 3);
    let spans: Vec<(String, usize)> = clips(&out)
        .iter()
        .map(|c| (c.id.to_string(), c.frames.len()))
        .collect();
    // 4 s clips of 12 frames, the last one partial (6 frames ≥ the model's window of 3).
    assert_eq!(
        spans,
        [
            ("drive-t0000s".to_owned(), 12),
            ("drive-t0004s".to_owned(), 12),
            ("drive-t0008s".to_owned(), 6)
        ]
    );
    for clip in clips(&out) {
        assert_eq!(clip.cause, None);
        assert!(clip.labelled_window.is_none());
        assert!(clip.frames.iter().all(|fr| fr.behaviour.is_none()));
    }
    assert_eq!(manifest.source.map(|s| s.labels), Some("none".to_owned()));
}

#[test]
fn a_rerun_skips_complete_clips_and_a_changed_option_is_refused_by_name() {
    let f = fixture();
    let work = tempdir();
    let out = work.path().join("resumed");
    let options = IngestOptions {
        clip_seconds: 5.0,
        ego_speed: vec![f.csv.clone()],
        ..IngestOptions::default()
    };
    let first = run(std::slice::from_ref(&f.mp4), &out, &options).expect("first run");
    assert_eq!((first.clips_written, first.clips_skipped), (2, 0));
    let manifest_before = std::fs::read(io::manifest_path(&out)).expect("dataset.json");

    // The second run skips everything, without even decoding the video again.
    let messages = std::sync::Mutex::new(Vec::new());
    let progress = |p: causeway::ingest::IngestProgress| {
        if let Ok(mut m) = messages.lock() {
            m.push(p.message);
        }
    };
    let cancel = AtomicBool::new(false);
    let control = IngestControl {
        progress: &progress,
        cancel: &cancel,
    };
    let again = ingest(std::slice::from_ref(&f.mp4), &out, &options, &control).expect("second run");
    let messages = messages.into_inner().unwrap_or_default();
    assert!(
        messages
            .iter()
            .any(|m| m.contains("every clip already complete")),
        "{messages:?}"
    );
    assert_eq!(
        (again.clips_written, again.clips_skipped),
        (0, 2),
        "{again}"
    );
    assert_eq!(
        std::fs::read(io::manifest_path(&out)).expect("dataset.json"),
        manifest_before
    );

    let changed = IngestOptions {
        clip_seconds: 4.0,
        ..options.clone()
    };
    let error = run(std::slice::from_ref(&f.mp4), &out, &changed)
        .err()
        .map(|e| format!("{e:#}"))
        .unwrap_or_default();
    assert!(
        error.contains("--clip-seconds") && error.contains("was 5"),
        "{error}"
    );
    let unlabelled = IngestOptions {
        ego_speed: Vec::new(),
        ..options
    };
    let error = run(std::slice::from_ref(&f.mp4), &out, &unlabelled)
        .err()
        .map(|e| format!("{e:#}"))
        .unwrap_or_default();
    assert!(error.contains("--ego-speed"), "{error}");
    assert_eq!(
        std::fs::read(io::manifest_path(&out)).expect("dataset.json"),
        manifest_before
    );
    assert_valid(&out);
}

/// Nothing at `out`, and no staging directory anywhere near it.
fn assert_nothing_written(out: &Path) {
    assert!(!out.exists(), "{} was created", out.display());
}

#[test]
fn a_file_that_is_not_a_video_is_refused_by_name_and_nothing_is_written() {
    let work = tempdir();
    let fake = work.path().join("notes.mp4");
    std::fs::write(&fake, "these are not frames\n").expect("write");
    let out = work.path().join("out");
    let error = run(std::slice::from_ref(&fake), &out, &IngestOptions::default())
        .err()
        .map(|e| format!("{e:#}"))
        .unwrap_or_default();
    assert!(
        error.contains("notes.mp4") && error.contains("ffprobe"),
        "{error}"
    );
    assert_nothing_written(&out);

    // The binary says the same and exits non-zero.
    let run = causeway(&[
        "ingest",
        fake.to_str().expect("utf-8 path"),
        "--out",
        out.to_str().expect("utf-8 path"),
    ]);
    assert!(!run.status.success());
    assert!(
        text(&run.stderr).contains("notes.mp4"),
        "{}",
        text(&run.stderr)
    );
    assert_nothing_written(&out);
}

#[test]
fn a_malformed_speed_log_is_refused_naming_file_and_line_and_nothing_is_written() {
    let f = fixture();
    let work = tempdir();
    let csv = work.path().join("drive.csv");
    std::fs::write(&csv, "time_s,speed_mps\n0,10\n0.33,fast\n").expect("write");
    let out = work.path().join("out");
    let options = IngestOptions {
        ego_speed: vec![csv],
        ..IngestOptions::default()
    };
    let error = run(std::slice::from_ref(&f.mp4), &out, &options)
        .err()
        .map(|e| format!("{e:#}"))
        .unwrap_or_default();
    assert!(
        error.contains("drive.csv: line 3: field speed_mps"),
        "{error}"
    );
    assert_nothing_written(&out);

    // A log that does not cover the video is refused too.
    let short = work.path().join("short.csv");
    std::fs::write(&short, "time_s,speed_mps\n0,10\n2,9\n").expect("write");
    let options = IngestOptions {
        ego_speed: vec![short],
        ..IngestOptions::default()
    };
    let error = run(std::slice::from_ref(&f.mp4), &out, &options)
        .err()
        .map(|e| format!("{e:#}"))
        .unwrap_or_default();
    assert!(
        error.contains("short.csv") && error.contains("covers"),
        "{error}"
    );
    assert_nothing_written(&out);
}

#[test]
fn cancelling_keeps_only_complete_clips_and_a_rerun_finishes() {
    let f = fixture();
    let work = tempdir();
    let out = work.path().join("cancelled");
    let options = IngestOptions {
        clip_seconds: 2.0,
        ..IngestOptions::default()
    };
    let cancel = AtomicBool::new(false);
    let frames_seen = AtomicU64::new(0);
    // Cancel in the middle of the second clip (6 frames per clip).
    let progress = |p: causeway::ingest::IngestProgress| {
        if p.stage == "frames" && frames_seen.fetch_add(1, Ordering::Relaxed) + 1 == 9 {
            cancel.store(true, Ordering::Relaxed);
        }
    };
    let result = ingest(
        std::slice::from_ref(&f.mp4),
        &out,
        &options,
        &IngestControl {
            progress: &progress,
            cancel: &cancel,
        },
    );
    let error = result.expect_err("a cancelled run is an error");
    assert!(is_cancelled(&error), "{error:#}");
    let written: Vec<String> = clips(&out).iter().map(|c| c.id.to_string()).collect();
    assert_eq!(written, ["drive-t0000s"]);
    let entries: Vec<String> = std::fs::read_dir(out.join(io::CLIPS_DIR))
        .expect("clips/")
        .chain(std::fs::read_dir(&out).expect("out"))
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        entries.iter().all(|e| !e.starts_with('.')),
        "a staging directory was left: {entries:?}"
    );
    assert_valid(&out);

    let rest = run(std::slice::from_ref(&f.mp4), &out, &options).expect("resume");
    assert_eq!((rest.clips_written, rest.clips_skipped), (4, 1), "{rest}");
    assert_valid(&out);
}

#[test]
fn a_frame_folder_needs_its_fps_and_then_ingests_with_labels() {
    let f = fixture();
    let work = tempdir();
    let out = work.path().join("frames");
    let folder = work.path().join("drive");
    std::fs::create_dir_all(&folder).expect("mkdir");
    for entry in std::fs::read_dir(&f.frames).expect("frames") {
        let entry = entry.expect("entry");
        std::fs::copy(entry.path(), folder.join(entry.file_name())).expect("copy a frame");
    }
    let options = IngestOptions {
        ego_speed: vec![f.csv.clone()],
        ..IngestOptions::default()
    };
    let error = run(std::slice::from_ref(&folder), &out, &options)
        .err()
        .map(|e| format!("{e:#}"))
        .unwrap_or_default();
    assert!(error.contains("--fps"), "{error}");
    assert_nothing_written(&out);
    assert_eq!(
        causeway::ingest::guess_kind(std::slice::from_ref(&folder)).ok(),
        Some(SourceKind::Frames)
    );

    let options = IngestOptions {
        fps: Some(3.0),
        ..options
    };
    let summary = run(std::slice::from_ref(&folder), &out, &options).expect("ingest frames");
    assert_eq!((summary.clips_written, summary.labelled_clips), (1, 1));
    assert_valid(&out);
    let [clip] = clips(&out).try_into().expect("one clip");
    // Frames are the folder's own files, linked: the same bytes.
    let first = io::clip_dir(&out, &clip.id).join(&clip.frames[0].image);
    assert_eq!(
        std::fs::read(first).expect("frame"),
        std::fs::read(f.frames.join("000000.jpg")).expect("source frame")
    );
    // The same speed log gives the same labels as from the video.
    let behaviour: Vec<_> = clip.frames.iter().map(|fr| fr.behaviour).collect();
    let labelled = causeway::ingest::ego_speed::label_log(
        &causeway::ingest::ego_speed::SpeedLog::read(&f.csv).expect("log"),
        &SpeedRule::default(),
    );
    let expected: Vec<_> = f
        .clip
        .frames
        .iter()
        .map(|fr| Some(labelled.at(fr.timestamp_s)))
        .collect();
    assert_eq!(behaviour, expected);
    assert_ne!(clip.cause, Some(Cause::Object));
}

#[test]
fn the_rule_beats_the_naive_threshold_on_a_simulated_set() {
    let f = fixture();
    let agreement = measure_agreement(&f.sim, &SpeedRule::default()).expect("measure");
    assert_eq!(agreement.clips, 14);
    let (rule, naive) = (agreement.overall.rule(), agreement.overall.naive());
    assert!(rule > naive, "rule {rule:.3} vs naive {naive:.3}");
    assert!(
        rule >= AGREEMENT_FLOOR,
        "rule {rule:.3} below the floor {AGREEMENT_FLOOR}"
    );
}

#[test]
fn a_clip_a_crash_left_out_of_the_manifest_is_listed_again_on_resume() {
    let f = fixture();
    let work = tempdir();
    let out = work.path().join("crashed");
    let options = IngestOptions {
        clip_seconds: 5.0,
        ..IngestOptions::default()
    };
    run(std::slice::from_ref(&f.mp4), &out, &options).expect("first run");
    // As if the run died between renaming its last clip into place and rewriting the manifest.
    let mut manifest = io::read_manifest(&out).expect("manifest");
    let dropped = manifest.splits.test.pop().expect("a clip");
    io::write_manifest(&out, &manifest).expect("write the manifest");
    assert!(
        !causeway(&["validate", out.to_str().expect("utf-8 path")])
            .status
            .success()
    );

    let again = run(std::slice::from_ref(&f.mp4), &out, &options).expect("resume");
    assert_eq!(
        (again.clips_written, again.clips_skipped),
        (0, 2),
        "{again}"
    );
    let manifest = io::read_manifest(&out).expect("manifest");
    assert!(manifest.splits.test.contains(&dropped));
    assert_valid(&out);
}

#[test]
fn several_sources_take_their_speed_logs_by_file_stem() {
    let f = fixture();
    let work = tempdir();
    let (a, b) = (work.path().join("a.mp4"), work.path().join("b.mp4"));
    std::fs::copy(&f.mp4, &a).expect("copy");
    std::fs::copy(&f.mp4, &b).expect("copy");
    let a_csv = work.path().join("a.csv");
    std::fs::copy(&f.csv, &a_csv).expect("copy");
    let out = work.path().join("two");
    let sources = [a.clone(), b.clone()];

    // b.mp4 has no log: refused by name, nothing written.
    let options = IngestOptions {
        ego_speed: vec![a_csv.clone()],
        ..IngestOptions::default()
    };
    let error = run(&sources, &out, &options)
        .err()
        .map(|e| format!("{e:#}"))
        .unwrap_or_default();
    assert!(
        error.contains("b.mp4") && error.contains("speed log"),
        "{error}"
    );
    assert_nothing_written(&out);

    let b_csv = work.path().join("b.csv");
    std::fs::copy(&f.csv, &b_csv).expect("copy");
    let options = IngestOptions {
        ego_speed: vec![b_csv, a_csv],
        ..IngestOptions::default()
    };
    let summary = run(&sources, &out, &options).expect("ingest two videos");
    assert_eq!((summary.clips_written, summary.labelled_clips), (2, 2));
    assert_valid(&out);
    let ids: Vec<String> = clips(&out).iter().map(|c| c.id.to_string()).collect();
    assert_eq!(ids, ["a-t0000s", "b-t0000s"]);
    // The same footage and log give the same labels under either name.
    let [x, y]: [Clip; 2] = clips(&out).try_into().expect("two clips");
    let labels = |c: &Clip| c.frames.iter().map(|fr| fr.behaviour).collect::<Vec<_>>();
    assert_eq!(labels(&x), labels(&y));
}
