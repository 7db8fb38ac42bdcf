//! The pixel-attention + causality-test baseline (Kim & Canny, as the paper re-implements it)
//! on its shipped model: the engine tests exactly the objects the model's own attention map
//! keeps, and every score it reports is a P(go) the model produced with that object removed.

mod engine_support;

use causeway::engine::{Engine, EngineOptions, attended};
use causeway_core::{Operator, RemovalSet, TrackId};
use engine_support::{assert_close, pixel_attention_model, prepared, runtime};

fn pixel_engine() -> Engine {
    Engine::load(
        &runtime(),
        &pixel_attention_model(),
        EngineOptions::default(),
    )
    .expect("the pixel-attention model loads")
}

#[test]
fn the_pixel_attention_model_loads_with_its_causality_test() {
    let engine = pixel_engine();
    let model = engine.model();
    assert!(model.has_pixel_attention() && !model.has_attention());
    assert!(
        model.plans_factual_only(),
        "its removals depend on the factual pass"
    );
    let test = model
        .card()
        .causality_test
        .expect("the card's causality test");
    assert!((0.0..=1.0).contains(&test.attention_threshold));
}

#[test]
fn only_the_attended_objects_are_tested_and_each_score_is_the_models_own_p_go() {
    let mut engine = pixel_engine();
    let clip = prepared(&engine);
    let card = engine.model().card().clone();
    let (fh, fw) = card.feature_size();
    let threshold = card
        .causality_test
        .expect("causality test")
        .attention_threshold;
    let mut windows = 0;
    for end in 2..clip.frame_count() as u32 {
        let result = engine
            .window(&clip, end, Operator::RgbMask)
            .expect("window");
        let tracks = clip.tracks_in(end);
        if tracks.is_empty() {
            assert!(result.scores.is_empty());
            continue;
        }
        windows += 1;
        let boxes: Vec<(TrackId, [f32; 4])> = tracks
            .iter()
            .map(|t| (*t, clip.box_at(*t, end).expect("last-frame box")))
            .collect();
        let map = factual_map(&mut engine, &clip, end);
        let mut want = attended(
            &map[map.len() - fh * fw..],
            (fh, fw),
            card.feature_stride as f32,
            &boxes,
            threshold,
        );
        if want.is_empty() {
            want = tracks.clone();
        }
        let scored: Vec<TrackId> = result.scores.iter().map(|s| s.track).collect();
        assert_eq!(scored, want, "window ending {end}: the tested objects");
        for score in &result.scores {
            let p = engine
                .p_go(
                    &clip,
                    end,
                    Operator::RgbMask,
                    &[RemovalSet::single(score.track)],
                )
                .expect("one removal");
            assert_close(
                score.p_go_removed,
                p[0],
                1e-5,
                "the score is P(go | removed)",
            );
        }
        if let Some(predicted) = result.predicted {
            assert!(scored.contains(&predicted), "the pick is a tested object");
        }
    }
    assert!(windows > 0, "the test clip has windows with objects");
}

/// The factual pass's `pixel_attention` output [T, h, w] for the window ending at `end`
/// (the baseline sees pixels only, so the object list it is given does not matter).
fn factual_map(engine: &mut Engine, clip: &causeway::engine::PreparedClip, end: u32) -> Vec<f32> {
    let (t, h, w) = {
        let card = engine.model().card();
        (
            card.window.frames as usize,
            card.input.height as usize,
            card.input.width as usize,
        )
    };
    let frames: Vec<f32> = (end as usize + 1 - t..=end as usize)
        .flat_map(|f| clip.frame(f).iter().copied())
        .collect();
    let masks = vec![1.0f32; t * h * w];
    engine
        .model_mut()
        .run_monolithic(1, 0, &frames, &masks, &[], &[])
        .expect("factual run")
        .pixel_attention
        .expect("a pixel_attention output")
}

/// The pixel model's files in a temporary directory with its card edited by `edit`.
fn pixel_copy_with(
    edit: impl FnOnce(&mut serde_json::Value),
) -> (tempfile::TempDir, std::path::PathBuf) {
    let source = pixel_attention_model();
    let dir = tempfile::tempdir().expect("temp dir");
    let card_path = source.with_file_name("causeway-synth-v2-pixel.card.json");
    let mut card: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&card_path).expect("card")).expect("card JSON");
    edit(&mut card);
    std::fs::copy(&source, dir.path().join("causeway-synth-v2-pixel.onnx")).expect("copy graph");
    std::fs::write(
        dir.path().join("causeway-synth-v2-pixel.card.json"),
        serde_json::to_vec_pretty(&card).expect("JSON"),
    )
    .expect("write card");
    let path = dir.path().join("causeway-synth-v2-pixel.onnx");
    (dir, path)
}

#[test]
fn a_pixel_attention_card_without_its_causality_test_is_refused_naming_the_field() {
    let (_dir, path) = pixel_copy_with(|card| {
        card.as_object_mut()
            .expect("object")
            .remove("causality_test");
    });
    let err = Engine::load(&runtime(), &path, EngineOptions::default()).expect_err("refused");
    assert!(
        err.to_string()
            .contains("causality_test.attention_threshold"),
        "{err}"
    );
}

#[test]
fn an_attention_threshold_outside_0_to_1_is_refused() {
    let (_dir, path) = pixel_copy_with(|card| {
        card["causality_test"]["attention_threshold"] = 2.0.into();
    });
    let err = Engine::load(&runtime(), &path, EngineOptions::default()).expect_err("refused");
    assert!(err.to_string().contains("must be in [0, 1]"), "{err}");
}
