"""ONNX files whose bytes depend on the model, not on where its Python code lives.

torch's dynamo exporter (2.9.1) records on every operator the Python stack trace of the line
that made it (`pkg.torch.onnx.stack_trace`): the absolute file path, the line number and the
source text. Those bytes are part of the sha256 a card records, so the same weights exported
from a checkout at another path, or after an edit that only moved a line of `model.py`, made
another file, and `scripts/train-reference` could remake a shipped graph bit for bit only in
the directory it was first exported from. Every graph the project writes therefore goes
through `save_without_source_locations`. The exporter's other per-operator records (module
path, FX node, name scopes) describe the model itself, not the checkout, and are kept: they
are what a viewer such as Netron shows.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import onnx

# The per-node metadata keys that name a place in the source tree.
SOURCE_LOCATION_KEYS = frozenset({"pkg.torch.onnx.stack_trace"})


def _graphs(model: onnx.ModelProto) -> Iterator[onnx.GraphProto]:
    """The main graph, every subgraph (If/Loop bodies) and every local function's body."""
    pending = [model.graph]
    while pending:
        graph = pending.pop()
        yield graph
        for node in graph.node:
            for attr in node.attribute:
                if attr.type == onnx.AttributeProto.GRAPH:
                    pending.append(attr.g)
                elif attr.type == onnx.AttributeProto.GRAPHS:
                    pending.extend(attr.graphs)


def _nodes(model: onnx.ModelProto) -> Iterator[onnx.NodeProto]:
    for graph in _graphs(model):
        yield from graph.node
    for function in model.functions:
        yield from function.node


def source_locations(model: onnx.ModelProto) -> int:
    """How many operators still record where in the source tree they were made."""
    return sum(1 for node in _nodes(model) for p in node.metadata_props if p.key in SOURCE_LOCATION_KEYS)


def strip_source_locations(model: onnx.ModelProto) -> int:
    """Deletes the source-location records in place; returns how many there were."""
    removed = 0
    for node in _nodes(model):
        for i in reversed(range(len(node.metadata_props))):  # the others keep their order
            if node.metadata_props[i].key in SOURCE_LOCATION_KEYS:
                del node.metadata_props[i]
                removed += 1
    return removed


def save_without_source_locations(model: onnx.ModelProto, path: str | Path) -> int:
    """Writes MODEL to PATH without its source locations and checks the file; returns how many
    records were dropped. The same graph and weights always give the same bytes."""
    removed = strip_source_locations(model)
    onnx.save(model, str(path))
    onnx.checker.check_model(str(path))
    return removed
