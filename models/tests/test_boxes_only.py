"""The box-only learned baseline (`causeway_train.boxes_only`, issue 24): its forward shape,
that it reads the boxes and nothing else, that the intervention (drop a box) is the driving
model's object-list removal, and that its ONNX graph is the contract's and matches PyTorch."""

import json
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch

from causeway_train.batches import WindowSet
from causeway_train.boxes_only import BoxesOnlyModel
from causeway_train.dataset import read_dataset
from causeway_train.export import example_inputs, export_graphs, parity, sha256, write_card
from causeway_train.model import ModelConfig, make_model
from causeway_train.train import TrainConfig, load_run, train
from causeway_train.variants import VARIANTS

MODELS_DIR = Path(__file__).resolve().parents[1]
SHIPPED = "causeway-synth-v2-boxes"


def _model(**over) -> BoxesOnlyModel:
    torch.manual_seed(0)
    model = make_model(ModelConfig(**{**VARIANTS["boxes_only"].model, **over}))
    assert isinstance(model, BoxesOnlyModel)
    return model.eval()


def test_forward_gives_two_logits_per_window_for_any_object_count():
    model = _model()
    for b, n in ((1, 0), (2, 1), (3, 7)):
        ex = example_inputs(model, b=b, n=n)
        logits = model(*ex.values())
        assert logits.shape == (b, 2) and torch.isfinite(logits).all()


def test_it_reads_the_boxes_and_never_the_pixels_or_the_mask():
    model = _model()
    ex = example_inputs(model, b=2, n=4)
    with torch.no_grad():
        base = model(*ex.values())
        other_pixels = model(torch.randn_like(ex["frames"]), torch.zeros_like(ex["masks"]), ex["boxes"],
                             ex["obj_valid"])
        moved = ex["boxes"].clone()
        moved[:, :, 0] += torch.tensor([15.0, 5.0, 15.0, 5.0])
        other_boxes = model(ex["frames"], ex["masks"], moved, ex["obj_valid"])
    assert torch.equal(base, other_pixels), "frames and masks must not change the answer"
    assert (base - other_boxes).abs().max() > 1e-4, "moving a box must change the answer"


def test_dropping_a_box_is_the_same_as_marking_it_invalid_and_changes_the_answer():
    model = _model()
    ex = example_inputs(model, b=1, n=4)
    ex["obj_valid"][:] = 1.0
    with torch.no_grad():
        factual = model(*ex.values())
        keep = [0, 2, 3]
        dropped = model(ex["frames"], ex["masks"], ex["boxes"][:, :, keep], ex["obj_valid"][:, keep])
        invalid = ex["obj_valid"].clone()
        invalid[0, 1] = 0.0
        marked = model(ex["frames"], ex["masks"], ex["boxes"], invalid)
        # Padding: an invalid object anywhere, with any box, changes nothing.
        padded_boxes = torch.cat([ex["boxes"], torch.full_like(ex["boxes"][:, :, :1], 40.0)], dim=2)
        padded = model(ex["frames"], ex["masks"], padded_boxes, torch.cat([ex["obj_valid"], torch.zeros(1, 1)], 1))
    assert torch.allclose(dropped, marked, atol=1e-6)
    assert torch.allclose(padded, factual, atol=1e-6)
    assert (dropped - factual).abs().max() > 1e-4, "removing an object must change the input it sees"


def test_the_training_windows_removal_drops_the_box_from_its_input(tiny_dataset):
    """The counterfactual scheme's removal reaches the model as a shorter object list: the box
    of the removed track is no longer among the boxes it is given."""
    ds = read_dataset(tiny_dataset, splits=("train",))
    cfg = ModelConfig(**VARIANTS["boxes_only"].model, input_width=64, input_height=32)
    clips = ds.clips["train"]
    frames = [np.zeros((len(c.images), 3, cfg.input_height, cfg.input_width), np.uint8) for c in clips]
    windows = WindowSet(clips, frames, ds.manifest, cfg.frames, cfg.input_width, cfg.input_height,
                        intervention=True, seed=0, hole_rate=1.0, scheme="counterfactual")
    removals = 0
    for epoch in range(4):
        windows.set_epoch(epoch)
        for i, w in enumerate(windows.windows):
            plan = windows.plan(i)
            if not plan.removed:
                continue
            item = windows[i]
            full = windows.scaled_boxes(w)
            assert item["boxes"].shape[1] == full.shape[1] - len(plan.removed)
            kept = np.delete(full, plan.removed, axis=1)
            assert np.array_equal(item["boxes"].numpy(), kept.astype(np.float32))
            removals += 1
    assert removals > 0, "the tiny data set has counterfactual records to remove"


