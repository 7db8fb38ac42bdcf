//! The HTTP API end to end: a real `causeway serve` child on a free loopback port, a fresh
//! SQLite file, the shipped reference model through the real ONNX Runtime.

mod api_support;

use api_support::*;
use reqwest::Method;
use serde_json::{Value, json};

async fn local() -> (Store, Server, Session) {
    let store = Store::new();
    let server = Server::start(&store, &[]);
    let session = server.local_session().await;
    (store, server, session)
}

#[tokio::test]
async fn the_session_says_local_mode_and_hands_out_a_csrf_token() {
    let (_store, server, _) = local().await;
    let info = server.get_json(&Session::default(), "/api/session").await;
    assert_eq!(info["user"], "local");
    assert_eq!(info["role"], "reviewer");
    assert_eq!(info["local_mode"], true);
    assert_eq!(info["csrf_token"].as_str().map(str::len), Some(64));
}

#[tokio::test]
async fn the_catalogue_lists_the_data_set_and_the_served_model() {
    let (_store, server, s) = local().await;
    let datasets = server.get_json(&s, "/api/datasets").await;
    assert_eq!(datasets[0]["name"], "fixture");
    assert_eq!(datasets[0]["clips"], 7);
    let models = server.get_json(&s, "/api/models").await;
    assert_eq!(models[0]["name"], "causeway-synth-v2");
    assert_eq!(models[0]["served"], true);
    assert_eq!(models[0]["sha256"].as_str().map(str::len), Some(64));
}

#[tokio::test]
async fn a_clip_is_scored_on_first_request_and_its_numbers_follow_the_decision_rule() {
    let (_store, server, s) = local().await;
    let id = server.clip_id(&s, "clip-a").await;
    let clip = server.get_json(&s, &format!("/api/clips/{id}")).await;
    assert_eq!(clip["clip"], "clip-a");
    assert_eq!(clip["frames"].as_array().map(Vec::len), Some(5));
    assert_eq!(clip["tracks"].as_array().map(Vec::len), Some(3));
    assert_eq!(clip["ground_truth"]["risk_objects"], json!([1]));
    let results = &clip["results"];
    assert_eq!(results["provenance"]["model"]["name"], "causeway-synth-v2");
    assert_eq!(results["provenance"]["operator"], "conv-mask");
    assert_eq!(results["stale"], false);
    let windows = results["windows"].as_array().expect("windows");
    assert_eq!(windows.len(), 3, "T = 3 over 5 frames");
    for w in windows {
        let scores: Vec<(u64, f64)> = w["scores"]
            .as_array()
            .expect("scores")
            .iter()
            .map(|s| {
                (
                    s["track"].as_u64().expect("track"),
                    s["p_go_removed"].as_f64().expect("p"),
                )
            })
            .collect();
        assert_eq!(scores.len(), 3, "every track of the last frame has a score");
        let best = scores
            .iter()
            .fold(None::<(u64, f64)>, |b, &(t, p)| match b {
                Some((bt, bp)) if bp > p || (bp == p && bt < t) => Some((bt, bp)),
                _ => Some((t, p)),
            })
            .map(|(t, _)| t);
        assert_eq!(
            w["risk_object"].as_u64(),
            best,
            "the paper's rule is the arg max"
        );
        let factual = w["factual_p_go"].as_f64().expect("factual");
        let abstaining = w["abstaining_risk_object"].as_u64();
        let frees = scores.iter().any(|&(t, p)| Some(t) == best && p > 0.5);
        assert_eq!(
            abstaining,
            if factual <= 0.5 && frees { best } else { None }
        );
    }
    // The same numbers come back from the list's verdict.
    let list = server
        .get_json(&s, "/api/clips?scenario=crossing_vehicle")
        .await;
    let item = list["items"]
        .as_array()
        .expect("items")
        .iter()
        .find(|i| i["clip"] == "clip-a")
        .expect("clip-a listed")
        .clone();
    assert!(
        item["verdict"].is_string(),
        "a scored clip has a verdict: {item}"
    );
    let last = windows.last().expect("a window");
    assert_eq!(item["factual_p_go"], last["factual_p_go"]);
}

