//! `causeway infer` end to end, through the binary: simulate → import → infer stores every
//! forward pass with provenance, the stored numbers are the engine's, and a second run
//! computes nothing.

mod engine_support;

use std::path::Path;
use std::process::Command;

use causeway::db::{self, Db};
use causeway::engine::{ENGINE_VERSION, EngineOptions, PreparedClip};
use causeway_core::{Operator, io};
use engine_support::{assert_close, attention_model, engine, reference_model, runtime};

fn causeway(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_causeway"))
        .args(args)
        .env("ORT_DYLIB_PATH", runtime().library())
        .env("RUST_LOG", "warn")
        .output()
        .expect("run causeway");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "causeway {args:?} failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

fn path(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

#[test]
fn infer_stores_the_engines_numbers_once_and_a_second_run_computes_nothing() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let data = tmp.path().join("data");
    let db_file = tmp.path().join("causeway.db");
    let model = reference_model();
    causeway(&[
        "simulate",
        "--out",
        path(&data),
        "--clips",
        "2",
        "--seed",
        "11",
    ]);
    causeway(&["import", "--db", path(&db_file), path(&data)]);

    let first = causeway(&["infer", "--db", path(&db_file), "--model", path(&model)]);
    assert!(first.contains("2 clips (0 already stored)"), "{first}");
    assert!(!first.contains(" 0 forward passes computed"), "{first}");
    let second = causeway(&["infer", "--db", path(&db_file), "--model", path(&model)]);
    assert!(second.contains("2 clips (2 already stored)"), "{second}");
    assert!(second.contains(" 0 forward passes computed"), "{second}");

    // The stored rows, read back as results, are what the engine computes directly.
    let mut engine = engine(EngineOptions::default());
    let sha = engine.model().sha256().to_owned();
    let (stored, runs) = db::block_on(async {
        let db = Db::open(&db_file).await.expect("open db");
        let dataset = db::datasets::resolve(db.pool(), None)
            .await
            .expect("one data set");
        let stored =
            db::results::window_results(db.pool(), dataset.id, &sha, Operator::ConvMask, None, 0.5)
                .await
                .expect("results");
        let key = db::clips::list(db.pool(), None, None).await.expect("clips")[0].key;
        let window = stored[0].window;
        let cached =
            db::results::cached_for_window(db.pool(), key, window, &sha, Operator::ConvMask)
                .await
                .expect("rows");
        db.close().await;
        (stored, cached)
    })
    .expect("runtime");
    let any = runs.values().next().expect("a stored pass");
    assert_eq!(any.engine_version, ENGINE_VERSION);
    assert!(
        any.run_id.is_some() && any.elapsed_ms > 0.0,
        "provenance: {any:?}"
    );

    let manifest = io::read_manifest(&data).expect("manifest");
    let mut expected = Vec::new();
    for id in manifest.splits.all() {
        let clip = io::read_clip(&data, id).expect("clip");
        let prepared =
            PreparedClip::from_dataset(&data, clip, manifest.image, engine.model().card())
                .expect("prepare");
        expected.extend(
            engine
                .timeline(&prepared, Operator::ConvMask)
                .expect("timeline"),
        );
    }
    expected.sort_by(|a, b| (&a.clip, a.window).cmp(&(&b.clip, b.window)));
    assert_eq!(stored.len(), expected.len(), "one stored result per window");
    for (s, e) in stored.iter().zip(&expected) {
        assert_eq!((&s.clip, s.window), (&e.clip, e.window));
        assert_close(
            s.factual_p_go.expect("factual"),
            e.factual_p_go.expect("factual"),
            1e-6,
            "factual",
        );
        assert_eq!(s.scores.len(), e.scores.len(), "{} {:?}", s.clip, s.window);
        for (a, b) in s.scores.iter().zip(&e.scores) {
            assert_eq!(a.track, b.track);
            assert_close(a.p_go_removed, b.p_go_removed, 1e-6, "score");
        }
        assert_eq!(
            s.predicted, e.predicted,
            "the store and the engine pick the same risk object"
        );
    }
}

#[test]
fn the_attention_variant_stores_its_weights_for_the_attention_baseline() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let data = tmp.path().join("data");
    let db_file = tmp.path().join("causeway.db");
    let model = attention_model();
    causeway(&[
        "simulate",
        "--out",
        path(&data),
        "--clips",
        "1",
        "--seed",
        "5",
    ]);
    causeway(&["import", "--db", path(&db_file), path(&data)]);
    let out = causeway(&["infer", "--db", path(&db_file), "--model", path(&model)]);
    assert!(out.contains("1 clips (0 already stored)"), "{out}");

    let sha = causeway::engine::card::sha256_hex(&std::fs::read(&model).expect("model bytes"));
    let attention = db::block_on(async {
        let db = Db::open(&db_file).await.expect("open db");
        let dataset = db::datasets::resolve(db.pool(), None)
            .await
            .expect("one data set");
        let r = db::results::attention_results(db.pool(), dataset.id, &sha, None, 0.5)
            .await
            .expect("attention results");
        db.close().await;
        r
    })
    .expect("runtime");
    assert!(!attention.is_empty(), "attention results per window");
    for window in &attention {
        let total: f32 = window.scores.iter().map(|s| s.p_go_removed).sum();
        if !window.scores.is_empty() {
            assert_close(
                total,
                1.0,
                1e-4,
                "attention sums to 1 over the window's objects",
            );
        }
    }
}
