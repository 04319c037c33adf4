// Shared by the DDS test peers (peer_fastdds.cpp, peer_cyclone.cpp): arguments, the camera feed the test writes,
// a JSON-lines writer and the dump of every received message, field by field. A backend defines the field
// access macros before including this file:
//   F(x, name)      the field `name` of generated struct `x`
//   S(x)            a string field as const char*
//   SEQ_LEN(s), SEQ_AT(s, i), SEQ_PTR(s)   a sequence's length, element and contiguous data
#pragma once

#include <atomic>
#include <chrono>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace peer {

inline uint64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

inline void sleep_s(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

inline uint64_t fnv1a64(const uint8_t* p, size_t n) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (size_t i = 0; i < n; i++) {
    h ^= p[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

struct Args {
  std::string mode;  // camera | listen
  int domain = 0;
  std::string feed;  // camera: folder written by the test
  std::string ns = "/sunlit";
  std::string out;  // JSON lines of every message received
  std::string log;  // camera: frame,stamp_ns of every published frame
  std::string reliability = "reliable";
  double rate = 30.0;
  int repeat = 1;
  double wait_s = 20.0;
  double linger_s = 3.0;
  double duration_s = 20.0;
  int min_samples = 0;  // listen: stop once this many images arrived (0: run for duration_s)
};

inline Args parse_args(int argc, char** argv) {
  Args a;
  if (argc < 2) throw std::runtime_error("usage: peer camera|listen [--options]");
  a.mode = argv[1];
  for (int i = 2; i < argc; i++) {
    std::string k = argv[i];
    if (i + 1 >= argc) throw std::runtime_error(k + ": needs a value");
    std::string v = argv[++i];
    if (k == "--domain") a.domain = std::stoi(v);
    else if (k == "--feed") a.feed = v;
    else if (k == "--ns") a.ns = v;
    else if (k == "--out") a.out = v;
    else if (k == "--log") a.log = v;
    else if (k == "--reliability") a.reliability = v;
    else if (k == "--rate") a.rate = std::stod(v);
    else if (k == "--repeat") a.repeat = std::stoi(v);
    else if (k == "--wait") a.wait_s = std::stod(v);
    else if (k == "--linger") a.linger_s = std::stod(v);
    else if (k == "--duration") a.duration_s = std::stod(v);
    else if (k == "--min-samples") a.min_samples = std::stoi(v);
    else throw std::runtime_error("unknown option " + k);
  }
  if (a.reliability != "reliable" && a.reliability != "best_effort")
    throw std::runtime_error("--reliability: reliable or best_effort");
  return a;
}

// One camera's CameraInfo fields.
struct Intrinsics {
  uint32_t width = 0, height = 0;
  std::string distortion_model;
  std::vector<double> d;
  double k[9], r[9], p[12];
};

// The camera the test wrote: both cameras' CameraInfo fields, the depth camera's pose in the colour camera, raw
// 16-bit depth and IR frames.
struct Feed {
  uint32_t width = 0, height = 0;
  std::string depth_frame, color_frame;
  Intrinsics depth_cam, color_cam;
  double t[3], q[4];  // color_from_depth: translation, rotation x y z w
  std::vector<std::vector<uint8_t>> depth, ir;
};

inline std::vector<uint8_t> read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot open");
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

inline Feed load_feed(const std::string& dir) {
  Feed fd;
  std::ifstream f(dir + "/feed.txt");
  if (!f) throw std::runtime_error(dir + "/feed.txt: cannot open");
  size_t nd = 0, frames = 0;
  std::string key;
  while (f >> key) {
    // depth camera keys bare, colour camera keys prefixed `color_`
    bool color = key.rfind("color_", 0) == 0 && key != "color_frame";
    Intrinsics& c = color ? fd.color_cam : fd.depth_cam;
    if (color) key = key.substr(6);
    if (key == "size") f >> c.width >> c.height;
    else if (key == "depth_frame") f >> fd.depth_frame;
    else if (key == "color_frame") f >> fd.color_frame;
    else if (key == "distortion_model") f >> c.distortion_model;
    else if (key == "d") {
      f >> nd;
      c.d.resize(nd);
      for (auto& v : c.d) f >> v;
    } else if (key == "k") for (double& v : c.k) f >> v;
    else if (key == "r") for (double& v : c.r) f >> v;
    else if (key == "p") for (double& v : c.p) f >> v;
    else if (key == "translation") for (double& v : fd.t) f >> v;
    else if (key == "rotation") for (double& v : fd.q) f >> v;
    else if (key == "frames") f >> frames;
    else throw std::runtime_error(dir + "/feed.txt: unknown key " + key);
  }
  fd.width = fd.depth_cam.width;
  fd.height = fd.depth_cam.height;
  size_t bytes = size_t(fd.width) * fd.height * 2;
  for (size_t i = 0; i < frames; i++) {
    char name[64];
    std::snprintf(name, sizeof name, "/depth_%04zu.raw", i);
    fd.depth.push_back(read_file(dir + name));
    std::snprintf(name, sizeof name, "/ir_%04zu.raw", i);
    fd.ir.push_back(read_file(dir + name));
    if (fd.depth.back().size() != bytes || fd.ir.back().size() != bytes)
      throw std::runtime_error(dir + ": frame " + std::to_string(i) + " is not " + std::to_string(bytes) + " bytes");
  }
  if (frames == 0) throw std::runtime_error(dir + "/feed.txt: no frames");
  return fd;
}

// A JSON object written in one pass (keys in field order).
class Json {
 public:
  Json& key(const char* k) {
    sep();
    raw_str(k);
    s_ += ':';
    fresh_ = true;
    return *this;
  }
  Json& obj() {
    sep();
    s_ += '{';
    fresh_ = true;
    return *this;
  }
  Json& arr() {
    sep();
    s_ += '[';
    fresh_ = true;
    return *this;
  }
  Json& end_obj() {
    s_ += '}';
    fresh_ = false;
    return *this;
  }
  Json& end_arr() {
    s_ += ']';
    fresh_ = false;
    return *this;
  }
  Json& num(double v) {
    sep();
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    s_ += b;
    return *this;
  }
  Json& num(int64_t v) {
    sep();
    s_ += std::to_string(v);
    return *this;
  }
  Json& num(uint64_t v) {
    sep();
    s_ += std::to_string(v);
    return *this;
  }
  Json& num(int32_t v) { return num(int64_t(v)); }
  Json& num(uint32_t v) { return num(uint64_t(v)); }
  Json& num(uint8_t v) { return num(uint64_t(v)); }
  Json& num(float v) { return num(double(v)); }
  Json& boolean(bool v) {
    sep();
    s_ += v ? "true" : "false";
    return *this;
  }
  Json& str(const char* v) {
    sep();
    raw_str(v);
    return *this;
  }
  // Bulk data: its length and FNV-1a hash (the test hashes what it expects the same way).
  Json& bytes(const uint8_t* p, size_t n) {
    obj();
    key("len").num(uint64_t(n));
    char b[24];
    std::snprintf(b, sizeof b, "%016" PRIx64, fnv1a64(p, n));
    key("fnv1a64").str(b);
    return end_obj();
  }
  const std::string& text() const { return s_; }

 private:
  void raw_str(const char* v) {
    s_ += '"';
    for (const char* c = v ? v : ""; *c; c++) {
      unsigned char u = *c;
      if (u == '"' || u == '\\') {
        s_ += '\\';
        s_ += char(u);
      } else if (u < 0x20) {
        char b[8];
        std::snprintf(b, sizeof b, "\\u%04x", u);
        s_ += b;
      } else {
        s_ += char(u);
      }
    }
    s_ += '"';
  }
  void sep() {
    if (!fresh_ && !s_.empty() && s_.back() != ':') s_ += ',';
    fresh_ = false;
  }
  std::string s_;
  bool fresh_ = true;
};

// JSON lines, written by the listener threads of a backend.
class Out {
 public:
  explicit Out(const std::string& path) {
    f_ = path.empty() ? stdout : std::fopen(path.c_str(), "w");
    if (!f_) throw std::runtime_error(path + ": cannot create");
  }
  ~Out() {
    if (f_ && f_ != stdout) std::fclose(f_);
  }
  void line(const std::string& topic, uint64_t recv_ns, const Json& msg) {
    std::lock_guard<std::mutex> g(m_);
    std::fprintf(f_, "{\"topic\":\"%s\",\"recv_ns\":%" PRIu64 ",\"msg\":%s}\n", topic.c_str(), recv_ns,
                 msg.text().c_str());
    std::fflush(f_);
    count_[topic]++;
  }
  size_t count(const std::string& topic) {
    std::lock_guard<std::mutex> g(m_);
    return count_[topic];
  }

 private:
  FILE* f_;
  std::mutex m_;
  std::map<std::string, size_t> count_;
};

// The peers' main: `camera` or `listen`; a failure is a message and exit status 2.
inline int run_main(int argc, char** argv, const char* name, int (*camera)(const Args&), int (*listen)(const Args&)) {
  try {
    Args a = parse_args(argc, argv);
    if (a.mode == "camera") return camera(a);
    if (a.mode == "listen") return listen(a);
    throw std::runtime_error("mode: camera or listen");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", name, e.what());
    return 2;
  }
}

}  // namespace peer

// ---- field-by-field dumps, shared by both backends through the access macros ----

template <class T>
void dump_time(peer::Json& j, const T& t) {
  j.obj().key("sec").num(F(t, sec)).key("nanosec").num(F(t, nanosec)).end_obj();
}
template <class T>
void dump_header(peer::Json& j, const T& h) {
  j.obj().key("stamp");
  dump_time(j, F(h, stamp));
  j.key("frame_id").str(S(F(h, frame_id))).end_obj();
}
template <class T>
void dump_xyz(peer::Json& j, const T& p) {
  j.obj().key("x").num(F(p, x)).key("y").num(F(p, y)).key("z").num(F(p, z)).end_obj();
}
template <class T>
void dump_quat(peer::Json& j, const T& q) {
  j.obj().key("x").num(F(q, x)).key("y").num(F(q, y)).key("z").num(F(q, z)).key("w").num(F(q, w)).end_obj();
}
template <class T>
void dump_pose(peer::Json& j, const T& p) {
  j.obj().key("position");
  dump_xyz(j, F(p, position));
  j.key("orientation");
  dump_quat(j, F(p, orientation));
  j.end_obj();
}
template <class T>
void dump_rgba(peer::Json& j, const T& c) {
  j.obj().key("r").num(F(c, r)).key("g").num(F(c, g)).key("b").num(F(c, b)).key("a").num(F(c, a)).end_obj();
}
template <class A>
void dump_array(peer::Json& j, const A& a, size_t n) {
  j.arr();
  for (size_t i = 0; i < n; i++) j.num(a[i]);
  j.end_arr();
}

template <class T>
void dump_detections(peer::Json& j, const T& m) {
  j.obj().key("header");
  dump_header(j, F(m, header));
  j.key("detections").arr();
  for (size_t i = 0; i < SEQ_LEN(F(m, detections)); i++) {
    const auto& d = SEQ_AT(F(m, detections), i);
    j.obj().key("header");
    dump_header(j, F(d, header));
    j.key("results").arr();
    for (size_t r = 0; r < SEQ_LEN(F(d, results)); r++) {
      const auto& h = SEQ_AT(F(d, results), r);
      j.obj().key("hypothesis").obj();
      j.key("class_id").str(S(F(F(h, hypothesis), class_id))).key("score").num(F(F(h, hypothesis), score));
      j.end_obj().key("pose").obj().key("pose");
      dump_pose(j, F(F(h, pose), pose));
      j.key("covariance");
      dump_array(j, F(F(h, pose), covariance), 36);
      j.end_obj().end_obj();
    }
    j.end_arr();
    const auto& b = F(d, bbox);
    j.key("bbox").obj().key("center").obj().key("position").obj();
    j.key("x").num(F(F(F(b, center), position), x)).key("y").num(F(F(F(b, center), position), y)).end_obj();
    j.key("theta").num(F(F(b, center), theta)).end_obj();
    j.key("size_x").num(F(b, size_x)).key("size_y").num(F(b, size_y)).end_obj();
    j.key("id").str(S(F(d, id))).end_obj();
  }
  j.end_arr().end_obj();
}

template <class T>
void dump_pose_array(peer::Json& j, const T& m) {
  j.obj().key("header");
  dump_header(j, F(m, header));
  j.key("poses").arr();
  for (size_t i = 0; i < SEQ_LEN(F(m, poses)); i++) dump_pose(j, SEQ_AT(F(m, poses), i));
  j.end_arr().end_obj();
}

template <class T>
void dump_point_stamped(peer::Json& j, const T& m) {
  j.obj().key("header");
  dump_header(j, F(m, header));
  j.key("point");
  dump_xyz(j, F(m, point));
  j.end_obj();
}

template <class T>
void dump_string(peer::Json& j, const T& m) {
  j.obj().key("data").str(S(F(m, data))).end_obj();
}

template <class T>
void dump_markers(peer::Json& j, const T& m) {
  j.obj().key("markers").arr();
  for (size_t i = 0; i < SEQ_LEN(F(m, markers)); i++) {
    const auto& k = SEQ_AT(F(m, markers), i);
    j.obj().key("header");
    dump_header(j, F(k, header));
    j.key("ns").str(S(F(k, ns))).key("id").num(F(k, id)).key("type").num(F(k, type)).key("action").num(F(k, action));
    j.key("pose");
    dump_pose(j, F(k, pose));
    j.key("scale");
    dump_xyz(j, F(k, scale));
    j.key("color");
    dump_rgba(j, F(k, color));
    j.key("lifetime");
    dump_time(j, F(k, lifetime));
    j.key("frame_locked").boolean(F(k, frame_locked));
    j.key("points").arr();
    for (size_t p = 0; p < SEQ_LEN(F(k, points)); p++) dump_xyz(j, SEQ_AT(F(k, points), p));
    j.end_arr().key("colors").arr();
    for (size_t p = 0; p < SEQ_LEN(F(k, colors)); p++) dump_rgba(j, SEQ_AT(F(k, colors), p));
    j.end_arr();
    j.key("texture_resource").str(S(F(k, texture_resource)));
    const auto& t = F(k, texture);
    j.key("texture").obj().key("header");
    dump_header(j, F(t, header));
    j.key("format").str(S(F(t, format))).key("data").bytes(SEQ_PTR(F(t, data)), SEQ_LEN(F(t, data))).end_obj();
    j.key("uv_coordinates").arr();
    for (size_t p = 0; p < SEQ_LEN(F(k, uv_coordinates)); p++) dump_array(j, F(SEQ_AT(F(k, uv_coordinates), p), uv), 2);
    j.end_arr();
    j.key("text").str(S(F(k, text))).key("mesh_resource").str(S(F(k, mesh_resource)));
    const auto& mf = F(k, mesh_file);
    j.key("mesh_file").obj().key("filename").str(S(F(mf, filename)));
    j.key("data").bytes(SEQ_PTR(F(mf, data)), SEQ_LEN(F(mf, data))).end_obj();
    j.key("mesh_use_embedded_materials").boolean(F(k, mesh_use_embedded_materials)).end_obj();
  }
  j.end_arr().end_obj();
}

template <class T>
void dump_cloud(peer::Json& j, const T& m) {
  j.obj().key("header");
  dump_header(j, F(m, header));
  j.key("height").num(F(m, height)).key("width").num(F(m, width)).key("fields").arr();
  for (size_t i = 0; i < SEQ_LEN(F(m, fields)); i++) {
    const auto& f = SEQ_AT(F(m, fields), i);
    j.obj().key("name").str(S(F(f, name))).key("offset").num(F(f, offset)).key("datatype").num(F(f, datatype));
    j.key("count").num(F(f, count)).end_obj();
  }
  j.end_arr().key("is_bigendian").boolean(F(m, is_bigendian)).key("point_step").num(F(m, point_step));
  j.key("row_step").num(F(m, row_step)).key("data").bytes(SEQ_PTR(F(m, data)), SEQ_LEN(F(m, data)));
  j.key("is_dense").boolean(F(m, is_dense)).end_obj();
}

template <class T>
void dump_image(peer::Json& j, const T& m) {
  j.obj().key("header");
  dump_header(j, F(m, header));
  j.key("height").num(F(m, height)).key("width").num(F(m, width)).key("encoding").str(S(F(m, encoding)));
  j.key("is_bigendian").num(F(m, is_bigendian)).key("step").num(F(m, step));
  j.key("data").bytes(SEQ_PTR(F(m, data)), SEQ_LEN(F(m, data))).end_obj();
}

template <class T>
void dump_camera_info(peer::Json& j, const T& m) {
  j.obj().key("header");
  dump_header(j, F(m, header));
  j.key("height").num(F(m, height)).key("width").num(F(m, width));
  j.key("distortion_model").str(S(F(m, distortion_model))).key("d").arr();
  for (size_t i = 0; i < SEQ_LEN(F(m, d)); i++) j.num(SEQ_AT(F(m, d), i));
  j.end_arr().key("k");
  dump_array(j, F(m, k), 9);
  j.key("r");
  dump_array(j, F(m, r), 9);
  j.key("p");
  dump_array(j, F(m, p), 12);
  j.key("binning_x").num(F(m, binning_x)).key("binning_y").num(F(m, binning_y));
  const auto& roi = F(m, roi);
  j.key("roi").obj().key("x_offset").num(F(roi, x_offset)).key("y_offset").num(F(roi, y_offset));
  j.key("height").num(F(roi, height)).key("width").num(F(roi, width)).key("do_rectify").boolean(F(roi, do_rectify));
  j.end_obj().end_obj();
}

template <class T>
void dump_tf(peer::Json& j, const T& m) {
  j.obj().key("transforms").arr();
  for (size_t i = 0; i < SEQ_LEN(F(m, transforms)); i++) {
    const auto& t = SEQ_AT(F(m, transforms), i);
    j.obj().key("header");
    dump_header(j, F(t, header));
    j.key("child_frame_id").str(S(F(t, child_frame_id))).key("transform").obj().key("translation");
    dump_xyz(j, F(F(t, transform), translation));
    j.key("rotation");
    dump_quat(j, F(F(t, transform), rotation));
    j.end_obj().end_obj();
  }
  j.end_arr().end_obj();
}
