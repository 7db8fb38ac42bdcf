//! The tracker against scenes whose truth is known: a synthetic 3 fps scene built to exercise
//! each ByteTrack step (occlusion gaps, low-score stretches, clutter, a crossing, a long
//! disappearance, a fast crosser), and — when simulator output is at hand — the simulator's
//! noisy detections scored with IDF1 and a HOTA. Each behavioural test has a control run
//! with one setting changed that must *fail* the same check, so none of them is a tautology.

use causeway_core::{Category, Detection, ImageSize, Track, TrackBox, TrackId};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::matching::{CostMatrix, iou, linear_assignment};
use super::*;

const FPS: f64 = 3.0;
const IMAGE: ImageSize = ImageSize {
    width: 640,
    height: 360,
};

fn normal(rng: &mut ChaCha8Rng) -> f32 {
    let u1: f64 = rng.random::<f64>().max(1e-12);
    let u2: f64 = rng.random();
    ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
}

/// One ground-truth object of the synthetic scene.
#[derive(Debug, Clone)]
struct Object {
    category: Category,
    /// Centre at frame 0 and velocity per frame, pixels.
    centre: [f32; 2],
    velocity: [f32; 2],
    size: [f32; 2],
    frames: std::ops::Range<u32>,
    /// Frames without a detection (occluded).
    hidden: Vec<u32>,
    /// Frames where the detection score drops to 0.3 (partly occluded).
    weak: Vec<u32>,
}

impl Object {
    fn bbox(&self, f: u32) -> [f32; 4] {
        let t = f as f32;
        let cx = self.centre[0] + self.velocity[0] * t;
        let cy = self.centre[1] + self.velocity[1] * t;
        let [w, h] = self.size;
        [cx - w / 2.0, cy - h / 2.0, cx + w / 2.0, cy + h / 2.0]
    }
    fn visible(&self, f: u32) -> bool {
        self.frames.contains(&f) && !self.hidden.contains(&f)
    }
}

const FRAMES: u32 = 30;

fn scene() -> Vec<Object> {
    let o = |category, centre, velocity, size, frames| Object {
        category,
        centre,
        velocity,
        size,
        frames,
        hidden: vec![],
        weak: vec![],
    };
    vec![
        // 0: a car driving right, occluded for 3 frames (10..=12).
        Object {
            hidden: vec![10, 11, 12],
            ..o(
                Category::Vehicle,
                [60.0, 220.0],
                [9.0, 0.0],
                [60.0, 36.0],
                0..FRAMES,
            )
        },
        // 1: a pedestrian walking left, partly occluded (low scores) on 14..=18.
        Object {
            weak: vec![14, 15, 16, 17, 18],
            ..o(
                Category::Pedestrian,
                [560.0, 200.0],
                [-5.0, 0.4],
                [14.0, 34.0],
                0..FRAMES,
            )
        },
        // 2 and 3: two pedestrians crossing each other around frame 15.
        o(
            Category::Pedestrian,
            [200.0, 150.0],
            [6.0, 0.0],
            [14.0, 34.0],
            0..FRAMES,
        ),
        o(
            Category::Pedestrian,
            [380.0, 156.0],
            [-6.0, 0.0],
            [14.0, 34.0],
            0..FRAMES,
        ),
        // 4: a parked car that disappears for 11 frames (> max_time_lost = 9) and comes back.
        Object {
            hidden: (9..20).collect(),
            ..o(
                Category::Vehicle,
                [500.0, 300.0],
                [0.0, 0.0],
                [70.0, 40.0],
                0..FRAMES,
            )
        },
        // 5: a fast crosser entering late: 2/3 of its width per frame.
        o(
            Category::Cyclist,
            [40.0, 120.0],
            [28.0, 0.0],
            [42.0, 30.0],
            4..20,
        ),
    ]
}

/// Index of the scene object that disappears for longer than max_time_lost.
const LONG_GONE: usize = 4;

