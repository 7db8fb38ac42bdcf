//! Hand-computed cases for `causeway_core::tracking_metrics`.
//!
//! Why it is shaped so: each case is small enough to work out on paper from the definitions in
//! docs/metrics.md ("Tracking metrics"), so a failure points at one rule (the α grid, the
//! matching bonus, a `None` convention, a TrackEval quirk) rather than at "the numbers moved".
//! Agreement with TrackEval and py-motmetrics on large inputs is
//! server/tests/tracking_metrics_parity.rs's job.

use causeway_core::tracking_metrics::{ALPHA_COUNT, hota_alphas, linear_sum_assignment};
use causeway_core::{
    Category, Track, TrackBox, TrackId, TrackingOptions, TrackingSummary, TrackingTally,
    evaluate_clip, evaluate_clip_with,
};

fn tb(frame: u32, bbox: [f32; 4]) -> TrackBox {
    TrackBox {
        frame,
        bbox,
        visibility: 1.0,
        score: None,
    }
}

fn track(id: u32, category: Category, boxes: Vec<TrackBox>) -> Track {
    Track {
        id: TrackId(id),
        category,
        boxes,
    }
}

/// A pedestrian moving 5 px a frame, frames `frames`.
fn walker(id: u32, y: f32, frames: std::ops::Range<u32>) -> Track {
    let boxes = frames
        .map(|f| {
            let x = 10.0 + 5.0 * f as f32;
            tb(f, [x, y, x + 20.0, y + 40.0])
        })
        .collect();
    track(id, Category::Pedestrian, boxes)
}

fn with_id(t: &Track, id: u32, keep: impl Fn(u32) -> bool) -> Track {
    Track {
        id: TrackId(id),
        category: t.category,
        boxes: t.boxes.iter().copied().filter(|b| keep(b.frame)).collect(),
    }
}

fn close(a: Option<f64>, b: f64) -> bool {
    a.is_some_and(|a| (a - b).abs() < 1e-12)
}

#[track_caller]
fn assert_close(what: &str, got: Option<f64>, want: f64) {
    assert!(close(got, want), "{what}: got {got:?}, want {want}");
}

fn summary(gt: &[Track], pred: &[Track]) -> TrackingSummary {
    evaluate_clip(gt, pred).summary()
}

#[test]
fn alpha_grid_is_numpys() {
    let a = hota_alphas();
    assert_eq!(a.len(), ALPHA_COUNT);
    assert_eq!(a[0], 0.05);
    assert_eq!(a[2], 0.15000000000000002);
    assert_eq!(a[9], 0.5);
    assert!((a[18] - 0.95).abs() < 1e-15);
}

#[test]
fn perfect_tracker_scores_one_everywhere() {
    let gt = vec![walker(1, 10.0, 0..6), walker(2, 80.0, 1..5)];
    let pred = vec![with_id(&gt[0], 7, |_| true), with_id(&gt[1], 3, |_| true)];
    let s = summary(&gt, &pred);
    for (name, v) in [
        ("hota", s.hota),
        ("deta", s.deta),
        ("assa", s.assa),
        ("loca", s.loca),
        ("detre", s.detre),
        ("detpr", s.detpr),
        ("assre", s.assre),
        ("asspr", s.asspr),
        ("mota", s.mota),
        ("moda", s.moda),
        ("motp", s.motp),
        ("idf1", s.idf1),
        ("idp", s.idp),
        ("idr", s.idr),
    ] {
        assert_close(name, v, 1.0);
    }
    assert_eq!((s.tp, s.fn_, s.fp, s.id_switches), (10, 0, 0, 0));
    assert_eq!((s.mt, s.pt, s.ml, s.frag), (2, 0, 0, 0));
    assert_eq!(
        (s.gt_dets, s.pred_dets, s.gt_ids, s.pred_ids),
        (10, 10, 2, 2)
    );
}

