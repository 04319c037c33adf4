#!/usr/bin/env bash
# Builds the DDS interop test peers (test-time only, never part of Sunlit): a ROS 2 camera + output listener on
# Fast DDS and one on Cyclone DDS, both from crates/sunlit/tests/dds_peers/ (ros2_msgs.idl through each stack's own
# IDL compiler: fastddsgen, idlc). Debian packages: libfastrtps-dev libfastcdr-dev fastddsgen (Fast DDS 2.9),
# cyclonedds-dev cyclonedds-tools (Cyclone DDS 0.10), g++; installed with apt-get when missing and run as root.
#   bash scripts/setup-dds-peers.sh      (idempotent; prints the folder holding peer_fastdds and peer_cyclone)
# Output: ${SUNLIT_DDS_PEERS:-target/dds-peers}. The test: crates/sunlit/tests/dds_interop.rs.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
src="$root/crates/sunlit/tests/dds_peers"
out="${SUNLIT_DDS_PEERS:-$root/target/dds-peers}"
pkgs=(libfastrtps-dev libfastcdr-dev fastddsgen cyclonedds-dev cyclonedds-tools g++)
missing=()
for p in "${pkgs[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then
    echo "installing ${missing[*]}" >&2
    apt-get update -qq >&2
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
  else
    echo "missing Debian packages: ${missing[*]} (sudo apt-get install ${missing[*]})" >&2
    exit 1
  fi
fi
mkdir -p "$out/fastdds" "$out/cyclone"
newer() { # true when $1 is missing or older than any source
  [ ! -x "$1" ] && return 0
  for f in "$src"/*; do [ "$f" -nt "$1" ] && return 0; done
  return 1
}
if newer "$out/peer_fastdds"; then
  (cd "$out/fastdds" && fastddsgen -replace "$src/ros2_msgs.idl" >/dev/null 2>&1 || fastddsgen -replace "$src/ros2_msgs.idl" >&2)
  g++ -std=c++17 -O2 -I"$out/fastdds" -I"$src" "$src/peer_fastdds.cpp" "$out/fastdds/ros2_msgs.cxx" \
    "$out/fastdds/ros2_msgsPubSubTypes.cxx" -lfastrtps -lfastcdr -lpthread -o "$out/peer_fastdds"
fi
if newer "$out/peer_cyclone"; then
  (cd "$out/cyclone" && idlc "$src/ros2_msgs.idl" >&2)
  gcc -O2 -c "$out/cyclone/ros2_msgs.c" -o "$out/cyclone/ros2_msgs.o"
  g++ -std=c++17 -O2 -I"$out/cyclone" -I"$src" "$src/peer_cyclone.cpp" "$out/cyclone/ros2_msgs.o" -lddsc -lpthread \
    -o "$out/peer_cyclone"
fi
echo "dds peers ok: Fast DDS $(dpkg-query -W -f='${Version}' libfastrtps-dev), Cyclone DDS $(dpkg-query -W -f='${Version}' cyclonedds-dev)" >&2
echo "$out"
