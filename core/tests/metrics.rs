//! The metrics against numbers worked out by hand (see each test's comments).

use causeway_core::metrics::{self, FlagRule, Tally, iou, select_risk_object, top_scored};
use causeway_core::{
    Behaviour, Category, Cause, Clip, ClipId, Counterfactual, EgoState, Frame, FrameRange,
    Scenario, Track, TrackBox, TrackId, TrackScore, WindowRef, WindowResult,
};

const MODEL: FlagRule = FlagRule::Intervention { threshold: 0.5 };

fn close(actual: Option<f64>, expected: f64) -> bool {
    actual.is_some_and(|a| (a - expected).abs() < 1e-9)
}

fn frame(index: u32, behaviour: Behaviour) -> Frame {
    Frame {
        index,
        timestamp_s: f64::from(index) / 3.0,
        image: format!("frames/{index:06}.png"),
        ego: Some(EgoState {
            speed_mps: 5.0,
            yaw_rate_rps: 0.0,
            x_m: 0.0,
            y_m: 0.0,
            heading_rad: 0.0,
        }),
        behaviour: Some(behaviour),
        bev: Vec::new(),
    }
}

fn track(id: u32, bbox: [f32; 4], frames: std::ops::RangeInclusive<u32>) -> Track {
    Track {
        id: TrackId(id),
        category: Category::Vehicle,
        boxes: frames
            .map(|frame| TrackBox {
                frame,
                bbox,
                visibility: 1.0,
                score: None,
            })
            .collect(),
    }
}

fn counterfactual(track: u32, ego_still_stops: bool) -> Counterfactual {
    Counterfactual {
        removed: vec![TrackId(track)],
        ego_still_stops,
        behaviour: Vec::new(),
        speed_mps: Vec::new(),
    }
}

fn result(
    clip: &str,
    end: u32,
    factual: Option<f32>,
    scores: &[(u32, f32)],
    predicted: Option<u32>,
) -> WindowResult {
    WindowResult {
        clip: ClipId::parse(clip).expect("test clip id"),
        window: WindowRef {
            end_frame: end,
            len: 3,
        },
        factual_p_go: factual,
        scores: scores
            .iter()
            .map(|&(t, s)| TrackScore {
                track: TrackId(t),
                p_go_removed: s,
            })
            .collect(),
        predicted: predicted.map(TrackId),
    }
}

/// Five frames (go go go stop stop), labelled window 2..=4, so with T = 3 there are exactly
/// three windows (ending at 2, 3, 4) of which the last two are ground-truth samples.
/// Track 1 is the risk object at [10,10,20,20]; track 2 at [15,10,25,20] (IoU 1/3 with it) and
/// track 3 at [13,10,23,20] (IoU 70/130 ≈ 0.538) are distractors.
fn crossing_clip() -> Clip {
    use Behaviour::{Go, Stop};
    Clip {
        id: ClipId::parse("crossing").expect("test clip id"),
        scenario: Scenario::CrossingVehicle,
        cause: Some(Cause::Object),
        labelled_window: Some(FrameRange { start: 2, end: 4 }),
        risk_objects: vec![TrackId(1)],
        frames: [Go, Go, Go, Stop, Stop]
            .into_iter()
            .zip(0..)
            .map(|(b, i)| frame(i, b))
            .collect(),
        tracks: vec![
            track(1, [10.0, 10.0, 20.0, 20.0], 0..=4),
            track(2, [15.0, 10.0, 25.0, 20.0], 0..=4),
            track(3, [13.0, 10.0, 23.0, 20.0], 0..=4),
        ],
        counterfactuals: vec![
            counterfactual(1, false),
            counterfactual(2, true),
            counterfactual(3, true),
        ],
        ground_truth: None,
    }
}