#[test]
fn one_id_switch() {
    // One object over 4 frames, predicted as id 1 then id 2.
    let gt = vec![walker(1, 10.0, 0..4)];
    let pred = vec![
        with_id(&gt[0], 1, |f| f < 2),
        with_id(&gt[0], 2, |f| f >= 2),
    ];
    let s = summary(&gt, &pred);
    // CLEAR: every box matched, one switch: MOTA = (4 − 0 − 1) / 4.
    assert_eq!((s.tp, s.fn_, s.fp, s.id_switches, s.frag), (4, 0, 0, 1, 0));
    assert_close("mota", s.mota, 0.75);
    assert_close("moda", s.moda, 1.0);
    // IDF1: the best id (either) covers 2 of 4 frames: IDTP 2, IDFN 2, IDFP 2.
    assert_eq!((s.idtp, s.idfn, s.idfp), (2, 2, 2));
    assert_close("idf1", s.idf1, 0.5);
    assert_close("idp", s.idp, 0.5);
    assert_close("idr", s.idr, 0.5);
    // HOTA: DetA 1; each of the two pairs has TPA 2, |gt| 4, |pred| 2: A = 2 / 4, AssA = 0.5,
    // AssRe 0.5, AssPr 1; HOTA = √0.5.
    assert_close("deta", s.deta, 1.0);
    assert_close("assa", s.assa, 0.5);
    assert_close("assre", s.assre, 0.5);
    assert_close("asspr", s.asspr, 1.0);
    assert_close("hota", s.hota, 0.5f64.sqrt());
    assert_close("loca", s.loca, 1.0);
}

#[test]
fn one_false_positive() {
    let gt = vec![walker(1, 10.0, 0..4)];
    let pred = vec![
        with_id(&gt[0], 1, |_| true),
        track(
            9,
            Category::Pedestrian,
            vec![tb(0, [200.0, 10.0, 220.0, 50.0])],
        ),
    ];
    let s = summary(&gt, &pred);
    assert_eq!((s.tp, s.fn_, s.fp, s.id_switches), (4, 0, 1, 0));
    assert_close("mota", s.mota, 0.75);
    assert_eq!((s.idtp, s.idfn, s.idfp), (4, 0, 1));
    assert_close("idf1", s.idf1, 4.0 / 4.5);
    assert_close("idp", s.idp, 0.8);
    assert_close("idr", s.idr, 1.0);
    assert_close("deta", s.deta, 0.8);
    assert_close("detpr", s.detpr, 0.8);
    assert_close("detre", s.detre, 1.0);
    assert_close("assa", s.assa, 1.0);
    assert_close("hota", s.hota, 0.8f64.sqrt());
}

#[test]
fn empty_predictions_score_zero_not_none() {
    let gt = vec![walker(1, 10.0, 0..4), walker(2, 80.0, 0..3)];
    let s = summary(&gt, &[]);
    assert_close("hota", s.hota, 0.0);
    assert_close("deta", s.deta, 0.0);
    assert_close("mota", s.mota, 0.0);
    assert_close("idf1", s.idf1, 0.0);
    assert_close("idr", s.idr, 0.0);
    assert_close("detre", s.detre, 0.0);
    // Nothing predicted, nothing matched: these have nothing to count.
    assert_eq!(
        (s.assa, s.loca, s.motp, s.idp, s.detpr),
        (None, None, None, None, None)
    );
    assert_eq!((s.tp, s.fn_, s.fp), (0, 7, 0));
    assert_eq!((s.mt, s.pt, s.ml), (0, 0, 2));
}

#[test]
fn nothing_at_all_is_none_everywhere() {
    for tally in [
        evaluate_clip(&[], &[]),
        // Tracks without boxes: a class entry, but nothing to count.
        evaluate_clip(&[track(1, Category::Vehicle, vec![])], &[]),
    ] {
        let s = tally.summary();
        assert_eq!(
            s,
            TrackingSummary::default(),
            "every ratio None, every count 0"
        );
        let json = serde_json::to_string(&s).expect("serialises");
        assert!(
            !json.contains("NaN") && json.contains("\"hota\":null"),
            "{json}"
        );
    }
    assert!(evaluate_clip(&[], &[]).is_empty());
}

#[test]
fn empty_ground_truth_with_predictions() {
    let pred = vec![walker(1, 10.0, 0..3)];
    let s = summary(&[], &pred);
    assert_close("hota", s.hota, 0.0);
    assert_close("idf1", s.idf1, 0.0);
    assert_close("idp", s.idp, 0.0);
    assert_eq!((s.mota, s.moda, s.idr, s.detre), (None, None, None, None));
    assert_eq!(s.fp, 3);
}

