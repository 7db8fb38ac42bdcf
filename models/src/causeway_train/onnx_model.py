"""A shipped ONNX graph behind the PyTorch model's evaluation interface, so that
`python -m causeway_train evaluate --onnx models/causeway-synth-v2.onnx` scores the shipped
model with exactly the preprocessing, sample rule and interventions of a trained run (the
ONNX initialisers do not map back onto the PyTorch state dict: the exporter folds LSTM biases
and some batch-norm terms). Only the removal operator the graph was exported with can be
evaluated this way (the card's `removal_operator`: "conv" for the shipped partial CNN, "feature"
for a model trained for the feature operator, whose graph zeroes the masked cells itself)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import onnxruntime as ort
import torch

from .hires import model_config


@dataclass
class _Encoder:
    mask_mode: str


class OnnxModel:
    """`model(frames, masks, boxes, obj_valid) -> logits [B, 2]` (with the attention as a
    second output for the attention variants, as DrivingModel) through ONNX Runtime, with
    the `cfg`, `encoder.mask_mode` and `eval()` that `evaluate.py` uses."""

    def __init__(self, graph: Path | str, threads: int = 2):
        graph = Path(graph)
        card_path = graph.with_name(graph.name.replace(".onnx", ".card.json"))
        card = json.loads(card_path.read_text())
        self.cfg = model_config(card["model"])
        self.card = card
        self.encoder = _Encoder(card.get("removal_operator", self.cfg.mask_mode))
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = threads
        opts.inter_op_num_threads = 1
        self.session = ort.InferenceSession(str(graph), opts, providers=["CPUExecutionProvider"])
        self.inputs = [i.name for i in self.session.get_inputs()]

    def eval(self) -> "OnnxModel":
        return self

    def __call__(self, frames: torch.Tensor, masks: torch.Tensor, boxes: torch.Tensor,
                 obj_valid: torch.Tensor) -> torch.Tensor:
        if self.encoder.mask_mode != self.card.get("removal_operator", "conv"):
            raise ValueError(f"the ONNX graph removes with {self.card.get('removal_operator')!r} only")
        feeds = dict(zip(self.inputs, (frames, masks, boxes, obj_valid)))
        outputs = self.session.run(None, {k: np.ascontiguousarray(v.numpy(), dtype=np.float32)
                                          for k, v in feeds.items()})
        # The same shape as DrivingModel's output: logits, or (logits, attention) for the
        # attention variants (export.output_names), so `logits_of` and the causality test
        # read either.
        if len(outputs) == 1:
            return torch.from_numpy(outputs[0])
        return torch.from_numpy(outputs[0]), torch.from_numpy(outputs[1])
