"""Python counts risk-identification samples and Acc_θ as `causeway evaluate` does
(docs/metrics.md). Fixture `fixtures/parity/` (how it was made):

    causeway simulate --out /tmp/bench-v1 --clips 700 --seed 7          # the simulator at 36513d2
    # a data set of ten of its test clips, two per object scenario, chosen for having labelled stop
    # windows whose risk track is absent from the last frame (clip-00544 … clip-00692)
    causeway import /tmp/parity-ds --db /tmp/parity.db
    causeway infer --db /tmp/parity.db --model models/causeway-synth-v1.onnx   # conv-mask
    causeway evaluate --db /tmp/parity.db --split test --json

`results.json` is every stored result row (clip, window end, removed track, P(go)) grouped per
window, read from the `results` table; `rust_evaluate.json` keeps the intervention method's Acc
part of the evaluate JSON; `clips/*/clip.json` are the clips (minified, frames not kept).

Its `flags` and `flags_without_risk_sets` blocks (F1 with its counts, coverage, the false-alarm
rate) are what `core/src/metrics.rs` (`metrics::evaluate`, `FlagRule::Intervention`, the
metrics `causeway evaluate` calls) computes from `results.json` under the one flag rule of
issue 24; `core/tests/metrics_python_parity.rs` recomputes and asserts them
(`cargo test -p causeway-core --test metrics_python_parity`; `CAUSEWAY_PARITY_PRINT=1` prints
them). The fixture's clips all have a risk object, so the false alarms are counted on the same
clips and stored results with the risk sets emptied (the second block), on both sides."""

import dataclasses
import json
from pathlib import Path

import pytest

import causeway_train.evaluate as evaluation
from causeway_train.dataset import STOP, read_dataset
from causeway_train.evaluate import acc_tally, flag_tally, is_risk_sample

FIXTURE = Path(__file__).parent / "fixtures" / "parity"


@pytest.fixture(scope="module")
def fixture():
    ds = read_dataset(FIXTURE, splits=("test",))
    stored = json.loads((FIXTURE / "results.json").read_text())
    results = {(w["clip"], w["end_frame"]): {int(k): v for k, v in w["scores"].items()} for w in stored["windows"]}
    rust = json.loads((FIXTURE / "rust_evaluate.json").read_text())
    return ds.clips["test"], results, rust


@pytest.fixture(scope="module")
def factual():
    stored = json.loads((FIXTURE / "results.json").read_text())
    return {(w["clip"], w["end_frame"]): w["factual_p_go"] for w in stored["windows"]}


FLAG_KEYS = ("samples", "named", "true_positives", "false_positives", "false_negatives", "fa_windows",
             "fa_flagged", "f1", "false_alarm", "coverage")


def _assert_flags_equal(python: dict, rust: dict, what: str) -> None:
    assert set(python) - {"all"} == set(rust), what
    for scenario, want in rust.items():
        for key in FLAG_KEYS:
            got = python[scenario][key]
            if want[key] is None:
                assert got is None, (what, scenario, key, got)
            else:
                assert got == pytest.approx(want[key], abs=1e-12), (what, scenario, key, got, want[key])


def _without_risk_sets(clips):
    return [dataclasses.replace(c, risk_objects=[]) for c in clips]


def test_python_acc_equals_causeway_evaluate_on_the_same_stored_results(fixture):
    clips, results, rust = fixture
    python = acc_tally(clips, results, rust["window_len"])
    assert set(python) - {"all"} == set(rust["scenarios"])
    for scenario, want in rust["scenarios"].items():
        got = python[scenario]
        assert got["samples"] == want["samples"], scenario
        assert got["correct"] == want["correct"], scenario
        for key in ("acc_50", "acc_75", "macc"):
            assert got[key] == pytest.approx(want[key], abs=1e-12), (scenario, key)


def test_the_fixture_holds_stop_windows_the_old_python_rule_counted(fixture):
    """Without such windows the test above could not tell the two rules apart."""
    clips, _, rust = fixture
    t = rust["window_len"]
    old_only = 0
    for clip in clips:
        lw = clip.labelled_window
        for end in range(t - 1, len(clip.images)):
            old = clip.behaviours[end] == STOP and bool(clip.risk_objects) and lw is not None and lw[0] <= end <= lw[1]
            old_only += old and not is_risk_sample(clip, end)
    assert old_only >= 5


