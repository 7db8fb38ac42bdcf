import json

import numpy as np
import onnxruntime as ort
import torch

from causeway_train.__main__ import main
from causeway_train.batches import WindowSet, cache_frames, collate, normalise
from causeway_train.dataset import read_dataset
from causeway_train.train import load_run
from tiny_dataset import write_tiny_dataset

TINY_FLAGS = ["--input-width", "64", "--input-height", "32", "--width", "8", "--blocks", "1,1,1", "--hidden", "12",
              "--roi-size", "4", "--roi-channels", "5"]


def test_a_tiny_run_trains_exports_and_evaluates_end_to_end(tiny_dataset, tmp_path, capsys):
    run, out = tmp_path / "run", tmp_path / "export"
    assert main(["train", "--data", str(tiny_dataset), "--out", str(run), "--epochs", "2", "--batch-size", "4",
                 "--log-every", "1", *TINY_FLAGS]) == 0
    config = json.loads((run / "config.json").read_text())
    assert config["variant"] == "partial_cnn_object" and config["intervention"] is True
    assert config["model"]["input_width"] == 64 and config["data"]["clips"] == {"train": 6, "val": 2}
    log = [json.loads(line) for line in (run / "log.jsonl").read_text().splitlines()]
    assert [r["epoch"] for r in log if r["kind"] == "epoch"] == [0, 1]
    assert all(np.isfinite(r["loss"]) for r in log if r["kind"] == "step")
    metrics = json.loads((run / "metrics.json").read_text())
    assert 0 <= metrics["val"]["go_stop"]["all"]["accuracy"] <= 1
    assert metrics["val"]["risk"]["all"]["windows"] > 0

    assert main(["export", "--run", str(run), "--out-dir", str(out), "--name", "tiny-v1", "--no-split"]) == 0
    card = json.loads((out / "tiny-v1.card.json").read_text())
    assert card["training_command"].startswith("python -m causeway_train train --data")
    assert card["metrics"]["val_go_stop_accuracy"] == metrics["val"]["go_stop"]["all"]["accuracy"]
    assert max(card["parity"]["torch_vs_onnxruntime"].values()) <= 1e-4

    # The exported graph answers a real window of the data set as the checkpoint does.
    model, _ = load_run(run)
    ds = read_dataset(tiny_dataset, splits=("val",))
    clips = ds.clips["val"]
    windows = WindowSet(clips, cache_frames(clips, 64, 32, ds.manifest, "decode"), ds.manifest, 3, 64, 32)
    batch = collate([windows[i] for i in range(len(windows))])
    feeds = {"frames": normalise(batch["frames"]), "masks": batch["masks"], "boxes": batch["boxes"],
             "obj_valid": batch["obj_valid"]}
    with torch.no_grad():
        ref = model(*feeds.values()).numpy()
    sess = ort.InferenceSession(str(out / "tiny-v1.onnx"), providers=["CPUExecutionProvider"])
    (got,) = sess.run(None, {k: v.numpy() for k, v in feeds.items()})
    assert np.abs(got - ref).max() <= 1e-4

    capsys.readouterr()
    assert main(["evaluate", "--run", str(run), "--data", str(tiny_dataset), "--split", "val",
                 "--json", str(tmp_path / "eval.json")]) == 0
    evaluated = json.loads((tmp_path / "eval.json").read_text())
    assert evaluated["go_stop"] == metrics["val"]["go_stop"]
    assert evaluated["risk"] == metrics["val"]["risk"]


def test_a_tiny_model_learns_a_trivially_learnable_scene_and_sees_its_cause(tmp_path):
    """In the tiny data the ego stops exactly when the red object reaches the road: a model
    that learns anything must get go/stop nearly right, and removing the red object (and only
    it) must free the ego. Measured: 100 % go/stop, top-1 100 % (random 37.5 %), ΔP(go) +0.63
    for the cause against -0.005 for a bystander, in ~4 s."""
    data = write_tiny_dataset(tmp_path / "data", clips=40, frames=6, seed=5)
    run = tmp_path / "run"
    assert main(["train", "--data", str(data), "--out", str(run), "--epochs", "6", "--batch-size", "8",
                 "--scheme", "matched", "--threads", "1", *TINY_FLAGS]) == 0
    val = json.loads((run / "metrics.json").read_text())["val"]
    assert val["go_stop"]["all"]["accuracy"] >= 0.9
    risk, contrast = val["risk"]["all"], val["contrast"]["all"]
    assert risk["windows"] >= 10 and risk["top1"] >= 0.8 > risk["random_top1"]
    assert contrast["d_risk"] > 0.3
    assert abs(contrast["d_nonrisk"]) < 0.1 and abs(contrast["d_background"]) < 0.1
    # The breakdown by the cause's height partitions the samples: every sample's cause has a
    # box in its last frame, so the buckets add up to the windows and to the top-1.
    by_height = risk["top1_by_height"]
    assert set(by_height) <= {"<8", "8-16", "16-32", ">=32"}
    assert sum(b["windows"] for b in by_height.values()) == risk["windows"]
    hits = sum(b["top1"] * b["windows"] for b in by_height.values())
    assert abs(hits / risk["windows"] - risk["top1"]) < 1e-9
    # The model-free largest-box pick is broken down over the same samples, bucket for bucket.
    largest = val["risk_largest_box"]["all"]["top1_by_height"]
    assert {b: v["windows"] for b, v in largest.items()} == {b: v["windows"] for b, v in by_height.items()}


