#!/usr/bin/env bash
# Creates .venv-peers with the test-time peers (never runtime dependencies of Sunlit):
#   OpenCV (HOG parity, cv2.rgbd.registerDepth), py-motmetrics (tracking metrics) and rosbags (reads and writes
#   ROS 1 bags and ROS 2 MCAP bags: the bag parity tests), mcap + mcap-ros2-support (Foxglove's MCAP reader, decoding
#   Sunlit's MCAP files from their embedded ros2msg schemas: the rosbag2 tests).
# Usage: bash scripts/setup-peers.sh     (idempotent; prints the venv's python path)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="${SUNLIT_PEERS_VENV:-$root/.venv-peers}"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
  "numpy<3" "opencv-contrib-python-headless>=4.8,<5" "motmetrics>=1.4" "pandas" "rosbags>=0.10" \
  "mcap>=1.1" "mcap-ros2-support>=0.5"
"$venv/bin/python" -c "import cv2, motmetrics, rosbags, mcap, mcap_ros2; print('peers ok: opencv', cv2.__version__, 'motmetrics', motmetrics.__version__, 'rosbags, mcap')" >&2
echo "$venv/bin/python"
