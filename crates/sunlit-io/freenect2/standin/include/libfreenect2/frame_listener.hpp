// Sunlit's libfreenect2 stand-in: Frame and FrameListener with the names, types and values of libfreenect2's
// frame_listener.hpp.
#ifndef FRAME_LISTENER_HPP_
#define FRAME_LISTENER_HPP_
#include <libfreenect2/config.h>
#include <cstddef>
#include <stdint.h>

namespace libfreenect2 {

class LIBFREENECT2_API Frame {
 public:
  // Color 1920x1080 BGRX or RGBX; Ir 512x424 float 0..65535; Depth 512x424 float millimetres (<= 0, NaN, inf:
  // no measurement)
  enum Type { Color = 1, Ir = 2, Depth = 4 };
  enum Format { Invalid = 0, Raw = 1, Float = 2, BGRX = 4, RGBX = 5, Gray = 6 };

  size_t width;
  size_t height;
  size_t bytes_per_pixel;  // for Raw frames (undecoded JPEG): the buffer's size
  unsigned char *data;
  uint32_t timestamp;  // device clock; the header says "roughly or exactly 0.1 ms", measured 0.125 ms (issue #849)
  uint32_t sequence;
  float exposure;
  float gain;
  float gamma;
  uint32_t status;  // 0 if ok
  Format format;

  // With data_ == NULL the frame allocates (and frees) its own buffer.
  Frame(size_t width, size_t height, size_t bytes_per_pixel, unsigned char *data_ = NULL);
  virtual ~Frame();

 protected:
  unsigned char *rawdata;
};

class LIBFREENECT2_API FrameListener {
 public:
  virtual ~FrameListener();
  // Returns true when the listener takes ownership of the frame.
  virtual bool onNewFrame(Frame::Type type, Frame *frame) = 0;
};

}  // namespace libfreenect2
#endif
