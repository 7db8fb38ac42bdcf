"""`--scheme reviewed` (causeway_train/reviewed.py): reviewed clips are supervised by their
risk labels as a reviewer states them, every other clip exactly as `matched`, and no reviewed
clip at all is `matched` bit for bit."""

import json
import shutil

import numpy as np
import pytest
import torch
from safetensors.torch import load_file
from test_end_to_end import TINY_FLAGS

from causeway_train.__main__ import main
from causeway_train.batches import WindowSet, cache_frames, collate
from causeway_train.dataset import GO, STOP, DatasetError, Window, read_dataset
from causeway_train.export import supervision
from causeway_train.reviewed import ReviewedLabel, label_of, resolve

W, H, T = 64, 32, 3


def window_set(data, scheme, reviewed=None, hole_rate=1.0, seed=3):
    ds = read_dataset(data, splits=("train",))
    clips = ds.clips["train"]
    frames = cache_frames(clips, W, H, ds.manifest, "decode")
    return WindowSet(clips, frames, ds.manifest, T, W, H, intervention=True, seed=seed, hole_rate=hole_rate,
                     scheme=scheme, reviewed=reviewed)


def labels_for(ws, ids):
    return {c.id: label_of(c, "test") for c in ws.clips if c.id in ids}


def plans(ws, epochs=4):
    out = {}
    for epoch in range(epochs):
        ws.set_epoch(epoch)
        for i in range(len(ws)):
            out[(epoch, i)] = ws.plan(i)
    return out


def test_reviewed_clips_are_trained_with_their_labels_statements(tiny_dataset):
    ws = window_set(tiny_dataset, "reviewed", reviewed={})
    ws = window_set(tiny_dataset, "reviewed", reviewed=labels_for(ws, {c.id for c in ws.clips}))
    seen = {"cause": 0, "bystander": 0, "go": 0}
    for (_, i), plan in plans(ws).items():
        w, clip = ws.windows[i], ws.clips[ws.windows[i].clip]
        if not plan.removed:
            assert plan.label == w.label  # a decoy keeps the label
            continue
        assert len(plan.removed) == 1
        removed = w.track_ids[plan.removed[0]]
        if w.label == GO:
            assert plan.label == GO
            seen["go"] += 1
        else:
            lw = clip.labelled_window
            assert lw[0] <= w.end <= lw[1], "a stop window outside the labelled window carries no statement"
            cause = removed in clip.risk_objects
            assert plan.label == (GO if cause else STOP)
            seen["cause" if cause else "bystander"] += 1
    assert all(v > 0 for v in seen.values()), seen


def test_the_reviewers_word_is_used_not_the_simulators_records(tiny_dataset):
    """A reviewer who names a bystander as the cause trains that statement, although the
    simulator's record of the same removal says the ego still stops."""
    ws = window_set(tiny_dataset, "reviewed", reviewed={})
    clip = next(c for c in ws.clips if c.risk_objects and len(c.tracks) > 1)
    bystander = next(t.id for t in clip.tracks if t.id not in clip.risk_objects)
    record = next(cf for cf in clip.counterfactuals if cf.removed == (bystander,))
    wrong = ReviewedLabel(clip.id, clip.scenario, "object", clip.labelled_window, (bystander,))
    ws = window_set(tiny_dataset, "reviewed", reviewed={clip.id: wrong})
    checked = 0
    for (_, i), plan in plans(ws, epochs=8).items():
        w = ws.windows[i]
        if ws.clips[w.clip].id != clip.id or w.label != STOP or not plan.removed:
            continue
        if w.track_ids[plan.removed[0]] == bystander:
            assert record.behaviours[w.end] == STOP and plan.label == GO
            checked += 1
    assert checked > 0


def test_unreviewed_clips_are_drawn_exactly_as_matched_draws_them(tiny_dataset):
    matched = window_set(tiny_dataset, "matched")
    some = {c.id for c in matched.clips[::2]}
    ws = window_set(tiny_dataset, "reviewed", reviewed=labels_for(matched, some))
    # Calibration counts only the matched-drawn windows; with the same acceptance the draws of
    # those windows are matched's, draw for draw.
    ws.keep, ws.accept = matched.keep, matched.accept
    mine, theirs = plans(ws), plans(matched)
    compared = 0
    for key, plan in mine.items():
        w = ws.windows[key[1]]
        if ws.clips[w.clip].id in some:
            continue
        other = theirs[key]
        assert plan.removed == other.removed and plan.label == other.label
        assert (plan.decoy is None) == (other.decoy is None)
        if plan.decoy is not None:
            assert np.array_equal(plan.decoy, other.decoy)
        if w.label == STOP:
            assert not plan.removed, "weak supervision never removes an object from a stop window"
        compared += 1
    assert compared > 0