#[tokio::test]
async fn the_clip_list_filters_counts_facets_and_refuses_unknown_values() {
    let (_store, server, s) = local().await;
    let all = server.get_json(&s, "/api/clips").await;
    assert_eq!(all["total"], 7);
    let go = server.get_json(&s, "/api/clips?scenario=go").await;
    assert_eq!(go["total"], 1);
    assert_eq!(go["items"][0]["clip"], "cruise-a");
    // Facets count the other filters only: the scenario facet still shows both scenarios.
    let facets = &go["facets"]["scenario"];
    assert!(facets.to_string().contains("crossing_vehicle"), "{facets}");
    let page = server.get_json(&s, "/api/clips?limit=2&offset=2").await;
    assert_eq!(page["items"].as_array().map(Vec::len), Some(2));
    assert_eq!(page["total"], 7);
    for bad in [
        "verdict=maybe",
        "scenario=moon",
        "sort=colour",
        "limit=x",
        "iou=2",
        "reviewed=perhaps",
        "operator=blur",
    ] {
        let r = server
            .request(&s, Method::GET, &format!("/api/clips?{bad}"))
            .send()
            .await
            .expect("send");
        let body = assert_error(r, 400, "bad_request").await;
        let field = bad.split('=').next().expect("field");
        assert!(
            body["error"]["message"]
                .as_str()
                .is_some_and(|m| m.starts_with(field)),
            "the message names {field}: {body}"
        );
    }
}

#[tokio::test]
async fn a_what_if_is_computed_once_then_served_from_the_cache() {
    let (_store, server, s) = local().await;
    let id = server.clip_id(&s, "clip-b").await;
    let ask = |removed: Value| {
        server
            .request(&s, Method::POST, &format!("/api/clips/{id}/interventions"))
            .json(&json!({"window_end": 4, "removed": removed}))
            .send()
    };
    let first: Value = ask(json!([2, 1]))
        .await
        .expect("send")
        .json()
        .await
        .expect("json");
    assert_eq!(first["cached"], false, "{first}");
    assert_eq!(first["removed"], json!([1, 2]), "canonical order");
    assert_eq!(first["operator"], "conv-mask");
    let p = first["p_go"].as_f64().expect("p_go");
    assert!((0.0..=1.0).contains(&p));
    let again: Value = ask(json!([1, 2]))
        .await
        .expect("send")
        .json()
        .await
        .expect("json");
    assert_eq!(again["cached"], true);
    assert_eq!(again["p_go"], first["p_go"], "the number is the stored one");
    assert_eq!(again["factual_p_go"], first["factual_p_go"]);
    // A single removal agrees with the clip's stored score for that track.
    let single: Value = ask(json!([1]))
        .await
        .expect("send")
        .json()
        .await
        .expect("json");
    let clip = server.get_json(&s, &format!("/api/clips/{id}")).await;
    let w = clip["results"]["windows"]
        .as_array()
        .expect("windows")
        .iter()
        .find(|w| w["window"]["end_frame"] == 4)
        .expect("window 4")
        .clone();
    let stored = w["scores"]
        .as_array()
        .expect("scores")
        .iter()
        .find(|s| s["track"] == 1)
        .expect("track 1")["p_go_removed"]
        .clone();
    assert_eq!(single["p_go"], stored);
    assert_eq!(single["factual_p_go"], w["factual_p_go"]);
}

