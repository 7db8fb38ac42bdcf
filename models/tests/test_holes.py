"""The training sampler's holes must carry no label information: a hole's size, position and
overlap with the kept boxes, and the chance of a hole at all, must have the same distribution
in go and in stop windows. Algorithm 1 as written and the v1 `balanced` scheme fail this (they
are what taught the shipped model "a hole over an object means go"); `matched` passes.

Tolerances, fixed before looking at any sampler: hole rate within 0.05 between the labels;
the two-sample Kolmogorov-Smirnov statistic of last-frame area, centre x and centre y at most
0.2; the share of holes overlapping a kept box within 0.05."""

import copy

import numpy as np
import pytest

from causeway_train.batches import WindowSet, cache_frames, hole_statistics
from causeway_train.dataset import GO, STOP, read_dataset
from tiny_dataset import write_tiny_dataset

RATE_TOL, KS_TOL, OVERLAP_TOL = 0.05, 0.2, 0.05


def ks_statistic(a: np.ndarray, b: np.ndarray) -> float:
    """sup |F_a - F_b| over the pooled sample."""
    grid = np.sort(np.concatenate([a, b]))
    fa = np.searchsorted(np.sort(a), grid, side="right") / len(a)
    fb = np.searchsorted(np.sort(b), grid, side="right") / len(b)
    return float(np.abs(fa - fb).max())


def label_leaks(stats: dict) -> list[str]:
    """The ways the holes differ between go and stop windows beyond the tolerances."""
    go, stop = stats[GO], stats[STOP]
    out = []
    if abs(go["rate"] - stop["rate"]) > RATE_TOL:
        out.append(f"hole rate go {go['rate']:.3f} vs stop {stop['rate']:.3f}")
    if len(go["features"]) < 20 or len(stop["features"]) < 20:
        out.append(f"holes: go {len(go['features'])}, stop {len(stop['features'])} (too few to compare)")
        return out
    for j, name in enumerate(["area", "cx", "cy"]):
        ks = ks_statistic(go["features"][:, j], stop["features"][:, j])
        if ks > KS_TOL:
            out.append(f"{name}: KS {ks:.3f}")
    og, os_ = go["features"][:, 3].mean(), stop["features"][:, 3].mean()
    if abs(og - os_) > OVERLAP_TOL:
        out.append(f"overlap with a kept box: go {og:.3f} vs stop {os_:.3f}")
    return out


@pytest.fixture(scope="module")
def train_frames(tmp_path_factory):
    root = write_tiny_dataset(tmp_path_factory.mktemp("holes"), clips=60, frames=8, width=96, height=54,
                              seed=3, max_objects=5)
    ds = read_dataset(root, splits=("train",))
    clips = ds.clips["train"]
    return clips, cache_frames(clips, 96, 54, ds.manifest, "decode"), ds.manifest


def windows_for(train_frames, scheme: str, hole_rate: float | None) -> WindowSet:
    clips, frames, manifest = train_frames
    return WindowSet(clips, frames, manifest, 3, 96, 54, intervention=True, seed=0, hole_rate=hole_rate,
                     scheme=scheme)


@pytest.mark.parametrize("scheme,hole_rate", [("paper", None), ("balanced", 0.5)])
def test_the_leaky_samplers_are_caught(train_frames, scheme, hole_rate):
    leaks = label_leaks(hole_statistics(windows_for(train_frames, scheme, hole_rate), epochs=8))
    assert leaks, f"{scheme}: expected its holes to give the label away"


def test_matched_holes_carry_no_label_information(train_frames):
    stats = hole_statistics(windows_for(train_frames, "matched", 0.5), epochs=8)
    assert label_leaks(stats) == []
    assert stats[GO]["rate"] > 0.15 and stats[STOP]["rate"] > 0.15  # and there are holes at all


def test_matched_never_removes_an_object_from_a_stop_window(train_frames):
    ws = windows_for(train_frames, "matched", 1.0)
    for i, w in enumerate(ws.windows):
        plan = ws.plan(i)
        if w.label == STOP:
            assert plan.removed == [] and plan.label == STOP
        assert plan.label == w.label


