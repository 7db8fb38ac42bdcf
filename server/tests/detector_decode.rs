//! The detector on real ONNX graphs run by the real ONNX Runtime: the fixtures of
//! `server/tests/fixtures/detector/` (made by `models/scripts/make_detector_fixture.py`, kept
//! honest by `models/tests/test_detector_fixture.py`) emit fixed boxes whose scores are the
//! minimum of one colour over a fixed input rectangle, so the detections of a painted test image
//! are known in closed form. The scene is painted in source pixels from blocks given in input
//! pixels, with this file's own letterbox arithmetic (16:9 images: scale `input width / image
//! width`, padding `top` rows), and every expected box is mapped back with the same hand
//! arithmetic — so a wrong letterbox, pad value, inverse map, threshold, NMS, rider merge or
//! class mapping in the detector shows up as a wrong list here.

use std::path::{Path, PathBuf};

use causeway::engine::detector::{Layout, Source};
use causeway::engine::{Detector, DetectorConfig, DetectorError, Runtime, runtime};
use causeway_core::{Category, Detection, ImageSize};
use image::{Rgb, RgbImage};
use sha2::{Digest, Sha256};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/detector")
        .join(name)
}

/// The ONNX Runtime library, or a failure that says how to install it (as the engine tests).
fn rt() -> Runtime {
    match Runtime::load_default() {
        Ok(rt) => rt,
        Err(e) => panic!(
            "these tests need ONNX Runtime {}: {e}\n{}",
            runtime::ORT_VERSION,
            runtime::INSTALL_HINT
        ),
    }
}

fn load(name: &str, config: DetectorConfig) -> Detector {
    Detector::load(&rt(), &fixture(name), config).unwrap_or_else(|e| panic!("{name} loads: {e}"))
}

fn refused(path: &Path, config: DetectorConfig) -> String {
    match Detector::load(&rt(), path, config) {
        Ok(_) => panic!("{} loaded, but should be refused", path.display()),
        Err(e) => e.to_string(),
    }
}

/// Where a 16:9 image of `width` lands: input pixels per image pixel, and the padding rows.
#[derive(Clone, Copy, Debug)]
struct Geometry {
    input_width: f32,
    top: f32,
}

const ULTRALYTICS: Geometry = Geometry {
    input_width: 320.0,
    top: 6.0,
};
const END_TO_END: Geometry = Geometry {
    input_width: 256.0,
    top: 56.0,
};

type Block = ([f32; 4], [u8; 3]);

/// The fixture's scene at `width`×`height`: a pixel takes a block's colour when its centre,
/// mapped into the input, falls inside the block; black elsewhere.
fn paint(width: u32, height: u32, g: Geometry, blocks: &[Block]) -> RgbImage {
    let s = g.input_width / width as f32;
    RgbImage::from_fn(width, height, |x, y| {
        let cx = (x as f32 + 0.5) * s;
        let cy = (y as f32 + 0.5) * s + g.top;
        blocks
            .iter()
            .find(|(b, _)| cx >= b[0] && cx < b[2] && cy >= b[1] && cy < b[3])
            .map_or(Rgb([0, 0, 0]), |(_, c)| Rgb(*c))
    })
}

/// An input-pixel box in the pixels of a `width`×`height` image, clamped.
fn back(b: [f32; 4], width: u32, height: u32, g: Geometry) -> [f32; 4] {
    let s = g.input_width / width as f32;
    let (w, h) = (width as f32, height as f32);
    [
        (b[0] / s).clamp(0.0, w),
        ((b[1] - g.top) / s).clamp(0.0, h),
        (b[2] / s).clamp(0.0, w),
        ((b[3] - g.top) / s).clamp(0.0, h),
    ]
}

fn v(x: u8) -> f32 {
    f32::from(x) / 255.0
}

/// Expected detections: (category, input-pixel box, score).
type Expected = Vec<(Category, [f32; 4], f32)>;