#[tokio::test]
async fn a_bad_what_if_names_the_field_that_is_wrong() {
    let (_store, server, s) = local().await;
    let id = server.clip_id(&s, "clip-a").await;
    let post = |body: Value| {
        server
            .request(&s, Method::POST, &format!("/api/clips/{id}/interventions"))
            .json(&body)
            .send()
    };
    let cases = [
        (json!({"window_end": 4, "removed": [99]}), "removed"),
        (json!({"window_end": 1, "removed": []}), "window_end"),
        (json!({"window_end": 40, "removed": []}), "window_end"),
        (json!({"window_end": 4, "removed": ["one"]}), "removed[0]"),
        (json!({"removed": []}), "body"),
        (
            json!({"window_end": 4, "removed": [], "operator": "blur"}),
            "operator",
        ),
        (
            json!({"window_end": 4, "removed": [], "model": "nope"}),
            "model",
        ),
    ];
    for (body, field) in cases {
        let r = post(body.clone()).await.expect("send");
        let err = assert_error(r, 400, "bad_request").await;
        let message = err["error"]["message"].as_str().expect("message");
        assert!(message.starts_with(field), "{body} → {message}");
    }
    let r = server
        .request(&s, Method::POST, "/api/clips/99999/interventions")
        .json(&json!({"window_end": 4, "removed": []}))
        .send()
        .await
        .expect("send");
    assert_error(r, 404, "not_found").await;
}

#[tokio::test]
async fn malformed_oversized_and_non_json_bodies_get_a_clear_4xx() {
    let (_store, server, s) = local().await;
    let id = server.clip_id(&s, "clip-a").await;
    let path = format!("/api/clips/{id}/label");
    let r = server
        .request(&s, Method::PUT, &path)
        .header("content-type", "application/json")
        .body("{\"risk_objects\": [1,")
        .send()
        .await
        .expect("send");
    assert_error(r, 400, "bad_request").await;
    let r = server
        .request(&s, Method::PUT, &path)
        .header("content-type", "text/plain")
        .body("risk=1")
        .send()
        .await
        .expect("send");
    assert_error(r, 415, "unsupported_media_type").await;
    let r = server
        .request(&s, Method::GET, "/api/no-such-route")
        .send()
        .await
        .expect("send");
    assert_error(r, 404, "not_found").await;
    // Last: the server refuses an oversized body without reading it and closes that
    // connection, so nothing may be sent on it afterwards.
    let huge = format!(
        "{{\"risk_objects\": [1], \"cause\": \"object\", \"version\": 0, \"comment\": \"{}\"}}",
        "x".repeat(200_000)
    );
    let r = server
        .request(&s, Method::PUT, &path)
        .header("content-type", "application/json")
        .body(huge)
        .send()
        .await
        .expect("send");
    assert_error(r, 413, "payload_too_large").await;
}

#[tokio::test]
async fn a_state_changing_request_without_the_csrf_token_is_refused() {
    let (_store, server, s) = local().await;
    let id = server.clip_id(&s, "clip-a").await;
    let body = json!({"risk_objects": [1], "cause": "object", "version": 0});
    // From the server's own origin (a foreign one is refused before the token is looked at:
    // server/tests/api_rebinding.rs), so what is refused here is the missing or wrong token.
    let r = server
        .http
        .put(server.url(&format!("/api/clips/{id}/label")))
        .header("origin", &server.base)
        .json(&body)
        .send()
        .await
        .expect("send");
    assert_error(r, 403, "csrf").await;
    let r = server
        .http
        .put(server.url(&format!("/api/clips/{id}/label")))
        .header("origin", &server.base)
        .header("x-csrf-token", "0".repeat(64))
        .json(&body)
        .send()
        .await
        .expect("send");
    assert_error(r, 403, "csrf").await;
    let history = server
        .get_json(&s, &format!("/api/clips/{id}/label/history"))
        .await;
    assert_eq!(history, json!([]), "nothing was written");
}