def test_a_cause_falls_in_the_height_bucket_its_box_height_names():
    from causeway_train.evaluate import height_bucket

    assert [height_bucket(h) for h in (0.5, 7.99, 8, 15.9, 16, 31.9, 32, 170)] == \
        ["<8", "<8", "8-16", "8-16", "16-32", "16-32", ">=32", ">=32"]


def test_training_is_deterministic_for_a_seed(tiny_dataset, tmp_path):
    """Two runs with one seed give the same losses and bit-identical weights (the intervention
    draws are seeded per (seed, epoch, window), the loader by the seed)."""
    from safetensors.torch import load_file

    runs = []
    for name in ("a", "b"):
        run = tmp_path / name
        assert main(["train", "--data", str(tiny_dataset), "--out", str(run), "--epochs", "2", "--batch-size", "4",
                     "--log-every", "1", "--scheme", "counterfactual", "--threads", "1", *TINY_FLAGS]) == 0
        log = [json.loads(line) for line in (run / "log.jsonl").read_text().splitlines()]
        runs.append(([r["loss"] for r in log if r["kind"] == "step"], load_file(str(run / "model.safetensors"))))
    (loss_a, w_a), (loss_b, w_b) = runs
    assert loss_a == loss_b and len(loss_a) > 0
    assert w_a.keys() == w_b.keys() and all(torch.equal(w_a[k], w_b[k]) for k in w_a)


def test_max_steps_stops_training_after_that_many_optimiser_steps(tiny_dataset, tmp_path):
    run = tmp_path / "capped"
    assert main(["train", "--data", str(tiny_dataset), "--out", str(run), "--epochs", "5", "--batch-size", "4",
                 "--max-steps", "3", "--threads", "1", *TINY_FLAGS]) == 0
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["steps"] == 3 and metrics["stopped_early"] and metrics["epochs"] == 1


def test_every_model_flag_and_the_optimizer_reach_the_run_config(tiny_dataset, tmp_path):
    """A flag that argparse accepts but `train` drops trains another model than the one asked
    for (it happened: --geometry was parsed and not applied)."""
    from causeway_train.__main__ import MODEL_OVERRIDES

    run = tmp_path / "run"
    values = {"input-width": "64", "input-height": "32", "frames": "2", "width": "8", "hidden": "12",
              "roi-size": "4", "roi-channels": "5", "dropout": "0.25", "roi-stage": "0", "geometry": "6"}
    assert set(values) == {name for name, _ in MODEL_OVERRIDES}
    flags = [part for name, v in values.items() for part in (f"--{name}", v)]
    assert main(["train", "--data", str(tiny_dataset), "--out", str(run), "--epochs", "1", "--max-steps", "1",
                 "--batch-size", "4", "--blocks", "1,1,1", "--optimizer", "adamw", "--weight-decay", "0.01",
                 *flags]) == 0
    config = json.loads((run / "config.json").read_text())
    for name, kind in MODEL_OVERRIDES:
        assert config["model"][name.replace("-", "_")] == kind(values[name]), name
    assert config["model"]["blocks"] == [1, 1, 1]
    assert config["training"]["optimizer"] == "adamw" and config["training"]["weight_decay"] == 0.01


def test_the_pixel_attention_baseline_trains_and_tests_only_the_objects_it_attends(tmp_path):
    """Kim & Canny's baseline as the paper re-implements it: trained end to end without
    intervention, then each window's attended objects (and only those) are masked out of the
    RGB input in turn; the scene's cause frees the ego."""
    from causeway_train.evaluate import causality_tested, evaluate, intervene, risk_samples

    data = write_tiny_dataset(tmp_path / "data", clips=40, frames=6, seed=5)
    run = tmp_path / "run"
    assert main(["train", "--data", str(data), "--out", str(run), "--variant", "pixel_attention", "--epochs", "6",
                 "--batch-size", "8", "--threads", "1", *TINY_FLAGS]) == 0
    config = json.loads((run / "config.json").read_text())
    assert config["intervention"] is False and config["model"]["aggregation"] == "pixel"
    val = json.loads((run / "metrics.json").read_text())["val"]
    assert val["mask_mode"] == "rgb"
    risk = val["risk"]["all"]
    assert val["go_stop"]["all"]["accuracy"] >= 0.9
    assert risk["top1"] >= 0.8 > risk["random_top1"] and val["contrast"]["all"]["d_risk"] > 0.3

    model, _ = load_run(run)
    ds = read_dataset(data, splits=("val",))
    clips = ds.clips["val"]
    windows = WindowSet(clips, cache_frames(clips, 64, 32, ds.manifest, "decode"), ds.manifest, 3, 64, 32)
    rows = {(r["clip"], r["end_frame"]): r for r in evaluate(model, windows, "cpu", keep_windows=True)["windows"]}
    samples = risk_samples(windows)
    assert samples
    for i in samples:
        w = windows.windows[i]
        tested = causality_tested(model, windows, i, "cpu")
        row = rows[(windows.clips[w.clip].id, w.end)]
        assert set(row["scores"]) == {w.track_ids[k] for k in range(len(w.track_ids)) if tested[k]}
        # Its factual P(go) comes from the pass that gives the attention maps: the same number
        # as the batched intervention call's factual entry.
        assert abs(row["factual_p_go"] - float(intervene(model, windows, i, "cpu", [([], [])], [])[0])) < 1e-5


