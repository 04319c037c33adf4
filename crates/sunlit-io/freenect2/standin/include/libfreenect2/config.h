// Sunlit's libfreenect2 stand-in (tests only; see crates/sunlit-io/freenect2/README.md): the CPU pipeline only, like a libfreenect2
// built without OpenGL, OpenCL and CUDA.
#ifndef SUNLIT_STANDIN_LIBFREENECT2_CONFIG_H
#define SUNLIT_STANDIN_LIBFREENECT2_CONFIG_H
#define LIBFREENECT2_VERSION "0.2.0-sunlit-standin"
#define LIBFREENECT2_API
#endif
