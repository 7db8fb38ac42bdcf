//! The ego-motion rule's stored profiles (`migrations/0008_frame_motion.sql`,
//! `server/src/db/motion.rs`): a second `causeway evaluate` (a fresh process, so no in-memory
//! cache) reads them instead of decoding frames — it works with the frames deleted — a changed
//! algorithm recomputes, and the migration applies on a store written at schema version 7.

mod import_fixtures;

use std::str::FromStr;

use causeway::baselines::ego_motion;
use causeway::db::{self, Db, MIGRATOR};
use causeway_core::{ClipId, Split};
use import_fixtures::*;
use serde_json::Value;
use sqlx::sqlite::{SqliteConnectOptions, SqlitePoolOptions};

/// Two test clips and one train clip, imported; returns the directory (also `CAUSEWAY_HOME`),
/// the data set's directory and the clips.
fn imported() -> (
    tempfile::TempDir,
    std::path::PathBuf,
    Vec<(Split, causeway_core::Clip)>,
) {
    let tmp = tempfile::tempdir().expect("tempdir");
    let data = tmp.path().join("bench");
    let clips = vec![
        (Split::Test, crossing_clip("crossing")),
        (Split::Test, cruise_clip("cruise")),
        (Split::Train, crossing_clip("train-only")),
    ];
    write_frames(&data, &clips);
    let out = causeway(tmp.path(), &["import", data.to_str().expect("utf-8")]);
    assert!(out.status.success(), "{}", stderr(&out));
    (tmp, data, clips)
}

fn write_frames(data: &std::path::Path, clips: &[(Split, causeway_core::Clip)]) {
    let refs: Vec<(Split, &causeway_core::Clip)> = clips.iter().map(|(s, c)| (*s, c)).collect();
    write_dataset(data, "bench", &refs);
}

fn delete_frames(data: &std::path::Path, clips: &[(Split, causeway_core::Clip)]) {
    for (_, clip) in clips {
        let dir = causeway_core::io::clip_dir(data, &clip.id).join(causeway_core::io::FRAMES_DIR);
        std::fs::remove_dir_all(&dir).expect("delete the frames");
    }
}

