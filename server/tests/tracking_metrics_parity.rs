//! Parity of `causeway_core::tracking_metrics` with TrackEval (HOTA, CLEAR, Identity) and
//! py-motmetrics (CLEAR, ID) on the same boxes.
//!
//! Why it is shaped so: the Rust metrics claim to be TrackEval's, digit for digit, and the only
//! convincing check is to run TrackEval. It lives in the server crate because it needs the
//! simulator (`causeway_sim`) for realistic clips and the Python venv: it builds sequences —
//! hand-made ones with id switches, fragmentations, false positives, misses, exact ties and
//! mixed categories, and simulated clips tracked two ways (the simulator's noisy detections
//! linked by a naive greedy tracker, and ground truth perturbed with deterministic noise, drops,
//! splits and id swaps) — writes each (clip, category) as a MOTChallenge ground-truth and
//! prediction file, runs `models/scripts/tracking_metrics_reference.py` with
//! `models/.venv/bin/python`, and compares per sequence and combined.
//!
//! It fails (never skips) when the venv or its packages are missing: `scripts/setup train`
//! installs them. Tolerance 1e-6, integer counts (per α for HOTA) exact. Against py-motmetrics,
//! the identity metrics must agree everywhere (IDTP is a unique optimum), but its CLEAR
//! matching is not TrackEval's (it prefers a gt's last partner from any earlier frame, not only
//! the previous one, and maximises the number of matches before their IoU), so its MOTA, TP,
//! FN, FP and IDSW are asserted on the hand-made sequences where the two matchings coincide,
//! the known divergence is asserted as such (`last_partner_after_a_gap`), and on the simulated
//! clips differences are only printed. The ignore option (MOTChallenge distractors, ground-truth
//! class 8) has no motmetrics counterpart and is checked against TrackEval alone.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use causeway_core::tracking_metrics::{ClassTally, TrackingSummary, hota_alphas};
use causeway_core::{
    Category, Scenario, Track, TrackBox, TrackId, TrackingOptions, TrackingTally,
    evaluate_clip_with,
};
use causeway_sim::clip::{ClipOptions, generate_clip};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;

const TOLERANCE: f64 = 1e-6;

/// How py-motmetrics' CLEAR numbers relate to ours (TrackEval's) on a sequence.
#[derive(Debug, Clone, Copy, PartialEq)]
enum MmClear {
    /// The two matchings coincide: MOTA, MOTP, TP, FN, FP and IDSW must agree.
    Same,
    /// A known divergence: TP, FN and FP agree, the ID switches are (ours, motmetrics').
    Switches(u64, u64),
    /// Not asserted (realistic clips); differences are printed.
    Unchecked,
}

/// One clip: ground truth, a tracker's output, and what motmetrics' CLEAR must do.
struct Sequence {
    name: String,
    gt: Vec<Track>,
    pred: Vec<Track>,
    mm_clear: MmClear,
}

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

/// A box `w × h` at `(x, y)`, integer-valued so that IoUs are exact in every implementation.
fn rect(x: f32, y: f32, w: f32, h: f32) -> [f32; 4] {
    [x, y, x + w, y + h]
}

/// A pedestrian walking right by `speed` pixels a frame, frames `from..to`.
fn walker(id: u32, y: f32, speed: f32, frames: std::ops::Range<u32>) -> Track {
    let boxes = frames
        .map(|f| tb(f, rect(10.0 + speed * f as f32, y, 20.0, 40.0)))
        .collect();
    track(id, Category::Pedestrian, boxes)
}

/// The same boxes under another id, frames in `keep` only.
fn copy(t: &Track, id: u32, keep: impl Fn(u32) -> bool) -> Track {
    Track {
        id: TrackId(id),
        category: t.category,
        boxes: t.boxes.iter().copied().filter(|b| keep(b.frame)).collect(),
    }
}

