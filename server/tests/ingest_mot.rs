//! `causeway ingest --from mot` through the library entry point (`causeway::ingest::ingest`),
//! on hand-written sequences (`tests/fixtures/mot/`, frames drawn by the test) and on a
//! simulated clip exported with `mot::export_sequence` and read back: real files, the real
//! writer, the contract's own validator (`causeway validate`'s, image headers included).

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use causeway::cli::validate::validate;
use causeway::ingest::mot::{export_sequence, seqinfo::SeqInfo};
use causeway::ingest::{IngestControl, IngestOptions, IngestProgress, IngestSummary, SourceKind};
use causeway_core::{
    Behaviour, Category, Clip, ClipId, DetectionSource, Track, TrackBox, TrackId, io,
};
use causeway_sim::{GenerateOptions, SimConfig};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/mot")
        .join(name)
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

/// Draws every frame `seqinfo.ini` names (a JPEG of its size, a different shade each); a
/// malformed `seqinfo.ini` gets none.
fn draw_frames(sequence: &Path) {
    let Ok(info) = SeqInfo::read(sequence) else {
        return;
    };
    for frame in 1..=info.seq_length {
        let path = info.frame_path(sequence, frame);
        std::fs::create_dir_all(path.parent().expect("a folder")).expect("mkdir");
        let shade = (frame * 5 % 255) as u8;
        image::RgbImage::from_pixel(info.width, info.height, image::Rgb([shade, 90, 200]))
            .save(&path)
            .expect("write a frame");
    }
}

/// A fixture folder copied under `root` with its sequences' frames drawn.
fn prepared(name: &str, root: &Path) -> PathBuf {
    let to = root.join(name);
    copy_dir(&fixture(name), &to);
    for entry in std::fs::read_dir(&to).expect("read") {
        let path = entry.expect("entry").path();
        if path.join("seqinfo.ini").is_file() {
            draw_frames(&path);
        }
    }
    if to.join("seqinfo.ini").is_file() {
        draw_frames(&to);
    }
    to
}

fn run(sources: &[PathBuf], out: &Path, options: &IngestOptions) -> anyhow::Result<IngestSummary> {
    let cancel = AtomicBool::new(false);
    let progress = |_: IngestProgress| {};
    let control = IngestControl {
        progress: &progress,
        cancel: &cancel,
    };
    causeway::ingest::ingest(sources, out, options, &control)
}

fn mot() -> IngestOptions {
    IngestOptions {
        from: Some(SourceKind::Mot),
        ..IngestOptions::default()
    }
}

fn assert_valid(out: &Path) {
    let report = validate(out, true);
    assert!(report.is_ok(), "{:?}", report.problems);
}

fn read_clip(out: &Path, id: &str) -> Clip {
    io::read_clip(out, &ClipId::parse(id).expect("an id")).expect("the clip")
}

fn track(id: u32, category: Category, boxes: &[(u32, [f32; 4], f32)]) -> Track {
    Track {
        id: TrackId(id),
        category,
        boxes: boxes
            .iter()
            .map(|&(frame, bbox, visibility)| TrackBox {
                frame,
                bbox,
                visibility,
                score: None,
            })
            .collect(),
    }
}

