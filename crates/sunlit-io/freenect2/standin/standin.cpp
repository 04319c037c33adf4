// Sunlit's libfreenect2 stand-in: a fake Kinect v2 behind libfreenect2's public API, so the `freenect2` feature
// builds and its FFI path (shim.cpp, the Rust conversions) runs in CI without the library or a device. Written
// from the API's documentation, not from libfreenect2's source; it models what the shim relies on:
// enumeration, opening by serial (openDevice takes ownership of the pipeline, also on failure), listeners fed
// from a device thread (a listener returning true owns the frame), waitForNewFrame with a timeout, release,
// factory parameters, stop / close, and the context deleting the devices it opened.
//
// The headers in include/ declare the names, types and signatures of libfreenect2's public headers (checked
// against its master branch); what the shim does not use is implemented only as far as a caller could observe
// (settings are stored and read back, the replay context opens nothing).
//
// Devices: SUNLIT_FREENECT2_STANDIN_DEVICES of them (default 3), serials STANDIN00001, STANDIN00002, ...; the second
// stops delivering after 3 frame sets (to test timeouts); the third marks the IR and depth frames of every odd
// sequence failed (status 1), as libfreenect2's OpenCL / CUDA pipelines do when decoding a packet fails. Frames every 33 ms, deterministic in (x, y, sequence);
// the formulas are repeated in sunlit-io's `kinect2` tests:
//   depth (float mm, 512x424): 500.25 + x + 2y + seq; column 0 NaN, 1 +inf, 2 -5, 3 70000
//   IR (float, 512x424):       128x + y + 0.6;        column 0 -3, 1 NaN, 2 1e6, 3 65535.4
//   colour (BGRX, 1920x1080):  B = x, G = y, R = x + y + seq (mod 256), X = 255
// Timestamps (0.125 ms units) start 400 ticks before the 32-bit wrap and advance 267 per set.

#include <libfreenect2/frame_listener_impl.h>
#include <libfreenect2/libfreenect2.hpp>
#include <libfreenect2/logger.h>
#include <libfreenect2/packet_pipeline.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <cctype>
#include <limits>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

