"""Compares regenerated OpenCV goldens with the ones the tests read; exits non-zero on a mismatch.

usage: python compare_goldens.py REGENERATED_DIR REFERENCE_DIR
Rules (what OpenCV itself makes reproducible):
  - descriptor and level-0 score files (*.f32le), test images (*.png): byte for byte;
  - numbers in the JSON files: to 1e-9 relative, or 1e-6 when the OpenCV versions differ;
  - detectMultiScale raw hits (groupThreshold 0): the same multiset (OpenCV finds them in parallel, in any order);
  - grouped hits: at least 95 % the same (groupRectangles depends on that order);
  - stereoCalibrate: only when made by the same OpenCV version (4.14 stops elsewhere than 4.10 under the same
    criteria; the file in shared/ is 4.10's).
"""
import filecmp
import json
import os
import sys


def close(a, b, tol):
    if isinstance(a, dict):
        return all(k in a and close(a[k], b[k], tol) for k in b if k not in ("note", "opencv_version"))
    if isinstance(a, list):
        return len(a) == len(b) and all(close(x, y, tol) for x, y in zip(a, b))
    if isinstance(a, bool) or not isinstance(a, (int, float)):
        return a == b
    return abs(a - b) <= tol * max(1.0, abs(a), abs(b))


def main():
    new, ref = sys.argv[1], sys.argv[2]
    bad = []
    for f in sorted(os.listdir(new)):
        p, q = os.path.join(new, f), os.path.join(ref, f)
        if not os.path.exists(q):
            bad.append(f"{f}: not among the reference files")
        elif f.endswith((".f32le", ".png")) and not filecmp.cmp(p, q, shallow=False):
            bad.append(f"{f}: bytes differ")
    for f in ["hog_descriptor_reference.json", "opencv_chessboard_calibration_reference.json",
              "hog_detect_reference.json"]:
        p, q = os.path.join(new, f), os.path.join(ref, f)
        if not os.path.exists(p):
            bad.append(f"{f}: not regenerated")
            continue
        a, b = json.load(open(p)), json.load(open(q))
        same_version = a.get("opencv_version") == b.get("opencv_version")
        tol = 1e-9 if same_version else 1e-6
        if f == "hog_detect_reference.json":
            for ia, ib in zip(a["images"], b["images"]):
                for ra, rb in zip(ia["runs"], ib["runs"]):
                    if "rects" not in rb:
                        if not close(ra, rb, tol):
                            bad.append(f"{f}: {ib['image']} single-scale run differs")
                        continue
                    hits = lambda r: sorted((tuple(x), round(w, 6)) for x, w in zip(r["rects"], r["weights"]))
                    A, B = hits(ra), hits(rb)
                    common = len(set(A) & set(B))
                    what = f"{ib['image']} {rb['input']} {rb['model']} groupThreshold {rb['groupThreshold']}"
                    if rb["groupThreshold"] == 0 and A != B:
                        bad.append(f"{f}: {what}: raw hits differ")
                    elif rb["groupThreshold"] != 0 and common < 0.95 * max(len(A), len(B)):
                        bad.append(f"{f}: {what}: {common} of {len(B)} grouped hits the same")
        elif f == "opencv_chessboard_calibration_reference.json":
            if not close(a["mono"], b["mono"], tol):
                bad.append(f"{f}: mono part differs")
            if same_version and not close(a["stereo"], b["stereo"], tol):
                bad.append(f"{f}: stereo part differs")
            if not same_version:
                print(f"{f}: stereo part not compared (OpenCV {a['opencv_version']} vs {b['opencv_version']})")
        elif not close(a, b, tol):
            bad.append(f"{f}: differs")
    for b in bad:
        print("MISMATCH", b)
    print("goldens:", "reproduced" if not bad else f"{len(bad)} mismatch(es)")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