fn hand_made() -> Vec<Sequence> {
    let a = walker(1, 10.0, 4.0, 0..12);
    let b = walker(2, 80.0, 3.0, 0..12);
    let c = walker(3, 150.0, 5.0, 2..10);
    let gt = vec![a.clone(), b.clone(), c.clone()];
    let seq = |name: &str, gt: Vec<Track>, pred: Vec<Track>| Sequence {
        name: name.to_string(),
        gt,
        pred,
        mm_clear: MmClear::Same,
    };
    let mut out = vec![
        seq(
            "perfect",
            gt.clone(),
            vec![
                copy(&a, 11, |_| true),
                copy(&b, 12, |_| true),
                copy(&c, 13, |_| true),
            ],
        ),
        // a's prediction changes id at frame 6; b's two ids swap at frame 6 with c's.
        seq(
            "id_switches",
            gt.clone(),
            vec![
                copy(&a, 11, |f| f < 6),
                copy(&a, 14, |f| f >= 6),
                Track {
                    id: TrackId(12),
                    category: Category::Pedestrian,
                    boxes: b
                        .boxes
                        .iter()
                        .filter(|x| x.frame < 6)
                        .chain(c.boxes.iter().filter(|x| x.frame >= 6))
                        .copied()
                        .collect(),
                },
                Track {
                    id: TrackId(13),
                    category: Category::Pedestrian,
                    boxes: c
                        .boxes
                        .iter()
                        .filter(|x| x.frame < 6)
                        .chain(b.boxes.iter().filter(|x| x.frame >= 6))
                        .copied()
                        .collect(),
                },
            ],
        ),
        // a is lost for frames 4..7 (every other prediction stays), then found under its
        // old id; b is lost for 3..5 and comes back under a new id.
        seq(
            "fragmentation",
            gt.clone(),
            vec![
                copy(&a, 11, |f| !(4..7).contains(&f)),
                copy(&b, 12, |f| f < 3),
                copy(&b, 15, |f| f >= 5),
                copy(&c, 13, |_| true),
            ],
        ),
        // Extra boxes far from any object, one sitting on top of a (IoU 1/3: no match).
        seq(
            "false_positives",
            gt.clone(),
            vec![
                copy(&a, 11, |_| true),
                copy(&b, 12, |_| true),
                copy(&c, 13, |_| true),
                track(
                    20,
                    Category::Pedestrian,
                    (0..5)
                        .map(|f| tb(f, rect(250.0, 120.0, 20.0, 40.0)))
                        .collect(),
                ),
                track(
                    21,
                    Category::Pedestrian,
                    a.boxes
                        .iter()
                        .map(|x| tb(x.frame, [x.bbox[0], x.bbox[1], x.bbox[2], x.bbox[1] + 20.0]))
                        .take(4)
                        .collect(),
                ),
            ],
        ),
        // c never tracked, b half.
        seq(
            "misses",
            gt.clone(),
            vec![copy(&a, 11, |_| true), copy(&b, 12, |f| f % 2 == 0)],
        ),
        // Shifted boxes: IoU exactly 0.5 (shift by a third of the width), 0.6, 0.8 and so on,
        // which sit on HOTA's α grid and on the CLEAR threshold.
        seq(
            "threshold_ious",
            gt.clone(),
            vec![
                Track {
                    id: TrackId(11),
                    category: Category::Pedestrian,
                    boxes: a
                        .boxes
                        .iter()
                        .map(|x| {
                            // Width 20 shifted by s: IoU = (20 − s) / (20 + s).
                            let s =
                                [0.0, 1.0, 2.0, 4.0, 5.0, 6.0, 20.0 / 3.0][x.frame as usize % 7];
                            tb(
                                x.frame,
                                [x.bbox[0] + s, x.bbox[1], x.bbox[2] + s, x.bbox[3]],
                            )
                        })
                        .collect(),
                },
                copy(&b, 12, |_| true),
            ],
        ),
        // Two gt tracks with the very same boxes and two predictions with them too: every
        // matching ties, and only SciPy's tie-breaking decides.
        {
            let twin = copy(&a, 4, |_| true);
            seq(
                "exact_ties",
                vec![a.clone(), twin, b.clone()],
                vec![
                    copy(&a, 11, |f| f < 8),
                    copy(&a, 12, |_| true),
                    copy(&a, 13, |f| f >= 3),
                    copy(&b, 14, |f| f % 3 != 0),
                    copy(&b, 15, |f| f % 3 == 0),
                ],
            )
        },
        // Categories: a vehicle predicted as a pedestrian counts as a miss and a false positive.
        seq(
            "categories",
            vec![
                a.clone(),
                Track {
                    category: Category::Vehicle,
                    ..walker(7, 100.0, 2.0, 0..10)
                },
                Track {
                    category: Category::Cyclist,
                    ..walker(8, 140.0, 6.0, 0..10)
                },
            ],
            vec![
                copy(&a, 11, |_| true),
                Track {
                    category: Category::Pedestrian,
                    ..walker(17, 100.0, 2.0, 0..10)
                },
                Track {
                    category: Category::Cyclist,
                    ..walker(18, 140.0, 6.0, 0..10)
                },
            ],
        ),
        seq("no_predictions", gt.clone(), Vec::new()),
    ];
    // Frames with no prediction at all: TrackEval keeps its "previous frame" there.
    out.push(seq(
        "empty_frames",
        gt,
        vec![copy(&a, 11, |f| f != 5), copy(&b, 12, |f| f != 5 && f != 6)],
    ));
    // The documented divergence: a is lost in frame 3 (another prediction exists there), and
    // from frame 4 on two predictions cover it, its old id 11 shifted (IoU 0.6) and a new id
    // 12 exactly. TrackEval only favours the partner of the previous frame, so it takes 12 on
    // IoU: one switch. motmetrics favours the last partner from any earlier frame: 11, none.
    let shifted = |t: &Track, id: u32, keep: &dyn Fn(u32) -> bool| Track {
        id: TrackId(id),
        category: t.category,
        boxes: t
            .boxes
            .iter()
            .filter(|x| keep(x.frame))
            .map(|x| {
                let s = if x.frame >= 4 { 5.0 } else { 0.0 };
                tb(
                    x.frame,
                    [x.bbox[0] + s, x.bbox[1], x.bbox[2] + s, x.bbox[3]],
                )
            })
            .collect(),
    };
    out.push(Sequence {
        mm_clear: MmClear::Switches(1, 0),
        ..seq(
            "last_partner_after_a_gap",
            vec![a.clone()],
            vec![
                shifted(&a, 11, &|f| f != 3),
                copy(&a, 12, |f| f >= 4),
                track(
                    20,
                    Category::Pedestrian,
                    vec![tb(3, rect(250.0, 120.0, 20.0, 40.0))],
                ),
            ],
        )
    });
    out
}