/// `causeway evaluate --json` in a fresh process: the ego-motion row (if any) and the notes.
fn evaluate(home: &std::path::Path) -> (Option<Value>, Vec<String>) {
    let out = causeway(home, &["evaluate", "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: Value = serde_json::from_str(&stdout(&out)).expect("JSON output");
    let row = json["methods"]
        .as_array()
        .expect("methods")
        .iter()
        .find(|m| m["method"] == "ego-motion go/stop")
        .cloned();
    let notes = json["notes"]
        .as_array()
        .expect("notes")
        .iter()
        .filter_map(|n| n.as_str().map(str::to_owned))
        .collect();
    (row, notes)
}

/// Stored rows by algorithm.
async fn rows_by_algorithm(db: &Db) -> Vec<(String, i64)> {
    sqlx::query_as(
        "SELECT algorithm, COUNT(*) FROM frame_motion GROUP BY algorithm ORDER BY algorithm",
    )
    .fetch_all(db.pool())
    .await
    .expect("count stored motion")
}

#[test]
fn a_second_evaluation_reads_the_stored_profiles_and_a_changed_algorithm_recomputes() {
    let (tmp, data, clips) = imported();
    let db_path = tmp.path().join("causeway.db");
    let frames: i64 = clips.iter().map(|(_, c)| c.frames.len() as i64).sum();
    let algorithm = ego_motion::algorithm();

    let (first, notes) = evaluate(tmp.path());
    let first = first.unwrap_or_else(|| panic!("an ego-motion row: {notes:?}"));
    let runtime = runtime();
    runtime.block_on(async {
        let db = Db::open(&db_path).await.expect("open");
        // The two test clips and the train clip it was fitted on, every frame of each.
        assert_eq!(
            rows_by_algorithm(&db).await,
            vec![(algorithm.clone(), frames)]
        );
        db.close().await;
    });

    // Read back, not recomputed: with no frame left on disk the row is the same.
    delete_frames(&data, &clips);
    let (second, notes) = evaluate(tmp.path());
    assert_eq!(second.as_ref(), Some(&first), "{notes:?}");

    // Another algorithm's numbers are never read: it recomputes, which now needs the frames.
    runtime.block_on(async {
        let db = Db::open(&db_path).await.expect("open");
        sqlx::query(
            "UPDATE frame_motion SET algorithm = 'an older algorithm', expansion = 5.0 \
             WHERE expansion IS NOT NULL",
        )
        .execute(db.pool())
        .await
        .expect("age the stored profiles");
        sqlx::query("UPDATE frame_motion SET algorithm = 'an older algorithm'")
            .execute(db.pool())
            .await
            .expect("age the stored profiles");
        db.close().await;
    });
    let (none, notes) = evaluate(tmp.path());
    assert!(none.is_none(), "{none:?}");
    assert!(
        notes
            .iter()
            .any(|n| n.starts_with("ego-motion go/stop left out")
                && n.contains("cannot open frame")
                && n.contains("000000.png")),
        "{notes:?}"
    );

    // With the frames back it recomputes the same numbers and replaces the older rows.
    write_frames(&data, &clips);
    let (third, notes) = evaluate(tmp.path());
    assert_eq!(third.as_ref(), Some(&first), "{notes:?}");
    runtime.block_on(async {
        let db = Db::open(&db_path).await.expect("open");
        assert_eq!(
            rows_by_algorithm(&db).await,
            vec![(algorithm.clone(), frames)]
        );
        db.close().await;
    });
}

#[test]
fn profiles_are_stored_and_read_per_data_set_and_algorithm() {
    let tmp = tempfile::tempdir().expect("tempdir");
    runtime().block_on(async {
        let db = Db::open(&tmp.path().join("causeway.db"))
            .await
            .expect("open");
        sqlx::raw_sql(
            "INSERT INTO datasets (id, name, root, manifest, content_hash)
                 VALUES (1, 'a', '/nowhere', '{}', 'hash-a');",
        )
        .execute(db.pool())
        .await
        .expect("a data set");
        let clip = ClipId::parse("c1").expect("id");
        let profile = vec![None, Some(0.125f32), Some(0.1), Some(0.0)];
        db::motion::store(
            db.pool(),
            "hash-a",
            "alg-1",
            &[(clip.clone(), profile.clone())],
        )
        .await
        .expect("store");
        let read = db::motion::profiles(db.pool(), "hash-a", "alg-1")
            .await
            .expect("read");
        assert_eq!(
            read.get(&clip),
            Some(&profile),
            "f32 values come back exactly"
        );
        for (hash, algorithm) in [("hash-a", "alg-2"), ("hash-b", "alg-1")] {
            let read = db::motion::profiles(db.pool(), hash, algorithm)
                .await
                .expect("read");
            assert!(read.is_empty(), "{hash} {algorithm}: {read:?}");
        }

        // A clip with a gap in its positions is not returned (the caller recomputes it).
        sqlx::raw_sql(
            "INSERT INTO frame_motion VALUES ('hash-a', 'c2', 'alg-1', 0, NULL),
                                             ('hash-a', 'c2', 'alg-1', 2, 0.5);",
        )
        .execute(db.pool())
        .await
        .expect("a broken profile");
        let read = db::motion::profiles(db.pool(), "hash-a", "alg-1")
            .await
            .expect("read");
        assert_eq!(read.len(), 1, "{read:?}");

        // Storing a clip again replaces its rows of any algorithm; rows of a hash no data set
        // has any more go at the next write.
        sqlx::raw_sql("INSERT INTO frame_motion VALUES ('gone', 'c1', 'alg-1', 0, NULL);")
            .execute(db.pool())
            .await
            .expect("an orphan");
        let shorter = vec![None, Some(0.25f32)];
        db::motion::store(
            db.pool(),
            "hash-a",
            "alg-2",
            &[(clip.clone(), shorter.clone())],
        )
        .await
        .expect("store again");
        let left: Vec<(String, String, String, i64)> = sqlx::query_as(
            "SELECT content_hash, clip_id, algorithm, COUNT(*) FROM frame_motion \
             GROUP BY content_hash, clip_id, algorithm ORDER BY 1, 2, 3",
        )
        .fetch_all(db.pool())
        .await
        .expect("rows");
        assert_eq!(
            left,
            vec![
                ("hash-a".into(), "c1".into(), "alg-2".into(), 2),
                ("hash-a".into(), "c2".into(), "alg-1".into(), 2),
            ]
        );
        let read = db::motion::profiles(db.pool(), "hash-a", "alg-2")
            .await
            .expect("read");
        assert_eq!(read.get(&clip), Some(&shorter));
        db.close().await;
    });
}

#[test]
fn the_migration_applies_on_a_store_written_at_version_7() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = dir.path().join("old.db");
    runtime().block_on(async {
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
            .run_to(7, &pool)
            .await
            .expect("migrate to version 7");
        sqlx::raw_sql(
            "INSERT INTO datasets (id, name, root, manifest, content_hash)
                 VALUES (1, 'old', '/nowhere', '{}', 'abc');
             INSERT INTO clips (id, dataset_id, clip_id, split, scenario, cause, fps,
                                image_width, image_height)
                 VALUES (7, 1, 'c0001', 'test', 'go', 'none', 3.0, 320, 192);",
        )
        .execute(&pool)
        .await
        .expect("write a version-7 store");
        let has_table: i64 =
            sqlx::query_scalar("SELECT COUNT(*) FROM sqlite_master WHERE name = 'frame_motion'")
                .fetch_one(&pool)
                .await
                .expect("schema");
        assert_eq!(has_table, 0, "version 7 has no frame_motion");
        pool.close().await;

        let db = Db::open(&path)
            .await
            .expect("the current migrator opens it");
        let applied: i64 = sqlx::query_scalar("SELECT MAX(version) FROM _sqlx_migrations")
            .fetch_one(db.pool())
            .await
            .expect("migration bookkeeping");
        assert!(applied >= 8, "migrated to {applied}");
        let clips: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM clips")
            .fetch_one(db.pool())
            .await
            .expect("count");
        assert_eq!(clips, 1, "the old rows are kept");
        let clip = ClipId::parse("c0001").expect("id");
        let profile = vec![None, Some(0.03f32)];
        db::motion::store(db.pool(), "abc", "alg", &[(clip.clone(), profile.clone())])
            .await
            .expect("store on the migrated schema");
        let read = db::motion::profiles(db.pool(), "abc", "alg")
            .await
            .expect("read");
        assert_eq!(read.get(&clip), Some(&profile));
        db.close().await;
    });
}
