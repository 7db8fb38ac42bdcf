//! `causeway ingest --from bdd100k` through the library entry point, on hand-written label
//! files (`tests/fixtures/bdd100k/`, frames drawn by the test in BDD100K's layout) and on a
//! simulated clip exported with `bdd100k::export_video` and read back; the real writer and
//! the contract's own validator (image headers included).

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use causeway::cli::validate::validate;
use causeway::ingest::bdd100k::labels::{OCCLUDED_VISIBILITY, read_file};
use causeway::ingest::bdd100k::{export_video, frames_dir};
use causeway::ingest::{IngestControl, IngestOptions, IngestProgress, IngestSummary, SourceKind};
use causeway_core::{Category, Clip, ClipId, Split, Track, TrackBox, TrackId, io};
use causeway_sim::{GenerateOptions, SimConfig};

const WIDTH: u32 = 64;
const HEIGHT: u32 = 36;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/bdd100k")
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

/// Draws every frame a label file names, as JPEGs in `folder_of(videoName)`.
fn draw_frames(labels: &Path, folder_of: impl Fn(&str) -> PathBuf) {
    for video in read_file(labels).expect("a valid fixture") {
        let dir = folder_of(&video.video_name);
        std::fs::create_dir_all(&dir).expect("mkdir");
        for frame in &video.frames {
            let shade = (frame.frame_index * 20 % 255) as u8;
            image::RgbImage::from_pixel(WIDTH, HEIGHT, image::Rgb([200, shade, 40]))
                .save(dir.join(&frame.name))
                .expect("write a frame");
        }
    }
}

