#!/usr/bin/env bash
# The README's test command: the whole test suite, with the Python peers when they can be installed.
#   bash scripts/test.sh [extra cargo test args]
# Peer parity tests (OpenCV, py-motmetrics) need .venv-peers (scripts/setup-peers.sh, from PyPI).
# Tests that read ../shared skip with a note on a fresh clone without it, and fail in CI (CI=true).
set -euo pipefail
cd "$(dirname "$0")/.."
if py="$(bash scripts/setup-peers.sh 2>/dev/null | tail -n 1)" && [ -x "$py" ]; then
  export SUNLIT_PEERS_PYTHON="$py" SUNLIT_REQUIRE_PEERS=1
else
  echo "note: Python peers unavailable; parity tests will be skipped" >&2
fi
cargo test --workspace --all-targets "$@"
# The HOG kernels again on their narrower paths (AVX2, portable), which this CPU would otherwise skip.
for simd in avx2 scalar; do
  SUNLIT_SIMD="$simd" cargo test -p sunlit-hog --all-targets "$@"
done
cargo test --workspace --doc
