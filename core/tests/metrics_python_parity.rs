//! The Rust half of the Rust/Python metric parity check (issue 24, one scoring rule for every
//! method). `models/tests/fixtures/parity/` holds ten real test clips and every result
//! `causeway infer` stored for them (`results.json`); `rust_evaluate.json` keeps what
//! `causeway evaluate` reported. This test recomputes the intervention method's flag metrics
//! (F1 and its counts, coverage, and the false-alarm rate) with the metrics `causeway evaluate`
//! calls (`metrics::evaluate`, `FlagRule::Intervention`) from those stored results and asserts
//! they are the numbers in `rust_evaluate.json`'s `flags`; `models/tests/test_metrics_parity.py`
//! asserts the Python evaluator (`evaluate.flag_tally`) gives the same numbers. So a change to
//! either side's rule fails one of the two tests.
//!
//! The fixture's clips all have a risk object, so false alarms have no window to count. The
//! `flags_without_risk_sets` block counts them on the same clips and stored results with the
//! risk sets emptied (every window with a present track is then a false-alarm window): the
//! model's real outputs, only the labels changed, and the same change on both sides.
//!
//! `CAUSEWAY_PARITY_PRINT=1` prints the computed blocks as JSON, which is how the fixture's
//! `flags` blocks were written.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use causeway_core::metrics::{self, FlagRule, Metrics};
use causeway_core::{Clip, ClipId, TrackId, TrackScore, WindowRef, WindowResult};
use serde::Deserialize;
use serde_json::{Value, json};

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/tests/fixtures/parity")
}

#[derive(Deserialize)]
struct StoredWindow {
    clip: ClipId,
    end_frame: u32,
    window_len: u32,
    factual_p_go: Option<f32>,
    scores: BTreeMap<u32, f32>,
}

#[derive(Deserialize)]
struct Stored {
    windows: Vec<StoredWindow>,
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> T {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn clips_and_results() -> (Vec<Clip>, Vec<WindowResult>, u32) {
    let root = fixture();
    let manifest = causeway_core::io::read_manifest(&root).expect("fixture manifest");
    let clips: Vec<Clip> = manifest
        .splits
        .test
        .iter()
        .map(|id| causeway_core::io::read_clip(&root, id).expect("fixture clip"))
        .collect();
    let stored: Stored = read_json(&root.join("results.json"));
    let window_len = stored.windows[0].window_len;
    let results = stored
        .windows
        .into_iter()
        .map(|w| WindowResult {
            clip: w.clip,
            window: WindowRef {
                end_frame: w.end_frame,
                len: w.window_len,
            },
            factual_p_go: w.factual_p_go,
            scores: w
                .scores
                .into_iter()
                .map(|(track, p_go_removed)| TrackScore {
                    track: TrackId(track),
                    p_go_removed,
                })
                .collect(),
            // As `causeway infer` stores it: the abstaining rule's pick.
            predicted: None,
        })
        .collect();
    (clips, results, window_len)
}

/// The flag part of one scenario's metrics, as the fixture keeps it.
fn flag_block(m: &Metrics) -> Value {
    let c = &m.counts;
    json!({
        "samples": c.samples,
        "named": c.named,
        "true_positives": c.true_positives,
        "false_positives": c.false_positives,
        "false_negatives": c.false_negatives,
        "fa_windows": c.fa_windows,
        "fa_flagged": c.fa_flagged,
        "f1": m.f1,
        "false_alarm": m.false_alarm,
        "coverage": m.coverage,
    })
}

fn flag_blocks(clips: &[Clip], results: &[WindowResult], window_len: u32) -> Value {
    let per_scenario = metrics::evaluate(
        clips,
        results,
        window_len,
        FlagRule::Intervention {
            threshold: metrics::DEFAULT_THRESHOLD,
        },
    );
    Value::Object(
        per_scenario
            .iter()
            .map(|(s, m)| (s.as_str().to_owned(), flag_block(m)))
            .collect(),
    )
}

fn assert_same(got: &Value, want: &Value, what: &str) {
    let (Value::Object(got), Value::Object(want)) = (got, want) else {
        panic!("{what}: not objects");
    };
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        want.keys().collect::<Vec<_>>(),
        "{what}: scenarios"
    );
    for (scenario, want) in want {
        for (key, want_value) in want.as_object().expect("scenario block") {
            let got_value = &got[scenario][key];
            let same = match (got_value.as_f64(), want_value.as_f64()) {
                (Some(a), Some(b)) => (a - b).abs() <= 1e-12,
                _ => got_value == want_value,
            };
            assert!(
                same,
                "{what} {scenario} {key}: Rust {got_value}, fixture {want_value}"
            );
        }
    }
}

#[test]
fn rust_flag_metrics_on_the_stored_results_are_the_fixtures() {
    let (clips, results, window_len) = clips_and_results();
    let without_risk: Vec<Clip> = clips
        .iter()
        .cloned()
        .map(|mut c| {
            c.risk_objects.clear();
            c
        })
        .collect();
    let flags = flag_blocks(&clips, &results, window_len);
    let flags_without = flag_blocks(&without_risk, &results, window_len);
    if std::env::var_os("CAUSEWAY_PARITY_PRINT").is_some() {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "flags": flags,
                "flags_without_risk_sets": flags_without,
            }))
            .expect("json")
        );
    }
    let fixture: Value = read_json(&fixture().join("rust_evaluate.json"));
    assert_same(&flags, &fixture["flags"], "flags");
    assert_same(
        &flags_without,
        &fixture["flags_without_risk_sets"],
        "flags_without_risk_sets",
    );
    // The fixture must tell the one-flag rule from the old every-go-removal rule: some stop
    // window has two removals that reach go.
    let two_go = results
        .iter()
        .filter(|r| {
            r.factual_p_go
                .is_some_and(|p| p <= metrics::DEFAULT_THRESHOLD)
        })
        .filter(|r| {
            r.scores
                .iter()
                .filter(|s| s.p_go_removed > metrics::DEFAULT_THRESHOLD)
                .count()
                >= 2
        })
        .count();
    assert!(two_go >= 5, "{two_go} windows with two go removals");
}
