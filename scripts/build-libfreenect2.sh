#!/usr/bin/env bash
# Builds libfreenect2 (Kinect v2 driver, C++; not packaged in Debian) from source into PREFIX, for
# `cargo build --features freenect2`. Needs: build-essential cmake pkg-config libusb-1.0-0-dev libturbojpeg0-dev
# (optional: libglfw3-dev for the OpenGL pipeline, an OpenCL or CUDA SDK for theirs).
#   bash scripts/build-libfreenect2.sh [SRC_DIR] [PREFIX]
# SRC_DIR defaults to ~/src/libfreenect2 (cloned from GitHub when absent), PREFIX to ~/freenect2.
set -euo pipefail
src="${1:-$HOME/src/libfreenect2}"
prefix="${2:-$HOME/freenect2}"
if [ ! -d "$src" ]; then
  git clone --depth 1 https://github.com/OpenKinect/libfreenect2.git "$src"
fi
cmake -S "$src" -B "$src/build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$prefix" \
  -DBUILD_OPENNI2_DRIVER=OFF
cmake --build "$src/build" -j "$(nproc)"
cmake --install "$src/build"
cat <<MSG
libfreenect2 installed in $prefix. Next:
  sudo cp $src/platform/linux/udev/90-kinect2.rules /etc/udev/rules.d/   # then replug the Kinect
  $prefix/bin/Protonect 2>/dev/null || $src/build/bin/Protonect           # check the device (a window opens)
  PKG_CONFIG_PATH=$prefix/lib/pkgconfig cargo build --release --features freenect2
  export LD_LIBRARY_PATH=$prefix/lib                                      # libfreenect2.so at run time
MSG
