"""Model v3's high-resolution object branch (issue 28, item 3): `model.py`'s driving model with
a finer view of each object, built by subclassing its parts.

    frames [B,T,3,H,W] at the graph's input size (320x192), masks [B,T,1,H,W]
      -> scene path: frames average-pooled by `scene_pool` (masks min-pooled: a cell with one
         removed pixel is removed) -> model.py's Encoder, unchanged (160x96, stride 16 there)
      -> object stem: two 3x3 convolutions of stride 2 (`object_stem` channels) over the masked
         full-resolution frame -> stem map [B*T,S,H/4,W/4]
    each object: model.py's RoI features (+ geometry) (+) RoIAlign of the stem map
      [.., S*STEM_ROI*STEM_ROI] -> the object LSTM -> mean aggregation -> logits, as model.py.

Why it is shaped so:
- What decides a crossing pedestrian or a signalling car is a few pixels inside the object's
  box (facing, a turn lamp); at 160x96 a pedestrian's face is one pixel and the stride-16 map
  has none of it. Pooling the scene path keeps its cost and receptive field as the reference's,
  and the stem adds the fine view for objects only, so one change — the object branch's
  resolution — is what a comparison at the same budget measures.
- The stem sees the removal as zeroed pixels (the mask times the frame), so a removed object's
  pixels never reach a kept object's fine RoI (`tests/test_model.py`).
- A module of its own, not edits to `model.py`: when it was written, the exported graphs
  carried each operator's Python stack trace (file and line) in their ONNX metadata, so lines
  added to `model.py` changed the bytes of every graph the reference recipe exports and
  `scripts/train-reference` would no longer remake the shipped graphs bit for bit. Exports
  now drop those records (onnx_files.py), but the variant keeps its own module: `model.py`
  stays the reference's code and nothing else.
- So `HiresDecoder.object_states` and `forward` repeat `Decoder`'s (mean aggregation only)
  with the stem added: the price of leaving `model.py`'s lines alone.
- Monolithic graph only: the encoder/decoder split's contract has one map per frame; the engine
  runs the monolithic graph, which takes the card's input size as every graph does, so the Rust
  side needs nothing new.
- Measured (models/results/sealed/README.md, third scoring; first written as edits to
  `model.py` in commit a5c03ac, whose trained weights load into these classes and answer
  identically; a fresh training here draws its initial weights in another order):
  71.2 mean mAcc on the sealed set against the reference recipe's 69.9 +- 2.3 over three seeds.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn
from torchvision.ops import roi_align

from .model import Decoder, DrivingModel, Encoder, ModelConfig, box_geometry, make_model

STEM_STRIDE = 4  # the stem's map, in input pixels: 8x finer than the reference's stride-16 map at 160x96
STEM_ROI = 4  # its RoIAlign output size: a 12-16 px tall pedestrian spans 3-4 of its cells


@dataclass
class HiresConfig(ModelConfig):
    """ModelConfig plus the high-resolution object branch; `input_width`/`input_height` are the
    graph's (full) input, the scene path runs at input / `scene_pool`."""

    scene_pool: int = 2
    object_stem: int = 16

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.scene_pool < 1 or self.object_stem < 1:
            raise ValueError(f"model config: scene_pool {self.scene_pool} and object_stem {self.object_stem} "
                             "must be at least 1")
        if not (self.backbone == "partial" and self.mask_mode == "conv" and self.use_objects
                and self.aggregation == "mean"):
            raise ValueError("model config: the high-resolution object branch needs a partial CNN with the "
                             "conv mask, an object branch and mean aggregation")
        s = 4 * 2 ** (len(self.blocks) - 1) * self.scene_pool
        if self.input_width % s or self.input_height % s:
            raise ValueError(f"model config: input {self.input_width}x{self.input_height} must be a multiple "
                             f"of the pooled backbone's stride {s}")

    @property
    def feature_stride(self) -> int:
        """In input pixels: the pooled scene path's stride times the pooling."""
        return 4 * 2 ** (self.roi_source - 1) * self.scene_pool


def model_config(d: dict) -> ModelConfig:
    """The config a dict (a variant's, a run's, a card's `model`) describes: HiresConfig when
    it names the high-resolution branch, else ModelConfig. Unknown fields are refused."""
    cls = HiresConfig if ("scene_pool" in d or "object_stem" in d) else ModelConfig
    return cls.from_dict(dict(d))


def make_model_for(cfg: ModelConfig) -> nn.Module:
    """`model.make_model`, and the high-resolution model for a HiresConfig."""
    return HiresDrivingModel(cfg) if isinstance(cfg, HiresConfig) else make_model(cfg)


