//! Issue 26 item 3 end to end over HTTP, on a real `causeway serve` with accounts, its own
//! SQLite file and the shipped model through ONNX Runtime: the roles, the blind second label,
//! the audit, the queue's ranking, adjudication becoming the ground truth the metrics read,
//! and κ. Expected values are worked out here from the labels the test wrote, not taken from
//! the server's own code.

mod api_support;

use api_support::import_fixtures::{causeway, stderr};
use api_support::*;
use reqwest::Method;
use serde_json::{Value, json};

const PASSWORD: &str = "correct horse battery";

async fn accounts() -> (Store, Server) {
    let store = Store::new();
    store.add_user("ada", "admin", PASSWORD);
    store.add_user("rey", "reviewer", PASSWORD);
    store.add_user("sam", "reviewer", PASSWORD);
    store.add_user("vic", "viewer", PASSWORD);
    let server = Server::start(&store, &[]);
    (store, server)
}

async fn send(
    server: &Server,
    session: &Session,
    method: Method,
    path: &str,
    body: Value,
) -> (u16, Value) {
    let r = server
        .request(session, method, path)
        .json(&body)
        .send()
        .await
        .expect("send");
    let status = r.status().as_u16();
    let text = r.text().await.expect("body");
    (
        status,
        serde_json::from_str(&text).unwrap_or(Value::String(text)),
    )
}

async fn set_share(server: &Server, admin: &Session, share: f64) -> Value {
    let (status, body) = send(
        server,
        admin,
        Method::PUT,
        "/api/settings/double-labelling",
        json!({"share": share}),
    )
    .await;
    assert_eq!(status, 200, "{body}");
    body
}

async fn label(
    server: &Server,
    who: &Session,
    clip: i64,
    objects: &[u32],
    version: u32,
) -> (u16, Value) {
    let cause = if objects.is_empty() { "none" } else { "object" };
    send(
        server,
        who,
        Method::PUT,
        &format!("/api/clips/{clip}/label"),
        json!({"risk_objects": objects, "cause": cause, "version": version}),
    )
    .await
}

fn db(store: &Store) -> store_reader::Db {
    store_reader::Db(store.db())
}

/// Reads the store directly through sqlx (the server keeps writing to it meanwhile; WAL).
mod store_reader {
    pub struct Db(pub std::path::PathBuf);
    impl Db {
        pub async fn rows(&self, sql: &'static str) -> Vec<Vec<String>> {
            use sqlx::Row as _;
            let pool = sqlx::SqlitePool::connect(&format!("sqlite://{}?mode=ro", self.0.display()))
                .await
                .expect("open the store read-only");
            let rows = sqlx::query(sql).fetch_all(&pool).await.expect("query");
            let out = rows
                .iter()
                .map(|r| {
                    (0..r.columns().len())
                        .map(|i| {
                            r.try_get::<String, _>(i)
                                .or_else(|_| r.try_get::<f64, _>(i).map(|v| v.to_string()))
                                .or_else(|_| r.try_get::<i64, _>(i).map(|v| v.to_string()))
                                .unwrap_or_else(|_| "NULL".to_owned())
                        })
                        .collect()
                })
                .collect();
            pool.close().await;
            out
        }
    }
}

