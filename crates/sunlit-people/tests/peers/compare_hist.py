"""Peer check: OpenCV's compareHist (HISTCMP_BHATTACHARYYA) on histograms read from stdin.

stdin: JSON list of [h1, h2] pairs (lists of floats); stdout: JSON list of distances.
"""
import json
import sys

import cv2
import numpy as np

pairs = json.load(sys.stdin)
out = []
for a, b in pairs:
    h1 = np.asarray(a, dtype=np.float32).reshape(-1, 1)
    h2 = np.asarray(b, dtype=np.float32).reshape(-1, 1)
    out.append(float(cv2.compareHist(h1, h2, cv2.HISTCMP_BHATTACHARYYA)))
json.dump(out, sys.stdout)
