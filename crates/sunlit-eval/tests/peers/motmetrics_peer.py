"""Test-time peer: CLEAR-MOT / IDF1 of py-motmetrics on sequences given as JSON on stdin.

Input: {"iou": 0.5, "sequences": [{"gt": [[frame, id, x, y, w, h], ...], "hyp": [...]}, ...]}
Output: one JSON object of metrics per sequence (a JSON list).
"""
import json
import sys

import motmetrics as mm
import numpy as np

if not hasattr(np, "asfarray"):
    # motmetrics 1.4's iou_matrix still calls np.asfarray, removed in NumPy 2.0
    np.asfarray = lambda a: np.asarray(a, dtype=float)

METRICS = ["mota", "motp", "idf1", "idp", "idr", "num_switches", "num_fragmentations", "mostly_tracked",
           "partially_tracked", "mostly_lost", "num_objects", "num_matches", "num_false_positives", "num_misses",
           "num_unique_objects", "precision", "recall", "num_detections", "num_predictions", "num_frames",
           "idtp", "idfp", "idfn"]


def run(seq, iou):
    frames = {}
    for f, i, x, y, w, h in seq["gt"]:
        frames.setdefault(int(f), ([], []))[0].append((int(i), [x, y, w, h]))
    for f, i, x, y, w, h in seq["hyp"]:
        frames.setdefault(int(f), ([], []))[1].append((int(i), [x, y, w, h]))
    acc = mm.MOTAccumulator(auto_id=False)
    for f in sorted(frames):
        objs, hyps = frames[f]
        d = mm.distances.iou_matrix([b for _, b in objs], [b for _, b in hyps], max_iou=1.0 - iou)
        acc.update([i for i, _ in objs], [i for i, _ in hyps], d, frameid=f)
    summary = mm.metrics.create().compute(acc, metrics=METRICS, name="seq")
    row = summary.loc["seq"]
    return {k: (None if (isinstance(row[k], float) and np.isnan(row[k])) else float(row[k])) for k in METRICS}


def main():
    req = json.load(sys.stdin)
    json.dump([run(s, req["iou"]) for s in req["sequences"]], sys.stdout)


if __name__ == "__main__":
    main()
