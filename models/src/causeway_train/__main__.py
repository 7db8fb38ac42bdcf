"""`python -m causeway_train train|export|evaluate` — see models/README.md."""

from __future__ import annotations

import argparse
import json
import os
import sys

# Before torch loads libgomp: spinning OpenMP workers collapse throughput (8x measured) when
# the two cores are shared with other jobs, such as Rust builds.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
from pathlib import Path

from .variants import REFERENCE, VARIANTS


def _ints(s: str) -> list[int]:
    try:
        return [int(x) for x in s.split(",") if x]
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {s!r}") from e


def _scenario_weight(s: str) -> tuple[str, float]:
    name, sep, weight = s.partition("=")
    try:
        if not sep or not name:
            raise ValueError
        return name, float(weight)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"expected SCENARIO=WEIGHT, e.g. stop_no_object=3, got {s!r}") from e


# ModelConfig fields `train` takes as flags (besides --blocks): one list for the parser and for
# what reaches the config, so a flag cannot be accepted and then dropped.
MODEL_OVERRIDES = [("input-width", int), ("input-height", int), ("frames", int), ("width", int),
                   ("hidden", int), ("roi-size", int), ("roi-channels", int), ("dropout", float),
                   ("roi-stage", int), ("geometry", int)]


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m causeway_train", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)

    t = sub.add_parser("train", help="train a variant with (or without) intervention")
    t.add_argument("--data", required=True, help="dataset directory (with dataset.json)")
    t.add_argument("--out", required=True, help="run directory to create")
    t.add_argument("--variant", default=REFERENCE, choices=sorted(VARIANTS))
    t.add_argument("--epochs", type=int, default=10)
    t.add_argument("--batch-size", type=int, default=16)
    t.add_argument("--lr", type=float, default=5e-4)
    t.add_argument("--weight-decay", type=float, default=5e-4)
    t.add_argument("--optimizer", choices=["adam", "adamw"], default="adam",
                   help="adam: L2 weight decay, as the paper; adamw: decoupled decay (models/README.md)")
    t.add_argument("--lr-schedule", choices=["constant", "cosine"], default="constant",
                   help="constant: the paper's; cosine: decayed to zero over the planned steps")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--scenario-weight", action="append", default=[], type=_scenario_weight,
                   metavar="SCENARIO=W", help="draw that scenario's windows W times as often (repeatable)")
    t.add_argument("--max-minutes", type=float, default=None, help="stop training after this wall time")
    t.add_argument("--max-steps", type=int, default=None,
                   help="stop training after this many optimiser steps (a budget that does not depend on the CPU's load)")
    t.add_argument("--limit-clips", type=int, default=None, help="use at most this many clips per split")
    t.add_argument("--class-weights", choices=["balanced", "none"], default="balanced")
    iv = t.add_mutually_exclusive_group()
    iv.add_argument("--intervention", dest="intervention", action="store_true", default=None,
                    help="force training with intervention on")
    iv.add_argument("--no-intervention", dest="intervention", action="store_false",
                    help="force training with intervention off")
    t.add_argument("--hole-rate", type=float, default=0.5,
                   help="with intervention: chance of one hole per window whatever its label (the "
                        "removal in an eligible go window, a background decoy otherwise)")
    t.add_argument("--paper-algorithm", action="store_true",
                   help="with intervention: Algorithm 1 exactly (every eligible go window, no decoys); "
                        "the same as --scheme paper")
    t.add_argument("--scheme", choices=["paper", "balanced", "matched", "counterfactual", "reviewed"], default=None,
                   help="training-time intervention scheme (models/README.md); default balanced, the v1 one")
    rv = t.add_mutually_exclusive_group()
    rv.add_argument("--reviewed", default=None, metavar="FILE_OR_DIR",
                    help="--scheme reviewed: the clips whose risk labels count as reviewed, as a clip id list "
                         "(JSON list, or one id a line) or a reviewed data set directory (causeway export "
                         "--format dataset)")
    rv.add_argument("--reviewed-clips", type=int, default=None, metavar="N",
                    help="--scheme reviewed: N training clips drawn at random count as reviewed (the simulated "
                         "learning curve; nested across N for one --reviewed-seed)")
    t.add_argument("--reviewed-seed", type=int, default=0, help="the draw of --reviewed-clips")
    t.add_argument("--remove-all", type=float, default=0.0, metavar="SHARE",
                   help="--scheme counterfactual: this share of hole events removes every object of the "
                        "window, trained with go except where a light or sign stopped the ego (0: off)")
    t.add_argument("--select-every", type=int, default=0, metavar="STEPS",
                   help="every STEPS optimiser steps and at the end, score the model on the validation split "
                        "(HDD mAcc and stop_no_object false alarms, equal weights) and keep the best as the "
                        "run's model (0: the last weights)")
    t.add_argument("--device", default=None, help="cpu or cuda (default: cuda when present)")
    t.add_argument("--log-every", type=int, default=20)
    t.add_argument("--threads", type=int, default=None, help="torch CPU threads")
    for name, kind in MODEL_OVERRIDES:
        t.add_argument(f"--{name}", type=kind, default=None, help="model config override")
    t.add_argument("--blocks", type=_ints, default=None, help="model config override, e.g. 2,2,2")

    e = sub.add_parser("export", help="write the ONNX graphs and the model card of a run")
    e.add_argument("--run", required=True)
    e.add_argument("--out-dir", default="models")
    e.add_argument("--name", required=True, help="e.g. causeway-synth-v2")
    e.add_argument("--no-split", action="store_true", help="monolithic graph only")
    e.add_argument("--no-parity", action="store_true", help="skip the onnxruntime parity check")

    v = sub.add_parser("evaluate", help="go/stop and risk-object accuracy of a run")
    src = v.add_mutually_exclusive_group(required=True)
    src.add_argument("--run", help="a run directory")
    src.add_argument("--onnx", help="a shipped monolithic graph (its .card.json beside it), e.g. models/causeway-synth-v2.onnx")
    v.add_argument("--data", required=True)
    v.add_argument("--split", default="val", choices=["train", "val", "test"])
    v.add_argument("--mask-mode", choices=["conv", "rgb", "feature"], default=None,
                   help="removal operator (default: the run's); feature = the engine's feature-map operator")
    v.add_argument("--limit-clips", type=int, default=None)
    v.add_argument("--json", default=None, help="also write the numbers to this file")
    v.add_argument("--device", default=None)
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = parser().parse_args(argv)
    # Imported here so `--help` answers without loading torch.
    if args.command == "train":
        from .train import TrainConfig, train

        overrides = {k.replace("-", "_"): getattr(args, k.replace("-", "_"))
                     for k in [name for name, _ in MODEL_OVERRIDES] + ["blocks"]}
        tc = TrainConfig(data=args.data, out=args.out, variant=args.variant, epochs=args.epochs,
                         batch_size=args.batch_size, lr=args.lr, weight_decay=args.weight_decay,
                         optimizer=args.optimizer, lr_schedule=args.lr_schedule, seed=args.seed,
                         scenario_weight=dict(args.scenario_weight),
                         max_minutes=args.max_minutes, max_steps=args.max_steps, limit_clips=args.limit_clips,
                         class_weights=args.class_weights, intervention=args.intervention,
                         hole_rate=None if args.paper_algorithm or args.scheme == "paper" else args.hole_rate,
                         scheme="paper" if args.paper_algorithm else args.scheme,
                         reviewed=args.reviewed, reviewed_clips=args.reviewed_clips,
                         reviewed_seed=args.reviewed_seed, remove_all=args.remove_all,
                         select_every=args.select_every,
                         log_every=args.log_every, device=args.device, threads=args.threads,
                         model={k: v for k, v in overrides.items() if v is not None})
        metrics = train(tc, argv=["python -m causeway_train", *argv])
        print(json.dumps({k: v for k, v in metrics.items() if k != "val"}))
        if "val" in metrics:
            print(json.dumps(_summary(metrics["val"]), indent=2))
        return 0
    if args.command == "export":
        from .export import export_graphs, parity, write_card
        from .hires import HiresConfig
        from .train import load_run

        model, config = load_run(args.run)
        # The split pair's contract (ego_feature = mean of feature_map) holds only when the
        # object branch pools the last stage; other models ship the monolithic graph only.
        # A box-only model has no encoder to split off.
        # The high-resolution object branch (hires.py) reads a second map per frame: monolithic only.
        split = (not args.no_split and model.cfg.aggregation == "mean" and model.cfg.roi_stage == 0
                 and not isinstance(model.cfg, HiresConfig)
                 and model.cfg.backbone != "none")
        files = export_graphs(model, Path(args.out_dir), args.name, split=split)
        report = None if args.no_parity else parity(model, files)
        mpath = Path(args.run) / "metrics.json"
        metrics = json.loads(mpath.read_text()) if mpath.exists() else None
        card = write_card(model, files, args.name, config, metrics, report)
        print(json.dumps({"card": str(card), "files": {k: str(v) for k, v in files.items()}, "parity": report},
                         indent=2))
        return 0
    if args.command == "evaluate":
        import torch

        from .batches import WindowSet, cache_frames
        from .dataset import read_dataset
        from .evaluate import evaluate
        from .train import load_run, pick_device

        device = pick_device(args.device)
        if args.onnx:
            from .onnx_model import OnnxModel

            model, device = OnnxModel(args.onnx), torch.device("cpu")
        else:
            model, _ = load_run(args.run, device)
        cfg = model.cfg
        ds = read_dataset(args.data, splits=(args.split,), limit=args.limit_clips)
        clips = ds.clips[args.split]
        frames = cache_frames(clips, cfg.input_width, cfg.input_height, ds.manifest, f"decode {args.split}")
        windows = WindowSet(clips, frames, ds.manifest, cfg.frames, cfg.input_width, cfg.input_height)
        result = evaluate(model, windows, device, mask_mode=args.mask_mode, keep_windows=bool(args.json))
        result["split"] = args.split
        if args.json:
            Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
        print(json.dumps(_summary(result), indent=2))
        return 0
    return 2


def _summary(val: dict) -> dict:
    return {
        "mask_mode": val["mask_mode"],
        "go_stop_accuracy": {k: round(v["accuracy"], 4) for k, v in val["go_stop"].items()},
        "risk_top1": {k: f"{v['top1']:.3f} (random {v['random_top1']:.3f}, n={v['windows']})"
                      for k, v in val["risk"].items()},
        "risk_macc": {k: round(v["macc"], 4) for k, v in val["risk"].items()},
        "causal_contrast": {k: "  ".join(f"{n}={'-' if v[n] is None else f'{v[n]:+.3f}'}" for n in
                                         ("d_risk", "d_nonrisk", "d_background", "d_risk_list_only"))
                            for k, v in val.get("contrast", {}).items()},
    }


if __name__ == "__main__":
    try:
        sys.exit(main())
    except (FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(1)
