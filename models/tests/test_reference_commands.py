"""`scripts/train-reference` reproduces the shipped model from its card: the commands it runs
must be the recipe the card recorded, and a card that cannot say how it was made is refused."""

from __future__ import annotations

import importlib.util
import json
import shlex
from pathlib import Path

import pytest

MODELS = Path(__file__).resolve().parents[1]
SHIPPED_CARD = MODELS / "causeway-synth-v2.card.json"

_spec = importlib.util.spec_from_file_location("reference_commands", MODELS / "scripts" / "reference_commands.py")
reference_commands = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(reference_commands)


def _by_step(cmds: list[list[str]]) -> dict[str, list[str]]:
    steps = {}
    for c in cmds:
        step = "fixture" if c[1].endswith("make_engine_fixture.py") else (c[1] if c[1] == "simulate" else c[3])
        steps[step] = c
    return steps


def _flag(argv: list[str], name: str) -> str:
    return argv[argv.index(name) + 1]


def _recipe(train_argv: list[str]) -> list[str]:
    """A `train` command's flags without the two machine paths and their values."""
    paths = ("--data", "--out")
    return [a for i, a in enumerate(train_argv) if a not in paths and (i == 0 or train_argv[i - 1] not in paths)]


def test_the_shipped_model_is_retrained_with_exactly_the_flags_its_card_recorded(tmp_path):
    card = json.loads(SHIPPED_CARD.read_text())
    steps = _by_step(reference_commands.commands(card, str(SHIPPED_CARD), tmp_path, "causeway", "python", "models"))
    assert list(steps) == ["simulate", "train", "export", "fixture"]

    recorded = shlex.split(card["training_command"])
    recorded = recorded[recorded.index("train") + 1:]
    train = steps["train"][steps["train"].index("train") + 1:]
    # The same recipe: every recorded flag but the two machine paths, in order, nothing added.
    assert _recipe(train) == _recipe(recorded)
    assert "--lr-schedule" in train and "--seed" in train  # the shipped recipe's own choices survive
    assert _flag(train, "--data") == str(tmp_path / "data") == _flag(steps["simulate"], "--out")
    assert _flag(train, "--out") == str(tmp_path / "run") == _flag(steps["export"], "--run")

    sim = steps["simulate"]
    assert (_flag(sim, "--seed"), _flag(sim, "--clips")) == (str(card["training_data"]["seed"]),
                                                           str(card["training_data"]["clips"]))
    assert _flag(steps["export"], "--name") == card["name"] == "causeway-synth-v2"
    assert _flag(steps["fixture"], "--model") == "models/causeway-synth-v2.onnx"


def test_the_simulation_is_skipped_when_the_work_directory_already_holds_the_data(tmp_path):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "dataset.json").write_text("{}")
    card = json.loads(SHIPPED_CARD.read_text())
    steps = _by_step(reference_commands.commands(card, str(SHIPPED_CARD), tmp_path, "causeway", "python", "models"))
    assert list(steps) == ["train", "export", "fixture"]


@pytest.mark.parametrize("broken, names", [
    ({"training_command": None}, "training_command"),
    ({"training_command": "python -m causeway_train export --run r"}, "not a `causeway_train train` command"),
    ({"training_data": {"name": "elsewhere"}}, "training_data"),
])
def test_a_card_that_cannot_say_how_its_model_was_made_is_refused_by_name(tmp_path, broken, names):
    card = {**json.loads(SHIPPED_CARD.read_text()), **broken}
    with pytest.raises(reference_commands.CardError) as e:
        reference_commands.commands(card, "some.card.json", tmp_path, "causeway", "python", "models")
    assert "some.card.json" in str(e.value) and names in str(e.value)


def test_a_benchmark_v3_card_is_simulated_with_the_v3_generator_and_leaves_the_fixture_alone(tmp_path):
    card = json.loads((MODELS / "causeway-synth-v3.card.json").read_text())
    assert card["training_data"]["generator"].startswith("causeway-sim 0.1.0+v3")
    steps = _by_step(reference_commands.commands(card, "v3.card.json", tmp_path, "causeway", "python", "models",
                                                 fixture=False))
    assert list(steps) == ["simulate", "train", "export"]
    assert _flag(steps["simulate"], "--generator") == "v3"
    assert _flag(steps["export"], "--name") == card["name"] == "causeway-synth-v3"
    # The v2 reference's benchmark is the simulator's default: no --generator.
    v2 = json.loads(SHIPPED_CARD.read_text())
    assert "--generator" not in _by_step(reference_commands.commands(v2, "v2", tmp_path, "c", "p", "m"))["simulate"]


@pytest.mark.parametrize("generator, names", [
    ("elsewhere 1.0", "is not the simulator"),
    ("causeway-sim 0.1.0+v9", "unknown benchmark 'v9'"),
])
def test_a_training_set_the_simulator_cannot_remake_is_refused_by_name(tmp_path, generator, names):
    card = json.loads(SHIPPED_CARD.read_text())
    card["training_data"] = {**card["training_data"], "generator": generator}
    with pytest.raises(reference_commands.CardError) as e:
        reference_commands.commands(card, "some.card.json", tmp_path, "causeway", "python", "models")
    assert "some.card.json" in str(e.value) and names in str(e.value)
