"""Windows as model inputs: cached frames, masks, scaled boxes, training-time intervention,
and padding objects to a batch.

Inputs follow `docs/model-contract.md`: frames normalised as `x' = (x/255 - mean) / std`
on RGB after resizing to the model input; boxes scaled from dataset pixels to input pixels by
`input.width / image.width` and `input.height / image.height`; objects padded with
`obj_valid = 0`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch.utils.data import Dataset as TorchDataset
from tqdm import tqdm

from .dataset import GO, STOP, Clip, Manifest, Window, clip_windows, load_frames
from .intervention import (choose_removal, decoy_boxes, erase_box, hole_features, isolated_objects,
                           pool_decoy)
from .reviewed import ReviewedLabel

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


SCHEMES = ("paper", "balanced", "matched", "counterfactual", "reviewed")
CELLS = (6, 6, 6)  # `matched` calibration bins: centre x, centre y, log area
CELLS_TOTAL = CELLS[0] * CELLS[1] * CELLS[2]
CALIBRATION_DRAWS = 4


@dataclass
class HolePlan:
    """What training-time intervention does to one window: `removed` object indices (dropped
    from the list, their boxes zeroed in the mask), an extra background `decoy` hole track
    [T, 4] (input pixels), and the label the window is trained with."""
    removed: list[int]
    decoy: np.ndarray | None
    label: int

    def holes(self, boxes: np.ndarray) -> list[np.ndarray]:
        """Every hole track [T, 4] of the plan, given the window's boxes [T, N, 4]."""
        out = [boxes[:, k] for k in self.removed]
        return out + ([self.decoy] if self.decoy is not None else [])


