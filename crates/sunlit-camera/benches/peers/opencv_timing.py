"""OpenCV's timings for what benches/camera.rs measures (one thread, median of repeated runs, milliseconds).

usage: opencv_timing.py   (prints `name median_ms` lines)
"""
import os
import statistics
import tempfile
import time

import cv2
import numpy as np

cv2.setNumThreads(1)
K0 = np.array([[364.967317, 0, 257.188112], [0, 365.517374, 210.766338], [0, 0, 1]])
D = np.array([0.131306, -0.565426, -8.05206e-4, 8.97959e-4, 0.745149])


def lens(w, h):
    sx, sy = w / 512, h / 424
    return np.array([[K0[0, 0] * sx, 0, (K0[0, 2] + 0.5) * sx - 0.5], [0, K0[1, 1] * sy, (K0[1, 2] + 0.5) * sy - 0.5], [0, 0, 1]])


def median_ms(f, n=30):
    f()
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        ts.append((time.perf_counter() - t) * 1000)
    return statistics.median(ts)


for w, h in [(512, 424), (1920, 1080)]:
    K = lens(w, h)
    print(f"undistort_map_new/({w}, {h}) {median_ms(lambda: cv2.initUndistortRectifyMap(K, D, None, K, (w, h), cv2.CV_32FC1)):.4f}")

K = lens(512, 424)
mx, my = cv2.initUndistortRectifyMap(K, D, None, K, (512, 424), cv2.CV_32FC1)
yy, xx = np.mgrid[0:424, 0:512]
depth = (500 + xx * 7 + yy * 3).astype(np.uint16)
print(f"remap_depth_nearest_512x424 {median_ms(lambda: cv2.remap(depth, mx, my, cv2.INTER_NEAREST)):.4f}")

K = lens(1920, 1080)
mx, my = cv2.initUndistortRectifyMap(K, D, None, K, (1920, 1080), cv2.CV_32FC1)
rgb = (np.arange(1920 * 1080 * 3) * 7 % 251).astype(np.uint8).reshape(1080, 1920, 3)
print(f"remap_rgb_bilinear_1920x1080 {median_ms(lambda: cv2.remap(rgb, mx, my, cv2.INTER_LINEAR)):.4f}")

# FileStorage parse of the four iai_kinect2 files of one sensor (from ../shared when present).
shared = os.environ.get("SUNLIT_SHARED", os.path.join(os.path.dirname(__file__), "../../../../../shared"))
sensor = os.path.join(shared, "data/kinect2-calib/001530565347")
if os.path.isdir(sensor):
    def read_all():
        for name in ("calib_color.yaml", "calib_ir.yaml", "calib_pose.yaml", "calib_depth.yaml"):
            fs = cv2.FileStorage(os.path.join(sensor, name), cv2.FILE_STORAGE_READ)
            for key in ("cameraMatrix", "distortionCoefficients", "rotation", "translation"):
                fs.getNode(key).mat()
            fs.getNode("depthShift").real()
            fs.release()
    print(f"parse_kinect2_four_files {median_ms(read_all, 200):.4f}")
