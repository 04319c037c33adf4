#!/usr/bin/env bash
# Regenerates every OpenCV golden the tests read from ../shared/data/opencv-reference (the generators are in
# scripts/goldens/), with the peers' Python (scripts/setup-peers.sh) or $PYTHON:
#   bash scripts/regenerate-goldens.sh OUT_DIR       writes them to OUT_DIR
#   bash scripts/regenerate-goldens.sh --check       regenerates into a temporary folder and compares with ../shared
# The chessboard stereo golden was made with OpenCV 4.10 and only that version reproduces it exactly (see
# gen_chessboard_calibration_reference.py); the check compares it when the versions agree.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
shared="${SUNLIT_SHARED:-$root/../shared}"
py="${PYTHON:-${SUNLIT_PEERS_PYTHON:-$root/.venv-peers/bin/python}}"
check=0
if [ "${1:-}" = "--check" ]; then
  check=1
  out="$(mktemp -d "${TMPDIR:-/tmp}/sunlit-goldens.XXXXXX")"
  trap 'rm -rf "$out"' EXIT
else
  out="${1:?usage: regenerate-goldens.sh OUT_DIR | --check}"
fi
g="$root/scripts/goldens"
"$py" -c 'import cv2; print("OpenCV", cv2.__version__)' >&2
"$py" "$g/gen_hog_descriptor_reference.py" "$out" "$shared/data"
"$py" "$g/gen_chessboard_calibration_reference.py" "$out" "$shared/data"
"$py" "$g/gen_hog_detect_reference.py" "$out" "$shared/data/opencv-samples" > /dev/null
if [ "$check" = 1 ]; then
  "$py" "$g/compare_goldens.py" "$out" "$shared/data/opencv-reference"
else
  echo "goldens written to $out" >&2
fi