/// Simulated clips (crowded), with the simulator's noisy detections.
fn simulated() -> Vec<causeway_sim::clip::ClipOutput> {
    let mut cfg = causeway_sim::SimConfig::default();
    cfg.traffic.density = 2.0;
    let scenarios = [
        Scenario::Congestion,
        Scenario::CrossingPedestrian,
        Scenario::MultiCause,
        Scenario::Go,
    ];
    scenarios
        .iter()
        .enumerate()
        .map(|(i, &s)| {
            generate_clip(
                &cfg,
                41,
                i,
                s,
                ClipOptions {
                    detections: true,
                    preview: false,
                },
            )
            .expect("the simulator generates the clip")
        })
        .collect()
}

/// A deliberately naive tracker: links each frame's detections to the tracks of the previous
/// frame greedily by IoU (same category, IoU ≥ 0.3), starts a track for every leftover one.
fn greedy_tracks(detections: &causeway_core::Detections) -> Vec<Track> {
    let mut tracks: Vec<Track> = Vec::new();
    for fd in &detections.frames {
        let mut pairs = Vec::new();
        for (t, tr) in tracks.iter().enumerate() {
            let Some(last) = tr.boxes.last() else {
                continue;
            };
            if last.frame + 1 != fd.frame {
                continue;
            }
            for (d, det) in fd.detections.iter().enumerate() {
                let iou = causeway_core::metrics::iou(last.bbox, det.bbox);
                if det.category == tr.category && iou >= 0.3 {
                    pairs.push((iou, t, d));
                }
            }
        }
        pairs.sort_by(|x, y| y.0.total_cmp(&x.0).then((x.1, x.2).cmp(&(y.1, y.2))));
        let mut used_t = vec![false; tracks.len()];
        let mut used_d = vec![false; fd.detections.len()];
        for (_, t, d) in pairs {
            if !used_t[t] && !used_d[d] {
                used_t[t] = true;
                used_d[d] = true;
                tracks[t].boxes.push(tb(fd.frame, fd.detections[d].bbox));
            }
        }
        for (d, det) in fd.detections.iter().enumerate() {
            if !used_d[d] {
                let id = 1000 + tracks.len() as u32;
                tracks.push(track(id, det.category, vec![tb(fd.frame, det.bbox)]));
            }
        }
    }
    tracks
}

