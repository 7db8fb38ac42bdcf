import hashlib
import json
import re
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch

from causeway_train.export import example_inputs, export_graphs, parity, write_card
from causeway_train.hires import make_model_for, model_config
from causeway_train.model import DrivingModel
from causeway_train.onnx_files import source_locations
from causeway_train.variants import VARIANTS

TINY = dict(input_width=64, input_height=32, width=8, blocks=(1, 1, 1), hidden=12, roi_size=4, roi_channels=5,
            fc=(16, 8, 4))
EXPORTED = ["partial_cnn_object", "partial_cnn_object_attention", "pixel_attention", "partial_cnn_conv", "vanilla_cnn",
            "partial_cnn_object+geometry",  # +geometry: model v2's box geometry in the object branch
            "partial_cnn_object_feature",
            "partial_cnn_object_hires"]  # model v3's high-resolution object branch (hires.py): monolithic only
MODELS_DIR = Path(__file__).resolve().parents[1]


def _trained_like(model: DrivingModel) -> DrivingModel:
    """Random weights plus non-trivial batch-norm statistics, so parity is not tested on a
    model whose normalisations are identities."""
    g = torch.Generator().manual_seed(5)
    for m in model.modules():
        if isinstance(m, torch.nn.BatchNorm2d):
            m.running_mean.copy_(torch.rand(m.running_mean.shape, generator=g) - 0.5)
            m.running_var.copy_(torch.rand(m.running_var.shape, generator=g) + 0.5)
    return model.eval()


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = {}
    for name in EXPORTED:
        torch.manual_seed(0)
        variant, _, extra = name.partition("+")
        over = {"geometry": 4} if extra == "geometry" else {}
        if variant == "partial_cnn_object_hires":
            over = {"input_width": 64, "input_height": 32}  # the variant's 320x192, at the tiny size
        model = _trained_like(make_model_for(model_config({**TINY, **VARIANTS[variant].model, **over})))
        split = variant in ("partial_cnn_object", "partial_cnn_object_feature")
        files = export_graphs(model, tmp_path_factory.mktemp(variant + extra), variant + extra, split=split)
        out[name] = (model, files)
    return out


@pytest.mark.parametrize("name", EXPORTED)
def test_onnxruntime_matches_pytorch_for_0_1_5_and_12_objects(exported, name):
    model, files = exported[name]
    report = parity(model, files, ns=(0, 1, 5, 12))
    for n, diff in report["torch_vs_onnxruntime"].items():
        assert diff <= 1e-4, f"N={n}: max |Δ| {diff}"
    for n, diff in report["split_vs_monolithic"].items():
        assert diff <= 1e-5, f"N={n}: split pair differs by {diff}"
    if "encoder" in files:
        assert set(report["split_vs_monolithic"]) == {"0", "1", "5", "12"}


def _io(path: Path):
    m = onnx.load(str(path))
    dims = lambda v: [d.dim_param or d.dim_value for d in v.type.tensor_type.shape.dim]  # noqa: E731
    return m, {i.name: dims(i) for i in m.graph.input}, {o.name: dims(o) for o in m.graph.output}


def test_graphs_have_the_contract_names_opset_and_weights_inside(exported):
    _, files = exported["partial_cnn_object"]
    m, ins, outs = _io(files["monolithic"])
    assert list(ins) == ["frames", "masks", "boxes", "obj_valid"] and list(outs) == ["logits"]
    assert ins["frames"][1:] == [3, 3, 32, 64] and isinstance(ins["frames"][0], str)
    assert isinstance(ins["boxes"][2], str) and ins["boxes"][3] == 4  # N dynamic
    assert max(o.version for o in m.opset_import if o.domain in ("", "ai.onnx")) >= 18
    for init in m.graph.initializer:
        assert init.data_location != onnx.TensorProto.EXTERNAL, init.name
    _, ins, outs = _io(files["encoder"])
    assert list(ins) == ["frame", "mask"] and list(outs) == ["feature_map", "ego_feature"]
    assert outs["feature_map"][1:] == [32, 2, 4]  # C = 4 * width, h = 32/16, w = 64/16
    _, ins, outs = _io(files["decoder"])
    assert list(ins) == ["feature_maps", "ego_features", "boxes", "obj_valid"] and list(outs) == ["logits"]
    _, _, outs = _io(exported["partial_cnn_object_attention"][1]["monolithic"])
    assert list(outs) == ["logits", "attention"]
    _, _, outs = _io(exported["pixel_attention"][1]["monolithic"])
    assert list(outs) == ["logits", "pixel_attention"] and outs["pixel_attention"][1:] == [3, 2, 4]  # T, h, w