#[test]
fn ground_truth_becomes_the_clips_own_tracks_resampled_to_3_fps() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sequences = prepared("labelled", dir.path());
    let out = dir.path().join("out");
    // The folder of sequences (as MOT17/train), not the sequence itself.
    let summary = run(std::slice::from_ref(&sequences), &out, &mot()).expect("ingest");
    assert_eq!(summary.clips_written, 1);
    assert_eq!(summary.frames, 4, "40 frames at 30 fps are 4 at 3 fps");
    assert_valid(&out);

    let manifest = io::read_manifest(&out).expect("manifest");
    assert_eq!(manifest.fps, 3.0);
    assert_eq!((manifest.image.width, manifest.image.height), (64, 36));
    assert!(manifest.camera.is_none() && manifest.tracking.is_none());
    let source = manifest.source.expect("source");
    assert_eq!(source.kind, "mot");
    assert_eq!(source.labels, "none");
    assert_eq!(source.config["tracks_from"], "gt/gt.txt");

    let clip = read_clip(&out, "tiny-01-t0000s");
    assert_eq!(clip.cause, None);
    assert!(clip.labelled_window.is_none() && clip.risk_objects.is_empty());
    assert!(clip.ground_truth.is_none());
    assert!(
        clip.frames
            .iter()
            .all(|f| f.ego.is_none() && f.behaviour.is_none())
    );
    // MOT frames 1, 11, 21, 31 are written frames 0..4; frame 5's row is not on the grid;
    // id 3 is not considered, id 4 a distractor, id 6 outside the image; boxes are clipped.
    let expected = vec![
        track(
            1,
            Category::Pedestrian,
            &[
                (0, [2.0, 4.0, 12.0, 24.0], 1.0),
                (1, [6.0, 4.0, 16.0, 24.0], 0.75),
                (2, [8.0, 4.0, 18.0, 24.0], 0.5),
                (3, [10.0, 4.0, 20.0, 24.0], 0.25),
            ],
        ),
        track(
            2,
            Category::Vehicle,
            &[
                (0, [40.0, 10.0, 64.0, 30.0], 1.0),
                (1, [45.0, 10.0, 64.0, 30.0], 1.0),
            ],
        ),
        track(5, Category::Cyclist, &[(3, [0.0, 30.0, 5.0, 36.0], 1.0)]),
    ];
    assert_eq!(clip.tracks, expected);
    let frame = &clip.frames[1];
    assert_eq!(frame.image, "frames/000001.jpg");
    assert!((frame.timestamp_s - 1.0 / 3.0).abs() < 1e-12);
    // The written frame is MOT frame 11, linked or copied byte for byte.
    let written = std::fs::read(io::clip_dir(&out, &clip.id).join(&frame.image)).expect("frame");
    let source_frame = std::fs::read(sequences.join("tiny-01/img1/000011.jpg")).expect("source");
    assert_eq!(written, source_frame);

    // A second run resumes: nothing to write.
    let again = run(std::slice::from_ref(&sequences), &out, &mot()).expect("resume");
    assert_eq!((again.clips_written, again.clips_skipped), (0, 1));
    // Another frame rate is refused by name, and the data set is left as it was.
    let options = IngestOptions {
        fps: Some(2.0),
        ..mot()
    };
    let err = run(&[sequences], &out, &options).expect_err("changed --fps");
    assert!(format!("{err:#}").contains("--fps"), "{err:#}");
    assert_valid(&out);
}

#[test]
fn frames_wider_than_max_width_are_scaled_with_their_boxes() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sequence = prepared("labelled", dir.path()).join("tiny-01");
    let out = dir.path().join("out");
    let options = IngestOptions {
        max_width: Some(32),
        ..mot()
    };
    run(&[sequence], &out, &options).expect("ingest");
    assert_valid(&out);
    let manifest = io::read_manifest(&out).expect("manifest");
    assert_eq!((manifest.image.width, manifest.image.height), (32, 18));
    let clip = read_clip(&out, "tiny-01-t0000s");
    assert_eq!(clip.tracks[0].boxes[0].bbox, [1.0, 2.0, 6.0, 12.0]);
}

#[test]
fn detections_without_ground_truth_are_tracked_with_bytetrack() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sequence = prepared("detections", dir.path()).join("tiny-02");
    let out = dir.path().join("out");
    let summary = run(&[sequence], &out, &IngestOptions::default()).expect("ingest (guessed)");
    assert_eq!(summary.clips_written, 1);
    assert_valid(&out);
    let manifest = io::read_manifest(&out).expect("manifest");
    let tracking = manifest.tracking.expect("the tracker made the tracks");
    assert_eq!(tracking.detections, DetectionSource::Detections);
    assert_eq!(tracking.tracker, "bytetrack");
    assert_eq!(tracking.source_dataset, "tiny-02");
    assert_eq!(
        manifest.source.expect("source").config["tracks_from"],
        "det/det.txt"
    );
    let clip = read_clip(&out, "tiny-02-t0000s");
    assert_eq!(clip.tracks.len(), 2, "{:?}", clip.tracks);
    for (track, score, left) in [(&clip.tracks[0], 0.9, 2.0), (&clip.tracks[1], 0.8, 50.0)] {
        assert_eq!(track.category, Category::Pedestrian);
        let frames: Vec<u32> = track.boxes.iter().map(|b| b.frame).collect();
        assert_eq!(frames, [0, 1, 2, 3]);
        for (b, mot_frame) in track.boxes.iter().zip([1.0f32, 11.0, 21.0, 31.0]) {
            assert_eq!(b.score, Some(score));
            let step = if left == 2.0 { 0.25 } else { -0.2 };
            assert!(
                (b.bbox[0] - (left + step * mot_frame)).abs() < 1e-4,
                "{b:?}"
            );
        }
    }
    // The detections the tracks were made from stay with the clip, at its frames.
    let detections = io::read_detections(&out, &clip.id).expect("detections.json");
    let frames: Vec<u32> = detections.frames.iter().map(|f| f.frame).collect();
    assert_eq!(frames, [0, 1, 2, 3]);
    for f in &detections.frames {
        assert_eq!(f.detections.len(), 2, "{f:?}");
        for track in &clip.tracks {
            let b = track.box_at(f.frame).expect("a box");
            assert!(
                f.detections.iter().any(|d| d.bbox == b.bbox),
                "no detection under {b:?} in {f:?}"
            );
        }
    }
}

