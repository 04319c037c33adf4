#!/usr/bin/env bash
# Registration speed beside OpenCV's cv2.rgbd.registerDepth on the same 512x424 frame → 1920x1080, in one run.
#   bash crates/sunlit-register/benches/compare.sh [REPEATS]
# Prints the load, then per case the median thread-CPU time of Sunlit and of OpenCV (one thread each) and the ratio,
# then divan's wall-clock table. On a shared machine wall time is mostly waiting: quote the CPU figures and the load.
set -euo pipefail
cd "$(dirname "$0")/../../.."
repeats="${1:-30}"
py="${SUNLIT_PEERS_PYTHON:-.venv-peers/bin/python}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
echo "load: $(uptime)"
bin="$(cargo bench -p sunlit-register --bench register --no-run 2>&1 | sed -n 's/.*Executable .*(\(.*\))/\1/p' | tail -n 1)"
SUNLIT_BENCH_DUMP="$tmp" SUNLIT_BENCH_CPU=1 "$bin" | tee "$tmp/ours.txt"
peer() { "$py" crates/sunlit-register/tests/peers/register_depth.py "$tmp/params_$1.json" "$tmp/depth.u16" "$tmp/out_$1.u16" "$repeats"; }
peer nodist | tee "$tmp/cv_nodist.txt"
peer dist | tee "$tmp/cv_dist.txt"
ours() { awk -v n="$1" '$1 == "cpu_median_ms" && $2 == n { print $3 }' "$tmp/ours.txt"; }
cv() { awk '$1 == "cpu_median_ms" { print $2 }' "$tmp/cv_$1.txt"; }
echo
echo "case (one thread, CPU time)                 Sunlit ms   registerDepth ms   ratio"
for c in "opencv_mode_no_distortion nodist" "opencv_mode_color_distortion dist"; do
  set -- $c
  a="$(ours "$1")"; b="$(cv "$2")"
  awk -v n="$1" -v a="$a" -v b="$b" 'BEGIN { printf "%-44s %8.3f   %16.3f   %5.1fx\n", n, a, b, b / a }'
done
echo "load: $(uptime)"
echo
"$bin" --bench --sample-count 50