fn check(got: &[Detection], want: &Expected, width: u32, height: u32, g: Geometry) {
    let want: Vec<(Category, [f32; 4], f32)> = want
        .iter()
        .map(|(c, b, s)| (*c, back(*b, width, height, g), *s))
        .collect();
    let show = |d: &[Detection]| {
        d.iter()
            .map(|d| format!("{:?} {:?} {}", d.category, d.bbox, d.score))
            .collect::<Vec<_>>()
            .join("\n  ")
    };
    assert_eq!(
        got.len(),
        want.len(),
        "{width}×{height}: got\n  {}\nwanted {want:?}",
        show(got)
    );
    for (d, (category, bbox, score)) in got.iter().zip(&want) {
        let close = d.bbox.iter().zip(bbox).all(|(a, b)| (a - b).abs() < 1e-3);
        assert!(
            d.category == *category && close && (d.score - score).abs() < 1e-6,
            "{width}×{height}: got\n  {}\nwanted {want:?}",
            show(got)
        );
    }
}

// ---- ultralytics.onnx: [1, 3, 192, 320] → [1, 8, 8], names person, bicycle, car, dog ----

const ULTRALYTICS_SCENE: [Block; 4] = [
    ([40.0, 70.0, 120.0, 130.0], [200, 0, 0]),
    ([190.0, 50.0, 250.0, 150.0], [0, 180, 90]),
    ([255.0, 135.0, 315.0, 182.0], [0, 0, 220]),
    ([270.0, 6.0, 320.0, 20.0], [0, 0, 150]),
];

/// With the default config: the car (its lower-scored duplicate suppressed), the rider and
/// bicycle as one cyclist (their union, the rider's higher score), the person scored on the
/// image's first rows, the person scored on the padding; the dog dropped (not re-read as the
/// car it scored 0.3 for), the car on black under the threshold.
fn ultralytics_expected() -> Expected {
    vec![
        (Category::Vehicle, [40.0, 70.0, 120.0, 130.0], v(200)),
        (Category::Cyclist, [195.0, 55.0, 245.0, 145.0], v(180)),
        (Category::Pedestrian, [280.0, 20.0, 300.0, 60.0], v(150)),
        (Category::Pedestrian, [130.0, 150.0, 160.0, 185.0], v(114)),
    ]
}

#[test]
fn ultralytics_fixture_gives_the_closed_form_detections_at_three_scales() {
    let mut detector = load("ultralytics.onnx", DetectorConfig::default());
    // Scaled up ×2, copied, scaled down ×2: the same 320×180 letterbox with 6 rows of padding.
    for (w, h) in [(160, 90), (320, 180), (640, 360)] {
        let image = paint(w, h, ULTRALYTICS, &ULTRALYTICS_SCENE);
        let got = detector.detect(&image).expect("detects");
        check(&got, &ultralytics_expected(), w, h, ULTRALYTICS);
    }
}

#[test]
fn frames_of_changing_sizes_give_the_same_detections() {
    // The resize plan is kept between frames: it must follow the frame size.
    let mut detector = load("ultralytics.onnx", DetectorConfig::default());
    let sizes = [(320, 180), (160, 90), (320, 180), (640, 360), (640, 360)];
    for (w, h) in sizes {
        let image = paint(w, h, ULTRALYTICS, &ULTRALYTICS_SCENE);
        check(
            &detector.detect(&image).expect("detects"),
            &ultralytics_expected(),
            w,
            h,
            ULTRALYTICS,
        );
    }
}

#[test]
fn a_black_frame_leaves_the_padding_scored_person_and_the_dogs_runner_up() {
    // With its block black, the dog box's best class is its constant car score (0.3).
    let mut detector = load("ultralytics.onnx", DetectorConfig::default());
    let got = detector.detect(&RgbImage::new(320, 180)).expect("detects");
    check(
        &got,
        &vec![
            (Category::Pedestrian, [130.0, 150.0, 160.0, 185.0], v(114)),
            (Category::Vehicle, [260.0, 140.0, 310.0, 180.0], 0.3),
        ],
        320,
        180,
        ULTRALYTICS,
    );
}

