"""`train --select-every`: the checkpoint chosen on a validation score that counts false alarms
(issue 28 item 5). What must hold: the run's model is the best-scored candidate, the training
itself is the one it would have been without the selection, the card says which step it is,
and stop_no_object false alarms really enter the score."""

import dataclasses
import json

import numpy as np
import torch
from safetensors.torch import load_file

from causeway_train.__main__ import main
from causeway_train.batches import WindowSet, cache_frames
from causeway_train.dataset import read_dataset
from causeway_train.evaluate import selection_score
from causeway_train.train import load_run
from test_end_to_end import TINY_FLAGS
from tiny_dataset import write_tiny_dataset

TRAIN = ["--epochs", "3", "--batch-size", "4", "--scheme", "counterfactual", "--threads", "1", "--log-every", "1",
         "--seed", "1"]


def _val_windows(data, clips=None):
    ds = read_dataset(data, splits=("val",))
    clips = ds.clips["val"] if clips is None else clips(ds.clips["val"])
    return WindowSet(clips, cache_frames(clips, 64, 32, ds.manifest, "decode"), ds.manifest, 3, 64, 32)


def test_the_run_keeps_the_best_scored_checkpoint_and_its_training_is_untouched(tiny_dataset, tmp_path):
    plain, chosen = tmp_path / "plain", tmp_path / "chosen"
    assert main(["train", "--data", str(tiny_dataset), "--out", str(plain), *TRAIN, *TINY_FLAGS]) == 0
    assert main(["train", "--data", str(tiny_dataset), "--out", str(chosen), *TRAIN, "--select-every", "3",
                 *TINY_FLAGS]) == 0
    metrics = json.loads((chosen / "metrics.json").read_text())
    selection = metrics["selection"]
    steps = [c["step"] for c in selection["candidates"]]
    # 6 training clips x 4 windows / batch 4 = 6 steps an epoch: a candidate every 3.
    assert steps == [3, 6, 9, 12, 15, 18] and metrics["steps"] == 18
    scores = [c["score"] for c in selection["candidates"]]
    assert all(s is not None and 0 <= s <= 1 for s in scores)
    best = selection["candidates"][int(np.argmax(scores))]  # the first of equal scores
    assert selection["chosen_step"] == best["step"]
    # This seed's first candidate already scores as well as any later one (measured), so the
    # run's model is not its last weights: the test tells "keep the best" from "keep the last".
    assert best["step"] < metrics["steps"]

    # Scoring between steps draws nothing the training draws: the last weights are the plain run's.
    last, reference = load_file(str(chosen / "model-last.safetensors")), load_file(str(plain / "model.safetensors"))
    assert last.keys() == reference.keys() and all(torch.equal(last[k], reference[k]) for k in last)
    kept = load_file(str(chosen / "model.safetensors"))
    assert any(not torch.equal(kept[k], last[k]) for k in kept)
    # The run's model is the chosen candidate: scored again it gives that candidate's score.
    model, _ = load_run(chosen)
    again = selection_score(model, _val_windows(tiny_dataset), torch.device("cpu"))
    assert again["score"] == best["score"] and again["macc"] == best["macc"]
    log = [json.loads(line) for line in (chosen / "log.jsonl").read_text().splitlines()]
    assert [r["step"] for r in log if r["kind"] == "select"] == steps

    # The card names the step its graphs are; a run without selection says nothing of it.
    for run, name in ((chosen, "chosen"), (plain, "plain")):
        assert main(["export", "--run", str(run), "--out-dir", str(tmp_path / "cards"), "--name", name,
                     "--no-split", "--no-parity"]) == 0
    chosen_card = json.loads((tmp_path / "cards" / "chosen.card.json").read_text())
    assert chosen_card["training"]["checkpoint"] == {
        "selected_on": "validation split", "rule": selection["rule"], "every_steps": 3,
        "chosen_step": best["step"], "candidates": 6}
    assert "checkpoint" not in json.loads((tmp_path / "cards" / "plain.card.json").read_text())["training"]


def test_false_alarms_on_stop_no_object_enter_the_score(tmp_path):
    """The trivially learnable tiny scene (test_end_to_end): the model frees the ego by removing
    the red object. Relabel the validation stops as stop_no_object (no risk object): each
    window where it names the red object is now a false alarm, and the score pays for it."""
    data = write_tiny_dataset(tmp_path / "data", clips=40, frames=6, seed=5)
    run = tmp_path / "run"
    assert main(["train", "--data", str(data), "--out", str(run), "--epochs", "6", "--batch-size", "8",
                 "--scheme", "matched", "--threads", "1", *TINY_FLAGS]) == 0
    model, _ = load_run(run)
    cpu = torch.device("cpu")
    as_labelled = selection_score(model, _val_windows(data), cpu)
    assert as_labelled["stop_no_object_false_alarm"] is None  # the tiny set has no such clip
    assert as_labelled["score"] == np.mean(list(as_labelled["macc"].values())) > 0.5

    def relabel(clips):
        return [dataclasses.replace(c, scenario="stop_no_object", risk_objects=[], labelled_window=None)
                if c.risk_objects else c for c in clips]

    relabelled = selection_score(model, _val_windows(data, relabel), cpu)
    assert relabelled["macc"] == {} and relabelled["mean_macc"] is None
    false_alarm = relabelled["stop_no_object_false_alarm"]
    assert false_alarm is not None and false_alarm > 0.2
    assert relabelled["score"] == 1.0 - false_alarm


def test_selection_is_refused_where_it_cannot_score(tiny_dataset, tmp_path):
    import pytest

    with pytest.raises(ValueError, match="select-every"):
        main(["train", "--data", str(tiny_dataset), "--out", str(tmp_path / "r"), *TRAIN, "--select-every", "-1",
              *TINY_FLAGS])
    assert not (tmp_path / "r").exists()  # refused before the run directory is made
