"""Reviewers' risk labels as counterfactual supervision (`--scheme reviewed`, issue 28).

A reviewer who marks a stop's risk object has stated a counterfactual: *without it, the driver
would have gone*; and, by naming only it, that removing any other object would not have freed
the driver. This module turns those statements into the (removal, target) pairs that
`batches.WindowSet` trains with, for the clips whose labels count as reviewed. Every other
clip is trained exactly as the weakly supervised `matched` scheme trains it.

Why it is shaped so:

* **The reviewer's statement, not the simulator's re-run.** `--scheme counterfactual` reads
  `clip.json`'s counterfactual records: the simulator re-ran the ego without each track and
  wrote down what it did, frame by frame. Real footage has no such records; what it can have
  is a reviewer's label (`cause`, `labelled_window`, `risk_objects`), which is what
  `causeway export --format dataset` writes. So the targets here are built from the label
  alone, and the counterfactual records are never read, even where the file has them.
* **"Cause removed ⇒ go" is an assumption, taken here on the reviewer's word.** The paper
  (Sec. III) explains why a weakly supervised model must not assume that removing the cause
  frees the driver: another object may have stopped the driver too, or the driver might have
  stopped anyway. A reviewer who names the risk object asserts exactly that counterfactual for
  the labelled window, so this scheme takes it on their word there, and nowhere else: a stop
  window outside the labelled window carries no statement and gets only a background decoy.
  The simulator's records, by contrast, are measured; where a reviewer errs, this scheme
  trains the error.
* **The statements, per window** (its last frame `end`, its objects those of the last frame):
  - a `stop` window with `end` inside the labelled window: removing a risk object ⇒ `go`;
    removing any other single object ⇒ still `stop`. For `multi_cause` the risk set is a
    group that frees the driver only jointly (docs/dataset-format.md, "Risk object set"): the
    whole group removed (all of it in the window) ⇒ `go`, any single object ⇒ `stop`. A clip
    the reviewer says stopped for no object (a light, a sign, `other`) has no risk object, so
    every single removal ⇒ `stop`.
  - a `go` window: removing any single object ⇒ still `go`, the paper's own label-preserving
    assumption (Algorithm 1 removes objects from go windows), not a reviewer's statement.
  These mirror the counterfactual scheme's removal sets (one record per track, plus the
  multi-cause group), so the two schemes differ only in where the targets come from.
* **Which clips count as reviewed** is an explicit list (`--reviewed FILE`), an exported
  reviewed data set (`--reviewed DIR`), or, for the simulated learning curve, N training
  clips drawn at random (`--reviewed-clips N --reviewed-seed S`; nested: the first 25 of a
  seed's order are in its 50, its 50 in its 100). A reviewed id that is not in the data set,
  or not in its training split, is an error, never silently dropped.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .dataset import GO, STOP, Clip, DatasetError, Manifest, Window, read_dataset

MULTI_CAUSE = "multi_cause"


@dataclass(frozen=True)
class ReviewedLabel:
    """What a reviewer said about one clip: why the ego stopped (`cause`; `None` never reaches
    here), the labelled window (inclusive; `None` when the ego never stops) and the risk object
    set, naming the clip's `tracks`."""
    clip_id: str
    scenario: str
    cause: str
    window: tuple[int, int] | None
    risk_objects: tuple[int, ...]

    def statements(self, w: Window) -> list[tuple[list[int], int]]:
        """(object indices of `w` removed, the window's target) for each removal the label
        speaks for (see the module doc). Empty: the label says nothing about this window."""
        index = {tid: k for k, tid in enumerate(w.track_ids)}
        if w.label == GO:
            return [([k], GO) for k in range(len(w.track_ids))]
        if self.window is None or not self.window[0] <= w.end <= self.window[1]:
            return []
        risk = set(self.risk_objects)
        if self.scenario == MULTI_CAUSE and len(risk) > 1:
            out = [([k], STOP) for k in range(len(w.track_ids))]
            if all(r in index for r in risk):
                out.append(([index[r] for r in sorted(risk)], GO))
            return out
        return [([k], GO if tid in risk else STOP) for k, tid in enumerate(w.track_ids)]


def label_of(clip: Clip, where: str) -> ReviewedLabel:
    """The clip's own label as a reviewed label; `where` names the source in errors."""
    if clip.cause is None:
        raise DatasetError(f"{where}: clip {clip.id!r} has no label (no cause): nobody reviewed it")
    if not clip.tracks_are_labelled and clip.risk_objects:
        # Its risk objects name ground-truth tracks; the windows hold a tracker's.
        raise DatasetError(f"{where}: clip {clip.id!r}: its tracks come from a tracker, so its risk labels do "
                           "not name them; export the reviewed set (`causeway export --format dataset`), whose "
                           "labels name the tracks the reviewer saw, and pass that directory")
    return ReviewedLabel(clip.id, clip.scenario, clip.cause, clip.labelled_window, tuple(clip.risk_objects))


