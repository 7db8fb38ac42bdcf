"""Evaluation numbers, in PyTorch: go/stop accuracy, risk-object identification by
intervention (paper, Algorithm 2), and the causal contrast.

Samples (`is_risk_sample`, one rule with `core/src/metrics.rs`, written in docs/metrics.md): a
`stop` window whose last frame lies in its clip's labelled window, in a clip whose ground-truth
risk set is non-empty and has a member with a box in that last frame. Each object k of the
window is removed in turn (mask zeroed in every frame, dropped from the list); the prediction
is argmax_k P(go | k removed) (ties: the lower track id). Reported per scenario, never pooled
only (the paper's unit): top-1 (the predicted track is in the risk set), Acc@0.5, Acc@0.75 and
mAcc (IoU of the predicted and a ground-truth box in the last frame, as `causeway evaluate`),
and the random-selection expectation of top-1. A window without objects counts as wrong.

Flags (`flagged_object`, `flag_tally`): one rule with `causeway evaluate` (docs/metrics.md, "One
scoring rule for every method", issue 24): the model flags at most one object per window, its
top removal, when the factual P(go) ≤ 0.5 and that removal's P(go) > 0.5. F1, the false-alarm
rate and coverage are counted from it, so they equal Rust's by construction
(tests/test_metrics_parity.py checks it on stored results). `risk_accuracy` reports coverage;
F1 and false alarms need every window of every clip (not only the samples), so they are
counted from stored results by `flag_tally`.

The causal contrast (`risk_accuracy`) asks whether the model tells a cause from a bystander:
mean ΔP(go) for removing a risk object, a non-risk object, and a background hole of the
removal holes' own size/position distribution.

The pixel-attention baseline (Kim & Canny 2017) is scored as the paper re-implements it
(section V-D): its attention map filters the detections (`attended`), and only those are put to
the causality test — masked out of the RGB input, the model re-run — so the same argmax of
P(go | object removed) picks the cause among them.
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np
import torch
from tqdm import tqdm

from .batches import WindowSet, collate, normalise
from .dataset import STOP, Clip
from .intervention import box_pixels, erase_box, pool_decoy
from .model import DrivingModel, logits_of

IOU_THRESHOLDS = (0.50, 0.55, 0.60, 0.65, 0.70, 0.75, 0.80, 0.85, 0.90, 0.95)

# The paper's filter threshold for the pixel-attention baseline ("we set the threshold at
# 0.002"), applied to our map: softmax weights over the h x w cells of the stride-s map
# (60 cells at 160x96, so 0.002 is an eighth of a uniform map's 0.0167).
PIXEL_ATTENTION_THRESHOLD = 0.002


def _forward(model: DrivingModel, batch: dict, device) -> torch.Tensor:
    out = model(normalise(batch["frames"].to(device)), batch["masks"].to(device),
                batch["boxes"].to(device), batch["obj_valid"].to(device))
    return logits_of(out)


@torch.no_grad()
def go_stop_accuracy(model: DrivingModel, windows: WindowSet, device, batch_size: int = 32,
                     progress: bool = True) -> dict:
    model.eval()
    correct = defaultdict(int)
    total = defaultdict(int)
    items = range(len(windows))
    for start in tqdm(range(0, len(windows), batch_size), desc="go/stop", leave=False, disable=not progress):
        idx = list(items[start: start + batch_size])
        batch = collate([windows[i] for i in idx])
        pred = _forward(model, batch, device).argmax(1).cpu()
        for j, i in enumerate(idx):
            sc = windows.clips[windows.windows[i].clip].scenario
            ok = int(pred[j] == batch["label"][j])
            for key in (sc, "all"):
                correct[key] += ok
                total[key] += 1
    return {k: {"accuracy": correct[k] / total[k], "windows": total[k]} for k in sorted(total)}


def is_risk_sample(clip: Clip, end: int) -> bool:
    """The sample rule of `core/src/metrics.rs` (docs/metrics.md): the window ending at frame
    `end` is a ground-truth sample when that frame lies in the clip's labelled window and is
    `stop`, the clip's risk set is non-empty, and at least one risk track has a box in that
    frame (without one there is no box to compare a prediction with)."""
    lw = clip.labelled_window
    if not clip.risk_objects or lw is None or not lw[0] <= end <= lw[1] or clip.behaviours[end] != STOP:
        return False
    tracks = {t.id: t for t in label_tracks(clip)}
    return any(end in tracks[r].boxes for r in clip.risk_objects if r in tracks)


def label_tracks(clip: Clip):
    """The tracks `risk_objects` name: the ground truth's when a tracker made `tracks`."""
    return clip.ground_truth if clip.ground_truth is not None else clip.tracks


