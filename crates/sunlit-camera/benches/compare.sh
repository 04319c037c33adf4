#!/usr/bin/env bash
# Sunlit's camera benchmarks beside OpenCV's (test-time peer) in one run; medians side by side with the ratio.
# usage: bash crates/sunlit-camera/benches/compare.sh   (from the workspace root; needs .venv-peers for OpenCV)
set -euo pipefail
root="$(cd "$(dirname "$0")/../../.." && pwd)"
py="${SUNLIT_PEERS_PYTHON:-$root/.venv-peers/bin/python}"
echo "load: $(uptime)"
ours="$(cd "$root" && cargo bench -q -p sunlit-camera --bench camera 2>/dev/null)"
echo "$ours"
peer="$("$py" "$(dirname "$0")/peers/opencv_timing.py")"
echo "load: $(uptime)"
OURS="$ours" PEER="$peer" "$py" - <<'PY'
import os, re
units = {"ns": 1e-6, "µs": 1e-3, "us": 1e-3, "ms": 1.0, "s": 1000.0}
ours, group = {}, None
for line in os.environ["OURS"].splitlines():
    cells = [c.strip() for c in line.split("│")]
    m = re.match(r"^[│├╰─\s]*([\w(), ]+?)\s{2,}(\S+ \S+)$", cells[0]) if cells else None
    head = re.match(r"^[│├╰─\s]*([\w(), ]+?)\s*$", cells[0]) if cells else None
    if m and len(cells) >= 3:
        name = m.group(1).strip()
        v, u = cells[2].split()
        key = f"{group}/{name}" if name.startswith("(") and group else name
        ours[key] = float(v) * units[u]
    elif head and len(cells) >= 3 and not cells[2]:
        group = head.group(1).strip()
print(f"{'benchmark':36} {'sunlit ms':>10} {'opencv ms':>10} {'opencv/sunlit':>14}")
for line in os.environ["PEER"].splitlines():
    name, ms = line.rsplit(" ", 1)
    o = ours.get(name)
    if o is None:
        print(f"{name:36} {'?':>10} {float(ms):10.3f}")
    else:
        print(f"{name:36} {o:10.3f} {float(ms):10.3f} {float(ms) / o:13.2f}x")
PY
