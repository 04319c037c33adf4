// A plain C API over libfreenect2 (C++), for sunlit-io's `kinect2` module (feature `freenect2`).
//
// Written against libfreenect2's public headers (master / 0.2.x: Freenect2, Freenect2Device, SyncMultiFrameListener,
// PacketPipeline, Logger). No C++ exception or object crosses this boundary: every call returns a status code and,
// on failure, a message in the caller's buffer. Frames are not copied here: sl_fn2_wait hands out views of
// libfreenect2's buffers, valid until sl_fn2_release, and the Rust side converts them.
// Ownership as libfreenect2 documents it: openDevice takes the pipeline (freed also when opening fails), the
// Freenect2 context deletes the devices it opened when it is destroyed, setGlobalLogger takes the logger, and the
// frames of waitForNewFrame belong to the caller until release().

#include <libfreenect2/config.h>
#include <libfreenect2/frame_listener_impl.h>
#include <libfreenect2/libfreenect2.hpp>
#include <libfreenect2/logger.h>
#include <libfreenect2/packet_pipeline.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

namespace {

enum Status {
  SL_FN2_OK = 0,
  SL_FN2_NO_DEVICE = 1,
  SL_FN2_OPEN_FAILED = 2,
  SL_FN2_PIPELINE_UNAVAILABLE = 3,
  SL_FN2_START_FAILED = 4,
  SL_FN2_TIMEOUT = 5,
  SL_FN2_BAD_ARGUMENT = 6,
  SL_FN2_EXCEPTION = 7,
};

enum PipelineChoice { SL_FN2_CPU = 0, SL_FN2_OPENGL = 1, SL_FN2_OPENCL = 2, SL_FN2_CUDA = 3 };

void set_err(char *err, size_t len, const std::string &msg) {
  if (err && len > 0) {
    std::snprintf(err, len, "%s", msg.c_str());
  }
}

// nullptr when libfreenect2 was built without that pipeline (its config.h says which).
libfreenect2::PacketPipeline *make_pipeline(int choice) {
  switch (choice) {
    case SL_FN2_CPU:
      return new libfreenect2::CpuPacketPipeline();
#ifdef LIBFREENECT2_WITH_OPENGL_SUPPORT
    case SL_FN2_OPENGL:
      return new libfreenect2::OpenGLPacketPipeline();
#endif
#ifdef LIBFREENECT2_WITH_OPENCL_SUPPORT
    case SL_FN2_OPENCL:
      return new libfreenect2::OpenCLPacketPipeline();
#endif
#ifdef LIBFREENECT2_WITH_CUDA_SUPPORT
    case SL_FN2_CUDA:
      return new libfreenect2::CudaPacketPipeline();
#endif
    default:
      return nullptr;
  }
}

}  // namespace

struct sl_fn2_device {
  libfreenect2::Freenect2 context;
  libfreenect2::Freenect2Device *device = nullptr;
  libfreenect2::SyncMultiFrameListener *listener = nullptr;
  libfreenect2::FrameMap frames;
  bool holding = false;
  std::string serial;
};