#[test]
fn iou_of_identical_boxes_is_one_and_of_disjoint_or_touching_boxes_is_zero() {
    let a = [0.0, 0.0, 2.0, 2.0];
    assert_eq!(iou(a, a), 1.0);
    assert_eq!(iou(a, [5.0, 5.0, 6.0, 6.0]), 0.0);
    assert_eq!(
        iou(a, [2.0, 0.0, 4.0, 2.0]),
        0.0,
        "boxes sharing an edge do not overlap"
    );
    assert_eq!(
        iou(a, [2.0, 2.0, 3.0, 3.0]),
        0.0,
        "boxes sharing a corner do not overlap"
    );
    assert!((iou(a, [1.0, 0.0, 3.0, 2.0]) - 1.0 / 3.0).abs() < 1e-6);
    assert!(
        (iou(a, [0.0, 0.0, 1.0, 1.0]) - 0.25).abs() < 1e-6,
        "a box inside another"
    );
}

#[test]
fn iou_with_a_degenerate_or_nan_box_is_zero() {
    let a = [0.0, 0.0, 2.0, 2.0];
    assert_eq!(iou(a, [1.0, 1.0, 1.0, 1.0]), 0.0, "a point");
    assert_eq!(iou(a, [0.0, 1.0, 2.0, 1.0]), 0.0, "a line");
    assert_eq!(
        iou([1.0, 1.0, 1.0, 1.0], [1.0, 1.0, 1.0, 1.0]),
        0.0,
        "two identical points"
    );
    assert_eq!(iou(a, [2.0, 2.0, 0.0, 0.0]), 0.0, "an inverted box");
    assert_eq!(iou(a, [f32::NAN, 0.0, 2.0, 2.0]), 0.0);
    assert_eq!(iou([f32::NAN; 4], [f32::NAN; 4]), 0.0);
}

#[test]
fn the_top_scored_track_wins_ties_go_to_the_lower_id_and_nan_is_ignored() {
    let s = |t, p| TrackScore {
        track: TrackId(t),
        p_go_removed: p,
    };
    assert_eq!(top_scored(&[]), None);
    assert_eq!(
        top_scored(&[s(4, 0.2), s(2, 0.9), s(7, 0.5)]),
        Some(TrackId(2))
    );
    assert_eq!(top_scored(&[s(5, 0.7), s(3, 0.7)]), Some(TrackId(3)));
    assert_eq!(top_scored(&[s(1, f32::NAN), s(2, 0.1)]), Some(TrackId(2)));
    assert_eq!(top_scored(&[s(1, f32::NAN)]), None);
}

#[test]
fn no_risk_object_is_selected_when_the_model_already_goes_or_no_removal_frees_the_ego() {
    let s = |t, p| TrackScore {
        track: TrackId(t),
        p_go_removed: p,
    };
    let scores = [s(1, 0.9), s(2, 0.6)];
    assert_eq!(
        select_risk_object(Some(0.7), &scores, 0.5),
        None,
        "already go"
    );
    assert_eq!(
        select_risk_object(Some(0.2), &scores, 0.5),
        Some(TrackId(1))
    );
    assert_eq!(
        select_risk_object(Some(0.2), &[s(1, 0.4), s(2, 0.5)], 0.5),
        None,
        "0.5 is not above 0.5"
    );
    assert_eq!(select_risk_object(None, &scores, 0.5), Some(TrackId(1)));
}

#[test]
fn a_clip_has_one_window_per_frame_from_the_t_th_on() {
    let clip = crossing_clip();
    let ends: Vec<u32> = metrics::windows(&clip, 3).map(|w| w.end_frame).collect();
    assert_eq!(ends, vec![2, 3, 4]);
    assert_eq!(
        metrics::windows(&clip, 6).count(),
        0,
        "a clip shorter than T has no window"
    );
}

