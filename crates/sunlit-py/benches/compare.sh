#!/usr/bin/env bash
# Detector.detect from Python beside the Rust bench (`cargo bench -p sunlit-hog --bench detect`) and beside OpenCV's
# detectMultiScale in the same Python process, 2 threads each. Two rounds (Rust, Python, Rust, Python) so both
# sides see the machine's load alike; prints medians, Python/Rust and the OpenCV ratios. Needs .venv-peers
# (scripts/setup-peers.sh) and ../shared (or $SUNLIT_SHARED).
#   bash crates/sunlit-py/benches/compare.sh
set -euo pipefail
cd "$(dirname "$0")/../../.."
py="${SUNLIT_PEERS_PYTHON:-.venv-peers/bin/python}"
img="${SUNLIT_SHARED:-../shared}/data/opencv-reference/basketball1.png"
"$py" -m pip install --quiet --disable-pip-version-check "maturin>=1.9.4,<2"
rm -f target/wheels/sunlit-*.whl
"$py" -m maturin build --release -m crates/sunlit-py/Cargo.toml --out target/wheels >&2
"$py" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps target/wheels/sunlit-*.whl
cargo bench -p sunlit-hog --bench detect --no-run >&2
export RAYON_NUM_THREADS=2
rust=""
python=""
echo "load before: $(uptime)"
for round in 1 2; do
  rust+="$(cargo bench -p sunlit-hog --bench detect -- detect_ 2>/dev/null | grep -E 'detect_.*│' || true)"$'\n'
  python+="$("$py" crates/sunlit-py/benches/detect.py "$img")"$'\n'
done
echo "load after: $(uptime)"
"$py" - "$rust" "$python" <<'PY'
import re, statistics, sys
units = {"ns": 1e-6, "µs": 1e-3, "us": 1e-3, "ms": 1.0, "s": 1e3}
rust = {}
for line in sys.argv[1].splitlines():
    m = re.match(r"^\S+\s+(detect_\w+)\s+([\d.]+)\s*(\S+)\s*│\s*([\d.]+)\s*(\S+)\s*│\s*([\d.]+)\s*(\S+)", line)
    if m:  # divan columns: fastest, slowest, median
        rust.setdefault(m.group(1), []).append(float(m.group(6)) * units[m.group(7)])
ours, cv = {}, {}
for line in sys.argv[2].splitlines():
    if line.strip():
        k, s, c = line.split()
        ours.setdefault(k, []).append(float(s))
        cv.setdefault(k, []).append(float(c))
print(f"{'case':<22}{'Rust':>14}{'Python':>14}{'Py/Rust':>9}{'OpenCV':>14}{'CV/Rust':>9}{'CV/Py':>8}")
for k in ours:
    r, p, c = rust.get(k, [float("nan")]), ours[k], cv[k]
    fmt = lambda v: "/".join(f"{x:.1f}" for x in v)
    mr, mp, mc = statistics.median(r), statistics.median(p), statistics.median(c)
    print(f"{k:<22}{fmt(r):>14}{fmt(p):>14}{mp / mr:>8.2f}x{fmt(c):>14}{mc / mr:>8.1f}x{mc / mp:>7.1f}x")
print("(ms, median of each round: round 1 / round 2; ratios of the medians over both rounds)")
PY