#[tokio::test]
async fn labels_are_versioned_audited_refused_when_stale_and_undone_as_a_new_version() {
    let (_store, server, s) = local().await;
    let id = server.clip_id(&s, "clip-c").await;
    let path = format!("/api/clips/{id}/label");
    let put = |body: Value| server.request(&s, Method::PUT, &path).json(&body).send();
    let first: Value =
        put(json!({"risk_objects": [2], "cause": "object", "comment": "the van", "version": 0}))
            .await
            .expect("send")
            .json()
            .await
            .expect("json");
    assert_eq!(first["version"], 1, "{first}");
    assert_eq!(first["label"]["reviewer"], "local");
    let second: Value =
        put(json!({"risk_objects": [3, 1], "cause": "object", "ambiguous": true, "version": 1}))
            .await
            .expect("send")
            .json()
            .await
            .expect("json");
    assert_eq!(second["version"], 2);
    assert_eq!(second["label"]["risk_objects"], json!([1, 3]));

    // Someone who still sees version 1 is told, with the label as it now is.
    let stale = put(json!({"risk_objects": [2], "cause": "object", "version": 1}))
        .await
        .expect("send");
    let conflict = assert_error(stale, 409, "version_conflict").await;
    assert_eq!(conflict["current"]["version"], 2);
    assert_eq!(conflict["current"]["risk_objects"], json!([1, 3]));

    for (body, field) in [
        (
            json!({"risk_objects": [9], "cause": "object", "version": 2}),
            "risk_objects[0]",
        ),
        (
            json!({"risk_objects": [], "cause": "object", "version": 2}),
            "risk_objects",
        ),
        (
            json!({"risk_objects": [1], "cause": "stop_sign", "version": 2}),
            "risk_objects",
        ),
        (
            json!({"risk_objects": [], "cause": "moon", "version": 2}),
            "cause",
        ),
    ] {
        let r = put(body.clone()).await.expect("send");
        let err = assert_error(r, 400, "bad_request").await;
        assert!(
            err["error"]["message"]
                .as_str()
                .is_some_and(|m| m.starts_with(field)),
            "{body} → {err}"
        );
    }

    let undo: Value = server
        .request(&s, Method::POST, &format!("/api/clips/{id}/label/undo"))
        .json(&json!({"version": 2}))
        .send()
        .await
        .expect("send")
        .json()
        .await
        .expect("json");
    assert_eq!(undo["version"], 3);
    assert_eq!(undo["label"]["risk_objects"], json!([2]));
    assert_eq!(undo["label"]["comment"], "the van");

    let history = server
        .get_json(&s, &format!("/api/clips/{id}/label/history"))
        .await;
    let history = history.as_array().expect("history");
    assert_eq!(
        history.len(),
        3,
        "two saves and an undo; refused edits leave no row"
    );
    assert_eq!(history[0]["before"], Value::Null);
    assert_eq!(history[1]["before"]["risk_objects"], json!([2]));
    assert_eq!(history[2]["action"], "undo");
    assert!(history.iter().all(|h| h["reviewer"] == "local"));

    let clip = server.get_json(&s, &format!("/api/clips/{id}")).await;
    assert_eq!(clip["label"]["version"], 3);
    assert_eq!(
        clip["ground_truth"]["risk_objects"],
        json!([1]),
        "ground truth untouched"
    );
}

#[tokio::test]
async fn metrics_use_reviewed_labels_and_say_how_many() {
    let (_store, server, s) = local().await;
    let before = server.get_json(&s, "/api/metrics?split=test").await;
    assert_eq!(before["overridden_clips"], 0);
    assert!(
        before["table"]["methods"]
            .as_array()
            .is_some_and(|m| !m.is_empty())
    );
    let id = server.clip_id(&s, "clip-d").await;
    let r = server
        .request(&s, Method::PUT, &format!("/api/clips/{id}/label"))
        .json(&json!({"risk_objects": [2], "cause": "object", "version": 0}))
        .send()
        .await
        .expect("send");
    assert_eq!(r.status(), 200);
    let after = server.get_json(&s, "/api/metrics?split=test").await;
    assert_eq!(after["overridden_clips"], 1);
    assert_eq!(after["disagreeing_clips"], 1);
    let r = server
        .request(&s, Method::GET, "/api/metrics?split=later")
        .send()
        .await
        .expect("send");
    assert_error(r, 400, "bad_request").await;
}