#[test]
fn three_windows_give_the_hand_computed_numbers() {
    let clip = crossing_clip();
    let results = vec![
        // Frame 2 is `go`: no sample. The model says go (0.8), so nothing is flagged.
        result(
            "crossing",
            2,
            Some(0.8),
            &[(1, 0.9), (2, 0.85), (3, 0.8)],
            None,
        ),
        // Stop, model says stop. Top = track 1 (IoU 1 with the truth): correct at every θ.
        // Flagged: 1 only (TP; one flag per window, the top removal, though 3 frees too). Faithfulness: 1 agrees, 2 agrees, 3 disagrees.
        result(
            "crossing",
            3,
            Some(0.2),
            &[(1, 0.7), (2, 0.3), (3, 0.6)],
            Some(1),
        ),
        // Stop, but the model says go (0.6): wrong go/stop, nothing flagged (FN for track 1).
        // Top = track 3, IoU ≈ 0.538: correct at θ = 0.50 only.
        // Faithfulness: 1 (0.55 frees) agrees, 2 agrees, 3 (0.65 frees) disagrees.
        result(
            "crossing",
            4,
            Some(0.6),
            &[(1, 0.55), (2, 0.4), (3, 0.65)],
            None,
        ),
    ];
    let by_scenario = metrics::evaluate(std::slice::from_ref(&clip), &results, 3, MODEL);
    let m = by_scenario
        .get(&Scenario::CrossingVehicle)
        .expect("the clip's scenario");
    assert_eq!(m.counts.samples, 2);
    assert!(close(m.acc_50, 1.0), "{:?}", m.acc_50);
    assert!(close(m.acc_75, 0.5), "{:?}", m.acc_75);
    assert!(close(m.macc, (10.0 + 1.0) / 20.0), "{:?}", m.macc);
    assert_eq!(
        (
            m.counts.true_positives,
            m.counts.false_positives,
            m.counts.false_negatives
        ),
        (1, 0, 1)
    );
    assert!(
        close(m.precision, 1.0) && close(m.recall, 0.5) && close(m.f1, 2.0 / 3.0),
        "{m:?}"
    );
    assert_eq!(
        m.false_alarm, None,
        "no false-alarm windows in a clip with a risk object"
    );
    assert!(close(m.faithfulness, 4.0 / 6.0), "{:?}", m.faithfulness);
    assert!(
        close(m.go_stop_accuracy, 2.0 / 3.0),
        "{:?}",
        m.go_stop_accuracy
    );
    // Named in window 3 only (window 4's model says go): half the samples; both had a result.
    assert!(close(m.coverage, 0.5), "{:?}", m.coverage);
    assert!(close(m.results, 1.0));
    assert_eq!(m.clips, 1);
}

#[test]
fn the_causal_contrast_averages_over_each_windows_risk_and_non_risk_tracks_first() {
    let clip = crossing_clip();
    let results = vec![
        // Not a sample (frame 2 is go): left out.
        result("crossing", 2, Some(0.8), &[(1, 0.1), (2, 0.1)], None),
        // Factual 0.2: risk track 1 +0.5; non-risk 2 and 3 +0.1 and +0.4, mean +0.25.
        result(
            "crossing",
            3,
            Some(0.2),
            &[(1, 0.7), (2, 0.3), (3, 0.6)],
            None,
        ),
        // Factual 0.6: risk −0.05; non-risk −0.2 and +0.05, mean −0.075.
        result(
            "crossing",
            4,
            Some(0.6),
            &[(1, 0.55), (2, 0.4), (3, 0.65)],
            None,
        ),
    ];
    let m = &metrics::evaluate(std::slice::from_ref(&clip), &results, 3, MODEL)
        [&Scenario::CrossingVehicle];
    let near = |v: Option<f64>, want: f64| v.is_some_and(|v| (v - want).abs() < 1e-6);
    assert!(near(m.d_risk, (0.5 - 0.05) / 2.0), "{:?}", m.d_risk);
    assert!(near(m.d_nonrisk, (0.25 - 0.075) / 2.0), "{:?}", m.d_nonrisk);
    // A baseline's scores are not P(go | k removed): it has no contrast.
    let baseline = &metrics::evaluate(
        std::slice::from_ref(&clip),
        &results,
        3,
        FlagRule::Predicted,
    )[&Scenario::CrossingVehicle];
    assert_eq!((baseline.d_risk, baseline.d_nonrisk), (None, None));
}

