//! The box-only learned baseline (`models/causeway-synth-v2-boxes`, issue 24) through the
//! engine's ordinary path: it loads under the unchanged contract, its answers depend on the
//! boxes and not on a pixel, and its intervention is the object-list removal — so the engine's
//! two mask operators give it the same numbers, and a removed box moves P(go).

mod engine_support;

use causeway::engine::{Engine, EngineOptions, PreparedClip};
use causeway_core::{Operator, WindowResult};
use engine_support::{IMAGE, assert_close, boxes_only_model, runtime, test_clip, test_images};
use image::{DynamicImage, RgbImage};

fn boxes_engine() -> Engine {
    Engine::load(&runtime(), &boxes_only_model(), EngineOptions::default())
        .expect("the box-only model loads under the model contract")
}

fn every_window(engine: &mut Engine, clip: &PreparedClip, operator: Operator) -> Vec<WindowResult> {
    let t = engine.model().card().window.frames;
    (t - 1..clip.frame_count() as u32)
        .map(|end| engine.window(clip, end, operator).expect("window"))
        .collect()
}

fn assert_same(a: &[WindowResult], b: &[WindowResult], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: windows");
    for (x, y) in a.iter().zip(b) {
        let end = x.window.end_frame;
        assert_close(
            x.factual_p_go.expect("factual"),
            y.factual_p_go.expect("factual"),
            1e-6,
            &format!("{what}: factual P(go), window ending {end}"),
        );
        assert_eq!(x.scores.len(), y.scores.len(), "{what}: scored tracks");
        for (s, r) in x.scores.iter().zip(&y.scores) {
            assert_eq!(s.track, r.track);
            assert_close(
                s.p_go_removed,
                r.p_go_removed,
                1e-6,
                &format!("{what}: P(go | {} removed), window ending {end}", s.track),
            );
        }
    }
}

#[test]
fn the_card_says_it_reads_boxes_only_and_names_its_supervision() {
    let engine = boxes_engine();
    let card = engine.model().card();
    assert_eq!(card.variant.as_deref(), Some("boxes_only"));
    assert_eq!(
        card.extra.get("inputs_used"),
        Some(&serde_json::json!(["boxes", "obj_valid"]))
    );
    assert_eq!(
        card.extra.get("supervision"),
        Some(&serde_json::json!(
            "simulator-supervised (counterfactual records)"
        ))
    );
    assert!(card.graphs.encoder.is_none(), "monolithic only");
}

#[test]
fn its_scores_do_not_depend_on_the_pixels_and_both_mask_operators_agree() {
    let mut engine = boxes_engine();
    let card = engine.model().card().clone();
    let clip = test_clip();
    let drawn = PreparedClip::from_images(clip.clone(), IMAGE, test_images(&clip), &card)
        .expect("the test clip prepares");
    let black: Vec<DynamicImage> = (0..clip.frames.len())
        .map(|_| DynamicImage::ImageRgb8(RgbImage::new(IMAGE.width, IMAGE.height)))
        .collect();
    let blank = PreparedClip::from_images(clip, IMAGE, black, &card).expect("blank frames prepare");

    let conv = every_window(&mut engine, &drawn, Operator::ConvMask);
    assert!(!conv.is_empty());
    assert_same(
        &conv,
        &every_window(&mut engine, &blank, Operator::ConvMask),
        "drawn vs black frames",
    );
    assert_same(
        &conv,
        &every_window(&mut engine, &drawn, Operator::RgbMask),
        "conv-mask vs rgb-mask",
    );
}

#[test]
fn removing_a_box_moves_p_go_and_every_last_frame_track_is_scored() {
    let mut engine = boxes_engine();
    let card = engine.model().card().clone();
    let clip = test_clip();
    let prepared = PreparedClip::from_images(clip.clone(), IMAGE, test_images(&clip), &card)
        .expect("the test clip prepares");
    let mut moved = 0;
    for result in every_window(&mut engine, &prepared, Operator::ConvMask) {
        let factual = result.factual_p_go.expect("factual P(go)");
        assert!((0.0..=1.0).contains(&factual));
        let tracks = prepared.tracks_in(result.window.end_frame);
        assert_eq!(
            result.scores.iter().map(|s| s.track).collect::<Vec<_>>(),
            tracks
        );
        moved += result
            .scores
            .iter()
            .filter(|s| (s.p_go_removed - factual).abs() > 1e-4)
            .count();
    }
    assert!(
        moved > 0,
        "dropping a box never changed P(go): the model would not be reading its boxes"
    );
}
