//! Shared by the `engine*` integration tests: the shipped model files, the ONNX Runtime
//! library (a missing one fails the test with the install command — CI installs it), and a
//! small hand-made clip whose tracks exercise every window case (present throughout, entering,
//! briefly lost, leaving).

#![allow(dead_code)]

use std::path::PathBuf;

use causeway::engine::{Engine, EngineOptions, PreparedClip, Runtime, runtime};
use causeway_core::{
    Behaviour, Category, Cause, Clip, ClipId, EgoState, Frame, ImageSize, Scenario, Track,
    TrackBox, TrackId,
};
use image::{DynamicImage, Rgb, RgbImage};

/// `models/` of this checkout; `CAUSEWAY_TEST_MODELS` may point elsewhere.
pub fn models_dir() -> PathBuf {
    std::env::var_os("CAUSEWAY_TEST_MODELS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models"))
}

/// A shipped model file in [`models_dir`], or a failure that names it.
fn shipped(file: &str, what: &str) -> PathBuf {
    let path = models_dir().join(file);
    assert!(
        path.is_file(),
        "the shipped {what} {} is missing (models/ trains and exports it)",
        path.display()
    );
    path
}

pub fn reference_model() -> PathBuf {
    shipped("causeway-synth-v2.onnx", "reference model")
}

pub fn attention_model() -> PathBuf {
    shipped("causeway-synth-v2-attention.onnx", "attention model")
}

/// The shipped pixel-attention + causality-test baseline (Kim & Canny).
pub fn pixel_attention_model() -> PathBuf {
    shipped("causeway-synth-v2-pixel.onnx", "pixel-attention model")
}

/// The shipped box-only learned baseline (issue 24): the contract's inputs, boxes read only.
pub fn boxes_only_model() -> PathBuf {
    shipped("causeway-synth-v2-boxes.onnx", "box-only model")
}

/// The ONNX Runtime library, or a failure that says how to install it.
pub fn runtime() -> Runtime {
    match Runtime::load_default() {
        Ok(rt) => rt,
        Err(e) => panic!(
            "these tests need ONNX Runtime {}: {e}\n{}",
            runtime::ORT_VERSION,
            runtime::INSTALL_HINT
        ),
    }
}

pub fn engine(options: EngineOptions) -> Engine {
    Engine::load(&runtime(), &reference_model(), options).expect("the reference model loads")
}

pub const IMAGE: ImageSize = ImageSize {
    width: 320,
    height: 192,
};
pub const FRAMES: u32 = 8;

/// Track 3 is there throughout; 5 enters at frame 2; 8 is lost in frame 4 only; 9 leaves after
/// frame 2. Boxes move a little every frame.
pub fn test_clip() -> Clip {
    let spans: [(u32, Category, &[u32], [f32; 4]); 4] = [
        (
            3,
            Category::Vehicle,
            &[0, 1, 2, 3, 4, 5, 6, 7],
            [120.0, 90.0, 200.0, 150.0],
        ),
        (
            5,
            Category::Pedestrian,
            &[2, 3, 4, 5, 6, 7],
            [20.0, 80.0, 44.0, 150.0],
        ),
        (
            8,
            Category::Vehicle,
            &[0, 1, 2, 3, 5, 6, 7],
            [230.0, 70.0, 300.0, 120.0],
        ),
        (9, Category::Cyclist, &[0, 1, 2], [60.0, 60.0, 90.0, 110.0]),
    ];
    let tracks = spans
        .iter()
        .map(|(id, category, frames, [x1, y1, x2, y2])| Track {
            id: TrackId(*id),
            category: *category,
            boxes: frames
                .iter()
                .map(|f| {
                    let dx = *f as f32 * 3.5;
                    TrackBox {
                        frame: *f,
                        bbox: [x1 + dx, *y1, (x2 + dx).min(IMAGE.width as f32), *y2],
                        visibility: 1.0,
                        score: None,
                    }
                })
                .collect(),
        })
        .collect();
    let frames = (0..FRAMES)
        .map(|i| Frame {
            index: i,
            timestamp_s: f64::from(i) / 3.0,
            image: format!("frames/{i:06}.png"),
            ego: Some(EgoState {
                speed_mps: 5.0,
                yaw_rate_rps: 0.0,
                x_m: 0.0,
                y_m: f64::from(i),
                heading_rad: 0.0,
            }),
            behaviour: Some(if i < 4 {
                Behaviour::Go
            } else {
                Behaviour::Stop
            }),
            bev: Vec::new(),
        })
        .collect();
    Clip {
        id: ClipId::parse("engine-test-clip").expect("valid id"),
        scenario: Scenario::CrossingVehicle,
        cause: Some(Cause::Object),
        labelled_window: None,
        risk_objects: vec![TrackId(3)],
        frames,
        tracks,
        counterfactuals: Vec::new(),
        ground_truth: None,
    }
}

/// Road-ish images: a sky/road gradient with each track drawn as a filled rectangle.
pub fn test_images(clip: &Clip) -> Vec<DynamicImage> {
    (0..clip.frames.len() as u32)
        .map(|f| {
            let mut img = RgbImage::from_fn(IMAGE.width, IMAGE.height, |x, y| {
                let sky = y < IMAGE.height / 2;
                let v = ((x * 7 + y * 3 + f * 11) % 40) as u8;
                if sky {
                    Rgb([120 + v, 160 + v, 210])
                } else {
                    Rgb([70 + v, 70 + v, 75 + v])
                }
            });
            for track in &clip.tracks {
                if let Some(b) = track.box_at(f) {
                    let colour = Rgb([
                        (track.id.0 * 60 % 255) as u8,
                        30,
                        (255 - track.id.0 * 25) as u8,
                    ]);
                    for y in b.bbox[1] as u32..(b.bbox[3] as u32).min(IMAGE.height) {
                        for x in b.bbox[0] as u32..(b.bbox[2] as u32).min(IMAGE.width) {
                            img.put_pixel(x, y, colour);
                        }
                    }
                }
            }
            DynamicImage::ImageRgb8(img)
        })
        .collect()
}

pub fn prepared(engine: &Engine) -> PreparedClip {
    let clip = test_clip();
    let images = test_images(&clip);
    PreparedClip::from_images(clip, IMAGE, images, engine.model().card())
        .expect("the test clip prepares")
}

pub fn assert_close(a: f32, b: f32, tolerance: f32, what: &str) {
    assert!(
        (a - b).abs() <= tolerance,
        "{what}: {a} vs {b} differ by more than {tolerance}"
    );
}
