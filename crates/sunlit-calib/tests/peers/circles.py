"""cv2.findCirclesGrid on one image. Usage: circles.py IMAGE COLS ROWS sym|asym ; prints JSON [[x, y], ...] or null."""
import json
import sys

import cv2

img = cv2.imread(sys.argv[1], cv2.IMREAD_GRAYSCALE)
size = (int(sys.argv[2]), int(sys.argv[3]))
flags = cv2.CALIB_CB_SYMMETRIC_GRID if sys.argv[4] == "sym" else cv2.CALIB_CB_ASYMMETRIC_GRID
ok, c = cv2.findCirclesGrid(img, size, flags=flags)
print(json.dumps(c.reshape(-1, 2).tolist() if ok else None))
