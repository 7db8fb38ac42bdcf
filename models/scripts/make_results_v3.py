"""Writes models/RESULTS.md, benchmark v3's scoreboard, from the sealed set's scorings and the
shifted sets' evaluations (every number a `causeway evaluate --json` cell; nothing typed in).

    python models/scripts/make_results_v3.py --spec models/results/v3/results-spec.json \
        --out models/RESULTS.md

Why a spec file and not flags: which sealed scorings there are, which trained models are one
recipe's seeds, and which recipe each of issue 28's bars is about are facts about the
experiments, not about this script; they change when a scoring is added, and the spec is where a
reader checks that no seed was left out. The script only reads and computes:

- every recipe's row is mean ± sd over *all* its listed seeds (sd: n − 1, the seed-to-seed
  spread; a one-seed row says "1 seed" and has no sd);
- each bar's verdict is computed from the cells, with the margin by which it is met or missed;
- a method is taken from the first sealed scoring that has it (later scorings repeat the rules'
  rows unchanged), as `models/results/sealed/summary.py` does.

Benchmark v2's results (the paper's Table 2 ablations under both supervisions) are in
models/RESULTS-v2.md, made by make_results.py.
"""

from __future__ import annotations

import argparse
import functools
import json
import shlex
import statistics
import sys
from pathlib import Path

# The sealed scorings' own table script: its loader and its "point [interval]" cell, so both
# files print a cell the same way.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "results" / "sealed"))
from summary import load as load_evaluation  # noqa: E402
from summary import pct as with_ci  # noqa: E402

HDD = ["crossing_vehicle", "crossing_pedestrian", "parked_vehicle", "congestion"]
SHORT = {"crossing_vehicle": "CV", "crossing_pedestrian": "CP", "parked_vehicle": "PV", "congestion": "C"}
# Issue 28's "Done when", as numbers (fractions, as the JSON holds them).
MARGIN_OVER_BASELINES = 0.10
NEAR_CEILING = 0.90          # a baseline at or above this: be within CEILING_SLACK of it instead
CEILING_SLACK = 0.02
REVIEWED_GAP = 0.05
FALSE_ALARM_BAR = 0.10
GO_STOP_BAR = 0.90
SHIFTED_KEEP = 0.85
SHIFTED_GO_STOP = 0.85
SHIFTED_CONTRAST = 3.0
TINY_RISE = 0.005            # a mean rise of P(go) below this is "does not move it"


@functools.cache
def load_table(path: Path) -> dict:
    """One `causeway evaluate --json` table, read once however many rows are drawn from it."""
    return load_evaluation(path)


def bare(name: str) -> str:
    """`causeway evaluate` names an intervention method after its model and operator."""
    return name.removesuffix(" conv-mask")


def merge(paths: list[Path]) -> tuple[dict, dict[str, dict]]:
    """The sealed scorings as one table: each method from the first scoring that has it."""
    tables = [load_table(p) for p in paths]
    # The first scorings ran before v3 sets were named causeway-sim-v3-seedN: the same seed and
    # clips under an older name. The newest name is the one shown.
    first = dict(tables[0], dataset=tables[-1]["dataset"])
    methods: dict[str, dict] = {}
    for path, t in zip(paths, tables):
        if t["split"] != first["split"] or t["clips"] != first["clips"]:
            raise SystemExit(f"{path}: scores another set than {paths[0]} (split or clips per scenario differ)")
        for m in t["methods"]:
            methods.setdefault(bare(m["method"]), m)
    return first, methods


def supervision(method: dict) -> str:
    sup = method.get("supervision") or "—"
    return sup if isinstance(sup, str) else sup.get("label", json.dumps(sup))


def mean4(method: dict) -> float | None:
    values = [method["scenarios"][s].get("macc") for s in HDD]
    return None if any(v is None for v in values) else sum(values) / 4


def false_alarm(method: dict) -> float | None:
    return method["scenarios"].get("stop_no_object", {}).get("false_alarm")


