//! Domain randomisation (issue 28 item 4): each clip draws its camera, noise and density from
//! the configured ranges, reproducibly; a zero-width range is the plain value; a set without
//! ranges is untouched; bad ranges are refused by name; a randomised set records no single
//! camera calibration and its clips still generate and read back.

use std::borrow::Cow;
use std::path::Path;

use causeway_core::Scenario;
use causeway_sim::SimConfig;
use causeway_sim::clip::label_clip;

fn preset(name: &str) -> SimConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("configs")
        .join(name);
    SimConfig::from_file(&path).unwrap_or_else(|e| panic!("{name}: {e:#}"))
}

#[test]
fn without_ranges_every_clip_uses_the_config_as_written() {
    let cfg = SimConfig::default();
    assert!(matches!(cfg.for_clip(7, 3), Cow::Borrowed(_)));
    // And the serialised config (dataset.json's generator.config) does not mention it.
    assert!(cfg.to_json().get("randomise").is_none());
}

#[test]
fn each_clip_draws_its_own_camera_within_the_ranges_and_always_the_same_one() {
    let cfg = preset("domain-randomised.toml");
    let r = cfg.randomise.clone();
    let within = |v: f64, range: Option<[f64; 2]>| {
        let [lo, hi] = range.expect("the preset sets the range");
        (lo..=hi).contains(&v)
    };
    let mut hfovs = Vec::new();
    for i in 0..40 {
        let clip = cfg.for_clip(7, i);
        assert!(within(clip.camera.hfov_deg, r.hfov_deg), "clip {i}");
        assert!(within(clip.camera.height_m, r.camera_height_m), "clip {i}");
        assert!(within(clip.camera.pitch_deg, r.pitch_deg), "clip {i}");
        assert!(within(clip.lighting.noise, r.noise), "clip {i}");
        assert!(within(clip.traffic.density, r.density), "clip {i}");
        let [lo, hi] = r.brightness_scale.expect("set");
        let scale = clip.lighting.brightness_max / cfg.lighting.brightness_max;
        assert!(
            clip.randomise.is_off(),
            "a clip's own configuration has no ranges left"
        );
        assert!(
            (lo - 1e-9..=hi + 1e-9).contains(&scale),
            "clip {i}: {scale}"
        );
        // The same clip, asked again (or from its own derived config), gets the same draws.
        assert_eq!(*clip, *cfg.for_clip(7, i));
        assert_eq!(*clip, *clip.for_clip(7, i));
        hfovs.push(clip.camera.hfov_deg);
    }
    let spread = hfovs.iter().cloned().fold(f64::MIN, f64::max)
        - hfovs.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 20.0, "40 clips span the lens range: {hfovs:?}");
    // Another seed is another draw.
    assert_ne!(
        cfg.for_clip(8, 0).camera.hfov_deg,
        cfg.for_clip(7, 0).camera.hfov_deg
    );
}

#[test]
fn a_zero_width_range_makes_the_same_clips_as_the_plain_value() {
    let plain =
        SimConfig::from_toml("[camera]\nhfov_deg = 82.0\npitch_deg = 3.0\n").expect("parses");
    let ranged =
        SimConfig::from_toml("[randomise]\nhfov_deg = [82.0, 82.0]\npitch_deg = [3.0, 3.0]\n")
            .expect("parses");
    for (i, scenario) in [Scenario::CrossingPedestrian, Scenario::Congestion]
        .into_iter()
        .enumerate()
    {
        let (a, _, _) = label_clip(&plain, 11, i, scenario).expect("simulates");
        let (b, _, _) = label_clip(&ranged, 11, i, scenario).expect("simulates");
        assert_eq!(a, b, "clip {i}: the same boxes, labels and counterfactuals");
    }
}

#[test]
fn bad_ranges_are_refused_by_name() {
    for (toml, field) in [
        (
            "[randomise]\nhfov_deg = [100.0, 60.0]\n",
            "randomise.hfov_deg",
        ),
        (
            "[randomise]\ncamera_height_m = [0.1, 1.0]\n",
            "randomise.camera_height_m",
        ),
        ("[randomise]\nnoise = [1.0, 400.0]\n", "randomise.noise"),
        ("[randomise]\ndensity = [-1.0, 1.0]\n", "randomise.density"),
        ("[randomise]\nfov = [60.0, 90.0]\n", "fov"),
    ] {
        let err = SimConfig::from_toml(toml).expect_err(toml);
        assert!(format!("{err:#}").contains(field), "{toml}: {err:#}");
    }
}

#[test]
fn a_randomised_set_generates_reads_back_and_names_no_single_camera() {
    let cfg = preset("domain-randomised.toml");
    let dir = tempfile::tempdir().expect("temp dir");
    let summary = causeway_sim::generate(
        dir.path(),
        6,
        5,
        &cfg,
        causeway_sim::GenerateOptions::default(),
    )
    .expect("a randomised set generates");
    assert_eq!(summary.clips, 6);
    let m = causeway_core::io::read_manifest(dir.path()).expect("manifest");
    assert!(
        m.camera.is_none(),
        "no single calibration describes clips with different cameras"
    );
    let config = &m.generator.expect("generator").config;
    assert_eq!(
        config["randomise"]["hfov_deg"],
        serde_json::json!([60.0, 100.0]),
        "the ranges are recorded, so every clip's camera can be drawn again"
    );
    let back: SimConfig = serde_json::from_value(config.clone()).expect("reads back");
    assert_eq!(back, cfg);
}

#[test]
fn both_shifted_sets_are_one_file_away_and_differ_from_the_default_camera() {
    let default = SimConfig::default();
    for name in ["shifted.toml", "shifted-wide.toml"] {
        let cfg = preset(name);
        assert!(cfg.randomise.is_off(), "{name} is one camera, not a range");
        assert_ne!(cfg.camera.hfov_deg, default.camera.hfov_deg, "{name}");
        assert_ne!(cfg.camera.height_m, default.camera.height_m, "{name}");
        assert!(cfg.traffic.density > default.traffic.density, "{name}");
    }
}
