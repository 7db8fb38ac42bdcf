//! From a detector's raw output to [`Detection`]s: decoding the two layouts, the class → category
//! mapping, NMS, the rider merge and the letterbox inverse. All pure functions on slices, so each
//! step is unit-tested without ONNX Runtime, and [`super::Detector::detect`] only runs the graph
//! and calls [`decode_ultralytics`] / [`decode_end_to_end`] then [`postprocess`].
//!
//! Order, and why:
//! 1. decode: one class per box, the argmax over *all* the graph's classes (as Ultralytics'
//!    `non_max_suppression` with `multi_label=False`), kept when its score is strictly above
//!    the threshold. An anchor whose best class is `dog` is a dog, and is dropped below; it is
//!    not re-read as the `car` it scored lower.
//! 2. drop classes that map to no category (COCO's 76 others).
//! 3. NMS per **category**, not per graph class: a COCO detector often calls one vehicle `car`
//!    from one anchor and `truck` from the next; both are `vehicle` to the tracker, and two
//!    vehicle tracks on one car is the error that matters. Boxes of different categories never
//!    suppress each other (a rider and their bicycle overlap by design).
//! 4. the rider merge: a rider-class box (`person`) whose lower part overlaps a mount-class box
//!    (`bicycle`) becomes, with it, one box — their union, the mount's category (`cyclist`), the
//!    higher of the two scores. Matching is greedy by overlap, one rider per mount.
//! 5. map to source pixels, clamp inside the image, drop boxes left empty (e.g. wholly in the
//!    padding), sort by score, keep `max_detections`.

use causeway_core::{Category, Detection};

use super::letterbox::Letterbox;

/// A box as the graph proposed it: input pixels `[x1, y1, x2, y2]`, the graph's class index.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    pub bbox: [f32; 4],
    pub score: f32,
    pub class: usize,
}

/// Decodes an Ultralytics `[1, 4+C, N]` output (row-major: all N `cx`, then all `cy`, `w`, `h`,
/// then each class's N scores). Reads the score rows contiguously, keeping a running best per
/// anchor, then the box rows only for the anchors that passed.
pub fn decode_ultralytics(
    output: &[f32],
    classes: usize,
    score_threshold: f32,
) -> Result<Vec<Candidate>, String> {
    let rows = 4 + classes;
    if classes == 0 || !output.len().is_multiple_of(rows) {
        return Err(format!(
            "output has {} values, not a multiple of 4+C = {rows}",
            output.len()
        ));
    }
    let n = output.len() / rows;
    // NaN scores never win (`>` is false), so a NaN class row cannot hide the others.
    let mut best = vec![f32::NEG_INFINITY; n];
    let mut class = vec![0usize; n];
    for c in 0..classes {
        let row = &output[(4 + c) * n..(5 + c) * n];
        for ((b, k), &s) in best.iter_mut().zip(class.iter_mut()).zip(row) {
            if s > *b {
                *b = s;
                *k = c;
            }
        }
    }
    let mut out = Vec::new();
    for (j, (&score, &class)) in best.iter().zip(&class).enumerate() {
        if score.is_nan() || score <= score_threshold {
            continue;
        }
        let (cx, cy, w, h) = (
            output[j],
            output[n + j],
            output[2 * n + j],
            output[3 * n + j],
        );
        let bbox = [cx - w / 2.0, cy - h / 2.0, cx + w / 2.0, cy + h / 2.0];
        if is_proper(&bbox) {
            out.push(Candidate { bbox, score, class });
        }
    }
    Ok(out)
}

/// Decodes an end-to-end `[1, N, 6]` output: rows `x1, y1, x2, y2, score, class`. A row that
/// passes the threshold must name one of the `classes` classes (an integer-valued index).
pub fn decode_end_to_end(
    output: &[f32],
    classes: usize,
    score_threshold: f32,
) -> Result<Vec<Candidate>, String> {
    if !output.len().is_multiple_of(6) {
        return Err(format!(
            "output has {} values, not a multiple of 6",
            output.len()
        ));
    }
    let mut out = Vec::new();
    for row in output.chunks_exact(6) {
        let score = row[4];
        if score.is_nan() || score <= score_threshold {
            continue;
        }
        let c = row[5];
        let index = c.round();
        if !c.is_finite() || (c - index).abs() > 1e-3 || index < 0.0 || index as usize >= classes {
            return Err(format!(
                "a box has class {c}, but the detector has {classes} class names (0..{})",
                classes.saturating_sub(1)
            ));
        }
        let bbox = [row[0], row[1], row[2], row[3]];
        if is_proper(&bbox) {
            out.push(Candidate {
                bbox,
                score,
                class: index as usize,
            });
        }
    }
    Ok(out)
}

