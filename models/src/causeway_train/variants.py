"""The driving-model variants of the paper's ablation (Table 2), plus Table 3's two attention
baselines: the object-level attention selector (Wang et al. 2018) and pixel-level attention
with a causality test (Kim & Canny 2017, as the paper re-implements it: `evaluate.py`), and
issue 24's box-only learned baseline (`boxes_only.py`).

Each variant is one flag set: backbone (vanilla / partial convolutions), the inference-time
removal operator ("rgb": zero the pixels; "conv": zero the partial-conv mask), the object
branch, training with intervention, and aggregation (mean message passing / attention).
Following the paper (section IV-C), a partial CNN trained with intervention removes objects
with the convolution mask during training whatever its inference operator; so the rgb and
conv rows of one training setting can share a trained model.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Variant:
    name: str
    model: dict  # ModelConfig overrides
    intervention: bool  # training with intervention (Algorithm 1)
    table_row: str  # how Table 2 names the row

    @property
    def trains_like(self) -> str:
        """Variants that differ only in the inference operator (rgb or conv) train identically;
        the feature operator is also a training-time removal, so it is part of the training."""
        m = dict(self.model)
        if m.get("mask_mode") != "feature":
            m.pop("mask_mode", None)
        return f"{sorted(m.items())}|{self.intervention}"


REFERENCE = "partial_cnn_object"

VARIANTS: dict[str, Variant] = {
    v.name: v
    for v in [
        Variant("vanilla_cnn", {"backbone": "vanilla", "mask_mode": "rgb", "use_objects": False}, False,
                "Vanilla CNN / RGB / no TwI"),
        Variant("partial_cnn_rgb", {"mask_mode": "rgb", "use_objects": False}, False,
                "Partial CNN / RGB / no TwI"),
        Variant("partial_cnn_rgb_twi", {"mask_mode": "rgb", "use_objects": False}, True,
                "Partial CNN / RGB / TwI"),
        Variant("partial_cnn_conv", {"mask_mode": "conv", "use_objects": False}, False,
                "Partial CNN / Convolution / no TwI"),
        Variant("partial_cnn_conv_twi", {"mask_mode": "conv", "use_objects": False}, True,
                "Partial CNN / Convolution / TwI"),
        Variant("partial_cnn_object_no_twi", {"mask_mode": "conv", "use_objects": True}, False,
                "Partial CNN + Object / Convolution / no TwI"),
        Variant(REFERENCE, {"mask_mode": "conv", "use_objects": True}, True,
                "Partial CNN + Object / Convolution / TwI (ours, the reference)"),
        # Model v3 (issue 28, `hires.py`): the object branch also pools a full-resolution stem
        # (320x192 input; the scene path sees it pooled to the reference's 160x96).
        Variant("partial_cnn_object_hires",
                {"mask_mode": "conv", "use_objects": True, "input_width": 320, "input_height": 192,
                 "scene_pool": 2, "object_stem": 16}, True,
                "Partial CNN + Object, high-resolution object branch / Convolution / TwI"),
        # Not a Table 2 row: the engine's cheap `feature` operator (one encoder pass per window,
        # the map's cells zeroed), trained with that same removal.
        Variant("partial_cnn_object_feature", {"mask_mode": "feature", "use_objects": True}, True,
                "Partial CNN + Object / feature-map removal / TwI"),
        Variant("partial_cnn_object_attention",
                {"mask_mode": "conv", "use_objects": True, "aggregation": "attention"}, True,
                "object-level attention (Table 3 baseline), Partial CNN + Object, TwI"),
        # Kim & Canny train an end-to-end model on plain convolutions, without intervention,
        # and test causality by masking image regions out of the RGB input.
        Variant("pixel_attention",
                {"backbone": "vanilla", "mask_mode": "rgb", "use_objects": False, "aggregation": "pixel"},
                False, "pixel-level attention + causality test (Table 3 baseline, Kim & Canny)"),
        # Issue 24's box-only learned baseline (`boxes_only.py`): never sees a pixel; trained
        # with intervention like the reference, whose removal here is dropping the box.
        Variant("boxes_only",
                {"backbone": "none", "mask_mode": "conv", "use_objects": True, "hidden": 128,
                 "dropout": 0.1},
                True, "box-only learned baseline (per-object MLP over the window's boxes, no pixels)"),
    ]
}


def variant(name: str) -> Variant:
    if name not in VARIANTS:
        raise ValueError(f"unknown variant {name!r}; one of {', '.join(VARIANTS)}")
    return VARIANTS[name]