#[tokio::test]
async fn labels_export_as_json_csv_and_riskbench() {
    let (_store, server, s) = local().await;
    let id = server.clip_id(&s, "clip-e").await;
    let r = server
        .request(&s, Method::PUT, &format!("/api/clips/{id}/label"))
        .json(&json!({"risk_objects": [3], "cause": "object", "comment": "=HYPERLINK(\"x\"), sure", "version": 0}))
        .send()
        .await
        .expect("send");
    assert_eq!(r.status(), 200);
    let json_rows = server
        .get_json(&s, "/api/export?format=json&reviewed_only=true")
        .await;
    assert_eq!(json_rows.as_array().map(Vec::len), Some(1));
    assert_eq!(json_rows[0]["label"]["risk_objects"], json!([3]));
    let riskbench = server.get_json(&s, "/api/export?format=riskbench").await;
    assert_eq!(riskbench["clip-e"], json!([3]), "the reviewer's label wins");
    assert_eq!(riskbench["clip-a"], json!([1]), "else the data set's");
    let csv = server
        .request(&s, Method::GET, "/api/export?format=csv&reviewed_only=true")
        .send()
        .await
        .expect("send")
        .text()
        .await
        .expect("text");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 2, "{csv}");
    assert!(
        lines[1].contains("\"'=HYPERLINK(\"\"x\"\"), sure\""),
        "quoted, formula defused: {}",
        lines[1]
    );
    let r = server
        .request(&s, Method::GET, "/api/export?format=xml")
        .send()
        .await
        .expect("send");
    assert_error(r, 400, "bad_request").await;
}

#[tokio::test]
async fn the_timeline_is_computed_once_and_cached() {
    let (_store, server, s) = local().await;
    let id = server.clip_id(&s, "cruise-a").await;
    let first = server
        .get_json(&s, &format!("/api/clips/{id}/timeline"))
        .await;
    assert_eq!(first["cached"], false);
    let windows = first["windows"].as_array().expect("windows");
    assert_eq!(windows.len(), 5, "7 frames, T = 3");
    assert_eq!(windows[0]["scores"].as_array().map(Vec::len), Some(1));
    assert_eq!(
        windows[4]["scores"].as_array().map(Vec::len),
        Some(0),
        "track 5 left"
    );
    let second = server
        .get_json(&s, &format!("/api/clips/{id}/timeline"))
        .await;
    assert_eq!(second["cached"], true);
    assert_eq!(second["windows"], first["windows"]);
}

#[tokio::test]
async fn frames_come_with_an_etag_and_a_path_escaping_the_data_set_is_not_found() {
    let (store, server, s) = local().await;
    let id = server.clip_id(&s, "clip-a").await;
    let r = server
        .request(&s, Method::GET, &format!("/api/clips/{id}/frames/0"))
        .send()
        .await
        .expect("send");
    assert_eq!(r.status(), 200);
    let etag = r.headers()["etag"].to_str().expect("etag").to_owned();
    assert!(
        r.headers()["cache-control"]
            .to_str()
            .expect("cc")
            .contains("max-age")
    );
    let again = server
        .request(&s, Method::GET, &format!("/api/clips/{id}/frames/0"))
        .header("if-none-match", &etag)
        .send()
        .await
        .expect("send");
    assert_eq!(again.status(), 304);
    for bad in ["5", "-1", "..", "0x1"] {
        let r = server
            .request(&s, Method::GET, &format!("/api/clips/{id}/frames/{bad}"))
            .send()
            .await
            .expect("send");
        assert_error(r, 404, "not_found").await;
    }
    // A frame file swapped for a symlink out of the data set is refused.
    let secret = store.dir.path().join("secret.jpg");
    std::fs::write(&secret, b"not for you").expect("write");
    let frame1 = store.data().join("clips/clip-a/frames/000001.png");
    assert!(frame1.is_file(), "fixture frame {}", frame1.display());
    std::fs::remove_file(&frame1).expect("remove");
    std::os::unix::fs::symlink(&secret, &frame1).expect("symlink");
    let r = server
        .request(&s, Method::GET, &format!("/api/clips/{id}/frames/1"))
        .send()
        .await
        .expect("send");
    assert_error(r, 404, "not_found").await;
}

