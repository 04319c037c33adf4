"""OpenCV side of sunlit-hog's peer tests. Prints JSON on stdout.

  hog_peer.py resize SRC.png OUTDIR W1xH1 [W2xH2 ...]   -> OUTDIR/WxH.raw (cv2.resize INTER_LINEAR_EXACT)
  hog_peer.py detect IMG.png default|daimler             -> raw hits, grouped rects, level-0 scores, 3 descriptors
  hog_peer.py load MODEL.(yml|xml)                       -> what cv2.HOGDescriptor.load() read
  hog_peer.py save OUTDIR                                -> OUTDIR/default.yml, OUTDIR/daimler.xml written by OpenCV
"""
import json, sys
import cv2
import numpy as np

cv2.setNumThreads(1)


def hog_for(name):
    if name == "default":
        h = cv2.HOGDescriptor()
        h.setSVMDetector(cv2.HOGDescriptor_getDefaultPeopleDetector())
    else:
        # The full constructor: gamma correction off in OpenCV 4.x.
        h = cv2.HOGDescriptor((48, 96), (16, 16), (8, 8), (8, 8), 9)
        h.setSVMDetector(cv2.HOGDescriptor_getDaimlerPeopleDetector())
    return h


def main():
    cmd = sys.argv[1]
    if cmd == "resize":
        img = cv2.imread(sys.argv[2], cv2.IMREAD_UNCHANGED)
        for s in sys.argv[4:]:
            w, h = map(int, s.split("x"))
            out = cv2.resize(img, (w, h), interpolation=cv2.INTER_LINEAR_EXACT)
            if out.ndim == 3:
                out = out[:, :, ::-1]  # back to RGB order
            np.ascontiguousarray(out).tofile(f"{sys.argv[3]}/{w}x{h}.raw")
        print("{}")
    elif cmd == "detect":
        img = cv2.imread(sys.argv[2], cv2.IMREAD_UNCHANGED)
        h = hog_for(sys.argv[3])
        out = {"size": [img.shape[1], img.shape[0]]}
        raw, rw = h.detectMultiScale(img, hitThreshold=0, winStride=(8, 8), padding=(0, 0), scale=1.05, groupThreshold=0)
        grp, gw = h.detectMultiScale(img, hitThreshold=0, winStride=(8, 8), padding=(0, 0), scale=1.05, groupThreshold=2)
        ms, mw = h.detectMultiScale(img, hitThreshold=0, winStride=(8, 8), padding=(0, 0), scale=1.05, groupThreshold=2,
                                    useMeanshiftGrouping=True)
        out["meanshift"] = np.asarray(ms).reshape(-1, 4).tolist()
        ms0, _ = h.detectMultiScale(img, hitThreshold=0, winStride=(8, 8), padding=(0, 0), scale=1.05, groupThreshold=0,
                                    useMeanshiftGrouping=True)
        out["meanshift0"] = np.asarray(ms0).reshape(-1, 4).tolist()
        out["raw"] = np.asarray(raw).reshape(-1, 4).tolist()
        out["grouped"] = np.asarray(grp).reshape(-1, 4).tolist()
        d = h.compute(img, winStride=(8, 8), padding=(0, 0)).reshape(-1, h.getDescriptorSize())
        svm = np.asarray(h.svmDetector, dtype=np.float64)
        out["level0"] = (d.astype(np.float64) @ svm[:-1] + svm[-1]).tolist()
        out["nx"] = (img.shape[1] - h.winSize[0]) // 8 + 1
        idx = [0, len(d) // 2, len(d) - 1]
        out["desc_index"] = idx
        out["desc"] = [d[i].tolist() for i in idx]
        print(json.dumps(out))
    elif cmd == "load":
        h = cv2.HOGDescriptor()
        ok = h.load(sys.argv[2])
        svm = np.asarray(h.svmDetector, dtype=np.float64).ravel()
        print(json.dumps({"ok": bool(ok), "winSize": list(h.winSize), "gamma": bool(h.gammaCorrection),
                          "n": int(svm.size), "sum": float(svm.sum()), "last": float(svm[-1]) if svm.size else 0.0}))
    elif cmd == "save":
        hog_for("default").save(f"{sys.argv[2]}/default.yml")
        hog_for("daimler").save(f"{sys.argv[2]}/daimler.xml")
        print("{}")


main()