def risk_samples(windows: WindowSet) -> list[int]:
    """Indices of the windows that are risk-identification samples (`is_risk_sample`)."""
    return [i for i, w in enumerate(windows.windows) if is_risk_sample(windows.clips[w.clip], w.end)]


def iou(a, b) -> np.float32:
    """IoU of two x1,y1,x2,y2 boxes in float32, as `core/src/metrics.rs::iou` computes it."""
    a = np.asarray(a, dtype=np.float32)
    b = np.asarray(b, dtype=np.float32)
    area_a = (a[2] - a[0]) * (a[3] - a[1]) if a[2] - a[0] > 0 and a[3] - a[1] > 0 else np.float32(0)
    area_b = (b[2] - b[0]) * (b[3] - b[1]) if b[2] - b[0] > 0 and b[3] - b[1] > 0 else np.float32(0)
    if area_a == 0 or area_b == 0:
        return np.float32(0)
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    if not (w > 0 and h > 0):
        return np.float32(0)
    inter = np.float32(w * h)
    union = np.float32(area_a + area_b - inter)
    return np.float32(min(max(inter / union, 0.0), 1.0)) if union > 0 else np.float32(0)


def top_scored(scores: dict[int, float]) -> int | None:
    """The highest-scored track, ties to the lower id, NaN ignored (metrics.rs::top_scored)."""
    best = None
    for track in sorted(scores):
        p = scores[track]
        if math.isnan(p):
            continue
        if best is None or p > scores[best]:
            best = track
    return best


def acc_tally(clips: list[Clip], results: dict[tuple[str, int], dict[int, float]], t: int) -> dict:
    """Acc_θ per scenario from stored per-window results, exactly as `causeway evaluate` counts
    it (`core/src/metrics.rs`, `Tally::add_clip`, the Acc part): `results[(clip id, end frame)]`
    = {track: P(go | track removed)}. Returns per scenario (and "all", pooled only for
    convenience) samples, samples_with_result, correct per IoU threshold, acc_50, acc_75, macc."""
    tallies: dict[str, dict] = {}
    for clip in clips:
        tracks = {tr.id: tr for tr in clip.tracks}
        truth = {tr.id: tr for tr in label_tracks(clip)}
        for end in range(t - 1, len(clip.images)):
            if not is_risk_sample(clip, end):
                continue
            for key in (clip.scenario, "all"):
                tallies.setdefault(key, {"samples": 0, "samples_with_result": 0, "correct": [0] * 10})
            gt = [truth[r].boxes[end] for r in clip.risk_objects if r in truth and end in truth[r].boxes]
            found = results.get((clip.id, end))
            best = None
            if found is not None:
                pred = top_scored(found)
                if pred is not None and pred in tracks and end in tracks[pred].boxes:
                    best = max(iou(tracks[pred].boxes[end], g) for g in gt)
            for key in (clip.scenario, "all"):
                tl = tallies[key]
                tl["samples"] += 1
                tl["samples_with_result"] += found is not None
                if best is not None:
                    for j, theta in enumerate(IOU_THRESHOLDS):
                        tl["correct"][j] += int(best > theta)
    for tl in tallies.values():
        n = tl["samples"]
        tl["acc_50"] = tl["correct"][0] / n
        tl["acc_75"] = tl["correct"][5] / n
        tl["macc"] = sum(c / n for c in tl["correct"]) / len(IOU_THRESHOLDS)
    return dict(sorted(tallies.items()))


FLAG_THRESHOLD = 0.5  # FlagRule::Intervention's threshold in `causeway evaluate` (decision.rs)


