//! `causeway evaluate --fit-on`: a set made only to be tested on (`simulate --test-only`, the
//! sealed final test) has no train split, so the rule baselines and the ego-motion rule fit their
//! thresholds on the train split of the data set the models were trained on. Real binary, real
//! simulated sets, a real SQLite file.

mod import_fixtures;

use std::path::Path;

use import_fixtures::{causeway, run_ok, stderr};
use serde_json::Value;

use causeway::evaluation::EGO_MOTION;

fn table(home: &Path, args: &[&str]) -> Value {
    serde_json::from_str(&run_ok(home, args)).expect("evaluate --json prints JSON")
}

/// `fitted_threshold` of every row that has one, by method.
fn fitted(table: &Value) -> Vec<(String, f64)> {
    let mut out: Vec<(String, f64)> = table["methods"]
        .as_array()
        .expect("methods")
        .iter()
        .filter_map(|m| {
            Some((
                m["method"].as_str()?.to_owned(),
                m["fitted_threshold"].as_f64()?,
            ))
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

fn notes(table: &Value) -> String {
    table["notes"]
        .as_array()
        .expect("notes")
        .iter()
        .filter_map(Value::as_str)
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_test_only_set_is_scored_with_thresholds_fitted_on_the_training_set() {
    let home = tempfile::tempdir().expect("temp home");
    let (dev, sealed) = (home.path().join("dev"), home.path().join("sealed"));
    let db = home.path().join("causeway.db");
    let db = db.to_str().expect("a UTF-8 path");
    run_ok(
        home.path(),
        &[
            "simulate",
            "--out",
            dev.to_str().expect("a UTF-8 path"),
            "--clips",
            "14",
            "--seed",
            "3",
        ],
    );
    run_ok(
        home.path(),
        &[
            "simulate",
            "--out",
            sealed.to_str().expect("a UTF-8 path"),
            "--clips",
            "14",
            "--seed",
            "4",
            "--test-only",
        ],
    );
    for dir in [&dev, &sealed] {
        run_ok(
            home.path(),
            &["import", dir.to_str().expect("a UTF-8 path"), "--db", db],
        );
    }
    let (dev_name, sealed_name) = ("causeway-sim-seed3", "causeway-sim-seed4");

    // On its own the sealed set has nothing to fit on: the ego-motion rule is left out and
    // says what to do; the box rules name their top box in every window.
    let alone = table(
        home.path(),
        &["evaluate", "--db", db, "--dataset", sealed_name, "--json"],
    );
    assert_eq!(
        alone["clips"]
            .as_object()
            .expect("clips per scenario")
            .values()
            .filter_map(Value::as_u64)
            .sum::<u64>(),
        14,
        "every clip of a --test-only set is in the test split"
    );
    assert!(
        !alone["methods"]
            .as_array()
            .expect("methods")
            .iter()
            .any(|m| m["method"] == EGO_MOTION),
        "{alone}"
    );
    assert!(notes(&alone).contains("--fit-on"), "{}", notes(&alone));
    assert!(fitted(&alone).is_empty(), "{:?}", fitted(&alone));

    // Fitted on the development set's train split: the same thresholds as that set's own table
    // fits (any of its splits evaluated), and the notes name where they came from.
    let fit = table(
        home.path(),
        &[
            "evaluate",
            "--db",
            db,
            "--dataset",
            sealed_name,
            "--fit-on",
            dev_name,
            "--json",
        ],
    );
    let own = table(
        home.path(),
        &[
            "evaluate",
            "--db",
            db,
            "--dataset",
            dev_name,
            "--split",
            "val",
            "--json",
        ],
    );
    let (fit_thresholds, own_thresholds) = (fitted(&fit), fitted(&own));
    assert!(
        fit_thresholds.iter().any(|(m, _)| m == EGO_MOTION),
        "{fit_thresholds:?}"
    );
    assert!(fit_thresholds.len() >= 2, "{fit_thresholds:?}");
    assert_eq!(fit_thresholds, own_thresholds);
    let said = notes(&fit);
    assert!(
        said.contains(&format!("the train split of data set \"{dev_name}\"")),
        "{said}"
    );
    assert_eq!(
        fit["clips"], alone["clips"],
        "the evaluated clips are the sealed set's"
    );

    // Refused by name: the evaluated set itself, and a data set that is not there.
    for (other, reason) in [
        (sealed_name, "is the data set being evaluated"),
        ("no-such-set", "no-such-set"),
    ] {
        let out = causeway(
            home.path(),
            &[
                "evaluate",
                "--db",
                db,
                "--dataset",
                sealed_name,
                "--fit-on",
                other,
            ],
        );
        assert!(!out.status.success());
        assert!(stderr(&out).contains(reason), "{}", stderr(&out));
    }
}
