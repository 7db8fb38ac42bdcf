"""The detector's model card (models/causeway-detector-v1.card.json) and the commands that
remake the shipped detector from it (`scripts/train-detector` runs them): the card records the
simulator seeds and clip counts and the `train` command line as it ran; only its machine paths
(--train, --val, --out) are replaced.
"""

from __future__ import annotations

import json
import shlex
from pathlib import Path

from . import CLASS_NAMES, INPUT_HEIGHT, INPUT_WIDTH, MIN_HEIGHT_PX, PAD_VALUE, STRIDES
from .evaluate import AP_CONF, MAX_CANDIDATES, MAX_DET, NMS_IOU, TRACK_CONF
from .export import INPUT_NAME, OPSET, OUTPUT_NAME, read_metadata, sha256

NAME = "causeway-detector-v1"
MACHINE_FLAGS = ("--train", "--val", "--out")

KNOWN_LIMITS = [
    "Trained and measured only on the simulator's default configuration (320x180 frames, 75 deg "
    "hfov, its lighting range, its renderings of vehicles, pedestrians and cyclists), plus a "
    "cyclist-rich variant of it for training: no real images. Expect a large drop on real dash-cam "
    "footage or a changed simulator config (camera, lighting.brightness_max for dusk, density).",
    "Ground truth under 12 px tall is ignored by the evaluation (about half the vehicle boxes and a "
    "third of the pedestrian boxes of a clip are that small: far objects); the detector finds some of "
    "them, but nothing is promised there and the tracker should not rely on them.",
    "Thin pedestrians are the weakest class: AP50 0.82 at 12-24 px tall against 0.93 at 24-48 px, and "
    "AP75 0.45 (a 4-6 px wide box on a stride-8 grid is hard to place to the pixel). Large (>= 48 px) "
    "pedestrians and vehicles score a little lower than medium ones (0.89 / 0.95 AP50): close, "
    "overlapping or cut-off objects; per-class NMS at IoU 0.5 can also merge two people walking "
    "close together.",
    "Cyclists are rare in the default mix (about 2 boxes per clip; 387 scorable boxes in the 200 "
    "evaluation clips, only 8 of them >= 48 px), so their AP is the noisiest figure; training added "
    "a cyclist-rich simulated set (models/scripts/detector-sim-cyclists.toml).",
    "At conf 0.25 (the tracking threshold) vehicle precision is 0.86: part of the false positives "
    "are objects the simulator renders but does not label (its tracks keep only objects visible "
    "enough), so the true rate is likely lower.",
    "Batch 1, static 192x320 input: any other frame size must be letterboxed to it (scale "
    "min(320/w, 192/h), centred padding of 114).",
]


def dataset_info(root: str | Path) -> dict:
    doc = json.loads((Path(root) / "dataset.json").read_text())
    gen = doc.get("generator") or {}
    clips = sum(len(v) for v in doc["splits"].values())
    return {"name": doc.get("name"), "generator": f"{gen.get('name')} {gen.get('version')}",
            "seed": gen.get("seed"), "clips": clips, "splits_used": "train+val+test",
            "manifest_version": doc.get("version")}


