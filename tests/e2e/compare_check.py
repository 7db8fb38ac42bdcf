#!/usr/bin/env python3
"""Recomputes the two-model paired table (issue 26 item 2) from the API's own per-clip numbers
and checks both the API's table and the one the overview drew against it.

Usage: compare_check.py COMPARISON.json TABLE.json

COMPARISON.json is `GET /api/compare` as the server sent it; TABLE.json is the overview's table
as the browser showed it: a list of {"scenario", "n", "both_right", "fixed", "broken",
"both_wrong", "p"} (scenario "all" for the total row). Stdlib only. The classes are recomputed
from each clip's two verdicts (never read from the API's `class`), and McNemar's p from the
rule in docs/metrics.md: exact two-sided binomial below 25 discordant clips, else chi-square
with one degree of freedom and continuity correction. Exits 1 naming every mismatch.
"""

import json
import math
import sys


def mcnemar_p(b, c):
    n = b + c
    if n == 0:
        return 1.0
    if n < 25:
        tail = sum(math.comb(n, i) for i in range(min(b, c) + 1)) / 2**n
        return min(1.0, 2.0 * tail)
    statistic = max(abs(b - c) - 1, 0) ** 2 / n
    return math.erfc(math.sqrt(statistic / 2.0))


def recount(clips):
    rows = {}
    for clip in clips:
        a, b = clip["verdict_a"], clip["verdict_b"]
        if a is None or b is None:
            continue
        for key in (clip["scenario"], "all"):
            row = rows.setdefault(
                key, {"n": 0, "both_right": 0, "fixed": 0, "broken": 0, "both_wrong": 0}
            )
            row["n"] += 1
            right_a, right_b = a == "correct", b == "correct"
            if right_a and right_b:
                row["both_right"] += 1
            elif right_b:
                row["fixed"] += 1
            elif right_a:
                row["broken"] += 1
            else:
                row["both_wrong"] += 1
    for row in rows.values():
        row["p"] = mcnemar_p(row["broken"], row["fixed"])
    return rows


def main():
    comparison = json.load(open(sys.argv[1]))
    shown = json.load(open(sys.argv[2]))
    expected = recount(comparison["clips"])
    problems = []
    counts = ("n", "both_right", "fixed", "broken", "both_wrong")

    api_rows = {r["scenario"] or "all": r for r in comparison["scenarios"] + [comparison["all"]]}
    for key, want in expected.items():
        got = api_rows.get(key)
        if got is None:
            problems.append(f"API: no row for {key}")
            continue
        for col in counts:
            if got[col] != want[col]:
                problems.append(f"API {key}.{col}: {got[col]} != recomputed {want[col]}")
        if abs(got["mcnemar"]["p"] - want["p"]) > 1e-9:
            problems.append(f"API {key}.p: {got['mcnemar']['p']} != recomputed {want['p']}")
        if (got["mcnemar"]["b"], got["mcnemar"]["c"]) != (want["broken"], want["fixed"]):
            problems.append(f"API {key}: McNemar b, c are not broken, fixed")

    shown_keys = {r["scenario"] for r in shown}
    # The overview leaves out scenarios with no clip judged by both models, and nothing else.
    if shown_keys != set(expected):
        problems.append(f"the table shows {sorted(shown_keys)}, recomputed {sorted(expected)}")
    for row in shown:
        want = expected.get(row["scenario"])
        if want is None:
            continue
        for col in counts:
            if row[col] != want[col]:
                problems.append(f"table {row['scenario']}.{col}: {row[col]} != recomputed {want[col]}")
        if abs(row["p"] - want["p"]) > 1e-9:
            problems.append(f"table {row['scenario']}.p: {row['p']} != recomputed {want['p']}")

    if problems:
        print("\n".join(problems))
        sys.exit(1)
    total = expected.get("all", {"n": 0})
    print(
        f"ok: {len(shown)} rows, {total['n']} paired clips, "
        f"{total.get('fixed', 0)} fixed, {total.get('broken', 0)} broken, p {total.get('p', 1.0):.6f}"
    )


if __name__ == "__main__":
    main()
