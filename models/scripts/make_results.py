"""Writes models/RESULTS-v2.md (benchmark v2; v3's RESULTS.md is make_results_v3.py's) from TEST-split evaluations only (`python -m causeway_train evaluate
--split test --json`), plus the runs' own config/metrics for how each was trained.

Usage:
  python models/scripts/make_results.py --reference REF.test.eval.json --compare DIR [--out models/RESULTS-v2.md]
      [--reference-label TEXT] [--notes NOTES.md]
DIR is the output of models/scripts/compare_schemes.sh: DIR/<scheme>/{config,metrics}.json,
DIR/<scheme>.test.eval.json, DIR/<scheme>.val.eval.json (val is used for one thing only: naming
the scheme one would pick without looking at test), DIR/<scheme>.time (GNU time -v).

Every number about the paper below is copied from /work/shared/paper/who-make-drivers-stop.tex,
Table 2 (`table:cause_object_identification_acc`) and Table 3 (`table:comparison_baselines`).
"""

from __future__ import annotations

import argparse
import json
import re
import shlex
import sys
from pathlib import Path

SCENARIOS = ["crossing_vehicle", "crossing_pedestrian", "parked_vehicle", "congestion", "multi_cause"]
PAPER_SCENARIOS = SCENARIOS[:4]
NAMES = {"paper": "Algorithm 1 as written (`--scheme paper`)",
         "balanced": "v1 balanced holes (`--scheme balanced`)",
         "matched": "leak-free matched holes (`--scheme matched`)",
         "counterfactual": "counterfactual-supervised (`--scheme counterfactual`)",
         "cf_roi1": "counterfactual-supervised, object branch on backbone stage 1 (`--roi-stage 1`)",
         "balanced_rep": "v1 balanced holes, replicate (1 torch thread; no geometry: see notes)",
         "bal_adamw_geo": "balanced holes + box geometry + AdamW",
         "cf_adamw_geo": "counterfactual + box geometry + AdamW, seed 0",
         "cf_adamw_geo_s1": "counterfactual + box geometry + AdamW, seed 1",
         "cf_adamw_geo_s2": "counterfactual + box geometry + AdamW, seed 2 (2 torch threads)",
         "paper_adamw_geo": "Algorithm 1 as written + box geometry + AdamW",
         "matched_adamw_geo": "leak-free matched holes + box geometry + AdamW",
         "cf_roi1_adamw_geo": "counterfactual + box geometry + AdamW, object branch on stage 1 (`--roi-stage 1`)",
         "att_adamw_geo": "object-attention model, counterfactual + box geometry + AdamW (scored here by intervention)",
         "pixel_adamw": "pixel-level attention + causality test (Kim & Canny; AdamW, no intervention)",
         "no_twi_adamw_geo": "Table 2 ablation: object branch, no training with intervention (box geometry + AdamW)",
         "conv_twi_adamw": "Table 2 ablation: no object branch, counterfactual training (AdamW)",
         "conv_adamw": "Table 2 ablation: no object branch, no training with intervention (AdamW)",
         "cf_feature_adamw_geo": "feature-map removal, trained for it (counterfactual + box geometry + AdamW)",
         "cf_feature_adamw_geo_s1": "feature-map removal, trained for it, seed 1 (2 torch threads)",
         "vanilla_adamw": "Table 2 ablation: vanilla CNN, RGB removal, no training with intervention (AdamW)",
         "cf_adamw": "counterfactual + AdamW, no box geometry (separates the optimiser from the geometry)",
         "cf_adamw_geo_320": "counterfactual + box geometry + AdamW, 320x176 input (2 torch threads)",
         "cf_adamw_geo_cos": "counterfactual + box geometry + AdamW, cosine learning rate (2 torch threads)",
         "cf_adamw_geo_cos_s1": "counterfactual + box geometry + AdamW, cosine learning rate, seed 1 (2 torch threads)",
         "cf_adamw_geo_cos_s2": "counterfactual + box geometry + AdamW, cosine learning rate, seed 2 (2 torch threads)",
         "cf_adamw_geo_sno3": "counterfactual + box geometry + AdamW, stop_no_object windows drawn 3x (2 torch threads)",
         "cf_adamw_geo_cos_s1_sno2": "counterfactual + box geometry + AdamW, cosine learning rate, seed 1, stop_no_object windows drawn 2x (2 torch threads)",
         "cf_adamw_geo_cos_s1_sno3": "counterfactual + box geometry + AdamW, cosine learning rate, seed 1, stop_no_object windows drawn 3x (2 torch threads)",
         # Issue 24's box-only learned baseline: the reference's recipe (counterfactual, AdamW,
         # cosine rate, 2797 steps), no pixels; seed 2 is shipped as causeway-synth-v2-boxes.
         "boxes_cos_s0": "box-only learned baseline (no pixels), counterfactual + AdamW, cosine learning rate, seed 0",
         "boxes_cos_s1": "box-only learned baseline (no pixels), counterfactual + AdamW, cosine learning rate, seed 1",
         "boxes_cos_s2": "box-only learned baseline (no pixels), counterfactual + AdamW, cosine learning rate, seed 2 (shipped `causeway-synth-v2-boxes`)"}