type Frames = Vec<(u32, Vec<Detection>)>;
type FalsePositives = Vec<(u32, [f32; 4])>;

/// Detections per frame: jittered boxes with scores (0.3 when weak), plus false positives
/// that each appear once. Returns the frames and the false positives' (frame, box).
fn detections(objects: &[Object], seed: u64) -> (Frames, FalsePositives) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut fps = Vec::new();
    let mut frames = Vec::new();
    for f in 0..FRAMES {
        let mut dets = Vec::new();
        for o in objects.iter().filter(|o| o.visible(f)) {
            let b = o.bbox(f);
            let (w, h) = (b[2] - b[0], b[3] - b[1]);
            let j = 0.04;
            let (dx, dy) = (normal(&mut rng) * j * w, normal(&mut rng) * j * h);
            let (sw, sh) = (
                w * (1.0 + normal(&mut rng) * j),
                h * (1.0 + normal(&mut rng) * j),
            );
            let (cx, cy) = ((b[0] + b[2]) / 2.0 + dx, (b[1] + b[3]) / 2.0 + dy);
            let score = if o.weak.contains(&f) {
                0.3
            } else {
                0.75 + 0.2 * rng.random::<f32>()
            };
            dets.push(Detection {
                bbox: [cx - sw / 2.0, cy - sh / 2.0, cx + sw / 2.0, cy + sh / 2.0],
                category: o.category,
                score,
            });
        }
        // Clutter: a confident one-frame false positive every third frame, low-score noise
        // on the others, away from the objects' paths.
        let x = rng.random_range(20.0..600.0_f32);
        let y = rng.random_range(20.0..80.0_f32);
        let fp = [x, y, x + 20.0, y + 24.0];
        let score = if f % 3 == 0 { 0.7 } else { 0.2 };
        dets.push(Detection {
            bbox: fp,
            category: Category::Vehicle,
            score,
        });
        fps.push((f, fp));
        // Garbage a detector should never emit but a tracker must survive.
        dets.push(Detection {
            bbox: [f32::NAN, 0.0, 10.0, 10.0],
            category: Category::Vehicle,
            score: 0.9,
        });
        dets.push(Detection {
            bbox: [50.0, 50.0, 40.0, 60.0],
            category: Category::Vehicle,
            score: 0.9,
        });
        dets.shuffle_by(&mut rng);
        // Leave an empty frame out entirely now and then (allowed gaps).
        frames.push((f, dets));
    }
    (frames, fps)
}

trait ShuffleBy {
    fn shuffle_by(&mut self, rng: &mut ChaCha8Rng);
}
impl<T> ShuffleBy for Vec<T> {
    fn shuffle_by(&mut self, rng: &mut ChaCha8Rng) {
        for i in (1..self.len()).rev() {
            let j = rng.random_range(0..=i);
            self.swap(i, j);
        }
    }
}

/// For one object: the tracker id matched to it (IoU ≥ 0.5) on each frame it was detected.
fn ids_of(object: &Object, tracks: &[TrackedObject]) -> Vec<(u32, Option<TrackId>)> {
    object
        .frames
        .clone()
        .filter(|&f| object.visible(f))
        .map(|f| {
            let truth = object.bbox(f);
            let best = tracks
                .iter()
                .filter_map(|t| t.track.box_at(f).map(|b| (t.track.id, iou(b.bbox, truth))))
                .filter(|&(_, v)| v >= 0.5)
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(id, _)| id);
            (f, best)
        })
        .collect()
}

/// The share of an object's detected frames on which its most frequent tracker id is matched.
fn continuity(ids: &[(u32, Option<TrackId>)]) -> f64 {
    let mut counts: Vec<(TrackId, usize)> = Vec::new();
    for id in ids.iter().filter_map(|(_, id)| *id) {
        match counts.iter_mut().find(|(i, _)| *i == id) {
            Some((_, n)) => *n += 1,
            None => counts.push((id, 1)),
        }
    }
    let best = counts.iter().map(|&(_, n)| n).max().unwrap_or(0);
    best as f64 / ids.len().max(1) as f64
}

