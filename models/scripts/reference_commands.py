"""Prints the commands that reproduce a shipped model from its own card, one shell line each:
simulate its training data, train with its recorded flags, export it under its name, remake the
Rust/PyTorch parity fixture. `scripts/train-reference` runs them; reading them off the card means
the reproduction cannot drift from what was shipped.

    python models/scripts/reference_commands.py --card models/causeway-synth-v2.card.json \
        --work models/runs/reference --causeway target/release/causeway

The card's `training_command` is the `train` command line as it ran (`train.py` records
`sys.argv`); only its `--data` and `--out` are replaced, by directories under `--work`. The
simulation step is left out when `--work` already holds the data set (the simulator is
deterministic, so it would write the same files). A card whose training data came from the
simulator's benchmark v3 (`training_data.generator` "causeway-sim 0.1.0+v3…") is simulated with
`--generator v3`. The parity fixture is remade only with `--fixture` (the fixture belongs to the
default reference model; remaking it from another card would replace it).
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

# Flags of `train` whose values are paths of the machine the run was made on, not part of the recipe.
MACHINE_FLAGS = ("--data", "--out")


class CardError(ValueError):
    """The card cannot say how its model was made; the message names the card and the field."""


def training_flags(card: dict, card_path: str) -> list[str]:
    """The card's `train` flags without the machine-specific `--data`/`--out` (and their values)."""
    command = card.get("training_command")
    if not command:
        raise CardError(f"{card_path}: no `training_command` (a model trained elsewhere cannot be reproduced here)")
    argv = shlex.split(command)
    try:
        start = argv.index("train") + 1
    except ValueError:
        raise CardError(f"{card_path}: `training_command` is not a `causeway_train train` command: {command!r}") from None
    flags, rest = [], argv[start:]
    i = 0
    while i < len(rest):
        if rest[i] in MACHINE_FLAGS:
            i += 2  # the flag and its value
            continue
        if any(rest[i].startswith(f + "=") for f in MACHINE_FLAGS):
            i += 1
            continue
        flags.append(rest[i])
        i += 1
    return flags


def generator_flags(data: dict, card_path: str) -> list[str]:
    """`simulate`'s `--generator` for the card's training data: none for benchmark v2 (the
    default), `--generator v3` for a v3 data set; any other generator cannot be re-simulated."""
    recorded = data.get("generator")
    if recorded is None:
        return []
    name, _, version = recorded.partition(" ")
    if name != "causeway-sim":
        raise CardError(f"{card_path}: `training_data.generator` {recorded!r} is not the simulator")
    generation = version.partition("+")[2].partition(".")[0]
    if generation in ("", "v2"):
        return []
    if generation == "v3":
        return ["--generator", "v3"]
    raise CardError(f"{card_path}: `training_data.generator` {recorded!r}: unknown benchmark {generation!r}")


def commands(card: dict, card_path: str, work: Path, causeway: str, python: str, out_dir: str,
             fixture: bool = True) -> list[list[str]]:
    data = card.get("training_data") or {}
    if data.get("seed") is None or data.get("clips") is None:
        raise CardError(f"{card_path}: `training_data` lacks the simulator's `seed` or `clips`")
    name = card.get("name")
    if not name:
        raise CardError(f"{card_path}: no `name`")
    flags = training_flags(card, card_path)
    data_dir, run_dir = work / "data", work / "run"
    cmds = []
    if not (data_dir / "dataset.json").exists():
        cmds.append([causeway, "simulate", "--out", str(data_dir), "--clips", str(data["clips"]),
                     "--seed", str(data["seed"]), *generator_flags(data, card_path)])
    cmds += [
        [python, "-m", "causeway_train", "train", "--data", str(data_dir), "--out", str(run_dir), *flags],
        [python, "-m", "causeway_train", "export", "--run", str(run_dir), "--out-dir", out_dir, "--name", name],
    ]
    if fixture:
        cmds.append([python, "models/scripts/make_engine_fixture.py", "--causeway", causeway,
                     "--model", str(Path(out_dir) / f"{name}.onnx")])
    return cmds


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--card", required=True, help="the shipped model's card.json")
    p.add_argument("--work", required=True, help="directory for the simulated data and the run")
    p.add_argument("--causeway", required=True, help="the causeway binary")
    p.add_argument("--python", default=sys.executable, help="the training stack's python")
    p.add_argument("--out-dir", default="models", help="where the export writes the model (default: models/)")
    p.add_argument("--no-fixture", action="store_true",
                   help="do not remake the Rust/PyTorch parity fixture (it belongs to the default reference)")
    a = p.parse_args()
    try:
        card = json.loads(Path(a.card).read_text())
        for c in commands(card, a.card, Path(a.work), a.causeway, a.python, a.out_dir,
                          fixture=not a.no_fixture):
            print(shlex.join(c))
    except (OSError, json.JSONDecodeError) as e:
        sys.exit(f"reference_commands: cannot read the card {a.card}: {e}")
    except CardError as e:
        sys.exit(f"reference_commands: {e}")


if __name__ == "__main__":
    main()