def flagged_object(factual_p_go: float | None, scores: dict[int, float],
                   threshold: float = FLAG_THRESHOLD) -> int | None:
    """The one object the model flags in a window (docs/metrics.md, "One scoring rule for every
    method"; `decision::abstaining_risk_object`): its top removal (`top_scored`), when the
    factual P(go) says stop (≤ threshold; a missing one does not abstain) and that removal's
    P(go | k removed) says go (> threshold); else None. At most one object per window: other
    removals that also reach go are not flagged (before issue 24 every one of them was)."""
    if factual_p_go is not None and factual_p_go > threshold:
        return None
    best = top_scored(scores)
    return best if best is not None and scores[best] > threshold else None


def present_tracks(clip: Clip, end: int, t: int) -> list[int]:
    """Tracks with a box in at least one frame of the window ending at `end` (metrics.rs)."""
    return [tr.id for tr in clip.tracks if any(end - t + 1 <= f <= end for f in tr.boxes)]


TRACK_MATCH_IOU = np.float32(0.5)  # metrics.rs::TRACK_MATCH_IOU


def risk_tracks_at(clip: Clip, gt_boxes: list, frame: int) -> set[int]:
    """The model's tracks that stand for the risk objects at `frame` (metrics.rs
    `risk_tracks_at`): the risk ids when the tracks are the labelled ones, else per risk box the
    tracker track overlapping it most, if that IoU is at least 0.5 (ties to the lower id)."""
    if clip.tracks_are_labelled:
        return set(clip.risk_objects)
    boxes = [(tr.id, tr.boxes[frame]) for tr in clip.tracks if frame in tr.boxes]
    out = set()
    for g in gt_boxes:
        best = None
        for track, b in boxes:
            o = iou(b, g)
            if o >= TRACK_MATCH_IOU and (best is None or o > best[1] or (o == best[1] and track < best[0])):
                best = (track, o)
        if best is not None:
            out.add(best[0])
    return out


def flag_tally(clips: list[Clip], results: dict[tuple[str, int], dict[int, float]],
               factual: dict[tuple[str, int], float | None], t: int,
               threshold: float = FLAG_THRESHOLD, flags=None) -> dict:
    """F1, false-alarm rate and coverage per scenario (and "all", pooled for convenience) from
    stored per-window results, exactly as `causeway evaluate` counts them for the intervention
    model (`core/src/metrics.rs`, `Tally::add_clip` with `FlagRule::Intervention`): the flagged
    object of a window is `flagged_object` (one at most). `results[(clip id, end)]` =
    {track: P(go | track removed)}, `factual[(clip id, end)]` = the factual P(go).

    F1 over every (window, present track) pair of the clips with a risk set; positive = a risk
    track (`risk_tracks_at`) in a stop window (last frame labelled and `stop`). False alarm =
    flagged windows / windows with a present track, over clips without a risk object. Coverage
    = flagged samples / samples (`is_risk_sample`). A window without a result flags nothing.

    `flags(factual P(go), scores) -> set of flagged tracks` replaces the rule (a test counts the
    pre-issue-24 rule with it, to show the parity test tells the two apart)."""
    if flags is None:
        def flags(factual_p_go, scores):
            named = flagged_object(factual_p_go, scores, threshold)
            return set() if named is None else {named}
    tallies: dict[str, dict] = {}
    zero = {"samples": 0, "named": 0, "true_positives": 0, "false_positives": 0, "false_negatives": 0,
            "fa_windows": 0, "fa_flagged": 0}
    for clip in clips:
        risk = set(clip.risk_objects)
        truth = {tr.id: tr for tr in label_tracks(clip)}
        lw = clip.labelled_window
        for key in (clip.scenario, "all"):
            tallies.setdefault(key, dict(zero))
        for end in range(t - 1, len(clip.images)):
            found = results.get((clip.id, end))
            named = flags(factual.get((clip.id, end)), found) if found is not None else set()
            stop_window = lw is not None and lw[0] <= end <= lw[1] and clip.behaviours[end] == STOP
            present = present_tracks(clip, end, t)
            counts = dict(zero)
            if risk:
                gt = [truth[r].boxes[end] for r in clip.risk_objects if r in truth and end in truth[r].boxes]
                if stop_window and gt:  # is_risk_sample
                    counts["samples"] = 1
                    counts["named"] = int(bool(named))
                risk_here = risk_tracks_at(clip, gt, end)
                for track in present:
                    positive = stop_window and track in risk_here
                    flagged = track in named
                    if flagged and positive:
                        counts["true_positives"] += 1
                    elif flagged:
                        counts["false_positives"] += 1
                    elif positive:
                        counts["false_negatives"] += 1
            elif present:
                counts["fa_windows"] = 1
                counts["fa_flagged"] = int(any(track in named for track in present))
            for key in (clip.scenario, "all"):
                for name, v in counts.items():
                    tallies[key][name] += v
    for tl in tallies.values():
        tp, fp, fn = tl["true_positives"], tl["false_positives"], tl["false_negatives"]
        tl["f1"] = 2 * tp / (2 * tp + fp + fn) if 2 * tp + fp + fn else None
        tl["false_alarm"] = tl["fa_flagged"] / tl["fa_windows"] if tl["fa_windows"] else None
        tl["coverage"] = tl["named"] / tl["samples"] if tl["samples"] else None
    return dict(sorted(tallies.items()))


