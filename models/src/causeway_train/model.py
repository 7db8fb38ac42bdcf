"""The object-level manipulable driving model of Li, Chan, Chen, "Who Make Drivers Stop?
Towards Driver-centric Risk Assessment: Risk Object Identification via Causal Inference"
(IROS 2020), section III-A, Fig. 2 and Algorithm 1 (`DrivingModel`), sized for a CPU.

Shape symbols (used in every docstring and comment below):
    B  windows in a batch          T  frames per window (3 at 3 fps in the paper)
    N  objects per window, padded; `obj_valid` [B, N] says which are real
    H, W  model input size         s  feature stride of the map the object branch pools
    C  its channels                   (16 = the last of three stages; 4 or 8 with roi_stage)
    h, w = H / s, W / s   feature map size
    R  RoIAlign output size        D  channels an object's RoI is reduced to (the paper's 20)
    E  LSTM hidden size

    frames [B,T,3,H,W], masks [B,T,1,H,W]
      -> Encoder, one frame at a time: partial-convolution ResNet
         feature_map [B*T,C,h,w] (the last stage's, or stage `roi_stage`'s);
         ego_feature = mean over the last stage's map [B*T,C_last]
    ego_features [B,T,C_last] -> ego LSTM -> h_e [B,E]
    boxes [B,T,N,4] (+1 always-invalid dummy) -> 1x1 conv of feature_map to D channels
      -> RoIAlign [B*T*(N+1),D,R,R] -> ReLU, flatten [.., D*R*R]
      (+ with `geometry`: the box's place and size in the image [.., GEOMETRY] -> Linear+tanh
         [.., geometry], concatenated)
      -> object LSTM, shared by all objects -> h_i [B,N+1,E]
    g = h_e (+) mean over valid i of h_i     (attention variant: attention-weighted sum)
    g -> FC 100-50-10 -> 2 logits, class order (go, stop)

    The pixel-attention baseline (aggregation "pixel", Kim & Canny 2017) has no object branch
    and no ego LSTM: per frame t, a soft attention alpha_t [B,h*w] over the map's cells, asked
    by the previous LSTM state, pools a context [B,C] for an LSTM cell; h_T -> FC -> logits,
    and the maps alpha [B,T,h,w] are its second output (the causality test filters on them).

Why it is shaped so:
- Partial convolutions (Liu et al. 2018, NVIDIA's formulation) let a zeroed mask region act as
  "this object is not there": masked pixels never reach any output, and the renormalisation
  keeps the statistics of the remaining pixels. That is what makes intervention meaningful.
- The backbone follows torchvision's ResNet layout (conv1/bn1/maxpool/layerK.i.convJ, same
  state-dict keys) so ImageNet weights of a torchvision ResNet load into it
  (`load_torchvision_resnet`). It stops after three stages (stride 16): at 160x96 a fourth
  stage would leave a 5x3 map, too coarse for RoIAlign on pedestrians.
- `roi_stage` (model v2): the object branch may pool from an earlier, finer stage (stride 4
  or 8) while the ego branch keeps the last one. At 160x96 a pedestrian is 5-8 px tall, under
  half a cell of the stride-16 map, so an 8x8 RoIAlign of it is mostly interpolated
  background; a stride-4 map gives it two cells for a fraction of the cost of a larger input.
  The encoder's `feature_map` output is then that finer map (the card's feature_stride and
  feature_channels say which), so the ONNX contract does not change.
- The model always appends one invalid dummy object inside `Decoder.forward`: ONNX Runtime's
  LSTM aborts the whole process at batch 0, which N = 0 would otherwise produce.
- `window / clamp(count, min=1)` instead of `window / (count + eps)`: torch 2.9.1's ONNX
  optimiser folds `+ 1e-8` to `+ 0` and the ratio becomes inf (docs: environment notes).
- The LSTM's last hidden state is read as `out[:, -1]`, not `h_n` (pytorch#151200 gives `h_n`
  the wrong rank under torch.export).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn
from torchvision.ops import roi_align

# "none": no image branch at all, the box-only learned baseline (`boxes_only.py`).
BACKBONES = ("partial", "vanilla", "none")
MASK_MODES = ("conv", "rgb", "feature")
AGGREGATIONS = ("mean", "attention", "pixel")


@dataclass
class ModelConfig:
    """Everything that fixes the architecture; saved beside every run and in the model card."""

    backbone: str = "partial"  # "partial" convolutions or "vanilla" ones (Table 2, first column); "none": box-only
    # "conv": the mask enters the partial convolutions; "rgb": the masked pixels are zeroed in
    # the (normalised) image and the convolutions see an all-ones mask (Table 2, "Mask");
    # "feature": the encoder sees the whole image and a removed box zeroes the cells of the
    # feature map it touches (the engine's `feature` operator, docs/model-contract.md).
    mask_mode: str = "conv"
    use_objects: bool = True  # the object branch ("Partial CNN + Object")
    # "mean" message passing (the paper), object "attention" (Wang et al. 2018), or the
    # "pixel" attention of Kim & Canny 2017 (no object branch; a Table 3 baseline)
    aggregation: str = "mean"
    input_width: int = 160
    input_height: int = 96
    frames: int = 3
    width: int = 32  # channels of the first stage; 64 with blocks (2, 2, 2) is ResNet-18's layout
    blocks: tuple[int, ...] = (2, 2, 2)  # BasicBlocks per stage; every stage after the first halves h, w
    roi_size: int = 8
    roi_channels: int = 20
    hidden: int = 256
    fc: tuple[int, ...] = (100, 50, 10)
    dropout: float = 0.5  # on the LSTM hidden states (the paper's keep probability 0.5)
    # The backbone stage (1-based) whose map the object branch pools from; 0: the last stage
    # (the paper). The ego branch always averages the last stage.
    roi_stage: int = 0
    # Model v2: each object's box geometry (`box_geometry` below, GEOMETRY numbers per frame)
    # joins its RoI features before the object LSTM. RoIAlign features say what an object
    # looks like, not where it is; "in my lane and near" is most of why an object stops the
    # driver. 0: none (the paper, and the v1 models); else the width of its embedding.
    geometry: int = 0

    def __post_init__(self) -> None:
        self.blocks = tuple(int(b) for b in self.blocks)
        self.fc = tuple(int(f) for f in self.fc)
        if self.backbone not in BACKBONES:
            raise ValueError(f"model config: backbone {self.backbone!r} is not one of {BACKBONES}")
        if self.mask_mode not in MASK_MODES:
            raise ValueError(f"model config: mask_mode {self.mask_mode!r} is not one of {MASK_MODES}")
        if self.aggregation not in AGGREGATIONS:
            raise ValueError(f"model config: aggregation {self.aggregation!r} is not one of {AGGREGATIONS}")
        if self.backbone == "none" and (not self.use_objects or self.aggregation != "mean"
                                        or self.mask_mode != "conv" or self.roi_stage or self.geometry):
            raise ValueError("model config: a box-only model (backbone 'none') reads the object list only: it "
                             "needs use_objects, aggregation 'mean', mask_mode 'conv' (the engine's list "
                             "removal), roi_stage 0 and geometry 0 (its MLP takes the box geometry itself)")
        if self.backbone == "vanilla" and self.mask_mode == "conv":
            raise ValueError("model config: a vanilla CNN has no mask input; use mask_mode 'rgb'")
        if self.mask_mode == "feature" and (self.roi_stage or self.aggregation == "pixel"):
            raise ValueError("model config: the feature operator edits the last stage's map, which the "
                             "ego feature averages; it needs roi_stage 0 and no pixel attention")
        if self.aggregation == "attention" and not self.use_objects:
            raise ValueError("model config: attention aggregates objects; it needs use_objects")
        if self.aggregation == "pixel" and self.use_objects:
            raise ValueError("model config: pixel attention pools image cells; it has no object branch "
                             "(use_objects false)")
        if self.aggregation == "pixel" and self.roi_stage:
            raise ValueError("model config: pixel attention pools the last stage; roi_stage is the "
                             "object branch's, which it has not")
        if not 1 <= len(self.blocks) <= 4 or min(self.blocks) < 1:
            raise ValueError(f"model config: blocks {self.blocks} must be 1 to 4 stages of >= 1 block")
        if self.geometry < 0 or (self.geometry and not self.use_objects):
            raise ValueError(
                f"model config: geometry {self.geometry} must be 0, or a positive embedding width "
                "with use_objects"
            )
        if not 0 <= self.roi_stage <= len(self.blocks):
            raise ValueError(
                f"model config: roi_stage {self.roi_stage} must be 0 (the last stage) or a stage "
                f"1..{len(self.blocks)}"
            )
        s = 4 * 2 ** (len(self.blocks) - 1)
        if self.input_width % s or self.input_height % s:
            raise ValueError(
                f"model config: input {self.input_width}x{self.input_height} must be a multiple of "
                f"the backbone's stride {s}"
            )

    @property
    def roi_source(self) -> int:
        """The 1-based stage the object branch (and the encoder's feature_map) comes from."""
        return self.roi_stage or len(self.blocks)

    @property
    def feature_stride(self) -> int:
        return 4 * 2 ** (self.roi_source - 1)

    @property
    def feature_channels(self) -> int:
        return self.width * 2 ** (self.roi_source - 1)

    @property
    def ego_channels(self) -> int:
        return self.width * 2 ** (len(self.blocks) - 1)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["blocks"] = list(self.blocks)
        d["fc"] = list(self.fc)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "ModelConfig":
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"model config: unknown fields {sorted(unknown)}")
        return cls(**d)