def build_card(onnx_path: Path, summary: dict, evaluation: dict, latency: dict, model_info: dict,
               train_data: list[str], train_configs: list[str], val_data: str, eval_data: str,
               evaluation_command: str) -> dict:
    meta = read_metadata(onnx_path)
    n = sum((INPUT_HEIGHT // s) * (INPUT_WIDTH // s) for s in STRIDES)
    training = {k: summary[k] for k in ("steps", "steps_planned", "stopped_early", "epochs", "train_seconds",
                                        "train_frames", "val_frames", "train_boxes", "images_per_s", "threads",
                                        "hardware", "torch") if k in summary}
    training["device"] = "cpu"
    training["validation_history"] = summary.get("history", [])
    metrics = {
        "measured_on": dataset_info(eval_data) | {"frames": evaluation["frames"]},
        "iou_thresholds": "AP50 at IoU 0.5; AP at 0.5:0.95 (10 thresholds), COCO 101-point interpolation",
        "ignore_rule": f"ground truth under {MIN_HEIGHT_PX:g} px tall (frame pixels) is ignored: not counted, "
                       "and a detection matched to it is neither TP nor FP",
        "postprocess": evaluation["postprocess"],
        "ignored_ground_truth": evaluation["ignored_ground_truth"],
        "per_class": evaluation["per_class"],
        "ap50_by_height": evaluation.get("ap50_by_height", {}),
        "command": evaluation_command,
    }
    return {
        "name": NAME,
        "task": "detect",
        "file": onnx_path.name,
        "sha256": sha256(onnx_path),
        "bytes": onnx_path.stat().st_size,
        "opset": OPSET,
        "format": "Ultralytics YOLO (v8) detect export layout, before NMS",
        "class_names": {str(i): c for i, c in enumerate(CLASS_NAMES)},
        "input": {
            "name": INPUT_NAME, "shape": [1, 3, INPUT_HEIGHT, INPUT_WIDTH], "dtype": "float32",
            "pixels": "RGB, value / 255 (range [0, 1]), NCHW",
            "letterbox": {"rule": "Ultralytics LetterBox(auto=False, scaleup=True, center=True): scale = "
                                  "min(320 / w, 192 / h), resize (bilinear) to round(w * scale) x round(h * scale), "
                                  "pad left = round(dw - 0.1), top = round(dh - 0.1) with dw, dh half the slack",
                          "pad_value": PAD_VALUE, "pad_value_float": PAD_VALUE / 255,
                          "for_320x180": {"scale": 1.0, "pad_left": 0, "pad_top": 6, "pad_bottom": 6}},
        },
        "output": {
            "name": OUTPUT_NAME, "shape": [1, 4 + len(CLASS_NAMES), n], "dtype": "float32",
            "rows": ["cx", "cy", "w", "h", *CLASS_NAMES],
            "boxes": "box centre and size in input (letterboxed) pixels; subtract the pad, divide by the scale "
                     "for frame pixels",
            "scores": "per-class sigmoid probabilities in [0, 1] (independent, not softmax)",
            "anchors": f"N = {n}: strides {list(STRIDES)} in order, cells row-major, cell centre = (i + 0.5) * stride",
        },
        "postprocess": {"conf_tracking": TRACK_CONF, "conf_ap": AP_CONF, "nms_iou": NMS_IOU,
                        "nms": "greedy, per class; a candidate per (anchor, class) with score >= conf, "
                               "the max_candidates best of them",
                        "max_candidates": MAX_CANDIDATES, "max_det": MAX_DET},
        "metadata_props": meta,
        "model": model_info,
        "training_data": [dataset_info(d) | {"config_file": c} for d, c in zip(train_data, train_configs)],
        "validation_data": dataset_info(val_data) | {"config_file": "default"},
        "evaluation_data": dataset_info(eval_data) | {"config_file": "default"},
        "training_command": recipe_command(summary),
        "training": training,
        "metrics": metrics,
        "latency_onnxruntime": latency,
        "retrain": "scripts/train-detector",
        "known_limits": KNOWN_LIMITS,
    }


def recipe_command(summary: dict) -> str:
    """The `train` command line as it ran; a run its time limit stopped is written with
    `--stop-step STEPS` instead (same schedule, same stopping point), so it reproduces exactly."""
    argv = ["python", "-m", "causeway_train.detector", *summary["argv"][1:]]
    if "--time-limit-min" in argv:
        i = argv.index("--time-limit-min")
        del argv[i:i + 2]
    if summary.get("stopped_early") and "--stop-step" not in argv:
        argv += ["--stop-step", str(summary["steps"])]
    return shlex.join(argv)


def training_flags(card: dict) -> list[str]:
    """The card's `train` flags without the machine paths (--train's values, --val, --out)."""
    argv = shlex.split(card["training_command"])
    rest = argv[argv.index("train") + 1:]
    flags, i = [], 0
    while i < len(rest):
        if rest[i] in MACHINE_FLAGS:
            i += 1
            while i < len(rest) and not rest[i].startswith("--"):
                i += 1
            continue
        flags.append(rest[i])
        i += 1
    return flags


def data_sets(card: dict, work: Path) -> list[tuple[dict, Path]]:
    """(card entry, directory under `work`) of every simulated data set, training sets first."""
    out = [(info, work / f"training-{k}") for k, info in enumerate(card["training_data"])]
    return out + [(card["validation_data"], work / "validation"), (card["evaluation_data"], work / "evaluation")]


def commands(card: dict, work: Path, out_dir: Path, causeway: str, python: str) -> list[list[str]]:
    sets = data_sets(card, work)
    cmds = []
    for info, directory in sets:
        if not (directory / "dataset.json").exists():
            config = info.get("config_file", "default")
            cmds.append([causeway, "simulate", "--out", str(directory), "--clips", str(info["clips"]),
                         "--seed", str(info["seed"]), *([] if config == "default" else ["--config", config])])
    train_dirs = [str(d) for _, d in sets[:-2]]
    val_dir, eval_dir = str(sets[-2][1]), str(sets[-1][1])
    configs = [info.get("config_file", "default") for info, _ in sets[:-2]]
    run = work / "run"
    mod = [python, "-m", "causeway_train.detector"]
    onnx_path = out_dir / f"{card['name']}.onnx"
    eval_json = run / "evaluation.json"
    cmds += [
        [*mod, "train", "--train", *train_dirs, "--val", val_dir, "--out", str(run), *training_flags(card)],
        [*mod, "export", "--run", str(run), "--out", str(onnx_path)],
        [*mod, "evaluate", "--model", str(onnx_path), "--data", eval_dir, "--json", str(eval_json)],
        [*mod, "card", "--run", str(run), "--onnx", str(onnx_path), "--evaluation", str(eval_json),
         "--train-data", *train_dirs, "--train-config", *configs, "--val-data", val_dir, "--eval-data", eval_dir,
         "--out", str(out_dir / f"{card['name']}.card.json")],
    ]
    return cmds
