// Sunlit's libfreenect2 stand-in: Freenect2, Freenect2Device and Freenect2Replay with the names, types and
// signatures of libfreenect2's public libfreenect2.hpp (master, 0.2.x).
#ifndef LIBFREENECT2_HPP_
#define LIBFREENECT2_HPP_
#include <libfreenect2/config.h>
#include <libfreenect2/frame_listener.hpp>
#include <libfreenect2/packet_pipeline.h>
#include <libfreenect2/color_settings.h>
#include <libfreenect2/led_settings.h>
#include <string>
#include <vector>

namespace libfreenect2 {

class LIBFREENECT2_API Freenect2Device {
 public:
  static const unsigned int VendorId = 0x045E;
  static const unsigned int ProductId = 0x02D8;
  static const unsigned int ProductIdPreview = 0x02C4;

  // Pinhole of the colour camera (pixels) and the depth -> colour mapping's terms (not a rigid pose).
  struct ColorCameraParams {
    float fx, fy, cx, cy;
    float shift_d, shift_m;
    float mx_x3y0, mx_x0y3, mx_x2y1, mx_x1y2, mx_x2y0, mx_x0y2, mx_x1y1, mx_x1y0, mx_x0y1, mx_x0y0;
    float my_x3y0, my_x0y3, my_x2y1, my_x1y2, my_x2y0, my_x0y2, my_x1y1, my_x1y0, my_x0y1, my_x0y0;
  };

  // Pinhole (pixels) and Brown-Conrady distortion of the IR / depth camera.
  struct IrCameraParams {
    float fx, fy, cx, cy;
    float k1, k2, k3, p1, p2;
  };

  // Depth processing: clipping range in metres and the two filters (defaults 0.5, 4.5, true, true).
  struct Config {
    float MinDepth;
    float MaxDepth;
    bool EnableBilateralFilter;
    bool EnableEdgeAwareFilter;
    LIBFREENECT2_API Config();
  };

  virtual ~Freenect2Device();

  virtual std::string getSerialNumber() = 0;
  virtual std::string getFirmwareVersion() = 0;
  virtual ColorCameraParams getColorCameraParams() = 0;
  virtual IrCameraParams getIrCameraParams() = 0;
  virtual void setColorCameraParams(const ColorCameraParams &params) = 0;
  virtual void setIrCameraParams(const IrCameraParams &params) = 0;
  virtual void setConfiguration(const Config &config) = 0;
  virtual void setColorFrameListener(FrameListener *rgb_frame_listener) = 0;
  virtual void setIrAndDepthFrameListener(FrameListener *ir_frame_listener) = 0;
  virtual void setColorAutoExposure(float exposure_compensation = 0) = 0;
  virtual void setColorSemiAutoExposure(float pseudo_exposure_time_ms) = 0;
  virtual void setColorManualExposure(float integration_time_ms, float analog_gain) = 0;
  virtual void setColorSetting(ColorSettingCommandType cmd, uint32_t value) = 0;
  virtual void setColorSetting(ColorSettingCommandType cmd, float value) = 0;
  virtual uint32_t getColorSetting(ColorSettingCommandType cmd) = 0;
  virtual float getColorSettingFloat(ColorSettingCommandType cmd) = 0;
  virtual void setLedStatus(LedSettings led) = 0;
  // true when streaming started / stopped / the device closed
  virtual bool start() = 0;
  virtual bool startStreams(bool rgb, bool depth) = 0;
  virtual bool stop() = 0;
  virtual bool close() = 0;
};

class Freenect2Impl;

// The context owns the devices it opens (deleted with it) and every pipeline handed to openDevice, also when
// opening fails.
class LIBFREENECT2_API Freenect2 {
 public:
  Freenect2(void *usb_context = 0);
  virtual ~Freenect2();
  int enumerateDevices();
  std::string getDeviceSerialNumber(int idx);
  std::string getDefaultDeviceSerialNumber();
  Freenect2Device *openDevice(int idx);
  Freenect2Device *openDevice(int idx, const PacketPipeline *factory);
  Freenect2Device *openDevice(const std::string &serial);
  Freenect2Device *openDevice(const std::string &serial, const PacketPipeline *factory);
  Freenect2Device *openDefaultDevice();
  Freenect2Device *openDefaultDevice(const PacketPipeline *factory);

 private:
  Freenect2Impl *impl_;
  Freenect2(const Freenect2 &);
  Freenect2 &operator=(const Freenect2 &);
};

class Freenect2ReplayImpl;

// Replays stored frames as a device (the stand-in opens none: it has no frame files).
class LIBFREENECT2_API Freenect2Replay {
 public:
  Freenect2Replay();
  virtual ~Freenect2Replay();
  Freenect2Device *openDevice(const std::vector<std::string> &frame_filenames);
  Freenect2Device *openDevice(const std::vector<std::string> &frame_filenames, const PacketPipeline *factory);

 private:
  Freenect2ReplayImpl *impl_;
  Freenect2Replay(const Freenect2Replay &);
  Freenect2Replay &operator=(const Freenect2Replay &);
};

}  // namespace libfreenect2
#endif
