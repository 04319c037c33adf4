// Sunlit's libfreenect2 stand-in: the public Frame / FrameListener declarations, as documented for libfreenect2 0.2.
#ifndef SUNLIT_STANDIN_LIBFREENECT2_FRAME_LISTENER_HPP
#define SUNLIT_STANDIN_LIBFREENECT2_FRAME_LISTENER_HPP
#include <libfreenect2/config.h>
#include <cstddef>
#include <cstdint>

namespace libfreenect2 {

class LIBFREENECT2_API Frame {
 public:
  enum Type { Color = 1, Ir = 2, Depth = 4 };
  enum Format { Invalid = 0, Raw = 1, Float = 2, BGRX = 4, RGBX = 5, Gray = 6 };

  size_t width;
  size_t height;
  size_t bytes_per_pixel;
  unsigned char *data;
  uint32_t timestamp;  // units of 0.125 ms
  uint32_t sequence;
  float exposure;
  float gain;
  float gamma;
  uint32_t status;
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