namespace libfreenect2 {

Frame::Frame(size_t width_, size_t height_, size_t bytes_per_pixel_, unsigned char *data_)
    : width(width_), height(height_), bytes_per_pixel(bytes_per_pixel_), data(data_), timestamp(0), sequence(0),
      exposure(0), gain(0), gamma(0), status(0), format(Invalid), rawdata(NULL) {
  if (!data) {
    rawdata = new unsigned char[width * height * bytes_per_pixel];
    data = rawdata;
  }
}
Frame::~Frame() { delete[] rawdata; }

FrameListener::~FrameListener() {}

class SyncMultiFrameListenerImpl {
 public:
  unsigned int types;
  std::mutex mutex;
  std::condition_variable cond;
  FrameMap next;
  bool ready() const {
    unsigned int have = 0;
    for (FrameMap::const_iterator it = next.begin(); it != next.end(); ++it) have |= it->first;
    return have == types;
  }
};

SyncMultiFrameListener::SyncMultiFrameListener(unsigned int frame_types) : impl_(new SyncMultiFrameListenerImpl) {
  impl_->types = frame_types;
}
SyncMultiFrameListener::~SyncMultiFrameListener() {
  for (FrameMap::iterator it = impl_->next.begin(); it != impl_->next.end(); ++it) delete it->second;
  delete impl_;
}
bool SyncMultiFrameListener::hasNewFrame() const {
  std::lock_guard<std::mutex> l(impl_->mutex);
  return impl_->ready();
}
bool SyncMultiFrameListener::waitForNewFrame(FrameMap &frame, int milliseconds) {
  std::unique_lock<std::mutex> l(impl_->mutex);
  if (!impl_->cond.wait_for(l, std::chrono::milliseconds(milliseconds), [this] { return impl_->ready(); }))
    return false;
  frame.swap(impl_->next);
  impl_->next.clear();
  return true;
}
void SyncMultiFrameListener::waitForNewFrame(FrameMap &frame) {
  std::unique_lock<std::mutex> l(impl_->mutex);
  impl_->cond.wait(l, [this] { return impl_->ready(); });
  frame.swap(impl_->next);
  impl_->next.clear();
}
void SyncMultiFrameListener::release(FrameMap &frame) {
  for (FrameMap::iterator it = frame.begin(); it != frame.end(); ++it) delete it->second;
  frame.clear();
}
bool SyncMultiFrameListener::onNewFrame(Frame::Type type, Frame *frame) {
  if (!(impl_->types & type)) return false;
  {
    std::lock_guard<std::mutex> l(impl_->mutex);
    FrameMap::iterator it = impl_->next.find(type);
    if (it != impl_->next.end()) delete it->second;  // an unclaimed older frame is dropped
    impl_->next[type] = frame;
  }
  impl_->cond.notify_all();
  return true;
}

PacketPipeline::PacketPipeline() : comp_(NULL) {}
PacketPipeline::~PacketPipeline() {}
CpuPacketPipeline::CpuPacketPipeline() {}
CpuPacketPipeline::~CpuPacketPipeline() {}

Logger::~Logger() {}
Logger::Level Logger::level() const { return level_; }

namespace {

class ConsoleLogger : public Logger {
 public:
  explicit ConsoleLogger(Level l) { level_ = l; }
  void log(Level l, const std::string &message) {
    if (l <= level_) std::cerr << "[standin] " << message << std::endl;
  }
};

Logger *global_logger = NULL;

const int kIrW = 512, kIrH = 424, kColorW = 1920, kColorH = 1080;

class StandinDevice : public Freenect2Device {
 public:
  StandinDevice(const std::string &serial, int stall_after, bool fail_odd, const PacketPipeline *pipeline)
      : serial_(serial), stall_after_(stall_after), fail_odd_(fail_odd), pipeline_(pipeline), color_(NULL),
        ir_depth_(NULL), has_color_params_(false), has_ir_params_(false), running_(false) {}
  ~StandinDevice() {
    close();
    delete pipeline_;
  }
  std::string getSerialNumber() { return serial_; }
  std::string getFirmwareVersion() { return "2.3.3913.0.7;standin"; }
  ColorCameraParams getColorCameraParams() {
    if (has_color_params_) return color_params_;
    ColorCameraParams c = {1081.37f, 1081.37f, 959.5f, 539.5f, 863.0f, 52.0f,
                           // mx
                           0.000449f, 0.000507f, 0.000312f, 0.000409f, 0.000643f, 0.000195f, 0.000224f, 0.633f,
                           0.0045f, 0.1368f,
                           // my
                           0.000351f, 0.000425f, 0.000461f, 0.000276f, 0.000126f, 0.000557f, 0.000686f, 0.0043f,
                           0.6318f, 0.0154f};
    return c;
  }
  IrCameraParams getIrCameraParams() {
    if (has_ir_params_) return ir_params_;
    IrCameraParams p = {365.456f, 365.456f, 254.878f, 205.395f, 0.0905474f, -0.26819f, 0.0950862f, 0.0f, 0.0f};
    return p;
  }
  void setColorCameraParams(const ColorCameraParams &p) {
    color_params_ = p;
    has_color_params_ = true;
  }
  void setIrCameraParams(const IrCameraParams &p) {
    ir_params_ = p;
    has_ir_params_ = true;
  }
  void setConfiguration(const Config &c) { config_ = c; }
  void setColorAutoExposure(float exposure_compensation) {
    settings_[COLOR_SETTING_SET_EXPOSURE_COMPENSATION] = exposure_compensation;
  }
  void setColorSemiAutoExposure(float pseudo_exposure_time_ms) {
    settings_[COLOR_SETTING_SET_EXPOSURE_TIME_MS] = pseudo_exposure_time_ms;
  }
  void setColorManualExposure(float integration_time_ms, float analog_gain) {
    settings_[COLOR_SETTING_SET_INTEGRATION_TIME] = integration_time_ms;
    settings_[COLOR_SETTING_SET_ANALOG_GAIN] = analog_gain;
  }
  void setColorSetting(ColorSettingCommandType cmd, uint32_t value) { settings_[cmd] = static_cast<float>(value); }
  void setColorSetting(ColorSettingCommandType cmd, float value) { settings_[cmd] = value; }
  uint32_t getColorSetting(ColorSettingCommandType cmd) { return static_cast<uint32_t>(getColorSettingFloat(cmd)); }
  float getColorSettingFloat(ColorSettingCommandType cmd) {
    std::map<int, float>::const_iterator it = settings_.find(cmd);
    return it == settings_.end() ? 0.0f : it->second;
  }
  void setLedStatus(LedSettings led) { leds_[led.LedId % 2] = led; }
  void setColorFrameListener(FrameListener *l) { color_ = l; }
  void setIrAndDepthFrameListener(FrameListener *l) { ir_depth_ = l; }
  bool start() { return startStreams(true, true); }
  bool startStreams(bool rgb, bool depth) {
    if (running_) return true;
    running_ = true;
    thread_ = std::thread([this, rgb, depth] { produce(rgb, depth); });
    return true;
  }
  bool stop() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
    return true;
  }
  bool close() { return stop(); }

