// The Cyclone DDS test peer: the same camera / listener as peer_fastdds.cpp on Cyclone DDS's C API, types from
// ros2_msgs.idl through Cyclone's idlc. Loopback only (interface lo, multicast off, unicast peer 127.0.0.1), shared
// memory off, unless CYCLONEDDS_URI says otherwise.
//   peer_cyclone camera --domain D --feed DIR --rate HZ --reliability reliable|best_effort --out OUT --log LOG
//   peer_cyclone listen --domain D --out OUT --duration S
#include <dds/dds.h>

#include "ros2_msgs.h"

#define F(x, name) ((x).name)
#define S(x) (x)
#define SEQ_LEN(s) (size_t((s)._length))
#define SEQ_AT(s, i) ((s)._buffer[i])
#define SEQ_PTR(s) ((const uint8_t*)(s)._buffer)
#include "peer_common.hpp"

static const char* LOOPBACK_CONFIG =
    "<CycloneDDS><Domain id=\"any\">"
    "<General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces><AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>"
    "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>"
    "<SharedMemory><Enable>false</Enable></SharedMemory>"
    "</Domain></CycloneDDS>";

static void check(dds_return_t r, const std::string& what) {
  if (r < 0) throw std::runtime_error("Cyclone DDS: " + what + ": " + dds_strretcode(r));
}

