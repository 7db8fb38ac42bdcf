"""Evaluation of an exported detector through ONNX Runtime, the way the Rust side runs it:
letterbox (data.Letterbox), one `images` tensor per frame, `output0` post-processed by
metrics.postprocess (score >= conf, per-class greedy NMS at `iou`, at most `max_det`), boxes
mapped back to frame pixels; then COCO-style AP per class with ground truth shorter than
MIN_HEIGHT_PX frame pixels ignored (metrics.evaluate_detections). Also the forward latency.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from . import CLASS_NAMES, MIN_HEIGHT_PX
from .data import load_frames
from .export import INPUT_NAME, OUTPUT_NAME
from .metrics import evaluate_detections, postprocess, summarise

AP_CONF, TRACK_CONF, NMS_IOU, MAX_DET, MAX_CANDIDATES = 0.001, 0.25, 0.5, 100, 1000
# AP50 by ground-truth height (frame pixels), COCO's area-range rule by height: boxes outside the
# bin are ignored, and so are unmatched detections outside it
HEIGHT_BINS = ((MIN_HEIGHT_PX, 24.0), (24.0, 48.0), (48.0, float("inf")))


def session(model_path: str | Path, threads: int = 2):
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = threads
    opts.inter_op_num_threads = 1
    return ort.InferenceSession(str(model_path), opts, providers=["CPUExecutionProvider"])


def latency_ms(model_path: str | Path, threads: int = 2, runs: int = 200, warmup: int = 20) -> dict:
    sess = session(model_path, threads)
    shape = sess.get_inputs()[0].shape
    x = np.random.default_rng(0).random(shape, dtype=np.float32)
    for _ in range(warmup):
        sess.run([OUTPUT_NAME], {INPUT_NAME: x})
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        sess.run([OUTPUT_NAME], {INPUT_NAME: x})
        times.append((time.perf_counter() - t) * 1000)
    times = np.array(times)
    return {"threads": threads, "runs": runs, "median_ms": round(float(np.median(times)), 3),
            "p90_ms": round(float(np.percentile(times, 90)), 3), "mean_ms": round(float(times.mean()), 3)}


def evaluate(model_path: str | Path, data: str | Path, max_clips: int | None = None, frame_step: int = 1,
             conf: float = AP_CONF, iou: float = NMS_IOU, max_det: int = MAX_DET, threads: int = 2,
             min_height: float = MIN_HEIGHT_PX, log=print) -> dict:
    frames = load_frames(data, splits=("train", "val", "test"), max_clips=max_clips, frame_step=frame_step,
                         log=log)
    sess = session(model_path, threads)
    lb = frames.letterbox
    dets, t0 = [], time.time()
    for i in range(len(frames)):
        x = frames.images[i:i + 1].astype(np.float32) / 255.0
        out = sess.run([OUTPUT_NAME], {INPUT_NAME: x})[0][0]
        boxes, scores, labels = postprocess(out, conf=conf, iou=iou, max_det=max_det,
                                           max_candidates=MAX_CANDIDATES)
        dets.append((lb.to_frame(boxes), scores, labels))
    infer_s = time.time() - t0
    gts = [(lb.to_frame(b), l) for b, l in zip(frames.boxes, frames.labels)]
    per_class = evaluate_detections(dets, gts, len(CLASS_NAMES), min_height, operating_points=(TRACK_CONF,))
    summary = summarise(per_class, CLASS_NAMES)
    by_height = {}
    for lo, hi in HEIGHT_BINS:
        r = summarise(evaluate_detections(dets, gts, len(CLASS_NAMES), lo, hi, operating_points=()), CLASS_NAMES)
        by_height[f"{lo:g}-{hi:g}px"] = {c: {"ap50": round(r[c]["ap50"], 4), "ground_truth": r[c]["ground_truth"]}
                                         for c in CLASS_NAMES}
    all_gt = np.concatenate([l for _, l in gts])
    all_h = np.concatenate([b[:, 3] - b[:, 1] for b, _ in gts])
    return {
        "data": str(data), "frames": len(frames), "clips": len({n.split('/')[0] for n in frames.names}),
        "postprocess": {"conf": conf, "nms_iou": iou, "nms": "per class, greedy", "max_det": max_det,
                        "max_candidates": MAX_CANDIDATES},
        "min_height_px": min_height,
        "ignored_ground_truth": {c: int(((all_gt == k) & (all_h < min_height)).sum())
                                 for k, c in enumerate(CLASS_NAMES)},
        "per_class": summary, "ap50_by_height": by_height, "inference_seconds": round(infer_s, 1),
    }
