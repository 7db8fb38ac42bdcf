"""The sealed final test's headline table from `causeway evaluate --json` (score.sh's output):
mAcc in the four HDD scenarios with their clip-bootstrap intervals, the plain mean of the four
points, coverage, stop_no_object false alarms, go/stop, and the causal contrast (the mean rise
of P(go) when the risk object is removed against when another object is).

    python3 models/results/sealed/summary.py models/results/sealed/sealed-2026-12-21.json
"""

import json
import sys

HDD = ["crossing_vehicle", "crossing_pedestrian", "parked_vehicle", "congestion"]
SHORT = {"crossing_vehicle": "CV", "crossing_pedestrian": "CP", "parked_vehicle": "PV", "congestion": "C"}


def pct(cell, key):
    v = cell.get(key)
    if v is None:
        return "—"
    lo, hi = (cell.get("ci95") or {}).get(key) or (None, None)
    return f"{100 * v:.1f}" + (f" [{100 * lo:.1f}–{100 * hi:.1f}]" if lo is not None else "")


def main(path):
    table = json.load(open(path))
    table = table[0] if isinstance(table, list) else table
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


if __name__ == "__main__":
    main(sys.argv[1])