#[test]
fn a_baseline_is_judged_by_its_predicted_track() {
    let clip = crossing_clip();
    // Always picks track 2 (IoU 1/3 with the truth): never correct, every flag a false positive.
    let results: Vec<WindowResult> = (2..=4)
        .map(|end| {
            result(
                "crossing",
                end,
                None,
                &[(1, 0.2), (2, 0.9), (3, 0.1)],
                Some(2),
            )
        })
        .collect();
    let m = metrics::evaluate(
        std::slice::from_ref(&clip),
        &results,
        3,
        FlagRule::Predicted,
    )
    .remove(&Scenario::CrossingVehicle)
    .expect("the clip's scenario");
    assert!(close(m.acc_50, 0.0) && close(m.macc, 0.0));
    // 3 windows × flag on track 2 = 3 FP; track 1 in the 2 stop windows = 2 FN.
    assert_eq!(
        (
            m.counts.true_positives,
            m.counts.false_positives,
            m.counts.false_negatives
        ),
        (0, 3, 2)
    );
    assert!(close(m.f1, 0.0));
    assert_eq!(m.precision, Some(0.0));
    // Stop windows 3 and 4: "frees 1" no (should yes) ✗, "frees 2" yes (should no) ✗, 3 ✓.
    assert!(close(m.faithfulness, 2.0 / 6.0), "{:?}", m.faithfulness);
    assert_eq!(m.go_stop_accuracy, None, "a baseline has no P(go)");
}

#[test]
fn a_baseline_that_names_nothing_is_ranked_by_its_fallback_scores_and_loses_coverage() {
    let clip = crossing_clip();
    // The baseline abstains (`predicted: None`) but its fallback scores favour the true track 1:
    // Acc ranks every method by its scores, and the abstentions show as coverage 0.
    let results: Vec<WindowResult> = (3..=4)
        .map(|end| result("crossing", end, None, &[(1, 0.3), (2, 0.1), (3, 0.2)], None))
        .collect();
    let m = metrics::evaluate(
        std::slice::from_ref(&clip),
        &results,
        3,
        FlagRule::Predicted,
    )
    .remove(&Scenario::CrossingVehicle)
    .expect("the clip's scenario");
    assert_eq!(m.acc_50, Some(1.0));
    assert_eq!(m.coverage, Some(0.0));
    assert_eq!(m.results, Some(1.0));
    // Nothing named: nothing flagged, both positives missed.
    assert_eq!(
        (
            m.counts.true_positives,
            m.counts.false_positives,
            m.counts.false_negatives
        ),
        (0, 0, 2)
    );
    // The model is judged by the same rule: its arg max even when nothing crosses the threshold.
    let results: Vec<WindowResult> = (3..=4)
        .map(|end| {
            result(
                "crossing",
                end,
                Some(0.1),
                &[(1, 0.4), (2, 0.2), (3, 0.3)],
                None,
            )
        })
        .collect();
    let m = metrics::evaluate(std::slice::from_ref(&clip), &results, 3, MODEL)
        .remove(&Scenario::CrossingVehicle)
        .expect("the clip's scenario");
    assert_eq!(m.acc_50, Some(1.0));
    assert_eq!(
        m.coverage,
        Some(0.0),
        "no removal reaches go: nothing named"
    );
}

