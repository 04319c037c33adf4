"""Peer: OpenCV's cv2.rgbd.registerDepth on one depth frame (test-time only).

usage: register_depth.py PARAMS.json DEPTH.u16 OUT.u16 [REPEATS]
PARAMS.json: {"depth_w", "depth_h", "color_w", "color_h", "k_depth": [fx, fy, cx, cy],
              "k_color": [fx, fy, cx, cy], "dist_color": [k1, k2, p1, p2, k3], "rt": 16 floats row-major (metres)}
DEPTH.u16 / OUT.u16: raw little-endian uint16, row-major. With REPEATS > 0, prints the median time in ms of that
many calls (one thread) on stdout as `median_ms <wall>` and `cpu_median_ms <thread CPU time>` (the CPU figure is
the fair one on a machine shared with compilers).
"""
import json
import sys
import time

import cv2
import numpy as np


def main():
    params_path, depth_path, out_path = sys.argv[1:4]
    repeats = int(sys.argv[4]) if len(sys.argv) > 4 else 0
    p = json.load(open(params_path))
    depth = np.fromfile(depth_path, dtype="<u2").reshape(p["depth_h"], p["depth_w"])
    def k(v):
        return np.array([[v[0], 0, v[2]], [0, v[1], v[3]], [0, 0, 1]], dtype=np.float64)
    kd, kc = k(p["k_depth"]), k(p["k_color"])
    dist = np.array(p["dist_color"], dtype=np.float64)
    rt = np.array(p["rt"], dtype=np.float64).reshape(4, 4)
    size = (p["color_w"], p["color_h"])
    register = cv2.rgbd.registerDepth if hasattr(cv2, "rgbd") else cv2.registerDepth
    cv2.setNumThreads(1)
    out = register(kd, kc, dist, rt, depth, size, depthDilation=False)
    out.astype("<u2").tofile(out_path)
    if repeats > 0:
        times, cpu = [], []
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.thread_time()
            register(kd, kc, dist, rt, depth, size, depthDilation=False)
            times.append((time.perf_counter() - t0) * 1000.0)
            cpu.append((time.thread_time() - c0) * 1000.0)
        print("median_ms %.3f" % float(np.median(times)))
        print("cpu_median_ms %.3f" % float(np.median(cpu)))


if __name__ == "__main__":
    main()