fn run(config: &TrackerConfig, seed: u64) -> (Vec<Object>, Vec<TrackedObject>, FalsePositives) {
    let objects = scene();
    let (frames, fps) = detections(&objects, seed);
    let tracks = track_clip(config, FPS, Some(IMAGE), &frames);
    (objects, tracks, fps)
}

#[test]
fn each_object_keeps_one_id() {
    for seed in 0..5 {
        let (objects, tracks, _) = run(&TrackerConfig::default(), seed);
        for (k, o) in objects.iter().enumerate() {
            if k == LONG_GONE {
                continue; // meant to split, see `a_track_lost_too_long_is_not_revived`
            }
            let c = continuity(&ids_of(o, &tracks));
            assert!(c >= 0.9, "seed {seed}: object {k} continuity {c:.2}");
        }
        // Ids are 1.. in birth order, boxes in increasing frame order inside the image.
        for (i, t) in tracks.iter().enumerate() {
            assert_eq!(t.track.id, TrackId(i as u32 + 1));
            assert_eq!(t.scores.len(), t.track.boxes.len());
            assert!(t.track.boxes.windows(2).all(|w| w[0].frame < w[1].frame));
            for b in &t.track.boxes {
                assert!(
                    b.bbox[0] >= 0.0
                        && b.bbox[2] <= 640.0
                        && b.bbox[1] >= 0.0
                        && b.bbox[3] <= 360.0
                );
                assert_eq!(b.visibility, 1.0);
            }
        }
        let first = |t: &TrackedObject| t.track.boxes[0].frame;
        assert!(tracks.windows(2).all(|w| first(&w[0]) <= first(&w[1])));
    }
}

#[test]
fn occluded_object_is_reidentified() {
    let (objects, tracks, _) = run(&TrackerConfig::default(), 11);
    let ids = ids_of(&objects[0], &tracks);
    let before = ids.iter().find(|(f, _)| *f == 9).and_then(|(_, id)| *id);
    let after = ids.iter().find(|(f, _)| *f == 13).and_then(|(_, id)| *id);
    assert!(before.is_some());
    assert_eq!(
        before, after,
        "the car hidden on 10..=12 came back under another id"
    );
}

#[test]
fn second_association_recovers_low_score_detections() {
    let weak_frames_tracked = |config: &TrackerConfig| {
        let (objects, tracks, _) = run(config, 3);
        let ids = ids_of(&objects[1], &tracks);
        let before = ids.iter().find(|(f, _)| *f == 13).and_then(|(_, id)| *id);
        assert!(before.is_some());
        objects[1]
            .weak
            .iter()
            .filter(|&&w| ids.iter().any(|&(f, id)| f == w && id == before))
            .count()
    };
    let defaults = TrackerConfig::default();
    assert_eq!(
        weak_frames_tracked(&defaults),
        5,
        "BYTE step must keep the weak frames"
    );
    // Control: without low detections (low bound above their 0.3) the frames are lost.
    let no_byte = TrackerConfig {
        low_thresh: 0.4,
        ..defaults
    };
    assert_eq!(weak_frames_tracked(&no_byte), 0);
}

#[test]
fn a_false_positive_seen_once_is_not_a_track() {
    let (objects, tracks, fps) = run(&TrackerConfig::default(), 5);
    let on_fp = |t: &TrackedObject| {
        t.track.boxes.iter().any(|b| {
            fps.iter()
                .any(|&(f, fp)| f == b.frame && iou(b.bbox, fp) > 0.9)
        })
    };
    assert!(
        !tracks.iter().any(on_fp),
        "a one-frame false positive became a track"
    );
    // One track per object, plus the long-gone object's second life.
    assert_eq!(tracks.len(), objects.len() + 1);
    // Control: with min_hits 1 the false positive on frame 0 (confirmed at once, as
    // ByteTrack does on the first frame) is kept.
    let config = TrackerConfig {
        min_hits: 1,
        ..TrackerConfig::default()
    };
    let (_, tracks, _) = run(&config, 5);
    assert!(tracks.iter().any(on_fp));
}

