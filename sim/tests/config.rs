//! The printed default configuration is the default, and bad values are refused by name.

use causeway_sim::{DEFAULT_CONFIG_TOML, SimConfig};

#[test]
fn the_printed_default_config_reads_back_as_the_default() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("sim.toml");
    std::fs::write(&path, DEFAULT_CONFIG_TOML).expect("write config");
    let read = SimConfig::from_file(&path).expect("the default parses");
    assert_eq!(read, SimConfig::default());
}

#[test]
fn a_partial_config_keeps_the_other_defaults() {
    let cfg = SimConfig::from_toml("[camera]\nhfov_deg = 70.0\n[lighting]\nbrightness_max = 0.7\n")
        .expect("parses");
    assert_eq!(cfg.camera.hfov_deg, 70.0);
    assert_eq!(cfg.lighting.brightness_max, 0.7);
    assert_eq!(cfg.camera.width, SimConfig::default().camera.width);
}

#[test]
fn bad_values_and_unknown_fields_are_refused_by_name() {
    let err = SimConfig::from_toml("[camera]\nhfov_deg = 300.0\n").expect_err("300° is refused");
    assert!(format!("{err:#}").contains("camera.hfov_deg"), "{err:#}");
    let err = SimConfig::from_toml("[camera]\nfov = 90.0\n").expect_err("unknown field is refused");
    assert!(format!("{err:#}").contains("fov"), "{err:#}");
    let err = SimConfig::from_toml("[appearance.vehicle_colours]\nmauve = 1.0\n")
        .expect_err("unknown colour");
    assert!(format!("{err:#}").contains("mauve"), "{err:#}");
    let err = SimConfig::from_toml("[variants]\nyielding_car = 1.5\n").expect_err("a share > 1");
    assert!(
        format!("{err:#}").contains("variants.yielding_car"),
        "{err:#}"
    );
    let none = "[variants]\npedestrian_waiting = 0.0\npedestrian_behind_van = 0.0\n\
                pedestrian_crossing = 0.0\npedestrian_chain = 0.0\n";
    let err = SimConfig::from_toml(none).expect_err("no pedestrian variant left");
    assert!(
        format!("{err:#}").contains("variants.pedestrian_"),
        "{err:#}"
    );
}

#[test]
fn the_manifest_records_the_full_config() {
    let cfg = SimConfig::default();
    let m = causeway_sim::dataset::manifest(9, &cfg, &[causeway_core::Scenario::Go]);
    let g = m
        .generator
        .expect("simulated data sets name their generator");
    assert_eq!(g.name, "causeway-sim");
    assert_eq!(g.seed, 9);
    let back: SimConfig = serde_json::from_value(g.config).expect("the JSON config reads back");
    assert_eq!(back, cfg);
}

#[test]
fn the_shifted_test_set_config_is_one_file_away() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/shifted.toml");
    let cfg = SimConfig::from_file(&path).expect("shifted.toml parses");
    assert_eq!(cfg.camera.hfov_deg, 70.0);
    assert!(cfg.lighting.brightness_max < SimConfig::default().lighting.brightness_min + 0.2);
    assert_eq!(cfg.traffic.density, 2.0);
    let dir = tempfile::tempdir().expect("temp dir");
    let summary = causeway_sim::generate(
        dir.path(),
        7,
        99,
        &cfg,
        causeway_sim::GenerateOptions::default(),
    )
    .expect("a shifted set generates");
    assert_eq!(summary.clips, 7);
    let m = causeway_core::io::read_manifest(dir.path()).expect("manifest");
    assert!(
        (m.camera
            .expect("simulated data sets have a camera")
            .extrinsics
            .pitch_deg
            - 3.5)
            .abs()
            < 1e-9,
        "the camera used is recorded"
    );
}

#[test]
fn a_v3_config_is_recorded_and_versioned_and_an_unknown_generation_is_refused() {
    let cfg = SimConfig::from_toml("generation = \"v3\"").expect("v3 parses");
    assert_eq!(cfg.generation, causeway_sim::Generation::V3);
    let m = causeway_sim::dataset::manifest(9, &cfg, &[causeway_core::Scenario::Go]);
    let g = m.generator.expect("generator");
    assert!(
        g.version
            .ends_with(&format!("+v3.{}", causeway_sim::dataset::V3_REVISION)),
        "{}",
        g.version
    );
    assert_eq!(g.config["generation"], "v3");
    let back: SimConfig = serde_json::from_value(g.config).expect("reads back");
    assert_eq!(back, cfg);
    // v2 leaves the field out, so a v2 manifest is what it was before v3 existed.
    let v2 = causeway_sim::dataset::manifest(9, &SimConfig::default(), &[]);
    let v2 = v2.generator.expect("generator");
    assert!(v2.version.ends_with("+v2") && v2.config.get("generation").is_none());
    let err = SimConfig::from_toml("generation = \"v4\"").expect_err("v4 is no generation");
    assert!(format!("{err:#}").contains("generation"), "{err:#}");
}
