"""Training with intervention (paper, Algorithm 1) and the run directory it leaves.

A run directory holds: `config.json` (variant, model config, training settings, data set,
the command), `log.jsonl` (one JSON object per logged step and per epoch), `model.safetensors`
(the weights after the latest epoch, or with `select_every` the chosen ones, the latest then in
`model-last.safetensors`), `metrics.json` (the final validation numbers). Adam with
the paper's learning rate 5e-4 and weight decay 5e-4 (or AdamW, `optimizer`), batch 16; the epoch count is the paper's
10, cut short by `max_minutes` for CPU budgets, or by `max_steps` (the same number of optimiser
steps for every run of a comparison, whatever else shares the CPU).
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from safetensors.torch import load_file, save_file
from torch.utils.data import DataLoader, WeightedRandomSampler
from tqdm import tqdm

from .batches import WindowSet, cache_frames, collate, normalise
from .dataset import GO, STOP, read_dataset
from .evaluate import HDD_SCENARIOS, evaluate, go_stop_accuracy, is_risk_sample, selection_score
from .hires import make_model_for, model_config
from .model import DrivingModel, logits_of, parameter_count
from .reviewed import resolve as resolve_reviewed
from .variants import variant as find_variant


@dataclass
class TrainConfig:
    data: str
    out: str
    variant: str = "partial_cnn_object"
    epochs: int = 10
    batch_size: int = 16
    lr: float = 5e-4
    weight_decay: float = 5e-4
    # "adam": Adam with the weight decay added to the gradient (L2), as the paper trains;
    # "adamw": decay decoupled from the gradient (Loshchilov & Hutter). Why the choice matters
    # here: on a loss plateau the data gradient is tiny, Adam normalises the L2 term to a full
    # step, and weights shrink by ~lr per step whatever their size; measured on benchmark v2,
    # the counterfactual scheme's conv weights lost 55-78 % of their norm in its first epoch
    # (balanced holes: 0-35 %) and it never left the plateau.
    optimizer: str = "adam"
    # "constant": the paper's fixed learning rate; "cosine": decayed to zero over the run's
    # planned steps (min(max_steps, epochs x batches per epoch)), so the budget's last steps
    # refine rather than jump — with a constant rate validation go/stop swung 0.75-0.90
    # between epochs of one run.
    lr_schedule: str = "constant"
    seed: int = 0
    # Windows of a scenario drawn this many times as often (sampling with replacement), e.g.
    # {"stop_no_object": 3}: a red light with a queued lead is the one scene where the lead's
    # removal still stops the ego, and it is 23 of 488 training clips against 82 congestion
    # clips that teach the opposite. Empty: every window once per epoch, shuffled.
    scenario_weight: dict = field(default_factory=dict)
    max_minutes: float | None = None
    max_steps: int | None = None
    limit_clips: int | None = None  # per split, for quick runs
    class_weights: str = "balanced"  # or "none"
    intervention: bool | None = None  # None: the variant's
    # One hole per window with this chance, whatever the label (removal or background decoy;
    # ours). None: the paper's Algorithm 1 exactly, which leaks the label (batches.WindowSet).
    hole_rate: float | None = 0.5
    # batches.SCHEMES; None: "paper" when hole_rate is None, else "balanced" (the v1 default).
    scheme: str | None = None
    # scheme "reviewed" (reviewed.py): whose risk labels count as reviewed — a clip id list file
    # or an exported reviewed data set directory (`reviewed`), or `reviewed_clips` training clips
    # drawn in the order `reviewed_seed` gives (the simulated learning curve).
    reviewed: str | None = None
    reviewed_clips: int | None = None
    reviewed_seed: int = 0
    # scheme "counterfactual": the share of hole events that first try the "remove every object"
    # counterfactual (batches.WindowSet.remove_all_label): go, except at a light or sign. 0: off.
    remove_all: float = 0.0
    # Checkpoint selection that counts false alarms (issue 28 item 5): every this many optimiser
    # steps and at the end, score the model on the validation split (`evaluate.selection_score`:
    # the four HDD scenarios' mAcc and 1 − stop_no_object false alarms, equal weights) and keep
    # the best-scoring weights as the run's model. Scoring does not touch the training's random
    # draws, so the last weights are the ones the run would have had without it. 0: the last
    # weights are the model (every shipped recipe).
    select_every: int = 0
    log_every: int = 20
    device: str | None = None
    threads: int | None = None  # torch CPU threads (default: torch's, one per core)
    model: dict = field(default_factory=dict)  # ModelConfig overrides on top of the variant


def pick_device(name: str | None) -> torch.device:
    if name:
        return torch.device(name)
    return torch.device("cuda" if torch.cuda.is_available() else "cpu")


def build_model(tc: TrainConfig) -> tuple[DrivingModel, bool]:
    v = find_variant(tc.variant)
    cfg = model_config({**v.model, **tc.model})
    intervention = v.intervention if tc.intervention is None else tc.intervention
    return make_model_for(cfg), intervention


class CheckpointSelection:
    """`select_every`: the candidates scored so far and the best one's weights (kept on disk as
    `model-best.safetensors`, not in memory, so a long run holds one extra copy at most there)."""

    def __init__(self, out: Path, every: int, val_set: WindowSet, device):
        scorable = any(c.scenario == "stop_no_object" for c in val_set.clips) or any(
            val_set.clips[w.clip].scenario in HDD_SCENARIOS and is_risk_sample(val_set.clips[w.clip], w.end)
            for w in val_set.windows)
        if not scorable:
            raise ValueError("--select-every: the validation split has no risk sample of an HDD scenario "
                             "and no stop_no_object clip to score a checkpoint on")
        self.out, self.every, self.val_set, self.device = out, every, val_set, device
        self.candidates: list[dict] = []
        self.best: dict | None = None

    def consider(self, model: DrivingModel, step: int, log: "JsonlLog") -> None:
        if self.candidates and self.candidates[-1]["step"] == step:
            return  # the last periodic candidate was the final step
        scored = selection_score(model, self.val_set, self.device)
        candidate = {"step": step, **scored}
        self.candidates.append(candidate)
        log.write(kind="select", **candidate)
        tqdm.write(f"step {step}: selection score {_fmt(scored['score'])} (HDD mAcc "
                   f"{_fmt(scored['mean_macc'])}, stop_no_object false alarms "
                   f"{_fmt(scored['stop_no_object_false_alarm'])})")
        # Ties keep the earlier candidate; an unscorable one (no window with an object) only
        # stands in until a scored one comes.
        if self.best is None or _rank(candidate) > _rank(self.best):
            self.best = candidate
            save_weights(model, self.out / "model-best.safetensors")

    def best_weights(self) -> dict:
        return load_file(str(self.out / "model-best.safetensors"))

    def record(self) -> dict:
        return {"every_steps": self.every,
                "rule": "mean of the four HDD scenarios' validation mAcc and 1 - stop_no_object false alarms",
                "chosen_step": self.best["step"] if self.best else None,
                "candidates": self.candidates}


def _rank(candidate: dict) -> float:
    return -1.0 if candidate["score"] is None else candidate["score"]


def _fmt(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.3f}"


def save_weights(model: DrivingModel, path: Path) -> None:
    state = {k: v.detach().cpu().contiguous() for k, v in model.state_dict().items()}
    tmp = path.with_suffix(".tmp")
    save_file(state, str(tmp))
    tmp.replace(path)


def load_run(run: Path | str, device="cpu") -> tuple[DrivingModel, dict]:
    """The trained model of a run directory (eval mode) and its config.json."""
    run = Path(run)
    cpath = run / "config.json"
    if not cpath.exists():
        raise FileNotFoundError(f"{cpath}: not a run directory (no config.json)")
    config = json.loads(cpath.read_text())
    model = make_model_for(model_config(config["model"]))
    wpath = run / "model.safetensors"
    if not wpath.exists():
        raise FileNotFoundError(f"{wpath}: the run has no weights yet")
    model.load_state_dict(load_file(str(wpath)), strict=True)
    return model.to(device).eval(), config


class JsonlLog:
    def __init__(self, path: Path):
        self.file = path.open("a")

    def write(self, **record) -> None:
        self.file.write(json.dumps(record) + "\n")
        self.file.flush()


def hardware(device) -> str:
    """What the run trained on, for the model card: the GPU's name, else the CPU's."""
    import os
    import platform

    if str(device).startswith("cuda"):
        return f"{torch.cuda.get_device_name(device)} (cuda)"
    cpu = platform.processor() or platform.machine()
    try:  # the model name, where Linux says it
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} logical CPUs"


def window_weights(train_set: WindowSet, tc: TrainConfig) -> np.ndarray:
    """How often each training window is drawn relative to the others (`scenario_weight`)."""
    unknown = sorted(set(tc.scenario_weight) - {c.scenario for c in train_set.clips})
    if unknown:
        raise ValueError(f"scenario_weight names {', '.join(unknown)}: no training clip has that scenario")
    if any(float(v) <= 0 for v in tc.scenario_weight.values()):
        raise ValueError("scenario_weight: every weight must be above 0")
    return np.array([float(tc.scenario_weight.get(train_set.clips[w.clip].scenario, 1.0))
                     for w in train_set.windows])


def train(tc: TrainConfig, argv: list[str] | None = None) -> dict:
    if tc.threads:
        torch.set_num_threads(tc.threads)
    torch.manual_seed(tc.seed)
    np.random.seed(tc.seed)
    device = pick_device(tc.device)
    out = Path(tc.out)
    if tc.scheme != "reviewed" and (tc.reviewed is not None or tc.reviewed_clips is not None):
        raise ValueError("--reviewed and --reviewed-clips are read only by --scheme reviewed")
    model, intervention = build_model(tc)
    cfg = model.cfg
    if tc.select_every < 0:
        raise ValueError(f"--select-every {tc.select_every}: a number of steps, or 0 for off")
    if tc.select_every and cfg.aggregation == "pixel":
        raise ValueError("--select-every scores removals by intervention; the pixel-attention baseline "
                         "is scored through its causality test instead")
    model.to(device)

    ds = read_dataset(tc.data, splits=("train", "val"), limit=tc.limit_clips)
    m = ds.manifest
    reviewed, reviewed_record = None, None
    if tc.scheme == "reviewed":
        if not intervention:
            raise ValueError("--scheme reviewed supervises removals: it needs training with intervention")
        reviewed, reviewed_record = resolve_reviewed(tc.data, m, ds.clips["train"], tc.reviewed,
                                                     tc.reviewed_clips, tc.reviewed_seed)
    # Only now, with the input known good: a bad input leaves no run directory behind.
    out.mkdir(parents=True, exist_ok=True)
    sets = {}
    for split in ("train", "val"):
        frames = cache_frames(ds.clips[split], cfg.input_width, cfg.input_height, m, f"decode {split}")
        sets[split] = WindowSet(ds.clips[split], frames, m, cfg.frames, cfg.input_width, cfg.input_height,
                                intervention=(split == "train" and intervention), seed=tc.seed,
                                hole_rate=tc.hole_rate, scheme=tc.scheme,
                                reviewed=reviewed, remove_all=tc.remove_all)
    train_set, val_set = sets["train"], sets["val"]
    if len(train_set) == 0:
        raise ValueError(f"{tc.data}: no training windows of {cfg.frames} frames")
    labels = np.array([w.label for w in train_set.windows])
    window_weight = window_weights(train_set, tc)
    # Balanced over the windows as drawn: an oversampled scenario counts as often as it is seen.
    counts = np.bincount(labels, weights=window_weight, minlength=2)
    weight = None
    if tc.class_weights == "balanced" and counts.min() > 0:
        weight = torch.tensor(counts.sum() / (2.0 * counts), dtype=torch.float32, device=device)

    generator = {
        "name": m.generator.get("name") if m.generator else None,
        "version": m.generator.get("version") if m.generator else None,
        "seed": m.generator.get("seed") if m.generator else None,
    }
    config = {
        "variant": tc.variant,
        "model": cfg.to_dict(),
        "intervention": intervention,
        "training": {k: v for k, v in vars(tc).items() if k not in ("model",)},
        "data": {
            "name": m.name, "path": str(Path(tc.data).resolve()), "image": [m.width, m.height],
            "fps": m.fps, "generator": generator,
            "clips": {s: len(ds.clips[s]) for s in ds.clips},
            "clips_in_manifest": sum(len(v) for v in m.splits.values()),
            "train_windows": len(train_set), "val_windows": len(val_set),
            "train_windows_go_stop": [int(counts[GO]), int(counts[STOP])],
        },
        **({"reviewed": reviewed_record} if reviewed_record is not None else {}),
        "parameters": parameter_count(model),
        "command": " ".join(argv if argv is not None else sys.argv),
        "device": str(device),
        "hardware": hardware(device),
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
    }
    (out / "config.json").write_text(json.dumps(config, indent=2) + "\n")
    log = JsonlLog(out / "log.jsonl")

    if tc.optimizer not in ("adam", "adamw"):
        raise ValueError(f"unknown optimizer {tc.optimizer!r}; one of adam, adamw")
    opt_class = torch.optim.AdamW if tc.optimizer == "adamw" else torch.optim.Adam
    optimiser = opt_class(model.parameters(), lr=tc.lr, weight_decay=tc.weight_decay)
    if tc.lr_schedule not in ("constant", "cosine"):
        raise ValueError(f"unknown lr_schedule {tc.lr_schedule!r}; one of constant, cosine")
    loader_gen = torch.Generator().manual_seed(tc.seed)
    order = dict(shuffle=True, generator=loader_gen)
    if tc.scenario_weight:
        order = dict(sampler=WeightedRandomSampler(window_weight.tolist(), num_samples=len(train_set),
                                                   replacement=True, generator=loader_gen))
    loader = DataLoader(train_set, batch_size=tc.batch_size, collate_fn=collate, num_workers=0,
                        drop_last=len(train_set) > tc.batch_size, **order)
    planned_steps = tc.epochs * len(loader)
    if tc.max_steps:
        planned_steps = min(planned_steps, tc.max_steps)
    scheduler = (torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, T_max=max(planned_steps, 1))
                 if tc.lr_schedule == "cosine" else None)
    # A partial CNN trained with intervention removes with the convolution mask (paper IV-C);
    # a model made for the feature operator is trained with the removal it will be asked.
    # A box-only model reads no mask: its removal is the object list's, whatever the label.
    train_mode = "feature" if cfg.mask_mode == "feature" else (
        "conv" if cfg.backbone in ("partial", "none") else "rgb")
    start = time.time()
    deadline = start + tc.max_minutes * 60 if tc.max_minutes else None
    step, windows_seen, stopped_early, train_seconds = 0, 0, False, 0.0
    epochs_done = 0
    selection = CheckpointSelection(out, tc.select_every, val_set, device) if tc.select_every else None
    for epoch in range(tc.epochs):
        train_set.set_epoch(epoch)
        model.train()
        model.encoder.mask_mode = train_mode
        running, running_ok, running_n = 0.0, 0, 0
        t_epoch = time.time()
        bar = tqdm(loader, desc=f"epoch {epoch + 1}/{tc.epochs}", unit="batch", leave=False)
        for batch in bar:
            logits = logits_of(model(normalise(batch["frames"].to(device)), batch["masks"].to(device),
                                     batch["boxes"].to(device), batch["obj_valid"].to(device)))
            y = batch["label"].to(device)
            loss = F.cross_entropy(logits, y, weight=weight)
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            optimiser.step()
            if scheduler is not None:
                scheduler.step()
            step += 1
            b = y.shape[0]
            windows_seen += b
            running += loss.item() * b
            running_ok += int((logits.argmax(1) == y).sum())
            running_n += b
            if step % tc.log_every == 0:
                elapsed = time.time() - start
                log.write(kind="step", step=step, epoch=epoch, loss=running / running_n,
                          train_accuracy=running_ok / running_n, lr=optimiser.param_groups[0]["lr"],
                          elapsed_s=round(elapsed, 2))
                bar.set_postfix(loss=f"{running / running_n:.3f}", acc=f"{running_ok / running_n:.2f}")
            finished = bool((deadline and time.time() > deadline) or (tc.max_steps and step >= tc.max_steps))
            if selection is not None and step % tc.select_every == 0 and not finished:
                # selection_score removes with the inference operator and puts train_mode back;
                # its passes leave the model in eval mode.
                selection.consider(model, step, log)
                model.train()
            if finished:
                stopped_early = True
                break
        train_seconds += time.time() - t_epoch
        model.encoder.mask_mode = cfg.mask_mode
        val = go_stop_accuracy(model, val_set, device, progress=False) if len(val_set) else {}
        save_weights(model, out / "model.safetensors")
        epochs_done = epoch + 1
        log.write(kind="epoch", epoch=epoch, step=step, train_loss=running / max(running_n, 1),
                  train_accuracy=running_ok / max(running_n, 1),
                  val_go_stop_accuracy=val.get("all", {}).get("accuracy"),
                  windows_per_s=windows_seen / max(train_seconds, 1e-9), elapsed_s=round(time.time() - start, 2),
                  partial_epoch=stopped_early)
        tqdm.write(f"epoch {epoch + 1}: loss {running / max(running_n, 1):.4f}, val go/stop "
                   f"{val.get('all', {}).get('accuracy', float('nan')):.3f}")
        if stopped_early:
            break

    if selection is not None:
        selection.consider(model, step, log)
        save_weights(model, out / "model-last.safetensors")
        model.load_state_dict(selection.best_weights())
        save_weights(model, out / "model.safetensors")
    metrics = {"epochs": epochs_done, "steps": step, "stopped_early": stopped_early,
               "train_seconds": round(train_seconds, 1),
               "train_windows_per_s": round(windows_seen / max(train_seconds, 1e-9), 2),
               "train_clips_per_s": round(windows_seen / max(train_seconds, 1e-9) / max(
                   len(train_set) / max(len(ds.clips["train"]), 1), 1e-9), 3)}
    if selection is not None:
        metrics["selection"] = selection.record()
    if len(val_set):
        metrics["val"] = evaluate(model, val_set, device)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    log.write(kind="final", **{k: v for k, v in metrics.items() if k != "val"})
    return metrics