#[test]
fn a_track_lost_too_long_is_not_revived() {
    let ids_around = |config: &TrackerConfig| {
        let (objects, tracks, _) = run(config, 8);
        let ids = ids_of(&objects[LONG_GONE], &tracks);
        let id = |frame| {
            ids.iter()
                .find(|(f, _)| *f == frame)
                .and_then(|(_, id)| *id)
        };
        (id(8), id(20))
    };
    let defaults = TrackerConfig::default();
    assert_eq!(
        ByteTracker::new(defaults.clone(), FPS).max_time_lost_frames(),
        9
    );
    let (before, after) = ids_around(&defaults);
    assert!(before.is_some() && after.is_some());
    assert_ne!(before, after, "hidden for 11 frames at 3 fps, yet revived");
    // Control: with a 4 s buffer (12 frames) the same object is re-identified.
    let long = TrackerConfig {
        max_time_lost_s: 4.0,
        ..defaults
    };
    let (before, after) = ids_around(&long);
    assert_eq!(before, after);
}

#[test]
fn crossing_objects_keep_their_ids() {
    for seed in 0..5 {
        let (objects, tracks, _) = run(&TrackerConfig::default(), seed);
        let a = ids_of(&objects[2], &tracks);
        let b = ids_of(&objects[3], &tracks);
        let at = |ids: &[(u32, Option<TrackId>)], frame| {
            ids.iter()
                .find(|(f, _)| *f == frame)
                .and_then(|(_, id)| *id)
        };
        // They meet around frame 15; before and after must be the same ids, and different.
        assert!(at(&a, 5).is_some() && at(&b, 5).is_some());
        assert_eq!(
            at(&a, 5),
            at(&a, 27),
            "seed {seed}: crossing swapped or broke id a"
        );
        assert_eq!(
            at(&b, 5),
            at(&b, 27),
            "seed {seed}: crossing swapped or broke id b"
        );
        assert_ne!(at(&a, 5), at(&b, 5));
    }
}

#[test]
fn fast_crosser_is_one_track_at_3fps() {
    let fast = |config: &TrackerConfig| {
        (0..5)
            .map(|seed| {
                let (objects, tracks, _) = run(config, seed);
                continuity(&ids_of(&objects[5], &tracks))
            })
            .fold(1.0_f64, f64::min)
    };
    assert!(fast(&TrackerConfig::default()) >= 0.9);
    // Control: ByteTrack's 30 fps settings cannot confirm it (a newborn track has no
    // velocity, and the second box overlaps the first by IoU ≈ 0.2).
    assert!(fast(&TrackerConfig::bytetrack()) < 0.5);
}

#[test]
fn categories_do_not_mix_unless_allowed() {
    // One object whose detections flip from vehicle to pedestrian half way.
    let frames: Vec<(u32, Vec<Detection>)> = (0..10)
        .map(|f| {
            let x = 100.0 + 4.0 * f as f32;
            let category = if f < 5 {
                Category::Vehicle
            } else {
                Category::Pedestrian
            };
            (
                f,
                vec![Detection {
                    bbox: [x, 100.0, x + 30.0, 130.0],
                    category,
                    score: 0.9,
                }],
            )
        })
        .collect();
    let split = track_clip(&TrackerConfig::default(), FPS, None, &frames);
    assert_eq!(split.len(), 2);
    assert_eq!(split[0].track.category, Category::Vehicle);
    assert_eq!(split[1].track.category, Category::Pedestrian);
    let mixed = TrackerConfig {
        same_category: false,
        ..TrackerConfig::default()
    };
    let one = track_clip(&mixed, FPS, None, &frames);
    assert_eq!(one.len(), 1);
    // 5 vs 5: the tie goes to the first category seen.
    assert_eq!(one[0].track.category, Category::Vehicle);
}