@torch.no_grad()
def intervene(model: DrivingModel, windows: WindowSet, i: int, device, removals: list[tuple[list[int], list[int]]],
              decoys: list[np.ndarray]) -> np.ndarray:
    """P(go) of window i under each intervention, in one batched call: first each
    (mask-removed, list-removed) pair of object-index lists — the mask zeroed over the boxes of
    the first list in every frame, the second list's objects dropped — then each background
    hole track [T, 4] (input pixels, nothing dropped)."""
    model.eval()
    # A PyTorch model removes on features from one encoder pass per window (cheaper than one per
    # removal); a shipped graph exported for the feature operator does it from the pixel mask
    # itself (model.py, Encoder._feature_removal: the same cells), so it takes the mask path.
    if model.encoder.mask_mode == "feature" and isinstance(model, DrivingModel):
        return _intervene_on_features(model, windows, i, device, removals, decoys)
    return _intervene_on_masks(model, windows, i, device, removals, decoys)


@torch.no_grad()
def _intervene_on_masks(model, windows: WindowSet, i: int, device, removals: list[tuple[list[int], list[int]]],
                        decoys: list[np.ndarray]) -> np.ndarray:
    """`intervene` through the model's own mask input: one encoder pass per removal and frame."""
    w = windows.windows[i]
    boxes = windows.scaled_boxes(w)  # [T, N, 4], input pixels
    frames = torch.from_numpy(np.ascontiguousarray(windows.frames_of(w)))
    items = []
    for masked, dropped in removals:
        masks = np.ones((windows.t, 1, windows.height, windows.width), dtype=np.float32)
        for k in masked:
            for f in range(windows.t):
                erase_box(masks[f], boxes[f, k])
        keep = [k for k in range(boxes.shape[1]) if k not in dropped]
        items.append({"frames": frames, "masks": torch.from_numpy(masks),
                      "boxes": torch.from_numpy(np.ascontiguousarray(boxes[:, keep])), "label": w.label,
                      "removed": -1})
    for hole in decoys:
        masks = np.ones((windows.t, 1, windows.height, windows.width), dtype=np.float32)
        for f in range(windows.t):
            erase_box(masks[f], hole[f])
        items.append({"frames": frames, "masks": torch.from_numpy(masks),
                      "boxes": torch.from_numpy(np.ascontiguousarray(boxes)), "label": w.label, "removed": -1})
    batch = collate(items)
    return torch.softmax(_forward(model, batch, device), dim=1)[:, 0].cpu().numpy()