#[test]
fn iou_on_the_threshold_counts_for_half_the_alphas() {
    // IoU exactly 0.5: 200 / (300 + 300 − 200).
    let gt = vec![track(
        1,
        Category::Pedestrian,
        vec![tb(0, [0.0, 0.0, 30.0, 10.0])],
    )];
    let pred = vec![track(
        2,
        Category::Pedestrian,
        vec![tb(0, [10.0, 0.0, 40.0, 10.0])],
    )];
    let tally = evaluate_clip(&gt, &pred);
    let class = &tally.classes[0];
    // α = 0.05 … 0.50 (10 values) match; 0.55 … 0.95 do not.
    let tp: Vec<u64> = class.hota.tp.to_vec();
    assert_eq!(tp, [vec![1; 10], vec![0; 9]].concat());
    let s = tally.summary();
    assert_close("hota", s.hota, 10.0 / 19.0);
    assert_close("deta", s.deta, 10.0 / 19.0);
    // TrackEval's LocA at an α without TP is 1 (max(1e-10, 0) / max(1e-10, 0)).
    assert_close("loca", s.loca, (10.0 * 0.5 + 9.0) / 19.0);
    // CLEAR and Identity accept IoU ≥ 0.5.
    assert_close("mota", s.mota, 1.0);
    assert_close("motp", s.motp, 0.5);
    assert_close("idf1", s.idf1, 1.0);
}

#[test]
fn clear_prefers_continuing_the_previous_match() {
    // Frame 1: the gt box overlaps pred 1 (IoU 0.6, the previous partner) and pred 2 (IoU 1).
    // The bonus keeps pred 1: no switch, pred 2 a false positive.
    let g = |f| tb(f, [0.0, 0.0, 20.0, 10.0]);
    let gt = vec![track(1, Category::Pedestrian, vec![g(0), g(1)])];
    let pred = vec![
        track(
            1,
            Category::Pedestrian,
            vec![g(0), tb(1, [5.0, 0.0, 25.0, 10.0])],
        ),
        track(2, Category::Pedestrian, vec![g(1)]),
    ];
    let s = summary(&gt, &pred);
    assert_eq!((s.tp, s.fp, s.id_switches), (2, 1, 0));
    assert_close("motp", s.motp, (1.0 + 0.6) / 2.0);
}

#[test]
fn fragmentation_and_trackevals_empty_frame_quirk() {
    let a = walker(1, 10.0, 0..4);
    let far = |f| {
        track(
            9,
            Category::Pedestrian,
            vec![tb(f, [300.0, 10.0, 320.0, 50.0])],
        )
    };
    // Lost in frame 2 while another prediction exists there: one fragmentation.
    let s = summary(
        std::slice::from_ref(&a),
        &[with_id(&a, 1, |f| f != 2), far(2)],
    );
    assert_eq!((s.tp, s.fn_, s.frag, s.id_switches), (3, 1, 1, 0));
    // Lost in a frame without any prediction: TrackEval skips that frame for matching state,
    // so the track is not fragmented.
    let s = summary(std::slice::from_ref(&a), &[with_id(&a, 1, |f| f != 2)]);
    assert_eq!((s.tp, s.fn_, s.frag, s.id_switches), (3, 1, 0, 0));
}

#[test]
fn categories_must_agree_unless_class_agnostic() {
    let gt = vec![Track {
        category: Category::Vehicle,
        ..walker(1, 10.0, 0..4)
    }];
    let pred = vec![with_id(&gt[0], 5, |_| true)];
    let pred_ped = vec![Track {
        category: Category::Pedestrian,
        ..pred[0].clone()
    }];
    let s = summary(&gt, &pred_ped);
    assert_eq!((s.tp, s.fn_, s.fp), (0, 4, 4));
    let tally = evaluate_clip(&gt, &pred_ped);
    let classes: Vec<_> = tally.per_class().into_iter().map(|c| c.0).collect();
    assert_eq!(
        classes,
        [Some(Category::Vehicle), Some(Category::Pedestrian)]
    );
    // Per class: the vehicle class has no prediction, the pedestrian class no ground truth.
    let avg = tally.class_averaged_summary();
    assert_close("class-averaged hota", avg.hota, 0.0);
    assert_eq!(avg.mota, Some(0.0), "only the vehicle class has a MOTA");

    let agnostic = TrackingOptions {
        class_agnostic: true,
        ..TrackingOptions::default()
    };
    let tally = evaluate_clip_with(&gt, &pred_ped, &agnostic);
    assert_eq!(tally.classes.len(), 1);
    assert_eq!(tally.classes[0].category, None);
    assert_close("agnostic hota", tally.summary().hota, 1.0);
    assert_close("same category", summary(&gt, &pred).hota, 1.0);
}

