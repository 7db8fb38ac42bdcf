//! Small hand-built data sets for the import and evaluate tests, written with
//! `causeway_core::io` plus tiny PNG frames, so they pass the real validator.
#![allow(dead_code)] // each test crate uses a different part

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use causeway_core::io;
use causeway_core::{
    Behaviour, BevAgent, Camera, Category, Cause, Clip, ClipId, Counterfactual, DatasetManifest,
    EgoState, Extrinsics, Frame, FrameRange, ImageSize, Intrinsics, Scenario, Split, Splits, Track,
    TrackBox, TrackId,
};

pub const WIDTH: u32 = 64;
pub const HEIGHT: u32 = 48;
pub const FPS: f64 = 3.0;

pub fn id(s: &str) -> ClipId {
    ClipId::parse(s).expect("test clip ids are valid")
}

pub fn manifest(name: &str, clips: &[(Split, &Clip)]) -> DatasetManifest {
    let mut splits = Splits::default();
    for (split, clip) in clips {
        match split {
            Split::Train => splits.train.push(clip.id.clone()),
            Split::Val => splits.val.push(clip.id.clone()),
            Split::Test => splits.test.push(clip.id.clone()),
        }
    }
    DatasetManifest {
        format: causeway_core::FORMAT_NAME.to_owned(),
        version: causeway_core::FORMAT_VERSION,
        name: name.to_owned(),
        fps: FPS,
        image: ImageSize {
            width: WIDTH,
            height: HEIGHT,
        },
        camera: Some(Camera {
            intrinsics: Intrinsics {
                fx: 50.0,
                fy: 50.0,
                cx: 32.0,
                cy: 24.0,
            },
            extrinsics: Extrinsics {
                height_m: 1.4,
                forward_m: 1.5,
                pitch_deg: 2.0,
            },
        }),
        splits,
        generator: None,
        tracking: None,
        source: None,
    }
}

fn frame(index: u32, behaviour: Behaviour, speed: f64) -> Frame {
    Frame {
        index,
        timestamp_s: f64::from(index) / FPS,
        image: io::frame_file_name(index, "png"),
        ego: Some(EgoState {
            speed_mps: speed,
            yaw_rate_rps: 0.0,
            x_m: f64::from(index),
            y_m: 0.5,
            heading_rad: 0.25,
        }),
        behaviour: Some(behaviour),
        bev: Vec::new(),
    }
}

fn track(id: u32, bbox: [f32; 4], frames: std::ops::RangeInclusive<u32>) -> Track {
    Track {
        id: TrackId(id),
        category: Category::Vehicle,
        boxes: frames
            .map(|frame| TrackBox {
                frame,
                bbox,
                visibility: 0.75,
                score: None,
            })
            .collect(),
    }
}

fn counterfactual(track: u32, frames: usize, ego_still_stops: bool) -> Counterfactual {
    let mut behaviour = vec![Behaviour::Go; frames];
    if ego_still_stops {
        for b in behaviour.iter_mut().skip(3) {
            *b = Behaviour::Stop;
        }
    }
    Counterfactual {
        removed: vec![TrackId(track)],
        ego_still_stops,
        speed_mps: behaviour
            .iter()
            .map(|b| if *b == Behaviour::Go { 5.0 } else { 0.0 })
            .collect(),
        behaviour,
    }
}

/// Five frames (go go go stop stop), labelled window 2..=4: with T = 3 three windows (ending
/// at 2, 3, 4), the last two ground-truth samples. Track 1 is the risk object at
/// [10,10,20,20]; track 2 [15,10,25,20] (IoU 1/3 with it) and track 3 [13,10,23,20]
/// (IoU 70/130) are distractors. The counterfactuals agree: only removing 1 frees the ego.
pub fn crossing_clip(name: &str) -> Clip {
    use Behaviour::{Go, Stop};
    let mut clip = Clip {
        id: id(name),
        scenario: Scenario::CrossingVehicle,
        cause: Some(Cause::Object),
        labelled_window: Some(FrameRange { start: 2, end: 4 }),
        risk_objects: vec![TrackId(1)],
        frames: [(Go, 5.0), (Go, 4.0), (Go, 2.0), (Stop, 0.0), (Stop, 0.0)]
            .into_iter()
            .zip(0..)
            .map(|((b, v), i)| frame(i, b, v))
            .collect(),
        tracks: vec![
            track(1, [10.0, 10.0, 20.0, 20.0], 0..=4),
            track(2, [15.0, 10.0, 25.0, 20.0], 0..=4),
            track(3, [13.0, 10.0, 23.0, 20.0], 0..=4),
        ],
        counterfactuals: vec![
            counterfactual(1, 5, false),
            counterfactual(2, 5, true),
            counterfactual(3, 5, true),
        ],
        ground_truth: None,
    };
    // A bird's-eye view listing every track in every frame (the validator wants all or none).
    for f in &mut clip.frames {
        f.bev = (1..=3)
            .map(|t| BevAgent {
                id: TrackId(t),
                category: Category::Vehicle,
                x_m: 10.0 + f64::from(t) - f64::from(f.index) * 0.5,
                y_m: f64::from(t) * 1.5,
                heading_rad: std::f64::consts::PI,
                speed_mps: 3.25,
                length_m: 4.5,
                width_m: 1.8,
                height_m: 1.5,
            })
            .collect();
    }
    clip
}

