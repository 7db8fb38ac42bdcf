"""Post-processing (what the Rust side does with `output0`) and COCO-style average precision.

Post-processing of one output [4 + C, N]: a candidate per (anchor, class) whose score is at
least `conf` (Ultralytics' multi-label NMS: one anchor may give a box for two classes), at most
`max_candidates` best kept, greedy NMS per class at IoU `iou`, at most `max_det` boxes by score.

AP: per class, detections of all images sorted by score; each (in that order, per image) matches
the unmatched ground truth of its class with the highest IoU >= the threshold, preferring
ground truth that is not ignored. Ground truth shorter than `min_height` frame pixels is
*ignored*: it is not counted in recall, and a detection matched to it is neither TP nor FP
(COCO's area-range rule, by height). Precision is interpolated at 101 recall points (COCO).
"""

from __future__ import annotations

import numpy as np

IOU_THRESHOLDS = np.round(np.arange(0.5, 0.96, 0.05), 2)


def iou_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a [M, 4], b [N, 4] x1 y1 x2 y2 -> [M, N]."""
    lt = np.maximum(a[:, None, :2], b[None, :, :2])
    rb = np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.clip(rb - lt, 0, None).prod(-1)
    area_a = (a[:, 2:] - a[:, :2]).prod(-1)
    area_b = (b[:, 2:] - b[:, :2]).prod(-1)
    return inter / np.maximum(area_a[:, None] + area_b[None, :] - inter, 1e-9)


def nms(boxes: np.ndarray, scores: np.ndarray, iou: float) -> np.ndarray:
    """Greedy NMS: visit boxes by descending score, keep one unless it overlaps a kept box by
    more than `iou`. Indices kept, by descending score."""
    order = np.argsort(-scores, kind="stable")
    overlaps = iou_matrix(boxes[order], boxes[order]) > iou
    suppressed = np.zeros(order.size, dtype=bool)
    keep = []
    for i in range(order.size):
        if suppressed[i]:
            continue
        keep.append(order[i])
        suppressed |= overlaps[i]
    return np.array(keep, dtype=np.int64)


def postprocess(output: np.ndarray, conf: float = 0.001, iou: float = 0.5, max_det: int = 100,
                max_candidates: int = 1000) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """output [4 + C, N] (cx cy w h, scores) -> boxes [K, 4] x1 y1 x2 y2 (input pixels),
    scores [K], labels [K]."""
    xywh, cls = output[:4].T, output[4:].T  # [N, 4], [N, C]
    anchor, label = np.nonzero(cls >= conf)
    score = cls[anchor, label]
    if score.size > max_candidates:
        top = np.argsort(-score, kind="stable")[:max_candidates]
        anchor, label, score = anchor[top], label[top], score[top]
    c = xywh[anchor]
    boxes = np.stack([c[:, 0] - c[:, 2] / 2, c[:, 1] - c[:, 3] / 2,
                      c[:, 0] + c[:, 2] / 2, c[:, 1] + c[:, 3] / 2], axis=1).astype(np.float32)
    keep_all = []
    for k in np.unique(label):
        idx = np.nonzero(label == k)[0]
        keep_all.append(idx[nms(boxes[idx], score[idx], iou)])
    if not keep_all:
        return boxes[:0], score[:0], label[:0]
    keep = np.concatenate(keep_all)
    keep = keep[np.argsort(-score[keep], kind="stable")][:max_det]
    return boxes[keep], score[keep], label[keep]


def _ap_101(tp: np.ndarray, scores: np.ndarray, n_gt: int) -> float:
    if n_gt == 0:
        return float("nan")
    if tp.size == 0:
        return 0.0
    order = np.argsort(-scores, kind="mergesort")
    tp = tp[order]
    ctp = np.cumsum(tp)
    cfp = np.cumsum(1 - tp)
    recall = ctp / n_gt
    precision = ctp / np.maximum(ctp + cfp, 1e-9)
    precision = np.maximum.accumulate(precision[::-1])[::-1]  # monotone envelope
    points = np.linspace(0, 1, 101)
    idx = np.searchsorted(recall, points, side="left")
    return float(np.mean([precision[i] if i < precision.size else 0.0 for i in idx]))


def evaluate_detections(dets: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
                        gts: list[tuple[np.ndarray, np.ndarray]], num_classes: int,
                        min_height: float = 12.0, max_height: float = float("inf"), operating_points: tuple[float, ...] = (0.25,)) -> dict:
    """dets: per image (boxes [K,4], scores [K], labels [K]); gts: per image (boxes [M,4],
    labels [M]); all boxes in the same pixel units as `min_height`. Returns per-class AP at each
    IoU threshold, counts, and precision / recall at IoU 0.5 of the detections scoring at least
    each of `operating_points`."""
    per_class = {}
    for c in range(num_classes):
        n_gt = 0
        tps = {t: [] for t in IOU_THRESHOLDS}
        kept_scores = {t: [] for t in IOU_THRESHOLDS}
        for (db, ds, dl), (gb, gl) in zip(dets, gts):
            d = dl == c
            db_c, ds_c = db[d], ds[d]
            order = np.argsort(-ds_c, kind="mergesort")
            db_c, ds_c = db_c[order], ds_c[order]
            g = gl == c
            gb_c = gb[g]
            gh = gb_c[:, 3] - gb_c[:, 1]
            ignore = (gh < min_height) | (gh >= max_height)
            # an unmatched detection outside the height range is not a false positive (COCO's range rule)
            dh = db_c[:, 3] - db_c[:, 1]
            out_of_range = (dh < min_height) | (dh >= max_height) if np.isfinite(max_height) else np.zeros(dh.shape, bool)
            n_gt += int((~ignore).sum())
            if db_c.shape[0] == 0:
                continue
            ious = iou_matrix(db_c, gb_c) if gb_c.shape[0] else np.zeros((db_c.shape[0], 0))
            for t in IOU_THRESHOLDS:
                matched = np.zeros(gb_c.shape[0], dtype=bool)
                for i in range(db_c.shape[0]):
                    best = -1
                    for pref in (False, True):  # non-ignored ground truth first
                        vals = np.where((ignore == pref) & ~matched, ious[i], -1.0)
                        if vals.size and vals.max() >= t:
                            best = int(vals.argmax())
                            break
                    if best >= 0:
                        matched[best] = True
                        if ignore[best]:
                            continue  # matched to an ignored box: not counted
                        tps[t].append(1)
                    else:
                        if out_of_range[i]:
                            continue
                        tps[t].append(0)
                    kept_scores[t].append(ds_c[i])
        aps = {float(t): _ap_101(np.array(tps[t], dtype=np.float64), np.array(kept_scores[t]), n_gt)
               for t in IOU_THRESHOLDS}
        tp50, sc50 = np.array(tps[0.5], dtype=np.float64), np.array(kept_scores[0.5])
        at = {}
        for conf in operating_points:
            sel = sc50 >= conf
            n_tp = float(tp50[sel].sum())
            at[conf] = {"precision": n_tp / max(int(sel.sum()), 1), "recall": n_tp / max(n_gt, 1)}
        per_class[c] = {"ap": aps, "ground_truth": n_gt, "at_conf": at}
    return per_class


def summarise(per_class: dict, names) -> dict:
    out = {}
    for c, r in per_class.items():
        aps = list(r["ap"].values())
        out[names[c]] = {"ap50": r["ap"][0.5], "ap75": r["ap"][0.75], "ap50_95": float(np.mean(aps)),
                         "ground_truth": r["ground_truth"],
                         **{f"at_conf_{k:g}": {m: round(x, 4) for m, x in v.items()} for k, v in r.get("at_conf", {}).items()}}
    valid = [v for v in out.values() if v["ground_truth"] > 0]
    out["mean"] = {"ap50": float(np.mean([v["ap50"] for v in valid])),
                   "ap50_95": float(np.mean([v["ap50_95"] for v in valid]))}
    return out
