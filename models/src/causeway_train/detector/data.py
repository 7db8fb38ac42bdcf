"""Detection data from a Causeway data set: every frame of the chosen splits with the exact boxes
of its tracks (`clips/<id>/clip.json` `tracks[].boxes[]`), letterboxed to the detector input.

The manifest is read here (not with `causeway_train.dataset`, which validates the whole driving
contract and accepts only version 1): format `causeway-dataset`, version 1 or 2; only `image`,
`splits` and each clip's `frames[].image` and `tracks[]` are used, other fields are not looked at.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from . import CLASS_NAMES, INPUT_HEIGHT, INPUT_WIDTH, PAD_VALUE

SUPPORTED_VERSIONS = (1, 2)
CLASS_INDEX = {name: i for i, name in enumerate(CLASS_NAMES)}


class DetectionDataError(ValueError):
    pass


@dataclass
class Letterbox:
    """Ultralytics LetterBox(auto=False, scaleup=True, center=True) geometry for one frame size."""
    scale: float
    new_w: int
    new_h: int
    left: int
    top: int

    @classmethod
    def for_size(cls, width: int, height: int, out_w: int = INPUT_WIDTH, out_h: int = INPUT_HEIGHT):
        scale = min(out_w / width, out_h / height)
        new_w, new_h = int(round(width * scale)), int(round(height * scale))
        dw, dh = (out_w - new_w) / 2, (out_h - new_h) / 2
        return cls(scale, new_w, new_h, int(round(dw - 0.1)), int(round(dh - 0.1)))

    def image(self, rgb: np.ndarray) -> np.ndarray:
        """uint8 [h, w, 3] frame -> uint8 [3, INPUT_HEIGHT, INPUT_WIDTH], pad PAD_VALUE."""
        if rgb.shape[1] != self.new_w or rgb.shape[0] != self.new_h:
            rgb = np.asarray(Image.fromarray(rgb).resize((self.new_w, self.new_h), Image.BILINEAR))
        out = np.full((3, INPUT_HEIGHT, INPUT_WIDTH), PAD_VALUE, dtype=np.uint8)
        out[:, self.top:self.top + self.new_h, self.left:self.left + self.new_w] = rgb.transpose(2, 0, 1)
        return out

    def to_input(self, boxes: np.ndarray) -> np.ndarray:
        """x1 y1 x2 y2 frame pixels -> input pixels."""
        return boxes * self.scale + np.array([self.left, self.top, self.left, self.top], dtype=np.float32)

    def to_frame(self, boxes: np.ndarray) -> np.ndarray:
        return (boxes - np.array([self.left, self.top, self.left, self.top], dtype=np.float32)) / self.scale


@dataclass
class FrameSet:
    """Frames letterboxed to the input: images uint8 [F, 3, H, W]; per frame, boxes in *input*
    pixels float32 [M, 4] (x1 y1 x2 y2) and class indices int64 [M]; `names` = clip/frame."""
    images: np.ndarray
    boxes: list[np.ndarray]
    labels: list[np.ndarray]
    names: list[str]
    letterbox: Letterbox

    def __len__(self) -> int:
        return len(self.boxes)


def read_manifest(root: Path) -> dict:
    path = root / "dataset.json"
    try:
        doc = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise DetectionDataError(f"{path}: cannot read: {e}") from e
    if doc.get("format") != "causeway-dataset":
        raise DetectionDataError(f"{path}: format {doc.get('format')!r} is not 'causeway-dataset'")
    if doc.get("version") not in SUPPORTED_VERSIONS:
        raise DetectionDataError(f"{path}: version {doc.get('version')!r} is not one of {SUPPORTED_VERSIONS}")
    return doc


def clip_annotations(doc: dict, where: str) -> dict[int, list[tuple[tuple[float, float, float, float], int]]]:
    """frame index -> [(bbox, class index)] from a clip.json's tracks."""
    out: dict[int, list] = {}
    for track in doc.get("tracks", []):
        cat = track.get("category")
        if cat not in CLASS_INDEX:
            raise DetectionDataError(f"{where}: track {track.get('id')}: unknown category {cat!r}")
        for b in track["boxes"]:
            x1, y1, x2, y2 = (float(v) for v in b["bbox"])
            if not all(math.isfinite(v) for v in (x1, y1, x2, y2)) or x2 <= x1 or y2 <= y1:
                raise DetectionDataError(f"{where}: track {track.get('id')}: bad bbox {b['bbox']!r}")
            out.setdefault(int(b["frame"]), []).append(((x1, y1, x2, y2), CLASS_INDEX[cat]))
    return out


def load_frames(root: Path | str, splits=("train", "val", "test"), max_clips: int | None = None,
                frame_step: int = 1, log=print) -> FrameSet:
    """Every `frame_step`-th frame of the first `max_clips` clips of `splits` (manifest order)."""
    root = Path(root)
    manifest = read_manifest(root)
    lb = Letterbox.for_size(int(manifest["image"]["width"]), int(manifest["image"]["height"]))
    ids = [cid for s in splits for cid in manifest["splits"].get(s, [])]
    if max_clips is not None:
        ids = ids[:max_clips]
    images, boxes, labels, names = [], [], [], []
    for n, cid in enumerate(ids):
        cpath = root / "clips" / cid / "clip.json"
        doc = json.loads(cpath.read_text())
        ann = clip_annotations(doc, str(cpath))
        for fr in doc["frames"][::frame_step]:
            idx = int(fr["index"])
            with Image.open(cpath.parent / fr["image"]) as im:
                rgb = np.asarray(im.convert("RGB"))
            images.append(lb.image(rgb))
            objs = ann.get(idx, [])
            b = np.array([o[0] for o in objs], dtype=np.float32).reshape(-1, 4)
            boxes.append(lb.to_input(b))
            labels.append(np.array([o[1] for o in objs], dtype=np.int64))
            names.append(f"{cid}/{idx}")
        if log and (n + 1) % 100 == 0:
            log(f"  read {n + 1}/{len(ids)} clips")
    if not images:
        raise DetectionDataError(f"{root}: no frames in splits {splits}")
    return FrameSet(np.stack(images), boxes, labels, names, lb)
