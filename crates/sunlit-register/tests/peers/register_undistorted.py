"""Independent reference for registration with a distorted depth camera (test-time only).

cv2.rgbd.registerDepth ignores the depth camera's distortion, so this rebuilds its algorithm from OpenCV's
primitives with the depth lens in: every depth pixel's ray from cv2.undistortPointsIter (iterated to convergence),
scaled by its depth (plus the depth shift), moved into the colour camera, projected with cv2.projectPoints (colour
lens), rounded to the nearest pixel, nearest depth kept (registerDepth's z-buffer, no dilation).

usage: register_undistorted.py PARAMS.json DEPTH.u16 OUT.u16 RAYS.f64
PARAMS.json: as register_depth.py, plus "dist_depth": [k1, k2, p1, p2, k3] and "shift_mm".
RAYS.f64: the undistorted normalised (x, y) of every depth pixel, row-major, little-endian float64 pairs.
"""
import json
import sys

import cv2
import numpy as np


def main():
    params_path, depth_path, out_path, rays_path = sys.argv[1:5]
    p = json.load(open(params_path))
    w, h, cw, ch = p["depth_w"], p["depth_h"], p["color_w"], p["color_h"]
    depth = np.fromfile(depth_path, dtype="<u2").reshape(h, w)

    def k(v):
        return np.array([[v[0], 0, v[2]], [0, v[1], v[3]], [0, 0, 1]], dtype=np.float64)

    kd, kc = k(p["k_depth"]), k(p["k_color"])
    dd = np.array(p["dist_depth"], dtype=np.float64)
    dc = np.array(p["dist_color"], dtype=np.float64)
    rt = np.array(p["rt"], dtype=np.float64).reshape(4, 4)
    us, vs = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    pix = np.stack([us.ravel(), vs.ravel()], axis=1).reshape(-1, 1, 2)
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-14)
    rays = cv2.undistortPointsIter(pix, kd, dd, None, None, crit).reshape(-1, 2)
    rays.astype("<f8").tofile(rays_path)
    z = depth.ravel().astype(np.float64)
    valid = z > 0
    zm = (z + p["shift_mm"]) / 1000.0
    pts = np.stack([rays[:, 0] * zm, rays[:, 1] * zm, zm], axis=1)[valid]
    cam = pts @ rt[:3, :3].T + rt[:3, 3]
    front = cam[:, 2] > 0
    cam = cam[front]
    uv, _ = cv2.projectPoints(cam.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), kc, dc)
    uv = np.rint(uv.reshape(-1, 2))
    inside = (uv[:, 0] >= 0) & (uv[:, 0] < cw) & (uv[:, 1] >= 0) & (uv[:, 1] < ch)
    x, y = uv[inside, 0].astype(np.int64), uv[inside, 1].astype(np.int64)
    zz = np.rint(cam[inside, 2] * 1000.0)
    out = np.full(cw * ch, np.inf)
    np.minimum.at(out, y * cw + x, zz)
    out[~np.isfinite(out)] = 0
    out = np.clip(out, 0, 65535).astype("<u2")
    out.tofile(out_path)


if __name__ == "__main__":
    main()
