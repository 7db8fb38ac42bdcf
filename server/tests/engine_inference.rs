//! The intervention engine on the shipped reference model: the properties results depend on.

mod engine_support;

use causeway::engine::{Batching, EngineOptions, WindowPasses};
use causeway_core::{Operator, RemovalSet, TrackId, WindowResult};
use engine_support::{assert_close, engine, prepared};

const TOLERANCE: f32 = 1e-5;

fn assert_same_results(a: &[WindowResult], b: &[WindowResult], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: number of windows");
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.window, y.window, "{what}");
        let w = x.window.end_frame;
        assert_close(
            x.factual_p_go.expect("factual"),
            y.factual_p_go.expect("factual"),
            TOLERANCE,
            &format!("{what}: factual P(go), window ending {w}"),
        );
        assert_eq!(
            x.scores.iter().map(|s| s.track).collect::<Vec<_>>(),
            y.scores.iter().map(|s| s.track).collect::<Vec<_>>(),
            "{what}: scored tracks, window ending {w}"
        );
        for (s, t) in x.scores.iter().zip(&y.scores) {
            assert_close(
                s.p_go_removed,
                t.p_go_removed,
                TOLERANCE,
                &format!("{what}: P(go | {} removed), window ending {w}", s.track),
            );
        }
    }
}

#[test]
fn a_padded_invalid_object_changes_nothing() {
    let mut engine = engine(EngineOptions::default());
    let card = engine.model().card().clone();
    let (t, h, w) = (
        card.window.frames as usize,
        card.input.height as usize,
        card.input.width as usize,
    );
    let frames: Vec<f32> = (0..t * 3 * h * w)
        .map(|i| ((i % 97) as f32 / 48.0) - 1.0)
        .collect();
    let masks = vec![1.0; t * h * w];
    let real = [10.0, 20.0, 60.0, 70.0];
    let junk = [100.0, 5.0, 150.0, 90.0];
    let boxes_one: Vec<f32> = (0..t).flat_map(|_| real).collect();
    let boxes_two: Vec<f32> = (0..t).flat_map(|_| real.into_iter().chain(junk)).collect();
    let model = engine_model(&mut engine);
    let one = model
        .run_monolithic(1, 1, &frames, &masks, &boxes_one, &[1.0])
        .expect("one object");
    let padded = model
        .run_monolithic(1, 2, &frames, &masks, &boxes_two, &[1.0, 0.0])
        .expect("one object plus padding");
    let counted = model
        .run_monolithic(1, 2, &frames, &masks, &boxes_two, &[1.0, 1.0])
        .expect("two objects");
    for c in 0..2 {
        assert_close(
            one.logits[0][c],
            padded.logits[0][c],
            TOLERANCE,
            "logit with padding",
        );
    }
    assert_ne!(
        one.logits[0], counted.logits[0],
        "the same object marked valid must count, or the test proves nothing"
    );
}

fn engine_model(engine: &mut causeway::engine::Engine) -> &mut causeway::engine::Model {
    engine.model_mut()
}

#[test]
fn removal_order_does_not_matter() {
    let mut engine = engine(EngineOptions::default());
    let clip = prepared(&engine);
    let forward = RemovalSet::from(vec![TrackId(3), TrackId(5)]);
    let backward = RemovalSet::from(vec![TrackId(5), TrackId(3), TrackId(5)]);
    for operator in Operator::ALL {
        let p = engine
            .p_go(
                &clip,
                6,
                operator,
                &[RemovalSet::factual(), forward.clone(), backward.clone()],
            )
            .expect("what-if");
        assert_close(
            p[1],
            p[2],
            1e-6,
            &format!("{}: {{3,5}} and {{5,3}}", operator.as_str()),
        );
        assert_ne!(
            p[0],
            p[1],
            "{}: removing two objects must change something",
            operator.as_str()
        );
    }
}

#[test]
fn batched_removals_equal_sequential_ones() {
    let mut engine = engine(EngineOptions::default());
    let clip = prepared(&engine);
    for operator in Operator::ALL {
        engine.set_batching(Batching::Batched);
        let batched = engine
            .timeline_window_by_window(&clip, operator)
            .expect("batched");
        engine.set_batching(Batching::Sequential);
        let sequential = engine
            .timeline_window_by_window(&clip, operator)
            .expect("sequential");
        assert_same_results(
            &batched,
            &sequential,
            &format!("{} batched vs sequential", operator.as_str()),
        );
        let sequential = engine
            .timeline_passes_window_by_window(&clip, operator)
            .expect("sequential");
        engine.set_batching(Batching::Batched);
        let batched = engine
            .timeline_passes_window_by_window(&clip, operator)
            .expect("batched");
        assert_same_logits(
            &batched,
            &sequential,
            &format!("{} batched vs sequential", operator.as_str()),
        );
    }
}

/// Logits too, not only P(go): a saturated P(go) near 1 would hide a wrong input.
fn assert_same_logits(a: &[WindowPasses], b: &[WindowPasses], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: number of windows");
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.removals, y.removals, "{what}");
        for ((r, l), m) in x.removals.iter().zip(&x.logits).zip(&y.logits) {
            for c in 0..2 {
                assert_close(
                    l[c],
                    m[c],
                    1e-4,
                    &format!(
                        "{what}: logit {c}, removal {{{}}}, window ending {}",
                        r.key(),
                        x.window.end_frame
                    ),
                );
            }
        }
    }
}

