"""Training loop: AdamW, linear warm-up then cosine decay, an EMA of the weights (what is
evaluated and exported), horizontal flips and brightness/contrast jitter, periodic validation
AP50 on a held-out data set. Deterministic for a seed and thread count (one process, no
workers). Checkpoints (`RUN/last.pt`, `RUN/best.pt` by validation mean AP50) hold the EMA
weights, so a run stopped early still leaves a usable model.
"""

from __future__ import annotations

import copy
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import torch

from . import CLASS_NAMES, MIN_HEIGHT_PX
from .data import FrameSet, load_frames
from .loss import detection_loss
from .metrics import evaluate_detections, postprocess, summarise
from .model import Detector, DetectorConfig, parameter_count


class ModelEma:
    """Exponential moving average of the weights, decay ramped up as in Ultralytics:
    d = decay * (1 - exp(-updates / tau))."""

    def __init__(self, model: torch.nn.Module, decay: float, tau: float):
        self.ema = copy.deepcopy(model).eval()
        for p in self.ema.parameters():
            p.requires_grad_(False)
        self.decay, self.tau, self.updates = decay, tau, 0

    @torch.no_grad()
    def update(self, model: torch.nn.Module) -> None:
        self.updates += 1
        d = self.decay * (1 - math.exp(-self.updates / self.tau))
        msd = model.state_dict()
        for k, v in self.ema.state_dict().items():
            if v.dtype.is_floating_point:
                v.mul_(d).add_(msd[k].detach(), alpha=1 - d)
            else:
                v.copy_(msd[k])


def augment(images: torch.Tensor, boxes: list[torch.Tensor], gen: torch.Generator, flip: float,
            brightness: float, contrast: float, rows: tuple[int, int]) -> tuple[torch.Tensor, list[torch.Tensor]]:
    """images float [B, 3, H, W] in [0, 1]; jitter touches only the picture rows (not the pad)."""
    b, _, _, w = images.shape
    out_boxes = []
    do_flip = torch.rand(b, generator=gen) < flip
    for i in range(b):
        bx = boxes[i]
        if do_flip[i]:
            images[i] = images[i].flip(-1)
            bx = torch.stack([w - bx[:, 2], bx[:, 1], w - bx[:, 0], bx[:, 3]], dim=1)
        out_boxes.append(bx)
    gain = 1 + (torch.rand(b, 1, 1, 1, generator=gen) * 2 - 1) * brightness
    con = 1 + (torch.rand(b, 1, 1, 1, generator=gen) * 2 - 1) * contrast
    top, bottom = rows
    pic = images[:, :, top:bottom]
    mean = pic.mean(dim=(1, 2, 3), keepdim=True)
    images[:, :, top:bottom] = ((pic - mean) * con + mean * gain).clamp(0, 1)
    return images, out_boxes


@torch.no_grad()
def concat(sets: list[FrameSet]) -> FrameSet:
    if len(sets) == 1:
        return sets[0]
    if any(s.letterbox != sets[0].letterbox for s in sets):
        raise ValueError("training data sets of different frame sizes")
    return FrameSet(np.concatenate([s.images for s in sets]), [b for s in sets for b in s.boxes],
                    [l for s in sets for l in s.labels], [n for s in sets for n in s.names], sets[0].letterbox)


def predict(model: Detector, frames: FrameSet, batch: int = 32, conf: float = 0.001, iou: float = 0.5,
            max_det: int = 100) -> list:
    model.eval()
    dets = []
    for start in range(0, len(frames), batch):
        x = torch.from_numpy(frames.images[start:start + batch]).float().div_(255)
        out = model(x).numpy()
        dets.extend(postprocess(o, conf=conf, iou=iou, max_det=max_det) for o in out)
    return dets


def validate(model: Detector, frames: FrameSet) -> dict:
    dets = predict(model, frames)
    # boxes in input pixels; the letterbox scale is 1 for 320x180 -> 320x192, so the 12 px rule
    # in frame pixels is min_height * scale in input pixels
    gts = list(zip(frames.boxes, frames.labels))
    per_class = evaluate_detections(dets, gts, len(CLASS_NAMES), MIN_HEIGHT_PX * frames.letterbox.scale)
    return summarise(per_class, CLASS_NAMES)