#[tokio::test]
async fn only_admins_change_the_share_and_adjudicate_and_each_refusal_is_json() {
    let (store, server) = accounts().await;
    let admin = server.login("ada", PASSWORD).await;
    let rey = server.login("rey", PASSWORD).await;
    let vic = server.login("vic", PASSWORD).await;
    let clip = server.clip_id(&admin, "clip-a").await;

    // A viewer may not read the queue (it shows reviewers' labels); a reviewer may.
    let r = server
        .request(&vic, Method::GET, "/api/disagreements")
        .send()
        .await
        .expect("send");
    assert_error(r, 403, "forbidden").await;
    server.get_json(&rey, "/api/disagreements").await;
    // Everyone reads κ.
    let k = server.get_json(&vic, "/api/agreement").await;
    assert_eq!(k["doubly_labelled"], 0);
    assert_eq!(k["risk_object"]["kappa"], Value::Null);

    for (who, session) in [("rey", &rey), ("vic", &vic)] {
        let r = server
            .request(session, Method::PUT, "/api/settings/double-labelling")
            .json(&json!({"share": 0.5}))
            .send()
            .await
            .expect("send");
        let body = assert_error(r, 403, "forbidden").await;
        assert!(
            body["error"]["message"]
                .as_str()
                .unwrap_or("")
                .contains("admin"),
            "{who}: {body}"
        );
        let r = server
            .request(
                session,
                Method::POST,
                &format!("/api/clips/{clip}/adjudication"),
            )
            .json(&json!({"pick": "first"}))
            .send()
            .await
            .expect("send");
        assert_error(r, 403, "forbidden").await;
    }
    // Bad shares are refused, naming the field, and write nothing.
    for bad in [json!({"share": 1.5}), json!({"share": -0.1})] {
        let r = server
            .request(&admin, Method::PUT, "/api/settings/double-labelling")
            .json(&bad)
            .send()
            .await
            .expect("send");
        let body = assert_error(r, 400, "bad_request").await;
        assert!(
            body["error"]["message"]
                .as_str()
                .unwrap_or("")
                .contains("share"),
            "{body}"
        );
    }
    let r = server
        .request(&admin, Method::PUT, "/api/settings/double-labelling")
        .json(&json!({"share": "half"}))
        .send()
        .await
        .expect("send");
    assert_eq!(r.status(), 400);
    assert_eq!(
        server
            .get_json(&rey, "/api/settings/double-labelling")
            .await["share"],
        0.0
    );

    let all = set_share(&server, &admin, 1.0).await;
    assert_eq!(all["share"], 1.0);
    assert_eq!(all["updated_by"], "ada");
    assert_eq!(
        all["assigned_clips"], 7,
        "share 1 chooses every clip of the fixture: {all}"
    );
    let none = set_share(&server, &admin, 0.0).await;
    assert_eq!(none["assigned_clips"], 0);
    let audit = db(&store)
        .rows("SELECT admin, old_share, new_share FROM review_settings_audit ORDER BY id")
        .await;
    assert_eq!(
        audit,
        vec![
            vec!["ada".to_owned(), "0".to_owned(), "1".to_owned()],
            vec!["ada".to_owned(), "1".to_owned(), "0".to_owned()],
        ]
    );

    // Adjudication needs two labels; the refusal says so and writes nothing.
    let (status, body) = send(
        &server,
        &admin,
        Method::POST,
        &format!("/api/clips/{clip}/adjudication"),
        json!({"pick": "first"}),
    )
    .await;
    assert_eq!(status, 400, "{body}");
    assert!(
        body["error"]["message"]
            .as_str()
            .unwrap_or("")
            .contains("no reviewer's label"),
        "{body}"
    );
    let (status, _) = send(
        &server,
        &admin,
        Method::POST,
        "/api/clips/99999/adjudication",
        json!({"pick": "first"}),
    )
    .await;
    assert_eq!(status, 404);
    let (status, body) = send(
        &server,
        &admin,
        Method::POST,
        &format!("/api/clips/{clip}/adjudication"),
        json!({"pick": "maybe"}),
    )
    .await;
    assert_eq!(status, 400, "{body}");
    assert!(
        db(&store)
            .rows("SELECT id FROM adjudications")
            .await
            .is_empty()
    );
}

