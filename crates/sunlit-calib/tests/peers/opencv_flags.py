"""OpenCV calibrateCamera / stereoCalibrate on given corners with OpenCV flag names, for flag-for-flag parity.

Usage: opencv_flags.py INPUT.json ; prints JSON.
INPUT: {"cols", "rows", "square", "size": [w, h], "left": [[[x, y], ...], ...], "right": [...],
        "mono_flags": [names], "stereo_flags": [names],
        "sunlit": {"K1", "D1", "K2", "D2"}}   (optional: Sunlit's stereo result, to test that OpenCV stays there)
Output: {"init": {"K1", "K2"} (initCameraMatrix2D, aspect 0),
         "mono": {"K", "D", "rms"} (calibrateCamera on "left", mono_flags),
         "stereo": {"R", "T", "K1", "D1", "K2", "D2", "rms"} (stereoCalibrate from initCameraMatrix2D, stereo_flags,
                   run to convergence), "stereo_sample_criteria": same with the sample's (COUNT+EPS, 100, 1e-5),
         "from_sunlit": same, started from Sunlit's intrinsics,
         "fixed_sunlit": stereoCalibrate with CALIB_FIX_INTRINSIC at Sunlit's intrinsics (OpenCV's cost there)}
"""
import json
import sys

import cv2
import numpy as np

inp = json.load(open(sys.argv[1]))
cols, rows, sq = inp["cols"], inp["rows"], inp["square"]
size = tuple(inp["size"])
obj = np.zeros((cols * rows, 3), np.float32)
obj[:, :2] = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * sq
left = [np.array(v, np.float32).reshape(-1, 1, 2) for v in inp["left"]]
right = [np.array(v, np.float32).reshape(-1, 1, 2) for v in inp["right"]]
objs = [obj] * len(left)


def flags(names):
    f = 0
    for n in names:
        f |= getattr(cv2, "CALIB_" + n)
    return f


converged = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 2000, 1e-14)
out = {}
k1 = cv2.initCameraMatrix2D(objs, left, size, 0)
k2 = cv2.initCameraMatrix2D(objs, right, size, 0)
out["init"] = {"K1": k1.tolist(), "K2": k2.tolist()}
rms, k, d, _, _ = cv2.calibrateCamera(objs, left, size, None, None, flags=flags(inp["mono_flags"]), criteria=converged)
out["mono"] = {"K": k.tolist(), "D": d.ravel().tolist(), "rms": rms}


def stereo(ka, da, kb, db, crit, fl=None):
    fl = flags(inp["stereo_flags"]) if fl is None else fl
    rms, ka, da, kb, db, r, t, _, _ = cv2.stereoCalibrate(
        objs, left, right, ka, da, kb, db, size, flags=fl, criteria=crit)
    return {"R": r.tolist(), "T": t.ravel().tolist(), "K1": ka.tolist(), "D1": da.ravel().tolist(),
            "K2": kb.tolist(), "D2": db.ravel().tolist(), "rms": rms}


out["stereo"] = stereo(k1.copy(), None, k2.copy(), None, converged)
out["stereo_sample_criteria"] = stereo(
    k1.copy(), None, k2.copy(), None, (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-5))
if "sunlit" in inp:
    s = inp["sunlit"]
    m = lambda v: np.array(v, np.float64)
    out["from_sunlit"] = stereo(m(s["K1"]), m(s["D1"]), m(s["K2"]), m(s["D2"]), converged)
    out["fixed_sunlit"] = stereo(m(s["K1"]), m(s["D1"]), m(s["K2"]), m(s["D2"]), converged, cv2.CALIB_FIX_INTRINSIC | cv2.CALIB_RATIONAL_MODEL)
print(json.dumps(out))