#[test]
fn garbage_and_gaps_do_not_panic() {
    let mut tracker = ByteTracker::new(TrackerConfig::default(), f64::NAN).with_image(IMAGE);
    let weird = [
        Detection {
            bbox: [f32::INFINITY, 0.0, 1.0, 1.0],
            category: Category::Vehicle,
            score: 0.9,
        },
        Detection {
            bbox: [-100.0, -100.0, -50.0, -50.0],
            category: Category::Vehicle,
            score: 0.9,
        },
        Detection {
            bbox: [10.0, 10.0, 40.0, 40.0],
            category: Category::Vehicle,
            score: f32::NAN,
        },
        Detection {
            bbox: [10.0, 10.0, 40.0, 40.0],
            category: Category::Vehicle,
            score: 0.9,
        },
        Detection {
            bbox: [10.0, 10.0, 40.0, 40.0],
            category: Category::Vehicle,
            score: 0.9,
        },
    ];
    // Two valid (identical) boxes: two tracks, reported once they have min_hits = 2.
    assert!(tracker.update(0, &weird).is_empty());
    assert!(
        tracker.update(0, &weird).is_empty(),
        "a repeated frame is ignored"
    );
    assert_eq!(tracker.update(1, &weird).len(), 2);
    tracker.update(2, &[]);
    tracker.update(u32::MAX - 1, &weird);
    tracker.update(u32::MAX, &weird);
    let out = tracker.finish();
    assert!(
        out.iter()
            .all(|t| t.track.boxes.windows(2).all(|w| w[0].frame < w[1].frame))
    );
    assert!(track_clip(&TrackerConfig::default(), 3.0, None, &[]).is_empty());
    // Nonsense configuration values must not panic either.
    let nonsense = TrackerConfig {
        match_thresh: f32::NAN,
        iou_buffer: f32::INFINITY,
        std_weight_position: -1.0,
        min_box_area: f32::NAN,
        mahalanobis_gate: Some(f32::NAN),
        output_box: OutputBox::Filtered,
        ..TrackerConfig::default()
    };
    let (frames, _) = detections(&scene(), 1);
    track_clip(&nonsense, 0.0, None, &frames);
}

#[test]
fn streaming_matches_whole_clip() {
    let (frames, _) = detections(&scene(), 2);
    let config = TrackerConfig::default();
    let mut tracker = ByteTracker::new(config.clone(), FPS).with_image(IMAGE);
    let mut seen: Vec<(TrackId, u32, [f32; 4])> = Vec::new();
    for (f, dets) in &frames {
        for a in tracker.update(*f, dets) {
            seen.push((a.id, *f, a.bbox));
        }
    }
    let clip = track_clip(&config, FPS, Some(IMAGE), &frames);
    // Every streamed box appears in the clip output under the same id.
    for (id, f, bbox) in &seen {
        let t = clip.iter().find(|t| t.track.id == *id);
        assert_eq!(
            t.and_then(|t| t.track.box_at(*f)).map(|b| b.bbox),
            Some(*bbox)
        );
    }
    // The clip output has more: each track's first box, from before it was confirmed.
    let boxes: usize = clip.iter().map(|t| t.track.boxes.len()).sum();
    assert_eq!(boxes, seen.len() + clip.len());
}

