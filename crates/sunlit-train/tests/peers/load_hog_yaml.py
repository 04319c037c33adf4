"""Loads a HOGDescriptor YAML with OpenCV and prints what OpenCV read: window, detector length, bias, and the
score (dot(descriptor, w) + b) of the centre 64x128 window of a PNG, as JSON."""
import json
import sys

import cv2
import numpy as np

path, png = sys.argv[1], sys.argv[2]
hog = cv2.HOGDescriptor()
ok = hog.load(path)
det = np.asarray(hog.svmDetector, dtype=np.float64).ravel()
img = cv2.imread(png)
win = img[16:144, 16:80]
# compute() on the whole crop with the window at (16, 16): real neighbours, as Sunlit scores it.
d = hog.compute(img, winStride=(8, 8), padding=(0, 0), locations=[(16, 16)]).ravel().astype(np.float64)
print(json.dumps({
    "ok": bool(ok),
    "win": list(hog.winSize),
    "gamma": bool(hog.gammaCorrection),
    "n": int(det.size),
    "bias": float(det[-1]),
    "score": float(d @ det[:-1] + det[-1]),
}))
