"""The detector network, top to bottom: conv blocks -> CSP backbone (strides 2..32) -> FPN neck
(strides 8, 16, 32) -> decoupled anchor-free head (per cell: class logits, ltrb distances) ->
in-graph decode to the Ultralytics detect layout [B, 4 + C, N] = (cx, cy, w, h, scores...).

Anchor points are cell centres ((i + 0.5) * stride). A cell predicts its distances to the box's
left/top/right/bottom edges as softplus(raw) * stride, so boxes are positive by construction.
No NMS inside: the consumer does it (docs in causeway_train.detector).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
import torch.nn.functional as F
from torch import nn

from . import CLASS_NAMES, INPUT_HEIGHT, INPUT_WIDTH, STRIDES


@dataclass
class DetectorConfig:
    num_classes: int = len(CLASS_NAMES)
    input_height: int = INPUT_HEIGHT
    input_width: int = INPUT_WIDTH
    stem: int = 16
    widths: tuple[int, ...] = (32, 64, 96, 128)  # stages at strides 4, 8, 16, 32
    depths: tuple[int, ...] = (1, 2, 2, 1)  # bottlenecks per stage
    neck: int = 64  # FPN channels
    head: int = 64  # head branch channels

    def to_dict(self) -> dict:
        d = asdict(self)
        d["widths"], d["depths"] = list(self.widths), list(self.depths)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "DetectorConfig":
        d = dict(d)
        d["widths"], d["depths"] = tuple(d["widths"]), tuple(d["depths"])
        return cls(**d)


# ---------------------------------------------------------------- building blocks


class ConvBnAct(nn.Sequential):
    """k x k convolution (no bias) -> BatchNorm -> SiLU."""

    def __init__(self, cin: int, cout: int, k: int = 3, stride: int = 1):
        super().__init__(
            nn.Conv2d(cin, cout, k, stride, k // 2, bias=False),
            nn.BatchNorm2d(cout),
            nn.SiLU(inplace=True),
        )


class Bottleneck(nn.Module):
    """Two 3x3 convs with a residual connection."""

    def __init__(self, c: int):
        super().__init__()
        self.conv1 = ConvBnAct(c, c, 3)
        self.conv2 = ConvBnAct(c, c, 3)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.conv2(self.conv1(x))


class C2f(nn.Module):
    """YOLOv8's CSP block: 1x1 conv, split in halves, run bottlenecks on one half keeping every
    intermediate, concatenate all, 1x1 conv."""

    def __init__(self, cin: int, cout: int, n: int):
        super().__init__()
        self.hidden = cout // 2
        self.cv1 = ConvBnAct(cin, 2 * self.hidden, 1)
        self.blocks = nn.ModuleList(Bottleneck(self.hidden) for _ in range(n))
        self.cv2 = ConvBnAct((2 + n) * self.hidden, cout, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = list(self.cv1(x).chunk(2, dim=1))
        for block in self.blocks:
            y.append(block(y[-1]))
        return self.cv2(torch.cat(y, dim=1))


# ---------------------------------------------------------------- backbone, neck, head


class Backbone(nn.Module):
    """Stem (stride 2) then one strided conv + C2f per stage; returns the stride 8, 16, 32 maps."""

    def __init__(self, cfg: DetectorConfig):
        super().__init__()
        self.stem = ConvBnAct(3, cfg.stem, 3, 2)
        stages, cin = [], cfg.stem
        for width, depth in zip(cfg.widths, cfg.depths):
            stages.append(nn.Sequential(ConvBnAct(cin, width, 3, 2), C2f(width, width, depth)))
            cin = width
        self.stages = nn.ModuleList(stages)
        self.out_channels = cfg.widths[-3:]

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        x = self.stem(x)
        feats = []
        for stage in self.stages:
            x = stage(x)
            feats.append(x)
        return feats[-3:]  # strides 8, 16, 32


class FPN(nn.Module):
    """Top-down feature pyramid: 1x1 laterals, nearest 2x upsampling + add, 3x3 smoothing."""

    def __init__(self, in_channels: tuple[int, ...], c: int):
        super().__init__()
        self.lateral = nn.ModuleList(ConvBnAct(cin, c, 1) for cin in in_channels)
        self.smooth = nn.ModuleList(ConvBnAct(c, c, 3) for _ in in_channels)

    def forward(self, feats: list[torch.Tensor]) -> list[torch.Tensor]:
        lat = [conv(f) for conv, f in zip(self.lateral, feats)]
        out = [lat[-1]]
        for f in reversed(lat[:-1]):
            out.insert(0, f + F.interpolate(out[0], scale_factor=2.0, mode="nearest"))
        return [conv(f) for conv, f in zip(self.smooth, out)]


class Head(nn.Module):
    """Decoupled head shared by every level: a class branch and a box branch (one 3x3 conv each,
    then a 1x1 prediction), plus a learnt scale per level for the box distances."""

    def __init__(self, c: int, hidden: int, num_classes: int, levels: int, prior: float = 0.01):
        super().__init__()
        self.cls_conv = ConvBnAct(c, hidden, 3)
        self.cls_pred = nn.Conv2d(hidden, num_classes, 1)
        self.box_conv = ConvBnAct(c, hidden, 3)
        self.box_pred = nn.Conv2d(hidden, 4, 1)
        self.scales = nn.Parameter(torch.ones(levels))
        nn.init.constant_(self.cls_pred.bias, -torch.log(torch.tensor((1 - prior) / prior)).item())
        nn.init.zeros_(self.box_pred.bias)

    def forward(self, feats: list[torch.Tensor]) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
        cls, box = [], []
        for i, f in enumerate(feats):
            cls.append(self.cls_pred(self.cls_conv(f)))  # [B, C, h, w] logits
            box.append(self.box_pred(self.box_conv(f)) * self.scales[i])  # [B, 4, h, w] raw ltrb
        return cls, box


def anchor_points(height: int, width: int, strides=STRIDES) -> tuple[torch.Tensor, torch.Tensor]:
    """Cell centres [N, 2] (x, y) in input pixels and their strides [N], level by level, row-major
    within a level: the order of the output's N axis."""
    points, stride_of = [], []
    for s in strides:
        h, w = height // s, width // s
        ys, xs = torch.meshgrid(torch.arange(h, dtype=torch.float32), torch.arange(w, dtype=torch.float32),
                                indexing="ij")
        points.append(torch.stack([xs.reshape(-1), ys.reshape(-1)], dim=1).add(0.5).mul(s))
        stride_of.append(torch.full((h * w,), float(s)))
    return torch.cat(points), torch.cat(stride_of)


