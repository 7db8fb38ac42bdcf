"""Intervention: removing one object from a window (paper, Algorithm 1 and equation 2).

Removing object k means both: zero the pixels of its box in the mask of every frame, and drop
it from the object list. The same two functions serve training (a random non-causal removal
from `go` windows) and inference (every object in turn), so they cannot drift apart.

RiskBench's implementation of this paper had three bugs that these functions rule out, each
pinned by a test: the removed index was drawn as randint(0, N) + 1 (off by one, sometimes past
the list); boxes stored x1,y1,x2,y2 were unpacked as y1,x1,y2,x2 (a transposed hole); and
`go` windows with a single object were intervened on too (leaving none, against the
algorithm's N > 1).

Pixel rule (the Rust engine uses the same, `docs/model-contract.md`): pixel (row r, column c)
covers [c, c+1) x [r, r+1); it is zeroed when it overlaps the box, i.e. columns
floor(x1) .. ceil(x2) - 1 and rows floor(y1) .. ceil(y2) - 1, clipped to the image.
"""

from __future__ import annotations

import math

import numpy as np

from .dataset import GO


def choose_removal(label: int, n_objects: int, rng: np.random.Generator) -> int | None:
    """The object to remove from a training window: uniform over 0..N-1 for a `go` window
    with N > 1 objects, otherwise none (removing a `stop` window's object could remove its
    cause; removing a lone object would leave a scene the label was not recorded for)."""
    if label == GO and n_objects > 1:
        return int(rng.integers(0, n_objects))
    return None


def box_pixels(box, width: int, height: int) -> tuple[int, int, int, int]:
    """(row0, row1, col0, col1), half-open, of the pixels a box x1,y1,x2,y2 overlaps."""
    x1, y1, x2, y2 = (float(v) for v in box)
    c0 = min(max(math.floor(x1), 0), width)
    c1 = min(max(math.ceil(x2), 0), width)
    r0 = min(max(math.floor(y1), 0), height)
    r1 = min(max(math.ceil(y2), 0), height)
    return r0, r1, c0, c1


def erase_box(mask: np.ndarray, box) -> None:
    """Zeroes, in place, the pixels of `box` in a mask [..., H, W]."""
    height, width = mask.shape[-2:]
    r0, r1, c0, c1 = box_pixels(box, width, height)
    mask[..., r0:r1, c0:c1] = 0


def remove_object(masks: np.ndarray, boxes: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Object k removed: masks [T, 1, H, W] with its box zeroed in every frame (a new
    array), and boxes [T, N-1, 4] without it. `boxes` are at the mask's resolution."""
    t, n = boxes.shape[:2]
    if not 0 <= k < n:
        raise IndexError(f"object {k} is not in a list of {n}")
    out = masks.copy()
    for f in range(t):
        erase_box(out[f], boxes[f, k])
    return out, np.delete(boxes, k, axis=1)


def decoy_boxes(boxes: np.ndarray, width: int, height: int, rng: np.random.Generator,
                tries: int = 20) -> np.ndarray | None:
    """A hole that removes no object: one of the window's object tracks [T, 4] (or a random
    static box when there is none) shifted so that in no frame it overlaps any object box.
    None when no such place was found.

    Why (ours, not the paper's): Algorithm 1 punches holes only into `go` windows, so "the
    mask has a hole" predicts `go` perfectly and the model learns that instead of the scene
    (measured on a pre-release benchmark: 90 % training accuracy with holes, 61 % on the same
    windows without, 23 % on go clips). Holes of the same sizes and motions, over background
    only, given to windows of both labels at the same rate, keep the paper's assumption
    (removing what is not a cause changes nothing) and take the shortcut away."""
    t, n = boxes.shape[:2]
    if n:
        track = boxes[:, int(rng.integers(0, n))].copy()
    else:
        w, h = rng.uniform(0.04, 0.2) * width, rng.uniform(0.06, 0.3) * height
        track = np.tile(np.array([0.0, 0.0, w, h], dtype=np.float32), (t, 1))
    size = track[:, 2:] - track[:, :2]
    for _ in range(tries):
        # A random offset that keeps the last frame's box inside the image.
        x = rng.uniform(0, max(width - size[-1, 0], 1.0))
        y = rng.uniform(0, max(height - size[-1, 1], 1.0))
        shifted = track + np.array([x - track[-1, 0], y - track[-1, 1]] * 2, dtype=np.float32)
        overlaps = (
            (shifted[:, None, 0] < boxes[:, :, 2]) & (boxes[:, :, 0] < shifted[:, None, 2])
            & (shifted[:, None, 1] < boxes[:, :, 3]) & (boxes[:, :, 1] < shifted[:, None, 3])
        )
        if not overlaps.any():
            return shifted
    return None


def track_overlaps(track: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """bool [M]: does the hole track [T, 4] overlap box track m of `boxes` [T, M, 4] in any frame?
    Boxes that only touch do not overlap (the pixel rule zeroes no shared pixel)."""
    hit = (
        (track[:, None, 0] < boxes[:, :, 2]) & (boxes[:, :, 0] < track[:, None, 2])
        & (track[:, None, 1] < boxes[:, :, 3]) & (boxes[:, :, 1] < track[:, None, 3])
    )  # [T, M]
    return hit.any(axis=0)


def isolated_objects(boxes: np.ndarray) -> list[int]:
    """Objects of a window [T, N, 4] whose track overlaps no other object's box in any frame:
    removing one of them erases nothing of another object, as a background hole never does."""
    n = boxes.shape[1]
    out = []
    for k in range(n):
        others = np.delete(boxes, k, axis=1)  # [T, N-1, 4]
        if not track_overlaps(boxes[:, k], others).any():
            out.append(k)
    return out


def pool_decoy(pool: list[np.ndarray], boxes: np.ndarray, rng: np.random.Generator,
               tries: int = 50) -> np.ndarray | None:
    """A background hole [T, 4] drawn from the removal holes' own distribution: a track of the
    pool (`pool[j]` is one window's candidate tracks [T, M_j, 4]; a window, then a track,
    uniformly — the same two-stage draw as a removal) at its own image position, accepted only
    if it overlaps no object of this window [T, N, 4] in any frame. None when no draw fits.

    Unlike `decoy_boxes` (uniform shifts over the whole image, never over another box), the
    hole lands where the removed objects are, with their sizes and motions."""
    if not pool:
        return None
    for _ in range(tries):
        tracks = pool[int(rng.integers(0, len(pool)))]
        track = tracks[:, int(rng.integers(0, tracks.shape[1]))]
        if boxes.shape[1] == 0 or not track_overlaps(track, boxes).any():
            return track.copy()
    return None


def hole_features(hole: np.ndarray, kept: np.ndarray, width: int, height: int) -> dict:
    """What a model could read off a hole track [T, 4] (input pixels) beside the kept objects
    [T, M, 4]: the last frame's area and centre as fractions of the image, and whether it
    overlaps a kept box in any frame."""
    x1, y1, x2, y2 = (float(v) for v in hole[-1])
    return {
        "area": max(x2 - x1, 0.0) * max(y2 - y1, 0.0) / (width * height),
        "cx": (x1 + x2) / 2 / width,
        "cy": (y1 + y2) / 2 / height,
        "overlap": float(kept.shape[1] > 0 and bool(track_overlaps(hole, kept).any())),
    }
