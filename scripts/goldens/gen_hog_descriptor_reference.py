"""Generates hog_descriptor_reference.json and desc_*_center64x128.f32le (OpenCV HOG goldens).

usage: python gen_hog_descriptor_reference.py OUT_DIR SHARED_DATA_DIR
  descriptors: HOGDescriptor().compute() of the centre 64x128 (x 16..80, y 16..144) of 8 INRIA positives (read as
  BGR), as little-endian float32, with their L2 norm, first 5 values and the default people detector's SVM score;
  detections: detectMultiScale on basketball1/2 with padding 32 (other parameters OpenCV's defaults).
"""
import json
import os
import sys

import cv2
import numpy as np

CROPS = ["crop001001a", "crop001001b", "crop001001c", "crop001001d", "crop001001e", "crop001001f",
         "crop001002a", "crop001002b"]


def main():
    out, data = sys.argv[1], sys.argv[2]
    os.makedirs(out, exist_ok=True)
    hog = cv2.HOGDescriptor()
    svm = np.array(cv2.HOGDescriptor_getDefaultPeopleDetector(), dtype=np.float64).ravel()
    svm32 = svm.astype(np.float32)
    hog.setSVMDetector(svm32)
    params = {
        "winSize": list(hog.winSize), "blockSize": list(hog.blockSize), "blockStride": list(hog.blockStride),
        "cellSize": list(hog.cellSize), "nbins": hog.nbins, "derivAperture": hog.derivAperture,
        "winSigma": hog.winSigma, "histogramNormType": int(hog.histogramNormType),
        "L2HysThreshold": hog.L2HysThreshold, "gammaCorrection": bool(hog.gammaCorrection),
        "nlevels": hog.nlevels, "signedGradient": bool(hog.signedGradient),
        "descriptorSize": int(hog.getDescriptorSize()),
    }
    descriptors = []
    for name in CROPS:
        rel = f"inria-person/pos/{name}.png"
        img = cv2.imread(os.path.join(data, rel))
        crop = np.ascontiguousarray(img[16:144, 16:80])
        d = hog.compute(crop).ravel().astype(np.float32)
        file = f"desc_{name}_center64x128.f32le"
        d.astype("<f4").tofile(os.path.join(out, file))
        descriptors.append({
            "image": rel, "crop_xywh": [16, 16, 64, 128], "file": file, "n": int(d.size),
            "l2": float(np.linalg.norm(d)), "first5": [float(x) for x in d[:5]],
            # float32 dot product, as the goldens were made
            "svm_score": float(np.dot(d, svm32[:-1]) + svm32[-1]),
        })
    detections = []
    for name in ["basketball1.png", "basketball2.png"]:
        rel = f"opencv-samples/{name}"
        img = cv2.imread(os.path.join(data, rel))
        rects, weights = hog.detectMultiScale(img, hitThreshold=0, winStride=(8, 8), padding=(32, 32), scale=1.05)
        detections.append({
            "image": rel, "shape": list(img.shape),
            "call": "detectMultiScale(img, hitThreshold=0, winStride=(8,8), padding=(32,32), scale=1.05, "
                    "groupThreshold=2 [default], useMeanshiftGrouping=False)",
            "rects_xywh": [[int(v) for v in r] for r in rects],
            "weights": [float(w) for w in np.array(weights).ravel()],
        })
    json.dump({"opencv_version": cv2.__version__, "hog_params": params, "descriptors": descriptors,
               "detections": detections}, open(os.path.join(out, "hog_descriptor_reference.json"), "w"), indent=1)


if __name__ == "__main__":
    main()
