#!/usr/bin/env bash
# Installs PCL 1.13 (Debian `libpcl-dev`, ~430 packages: never part of the default build or CI) and builds the
# test-time peer `crates/sunlit-depth/peer/pcl_people.cpp` into target/pcl-peer/pcl_people.
# The peer runs pcl::people::GroundBasedPeopleDetectionApp on clouds Sunlit writes (see the source's header).
# Usage: bash scripts/setup-pcl-peer.sh     (idempotent; prints the peer's path)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
if ! pkg-config --exists pcl_people-1.13 2>/dev/null; then
  if [ "$(id -u)" -ne 0 ]; then sudo=sudo; else sudo=; fi
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends libpcl-dev g++ pkg-config
fi
out="$root/target/pcl-peer"
mkdir -p "$out"
src="$root/crates/sunlit-depth/peer/pcl_people.cpp"
if [ ! -x "$out/pcl_people" ] || [ "$src" -nt "$out/pcl_people" ]; then
  # PCL's .pc files name VTK/Qt include paths the people module does not need; take only what it uses.
  flags="$(pkg-config --cflags pcl_people-1.13 pcl_io-1.13 pcl_segmentation-1.13 2>/dev/null || true)"
  libs="$(pkg-config --libs pcl_people-1.13 pcl_io-1.13 2>/dev/null || echo -lpcl_people -lpcl_io -lpcl_common)"
  inc="$(ls -d /usr/include/pcl-1.13 2>/dev/null || true)"
  g++ -O2 -std=c++17 -DNDEBUG ${inc:+-I$inc} -I/usr/include/eigen3 $flags "$src" -o "$out/pcl_people.tmp" \
    $libs -lpcl_people -lpcl_segmentation -lpcl_filters -lpcl_sample_consensus -lpcl_search -lpcl_kdtree \
    -lpcl_octree -lpcl_features -lpcl_io -lpcl_common -lboost_system
  mv "$out/pcl_people.tmp" "$out/pcl_people"
fi
echo "$out/pcl_people"
