//! The flip lane's marks on real stored results (issue 26 item 4, "Done when"): the shipped
//! simulator's clips, imported into a real SQLite store, scored by the shipped reference model
//! through the real ONNX Runtime (`causeway infer`), then read back the way the clip view
//! reads them (`GET /api/clips/{id}` on a real `causeway serve`). The flips core computes from
//! that answer ([`causeway_core::flips::clip_flips`]) must be exactly the (frame, object)
//! pairs where the raw stored rows — the factual pass and each single-object removal, read
//! straight from the `results` table — lie on opposite sides of 0.5.

mod api_support;

use std::collections::{BTreeMap, BTreeSet};

use api_support::import_fixtures::{causeway, stderr};
use api_support::*;
use causeway_core::api::ClipDetail;
use causeway_core::flips::{clip_flips, flip_frames};

fn run(home: &std::path::Path, args: &[&str]) {
    let out = causeway(home, args);
    assert!(out.status.success(), "causeway {args:?}: {}", stderr(&out));
}

/// (frame, track) pairs where the stored factual P(go) and P(go | track removed) are on
/// opposite sides of 0.5, from the raw rows: a second reading of the definition, sharing no
/// code with core.
fn crossings_in_the_store(rows: &[(i64, String, f64)]) -> BTreeSet<(u32, u32)> {
    let factual: BTreeMap<i64, f64> = rows
        .iter()
        .filter(|(_, removed, _)| removed.is_empty())
        .map(|(end, _, p)| (*end, *p))
        .collect();
    rows.iter()
        .filter(|(_, removed, _)| !removed.is_empty() && !removed.contains(','))
        .filter_map(|(end, removed, p)| {
            let f = factual.get(end)?;
            ((*f > 0.5) != (*p > 0.5))
                .then(|| (*end as u32, removed.parse::<u32>().expect("a track id")))
        })
        .collect()
}

#[tokio::test]
async fn the_lanes_marks_are_the_frames_where_the_stored_numbers_cross_one_half() {
    let dir = tempfile::tempdir().expect("tempdir");
    let home = dir.path();
    let data = home.join("data");
    let db = home.join("causeway.db");
    let (data_s, db_s) = (data.to_string_lossy(), db.to_string_lossy());
    let model = reference_model();
    run(
        home,
        &["simulate", "--out", &data_s, "--clips", "8", "--seed", "7"],
    );
    run(home, &["import", &data_s, "--db", &db_s]);
    run(
        home,
        &["infer", "--db", &db_s, "--model", &model.to_string_lossy()],
    );

    let store = Store { dir };
    let server = Server::start(&store, &[]);
    let session = server.local_session().await;
    let list = server.get_json(&session, "/api/clips?limit=100").await;
    let ids: Vec<i64> = list["items"]
        .as_array()
        .expect("items")
        .iter()
        .filter_map(|i| i["id"].as_i64())
        .collect();
    assert_eq!(ids.len(), 8, "every simulated clip is listed");

    let pool = causeway::db::Db::open(&store.db())
        .await
        .expect("open the store");
    let mut flips_seen = 0;
    let mut clips_with_flips = 0;
    for id in ids {
        let detail: ClipDetail =
            serde_json::from_value(server.get_json(&session, &format!("/api/clips/{id}")).await)
                .expect("a clip detail");
        let results = detail
            .results
            .as_ref()
            .expect("the clip was scored by infer");
        assert!(!results.attention);
        assert_eq!(results.threshold, 0.5);
        let flips = clip_flips(results);
        let computed: BTreeSet<(u32, u32)> = flips.iter().map(|f| (f.frame, f.track.0)).collect();

        let rows: Vec<(i64, String, f64)> = sqlx::query_as(
            "SELECT window_end, removed, p_go FROM results \
             WHERE clip = ? AND model_sha256 = ? AND operator = 'conv-mask'",
        )
        .bind(id)
        .bind(&results.provenance.model.sha256)
        .fetch_all(pool.pool())
        .await
        .expect("the stored rows");
        assert!(!rows.is_empty(), "clip {id} has stored rows");
        let stored = crossings_in_the_store(&rows);
        assert_eq!(
            computed, stored,
            "clip {id}: the lane's flips are the store's crossings"
        );

        // Each mark's numbers are the stored ones, and the lane's frames are those pairs' frames.
        for f in &flips {
            let p = rows
                .iter()
                .find(|(end, removed, _)| {
                    *end == i64::from(f.frame) && *removed == f.track.0.to_string()
                })
                .map(|r| r.2)
                .expect("a stored row for the flip");
            assert_eq!(f.p_go_removed, p as f32);
        }
        let frames: BTreeSet<u32> = stored.iter().map(|(f, _)| *f).collect();
        assert_eq!(flip_frames(&flips), frames.into_iter().collect::<Vec<_>>());
        flips_seen += flips.len();
        clips_with_flips += usize::from(!flips.is_empty());
    }
    // Not vacuous: the shipped model flips its decision somewhere on these clips.
    assert!(
        flips_seen > 0 && clips_with_flips > 0,
        "no flip on any clip: the test would prove nothing"
    );
    pool.close().await;
}