# Our retraining of the paper's Table 2 rows at the constant-rate recipe (the reference until the
# cosine rate replaced it; every row shares its constant learning rate): (row, test evaluation
# `STEM.test.eval.json` in the compared directory, the paper's row or None). "TwI" is our
# counterfactual-supervised training with intervention. The RGB row is the conv row's trained
# model scored with the RGB mask, as in the paper (section IV-C: one training, two operators).
TABLE2_OURS = [
    ("Vanilla CNN / RGB / no TwI", "vanilla_adamw", "Vanilla CNN / RGB / no TwI"),
    ("Partial CNN / RGB / no TwI", "conv_adamw_rgb", "Partial CNN / RGB / no TwI"),
    ("Partial CNN / Conv / no TwI", "conv_adamw", "Partial CNN / Conv / no TwI"),
    ("Partial CNN / RGB / TwI", "conv_twi_adamw_rgb", "Partial CNN / RGB / TwI"),
    ("Partial CNN / Conv / TwI", "conv_twi_adamw", "Partial CNN / Conv / TwI"),
    ("Partial CNN + Object / Conv / no TwI", "no_twi_adamw_geo", "Partial CNN + Object / Conv / no TwI"),
    ("Partial CNN + Object / Conv / TwI (constant-rate reference)", "cf_adamw_geo",
     "Partial CNN + Object / Conv / TwI (the paper's model)"),
    ("Partial CNN + Object / feature-map removal / TwI (not a paper row)", "cf_feature_adamw_geo", None),
]
# Issue 28: the weakly supervised counterpart of the last paper row, same recipe (constant rate,
# seed 0, 2797 steps): the paper's own supervision. Shown beside the simulator-supervised rows.
TABLE2_WEAK = ("Partial CNN + Object / Conv / TwI, weakly supervised (matched holes)", "matched_adamw_geo",
               "Partial CNN + Object / Conv / TwI (the paper's model)")
# Runs of other variants than the reference's (baselines): shown, never picked as the reference.
REFERENCE_VARIANT = "partial_cnn_object"

# Issue 28: every row names its supervision, in the words of causeway_core::supervision (the
# explorer's and `causeway evaluate`'s): the headline, then a detail after a semicolon.
SIMULATOR = "simulator-supervised (counterfactual records)"
WEAK = "weakly supervised (go/stop only)"


def supervision(config: dict | None) -> str | None:
    """What a run's training labels were, by the rule of export.py's `supervision()`: no
    intervention is go/stop only; scheme `counterfactual` reads the simulator's records; the other
    schemes (and none) are go/stop only. `None` when the run's config is not at hand."""
    if not config:
        return None
    if not config.get("intervention"):
        return f"{WEAK}; no intervention"
    scheme = (config.get("training") or {}).get("scheme")
    if scheme == "counterfactual":
        return SIMULATOR
    if scheme in (None, "paper", "balanced", "matched"):
        return WEAK
    return None


def short_supervision(words: str | None) -> str:
    """The few words a table row carries after its name."""
    if words is None:
        return "supervision not recorded"
    return words.split(" (")[0]


def with_supervision(label: str, config: dict | None) -> str:
    return f"{label} · {short_supervision(supervision(config))}"

