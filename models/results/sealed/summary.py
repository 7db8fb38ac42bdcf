"""The sealed final test's headline table from `causeway evaluate --json` (score.sh's output):
mAcc in the four HDD scenarios with their clip-bootstrap intervals, the plain mean of the four
points, coverage, stop_no_object false alarms, go/stop, and the causal contrast (the mean rise
of P(go) when the risk object is removed against when another object is).

    python3 models/results/sealed/summary.py models/results/sealed/sealed-2026-12-21.json \
        [MORE.json ...] [--seeds LABEL=METHOD,METHOD,... ...]

With several tables (one scoring each, the same sealed set and split), each method is taken from
the first table that has it, so a later scoring adds rows without repeating the earlier ones.

`--seeds` adds a mean ± sd row over the named methods (one recipe's training seeds, every seed
that was trained: none may be left out for looking worse); sd is the sample standard deviation
(n - 1) of the seeds' point estimates, so it is the seed-to-seed spread, not a clip interval.
"""

import json
import statistics
import sys

HDD = ["crossing_vehicle", "crossing_pedestrian", "parked_vehicle", "congestion"]
SHORT = {"crossing_vehicle": "CV", "crossing_pedestrian": "CP", "parked_vehicle": "PV", "congestion": "C"}


def pct(cell, key):
    v = cell.get(key)
    if v is None:
        return "—"
    lo, hi = (cell.get("ci95") or {}).get(key) or (None, None)
    return f"{100 * v:.1f}" + (f" [{100 * lo:.1f}–{100 * hi:.1f}]" if lo is not None else "")


def seed_row(label, methods, by_name):
    """One recipe over its seeds: mean ± sd (n - 1) of each seed's point estimates."""
    missing = [m for m in methods if m not in by_name]
    if missing:
        raise SystemExit(f"--seeds {label}: no method {', '.join(missing)} in the table")
    rows = [by_name[m]["scenarios"] for m in methods]

    def agg(values, scale=100.0, fmt="{:.1f}"):
        if any(v is None for v in values):
            return "—"
        mean = statistics.fmean(values) * scale
        sd = statistics.stdev(values) * scale if len(values) > 1 else 0.0
        return f"{fmt.format(mean)} ± {fmt.replace('+', '').format(sd)}"

    macc = [agg([r[s].get("macc") for r in rows]) for s in HDD]
    mean4 = agg([sum(r[s]["macc"] for s in HDD) / 4 for r in rows])
    fa = agg([r.get("stop_no_object", {}).get("false_alarm") for r in rows])
    gs = " / ".join(agg([r[s].get("go_stop_accuracy") for r in rows]) for s in HDD)
    ratio = "; ".join(
        f"{SHORT[s]} {agg([r[s]['d_risk'] for r in rows], 1.0, '{:+.3f}')} vs "
        f"{agg([r[s]['d_nonrisk'] for r in rows], 1.0, '{:+.3f}')}" for s in HDD)
    sup = {(by_name[m].get("supervision") or {}).get("label", "—")
           if isinstance(by_name[m].get("supervision"), dict) else by_name[m].get("supervision") or "—"
           for m in methods}
    print(f"| **{label}** (mean ± sd, {len(methods)} seeds) | {'; '.join(sorted(sup))} | " + " | ".join(macc)
          + f" | {mean4} | {fa} | {gs} | {ratio} |")


def load(path):
    table = json.load(open(path))
    return table[0] if isinstance(table, list) else table


def main(paths, seeds=()):
    tables = [load(p) for p in paths]
    table = dict(tables[0])
    for other in tables[1:]:
        if other["split"] != table["split"] or other["clips"] != table["clips"]:
            raise SystemExit(f"the tables score different sets: {table['dataset']}/{table['split']} and "
                             f"{other['dataset']}/{other['split']} (clips per scenario differ)")
        if other["dataset"] != table["dataset"]:
            # The first scoring ran before v3 sets were named causeway-sim-v3-seedN: the same
            # seed and clips under the older name. Said, not hidden.
            print(f"note: {other['dataset']!r} and {table['dataset']!r} are one set under two names "
                  "(same split and clips per scenario)\n")
    seen, methods = set(), []
    for t in tables:
        for m in t["methods"]:
            if m["method"] not in seen:
                seen.add(m["method"])
                methods.append(m)
    table["methods"] = methods
    clips = ", ".join(f"{SHORT.get(s, s)} {table['clips'][s]}" for s in HDD)
    print(f"data set {table['dataset']!r}, split {table['split']}, clips per scenario: {clips}\n")
    print("| method | supervision | " + " | ".join(f"{SHORT[s]} mAcc" for s in HDD)
          + " | mean of 4 | stop_no_object FA | go/stop " + " / ".join(SHORT[s] for s in HDD)
          + " | ΔP(go) removing the cause vs a bystander |")
    print("|---|---|" + "---:|" * 4 + "---:|---:|---|---|")
    for m in table["methods"]:
        sc = m["scenarios"]
        maccs = [sc[s].get("macc") for s in HDD]
        mean = f"{100 * sum(maccs) / 4:.1f}" if all(v is not None for v in maccs) else "—"
        name = m["method"] + (" (oracle state)" if m.get("oracle_state") and "oracle" not in m["method"] else "")
        sup = m.get("supervision") or "—"
        sup = sup if isinstance(sup, str) else sup.get("label", json.dumps(sup))
        gs = " / ".join("—" if sc[s].get("go_stop_accuracy") is None else f"{100 * sc[s]['go_stop_accuracy']:.1f}"
                        for s in HDD)
        contrast = "; ".join(
            f"{SHORT[s]} {sc[s]['d_risk']:+.3f} vs {sc[s]['d_nonrisk']:+.3f}"
            for s in HDD if sc[s].get("d_risk") is not None) or "—"
        fa = pct(sc.get("stop_no_object", {}), "false_alarm")
        print(f"| {name} | {sup} | " + " | ".join(pct(sc[s], "macc") for s in HDD)
              + f" | {mean} | {fa} | {gs} | {contrast} |")
    by_name = {m["method"]: m for m in table["methods"]}
    by_name.update({m["method"].removesuffix(" conv-mask"): m for m in table["methods"]})
    for label, methods in seeds:
        seed_row(label, methods, by_name)


def parse(argv):
    paths, seeds, rest = [], [], list(argv)
    while rest:
        a = rest.pop(0)
        if a == "--seeds":
            if not rest or "=" not in rest[0]:
                raise SystemExit("--seeds takes LABEL=METHOD,METHOD,...")
            label, _, names = rest.pop(0).partition("=")
            seeds.append((label, [n for n in names.split(",") if n]))
        else:
            paths.append(a)
    if not paths:
        raise SystemExit(__doc__)
    return paths, seeds


if __name__ == "__main__":
    main(*parse(sys.argv[1:]))