def test_no_reviewed_clip_is_matched_bit_for_bit(tiny_dataset):
    a, b = window_set(tiny_dataset, "matched", hole_rate=0.5), window_set(tiny_dataset, "reviewed", {}, hole_rate=0.5)
    assert np.array_equal(a.accept[GO], b.accept[GO]) and a.keep == b.keep
    for epoch in range(3):
        a.set_epoch(epoch)
        b.set_epoch(epoch)
        for start in range(0, len(a), 5):
            idx = range(start, min(start + 5, len(a)))
            x, y = collate([a[i] for i in idx]), collate([b[i] for i in idx])
            assert x.keys() == y.keys()
            assert all(torch.equal(x[k], y[k]) for k in x)


def test_a_run_with_no_reviewed_clip_trains_the_matched_weights_exactly(tiny_dataset, tmp_path):
    flags = ["--data", str(tiny_dataset), "--epochs", "1", "--batch-size", "4", "--threads", "1", "--seed", "2",
             *TINY_FLAGS]
    assert main(["train", "--out", str(tmp_path / "m"), "--scheme", "matched", *flags]) == 0
    assert main(["train", "--out", str(tmp_path / "r"), "--scheme", "reviewed", "--reviewed-clips", "0", *flags]) == 0
    x, y = load_file(str(tmp_path / "m" / "model.safetensors")), load_file(str(tmp_path / "r" / "model.safetensors"))
    assert x.keys() == y.keys() and all(torch.equal(x[k], y[k]) for k in x)


def test_statements_for_a_group_cause_and_for_a_stop_without_an_object():
    w = Window(clip=0, end=5, label=STOP, track_ids=[2, 4, 7], boxes=np.zeros((T, 3, 4), np.float32))
    group = ReviewedLabel("c", "multi_cause", "object", (3, 8), (2, 7))
    assert group.statements(w) == [([0], STOP), ([1], STOP), ([2], STOP), ([0, 2], GO)]
    half = Window(clip=0, end=5, label=STOP, track_ids=[2, 4], boxes=np.zeros((T, 2, 4), np.float32))
    assert group.statements(half) == [([0], STOP), ([1], STOP)]  # the group is not all in view
    light = ReviewedLabel("c", "stop_no_object", "traffic_light", (3, 8), ())
    assert light.statements(w) == [([0], STOP), ([1], STOP), ([2], STOP)]
    single = ReviewedLabel("c", "crossing_vehicle", "object", (3, 8), (4,))
    assert single.statements(w) == [([0], STOP), ([1], GO), ([2], STOP)]
    outside = Window(clip=0, end=9, label=STOP, track_ids=[2, 4, 7], boxes=w.boxes)
    assert single.statements(outside) == []
    going = Window(clip=0, end=1, label=GO, track_ids=[2, 4], boxes=w.boxes[:, :2])
    assert single.statements(going) == [([0], GO), ([1], GO)]


def test_random_reviewed_clips_are_nested_across_sizes(tiny_dataset):
    ds = read_dataset(tiny_dataset, splits=("train",))
    train = ds.clips["train"]
    small, _ = resolve(str(tiny_dataset), ds.manifest, train, None, 2, 4)
    large, record = resolve(str(tiny_dataset), ds.manifest, train, None, 4, 4)
    assert set(small) < set(large) and record["clips"] == 4 and record["ids"] == sorted(large)
    with pytest.raises(ValueError, match="between 0 and the 6 training clips"):
        resolve(str(tiny_dataset), ds.manifest, train, None, 7, 4)


@pytest.mark.parametrize("listed, message", [
    (["tiny-0000", "nope-0001"], "reviewed clip 'nope-0001' is not in the data set"),
    (["tiny-0006"], "reviewed clip 'tiny-0006' is in the val split"),
    (["tiny-0000", "tiny-0000"], "clip 'tiny-0000' is listed twice"),
])
def test_a_bad_reviewed_list_is_a_clear_error_and_writes_nothing(tiny_dataset, tmp_path, capsys, listed, message):
    ids = tmp_path / "reviewed.json"
    ids.write_text(json.dumps(listed))
    run = tmp_path / "run"
    with pytest.raises(DatasetError, match=message):
        main(["train", "--data", str(tiny_dataset), "--out", str(run), "--scheme", "reviewed", "--reviewed", str(ids),
              "--epochs", "1", *TINY_FLAGS])
    assert not run.exists()


