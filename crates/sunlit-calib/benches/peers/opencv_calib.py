"""OpenCV timings for benches/compare.sh: findChessboardCorners + cornerSubPix(11x11) per image and calibrateCamera.

Usage: opencv_calib.py SAMPLES_DIR SYNTH_DIR ; prints median milliseconds per task (one thread and default).
"""
import glob
import statistics
import sys
import time

import cv2
import numpy as np

samples_dir, synth_dir = sys.argv[1], sys.argv[2]
crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.001)


def detect(img, size):
    ok, c = cv2.findChessboardCorners(img, size)
    assert ok
    return cv2.cornerSubPix(img, c, (11, 11), (-1, -1), crit)


def median_ms(fn, n):
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        ts.append((time.perf_counter() - t) * 1000)
    return statistics.median(ts)


left = [cv2.imread(f"{samples_dir}/left{i:02d}.jpg", 0) for i in (1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14)]
synth = [cv2.imread(p, 0) for p in sorted(glob.glob(f"{synth_dir}/synthetic_*.png"))]
for threads in (1, 2):
    cv2.setNumThreads(threads)
    obj = np.zeros((54, 3), np.float32)
    obj[:, :2] = np.mgrid[0:9, 0:6].T.reshape(-1, 2) * 0.025
    corners = [detect(i, (9, 6)) for i in left]
    print(f"threads={threads} detect_13_opencv_samples {median_ms(lambda: [detect(i, (9, 6)) for i in left], 5):.2f} ms")
    print(f"threads={threads} calibrate_13_opencv_samples {median_ms(lambda: cv2.calibrateCamera([obj] * 13, corners, (640, 480), None, None, flags=cv2.CALIB_FIX_ASPECT_RATIO), 10):.2f} ms")
    if synth:
        obj5 = obj / 0.025 * 0.05
        print(f"threads={threads} detect_1920x1080 {median_ms(lambda: detect(synth[0], (9, 6)), 5):.2f} ms")
        sc = [detect(i, (9, 6)) for i in synth]
        print(f"threads={threads} calibrate_20_views_from_corners_1920x1080 {median_ms(lambda: cv2.calibrateCamera([obj5] * len(sc), sc, (1920, 1080), None, None), 5):.2f} ms")
        print(f"threads={threads} detect_and_calibrate_20_views_1920x1080 {median_ms(lambda: cv2.calibrateCamera([obj5] * len(synth), [detect(i, (9, 6)) for i in synth], (1920, 1080), None, None), 3):.2f} ms")
