"""Reference tracking metrics from two independent implementations, for parity tests.

Why it is shaped so: core/src/tracking_metrics.rs claims to compute HOTA, CLEAR MOT and IDF1
exactly as TrackEval does; server/tests/tracking_metrics_parity.rs checks that claim by writing
the same tracks as MOTChallenge text files and comparing with what this script prints. The
script does nothing clever of its own: it lays the files out the way TrackEval's
MotChallenge2DBox dataset expects (MOT17 benchmark, preprocessing on, so a ground-truth row of
class 8, "distractor", is ignored together with the prediction matched to it), runs TrackEval's
HOTA, CLEAR and Identity metrics, and py-motmetrics' CLEAR and ID metrics as a second opinion.

Usage: tracking_metrics_reference.py GT_FILE PRED_FILE [GT_FILE PRED_FILE ...]
Each pair is one sequence. GT rows: frame,id,x,y,w,h,1,class,visibility (class 1 counts, 8 is
ignored); prediction rows: frame,id,x,y,w,h,conf,-1,-1,-1; frames 1-based. Prints one JSON
object: per sequence and combined over all (TrackEval's COMBINED_SEQ, motmetrics' OVERALL).
motmetrics has no notion of ignored boxes, so its entry is null for a sequence with class-8 rows
(and then for the combination).
"""

import contextlib
import json
import os
import shutil
import sys
import tempfile
from importlib.metadata import version

import numpy as np

# motmetrics 1.4.0 calls np.asfarray, removed in numpy 2.
if not hasattr(np, "asfarray"):
    np.asfarray = lambda a, dtype=float: np.asarray(a, dtype=dtype)

import motmetrics as mm  # noqa: E402
import pandas as pd  # noqa: E402
import trackeval  # noqa: E402

DISTRACTOR_CLASS = 8
MM_COLUMNS = ["X", "Y", "Width", "Height", "Confidence", "ClassId", "Visibility"]


def read_rows(path):
    rows = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line:
                rows.append([float(v) for v in line.split(",")])
    return rows


def trackeval_results(pairs, work):
    """TrackEval on every pair as one MOT17 sequence each; returns (per sequence, combined)."""
    gt_root = os.path.join(work, "gt")
    tracker_root = os.path.join(work, "trackers")
    seq_info = {}
    for k, (gt, pred) in enumerate(pairs):
        seq = "seq%04d" % k
        frames = [int(r[0]) for r in read_rows(gt) + read_rows(pred)]
        # TrackEval refuses rows beyond seqLength; 1 keeps an empty sequence legal.
        seq_info[seq] = max(frames, default=1)
        os.makedirs(os.path.join(gt_root, seq, "gt"))
        shutil.copyfile(gt, os.path.join(gt_root, seq, "gt", "gt.txt"))
        os.makedirs(os.path.join(tracker_root, "ours", "data"), exist_ok=True)
        shutil.copyfile(pred, os.path.join(tracker_root, "ours", "data", seq + ".txt"))

    eval_config = trackeval.Evaluator.get_default_eval_config()
    eval_config.update(
        {
            "USE_PARALLEL": False,
            "BREAK_ON_ERROR": True,
            "LOG_ON_ERROR": None,
            "PRINT_RESULTS": False,
            "PRINT_CONFIG": False,
            "TIME_PROGRESS": False,
            "OUTPUT_SUMMARY": False,
            "OUTPUT_DETAILED": False,
            "PLOT_CURVES": False,
        }
    )
    dataset_config = trackeval.datasets.MotChallenge2DBox.get_default_dataset_config()
    dataset_config.update(
        {
            "GT_FOLDER": gt_root,
            "TRACKERS_FOLDER": tracker_root,
            "OUTPUT_FOLDER": os.path.join(work, "out"),
            "TRACKERS_TO_EVAL": ["ours"],
            "CLASSES_TO_EVAL": ["pedestrian"],
            "BENCHMARK": "MOT17",
            "SPLIT_TO_EVAL": "train",
            "SKIP_SPLIT_FOL": True,
            "SEQ_INFO": seq_info,
            "DO_PREPROC": True,
            "PRINT_CONFIG": False,
        }
    )
    metric_config = {"THRESHOLD": 0.5, "PRINT_CONFIG": False}
    # TrackEval prints progress on stdout, which is ours for the JSON.
    with contextlib.redirect_stdout(sys.stderr):
        evaluator = trackeval.Evaluator(eval_config)
        res, msg = evaluator.evaluate(
            [trackeval.datasets.MotChallenge2DBox(dataset_config)],
            [
                trackeval.metrics.HOTA(),
                trackeval.metrics.CLEAR(metric_config),
                trackeval.metrics.Identity(metric_config),
            ],
        )
    ours = res["MotChallenge2DBox"]["ours"]
    if ours is None:
        raise SystemExit("TrackEval failed: %s" % msg["MotChallenge2DBox"]["ours"])

    def pick(r):
        h, c, i = r["pedestrian"]["HOTA"], r["pedestrian"]["CLEAR"], r["pedestrian"]["Identity"]
        out = {k: float(np.mean(h[k])) for k in ["HOTA", "DetA", "AssA", "LocA", "DetRe", "DetPr", "AssRe", "AssPr"]}
        out.update({k + "_per_alpha": [float(x) for x in h[k]] for k in ["HOTA_TP", "HOTA_FN", "HOTA_FP"]})
        out.update({k: float(c[k]) for k in ["MOTA", "MODA", "MOTP"]})
        out.update({k: int(c[k]) for k in ["CLR_TP", "CLR_FN", "CLR_FP", "IDSW", "MT", "PT", "ML", "Frag"]})
        out.update({k: float(i[k]) for k in ["IDF1", "IDP", "IDR"]})
        out.update({k: int(i[k]) for k in ["IDTP", "IDFN", "IDFP"]})
        return out

    per_seq = [pick(ours["seq%04d" % k]) for k in range(len(pairs))]
    return per_seq, pick(ours["COMBINED_SEQ"])


