"""Where an intervention model fails, read from a causeway SQLite store after `causeway infer`.

Usage: models/.venv/bin/python models/scripts/failure_analysis.py --db fresh.db [--split test]
           [--model NAME ...] [--operator conv-mask] [--what-if http://127.0.0.1:8080]

Prints, per model (default: every intervention model with stored results):

1. For each object scenario and each height of the cause, in pixels of the 180-row source
   frame (so that models of different input sizes are bucketed alike; /1.875 is the height at a
   160x96 input): how many stop windows, the model's top-1, the median factual P(go), the median
   ΔP(go) when the cause is removed, the median of the largest ΔP(go) a bystander's removal
   gives, and how far the cause's box centre moves sideways over the window (source px). A
   miss with a small cause ΔP says the model does not see the cause; a miss with a large
   bystander ΔP says it blames the wrong thing. The last column, the median P(go) with every
   object of the window removed at once, says what a miss stops for: if it stays at or below
   0.5 the model stops for something that is not an object (the road, the ego's own slowing).
   The store holds such passes only once someone asked for them; `--what-if URL` asks a
   `causeway serve` running on the same --db (its what-if route, which stores each pass).
2. False alarms in clips with no risk object, split by what stopped the ego (`clips.cause`:
   traffic_light, stop_sign, none), by the one flag rule of `docs/metrics.md` ("One scoring rule
   for every method"; `core/src/metrics.rs`): a window is flagged when its factual P(go) <= 0.5
   and its *top* removal (ties to the lower track id) gives P(go) > 0.5 — at most one track per
   window — and the category of the flagged track.

Why a script and not `causeway evaluate`: these are questions about one benchmark's failure
modes (which heights, which lights), for the model notes; the product's metrics stay in
`core/src/metrics.rs`. It reads the store with the standard library's sqlite3 and nothing else.
"""

from __future__ import annotations

import argparse
import http.cookiejar
import json
import sqlite3
import statistics
import urllib.request
from collections import Counter, defaultdict

THRESHOLD = 0.5  # the engine's FlagRule::Intervention threshold (server/src/engine/engine.rs)
BUCKETS = ((0, 15, "<15"), (15, 30, "15-30"), (30, 60, "30-60"), (60, 1e9, ">=60"))


def bucket(height: float) -> str:
    return next(name for lo, hi, name in BUCKETS if lo <= height < hi)


def window_scores(db: sqlite3.Connection, sha: str, operator: str, clip: int
                  ) -> dict[tuple[int, int], dict[str, float]]:
    """{(window_end, window_len): {removed key: P(go)}} for one clip; '' is the factual pass."""
    out: dict[tuple[int, int], dict[str, float]] = defaultdict(dict)
    for end, length, removed, p in db.execute(
        "SELECT window_end, window_len, removed, p_go FROM results "
        "WHERE clip = ? AND model_sha256 = ? AND operator = ?",
        (clip, sha, operator),
    ):
        out[(end, length)][removed] = p
    return out


def flagged_track(factual: float, removals: dict[int, float]) -> int | None:
    """The one track the model flags in a window, or None: the top removal (ties to the lower
    id, NaN ignored; `causeway_train.evaluate.flagged_object`, `metrics.rs::top_scored`) when
    the factual pass says stop and that removal says go. Inline rather than imported so that
    this script keeps reading the store with the standard library only."""
    if factual > THRESHOLD:
        return None
    best = None
    for track in sorted(removals):
        p = removals[track]
        if p != p:  # NaN
            continue
        if best is None or p > removals[best]:
            best = track
    return best if best is not None and removals[best] > THRESHOLD else None


def singles(scores: dict[str, float]) -> dict[int, float]:
    """The single-track removals of one window: {track: P(go | track removed)}."""
    return {int(k): v for k, v in scores.items() if k and "," not in k}


def median(xs: list[float]) -> str:
    return f"{statistics.median(xs):+.3f}" if xs else "—"


def removal_set(key: str) -> frozenset[int]:
    return frozenset(int(t) for t in key.split(",") if t)


class WhatIf:
    """Asks a running `causeway serve` for P(go) under one removal set (POST
    /api/clips/{id}/interventions, a reviewer's what-if); the server computes it once and stores it."""

    def __init__(self, url: str):
        self.url = url.rstrip("/")
        self.opener = urllib.request.build_opener(
            urllib.request.HTTPCookieProcessor(http.cookiejar.CookieJar()))
        with self.opener.open(f"{self.url}/api/session") as response:
            self.csrf = json.load(response)["csrf_token"]

    def p_go(self, clip: int, sha: str, operator: str, window_end: int, removed: frozenset[int]) -> float:
        body = json.dumps({"model": sha, "operator": operator, "window_end": window_end,
                           "removed": sorted(removed)}).encode()
        request = urllib.request.Request(
            f"{self.url}/api/clips/{clip}/interventions", data=body, method="POST",
            headers={"content-type": "application/json", "x-csrf-token": self.csrf})
        with self.opener.open(request) as response:
            return float(json.load(response)["p_go"])


