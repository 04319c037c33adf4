#!/usr/bin/env bash
# Sunlit's calibration benchmarks beside OpenCV's on the same inputs, in one run. Prints the load first: the machine
# is shared, so compare ratios from the same run only.
set -euo pipefail
root="$(cd "$(dirname "$0")/../../.." && pwd)"
py="${SUNLIT_PEERS_PYTHON:-$root/.venv-peers/bin/python}"
shared="${SUNLIT_SHARED:-$root/../shared}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
uptime
cd "$root"
cargo run -q --release -p sunlit-calib --example write_synthetic -- "$tmp"
echo "== OpenCV $("$py" -c 'import cv2; print(cv2.__version__)') =="
"$py" crates/sunlit-calib/benches/peers/opencv_calib.py "$shared/data/opencv-samples" "$tmp"
echo "== Sunlit (divan; median column) =="
cargo bench -q -p sunlit-calib --bench calib
uptime
