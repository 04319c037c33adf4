"""Bench peer: py-motmetrics scoring a MOT results file, end to end (load both files, match, compute).

usage: mot_timing.py DIR FRAMES PEOPLE RUNS  -> writes DIR/gt.txt, DIR/res.txt; prints `peer_median_ms <ms>`
and the peer's MOTA / IDF1 so the two sides can be checked to agree.
"""
import sys
import time

import numpy as np

if not hasattr(np, "asfarray"):
    np.asfarray = lambda a: np.asarray(a, dtype=float)  # motmetrics 1.4 on NumPy 2

import motmetrics as mm


def generate(d, frames, people):
    rng = np.random.default_rng(7)
    with open(f"{d}/gt.txt", "w") as g, open(f"{d}/res.txt", "w") as r:
        for f in range(1, frames + 1):
            for p in range(people):
                x = (p % 5) * 120.0 + (f % 50)
                y = (p // 5) * 110.0
                g.write(f"{f},{p + 1},{x},{y},40,100,1,1,1\n")
                if rng.random() < 0.9:
                    hid = 1000 + p if rng.random() < 0.01 else p + 1
                    r.write(f"{f},{hid},{x + rng.uniform(-4, 4):.3f},{y + rng.uniform(-4, 4):.3f},40,100,{rng.random():.4f},-1,-1,-1\n")
            if rng.random() < 0.5:
                r.write(f"{f},5000,{rng.uniform(0, 600):.3f},{rng.uniform(0, 400):.3f},40,100,{rng.random() * 0.5:.4f},-1,-1,-1\n")


def score(d):
    gt = mm.io.loadtxt(f"{d}/gt.txt", fmt="mot15-2D", min_confidence=1)
    ts = mm.io.loadtxt(f"{d}/res.txt", fmt="mot15-2D")
    acc = mm.utils.compare_to_groundtruth(gt, ts, "iou", distth=0.5)
    return mm.metrics.create().compute(acc, metrics=["mota", "idf1", "num_switches"], name="s")


def main():
    d, frames, people, runs = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
    generate(d, frames, people)
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        s = score(d)
        times.append((time.perf_counter() - t) * 1000)
    print(f"peer_median_ms {np.median(times):.1f}")
    print(f"peer MOTA {s.loc['s', 'mota']:.6f} IDF1 {s.loc['s', 'idf1']:.6f} IDsw {int(s.loc['s', 'num_switches'])}")


if __name__ == "__main__":
    main()