#[test]
fn a_speed_log_labels_go_and_stop() {
    let dir = tempfile::tempdir().expect("tempdir");
    let root = prepared("drive", dir.path());
    let out = dir.path().join("out");
    let options = IngestOptions {
        ego_speed: vec![root.join("drive-01.csv")],
        ..mot()
    };
    let summary = run(&[root.join("drive-01")], &out, &options).expect("ingest");
    assert_eq!((summary.clips_written, summary.labelled_clips), (1, 1));
    assert_valid(&out);
    let manifest = io::read_manifest(&out).expect("manifest");
    assert_eq!(manifest.source.expect("source").labels, "ego_speed");
    let clip = read_clip(&out, "drive-01-t0000s");
    assert_eq!(clip.frames.len(), 30);
    let behaviour: Vec<Behaviour> = clip
        .frames
        .iter()
        .map(|f| f.behaviour.expect("every frame labelled"))
        .collect();
    // 10 m/s until 4 s, braking to a halt at 7 s, standing to the end.
    assert_eq!(behaviour[0], Behaviour::Go);
    assert_eq!(behaviour[29], Behaviour::Stop);
    let window = clip.labelled_window.expect("the ego stops");
    assert!((9..=15).contains(&window.start), "{window:?}");
    assert_eq!(window.end, 29);
    assert_eq!(clip.cause, None, "a reviewer names why");
    assert_eq!(clip.tracks.len(), 1);
}

#[test]
fn a_simulated_clip_survives_export_and_import() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sim = dir.path().join("sim");
    causeway_sim::generate(
        &sim,
        3,
        4_242,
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
    let ids: Vec<ClipId> = manifest.splits.all().cloned().collect();
    let sequences = dir.path().join("MOT-sim/train");
    for id in &ids {
        let rows = export_sequence(&sim, id, &sequences.join(id.as_str())).expect("export");
        let clip = io::read_clip(&sim, id).expect("clip");
        let boxes: usize = clip.tracks.iter().map(|t| t.boxes.len()).sum();
        assert_eq!(rows, boxes);
    }
    let info = SeqInfo::read(&sequences.join(ids[0].as_str())).expect("seqinfo");
    assert_eq!(info.frame_rate, 3.0);
    assert_eq!(info.seq_length, 30);

    let out = dir.path().join("out");
    let summary = run(&[sequences], &out, &mot()).expect("import");
    assert_eq!(summary.clips_written, ids.len());
    assert_valid(&out);
    let mut compared = 0;
    for id in &ids {
        let original = io::read_clip(&sim, id).expect("clip");
        let back = read_clip(&out, &format!("{id}-t0000s"));
        assert_eq!(back.frames.len(), original.frames.len());
        let mut expected = original.tracks.clone();
        expected.sort_by_key(|t| t.id);
        // Same ids, categories, frames and bit-equal boxes and visibilities.
        assert_eq!(back.tracks, expected, "clip {id}");
        compared += expected.len();
    }
    assert!(compared > 0, "the simulated clips have tracks to compare");
}