def test_the_feature_operator_scores_alike_from_one_encoder_pass_and_from_the_pixel_mask(tiny_dataset):
    # evaluate.py removes on features from one encoder pass per window; a graph exported for the
    # feature operator (and the training loop) gets the same removal as a pixel mask. A window's
    # every removal, list-only removal and background hole must score the same both ways.
    from causeway_train.evaluate import _intervene_on_features, _intervene_on_masks
    from causeway_train.model import DrivingModel, ModelConfig
    from causeway_train.variants import VARIANTS

    torch.manual_seed(0)
    cfg = ModelConfig(input_width=64, input_height=32, width=8, blocks=(1, 1, 1), hidden=12, roi_size=4,
                      roi_channels=5, geometry=4, **VARIANTS["partial_cnn_object_feature"].model)
    model = DrivingModel(cfg).eval()
    ds = read_dataset(tiny_dataset, splits=("val",))
    clips = ds.clips["val"]
    windows = WindowSet(clips, cache_frames(clips, 64, 32, ds.manifest, "decode"), ds.manifest, 3, 64, 32)
    compared, spread = 0, 0.0
    for i, w in enumerate(windows.windows):
        n = len(w.track_ids)
        if n == 0:
            continue
        removals = [([], [])] + [([k], [k]) for k in range(n)] + [([], [0]), ([0], [])]
        hole = windows.scaled_boxes(w)[:, 0] + np.array([3.0, 2.0, 3.0, 2.0], dtype=np.float32)
        by_features = _intervene_on_features(model, windows, i, "cpu", removals, [hole])
        by_masks = _intervene_on_masks(model, windows, i, "cpu", removals, [hole])
        np.testing.assert_allclose(by_features, by_masks, rtol=0, atol=1e-5)
        compared, spread = compared + 1, max(spread, float(np.ptp(by_features)))
    assert compared >= 3 and spread > 1e-4  # the removals did change the answer


def test_a_cosine_schedule_decays_the_learning_rate_to_zero_over_the_planned_steps(tiny_dataset, tmp_path):
    run = tmp_path / "cosine"
    assert main(["train", "--data", str(tiny_dataset), "--out", str(run), "--epochs", "5", "--batch-size", "4",
                 "--max-steps", "6", "--log-every", "1", "--lr", "0.001", "--lr-schedule", "cosine",
                 "--threads", "1", *TINY_FLAGS]) == 0
    rates = [r["lr"] for r in map(json.loads, (run / "log.jsonl").read_text().splitlines()) if r["kind"] == "step"]
    assert len(rates) == 6
    assert all(a > b for a, b in zip(rates, rates[1:])), rates  # falls every step
    assert rates[0] < 0.001 and rates[-1] < 1e-9  # stepped after each update, zero at the budget's end
    assert json.loads((run / "config.json").read_text())["training"]["lr_schedule"] == "cosine"


def test_an_oversampled_scenario_is_drawn_more_often_and_an_unknown_one_is_refused(tiny_dataset, tmp_path):
    from causeway_train.train import TrainConfig, window_weights

    ds = read_dataset(str(tiny_dataset), splits=("train",))
    clips = ds.clips["train"]
    windows = WindowSet(clips, cache_frames(clips, 64, 32, ds.manifest, "decode"), ds.manifest, 3, 64, 32)
    weighted = clips[0].scenario
    w = window_weights(windows, TrainConfig(data="", out="", scenario_weight={weighted: 3.0}))
    of = np.array([clips[x.clip].scenario == weighted for x in windows.windows])
    assert of.any() and (~of).any()
    assert (w[of] == 3.0).all() and (w[~of] == 1.0).all()
    try:
        window_weights(windows, TrainConfig(data="", out="", scenario_weight={"no_such_scene": 2.0}))
    except ValueError as e:
        assert "no_such_scene" in str(e)
    else:
        raise AssertionError("an unknown scenario name was accepted")
