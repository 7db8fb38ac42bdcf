"""The learning curve of `--scheme reviewed` (issue 28, item 2): how much test-split accuracy
N reviewed clips buy, at one training budget, against the weakly supervised (N = 0) and the
simulator-supervised (`counterfactual`) runs.

Why it is shaped so:
* **Test split, one scoring rule.** mAcc and go/stop come from each run's
  `evaluate --split test --json` (the evaluator RESULTS-v2.md is made with). False alarms need
  every window of the clips without a risk object, which that JSON does not keep, so they are
  counted here: factual P(go) and every single removal for each window of those test clips
  (`evaluate.intervene`, the run's own removal operator), then `evaluate.flag_tally`, the rule
  `causeway evaluate` uses (tests/test_metrics_parity.py checks the two agree).
* **Intervals by clip.** A scenario has about 18 test clips and a clip's windows are
  correlated, so the 95 % intervals resample clips (within each scenario, 1,000 resamples,
  seed 0). The same resamples score every run, so the paired difference of two runs has an
  interval too: the issue's bar (reviewed 100 ≥ simulator-supervised − 5) is read off it.

Usage (from models/): .venv/bin/python results/reviewed/learning_curve.py --data DATA --runs DIR
    --out results/reviewed/learning-curve.md NAME=LABEL ...
where DIR/NAME is a run directory and DIR/NAME.test.eval.json its test evaluation. The table is
written to OUT with the suffix `.table.md` (the prose around it is written by hand), the
no-object clips' removals are cached as DIR/NAME.false-alarm-windows.json.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from causeway_train.batches import WindowSet, cache_frames
from causeway_train.dataset import read_dataset
from causeway_train.evaluate import acc_tally, flag_tally, intervene
from causeway_train.export import supervision
from causeway_train.train import load_run

HDD = ("crossing_vehicle", "crossing_pedestrian", "parked_vehicle", "congestion")
RESAMPLES, BOOT_SEED = 1000, 0


def false_alarm_results(run: Path, clips, manifest) -> tuple[dict, dict]:
    """(results, factual) over every window of `clips`, as flag_tally reads them."""
    model, _ = load_run(run)
    cfg = model.cfg
    frames = cache_frames(clips, cfg.input_width, cfg.input_height, manifest, "decode")
    windows = WindowSet(clips, frames, manifest, cfg.frames, cfg.input_width, cfg.input_height)
    model.encoder.mask_mode = cfg.mask_mode
    results, factual = {}, {}
    for i, w in enumerate(windows.windows):
        n = len(w.track_ids)
        p = intervene(model, windows, i, torch.device("cpu"), [([], [])] + [([k], [k]) for k in range(n)], [])
        key = (clips[w.clip].id, w.end)
        factual[key] = float(p[0])
        results[key] = {w.track_ids[k]: float(p[1 + k]) for k in range(n)}
    return results, factual


def mean_macc(clips, results, t) -> float:
    tally = acc_tally(clips, results, t)
    return float(np.mean([tally[s]["macc"] for s in HDD]))


def per_clip_counts(clips, results, t) -> tuple[np.ndarray, np.ndarray]:
    """Per clip: its samples and its correct samples at each IoU threshold (acc_tally of the clip
    alone). A resample's mAcc is then sums of these, exactly as acc_tally over the resample."""
    samples, correct = np.zeros(len(clips)), np.zeros((len(clips), 10))
    for k, clip in enumerate(clips):
        tl = acc_tally([clip], results, t).get(clip.scenario)
        if tl:
            samples[k], correct[k] = tl["samples"], tl["correct"]
    return samples, correct


