#!/usr/bin/env bash
# liblinear (PyPI `liblinear-official`) and Sunlit's solver on the same 4000 x 3780 samples, in one run.
# PY: a Python with numpy and liblinear (default: .venv-peers). Prints both medians; the ratio is Sunlit / liblinear.
set -euo pipefail
cd "$(dirname "$0")/../../.."
PY=${PY:-.venv-peers/bin/python}
if ! "$PY" -c "import liblinear.liblinearutil" 2>/dev/null; then
  echo "SKIP: $PY cannot import liblinear (pip install liblinear-official)"; exit 0
fi
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
uptime
"$PY" crates/sunlit-train/benches/svm_peer.py "$tmp/svm" 5
SUNLIT_SVM_DATA="$tmp/svm" cargo bench -q -p sunlit-train --bench svm 2>&1 | grep -E "train|squared|hinge"
uptime
