"""The box-only learned baseline (issue 24): a model that never looks at a pixel, trained with
the same data, labels, scheme and budget as the driving model, and scored by the same
intervention (drop a box).

Shape symbols as in `model.py` (B windows, T frames, N objects, G = GEOMETRY per frame):

    boxes [B,T,N,4] (+1 always-invalid dummy) -> box_geometry per frame [B,N,T,G]
      -> per object: the T frames' geometry and the T-1 frame-to-frame changes, flattened
         [B,N,(2T-1)G] -> MLP (hidden, hidden; ReLU) -> e_i [B,N+1,E]
    g = mean over valid i of e_i (+) max over valid i of e_i     [B,2E]
    g -> FC (cfg.fc) -> 2 logits, class order (go, stop)

Why it is shaped so:
- It is the sceptic's question made into a model: how much of "who made the driver stop?" can
  be read off where the boxes are and how they move, with the driving model's own training?
  So it reads exactly what the driving model's object branch reads besides pixels — the same
  `box_geometry` numbers of each box in each of the window's frames — and nothing the graph
  contract does not carry (the contract has no category input, and the driving model does
  not see categories either: it sees pixels).
- Permutation invariant (a shared per-object MLP, then masked mean and max pooling): object
  order is track-id order, which carries no meaning, and a removed object must simply be
  absent. Mean tells how crowded the scene is on average, max whether any one box is where a
  cause would be; both are needed for "one box in my lane and near".
- An MLP over the flattened window rather than a GRU over time: T = 3 frames is fixed by the
  card, so a recurrent cell buys nothing, and the explicit frame-to-frame changes give the MLP
  the motion directly. `MOTION_GAIN` scales them because a box moves a few hundredths of the
  image between frames at 3 fps, two orders of magnitude below its coordinates.
- It takes the contract's four inputs and ignores `frames` and `masks` (the card's
  `inputs_used` says so), so the Rust engine loads and runs it with no new path: the engine's
  `conv-mask` removal zeroes a mask the graph never reads and drops the box from
  `boxes`/`obj_valid`, which is this model's whole intervention — exactly the driving model's
  object-list removal, with no hole to see.
- The same always-invalid dummy object as `Decoder.forward`: a max over N = 0 objects has no
  value, and the masked max (`e * valid`, every e >= 0 after the ReLU) then gives 0.
- `encoder` is a parameter-free stand-in carrying `mask_mode`, so that training, evaluation and
  export, which set the removal operator on `model.encoder`, run this model unchanged.
"""

from __future__ import annotations

import torch
from torch import nn

from .model import GEOMETRY, ModelConfig, box_geometry

# Frame-to-frame box changes are multiplied by this before the MLP (see the module comment).
MOTION_GAIN = 10.0


class NoImage(nn.Module):
    """Where the driving model has its image encoder: nothing, but the removal operator the
    training loop and the evaluation set on it."""

    def __init__(self, mask_mode: str):
        super().__init__()
        self.mask_mode = mask_mode


class BoxesOnlyModel(nn.Module):
    """frames [B,T,3,H,W] and masks [B,T,1,H,W] (both ignored), boxes [B,T,N,4] (input pixels),
    obj_valid [B,N] -> logits [B,2]: the driving model's interface without its eyes."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        if cfg.backbone != "none":
            raise ValueError(f"model config: a box-only model has backbone 'none', not {cfg.backbone!r}")
        self.cfg = cfg
        self.encoder = NoImage(cfg.mask_mode)
        per_object = (2 * cfg.frames - 1) * GEOMETRY
        e = cfg.hidden
        self.object_mlp = nn.Sequential(nn.Linear(per_object, e), nn.ReLU(), nn.Linear(e, e), nn.ReLU())
        self.dropout = nn.Dropout(cfg.dropout)
        layers: list[nn.Module] = []
        prev = 2 * e
        for width in cfg.fc:
            layers += [nn.Linear(prev, width), nn.ReLU()]
            prev = width
        layers.append(nn.Linear(prev, 2))
        self.classifier = nn.Sequential(*layers)

    def object_features(self, boxes: torch.Tensor) -> torch.Tensor:
        """boxes [B,T,N,4] -> per-object inputs [B,N,(2T-1)G]: each frame's geometry, then the
        change from each frame to the next."""
        cfg = self.cfg
        where = box_geometry(boxes, cfg.input_width, cfg.input_height).permute(0, 2, 1, 3)  # [B,N,T,G]
        motion = (where[:, :, 1:] - where[:, :, :-1]) * MOTION_GAIN  # [B,N,T-1,G]
        return torch.cat([where.flatten(2), motion.flatten(2)], dim=2)

    def forward(self, frames, masks, boxes, obj_valid):
        del frames, masks  # box-only: the pixels and the pixel mask are not read
        b, t = boxes.shape[:2]
        boxes = torch.cat([boxes, boxes.new_zeros(b, t, 1, 4)], dim=2)
        valid = torch.cat([obj_valid, obj_valid.new_zeros(b, 1)], dim=1).unsqueeze(2)  # [B,N+1,1]
        e = self.object_mlp(self.object_features(boxes)) * valid  # [B,N+1,E], 0 for invalid
        mean = e.sum(1) / torch.clamp(valid.sum(1), min=1.0)
        most = e.max(dim=1).values  # every e >= 0, so the zeroed invalid ones never win
        return self.classifier(self.dropout(torch.cat([mean, most], dim=1)))