@torch.no_grad()
def _intervene_on_features(model: DrivingModel, windows: WindowSet, i: int, device,
                           removals: list[tuple[list[int], list[int]]], decoys: list[np.ndarray]) -> np.ndarray:
    """`intervene` with the engine's `feature` operator (docs/model-contract.md): the encoder
    sees the whole frames; a removed box zeroes its cells of the feature map (columns
    floor(x1/s) .. ceil(x2/s) - 1, rows likewise, s = the feature stride) in each frame, the ego
    feature is the mean of the edited map, and the decoder runs on that."""
    w = windows.windows[i]
    boxes = windows.scaled_boxes(w)  # [T, N, 4], input pixels
    t, n = boxes.shape[:2]
    frames = normalise(torch.from_numpy(np.ascontiguousarray(windows.frames_of(w))).to(device))  # [T, 3, H, W]
    ones = torch.ones(t, 1, windows.height, windows.width, device=device)  # [T, 1, H, W]
    if model.cfg.roi_stage:
        raise ValueError("the feature operator edits the map the ego feature is pooled from; this "
                         "model's object branch pools an earlier stage (roi_stage), so it has none")
    fmap, _ = model.encoder(frames, ones)  # [T, C, h, w]
    h, wd = fmap.shape[-2:]
    s = model.cfg.feature_stride

    def edited(tracks: list[np.ndarray]) -> torch.Tensor:
        out = fmap.clone()  # [T, C, h, w]
        for track in tracks:
            for f in range(t):
                r0, r1, c0, c1 = box_pixels(track[f] / s, wd, h)
                out[f, :, r0:r1, c0:c1] = 0
        return out

    maps = [edited([boxes[:, k] for k in masked]) for masked, _ in removals] + [edited([d]) for d in decoys]
    kept = [[k for k in range(n) if k not in dropped] for _, dropped in removals] + [list(range(n))] * len(decoys)
    b, m = len(maps), max(1, max(len(k) for k in kept))
    feature_maps = torch.stack(maps)  # [B, T, C, h, w]
    ego_features = feature_maps.mean(dim=(3, 4))  # [B, T, C]
    box_t = torch.zeros(b, t, m, 4, device=device)  # [B, T, M, 4], padded with invalid objects
    valid = torch.zeros(b, m, device=device)  # [B, M]
    for j, keep in enumerate(kept):
        box_t[j, :, : len(keep)] = torch.from_numpy(np.ascontiguousarray(boxes[:, keep])).to(device)
        valid[j, : len(keep)] = 1.0
    logits = logits_of(model.decoder(feature_maps, ego_features, box_t, valid))  # [B, 2]
    return torch.softmax(logits, dim=1)[:, 0].cpu().numpy()


def attended(attention: np.ndarray, boxes: np.ndarray, stride: int,
             threshold: float = PIXEL_ATTENTION_THRESHOLD) -> np.ndarray:
    """attention [h, w] (one frame's cell weights), boxes [N, 4] (input pixels) -> bool [N]:
    which objects have a cell they overlap whose attention reaches `threshold`."""
    h, w = attention.shape
    keep = np.zeros(len(boxes), dtype=bool)
    for k, box in enumerate(boxes):
        r0, r1, c0, c1 = box_pixels(np.asarray(box, dtype=np.float64) / stride, w, h)
        keep[k] = r1 > r0 and c1 > c0 and float(attention[r0:r1, c0:c1].max()) >= threshold
    return keep


@torch.no_grad()
def pixel_attention_factual(model: DrivingModel, windows: WindowSet, i: int, device) -> tuple[float, np.ndarray]:
    """The pixel-attention model on window i as it is (nothing removed), in one pass:
    (P(go), its attention maps [T, h, w])."""
    w = windows.windows[i]
    item = {"frames": torch.from_numpy(np.ascontiguousarray(windows.frames_of(w))),
            "masks": torch.ones(windows.t, 1, windows.height, windows.width),
            "boxes": torch.from_numpy(np.ascontiguousarray(windows.scaled_boxes(w))), "label": w.label,
            "removed": -1}
    batch = collate([item])
    out = model(normalise(batch["frames"].to(device)), batch["masks"].to(device), batch["boxes"].to(device),
                batch["obj_valid"].to(device))
    p_go = float(torch.softmax(logits_of(out), dim=1)[0, 0])
    return p_go, out[1][0].cpu().numpy()