def test_the_pixel_attention_card_names_its_output_and_its_causality_test(exported):
    model, files = exported["pixel_attention"]
    card = json.loads(write_card(model, files, "tiny-pixel", {"variant": "pixel_attention"}, None, None).read_text())
    assert card["outputs"] == ["logits", "pixel_attention"] and set(card["graphs"]) == {"monolithic"}
    assert card["causality_test"] == {"attention_threshold": 0.002, "frame": "last"}
    assert card["removal_operator"] == "rgb"


def test_an_attention_graph_read_through_onnx_model_returns_its_attention_as_pytorch_does(exported):
    # evaluate --onnx filters the pixel baseline's causality test by the graph's attention maps,
    # so the ONNX wrapper must hand them over in DrivingModel's (logits, attention) shape.
    from causeway_train.onnx_model import OnnxModel

    for name in ("pixel_attention", "partial_cnn_object_attention"):
        model, files = exported[name]
        write_card(model, files, files["monolithic"].stem, {"variant": name}, None, None)
        ex = example_inputs(model, b=2, n=3)
        logits, attention = OnnxModel(files["monolithic"])(*ex.values())
        with torch.no_grad():
            want_logits, want_attention = model(*ex.values())
        assert torch.allclose(logits, want_logits, atol=1e-4), name
        assert attention.shape == want_attention.shape and torch.allclose(attention, want_attention, atol=1e-4), name


def test_a_batch_of_one_window_without_objects_runs_in_onnxruntime(exported):
    for name, (model, files) in exported.items():
        sess = ort.InferenceSession(str(files["monolithic"]), providers=["CPUExecutionProvider"])
        ex = {k: v.numpy() for k, v in example_inputs(model, b=1, n=0).items()}
        outs = sess.run(None, ex)
        assert outs[0].shape == (1, 2) and np.isfinite(outs[0]).all(), name


def test_the_card_records_each_graph_by_sha256(exported, tmp_path):
    model, files = exported["partial_cnn_object"]
    card_path = write_card(model, files, "tiny", {"variant": "partial_cnn_object", "data": {"fps": 3.0}}, None, None)
    card = json.loads(card_path.read_text())
    assert set(card["graphs"]) == {"monolithic", "encoder", "decoder"}
    for role, g in card["graphs"].items():
        assert g["sha256"] == hashlib.sha256(files[role].read_bytes()).hexdigest()
    assert card["input"] == {"width": 64, "height": 32} and card["class_order"] == ["go", "stop"]
    assert card["feature_stride"] == 16 and card["feature_channels"] == 32
    assert card["window"] == {"frames": 3, "fps": 3.0}


def test_the_card_records_the_training_budget_and_hardware(exported):
    model, files = exported["partial_cnn_object"]
    config = {"variant": "partial_cnn_object", "data": {"fps": 3.0}, "device": "cpu",
              "hardware": "Some CPU, 2 logical CPUs",
              "threads": 1,
              "training": {"scheme": "matched", "seed": 3, "epochs": 10, "batch_size": 16, "optimizer": "adamw",
                           "lr": 5e-4, "weight_decay": 0.01, "lr_schedule": "cosine",
                           "scenario_weight": {"stop_no_object": 3.0}}}
    metrics = {"epochs": 4, "steps": 3000, "stopped_early": True, "train_seconds": 1799.5}
    card = json.loads(write_card(model, files, "tiny", config, metrics, None).read_text())
    assert card["training"] == {
        "scheme": "matched", "optimizer": "adamw", "lr": 5e-4, "lr_schedule": "cosine", "weight_decay": 0.01,
        "steps": 3000, "threads": 1, "seed": 3, "scenario_weight": {"stop_no_object": 3.0},
        "epochs_planned": 10, "epochs_completed": 4,
        "stopped_early": True, "train_seconds": 1799.5, "batch_size": 16,
        "device": "cpu", "hardware": "Some CPU, 2 logical CPUs"}
    # A run from before the optimizer, schedule and sampling choices trained with Adam at a
    # constant rate, every window once per epoch, and its card says so.
    for key in ("optimizer", "lr_schedule", "scenario_weight"):
        del config["training"][key]
    card = json.loads(write_card(model, files, "tiny", config, metrics, None).read_text())
    assert card["training"]["optimizer"] == "adam"
    assert card["training"]["lr_schedule"] == "constant" and card["training"]["scenario_weight"] == {}


@pytest.mark.parametrize("name", ["causeway-synth-v2", "causeway-synth-v2-attention", "causeway-synth-v2-pixel",
                                  "causeway-synth-v2-boxes"])
