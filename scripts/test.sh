#!/usr/bin/env bash
# The README's test command: the whole test suite, with the Python peers when they can be installed.
#   bash scripts/test.sh [extra cargo test args]
# Peer parity tests (OpenCV, py-motmetrics, rosbags) need .venv-peers (scripts/setup-peers.sh, from PyPI).
# Tests that read ../shared or need the peers skip with a note on a fresh clone without them, and fail in CI
# (CI=true): there a failing setup-peers.sh fails the run. Skipped tests are counted and listed at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
in_ci() { [ -n "${CI:-}" ] && [ "${CI:-}" != "false" ]; }
skip_log="$(mktemp "${TMPDIR:-/tmp}/sunlit-skips.XXXXXX")"
export SUNLIT_SKIP_LOG="$skip_log"
report_skips() {
  local n
  n="$(sort -u "$skip_log" | grep -c . || true)"
  if [ "$n" -gt 0 ]; then
    echo "SKIPPED: $n test(s) did not run (they passed as 'ok' without checking anything):" >&2
    sort -u "$skip_log" | sed 's/^/  /' >&2
  else
    echo "skipped: 0 tests" >&2
  fi
  rm -f "$skip_log"
}
trap report_skips EXIT
# setup-peers.sh prints pip's errors on stderr: they are shown, not discarded
if py="$(bash scripts/setup-peers.sh | tail -n 1)" && [ -x "$py" ]; then
  export SUNLIT_PEERS_PYTHON="$py" SUNLIT_REQUIRE_PEERS=1
elif in_ci; then
  echo "error: scripts/setup-peers.sh failed; CI runs every peer test" >&2
  exit 1
else
  echo "note: Python peers unavailable; parity tests will be skipped (and listed at the end)" >&2
fi
cargo test --workspace --all-targets "$@"
# The HOG kernels again on their narrower paths (AVX2, portable), which this CPU would otherwise skip.
for simd in avx2 scalar; do
  SUNLIT_SIMD="$simd" cargo test -p sunlit-hog --all-targets "$@"
done
cargo test --workspace --doc