#[test]
fn ignored_ground_truth_takes_its_prediction_with_it() {
    let mut small = walker(2, 100.0, 0..3);
    for b in &mut small.boxes {
        b.bbox[3] = b.bbox[1] + 8.0; // 8 px high
    }
    let mut hidden = walker(3, 200.0, 0..3);
    for b in &mut hidden.boxes {
        b.visibility = 0.1;
    }
    let big = walker(1, 10.0, 0..3);
    let gt = vec![big.clone(), small.clone(), hidden.clone()];
    let stray = track(
        9,
        Category::Pedestrian,
        vec![tb(0, [400.0, 0.0, 420.0, 40.0])],
    );
    let pred = vec![
        with_id(&big, 1, |_| true),
        with_id(&small, 2, |_| true),
        with_id(&hidden, 3, |f| f == 0),
        stray,
    ];
    let options = TrackingOptions {
        min_gt_height: Some(10.0),
        min_gt_visibility: Some(0.3),
        ..TrackingOptions::default()
    };
    assert!(options.ignores(&small.boxes[0]) && options.ignores(&hidden.boxes[0]));
    assert!(!options.ignores(&big.boxes[0]));
    let s = evaluate_clip_with(&gt, &pred, &options).summary();
    // Only the big walker counts; the predictions on the ignored boxes vanish, the stray
    // one stays a false positive.
    assert_eq!((s.gt_dets, s.pred_dets, s.tp, s.fp, s.fn_), (3, 4, 3, 1, 0));
    assert_eq!((s.gt_ids, s.pred_ids), (1, 2));
    // Off by default: everything counts.
    let s = summary(&gt, &pred);
    assert_eq!((s.gt_dets, s.tp, s.fp, s.fn_), (9, 7, 1, 2));
}

#[test]
fn tallies_merge_like_one_long_evaluation() {
    let gt_a = vec![walker(1, 10.0, 0..5)];
    let pred_a = vec![
        with_id(&gt_a[0], 1, |f| f < 3),
        with_id(&gt_a[0], 2, |f| f >= 3),
    ];
    let gt_b = vec![walker(1, 10.0, 0..4), walker(2, 90.0, 0..4)];
    let pred_b = vec![with_id(&gt_b[0], 4, |_| true)];
    let (a, b) = (evaluate_clip(&gt_a, &pred_a), evaluate_clip(&gt_b, &pred_b));
    let mut ab = a.clone();
    ab.merge(&b);
    let mut ba = b.clone();
    ba.merge(&a);
    assert_eq!(ab.summary(), ba.summary());
    let s = ab.summary();
    let (sa, sb) = (a.summary(), b.summary());
    assert_eq!(s.tp, sa.tp + sb.tp);
    assert_eq!(s.id_switches, sa.id_switches + sb.id_switches);
    assert_eq!(s.idtp, sa.idtp + sb.idtp);
    assert_eq!(ab.classes[0].sequences, 2);
    // MOTA of the sum, not the mean of MOTAs: (5 − 1 + 4) / (5 + 8).
    assert_close("mota", s.mota, 8.0 / 13.0);
    // Merging into an empty tally is the identity.
    let mut empty = TrackingTally::default();
    empty.merge(&ab);
    assert_eq!(empty, ab);
}

#[test]
fn tally_serde_round_trip() {
    let gt = vec![walker(1, 10.0, 0..5)];
    let pred = vec![with_id(&gt[0], 1, |f| f < 3)];
    let tally = evaluate_clip(&gt, &pred);
    let json = serde_json::to_string(&tally).expect("serialises");
    let back: TrackingTally = serde_json::from_str(&json).expect("deserialises");
    assert_eq!(back, tally);
    assert!(json.contains("\"category\":\"pedestrian\"") && json.contains("\"fn\":"));
}