GEOMETRY = 6  # x1/W, y1/H, x2/W, y2/H, box width/W, box height/H


def box_geometry(boxes: torch.Tensor, width: int, height: int) -> torch.Tensor:
    """boxes [..., 4] (x1,y1,x2,y2 input pixels) -> [..., GEOMETRY], each in [0, 1] for a
    box inside the image. Padding boxes (all zero) give all zeros."""
    scale = boxes.new_tensor([width, height, width, height])
    corners = boxes / scale  # [..., 4]
    size = corners[..., 2:] - corners[..., :2]  # [..., 2]
    return torch.cat([corners, size], dim=-1)


class PartialConv2d(nn.Conv2d):
    """NVIDIA's partial convolution (Liu et al., ECCV 2018), single-channel mask.

    out = conv(x * m) * window / count  where count > 0, else 0;   m' = (count > 0)
    with count = sum of m under the kernel window and window = kh * kw. Zero padding counts as
    invalid, so even under an all-ones mask the border outputs are renormalised ("partial
    convolution based padding", Liu et al. 2018b); away from the border it equals nn.Conv2d.
    With `partial=False` it is a plain nn.Conv2d whose output mask is all ones.
    """

    def __init__(self, *args, partial: bool = True, **kwargs):
        super().__init__(*args, **kwargs)
        self.partial = partial
        self.register_buffer(
            "mask_kernel", torch.ones(1, 1, *self.kernel_size), persistent=False
        )

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        if not self.partial:
            out = super().forward(x)
            return out, torch.ones_like(out[:, :1])
        with torch.no_grad():
            count = F.conv2d(mask, self.mask_kernel, stride=self.stride, padding=self.padding,
                             dilation=self.dilation)
            valid = (count > 0).to(x.dtype)
            window = float(self.kernel_size[0] * self.kernel_size[1])
            ratio = window / torch.clamp(count, min=1.0) * valid
        raw = F.conv2d(x * mask, self.weight, None, self.stride, self.padding, self.dilation, self.groups)
        out = raw * ratio
        if self.bias is not None:
            out = (out + self.bias.view(1, -1, 1, 1)) * valid
        return out, valid


