"""ONNX export per `docs/model-contract.md`: the monolithic graph, the encoder/decoder pair,
and the model card; plus the parity check between PyTorch and ONNX Runtime that the card
records. The box-only baseline (`boxes_only.py`) exports through the same path, monolithic
only, with the contract's four inputs of which it reads two (the card's `inputs_used`).

The dynamo exporter (torch 2.9.1) is used at opset 18 with weights inside the file. Example
inputs have B = 2 and N = 3 so that neither dimension is specialised to 0 or 1; `Dim.DYNAMIC`
is used because `Dim(min=0|1)` fails to export. The graphs still run at B = 1 and N = 0.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from pathlib import Path

import numpy as np
import onnx
import torch
from torch import nn
from torch.export import Dim

from .batches import MEAN, SCALE, STD
from .evaluate import PIXEL_ATTENTION_THRESHOLD
from .model import DrivingModel
from .onnx_files import save_without_source_locations

OPSET = 18


class _Encoder(nn.Module):
    def __init__(self, model: DrivingModel):
        super().__init__()
        self.encoder = model.encoder

    def forward(self, frame, mask):
        return self.encoder(frame, mask)


class _Decoder(nn.Module):
    def __init__(self, model: DrivingModel):
        super().__init__()
        self.decoder = model.decoder

    def forward(self, feature_maps, ego_features, boxes, obj_valid):
        return self.decoder(feature_maps, ego_features, boxes, obj_valid)


def example_inputs(model: DrivingModel, b: int = 2, n: int = 3, seed: int = 0) -> dict[str, torch.Tensor]:
    """Random but well-formed monolithic inputs: boxes inside the image, random holes in
    the masks, the last object invalid."""
    cfg = model.cfg
    g = torch.Generator().manual_seed(seed)
    t, h, w = cfg.frames, cfg.input_height, cfg.input_width
    frames = torch.randn(b, t, 3, h, w, generator=g)
    masks = torch.ones(b, t, 1, h, w)
    xy = torch.rand(b, t, n, 2, generator=g) * torch.tensor([w * 0.8, h * 0.8])
    wh = (torch.rand(b, t, n, 2, generator=g) * 0.4 + 0.05) * torch.tensor([w, h])
    boxes = torch.cat([xy, torch.minimum(xy + wh, torch.tensor([w, h], dtype=torch.float32))], dim=3)
    if n > 0:
        x1, y1, x2, y2 = (int(v) for v in boxes[0, 0, 0].tolist())
        masks[0, :, :, y1:y2, x1:x2] = 0
    valid = torch.ones(b, n)
    if n > 1:
        valid[:, -1] = 0
    return {"frames": frames, "masks": masks, "boxes": boxes, "obj_valid": valid}


def _export(module: nn.Module, args: tuple, path: Path, input_names, output_names, dynamic_shapes) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        program = torch.onnx.export(
            module, args, dynamo=True, opset_version=OPSET, input_names=list(input_names),
            output_names=list(output_names), dynamic_shapes=dynamic_shapes, external_data=False,
            verbose=False,
        )
    program.save(str(path), external_data=False)
    # Re-read and re-written without the exporter's stack traces (onnx_files.py), so that the
    # bytes, and the card's sha256, do not depend on the checkout's path or model.py's lines.
    save_without_source_locations(onnx.load(str(path)), path)


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def export_graphs(model: DrivingModel, out_dir: Path, name: str, split: bool = True) -> dict[str, Path]:
    """Writes NAME.onnx (and NAME.encoder.onnx, NAME.decoder.onnx); returns them by role."""
    model = model.cpu().eval()
    model.encoder.mask_mode = model.cfg.mask_mode
    out_dir.mkdir(parents=True, exist_ok=True)
    attention = model.cfg.aggregation != "mean"
    outputs = output_names(model.cfg)
    ex = example_inputs(model)
    bdim, ndim = Dim.DYNAMIC, Dim.DYNAMIC
    files = {"monolithic": out_dir / f"{name}.onnx"}
    _export(model, tuple(ex.values()), files["monolithic"], ex.keys(), outputs,
            {"frames": {0: bdim}, "masks": {0: bdim}, "boxes": {0: bdim, 2: ndim}, "obj_valid": {0: bdim, 1: ndim}})
    if split:
        if attention:
            raise ValueError("the attention variants are exported monolithic only (docs/model-contract.md)")
        if model.cfg.backbone == "none":
            raise ValueError("a box-only model has no image encoder: it is exported monolithic only")
        if model.cfg.roi_stage:
            raise ValueError("a model whose object branch pools an earlier stage (roi_stage) is exported "
                             "monolithic only: its ego feature is not the mean of that map")
        cfg = model.cfg
        frame = ex["frames"].flatten(0, 1)
        mask = ex["masks"].flatten(0, 1)
        files["encoder"] = out_dir / f"{name}.encoder.onnx"
        _export(_Encoder(model), (frame, mask), files["encoder"], ["frame", "mask"],
                ["feature_map", "ego_feature"], {"frame": {0: Dim.DYNAMIC}, "mask": {0: Dim.DYNAMIC}})
        with torch.no_grad():
            fmap, ego = model.encoder(frame, mask)
        b = ex["frames"].shape[0]
        files["decoder"] = out_dir / f"{name}.decoder.onnx"
        _export(_Decoder(model), (fmap.reshape(b, cfg.frames, *fmap.shape[1:]), ego.reshape(b, cfg.frames, -1),
                                  ex["boxes"], ex["obj_valid"]),
                files["decoder"], ["feature_maps", "ego_features", "boxes", "obj_valid"], ["logits"],
                {"feature_maps": {0: bdim}, "ego_features": {0: bdim}, "boxes": {0: bdim, 2: ndim},
                 "obj_valid": {0: bdim, 1: ndim}})
    return files


def output_names(cfg) -> list[str]:
    """The monolithic graph's outputs (docs/model-contract.md): logits, and the object
    attention [B,N] or the pixel attention maps [B,T,h,w] of the two attention variants."""
    return {"mean": ["logits"], "attention": ["logits", "attention"],
            "pixel": ["logits", "pixel_attention"]}[cfg.aggregation]


def _session(path: Path):
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 2
    return ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])


def parity(model: DrivingModel, files: dict[str, Path], ns=(0, 1, 5, 12), b: int = 2) -> dict:
    """max |Δ| of logits (and attention) between PyTorch and ONNX Runtime for each N, and
    between the split pair and the monolithic graph."""
    model = model.cpu().eval()
    model.encoder.mask_mode = model.cfg.mask_mode
    mono = _session(files["monolithic"])
    enc = _session(files["encoder"]) if "encoder" in files else None
    dec = _session(files["decoder"]) if "decoder" in files else None
    report = {"torch_vs_onnxruntime": {}, "split_vs_monolithic": {}}
    for n in ns:
        ex = example_inputs(model, b=b, n=n, seed=100 + n)
        with torch.no_grad():
            ref = model(*ex.values())
        ref = ref if isinstance(ref, tuple) else (ref,)
        feeds = {k: v.numpy() for k, v in ex.items()}
        got = mono.run(None, feeds)
        report["torch_vs_onnxruntime"][str(n)] = max(
            float(np.abs(r.numpy() - g).max()) if r.numel() else 0.0 for r, g in zip(ref, got)
        )
        if enc is not None and dec is not None:
            t = ex["frames"].shape[1]
            fmap, ego = enc.run(None, {"frame": feeds["frames"].reshape(b * t, *feeds["frames"].shape[2:]),
                                       "mask": feeds["masks"].reshape(b * t, *feeds["masks"].shape[2:])})
            (logits,) = dec.run(None, {"feature_maps": fmap.reshape(b, t, *fmap.shape[1:]),
                                       "ego_features": ego.reshape(b, t, -1),
                                       "boxes": feeds["boxes"], "obj_valid": feeds["obj_valid"]})
            report["split_vs_monolithic"][str(n)] = float(np.abs(logits - got[0]).max())
    return report


def write_card(model: DrivingModel, files: dict[str, Path], name: str, config: dict | None,
               metrics: dict | None, parity_report: dict | None) -> Path:
    """NAME.card.json beside the graphs (fields: docs/model-contract.md)."""
    cfg = model.cfg
    data = (config or {}).get("data", {})
    gen = data.get("generator") or {}
    card = {
        "name": name,
        "variant": (config or {}).get("variant"),
        "input": {"width": cfg.input_width, "height": cfg.input_height},
        "window": {"frames": cfg.frames, "fps": data.get("fps")},
        "normalisation": {"scale": SCALE, "mean": list(MEAN), "std": list(STD)},
        "class_order": ["go", "stop"],
        "opset": OPSET,
        "feature_stride": cfg.feature_stride,
        "feature_channels": cfg.feature_channels,
        "removal_operator": cfg.mask_mode,
        "graphs": {role: {"file": p.name, "sha256": sha256(p), "bytes": p.stat().st_size} for role, p in files.items()},
        "outputs": output_names(cfg),
        # The pixel-attention baseline's causality test (evaluate.py, `attended`).
        **({"causality_test": {"attention_threshold": PIXEL_ATTENTION_THRESHOLD, "frame": "last"}}
           if cfg.aggregation == "pixel" else {}),
        "model": cfg.to_dict(),
        "parameters": sum(p.numel() for p in model.parameters()),
        "training_data": {
            "name": data.get("name"),
            "generator": " ".join(str(x) for x in (gen.get("name"), gen.get("version")) if x) or None,
            "seed": gen.get("seed"),
            "clips": data.get("clips_in_manifest"),
            "clips_used": data.get("clips"),
        },
        "training_command": (config or {}).get("command"),
        "training": _card_training(config, metrics),
        "trained_with_intervention": (config or {}).get("intervention"),
        "supervision": supervision(config),
        # How many clips' risk labels supervised it (scheme `reviewed` only; older cards and
        # other schemes have no such field).
        **({"reviewed_clips": reviewed_clips(config)} if reviewed_clips(config) is not None else {}),
        # What the graph reads of its four contract inputs; a box-only model takes `frames` and
        # `masks` (the contract's inputs) and ignores them (docs/model-contract.md).
        "inputs_used": (["boxes", "obj_valid"] if cfg.backbone == "none"
                        else ["frames", "masks", "boxes", "obj_valid"]),
        "metrics": _card_metrics(metrics),
        "parity": parity_report,
    }
    path = files["monolithic"].with_name(f"{name}.card.json")
    path.write_text(json.dumps(card, indent=2) + "\n")
    return path


SUPERVISION = {
    "counterfactual": "simulator-supervised (counterfactual records)",
    "matched": "weakly supervised (go/stop labels; leak-free matched holes)",
    "balanced": "weakly supervised (go/stop labels; balanced holes)",
    "paper": "weakly supervised (go/stop labels; the paper's Algorithm 1)",
}


def supervision(config: dict | None) -> str | None:
    """What the training labels were, in words: the counterfactual scheme reads the simulator's
    re-runs (which object's removal frees the ego), supervision a real data set does not have."""
    if not config:
        return None
    if not config.get("intervention"):
        return "weakly supervised (go/stop labels, no intervention)"
    training = config.get("training") or {}
    # Runs that name no scheme used the paper's algorithm without a hole rate, else balanced holes.
    scheme = training.get("scheme") or ("paper" if training.get("hole_rate") is None else "balanced")
    if scheme == "reviewed":
        return f"reviewer-supervised ({reviewed_clips(config)} reviewed clips)"
    return SUPERVISION.get(scheme)


def reviewed_clips(config: dict | None) -> int | None:
    """The number of clips whose reviewers' risk labels supervised a `reviewed` run (its
    config.json `reviewed.clips`, written by `train`); None for every other run."""
    if not config or ((config.get("training") or {}).get("scheme")) != "reviewed":
        return None
    return int((config.get("reviewed") or {}).get("clips", 0))


def _card_training(config: dict | None, metrics: dict | None) -> dict:
    """The budget a card's numbers were bought with: scheme, seed, epochs, wall time, hardware."""
    tc = (config or {}).get("training", {})
    m = metrics or {}
    # Only where it was on, so the cards of runs without it read as they always did.
    remove_all = {"remove_all": tc["remove_all"]} if tc.get("remove_all") else {}
    # Which weights of the run the graphs are (train --select-every): the step chosen on the
    # validation split, and by what; absent where the last weights are the model.
    chosen = m.get("selection")
    checkpoint = {"checkpoint": {"selected_on": "validation split", "rule": chosen["rule"],
                                 "every_steps": chosen["every_steps"], "chosen_step": chosen["chosen_step"],
                                 "candidates": len(chosen["candidates"])}} if chosen else {}
    return {
        "scheme": tc.get("scheme"),
        "optimizer": tc.get("optimizer", "adam"),  # runs before the choice existed used Adam
        "lr": tc.get("lr"),
        "lr_schedule": tc.get("lr_schedule", "constant"),  # runs before the choice were constant
        "weight_decay": tc.get("weight_decay"),
        "steps": m.get("steps"),
        "threads": (config or {}).get("threads"),
        "seed": tc.get("seed"),
        "scenario_weight": tc.get("scenario_weight") or {},  # oversampled scenarios, if any
        "epochs_planned": tc.get("epochs"),
        "epochs_completed": m.get("epochs"),
        "stopped_early": m.get("stopped_early"),  # by --max-minutes or --max-steps
        "train_seconds": m.get("train_seconds"),
        "batch_size": tc.get("batch_size"),
        "device": (config or {}).get("device"),
        "hardware": (config or {}).get("hardware"),
        **remove_all,
        **checkpoint,
    }


def _card_metrics(metrics: dict | None) -> dict:
    if not metrics:
        return {}
    out = {k: metrics[k] for k in ("epochs", "steps", "train_seconds", "train_windows_per_s") if k in metrics}
    val = metrics.get("val")
    if val:
        out["val_go_stop_accuracy"] = val["go_stop"]["all"]["accuracy"]
        for sc, v in val["go_stop"].items():
            if sc != "all":
                out[f"val_go_stop_accuracy_{sc}"] = v["accuracy"]
        for sc, v in val["risk"].items():
            out[f"val_risk_top1_{sc}"] = v["top1"]
            out[f"val_risk_random_top1_{sc}"] = v["random_top1"]
            out[f"val_risk_windows_{sc}"] = v["windows"]
    return out