 private:
  void deliver(FrameListener *l, Frame::Type t, Frame *f) {
    if (!l || !l->onNewFrame(t, f)) delete f;
  }
  void produce(bool rgb, bool depth) {
    uint32_t seq = 0;
    uint32_t ts = std::numeric_limits<uint32_t>::max() - 400u;
    while (running_) {
      if (stall_after_ < 0 || static_cast<int>(seq) < stall_after_) {
        if (depth) {
          Frame *d = new Frame(kIrW, kIrH, 4);
          Frame *ir = new Frame(kIrW, kIrH, 4);
          float *dv = reinterpret_cast<float *>(d->data);
          float *iv = reinterpret_cast<float *>(ir->data);
          for (int y = 0; y < kIrH; ++y) {
            for (int x = 0; x < kIrW; ++x) {
              float dd = 500.25f + x + 2.0f * y + seq;
              float ii = 128.0f * x + y + 0.6f;
              switch (x) {
                case 0: dd = std::numeric_limits<float>::quiet_NaN(); ii = -3.0f; break;
                case 1: dd = std::numeric_limits<float>::infinity(); ii = std::numeric_limits<float>::quiet_NaN(); break;
                case 2: dd = -5.0f; ii = 1e6f; break;
                case 3: dd = 70000.0f; ii = 65535.4f; break;
                default: break;
              }
              dv[y * kIrW + x] = dd;
              iv[y * kIrW + x] = ii;
            }
          }
          d->format = ir->format = Frame::Float;
          if (fail_odd_ && seq % 2 == 1) d->status = ir->status = 1;
          d->timestamp = ir->timestamp = ts;
          d->sequence = ir->sequence = seq;
          deliver(ir_depth_, Frame::Ir, ir);
          deliver(ir_depth_, Frame::Depth, d);
        }
        if (rgb) {
          Frame *c = new Frame(kColorW, kColorH, 4);
          for (int y = 0; y < kColorH; ++y) {
            unsigned char *row = c->data + static_cast<size_t>(y) * kColorW * 4;
            for (int x = 0; x < kColorW; ++x) {
              row[4 * x + 0] = static_cast<unsigned char>(x);
              row[4 * x + 1] = static_cast<unsigned char>(y);
              row[4 * x + 2] = static_cast<unsigned char>(x + y + seq);
              row[4 * x + 3] = 255;
            }
          }
          c->format = Frame::BGRX;
          c->timestamp = ts + 40;  // colour is exposed 5 ms after the ToF frame
          c->sequence = seq;
          deliver(color_, Frame::Color, c);
        }
      }
      ++seq;
      ts += 267;
      std::this_thread::sleep_for(std::chrono::milliseconds(33));
    }
  }

  std::string serial_;
  int stall_after_;
  bool fail_odd_;
  const PacketPipeline *pipeline_;
  FrameListener *color_;
  FrameListener *ir_depth_;
  bool has_color_params_, has_ir_params_;
  ColorCameraParams color_params_;
  IrCameraParams ir_params_;
  Config config_;
  std::map<int, float> settings_;
  LedSettings leds_[2];
  std::atomic<bool> running_;
  std::thread thread_;
};

}  // namespace

Logger::Level Logger::getDefaultLevel() {
  const char *env = std::getenv("LIBFREENECT2_LOGGER_LEVEL");
  if (!env) return Info;
  std::string v(env);
  for (size_t i = 0; i < v.size(); ++i) v[i] = static_cast<char>(std::tolower(static_cast<unsigned char>(v[i])));
  const Level all[] = {None, Error, Warning, Info, Debug};
  for (size_t i = 0; i < 5; ++i) {
    std::string n = level2str(all[i]);
    for (size_t k = 0; k < n.size(); ++k) n[k] = static_cast<char>(std::tolower(static_cast<unsigned char>(n[k])));
    if (n == v) return all[i];
  }
  return Info;
}
std::string Logger::level2str(Level level) {
  switch (level) {
    case None: return "None";
    case Error: return "Error";
    case Warning: return "Warning";
    case Info: return "Info";
    case Debug: return "Debug";
  }
  return "";
}
Logger *createConsoleLogger(Logger::Level level) { return new ConsoleLogger(level); }
Logger *createConsoleLoggerWithDefaultLevel() { return new ConsoleLogger(Logger::getDefaultLevel()); }
Logger *getGlobalLogger() { return global_logger; }
void setGlobalLogger(Logger *logger) {
  if (global_logger != logger) delete global_logger;
  global_logger = logger;
}

