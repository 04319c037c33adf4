#!/usr/bin/env bash
# Installs PCL 1.13 (Debian `libpcl-dev`, ~430 packages: never part of the default build or CI) and builds the
# test-time peer `crates/sunlit-depth/peer/pcl_people.cpp` into target/pcl-peer/pcl_people.
# The peer runs pcl::people::GroundBasedPeopleDetectionApp on clouds Sunlit writes (see the source's header).
# Usage: bash scripts/setup-pcl-peer.sh     (idempotent; prints the peer's path)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
if ! pkg-config --exists pcl_people 2>/dev/null; then
  if [ "$(id -u)" -ne 0 ]; then sudo=sudo; else sudo=; fi
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends libpcl-dev g++ pkg-config
fi
out="$root/target/pcl-peer"
mkdir -p "$out"
src="$root/crates/sunlit-depth/peer/pcl_people.cpp"
if [ ! -x "$out/pcl_people" ] || [ "$src" -nt "$out/pcl_people" ]; then
  # person_cluster.h pulls in the visualiser's headers (VTK); the people module's own libraries suffice to link.
  vtk="$(ls -d /usr/include/vtk-* 2>/dev/null | head -n1)"
  vtkver="${vtk##*/vtk-}"
  g++ -O2 -std=c++17 -DNDEBUG -I/usr/include/pcl-1.13 -I/usr/include/eigen3 ${vtk:+-I$vtk} "$src" \
    -o "$out/pcl_people.tmp" -lpcl_people -lpcl_segmentation -lpcl_filters -lpcl_sample_consensus -lpcl_search \
    -lpcl_kdtree -lpcl_octree -lpcl_features -lpcl_io -lpcl_common ${vtkver:+-lvtkCommonCore-$vtkver}
  mv "$out/pcl_people.tmp" "$out/pcl_people"
fi
echo "$out/pcl_people"
