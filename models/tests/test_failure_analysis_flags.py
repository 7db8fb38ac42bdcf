"""The failure-analysis script flags windows by the same one rule as the evaluator.

`models/scripts/failure_analysis.py` keeps its own copy of the flag rule (it reads the store
with the standard library only), so this test holds that copy to
`causeway_train.evaluate.flagged_object` on random windows, ties and NaNs included.
"""

from __future__ import annotations

import importlib.util
import math
import random
from pathlib import Path

from causeway_train.evaluate import flagged_object

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "failure_analysis.py"


def load_script():
    spec = importlib.util.spec_from_file_location("failure_analysis", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_script_flags_as_the_evaluator_does():
    script = load_script()
    rng = random.Random(24)
    grid = [0.1, 0.5, 0.50001, 0.7, 0.9, math.nan]
    disagreements = []
    for _ in range(5000):
        factual = rng.choice(grid[:-1])
        removals = {rng.randrange(12): rng.choice(grid) for _ in range(rng.randrange(1, 6))}
        if script.flagged_track(factual, removals) != flagged_object(factual, removals):
            disagreements.append((factual, removals))
    assert not disagreements, disagreements[:5]


def test_only_the_top_removal_is_flagged():
    script = load_script()
    # Two removals reach go; only the higher one is flagged (before issue 24 both were).
    assert script.flagged_track(0.2, {4: 0.6, 7: 0.8}) == 7
    assert script.flagged_track(0.2, {4: 0.8, 7: 0.8}) == 4  # ties to the lower id
    assert script.flagged_track(0.6, {4: 0.9}) is None  # the factual pass already says go
