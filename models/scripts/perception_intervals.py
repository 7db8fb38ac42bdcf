"""Clip-bootstrap intervals for risk accuracy on tracked boxes, and for its ratio to the same
clips' accuracy on ground-truth boxes (issue 22's "≥ 0.8×" goal).

    python models/scripts/perception_intervals.py DB --model SHA256 \
        --dataset NAME=DIR [--dataset NAME=DIR ...] [--split test|all] [--resamples 1000]

The first --dataset is the reference (ground-truth tracks); the others are the same clips tracked
from other sources (`causeway track`). Per-window P(go | track removed) come from the store's
`results` table (what `causeway infer` wrote, conv-mask); samples and correctness use
`causeway_train.evaluate.acc_tally`, the rule `causeway evaluate` uses
(models/tests/test_metrics_parity.py checks they agree). Clips are resampled with
replacement within each scenario, seeded, the same draw for every data set (a paired
bootstrap: the ratio's interval accounts for the clips being shared). Prints, per scenario, the
clips and samples, each data set's mAcc with its 95 % interval, and each tracked set's ratio to
the reference with its 95 % interval. No interval here is a claim about other seeds or footage.
"""

from __future__ import annotations

import argparse
import sqlite3
from pathlib import Path

import numpy as np

from causeway_train.dataset import read_dataset
from causeway_train.evaluate import acc_tally

BENCHMARK = ("crossing_vehicle", "crossing_pedestrian", "parked_vehicle", "congestion")


def stored_scores(db: Path, dataset: str, model: str, operator: str, t: int) -> dict:
    """{(clip id, window end): {track: P(go | track removed)}} for one imported data set."""
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    rows = con.execute(
        "SELECT c.clip_id, r.window_end, r.removed, r.p_go FROM results r "
        "JOIN clips c ON c.id = r.clip JOIN datasets d ON d.id = c.dataset_id "
        "WHERE d.name = ? AND r.model_sha256 LIKE ? AND r.operator = ? AND r.window_len = ? "
        "AND r.removed != '' AND instr(r.removed, ',') = 0",
        (dataset, model + "%", operator, t),
    ).fetchall()
    con.close()
    out: dict = {}
    for clip, end, removed, p in rows:
        out.setdefault((clip, end), {})[int(removed)] = p
    return out


def per_clip(clips, scores, t):
    """Each clip's (samples, correct per θ) in a scenario, so clips can be resampled."""
    out = {}
    for clip in clips:
        tally = acc_tally([clip], scores, t).get(clip.scenario)
        if tally:
            out[clip.id] = (tally["samples"], np.array(tally["correct"], dtype=float))
    return out


def macc(ids, tallies):
    samples = sum(tallies[i][0] for i in ids if i in tallies)
    correct = sum((tallies[i][1] for i in ids if i in tallies), np.zeros(10))
    return float(np.mean(correct / samples)) if samples else float("nan")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("db", type=Path)
    p.add_argument("--model", required=True, help="sha256 (or a prefix) of the driving model")
    p.add_argument("--operator", default="conv-mask")
    p.add_argument("--dataset", action="append", required=True, help="NAME=DIR, reference first")
    p.add_argument("--split", default="test", choices=["test", "all"])
    p.add_argument("--window", type=int, default=3)
    p.add_argument("--resamples", type=int, default=1000)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    splits = ("test",) if a.split == "test" else ("train", "val", "test")
    sets = []
    for spec in a.dataset:
        name, _, root = spec.partition("=")
        ds = read_dataset(root, splits=splits)
        clips = [c for s in splits for c in ds.clips[s]]
        sets.append((name, clips, per_clip(clips, stored_scores(a.db, name, a.model, a.operator, a.window), a.window)))
    rng = np.random.default_rng(a.seed)
    ref_name, ref_clips, ref = sets[0]
    print(f"split {a.split}; {a.resamples} clip resamples per scenario, seed {a.seed}; mAcc in %, 95 % intervals")
    for scenario in BENCHMARK:
        ids = [c.id for c in ref_clips if c.scenario == scenario and c.id in ref]
        if not ids:
            continue
        draws = [rng.choice(ids, size=len(ids), replace=True) for _ in range(a.resamples)]
        samples = sum(ref[i][0] for i in ids)
        print(f"{scenario}: {len(ids)} clips with samples, {samples} samples")
        ref_boot = np.array([macc(d, ref) for d in draws])
        for name, _, tallies in sets:
            point = macc(ids, tallies)
            boot = np.array([macc(d, tallies) for d in draws])
            lo, hi = np.nanpercentile(boot, [2.5, 97.5])
            line = f"  {name:<44} mAcc {100 * point:5.1f} [{100 * lo:5.1f}, {100 * hi:5.1f}]"
            if name != ref_name:
                ratio = boot / ref_boot
                rlo, rhi = np.nanpercentile(ratio, [2.5, 97.5])
                line += f"   ratio {point / macc(ids, ref):.2f} [{rlo:.2f}, {rhi:.2f}]"
            print(line)


if __name__ == "__main__":
    main()