def go_stop_all(method: dict) -> float | None:
    """Go/stop accuracy over every window of every scenario (pooled counts, not a mean of means)."""
    windows = sum(c["counts"].get("go_stop_windows", 0) for c in method["scenarios"].values())
    correct = sum(c["counts"].get("go_stop_correct", 0) for c in method["scenarios"].values())
    return correct / windows if windows else None


def contrast_text(risk: float | None, bystander: float | None) -> str:
    """The ratio where it means something, else the two rises themselves."""
    if risk is None or bystander is None:
        return "—"
    if bystander < TINY_RISE:
        return f"{risk:+.3f} vs {bystander:+.3f}"
    return f"{risk / bystander:.1f}×"


def cell_contrast(cell: dict) -> str:
    return contrast_text(cell.get("d_risk"), cell.get("d_nonrisk"))


def pct(v: float | None) -> str:
    return "—" if v is None else f"{100 * v:.1f}"


def spread(values: list[float | None], scale: float = 100.0, digits: int = 1) -> str:
    if not values or any(v is None for v in values):
        return "—"
    mean = statistics.fmean(values) * scale
    if len(values) == 1:
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {statistics.stdev(values) * scale:.{digits}f}"


def seeds_text(n: int) -> str:
    return "1 seed" if n == 1 else f"{n} seeds"


def recipe_mean(methods: list[dict], value) -> float | None:
    values = [value(m) for m in methods]
    return None if any(v is None for v in values) else statistics.fmean(values)


def verdict(ok: bool, by: float, unit: str = "points") -> str:
    amount = f"{by:.2f}×" if unit == "×" else f"{by:.1f} {unit}"
    return f"met (by {amount})" if ok else f"**missed by {amount}**"