static dds_qos_t* qos(bool reliable, bool transient_local, int depth) {
  dds_qos_t* q = dds_create_qos();
  if (reliable) dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  else dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(q, transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  return q;
}

struct Reader {
  dds_entity_t reader;
  std::string topic;
  std::function<void(peer::Json&, const void*)> dump;
};

struct Node {
  dds_entity_t dp;
  std::vector<Reader> readers;

  explicit Node(int domain) {
    if (!std::getenv("CYCLONEDDS_URI")) setenv("CYCLONEDDS_URI", LOOPBACK_CONFIG, 1);
    dp = dds_create_participant(dds_domainid_t(domain), nullptr, nullptr);
    check(dp, "participant");
  }
  ~Node() { dds_delete(dp); }

  dds_entity_t topic(const dds_topic_descriptor_t* desc, const std::string& ros_name) {
    dds_entity_t t = dds_create_topic(dp, desc, ("rt" + ros_name).c_str(), nullptr, nullptr);
    check(t, "topic " + ros_name);
    return t;
  }
  dds_entity_t writer(const dds_topic_descriptor_t* desc, const std::string& name, dds_qos_t* q) {
    dds_entity_t w = dds_create_writer(dp, topic(desc, name), q, nullptr);
    dds_delete_qos(q);
    check(w, "writer " + name);
    return w;
  }
  template <class M>
  void listen(const dds_topic_descriptor_t* desc, const std::string& name, void (*dump)(peer::Json&, const M&),
              dds_qos_t* q) {
    dds_entity_t r = dds_create_reader(dp, topic(desc, name), q, nullptr);
    dds_delete_qos(q);
    check(r, "reader " + name);
    readers.push_back({r, name, [dump](peer::Json& j, const void* m) { dump(j, *static_cast<const M*>(m)); }});
  }

  // Takes what arrived on every reader (loaned samples), for up to `wait_s`.
  void spin(peer::Out& out, double wait_s) {
    dds_entity_t ws = dds_create_waitset(dp);
    for (size_t i = 0; i < readers.size(); i++) {
      check(dds_set_status_mask(readers[i].reader, DDS_DATA_AVAILABLE_STATUS), "status mask");
      check(dds_waitset_attach(ws, readers[i].reader, dds_attach_t(i)), "waitset");
    }
    dds_attach_t fired[16];
    dds_return_t n = dds_waitset_wait(ws, fired, 16, DDS_SECS(wait_s));
    dds_delete(ws);
    if (n <= 0) return;
    for (auto& rd : readers) {
      while (true) {
        void* samples[1] = {nullptr};
        dds_sample_info_t info[1];
        dds_return_t k = dds_take(rd.reader, samples, info, 1, 1);
        if (k <= 0) break;
        uint64_t t = peer::now_ns();
        if (info[0].valid_data) {
          peer::Json j;
          rd.dump(j, samples[0]);
          out.line(rd.topic, t, j);
        }
        dds_return_loan(rd.reader, samples, k);
      }
    }
  }
};

static void set_header(std_msgs_msg_dds__Header_& h, uint64_t stamp, const std::string& frame) {
  h.stamp.sec = int32_t(stamp / 1000000000ull);
  h.stamp.nanosec = uint32_t(stamp % 1000000000ull);
  h.frame_id = const_cast<char*>(frame.c_str());
}

template <class Seq, class T>
static void borrow(Seq& s, T* data, size_t n) {
  s._buffer = data;
  s._length = s._maximum = uint32_t(n);
  s._release = false;
}

static int32_t matched(dds_entity_t w) {
  dds_publication_matched_status_t s;
  dds_get_publication_matched_status(w, &s);
  return s.current_count;
}

static int camera(const peer::Args& a) {
  peer::Feed fd = peer::load_feed(a.feed);
  peer::Out out(a.out);
  Node n(a.domain);
  bool rel = a.reliability == "reliable";
  n.listen<vision_msgs_msg_dds__Detection2DArray_>(&vision_msgs_msg_dds__Detection2DArray__desc, a.ns + "/detections",
                                                   dump_detections<vision_msgs_msg_dds__Detection2DArray_>,
                                                   qos(true, false, 10));
  n.listen<geometry_msgs_msg_dds__PoseArray_>(&geometry_msgs_msg_dds__PoseArray__desc, a.ns + "/people",
                                              dump_pose_array<geometry_msgs_msg_dds__PoseArray_>, qos(true, false, 10));
  n.listen<visualization_msgs_msg_dds__MarkerArray_>(&visualization_msgs_msg_dds__MarkerArray__desc,
                                                     a.ns + "/tracks/markers",
                                                     dump_markers<visualization_msgs_msg_dds__MarkerArray_>,
                                                     qos(true, false, 10));
  n.listen<geometry_msgs_msg_dds__PointStamped_>(&geometry_msgs_msg_dds__PointStamped__desc, a.ns + "/follow/target",
                                                 dump_point_stamped<geometry_msgs_msg_dds__PointStamped_>,
                                                 qos(true, false, 10));
  n.listen<std_msgs_msg_dds__String_>(&std_msgs_msg_dds__String__desc, a.ns + "/follow/state",
                                      dump_string<std_msgs_msg_dds__String_>, qos(true, false, 10));
  n.listen<sensor_msgs_msg_dds__PointCloud2_>(&sensor_msgs_msg_dds__PointCloud2__desc, a.ns + "/cloud",
                                              dump_cloud<sensor_msgs_msg_dds__PointCloud2_>, qos(true, false, 10));
  n.listen<sensor_msgs_msg_dds__Image_>(&sensor_msgs_msg_dds__Image__desc, a.ns + "/registered/image_depth",
                                        dump_image<sensor_msgs_msg_dds__Image_>, qos(true, false, 10));
  n.listen<sensor_msgs_msg_dds__CameraInfo_>(&sensor_msgs_msg_dds__CameraInfo__desc, a.ns + "/registered/camera_info",
                                             dump_camera_info<sensor_msgs_msg_dds__CameraInfo_>, qos(true, false, 10));

  dds_entity_t depth = n.writer(&sensor_msgs_msg_dds__Image__desc, "/kinect2/sd/image_depth", qos(rel, false, 5));
  dds_entity_t ir = n.writer(&sensor_msgs_msg_dds__Image__desc, "/kinect2/sd/image_ir", qos(rel, false, 5));
  dds_entity_t info = n.writer(&sensor_msgs_msg_dds__CameraInfo__desc, "/kinect2/sd/camera_info", qos(rel, false, 5));
  dds_entity_t color_info =
      n.writer(&sensor_msgs_msg_dds__CameraInfo__desc, "/kinect2/hd/camera_info", qos(rel, false, 5));
  dds_entity_t tf = n.writer(&tf2_msgs_msg_dds__TFMessage__desc, "/tf_static", qos(true, true, 1));

  geometry_msgs_msg_dds__TransformStamped_ ts{};
  set_header(ts.header, peer::now_ns(), fd.color_frame);
  ts.child_frame_id = const_cast<char*>(fd.depth_frame.c_str());
  ts.transform.translation = {fd.t[0], fd.t[1], fd.t[2]};
  ts.transform.rotation = {fd.q[0], fd.q[1], fd.q[2], fd.q[3]};
  tf2_msgs_msg_dds__TFMessage_ tfm{};
  borrow(tfm.transforms, &ts, 1);
  check(dds_write(tf, &tfm), "write /tf_static");

  // listening runs beside publishing
  std::atomic<bool> done{false};
  std::thread listener([&] {
    while (!done) n.spin(out, 0.1);
  });

  auto t0 = peer::now_ns();
  while ((matched(depth) == 0 || matched(ir) == 0 || matched(info) == 0) && peer::now_ns() - t0 < a.wait_s * 1e9)
    peer::sleep_s(0.02);
  std::fprintf(stderr, "peer: %d/%d/%d subscriber(s) after %.1f s\n", matched(depth), matched(ir), matched(info),
               (peer::now_ns() - t0) / 1e9);
  peer::sleep_s(0.5);

  auto camera_info = [](peer::Intrinsics& c) {
    sensor_msgs_msg_dds__CameraInfo_ ci{};
    ci.height = c.height;
    ci.width = c.width;
    ci.distortion_model = const_cast<char*>(c.distortion_model.c_str());
    borrow(ci.d, c.d.data(), c.d.size());
    for (int i = 0; i < 9; i++) ci.k[i] = c.k[i], ci.r[i] = c.r[i];
    for (int i = 0; i < 12; i++) ci.p[i] = c.p[i];
    ci.roi.do_rectify = false;
    return ci;
  };
  sensor_msgs_msg_dds__CameraInfo_ ci = camera_info(fd.depth_cam), cci = camera_info(fd.color_cam);
  sensor_msgs_msg_dds__Image_ img{};
  img.height = fd.height;
  img.width = fd.width;
  img.encoding = const_cast<char*>("16UC1");
  img.is_bigendian = 0;
  img.step = fd.width * 2;

  FILE* log = a.log.empty() ? nullptr : std::fopen(a.log.c_str(), "w");
  if (log) std::fprintf(log, "frame,stamp_ns\n");
  const double period = 1.0 / a.rate;
  auto start = std::chrono::steady_clock::now();
  size_t k = 0;
  for (int rep = 0; rep < a.repeat; rep++) {
    for (size_t f = 0; f < fd.depth.size(); f++, k++) {
      std::this_thread::sleep_until(start + std::chrono::duration<double>(k * period));
      uint64_t now = peer::now_ns();
      uint64_t stamp = now - now % 1000;
      set_header(ci.header, stamp, fd.depth_frame);
      check(dds_write(info, &ci), "write camera_info");
      set_header(cci.header, stamp, fd.color_frame);
      check(dds_write(color_info, &cci), "write colour camera_info");
      set_header(img.header, stamp, fd.depth_frame);
      borrow(img.data, fd.depth[f].data(), fd.depth[f].size());
      check(dds_write(depth, &img), "write depth");
      borrow(img.data, fd.ir[f].data(), fd.ir[f].size());
      check(dds_write(ir, &img), "write ir");
      if (log) std::fprintf(log, "%zu,%" PRIu64 "\n", f, stamp);
    }
  }
  if (log) std::fclose(log);
  std::fprintf(stderr, "peer: published %zu frames\n", k);
  peer::sleep_s(a.linger_s);
  done = true;
  listener.join();
  return 0;
}

static int listen(const peer::Args& a) {
  peer::Out out(a.out);
  Node n(a.domain);
  bool rel = a.reliability == "reliable";
  n.listen<sensor_msgs_msg_dds__Image_>(&sensor_msgs_msg_dds__Image__desc, "/kinect2/sd/image_depth",
                                        dump_image<sensor_msgs_msg_dds__Image_>, qos(rel, false, 5));
  n.listen<sensor_msgs_msg_dds__Image_>(&sensor_msgs_msg_dds__Image__desc, "/kinect2/sd/image_ir",
                                        dump_image<sensor_msgs_msg_dds__Image_>, qos(rel, false, 5));
  n.listen<sensor_msgs_msg_dds__CameraInfo_>(&sensor_msgs_msg_dds__CameraInfo__desc, "/kinect2/sd/camera_info",
                                             dump_camera_info<sensor_msgs_msg_dds__CameraInfo_>, qos(rel, false, 5));
  n.listen<sensor_msgs_msg_dds__CameraInfo_>(&sensor_msgs_msg_dds__CameraInfo__desc, "/kinect2/hd/camera_info",
                                             dump_camera_info<sensor_msgs_msg_dds__CameraInfo_>, qos(rel, false, 5));
  n.listen<tf2_msgs_msg_dds__TFMessage_>(&tf2_msgs_msg_dds__TFMessage__desc, "/tf_static",
                                         dump_tf<tf2_msgs_msg_dds__TFMessage_>, qos(true, true, 1));
  auto t0 = peer::now_ns();
  while (peer::now_ns() - t0 < a.duration_s * 1e9) {
    if (a.min_samples > 0 && out.count("/kinect2/sd/image_depth") >= size_t(a.min_samples)) break;
    n.spin(out, 0.05);
  }
  n.spin(out, 0.2);
  return 0;
}

int main(int argc, char** argv) { return peer::run_main(argc, argv, "peer_cyclone", camera, listen); }
