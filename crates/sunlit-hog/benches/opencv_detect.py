"""OpenCV detectMultiScale timings (median of repeated runs, 2 threads) on the images benches/detect.rs uses."""
import statistics, sys, time
import cv2
import numpy as np

cv2.setNumThreads(2)

def texture(w, h):
    y, x = np.mgrid[0:h, 0:w].astype(np.int64)
    planes = [(((x * x + 3 * y * y) // 7 + x * y // 3 + c * 40) % 256).astype(np.uint8) for c in range(3)]
    return np.dstack(planes[::-1])  # BGR order of the same RGB texture

def sized(base, w, h):
    if base is None:
        return texture(w, h)
    reps = (h // base.shape[0] + 1, w // base.shape[1] + 1, 1)
    return np.ascontiguousarray(np.tile(base, reps)[:h, :w])

base = cv2.imread(sys.argv[1]) if len(sys.argv) > 1 else None
hog = cv2.HOGDescriptor()
hog.setSVMDetector(cv2.HOGDescriptor_getDefaultPeopleDetector())
cases = {
    "detect_rgb_640x480": (sized(base, 640, 480), 30),
    "detect_gray_640x480": (cv2.cvtColor(sized(base, 640, 480), cv2.COLOR_BGR2GRAY), 30),
    "detect_rgb_1920x1080": (sized(base, 1920, 1080), 8),
    "detect_gray_512x424": (cv2.cvtColor(sized(base, 512, 424), cv2.COLOR_BGR2GRAY), 30),
}
for name, (img, n) in cases.items():
    hog.detectMultiScale(img, hitThreshold=0, winStride=(8, 8), padding=(0, 0), scale=1.05)
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        hog.detectMultiScale(img, hitThreshold=0, winStride=(8, 8), padding=(0, 0), scale=1.05)
        ts.append((time.perf_counter() - t) * 1e3)
    print(name, statistics.median(ts))