/// Seven `go` frames; track 5 visible in frames 0..=3 only, so of the five windows (ends
/// 2..=6) four see an object.
pub fn cruise_clip(name: &str) -> Clip {
    Clip {
        id: id(name),
        scenario: Scenario::Go,
        cause: Some(Cause::None),
        labelled_window: None,
        risk_objects: Vec::new(),
        frames: (0..7).map(|i| frame(i, Behaviour::Go, 6.0)).collect(),
        tracks: vec![track(5, [0.0, 0.0, 10.0, 10.0], 0..=3)],
        counterfactuals: Vec::new(),
        ground_truth: None,
    }
}

/// Writes a complete data set: manifest, clip.json files and one tiny PNG per frame.
pub fn write_dataset(root: &Path, name: &str, clips: &[(Split, &Clip)]) {
    io::write_manifest(root, &manifest(name, clips)).expect("write dataset.json");
    for (_, clip) in clips {
        io::write_clip(root, clip).expect("write clip.json");
        let dir = io::clip_dir(root, &clip.id);
        std::fs::create_dir_all(dir.join(io::FRAMES_DIR)).expect("create frames dir");
        for f in &clip.frames {
            let shade = (f.index * 30 % 256) as u8;
            image::RgbImage::from_pixel(WIDTH, HEIGHT, image::Rgb([shade, 100, 200]))
                .save(dir.join(&f.image))
                .expect("write a frame");
        }
    }
}

/// The real `causeway` binary, with `CAUSEWAY_HOME` pointed into the test's directory.
pub fn causeway(home: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_causeway"))
        .args(args)
        .env("CAUSEWAY_HOME", home)
        .env("RUST_LOG", "warn")
        .output()
        .expect("run the causeway binary")
}

/// Runs the binary and returns its stdout; a failure fails the test with both streams.
pub fn run_ok(home: &Path, args: &[&str]) -> String {
    let out = causeway(home, args);
    assert!(
        out.status.success(),
        "causeway {args:?} failed:\n{}\n{}",
        stdout(&out),
        stderr(&out)
    );
    stdout(&out)
}

pub fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

pub fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// Every file in `dir` with its bytes, sorted by name: the database with its WAL and
/// shared-memory files, if any.
pub fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(dir)
        .expect("read the database directory")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.is_file())
        .map(|p| {
            let bytes = std::fs::read(&p).expect("read a database file");
            (p, bytes)
        })
        .collect();
    files.sort();
    files
}

pub fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("a tokio runtime")
}

/// Row counts of the ground-truth tables, in a fixed order.
pub async fn row_counts(db: &causeway::db::Db) -> Vec<(&'static str, i64)> {
    let mut counts = Vec::new();
    for table in [
        "datasets",
        "clips",
        "frames",
        "tracks",
        "boxes",
        "risk_objects",
        "counterfactuals",
        "results",
    ] {
        let sql = match table {
            "datasets" => "SELECT COUNT(*) FROM datasets",
            "clips" => "SELECT COUNT(*) FROM clips",
            "frames" => "SELECT COUNT(*) FROM frames",
            "tracks" => "SELECT COUNT(*) FROM tracks",
            "boxes" => "SELECT COUNT(*) FROM boxes",
            "risk_objects" => "SELECT COUNT(*) FROM risk_objects",
            "counterfactuals" => "SELECT COUNT(*) FROM counterfactuals",
            _ => "SELECT COUNT(*) FROM results",
        };
        let n: i64 = sqlx::query_scalar(sql)
            .fetch_one(db.pool())
            .await
            .expect("count rows");
        counts.push((table, n));
    }
    counts
}