def test_reviewed_flags_belong_to_the_reviewed_scheme(tiny_dataset, tmp_path):
    run = tmp_path / "run"
    with pytest.raises(ValueError, match="read only by --scheme reviewed"):
        main(["train", "--data", str(tiny_dataset), "--out", str(run), "--scheme", "matched", "--reviewed-clips", "2",
              *TINY_FLAGS])
    with pytest.raises(ValueError, match="exactly one of --reviewed"):
        main(["train", "--data", str(tiny_dataset), "--out", str(run), "--scheme", "reviewed", *TINY_FLAGS])
    assert not run.exists()


def test_an_exported_reviewed_directory_supplies_the_reviewers_labels(tiny_dataset, tmp_path):
    """The directory's labels are the reviewer's (they may differ from --data's); its clips in
    --data's val or test split are held out, not trained on."""
    exported = tmp_path / "exported"
    shutil.copytree(tiny_dataset, exported)
    manifest = json.loads((exported / "dataset.json").read_text())
    keep = ["tiny-0001", "tiny-0006"]  # a training clip, a val clip
    for cid in manifest["splits"]["train"] + manifest["splits"]["val"] + manifest["splits"]["test"]:
        if cid not in keep:
            shutil.rmtree(exported / "clips" / cid)
    manifest["splits"] = {"train": keep, "val": [], "test": []}
    (exported / "dataset.json").write_text(json.dumps(manifest))
    path = exported / "clips" / "tiny-0001" / "clip.json"
    clip = json.loads(path.read_text())
    bystander = next(t["id"] for t in clip["tracks"] if t["id"] not in clip["risk_objects"])
    clip["risk_objects"], clip["counterfactuals"] = [bystander], []
    path.write_text(json.dumps(clip))
    ds = read_dataset(tiny_dataset, splits=("train",))
    labels, record = resolve(str(tiny_dataset), ds.manifest, ds.clips["train"], str(exported), None, 0)
    assert set(labels) == {"tiny-0001"} and labels["tiny-0001"].risk_objects == (bystander,)
    assert record["held_out"] == ["tiny-0006"] and record["clips"] == 1
    # A reviewed set that names a track the data set's clip does not have is refused.
    clip["tracks"].append(dict(clip["tracks"][0], id=999))
    clip["risk_objects"] = [999]
    path.write_text(json.dumps(clip))
    with pytest.raises(DatasetError, match=r"names risk object\(s\) \[999\] that are not tracks of the clip"):
        resolve(str(tiny_dataset), ds.manifest, ds.clips["train"], str(exported), None, 0)


def test_a_reviewed_run_trains_exports_and_its_card_names_the_supervision(tiny_dataset, tmp_path):
    ids = tmp_path / "reviewed.txt"
    ids.write_text("# reviewed in the explorer\ntiny-0000\n\ntiny-0001  # the crossing car\n")
    run, out = tmp_path / "run", tmp_path / "export"
    assert main(["train", "--data", str(tiny_dataset), "--out", str(run), "--scheme", "reviewed", "--reviewed", str(ids),
                 "--epochs", "1", "--batch-size", "4", "--threads", "1", *TINY_FLAGS]) == 0
    config = json.loads((run / "config.json").read_text())
    assert config["reviewed"]["ids"] == ["tiny-0000", "tiny-0001"] and config["reviewed"]["clips"] == 2
    assert main(["export", "--run", str(run), "--out-dir", str(out), "--name", "tiny-reviewed", "--no-split",
                 "--no-parity"]) == 0
    card = json.loads((out / "tiny-reviewed.card.json").read_text())
    assert card["supervision"] == "reviewer-supervised (2 reviewed clips)"
    assert card["reviewed_clips"] == 2 and card["training"]["scheme"] == "reviewed"
    assert not list(out.glob("*.onnx.data"))
    # Older runs and other schemes keep their wording and carry no reviewed_clips.
    matched = dict(config, training={**config["training"], "scheme": "matched"})
    matched.pop("reviewed")
    assert supervision(matched).startswith("weakly supervised")
    assert supervision({"intervention": True, "training": {"hole_rate": 0.5}}) == \
        "weakly supervised (go/stop labels; balanced holes)"