/// Ground truth made into a tracker's output: boxes jittered (±6 % of their size), 10 %
/// dropped, some tracks split under a new id, some pairs swapping their tails, and a few
/// short false tracks. Deterministic in `seed`.
fn perturbed(gt: &[Track], seed: u64) -> Vec<Track> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut next_id = 500u32;
    let mut out: Vec<Track> = Vec::new();
    for t in gt {
        let mut boxes: Vec<TrackBox> = Vec::new();
        for b in &t.boxes {
            if rng.random::<f64>() < 0.1 {
                continue;
            }
            let (w, h) = (b.bbox[2] - b.bbox[0], b.bbox[3] - b.bbox[1]);
            let mut j = |s: f32| (rng.random::<f32>() - 0.5) * 0.12 * s;
            let bbox = [
                b.bbox[0] + j(w),
                b.bbox[1] + j(h),
                b.bbox[2] + j(w),
                b.bbox[3] + j(h),
            ];
            boxes.push(tb(b.frame, bbox));
        }
        if boxes.len() > 4 && rng.random::<f64>() < 0.3 {
            let cut = rng.random_range(1..boxes.len());
            let tail = boxes.split_off(cut);
            out.push(track(next_id, t.category, tail));
            next_id += 1;
        }
        out.push(track(next_id, t.category, boxes));
        next_id += 1;
    }
    // Swap tails between neighbours of the same category after a frame both have.
    for i in (1..out.len()).step_by(2) {
        if out[i].category != out[i - 1].category || rng.random::<f64>() < 0.5 {
            continue;
        }
        let common: Vec<u32> = out[i]
            .boxes
            .iter()
            .map(|b| b.frame)
            .filter(|f| out[i - 1].box_at(*f).is_some())
            .collect();
        if let Some(&frame) = common.get(common.len() / 2) {
            let (head_a, tail_a): (Vec<TrackBox>, Vec<TrackBox>) =
                out[i - 1].boxes.iter().partition(|b| b.frame < frame);
            let (head_b, tail_b): (Vec<TrackBox>, Vec<TrackBox>) =
                out[i].boxes.iter().partition(|b| b.frame < frame);
            out[i - 1].boxes = head_a.into_iter().chain(tail_b).collect();
            out[i].boxes = head_b.into_iter().chain(tail_a).collect();
        }
    }
    for k in 0..3 {
        let start = rng.random_range(0..25u32);
        let (x, y) = (
            rng.random_range(0.0..280.0f32),
            rng.random_range(60.0..150.0f32),
        );
        let boxes = (start..start + rng.random_range(2..6u32))
            .map(|f| tb(f, [x, y, x + 25.0, y + 20.0]))
            .collect();
        let category = [Category::Vehicle, Category::Pedestrian, Category::Cyclist][k];
        out.push(track(next_id, category, boxes));
        next_id += 1;
    }
    out
}

fn real() -> Vec<Sequence> {
    let mut out = Vec::new();
    for (i, clip) in simulated().into_iter().enumerate() {
        let gt = clip.clip.tracks.clone();
        let detections = clip.detections.as_ref().expect("detections were asked for");
        out.push(Sequence {
            name: format!("sim{i}_greedy"),
            gt: gt.clone(),
            pred: greedy_tracks(detections),
            mm_clear: MmClear::Unchecked,
        });
        out.push(Sequence {
            name: format!("sim{i}_perturbed"),
            pred: perturbed(&gt, 7 + i as u64),
            gt,
            mm_clear: MmClear::Unchecked,
        });
    }
    out
}

fn categories(seq: &Sequence) -> Vec<Category> {
    let set: std::collections::BTreeSet<Category> =
        seq.gt.iter().chain(&seq.pred).map(|t| t.category).collect();
    set.into_iter().collect()
}