def test_a_box_only_config_refuses_what_it_cannot_honour():
    base = VARIANTS["boxes_only"].model
    for bad in ({"geometry": 8}, {"aggregation": "attention"}, {"mask_mode": "rgb"}, {"use_objects": False}):
        with pytest.raises(ValueError, match="box-only"):
            ModelConfig(**{**base, **bad})


def test_export_round_trip_matches_onnxruntime_and_keeps_the_contract_inputs(tmp_path):
    model = _model()
    with pytest.raises(ValueError, match="monolithic only"):
        export_graphs(model, tmp_path / "split", "b", split=True)
    files = export_graphs(model, tmp_path, "b", split=False)
    assert set(files) == {"monolithic"}
    graph = onnx.load(str(files["monolithic"]))
    assert [i.name for i in graph.graph.input] == ["frames", "masks", "boxes", "obj_valid"]
    assert [o.name for o in graph.graph.output] == ["logits"]
    report = parity(model, files, ns=(0, 1, 5, 12))
    assert set(report["torch_vs_onnxruntime"]) == {"0", "1", "5", "12"}
    for n, diff in report["torch_vs_onnxruntime"].items():
        assert diff <= 1e-5, f"N={n}: max |Δ| {diff}"
    card = json.loads(write_card(model, files, "b", {"intervention": True, "training": {"scheme": "counterfactual"}},
                                 None, report).read_text())
    assert card["inputs_used"] == ["boxes", "obj_valid"]
    assert card["supervision"] == "simulator-supervised (counterfactual records)"
    assert card["removal_operator"] == "conv" and card["outputs"] == ["logits"]


def test_a_short_run_trains_loads_and_exports(tiny_dataset, tmp_path):
    run = tmp_path / "run"
    metrics = train(TrainConfig(data=str(tiny_dataset), out=str(run), variant="boxes_only", epochs=1,
                                scheme="counterfactual", optimizer="adamw", weight_decay=0.01,
                                lr_schedule="cosine", threads=1, model={"input_width": 64, "input_height": 32}))
    assert metrics["steps"] > 0 and "val" in metrics
    model, config = load_run(run)
    assert isinstance(model, BoxesOnlyModel) and config["variant"] == "boxes_only"
    files = export_graphs(model, tmp_path / "out", "tiny-boxes", split=False)
    assert parity(model, files, ns=(0, 3))["torch_vs_onnxruntime"]["3"] <= 1e-5


def test_the_shipped_box_only_model_matches_its_card_and_ignores_the_frames():
    card = json.loads((MODELS_DIR / f"{SHIPPED}.card.json").read_text())
    assert card["variant"] == "boxes_only" and card["inputs_used"] == ["boxes", "obj_valid"]
    assert card["supervision"] == "simulator-supervised (counterfactual records)"
    assert set(card["graphs"]) == {"monolithic"}
    path = MODELS_DIR / card["graphs"]["monolithic"]["file"]
    assert sha256(path) == card["graphs"]["monolithic"]["sha256"], "card sha256 is stale"
    assert card["training"]["steps"] == 2797 and card["training"]["scheme"] == "counterfactual"
    w, h, t = card["input"]["width"], card["input"]["height"], card["window"]["frames"]
    session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    rng = np.random.default_rng(0)
    boxes = np.tile(np.array([10, 40, 60, 80], np.float32), (2, t, 3, 1))
    boxes[:, :, 1] += 30.0
    feeds = {"frames": rng.standard_normal((2, t, 3, h, w), dtype=np.float32),
             "masks": np.ones((2, t, 1, h, w), np.float32), "boxes": boxes,
             "obj_valid": np.ones((2, 3), np.float32)}
    (logits,) = session.run(None, feeds)
    feeds["frames"] = np.zeros_like(feeds["frames"])
    feeds["masks"] = np.zeros_like(feeds["masks"])
    (blind,) = session.run(None, feeds)
    assert logits.shape == (2, 2) and np.isfinite(logits).all()
    assert np.array_equal(logits, blind)