extern "C" {

struct sl_fn2_image {
  size_t width, height, bytes_per_pixel;
  const unsigned char *data;
  uint32_t timestamp;  // device clock; 0.125 ms a tick as measured (libfreenect2 issue #849), "roughly 0.1 ms" in its header
  uint32_t sequence;
  uint32_t status;  // libfreenect2::Frame::status: 0 if ok (its GPU pipelines mark a failed decode 1 and still deliver)
  int format;  // libfreenect2::Frame::Format
};

struct sl_fn2_frameset {
  sl_fn2_image color, ir, depth;
};

struct sl_fn2_ir_params {
  float fx, fy, cx, cy, k1, k2, k3, p1, p2;
};

struct sl_fn2_color_params {
  float fx, fy, cx, cy, shift_d, shift_m;
  // x3y0 x0y3 x2y1 x1y2 x2y0 x0y2 x1y1 x1y0 x0y1 x0y0, as in Freenect2Device::ColorCameraParams
  float mx[10];
  float my[10];
};

static void close_device(sl_fn2_device *d) {
  if (d->holding && d->listener) {
    d->listener->release(d->frames);
    d->holding = false;
  }
  if (d->device) {
    d->device->stop();
    d->device->close();  // the Freenect2 context deletes the device object
  }
  delete d->listener;
  d->listener = nullptr;
}

// Opens the Kinect v2 with `serial` (NULL or "" = the default device), decoding depth with `pipeline`, and starts
// colour, IR and depth. On success *out owns the device (sl_fn2_close it).
int sl_fn2_open(const char *serial, int pipeline, int quiet, sl_fn2_device **out, char *err, size_t err_len) {
  if (!out) return SL_FN2_BAD_ARGUMENT;
  *out = nullptr;
  sl_fn2_device *d = nullptr;
  try {
    if (quiet) {
      libfreenect2::setGlobalLogger(libfreenect2::createConsoleLogger(libfreenect2::Logger::Warning));
    }
    d = new sl_fn2_device();
    if (d->context.enumerateDevices() == 0) {
      set_err(err, err_len, "no Kinect v2 found (is it plugged into a USB 3 port, and are the udev rules installed?)");
      delete d;
      return SL_FN2_NO_DEVICE;
    }
    d->serial = (serial && serial[0]) ? std::string(serial) : d->context.getDefaultDeviceSerialNumber();
    libfreenect2::PacketPipeline *p = make_pipeline(pipeline);
    if (!p) {
      set_err(err, err_len, "this libfreenect2 was built without that depth pipeline");
      delete d;
      return SL_FN2_PIPELINE_UNAVAILABLE;
    }
    // openDevice takes the pipeline, also when it fails
    d->device = d->context.openDevice(d->serial, p);
    if (!d->device) {
      set_err(err, err_len, "cannot open Kinect v2 " + d->serial + " (serial not connected, or in use)");
      delete d;
      return SL_FN2_OPEN_FAILED;
    }
    d->listener = new libfreenect2::SyncMultiFrameListener(
        libfreenect2::Frame::Color | libfreenect2::Frame::Ir | libfreenect2::Frame::Depth);
    d->device->setColorFrameListener(d->listener);
    d->device->setIrAndDepthFrameListener(d->listener);
    if (!d->device->start()) {
      set_err(err, err_len, "Kinect v2 " + d->serial + " would not start streaming");
      d->device->close();
      d->device = nullptr;
      close_device(d);
      delete d;
      return SL_FN2_START_FAILED;
    }
    *out = d;
    return SL_FN2_OK;
  } catch (const std::exception &e) {
    set_err(err, err_len, std::string("libfreenect2: ") + e.what());
  } catch (...) {
    set_err(err, err_len, "libfreenect2: unknown exception");
  }
  if (d) {
    close_device(d);
    delete d;
  }
  return SL_FN2_EXCEPTION;
}

// The serial number, NUL-terminated (truncated to len - 1 bytes).
int sl_fn2_serial(const sl_fn2_device *d, char *buf, size_t len) {
  if (!d || !buf || len == 0) return SL_FN2_BAD_ARGUMENT;
  std::snprintf(buf, len, "%s", d->serial.c_str());
  return SL_FN2_OK;
}

// Factory parameters, read from the device by start().
int sl_fn2_params(sl_fn2_device *d, sl_fn2_ir_params *ir, sl_fn2_color_params *color) {
  if (!d || !d->device || !ir || !color) return SL_FN2_BAD_ARGUMENT;
  try {
    libfreenect2::Freenect2Device::IrCameraParams i = d->device->getIrCameraParams();
    *ir = sl_fn2_ir_params{i.fx, i.fy, i.cx, i.cy, i.k1, i.k2, i.k3, i.p1, i.p2};
    libfreenect2::Freenect2Device::ColorCameraParams c = d->device->getColorCameraParams();
    color->fx = c.fx;
    color->fy = c.fy;
    color->cx = c.cx;
    color->cy = c.cy;
    color->shift_d = c.shift_d;
    color->shift_m = c.shift_m;
    const float mx[10] = {c.mx_x3y0, c.mx_x0y3, c.mx_x2y1, c.mx_x1y2, c.mx_x2y0,
                          c.mx_x0y2, c.mx_x1y1, c.mx_x1y0, c.mx_x0y1, c.mx_x0y0};
    const float my[10] = {c.my_x3y0, c.my_x0y3, c.my_x2y1, c.my_x1y2, c.my_x2y0,
                          c.my_x0y2, c.my_x1y1, c.my_x1y0, c.my_x0y1, c.my_x0y0};
    std::memcpy(color->mx, mx, sizeof mx);
    std::memcpy(color->my, my, sizeof my);
    return SL_FN2_OK;
  } catch (...) {
    return SL_FN2_EXCEPTION;
  }
}

static sl_fn2_image view(const libfreenect2::FrameMap &m, libfreenect2::Frame::Type t) {
  sl_fn2_image v{};
  libfreenect2::FrameMap::const_iterator it = m.find(t);
  if (it != m.end() && it->second) {
    const libfreenect2::Frame *f = it->second;
    v = sl_fn2_image{f->width,     f->height,   f->bytes_per_pixel, f->data, f->timestamp,
                     f->sequence, f->status, static_cast<int>(f->format)};
  }
  return v;
}

// Waits up to timeout_ms for the next colour + IR + depth set. On SL_FN2_OK the views stay valid until
// sl_fn2_release (a previous set still held is released first).
int sl_fn2_wait(sl_fn2_device *d, int timeout_ms, sl_fn2_frameset *out, char *err, size_t err_len) {
  if (!d || !d->listener || !out) return SL_FN2_BAD_ARGUMENT;
  try {
    if (d->holding) {
      d->listener->release(d->frames);
      d->holding = false;
    }
    if (!d->listener->waitForNewFrame(d->frames, timeout_ms)) {
      set_err(err, err_len, "no frame within " + std::to_string(timeout_ms) + " ms");
      return SL_FN2_TIMEOUT;
    }
    d->holding = true;
    out->color = view(d->frames, libfreenect2::Frame::Color);
    out->ir = view(d->frames, libfreenect2::Frame::Ir);
    out->depth = view(d->frames, libfreenect2::Frame::Depth);
    return SL_FN2_OK;
  } catch (const std::exception &e) {
    set_err(err, err_len, std::string("libfreenect2: ") + e.what());
  } catch (...) {
    set_err(err, err_len, "libfreenect2: unknown exception");
  }
  return SL_FN2_EXCEPTION;
}

// Hands the frames of the last sl_fn2_wait back to libfreenect2.
void sl_fn2_release(sl_fn2_device *d) {
  if (d && d->holding && d->listener) {
    try {
      d->listener->release(d->frames);
    } catch (...) {
    }
    d->holding = false;
  }
}

// Stops streaming and closes the device; `d` is freed.
void sl_fn2_close(sl_fn2_device *d) {
  if (!d) return;
  try {
    close_device(d);
  } catch (...) {
  }
  delete d;
}

}  // extern "C"