/// The MOTChallenge lines of one category's tracks: frames 1-based, ids + 1, `x, y, w, h`
/// in float64 as `tracking_metrics` reconstructs them. Ground truth: `1,class,visibility`,
/// class 8 (distractor) for an ignored box; predictions: `1,-1,-1,-1`.
fn mot_lines(tracks: &[Track], category: Category, gt: Option<&TrackingOptions>) -> String {
    let mut rows: Vec<(u32, u32, String)> = Vec::new();
    for t in tracks.iter().filter(|t| t.category == category) {
        for b in &t.boxes {
            let (x, y) = (f64::from(b.bbox[0]), f64::from(b.bbox[1]));
            let (w, h) = (f64::from(b.bbox[2]) - x, f64::from(b.bbox[3]) - y);
            let tail = match gt {
                Some(o) => {
                    let class = if o.ignores(b) { 8 } else { 1 };
                    format!("1,{class},{}", b.visibility)
                }
                None => "1,-1,-1,-1".to_string(),
            };
            rows.push((
                b.frame,
                t.id.0,
                format!("{},{},{x},{y},{w},{h},{tail}\n", b.frame + 1, t.id.0 + 1),
            ));
        }
    }
    rows.sort_by_key(|r| (r.0, r.1));
    rows.into_iter().map(|r| r.2).collect()
}

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the server crate sits in the workspace root")
        .to_path_buf()
}