# The paper, Table 2 (mAcc, %, per scenario CV / CP / PV / C) and Table 3 (mAcc, %).
PAPER_TABLE2 = {
    "Vanilla CNN / RGB / no TwI": (31.4, 14.9, 29.7, 76.8),
    "Partial CNN / RGB / no TwI": (33.5, 16.2, 29.0, 73.7),
    "Partial CNN / RGB / TwI": (36.2, 13.5, 32.4, 82.6),
    "Partial CNN / Conv / no TwI": (33.6, 16.2, 29.5, 78.0),
    "Partial CNN / Conv / TwI": (38.5, 19.3, 28.8, 77.3),
    "Partial CNN + Object / Conv / no TwI": (34.4, 18.9, 24.7, 79.7),
    "Partial CNN + Object / Conv / TwI (the paper's model)": (43.0, 27.0, 39.8, 81.0),
}
PAPER_TABLE2_ACC50_FINAL = (49.2, 35.7, 47.1, 92.9)
PAPER_TABLE3 = {
    "Random Selection": (15.1, 7.1, 6.4, 5.5),
    "Driver's Attention Prediction": (16.8, 8.9, 10.0, 21.3),
    "Object-level Attention Selector": (36.5, 21.2, 20.1, 8.9),
    "Pixel-level Attention + Causality Test": (41.9, 21.5, 34.6, 62.7),
    "Ours (the paper)": (43.0, 27.0, 39.8, 81.0),
}


def pct(v) -> str:
    return "–" if v is None else f"{100 * v:.1f}"


def signed(v) -> str:
    return "–" if v is None else f"{v:+.3f}"


def wall_seconds(path: Path) -> float | None:
    if not path.exists():
        return None
    m = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", path.read_text())
    if not m:
        return None
    parts = [float(p) for p in m.group(1).split(":")]
    return sum(p * 60 ** i for i, p in enumerate(reversed(parts)))


def risk_table(rows: list[tuple[str, dict]], key: str) -> list[str]:
    out = ["| model | " + " | ".join(SCENARIOS) + " |", "|" + " --- |" * (len(SCENARIOS) + 1)]
    for label, ev in rows:
        out.append(f"| {label} | " + " | ".join(pct(ev["risk"].get(s, {}).get(key)) for s in SCENARIOS) + " |")
    first = rows[0][1]["risk"]
    out.append("| random selection (top-1 expectation) | " + " | ".join(
        f"{pct(first.get(s, {}).get('random_top1'))}" for s in SCENARIOS) + " |")
    if "risk_largest_box" in rows[0][1]:
        lb = rows[0][1]["risk_largest_box"]
        out.append("| largest box in the last frame (no model; top-1) | " + " | ".join(
            pct(lb.get(s, {}).get("top1")) for s in SCENARIOS) + " |")
    out.append("| samples (windows) | " + " | ".join(str(first.get(s, {}).get("windows", 0)) for s in SCENARIOS) + " |")
    return out


def height_table(rows: list[tuple[str, dict]]) -> list[str]:
    """Top-1 by the cause's box height (input pixels, last frame) in the two crossing
    scenarios, for the rows whose evaluation has the breakdown (`top1_by_height`)."""
    have = [(label, ev) for label, ev in rows if "top1_by_height" in ev["risk"].get("all", {})]
    if not have:
        return []
    scen = ["crossing_vehicle", "crossing_pedestrian"]
    short = {"crossing_vehicle": "CV", "crossing_pedestrian": "CP"}
    # The buckets as evaluate.py writes them, smallest first: every bucket any row has.
    buckets = list(dict.fromkeys(b for _, ev in have for b in ev["risk"]["all"]["top1_by_height"]))
    out = ["", "## Test split: top-1 by the cause's size", "",
           "Top-1 % (samples) by the height of the ground-truth cause's box in the window's last frame, in input "
           "pixels, for the two crossing scenarios: where the small-cause failures sit.", "",
           "| model | " + " | ".join(f"{short[s]} {b} px" for s in scen for b in buckets) + " |",
           "| --- |" + " --- |" * (len(scen) * len(buckets))]
    # The model-free largest-box pick over the same samples (any evaluation that has it: the
    # samples are the split's, not the model's).
    largest = next((ev["risk_largest_box"] for _, ev in rows
                    if "top1_by_height" in ev.get("risk_largest_box", {}).get("all", {})), None)
    table = have + ([("largest box in the last frame (no model)", {"risk": largest})] if largest else [])
    for label, ev in table:
        cells = []
        for s in scen:
            by = ev["risk"].get(s, {}).get("top1_by_height", {})
            cells += [f"{pct(by[b]['top1'])} ({by[b]['windows']})" if b in by else "–" for b in buckets]
        out.append(f"| {label} | " + " | ".join(cells) + " |")
    return out