#[test]
fn threshold_nms_and_rider_settings_change_the_result_as_configured() {
    let image = paint(320, 180, ULTRALYTICS, &ULTRALYTICS_SCENE);
    let run = |config: DetectorConfig| {
        load("ultralytics.onnx", config)
            .detect(&image)
            .expect("detects")
    };
    // A lower threshold lets the car on black (0.2) in.
    let low = run(DetectorConfig {
        score_threshold: 0.15,
        ..DetectorConfig::default()
    });
    let mut want = ultralytics_expected();
    want.push((Category::Vehicle, [10.0, 10.0, 30.0, 30.0], 0.2));
    check(&low, &want, 320, 180, ULTRALYTICS);

    // A looser NMS keeps the duplicate car (IoU 0.85).
    let loose = run(DetectorConfig {
        iou_threshold: 0.9,
        ..DetectorConfig::default()
    });
    let mut want = ultralytics_expected();
    want.insert(
        3,
        (
            Category::Vehicle,
            [44.0, 72.0, 124.0, 132.0],
            0.7f32 * v(200),
        ),
    );
    check(&loose, &want, 320, 180, ULTRALYTICS);

    // No mounts: the rider is a pedestrian and the bicycle a (lone) cyclist.
    let mut config = DetectorConfig::default();
    config.riders.mounts.clear();
    let apart = run(config);
    let want = vec![
        (Category::Vehicle, [40.0, 70.0, 120.0, 130.0], v(200)),
        (Category::Pedestrian, [200.0, 55.0, 230.0, 115.0], v(180)),
        (Category::Pedestrian, [280.0, 20.0, 300.0, 60.0], v(150)),
        (Category::Pedestrian, [130.0, 150.0, 160.0, 185.0], v(114)),
        (Category::Cyclist, [195.0, 95.0, 245.0, 145.0], v(90)),
    ];
    check(&apart, &want, 320, 180, ULTRALYTICS);

    // Dogs as vehicles: the dog box comes back as one.
    let mut config = DetectorConfig::default();
    config.categories.vehicle.push("dog".into());
    let dogs = run(config);
    assert!(dogs.iter().any(|d| d.category == Category::Vehicle
        && (d.score - v(220)).abs() < 1e-6
        && (d.bbox[0] - 260.0).abs() < 1e-3));

    let capped = run(DetectorConfig {
        max_detections: 2,
        ..DetectorConfig::default()
    });
    let mut want = ultralytics_expected();
    want.truncate(2);
    check(&capped, &want, 320, 180, ULTRALYTICS);
}

#[test]
fn info_reports_the_layout_the_names_the_input_and_the_files_sha256() {
    let path = fixture("ultralytics.onnx");
    let detector = load("ultralytics.onnx", DetectorConfig::default());
    let info = detector.info();
    assert_eq!(info.layout, Layout::Ultralytics);
    assert_eq!(
        (info.input_name.as_str(), info.output_name.as_str()),
        ("images", "output0")
    );
    assert_eq!(
        (info.input, info.input_from),
        (
            ImageSize {
                width: 320,
                height: 192
            },
            Source::Graph
        )
    );
    assert_eq!(info.names, ["person", "bicycle", "car", "dog"]);
    assert_eq!(info.names_from, Source::Metadata);
    assert_eq!(
        info.categories,
        [
            Some(Category::Pedestrian),
            Some(Category::Cyclist),
            Some(Category::Vehicle),
            None
        ]
    );
    assert_eq!(info.dropped, ["dog"]);
    assert_eq!(info.stride, Some(32));
    assert_eq!(info.task.as_deref(), Some("detect"));
    let bytes = std::fs::read(&path).expect("reads");
    assert_eq!(info.sha256, format!("{:x}", Sha256::digest(&bytes)));
    let json = serde_json::to_value(info).expect("serialises");
    assert_eq!(json["layout"], "ultralytics");
}

// ---- end_to_end.onnx: dynamic [B, 3, H, W] → [B, 7, 6], imgsz [256, 256] ----

const END_TO_END_SCENE: [Block; 3] = [
    ([10.0, 90.0, 110.0, 160.0], [200, 0, 0]),
    ([175.0, 105.0, 235.0, 195.0], [0, 0, 90]),
    ([200.0, 56.0, 256.0, 75.0], [120, 0, 0]),
];