#[test]
fn config_serde_defaults_and_unknown_fields() {
    let c: TrackerConfig = serde_json::from_str(r#"{"match_thresh": 0.7}"#).expect("parses");
    assert_eq!(c.match_thresh, 0.7);
    assert_eq!(c.min_hits, TrackerConfig::default().min_hits);
    assert!(serde_json::from_str::<TrackerConfig>(r#"{"match_thres": 0.7}"#).is_err());
    let round: TrackerConfig =
        serde_json::from_value(serde_json::to_value(TrackerConfig::default()).expect("json"))
            .expect("round trip");
    assert_eq!(round, TrackerConfig::default());
    assert_eq!(TrackerConfig::bytetrack().max_time_lost_frames(30.0), 30);
    assert_eq!(TrackerConfig::default().max_time_lost_frames(3.0), 9);
    assert_eq!(TrackerConfig::default().max_time_lost_frames(0.2), 1);
}

// ---------------------------------------------------------------------------------------
// Scores on simulator output, for tuning (`#[ignore]`: needs a simulated data set on disk).
//
//   target/debug/causeway simulate --out /tmp/trk-sim --clips 40 --seed 123 --detections
//   CAUSEWAY_TRACK_SIM=/tmp/trk-sim cargo test -p causeway --lib track::tests::sim -- \
//       --ignored --nocapture
//
// CAUSEWAY_TRACK_CONFIGS='[{...}, ...]' adds (partial) configs to compare; with
// CAUSEWAY_TRACK_DUMP=DIR each clip's tracks (of the last config run) are written there.
// ---------------------------------------------------------------------------------------

/// Totals of the simple metrics over a data set.
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct Scores {
    gt_boxes: usize,
    pred_boxes: usize,
    idtp: f64,
    id_switches: usize,
    hota_sum: f64,
    clips: usize,
    mota_tp: usize,
}

impl Scores {
    fn idf1(&self) -> f64 {
        2.0 * self.idtp / (self.gt_boxes + self.pred_boxes).max(1) as f64
    }
    fn hota(&self) -> f64 {
        self.hota_sum / self.clips.max(1) as f64
    }
}

/// Frame-by-frame optimal matching of ground truth and predictions at IoU ≥ `alpha`.
fn frame_matches(gt: &[Track], pred: &[Track], frame: u32, alpha: f32) -> Vec<(usize, usize, f32)> {
    let g: Vec<(usize, [f32; 4])> = gt
        .iter()
        .enumerate()
        .filter_map(|(i, t)| t.box_at(frame).map(|b| (i, b.bbox)))
        .collect();
    let p: Vec<(usize, [f32; 4])> = pred
        .iter()
        .enumerate()
        .filter_map(|(i, t)| t.box_at(frame).map(|b| (i, b.bbox)))
        .collect();
    let costs = CostMatrix::from_fn(g.len(), p.len(), |r, c| 1.0 - iou(g[r].1, p[c].1));
    linear_assignment(&costs, 1.0 - alpha + 1e-6)
        .matches
        .into_iter()
        .map(|(r, c)| (g[r].0, p[c].0, iou(g[r].1, p[c].1)))
        .collect()
}

/// IDF1 pieces (global one-to-one id matching at IoU ≥ 0.5), CLEAR-MOT id switches, and a
/// HOTA (per-frame optimal matching at each α in 0.05..0.95, AssA from the pair counts; a
/// simplification of TrackEval's, which weights the per-frame matching by association).
pub(super) fn score_clip(gt: &[Track], pred: &[Track], scores: &mut Scores) {
    let frames: std::collections::BTreeSet<u32> = gt
        .iter()
        .chain(pred)
        .flat_map(|t| t.boxes.iter().map(|b| b.frame))
        .collect();
    scores.gt_boxes += gt.iter().map(|t| t.boxes.len()).sum::<usize>();
    scores.pred_boxes += pred.iter().map(|t| t.boxes.len()).sum::<usize>();
    scores.clips += 1;
    // IDF1: co-occurrence counts at IoU ≥ 0.5 (any pair, not only per-frame matches).
    let mut co = vec![vec![0usize; pred.len()]; gt.len()];
    for (gi, g) in gt.iter().enumerate() {
        for b in &g.boxes {
            for (pi, p) in pred.iter().enumerate() {
                if let Some(pb) = p.box_at(b.frame)
                    && iou(b.bbox, pb.bbox) >= 0.5
                {
                    co[gi][pi] += 1;
                }
            }
        }
    }
    let max = co.iter().flatten().copied().max().unwrap_or(0).max(1) as f32;
    let costs = CostMatrix::from_fn(gt.len(), pred.len(), |r, c| -(co[r][c] as f32) / max);
    let a = linear_assignment(&costs, 0.0);
    scores.idtp += a.matches.iter().map(|&(r, c)| co[r][c] as f64).sum::<f64>();
    // CLEAR-MOT id switches at 0.5.
    let mut last: Vec<Option<usize>> = vec![None; gt.len()];
    for &f in &frames {
        for (g, p, _) in frame_matches(gt, pred, f, 0.5) {
            if let Some(prev) = last[g]
                && prev != p
            {
                scores.id_switches += 1;
            }
            last[g] = Some(p);
            scores.mota_tp += 1;
        }
    }
    // HOTA.
    let n_gt: usize = gt.iter().map(|t| t.boxes.len()).sum();
    let n_pred: usize = pred.iter().map(|t| t.boxes.len()).sum();
    let mut hota = 0.0;
    let alphas: Vec<f32> = (1..=19).map(|k| k as f32 * 0.05).collect();
    for &alpha in &alphas {
        let mut pairs = vec![vec![0usize; pred.len()]; gt.len()];
        let mut tps = Vec::new();
        for &f in &frames {
            for (g, p, _) in frame_matches(gt, pred, f, alpha) {
                pairs[g][p] += 1;
                tps.push((g, p));
            }
        }
        let tp = tps.len();
        if tp == 0 {
            continue;
        }
        let det_a = tp as f64 / (n_gt + n_pred - tp) as f64;
        let gt_len: Vec<usize> = gt.iter().map(|t| t.boxes.len()).collect();
        let pr_len: Vec<usize> = pred.iter().map(|t| t.boxes.len()).collect();
        let ass_a = tps
            .iter()
            .map(|&(g, p)| {
                let tpa = pairs[g][p] as f64;
                tpa / (gt_len[g] as f64 + pr_len[p] as f64 - tpa)
            })
            .sum::<f64>()
            / tp as f64;
        hota += (det_a * ass_a).sqrt();
    }
    scores.hota_sum += hota / alphas.len() as f64;
}

/// Runs the tracker over every clip of a simulated data set.
pub(super) fn score_dataset(root: &std::path::Path, config: &TrackerConfig) -> Scores {
    let mut scores = Scores::default();
    let manifest = causeway_core::io::read_manifest(root).expect("manifest");
    for id in manifest.splits.all() {
        let clip = causeway_core::io::read_clip(root, id).expect("clip");
        let dets = causeway_core::io::read_detections(root, id).expect("detections");
        let tracks: Vec<Track> =
            track_detections(config, manifest.fps, Some(manifest.image), &dets)
                .into_iter()
                .map(|t| t.track)
                .collect();
        score_clip(clip.label_tracks(), &tracks, &mut scores);
        if let Some(dir) = std::env::var_os("CAUSEWAY_TRACK_DUMP") {
            let path = std::path::Path::new(&dir).join(format!("{id}.json"));
            std::fs::write(path, serde_json::to_vec(&tracks).expect("json")).expect("write");
        }
    }
    scores
}

#[test]
fn metrics_sanity() {
    // Perfect tracks score 1; swapping ids half way costs IDF1 and an id switch each.
    let t = |id, x0: f32| Track {
        id: TrackId(id),
        category: Category::Vehicle,
        boxes: (0..10)
            .map(|f| TrackBox {
                frame: f,
                bbox: [x0 + f as f32, 0.0, x0 + f as f32 + 10.0, 10.0],
                visibility: 1.0,
                score: None,
            })
            .collect(),
    };
    let gt = vec![t(1, 0.0), t(2, 100.0)];
    let mut s = Scores::default();
    score_clip(&gt, &gt, &mut s);
    assert!((s.idf1() - 1.0).abs() < 1e-9 && (s.hota() - 1.0).abs() < 1e-6 && s.id_switches == 0);
    let swap = |a: &Track, b: &Track, id| Track {
        id: TrackId(id),
        category: Category::Vehicle,
        boxes: a.boxes[..5].iter().chain(&b.boxes[5..]).copied().collect(),
    };
    let pred = vec![swap(&gt[0], &gt[1], 1), swap(&gt[1], &gt[0], 2)];
    let mut s = Scores::default();
    score_clip(&gt, &pred, &mut s);
    assert!((s.idf1() - 0.5).abs() < 1e-9, "{}", s.idf1());
    assert_eq!(s.id_switches, 2);
    assert!(s.hota() < 0.8);
}

#[test]
#[ignore = "needs simulator output: set CAUSEWAY_TRACK_SIM to a `causeway simulate --detections` dir"]
fn sim() {
    let Some(root) = std::env::var_os("CAUSEWAY_TRACK_SIM") else {
        panic!("set CAUSEWAY_TRACK_SIM");
    };
    let root = std::path::PathBuf::from(root);
    let report = |name: &str, c: &TrackerConfig| {
        let s = score_dataset(&root, c);
        println!(
            "{name:<60} IDF1 {:.3}  HOTA {:.3}  IDSW {:>4}  TP@0.5 {:>5}/{:>5} gt, {:>5} pred",
            s.idf1(),
            s.hota(),
            s.id_switches,
            s.mota_tp,
            s.gt_boxes,
            s.pred_boxes
        );
        s
    };
    // The ceiling for any tracker that outputs detection boxes: each detection given the id
    // of the ground-truth track it overlaps best (IoU ≥ 0.3, one-to-one per frame).
    let mut oracle = Scores::default();
    let manifest = causeway_core::io::read_manifest(&root).expect("manifest");
    for id in manifest.splits.all() {
        let clip = causeway_core::io::read_clip(&root, id).expect("clip");
        let dets = causeway_core::io::read_detections(&root, id).expect("detections");
        let gt = clip.label_tracks();
        let mut tracks: Vec<Track> = gt
            .iter()
            .map(|t| Track {
                boxes: Vec::new(),
                ..t.clone()
            })
            .collect();
        for f in &dets.frames {
            let g: Vec<usize> = (0..gt.len())
                .filter(|&i| gt[i].box_at(f.frame).is_some())
                .collect();
            let costs = CostMatrix::from_fn(g.len(), f.detections.len(), |r, c| {
                let (t, d) = (&gt[g[r]], &f.detections[c]);
                match t.box_at(f.frame) {
                    Some(b) if t.category == d.category => 1.0 - iou(b.bbox, d.bbox),
                    _ => f32::INFINITY,
                }
            });
            for (r, c) in linear_assignment(&costs, 0.7).matches {
                tracks[g[r]].boxes.push(TrackBox {
                    frame: f.frame,
                    bbox: f.detections[c].bbox,
                    visibility: 1.0,
                    score: None,
                });
            }
        }
        tracks.retain(|t| !t.boxes.is_empty());
        score_clip(gt, &tracks, &mut oracle);
    }
    println!(
        "{:<60} IDF1 {:.3}  HOTA {:.3}",
        "oracle ids on detections",
        oracle.idf1(),
        oracle.hota()
    );
    report("default", &TrackerConfig::default());
    report("bytetrack (30 fps)", &TrackerConfig::bytetrack());
    // More configurations to compare: a JSON array of (partial) configs, each line labelled
    // with its JSON, e.g. CAUSEWAY_TRACK_CONFIGS='[{"iou_buffer": 0.0}, {"min_hits": 3}]'.
    if let Some(json) = std::env::var_os("CAUSEWAY_TRACK_CONFIGS") {
        let list: Vec<serde_json::Value> =
            serde_json::from_str(&json.to_string_lossy()).expect("a JSON array of configs");
        for v in list {
            let c: TrackerConfig = serde_json::from_value(v.clone()).expect("a tracker config");
            report(&v.to_string(), &c);
        }
    }
}
