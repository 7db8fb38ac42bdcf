"""models/RESULTS.md (benchmark v3's scoreboard) is generated, and its bars are computed: the
committed file must be what the generator writes from the committed spec and scorings (so no
number in it was typed in or left stale), every verdict must follow the issue's rule, and a
spec naming a model no scoring has is refused by name."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "models" / "scripts" / "make_results_v3.py"
SPEC = REPO / "models" / "results" / "v3" / "results-spec.json"
sys.path.insert(0, str(SCRIPT.parent))
import make_results_v3 as results  # noqa: E402

HDD = results.HDD


def test_the_committed_results_are_what_the_generator_writes(tmp_path):
    out = tmp_path / "RESULTS.md"
    subprocess.run([sys.executable, str(SCRIPT), "--spec", str(SPEC.relative_to(REPO)), "--out", str(out)],
                   cwd=REPO, check=True, capture_output=True)
    committed = (REPO / "models" / "RESULTS.md").read_text()
    # The header names the output path it was run with; everything else must match.
    written = out.read_text().replace(str(out), "models/RESULTS.md")
    assert written == committed, "models/RESULTS.md is stale or hand-edited: regenerate it (its header says how)"


def _cell(macc, lo=None, hi=None, go_stop=0.95, d_risk=0.3, d_nonrisk=0.03):
    lo = macc - 0.03 if lo is None else lo
    hi = macc + 0.03 if hi is None else hi
    return {"macc": macc, "go_stop_accuracy": go_stop, "d_risk": d_risk, "d_nonrisk": d_nonrisk,
            "coverage": 0.5, "ci95": {"macc": [lo, hi]},
            "counts": {"go_stop_windows": 100, "go_stop_correct": round(100 * go_stop)}}


def _method(name, maccs, kind="intervention", fa=0.05, oracle=False, **cell):
    scenarios = {s: _cell(m, **cell) for s, m in zip(HDD, maccs)}
    scenarios["stop_no_object"] = {"false_alarm": fa, "ci95": {"false_alarm": [fa - 0.02, fa + 0.02]},
                                   "counts": {"go_stop_windows": 50, "go_stop_correct": 45}}
    return {"method": f"{name} conv-mask" if kind == "intervention" else name, "kind": kind,
            "oracle_state": oracle, "supervision": "simulator-supervised (counterfactual records)",
            "scenarios": scenarios}


def _write(tmp_path, methods, recipes=None):
    table = {"dataset": "sealed", "split": "test", "scenarios": HDD + ["stop_no_object"],
             "clips": {s: 100 for s in HDD + ["stop_no_object"]}, "methods": methods}
    (tmp_path / "sealed.json").write_text(json.dumps(table))
    spec = {"title": "t", "sealed": ["sealed.json"],
            "recipes": recipes or [{"key": "ref", "label": "ref", "methods": ["model"]},
                                   {"key": "rev", "label": "rev", "methods": ["reviewed"]},
                                   {"key": "box", "label": "box", "methods": ["boxes"]}],
            "bars": {"shipped": "model", "box_only": ["box"], "simulator_supervised": "ref",
                     "reviewed_100": "rev"}}
    return results.Report(spec, tmp_path)


def _bar_rows(report):
    report.bars()
    return {line.split(" | ")[0].lstrip("| "): line for line in report.lines if line.startswith("| ")}


def test_each_scenario_needs_ten_points_and_an_interval_above_the_best_baseline(tmp_path):
    model = _method("model", [0.70, 0.60, 0.70, 0.70])
    # CV: 12 points over the best baseline, interval low end above it → met.
    # CP: 12 points over, but the interval reaches below the baseline → missed.
    model["scenarios"]["crossing_pedestrian"]["ci95"]["macc"] = [0.47, 0.70]
    boxes = _method("boxes", [0.58, 0.48, 0.65, 0.50])
    rule = _method("lowest", [0.30, 0.30, 0.62, 0.30], kind="baseline")
    oracle = _method("ttc", [0.99, 0.99, 0.99, 0.99], kind="baseline", oracle=True)
    rows = _bar_rows(_write(tmp_path, [model, _method("reviewed", [0.6] * 4), boxes, rule, oracle]))
    cv = next(v for k, v in rows.items() if k.startswith("CV"))
    cp = next(v for k, v in rows.items() if k.startswith("CP"))
    pv = next(v for k, v in rows.items() if k.startswith("PV"))
    assert "`boxes` 58.0" in cv and "met (by 2.0 points)" in cv
    assert "**missed by 1.0 points**" in cp  # the interval's low end 47 is 1 below the baseline's 48
    assert "`boxes` 65.0" in pv and "**missed by 5.0 points**" in pv
    assert not any("ttc" in v for v in rows.values()), "an oracle-state rule is not a baseline the bar counts"


def test_near_a_ceiling_being_within_two_points_is_enough(tmp_path):
    model = _method("model", [0.70, 0.70, 0.70, 0.975])
    centre = _method("centre", [0.01, 0.2, 0.2, 1.0], kind="baseline")
    rows = _bar_rows(_write(tmp_path, [model, _method("reviewed", [0.6] * 4), _method("boxes", [0.5] * 4), centre]))
    c = next(v for k, v in rows.items() if k.startswith("C:"))
    assert "within 2.0 of it" in c and "`centre` 100.0" in c and "**missed by 0.5 points**" in c


def test_reviewed_bar_compares_recipe_means_over_seeds(tmp_path):
    methods = [_method("model", [0.7] * 4), _method("model-s2", [0.6] * 4),
               _method("reviewed", [0.62] * 4), _method("boxes", [0.5] * 4)]
    recipes = [{"key": "ref", "label": "ref", "methods": ["model", "model-s2"]},
               {"key": "rev", "label": "rev", "methods": ["reviewed"]},
               {"key": "box", "label": "box", "methods": ["boxes"]}]
    rows = _bar_rows(_write(tmp_path, methods, recipes))
    reviewed = next(v for k, v in rows.items() if k.startswith("weakly supervised + 100"))
    # The reference recipe's mean over its two seeds is 65.0, so the bar is 60.0: met by 2.0.
    assert "65.0 ± 7.1 (2 seeds)" in reviewed and "needs 60.0" in reviewed and "met (by 2.0 points)" in reviewed


def test_a_bystander_that_does_not_move_p_go_gets_no_ratio():
    assert results.contrast_text(0.2, 0.04) == "5.0×"
    assert results.contrast_text(0.012, -0.013) == "+0.012 vs -0.013"


def test_a_recipe_naming_an_unscored_model_is_refused_by_name(tmp_path):
    with pytest.raises(SystemExit, match="recipe 'ref': no scoring has model-s9"):
        _write(tmp_path, [_method("model", [0.7] * 4), _method("reviewed", [0.6] * 4), _method("boxes", [0.5] * 4)],
               [{"key": "ref", "label": "ref", "methods": ["model", "model-s9"]},
                {"key": "rev", "label": "rev", "methods": ["reviewed"]},
                {"key": "box", "label": "box", "methods": ["boxes"]}])


def test_scorings_of_different_sets_are_refused(tmp_path):
    report = _write(tmp_path, [_method("model", [0.7] * 4), _method("reviewed", [0.6] * 4), _method("boxes", [0.5] * 4)])
    other = json.loads((tmp_path / "sealed.json").read_text())
    other["clips"]["congestion"] = 99
    (tmp_path / "other.json").write_text(json.dumps(other))
    with pytest.raises(SystemExit, match="scores another set"):
        results.merge([tmp_path / "sealed.json", tmp_path / "other.json"])
    assert report.methods