/// The fixture tree copied to `root` (BDD100K's `labels/box_track_20/val/…`) with its frames
/// under `root/images/track/val/<videoName>/`.
fn bdd_root(root: &Path) -> PathBuf {
    copy_dir(&fixture("labels"), &root.join("labels"));
    let labels = root.join("labels/box_track_20/val/tiny-video.json");
    draw_frames(&labels, |video| frames_dir(root, Split::Val, video));
    labels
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

fn bdd() -> IngestOptions {
    IngestOptions {
        from: Some(SourceKind::Bdd100k),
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
fn labels_become_tracks_resampled_from_5_to_3_fps_with_frames_found_above_the_labels() {
    let dir = tempfile::tempdir().expect("tempdir");
    let labels = bdd_root(dir.path());
    let out = dir.path().join("out");
    // The label folder, no --frames: images/track/val is found above it.
    let folder = labels.parent().expect("a folder").to_path_buf();
    let summary = run(&[folder], &out, &bdd()).expect("ingest");
    // 11 frames at 5 fps; at 3 fps the source frames 0, 2, 3, 5, 7, 8, 10.
    assert_eq!((summary.clips_written, summary.frames), (1, 7));
    assert_valid(&out);
    let manifest = io::read_manifest(&out).expect("manifest");
    assert_eq!(
        (manifest.image.width, manifest.image.height),
        (WIDTH, HEIGHT)
    );
    assert!(manifest.camera.is_none() && manifest.tracking.is_none());
    let source = manifest.source.expect("source");
    assert_eq!(
        (source.kind.as_str(), source.labels.as_str()),
        ("bdd100k", "none")
    );

    let clip = read_clip(&out, "tiny-video-t0000s");
    assert_eq!(clip.cause, None);
    assert!(
        clip.frames
            .iter()
            .all(|f| f.ego.is_none() && f.behaviour.is_none())
    );
    let sampled = [0u32, 2, 3, 5, 7, 8, 10];
    // id 1 a car on every frame (inclusive x2, y2 made exclusive); id 2 a pedestrian on even
    // frames, occluded from frame 4; id 3 a crowd region (skipped); id 4 a motorcycle from
    // frame 8, clipped to the 64×36 image.
    let car: Vec<(u32, [f32; 4], f32)> = sampled
        .iter()
        .enumerate()
        .map(|(k, &s)| {
            let x = s as f32;
            (k as u32, [2.0 + x, 4.0, 22.0 + x, 18.0], 1.0)
        })
        .collect();
    let expected = vec![
        track(1, Category::Vehicle, &car),
        track(
            2,
            Category::Pedestrian,
            &[
                (0, [40.0, 10.0, 48.0, 30.0], 1.0),
                (1, [40.0, 10.0, 48.0, 30.0], 1.0),
                (5, [40.0, 10.0, 48.0, 30.0], OCCLUDED_VISIBILITY),
                (6, [40.0, 10.0, 48.0, 30.0], OCCLUDED_VISIBILITY),
            ],
        ),
        track(
            4,
            Category::Cyclist,
            &[
                (5, [55.0, 20.0, 64.0, 36.0], 1.0),
                (6, [55.0, 20.0, 64.0, 36.0], 1.0),
            ],
        ),
    ];
    assert_eq!(clip.tracks, expected);
    // Written frame 1 is source frame 2, BDD100K's tiny-video-0000003.jpg.
    let written =
        std::fs::read(io::clip_dir(&out, &clip.id).join(&clip.frames[1].image)).expect("frame");
    let source_frame = std::fs::read(
        frames_dir(dir.path(), Split::Val, "tiny-video").join("tiny-video-0000003.jpg"),
    )
    .expect("source frame");
    assert_eq!(written, source_frame);
}

#[test]
fn one_file_of_many_videos_with_frames_named_by_frames_root() {
    let dir = tempfile::tempdir().expect("tempdir");
    let labels = dir.path().join("videos.json");
    std::fs::copy(fixture("single-file/videos.json"), &labels).expect("copy");
    // --frames naming a folder of <videoName>/ folders (as images/track/val itself).
    let frames = dir.path().join("frames");
    draw_frames(&labels, |video| frames.join(video));
    let out = dir.path().join("out");
    let options = IngestOptions {
        frames_root: Some(frames),
        ..bdd()
    };
    let summary = run(&[labels], &out, &options).expect("ingest");
    assert_eq!(summary.clips_written, 2);
    assert_valid(&out);
    let a = read_clip(&out, "video-a-t0000s");
    assert_eq!(a.frames.len(), 4, "6 frames at 5 fps are 4 at 3 fps");
    let categories = |clip: &Clip| -> Vec<(u32, Category)> {
        clip.tracks.iter().map(|t| (t.id.0, t.category)).collect()
    };
    assert_eq!(categories(&a), [(7, Category::Vehicle)]);
    let b = read_clip(&out, "video-b-t0000s");
    assert_eq!(
        categories(&b),
        [(8, Category::Cyclist), (9, Category::Pedestrian)]
    );
}

#[test]
fn a_simulated_clip_survives_export_and_import() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sim = dir.path().join("sim");
    causeway_sim::generate(
        &sim,
        2,
        5_151,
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
    let root = dir.path().join("bdd100k");
    let mut label_files = Vec::new();
    for id in manifest.splits.all() {
        let split = manifest.splits.split_of(id).expect("a split");
        let labels = root
            .join("labels/box_track_20")
            .join(split.as_str())
            .join(format!("{id}.json"));
        let written = export_video(&sim, id, &labels, &root).expect("export");
        let clip = io::read_clip(&sim, id).expect("clip");
        assert_eq!(
            written,
            clip.tracks.iter().map(|t| t.boxes.len()).sum::<usize>()
        );
        assert!(
            frames_dir(&root, split, id.as_str())
                .join(format!("{id}-0000001.jpg"))
                .is_file()
        );
        label_files.push(labels);
    }
    // The clips are 3 fps; BDD100K's files carry no rate and are read as its 5 fps, so the
    // import keeps every frame at --fps 5 (6 s clips: the 30 frames in one clip).
    let out = dir.path().join("out");
    let options = IngestOptions {
        fps: Some(5.0),
        clip_seconds: 6.0,
        frames_root: Some(root),
        ..bdd()
    };
    let summary = run(&label_files, &out, &options).expect("import");
    assert_eq!(summary.clips_written, label_files.len());
    assert_valid(&out);
    let mut compared = 0;
    for id in manifest.splits.all() {
        let original = io::read_clip(&sim, id).expect("clip");
        let back = read_clip(&out, &format!("{id}-t0000s"));
        assert_eq!(back.frames.len(), original.frames.len());
        let mut expected = original.tracks.clone();
        expected.sort_by_key(|t| t.id);
        // BDD100K says only whether an object is occluded.
        for t in &mut expected {
            for b in &mut t.boxes {
                if b.visibility < 1.0 {
                    b.visibility = OCCLUDED_VISIBILITY;
                }
            }
        }
        assert_eq!(back.tracks, expected, "clip {id}");
        compared += expected.len();
    }
    assert!(compared > 0, "the simulated clips have tracks to compare");
}

/// The malformed fixtures: each error names the file and the JSON path, and nothing is
/// written under `--out`.
#[test]
fn malformed_label_files_are_refused_by_file_and_json_path() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cases = [
        (
            "wrong-shape.json",
            "wrong-shape.json: invalid type: map, expected a sequence at line 1 column 0 (a BDD100K box-tracking file is a list of frames",
        ),
        (
            "bad-type.json",
            "bad-type.json: [4].labels[0].box2d.x1: invalid type: string \"ten\", expected f64",
        ),
        (
            "missing-field.json",
            "missing-field.json: [2]: missing field `videoName`",
        ),
        (
            "bad-category.json",
            "bad-category.json: [3].labels[0].category: \"tram\" is not a BDD100K box-tracking category",
        ),
        (
            "frame-gap.json",
            "frame-gap.json: [5].frameIndex: 7 of video \"bad\" follows 4 ([4]): a video's frames must be consecutive",
        ),
    ];
    for (name, expected) in cases {
        let out = dir.path().join(format!("out-{name}"));
        let err = run(&[fixture("malformed").join(name)], &out, &bdd()).expect_err(name);
        let message = format!("{err:#}");
        assert!(message.contains(expected), "{name}: {message}");
        assert!(!out.exists(), "{name}: {} was created", out.display());
    }
}

#[test]
fn missing_frames_are_refused_by_name_before_anything_is_written() {
    let dir = tempfile::tempdir().expect("tempdir");
    let labels = bdd_root(dir.path());
    let frames = frames_dir(dir.path(), Split::Val, "tiny-video");
    // Source frame 3 is written frame 2 at 3 fps; frame 1 is not needed and may be missing.
    std::fs::remove_file(frames.join("tiny-video-0000002.jpg")).expect("remove");
    std::fs::remove_file(frames.join("tiny-video-0000004.jpg")).expect("remove");
    let out = dir.path().join("out");
    let err = run(std::slice::from_ref(&labels), &out, &bdd()).expect_err("a missing frame");
    let message = format!("{err:#}");
    assert!(
        message.contains("tiny-video.json: [3].name: frame image")
            && message.contains("tiny-video-0000004.jpg does not exist"),
        "{message}"
    );
    assert!(!out.exists());

    // No frames anywhere: the error says where it looked and how to say where they are.
    std::fs::remove_dir_all(dir.path().join("images")).expect("remove");
    let err = run(&[labels], &out, &bdd()).expect_err("no frames");
    let message = format!("{err:#}");
    assert!(
        message.contains(
            "[0].name: frame \"tiny-video-0000001.jpg\" of video \"tiny-video\" is in none of"
        ) && message.contains("--frames"),
        "{message}"
    );
    assert!(!out.exists());
}
