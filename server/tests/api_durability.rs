//! A label a reviewer was told is saved is never lost: a `causeway serve` child is killed
//! with SIGKILL in the middle of a stream of label writes, a hundred times over; after each
//! restart every write that got a 2xx is there with its audit row, and at the end the
//! database passes `PRAGMA integrity_check`.

mod api_support;

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use api_support::*;
use reqwest::Method;
use serde_json::{Value, json};

const RESTARTS: u64 = 100;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn acknowledged_label_writes_survive_a_hundred_kills() {
    let store = Store::new();
    // version → the risk object that write set, for every write answered 2xx.
    let acked: Arc<Mutex<BTreeMap<u64, u64>>> = Arc::new(Mutex::new(BTreeMap::new()));
    let mut clip_id = None;
    for round in 0..RESTARTS {
        let mut server = Server::start(&store, &[]);
        let session = server.local_session().await;
        let id = match clip_id {
            Some(id) => id,
            None => {
                let id = server.clip_id(&session, "clip-a").await;
                clip_id = Some(id);
                id
            }
        };
        let so_far = acked.lock().expect("lock").clone();
        check(&server, &session, id, &so_far).await;

        // Write as fast as answers come, from the version the store holds now.
        let current = server.get_json(&session, &format!("/api/clips/{id}")).await;
        let mut version = current["label"]["version"].as_u64().unwrap_or(0);
        let writer = {
            let (http, origin, url, session, acked) = (
                server.http.clone(),
                server.base.clone(),
                server.url(&format!("/api/clips/{id}/label")),
                session.clone(),
                acked.clone(),
            );
            tokio::spawn(async move {
                loop {
                    let track = (version % 3) + 1;
                    let sent = http
                        .request(Method::PUT, &url)
                        .header("origin", &origin)
                        .header("x-csrf-token", &session.csrf)
                        .json(&json!({"risk_objects": [track], "cause": "object", "version": version}))
                        .send()
                        .await;
                    let Ok(response) = sent else { return };
                    if !response.status().is_success() {
                        return;
                    }
                    let Ok(body) = response.json::<Value>().await else {
                        return;
                    };
                    let Some(saved) = body["version"].as_u64() else {
                        return;
                    };
                    acked.lock().expect("lock").insert(saved, track);
                    version = saved;
                }
            })
        };
        // Kill at a different moment each round (5–84 ms into the stream).
        tokio::time::sleep(Duration::from_millis(5 + (round * 37) % 80)).await;
        server.kill();
        let _ = writer.await;
    }
    let acked = acked.lock().expect("lock").clone();
    assert!(
        acked.len() as u64 >= RESTARTS,
        "the stream really wrote ({} acknowledged writes)",
        acked.len()
    );
    let server = Server::start(&store, &[]);
    let session = server.local_session().await;
    check(&server, &session, clip_id.expect("clip"), &acked).await;
    drop(server);

    let pool = sqlx::SqlitePool::connect_with(
        sqlx::sqlite::SqliteConnectOptions::new().filename(store.db()),
    )
    .await
    .expect("open");
    let integrity: String = sqlx::query_scalar("PRAGMA integrity_check")
        .fetch_one(&pool)
        .await
        .expect("integrity check");
    assert_eq!(integrity, "ok");
    let audit_rows: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM review_audit")
        .fetch_one(&pool)
        .await
        .expect("count");
    assert!(audit_rows as usize >= acked.len());
    pool.close().await;
}

/// Every acknowledged version is in the history with the state that was sent, and the label
/// is at least as new as the newest acknowledged write.
async fn check(server: &Server, session: &Session, id: i64, acked: &BTreeMap<u64, u64>) {
    let history = server
        .get_json(session, &format!("/api/clips/{id}/label/history"))
        .await;
    let by_version: BTreeMap<u64, Value> = history
        .as_array()
        .expect("history")
        .iter()
        .map(|h| (h["version"].as_u64().expect("version"), h["after"].clone()))
        .collect();
    for (version, track) in acked {
        let after = by_version
            .get(version)
            .unwrap_or_else(|| panic!("acknowledged version {version} has no audit row"));
        assert_eq!(after["risk_objects"], json!([track]), "version {version}");
    }
    if let Some((newest, _)) = acked.last_key_value() {
        let clip = server.get_json(session, &format!("/api/clips/{id}")).await;
        let now = clip["label"]["version"].as_u64().expect("a label");
        assert!(
            now >= *newest,
            "label at version {now}, but {newest} was acknowledged"
        );
    }
}