def go_stop_table(rows: list[tuple[str, dict]]) -> list[str]:
    scen = sorted({s for _, ev in rows for s in ev["go_stop"] if s != "all"})
    out = ["| model | " + " | ".join(scen) + " | all |", "|" + " --- |" * (len(scen) + 2)]
    for label, ev in rows:
        out.append(f"| {label} | " + " | ".join(pct(ev["go_stop"].get(s, {}).get("accuracy")) for s in scen + ["all"]) + " |")
    return out


def contrast_table(rows: list[tuple[str, dict]]) -> list[str]:
    out = ["| model | scenario | factual P(go) | ΔP(go) risk | ΔP(go) non-risk | ΔP(go) background | "
           "ΔP(go) risk, list only | ΔP(go) risk, mask only |", "|" + " --- |" * 8]
    for label, ev in rows:
        for s in SCENARIOS:
            c = ev.get("contrast", {}).get(s)
            if c:
                out.append(f"| {label} | {s} | {c['factual']:.3f} | {signed(c['d_risk'])} | {signed(c['d_nonrisk'])} | "
                           f"{signed(c['d_background'])} | {signed(c['d_risk_list_only'])} | {signed(c['d_risk_mask_only'])} |")
    return out


def data_line(cfg: dict | None) -> str:
    if not cfg:
        return "**Data.** (no compared runs)"
    d = cfg["data"]
    gen = d.get("generator") or {}
    return (f"**Data.** `causeway simulate --out DATA --clips {d['clips_in_manifest']} --seed {gen.get('seed')}` "
            f"(`{gen.get('name')} {gen.get('version')}`): {d['clips'].get('train')} train / {d['clips'].get('val')} "
            f"val clips ({d['train_windows']} training windows), the rest test; frames {d['image'][0]}×{d['image'][1]} "
            f"at {d['fps']:g} fps.")


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--reference", required=True, help="test eval JSON of the shipped model (evaluate --onnx)")
    p.add_argument("--compare", required=True, help="compare_schemes.sh output directory")
    p.add_argument("--out", default="models/RESULTS-v2.md")
    p.add_argument("--notes", default=None, help="a markdown file of reading notes, inserted after the tables")
    p.add_argument("--title", default="Results: the driving model on the synthetic benchmark")
    p.add_argument("--data-note", default="", help="said before the data line, e.g. which benchmark")
    p.add_argument("--reference-label", default="shipped `causeway-synth-v2`",
                   help="how the tables name the reference model")
    p.add_argument("--reference-onnx", default="models/causeway-synth-v2.onnx",
                   help="the shipped graph the reference evaluation was made with (named in the text)")
    p.add_argument("--reference-run", default=None, metavar="SCHEME",
                   help="the compared run the shipped model was exported from (else: trained elsewhere)")
    p.add_argument("--also", action="append", default=[], metavar="LABEL=EVAL_JSON",
                   help="another test evaluation to show as a row after the reference (e.g. the previous model)")
    args = p.parse_args()
    cmp_dir = Path(args.compare)
    ref = json.loads(Path(args.reference).read_text())
    assert ref["split"] == "test", "RESULTS-v2.md is made from the test split only"
    schemes = [s for s in NAMES if (cmp_dir / f"{s}.test.eval.json").exists()]
    evals, vals, configs, metrics = {}, {}, {}, {}
    for s in schemes:
        evals[s] = json.loads((cmp_dir / f"{s}.test.eval.json").read_text())
        assert evals[s]["split"] == "test"
        vals[s] = json.loads((cmp_dir / f"{s}.val.eval.json").read_text())
        configs[s] = json.loads((cmp_dir / s / "config.json").read_text())
        metrics[s] = json.loads((cmp_dir / s / "metrics.json").read_text())
    also = []
    for item in args.also:
        label, _, path = item.partition("=")
        ev = json.loads(Path(path).read_text())
        assert ev["split"] == "test", f"{path}: RESULTS-v2.md is made from the test split only"
        also.append((label, ev))
    ref_config = configs.get(args.reference_run) if args.reference_run else None
    rows = [(with_supervision(args.reference_label, ref_config) if ref_config else args.reference_label, ref)] + also + \
           [(with_supervision(NAMES[s], configs[s]), evals[s]) for s in schemes]

    def val_score(s: str) -> float:  # mean mAcc over the paper's four scenarios, on val
        return sum(vals[s]["risk"][sc]["macc"] for sc in PAPER_SCENARIOS if sc in vals[s]["risk"]) / len(PAPER_SCENARIOS)

    # Validation picks among every reference-variant run with a validation evaluation, tested
    # here or not (a baseline's run is a comparison, not a candidate).
    def variant_of(s: str) -> str:
        cfg = cmp_dir / s / "config.json"
        return json.loads(cfg.read_text())["variant"] if cfg.exists() else REFERENCE_VARIANT

    picked_from = [s for s in NAMES if (cmp_dir / f"{s}.val.eval.json").exists() and variant_of(s) == REFERENCE_VARIANT]
    for s in picked_from:
        vals.setdefault(s, json.loads((cmp_dir / f"{s}.val.eval.json").read_text()))
    chosen = max(picked_from, key=val_score) if picked_from else None
    any_cfg = configs[schemes[0]] if schemes else None
    rate = next((configs[s]["training"]["hole_rate"] for s in schemes if s != "paper"), None)
    how_ref = (f"the shipped model `{args.reference_onnx}` is the export of the `{args.reference_run}` run, so its "
               "row is that run's evaluation (the export matches the checkpoint within 1e-4: its card's `parity`)"
               if args.reference_run else
               f"the shipped model through `--onnx {args.reference_onnx}`, the same Python preprocessing, samples "
               "and interventions")
    lines = [f"# {args.title}", "",
             "Generated by `models/scripts/make_results.py` from **test-split** evaluations only "
             f"(`python -m causeway_train evaluate --split test --json`; {how_ref}). "
             "Do not edit by hand; regenerate with `python "
             + " ".join(shlex.quote(a) for a in sys.argv) + "` "
             f"(the evaluation JSONs, run configs and metrics are committed under `{args.compare}`).", "",
             (args.data_note + " " if args.data_note else "") + data_line(any_cfg), "",
             "**Metrics** (one definition with `causeway evaluate`: [docs/metrics.md](../docs/metrics.md); "
             "`models/tests/test_metrics_parity.py` checks Python against Rust on stored results). A sample is a "
             "`stop` window whose last frame is in the labelled window and shows a ground-truth risk object. "
             "Prediction = argmax_k P(go | k removed) over the tracks of the last frame; Acc_θ: IoU with a "
             "ground-truth box > θ; mAcc = mean over θ = 0.50…0.95. Per scenario, never pooled. With ground-truth "
             "tracks as candidates, mAcc is top-1 identity up to overlapping boxes, so it is not comparable with "
             "the paper's numbers (HDD, detected boxes). **Causal contrast**: mean ΔP(go) from the factual window "
             "when removing a risk object, a non-risk object, or only a background hole drawn from the removal "
             "holes' own size/position distribution; and the risk object removed from the object list only / the "
             "mask only. A model that sees the cause has ΔP(go) risk ≫ non-risk ≈ background ≈ 0.", ""]
    if schemes:
        tr = any_cfg["training"]
        clips = "all" if tr["limit_clips"] is None else f"the first {tr['limit_clips']}"
        budget = (f"{tr['max_steps']} optimiser steps" if tr.get("max_steps") else f"{tr['epochs']} epochs"
                  + (f" or {tr['max_minutes']:g} min" if tr.get("max_minutes") else ""))
        lines += ["## Same-budget comparison of the training-time intervention schemes", "",
                  f"Variant `partial_cnn_object` unless the table says otherwise, every run trained alike: {clips} training "
                  f"clips ({any_cfg['data']['train_windows']} windows), {budget}, batch {tr['batch_size']}, "
                  f"lr {tr['lr']}, seed {tr['seed']}, input {any_cfg['model']['input_width']}×"
                  f"{any_cfg['model']['input_height']}, `--hole-rate {rate}` (the paper scheme has none), "
                  f"on a 2-core CPU shared with Rust builds and with each other "
                  f"(e.g. `{any_cfg['command']}`, one run per row; each run's own command is in its "
                  "`config.json`). "
                  + (f"The shipped model is the export of the `{args.reference_run}` run below."
                     if args.reference_run else
                     "The reference model was trained elsewhere (its card says how), so it is a reference, "
                     "not a same-budget row."), "",
                  "| run | variant | optimizer (weight decay) | box geometry | seed | epochs | steps | torch threads | "
                  "training s | windows/s | wall s (with evaluation per epoch) |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for s in schemes:
            m = metrics[s]
            w = wall_seconds(cmp_dir / f"{s}.time")
            t = configs[s]["training"]
            lines.append(f"| {with_supervision(NAMES[s], configs[s])} | `{configs[s]['variant']}` | {t.get('optimizer', 'adam')} ({t['weight_decay']:g}) | "
                         f"{configs[s]['model'].get('geometry', 0) or 'no'} | {t['seed']} | {m['epochs']} | {m['steps']} | "
                         f"{configs[s]['threads']} | {m['train_seconds']} | "
                         f"{m['train_windows_per_s']} | "
                         f"{'–' if w is None else round(w)} |")
        lines += ["", f"Chosen on the validation split among the `{REFERENCE_VARIANT}` runs (mean mAcc over the paper's "
                      f"four scenarios): **{chosen}** "
                      f"({', '.join(f'{s} {100 * val_score(s):.1f}' for s in picked_from)})"
                      + ("" if chosen in schemes else " — it has no test evaluation in these tables (see the notes)")
                      + ("" if not args.reference_run or chosen == args.reference_run else
                         f"; the shipped model is the `{args.reference_run}` run, not this one — the notes say why")
                      + ". Everything below is test.", ""]
    lines += ["## Test split: summary", "",
              "Mean mAcc over the paper's four scenarios (and over all five), go/stop accuracy over every window, and "
              "the causal gap on all samples: ΔP(go) risk − ΔP(go) non-risk, and ΔP(go) risk − ΔP(go) background "
              "(both ≈ 0 for a model that cannot tell a cause from a bystander or a hole).", "",
              "| model | mAcc, 4 scenarios | mAcc, 5 | go/stop | risk − non-risk | risk − background | list-only ΔP(go) risk "
              "| list-only top-1 (random) |",
              "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for label, ev in rows:
        m4 = sum(ev["risk"][sc]["macc"] for sc in PAPER_SCENARIOS) / 4
        m5 = sum(ev["risk"][sc]["macc"] for sc in SCENARIOS) / 5
        c = ev["contrast"]["all"]
        gap = lambda a, b: None if a is None or b is None else a - b  # noqa: E731
        lines.append(f"| {label} | {pct(m4)} | {pct(m5)} | {pct(ev['go_stop']['all']['accuracy'])} | "
                     f"{signed(gap(c['d_risk'], c['d_nonrisk']))} | {signed(gap(c['d_risk'], c['d_background']))} | "
                     f"{signed(c['d_risk_list_only'])} | {pct(ev['risk']['all'].get('top1_list_only'))} "
                     f"({pct(ev['risk']['all']['random_top1'])}) |")
    if schemes and not args.reference_run:
        ref_m4 = sum(ref["risk"][sc]["macc"] for sc in PAPER_SCENARIOS) / 4
        candidates = [s for s in schemes if configs[s]["variant"] == REFERENCE_VARIANT]
        best = max(candidates, key=lambda s: sum(evals[s]["risk"][sc]["macc"] for sc in PAPER_SCENARIOS))
        best_m4 = sum(evals[best]["risk"][sc]["macc"] for sc in PAPER_SCENARIOS) / 4
        wins = [sc for sc in PAPER_SCENARIOS if evals[best]["risk"][sc]["macc"] > ref["risk"][sc]["macc"]]
        lines += ["", f"Best same-budget scheme on test: {best} ({pct(best_m4)} mean mAcc over the four scenarios, "
                      f"above the first row in {len(wins)} of 4: {', '.join(wins) or 'none'}; first row {pct(ref_m4)}). "
                      + ("It does not clearly beat the first row."
                         if len(wins) < 4 else "It beats the first row in every scenario.")]
    lines += table2_ours(cmp_dir)
    lines += ["", "## Test split: risk-object identification, mAcc %", ""] + risk_table(rows, "macc")
    same = all(abs(ev["risk"][sc]["acc_50"] - ev["risk"][sc]["macc"]) < 1e-12 for _, ev in rows for sc in SCENARIOS)
    if same:
        lines += ["", "Acc@0.5, Acc@0.75 and mAcc are equal in every cell here (the candidates are ground-truth "
                      "tracks: a wrong pick never overlaps a risk box by IoU > 0.5); the JSON files hold all three."]
    else:
        lines += ["", "## Test split: Acc@0.5 %", ""] + risk_table(rows, "acc_50")
    # Heights are in input pixels, so a run with another input size cannot share the columns.
    ref_input = configs[args.reference_run]["model"]["input_height"] if args.reference_run in configs else None
    other_size = {with_supervision(NAMES[s], configs[s]) for s in schemes
                  if ref_input is not None and configs[s]["model"]["input_height"] != ref_input}
    lines += height_table([(label, ev) for label, ev in rows if label not in other_size])
    if other_size:
        lines += ["", "Left out of this table because their input is another size (their pixels are not these): "
                      + "; ".join(sorted(other_size)) + "."]
    lines += ["", "## Test split: go/stop accuracy %", ""] + go_stop_table(rows)
    lines += ["", "## Test split: causal contrast", ""] + contrast_table(rows)
    if args.notes:
        lines += ["", Path(args.notes).read_text().rstrip()]
    lines += ["", "## The paper's numbers (checked against its Table 2 and Table 3)", "",
              "mAcc %, HDD, per scenario (crossing vehicle / crossing pedestrian / parked vehicle / congestion). "
              "Copied from the paper's LaTeX source; not comparable with ours (real data, detected boxes, "
              "InceptionResNet-V2 at 299×299 from ImageNet), shown so that each claim below can be checked.", "",
              "| Table 2 row (driving model / mask / training with intervention) | CV | CP | PV | C |",
              "| --- | --- | --- | --- | --- |"]
    lines += [f"| {k} | " + " | ".join(f"{v:.1f}" for v in vals_) + " |" for k, vals_ in PAPER_TABLE2.items()]
    lines += ["", "| Table 3 method | CV | CP | PV | C |", "| --- | --- | --- | --- | --- |"]
    lines += [f"| {k} | " + " | ".join(f"{v:.1f}" for v in vals_) + " |" for k, vals_ in PAPER_TABLE3.items()]
    t2 = PAPER_TABLE2
    final = t2["Partial CNN + Object / Conv / TwI (the paper's model)"]
    no_twi = t2["Partial CNN + Object / Conv / no TwI"]
    lines += ["", "What the tables say, checked cell by cell:",
              f"- The paper's model (last Table 2 row) is best in crossing vehicle, crossing pedestrian and parked "
              f"vehicle and second in congestion ({final[3]:.1f}, behind Partial CNN / RGB / TwI at "
              f"{t2['Partial CNN / RGB / TwI'][3]:.1f}). Its Acc@0.5 is "
              + " / ".join(f"{v:.1f}" for v in PAPER_TABLE2_ACC50_FINAL) + ".",
              "- With the object branch, training with intervention raises mAcc in every scenario: "
              + ", ".join(f"{a:.1f} → {b:.1f}" for a, b in zip(no_twi, final)) + ". For the partial CNN alone it "
              "does not always help (conv mask: crossing vehicle 33.6 → 38.5 and pedestrian 16.2 → 19.3 up, parked "
              "vehicle 29.5 → 28.8 and congestion 78.0 → 77.3 down).",
              "- Convolution vs RGB mask, with training with intervention: conv higher for crossing vehicle "
              "(38.5 vs 36.2) and crossing pedestrian (19.3 vs 13.5), RGB higher for parked vehicle (32.4 vs 28.8) "
              "and congestion (82.6 vs 77.3) — the paper's text. Without it the conv mask is at least as high in "
              "all four (33.6/33.5, 16.2/16.2, 29.5/29.0, 78.0/73.7).",
              "- Table 3: the object-level attention selector (36.5 / 21.2 / 20.1 / 8.9) and pixel-level attention "
              "+ causality test (41.9 / 21.5 / 34.6 / 62.7) are below the paper's model everywhere; random "
              "selection is 15.1 / 7.1 / 6.4 / 5.5 (mAcc against detections, not our top-1 expectation).", ""]
    Path(args.out).write_text("\n".join(lines) + "\n")


def table2_ours(cmp_dir: Path) -> list[str]:
    """Our retrained Table 2 rows beside the paper's (test split; the paper's numbers are HDD
    mAcc against detections, so compare directions, not levels). Each row names its supervision
    (issue 28): the paper's TwI is weakly supervised (go/stop only), ours simulator-supervised
    except the weakly supervised row of the last paper row, trained at the same recipe."""
    table = TABLE2_OURS + [TABLE2_WEAK]
    evals = {stem: json.loads((cmp_dir / f"{stem}.test.eval.json").read_text())
             for _, stem, _ in table if (cmp_dir / f"{stem}.test.eval.json").exists()}
    assert all(ev["split"] == "test" for ev in evals.values())
    rows = [(label, stem, paper) for label, stem, paper in table if stem in evals]
    if not rows:
        return []

    def config(stem: str) -> dict | None:
        # An RGB row is its Conv row's model (one training, two operators).
        cfg = cmp_dir / stem.removesuffix("_rgb") / "config.json"
        return json.loads(cfg.read_text()) if cfg.exists() else None

    def mean(stem: str) -> float | None:
        if stem not in evals:
            return None
        return sum(evals[stem]["risk"][sc]["macc"] for sc in PAPER_SCENARIOS) / 4

    out = ["", "## Test split: the paper's Table 2 ablation, retrained at the constant-rate recipe", "",
           "Each of our rows is a run above (same data, 2797 steps, seed 0, AdamW 0.01 at a constant learning rate; box geometry only where "
           "there is an object branch for it to join); TwI is training with intervention, and each row says under "
           f"which supervision: **{SIMULATOR}** (`--scheme counterfactual`: the simulator's re-runs say which "
           "removal frees the ego, which real footage cannot say) or **" + WEAK + "** (the paper's setting: "
           "a row without TwI, or the leak-free `matched` holes). The paper's TwI rows are weakly supervised; of our TwI "
           "rows only the last is, the others were not retrained weakly supervised at this budget. An RGB row is its "
           "Conv row's model scored with the RGB mask (one training, two "
           "operators, as in the paper). mAcc %, CV / CP / PV / C, ours then the paper's (HDD: compare "
           "directions, not levels). Rows not listed were not retrained here.", "",
           "| row | supervision | ours CV | CP | PV | C | mean | the paper's CV / CP / PV / C |",
           "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for label, stem, paper in rows:
        ev = evals[stem]["risk"]
        ours = [ev[sc]["macc"] for sc in PAPER_SCENARIOS]
        theirs = " / ".join(f"{v:.1f}" for v in PAPER_TABLE2[paper]) if paper else "–"
        words = supervision(config(stem)) or "supervision not recorded"
        out.append(f"| {label} | {words} | " + " | ".join(pct(v) for v in ours) + f" | {pct(sum(ours) / 4)} | {theirs} |")
    no_twi, weak, sim = mean("no_twi_adamw_geo"), mean(TABLE2_WEAK[1]), mean("cf_adamw_geo")
    if None not in (no_twi, weak, sim):
        # Differences of the printed (rounded) means, so the sentence adds up as read.
        no_twi, weak, sim = (round(100 * v, 1) for v in (no_twi, weak, sim))
        out += ["", f"With the object branch, at one budget and one seed (no interval): no TwI {no_twi:.1f}, weakly "
                    f"supervised TwI {weak:.1f}, simulator-supervised TwI {sim:.1f} mean mAcc. Of the "
                    f"{sim - no_twi:.1f} points TwI adds, {weak - no_twi:.1f} come with the paper's "
                    f"go/stop supervision and {sim - weak:.1f} from the simulator's counterfactual records."]
    return out

if __name__ == "__main__":
    main()