#[tokio::test]
async fn a_blind_second_label_hides_the_first_and_an_adjudication_becomes_the_ground_truth() {
    let (store, server) = accounts().await;
    let admin = server.login("ada", PASSWORD).await;
    let rey = server.login("rey", PASSWORD).await;
    let sam = server.login("sam", PASSWORD).await;
    let clip = server.clip_id(&admin, "clip-a").await;
    set_share(&server, &admin, 1.0).await;

    // rey labels first: the ordinary label, the clip's ground truth.
    let (status, body) = label(&server, &rey, clip, &[1], 0).await;
    assert_eq!(status, 200, "{body}");
    let first_status = server
        .get_json(&rey, &format!("/api/clips/{clip}/double-label"))
        .await;
    assert_eq!(first_status["assigned"], true);
    assert_eq!(
        first_status["blind_second_label"], false,
        "the first reviewer is not blind"
    );

    // sam is asked for the blind second label: nothing of rey's reaches sam.
    let status = server
        .get_json(&sam, &format!("/api/clips/{clip}/double-label"))
        .await;
    assert_eq!(status["blind_second_label"], true, "{status}");
    assert_eq!(status["second_saved"], false);
    let seen = server.get_json(&sam, &format!("/api/clips/{clip}")).await;
    assert_eq!(
        seen["label"],
        Value::Null,
        "the first label is hidden: {}",
        seen["label"]
    );
    let history = server
        .get_json(&sam, &format!("/api/clips/{clip}/label/history"))
        .await;
    assert_eq!(history, json!([]));
    let queue = server.get_json(&sam, "/api/disagreements").await;
    assert!(
        queue["blind_for_you"]
            .as_array()
            .expect("list")
            .iter()
            .any(|c| c["id"] == clip),
        "{queue}"
    );
    assert!(
        !serde_json::to_string(&queue["model_disagreements"])
            .expect("json")
            .contains("\"rey\""),
        "the queue shows sam no label of rey's before sam saved: {queue}"
    );
    // A viewer is nobody's second reviewer.
    let vic = server.login("vic", PASSWORD).await;
    assert_eq!(
        server
            .get_json(&vic, &format!("/api/clips/{clip}/double-label"))
            .await["blind_second_label"],
        false
    );

    // sam saves a different label (version 0: sam's own second label is new).
    let (code, saved) = label(&server, &sam, clip, &[2], 0).await;
    assert_eq!(code, 200, "{saved}");
    assert_eq!(saved["version"], 1);
    assert_eq!(saved["label"]["reviewer"], "sam");
    // It went to the second label: the ground truth is still rey's.
    let truth = server.get_json(&admin, &format!("/api/clips/{clip}")).await;
    assert_eq!(truth["label"]["risk_objects"], json!([1]));
    assert_eq!(truth["label"]["reviewer"], "rey");
    // sam edits their own second label, version-checked; a stale version is a 409 carrying
    // sam's label, not rey's.
    let (code, _) = label(&server, &sam, clip, &[3], 1).await;
    assert_eq!(code, 200);
    let (code, conflict) = label(&server, &sam, clip, &[2], 1).await;
    assert_eq!(code, 409, "{conflict}");
    assert_eq!(conflict["current"]["reviewer"], "sam", "{conflict}");
    let (code, _) = label(&server, &sam, clip, &[2], 2).await;
    assert_eq!(code, 200);
    // No undo on a blind second label.
    let (code, body) = send(
        &server,
        &sam,
        Method::POST,
        &format!("/api/clips/{clip}/label/undo"),
        json!({"version": 3}),
    )
    .await;
    assert_eq!(code, 400, "{body}");
    let audit = db(&store)
        .rows("SELECT reviewer, version, new_state FROM second_label_audit ORDER BY id")
        .await;
    assert_eq!(audit.len(), 3, "{audit:?}");
    assert!(audit.iter().all(|r| r[0] == "sam"));
    assert!(audit[2][2].contains("\"risk_objects\":[2]"), "{audit:?}");

    // Both labels now show side by side in the queue, for everyone who labels.
    let queue = server.get_json(&rey, "/api/disagreements").await;
    let rows = queue["reviewer_disagreements"].as_array().expect("list");
    assert_eq!(rows.len(), 1, "{queue}");
    assert_eq!(rows[0]["id"], clip);
    assert_eq!(rows[0]["first"]["reviewer"], "rey");
    assert_eq!(rows[0]["second"]["reviewer"], "sam");
    assert_eq!(rows[0]["risk_object_differs"], true);
    assert_eq!(rows[0]["go_stop_differs"], false);
    // κ over the one doubly-labelled clip: categories "1" and "2", p_o = 0, p_e = 1·0 = 0,
    // κ = (0 − 0) / (1 − 0) = 0; go/stop: both stop, p_e = 1: undefined.
    let k = server.get_json(&admin, "/api/agreement").await;
    assert_eq!(k["doubly_labelled"], 1);
    assert_eq!(k["risk_object"]["kappa"], 0.0);
    assert_eq!(k["go_stop"]["kappa"], Value::Null);

    // A new label by the admin must be a valid label of the clip.
    let (code, body) = send(
        &server,
        &admin,
        Method::POST,
        &format!("/api/clips/{clip}/adjudication"),
        json!({"pick": "new", "label": {"risk_objects": [9], "cause": "object", "version": 0}}),
    )
    .await;
    assert_eq!(code, 400, "{body}");
    assert!(
        body["error"]["message"]
            .as_str()
            .unwrap_or("")
            .contains("label.risk_objects[0]"),
        "{body}"
    );
    let (code, _) = send(
        &server,
        &admin,
        Method::POST,
        &format!("/api/clips/{clip}/adjudication"),
        json!({"pick": "new"}),
    )
    .await;
    assert_eq!(code, 400);

    // The admin picks sam's label: it becomes the ground truth, as a new audited version.
    let metrics_before = server.get_json(&admin, "/api/metrics").await;
    let (code, done) = send(
        &server,
        &admin,
        Method::POST,
        &format!("/api/clips/{clip}/adjudication"),
        json!({"pick": "second"}),
    )
    .await;
    assert_eq!(code, 200, "{done}");
    assert_eq!(done["admin"], "ada");
    assert_eq!(done["pick"], "second");
    assert_eq!(done["previous_ground_truth"]["risk_objects"], json!([1]));
    assert_eq!(done["ground_truth"]["risk_objects"], json!([2]));
    assert_eq!(done["ground_truth_version"], 2);
    let truth = server.get_json(&admin, &format!("/api/clips/{clip}")).await;
    assert_eq!(truth["label"]["risk_objects"], json!([2]));
    assert_eq!(truth["label"]["reviewer"], "ada");
    assert_eq!(truth["label"]["version"], 2);
    // The label history (review_audit) has the adjudication as rey's label's next version.
    let history = server
        .get_json(&admin, &format!("/api/clips/{clip}/label/history"))
        .await;
    let history = history.as_array().expect("history");
    assert_eq!(history.len(), 2);
    assert_eq!(history[1]["reviewer"], "ada");
    assert_eq!(history[1]["before"]["risk_objects"], json!([1]));
    assert_eq!(history[1]["after"]["risk_objects"], json!([2]));
    let adjudications = server
        .get_json(&rey, &format!("/api/clips/{clip}/adjudications"))
        .await;
    assert_eq!(adjudications.as_array().map(Vec::len), Some(1));
    // The grid and the export read the adjudicated truth; the metrics were recomputed.
    let listed = server.get_json(&admin, "/api/clips?limit=100").await;
    let row = listed["items"]
        .as_array()
        .expect("items")
        .iter()
        .find(|i| i["id"] == clip)
        .cloned()
        .expect("listed");
    assert_eq!(row["risk_objects"], json!([2]), "{row}");
    let export = server
        .get_json(&admin, "/api/export?format=json&reviewed_only=true")
        .await;
    assert_eq!(export[0]["label"]["risk_objects"], json!([2]));
    let metrics_after = server.get_json(&admin, "/api/metrics").await;
    assert_eq!(metrics_after["reviewed_clips"], 1);
    assert_ne!(metrics_before["table"], Value::Null);
    // Resolved: it leaves the reviewers' list; sam is no longer blind (the clip is decided);
    // κ still compares the two reviewers (rey's label as it was, sam's).
    let queue = server.get_json(&rey, "/api/disagreements").await;
    assert_eq!(queue["reviewer_disagreements"], json!([]));
    assert_eq!(
        server
            .get_json(&sam, &format!("/api/clips/{clip}/double-label"))
            .await["blind_second_label"],
        false
    );
    let k = server.get_json(&admin, "/api/agreement").await;
    assert_eq!(k["doubly_labelled"], 1);
    assert_eq!(k["risk_object"]["kappa"], 0.0);
    // The audit row names who decided, what they picked and both reviewers.
    let rows = db(&store)
        .rows("SELECT admin, pick, first_reviewer, second_reviewer FROM adjudications")
        .await;
    assert_eq!(
        rows,
        vec![vec![
            "ada".to_owned(),
            "second".to_owned(),
            "rey".to_owned(),
            "sam".to_owned()
        ]]
    );
}

