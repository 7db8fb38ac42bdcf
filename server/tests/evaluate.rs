//! `causeway evaluate` on a hand-made data set with hand-inserted results: the numbers in the
//! table are the ones worked out by hand in the comments.

mod import_fixtures;

use causeway::db::results::{ResultKey, StoredResult};
use causeway::db::runs::ModelRow;
use causeway::db::{self, ClipKey, Db};
use causeway_core::{ClipId, Operator, RemovalSet, Split, TrackId, WindowRef};
use import_fixtures::*;
use serde_json::Value;

const SHA: &str = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";

fn stored(p_go: f32) -> StoredResult {
    StoredResult {
        p_go,
        logits: [p_go.ln(), (1.0 - p_go).ln()],
        attention: None,
        engine_version: "hand".into(),
        elapsed_ms: 0.5,
        run_id: None,
        created_at: None,
    }
}

async fn put_window(
    db: &Db,
    clip: ClipKey,
    end: u32,
    operator: Operator,
    factual: f32,
    singles: &[(u32, f32)],
) {
    let key = |removed| ResultKey {
        clip,
        window: WindowRef {
            end_frame: end,
            len: 3,
        },
        model_sha256: SHA.into(),
        operator,
        removed,
    };
    db::results::put(db.pool(), &key(RemovalSet::factual()), &stored(factual))
        .await
        .expect("put factual");
    for &(track, p) in singles {
        db::results::put(
            db.pool(),
            &key(RemovalSet::single(TrackId(track))),
            &stored(p),
        )
        .await
        .expect("put single");
    }
}

/// A test split with the crossing clip and the cruise clip, a train clip that must not count,
/// and results of one model under conv-mask (every window) and rgb-mask (one window).
fn prepared() -> (tempfile::TempDir, std::path::PathBuf) {
    let tmp = tempfile::tempdir().expect("tempdir");
    let data = tmp.path().join("bench");
    let crossing = crossing_clip("crossing");
    let cruise = cruise_clip("cruise");
    let train = crossing_clip("train-only");
    write_dataset(
        &data,
        "bench",
        &[
            (Split::Test, &crossing),
            (Split::Test, &cruise),
            (Split::Train, &train),
        ],
    );
    let db_path = tmp.path().join("causeway.db");
    let out = causeway(tmp.path(), &["import", data.to_str().expect("utf-8")]);
    assert!(out.status.success(), "{}", stderr(&out));
    runtime().block_on(async {
        let db = Db::open(&db_path).await.expect("open");
        let dataset = db::datasets::resolve(db.pool(), None)
            .await
            .expect("data set");
        let key = |name: &str| {
            let pool = db.pool().clone();
            let id = ClipId::parse(name).expect("id");
            async move {
                db::clips::find(&pool, dataset.id, &id)
                    .await
                    .expect("find")
                    .expect("imported")
            }
        };
        db::runs::register_model(
            db.pool(),
            &ModelRow {
                sha256: SHA.into(),
                name: "tiny".into(),
                variant: "partial_cnn_object".into(),
                card: serde_json::json!({"name": "tiny"}),
                path: "tiny.onnx".into(),
            },
        )
        .await
        .expect("register");
        let crossing = key("crossing").await;
        // The three windows of core/tests/metrics.rs's hand-computed example.
        put_window(
            &db,
            crossing,
            2,
            Operator::ConvMask,
            0.8,
            &[(1, 0.9), (2, 0.85), (3, 0.8)],
        )
        .await;
        put_window(
            &db,
            crossing,
            3,
            Operator::ConvMask,
            0.2,
            &[(1, 0.7), (2, 0.3), (3, 0.6)],
        )
        .await;
        put_window(
            &db,
            crossing,
            4,
            Operator::ConvMask,
            0.6,
            &[(1, 0.55), (2, 0.4), (3, 0.65)],
        )
        .await;
        let cruise = key("cruise").await;
        put_window(&db, cruise, 2, Operator::ConvMask, 0.3, &[(5, 0.9)]).await;
        put_window(&db, cruise, 3, Operator::ConvMask, 0.9, &[(5, 0.95)]).await;
        // rgb-mask only on window 3 of the crossing clip: half the samples covered.
        put_window(
            &db,
            crossing,
            3,
            Operator::RgbMask,
            0.2,
            &[(1, 0.7), (2, 0.3), (3, 0.6)],
        )
        .await;
        // Results on the train clip must not leak into the test table.
        let train = key("train-only").await;
        put_window(&db, train, 3, Operator::ConvMask, 0.2, &[(2, 0.9)]).await;
        db.close().await;
    });
    (tmp, db_path)
}