#[test]
fn the_flag_rule_is_the_same_named_track_for_every_method() {
    // A go clip (no risk object): the model flags only where it says stop and its top removal
    // says go; a baseline flags where it names a track. Same windows, same verdicts.
    let clip = Clip {
        id: ClipId::parse("cruise").expect("test clip id"),
        scenario: Scenario::Go,
        cause: Some(Cause::None),
        labelled_window: None,
        risk_objects: Vec::new(),
        frames: (0..6).map(|i| frame(i, Behaviour::Go)).collect(),
        tracks: vec![
            track(5, [0.0, 0.0, 10.0, 10.0], 0..=5),
            track(6, [20.0, 0.0, 30.0, 10.0], 0..=5),
        ],
        counterfactuals: Vec::new(),
        ground_truth: None,
    };
    // Windows 2..=5. Model: 2 stop + frees (flag), 3 go (no), 4 stop but nothing frees (no),
    // 5 stop + frees 6 (flag); stored `predicted` is ignored: the rule decides.
    let model = vec![
        result("cruise", 2, Some(0.3), &[(5, 0.9), (6, 0.2)], None),
        result("cruise", 3, Some(0.9), &[(5, 0.95), (6, 0.9)], Some(5)),
        result("cruise", 4, Some(0.2), &[(5, 0.4), (6, 0.3)], None),
        result("cruise", 5, Some(0.2), &[(5, 0.3), (6, 0.7)], None),
    ];
    let m = metrics::evaluate(std::slice::from_ref(&clip), &model, 3, MODEL)
        .remove(&Scenario::Go)
        .expect("the clip's scenario");
    assert_eq!((m.counts.fa_windows, m.counts.fa_flagged), (4, 2));
    // A baseline that names in windows 2 and 5 only has the same false-alarm rate.
    let baseline: Vec<WindowResult> = (2..=5)
        .map(|end| {
            let named = (end == 2 || end == 5).then_some(5);
            result("cruise", end, None, &[(5, 0.9), (6, 0.1)], named)
        })
        .collect();
    let b = metrics::evaluate(
        std::slice::from_ref(&clip),
        &baseline,
        3,
        FlagRule::Predicted,
    )
    .remove(&Scenario::Go)
    .expect("the clip's scenario");
    assert_eq!(b.false_alarm, m.false_alarm);
    assert!(close(b.false_alarm, 0.5));
    // A go/stop rule names nothing: no false alarms counted at all, only go/stop accuracy.
    let go_stop: Vec<WindowResult> = (2..=5)
        .map(|end| {
            result(
                "cruise",
                end,
                Some(if end == 3 { 0.2 } else { 0.8 }),
                &[],
                None,
            )
        })
        .collect();
    let g = metrics::evaluate(
        std::slice::from_ref(&clip),
        &go_stop,
        3,
        FlagRule::GoStop { threshold: 0.5 },
    )
    .remove(&Scenario::Go)
    .expect("the clip's scenario");
    assert_eq!(g.false_alarm, None);
    assert!(close(g.go_stop_accuracy, 0.75));
}

#[test]
fn per_clip_tallies_merge_into_the_pooled_tally() {
    let mut other = crossing_clip();
    other.id = ClipId::parse("crossing-2").expect("test clip id");
    let clips = [crossing_clip(), other];
    let results: Vec<WindowResult> = ["crossing", "crossing-2"]
        .iter()
        .flat_map(|c| {
            (2..=4).map(move |end| result(c, end, Some(0.2), &[(1, 0.7), (2, 0.3)], None))
        })
        .collect();
    let per_clip = metrics::evaluate_per_clip(&clips, &results, 3, MODEL);
    let tallies = &per_clip[&Scenario::CrossingVehicle];
    assert_eq!(tallies.len(), 2);
    let mut merged = Tally::default();
    for t in tallies {
        merged.merge(t);
    }
    let pooled = &metrics::evaluate(&clips, &results, 3, MODEL)[&Scenario::CrossingVehicle];
    assert_eq!(&merged, &pooled.counts);
    assert_eq!(pooled.clips, 2);
}

#[test]
fn the_attention_selector_is_ranked_for_accuracy_but_flags_only_where_its_model_stops() {
    let clip = crossing_clip();
    // Window 3: the model says stop and attends track 1 most (predicted 1).
    // Window 4: the model says go, so no prediction, but track 3 is the most attended.
    let results = vec![
        result(
            "crossing",
            3,
            Some(0.2),
            &[(1, 0.6), (2, 0.3), (3, 0.1)],
            Some(1),
        ),
        result(
            "crossing",
            4,
            Some(0.9),
            &[(1, 0.2), (2, 0.3), (3, 0.5)],
            None,
        ),
    ];
    let m = metrics::evaluate(
        std::slice::from_ref(&clip),
        &results,
        3,
        FlagRule::Predicted,
    )
    .remove(&Scenario::CrossingVehicle)
    .expect("the clip's scenario");
    // Acc@0.5: both correct (track 3's IoU with the truth is ≈ 0.538); Acc@0.75: window 3 only.
    assert!(close(m.acc_50, 1.0) && close(m.acc_75, 0.5), "{m:?}");
    // Flags: track 1 in window 3 only: TP 1, FN 1 (window 4), no FP.
    assert_eq!(
        (
            m.counts.true_positives,
            m.counts.false_positives,
            m.counts.false_negatives
        ),
        (1, 0, 1)
    );
}

