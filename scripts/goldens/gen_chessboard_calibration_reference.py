"""Generates opencv_chessboard_calibration_reference.json: chessboard corners, calibrateCamera and stereoCalibrate
on OpenCV's stereo sample images (opencv-samples/left*.jpg, right*.jpg; 9x6 inner corners, 25 mm squares).

usage: python gen_chessboard_calibration_reference.py OUT_DIR SHARED_DATA_DIR
  mono: findChessboardCorners + cornerSubPix (11x11, as OpenCV's calibration sample) on the left images,
        calibrateCamera with CALIB_FIX_ASPECT_RATIO (aspect 1);
  stereo: the flags, initial guesses (initCameraMatrix2D) and criteria (100, 1e-5) of samples/cpp/stereo_calib.cpp on
          the 13 pairs, corners refined like the mono ones.
The file in ../shared was made with OpenCV 4.10.0 and is reproduced to the last digit by that version; OpenCV 4.14's
stereoCalibrate stops elsewhere under the same criteria (rms 1.75 instead of 0.63), so regenerate with 4.10
(`scripts/regenerate-goldens.sh` says which version it used).
"""
import glob
import json
import os
import sys

import cv2
import numpy as np

BOARD = (9, 6)
SQUARE = 0.025


def corners_of(path, win, crit):
    gray = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    ok, c = cv2.findChessboardCorners(gray, BOARD, flags=cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE)
    if not ok:
        return gray.shape[::-1], None
    c = cv2.cornerSubPix(gray, c, win, (-1, -1), crit)
    return gray.shape[::-1], c


def main():
    out, data = sys.argv[1], sys.argv[2]
    os.makedirs(out, exist_ok=True)
    sdir = os.path.join(data, "opencv-samples")
    obj = np.zeros((BOARD[0] * BOARD[1], 3), np.float32)
    obj[:, :2] = np.mgrid[0:BOARD[0], 0:BOARD[1]].T.reshape(-1, 2) * SQUARE
    lefts = sorted(os.path.basename(p) for p in glob.glob(os.path.join(sdir, "left*.jpg")))
    # mono
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 30, 0.0001)
    found, corners, size = {}, {}, None
    for name in lefts:
        size, c = corners_of(os.path.join(sdir, name), (11, 11), crit)
        found[name] = c is not None
        if c is not None:
            corners[name] = c.reshape(-1, 2)
    names = [n for n in lefts if found[n]]
    k0 = np.eye(3)
    rms, k, dist, _, _ = cv2.calibrateCamera([obj] * len(names), [corners[n] for n in names], size, k0, None,
                                             flags=cv2.CALIB_FIX_ASPECT_RATIO)
    mono = {"images": names, "found": found, "board_inner_corners": list(BOARD), "square_m": SQUARE,
            "flags": "CALIB_FIX_ASPECT_RATIO (aspect 1)", "rms": rms, "K": k.tolist(),
            "dist": dist.ravel().tolist(),
            "corners_px": {n: corners[n].astype(float).tolist() for n in names}}
    # stereo, as samples/cpp/stereo_calib.cpp
    scrit = crit
    pl, pr = [], []
    for name in lefts:
        right = name.replace("left", "right")
        _, cl = corners_of(os.path.join(sdir, name), (11, 11), scrit)
        _, cr = corners_of(os.path.join(sdir, right), (11, 11), scrit)
        if cl is not None and cr is not None:
            pl.append(cl)
            pr.append(cr)
    objs = [obj] * len(pl)
    k1 = cv2.initCameraMatrix2D(objs, pl, size, 0)
    k2 = cv2.initCameraMatrix2D(objs, pr, size, 0)
    flags = (cv2.CALIB_FIX_ASPECT_RATIO | cv2.CALIB_ZERO_TANGENT_DIST | cv2.CALIB_USE_INTRINSIC_GUESS
             | cv2.CALIB_SAME_FOCAL_LENGTH | cv2.CALIB_RATIONAL_MODEL | cv2.CALIB_FIX_K3 | cv2.CALIB_FIX_K4
             | cv2.CALIB_FIX_K5)
    rms2, k1, d1, k2, d2, r, t, _, _ = cv2.stereoCalibrate(
        objs, pl, pr, k1, None, k2, None, size, flags=flags,
        criteria=(cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-5))
    stereo = {"pairs": len(pl),
              "flags": "FIX_ASPECT_RATIO|ZERO_TANGENT_DIST|USE_INTRINSIC_GUESS|SAME_FOCAL_LENGTH|RATIONAL_MODEL|"
                       "FIX_K3|FIX_K4|FIX_K5 (as samples/cpp/stereo_calib.cpp)",
              "rms": rms2, "K1": k1.tolist(), "D1": d1.ravel().tolist(), "K2": k2.tolist(),
              "D2": d2.ravel().tolist(), "R": r.tolist(), "T": t.ravel().tolist()}
    json.dump({"opencv_version": cv2.__version__,
               "note": f"Generated with OpenCV {cv2.__version__} by scripts/goldens/"
                       "gen_chessboard_calibration_reference.py; NOT an upstream file. Compare with upstream "
                       "reference samples_data/left_intrinsics.yml (produced by OpenCV calibration sample, "
                       "flags=2 FIX_ASPECT_RATIO).",
               "mono": mono, "stereo": stereo},
              open(os.path.join(out, "opencv_chessboard_calibration_reference.json"), "w"), indent=1)


if __name__ == "__main__":
    main()