def read_id_list(path: Path) -> list[str]:
    """Clip ids from a JSON list of strings, or a text file with one id a line (blank lines and
    `#` comments skipped). A repeated id is an error: a list that names a clip twice was not
    written as meant."""
    try:
        text = path.read_text()
    except FileNotFoundError as e:
        raise FileNotFoundError(f"{path}: reviewed clip list not found") from e
    except (OSError, UnicodeDecodeError) as e:
        raise DatasetError(f"{path}: cannot read the reviewed clip list: {e}") from e
    if text.lstrip().startswith("["):
        try:
            ids = json.loads(text)
        except json.JSONDecodeError as e:
            raise DatasetError(f"{path}: not a JSON list of clip ids: {e}") from e
        if not all(isinstance(i, str) for i in ids):
            raise DatasetError(f"{path}: a JSON reviewed list holds clip id strings only")
    else:
        ids = [s for s in (line.split("#", 1)[0].strip() for line in text.splitlines()) if s]
    seen: set[str] = set()
    for cid in ids:
        if cid in seen:
            raise DatasetError(f"{path}: clip {cid!r} is listed twice")
        seen.add(cid)
    return ids


def _where_is(cid: str, manifest: Manifest) -> str | None:
    return next((s for s, ids in manifest.splits.items() if cid in ids), None)


def _check_training_clip(cid: str, where: str, data: str, manifest: Manifest, train: dict[str, Clip]) -> Clip:
    if cid in train:
        return train[cid]
    split = _where_is(cid, manifest)
    if split is None:
        raise DatasetError(f"{where}: reviewed clip {cid!r} is not in the data set {data}")
    if split == "train":
        raise DatasetError(f"{where}: reviewed clip {cid!r} is a training clip of {data} that was not read "
                           "(--limit-clips)")
    raise DatasetError(f"{where}: reviewed clip {cid!r} is in the {split} split of {data}; reviewed labels "
                       "supervise training clips only")


def resolve(data: str, manifest: Manifest, train_clips: list[Clip], reviewed: str | None,
            reviewed_clips: int | None, reviewed_seed: int) -> tuple[dict[str, ReviewedLabel], dict]:
    """The reviewed labels by clip id, and a record of where they came from for config.json.

    Exactly one source: `reviewed` (a clip id list file, or a data set directory exported by
    `causeway export --format dataset`) or `reviewed_clips` (that many training clips of `data`,
    drawn in a seeded order). For a directory, its labels (the reviewer's) are the ones used;
    its clips that are in `data`'s val or test split are held out, not trained on, and counted."""
    if (reviewed is None) == (reviewed_clips is None):
        raise ValueError("--scheme reviewed needs exactly one of --reviewed FILE_OR_DIR and --reviewed-clips N")
    train = {c.id: c for c in train_clips}
    if reviewed_clips is not None:
        if not 0 <= reviewed_clips <= len(train_clips):
            raise ValueError(f"--reviewed-clips {reviewed_clips}: must be between 0 and the {len(train_clips)} "
                             f"training clips of {data}")
        order = np.random.default_rng(reviewed_seed).permutation(len(train_clips))
        chosen = [train_clips[int(k)] for k in order[:reviewed_clips]]
        labels = {c.id: label_of(c, data) for c in chosen}
        return labels, {"source": "random", "seed": reviewed_seed, "clips": len(labels), "ids": sorted(labels)}
    path = Path(reviewed)
    if path.is_dir():
        exported = read_dataset(path, splits=("train", "val", "test"))
        labels, held_out = {}, []
        for split in ("train", "val", "test"):
            for rc in exported.clips[split]:
                if rc.cause is None:
                    continue  # exported footage nobody labelled: no statement to train with
                if _where_is(rc.id, manifest) in ("val", "test"):
                    held_out.append(rc.id)
                    continue
                clip = _check_training_clip(rc.id, str(path), data, manifest, train)
                if len(rc.images) != len(clip.images):
                    raise DatasetError(f"{path}: reviewed clip {rc.id!r} has {len(rc.images)} frames, the data "
                                       f"set's has {len(clip.images)}: not the same clip")
                ids = {t.id for t in clip.tracks}
                missing = sorted(set(rc.risk_objects) - ids)
                if missing:
                    raise DatasetError(f"{path}: reviewed clip {rc.id!r} names risk object(s) {missing} that are "
                                       f"not tracks of the clip in {data}")
                labels[rc.id] = label_of(rc, str(path))
        return labels, {"source": str(path.resolve()), "clips": len(labels), "ids": sorted(labels),
                        "held_out": sorted(held_out)}
    if not path.exists():
        raise FileNotFoundError(f"{path}: --reviewed names neither a clip id list nor a data set directory")
    labels = {}
    for cid in read_id_list(path):
        labels[cid] = label_of(_check_training_clip(cid, str(path), data, manifest, train), str(path))
    return labels, {"source": str(path.resolve()), "clips": len(labels), "ids": sorted(labels)}