def analyse(db: sqlite3.Connection, name: str, sha: str, operator: str, split: str,
            what_if: WhatIf | None) -> None:
    clips = db.execute(
        "SELECT id, scenario, cause, labelled_start, labelled_end FROM clips WHERE split = ?", (split,)
    ).fetchall()
    risk: dict[int, set[int]] = defaultdict(set)
    for clip, track in db.execute("SELECT clip, track_id FROM risk_objects"):
        risk[clip].add(track)
    category = {(c, t): k for c, t, k in db.execute("SELECT clip, track_id, category FROM tracks")}

    rows: dict[tuple[str, str], dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    fa_windows: Counter[str] = Counter()
    fa_flagged: Counter[str] = Counter()
    fa_categories: Counter[str] = Counter()
    for clip, scenario, stopped_by, start, end in clips:
        behaviour = dict(db.execute("SELECT frame_index, behaviour FROM frames WHERE clip = ?", (clip,)))
        centres = defaultdict(dict)  # track -> frame -> box centre x, source px
        heights = defaultdict(dict)  # frame -> track -> box height, source px
        for track, frame, x1, y1, x2, y2 in db.execute(
            "SELECT track_id, frame_index, x1, y1, x2, y2 FROM boxes WHERE clip = ?", (clip,)
        ):
            centres[track][frame] = (x1 + x2) / 2
            heights[frame][track] = y2 - y1
        for (window_end, window_len), scores in window_scores(db, sha, operator, clip).items():
            removals = singles(scores)
            factual = scores.get("")
            if factual is None or not removals:
                continue
            if not risk[clip]:
                fa_windows[stopped_by] += 1
                flagged = flagged_track(factual, removals)
                if flagged is not None:
                    fa_flagged[stopped_by] += 1
                    fa_categories[category[(clip, flagged)]] += 1
                continue
            if start is None or not start <= window_end <= end or behaviour.get(window_end) != "stop":
                continue
            causes = [t for t in risk[clip] if t in removals]
            if not causes:
                continue
            tallest = max(causes, key=lambda t: heights[window_end].get(t, 0.0))
            row = rows[(scenario, bucket(heights[window_end].get(tallest, 0.0)))]
            first = window_end - window_len + 1
            track = centres[tallest]
            if first in track and window_end in track:
                row["motion"].append(abs(track[window_end] - track[first]))
            pick = max(removals, key=removals.get)
            row["hit"].append(float(pick in risk[clip]))
            row["factual"].append(factual)
            row["d_cause"].append(max(removals[t] for t in causes) - factual)
            every_track = frozenset(removals)
            stored = [p for k, p in scores.items() if k and removal_set(k) == every_track]
            if stored:
                row["all_removed"].append(stored[0])
            elif what_if is not None:
                row["all_removed"].append(what_if.p_go(clip, sha, operator, window_end, every_track))
            others = [p for t, p in removals.items() if t not in risk[clip]]
            if others:
                row["d_bystander"].append(max(others) - factual)

    print(f"\n## {name} ({operator}, {split} split)\n")
    print("| scenario | cause height (source px) | stop windows | top-1 | median P(go) | "
          "median ΔP cause | median max ΔP bystander | median cause Δx over the window (source px) | "
          "median P(go), every object removed |")
    print("|---|---|---|---|---|---|---|---|---|")
    order = {b[2]: i for i, b in enumerate(BUCKETS)}
    for (scenario, b) in sorted(rows, key=lambda k: (k[0], order[k[1]])):
        r = rows[(scenario, b)]
        n = len(r["hit"])
        motion = f"{statistics.median(r['motion']):.1f}" if r["motion"] else "—"
        all_removed = (f"{statistics.median(r['all_removed']):.3f} ({len(r['all_removed'])})"
                       if r["all_removed"] else "—")
        print(f"| {scenario} | {b} | {n} | {100 * sum(r['hit']) / n:.1f} % | "
              f"{statistics.median(r['factual']):.3f} | {median(r['d_cause'])} | {median(r['d_bystander'])} | "
              f"{motion} | {all_removed} |")
    print("\n| no-risk clips by cause | windows | flagged | FA |")
    print("|---|---|---|---|")
    for stopped_by in sorted(fa_windows):
        w, f = fa_windows[stopped_by], fa_flagged[stopped_by]
        print(f"| {stopped_by} | {w} | {f} | {100 * f / w:.1f} % |")
    print(f"\nflagged tracks by category: {dict(fa_categories)}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--db", required=True)
    p.add_argument("--split", default="test", choices=["train", "val", "test"])
    p.add_argument("--model", action="append", help="model name (repeatable); default every one with results")
    p.add_argument("--operator", default="conv-mask", choices=["conv-mask", "rgb-mask", "feature"])
    p.add_argument("--what-if", metavar="URL",
                   help="a `causeway serve` on the same --db, asked for the every-object-removed passes the store lacks")
    args = p.parse_args()
    db = sqlite3.connect(f"file:{args.db}?mode=ro", uri=True)
    models = db.execute(
        "SELECT m.name, m.sha256 FROM models m WHERE EXISTS "
        "(SELECT 1 FROM results r WHERE r.model_sha256 = m.sha256 AND r.operator = ? AND r.removed <> '') "
        "ORDER BY m.name", (args.operator,)
    ).fetchall()
    if args.model:
        known = {n for n, _ in models}
        missing = [m for m in args.model if m not in known]
        if missing:
            raise SystemExit(f"failure_analysis: no {args.operator} removal results for {missing} in {args.db}; "
                             f"models with results: {sorted(known)}")
        models = [(n, s) for n, s in models if n in args.model]
    what_if = WhatIf(args.what_if) if args.what_if else None
    for name, sha in models:
        analyse(db, name, sha, args.operator, args.split, what_if)


if __name__ == "__main__":
    main()
