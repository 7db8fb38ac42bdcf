"""`models/scripts/reissue_without_source_locations.py`, run on a graph exported the old way (the
exporter's stack traces kept) beside a card that records it."""

import hashlib
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import torch
from torch import nn

from causeway_train.onnx_files import source_locations

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "reissue_without_source_locations.py"


def _tiny() -> nn.Module:
    spec = importlib.util.spec_from_file_location("tiny", Path(__file__).resolve().parent / "fixtures" / "tiny_model.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.Tiny().eval()


def _run(*args: str) -> str:
    done = subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_reissue_drops_only_the_stack_traces_updates_the_card_and_maps_the_old_sha256(tmp_path):
    torch.manual_seed(0)
    x = torch.rand(1, 3, 8, 8)
    program = torch.onnx.export(_tiny(), (x,), dynamo=True, opset_version=18, input_names=["frames"],
                                output_names=["logits"], external_data=False, verbose=False)
    graph = tmp_path / "tiny.onnx"
    program.save(str(graph), external_data=False)
    old = graph.read_bytes()
    traces = source_locations(onnx.load_from_string(old))
    assert traces > 0
    old_sha = hashlib.sha256(old).hexdigest()
    card = {"name": "tiny", "graphs": {"monolithic": {"file": "tiny.onnx", "sha256": old_sha, "bytes": len(old)}},
            "note": "kept as written"}
    (tmp_path / "tiny.card.json").write_text(json.dumps(card, indent=2) + "\n")
    mapping = tmp_path / "reissued.json"

    assert "1 graph(s) to re-issue" in _run("--models", str(tmp_path), "--reissued", str(mapping), "--check")
    assert graph.read_bytes() == old and not mapping.exists(), "--check wrote something"

    assert f"{traces} stack traces" in _run("--models", str(tmp_path), "--reissued", str(mapping))
    new = graph.read_bytes()
    assert source_locations(onnx.load_from_string(new)) == 0
    new_card = json.loads((tmp_path / "tiny.card.json").read_text())
    assert new_card["graphs"]["monolithic"] == {"file": "tiny.onnx", "sha256": hashlib.sha256(new).hexdigest(),
                                                "bytes": len(new)}
    assert new_card["note"] == "kept as written"
    (entry,) = json.loads(mapping.read_text())["graphs"]
    assert (entry["from_sha256"], entry["to_sha256"]) == (old_sha, new_card["graphs"]["monolithic"]["sha256"])
    # Nothing but the stack traces went: the rest of every operator's metadata, and the outputs.
    kept = [(p.key, p.value) for n in onnx.load_from_string(new).graph.node for p in n.metadata_props]
    assert kept and all(key != "pkg.torch.onnx.stack_trace" for key, _ in kept)
    feeds = {"frames": np.random.default_rng(1).standard_normal((1, 3, 8, 8)).astype(np.float32)}
    before = ort.InferenceSession(old, providers=["CPUExecutionProvider"]).run(None, feeds)[0]
    after = ort.InferenceSession(new, providers=["CPUExecutionProvider"]).run(None, feeds)[0]
    assert np.array_equal(before, after)

    # A second run finds nothing to do and leaves every file as it was.
    assert "0 graph(s) re-issued" in _run("--models", str(tmp_path), "--reissued", str(mapping))
    assert graph.read_bytes() == new


def test_reissue_refuses_a_graph_whose_sha256_is_not_the_cards(tmp_path):
    torch.manual_seed(0)
    program = torch.onnx.export(_tiny(), (torch.rand(1, 3, 8, 8),), dynamo=True, opset_version=18,
                                input_names=["frames"], output_names=["logits"], external_data=False, verbose=False)
    program.save(str(tmp_path / "tiny.onnx"), external_data=False)
    card = {"name": "tiny", "graphs": {"monolithic": {"file": "tiny.onnx", "sha256": "0" * 64}}}
    (tmp_path / "tiny.card.json").write_text(json.dumps(card, indent=2) + "\n")
    done = subprocess.run([sys.executable, str(SCRIPT), "--models", str(tmp_path), "--reissued",
                           str(tmp_path / "m.json")], capture_output=True, text=True, check=False)
    assert done.returncode != 0
    assert "tiny.onnx: its sha256 is not the one tiny.card.json records" in done.stderr