#[test]
fn missing_predictions_count_as_wrong_not_as_undefined() {
    let clip = crossing_clip();
    let m = metrics::evaluate(std::slice::from_ref(&clip), &[], 3, MODEL)
        .remove(&Scenario::CrossingVehicle)
        .expect("the clip's scenario");
    assert_eq!(m.acc_50, Some(0.0));
    assert_eq!(m.macc, Some(0.0));
    assert_eq!(m.coverage, Some(0.0));
    assert_eq!(m.f1, Some(0.0), "two positives, none found");
    assert_eq!(m.precision, None, "nothing was flagged");
    assert_eq!(m.faithfulness, None);
    assert_eq!(m.go_stop_accuracy, None);
}

#[test]
fn a_window_whose_prediction_has_no_scores_is_wrong() {
    let clip = crossing_clip();
    let results = vec![
        result("crossing", 3, Some(0.2), &[], None),
        result("crossing", 4, Some(0.2), &[], None),
    ];
    let m = metrics::evaluate(std::slice::from_ref(&clip), &results, 3, MODEL)
        .remove(&Scenario::CrossingVehicle)
        .expect("the clip's scenario");
    assert_eq!(m.acc_50, Some(0.0));
    assert_eq!(m.coverage, Some(0.0), "nothing to name");
    assert_eq!(m.results, Some(1.0));
}

#[test]
fn false_alarms_count_windows_with_any_flag_among_windows_with_any_object() {
    // Seven `go` frames; track 5 is visible in frames 0..=3, so of the five windows (ends 2..=6)
    // the last one sees no object and is not counted. Results: window 2 flags track 5 (the model
    // says stop and removing 5 frees it); window 3 flags nothing; 4 and 5 have no result.
    let clip = Clip {
        id: ClipId::parse("cruise").expect("test clip id"),
        scenario: Scenario::Go,
        cause: Some(Cause::None),
        labelled_window: None,
        risk_objects: Vec::new(),
        frames: (0..7).map(|i| frame(i, Behaviour::Go)).collect(),
        tracks: vec![track(5, [0.0, 0.0, 10.0, 10.0], 0..=3)],
        counterfactuals: Vec::new(),
        ground_truth: None,
    };
    let results = vec![
        result("cruise", 2, Some(0.3), &[(5, 0.9)], Some(5)),
        result("cruise", 3, Some(0.9), &[(5, 0.95)], None),
    ];
    let m = metrics::evaluate(std::slice::from_ref(&clip), &results, 3, MODEL)
        .remove(&Scenario::Go)
        .expect("the clip's scenario");
    assert_eq!(m.counts.fa_windows, 4);
    assert!(close(m.false_alarm, 0.25), "{:?}", m.false_alarm);
    assert_eq!(m.acc_50, None, "no ground truth: accuracy is undefined");
    assert_eq!(m.macc, None);
    assert_eq!(m.f1, None);
    assert_eq!(m.coverage, None);
    assert!(
        close(m.go_stop_accuracy, 0.5),
        "window 2 said stop on a go frame"
    );
}

#[test]
fn a_multi_cause_prediction_is_correct_when_it_matches_any_member() {
    let mut clip = crossing_clip();
    clip.scenario = Scenario::MultiCause;
    clip.risk_objects = vec![TrackId(1), TrackId(2)];
    let results = vec![
        result("crossing", 3, Some(0.1), &[(1, 0.2), (2, 0.3)], None),
        result("crossing", 4, Some(0.1), &[(1, 0.3), (2, 0.2)], None),
    ];
    let m = metrics::evaluate(std::slice::from_ref(&clip), &results, 3, MODEL)
        .remove(&Scenario::MultiCause)
        .expect("the clip's scenario");
    assert!(close(m.acc_75, 1.0) && close(m.macc, 1.0), "{m:?}");
}

