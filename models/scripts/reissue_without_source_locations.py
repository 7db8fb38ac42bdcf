"""Re-issues the shipped ONNX graphs without the exporter's source locations (onnx_files.py).

Graphs exported before 2026-12-21 carry, on every operator, the Python stack trace of the line
that made it, absolute path included, so `scripts/train-reference` could remake their bytes only
in the checkout, and at the line numbers, they were exported from. This script removes exactly
those records from every graph a card in MODELS names, and nothing else. For each graph it
  - checks that ONNX Runtime gives bit-identical outputs before and after, on random inputs at
    two batch sizes (the operators and weights are untouched, so anything else is a bug here);
  - writes the graph and the card's new sha256 and size (the rest of the card is not touched);
  - records the old and new sha256 in REISSUED (JSON), because results stored before the
    re-issue (sealed scorings, fixtures, users' databases) name a graph by its old sha256.
A graph that has no source locations is left alone, so running it twice changes nothing.

    models/.venv/bin/python models/scripts/reissue_without_source_locations.py \
        --models models --reissued models/reissued-graphs.json [--check]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
from causeway_train.onnx_files import source_locations, strip_source_locations  # noqa: E402

REASON = ("the operators' source-location metadata (pkg.torch.onnx.stack_trace: absolute path, "
          "line, source text) removed; graph, weights and outputs unchanged")


def graph_refs(card: dict) -> list[dict]:
    """The entries of a card that name a graph file and its sha256: a driving model's
    `graphs` (monolithic, encoder, decoder) or the detector card's top level."""
    if "graphs" in card:
        return [card["graphs"][role] for role in ("monolithic", "encoder", "decoder") if role in card["graphs"]]
    return [card] if "file" in card and "sha256" in card else []


def random_inputs(session: ort.InferenceSession, batch: int, rng: np.random.Generator,
                  frame: tuple[int, int]) -> dict[str, np.ndarray]:
    """Inputs of the graph's own shapes, dynamic axes at BATCH (batch) and 3 (objects). Boxes
    are real boxes inside the FRAME (width, height: the card's input), so RoI pooling reads
    pixels and not padding."""
    feeds = {}
    for arg in session.get_inputs():
        shape = [batch if i == 0 and not isinstance(d, int) else (d if isinstance(d, int) else 3)
                 for i, d in enumerate(arg.shape)]
        if arg.name == "boxes":
            width, height = frame
            xs = np.sort(rng.uniform(0, width, size=(*shape[:-1], 2)), axis=-1)
            ys = np.sort(rng.uniform(0, height, size=(*shape[:-1], 2)), axis=-1)
            feeds[arg.name] = np.stack([xs[..., 0], ys[..., 0], xs[..., 1], ys[..., 1]], axis=-1).astype(np.float32)
        elif arg.name in ("masks", "mask", "obj_valid"):
            feeds[arg.name] = (rng.uniform(size=shape) > 0.2).astype(np.float32)
        else:
            feeds[arg.name] = rng.standard_normal(shape).astype(np.float32)
    return feeds


def _session(data: bytes) -> ort.InferenceSession:
    options = ort.SessionOptions()
    options.intra_op_num_threads = options.inter_op_num_threads = 1
    return ort.InferenceSession(data, options, providers=["CPUExecutionProvider"])


def same_outputs(before: bytes, after: bytes, frame: tuple[int, int]) -> None:
    """Raises unless both graphs give bit-identical outputs on the same random inputs."""
    old, new = _session(before), _session(after)
    rng = np.random.default_rng(0)
    for batch in (1, 2):
        feeds = random_inputs(old, batch, rng, frame)
        for a, b, meta in zip(old.run(None, feeds), new.run(None, feeds), old.get_outputs()):
            if a.shape != b.shape or not np.array_equal(a, b, equal_nan=True):
                raise SystemExit(f"output {meta.name} changed at batch {batch}: max |Δ| {np.nanmax(np.abs(a - b))}")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--models", type=Path, default=Path("models"))
    p.add_argument("--reissued", type=Path, default=Path("models/reissued-graphs.json"))
    p.add_argument("--check", action="store_true", help="report which graphs would change; write nothing")
    a = p.parse_args()

    log = json.loads(a.reissued.read_text()) if a.reissued.exists() else {"reason": REASON, "graphs": []}
    pending = 0
    for card_path in sorted(a.models.glob("*.card.json")):
        text = card_path.read_text()
        card = json.loads(text)
        if json.dumps(card, indent=2) + "\n" != text:
            raise SystemExit(f"{card_path}: not in the exporter's layout (json indent 2); rewriting it would move more than the sha256")
        changed = False
        for ref in graph_refs(card):
            path = card_path.parent / ref["file"]
            before = path.read_bytes()
            if hashlib.sha256(before).hexdigest() != ref["sha256"]:
                raise SystemExit(f"{path}: its sha256 is not the one {card_path.name} records; not touching it")
            model = onnx.load_from_string(before)
            if source_locations(model) == 0:
                print(f"{path.name}: no source locations, left alone")
                continue
            removed = strip_source_locations(model)
            after = model.SerializeToString()
            size = card.get("input", {})
            same_outputs(before, after, (size.get("width", 1), size.get("height", 1)))
            new_sha = hashlib.sha256(after).hexdigest()
            print(f"{path.name}: {removed} stack traces, {len(before)} -> {len(after)} bytes, "
                  f"{ref['sha256'][:12]} -> {new_sha[:12]}, outputs bit-identical")
            pending += 1
            if a.check:
                continue
            path.write_bytes(after)
            onnx.checker.check_model(str(path))
            log["graphs"].append({"file": ref["file"], "card": card_path.name, "from_sha256": ref["sha256"],
                                  "to_sha256": new_sha, "from_bytes": len(before), "to_bytes": len(after)})
            ref["sha256"] = new_sha
            if "bytes" in ref:
                ref["bytes"] = len(after)
            changed = True
        if changed:
            card_path.write_text(json.dumps(card, indent=2) + "\n")
    if pending and not a.check:
        a.reissued.write_text(json.dumps(log, indent=2) + "\n")
    print(f"{pending} graph(s) {'to re-issue' if a.check else 're-issued'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
