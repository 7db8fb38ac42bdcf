"""Hole statistics of each training-time intervention scheme on a data set's training split:
the hole rate per label, and the two-sample KS statistic between go and stop windows of the
last-frame area, centre x and centre y of the holes, and the share of holes overlapping a kept
box — what tests/test_holes.py checks on the tiny data set, here on real data.
Usage: python models/scripts/hole_stats.py DATA [--limit-clips K] [--epochs E]"""

import argparse
import json

import numpy as np

from causeway_train.batches import SCHEMES, WindowSet, hole_statistics
from causeway_train.dataset import GO, STOP, read_dataset


def ks(a: np.ndarray, b: np.ndarray) -> float:
    grid = np.sort(np.concatenate([a, b]))
    fa = np.searchsorted(np.sort(a), grid, side="right") / len(a)
    fb = np.searchsorted(np.sort(b), grid, side="right") / len(b)
    return float(np.abs(fa - fb).max())


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("data")
    p.add_argument("--limit-clips", type=int, default=250)
    p.add_argument("--epochs", type=int, default=2)
    p.add_argument("--width", type=int, default=160)
    p.add_argument("--height", type=int, default=96)
    args = p.parse_args()
    ds = read_dataset(args.data, splits=("train",), limit=args.limit_clips)
    clips = ds.clips["train"]
    frames = [None] * len(clips)  # holes need boxes only
    out = {}
    for scheme in SCHEMES:
        ws = WindowSet(clips, frames, ds.manifest, 3, args.width, args.height, intervention=True, seed=0,
                       hole_rate=None if scheme == "paper" else 0.5, scheme=scheme)
        st = hole_statistics(ws, epochs=args.epochs)
        go, stop = st[GO], st[STOP]
        row = {"rate_go": round(go["rate"], 3), "rate_stop": round(stop["rate"], 3),
               "holes_go": len(go["features"]), "holes_stop": len(stop["features"])}
        if len(go["features"]) and len(stop["features"]):
            for j, name in enumerate(["area", "cx", "cy"]):
                row[f"ks_{name}"] = round(ks(go["features"][:, j], stop["features"][:, j]), 3)
            row["overlap_go"] = round(float(go["features"][:, 3].mean()), 3)
            row["overlap_stop"] = round(float(stop["features"][:, 3].mean()), 3)
        out[scheme] = row
        print(scheme, json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