def causality_tested(model: DrivingModel, windows: WindowSet, i: int, device,
                     maps: np.ndarray | None = None) -> np.ndarray:
    """bool [N]: the objects of window i that go to the causality test. Every object for the
    intervention models; for pixel attention those its last frame's map attends (`attended`),
    or every object when it attends none (a filter that leaves nothing would answer nothing).
    `maps` [T, h, w]: the window's attention maps when the caller already has them."""
    n = len(windows.windows[i].track_ids)
    if model.cfg.aggregation != "pixel" or n == 0:
        return np.ones(n, dtype=bool)
    if maps is None:
        _, maps = pixel_attention_factual(model, windows, i, device)
    last_boxes = windows.scaled_boxes(windows.windows[i])[-1]  # [N, 4]
    keep = attended(maps[-1], last_boxes, model.cfg.feature_stride)
    return keep if keep.any() else np.ones(n, dtype=bool)


def risk_scores(model: DrivingModel, windows: WindowSet, i: int, device) -> np.ndarray:
    """P(go | object k removed) for every object k of window i (Algorithm 2; one batched call)."""
    n = len(windows.windows[i].track_ids)
    if n == 0:
        return np.zeros(0, dtype=np.float32)
    return intervene(model, windows, i, device, [([k], [k]) for k in range(n)], [])


# Buckets of the ground-truth cause's box height (input pixels) in a sample's last frame: where
# the model's answers fail by the cause's size. Edges 8, 16 and 32 px.
HEIGHT_EDGES = (8, 16, 32)
HEIGHT_BUCKETS = ("<8", "8-16", "16-32", ">=32")


# The scenarios of the paper's Table 1 (HDD), whose mean mAcc is every headline number.
HDD_SCENARIOS = ("crossing_vehicle", "crossing_pedestrian", "parked_vehicle", "congestion")


@torch.no_grad()
def selection_score(model: DrivingModel, windows: WindowSet, device) -> dict:
    """The validation score a checkpoint is chosen by when false alarms count (`train
    --select-every`, issue 28 item 5): the mean of five equally weighted parts, each in [0, 1] —
    the mAcc of each HDD scenario (`acc_tally`) and 1 − the false-alarm rate on stop_no_object
    (`flag_tally`), both counted by the one scoring rule from the model's own removals. Parts the
    split lacks are left out of the mean (`score` is None when it has none). Only full removals
    are run (factual + one per object), not the causal contrast's extra passes: this runs
    several times per training run, on the validation split only."""
    previous = model.encoder.mask_mode
    model.encoder.mask_mode = model.cfg.mask_mode
    try:
        results: dict[tuple[str, int], dict[int, float]] = {}
        factual: dict[tuple[str, int], float] = {}
        for i, w in enumerate(windows.windows):
            clip = windows.clips[w.clip]
            if not (clip.scenario == "stop_no_object" or is_risk_sample(clip, w.end)):
                continue
            n = len(w.track_ids)
            p = intervene(model, windows, i, device, [([], [])] + [([k], [k]) for k in range(n)], [])
            factual[(clip.id, w.end)] = float(p[0])
            results[(clip.id, w.end)] = {w.track_ids[k]: float(p[1 + k]) for k in range(n)}
    finally:
        model.encoder.mask_mode = previous
    acc = acc_tally(windows.clips, results, windows.t)
    flags = flag_tally([c for c in windows.clips if c.scenario == "stop_no_object"], results, factual, windows.t)
    macc = {s: acc[s]["macc"] for s in HDD_SCENARIOS if s in acc}
    false_alarm = (flags.get("stop_no_object") or {}).get("false_alarm")
    parts = list(macc.values()) + ([1.0 - false_alarm] if false_alarm is not None else [])
    return {"score": float(np.mean(parts)) if parts else None, "macc": macc,
            "mean_macc": float(np.mean(list(macc.values()))) if macc else None,
            "stop_no_object_false_alarm": false_alarm}


def height_bucket(height: float) -> str:
    """The `top1_by_height` bucket of a box `height` input pixels tall."""
    return HEIGHT_BUCKETS[sum(height >= edge for edge in HEIGHT_EDGES)]


def cause_height(track_ids: list[int], risk: set[int], last_boxes: np.ndarray) -> float | None:
    """The height of a window's ground-truth cause in its last frame (`last_boxes` [N, 4], input
    pixels, in `track_ids` order): the tallest member of a multi-cause set; None when no member
    has a box there."""
    heights = [float(last_boxes[k, 3] - last_boxes[k, 1]) for k, track in enumerate(track_ids)
               if track in risk and last_boxes[k, 3] > last_boxes[k, 1]]
    return max(heights) if heights else None