class Report:
    def __init__(self, spec: dict, root: Path):
        self.spec = spec
        self.root = root
        self.sealed_paths = [root / p for p in spec["sealed"]]
        self.table, self.methods = merge(self.sealed_paths)
        self.recipes = {r["key"]: r for r in spec["recipes"]}
        for r in spec["recipes"]:
            missing = [m for m in r["methods"] if m not in self.methods]
            if missing:
                raise SystemExit(f"recipe {r['key']!r}: no scoring has {', '.join(missing)}")
        self.lines: list[str] = []

    def out(self, *lines: str) -> None:
        self.lines.extend(lines)

    def seeds(self, key: str) -> list[dict]:
        return [self.methods[m] for m in self.recipes[key]["methods"]]

    # -- the sections, in reading order -------------------------------------------------------

    def header(self, command: str) -> None:
        t = self.table
        clips = ", ".join(f"{SHORT.get(s, s)} {t['clips'][s]}" for s in t["scenarios"])
        self.out(
            f"# {self.spec['title']}", "",
            "Generated by `models/scripts/make_results_v3.py` from the sealed set's scorings "
            "(`models/results/sealed/score.sh`: one `causeway evaluate --json` per scoring, every "
            "model scored once) and the shifted sets' evaluations. Do not edit by hand; regenerate with "
            f"`{command}`. Which trained models are one recipe's seeds is in the spec file it names; "
            "every seed trained is listed there, none left out for looking worse.", "",
            f"**The sealed set**: data set `{t['dataset']}`, split `{t['split']}` (benchmark v3, "
            f"`causeway simulate --generator v3 --clips 700 --seed 518207 --test-only`), clips per "
            f"scenario: {clips}. Nothing — recipe, checkpoint, threshold — was chosen from it "
            "([sealed/README.md](results/sealed/README.md): the commands, each scoring's log with every "
            "model's sha256). The learned models were trained on `causeway-sim-v3-seed7` (700 clips, "
            "488 train); the rules fit their thresholds on its train split (`evaluate --fit-on`).", "",
            "**Scoring** ([docs/metrics.md](../docs/metrics.md)): one rule for every method. mAcc per "
            "HDD scenario (crossing vehicle CV, crossing pedestrian CP, parked vehicle PV, "
            "congestion C), never pooled; *mean of 4* is their plain mean; false alarms are the "
            "share of stop_no_object windows where the method names an object; go/stop is over "
            "every window; brackets are clip-bootstrap 95 % intervals (1,000 resamples of clips). "
            "*Cause / bystander* is the mean rise of P(go) when the risk object is removed, over "
            "the rise when another object is: a model that answers for the right reason has it ≫ 1.", "",
            "**Supervision**, named on every learned row: *simulator-supervised (counterfactual "
            "records)* reads the simulator's re-runs, the facts the labels are made of — an upper "
            "bound real footage cannot have; *weakly supervised (go/stop only)* is the paper's "
            "setting; *reviewer-supervised (N reviewed clips)* trains N clips from their reviewed "
            "risk labels and the rest from go/stop.", "")

    def bars(self) -> None:
        spec_bars = self.spec["bars"]
        shipped = self.methods[spec_bars["shipped"]]
        self.out("## Issue 28's bars", "",
                 f"For the shipped model `{spec_bars['shipped']}` ({supervision(shipped)}) unless the row "
                 "names a recipe. *Non-oracle baselines*: every rule that reads only what the model "
                 "reads, and every seed of the box-only learned models (both supervisions).", "",
                 "| bar | measured | verdict |", "|---|---|---|")
        baselines = [m for m in self.methods.values()
                     if (m["kind"] == "baseline" and not m.get("oracle_state")
                         and mean4(m) is not None)]
        baselines += [self.methods[name] for key in spec_bars["box_only"] for name in self.recipes[key]["methods"]]
        for s in HDD:
            cell = shipped["scenarios"][s]
            best = max(baselines, key=lambda m: m["scenarios"][s]["macc"])
            b = best["scenarios"][s]["macc"]
            point, lo = cell["macc"], cell["ci95"]["macc"][0]
            if b >= NEAR_CEILING:
                rule = f"baseline ≥ {pct(NEAR_CEILING)}: within {pct(CEILING_SLACK)} of it"
                slack = point - (b - CEILING_SLACK)
            else:
                rule = f"≥ {pct(MARGIN_OVER_BASELINES)} over it, interval's low end above it"
                # Both halves must hold; the margin is the tighter one's.
                slack = min(point - (b + MARGIN_OVER_BASELINES), lo - b)
            ok, margin = slack >= 0, abs(slack) * 100
            self.out(f"| {SHORT[s]}: beats the best non-oracle baseline ({rule}) | "
                     f"{with_ci(cell, 'macc')} against `{bare(best['method'])}` {pct(b)} | "
                     f"{verdict(ok, margin)} |")
        ref, rev = self.seeds(spec_bars["simulator_supervised"]), self.seeds(spec_bars["reviewed_100"])
        ref_mean, rev_mean = recipe_mean(ref, mean4), recipe_mean(rev, mean4)
        need = ref_mean - REVIEWED_GAP
        self.out(f"| weakly supervised + 100 reviewed clips ≥ simulator-supervised mean − {pct(REVIEWED_GAP)} "
                 f"(recipe means over seeds) | {spread([mean4(m) for m in rev])} ({len(rev)} seeds) against "
                 f"{spread([mean4(m) for m in ref])} ({len(ref)} seeds): needs {pct(need)} | "
                 f"{verdict(rev_mean >= need, abs(rev_mean - need) * 100)} |")
        fa = false_alarm(shipped)
        lowest = min((m for m in self.methods.values() if m["kind"] == "intervention"),
                     key=lambda m: false_alarm(m) if false_alarm(m) is not None else 2.0)
        self.out(f"| stop_no_object false alarms ≤ {pct(FALSE_ALARM_BAR)} % | "
                 f"{with_ci(shipped['scenarios']['stop_no_object'], 'false_alarm')} (lowest of any learned "
                 f"model scored: `{bare(lowest['method'])}` {pct(false_alarm(lowest))}) | "
                 f"{verdict(fa <= FALSE_ALARM_BAR, abs(fa - FALSE_ALARM_BAR) * 100)} |")
        ego = self.methods.get("ego-motion go/stop")
        for s in HDD + [None]:
            acc = go_stop_all(shipped) if s is None else shipped["scenarios"][s]["go_stop_accuracy"]
            rule = (go_stop_all(ego) if s is None else ego["scenarios"][s]["go_stop_accuracy"]) if ego else None
            where = "every window" if s is None else SHORT[s]
            self.out(f"| go/stop ≥ {pct(GO_STOP_BAR)} % ({where}) | {pct(acc)} (ego-motion rule: {pct(rule)}) | "
                     f"{verdict(acc >= GO_STOP_BAR, abs(acc - GO_STOP_BAR) * 100)} |")
        self.out(*self.shifted_rows(spec_bars["shipped"]))
        self.out("")

    def shifted_rows(self, model: str) -> list[str]:
        spec = self.spec.get("shifted")
        if not spec:
            return []
        home = self.shifted_method(spec["in_distribution"], model)
        rows = []
        for s in spec["sets"]:
            m = self.shifted_method(s["json"], model)
            keep = mean4(m) / mean4(home)
            gs = go_stop_all(m)
            # The bar as the issue states it: the cause's rise at least 3x a bystander's.
            missed = [sc for sc in HDD
                      if not m["scenarios"][sc]["d_risk"] >= SHIFTED_CONTRAST * m["scenarios"][sc]["d_nonrisk"]
                      or m["scenarios"][sc]["d_risk"] <= 0]
            rows.append(f"| {s['label']}: ≥ {SHIFTED_KEEP:.2f}× the in-distribution mean | {keep:.2f}× "
                        f"({pct(mean4(m))} against {pct(mean4(home))}) | "
                        f"{verdict(keep >= SHIFTED_KEEP, abs(keep - SHIFTED_KEEP), '×')} |")
            rows.append(f"| {s['label']}: go/stop ≥ {pct(SHIFTED_GO_STOP)} % | {pct(gs)} | "
                        f"{verdict(gs >= SHIFTED_GO_STOP, abs(gs - SHIFTED_GO_STOP) * 100)} |")
            rows.append(f"| {s['label']}: cause / bystander ≥ {SHIFTED_CONTRAST:.0f}× in every HDD scenario | "
                        + ", ".join(f"{SHORT[sc]} {cell_contrast(m['scenarios'][sc])}" for sc in HDD) + " | "
                        + ("met" if not missed else f"**missed in {', '.join(SHORT[sc] for sc in missed)}**")
                        + " |")
        return rows

    def shifted_method(self, path: str, model: str) -> dict:
        table = load_table(self.root / path)
        for m in table["methods"]:
            if bare(m["method"]) == model:
                return m
        raise SystemExit(f"{path}: no method {model!r}")

    def recipe_table(self) -> None:
        self.out("## Every recipe, mean ± sd over its training seeds", "",
                 "The same data, 2,797 optimiser steps and flags for every learned recipe unless its "
                 "row says otherwise (each seed's exact command is in its card). sd is the "
                 "seed-to-seed spread (n − 1) of the seeds' point estimates, not a clip interval; "
                 "one-seed rows have none, and a difference between them smaller than the "
                 "three-seed rows' sd says nothing.", "",
                 "| recipe | supervision | seeds | CV | CP | PV | C | mean of 4 | stop_no_object FA | go/stop | cause / bystander (CV, CP, PV, C) |",
                 "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|")
        for r in self.spec["recipes"]:
            ms = self.seeds(r["key"])
            sups = sorted({supervision(m) for m in ms})
            ratios = ", ".join(
                contrast_text(recipe_mean(ms, lambda m, s=s: m["scenarios"][s]["d_risk"]),
                              recipe_mean(ms, lambda m, s=s: m["scenarios"][s]["d_nonrisk"]))
                for s in HDD)
            self.out(f"| {r['label']} | {'; '.join(sups)} | {len(ms)} | "
                     + " | ".join(spread([m["scenarios"][s]["macc"] for m in ms]) for s in HDD)
                     + f" | **{spread([mean4(m) for m in ms])}** | {spread([false_alarm(m) for m in ms])} | "
                     f"{spread([go_stop_all(m) for m in ms])} | {ratios} |")
        self.out("", "Cause / bystander on a recipe row is the ratio of its seeds' mean rises.", "")

    def learning_curve(self) -> None:
        curve = self.spec.get("learning_curve")
        if not curve:
            return
        self.out("## Learning from reviewers: how many reviewed clips buy how much", "",
                 "The reference recipe's flags with `--scheme reviewed --reviewed-clips N "
                 "--reviewed-seed 0` (nested draws: the 25 are among the 50, …); N = 0 is the weakly "
                 "supervised `matched` scheme, and the last row the simulator's records on every clip. "
                 "Mean of 4 on the sealed set:", "",
                 "| reviewed clips | seeds | mean of 4 | CV | CP | PV | C | stop_no_object FA |",
                 "|---|---:|---:|---:|---:|---:|---:|---:|")
        for point in curve:
            ms = self.seeds(point["recipe"])
            self.out(f"| {point['label']} | {len(ms)} | **{spread([mean4(m) for m in ms])}** | "
                     + " | ".join(spread([m["scenarios"][s]["macc"] for m in ms]) for s in HDD)
                     + f" | {spread([false_alarm(m) for m in ms])} |")
        self.out("")

    def every_model(self) -> None:
        self.out("## Every scored method, with its intervals", "",
                 "| method | supervision | " + " | ".join(SHORT[s] for s in HDD)
                 + " | mean of 4 | stop_no_object FA | go/stop | coverage CV / CP / PV / C |",
                 "|---|---|" + "---:|" * 4 + "---:|---:|---:|---|")
        for name, m in self.methods.items():
            sc = m["scenarios"]
            label = name + (" (oracle state)" if m.get("oracle_state") else "")
            cover = " / ".join(pct(sc[s].get("coverage")) for s in HDD)
            self.out(f"| `{label}` | {supervision(m)} | " + " | ".join(with_ci(sc[s], "macc") for s in HDD)
                     + f" | {pct(mean4(m))} | {with_ci(sc.get('stop_no_object', {}), 'false_alarm')} | "
                     f"{pct(go_stop_all(m))} | {cover} |")
        self.out("", "Oracle-state rules read the simulator's exact positions and speeds, which no "
                 "model here sees; they are a reference, not a baseline the bars count.", "")

    def shifted(self) -> None:
        spec = self.spec.get("shifted")
        if not spec:
            return
        self.out("## Other cameras: the shifted sets", "",
                 "Each set's test split, every model scored by the same `causeway evaluate` "
                 f"([shifted/notes.md](results/shifted/notes.md) has the commands and the sets' "
                 "camera, light and traffic). *× home* is the mean of 4 over the same model's on "
                 f"`{load_table(self.root / spec['in_distribution'])['dataset']}`'s test split (the "
                 "default camera).", "",
                 "| set | model | supervision | mean of 4 | × home | go/stop | cause / bystander (CV, CP, PV, C) |",
                 "|---|---|---|---:|---:|---:|---|")
        for s in [{"label": "default camera (home)", "json": spec["in_distribution"]}] + spec["sets"]:
            for model in spec["models"]:
                m = self.shifted_method(s["json"], model)
                home = self.shifted_method(spec["in_distribution"], model)
                ratios = ", ".join(cell_contrast(m["scenarios"][sc]) for sc in HDD)
                self.out(f"| {s['label']} | `{model}` | {supervision(m)} | {pct(mean4(m))} | "
                         f"{mean4(m) / mean4(home):.2f} | {pct(go_stop_all(m))} | {ratios} |")
        self.out("")

    def notes(self) -> None:
        path = self.spec.get("notes")
        if path:
            self.out((self.root / path).read_text().rstrip(), "")


def main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--spec", type=Path, required=True)
    p.add_argument("--out", type=Path, default=Path("models/RESULTS.md"))
    a = p.parse_args(argv)
    spec = json.loads(a.spec.read_text())
    report = Report(spec, Path.cwd())
    report.header("python models/scripts/make_results_v3.py " + " ".join(shlex.quote(x) for x in argv))
    report.bars()
    report.recipe_table()
    report.learning_curve()
    report.shifted()
    report.every_model()
    report.notes()
    a.out.write_text("\n".join(report.lines).rstrip() + "\n")
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main(sys.argv[1:])
