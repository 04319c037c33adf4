#!/usr/bin/env bash
# Scoring a MOT results file end to end (read both files, match, all metrics): py-motmetrics vs `sunlit eval`,
# same files, same run. Usage: bash crates/sunlit-eval/benches/compare.sh [FRAMES=10000] [PEOPLE=20] [RUNS=3]
# Ours also computes the frame metrics and curves. The machine is shared: the load is printed before and after.
set -euo pipefail
cd "$(dirname "$0")/../../.."
frames=${1:-10000} people=${2:-20} runs=${3:-3}
py=${SUNLIT_PEERS_PYTHON:-.venv-peers/bin/python}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cargo build --release -q -p sunlit
uptime
"$py" crates/sunlit-eval/benches/peers/mot_timing.py "$dir" "$frames" "$people" "$runs" | tee "$dir/peer.txt"
times=()
for _ in $(seq "$runs"); do
  t0=$(date +%s%N)
  ./target/release/sunlit eval --gt "$dir/gt.txt" --pred "$dir/res.txt" > "$dir/ours.txt"
  t1=$(date +%s%N)
  times+=($(( (t1 - t0) / 1000000 )))
done
ours=$(printf '%s\n' "${times[@]}" | sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
peer=$(awk '/peer_median_ms/ {print $2}' "$dir/peer.txt")
grep -o 'MOTA [0-9.-]* MOTP [0-9.]* IDF1 [0-9.]* IDsw [0-9]*' "$dir/ours.txt" | sed 's/^/ours /'
echo "frames $frames x people $people: py-motmetrics ${peer} ms, sunlit eval ${ours} ms (median of $runs), ratio $(awk -v p="$peer" -v o="$ours" 'BEGIN {printf "%.1f", p / o}')x"
uptime
