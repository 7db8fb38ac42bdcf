"""A tiny dataset in the contract format (core/src/dataset.rs, serde's JSON), written in
Python so the tests need neither the simulator nor any download.

The scene is learnable on purpose: grey road, coloured rectangles for objects. In `stop`
clips one object (the risk object) moves into the middle of the road and the ego stops from
the frame it arrives; distractors stay on the sides. `go` clips only have side objects.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image

SCENARIOS = ["crossing_pedestrian", "crossing_vehicle", "go"]


def _box_pixels(img: np.ndarray, box, colour) -> None:
    x1, y1, x2, y2 = (int(round(v)) for v in box)
    img[max(y1, 0):max(y2, 0), max(x1, 0):max(x2, 0)] = colour


def write_tiny_dataset(root: Path, clips: int = 9, frames: int = 6, width: int = 64, height: int = 36,
                       seed: int = 0, max_objects: int = 4) -> Path:
    rng = np.random.default_rng(seed)
    root = Path(root)
    ids = [f"tiny-{i:04d}" for i in range(clips)]
    n_val = max(1, clips // 4)
    splits = {"train": ids[: clips - n_val - 1], "val": ids[clips - n_val - 1: clips - 1], "test": ids[clips - 1:]}
    manifest = {
        "format": "causeway-dataset",
        "version": 1,
        "name": f"tiny-seed{seed}",
        "fps": 3.0,
        "image": {"width": width, "height": height},
        "camera": {"intrinsics": {"fx": width * 0.8, "fy": width * 0.8, "cx": width / 2, "cy": height / 2},
                   "extrinsics": {"height_m": 1.4, "forward_m": 1.8, "pitch_deg": 2.0}},
        "splits": splits,
        "generator": {"name": "tiny-python-fixture", "version": "0", "seed": seed, "config": {"clips": clips}},
    }
    root.mkdir(parents=True, exist_ok=True)
    (root / "dataset.json").write_text(json.dumps(manifest, indent=2) + "\n")
    for c, cid in enumerate(ids):
        scenario = SCENARIOS[c % len(SCENARIOS)]
        stops = scenario != "go"
        cdir = root / "clips" / cid
        (cdir / "frames").mkdir(parents=True, exist_ok=True)
        n_side = int(rng.integers(1, max_objects))
        tracks = []
        # Side objects: parked along the left or right edge, slowly growing (approaching).
        for k in range(n_side):
            left = bool(rng.integers(0, 2))
            w0 = width * float(rng.uniform(0.08, 0.15))
            h0 = height * float(rng.uniform(0.2, 0.4))
            x0 = float(rng.uniform(0, width * 0.15)) if left else float(rng.uniform(width * 0.7, width - w0 - 1))
            y0 = float(rng.uniform(height * 0.3, height * 0.5))
            boxes = []
            for f in range(frames):
                if f == 2 and k == 0 and frames > 3:
                    continue  # a track briefly lost
                g = 1 + 0.03 * f
                boxes.append({"frame": f, "bbox": [x0, y0, min(x0 + w0 * g, width), min(y0 + h0 * g, height)],
                              "visibility": 1.0})
            tracks.append({"id": 10 + k, "category": "vehicle", "boxes": boxes})
        risk, window, arrive = [], None, None
        if stops:
            arrive = frames // 2
            w0, h0 = width * 0.15, height * 0.45
            boxes = []
            for f in range(frames):
                cx = width * (0.15 + 0.35 * min(f / arrive, 1.0))
                boxes.append({"frame": f, "bbox": [cx - w0 / 2 + width * 0.05, height * 0.45,
                                                   cx + w0 / 2 + width * 0.05, min(height * 0.45 + h0, height)],
                              "visibility": 1.0})
            tracks.append({"id": 1, "category": "pedestrian", "boxes": boxes})
            risk = [1]
            window = {"start": arrive - 1, "end": min(arrive + 1, frames - 1)}
        frame_docs = []
        for f in range(frames):
            img = np.full((height, width, 3), 90, dtype=np.uint8)
            img[: height // 3] = (140, 170, 200)  # sky
            for tr in tracks:
                for b in tr["boxes"]:
                    if b["frame"] == f:
                        _box_pixels(img, b["bbox"], (220, 40, 40) if tr["id"] == 1 else (40, 60, 200))
            Image.fromarray(img).save(cdir / "frames" / f"{f:06d}.jpg", quality=90)
            stop_now = stops and f >= arrive
            frame_docs.append({
                "index": f, "timestamp_s": f / 3.0, "image": f"frames/{f:06d}.jpg",
                "ego": {"speed_mps": 0.0 if stop_now else 8.0, "yaw_rate_rps": 0.0, "x_m": 0.0,
                        "y_m": 8.0 * f / 3.0, "heading_rad": 1.5707963},
                "behaviour": "stop" if stop_now else "go",
            })
        clip = {"id": cid, "scenario": scenario, "cause": "object" if stops else "none"}
        if window:
            clip["labelled_window"] = window
        # The simulator's re-runs: without the risk object the ego never stops; without a
        # side object it does what it did.
        factual = [fr["behaviour"] for fr in frame_docs]
        counterfactuals = []
        for tr in tracks:
            cause = tr["id"] in risk
            behaviour = ["go"] * frames if cause else factual
            counterfactuals.append({"removed": [tr["id"]], "ego_still_stops": stops and not cause,
                                    "behaviour": behaviour,
                                    "speed_mps": [8.0 if b == "go" else 0.0 for b in behaviour]})
        clip.update({"risk_objects": risk, "frames": frame_docs, "tracks": tracks,
                     "counterfactuals": counterfactuals})
        (cdir / "clip.json").write_text(json.dumps(clip, indent=2) + "\n")
    return root
