//! The two-model diff through the real binary (issue 26 item 2): the fixture data set scored
//! by two shipped models (the reference driving model and the box-only learned baseline) with
//! `causeway infer`, served together, and `GET /api/compare` / `GET /api/compare/clips` read
//! back. Every class is checked against the two models' own clip lists (the verdicts the grid
//! shows), the paired table against a recount of those classes, and McNemar's p against the
//! definition; bad input gets a 400 naming the parameter.

mod api_support;

use std::collections::HashMap;

use api_support::import_fixtures::{causeway, stderr};
use api_support::*;
use serde_json::Value;

fn boxes_model() -> std::path::PathBuf {
    reference_model().with_file_name("causeway-synth-v2-boxes.onnx")
}

/// A store scored by both models, and a server running both (the reference first: model A).
fn scored_store() -> (Store, Server) {
    let store = Store::new();
    let db = store.db();
    for model in [reference_model(), boxes_model()] {
        let out = causeway(
            store.dir.path(),
            &[
                "infer",
                "--db",
                db.to_str().expect("utf-8 path"),
                "--model",
                model.to_str().expect("utf-8 path"),
            ],
        );
        assert!(out.status.success(), "infer failed: {}", stderr(&out));
    }
    let boxes = boxes_model();
    let server = Server::start(&store, &["--model", boxes.to_str().expect("utf-8 path")]);
    (store, server)
}

/// The exact two-sided binomial p (the fixture's seven clips give fewer than 25 discordant
/// pairs, so the documented rule always takes the exact branch here; the chi-square branch is
/// checked by `causeway_core::paired`'s unit tests).
fn exact_mcnemar_p(b: u64, c: u64) -> f64 {
    let n = b + c;
    assert!(n < 25, "the fixture has fewer than 25 clips");
    if n == 0 {
        return 1.0;
    }
    let choose =
        |n: u64, i: u64| (0..i).fold(1.0f64, |acc, j| acc * (n - j) as f64 / (j + 1) as f64);
    let tail: f64 = (0..=b.min(c)).map(|i| choose(n, i)).sum::<f64>() / 2f64.powi(n as i32);
    (2.0 * tail).min(1.0)
}

fn verdicts(list: &Value) -> HashMap<i64, Value> {
    list["items"]
        .as_array()
        .expect("items")
        .iter()
        .map(|i| (i["id"].as_i64().expect("id"), i.clone()))
        .collect()
}