fn end_to_end_expected() -> Expected {
    vec![
        (Category::Vehicle, [20.0, 100.0, 100.0, 150.0], v(200)),
        (Category::Vehicle, [200.0, 60.0, 250.0, 90.0], v(120)),
        (Category::Pedestrian, [150.0, 90.0, 170.0, 140.0], v(114)),
        // Reaches into the bottom padding: clamped to the image.
        (Category::Cyclist, [180.0, 110.0, 230.0, 210.0], v(90)),
    ]
}

#[test]
fn end_to_end_fixture_runs_at_its_metadata_size_and_maps_back() {
    let mut detector = load("end_to_end.onnx", DetectorConfig::default());
    let info = detector.info().clone();
    assert_eq!(info.layout, Layout::EndToEnd);
    assert_eq!(
        (info.input, info.input_from),
        (
            ImageSize {
                width: 256,
                height: 256
            },
            Source::Metadata
        )
    );
    assert_eq!(info.names, ["vehicle", "pedestrian", "cyclist"]);
    assert!(info.dropped.is_empty());
    // ×0.8 (not an integer scale) and ×1.6.
    for (w, h) in [(320, 180), (160, 90)] {
        let image = paint(w, h, END_TO_END, &END_TO_END_SCENE);
        let got = detector.detect(&image).expect("detects");
        check(&got, &end_to_end_expected(), w, h, END_TO_END);
        assert_eq!(got[3].bbox[3], h as f32, "clamped to the image bottom");
    }
    let mut no_nms = load(
        "end_to_end.onnx",
        DetectorConfig {
            nms_end_to_end: false,
            ..DetectorConfig::default()
        },
    );
    let image = paint(320, 180, END_TO_END, &END_TO_END_SCENE);
    check(
        &no_nms.detect(&image).expect("detects"),
        &end_to_end_expected(),
        320,
        180,
        END_TO_END,
    );
}

#[test]
fn given_names_override_the_metadata() {
    let mut detector = load(
        "end_to_end.onnx",
        DetectorConfig {
            names: Some(vec!["pedestrian".into(), "car".into(), "bus".into()]),
            ..DetectorConfig::default()
        },
    );
    assert_eq!(detector.info().names_from, Source::Config);
    let image = paint(320, 180, END_TO_END, &END_TO_END_SCENE);
    let got = detector.detect(&image).expect("detects");
    let categories: Vec<_> = got.iter().map(|d| d.category).collect();
    assert_eq!(
        categories,
        [
            Category::Pedestrian,
            Category::Pedestrian,
            Category::Vehicle,
            Category::Vehicle
        ]
    );
}

// ---- bare.onnx: no metadata, dynamic height and width ----

#[test]
fn a_detector_without_names_needs_them_given_and_uses_the_default_input() {
    let path = fixture("bare.onnx");
    let err = refused(&path, DetectorConfig::default());
    assert_eq!(
        err,
        format!(
            "detector {}: has no class names: no `names` in its metadata and none given (DetectorConfig.names)",
            path.display()
        )
    );
    let names = |n: &[&str]| DetectorConfig {
        names: Some(n.iter().map(|s| (*s).to_owned()).collect()),
        ..DetectorConfig::default()
    };
    let err = refused(&path, names(&["person", "car"]));
    assert!(
        err.contains("has 2 class names") && err.contains("C = 3"),
        "{err}"
    );

    let mut detector = load("bare.onnx", names(&["person", "car", "bicycle"]));
    assert_eq!(
        (detector.info().input, detector.info().input_from),
        (
            ImageSize {
                width: 320,
                height: 192
            },
            Source::Config
        )
    );
    assert_eq!(detector.info().stride, None);
    let scored = 0.5 + 0.5 * v(114);
    let want: Expected = vec![
        (Category::Pedestrian, [10.0, 10.0, 50.0, 40.0], scored),
        (Category::Cyclist, [100.0, 100.0, 140.0, 150.0], 0.5),
    ];
    let got = detector.detect(&RgbImage::new(320, 180)).expect("detects");
    check(&got, &want, 320, 180, ULTRALYTICS);

    // Another default input: 640×384 (320×180 scaled ×2, 12 rows of padding).
    let mut config = names(&["person", "car", "bicycle"]);
    config.default_input = ImageSize {
        width: 640,
        height: 384,
    };
    let mut detector = load("bare.onnx", config);
    let got = detector.detect(&RgbImage::new(320, 180)).expect("detects");
    check(
        &got,
        &want,
        320,
        180,
        Geometry {
            input_width: 640.0,
            top: 12.0,
        },
    );
}

