#!/usr/bin/env bash
# Sunlit vs OpenCV detectMultiScale on the same images, same work (default people model, scale 1.05,
# winStride 8x8, padding 0, groupThreshold 2), both with 2 threads, in one run. Prints medians and the ratio.
#   bash crates/sunlit-hog/benches/compare.sh
set -euo pipefail
cd "$(dirname "$0")/../../.."
py="${SUNLIT_PEERS_PYTHON:-.venv-peers/bin/python}"
shared="${SUNLIT_SHARED:-../shared}"
echo "load before: $(uptime)"
export RAYON_NUM_THREADS=2
ours="$(cargo bench -p sunlit-hog --bench detect -- detect_ 2>&1 | tee /dev/stderr | grep -E 'detect_.*│' || true)"
theirs="$("$py" crates/sunlit-hog/benches/opencv_detect.py "$shared/data/opencv-reference/basketball1.png")"
echo "load after: $(uptime)"
echo "$theirs" >&2
"$py" - "$ours" "$theirs" <<'PY'
import sys, re
units = {"ns": 1e-6, "µs": 1e-3, "us": 1e-3, "ms": 1.0, "s": 1e3}
ours = {}
for line in sys.argv[1].splitlines():
    m = re.match(r"^\S+\s+(detect_\w+)\s+([\d.]+)\s*(\S+)\s*│\s*([\d.]+)\s*(\S+)\s*│\s*([\d.]+)\s*(\S+)", line)
    if m:
        ours[m.group(1)] = float(m.group(6)) * units[m.group(7)]  # divan columns: fastest, slowest, median
theirs = dict((k, float(v)) for k, v in (l.split() for l in sys.argv[2].splitlines() if l.strip()))
print(f"{'case':<24}{'OpenCV 2 thr (ms)':>18}{'Sunlit (ms)':>14}{'speed-up':>10}")
for k, t in theirs.items():
    o = ours.get(k)
    print(f"{k:<24}{t:>18.1f}{(o if o else float('nan')):>14.2f}{(t / o if o else float('nan')):>9.1f}x")
PY