def load_mot(path, min_confidence):
    """mm.io.loadtxt(fmt='mot15-2D'), also for an empty file (pandas refuses to read one)."""
    if os.path.getsize(path) == 0:
        index = pd.MultiIndex.from_arrays([[], []], names=["FrameId", "Id"])
        return pd.DataFrame({c: pd.Series(dtype=float) for c in MM_COLUMNS}, index=index)
    return mm.io.loadtxt(path, fmt="mot15-2D", min_confidence=min_confidence)


def motmetrics_results(pairs):
    """py-motmetrics on the same pairs; None where a sequence has ignored (class-8) rows."""
    mm.lap.default_solver = "scipy"
    names = ["num_detections", "num_misses", "num_false_positives", "num_switches", "mota", "motp",
             "idf1", "idp", "idr", "idtp", "idfn", "idfp", "mostly_tracked", "partially_tracked",
             "mostly_lost", "num_fragmentations", "num_objects"]
    accs, seq_names, skipped = [], [], set()
    for k, (gt_path, pred_path) in enumerate(pairs):
        if any(int(r[7]) == DISTRACTOR_CLASS for r in read_rows(gt_path)):
            skipped.add(k)
            continue
        gt = load_mot(gt_path, min_confidence=1)
        pred = load_mot(pred_path, min_confidence=-1)
        accs.append(mm.utils.compare_to_groundtruth(gt, pred, "iou", distth=0.5))
        seq_names.append("seq%04d" % k)
    if not accs:
        return [None] * len(pairs), None
    mh = mm.metrics.create()
    summary = mh.compute_many(accs, metrics=names, names=seq_names, generate_overall=True)

    def pick(row):
        return {n: (float(row[n]) if n in ("mota", "motp", "idf1", "idp", "idr") else int(row[n])) for n in names}

    per_seq, it = [], iter(seq_names)
    for k in range(len(pairs)):
        per_seq.append(None if k in skipped else pick(summary.loc[next(it)]))
    combined = None if skipped else pick(summary.loc["OVERALL"])
    return per_seq, combined


def finite(v):
    """NaN (a reference's "nothing to count") as null: JSON has no NaN."""
    if isinstance(v, float) and not np.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: finite(x) for k, x in v.items()}
    if isinstance(v, list):
        return [finite(x) for x in v]
    return v


def main(argv):
    if len(argv) < 2 or len(argv) % 2:
        raise SystemExit(__doc__)
    pairs = list(zip(argv[0::2], argv[1::2]))
    work = tempfile.mkdtemp(prefix="tracking-reference-")
    try:
        te_seq, te_all = trackeval_results(pairs, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    mm_seq, mm_all = motmetrics_results(pairs)
    out = {
        "versions": {p: version(p) for p in ["trackeval", "motmetrics", "numpy", "scipy", "pandas"]},
        "sequences": [
            {"gt": gt, "pred": pred, "trackeval": te, "motmetrics": m}
            for (gt, pred), te, m in zip(pairs, te_seq, mm_seq)
        ],
        "combined": {"trackeval": te_all, "motmetrics": mm_all},
    }
    json.dump(finite(out), sys.stdout, indent=1, allow_nan=False)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main(sys.argv[1:])
