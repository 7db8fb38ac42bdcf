"""Box-only model top-1 in crossing_vehicle samples, split by the cause standing with its twin
boxed / its twin not boxed (hidden behind it) / the cause moving. Same sample rule as
docs/metrics.md; top-1 = argmax P(go | k removed) over boxed tracks, ties to the lower id.

Usage: twin_acc.py DB DATA SPLIT... [--twin-radius-m R]. A twin is a standing vehicle within R m
of the cause (default 4, round 1's side-by-side corner cars; round 2 staggers them ~3 m across
and ~3.5 m along, so its notes use 7)."""
import json, sys, math, sqlite3, collections
args = sys.argv[1:]
radius = 4.0
if "--twin-radius-m" in args:
    i = args.index("--twin-radius-m")
    radius = float(args[i + 1])
    del args[i:i + 2]
db, data = args[0], args[1]
con = sqlite3.connect(db)
ds = json.load(open(f"{data}/dataset.json"))
for split in args[2:]:
    for sha, name in con.execute("select sha256, name from models").fetchall():
        cnt = collections.defaultdict(lambda: [0, 0])
        for cid in ds["splits"][split]:
            c = json.load(open(f"{data}/clips/{cid}/clip.json"))
            if c["scenario"] != "crossing_vehicle": continue
            risk = set(c["risk_objects"]); lw = c["labelled_window"]
            boxedf = collections.defaultdict(set)
            for t in c["tracks"]:
                for b in t["boxes"]: boxedf[b["frame"]].add(t["id"])
            (dbid,) = con.execute("select id from clips where clip_id=?", (cid,)).fetchone()
            res = collections.defaultdict(dict)
            for e, rem, p in con.execute("select window_end, removed, p_go from results where clip=? and model_sha256=?", (dbid, sha)):
                res[e][rem] = p
            if not res: continue
            for f in c["frames"]:
                e = f["index"]
                if e < 2 or not (lw["start"] <= e <= lw["end"]) or f["behaviour"] != "stop" or not (risk & boxedf[e]): continue
                cz = [o for o in f["bev"] if o["id"] in risk and o["id"] in boxedf[e]][0]
                if cz["speed_mps"] >= 0.5: k = "cause moving"
                else:
                    tw = [o for o in f["bev"] if o["id"] not in risk and o["category"] == "vehicle" and o["speed_mps"] < 0.5
                          and math.hypot(o["x_m"] - cz["x_m"], o["y_m"] - cz["y_m"]) < radius]
                    k = "standing, no twin" if not tw else ("standing, twin boxed" if any(o["id"] in boxedf[e] for o in tw) else "standing, twin hidden")
                pred = -max((res[e].get(str(t), float("-inf")), -t) for t in boxedf[e])[1]
                cnt[k][0] += pred in risk; cnt[k][1] += 1
        if cnt:
            print(split, name, "  ".join(f"{k}: {100*a/n:.1f} (n={n})" for k, (a, n) in sorted(cnt.items())))
