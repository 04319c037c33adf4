"""Detector.detect beside cv2.HOGDescriptor.detectMultiScale in one Python process, on the images the Rust bench
(`cargo bench -p sunlit-hog --bench detect`) uses: basketball1.png (640x480 colour and grey), tiled to 1920x1080,
and its grey 512x424 crop. Same work on both sides: default people model, scale 1.05, stride 8, no padding,
groupRectangles(2), 2 threads (RAYON_NUM_THREADS=2 for Sunlit, cv2.setNumThreads(2)). The two are timed in
alternation, call by call, so both see the same machine load. Prints `case sunlit_ms opencv_ms` (medians).

usage: detect.py BASKETBALL1_PNG [ROUNDS]
"""

import os
import statistics
import sys
import time

import cv2
import numpy as np

import sunlit

cv2.setNumThreads(2)
assert os.environ.get("RAYON_NUM_THREADS") == "2", "run with RAYON_NUM_THREADS=2 (what the Rust bench compares)"


def sized(base, w, h):
    reps = (h // base.shape[0] + 1, w // base.shape[1] + 1, 1)
    return np.ascontiguousarray(np.tile(base, reps)[:h, :w])


def grey(bgr):
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)


def main():
    bgr = cv2.imread(sys.argv[1])
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 30
    det = sunlit.Detector()
    hog = cv2.HOGDescriptor()
    hog.setSVMDetector(cv2.HOGDescriptor_getDefaultPeopleDetector())
    cases = {
        "detect_rgb_640x480": sized(bgr, 640, 480),
        "detect_gray_640x480": grey(sized(bgr, 640, 480)),
        "detect_rgb_1920x1080": sized(bgr, 1920, 1080),
        "detect_gray_512x424": grey(sized(bgr, 512, 424)),
    }
    for name, img in cases.items():
        ours_in = np.ascontiguousarray(img[:, :, ::-1]) if img.ndim == 3 else img  # RGB for Sunlit, BGR for cv2
        n = rounds if img.shape[1] < 1000 else max(8, rounds // 3)
        ours, theirs = [], []
        det.detect(ours_in)
        hog.detectMultiScale(img, hitThreshold=0, winStride=(8, 8), padding=(0, 0), scale=1.05)
        for _ in range(n):
            t = time.perf_counter()
            det.detect(ours_in)
            ours.append((time.perf_counter() - t) * 1e3)
            t = time.perf_counter()
            hog.detectMultiScale(img, hitThreshold=0, winStride=(8, 8), padding=(0, 0), scale=1.05)
            theirs.append((time.perf_counter() - t) * 1e3)
        print(name, f"{statistics.median(ours):.3f}", f"{statistics.median(theirs):.3f}", flush=True)


if __name__ == "__main__":
    main()