def boot_mean_macc(counts: dict[str, tuple[np.ndarray, np.ndarray]], draws: list[dict]) -> np.ndarray:
    out = []
    for d in draws:
        per = []
        for s in HDD:
            samples, correct = counts[s]
            n = samples[d[s]].sum()
            per.append(float(np.mean(correct[d[s]].sum(axis=0) / n)) if n else 0.0)
        out.append(float(np.mean(per)))
    return np.array(out)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", required=True)
    p.add_argument("--runs", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--json", default=None, help="also write the numbers here")
    p.add_argument("points", nargs="+", metavar="NAME=LABEL")
    args = p.parse_args()
    runs = Path(args.runs)
    ds = read_dataset(args.data, splits=("test",))
    clips = ds.clips["test"]
    by_scenario = {s: [c for c in clips if c.scenario == s] for s in HDD}
    no_object = [c for c in clips if not c.risk_objects and c.scenario == "stop_no_object"]
    rng = np.random.default_rng(BOOT_SEED)
    draws = [{s: rng.integers(0, len(v), len(v)) for s, v in by_scenario.items()} for _ in range(RESAMPLES)]
    fa_draws = [rng.integers(0, len(no_object), len(no_object)) for _ in range(RESAMPLES)]

    rows = []
    for point in args.points:
        name, _, label = point.partition("=")
        ev = json.loads((runs / f"{name}.test.eval.json").read_text())
        config = json.loads((runs / name / "config.json").read_text())
        metrics = json.loads((runs / name / "metrics.json").read_text())
        t = config["model"]["frames"]
        results = {(w["clip"], w["end_frame"]): {int(k): v for k, v in w["scores"].items()} for w in ev["windows"]}
        point_macc = mean_macc(clips, results, t)
        assert abs(point_macc - np.mean([ev["risk"][s]["macc"] for s in HDD])) < 1e-9, name  # one rule
        boot = boot_mean_macc({s: per_clip_counts(by_scenario[s], results, t) for s in HDD}, draws)
        cache = runs / f"{name}.false-alarm-windows.json"  # the removals of the no-object test clips
        if cache.exists():
            stored = json.loads(cache.read_text())
            fa_results = {(c, e): {int(k): v for k, v in sc.items()} for c, e, _, sc in stored}
            factual = {(c, e): f for c, e, f, _ in stored}
        else:
            fa_results, factual = false_alarm_results(runs / name, no_object, ds.manifest)
            cache.write_text(json.dumps([[c, e, factual[(c, e)], fa_results[(c, e)]] for c, e in fa_results]))
        fa = flag_tally(no_object, fa_results, factual, t)["stop_no_object"]
        fa_boot = []
        for d in fa_draws:
            tl = flag_tally([no_object[k] for k in d], fa_results, factual, t).get("stop_no_object")
            fa_boot.append(tl["false_alarm"] if tl and tl["false_alarm"] is not None else np.nan)
        rows.append({
            "name": name, "label": label,
            "supervision": None,
            "reviewed_clips": (config.get("reviewed") or {}).get("clips"),
            "scheme": config["training"]["scheme"],
            "steps": metrics["steps"], "train_seconds": metrics["train_seconds"],
            "macc": {s: ev["risk"][s]["macc"] for s in HDD}, "mean_macc": point_macc,
            "mean_macc_ci95": [float(np.percentile(boot, 2.5)), float(np.percentile(boot, 97.5))],
            "boot": boot,
            "go_stop": ev["go_stop"]["all"]["accuracy"],
            "false_alarm": fa["false_alarm"], "fa_windows": fa["fa_windows"], "fa_flagged": fa["fa_flagged"],
            "false_alarm_ci95": [float(np.nanpercentile(fa_boot, 2.5)), float(np.nanpercentile(fa_boot, 97.5))],
            "d_risk": ev["contrast"]["all"]["d_risk"], "d_nonrisk": ev["contrast"]["all"]["d_nonrisk"],
            "command": config["command"],
        })
        rows[-1]["supervision"] = supervision(config)
        print(f"{name}: mean mAcc {point_macc * 100:.1f}, go/stop {rows[-1]['go_stop'] * 100:.1f}, "
              f"false alarms {fa['false_alarm'] * 100:.1f} %", flush=True)

    def pct(v):
        return f"{v * 100:.1f}"

    lines = [("| point | supervision | steps | CV | CP | PV | C | mean mAcc [95 % CI] | go/stop | "
              "false alarms, stop_no_object [95 % CI] | ΔP(go) risk / non-risk |"),
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lo, hi = r["mean_macc_ci95"]
        flo, fhi = r["false_alarm_ci95"]
        lines.append(f"| {r['label']} | {r['supervision']} | {r['steps']} | "
                     + " | ".join(pct(r["macc"][s]) for s in HDD)
                     + f" | **{pct(r['mean_macc'])}** [{pct(lo)}, {pct(hi)}] | {pct(r['go_stop'])} | "
                       f"{pct(r['false_alarm'])} ({r['fa_flagged']}/{r['fa_windows']}) [{pct(flo)}, {pct(fhi)}] | "
                       f"{r['d_risk']:+.3f} / {r['d_nonrisk']:+.3f} |")
    paired = []
    upper = next((r for r in rows if r["scheme"] == "counterfactual"), None)
    if upper is not None:
        for r in rows:
            if r is upper:
                continue
            diff = r["boot"] - upper["boot"]
            paired.append(f"| {r['label']} | {(r['mean_macc'] - upper['mean_macc']) * 100:+.1f} | "
                          f"[{np.percentile(diff, 2.5) * 100:+.1f}, {np.percentile(diff, 97.5) * 100:+.1f}] |")
    out = Path(args.out)
    table = "\n".join(lines)
    block = table + ("\n\nPaired difference in mean mAcc against the simulator-supervised run (same clip "
                     "resamples):\n\n| point | difference | 95 % CI |\n| --- | --- | --- |\n" + "\n".join(paired)
                     if paired else "")
    out.with_suffix(".table.md").write_text(block + "\n")
    if args.json:
        Path(args.json).write_text(json.dumps([{k: v for k, v in r.items() if k != "boot"} for r in rows],
                                              indent=2) + "\n")
    print(block)


if __name__ == "__main__":
    main()