fn is_proper(b: &[f32; 4]) -> bool {
    b.iter().all(|v| v.is_finite()) && b[2] > b[0] && b[3] > b[1]
}

/// What each of the graph's classes becomes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ClassMap {
    /// Per class: its category, `None` to drop it.
    pub categories: Vec<Option<Category>>,
    /// Per class: a rider (merged into the mount under it).
    pub riders: Vec<bool>,
    /// Per class: a mount (absorbs its rider).
    pub mounts: Vec<bool>,
}

/// The post-processing settings (from [`super::DetectorConfig`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Postprocess {
    pub iou_threshold: f32,
    /// Run NMS (off only for an end-to-end graph when configured so).
    pub nms: bool,
    pub max_candidates: usize,
    pub max_detections: usize,
    pub rider_lower_fraction: f32,
    pub rider_min_overlap: f32,
}

/// A candidate with its category.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scored {
    pub bbox: [f32; 4],
    pub score: f32,
    pub class: usize,
    pub category: Category,
}

/// Steps 2–5 of the module docs.
pub fn postprocess(
    candidates: Vec<Candidate>,
    classes: &ClassMap,
    params: &Postprocess,
    letterbox: &Letterbox,
) -> Vec<Detection> {
    let mut scored: Vec<Scored> = candidates
        .into_iter()
        .filter_map(|c| {
            let category = classes.categories.get(c.class).copied().flatten()?;
            Some(Scored {
                bbox: c.bbox,
                score: c.score,
                class: c.class,
                category,
            })
        })
        .collect();
    sort_by_score(&mut scored);
    scored.truncate(params.max_candidates);
    if params.nms {
        scored = nms(&scored, params.iou_threshold);
    }
    let merged = merge_riders(
        scored,
        classes,
        params.rider_lower_fraction,
        params.rider_min_overlap,
    );
    let mut out: Vec<Detection> = merged
        .into_iter()
        .filter_map(|s| {
            let bbox = letterbox.to_source(s.bbox);
            (bbox[2] > bbox[0] && bbox[3] > bbox[1]).then_some(Detection {
                bbox,
                category: s.category,
                score: s.score,
            })
        })
        .collect();
    out.sort_by(|a, b| b.score.total_cmp(&a.score));
    out.truncate(params.max_detections);
    out
}

/// Highest score first; ties keep their order (decode order), so results are deterministic.
fn sort_by_score(boxes: &mut [Scored]) {
    boxes.sort_by(|a, b| b.score.total_cmp(&a.score));
}

pub fn area(b: &[f32; 4]) -> f32 {
    (b[2] - b[0]).max(0.0) * (b[3] - b[1]).max(0.0)
}

pub fn intersection(a: &[f32; 4], b: &[f32; 4]) -> f32 {
    let w = a[2].min(b[2]) - a[0].max(b[0]);
    let h = a[3].min(b[3]) - a[1].max(b[1]);
    w.max(0.0) * h.max(0.0)
}

pub fn iou(a: &[f32; 4], b: &[f32; 4]) -> f32 {
    let inter = intersection(a, b);
    let union = area(a) + area(b) - inter;
    if union > 0.0 { inter / union } else { 0.0 }
}

/// Greedy NMS within each category on boxes sorted by score (highest first): a box is dropped
/// when its IoU with a kept box of its category is above `iou_threshold` (torchvision's rule).
pub fn nms(sorted: &[Scored], iou_threshold: f32) -> Vec<Scored> {
    let mut kept: Vec<Scored> = Vec::with_capacity(sorted.len().min(256));
    for candidate in sorted {
        let suppressed = kept.iter().any(|k| {
            k.category == candidate.category && iou(&k.bbox, &candidate.bbox) > iou_threshold
        });
        if !suppressed {
            kept.push(*candidate);
        }
    }
    kept
}

/// The share of a rider's lower part (its bottom `lower_fraction` of height) that a mount covers.
pub fn rider_overlap(rider: &[f32; 4], mount: &[f32; 4], lower_fraction: f32) -> f32 {
    let h = rider[3] - rider[1];
    let lower = [rider[0], rider[3] - h * lower_fraction, rider[2], rider[3]];
    let a = area(&lower);
    if a > 0.0 {
        intersection(&lower, mount) / a
    } else {
        0.0
    }
}