#[test]
fn the_timeline_with_reuse_equals_window_by_window_evaluation() {
    let mut engine = engine(EngineOptions::default());
    let clip = prepared(&engine);
    for operator in Operator::ALL {
        let reused = engine.timeline(&clip, operator).expect("timeline");
        let reference = engine
            .timeline_window_by_window(&clip, operator)
            .expect("window by window");
        assert_eq!(reused.len(), 6, "8 frames give 6 windows of 3");
        assert_same_results(
            &reused,
            &reference,
            &format!("{} reuse vs window by window", operator.as_str()),
        );
        assert_eq!(
            reused,
            engine.timeline(&clip, operator).expect("again"),
            "a timeline is deterministic"
        );
        let reused = engine.timeline_passes(&clip, operator).expect("timeline");
        let reference = engine
            .timeline_passes_window_by_window(&clip, operator)
            .expect("window by window");
        assert_same_logits(
            &reused,
            &reference,
            &format!("{} reuse vs window by window", operator.as_str()),
        );
    }
}

#[test]
fn every_track_in_the_last_frame_is_scored_and_only_those() {
    let mut engine = engine(EngineOptions::default());
    let clip = prepared(&engine);
    let early = engine
        .window(&clip, 2, Operator::ConvMask)
        .expect("window ending 2");
    let ids = |r: &WindowResult| r.scores.iter().map(|s| s.track.0).collect::<Vec<_>>();
    assert_eq!(ids(&early), vec![3, 5, 8, 9]);
    let lost = engine
        .window(&clip, 4, Operator::ConvMask)
        .expect("window ending 4");
    assert_eq!(
        ids(&lost),
        vec![3, 5],
        "8 is lost in frame 4 and 9 has left"
    );
}

#[test]
fn the_split_pair_with_an_empty_feature_removal_matches_the_monolithic_factual() {
    let mut engine = engine(EngineOptions::default());
    let clip = prepared(&engine);
    for end in 2..8 {
        let split = engine
            .p_go(&clip, end, Operator::Feature, &[RemovalSet::factual()])
            .expect("split pair");
        let mono = engine
            .p_go(&clip, end, Operator::ConvMask, &[RemovalSet::factual()])
            .expect("monolithic");
        assert_close(
            split[0],
            mono[0],
            TOLERANCE,
            &format!("factual P(go), window ending {end}"),
        );
    }
}

#[test]
fn a_track_absent_from_the_window_changes_nothing_when_removed() {
    let mut engine = engine(EngineOptions::default());
    let clip = prepared(&engine);
    for operator in Operator::ALL {
        // Track 9 leaves after frame 2; the window 5..=7 never sees it.
        let p = engine
            .p_go(
                &clip,
                7,
                operator,
                &[RemovalSet::factual(), RemovalSet::single(TrackId(9))],
            )
            .expect("what-if");
        assert_close(p[0], p[1], 1e-6, operator.as_str());
    }
}

#[test]
fn the_predicted_risk_object_follows_the_threshold_rule() {
    let mut engine = engine(EngineOptions::default());
    let clip = prepared(&engine);
    for window in engine
        .timeline(&clip, Operator::ConvMask)
        .expect("timeline")
    {
        let factual = window.factual_p_go.expect("factual");
        let best = window
            .scores
            .iter()
            .max_by(|a, b| a.p_go_removed.total_cmp(&b.p_go_removed));
        match window.predicted {
            None => assert!(factual >= 0.5 || best.is_none_or(|b| b.p_go_removed < 0.5)),
            Some(track) => {
                assert!(factual < 0.5);
                let best = best.expect("a prediction needs a score");
                assert_eq!(
                    best.p_go_removed,
                    window
                        .scores
                        .iter()
                        .find(|s| s.track == track)
                        .expect("scored")
                        .p_go_removed
                );
                assert!(best.p_go_removed >= 0.5);
            }
        }
    }
}

#[test]
fn a_window_that_does_not_fit_the_clip_is_an_error_not_a_panic() {
    let mut engine = engine(EngineOptions::default());
    let clip = prepared(&engine);
    for end in [0, 1, 8, 1000] {
        let err = engine
            .window(&clip, end, Operator::ConvMask)
            .expect_err("no such window");
        assert!(err.to_string().contains("no window ends at frame"), "{err}");
    }
}

#[test]
fn a_window_whose_last_frame_has_no_objects_gets_a_factual_score_and_no_risk_object() {
    let mut engine = engine(EngineOptions::default());
    let mut clip = engine_support::test_clip();
    for track in &mut clip.tracks {
        track.boxes.retain(|b| b.frame != 7);
    }
    let images = engine_support::test_images(&clip);
    let clip = causeway::engine::PreparedClip::from_images(
        clip,
        engine_support::IMAGE,
        images,
        engine.model().card(),
    )
    .expect("prepares");
    for operator in Operator::ALL {
        let result = engine
            .window(&clip, 7, operator)
            .expect("an empty object list still runs");
        assert!(result.scores.is_empty(), "{}", operator.as_str());
        assert!(
            result
                .factual_p_go
                .is_some_and(|p| (0.0..=1.0).contains(&p))
        );
        assert_eq!(result.predicted, None);
        let timeline = engine.timeline(&clip, operator).expect("timeline");
        let last = timeline.last().expect("windows");
        assert!(last.scores.is_empty() && last.predicted.is_none());
        assert_close(
            last.factual_p_go.expect("factual"),
            result.factual_p_go.expect("factual"),
            TOLERANCE,
            operator.as_str(),
        );
    }
}