class HeightTally:
    """top-1 hits and samples per (scenario or "all", height bucket)."""

    def __init__(self):
        self.counts: dict[str, dict[str, list[int]]] = defaultdict(lambda: defaultdict(lambda: [0, 0]))

    def add(self, keys, height: float | None, ok: int) -> None:
        if height is None:
            return
        for key in keys:
            tally = self.counts[key][height_bucket(height)]
            tally[0] += ok
            tally[1] += 1

    def of(self, key: str) -> dict:
        """{bucket: {"top1", "windows"}} for one scenario, buckets in size order."""
        return {b: {"top1": hits / n, "windows": n}
                for b, (hits, n) in sorted(self.counts[key].items(), key=lambda kv: HEIGHT_BUCKETS.index(kv[0]))}


CONTRAST_KEYS = ("factual", "d_risk", "d_nonrisk", "d_background", "d_risk_list_only", "d_risk_mask_only")


def risk_accuracy(model: DrivingModel, windows: WindowSet, device, progress: bool = True,
                  seed: int = 0) -> tuple[dict, dict, list[dict]]:
    """Over the risk samples: (top-1 and Acc_θ per scenario, the causal contrast per scenario,
    the per-window results). `top1_list_only` is the top-1 when objects are dropped from the
    object list only, the mask untouched: what the object branch alone decides. The causal
    contrast is the mean change of P(go) from the factual window when removing (mask and list)
    a risk object, a non-risk object, or nothing but a background hole drawn from the removal
    holes' own size/position distribution (`intervention.pool_decoy` over every object track
    of the samples); and for the risk object the list-only and mask-only removals. Per window
    each is averaged over its objects first; a window lacking a kind (no non-risk object, no
    hole that fits) is left out of that mean."""
    samples = risk_samples(windows)
    pool = [windows.scaled_boxes(windows.windows[i]) for i in samples if windows.windows[i].track_ids]
    hits, hits_list, total, chance = defaultdict(int), defaultdict(int), defaultdict(int), defaultdict(float)
    named = defaultdict(int)  # samples where the one flag rule names an object (coverage)
    by_height = HeightTally()
    sums: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    results: dict[tuple[str, int], dict[int, float]] = {}
    rows = []
    for i in tqdm(samples, desc="risk by intervention", leave=False, disable=not progress):
        w = windows.windows[i]
        clip = windows.clips[w.clip]
        risk = set(clip.risk_objects)
        n = len(w.track_ids)
        ok, rand = 0, 0.0
        rng = np.random.default_rng([seed, i])
        boxes = windows.scaled_boxes(w)  # [T, N, 4], input pixels
        hole = pool_decoy(pool, boxes, rng)
        risk_idx = [k for k in range(n) if w.track_ids[k] in risk]
        # [factual] + n full removals + n list-only removals + the risk objects' mask-only ones
        removals = ([([k], [k]) for k in range(n)] + [([], [k]) for k in range(n)]
                    + [([k], []) for k in risk_idx])
        holes = [hole] if hole is not None else []
        maps = None
        if model.cfg.aggregation == "pixel":
            # Its factual pass also gives the attention maps the causality test filters by.
            factual_p_go, maps = pixel_attention_factual(model, windows, i, device)
            rest = intervene(model, windows, i, device, removals, holes) if removals or holes else []
            p = np.concatenate([[factual_p_go], rest]).astype(np.float32)
        else:
            p = intervene(model, windows, i, device, [([], [])] + removals, holes)
        factual, full, list_all = float(p[0]), p[1: 1 + n], p[1 + n: 1 + 2 * n]
        list_only, mask_only = list_all[risk_idx], p[1 + 2 * n: 1 + 2 * n + len(risk_idx)]
        tested = causality_tested(model, windows, i, device, maps)  # [N]
        ranked = np.where(tested, full, -np.inf)  # untested objects cannot be picked
        scores = {w.track_ids[k]: float(full[k]) for k in range(n) if tested[k]}
        results[(clip.id, w.end)] = scores
        rows.append({"clip": clip.id, "end_frame": w.end, "factual_p_go": factual, "scores": scores})
        ok_list = 0
        if n:
            ok = int(w.track_ids[int(np.argmax(ranked))] in risk)
            # The object branch alone: the pick when objects leave only the list (mask untouched).
            ok_list = int(w.track_ids[int(np.argmax(list_all))] in risk)
            rand = len(risk_idx) / n
        nonrisk = [float(full[k]) - factual for k in range(n) if k not in risk_idx]
        values = {"factual": [factual],
                  "d_risk": [float(full[k]) - factual for k in risk_idx],
                  "d_nonrisk": nonrisk,
                  "d_background": [float(p[-1]) - factual] if hole is not None else [],
                  "d_risk_list_only": [float(v) - factual for v in list_only],
                  "d_risk_mask_only": [float(v) - factual for v in mask_only]}
        by_height.add((clip.scenario, "all"), cause_height(w.track_ids, risk, boxes[-1]), ok)
        flags = int(flagged_object(factual, scores) is not None)
        for key in (clip.scenario, "all"):
            hits[key] += ok
            hits_list[key] += ok_list
            named[key] += flags
            total[key] += 1
            chance[key] += rand
            for name, v in values.items():
                if v:
                    sums[key][name].append(float(np.mean(v)))
    acc = acc_tally(windows.clips, results, windows.t)
    risk_out = {k: {"top1": hits[k] / total[k], "top1_list_only": hits_list[k] / total[k],
                    "random_top1": chance[k] / total[k], "windows": total[k],
                    "acc_50": acc[k]["acc_50"], "acc_75": acc[k]["acc_75"], "macc": acc[k]["macc"],
                    # the share of samples where the model flags (names) an object, by the one
                    # flag rule of `causeway evaluate` (`flagged_object`)
                    "coverage": named[k] / total[k],
                    # top-1 by the cause's box height in the last frame, input pixels
                    "top1_by_height": by_height.of(k)}
                for k in sorted(total)}
    contrast = {k: {**{name: (float(np.mean(sums[k][name])) if sums[k][name] else None) for name in CONTRAST_KEYS},
                    "windows": total[k]} for k in sorted(total)}
    return risk_out, contrast, rows