Freenect2Device::~Freenect2Device() {}
Freenect2Device::Config::Config()
    : MinDepth(0.5f), MaxDepth(4.5f), EnableBilateralFilter(true), EnableEdgeAwareFilter(true) {}

PacketPipeline::PacketParser *PacketPipeline::getRgbPacketParser() const { return NULL; }
PacketPipeline::PacketParser *PacketPipeline::getIrPacketParser() const { return NULL; }
RgbPacketProcessor *PacketPipeline::getRgbPacketProcessor() const { return NULL; }
DepthPacketProcessor *PacketPipeline::getDepthPacketProcessor() const { return NULL; }
DumpPacketPipeline::DumpPacketPipeline() {}
DumpPacketPipeline::~DumpPacketPipeline() {}
// the stand-in decodes nothing, so it has no decoding tables
const unsigned char *DumpPacketPipeline::getDepthP0Tables(size_t *length) {
  if (length) *length = 0;
  return NULL;
}
const float *DumpPacketPipeline::getDepthXTable(size_t *length) {
  if (length) *length = 0;
  return NULL;
}
const float *DumpPacketPipeline::getDepthZTable(size_t *length) {
  if (length) *length = 0;
  return NULL;
}
const short *DumpPacketPipeline::getDepthLookupTable(size_t *length) {
  if (length) *length = 0;
  return NULL;
}

class Freenect2ReplayImpl {};
Freenect2Replay::Freenect2Replay() : impl_(new Freenect2ReplayImpl) {}
Freenect2Replay::~Freenect2Replay() { delete impl_; }
Freenect2Device *Freenect2Replay::openDevice(const std::vector<std::string> &frame_filenames) {
  return openDevice(frame_filenames, new CpuPacketPipeline());
}
Freenect2Device *Freenect2Replay::openDevice(const std::vector<std::string> &, const PacketPipeline *factory) {
  delete factory;  // as libfreenect2: the pipeline is freed when opening fails
  return NULL;
}

class Freenect2Impl {
 public:
  std::vector<std::string> serials;
  std::vector<Freenect2Device *> devices;
};

Freenect2::Freenect2(void *) : impl_(new Freenect2Impl) {}
Freenect2::~Freenect2() {
  for (size_t i = 0; i < impl_->devices.size(); ++i) delete impl_->devices[i];
  delete impl_;
}
int Freenect2::enumerateDevices() {
  impl_->serials.clear();
  const char *env = std::getenv("SUNLIT_FREENECT2_STANDIN_DEVICES");
  int n = env ? std::atoi(env) : 3;
  for (int i = 0; i < n; ++i) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "STANDIN%05d", i + 1);
    impl_->serials.push_back(buf);
  }
  return n;
}
std::string Freenect2::getDeviceSerialNumber(int idx) {
  return idx >= 0 && static_cast<size_t>(idx) < impl_->serials.size() ? impl_->serials[idx] : std::string();
}
std::string Freenect2::getDefaultDeviceSerialNumber() { return getDeviceSerialNumber(0); }
Freenect2Device *Freenect2::openDevice(int idx) { return openDevice(idx, new CpuPacketPipeline()); }
Freenect2Device *Freenect2::openDevice(int idx, const PacketPipeline *factory) {
  return openDevice(getDeviceSerialNumber(idx), factory);
}
Freenect2Device *Freenect2::openDevice(const std::string &serial) {
  return openDevice(serial, new CpuPacketPipeline());
}
Freenect2Device *Freenect2::openDevice(const std::string &serial, const PacketPipeline *factory) {
  for (size_t i = 0; i < impl_->serials.size(); ++i) {
    if (impl_->serials[i] == serial) {
      Freenect2Device *d = new StandinDevice(serial, i == 1 ? 3 : -1, i == 2, factory);
      impl_->devices.push_back(d);
      return d;
    }
  }
  delete factory;
  return NULL;
}
Freenect2Device *Freenect2::openDefaultDevice() { return openDevice(0); }
Freenect2Device *Freenect2::openDefaultDevice(const PacketPipeline *factory) { return openDevice(0, factory); }

}  // namespace libfreenect2