def test_counterfactual_labels_come_from_the_records(train_frames):
    ws = windows_for(train_frames, "counterfactual", 1.0)
    seen = {"cause": 0, "bystander": 0}
    for epoch in range(3):
        ws.set_epoch(epoch)
        for i, w in enumerate(ws.windows):
            plan = ws.plan(i)
            if not plan.removed:
                assert plan.label == w.label
                continue
            (k,) = plan.removed
            clip = ws.clips[w.clip]
            if w.track_ids[k] in clip.risk_objects:
                assert plan.label == GO  # the tiny data's ego never stops without its cause
                seen["cause"] += w.label == STOP
            else:
                assert plan.label == w.label
                seen["bystander"] += w.label == STOP
    assert seen["cause"] > 0 and seen["bystander"] > 0  # both kinds of stop-window removal occur



def same_plan(a, b) -> bool:
    if a.removed != b.removed or a.label != b.label or (a.decoy is None) != (b.decoy is None):
        return False
    return a.decoy is None or bool(np.array_equal(a.decoy, b.decoy))


def test_remove_all_off_changes_no_draw(train_frames):
    """`remove_all` 0 draws nothing extra: the shipped counterfactual runs keep every plan; on,
    it changes some."""
    clips, frames, manifest = train_frames
    plain = windows_for(train_frames, "counterfactual", 0.5)
    off = WindowSet(clips, frames, manifest, 3, 96, 54, intervention=True, seed=0, hole_rate=0.5,
                    scheme="counterfactual", remove_all=0.0)
    on = WindowSet(clips, frames, manifest, 3, 96, 54, intervention=True, seed=0, hole_rate=0.5,
                   scheme="counterfactual", remove_all=0.5)
    assert all(same_plan(plain.plan(i), off.plan(i)) for i in range(len(plain)))
    assert not all(same_plan(plain.plan(i), on.plan(i)) for i in range(len(plain)))


def test_remove_all_goes_except_at_a_light(train_frames):
    """Every object removed: go, except in a stop window whose cause is a light (there the ego
    still stops). The tiny data's stops are for objects; half of them become a light's here."""
    clips, frames, manifest = train_frames
    clips = copy.deepcopy(clips)  # the module's fixture is shared
    by_object = [c for c in clips if c.cause == "object"]
    lit = {c.id for c in by_object[: len(by_object) // 2]}
    for c in clips:
        if c.id in lit:
            c.cause, c.risk_objects, c.counterfactuals = "traffic_light", [], []
    ws = WindowSet(clips, frames, manifest, 3, 96, 54, intervention=True, seed=0, hole_rate=1.0,
                   scheme="counterfactual", remove_all=1.0)
    seen = {(GO, GO): 0, (STOP, STOP): 0, (STOP, GO): 0}
    for i, w in enumerate(ws.windows):
        plan = ws.plan(i)
        if not w.track_ids:
            continue
        assert plan.removed == list(range(len(w.track_ids))), "every object of the window is removed"
        expected = STOP if (w.label == STOP and ws.clips[w.clip].id in lit) else GO
        assert plan.label == expected
        seen[(w.label, plan.label)] += 1
    assert min(seen.values()) > 0, seen  # go windows, stops at a light, stops for an object


def test_remove_all_is_refused_outside_the_counterfactual_scheme(train_frames):
    clips, frames, manifest = train_frames
    with pytest.raises(ValueError, match="remove_all.*'matched'"):
        WindowSet(clips, frames, manifest, 3, 96, 54, intervention=True, seed=0, hole_rate=0.5,
                  scheme="matched", remove_all=0.5)
    with pytest.raises(ValueError, match=r"in \[0, 1\]"):
        WindowSet(clips, frames, manifest, 3, 96, 54, intervention=True, seed=0, hole_rate=0.5,
                  scheme="counterfactual", remove_all=1.5)