def largest_box_accuracy(windows: WindowSet) -> dict:
    """The same samples judged by a model-free heuristic: the object with the largest box in
    the window's last frame (a stand-in for "the nearest object"). It shows how much of a
    model's top-1 a size prior alone explains."""
    hits = defaultdict(int)
    total = defaultdict(int)
    by_height = HeightTally()
    for i in risk_samples(windows):
        w = windows.windows[i]
        clip = windows.clips[w.clip]
        ok = 0
        if w.track_ids:
            last = w.boxes[-1]
            area = (last[:, 2] - last[:, 0]) * (last[:, 3] - last[:, 1])
            ok = int(w.track_ids[int(np.argmax(area))] in set(clip.risk_objects))
        by_height.add((clip.scenario, "all"),
                      cause_height(w.track_ids, set(clip.risk_objects), windows.scaled_boxes(w)[-1]), ok)
        for key in (clip.scenario, "all"):
            hits[key] += ok
            total[key] += 1
    return {k: {"top1": hits[k] / total[k], "windows": total[k], "top1_by_height": by_height.of(k)}
            for k in sorted(total)}


def evaluate(model: DrivingModel, windows: WindowSet, device, mask_mode: str | None = None,
             progress: bool = True, keep_windows: bool = False) -> dict:
    """Go/stop accuracy, risk identification and the causal contrast, with the model's inference
    removal operator (or `mask_mode`); with `keep_windows`, the per-window results too."""
    previous = model.encoder.mask_mode
    model.encoder.mask_mode = mask_mode or model.cfg.mask_mode
    try:
        risk, contrast, rows = risk_accuracy(model, windows, device, progress=progress)
        return {
            "mask_mode": model.encoder.mask_mode,
            "go_stop": go_stop_accuracy(model, windows, device, progress=progress),
            "risk": risk,
            "contrast": contrast,
            "risk_largest_box": largest_box_accuracy(windows),
            **({"windows": rows} if keep_windows else {}),
        }
    finally:
        model.encoder.mask_mode = previous