#[tokio::test]
async fn a_frame_path_in_the_store_that_climbs_out_is_not_served() {
    let store = Store::new();
    let secret = store.dir.path().join("secret.txt");
    std::fs::write(&secret, b"not for you").expect("write");
    // Tamper with the store as a hostile import might: a frame path with `..`.
    let conn = sqlx_sqlite(&store.db()).await;
    sqlx::query(
        "UPDATE frames SET image = 'clips/clip-a/../../../secret.txt' WHERE frame_index = 2",
    )
    .execute(&conn)
    .await
    .expect("tamper");
    conn.close().await;
    let server = Server::start(&store, &[]);
    let s = server.local_session().await;
    let id = server.clip_id(&s, "clip-a").await;
    let r = server
        .request(&s, Method::GET, &format!("/api/clips/{id}/frames/2"))
        .send()
        .await
        .expect("send");
    assert_error(r, 404, "not_found").await;
}

async fn sqlx_sqlite(path: &std::path::Path) -> sqlx::SqlitePool {
    let options = sqlx::sqlite::SqliteConnectOptions::new().filename(path);
    sqlx::SqlitePool::connect_with(options)
        .await
        .expect("open the test database")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_full_engine_queue_answers_503_with_retry_after() {
    let store = Store::new();
    let server = Server::start(&store, &["--queue", "1"]);
    let s = server.local_session().await;
    let id = server.clip_id(&s, "clip-f").await;
    // Warm the decoded-clip cache so that every what-if below reaches the queue at once.
    let r = server
        .request(&s, Method::POST, &format!("/api/clips/{id}/interventions"))
        .json(&json!({"window_end": 2, "removed": []}))
        .send()
        .await
        .expect("send");
    assert_eq!(r.status(), 200);
    let mut requests = Vec::new();
    for end in [2u32, 3, 4] {
        for removed in [
            json!([1]),
            json!([2]),
            json!([3]),
            json!([1, 2]),
            json!([1, 3]),
            json!([2, 3]),
            json!([1, 2, 3]),
        ] {
            let r = server
                .request(&s, Method::POST, &format!("/api/clips/{id}/interventions"))
                .json(&json!({"window_end": end, "removed": removed}));
            requests.push(tokio::spawn(r.send()));
        }
    }
    let mut busy = 0;
    let mut ok = 0;
    for r in requests {
        let r = r.await.expect("join").expect("send");
        match r.status().as_u16() {
            200 => ok += 1,
            503 => {
                assert_eq!(r.headers()["retry-after"], "1");
                assert_error(r, 503, "busy").await;
                busy += 1;
            }
            other => panic!("unexpected status {other}"),
        }
    }
    assert!(ok >= 1, "some requests are answered");
    assert!(
        busy >= 1,
        "a full queue refuses instead of piling up ({ok} answered)"
    );
}

#[tokio::test]
async fn the_openapi_document_describes_every_route() {
    let (_store, server, _) = local().await;
    let doc = server
        .get_json(&Session::default(), "/api/openapi.json")
        .await;
    let paths = doc["paths"].as_object().expect("paths");
    for path in [
        "/api/session",
        "/api/login",
        "/api/clips",
        "/api/clips/{id}",
        "/api/clips/{id}/frames/{n}",
        "/api/clips/{id}/interventions",
        "/api/clips/{id}/timeline",
        "/api/clips/{id}/label",
        "/api/clips/{id}/label/history",
        "/api/clips/{id}/label/undo",
        "/api/metrics",
        "/api/export",
        "/api/users",
    ] {
        assert!(paths.contains_key(path), "{path} is documented");
    }
    assert!(doc["components"]["schemas"]["ClipDetail"].is_object());
}

#[tokio::test]
async fn without_a_frontend_build_the_root_says_how_to_build_it() {
    let (_store, server, _) = local().await;
    let page = server
        .http
        .get(server.url("/clips/3"))
        .send()
        .await
        .expect("send");
    assert_eq!(page.status(), 200);
    let text = page.text().await.expect("text");
    assert!(text.contains("scripts/build-frontend"), "{text}");
}
