"""Test-time peer check of the Azure Kinect conventions on the real frame (numpy + OpenCV projection).

usage: azure_alignment.py SHARED_AZURE_DIR CALIB_JSON
CALIB_JSON holds Sunlit's parsed rig: {"depth": [fx, fy, cx, cy, k1, k2, p1, p2, k3], "color": [...],
"R": 9 values row-major, "t": 3 values (m)}. Depth discontinuities (near side) are projected into the colour
image and scored by the mean colour gradient magnitude there, for Sunlit's calibration and for plausible wrong
conventions. Prints JSON {name: score}.
"""
import json
import sys

import cv2
import numpy as np

azure, cal = sys.argv[1], json.load(open(sys.argv[2]))
z = cv2.imread(f"{azure}/depth_0.png", cv2.IMREAD_UNCHANGED).astype(np.float64) / 1000.0
gray = cv2.cvtColor(cv2.imread(f"{azure}/color_0.jpg"), cv2.COLOR_BGR2GRAY).astype(np.float32)
grad = cv2.GaussianBlur(np.hypot(cv2.Sobel(gray, cv2.CV_32F, 1, 0), cv2.Sobel(gray, cv2.CV_32F, 0, 1)), (5, 5), 1.0)

valid = z > 0
jump = np.zeros_like(z)
h, w = z.shape
for dy, dx in ((0, 1), (1, 0), (0, -1), (-1, 0)):
    n = np.zeros_like(z)
    n[max(dy, 0):h + min(dy, 0), max(dx, 0):w + min(dx, 0)] = z[max(-dy, 0):h + min(-dy, 0), max(-dx, 0):w + min(-dx, 0)]
    jump = np.maximum(jump, np.where(n > 0, n - z, 0))
edge = valid & (jump > 0.05)
vs, us = np.nonzero(edge)


def kd(c):
    return np.array([[c[0], 0, c[2]], [0, c[1], c[3]], [0, 0, 1.0]]), np.array(c[4:9])


def score(depth, color, R, t):
    Kd, Dd = kd(depth)
    Kc, Dc = kd(color)
    pts = np.stack([us, vs], 1).astype(np.float64).reshape(-1, 1, 2)
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-12)
    und = cv2.undistortPointsIter(pts, Kd, Dd, None, None, crit).reshape(-1, 2)
    zz = z[vs, us]
    q = np.stack([und[:, 0] * zz, und[:, 1] * zz, zz], 1) @ R.T + t
    uv = cv2.projectPoints(q, np.zeros(3), np.zeros(3), Kc, Dc)[0].reshape(-1, 2)
    ok = (uv[:, 0] >= 0) & (uv[:, 0] < gray.shape[1] - 1) & (uv[:, 1] >= 0) & (uv[:, 1] < gray.shape[0] - 1)
    ui = np.round(uv[ok]).astype(int)
    return float(grad[ui[:, 1], ui[:, 0]].sum() / max(len(uv), 1))


R, t = np.array(cal["R"]).reshape(3, 3), np.array(cal["t"])
d, c = list(cal["depth"]), list(cal["color"])
shift = lambda v, i, by: v[:i] + [v[i] + by] + v[i + 1:]
out = {
    "edge_pixels": int(len(us)),
    "sunlit": score(d, c, R, t),
    "depth crop y 224 (centred)": score(shift(d, 3, -44), c, R, t),
    "colour not cropped": score(d, shift(c, 3, 120), R, t),
    "extrinsics inverted": score(d, c, R.T, -R.T @ t),
}
for i, axis in ((2, "x"), (3, "y")):
    for by in (-8, 8):
        out[f"colour {axis} {by:+d} px"] = score(d, shift(c, i, by), R, t)
print(json.dumps(out))
