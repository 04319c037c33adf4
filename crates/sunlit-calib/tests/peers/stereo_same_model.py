"""OpenCV stereoCalibrate with Sunlit's 5-coefficient model, for a same-model comparison.

Usage: stereo_same_model.py SAMPLES_DIR NAME... ; prints JSON {R, T, rms, K1, K2}.
Each camera is calibrated with CALIB_FIX_ASPECT_RATIO, then the pair with CALIB_FIX_INTRINSIC.
"""
import json
import sys

import cv2
import numpy as np

samples, names = sys.argv[1], sys.argv[2:]
obj = np.zeros((54, 3), np.float32)
obj[:, :2] = np.mgrid[0:9, 0:6].T.reshape(-1, 2) * 0.025
crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.001)
left, right = [], []
for n in names:
    for out, name in ((left, n), (right, n.replace("left", "right"))):
        img = cv2.imread(f"{samples}/{name}", cv2.IMREAD_GRAYSCALE)
        ok, c = cv2.findChessboardCorners(img, (9, 6))
        assert ok, name
        out.append(cv2.cornerSubPix(img, c, (11, 11), (-1, -1), crit))
objs = [obj] * len(names)
flags = cv2.CALIB_FIX_ASPECT_RATIO
_, k1, d1, _, _ = cv2.calibrateCamera(objs, left, (640, 480), None, None, flags=flags)
_, k2, d2, _, _ = cv2.calibrateCamera(objs, right, (640, 480), None, None, flags=flags)
rms, _, _, _, _, r, t, _, _ = cv2.stereoCalibrate(
    objs, left, right, k1, d1, k2, d2, (640, 480), flags=cv2.CALIB_FIX_INTRINSIC,
    criteria=(cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-10))
print(json.dumps({"R": r.tolist(), "T": t.ravel().tolist(), "rms": rms, "K1": k1.tolist(), "K2": k2.tolist()}))
