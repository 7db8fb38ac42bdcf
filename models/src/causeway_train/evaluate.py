"""Validation numbers, in PyTorch: go/stop accuracy, and risk-object identification by
intervention (paper, Algorithm 2).

Risk-object top-1 accuracy: one sample per `stop` window whose last frame lies in its clip's
labelled window, for clips whose ground-truth risk set is non-empty. Each object k of the
window is removed in turn (mask zeroed in every frame, dropped from the list); the prediction
is argmax_k P(go | k removed); correct when that track is in the ground-truth risk set. A
window without objects counts as wrong (a sample with no prediction). Reported per scenario,
never pooled only (the paper's unit), beside the random-selection expectation.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import torch
from tqdm import tqdm

from .batches import WindowSet, collate, normalise
from .dataset import STOP
from .intervention import remove_object
from .model import DrivingModel, logits_of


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


def risk_samples(windows: WindowSet) -> list[int]:
    """Indices of the windows that are risk-identification samples (see the module doc)."""
    out = []
    for i, w in enumerate(windows.windows):
        clip = windows.clips[w.clip]
        lw = clip.labelled_window
        if w.label == STOP and clip.risk_objects and lw is not None and lw[0] <= w.end <= lw[1]:
            out.append(i)
    return out


@torch.no_grad()
def risk_scores(model: DrivingModel, windows: WindowSet, i: int, device) -> np.ndarray:
    """P(go | object k removed) for every object k of window i (one batched call)."""
    model.eval()
    w = windows.windows[i]
    boxes = windows.scaled_boxes(w)
    n = boxes.shape[1]
    if n == 0:
        return np.zeros(0, dtype=np.float32)
    frames = torch.from_numpy(np.ascontiguousarray(windows.frames_of(w)))
    ones = np.ones((windows.t, 1, windows.height, windows.width), dtype=np.float32)
    items = []
    for k in range(n):
        masks_k, boxes_k = remove_object(ones, boxes, k)
        items.append({"frames": frames, "masks": torch.from_numpy(masks_k),
                      "boxes": torch.from_numpy(np.ascontiguousarray(boxes_k)), "label": w.label,
                      "removed": w.track_ids[k]})
    batch = collate(items)
    return torch.softmax(_forward(model, batch, device), dim=1)[:, 0].cpu().numpy()


def risk_accuracy(model: DrivingModel, windows: WindowSet, device, progress: bool = True) -> dict:
    hits = defaultdict(int)
    total = defaultdict(int)
    chance = defaultdict(float)
    for i in tqdm(risk_samples(windows), desc="risk by intervention", leave=False, disable=not progress):
        w = windows.windows[i]
        clip = windows.clips[w.clip]
        risk = set(clip.risk_objects)
        scores = risk_scores(model, windows, i, device)
        ok = 0
        rand = 0.0
        if len(scores):
            ok = int(w.track_ids[int(np.argmax(scores))] in risk)
            rand = sum(t in risk for t in w.track_ids) / len(w.track_ids)
        for key in (clip.scenario, "all"):
            hits[key] += ok
            total[key] += 1
            chance[key] += rand
    return {k: {"top1": hits[k] / total[k], "random_top1": chance[k] / total[k], "windows": total[k]}
            for k in sorted(total)}


def largest_box_accuracy(windows: WindowSet) -> dict:
    """The same samples judged by a model-free heuristic: the object with the largest box in
    the window's last frame (a stand-in for "the nearest object"). It shows how much of a
    model's top-1 a size prior alone explains."""
    hits = defaultdict(int)
    total = defaultdict(int)
    for i in risk_samples(windows):
        w = windows.windows[i]
        clip = windows.clips[w.clip]
        ok = 0
        if w.track_ids:
            last = w.boxes[-1]
            area = (last[:, 2] - last[:, 0]) * (last[:, 3] - last[:, 1])
            ok = int(w.track_ids[int(np.argmax(area))] in set(clip.risk_objects))
        for key in (clip.scenario, "all"):
            hits[key] += ok
            total[key] += 1
    return {k: {"top1": hits[k] / total[k], "windows": total[k]} for k in sorted(total)}


def evaluate(model: DrivingModel, windows: WindowSet, device, mask_mode: str | None = None,
             progress: bool = True) -> dict:
    """Both metrics, with the model's inference removal operator (or `mask_mode`)."""
    previous = model.encoder.mask_mode
    model.encoder.mask_mode = mask_mode or model.cfg.mask_mode
    try:
        return {
            "mask_mode": model.encoder.mask_mode,
            "go_stop": go_stop_accuracy(model, windows, device, progress=progress),
            "risk": risk_accuracy(model, windows, device, progress=progress),
            "risk_largest_box": largest_box_accuracy(windows),
        }
    finally:
        model.encoder.mask_mode = previous