class Detector(nn.Module):
    """images [B, 3, H, W] in [0, 1] -> raw (training) or decoded Ultralytics layout (export)."""

    def __init__(self, cfg: DetectorConfig | None = None):
        super().__init__()
        self.cfg = cfg = cfg or DetectorConfig()
        for s in STRIDES:
            if cfg.input_height % s or cfg.input_width % s:
                raise ValueError(f"input {cfg.input_height}x{cfg.input_width} is not a multiple of stride {s}")
        self.backbone = Backbone(cfg)
        self.neck = FPN(self.backbone.out_channels, cfg.neck)
        self.head = Head(cfg.neck, cfg.head, cfg.num_classes, len(STRIDES))
        points, strides = anchor_points(cfg.input_height, cfg.input_width)
        self.register_buffer("points", points, persistent=False)  # [N, 2]
        self.register_buffer("strides", strides, persistent=False)  # [N]

    def raw(self, images: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Class logits [B, N, C] and ltrb distances [B, N, 4] in input pixels."""
        cls, box = self.head(self.neck(self.backbone(images)))
        logits = torch.cat([c.flatten(2) for c in cls], dim=2).transpose(1, 2).float()  # float under autocast
        ltrb = torch.cat([b.flatten(2) for b in box], dim=2).transpose(1, 2).float()
        return logits, F.softplus(ltrb) * self.strides[None, :, None]

    def decode(self, ltrb: torch.Tensor) -> torch.Tensor:
        """ltrb distances [B, N, 4] -> x1, y1, x2, y2 [B, N, 4]."""
        p = self.points[None]
        return torch.cat([p - ltrb[..., :2], p + ltrb[..., 2:]], dim=-1)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """The exported graph: [B, 4 + C, N], rows cx, cy, w, h (input pixels), sigmoid scores."""
        logits, ltrb = self.raw(images)
        p = self.points[None]
        centre = p + (ltrb[..., 2:] - ltrb[..., :2]) * 0.5
        size = ltrb[..., :2] + ltrb[..., 2:]
        return torch.cat([centre, size, logits.sigmoid()], dim=-1).transpose(1, 2)


def parameter_count(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())