fn metric(json: &Value, method: &str, scenario: &str, name: &str) -> Value {
    let methods = json["methods"].as_array().expect("methods");
    let row = methods
        .iter()
        .find(|m| m["method"] == method)
        .unwrap_or_else(|| panic!("no method {method} in {json}"));
    row["scenarios"][scenario][name].clone()
}

fn approx(value: &Value, expected: f64) -> bool {
    value.as_f64().is_some_and(|v| (v - expected).abs() < 1e-9)
}

#[test]
fn the_table_shows_the_hand_computed_numbers_per_method_and_scenario() {
    let (tmp, db_path) = prepared();
    let out = causeway(
        tmp.path(),
        &[
            "evaluate",
            "--db",
            db_path.to_str().expect("utf-8"),
            "--json",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let json: Value = serde_json::from_str(&stdout(&out)).expect("JSON output");
    assert_eq!(json["dataset"], "bench");
    assert_eq!(json["window_len"], 3);
    assert_eq!(
        json["scenarios"],
        serde_json::json!(["crossing_vehicle", "go"])
    );
    assert_eq!(
        json["clips"]["crossing_vehicle"], 1,
        "the train clip is not in the test table"
    );

    let conv = "tiny conv-mask";
    let m = |scenario, name| metric(&json, conv, scenario, name);
    assert!(approx(&m("crossing_vehicle", "acc_50"), 1.0));
    assert!(approx(&m("crossing_vehicle", "acc_75"), 0.5));
    assert!(approx(&m("crossing_vehicle", "macc"), 0.55));
    // One flag per window, the top removal (docs/metrics.md): window 3 flags track 1 only
    // (TP), window 4's model says go (FN): F1 = 2 / 3.
    assert!(approx(&m("crossing_vehicle", "f1"), 2.0 / 3.0));
    // Named in window 3 of the two samples; both had a result.
    assert!(approx(&m("crossing_vehicle", "coverage"), 0.5));
    assert!(approx(&m("crossing_vehicle", "results"), 1.0));
    assert!(m("crossing_vehicle", "false_alarm").is_null());
    assert!(approx(&m("crossing_vehicle", "faithfulness"), 4.0 / 6.0));
    assert!(approx(
        &m("crossing_vehicle", "go_stop_accuracy"),
        2.0 / 3.0
    ));
    assert!(approx(&m("go", "false_alarm"), 0.25));
    assert!(m("go", "acc_50").is_null(), "no ground truth in a go clip");
    assert!(approx(&m("go", "go_stop_accuracy"), 0.5));

    // The baselines are computed from the clips on every window, with no P(go); each has a
    // coverage (how often it named something) and a false-alarm rate under the one flag rule.
    for baseline in [
        "random",
        "largest",
        "centre",
        "lowest",
        "middle-largest",
        "range",
        "ttc",
    ] {
        assert!(
            approx(&metric(&json, baseline, "crossing_vehicle", "results"), 1.0),
            "{baseline}"
        );
        let coverage = metric(&json, baseline, "crossing_vehicle", "coverage");
        assert!(
            coverage.as_f64().is_some_and(|c| (0.0..=1.0).contains(&c)),
            "{baseline}: {coverage}"
        );
        assert!(metric(&json, baseline, "crossing_vehicle", "go_stop_accuracy").is_null());
        assert!(
            metric(&json, baseline, "go", "false_alarm").is_number(),
            "{baseline}"
        );
    }

    // rgb-mask covers window 3 only (correct at every θ); window 4 has no result: wrong.
    let rgb = |name| metric(&json, "tiny rgb-mask", "crossing_vehicle", name);
    assert!(approx(&rgb("results"), 0.5));
    assert!(approx(&rgb("coverage"), 0.5));
    assert!(approx(&rgb("acc_50"), 0.5));
    assert!(approx(&rgb("macc"), 0.5));
}

#[test]
fn operators_can_be_chosen_and_the_table_is_printed_as_text_and_markdown() {
    let (tmp, db_path) = prepared();
    let markdown = tmp.path().join("results.md");
    let out = causeway(
        tmp.path(),
        &[
            "evaluate",
            "--db",
            db_path.to_str().expect("utf-8"),
            "--operator",
            "conv-mask",
            "--markdown",
            markdown.to_str().expect("utf-8"),
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(text.contains("tiny conv-mask"), "{text}");
    assert!(
        !text.contains("rgb-mask"),
        "only the chosen operator: {text}"
    );
    let line = text
        .lines()
        .find(|l| l.starts_with("crossing_vehicle") && l.contains("tiny conv-mask"))
        .expect("a crossing_vehicle line");
    // Cells are at least two spaces apart; a value and its interval are one cell.
    let cells: Vec<&str> = line
        .split("  ")
        .map(str::trim)
        .filter(|c| !c.is_empty())
        .collect();
    // scenario, method, clips, samples, coverage, Acc@0.5, Acc@0.75, mAcc, F1, FA, faithful,
    // go/stop, dP risk, dP other; one clip: every interval is a point.
    assert_eq!(
        &cells[2..],
        [
            "1",
            "2",
            "50.0 [50.0–50.0]",
            "100.0 [100.0–100.0]",
            "50.0 [50.0–50.0]",
            "55.0 [55.0–55.0]",
            "66.7 [66.7–66.7]",
            "—",
            "66.7 [66.7–66.7]",
            "66.7 [66.7–66.7]",
            "+0.225 [+0.225–+0.225]",
            "+0.087 [+0.087–+0.087]"
        ]
    );
    // The go/stop block puts the frames-only rule beside the model.
    assert!(text.contains("go/stop accuracy"), "{text}");
    assert!(text.contains("ego-motion go/stop"), "{text}");

    let md = std::fs::read_to_string(&markdown).expect("markdown written");
    assert!(md.contains("| scenario | method | clips |"), "{md}");
    assert!(md.contains("| crossing_vehicle | tiny conv-mask (supervision not recorded) | 1 | 2 | 50.0 [50.0–50.0] | 100.0 [100.0–100.0] | 50.0 [50.0–50.0] | 55.0 [55.0–55.0] | 66.7 [66.7–66.7] | — | 66.7 [66.7–66.7] | 66.7 [66.7–66.7] | +0.225 [+0.225–+0.225] | +0.087 [+0.087–+0.087] |"), "{md}");
}

#[test]
fn every_method_in_the_table_has_intervals_and_clips_for_every_cell() {
    let (tmp, db_path) = prepared();
    let out = causeway(
        tmp.path(),
        &[
            "evaluate",
            "--db",
            db_path.to_str().expect("utf-8"),
            "--json",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let json: Value = serde_json::from_str(&stdout(&out)).expect("JSON output");
    let methods = json["methods"].as_array().expect("methods");
    let names: Vec<&str> = methods
        .iter()
        .filter_map(|m| m["method"].as_str())
        .collect();
    for expected in [
        "tiny conv-mask",
        "random",
        "largest",
        "centre",
        "lowest",
        "middle-largest",
        "ego-motion go/stop",
    ] {
        assert!(
            names.contains(&expected),
            "{expected} missing from {names:?}"
        );
    }
    let fields = [
        "acc_50",
        "acc_75",
        "macc",
        "f1",
        "false_alarm",
        "faithfulness",
        "go_stop_accuracy",
        "coverage",
        "d_risk",
        "d_nonrisk",
    ];
    let mut intervals = 0;
    for method in methods {
        let name = &method["method"];
        assert!(
            method["flag_rule"].as_str().is_some_and(|r| !r.is_empty()),
            "{name}: a flag rule in words"
        );
        let scenarios = method["scenarios"].as_object().expect("scenarios");
        assert!(!scenarios.is_empty(), "{name}");
        for (scenario, cell) in scenarios {
            assert_eq!(
                cell["clips"], json["clips"][scenario],
                "{name} {scenario}: the clips behind the cell"
            );
            let ci = cell["ci95"].as_object().expect("ci95 on every cell");
            for field in fields {
                match (
                    cell[field].as_f64(),
                    ci.get(field).and_then(Value::as_array),
                ) {
                    (Some(value), Some(bounds)) => {
                        let lo = bounds[0].as_f64().expect("lo");
                        let hi = bounds[1].as_f64().expect("hi");
                        // One clip per scenario here: the bootstrap has nothing to vary.
                        assert!(
                            lo <= value + 1e-12 && value <= hi + 1e-12,
                            "{name} {scenario} {field}: {value} outside [{lo}, {hi}]"
                        );
                        intervals += 1;
                    }
                    (None, bounds) => assert!(
                        bounds.is_none(),
                        "{name} {scenario} {field}: an interval without a value"
                    ),
                    (Some(value), None) => {
                        panic!("{name} {scenario} {field}: {value} without an interval")
                    }
                }
            }
        }
    }
    assert!(intervals > 50, "{intervals}");
    // The ego-motion rule has go/stop accuracy only, and its threshold was fitted on train.
    let ego = methods
        .iter()
        .find(|m| m["method"] == "ego-motion go/stop")
        .expect("the go/stop rule");
    assert!(ego["fitted_threshold"].is_number());
    assert!(ego["scenarios"]["crossing_vehicle"]["go_stop_accuracy"].is_number());
    assert!(ego["scenarios"]["crossing_vehicle"]["macc"].is_null());
}

/// Issue 28: each learned row names its supervision, read from its registered card (the JSON's
/// `supervision`, and in the text and markdown beside the name); a card that records none is
/// "supervision not recorded"; the rule baselines say they are rules. `method` is unchanged.
#[test]
fn every_learned_row_names_its_supervision_from_its_card() {
    let (tmp, db_path) = prepared();
    let db_arg = db_path.to_str().expect("utf-8");
    let rows = || -> Vec<(String, String, String)> {
        let out = causeway(tmp.path(), &["evaluate", "--db", db_arg, "--json"]);
        assert!(out.status.success(), "{}", stderr(&out));
        let json: Value = serde_json::from_str(&stdout(&out)).expect("JSON output");
        json["methods"]
            .as_array()
            .expect("methods")
            .iter()
            .map(|m| {
                (
                    m["method"].as_str().expect("method").to_owned(),
                    m["kind"].as_str().expect("kind").to_owned(),
                    m["supervision"]
                        .as_str()
                        .expect("a supervision on every row")
                        .to_owned(),
                )
            })
            .collect()
    };
    // The tiny card says nothing about its training: not guessed.
    for (method, kind, supervision) in rows() {
        let expected = if kind == "baseline" {
            "rule (no trained model)"
        } else {
            "supervision not recorded"
        };
        assert_eq!(supervision, expected, "{method}");
    }

    // The same graph registered with a weakly supervised card (no `supervision` field: derived
    // from the scheme, as models/'s export does).
    runtime().block_on(async {
        let db = Db::open(&db_path).await.expect("open");
        db::runs::register_model(
            db.pool(),
            &ModelRow {
                sha256: SHA.into(),
                name: "tiny".into(),
                variant: "partial_cnn_object".into(),
                card: serde_json::json!({
                    "name": "tiny",
                    "trained_with_intervention": true,
                    "training": {"scheme": "matched"},
                }),
                path: "tiny.onnx".into(),
            },
        )
        .await
        .expect("register");
        db.close().await;
    });
    let rows = rows();
    let learned: Vec<_> = rows
        .iter()
        .filter(|(_, kind, _)| kind != "baseline")
        .collect();
    assert_eq!(learned.len(), 2, "{rows:?}");
    for (method, _, supervision) in learned {
        assert!(
            method == "tiny conv-mask" || method == "tiny rgb-mask",
            "the name is kept: {method}"
        );
        assert_eq!(
            supervision, "weakly supervised (go/stop only); leak-free matched holes",
            "{method}"
        );
    }

    let markdown = tmp.path().join("results.md");
    let out = causeway(
        tmp.path(),
        &[
            "evaluate",
            "--db",
            db_arg,
            "--markdown",
            markdown.to_str().expect("utf-8"),
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(
        text.lines().any(|l| l.starts_with("crossing_vehicle")
            && l.contains("tiny conv-mask (weakly supervised)")),
        "{text}"
    );
    assert!(
        text.contains("tiny conv-mask: weakly supervised (go/stop only); leak-free matched holes"),
        "{text}"
    );
    assert!(
        text.contains("the other rows: rule (no trained model)"),
        "{text}"
    );
    let md = std::fs::read_to_string(&markdown).expect("markdown written");
    assert!(
        md.contains("| crossing_vehicle | tiny conv-mask (weakly supervised) | 1 | 2 |"),
        "{md}"
    );
    assert!(
        md.contains("- tiny rgb-mask: weakly supervised (go/stop only); leak-free matched holes"),
        "{md}"
    );
    // A rule's row keeps its bare name.
    assert!(md.contains("| crossing_vehicle | largest | 1 |"), "{md}");
}

/// A `--json` file written before supervision was recorded still reads as a table.
#[test]
fn a_table_without_supervision_still_parses() {
    let (tmp, db_path) = prepared();
    let out = causeway(
        tmp.path(),
        &[
            "evaluate",
            "--db",
            db_path.to_str().expect("utf-8"),
            "--json",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let mut json: Value = serde_json::from_str(&stdout(&out)).expect("JSON output");
    for method in json["methods"].as_array_mut().expect("methods") {
        method.as_object_mut().expect("a row").remove("supervision");
    }
    let table: causeway_core::table::Table =
        serde_json::from_value(json).expect("an old table parses");
    assert!(
        table
            .methods
            .iter()
            .all(|m| m.supervision == causeway_core::supervision::Supervision::Unknown)
    );
}

#[test]
fn evaluating_without_a_database_says_to_import_first() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = causeway(tmp.path(), &["evaluate"]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("causeway import"), "{}", stderr(&out));
}

#[test]
fn a_model_is_chosen_by_name_by_sha256_prefix_or_by_its_file() {
    let (tmp, db_path) = prepared();
    let db_arg = db_path.to_str().expect("utf-8");
    let methods = |selector: &str| -> Vec<String> {
        let out = causeway(
            tmp.path(),
            &["evaluate", "--db", db_arg, "--json", "--model", selector],
        );
        assert!(out.status.success(), "{}", stderr(&out));
        let json: Value = serde_json::from_str(&stdout(&out)).expect("JSON output");
        json["methods"]
            .as_array()
            .expect("methods")
            .iter()
            .filter(|m| m["kind"] == "intervention")
            .map(|m| m["method"].as_str().expect("a name").to_owned())
            .collect()
    };
    assert_eq!(methods("tiny"), ["tiny conv-mask", "tiny rgb-mask"]);
    assert_eq!(methods(&SHA[..10]), ["tiny conv-mask", "tiny rgb-mask"]);

    // A file is identified by its sha256; one whose hash has no results is an error.
    let file = tmp.path().join("other.onnx");
    std::fs::write(&file, b"not the tiny model").expect("write a file");
    let out = causeway(
        tmp.path(),
        &[
            "evaluate",
            "--db",
            db_arg,
            "--model",
            file.to_str().expect("utf-8"),
        ],
    );
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("no results of model"),
        "{}",
        stderr(&out)
    );

    let out = causeway(
        tmp.path(),
        &["evaluate", "--db", db_arg, "--model", "nonesuch"],
    );
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("registered: tiny"),
        "{}",
        stderr(&out)
    );
}