class WindowSet(TorchDataset):
    """Every T-frame window of some clips, with training-time intervention when `intervention`
    is on. Each window's draw is seeded by (seed, epoch, window index), so a run is
    reproducible whatever the loader order. `scheme` (models/README.md, "Training with
    intervention"):

    - `paper`: Algorithm 1 as written — every go window with N > 1 loses one object, uniformly.
      Holes occur only in go windows: "there is a hole" gives the label away.
    - `balanced` (the shipped v1 model): one hole with probability `hole_rate` whatever the
      label — the removal in an eligible go window, else a decoy shifted uniformly onto
      background. Still leaks: removal holes sit where objects are and overlap kept boxes,
      decoys sit anywhere and never overlap, and decoys go mostly to stop windows.
    - `matched` (leak-free, no extra supervision): one hole with probability `hole_rate`
      whatever the label. A go window with N > 1 and an *isolated* object (one overlapping no
      other box) loses one isolated object, uniformly; every other window gets a decoy drawn
      from the pool of those same removal holes, at its own image position, overlapping no
      object (`intervention.pool_decoy`); `removal_share` < 1 gives eligible go windows a pool
      decoy instead with probability 1 - removal_share. A hole is then accepted with a
      calibrated probability (`calibrate`) that makes both labels' holes follow one distribution
      and occur equally often. Holes then have one
      size/position/overlap distribution in both labels (tests/test_holes.py), and stop windows
      never lose an object (the cause is unknown without counterfactual supervision).
    - `counterfactual` (supervised by the simulator's re-runs): one hole event with
      probability `hole_rate`; half of them remove a removal set that has a counterfactual
      record (a single track of the window, or a group all of whose tracks are in the window)
      from a window of either label, and train with the record's behaviour at the window's
      last frame (remove the cause of a stop: go; remove a bystander: still stop); the other
      half, and windows without such a record, get a pool decoy and keep their label.
      With `remove_all` > 0, that share of the hole events first tries the "remove every object"
      counterfactual (`remove_all_label`): every object of the window dropped and zeroed,
      trained with go, except where a traffic light or stop sign made the ego stop — there the
      ego still stops. It says in one example that at a red light nothing in the object list
      is the cause, the case where a queued lead vehicle otherwise takes the blame.
    - `reviewed` (supervised by reviewers' risk labels; `reviewed.py`): a clip in `reviewed`
      (clip id -> `ReviewedLabel`) is drawn as `counterfactual` draws it, but its removal sets
      and targets are the reviewer's statements (`ReviewedLabel.statements`: at a stop window
      inside the labelled window, removing the risk object(s) => go, another object => stop;
      in a go window, any removal => go), never the simulator's records. Every other clip is
      drawn exactly as `matched` draws it, with `matched`'s calibration computed over those
      clips' windows only; with no reviewed clip the scheme is `matched`, draw for draw.
    """

    def __init__(self, clips: list[Clip], frames: list[np.ndarray], manifest: Manifest, t: int,
                 width: int, height: int, intervention: bool = False, seed: int = 0,
                 hole_rate: float | None = None, scheme: str | None = None, removal_share: float = 1.0,
                 reviewed: dict[str, ReviewedLabel] | None = None, remove_all: float = 0.0):
        self.clips, self.frames, self.t = clips, frames, t
        self.width, self.height = width, height
        self.scale = np.array(
            [width / manifest.width, height / manifest.height] * 2, dtype=np.float32
        )
        self.windows: list[Window] = [w for i, c in enumerate(clips) for w in clip_windows(c, i, t)]
        self.intervention, self.seed, self.epoch = intervention, seed, 0
        # Old configs name no scheme: hole_rate None was the paper's algorithm, else balanced.
        if scheme is None:
            scheme = "paper" if hole_rate is None else "balanced"
        if scheme not in SCHEMES:
            raise ValueError(f"unknown intervention scheme {scheme!r}; one of {', '.join(SCHEMES)}")
        if scheme != "paper" and hole_rate is None:
            raise ValueError(f"scheme {scheme!r} needs a hole_rate")
        self.scheme, self.hole_rate = scheme, hole_rate
        self.pool: list[np.ndarray] = []
        self.keep = {GO: 1.0, STOP: 1.0}
        self.accept = {GO: np.ones(CELLS_TOTAL), STOP: np.ones(CELLS_TOTAL)}
        self.removal_share = removal_share
        if scheme == "reviewed" and reviewed is None:
            raise ValueError("scheme 'reviewed' needs the reviewed labels (clip id -> ReviewedLabel)")
        if scheme != "reviewed" and reviewed:
            raise ValueError(f"reviewed labels are read only by scheme 'reviewed', not {scheme!r}")
        self.reviewed: dict[str, ReviewedLabel] = reviewed or {}
        if not 0.0 <= remove_all <= 1.0:
            raise ValueError(f"remove_all is a share of hole events, in [0, 1]; got {remove_all}")
        if remove_all and scheme != "counterfactual":
            raise ValueError(f"remove_all (the remove-every-object counterfactual) is read only by scheme "
                             f"'counterfactual', not {scheme!r}")
        self.remove_all = remove_all
        if intervention and scheme in ("matched", "counterfactual", "reviewed"):
            self.pool = removal_pool(self)
        if intervention and scheme in ("matched", "reviewed"):
            self.calibrate()

    def __len__(self) -> int:
        return len(self.windows)

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def scaled_boxes(self, w: Window) -> np.ndarray:
        return w.boxes * self.scale

    def frames_of(self, w: Window) -> np.ndarray:
        return self.frames[w.clip][w.end - self.t + 1: w.end + 1]

    def plan(self, i: int) -> HolePlan:
        """The intervention drawn for window i in the current epoch (no hole without
        `intervention`)."""
        w = self.windows[i]
        none = HolePlan([], None, w.label)
        if not self.intervention:
            return none
        rng = np.random.default_rng([self.seed, self.epoch, i])
        boxes = self.scaled_boxes(w)
        n = boxes.shape[1]
        if self.scheme == "paper":
            # Algorithm 1 as written: every eligible go window, nothing else.
            k = choose_removal(w.label, n, rng)
            return HolePlan([k], None, w.label) if k is not None else none
        if rng.random() >= self.hole_rate:
            return none
        if self.scheme == "balanced":
            k = choose_removal(w.label, n, rng)
            if k is not None:
                return HolePlan([k], None, w.label)
            return HolePlan([], decoy_boxes(boxes, self.width, self.height, rng), w.label)
        if self.scheme == "reviewed":
            reviewed = self.reviewed.get(self.clips[w.clip].id)
            if reviewed is None:
                return self.matched_plan(i, rng, none)
            records = reviewed.statements(w)  # the reviewer's word, not the simulator's records
        elif self.scheme == "matched":
            return self.matched_plan(i, rng, none)
        else:  # counterfactual
            # No extra draw when remove_all is 0: runs without it keep every draw they had.
            if self.remove_all and n and rng.random() < self.remove_all:
                label = self.remove_all_label(w)
                if label is not None:
                    return HolePlan(list(range(n)), None, label)
            records = self.removal_records(w)
        if records and rng.random() < 0.5:
            removed, label = records[int(rng.integers(0, len(records)))]
            return HolePlan(removed, None, label)
        return HolePlan([], pool_decoy(self.pool, boxes, rng), w.label)

    def matched_plan(self, i: int, rng: np.random.Generator, none: HolePlan) -> HolePlan:
        """`matched` after the hole event: the raw plan, accepted with the label's calibrated
        probability (`calibrate`), else `none`."""
        w = self.windows[i]
        plan = self.raw_matched(i, rng)
        cell = self.hole_cell(plan, self.scaled_boxes(w))
        if cell is None or rng.random() >= self.keep[w.label] * self.accept[w.label][cell]:
            return none
        return plan

    def is_reviewed(self, w: Window) -> bool:
        return self.clips[w.clip].id in self.reviewed

    def raw_matched(self, i: int, rng: np.random.Generator) -> HolePlan:
        """`matched` before acceptance: the removal of an isolated object in an eligible go
        window (with probability `removal_share`), else a pool decoy (or nothing, if none fits)."""
        w = self.windows[i]
        boxes = self.scaled_boxes(w)  # [T, N, 4]
        isolated = isolated_objects(boxes) if w.label == GO and boxes.shape[1] > 1 else []
        if isolated and rng.random() < self.removal_share:
            return HolePlan([isolated[int(rng.integers(0, len(isolated)))]], None, w.label)
        return HolePlan([], pool_decoy(self.pool, boxes, rng), w.label)

    def hole_cell(self, plan: HolePlan, boxes: np.ndarray) -> int | None:
        """The coarse cell (centre x, centre y, log area; `CELLS` bins each) of a plan's hole."""
        holes = plan.holes(boxes)
        if not holes:
            return None
        f = hole_features(holes[0], boxes[:, :0], self.width, self.height)
        bx, by = (min(int(f[k] * CELLS[0]), CELLS[0] - 1) for k in ("cx", "cy"))
        # log10 of the area fraction, binned over [1e-4, 1e-1)
        ba = min(max(int((np.log10(max(f["area"], 1e-6)) + 4.0) / 3.0 * CELLS[2]), 0), CELLS[2] - 1)
        return (bx * CELLS[0] + by) * CELLS[2] + ba

    def calibrate(self) -> None:
        """`matched`: make the holes' distribution the same in both labels by construction.
        A removal hole sits where a go window's object is; a decoy must avoid every object of
        its window, and crowded stop scenes leave fewer (and smaller) free places — so raw
        holes still differ by label. `CALIBRATION_DRAWS` dry draws (every window, a hole forced)
        histograms the raw holes of each label over coarse cells (`hole_cell`); a hole in cell c
        of label l is then accepted with probability min(p_go(c), p_stop(c)) / p_l(c), so both
        labels' accepted holes follow the common part min(p_go, p_stop) of the two
        distributions (and are equally likely: the sum of that min is the same for both). A
        last factor `keep` evens out the share of windows where no raw hole exists at all.
        Under `reviewed`, only the windows of unreviewed clips (the ones drawn as `matched`)
        are counted."""
        counts = {GO: np.zeros(CELLS_TOTAL), STOP: np.zeros(CELLS_TOTAL)}
        tried = {GO: 0, STOP: 0}
        for draw in range(CALIBRATION_DRAWS):
            for i, w in enumerate(self.windows):
                if self.is_reviewed(w):
                    continue
                rng = np.random.default_rng([self.seed, draw, i, 1])  # its own stream, not an epoch's
                plan = self.raw_matched(i, rng)
                tried[w.label] += 1
                cell = self.hole_cell(plan, self.scaled_boxes(w))
                if cell is not None:
                    counts[w.label][cell] += 1
        if min(tried.values()) == 0 or min(c.sum() for c in counts.values()) == 0:
            return  # one label only: nothing to leak, keep every hole
        p = {k: c / c.sum() for k, c in counts.items()}  # per-label cell distribution
        common = np.minimum(p[GO], p[STOP])
        self.accept = {k: np.divide(common, p[k], out=np.zeros(CELLS_TOTAL), where=p[k] > 0) for k in p}
        made = {k: counts[k].sum() / tried[k] for k in counts}  # share of windows with a raw hole
        low = min(made.values())
        self.keep = {k: low / v for k, v in made.items()}

    def remove_all_label(self, w: Window) -> int | None:
        """The ego's behaviour at the window's last frame with every object of the window
        removed, as far as the clip's labels say it (the simulator records single removals and
        causal groups, not this one): a go window still goes (removing objects frees the road);
        a stop for a traffic light or a stop sign still stops (the control stays); a stop for
        an object goes where the record of removing its risk object(s) goes at that frame
        (removing more objects takes away more constraints). None where the labels do not
        say (a stop of cause `other`, or a cause whose record still stops there)."""
        if w.label == GO:
            return GO
        clip = self.clips[w.clip]
        if clip.cause in ("traffic_light", "stop_sign"):
            return STOP
        if clip.cause == "object" and clip.risk_objects:
            cause = set(clip.risk_objects)
            for cf in clip.counterfactuals:
                if set(cf.removed) == cause and cf.behaviours[w.end] == GO:
                    return GO
        return None

    def removal_records(self, w: Window) -> list[tuple[list[int], int]]:
        """(object indices, counterfactual label at the window's last frame) for each
        counterfactual record of the clip whose removed tracks are all objects of the window."""
        clip = self.clips[w.clip]
        if not clip.tracks_are_labelled and clip.counterfactuals:
            # The records name ground-truth tracks; a tracker's ids are another space.
            raise ValueError(f"clip {clip.id}: its tracks come from a tracker, so its counterfactual "
                             "records do not name them; train it go/stop only (--scheme matched)")
        index = {tid: k for k, tid in enumerate(w.track_ids)}
        out = []
        for cf in clip.counterfactuals:
            if all(tid in index for tid in cf.removed):
                out.append(([index[tid] for tid in cf.removed], cf.behaviours[w.end]))
        return out

    def __getitem__(self, i: int) -> dict:
        w = self.windows[i]
        boxes = self.scaled_boxes(w)  # [T, N, 4], input pixels
        masks = np.ones((self.t, 1, self.height, self.width), dtype=np.float32)
        plan = self.plan(i)
        if plan.decoy is not None:
            for f in range(self.t):
                erase_box(masks[f], plan.decoy[f])
        for k in plan.removed:
            for f in range(self.t):
                erase_box(masks[f], boxes[f, k])
        removed = w.track_ids[plan.removed[0]] if plan.removed else -1
        keep = [k for k in range(boxes.shape[1]) if k not in plan.removed]
        boxes = boxes[:, keep]  # [T, N - removed, 4]
        return {
            "frames": torch.from_numpy(np.ascontiguousarray(self.frames_of(w))),
            "masks": torch.from_numpy(masks),
            "boxes": torch.from_numpy(np.ascontiguousarray(boxes, dtype=np.float32)),
            "label": plan.label,
            "removed": removed,
        }


