"""Test-time peer: OpenCV reads Sunlit's calibration YAML and writes FileStorage files Sunlit must read.

usage: opencv_filestorage.py DIR WIDTH HEIGHT
  reads  DIR/ours.yaml (written by sunlit-camera's write_calib_camera)
  writes DIR/cv.yaml, DIR/cv.xml (cv2.FileStorage), DIR/mapx.f32, DIR/mapy.f32 (initUndistortRectifyMap, R = I,
         new K = K, CV_32FC1, little-endian row-major), test images DIR/depth.u16, DIR/rgb.u8 and their cv2.remap
         results DIR/depth_remap.u16 (INTER_NEAREST), DIR/rgb_remap.u8 (INTER_LINEAR), and prints JSON with what
         OpenCV read.
"""
import json
import sys

import cv2
import numpy as np

d, w, h = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
fs = cv2.FileStorage(f"{d}/ours.yaml", cv2.FILE_STORAGE_READ)
K = fs.getNode("cameraMatrix").mat()
D = fs.getNode("distortionCoefficients").mat()
fs.release()

for ext in ("yaml", "xml"):
    out = cv2.FileStorage(f"{d}/cv.{ext}", cv2.FILE_STORAGE_WRITE)
    out.write("cameraMatrix", K)
    out.write("distortionCoefficients", D)
    out.write("name", "kinect2 ir")
    out.write("count", 7)
    out.write("depthShift", -23.750166734104035)
    out.write("floats", np.array([[1.5, -2.25, 3e-5]], dtype=np.float32))
    out.startWriteStruct("nested", cv2.FileNode_MAP)
    out.write("a", 1)
    out.startWriteStruct("list", cv2.FileNode_SEQ)
    for v in (1, 2, 3):
        out.write("", v)
    out.endWriteStruct()
    out.endWriteStruct()
    out.release()

mx, my = cv2.initUndistortRectifyMap(K, D, None, K, (w, h), cv2.CV_32FC1)
mx.astype("<f4").tofile(f"{d}/mapx.f32")
my.astype("<f4").tofile(f"{d}/mapy.f32")
# remap of deterministic test images with those maps: u16 depth (nearest), RGB (bilinear), BORDER_CONSTANT 0
yy, xx = np.mgrid[0:h, 0:w]
depth = (500 + xx * 7 + yy * 3).astype(np.uint16)
rgb = (np.arange(w * h * 3) * 7 % 251).astype(np.uint8).reshape(h, w, 3)
depth.astype("<u2").tofile(f"{d}/depth.u16")
rgb.tofile(f"{d}/rgb.u8")
cv2.remap(depth, mx, my, cv2.INTER_NEAREST).astype("<u2").tofile(f"{d}/depth_remap.u16")
cv2.remap(rgb, mx, my, cv2.INTER_LINEAR).tofile(f"{d}/rgb_remap.u8")
print(json.dumps({"K": K.ravel().tolist(), "D": D.ravel().tolist()}))