class BasicBlock(nn.Module):
    """torchvision's ResNet BasicBlock with partial convolutions; the output mask is the one
    of the main path (the wider of the two), as a later partial conv re-applies it anyway."""

    def __init__(self, cin: int, cout: int, stride: int, partial: bool):
        super().__init__()
        self.conv1 = PartialConv2d(cin, cout, 3, stride, 1, bias=False, partial=partial)
        self.bn1 = nn.BatchNorm2d(cout)
        self.conv2 = PartialConv2d(cout, cout, 3, 1, 1, bias=False, partial=partial)
        self.bn2 = nn.BatchNorm2d(cout)
        self.downsample = None
        if stride != 1 or cin != cout:
            # A ModuleList keeps torchvision's keys (downsample.0 conv, downsample.1 bn).
            self.downsample = nn.ModuleList(
                [PartialConv2d(cin, cout, 1, stride, 0, bias=False, partial=partial), nn.BatchNorm2d(cout)]
            )

    def forward(self, x: torch.Tensor, m: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        out, m1 = self.conv1(x, m)
        out = F.relu(self.bn1(out))
        out, m2 = self.conv2(out, m1)
        out = self.bn2(out)
        if self.downsample is None:
            identity = x
        else:
            identity, _ = self.downsample[0](x, m)
            identity = self.downsample[1](identity)
        return F.relu(out + identity), m2


class Backbone(nn.Module):
    """ResNet stem + `len(blocks)` stages; [B,3,H,W], [B,1,H,W] -> the last map [B,C,h,w] and
    the map of stage `tap` (1-based; the same tensor when `tap` is the last stage)."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        partial = cfg.backbone == "partial"
        w = cfg.width
        self.conv1 = PartialConv2d(3, w, 7, 2, 3, bias=False, partial=partial)
        self.bn1 = nn.BatchNorm2d(w)
        cin = w
        for i, n in enumerate(cfg.blocks):
            cout = w * 2**i
            stage = nn.ModuleList(
                [BasicBlock(cin if j == 0 else cout, cout, 2 if (i > 0 and j == 0) else 1, partial)
                 for j in range(n)]
            )
            self.add_module(f"layer{i + 1}", stage)
            cin = cout
        self.stages = len(cfg.blocks)

    def forward(self, x: torch.Tensor, m: torch.Tensor, tap: int | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        x, m = self.conv1(x, m)
        x = F.relu(self.bn1(x))
        # Max pooling x * m: masked cells are 0 and every valid value is >= 0 after the ReLU,
        # so a masked cell never wins over a valid one; a cell is valid if any input was.
        x = F.max_pool2d(x * m, 3, 2, 1)
        m = F.max_pool2d(m, 3, 2, 1)
        tapped = None
        for i in range(self.stages):
            for block in getattr(self, f"layer{i + 1}"):
                x, m = block(x, m)
            if tap == i + 1:
                tapped = x
        return x, (x if tapped is None else tapped)


class Encoder(nn.Module):
    """One frame: frame [B,3,H,W] (normalised), mask [B,1,H,W] -> feature_map [B,C,h,w] (the
    object branch's source), ego_feature [B,C_last] (the paper's ego representation: average
    pooling of the last map)."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.cfg = cfg
        self.backbone = Backbone(cfg)
        # The removal operator in use. Training with intervention switches a partial CNN to
        # "conv" whatever the config says: the paper always removes objects with the
        # convolution mask while training (section IV-C); cfg.mask_mode is the operator
        # used for inference, evaluation and export.
        self.mask_mode = cfg.mask_mode

    def forward(self, frame: torch.Tensor, mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        if self.mask_mode == "feature":
            return self._feature_removal(frame, mask)
        if self.mask_mode == "rgb":
            # "RGB mask": the removed pixels become 0 (the mean colour after normalisation)
            # and the convolutions are told nothing is missing.
            frame = frame * mask
            mask = torch.ones_like(mask)
        last, feature_map = self.backbone(frame, mask, self.cfg.roi_source)
        return feature_map, last.mean(dim=(2, 3))

    def _feature_removal(self, frame: torch.Tensor, mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The `feature` operator, given as the same pixel mask as the others: the backbone sees
        the whole frame; a cell of the last map [B,C,h,w] is zeroed when any pixel of its s×s
        patch is masked, which for an erased box is exactly the engine's cells (columns
        floor(x1/s) .. ceil(x2/s) - 1, rows likewise); the ego feature is the edited map's mean.
        With an all-ones mask (the split encoder graph, whose output the engine edits itself)
        this is the plain encoder."""
        last, _ = self.backbone(frame, torch.ones_like(mask), self.cfg.roi_source)
        s = self.cfg.feature_stride
        keep = -F.max_pool2d(-mask, kernel_size=s, stride=s)  # [B,1,h,w]: min over each s×s patch
        last = last * keep
        return last, last.mean(dim=(2, 3))


class Decoder(nn.Module):
    """Temporal part: feature_maps [B,T,C,h,w], ego_features [B,T,C], boxes [B,T,N,4]
    (x1,y1,x2,y2 input pixels), obj_valid [B,N] -> logits [B,2] (+ attention [B,N])."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.cfg = cfg
        c, e = cfg.feature_channels, cfg.hidden
        g_dim = e
        if cfg.aggregation == "pixel":
            # Kim & Canny's attention: score(cell) = w . tanh(W_x x_cell + W_h h_{t-1}).
            self.pix_key = nn.Conv2d(c, e, 1)
            self.pix_query = nn.Linear(e, e, bias=False)
            self.pix_score = nn.Conv2d(e, 1, 1, bias=False)
            self.pix_cell = nn.LSTMCell(c, e)
        else:
            self.ego_lstm = nn.LSTM(cfg.ego_channels, e, batch_first=True)
        if cfg.use_objects:
            self.roi_reduce = nn.Conv2d(c, cfg.roi_channels, 1)
            obj_in = cfg.roi_channels * cfg.roi_size**2
            if cfg.geometry:
                self.geometry = nn.Linear(GEOMETRY, cfg.geometry)
                obj_in += cfg.geometry
            self.obj_lstm = nn.LSTM(obj_in, e, batch_first=True)
            g_dim += e
            if cfg.aggregation == "attention":
                self.att_obj = nn.Linear(e, e)
                self.att_ego = nn.Linear(e, e, bias=False)
                self.att_score = nn.Linear(e, 1, bias=False)
        self.dropout = nn.Dropout(cfg.dropout)
        layers: list[nn.Module] = []
        prev = g_dim
        for width in cfg.fc:
            layers += [nn.Linear(prev, width), nn.ReLU()]
            prev = width
        layers.append(nn.Linear(prev, 2))
        self.classifier = nn.Sequential(*layers)

    def object_states(self, feature_maps: torch.Tensor, boxes: torch.Tensor) -> torch.Tensor:
        """RoIAlign every object in every frame, reduce, run the shared LSTM: -> [B, N, E]."""
        cfg = self.cfg
        b, t, c, fh, fw = feature_maps.shape
        n = boxes.shape[2]
        fmap = feature_maps.reshape(b * t, c, fh, fw)
        frame_index = torch.arange(b * t, dtype=boxes.dtype, device=boxes.device)
        frame_index = frame_index.view(b * t, 1, 1).expand(b * t, n, 1)
        rois = torch.cat([frame_index, boxes.reshape(b * t, n, 4)], dim=2).reshape(b * t * n, 5)
        # The 1x1 reduction to D channels runs before RoIAlign: both are linear and commute
        # (bilinear weights sum to 1), and pooling D = 20 channels instead of C is ~6x cheaper
        # (RoIAlign's CPU backward was 17 % of a training step).
        pooled = roi_align(self.roi_reduce(fmap), rois, output_size=cfg.roi_size,
                           spatial_scale=1.0 / cfg.feature_stride, sampling_ratio=2, aligned=True)
        reduced = F.relu(pooled)  # [B*T*N, D, R, R]
        seq = reduced.reshape(b, t, n, -1)  # [B, T, N, D*R*R]
        if cfg.geometry:
            # tanh, not ReLU: a small embedding must not start (or die) all-zero.
            where = torch.tanh(self.geometry(box_geometry(boxes, cfg.input_width, cfg.input_height)))
            seq = torch.cat([seq, where], dim=3)  # [B, T, N, D*R*R + geometry]
        seq = seq.permute(0, 2, 1, 3).reshape(b * n, t, -1)  # [B*N, T, ...]: one sequence per object
        out, _ = self.obj_lstm(seq)
        return out[:, -1].reshape(b, n, -1)

    def pixel_attention(self, feature_maps: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """feature_maps [B,T,C,h,w] -> logits [B,2], attention [B,T,h,w] (each frame's sums to 1).
        A loop over T (3) frames with an LSTM cell: each frame's attention is asked by the state
        the previous frames left, as in Kim & Canny; T is fixed, so it exports unrolled."""
        b, t, c, fh, fw = feature_maps.shape
        keys = self.pix_key(feature_maps.flatten(0, 1))  # [B*T, E, h, w]
        keys = keys.reshape(b, t, -1, fh, fw)  # [B, T, E, h, w]
        h = feature_maps.new_zeros(b, self.cfg.hidden)  # [B, E]
        cell = feature_maps.new_zeros(b, self.cfg.hidden)
        maps = []
        for i in range(t):
            query = self.pix_query(h)[:, :, None, None]  # [B, E, 1, 1]
            score = self.pix_score(torch.tanh(keys[:, i] + query)).flatten(1)  # [B, h*w]
            alpha = torch.softmax(score, dim=1)  # [B, h*w]
            context = (feature_maps[:, i].flatten(2) * alpha.unsqueeze(1)).sum(2)  # [B, C]
            h, cell = self.pix_cell(context, (h, cell))
            maps.append(alpha.reshape(b, fh, fw))
        return self.classifier(self.dropout(h)), torch.stack(maps, dim=1)  # [B, 2], [B, T, h, w]

    def forward(self, feature_maps, ego_features, boxes, obj_valid):
        if self.cfg.aggregation == "pixel":
            return self.pixel_attention(feature_maps)
        out, _ = self.ego_lstm(ego_features)
        h_e = self.dropout(out[:, -1])
        if not self.cfg.use_objects:
            return self.classifier(h_e)
        b, t = boxes.shape[:2]
        n = boxes.shape[2]
        # The always-invalid dummy object: N + 1 >= 1, so the object LSTM never sees batch 0.
        boxes = torch.cat([boxes, boxes.new_zeros(b, t, 1, 4)], dim=2)
        valid = torch.cat([obj_valid, obj_valid.new_zeros(b, 1)], dim=1)
        h_o = self.dropout(self.object_states(feature_maps, boxes))  # [B, N+1, E]
        if self.cfg.aggregation == "mean":
            # g = h_e (+) (1/N) sum_i h_i over the valid objects; 0 when there are none.
            agg = (h_o * valid.unsqueeze(2)).sum(1) / torch.clamp(valid.sum(1, keepdim=True), min=1.0)
            return self.classifier(torch.cat([h_e, agg], dim=1))
        score = self.att_score(torch.tanh(self.att_obj(h_o) + self.att_ego(h_e).unsqueeze(1))).squeeze(2)
        # Softmax over the valid objects only, finite when there are none: invalid scores are
        # replaced by 0 before the max (so exp never overflows) and weighted out after it.
        score = torch.where(valid > 0, score, torch.zeros_like(score))
        weights = torch.exp(score - score.max(dim=1, keepdim=True).values) * valid
        attention = weights / torch.clamp(weights.sum(1, keepdim=True), min=1e-12)
        agg = (h_o * attention.unsqueeze(2)).sum(1)
        logits = self.classifier(torch.cat([h_e, agg], dim=1))
        return logits, attention[:, :n]


class DrivingModel(nn.Module):
    """The monolithic model: frames [B,T,3,H,W], masks [B,T,1,H,W], boxes [B,T,N,4],
    obj_valid [B,N] -> logits [B,2] (and attention [B,N] for the attention variant, or
    [B,T,h,w] for pixel attention)."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        if cfg.backbone == "none":
            raise ValueError("model config: backbone 'none' is the box-only model; build it with make_model")
        self.cfg = cfg
        self.encoder = Encoder(cfg)
        self.decoder = Decoder(cfg)

    def forward(self, frames, masks, boxes, obj_valid):
        b, t = frames.shape[:2]
        feature_map, ego = self.encoder(frames.flatten(0, 1), masks.flatten(0, 1))
        feature_maps = feature_map.reshape(b, t, *feature_map.shape[1:])
        ego_features = ego.reshape(b, t, -1)
        return self.decoder(feature_maps, ego_features, boxes, obj_valid)


def make_model(cfg: ModelConfig) -> nn.Module:
    """The model a config describes: the driving model, or the box-only baseline (backbone
    "none"), which has the same forward signature, `cfg` and `encoder.mask_mode`."""
    if cfg.backbone == "none":
        from .boxes_only import BoxesOnlyModel  # it imports this module

        return BoxesOnlyModel(cfg)
    return DrivingModel(cfg)


def logits_of(output) -> torch.Tensor:
    """The logits of either output shape (a tensor, or (logits, attention))."""
    return output[0] if isinstance(output, tuple) else output


def parameter_count(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())


def load_torchvision_resnet(backbone: Backbone, state_dict: dict[str, torch.Tensor]) -> list[str]:
    """Copies a torchvision ResNet's weights (e.g. ImageNet ones, read from a local file) into
    a backbone of the same layout (width 64, blocks (2, 2, 2) for ResNet-18's first three
    stages). Stages the backbone does not have (layer4, fc) are skipped; returns their keys.
    Raises ValueError naming the first key that is missing or has another shape."""
    if "conv1.weight" not in state_dict:
        raise ValueError("resnet weights: no 'conv1.weight' key; not a torchvision ResNet state_dict")
    own = backbone.state_dict()
    for key, tensor in own.items():
        if key not in state_dict:
            raise ValueError(f"resnet weights: missing {key!r} (the backbone's layout differs)")
        if tuple(state_dict[key].shape) != tuple(tensor.shape):
            raise ValueError(
                f"resnet weights: {key!r} has shape {tuple(state_dict[key].shape)}, the backbone "
                f"needs {tuple(tensor.shape)} (width/blocks differ from the ResNet's)"
            )
    backbone.load_state_dict({k: state_dict[k] for k in own}, strict=True)
    return sorted(set(state_dict) - set(own))
