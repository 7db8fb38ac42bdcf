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
part of the evaluate JSON; `clips/*/clip.json` are the clips (minified, frames not kept)."""

import json
from pathlib import Path

import pytest

from causeway_train.dataset import STOP, read_dataset
from causeway_train.evaluate import acc_tally, is_risk_sample

FIXTURE = Path(__file__).parent / "fixtures" / "parity"


@pytest.fixture(scope="module")
def fixture():
    ds = read_dataset(FIXTURE, splits=("test",))
    stored = json.loads((FIXTURE / "results.json").read_text())
    results = {(w["clip"], w["end_frame"]): {int(k): v for k, v in w["scores"].items()} for w in stored["windows"]}
    rust = json.loads((FIXTURE / "rust_evaluate.json").read_text())
    return ds.clips["test"], results, rust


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