def removal_pool(windows: WindowSet) -> list[np.ndarray]:
    """The holes `matched` removal makes: for every go window with N > 1 and an isolated
    object, its isolated object tracks [T, M, 4] (input pixels)."""
    pool = []
    for w in windows.windows:
        if w.label != GO or len(w.track_ids) < 2:
            continue
        boxes = windows.scaled_boxes(w)
        isolated = isolated_objects(boxes)
        if isolated:
            pool.append(boxes[:, isolated])
    return pool


def hole_statistics(windows: WindowSet, epochs: int = 1) -> dict[int, dict[str, np.ndarray]]:
    """Per label (GO, STOP): the hole rate and, per hole, the features a model could read off
    it (`intervention.hole_features`: last-frame area, centre x, centre y, overlap with a kept
    box), over `epochs` draws of every window. A sampler leaks the label through its holes
    when these differ between the labels."""
    out = {GO: {"windows": 0, "with_hole": 0, "features": []}, STOP: {"windows": 0, "with_hole": 0, "features": []}}
    saved = windows.epoch
    for epoch in range(epochs):
        windows.set_epoch(epoch)
        for i, w in enumerate(windows.windows):
            plan = windows.plan(i)
            boxes = windows.scaled_boxes(w)
            kept = np.delete(boxes, plan.removed, axis=1)  # [T, N - removed, 4]
            holes = plan.holes(boxes)
            rec = out[plan.label]
            rec["windows"] += 1
            rec["with_hole"] += bool(holes)
            for h in holes:
                f = hole_features(h, kept, windows.width, windows.height)
                rec["features"].append([f["area"], f["cx"], f["cy"], f["overlap"]])
    windows.set_epoch(saved)
    return {label: {"rate": r["with_hole"] / max(r["windows"], 1),
                    "features": np.array(r["features"], dtype=np.float64).reshape(-1, 4)}
            for label, r in out.items()}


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
