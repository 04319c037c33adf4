"""sunlit.Detector beside cv2.HOGDescriptor on the same arrays, and beside `sunlit detect`."""

import json
import subprocess
import threading
import time

import cv2
import numpy as np
import pytest

import sunlit

IMAGES = ["opencv-reference/basketball1.png", "opencv-reference/basketball2.png", "opencv-samples/messi5.jpg"]


def opencv_hog():
    hog = cv2.HOGDescriptor()
    hog.setSVMDetector(cv2.HOGDescriptor_getDefaultPeopleDetector())
    return hog


def rgb(shared, name):
    bgr = cv2.imread(str(shared / name))
    assert bgr is not None, name
    return np.ascontiguousarray(bgr[:, :, ::-1]), bgr


@pytest.mark.parametrize("name", IMAGES)
def test_descriptors_equal_opencv(shared, name):
    img, bgr = rgb(shared, name)
    hog = cv2.HOGDescriptor()
    d = sunlit.Detector()
    grey = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)
    for ours, theirs in [(d.compute(grey), hog.compute(grey)), (d.compute(img), hog.compute(bgr))]:
        assert ours.dtype == np.float32 and ours.shape[1] == d.descriptor_len == 3780
        assert ours.size == theirs.size
        np.testing.assert_allclose(ours.ravel(), theirs.ravel(), rtol=0, atol=1e-5)


@pytest.mark.parametrize("name", IMAGES)
def test_detections_equal_opencv(shared, name):
    img, bgr = rgb(shared, name)
    grey = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)
    hog = opencv_hog()
    d = sunlit.Detector()
    for ours, theirs in [(d.detect(img), bgr), (d.detect(grey), grey)]:
        rects, weights = hog.detectMultiScale(theirs, hitThreshold=0, winStride=(8, 8), padding=(0, 0), scale=1.05)
        rects = np.asarray(rects, dtype=np.float64).reshape(-1, 4)
        weights = np.asarray(weights, dtype=np.float64).ravel()
        assert len(ours) == len(rects)
        mine, cv_ = np.lexsort(ours.windows.T[::-1]), np.lexsort(rects.T[::-1])
        np.testing.assert_array_equal(ours.windows[mine], rects[cv_])
        np.testing.assert_allclose(ours.scores[mine], weights[cv_], rtol=0, atol=1e-4)
        # the person box lies inside its window
        assert ours.boxes.shape == ours.windows.shape
        assert np.all(ours.boxes[:, :2] >= ours.windows[:, :2])
        assert np.all(ours.boxes[:, :2] + ours.boxes[:, 2:] <= ours.windows[:, :2] + ours.windows[:, 2:] + 1e-9)


def test_people_are_found(shared):
    img, _ = rgb(shared, IMAGES[0])
    assert len(sunlit.Detector().detect(img)) > 0


def test_options_reach_the_detector(shared):
    img, bgr = rgb(shared, IMAGES[0])
    hog = opencv_hog()
    ours = sunlit.Detector(hit_threshold=-0.5, win_stride=(4, 4), padding=(8, 8), scale=1.1).detect(img)
    rects, _ = hog.detectMultiScale(bgr, hitThreshold=-0.5, winStride=(4, 4), padding=(8, 8), scale=1.1)
    assert sorted(map(tuple, ours.windows.tolist())) == sorted(map(tuple, np.asarray(rects, float).tolist()))
    raw = sunlit.Detector(group="none").detect(img)
    assert len(raw) > len(sunlit.Detector().detect(img))


def sunlit_detect(sunlit_bin, *args):
    out = subprocess.run([sunlit_bin, "detect", *map(str, args)], check=True, capture_output=True, text=True)
    return [json.loads(line) for line in out.stdout.splitlines()]


@pytest.mark.parametrize("lighting", ["off", "auto"])
def test_records_equal_sunlit_detect(shared, sunlit_bin, lighting):
    path = shared / IMAGES[0]
    img, _ = rgb(shared, IMAGES[0])
    d = sunlit.Detector(lighting=lighting)
    found = d.detect(img)
    assert found.record(str(path)) == sunlit_detect(sunlit_bin, path, "--lighting", lighting)[0]
    assert found.lighting == found.record("x")["lighting"]
    assert found.lighting["condition"] in ("dark", "normal", "glare", "overexposed")
    assert d.lighting == lighting


def test_ir_equals_sunlit_detect_ir(shared, sunlit_bin, tmp_path):
    # a 16-bit "IR" frame: the grey image spread over the low range an IR camera uses
    _, bgr = rgb(shared, IMAGES[1])
    ir = (cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY).astype(np.uint16) * 12 + 40)
    path = tmp_path / "ir.png"
    assert cv2.imwrite(str(path), ir)
    found = sunlit.Detector().detect(ir, ir=True)
    assert found.record(str(path)) == sunlit_detect(sunlit_bin, path, "--ir")[0]


def test_detect_releases_the_gil(shared):
    img, _ = rgb(shared, IMAGES[0])
    big = np.ascontiguousarray(np.tile(img, (3, 3, 1)))
    d = sunlit.Detector()
    t0 = time.perf_counter()
    d.detect(big)
    one = time.perf_counter() - t0
    gaps, done = [], threading.Event()

    def work():
        for _ in range(3):
            d.detect(big)
        done.set()

    t = threading.Thread(target=work)
    last = time.perf_counter()
    t.start()
    while not done.is_set():
        time.sleep(0.001)
        now = time.perf_counter()
        gaps.append(now - last)
        last = now
    t.join()
    # Holding the GIL through a call would stall this thread for a whole detection (`one`).
    assert max(gaps) < 0.5 * one, (max(gaps), one)