def test_python_preprocessing_gives_the_rust_engines_scores_on_real_frames(fixture):
    """The same graph fed by Python's preprocessing (PIL JPEG decode, PIL bilinear resize; the
    training and evaluation path) and by the Rust engine (`causeway infer`, stored in
    engine_clip-00544.json, made by `models/scripts/make_engine_fixture.py`: the fixture imported
    with only clip-00544 in its test split, then `causeway infer --model
    models/causeway-synth-v2.onnx`) on clip-00544's real frames. The
    engine resizes exactly as Pillow does (server/src/engine/resample.rs, tested bit-exact), so
    the only difference left is the JPEG decoder (the `image` crate's against libjpeg-turbo:
    ±1 on well under 1 % of the pixels). Measured with causeway-synth-v2: max |ΔP(go)| 0.0024, mean 0.0006
    (causeway-synth-v1: 0.0031 and 0.0004; with the
    engine's old f32 triangle resize it was 0.054 and 0.0045 on this clip); the same top-1 in every window."""
    import numpy as np
    import torch

    from causeway_train.batches import WindowSet, cache_frames
    from causeway_train.evaluate import intervene
    from causeway_train.onnx_model import OnnxModel

    clips, _, _ = fixture
    clip = [c for c in clips if c.id == "clip-00544"]
    stored = json.loads((FIXTURE / "engine_clip-00544.json").read_text())
    engine = {w["end_frame"]: {int(k): v for k, v in w["scores"].items()} for w in stored["windows"]}
    ds = read_dataset(FIXTURE, splits=("test",))
    model = OnnxModel(Path(__file__).parents[1] / "causeway-synth-v2.onnx")
    ws = WindowSet(clip, cache_frames(clip, 160, 96, ds.manifest, "decode"), ds.manifest, 3, 160, 96)
    diffs = []
    for i, w in enumerate(ws.windows):
        n = len(w.track_ids)
        p = intervene(model, ws, i, torch.device("cpu"), [([k], [k]) for k in range(n)], [])
        rust = engine[w.end]
        assert set(rust) == set(w.track_ids)  # the same candidate objects
        diffs += [abs(float(p[k]) - rust[t]) for k, t in enumerate(w.track_ids)]
        if n > 1:
            top_rust = max(sorted(rust), key=lambda t: rust[t])
            assert w.track_ids[int(np.argmax(p))] == top_rust, w.end
    print(f"max |dP(go)| {max(diffs):.4f}, mean {float(np.mean(diffs)):.5f}")
    assert max(diffs) <= 0.01 and float(np.mean(diffs)) <= 0.002, (max(diffs), float(np.mean(diffs)))


def test_python_f1_coverage_and_false_alarms_equal_causeway_evaluate_on_the_same_stored_results(fixture, factual):
    """One flag rule (docs/metrics.md, issue 24): the model flags at most its top removal, when
    the factual P(go) ≤ 0.5 and that removal's P(go) > 0.5. Python's F1, its counts, coverage
    and the false-alarm rate equal what core/src/metrics.rs computes from the same results."""
    clips, results, rust = fixture
    t = rust["window_len"]
    _assert_flags_equal(flag_tally(clips, results, factual, t), rust["flags"], "flags")
    _assert_flags_equal(flag_tally(_without_risk_sets(clips), results, factual, t),
                        rust["flags_without_risk_sets"], "flags_without_risk_sets")
    # Defined where they should be, so the comparison above is not of Nones.
    assert all(rust["flags"][s]["f1"] is not None for s in rust["flags"])
    assert any(v["false_alarm"] for v in rust["flags_without_risk_sets"].values())


def test_the_old_every_go_removal_rule_gives_other_f1_than_causeway_evaluate(fixture, factual):
    """Before issue 24 every removal that reached go (with a factual stop) was flagged. Counted
    that way, F1 differs from Rust's on this fixture, so the parity test above can tell the
    rules apart. (The false-alarm rate cannot differ: some removal reaches go exactly when the
    top one does.)"""
    clips, results, rust = fixture
    t = rust["window_len"]
    threshold = evaluation.FLAG_THRESHOLD

    def every_go_removal(factual_p_go, scores):
        if factual_p_go is not None and factual_p_go > threshold:
            return set()
        return {k for k, p in scores.items() if p > threshold}

    old = flag_tally(clips, results, factual, t, flags=every_go_removal)
    with pytest.raises(AssertionError):
        _assert_flags_equal(old, rust["flags"], "flags")
    assert old["all"]["false_positives"] > sum(v["false_positives"] for v in rust["flags"].values())


def test_flagged_object_is_the_abstaining_rule_of_decision_rs():
    """Hand-worked: `decision::abstaining_risk_object` at threshold 0.5."""
    from causeway_train.evaluate import flagged_object

    assert flagged_object(0.6, {1: 0.9}) is None  # the factual pass already says go
    assert flagged_object(0.5, {1: 0.9, 2: 0.95}) == 2  # 0.5 is a stop; only the top is flagged
    assert flagged_object(0.1, {3: 0.7, 1: 0.7}) == 1  # ties to the lower track id
    assert flagged_object(0.1, {1: 0.5, 2: 0.3}) is None  # no removal strictly above 0.5
    assert flagged_object(None, {4: 0.8}) == 4  # a missing factual P(go) does not abstain
    assert flagged_object(0.2, {}) is None
    assert flagged_object(0.2, {1: float("nan"), 2: 0.6}) == 2  # NaN never wins
