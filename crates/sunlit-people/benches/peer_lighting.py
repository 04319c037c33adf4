"""Peer timing for LightingStats::measure: the same statistics with OpenCV on a 1920x1080 RGB frame.

OpenCV has no single call for it; this is what one would write: luma (cvtColor), its mean, the clipped and
near-black shares, and Immerkaer's noise estimate (filter2D with the 3x3 Laplacian-difference mask).
Full resolution (the natural OpenCV way) and on the same every-6th-pixel grid Sunlit samples.
Prints one line per variant: `name median_ms`.
"""
import time

import cv2
import numpy as np

cv2.setNumThreads(1)
w, h = 1920, 1080
img = (np.arange(w * h * 3, dtype=np.int64) * 7 % 251).astype(np.uint8).reshape(h, w, 3)
mask = np.array([[1, -2, 1], [-2, 4, -2], [1, -2, 1]], dtype=np.float32)


def stats(rgb):
    g = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    mean = float(g.mean())
    sat = float(np.count_nonzero(g >= 250)) / g.size
    dark = float(np.count_nonzero(g <= 5)) / g.size
    lap = cv2.filter2D(g.astype(np.float32), -1, mask)
    noise = float(np.abs(lap[1:-1, 1:-1]).mean()) * np.sqrt(np.pi / 2) / 6
    return mean, sat, dark, noise


def median_ms(f, n=30):
    t = []
    for _ in range(n):
        s = time.perf_counter()
        f()
        t.append((time.perf_counter() - s) * 1e3)
    return float(np.median(t))


print("opencv_full_res", round(median_ms(lambda: stats(img)), 3))
print("opencv_stride6", round(median_ms(lambda: stats(np.ascontiguousarray(img[3::6, 3::6]))), 3))