#[tokio::test]
async fn the_model_list_is_ranked_by_the_models_margin_as_the_grid_reports_it() {
    let (_store, server) = accounts().await;
    let admin = server.login("ada", PASSWORD).await;
    let rey = server.login("rey", PASSWORD).await;
    // Crossing clips a–e get track 3 (the data set says 1) and clip-f "nothing made the
    // driver stop": some disagree with the model on the object, some on go/stop.
    for name in ["clip-a", "clip-b", "clip-c", "clip-d", "clip-e"] {
        let id = server.clip_id(&admin, name).await;
        // The first look scores the clip (a reviewer computes freely).
        server.get_json(&rey, &format!("/api/clips/{id}")).await;
        let (code, body) = label(&server, &rey, id, &[3], 0).await;
        assert_eq!(code, 200, "{body}");
    }
    let f = server.clip_id(&admin, "clip-f").await;
    server.get_json(&rey, &format!("/api/clips/{f}")).await;
    let (code, body) = label(&server, &rey, f, &[], 0).await;
    assert_eq!(code, 200, "{body}");

    // The expectation, from the grid's own numbers and the documented rule.
    let listed = server
        .get_json(&rey, "/api/clips?reviewed=true&limit=100")
        .await;
    let mut expected: Vec<(String, String, f64)> = Vec::new();
    for item in listed["items"].as_array().expect("items") {
        let clip = item["clip"].as_str().expect("clip").to_owned();
        let p_go = item["factual_p_go"].as_f64();
        let label_says_go = clip == "clip-f";
        if let Some(p) = p_go
            && (p >= 0.5) != label_says_go
        {
            expected.push((clip, "go_stop".into(), (p - 0.5).abs()));
            continue;
        }
        let verdict = item["verdict"].as_str().unwrap_or("");
        if !label_says_go && (verdict == "wrong" || verdict == "abstained") {
            expected.push((
                clip,
                "risk_object".into(),
                item["margin"].as_f64().unwrap_or(0.0),
            ));
        }
    }
    expected.sort_by(|a, b| b.2.total_cmp(&a.2).then_with(|| a.0.cmp(&b.0)));
    assert!(
        expected.len() >= 2,
        "the labels disagree with the model on several clips, so the order is tested: {listed}"
    );

    let queue = server.get_json(&rey, "/api/disagreements").await;
    let got: Vec<(String, String, f64)> = queue["model_disagreements"]
        .as_array()
        .expect("list")
        .iter()
        .map(|r| {
            (
                r["clip"].as_str().expect("clip").to_owned(),
                r["kind"].as_str().expect("kind").to_owned(),
                r["rank_value"].as_f64().expect("rank"),
            )
        })
        .collect();
    assert_eq!(got.len(), expected.len(), "{got:?} vs {expected:?}");
    for (g, e) in got.iter().zip(&expected) {
        assert_eq!((&g.0, &g.1), (&e.0, &e.1), "{got:?} vs {expected:?}");
        assert!((g.2 - e.2).abs() < 1e-5, "{got:?} vs {expected:?}");
    }
    assert!(
        got.windows(2).all(|w| w[0].2 >= w[1].2),
        "largest margin first: {got:?}"
    );
    assert!(
        queue["model"]["name"].as_str().is_some(),
        "{}",
        queue["model"]
    );
    // An unknown model is refused by name.
    let r = server
        .request(&rey, Method::GET, "/api/disagreements?model=no-such-model")
        .send()
        .await
        .expect("send");
    let status = r.status().as_u16();
    let body: Value = r.json().await.expect("json error");
    assert!(status == 400 || status == 404, "{status} {body}");
    assert!(
        body["error"]["message"]
            .as_str()
            .unwrap_or("")
            .contains("no-such-model"),
        "{body}"
    );
}