class HiresEncoder(Encoder):
    """model.py's Encoder on the pooled frame, plus the object stem over the full one."""

    def __init__(self, cfg: HiresConfig):
        super().__init__(cfg)
        c = cfg.object_stem
        self.stem = nn.Sequential(
            nn.Conv2d(3, c, 3, 2, 1, bias=False), nn.BatchNorm2d(c), nn.ReLU(),
            nn.Conv2d(c, c, 3, 2, 1, bias=False), nn.BatchNorm2d(c), nn.ReLU(),
        )

    def stem_map(self, frame: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """frame [B,3,H,W], mask [B,1,H,W] -> [B,S,H/4,W/4] of the frame with removed pixels zeroed."""
        return self.stem(frame * mask)

    def forward(self, frame: torch.Tensor, mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        k = self.cfg.scene_pool
        return super().forward(F.avg_pool2d(frame, k), -F.max_pool2d(-mask, k))


class HiresDecoder(Decoder):
    """model.py's Decoder whose object features also pool the stem map."""

    def __init__(self, cfg: HiresConfig):
        super().__init__(cfg)
        self.obj_lstm = nn.LSTM(self.obj_lstm.input_size + cfg.object_stem * STEM_ROI**2, cfg.hidden,
                                batch_first=True)

    def object_states(self, feature_maps: torch.Tensor, boxes: torch.Tensor,
                      stem_maps: torch.Tensor) -> torch.Tensor:
        """As Decoder.object_states, with each object's stem RoI [.., S*4*4] before the LSTM."""
        cfg = self.cfg
        b, t, c, fh, fw = feature_maps.shape
        n = boxes.shape[2]
        fmap = feature_maps.reshape(b * t, c, fh, fw)
        frame_index = torch.arange(b * t, dtype=boxes.dtype, device=boxes.device)
        frame_index = frame_index.view(b * t, 1, 1).expand(b * t, n, 1)
        rois = torch.cat([frame_index, boxes.reshape(b * t, n, 4)], dim=2).reshape(b * t * n, 5)
        pooled = roi_align(self.roi_reduce(fmap), rois, output_size=cfg.roi_size,
                           spatial_scale=1.0 / cfg.feature_stride, sampling_ratio=2, aligned=True)
        seq = F.relu(pooled).reshape(b, t, n, -1)  # [B, T, N, D*R*R]
        fine = roi_align(stem_maps.flatten(0, 1), rois, output_size=STEM_ROI,
                         spatial_scale=1.0 / STEM_STRIDE, sampling_ratio=2, aligned=True)
        seq = torch.cat([seq, fine.reshape(b, t, n, -1)], dim=3)  # [B, T, N, D*R*R + S*4*4]
        if cfg.geometry:
            where = torch.tanh(self.geometry(box_geometry(boxes, cfg.input_width, cfg.input_height)))
            seq = torch.cat([seq, where], dim=3)
        seq = seq.permute(0, 2, 1, 3).reshape(b * n, t, -1)
        out, _ = self.obj_lstm(seq)
        return out[:, -1].reshape(b, n, -1)

    def forward(self, feature_maps, ego_features, boxes, obj_valid, stem_maps):
        out, _ = self.ego_lstm(ego_features)
        h_e = self.dropout(out[:, -1])
        b, t = boxes.shape[:2]
        # The always-invalid dummy object, as Decoder.forward appends it (ONNX Runtime's LSTM at batch 0).
        boxes = torch.cat([boxes, boxes.new_zeros(b, t, 1, 4)], dim=2)
        valid = torch.cat([obj_valid, obj_valid.new_zeros(b, 1)], dim=1)
        h_o = self.dropout(self.object_states(feature_maps, boxes, stem_maps))  # [B, N+1, E]
        agg = (h_o * valid.unsqueeze(2)).sum(1) / torch.clamp(valid.sum(1, keepdim=True), min=1.0)
        return self.classifier(torch.cat([h_e, agg], dim=1))


class HiresDrivingModel(DrivingModel):
    """The monolithic model with the high-resolution object branch; DrivingModel's signature."""

    def __init__(self, cfg: HiresConfig):
        nn.Module.__init__(self)  # not DrivingModel's: it would build the plain parts first
        self.cfg = cfg
        self.encoder = HiresEncoder(cfg)
        self.decoder = HiresDecoder(cfg)

    def forward(self, frames, masks, boxes, obj_valid):
        b, t = frames.shape[:2]
        flat_frames, flat_masks = frames.flatten(0, 1), masks.flatten(0, 1)
        feature_map, ego = self.encoder(flat_frames, flat_masks)
        stem = self.encoder.stem_map(flat_frames, flat_masks)
        return self.decoder(feature_map.reshape(b, t, *feature_map.shape[1:]), ego.reshape(b, t, -1), boxes,
                            obj_valid, stem.reshape(b, t, *stem.shape[1:]))
