"""python -m causeway_train.detector {train,export,evaluate,latency,card,commands} ..."""

from __future__ import annotations

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # before torch: see causeway_train.__main__

import argparse
import json
import shlex
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog="python -m causeway_train.detector", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)

    from .train import add_arguments

    add_arguments(sub.add_parser("train", help="train on simulated data"))

    e = sub.add_parser("export", help="export a run's checkpoint to ONNX")
    e.add_argument("--run", required=True)
    e.add_argument("--checkpoint", default="best", choices=["best", "last"])
    e.add_argument("--out", required=True, help="the .onnx path")

    v = sub.add_parser("evaluate", help="per-class AP of an ONNX detector on a data set")
    v.add_argument("--model", required=True)
    v.add_argument("--data", required=True)
    v.add_argument("--max-clips", type=int, default=None)
    v.add_argument("--frame-step", type=int, default=1)
    v.add_argument("--conf", type=float, default=None)
    v.add_argument("--iou", type=float, default=None)
    v.add_argument("--threads", type=int, default=2)
    v.add_argument("--json", default=None, help="write the result here too")

    la = sub.add_parser("latency", help="ONNX Runtime forward latency")
    la.add_argument("--model", required=True)
    la.add_argument("--threads", type=int, default=2)
    la.add_argument("--runs", type=int, default=200)

    c = sub.add_parser("card", help="write the model card")
    c.add_argument("--run", required=True)
    c.add_argument("--onnx", required=True)
    c.add_argument("--evaluation", required=True, help="evaluate --json output")
    c.add_argument("--train-data", required=True, nargs="+")
    c.add_argument("--train-config", nargs="+", default=None,
                   help="the simulator config of each --train-data set (a TOML path or 'default')")
    c.add_argument("--val-data", required=True)
    c.add_argument("--eval-data", required=True)
    c.add_argument("--out", required=True)

    k = sub.add_parser("commands", help="print the commands that remake the shipped detector from its card")
    k.add_argument("--card", required=True)
    k.add_argument("--work", required=True)
    k.add_argument("--out-dir", required=True)
    k.add_argument("--causeway", required=True)
    k.add_argument("--python", default=sys.executable)

    args = p.parse_args(argv)
    if args.command == "train":
        from .train import train

        train(args)
    elif args.command == "export":
        import torch

        torch.set_num_threads(2)
        from .export import export_onnx, sha256
        from .train import load_checkpoint

        model, ckpt = load_checkpoint(Path(args.run) / f"{args.checkpoint}.pt")
        path = export_onnx(model, args.out)
        print(f"exported step {ckpt['step']} ({args.checkpoint}.pt) to {path}: {path.stat().st_size} bytes, "
              f"sha256 {sha256(path)}")
    elif args.command == "evaluate":
        from .evaluate import AP_CONF, NMS_IOU, evaluate, latency_ms

        result = evaluate(args.model, args.data, max_clips=args.max_clips, frame_step=args.frame_step,
                          conf=AP_CONF if args.conf is None else args.conf,
                          iou=NMS_IOU if args.iou is None else args.iou, threads=args.threads)
        result["latency"] = latency_ms(args.model, threads=args.threads)
        result["command"] = shlex.join(["python", "-m", "causeway_train.detector", *sys.argv[1:]])
        text = json.dumps(result, indent=2)
        print(text)
        if args.json:
            Path(args.json).parent.mkdir(parents=True, exist_ok=True)
            Path(args.json).write_text(text + "\n")
    elif args.command == "latency":
        from .evaluate import latency_ms

        print(json.dumps(latency_ms(args.model, threads=args.threads, runs=args.runs)))
    elif args.command == "card":
        import torch

        from .card import build_card
        from .model import parameter_count
        from .train import load_checkpoint

        run = Path(args.run)
        summary = json.loads((run / "summary.json").read_text())
        evaluation = json.loads(Path(args.evaluation).read_text())
        model, ckpt = load_checkpoint(run / "best.pt")
        model_info = {"architecture": "C2f (CSP) backbone, FPN neck (strides 8/16/32), decoupled anchor-free "
                                      "head (class logits + softplus ltrb distances), task-aligned assignment, "
                                      "BCE + GIoU, decoded in the graph",
                      "config": model.cfg.to_dict(), "parameters": parameter_count(model),
                      "checkpoint": "best.pt (EMA weights, best validation mean AP50)", "checkpoint_step": ckpt["step"],
                      "validation_at_checkpoint": {k: round(v["ap50"], 4) for k, v in ckpt["metrics"].items()}}
        card = build_card(Path(args.onnx), summary, evaluation, evaluation["latency"], model_info,
                          args.train_data, args.train_config or ["default"] * len(args.train_data),
                          args.val_data, args.eval_data,
                          evaluation.get("command", ""))
        Path(args.out).write_text(json.dumps(card, indent=2) + "\n")
        print(f"wrote {args.out}")
    elif args.command == "commands":
        from .card import commands

        card = json.loads(Path(args.card).read_text())
        for cmd in commands(card, Path(args.work), Path(args.out_dir), args.causeway, args.python):
            print(shlex.join(cmd))


if __name__ == "__main__":
    main()
