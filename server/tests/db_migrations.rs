//! Migration 4 rebuilds `clips` and `frames` (SQLite cannot relax NOT NULL in place) with
//! foreign keys off, outside sqlx's transaction. A store written at schema version 3 must come
//! through with every row, every reference and every cascade intact, and reviewers' labels
//! untouched: this test writes one by hand at version 3, opens it with the current binary's
//! migrator and checks.

use std::str::FromStr;

use causeway::db::ClipKey;
use causeway::db::{self, Db, MIGRATOR};
use sqlx::sqlite::{SqliteConnectOptions, SqlitePoolOptions};

const AT_VERSION_3: &str = "
INSERT INTO datasets (id, name, root, manifest, content_hash)
    VALUES (1, 'old', '/nowhere', '{}', 'abc');
INSERT INTO clips (id, dataset_id, clip_id, split, scenario, cause, labelled_start, labelled_end,
                   fps, image_width, image_height)
    VALUES (7, 1, 'c0001', 'test', 'crossing_vehicle', 'object', 1, 2, 3.0, 320, 192);
INSERT INTO frames (clip, frame_index, timestamp_s, image, ego_speed_mps, ego_yaw_rate_rps,
                    ego_x_m, ego_y_m, ego_heading_rad, behaviour, bev)
    VALUES (7, 0, 0.0, 'clips/c0001/frames/000000.jpg', 5.0, 0.0, 1.0, 2.0, 0.5, 'go', '[]'),
           (7, 1, 0.333, 'clips/c0001/frames/000001.jpg', 2.0, 0.0, 2.5, 2.0, 0.5, 'stop', '[]'),
           (7, 2, 0.667, 'clips/c0001/frames/000002.jpg', 0.0, 0.0, 3.0, 2.0, 0.5, 'stop', '[]');
INSERT INTO tracks (clip, track_id, category) VALUES (7, 3, 'vehicle');
INSERT INTO boxes (clip, track_id, frame_index, x1, y1, x2, y2, visibility)
    VALUES (7, 3, 0, 10, 10, 50, 40, 1.0), (7, 3, 1, 12, 10, 52, 40, 1.0);
INSERT INTO risk_objects (clip, track_id, position) VALUES (7, 3, 0);
INSERT INTO models (sha256, name, variant, card, path) VALUES ('f00d', 'm', 'v', '{}', 'm.onnx');
INSERT INTO results (clip, window_end, window_len, model_sha256, operator, removed, p_go,
                     logit_go, logit_stop, engine_version, elapsed_ms)
    VALUES (7, 2, 3, 'f00d', 'conv-mask', '', 0.25, -1.0, 0.1, 'e', 1.0);
INSERT INTO review_labels (dataset, clip_id, risk_objects, reviewer, version, cause)
    VALUES ('old', 'c0001', '3', 'ana', 2, 'object');
";

async fn count(db: &Db, table: &'static str) -> i64 {
    // The table names are this file's own constants, never input.
    sqlx::query_scalar(sqlx::AssertSqlSafe(format!("SELECT COUNT(*) FROM {table}")))
        .fetch_one(db.pool())
        .await
        .expect("count rows")
}