#[tokio::test]
async fn the_diff_pairs_the_two_models_own_verdicts() {
    let (_store, server) = scored_store();
    let s = server.local_session().await;
    let models = server.get_json(&s, "/api/models").await;
    let names: Vec<&str> = models
        .as_array()
        .expect("models")
        .iter()
        .filter(|m| m["served"] == true)
        .filter_map(|m| m["name"].as_str())
        .collect();
    assert_eq!(names.len(), 2, "two served models: {models}");
    let (a, b) = (names[0], names[1]);

    let cmp = server
        .get_json(&s, &format!("/api/compare?model={a}&model_b={b}"))
        .await;
    assert_eq!(cmp["a"]["name"], a);
    assert_eq!(cmp["b"]["name"], b);
    assert_eq!(cmp["split"], "test");
    let list_a = verdicts(
        &server
            .get_json(&s, &format!("/api/clips?model={a}&limit=100"))
            .await,
    );
    let list_b = verdicts(
        &server
            .get_json(&s, &format!("/api/clips?model={b}&limit=100"))
            .await,
    );
    let clips = cmp["clips"].as_array().expect("clips");
    assert_eq!(clips.len(), list_a.len(), "every test clip of the fixture");
    let mut recount: HashMap<String, [u64; 5]> = HashMap::new();
    let mut pairs = 0;
    for diff in clips {
        let id = diff["id"].as_i64().expect("id");
        let (ra, rb) = (&list_a[&id], &list_b[&id]);
        assert_eq!(diff["verdict_a"], ra["verdict"], "{diff}");
        assert_eq!(diff["verdict_b"], rb["verdict"], "{diff}");
        assert_eq!(diff["predicted_a"], ra["predicted"]);
        assert_eq!(diff["predicted_b"], rb["predicted"]);
        let right = |v: &Value| v == "correct";
        let expected = match (
            ra["verdict"].is_null() || rb["verdict"].is_null(),
            right(&ra["verdict"]),
            right(&rb["verdict"]),
        ) {
            (true, _, _) => Value::Null,
            (false, false, true) => "fixed".into(),
            (false, true, false) => "broken".into(),
            (false, false, false) => "still_wrong".into(),
            (false, true, true) => "both_right".into(),
        };
        assert_eq!(diff["class"], expected, "{diff}");
        let (pa, pb) = (ra["factual_p_go"].as_f64(), rb["factual_p_go"].as_f64());
        match (pa, pb, diff["delta_p_go"].as_f64()) {
            (Some(pa), Some(pb), Some(d)) => assert!(((pb - pa).abs() - d).abs() < 1e-5, "{diff}"),
            (None, _, None) | (_, None, None) => {}
            other => panic!("ΔP(go) {other:?} for {diff}"),
        }
        assert_eq!(
            diff["changed_object"].as_bool(),
            Some(pa.is_some() && pb.is_some() && ra["predicted"] != rb["predicted"])
        );
        if let Some(class) = expected.as_str() {
            pairs += 1;
            let row = recount
                .entry(diff["scenario"].as_str().expect("scenario").to_owned())
                .or_default();
            row[0] += 1;
            let at = ["both_right", "fixed", "broken", "still_wrong"]
                .iter()
                .position(|c| *c == class)
                .expect("a class");
            row[at + 1] += 1;
        }
    }
    assert!(
        pairs > 0,
        "the fixture's clips are judged under both models: {cmp}"
    );
    let mut table_total = 0;
    for row in cmp["scenarios"].as_array().expect("scenarios") {
        let scenario = row["scenario"].as_str().expect("a scenario row");
        let counts = recount.get(scenario).copied().unwrap_or_default();
        let got = ["n", "both_right", "fixed", "broken", "both_wrong"]
            .map(|k| row[k].as_u64().expect("a count"));
        assert_eq!(got, counts, "{scenario}: {row}");
        table_total += got[0];
        let (bb, cc) = (got[3], got[2]);
        assert_eq!(row["mcnemar"]["b"], bb);
        assert_eq!(row["mcnemar"]["c"], cc);
        let p = row["mcnemar"]["p"].as_f64().expect("p");
        assert!((p - exact_mcnemar_p(bb, cc)).abs() < 1e-9, "{row}");
        assert_eq!(row["mcnemar"]["method"], "exact_binomial");
    }
    assert_eq!(cmp["all"]["n"].as_u64(), Some(table_total));
    assert_eq!(table_total, pairs);

    // The grid's page: A's list with each clip's diff, the changed facet counted.
    let page = server
        .get_json(
            &s,
            &format!("/api/compare/clips?model={a}&model_b={b}&sort=-delta_p_go"),
        )
        .await;
    let diffs = page["diffs"].as_array().expect("diffs");
    let items = page["list"]["items"].as_array().expect("items");
    assert_eq!(diffs.len(), items.len());
    for (item, diff) in items.iter().zip(diffs) {
        assert_eq!(item["id"], diff["id"]);
        assert_eq!(item["verdict"], diff["verdict_a"]);
    }
    let deltas: Vec<f64> = diffs
        .iter()
        .filter_map(|d| d["delta_p_go"].as_f64())
        .collect();
    assert!(
        deltas.windows(2).all(|w| w[0] >= w[1]),
        "largest |ΔP(go)| first: {deltas:?}"
    );
    let facet: HashMap<String, u64> = page["changed"]
        .as_array()
        .expect("changed facet")
        .iter()
        .map(|p| {
            (
                p[0].as_str().expect("value").to_owned(),
                p[1].as_u64().expect("count"),
            )
        })
        .collect();
    for (value, n) in &facet {
        let expected = clips
            .iter()
            .filter(|d| {
                if value == "changed_object" {
                    d["changed_object"] == true
                } else {
                    d["class"] == value.as_str()
                }
            })
            .count() as u64;
        assert_eq!(*n, expected, "{value}");
        let filtered = server
            .get_json(
                &s,
                &format!("/api/compare/clips?model={a}&model_b={b}&changed={value}"),
            )
            .await;
        assert_eq!(filtered["list"]["total"].as_u64(), Some(*n), "{value}");
    }
    assert_eq!(
        facet.len(),
        4,
        "fixed, broken, still_wrong, changed_object: {facet:?}"
    );
}

#[tokio::test]
async fn bad_input_names_the_parameter_and_changes_nothing() {
    let (_store, server) = scored_store();
    let s = server.local_session().await;
    let before = server
        .get_json(&s, "/api/compare?model_b=causeway-synth-v2-boxes")
        .await;
    for (path, field) in [
        ("/api/compare", "model_b"),
        ("/api/compare?model_b=no-such-model", "model_b"),
        (
            "/api/compare?model_b=causeway-synth-v2&model=causeway-synth-v2",
            "model_b",
        ),
        (
            "/api/compare?model_b=causeway-synth-v2-boxes&split=holdout",
            "split",
        ),
        (
            "/api/compare?model_b=causeway-synth-v2-boxes&dataset=nope",
            "dataset",
        ),
        (
            "/api/compare?model_b=causeway-synth-v2-boxes&operator=blur",
            "operator",
        ),
        (
            "/api/compare/clips?model_b=causeway-synth-v2-boxes&changed=improved",
            "changed",
        ),
        (
            "/api/compare/clips?model_b=causeway-synth-v2-boxes&limit=lots",
            "limit",
        ),
        ("/api/compare/clips", "model_b"),
    ] {
        let r = server
            .request(&s, reqwest::Method::GET, path)
            .send()
            .await
            .expect("get");
        let body = assert_error(r, 400, "bad_request").await;
        let message = body["error"]["message"].as_str().unwrap_or_default();
        assert!(message.contains(field), "{path}: {message}");
    }
    let after = server
        .get_json(&s, "/api/compare?model_b=causeway-synth-v2-boxes")
        .await;
    assert_eq!(before, after);
}
