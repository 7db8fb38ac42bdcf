//! `causeway simulate` names a set drawn under another configuration after its config file, so
//! a shifted camera's clips and the default camera's clips of one seed sit in one database side
//! by side (a data set is found by its name, and other content under a taken name is refused).
//! Real binary, real simulated sets, a real SQLite file.

mod import_fixtures;

use std::path::Path;

use import_fixtures::run_ok;

const SHIFTED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../sim/configs/shifted.toml");

fn name_of(dir: &Path) -> String {
    causeway_core::io::read_manifest(dir)
        .expect("the simulated set's manifest")
        .name
}

fn simulate(home: &Path, out: &Path, extra: &[&str]) -> String {
    let out = out.to_str().expect("a UTF-8 path");
    let mut args = vec!["simulate", "--out", out, "--clips", "3", "--seed", "99"];
    args.extend_from_slice(extra);
    run_ok(home, &args)
}

#[test]
fn a_shifted_set_and_the_default_set_of_one_seed_get_their_own_names_and_share_a_database() {
    let home = tempfile::tempdir().expect("temp home");
    let default_set = home.path().join("default");
    let shifted_set = home.path().join("shifted");
    let printed_default = simulate(home.path(), &default_set, &[]);
    let printed_shifted = simulate(home.path(), &shifted_set, &["--config", SHIFTED]);

    assert_eq!(name_of(&default_set), "causeway-sim-seed99");
    assert_eq!(name_of(&shifted_set), "causeway-sim-shifted-seed99");
    assert!(
        printed_default.contains("data set causeway-sim-seed99 in"),
        "{printed_default}"
    );
    assert!(
        printed_shifted.contains("data set causeway-sim-shifted-seed99 in"),
        "{printed_shifted}"
    );

    let db = home.path().join("both.db");
    let db = db.to_str().expect("a UTF-8 path");
    for dir in [&default_set, &shifted_set] {
        run_ok(
            home.path(),
            &["import", dir.to_str().expect("a UTF-8 path"), "--db", db],
        );
    }
}

#[test]
fn name_overrides_the_derived_name() {
    let home = tempfile::tempdir().expect("temp home");
    let out = home.path().join("named");
    simulate(
        home.path(),
        &out,
        &["--config", SHIFTED, "--name", "dusk-camera-trial"],
    );
    assert_eq!(name_of(&out), "dusk-camera-trial");
}

#[test]
fn a_blank_name_is_refused_naming_the_reason_and_draws_nothing() {
    let home = tempfile::tempdir().expect("temp home");
    let out = home.path().join("blank");
    let run = import_fixtures::causeway(
        home.path(),
        &[
            "simulate",
            "--out",
            out.to_str().expect("a UTF-8 path"),
            "--clips",
            "3",
            "--name",
            " ",
        ],
    );
    assert!(!run.status.success(), "a blank name was accepted");
    let stderr = import_fixtures::stderr(&run);
    assert!(stderr.contains("data set name"), "{stderr}");
    assert!(!out.exists(), "nothing was written");
}