#[test]
fn a_version_3_store_keeps_every_row_reference_and_cascade_through_migration_4() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = dir.path().join("old.db");
    db::block_on(async {
        let options = SqliteConnectOptions::from_str(&format!("sqlite://{}", path.display()))
            .expect("options")
            .create_if_missing(true)
            .foreign_keys(true);
        let pool = SqlitePoolOptions::new()
            .max_connections(1)
            .connect_with(options)
            .await
            .expect("open a fresh file");
        MIGRATOR
            .run_to(3, &pool)
            .await
            .expect("migrate to version 3");
        sqlx::raw_sql(AT_VERSION_3)
            .execute(&pool)
            .await
            .expect("write a version-3 store");
        pool.close().await;

        let db = Db::open(&path)
            .await
            .expect("the current migrator opens it");
        let applied: i64 = sqlx::query_scalar("SELECT MAX(version) FROM _sqlx_migrations")
            .fetch_one(db.pool())
            .await
            .expect("migration bookkeeping");
        assert!(applied >= 11, "migrated to {applied}");
        for (table, rows) in [
            ("clips", 1),
            ("frames", 3),
            ("tracks", 1),
            ("boxes", 2),
            ("risk_objects", 1),
            ("results", 1),
            ("review_labels", 1),
        ] {
            assert_eq!(count(&db, table).await, rows, "{table}");
        }
        let broken: Vec<(String,)> =
            sqlx::query_as("SELECT \"table\" FROM pragma_foreign_key_check")
                .fetch_all(db.pool())
                .await
                .expect("foreign key check");
        assert!(broken.is_empty(), "broken references: {broken:?}");
        let fk_on: i64 = sqlx::query_scalar("PRAGMA foreign_keys")
            .fetch_one(db.pool())
            .await
            .expect("pragma");
        assert_eq!(fk_on, 1, "foreign keys are back on");
        // Version 11: frames is an ordinary rowid table (large rows do not belong in a WITHOUT
        // ROWID table's B-tree), still keyed by (clip, frame_index).
        let frames_sql: String = sqlx::query_scalar(
            "SELECT sql FROM sqlite_master WHERE type = 'table' AND name = 'frames'",
        )
        .fetch_one(db.pool())
        .await
        .expect("the frames table");
        assert!(!frames_sql.contains("WITHOUT ROWID"), "{frames_sql}");
        assert!(
            frames_sql.contains("PRIMARY KEY (clip, frame_index)"),
            "{frames_sql}"
        );

        let loaded = db::clips::load_clip(db.pool(), ClipKey(7))
            .await
            .expect("load")
            .expect("the clip is there");
        let clip = loaded.clip;
        assert_eq!(clip.cause, Some(causeway_core::Cause::Object));
        assert_eq!(clip.frames.len(), 3);
        assert_eq!(
            clip.frames[1].behaviour,
            Some(causeway_core::Behaviour::Stop)
        );
        assert_eq!(clip.frames[0].ego.map(|e| e.speed_mps), Some(5.0));
        assert_eq!(clip.risk_objects, vec![causeway_core::TrackId(3)]);
        let label = db::reviews::get_label(db.pool(), "old", &clip.id)
            .await
            .expect("read the label")
            .expect("the label survived");
        assert_eq!(label.version, 2);
        assert_eq!(label.state.window, None);

        // The rebuilt tables still cascade: deleting the data set removes everything under it.
        sqlx::query("DELETE FROM datasets WHERE id = 1")
            .execute(db.pool())
            .await
            .expect("delete the data set");
        for table in [
            "clips",
            "frames",
            "tracks",
            "boxes",
            "risk_objects",
            "results",
        ] {
            assert_eq!(count(&db, table).await, 0, "{table} after the cascade");
        }
        assert_eq!(
            count(&db, "review_labels").await,
            1,
            "labels outlive re-imports"
        );
        db.close().await;
    })
    .expect("runtime");
}

#[test]
fn a_fresh_store_accepts_footage_rows_and_refuses_half_an_ego() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = dir.path().join("new.db");
    db::block_on(async {
        let db = Db::open(&path).await.expect("open");
        sqlx::raw_sql(
            "INSERT INTO datasets (id, name, root, manifest, content_hash) VALUES (1, 'f', '/x', '{}', 'h');
             INSERT INTO clips (id, dataset_id, clip_id, split, scenario, cause, fps, image_width, image_height)
                 VALUES (1, 1, 'a', 'test', 'footage', NULL, 3.0, 640, 360);
             INSERT INTO frames (clip, frame_index, timestamp_s, image, behaviour)
                 VALUES (1, 0, 0.0, 'clips/a/frames/000000.jpg', NULL);",
        )
        .execute(db.pool())
        .await
        .expect("an unlabelled footage clip without ego fits the schema");
        let half = sqlx::query(
            "INSERT INTO frames (clip, frame_index, timestamp_s, image, ego_speed_mps)
             VALUES (1, 1, 0.333, 'clips/a/frames/000001.jpg', 3.0)",
        )
        .execute(db.pool())
        .await;
        assert!(half.is_err(), "an ego with only a speed was accepted");
        let loaded = db::clips::load_clip(db.pool(), ClipKey(1))
            .await
            .expect("load")
            .expect("there");
        assert_eq!(loaded.clip.cause, None);
        assert_eq!(loaded.clip.frames[0].ego, None);
        assert_eq!(loaded.clip.frames[0].behaviour, None);
        db.close().await;
    })
    .expect("runtime");
}
