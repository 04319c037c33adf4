// Sunlit's libfreenect2 stand-in (tests only; see crates/sunlit-io/freenect2/standin/standin.cpp): the names of
// libfreenect2's generated config.h, as for a build with only the CPU pipeline (no OpenGL, OpenCL, CUDA, VAAPI,
// VideoToolbox or Tegra JPEG), C++11 threading and TurboJPEG.
#ifndef LIBFREENECT2_CONFIG_H
#define LIBFREENECT2_CONFIG_H

#define LIBFREENECT2_VERSION "0.2.1-sunlit-standin"
#define LIBFREENECT2_API_VERSION ((0 << 16) | 2)

#ifdef _MSC_VER
#define LIBFREENECT2_PACK(__Declaration__) __pragma(pack(push, 1)) __Declaration__ __pragma(pack(pop))
#else
#define LIBFREENECT2_PACK(__Declaration__) __Declaration__ __attribute__((__packed__))
#endif

#include <libfreenect2/export.h>
#define LIBFREENECT2_API LIBFREENECT2_EXPORT

#define LIBFREENECT2_WITH_TURBOJPEG_SUPPORT
#define LIBFREENECT2_THREADING_STDLIB
#define LIBFREENECT2_WITH_CXX11_SUPPORT

#endif