def lr_at(step: int, total: int, warmup: int, lr: float, final: float) -> float:
    if step < warmup:
        return lr * (step + 1) / warmup
    t = (step - warmup) / max(1, total - warmup)
    return final * lr + (1 - final) * lr * 0.5 * (1 + math.cos(math.pi * t))


def train(args) -> None:
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    log_file = open(out / "log.txt", "a")

    def log(msg: str) -> None:
        line = f"[{time.strftime('%H:%M:%S')}] {msg}"
        print(line, flush=True)
        log_file.write(line + "\n")
        log_file.flush()

    log(f"argv: {' '.join(sys.argv)}")
    t0 = time.time()
    sets = [load_frames(d, splits=("train", "val", "test"), max_clips=args.train_clips,
                         frame_step=args.frame_step, log=log) for d in args.train]
    train_set = concat(sets)
    val_set = load_frames(args.val, splits=("train", "val", "test"), max_clips=args.val_clips,
                          frame_step=args.val_frame_step, log=log)
    counts = np.bincount(np.concatenate(train_set.labels), minlength=len(CLASS_NAMES))
    log(f"train frames {len(train_set)} ({dict(zip(CLASS_NAMES, counts.tolist()))} boxes), "
        f"val frames {len(val_set)}, read in {time.time() - t0:.0f}s")

    cfg = DetectorConfig(widths=tuple(args.widths), depths=tuple(args.depths), neck=args.neck, head=args.head)
    model = Detector(cfg)
    log(f"model {cfg.to_dict()}, {parameter_count(model)} parameters")
    decay, no_decay = [], []
    for name, p in model.named_parameters():
        (no_decay if p.ndim <= 1 else decay).append(p)
    opt = torch.optim.AdamW([{"params": decay, "weight_decay": args.weight_decay},
                             {"params": no_decay, "weight_decay": 0.0}], lr=args.lr, betas=(0.9, 0.999))
    ema = ModelEma(model, args.ema_decay, args.ema_tau)
    gen = torch.Generator().manual_seed(args.seed)
    lb = train_set.letterbox
    rows = (lb.top, lb.top + lb.new_h)
    steps_per_epoch = len(train_set) // args.batch
    total = args.max_steps if args.max_steps else args.epochs * steps_per_epoch
    log(f"{total} steps of {args.batch} ({total / steps_per_epoch:.2f} epochs)")
    points, strides = model.points, model.strides
    best, history = -1.0, []
    step, t_train = 0, time.time()
    stopped_early = False
    while step < total:
        perm = torch.randperm(len(train_set), generator=gen)
        for start in range(0, steps_per_epoch * args.batch, args.batch):
            if step >= total:
                break
            if (args.time_limit_min and time.time() - t_train > args.time_limit_min * 60) or (
                    args.stop_step and step >= args.stop_step):
                stopped_early = True
                break
            idx = perm[start:start + args.batch].numpy()
            images = torch.from_numpy(train_set.images[idx]).float().div_(255)
            boxes = [torch.from_numpy(train_set.boxes[i]) for i in idx]
            labels = [torch.from_numpy(train_set.labels[i]) for i in idx]
            images, boxes = augment(images, boxes, gen, args.flip, args.brightness, args.contrast, rows)
            for g in opt.param_groups:
                g["lr"] = lr_at(step, total, args.warmup, args.lr, args.final_lr)
            model.train()
            with torch.autocast("cpu", dtype=torch.bfloat16, enabled=args.bf16):
                logits, ltrb = model.raw(images)
            loss, parts = detection_loss(logits, model.decode(ltrb), points, strides, boxes, labels,
                                         args.cls_weight, args.box_weight, args.topk)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), 10.0)
            opt.step()
            ema.update(model)
            step += 1
            if step % 25 == 0 or step == 1:
                el = time.time() - t_train
                log(f"step {step}/{total} loss {loss.item():.3f} cls {parts['cls']:.3f} box {parts['box']:.3f} "
                    f"pos/img {parts['pos']:.1f} lr {opt.param_groups[0]['lr']:.2e} "
                    f"{step * args.batch / el:.1f} img/s {el / 60:.1f} min")
            if step % args.eval_every == 0 or step == total:
                metrics = validate(ema.ema, val_set)
                history.append({"step": step, "minutes": (time.time() - t_train) / 60, **{
                    k: round(v["ap50"], 4) for k, v in metrics.items()}})
                log("val " + json.dumps(history[-1]))
                save(out / "last.pt", ema.ema, cfg, args, step, metrics)
                if metrics["mean"]["ap50"] > best:
                    best = metrics["mean"]["ap50"]
                    save(out / "best.pt", ema.ema, cfg, args, step, metrics)
        if stopped_early:
            break
    if stopped_early:
        log(f"stopped at step {step} of {total} (time limit or --stop-step)")
        metrics = validate(ema.ema, val_set)
        history.append({"step": step, "minutes": (time.time() - t_train) / 60,
                        **{k: round(v["ap50"], 4) for k, v in metrics.items()}})
        log("val " + json.dumps(history[-1]))
        save(out / "last.pt", ema.ema, cfg, args, step, metrics)
    train_seconds = time.time() - t_train
    summary = {
        "argv": sys.argv, "steps": step, "steps_planned": total, "stopped_early": stopped_early,
        "epochs": step / steps_per_epoch, "train_seconds": round(train_seconds, 1),
        "train_frames": len(train_set), "val_frames": len(val_set),
        "train_boxes": dict(zip(CLASS_NAMES, counts.tolist())),
        "images_per_s": round(step * args.batch / train_seconds, 2), "history": history,
        "threads": args.threads, "hardware": hardware(),
        "torch": torch.__version__,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    log(f"done: {step} steps in {train_seconds / 60:.1f} min")


def hardware() -> str:
    try:
        model = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        model = platform.processor() or platform.machine()
    return f"{model}, {os.cpu_count()} logical CPUs"


def save(path: Path, model: Detector, cfg: DetectorConfig, args, step: int, metrics: dict) -> None:
    torch.save({"model": model.state_dict(), "config": cfg.to_dict(), "step": step, "metrics": metrics,
                "args": vars(args)}, path)


def load_checkpoint(path: str | Path) -> tuple[Detector, dict]:
    ckpt = torch.load(path, map_location="cpu", weights_only=False)
    model = Detector(DetectorConfig.from_dict(ckpt["config"]))
    model.load_state_dict(ckpt["model"])
    return model.eval(), ckpt


def add_arguments(p) -> None:
    p.add_argument("--train", required=True, nargs="+", help="data sets to train on (all their splits)")
    p.add_argument("--val", required=True, help="held-out data set for validation AP")
    p.add_argument("--out", required=True)
    p.add_argument("--train-clips", type=int, default=None, help="at most this many clips of each --train set")
    p.add_argument("--val-clips", type=int, default=None)
    p.add_argument("--frame-step", type=int, default=1, help="use every k-th frame of a training clip")
    p.add_argument("--val-frame-step", type=int, default=3)
    p.add_argument("--epochs", type=int, default=10)
    p.add_argument("--max-steps", type=int, default=0)
    p.add_argument("--time-limit-min", type=float, default=0.0, help="safety stop (0: none)")
    p.add_argument("--stop-step", type=int, default=0,
                   help="stop after this many steps of the --max-steps schedule (0: run it all); the card "
                        "records a run stopped by its time limit this way, so it reproduces exactly")
    p.add_argument("--batch", type=int, default=16)
    p.add_argument("--lr", type=float, default=2e-3)
    p.add_argument("--final-lr", type=float, default=0.05, help="last lr as a fraction of --lr")
    p.add_argument("--warmup", type=int, default=150)
    p.add_argument("--weight-decay", type=float, default=0.05)
    p.add_argument("--ema-decay", type=float, default=0.9995)
    p.add_argument("--ema-tau", type=float, default=300.0)
    p.add_argument("--flip", type=float, default=0.5)
    p.add_argument("--brightness", type=float, default=0.25)
    p.add_argument("--contrast", type=float, default=0.2)
    p.add_argument("--cls-weight", type=float, default=1.0)
    p.add_argument("--box-weight", type=float, default=2.5)
    p.add_argument("--topk", type=int, default=10)
    p.add_argument("--widths", type=int, nargs=4, default=[32, 64, 96, 128])
    p.add_argument("--depths", type=int, nargs=4, default=[1, 2, 2, 1])
    p.add_argument("--neck", type=int, default=64)
    p.add_argument("--head", type=int, default=64)
    p.add_argument("--eval-every", type=int, default=250)
    p.add_argument("--bf16", action="store_true", help="bfloat16 autocast for the forward (CPU AMX/AVX512-BF16)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2)