/// The malformed fixtures: each error names the file, the line and the field, and nothing is
/// written under `--out`.
#[test]
fn malformed_sequences_are_refused_by_file_line_and_field() {
    let dir = tempfile::tempdir().expect("tempdir");
    let root = prepared("malformed", dir.path());
    let cases = [
        (
            "non-numeric",
            "non-numeric/gt/gt.txt: line 3: width: \"ten\" is not a number",
        ),
        (
            "column-count",
            "column-count/gt/gt.txt: line 2: expected 9 columns (frame, id, left, top, width, height, considered, class, visibility), found 8",
        ),
        (
            "frame-out-of-range",
            "frame-out-of-range/gt/gt.txt: line 12: frame: 41 is outside the sequence's frames 1..=40",
        ),
        (
            "missing-key",
            "missing-key/seqinfo.ini: [Sequence] has no frameRate",
        ),
        (
            "bad-score",
            "bad-score/det/det.txt: line 2: score: 1.7 is not in [0, 1]",
        ),
    ];
    for (name, expected) in cases {
        let out = dir.path().join(format!("out-{name}"));
        let err = run(&[root.join(name)], &out, &mot()).expect_err(name);
        let message = format!("{err:#}");
        assert!(message.contains(expected), "{name}: {message}");
        assert!(!out.exists(), "{name}: {} was created", out.display());
    }
}

#[test]
fn a_missing_frame_is_refused_by_name_before_anything_is_written() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sequence = prepared("labelled", dir.path()).join("tiny-01");
    // MOT frame 11 is written frame 1 at 3 fps; frame 2 is not needed and may be missing.
    std::fs::remove_file(sequence.join("img1/000002.jpg")).expect("remove");
    std::fs::remove_file(sequence.join("img1/000011.jpg")).expect("remove");
    let out = dir.path().join("out");
    let err = run(&[sequence], &out, &mot()).expect_err("a missing frame");
    let message = format!("{err:#}");
    assert!(
        message.contains("frame 11 of seqinfo.ini seqLength 40: frame image")
            && message.contains("img1/000011.jpg does not exist"),
        "{message}"
    );
    assert!(!out.exists());

    let empty = dir.path().join("empty");
    std::fs::create_dir_all(&empty).expect("mkdir");
    let err = run(&[empty], &out, &mot()).expect_err("no sequences");
    assert!(
        format!("{err:#}")
            .contains("neither a MOTChallenge sequence (no seqinfo.ini) nor a folder of sequences"),
        "{err:#}"
    );
    assert!(!out.exists());
}

#[test]
fn runs_that_cannot_make_one_data_set_are_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().expect("tempdir");
    let labelled = prepared("labelled", dir.path()).join("tiny-01");
    let detected = prepared("detections", dir.path()).join("tiny-02");
    let out = dir.path().join("out");
    let cases: [(Vec<PathBuf>, IngestOptions, &str); 4] = [
        (
            vec![labelled.clone(), detected],
            mot(),
            "tiny-01 has labelled tracks but",
        ),
        (
            // 40 frames at 30 fps are 2 at 1 fps, fewer than the driving model's window.
            vec![labelled.clone()],
            IngestOptions {
                fps: Some(1.0),
                clip_seconds: 30.0,
                ..mot()
            },
            "every sequence is shorter than the driving model's window of 3 frames",
        ),
        (
            vec![labelled.clone()],
            IngestOptions {
                fps: Some(60.0),
                ..mot()
            },
            "--fps 60 is above the sequence's own 30 frames/s",
        ),
        (
            vec![labelled.clone(), labelled],
            mot(),
            "are both named \"tiny-01\"",
        ),
    ];
    for (sources, options, expected) in cases {
        let err = run(&sources, &out, &options).expect_err(expected);
        let message = format!("{err:#}");
        assert!(message.contains(expected), "{message}");
        assert!(!out.exists(), "{expected}: {} was created", out.display());
    }
}

#[test]
fn a_folder_of_sequences_is_recognised_as_motchallenge() {
    let dir = tempfile::tempdir().expect("tempdir");
    let folder = prepared("detections", dir.path());
    assert!(
        !folder.join("seqinfo.ini").exists(),
        "a folder of sequences, not one"
    );
    assert_eq!(
        causeway::ingest::guess_kind(&[folder]).ok(),
        Some(causeway::ingest::SourceKind::Mot)
    );
}
