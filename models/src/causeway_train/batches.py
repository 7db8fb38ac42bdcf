"""Windows as model inputs: cached frames, masks, scaled boxes, training-time intervention,
and padding objects to a batch.

Inputs follow `docs/model-contract.md`: frames normalised as `x' = (x/255 - mean) / std`
on RGB after resizing to the model input; boxes scaled from dataset pixels to input pixels by
`input.width / image.width` and `input.height / image.height`; objects padded with
`obj_valid = 0`.
"""

from __future__ import annotations

import numpy as np
import torch
from torch.utils.data import Dataset as TorchDataset
from tqdm import tqdm

from .dataset import Clip, Manifest, Window, clip_windows, load_frames
from .intervention import choose_removal, decoy_boxes, erase_box, remove_object

SCALE = 1.0 / 255.0
MEAN = (0.485, 0.456, 0.406)
STD = (0.229, 0.224, 0.225)


def normalise(frames: torch.Tensor) -> torch.Tensor:
    """uint8 [..., 3, H, W] -> float32, the card's normalisation."""
    mean = torch.tensor(MEAN, dtype=torch.float32, device=frames.device).view(3, 1, 1)
    std = torch.tensor(STD, dtype=torch.float32, device=frames.device).view(3, 1, 1)
    return (frames.to(torch.float32) * SCALE - mean) / std


def cache_frames(clips: list[Clip], width: int, height: int, manifest: Manifest, desc: str) -> list[np.ndarray]:
    return [load_frames(c, width, height, manifest) for c in tqdm(clips, desc=desc, unit="clip", leave=False)]


class WindowSet(TorchDataset):
    """Every T-frame window of some clips. With `intervention`, a `go` window with N > 1
    objects loses one object chosen uniformly, seeded by (seed, epoch, window index) so a run
    is reproducible whatever the loader order. That is the paper's Algorithm 1
    (`hole_rate=None`). With `hole_rate=p` every window gets one hole with probability p,
    whatever its label: the removal for an eligible go window, a background-only decoy
    (`intervention.decoy_boxes`) for any other — so that "there is a hole" says nothing about
    the label."""

    def __init__(self, clips: list[Clip], frames: list[np.ndarray], manifest: Manifest, t: int,
                 width: int, height: int, intervention: bool = False, seed: int = 0,
                 hole_rate: float | None = None):
        self.clips, self.frames, self.t = clips, frames, t
        self.width, self.height = width, height
        self.scale = np.array(
            [width / manifest.width, height / manifest.height] * 2, dtype=np.float32
        )
        self.windows: list[Window] = [w for i, c in enumerate(clips) for w in clip_windows(c, i, t)]
        self.intervention, self.seed, self.epoch = intervention, seed, 0
        self.hole_rate = hole_rate

    def __len__(self) -> int:
        return len(self.windows)

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def scaled_boxes(self, w: Window) -> np.ndarray:
        return w.boxes * self.scale

    def frames_of(self, w: Window) -> np.ndarray:
        return self.frames[w.clip][w.end - self.t + 1: w.end + 1]

    def __getitem__(self, i: int) -> dict:
        w = self.windows[i]
        boxes = self.scaled_boxes(w)
        masks = np.ones((self.t, 1, self.height, self.width), dtype=np.float32)
        removed = -1
        if self.intervention:
            rng = np.random.default_rng([self.seed, self.epoch, i])
            if self.hole_rate is None:
                # The paper's Algorithm 1 as written: every eligible go window, nothing else.
                k = choose_removal(w.label, boxes.shape[1], rng)
            elif rng.random() < self.hole_rate:
                # Balanced: one hole with the same chance whatever the label — the removal
                # for an eligible go window, a background decoy for any other.
                k = choose_removal(w.label, boxes.shape[1], rng)
                if k is None:
                    hole = decoy_boxes(boxes, self.width, self.height, rng)
                    if hole is not None:
                        for f in range(self.t):
                            erase_box(masks[f], hole[f])
            else:
                k = None
            if k is not None:
                masks, boxes = remove_object(masks, boxes, k)
                removed = w.track_ids[k]
        return {
            "frames": torch.from_numpy(np.ascontiguousarray(self.frames_of(w))),
            "masks": torch.from_numpy(masks),
            "boxes": torch.from_numpy(np.ascontiguousarray(boxes, dtype=np.float32)),
            "label": w.label,
            "removed": removed,
        }


def collate(items: list[dict]) -> dict:
    """Stacks windows, padding objects to the batch's largest N with invalid zero boxes."""
    b = len(items)
    t = items[0]["boxes"].shape[0]
    n = max(it["boxes"].shape[1] for it in items)
    boxes = torch.zeros(b, t, n, 4)
    valid = torch.zeros(b, n)
    for i, it in enumerate(items):
        k = it["boxes"].shape[1]
        boxes[i, :, :k] = it["boxes"]
        valid[i, :k] = 1.0
    return {
        "frames": torch.stack([it["frames"] for it in items]),
        "masks": torch.stack([it["masks"] for it in items]),
        "boxes": boxes,
        "obj_valid": valid,
        "label": torch.tensor([it["label"] for it in items], dtype=torch.long),
        "removed": torch.tensor([it["removed"] for it in items], dtype=torch.long),
    }