/// The fixture scored by the reference and the box-only model, served with both (for the
/// two-model diff), with the accounts above.
async fn scored_accounts() -> (Store, Server) {
    let store = Store::new();
    for name in ["ada", "rey", "sam"] {
        let role = if name == "ada" { "admin" } else { "reviewer" };
        store.add_user(name, role, PASSWORD);
    }
    let boxes = reference_model().with_file_name("causeway-synth-v2-boxes.onnx");
    for model in [reference_model(), boxes.clone()] {
        let out = causeway(
            store.dir.path(),
            &[
                "infer",
                "--db",
                store.db().to_str().expect("utf-8 path"),
                "--model",
                model.to_str().expect("utf-8 path"),
            ],
        );
        assert!(out.status.success(), "infer failed: {}", stderr(&out));
    }
    let server = Server::start(&store, &["--model", boxes.to_str().expect("utf-8 path")]);
    (store, server)
}

/// Everything `who` is shown about the clips that could carry a label: the clip list (rows
/// and facets), the evaluation table, the labels export, the data sets' counts, the two-model
/// diff (its per-clip rows and its list), and the clip's narrated GIF.
async fn everything_shown(server: &Server, who: &Session, clip: i64) -> Value {
    let list = server.get_json(who, "/api/clips?limit=100").await;
    let metrics = server.get_json(who, "/api/metrics").await;
    let export = server
        .get_json(who, "/api/export?format=json&reviewed_only=true")
        .await;
    let datasets = server.get_json(who, "/api/datasets").await;
    let models = server.get_json(who, "/api/models").await;
    let b = models[1]["sha256"]
        .as_str()
        .expect("a second model")
        .to_owned();
    let compare = server
        .get_json(who, &format!("/api/compare?model_b={b}"))
        .await;
    let compare_clips = server
        .get_json(who, &format!("/api/compare/clips?model_b={b}&limit=100"))
        .await;
    let gif = server
        .request(who, Method::GET, &format!("/api/clips/{clip}/export.gif"))
        .send()
        .await
        .expect("gif");
    assert_eq!(gif.status(), 200);
    let gif = gif.bytes().await.expect("gif bytes");
    use sha2::Digest as _;
    json!({
        "list": list["items"],
        "facets": list["facets"],
        "metrics": metrics,
        "export": export,
        "datasets": datasets,
        "compare": compare["clips"],
        "paired": compare["all"],
        "compare_clips": compare_clips["list"],
        "changed": compare_clips["changed"],
        "gif_sha256": format!("{:x}", sha2::Sha256::digest(&gif)),
    })
}

