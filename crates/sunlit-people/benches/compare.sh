#!/usr/bin/env bash
# Sunlit's people-stage benches beside the OpenCV peer for the one piece OpenCV has an equivalent for (the lighting
# statistics), in one run. Medians in ms; the ratio is OpenCV / Sunlit (> 1: Sunlit faster). Note the peer's
# stride-6 variant runs its Laplacian on the subsampled image (cheaper, and not the same noise estimate: Sunlit's
# 3x3 mask runs at full resolution around each sample).
#   bash crates/sunlit-people/benches/compare.sh
set -euo pipefail
cd "$(dirname "$0")/../../.."
py="${SUNLIT_PEERS_PYTHON:-.venv-peers/bin/python}"
echo "load: $(uptime)"
out="$(cargo bench -p sunlit-people --bench people 2>/dev/null)"
echo "$out"
# divan prints: name fastest │ slowest │ median │ mean │ samples │ iters
ours_med="$(echo "$out" | awk -F'│' '/lighting_measure_1920x1080/ {print $3}' | head -1 | xargs)"
echo "sunlit lighting_measure_1920x1080 median: $ours_med"
if [ -x "$py" ]; then
  peer="$("$py" crates/sunlit-people/benches/peer_lighting.py)"
  echo "$peer"
  to_ms() { awk '{v=$1; u=$2; if (u=="ns") v/=1e6; else if (u=="µs"||u=="us") v/=1e3; else if (u=="s") v*=1e3; printf "%.4f", v}'; }
  ms="$(echo "$ours_med" | to_ms)"
  echo "$peer" | while read -r name t; do
    awk -v n="$name" -v p="$t" -v s="$ms" 'BEGIN { printf "ratio %s / sunlit = %.1f (%.3f ms vs %.4f ms)\n", n, p / s, p, s }'
  done
else
  echo "peer python not found at $py (run scripts/setup-peers.sh)"
fi
echo "load after: $(uptime)"
