"""Re-makes `models/tests/fixtures/parity/engine_clip-00544.json`: the Rust engine's scores on
the real frames of the fixture's clip-00544, for the real-frame parity test
(`test_metrics_parity.py::test_python_preprocessing_gives_the_rust_engines_scores_on_real_frames`).
Run it whenever the shipped reference model changes:

    models/.venv/bin/python models/scripts/make_engine_fixture.py \
        --causeway target/release/causeway --model models/causeway-synth-v2.onnx

It copies the fixture to a temporary directory with clip-00544 alone in its test split, imports
it into a fresh SQLite file, runs `causeway infer` (conv-mask), and writes every window's
single-object removal scores, read back from the `results` table.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
import sqlite3
import subprocess
import tempfile
from pathlib import Path

FIXTURE = Path(__file__).resolve().parents[1] / "tests" / "fixtures" / "parity"
CLIP = "clip-00544"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--causeway", required=True, help="the causeway binary")
    p.add_argument("--model", required=True, help="the monolithic .onnx (its card beside it)")
    p.add_argument("--out", default=str(FIXTURE / f"engine_{CLIP}.json"))
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "data"
        shutil.copytree(FIXTURE / "clips" / CLIP, data / "clips" / CLIP)  # a data set of this clip alone
        manifest = json.loads((FIXTURE / "dataset.json").read_text())
        manifest["splits"] = {"train": [], "val": [], "test": [CLIP]}
        (data / "dataset.json").write_text(json.dumps(manifest))
        db = Path(tmp) / "fixture.db"
        subprocess.run([a.causeway, "import", str(data), "--db", str(db)], check=True)
        subprocess.run([a.causeway, "infer", "--db", str(db), "--model", a.model, "--split", "test"], check=True)
        con = sqlite3.connect(db)
        rows = con.execute(
            "SELECT r.window_end, r.window_len, r.removed, r.p_go, r.engine_version FROM results r "
            "JOIN clips c ON c.id = r.clip WHERE c.clip_id = ? AND r.operator = 'conv-mask' "
            "ORDER BY r.window_end, r.removed", (CLIP,)).fetchall()
    if not rows:
        raise SystemExit(f"causeway infer stored no results for {CLIP}")
    windows: dict[int, dict] = {}
    for end, length, removed, p_go, _ in rows:
        w = windows.setdefault(end, {"clip": CLIP, "end_frame": end, "window_len": length, "scores": {}})
        if removed == "":
            w["factual_p_go"] = p_go
        elif "," not in removed:  # single-object removals only; groups are not compared
            w["scores"][removed] = p_go
    out = {
        "model_sha256": hashlib.sha256(Path(a.model).read_bytes()).hexdigest(),
        "operator": "conv-mask",
        "engine_version": rows[0][4],
        "made_by": "models/scripts/make_engine_fixture.py (causeway infer on clip-00544 of this fixture)",
        "windows": [windows[k] for k in sorted(windows)],
    }
    Path(a.out).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {a.out}: {len(out['windows'])} windows")


if __name__ == "__main__":
    main()