/// The parts of `shown` that differ from `before`, by name (for the assertion's message).
fn differing(before: &Value, shown: &Value) -> Vec<String> {
    before
        .as_object()
        .expect("object")
        .iter()
        .filter(|(k, v)| shown[k.as_str()] != **v)
        .map(|(k, _)| k.clone())
        .collect()
}

#[tokio::test]
async fn no_view_of_the_clips_lets_the_blind_second_reviewer_learn_the_first_label() {
    let (_store, server) = scored_accounts().await;
    let admin = server.login("ada", PASSWORD).await;
    let rey = server.login("rey", PASSWORD).await;
    let sam = server.login("sam", PASSWORD).await;
    let clip = server.clip_id(&admin, "clip-a").await;
    set_share(&server, &admin, 1.0).await;

    // What sam sees before anyone labelled: the data set's own ground truth (risk object 1).
    let before = everything_shown(&server, &sam, clip).await;
    assert_eq!(before["export"], json!([]), "{}", before["export"]);

    // rey labels clip-a against the data set: track 2, not 1.
    let (status, body) = label(&server, &rey, clip, &[2], 0).await;
    assert_eq!(status, 200, "{body}");

    // Every view rey has changed (the check that each view reads labels at all)…
    let reys = everything_shown(&server, &rey, clip).await;
    let changed_for_rey = differing(&before, &reys);
    for part in [
        "list",
        "facets",
        "metrics",
        "export",
        "compare_clips",
        "gif_sha256",
    ] {
        assert!(
            changed_for_rey.iter().any(|p| p == part),
            "rey's label does not show in {part}: the test could not catch a leak there"
        );
    }
    // …and no view of sam's did: every byte sam is shown is what it was before rey's label.
    let sams = everything_shown(&server, &sam, clip).await;
    assert_eq!(
        differing(&before, &sams),
        Vec::<String>::new(),
        "rey's first label reached sam"
    );
    assert!(
        !serde_json::to_string(&sams)
            .expect("json")
            .contains("\"rey\"")
    );

    // sam saves their own second label (track 3): sam's views show sam's label, never rey's.
    let (status, body) = label(&server, &sam, clip, &[3], 0).await;
    assert_eq!(status, 200, "{body}");
    let sams = everything_shown(&server, &sam, clip).await;
    let row = sams["list"]
        .as_array()
        .expect("items")
        .iter()
        .find(|r| r["id"] == clip)
        .cloned()
        .expect("listed");
    assert_eq!(row["risk_objects"], json!([3]), "{row}");
    assert_eq!(row["reviewed"], true);
    assert_eq!(sams["export"][0]["label"]["reviewer"], "sam");
    assert_eq!(sams["export"][0]["label"]["risk_objects"], json!([3]));
    assert_eq!(sams["metrics"]["reviewed_clips"], 1);
    assert!(
        !serde_json::to_string(&sams)
            .expect("json")
            .contains("\"rey\"")
    );
    // The ground truth is still rey's for everyone else.
    let ada_export = server
        .get_json(&admin, "/api/export?format=json&reviewed_only=true")
        .await;
    assert_eq!(ada_export[0]["label"]["reviewer"], "rey");
    assert_eq!(ada_export[0]["label"]["risk_objects"], json!([2]));

    // Once the admin adjudicates, the clip is decided and sam sees the truth like everyone.
    let (code, done) = send(
        &server,
        &admin,
        Method::POST,
        &format!("/api/clips/{clip}/adjudication"),
        json!({"pick": "first"}),
    )
    .await;
    assert_eq!(code, 200, "{done}");
    let sam_export = server
        .get_json(&sam, "/api/export?format=json&reviewed_only=true")
        .await;
    assert_eq!(sam_export[0]["label"]["risk_objects"], json!([2]));
}
