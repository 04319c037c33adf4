#!/usr/bin/env bash
# Creates .venv-peers with the test-time peers (never runtime dependencies of Sunlit):
#   OpenCV (HOG parity, cv2.rgbd.registerDepth) and py-motmetrics (tracking metrics).
# Usage: bash scripts/setup-peers.sh     (idempotent; prints the venv's python path)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="${SUNLIT_PEERS_VENV:-$root/.venv-peers}"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
  "numpy<3" "opencv-contrib-python-headless>=4.8,<5" "motmetrics>=1.4" "pandas"
"$venv/bin/python" -c "import cv2, motmetrics; print('peers ok: opencv', cv2.__version__, 'motmetrics', motmetrics.__version__)" >&2
echo "$venv/bin/python"