/// Step 4 of the module docs. Boxes that are neither matched rider nor mount pass unchanged.
pub fn merge_riders(
    boxes: Vec<Scored>,
    classes: &ClassMap,
    lower_fraction: f32,
    min_overlap: f32,
) -> Vec<Scored> {
    let is = |flags: &[bool], b: &Scored| flags.get(b.class).copied().unwrap_or(false);
    let mut pairs: Vec<(f32, usize, usize)> = Vec::new();
    for (r, rider) in boxes.iter().enumerate() {
        if !is(&classes.riders, rider) {
            continue;
        }
        for (m, mount) in boxes.iter().enumerate() {
            if m == r || !is(&classes.mounts, mount) {
                continue;
            }
            let overlap = rider_overlap(&rider.bbox, &mount.bbox, lower_fraction);
            if overlap > 0.0 && overlap >= min_overlap {
                pairs.push((overlap, r, m));
            }
        }
    }
    if pairs.is_empty() {
        return boxes;
    }
    // Largest overlap first; ties by index, for determinism.
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut used = vec![false; boxes.len()];
    let mut out = boxes.clone();
    let mut consumed = vec![false; boxes.len()];
    for (_, r, m) in pairs {
        if used[r] || used[m] {
            continue;
        }
        used[r] = true;
        used[m] = true;
        consumed[r] = true;
        let (rb, mb) = (&boxes[r], &boxes[m]);
        out[m] = Scored {
            bbox: [
                rb.bbox[0].min(mb.bbox[0]),
                rb.bbox[1].min(mb.bbox[1]),
                rb.bbox[2].max(mb.bbox[2]),
                rb.bbox[3].max(mb.bbox[3]),
            ],
            score: rb.score.max(mb.score),
            class: mb.class,
            category: mb.category,
        };
    }
    out.into_iter()
        .zip(consumed)
        .filter_map(|(b, gone)| (!gone).then_some(b))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// COCO's first four classes and a dog: person, bicycle, car, motorcycle, dog.
    fn coco_like() -> ClassMap {
        ClassMap {
            categories: vec![
                Some(Category::Pedestrian),
                Some(Category::Cyclist),
                Some(Category::Vehicle),
                Some(Category::Vehicle),
                None,
            ],
            riders: vec![true, false, false, false, false],
            mounts: vec![false, true, false, false, false],
        }
    }

    fn params() -> Postprocess {
        Postprocess {
            iou_threshold: 0.7,
            nms: true,
            max_candidates: 3000,
            max_detections: 100,
            rider_lower_fraction: 0.5,
            rider_min_overlap: 0.3,
        }
    }

    /// Builds a `[4+C, N]` output from (cx, cy, w, h, scores) anchors.
    fn ultralytics(anchors: &[([f32; 4], Vec<f32>)]) -> Vec<f32> {
        let n = anchors.len();
        let c = anchors[0].1.len();
        let mut out = vec![0.0; (4 + c) * n];
        for (j, (b, s)) in anchors.iter().enumerate() {
            for k in 0..4 {
                out[k * n + j] = b[k];
            }
            for (k, v) in s.iter().enumerate() {
                out[(4 + k) * n + j] = *v;
            }
        }
        out
    }

    fn cand(bbox: [f32; 4], score: f32, class: usize) -> Candidate {
        Candidate { bbox, score, class }
    }

    fn identity() -> Letterbox {
        Letterbox::new((320, 192), (320, 192))
    }

    #[test]
    fn ultralytics_decode_takes_the_argmax_over_all_classes() {
        let out = ultralytics(&[
            ([50.0, 60.0, 20.0, 10.0], vec![0.1, 0.2, 0.9, 0.0, 0.0]),
            // A dog with a fair car score stays a dog.
            ([100.0, 100.0, 10.0, 10.0], vec![0.0, 0.0, 0.4, 0.0, 0.8]),
            // Below the threshold (strictly above is needed).
            ([10.0, 10.0, 4.0, 4.0], vec![0.25, 0.0, 0.0, 0.0, 0.0]),
            // Degenerate and non-finite boxes never come out.
            ([10.0, 10.0, 0.0, 4.0], vec![0.9, 0.0, 0.0, 0.0, 0.0]),
            ([f32::NAN, 10.0, 2.0, 4.0], vec![0.9, 0.0, 0.0, 0.0, 0.0]),
            ([30.0, 30.0, 2.0, 2.0], vec![f32::NAN, 0.0, 0.0, 0.0, 0.3]),
        ]);
        let got = decode_ultralytics(&out, 5, 0.25).expect("decodes");
        assert_eq!(
            got,
            vec![
                cand([40.0, 55.0, 60.0, 65.0], 0.9, 2),
                cand([95.0, 95.0, 105.0, 105.0], 0.8, 4),
                cand([29.0, 29.0, 31.0, 31.0], 0.3, 4),
            ]
        );
        assert!(decode_ultralytics(&out[..out.len() - 1], 5, 0.25).is_err());
        assert!(
            decode_ultralytics(&[], 5, 0.25)
                .expect("empty is fine")
                .is_empty()
        );
    }

    #[test]
    fn end_to_end_decode_checks_class_indices() {
        let rows = [
            10.0, 20.0, 30.0, 40.0, 0.9, 2.0, // kept
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0, // padding row
            1.0, 2.0, 3.0, 4.0, 0.5, 1.0, // kept
        ];
        assert_eq!(
            decode_end_to_end(&rows, 3, 0.25).expect("decodes"),
            vec![
                cand([10.0, 20.0, 30.0, 40.0], 0.9, 2),
                cand([1.0, 2.0, 3.0, 4.0], 0.5, 1)
            ]
        );
        let bad = [1.0, 2.0, 3.0, 4.0, 0.5, 7.0];
        let err = decode_end_to_end(&bad, 3, 0.25).expect_err("class 7 of 3");
        assert!(
            err.contains("class 7") && err.contains("3 class names"),
            "{err}"
        );
        assert!(decode_end_to_end(&[1.0, 2.0, 3.0, 4.0, 0.5, 0.5], 3, 0.25).is_err());
        // A low-scoring row's class is never read.
        assert!(
            decode_end_to_end(&[1.0, 2.0, 3.0, 4.0, 0.1, 99.0], 3, 0.25)
                .expect("ignored")
                .is_empty()
        );
        assert!(decode_end_to_end(&rows[..7], 3, 0.25).is_err());
    }

    #[test]
    fn iou_basics() {
        let a = [0.0, 0.0, 10.0, 10.0];
        assert_eq!(iou(&a, &a), 1.0);
        assert_eq!(iou(&a, &[10.0, 0.0, 20.0, 10.0]), 0.0);
        assert!((iou(&a, &[5.0, 0.0, 15.0, 10.0]) - 1.0 / 3.0).abs() < 1e-6);
        assert_eq!(iou(&[0.0; 4], &[0.0; 4]), 0.0);
    }

    #[test]
    fn nms_is_per_category() {
        let map = coco_like();
        let lb = identity();
        let car = [10.0, 10.0, 60.0, 40.0];
        let shifted = [12.0, 10.0, 62.0, 40.0]; // IoU 0.92 with `car`
        let beside = [40.0, 10.0, 90.0, 40.0]; // IoU 0.25 with `car`
        let dets = postprocess(
            vec![
                cand(shifted, 0.6, 3), // motorcycle: a vehicle, suppressed by the car
                cand(car, 0.9, 2),
                cand(beside, 0.5, 2),
                cand(car, 0.4, 0), // a person on the same box: another category, kept
            ],
            &map,
            &params(),
            &lb,
        );
        let got: Vec<_> = dets.iter().map(|d| (d.bbox, d.category, d.score)).collect();
        assert_eq!(
            got,
            vec![
                (car, Category::Vehicle, 0.9),
                (beside, Category::Vehicle, 0.5),
                (car, Category::Pedestrian, 0.4),
            ]
        );
        // Without NMS (an end-to-end graph so configured) all four stay.
        let off = Postprocess {
            nms: false,
            ..params()
        };
        let all = postprocess(
            vec![cand(shifted, 0.6, 3), cand(car, 0.9, 2)],
            &map,
            &off,
            &lb,
        );
        assert_eq!(all.len(), 2);
    }

    #[test]
    fn riders_merge_into_their_bicycle() {
        let map = coco_like();
        let rider = [100.0, 40.0, 130.0, 100.0]; // lower half y 70..100
        let bike = [95.0, 75.0, 140.0, 110.0]; // covers 25/30 of the lower half's height
        let walker = [200.0, 40.0, 220.0, 100.0];
        let lone_bike = [250.0, 80.0, 290.0, 110.0];
        let dets = postprocess(
            vec![
                cand(rider, 0.8, 0),
                cand(bike, 0.6, 1),
                cand(walker, 0.7, 0),
                cand(lone_bike, 0.5, 1),
                cand([0.0, 0.0, 10.0, 10.0], 0.9, 4), // a dog: dropped
            ],
            &map,
            &params(),
            &identity(),
        );
        let got: Vec<_> = dets.iter().map(|d| (d.bbox, d.category, d.score)).collect();
        assert_eq!(
            got,
            vec![
                ([95.0, 40.0, 140.0, 110.0], Category::Cyclist, 0.8),
                (walker, Category::Pedestrian, 0.7),
                (lone_bike, Category::Cyclist, 0.5),
            ]
        );
    }

    #[test]
    fn a_person_beside_a_bicycle_or_above_it_is_not_a_rider() {
        let map = coco_like();
        let bike = [100.0, 75.0, 140.0, 110.0];
        // Standing next to it: the lower half does not touch the bike.
        let beside = [150.0, 40.0, 170.0, 110.0];
        // Only the head region overlaps (a person behind, higher in the image).
        let above = [100.0, 0.0, 140.0, 80.0]; // lower half y 40..80: 5/40 covered
        let out = merge_riders(
            vec![
                Scored {
                    bbox: beside,
                    score: 0.9,
                    class: 0,
                    category: Category::Pedestrian,
                },
                Scored {
                    bbox: above,
                    score: 0.8,
                    class: 0,
                    category: Category::Pedestrian,
                },
                Scored {
                    bbox: bike,
                    score: 0.7,
                    class: 1,
                    category: Category::Cyclist,
                },
            ],
            &map,
            0.5,
            0.3,
        );
        assert_eq!(out.len(), 3);
        assert!((rider_overlap(&above, &bike, 0.5) - 0.125).abs() < 1e-6);
    }

    #[test]
    fn each_bicycle_takes_one_rider_the_best_overlapping() {
        let map = coco_like();
        let bike = [100.0, 70.0, 140.0, 110.0];
        let on = [105.0, 30.0, 135.0, 100.0]; // lower half 65..100: 30/35 covered
        let behind = [110.0, 20.0, 130.0, 80.0]; // lower half 50..80: 10/30 covered
        let s = |bbox, score, class, category| Scored {
            bbox,
            score,
            class,
            category,
        };
        let out = merge_riders(
            vec![
                s(behind, 0.9, 0, Category::Pedestrian),
                s(on, 0.5, 0, Category::Pedestrian),
                s(bike, 0.6, 1, Category::Cyclist),
            ],
            &map,
            0.5,
            0.3,
        );
        assert_eq!(
            out,
            vec![
                s(behind, 0.9, 0, Category::Pedestrian),
                s([100.0, 30.0, 140.0, 110.0], 0.6, 1, Category::Cyclist),
            ]
        );
    }

    #[test]
    fn boxes_come_back_in_source_pixels_clamped_and_capped() {
        let map = coco_like();
        // 160×90 source into 320×192: ×2, 6 rows of padding on top.
        let lb = Letterbox::new((160, 90), (320, 192));
        let dets = postprocess(
            vec![
                cand([20.0, 26.0, 60.0, 46.0], 0.9, 2),
                cand([300.0, 170.0, 340.0, 200.0], 0.8, 2), // past the right and bottom edges
                cand([100.0, 0.0, 120.0, 6.0], 0.7, 2),     // wholly in the padding
            ],
            &map,
            &params(),
            &lb,
        );
        let boxes: Vec<_> = dets.iter().map(|d| d.bbox).collect();
        assert_eq!(
            boxes,
            vec![[10.0, 10.0, 30.0, 20.0], [150.0, 82.0, 160.0, 90.0]]
        );
        let one = postprocess(
            vec![
                cand([20.0, 26.0, 60.0, 46.0], 0.5, 2),
                cand([200.0, 26.0, 260.0, 46.0], 0.9, 2),
            ],
            &map,
            &Postprocess {
                max_detections: 1,
                ..params()
            },
            &lb,
        );
        assert_eq!(one.len(), 1);
        assert_eq!(one[0].score, 0.9);
    }
}