/// Runs the reference script on the given (gt, pred) file pairs.
fn reference(pairs: &[(PathBuf, PathBuf)]) -> Value {
    let root = repo_root();
    let python = root.join("models/.venv/bin/python");
    let script = root.join("models/scripts/tracking_metrics_reference.py");
    assert!(
        python.exists(),
        "{} is missing: run scripts/setup train (installs trackeval and motmetrics from \
         models/requirements.txt)",
        python.display()
    );
    let mut cmd = Command::new(&python);
    cmd.arg(&script);
    for (g, p) in pairs {
        cmd.arg(g).arg(p);
    }
    let out = cmd.output().expect("the venv's python runs");
    assert!(
        out.status.success(),
        "{} failed ({}); if trackeval or motmetrics is missing, run scripts/setup train:\n{}",
        script.display(),
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("the reference prints JSON")
}

/// Largest absolute difference seen per metric, for the report.
#[derive(Default)]
struct Diffs {
    max: BTreeMap<String, f64>,
    failures: Vec<String>,
}

impl Diffs {
    fn float(&mut self, what: &str, key: &str, ours: Option<f64>, theirs: &Value, none_is: f64) {
        let Some(theirs) = theirs.as_f64() else {
            self.failures
                .push(format!("{what} {key}: reference has no number ({theirs})"));
            return;
        };
        // Where we say "nothing to count", TrackEval reports its max(1, ·) convention.
        let ours_value = ours.unwrap_or(none_is);
        let d = (ours_value - theirs).abs();
        let m = self.max.entry(key.to_string()).or_insert(0.0);
        *m = m.max(d);
        if d > TOLERANCE || d.is_nan() {
            self.failures
                .push(format!("{what} {key}: ours {ours:?}, reference {theirs}"));
        }
    }

    fn int(&mut self, what: &str, key: &str, ours: u64, theirs: &Value) {
        let theirs = theirs.as_f64();
        let d = theirs.map_or(f64::INFINITY, |t| (ours as f64 - t).abs());
        let m = self.max.entry(key.to_string()).or_insert(0.0);
        *m = m.max(d);
        if d != 0.0 {
            self.failures
                .push(format!("{what} {key}: ours {ours}, reference {theirs:?}"));
        }
    }

    fn report(&self, title: &str) {
        let mut s = format!("{title}: max |ours − reference| per metric\n");
        for (k, v) in &self.max {
            let _ = writeln!(s, "  {k:<22} {v:.3e}");
        }
        println!("{s}");
        assert!(
            self.failures.is_empty(),
            "{} disagreement(s):\n{}",
            self.failures.len(),
            self.failures.join("\n")
        );
    }
}

fn compare_trackeval(
    d: &mut Diffs,
    what: &str,
    ours: &TrackingSummary,
    class: &ClassTally,
    te: &Value,
) {
    // TrackEval returns early for a sequence without ground truth, leaving MOTA and MODA 0
    // (its combination of sequences would give −FP); ours are None there.
    let no_gt_mota = 0.0;
    d.float(what, "te.HOTA", ours.hota, &te["HOTA"], 0.0);
    d.float(what, "te.DetA", ours.deta, &te["DetA"], 0.0);
    d.float(what, "te.AssA", ours.assa, &te["AssA"], 0.0);
    d.float(what, "te.LocA", ours.loca, &te["LocA"], 1.0);
    d.float(what, "te.DetRe", ours.detre, &te["DetRe"], 0.0);
    d.float(what, "te.DetPr", ours.detpr, &te["DetPr"], 0.0);
    d.float(what, "te.AssRe", ours.assre, &te["AssRe"], 0.0);
    d.float(what, "te.AssPr", ours.asspr, &te["AssPr"], 0.0);
    d.float(what, "te.MOTA", ours.mota, &te["MOTA"], no_gt_mota);
    d.float(what, "te.MODA", ours.moda, &te["MODA"], no_gt_mota);
    d.float(what, "te.MOTP", ours.motp, &te["MOTP"], 0.0);
    d.float(what, "te.IDF1", ours.idf1, &te["IDF1"], 0.0);
    d.float(what, "te.IDP", ours.idp, &te["IDP"], 0.0);
    d.float(what, "te.IDR", ours.idr, &te["IDR"], 0.0);
    for (key, v) in [
        ("CLR_TP", ours.tp),
        ("CLR_FN", ours.fn_),
        ("CLR_FP", ours.fp),
        ("IDSW", ours.id_switches),
        ("MT", ours.mt),
        ("PT", ours.pt),
        ("ML", ours.ml),
        ("Frag", ours.frag),
        ("IDTP", ours.idtp),
        ("IDFN", ours.idfn),
        ("IDFP", ours.idfp),
    ] {
        d.int(what, &format!("te.{key}"), v, &te[key]);
    }
    for (key, ours) in [
        ("HOTA_TP", &class.hota.tp),
        ("HOTA_FN", &class.hota.fn_),
        ("HOTA_FP", &class.hota.fp),
    ] {
        for (a, &v) in ours.iter().enumerate() {
            let alpha = hota_alphas()[a];
            d.int(
                &format!("{what} α={alpha:.2}"),
                &format!("te.{key}[α]"),
                v,
                &te[format!("{key}_per_alpha")][a],
            );
        }
    }
}

/// motmetrics: identity metrics always; CLEAR only where its matching is TrackEval's.
fn compare_motmetrics(
    d: &mut Diffs,
    what: &str,
    ours: &TrackingSummary,
    mm: &Value,
    clear: MmClear,
) {
    d.float(what, "mm.idf1", ours.idf1, &mm["idf1"], 0.0);
    d.int(what, "mm.idtp", ours.idtp, &mm["idtp"]);
    d.int(what, "mm.idfn", ours.idfn, &mm["idfn"]);
    d.int(what, "mm.idfp", ours.idfp, &mm["idfp"]);
    d.int(what, "mm.num_objects", ours.gt_dets, &mm["num_objects"]);
    if let Some(idr) = ours.idr {
        d.float(what, "mm.idr", Some(idr), &mm["idr"], 0.0);
    }
    if let Some(idp) = ours.idp {
        d.float(what, "mm.idp", Some(idp), &mm["idp"], 0.0);
    }
    let mm_clear = [
        ("num_detections", ours.tp),
        ("num_misses", ours.fn_),
        ("num_false_positives", ours.fp),
        ("num_switches", ours.id_switches),
    ];
    if let MmClear::Switches(ours_idsw, theirs_idsw) = clear {
        assert_eq!(ours.id_switches, ours_idsw, "{what}: our switches");
        d.int(
            what,
            "mm.num_switches(known)",
            theirs_idsw,
            &mm["num_switches"],
        );
        for (key, v) in &mm_clear[..3] {
            d.int(what, &format!("mm.{key}"), *v, &mm[*key]);
        }
    } else if clear == MmClear::Same {
        d.float(what, "mm.mota", ours.mota, &mm["mota"], 0.0);
        if let (Some(motp), true) = (ours.motp, mm["motp"].is_number()) {
            // motmetrics' MOTP is the mean distance 1 − IoU.
            d.float(what, "mm.motp(1-x)", Some(1.0 - motp), &mm["motp"], 0.0);
        }
        for (key, v) in mm_clear {
            d.int(what, &format!("mm.{key}"), v, &mm[key]);
        }
    } else {
        let theirs: Vec<String> = mm_clear
            .iter()
            .map(|(k, v)| format!("{k} {v}/{}", mm[*k]))
            .collect();
        let differs = mm_clear
            .iter()
            .any(|(k, v)| mm[*k].as_f64() != Some(*v as f64));
        if differs {
            println!(
                "  {what}: CLEAR (ours/motmetrics) {}; MOTA {:?}/{}",
                theirs.join(", "),
                ours.mota,
                mm["mota"]
            );
        }
    }
}

/// Writes every (sequence, category) of `seqs` as MOT files, runs the reference, compares.
fn check(seqs: &[Sequence], options: &TrackingOptions, title: &str, with_motmetrics: bool) {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let mut pairs = Vec::new();
    let mut ours: Vec<(String, MmClear, TrackingSummary, ClassTally)> = Vec::new();
    let mut all = TrackingTally::default();
    for seq in seqs {
        let tally = evaluate_clip_with(&seq.gt, &seq.pred, options);
        all.merge(&tally);
        let cats = categories(seq);
        assert_eq!(
            tally.classes.len(),
            cats.len(),
            "{}: one class per category",
            seq.name
        );
        for (class, category) in tally.classes.iter().zip(cats) {
            assert_eq!(class.category, Some(category));
            let name = format!("{}_{category:?}", seq.name);
            let gt_path = dir.path().join(format!("{name}.gt.txt"));
            let pred_path = dir.path().join(format!("{name}.pred.txt"));
            std::fs::write(&gt_path, mot_lines(&seq.gt, category, Some(options))).expect("write");
            std::fs::write(&pred_path, mot_lines(&seq.pred, category, None)).expect("write");
            pairs.push((gt_path, pred_path));
            ours.push((name, seq.mm_clear, class.summary(), class.clone()));
        }
    }
    let reference = reference(&pairs);
    let sequences = reference["sequences"].as_array().expect("sequences");
    assert_eq!(sequences.len(), ours.len());
    let mut d = Diffs::default();
    for ((name, mm_clear, summary, class), r) in ours.iter().zip(sequences) {
        compare_trackeval(&mut d, name, summary, class, &r["trackeval"]);
        if with_motmetrics {
            assert!(r["motmetrics"].is_object(), "{name}: motmetrics result");
            compare_motmetrics(&mut d, name, summary, &r["motmetrics"], *mm_clear);
        }
    }
    let summary = all.summary();
    let mut combined = ClassTally::default();
    for c in &all.classes {
        // The per-α counts of the combination: sums over classes (as TrackEval's).
        for a in 0..hota_alphas().len() {
            combined.hota.tp[a] += c.hota.tp[a];
            combined.hota.fn_[a] += c.hota.fn_[a];
            combined.hota.fp[a] += c.hota.fp[a];
        }
    }
    compare_trackeval(
        &mut d,
        "COMBINED",
        &summary,
        &combined,
        &reference["combined"]["trackeval"],
    );
    if with_motmetrics {
        // The combination of sequences whose CLEAR agree agrees; otherwise print only.
        let same = seqs.iter().all(|s| s.mm_clear == MmClear::Same);
        compare_motmetrics(
            &mut d,
            "COMBINED",
            &summary,
            &reference["combined"]["motmetrics"],
            if same {
                MmClear::Same
            } else {
                MmClear::Unchecked
            },
        );
    }
    println!(
        "{title}: {} sequences, {} gt boxes, {} predicted; HOTA {:?} MOTA {:?} IDF1 {:?}",
        ours.len(),
        summary.gt_dets,
        summary.pred_dets,
        summary.hota,
        summary.mota,
        summary.idf1
    );
    d.report(title);
}

#[test]
fn hand_made_sequences_match_trackeval_and_motmetrics() {
    check(&hand_made(), &TrackingOptions::default(), "hand-made", true);
}

#[test]
fn simulated_clips_match_trackeval_and_motmetrics() {
    check(&real(), &TrackingOptions::default(), "simulated", true);
}

#[test]
fn ignored_small_and_occluded_boxes_match_trackeval_distractors() {
    let options = TrackingOptions {
        min_gt_height: Some(12.0),
        min_gt_visibility: Some(0.4),
        ..TrackingOptions::default()
    };
    let seqs = real();
    let ignored: usize = seqs
        .iter()
        .flat_map(|s| &s.gt)
        .flat_map(|t| &t.boxes)
        .filter(|b| options.ignores(b))
        .count();
    assert!(ignored > 10, "the options ignore some boxes ({ignored})");
    check(&seqs, &options, "ignoring small/occluded gt", false);
}