// ---- refusals ----

#[test]
fn a_graph_of_the_wrong_shape_is_refused_naming_the_tensor_and_the_expected_shape() {
    let path = fixture("wrong_output.onnx");
    assert_eq!(
        refused(&path, DetectorConfig::default()),
        format!(
            "detector {}: output \"output0\" has shape [1, 10]; expected [1, 4+C, N] (Ultralytics) or [1, N, 6] (end-to-end)",
            path.display()
        )
    );
}

#[test]
fn the_driving_model_is_not_a_detector() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/causeway-synth-v2.onnx");
    assert!(path.is_file(), "{} is missing", path.display());
    let err = refused(&path, DetectorConfig::default());
    assert!(
        err.contains("has 4 inputs (\"frames\", \"masks\", \"boxes\", \"obj_valid\")")
            && err.contains("expected one input float32 [1, 3, H, W]"),
        "{err}"
    );
}

#[test]
fn a_detector_whose_names_all_map_to_nothing_is_refused_naming_them() {
    let err = refused(&fixture("unknown_names.onnx"), DetectorConfig::default());
    assert!(
        err.contains("none of its class names maps to a category: it has \"foo\", \"bar\""),
        "{err}"
    );
}

#[test]
fn files_that_are_not_onnx_are_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let text = dir.path().join("detector.onnx");
    std::fs::write(&text, "this is not a model\n").expect("writes");
    let err = refused(&text, DetectorConfig::default());
    assert!(
        err.starts_with(&format!(
            "detector {}: not an ONNX model ONNX Runtime can load",
            text.display()
        )),
        "{err}"
    );
    let empty = dir.path().join("empty.onnx");
    std::fs::write(&empty, b"").expect("writes");
    assert!(refused(&empty, DetectorConfig::default()).contains("not an ONNX model"));
    let missing = dir.path().join("missing.onnx");
    assert!(refused(&missing, DetectorConfig::default()).contains("cannot read"));
}

#[test]
fn bad_configs_and_empty_images_are_errors_not_panics() {
    let err = Detector::load(
        &rt(),
        &fixture("ultralytics.onnx"),
        DetectorConfig {
            score_threshold: 2.0,
            ..DetectorConfig::default()
        },
    )
    .expect_err("refused");
    assert!(matches!(err, DetectorError::Config(_)), "{err}");
    let config: Result<DetectorConfig, _> = serde_json::from_str(r#"{"iou": 0.5}"#);
    assert!(config.is_err());

    let mut detector = load("ultralytics.onnx", DetectorConfig::default());
    let err = detector.detect(&RgbImage::new(0, 0)).expect_err("empty");
    assert!(err.to_string().contains("the image is empty"), "{err}");
    // Extreme aspect ratios still work.
    assert!(detector.detect(&RgbImage::new(1, 1000)).is_ok());
    assert!(detector.detect(&RgbImage::new(5000, 1)).is_ok());
}

/// Not a check: prints the detector's own cost per frame (letterbox, run, decode) on the tiny
/// fixture graph, whose run is nearly free. `cargo test --release -p causeway --test
/// detector_decode -- --ignored --nocapture`.
#[test]
#[ignore = "a measurement, not a check"]
fn overhead_per_frame() {
    let mut detector = load("ultralytics.onnx", DetectorConfig::default());
    for (w, h) in [(320, 180), (640, 360), (1280, 720)] {
        let image = paint(w, h, ULTRALYTICS, &ULTRALYTICS_SCENE);
        detector.detect(&image).expect("detects");
        let n = 500;
        let start = std::time::Instant::now();
        for _ in 0..n {
            std::hint::black_box(detector.detect(&image).expect("detects"));
        }
        let per = start.elapsed().as_secs_f64() / f64::from(n);
        eprintln!("{w}×{h} → 320×192: {:.3} ms per frame", per * 1e3);
    }
}
