#!/usr/bin/env bash
# Installs Sunlit's libfreenect2 stand-in as if it were libfreenect2 (shared library, headers, freenect2.pc) into
# PREFIX, to check the build's pkg-config / FREENECT2_DIR path and dynamic linking without the real library:
#   bash scripts/standin-freenect2-prefix.sh /tmp/fakefn2
#   PKG_CONFIG_PATH=/tmp/fakefn2/lib/pkgconfig cargo build -p sunlit --features freenect2
#   LD_LIBRARY_PATH=/tmp/fakefn2/lib target/debug/sunlit record --device kinect2 --frames 2 /tmp/k2
set -euo pipefail
prefix="${1:?usage: $0 PREFIX}"
src="$(cd "$(dirname "$0")/../crates/sunlit-io/freenect2/standin" && pwd)"
mkdir -p "$prefix/include" "$prefix/lib/pkgconfig"
cp -r "$src/include/libfreenect2" "$prefix/include/"
g++ -std=c++11 -O2 -fPIC -shared -pthread -I"$src/include" "$src/standin.cpp" \
  -o "$prefix/lib/libfreenect2.so.0.2" -Wl,-soname,libfreenect2.so.0.2
ln -sf libfreenect2.so.0.2 "$prefix/lib/libfreenect2.so"
cat > "$prefix/lib/pkgconfig/freenect2.pc" <<PC
prefix=$prefix
libdir=\${prefix}/lib
includedir=\${prefix}/include

Name: freenect2
Description: Sunlit's libfreenect2 stand-in (a fake Kinect v2), shaped like a libfreenect2 install
Version: 0.2.0
Cflags: -I\${includedir}
Libs: -L\${libdir} -lfreenect2
PC
echo "stand-in installed as libfreenect2 in $prefix"