#[test]
fn an_empty_tally_has_no_metric_at_all() {
    let m = Tally::default().metrics();
    for value in [
        m.acc_50,
        m.acc_75,
        m.macc,
        m.precision,
        m.recall,
        m.f1,
        m.false_alarm,
        m.faithfulness,
        m.go_stop_accuracy,
        m.coverage,
    ] {
        assert_eq!(value, None);
    }
}

/// The crossing clip as a tracker would hand it over: the labels' tracks move to
/// `ground_truth`, and the model sees tracker tracks with other ids. Tracker 1 covers nothing
/// (it sits on the ground truth's distractor 2); tracker 7 is the risk object's box shifted by
/// 2 px (IoU 8/12 ≈ 0.667); tracker 9 is the ground truth's distractor 3.
fn tracked_crossing_clip() -> Clip {
    let mut clip = crossing_clip();
    let truth = std::mem::take(&mut clip.tracks);
    clip.tracks = vec![
        track(1, [15.0, 10.0, 25.0, 20.0], 0..=4),
        track(7, [12.0, 10.0, 22.0, 20.0], 0..=4),
        track(9, [13.0, 10.0, 23.0, 20.0], 0..=4),
    ];
    clip.ground_truth = Some(causeway_core::GroundTruthTracks { tracks: truth });
    clip
}

#[test]
fn on_tracked_boxes_a_prediction_is_scored_by_iou_with_the_ground_truth_box_never_by_id() {
    let clip = tracked_crossing_clip();
    // Window 3 predicts tracker 1: the same number as ground-truth risk track 1, but its box
    // is the distractor's (IoU 1/3): wrong at every θ. Window 4 predicts tracker 7 (IoU 0.667):
    // right for θ ∈ {0.50, 0.55, 0.60, 0.65}, wrong from 0.70 on.
    let results = vec![
        result(
            "crossing",
            3,
            Some(0.2),
            &[(1, 0.9), (7, 0.3), (9, 0.1)],
            Some(1),
        ),
        result(
            "crossing",
            4,
            Some(0.2),
            &[(1, 0.3), (7, 0.9), (9, 0.1)],
            Some(7),
        ),
    ];
    let by_scenario = metrics::evaluate(std::slice::from_ref(&clip), &results, 3, MODEL);
    let m = by_scenario
        .get(&Scenario::CrossingVehicle)
        .expect("the clip's scenario");
    assert_eq!(m.counts.samples, 2);
    assert!(close(m.acc_50, 0.5), "{:?}", m.acc_50);
    assert!(close(m.acc_75, 0.0), "{:?}", m.acc_75);
    assert!(close(m.macc, 4.0 / 20.0), "{:?}", m.macc);
    // Per-track metrics take tracker 7 for the risk object (IoU ≥ 0.5), tracker 1 for a
    // bystander: window 3 flags 1 (FP) and misses 7 (FN); window 4 flags 7 (TP).
    assert_eq!(
        (
            m.counts.true_positives,
            m.counts.false_positives,
            m.counts.false_negatives
        ),
        (1, 1, 1)
    );
    // The counterfactual records name ground-truth tracks: no tracker id is judged by them.
    assert_eq!(m.faithfulness, None);
}

#[test]
fn a_risk_object_that_no_track_covers_is_a_miss_that_counts() {
    let mut clip = tracked_crossing_clip();
    clip.tracks.retain(|t| t.id != TrackId(7));
    let results = vec![
        result("crossing", 3, Some(0.2), &[(1, 0.9), (9, 0.1)], Some(1)),
        result("crossing", 4, Some(0.2), &[(1, 0.9), (9, 0.95)], Some(9)),
    ];
    let by_scenario = metrics::evaluate(std::slice::from_ref(&clip), &results, 3, MODEL);
    let m = by_scenario
        .get(&Scenario::CrossingVehicle)
        .expect("the clip's scenario");
    // Both windows are still samples (the ground truth has its box); window 4's tracker 9 has
    // IoU ≈ 0.538 with the risk box: right at θ = 0.50 only.
    assert_eq!(m.counts.samples, 2);
    assert!(close(m.acc_50, 0.5), "{:?}", m.acc_50);
    assert!(close(m.macc, 1.0 / 20.0), "{:?}", m.macc);
}