#[test]
fn garbage_boxes_neither_panic_nor_produce_nan() {
    let nan = f32::NAN;
    let weird = [
        [nan, 0.0, 10.0, 10.0],
        [10.0, 10.0, 0.0, 0.0],
        [5.0, 5.0, 5.0, 5.0],
        [f32::INFINITY, 0.0, f32::INFINITY, 1.0],
        [-f32::MAX, -f32::MAX, f32::MAX, f32::MAX],
        [0.0, 0.0, 10.0, 10.0],
    ];
    let mk = |id: u32| {
        let mut boxes: Vec<TrackBox> = weird
            .iter()
            .enumerate()
            .map(|(f, b)| tb(f as u32, *b))
            .collect();
        // Duplicate frames and an out-of-order box.
        boxes.push(tb(0, [0.0, 0.0, 10.0, 10.0]));
        boxes.push(tb(2, [1.0, 1.0, 9.0, 9.0]));
        let mut t = track(id, Category::Cyclist, boxes);
        t.boxes[0].visibility = nan;
        t
    };
    let gt = vec![mk(1), mk(1), mk(2)];
    let pred = vec![mk(1), mk(3), track(4, Category::Cyclist, vec![])];
    for options in [
        TrackingOptions::default(),
        TrackingOptions {
            min_gt_height: Some(f32::NAN),
            min_gt_visibility: Some(0.5),
            class_agnostic: true,
        },
    ] {
        let s = evaluate_clip_with(&gt, &pred, &options).summary();
        let json = serde_json::to_string(&s).expect("serialises");
        assert!(!json.contains("NaN") && !json.contains("inf"), "{json}");
        for v in [s.hota, s.deta, s.assa, s.loca, s.mota, s.motp, s.idf1]
            .into_iter()
            .flatten()
        {
            assert!(v.is_finite() && v <= 1.0, "{json}");
        }
    }
}

#[test]
fn assignment_solver() {
    // 3×3: (0,2) + (1,1) + (2,0) = 1 + 3 + 8 = 12 is the cheapest of the six permutations.
    let cost = [6.0, 9.0, 1.0, 10.0, 3.0, 2.0, 8.0, 7.0, 4.0];
    let pairs = linear_sum_assignment(&cost, 3, 3).expect("solvable");
    let total: f64 = pairs.iter().map(|&(i, j)| cost[i * 3 + j]).sum();
    assert_eq!(total, 12.0);
    assert_eq!(pairs, [(0, 2), (1, 1), (2, 0)]);
    // Rectangular both ways, pairs sorted by row.
    let wide = [5.0, 1.0, 9.0, 2.0, 8.0, 7.0];
    assert_eq!(
        linear_sum_assignment(&wide, 2, 3),
        Some(vec![(0, 1), (1, 0)])
    );
    let tall = [5.0, 2.0, 1.0, 8.0, 9.0, 7.0];
    assert_eq!(
        linear_sum_assignment(&tall, 3, 2),
        Some(vec![(0, 1), (1, 0)])
    );
    // SciPy's tie-breaking: a constant matrix gives the identity.
    assert_eq!(
        linear_sum_assignment(&[0.0; 9], 3, 3),
        Some(vec![(0, 0), (1, 1), (2, 2)])
    );
    assert_eq!(linear_sum_assignment(&[], 0, 4), Some(vec![]));
    assert_eq!(linear_sum_assignment(&[1.0, f64::NAN], 1, 2), None);
    assert_eq!(linear_sum_assignment(&[1.0], 1, 2), None);
    assert_eq!(
        linear_sum_assignment(&[f64::INFINITY, f64::INFINITY], 2, 1),
        None
    );
}

#[test]
fn absurd_deserialised_tallies_saturate_instead_of_panicking() {
    let mut tally = evaluate_clip(&[walker(1, 10.0, 0..3)], &[walker(2, 10.0, 0..3)]);
    let class = &mut tally.classes[0];
    class.hota.tp = [u64::MAX; ALPHA_COUNT];
    class.hota.fn_ = [u64::MAX; ALPHA_COUNT];
    class.clear.fp = u64::MAX;
    class.clear.fn_ = u64::MAX;
    class.identity.idfp = u64::MAX;
    let mut twice = tally.clone();
    twice.merge(&tally);
    let s = twice.summary();
    assert_eq!(s.fp, u64::MAX);
    assert!(s.hota.is_some_and(f64::is_finite) && s.mota.is_some_and(f64::is_finite));
}