def test_the_shipped_model_matches_its_card_and_the_contract(name):
    card = json.loads((MODELS_DIR / f"{name}.card.json").read_text())
    for role, g in card["graphs"].items():
        data = (MODELS_DIR / g["file"]).read_bytes()
        assert hashlib.sha256(data).hexdigest() == g["sha256"], f"{role}: card sha256 is stale"
    w, h, t = card["input"]["width"], card["input"]["height"], card["window"]["frames"]
    mono = ort.InferenceSession(str(MODELS_DIR / card["graphs"]["monolithic"]["file"]),
                                providers=["CPUExecutionProvider"])
    assert [o.name for o in mono.get_outputs()] == card["outputs"]
    rng = np.random.default_rng(0)
    for n in (0, 3):
        feeds = {"frames": rng.standard_normal((2, t, 3, h, w), dtype=np.float32),
                 "masks": np.ones((2, t, 1, h, w), np.float32),
                 "boxes": np.tile(np.array([10, 10, 60, 50], np.float32), (2, t, n, 1)),
                 "obj_valid": np.ones((2, n), np.float32)}
        outs = mono.run(None, feeds)
        assert outs[0].shape == (2, 2) and np.isfinite(outs[0]).all()
        if "encoder" in card["graphs"]:
            enc = ort.InferenceSession(str(MODELS_DIR / card["graphs"]["encoder"]["file"]),
                                       providers=["CPUExecutionProvider"])
            dec = ort.InferenceSession(str(MODELS_DIR / card["graphs"]["decoder"]["file"]),
                                       providers=["CPUExecutionProvider"])
            fmap, ego = enc.run(None, {"frame": feeds["frames"].reshape(2 * t, 3, h, w),
                                       "mask": feeds["masks"].reshape(2 * t, 1, h, w)})
            s = card["feature_stride"]
            assert fmap.shape == (2 * t, card["feature_channels"], h // s, w // s)
            (logits,) = dec.run(None, {"feature_maps": fmap.reshape(2, t, *fmap.shape[1:]),
                                       "ego_features": ego.reshape(2, t, -1), "boxes": feeds["boxes"],
                                       "obj_valid": feeds["obj_valid"]})
            assert np.abs(logits - outs[0]).max() <= 1e-5


SHIPPED_GRAPHS = sorted(p.name for p in MODELS_DIR.glob("*.onnx"))


@pytest.mark.parametrize("graph", SHIPPED_GRAPHS)
def test_no_shipped_graph_records_where_its_code_lived(graph):
    """The exporter writes each operator's Python stack trace (absolute path, line, source
    text) into the graph; those bytes are part of the sha256 a card records, so a graph that
    keeps them can be remade bit for bit only in the checkout, at the line numbers, it was
    exported from. The shipped graphs were re-issued without them on 2026-12-21
    (models/reissued-graphs.json) and every export strips them (onnx_files.py)."""
    data = (MODELS_DIR / graph).read_bytes()
    assert source_locations(onnx.load_from_string(data)) == 0, f"{graph}: operators carry stack traces"
    assert b"causeway_train/" not in data, f"{graph}: a path into the training code is in the file"


TINY_MODEL = Path(__file__).resolve().parent / "fixtures" / "tiny_model.py"


def _load_module(path: Path, name: str):
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_an_export_is_the_same_bytes_wherever_the_model_code_lives(tmp_path):
    """The same weights, defined by the same code at another path and at other line numbers
    (what a retraining in a fresh clone, or after an edit above the model, amounts to), export
    to the same bytes. The raw exporter output differs, so the test can fail."""
    from causeway_train.export import _export

    here = tmp_path / "a" / "tiny.py"
    there = tmp_path / "elsewhere" / "deeper" / "tiny.py"
    here.parent.mkdir(parents=True)
    there.parent.mkdir(parents=True)
    here.write_text(TINY_MODEL.read_text())
    there.write_text("# moved down by a comment\n\n\n" + TINY_MODEL.read_text())
    torch.manual_seed(0)
    first = _load_module(here, "tiny").Tiny().eval()
    second = _load_module(there, "tiny").Tiny().eval()
    second.load_state_dict(first.state_dict())
    x = torch.rand(2, 3, 8, 8)
    raws, files = [], []
    for module, name in ((first, "here"), (second, "there")):
        raw = torch.onnx.export(module, (x,), dynamo=True, opset_version=18, input_names=["frames"],
                                output_names=["logits"], external_data=False, verbose=False)
        assert source_locations(raw.model_proto) > 0, "the exporter no longer records stack traces"
        raws.append(raw.model_proto.SerializeToString())
        path = tmp_path / f"{name}.onnx"
        _export(module, (x,), path, ["frames"], ["logits"], None)
        files.append(path.read_bytes())
    assert raws[0] != raws[1], "the raw exports agree: this test no longer tests anything"
    assert files[0] == files[1]
