"""Markdown tables from `evaluate --json` outputs, for models/RESULTS-v2.md.

`python -m causeway_train.report ROW=EVAL.json ...` prints one table of risk-object top-1
accuracy per scenario (with the random-selection expectation) and one of go/stop accuracy.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

SCENARIOS = ["crossing_vehicle", "crossing_pedestrian", "parked_vehicle", "congestion", "multi_cause"]


def _pct(v) -> str:
    return "–" if v is None else f"{100 * v:.1f}"


def tables(rows: list[tuple[str, dict]]) -> str:
    present = [s for s in SCENARIOS if any(s in r["risk"] for _, r in rows)]
    head = "| model | " + " | ".join(present) + " | all |"
    sep = "|" + " --- |" * (len(present) + 2)
    out = ["Risk-object top-1 accuracy by intervention, % (windows in brackets):", "", head, sep]
    for label, r in rows:
        cells = [f"{_pct(r['risk'].get(s, {}).get('top1'))}" for s in present + ["all"]]
        out.append(f"| {label} | " + " | ".join(cells) + " |")
    first = rows[0][1]["risk"]
    out.append("| random selection | " + " | ".join(
        f"{_pct(first.get(s, {}).get('random_top1'))} ({first.get(s, {}).get('windows', 0)})"
        for s in present + ["all"]) + " |")
    heur = next((r["risk_largest_box"] for _, r in rows if "risk_largest_box" in r), None)
    if heur:
        out.append("| largest box in the last frame (no model) | " + " | ".join(
            _pct(heur.get(s, {}).get("top1")) for s in present + ["all"]) + " |")
    gs = sorted({k for _, r in rows for k in r["go_stop"] if k != "all"})
    out += ["", "Go/stop accuracy, %:", "", "| model | " + " | ".join(gs) + " | all |",
            "|" + " --- |" * (len(gs) + 2)]
    for label, r in rows:
        out.append(f"| {label} | " + " | ".join(_pct(r["go_stop"].get(s, {}).get("accuracy")) for s in gs + ["all"])
                   + " |")
    return "\n".join(out) + "\n"


def main(argv: list[str]) -> int:
    rows = []
    for arg in argv:
        label, _, path = arg.partition("=")
        if not path:
            print(f"error: expected LABEL=EVAL.json, got {arg!r}", file=sys.stderr)
            return 2
        rows.append((label, json.loads(Path(path).read_text())))
    if not rows:
        print(__doc__, file=sys.stderr)
        return 2
    print(tables(rows), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
