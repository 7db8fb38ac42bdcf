"""ONNX export in the Ultralytics YOLO detect layout, with Ultralytics' metadata keys.

Dynamo exporter (torch 2.9.1), opset 18, batch 1, static shape, weights inside the file.
`metadata_props` as Ultralytics writes them (values are strings: Python literals):
names "{0: 'vehicle', 1: 'pedestrian', 2: 'cyclist'}", imgsz "[192, 320]", stride "32",
task "detect", batch "1", plus description / author / version / license. No date, so the same
weights always give the same bytes.
"""

from __future__ import annotations

import hashlib
import warnings
from pathlib import Path

import onnx
import torch

from . import CLASS_NAMES, STRIDES
from ..onnx_files import save_without_source_locations
from .model import Detector

OPSET = 18
INPUT_NAME, OUTPUT_NAME = "images", "output0"


def metadata(model: Detector, description: str = "Causeway object detector") -> dict[str, str]:
    cfg = model.cfg
    return {
        "description": description,
        "author": "Causeway",
        "version": "1",
        "license": "MIT",
        "stride": str(max(STRIDES)),
        "task": "detect",
        "batch": "1",
        "imgsz": str([cfg.input_height, cfg.input_width]),
        "names": str(dict(enumerate(CLASS_NAMES))),
    }


def export_onnx(model: Detector, path: str | Path, description: str = "Causeway object detector") -> Path:
    path = Path(path)
    model = model.eval()
    x = torch.zeros(1, 3, model.cfg.input_height, model.cfg.input_width)
    with warnings.catch_warnings(), torch.no_grad():
        warnings.simplefilter("ignore")
        program = torch.onnx.export(model, (x,), dynamo=True, opset_version=OPSET, input_names=[INPUT_NAME],
                                    output_names=[OUTPUT_NAME], external_data=False, verbose=False)
    path.parent.mkdir(parents=True, exist_ok=True)
    program.save(str(path), external_data=False)
    proto = onnx.load(str(path))
    del proto.metadata_props[:]
    for k, v in metadata(model, description).items():
        entry = proto.metadata_props.add()
        entry.key, entry.value = k, v
    save_without_source_locations(proto, path)  # bytes independent of the checkout (onnx_files.py)
    return path


def read_metadata(path: str | Path) -> dict[str, str]:
    return {p.key: p.value for p in onnx.load(str(path), load_external_data=False).metadata_props}


def sha256(path: str | Path) -> str:
    h = hashlib.sha256()
    with Path(path).open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
