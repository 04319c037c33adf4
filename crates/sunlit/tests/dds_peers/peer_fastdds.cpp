// The Fast DDS test peer: a ROS 2 camera (sensor_msgs/Image depth + IR, CameraInfo, /tf_static) and a listener
// of Sunlit's outputs, or a listener of a camera (`sunlit node play`). Types from ros2_msgs.idl through fastddsgen;
// UDPv4 on 127.0.0.1 only, unicast discovery to the local participants' ports, no shared memory or data sharing.
//   peer_fastdds camera --domain D --feed DIR --rate HZ --reliability reliable|best_effort --out OUT --log LOG
//   peer_fastdds listen --domain D --out OUT --duration S
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <atomic>
#include <functional>
#include <memory>

#include "ros2_msgsPubSubTypes.h"

#define F(x, name) ((x).name())
#define S(x) ((x).c_str())
#define SEQ_LEN(s) ((s).size())
#define SEQ_AT(s, i) ((s)[i])
#define SEQ_PTR(s) ((s).data())
#include "peer_common.hpp"

using namespace eprosima::fastdds::dds;
namespace bi = builtin_interfaces::msg::dds_;
namespace sm = sensor_msgs::msg::dds_;
namespace gm = geometry_msgs::msg::dds_;

static DomainParticipant* participant(int domain) {
  DomainParticipantQos pq;
  pq.name("sunlit_interop_fastdds");
  pq.transport().use_builtin_transports = false;  // no shared memory: every sample crosses UDP
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.push_back("127.0.0.1");
  udp->sendBufferSize = 8 << 20;
  udp->receiveBufferSize = 8 << 20;
  pq.transport().user_transports.push_back(udp);
  pq.transport().send_socket_buffer_size = 8 << 20;
  pq.transport().listen_socket_buffer_size = 8 << 20;
  // loopback has no multicast here: announce to the well-known unicast discovery ports of participants 0..19
  for (int pid = 0; pid < 20; pid++) {
    eprosima::fastrtps::rtps::Locator_t l;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(l, 127, 0, 0, 1);
    l.port = 7400 + 250 * domain + 10 + 2 * pid;
    pq.wire_protocol().builtin.initialPeersList.push_back(l);
  }
  auto* dp = DomainParticipantFactory::get_instance()->create_participant(domain, pq);
  if (!dp) throw std::runtime_error("Fast DDS: no participant");
  return dp;
}

static Topic* topic(DomainParticipant* dp, const std::string& ros_name, TopicDataType* t) {
  TypeSupport ts(t);
  ts.register_type(dp);
  Topic* topic = dp->create_topic("rt" + ros_name, ts.get_type_name(), TOPIC_QOS_DEFAULT);
  if (!topic) throw std::runtime_error("Fast DDS: topic " + ros_name);
  return topic;
}

// ROS 2 style QoS of a writer (DataWriterQos) or reader (DataReaderQos); no data sharing, so samples cross UDP.
template <class Q>
static Q qos(Q q, bool reliable, bool transient_local, int depth) {
  q.reliability().kind = reliable ? RELIABLE_RELIABILITY_QOS : BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = transient_local ? TRANSIENT_LOCAL_DURABILITY_QOS : VOLATILE_DURABILITY_QOS;
  q.history().kind = KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  q.data_sharing().off();
  return q;
}
static DataWriterQos writer_qos(bool reliable, bool transient_local, int depth) {
  return qos(DATAWRITER_QOS_DEFAULT, reliable, transient_local, depth);
}
static DataReaderQos reader_qos(bool reliable, bool transient_local, int depth) {
  return qos(DATAREADER_QOS_DEFAULT, reliable, transient_local, depth);
}

// Takes every sample of type M as it arrives and writes its dump.
template <class M>
class Dumper : public DataReaderListener {
 public:
  Dumper(peer::Out& out, std::string topic, std::function<void(peer::Json&, const M&)> dump)
      : out_(out), topic_(std::move(topic)), dump_(std::move(dump)) {}
  void on_data_available(DataReader* r) override {
    M m;
    SampleInfo info;
    while (r->take_next_sample(&m, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      uint64_t t = peer::now_ns();
      peer::Json j;
      dump_(j, m);
      out_.line(topic_, t, j);
    }
  }
  void on_requested_incompatible_qos(DataReader*, const RequestedIncompatibleQosStatus& s) override {
    std::fprintf(stderr, "peer: incompatible QoS on %s (policy id %u)\n", topic_.c_str(), s.last_policy_id);
  }

 private:
  peer::Out& out_;
  std::string topic_;
  std::function<void(peer::Json&, const M&)> dump_;
};

struct Node {
  DomainParticipant* dp;
  Publisher* pub;
  Subscriber* sub;
  std::vector<std::unique_ptr<DataReaderListener>> listeners;

  explicit Node(int domain) : dp(participant(domain)) {
    pub = dp->create_publisher(PUBLISHER_QOS_DEFAULT);
    sub = dp->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
  }
  ~Node() {
    dp->delete_contained_entities();
    DomainParticipantFactory::get_instance()->delete_participant(dp);
  }
  template <class M, class T>
  void listen(peer::Out& out, const std::string& name, void (*dump)(peer::Json&, const M&), const DataReaderQos& q) {
    auto* l = new Dumper<M>(out, name, dump);
    listeners.emplace_back(l);
    if (!sub->create_datareader(topic(dp, name, new T()), q, l)) throw std::runtime_error("reader " + name);
  }
};

static void set_header(std_msgs::msg::dds_::Header_& h, uint64_t stamp, const std::string& frame) {
  h.stamp().sec(int32_t(stamp / 1000000000ull));
  h.stamp().nanosec(uint32_t(stamp % 1000000000ull));
  h.frame_id(frame);
}

static int camera(const peer::Args& a) {
  peer::Feed fd = peer::load_feed(a.feed);
  peer::Out out(a.out);
  Node n(a.domain);
  bool rel = a.reliability == "reliable";
  // Sunlit's outputs, at the QoS of a default rclcpp subscription (reliable, keep last 10)
  auto oq = reader_qos(true, false, 10);
  n.listen<vision_msgs::msg::dds_::Detection2DArray_, vision_msgs::msg::dds_::Detection2DArray_PubSubType>(
      out, a.ns + "/detections", dump_detections<vision_msgs::msg::dds_::Detection2DArray_>, oq);
  n.listen<gm::PoseArray_, gm::PoseArray_PubSubType>(out, a.ns + "/people", dump_pose_array<gm::PoseArray_>, oq);
  n.listen<visualization_msgs::msg::dds_::MarkerArray_, visualization_msgs::msg::dds_::MarkerArray_PubSubType>(
      out, a.ns + "/tracks/markers", dump_markers<visualization_msgs::msg::dds_::MarkerArray_>, oq);
  n.listen<gm::PointStamped_, gm::PointStamped_PubSubType>(out, a.ns + "/follow/target",
                                                           dump_point_stamped<gm::PointStamped_>, oq);
  n.listen<std_msgs::msg::dds_::String_, std_msgs::msg::dds_::String_PubSubType>(
      out, a.ns + "/follow/state", dump_string<std_msgs::msg::dds_::String_>, oq);
  n.listen<sm::PointCloud2_, sm::PointCloud2_PubSubType>(out, a.ns + "/cloud", dump_cloud<sm::PointCloud2_>, oq);
  n.listen<sm::Image_, sm::Image_PubSubType>(out, a.ns + "/registered/image_depth", dump_image<sm::Image_>, oq);
  n.listen<sm::CameraInfo_, sm::CameraInfo_PubSubType>(out, a.ns + "/registered/camera_info",
                                                       dump_camera_info<sm::CameraInfo_>, oq);

  auto iq = writer_qos(rel, false, 5);
  DataWriter* depth = n.pub->create_datawriter(topic(n.dp, "/kinect2/sd/image_depth", new sm::Image_PubSubType()), iq);
  DataWriter* ir = n.pub->create_datawriter(topic(n.dp, "/kinect2/sd/image_ir", new sm::Image_PubSubType()), iq);
  DataWriter* info =
      n.pub->create_datawriter(topic(n.dp, "/kinect2/sd/camera_info", new sm::CameraInfo_PubSubType()), iq);
  DataWriter* color_info =
      n.pub->create_datawriter(topic(n.dp, "/kinect2/hd/camera_info", new sm::CameraInfo_PubSubType()), iq);
  DataWriter* tf = n.pub->create_datawriter(
      topic(n.dp, "/tf_static", new tf2_msgs::msg::dds_::TFMessage_PubSubType()), writer_qos(true, true, 1));
  if (!depth || !ir || !info || !color_info || !tf) throw std::runtime_error("Fast DDS: writers");

  tf2_msgs::msg::dds_::TFMessage_ tfm;
  gm::TransformStamped_ ts;
  set_header(ts.header(), peer::now_ns(), fd.color_frame);
  ts.child_frame_id(fd.depth_frame);
  ts.transform().translation().x(fd.t[0]);
  ts.transform().translation().y(fd.t[1]);
  ts.transform().translation().z(fd.t[2]);
  ts.transform().rotation().x(fd.q[0]);
  ts.transform().rotation().y(fd.q[1]);
  ts.transform().rotation().z(fd.q[2]);
  ts.transform().rotation().w(fd.q[3]);
  tfm.transforms().push_back(ts);
  tf->write(&tfm);

  // wait until the node's depth, IR and camera_info subscriptions matched
  auto matched = [](DataWriter* w) {
    PublicationMatchedStatus s;
    w->get_publication_matched_status(s);
    return s.current_count;
  };
  auto t0 = peer::now_ns();
  while ((matched(depth) == 0 || matched(ir) == 0 || matched(info) == 0) && peer::now_ns() - t0 < a.wait_s * 1e9)
    peer::sleep_s(0.02);
  std::fprintf(stderr, "peer: %d/%d/%d subscriber(s) after %.1f s\n", matched(depth), matched(ir), matched(info),
               (peer::now_ns() - t0) / 1e9);
  peer::sleep_s(0.5);  // the node's other subscriptions come with the same participant

  auto camera_info = [](const peer::Intrinsics& c) {
    sm::CameraInfo_ ci;
    ci.height(c.height);
    ci.width(c.width);
    ci.distortion_model(c.distortion_model);
    ci.d(c.d);
    for (int i = 0; i < 9; i++) ci.k()[i] = c.k[i], ci.r()[i] = c.r[i];
    for (int i = 0; i < 12; i++) ci.p()[i] = c.p[i];
    return ci;
  };
  sm::CameraInfo_ ci = camera_info(fd.depth_cam), cci = camera_info(fd.color_cam);
  sm::Image_ img;
  img.height(fd.height);
  img.width(fd.width);
  img.encoding("16UC1");
  img.is_bigendian(0);
  img.step(fd.width * 2);

  FILE* log = a.log.empty() ? nullptr : std::fopen(a.log.c_str(), "w");
  if (log) std::fprintf(log, "frame,stamp_ns\n");
  const double period = 1.0 / a.rate;
  auto start = std::chrono::steady_clock::now();
  size_t k = 0;
  for (int rep = 0; rep < a.repeat; rep++) {
    for (size_t f = 0; f < fd.depth.size(); f++, k++) {
      std::this_thread::sleep_until(start + std::chrono::duration<double>(k * period));
      uint64_t n = peer::now_ns();
      uint64_t stamp = n - n % 1000;
      set_header(ci.header(), stamp, fd.depth_frame);
      info->write(&ci);
      set_header(cci.header(), stamp, fd.color_frame);
      color_info->write(&cci);
      set_header(img.header(), stamp, fd.depth_frame);
      img.data(fd.depth[f]);
      depth->write(&img);
      img.data(fd.ir[f]);
      ir->write(&img);
      if (log) std::fprintf(log, "%zu,%" PRIu64 "\n", f, stamp);
    }
  }
  if (log) std::fclose(log);
  std::fprintf(stderr, "peer: published %zu frames\n", k);
  peer::sleep_s(a.linger_s);
  return 0;
}

static int listen(const peer::Args& a) {
  peer::Out out(a.out);
  Node n(a.domain);
  // as a ROS 2 camera consumer: images and camera_info best effort (sensor_data), /tf_static as tf2's listener
  auto q = reader_qos(a.reliability == "reliable", false, 5);
  n.listen<sm::Image_, sm::Image_PubSubType>(out, "/kinect2/sd/image_depth", dump_image<sm::Image_>, q);
  n.listen<sm::Image_, sm::Image_PubSubType>(out, "/kinect2/sd/image_ir", dump_image<sm::Image_>, q);
  n.listen<sm::CameraInfo_, sm::CameraInfo_PubSubType>(out, "/kinect2/sd/camera_info", dump_camera_info<sm::CameraInfo_>,
                                                       q);
  n.listen<sm::CameraInfo_, sm::CameraInfo_PubSubType>(out, "/kinect2/hd/camera_info", dump_camera_info<sm::CameraInfo_>,
                                                       q);
  n.listen<tf2_msgs::msg::dds_::TFMessage_, tf2_msgs::msg::dds_::TFMessage_PubSubType>(
      out, "/tf_static", dump_tf<tf2_msgs::msg::dds_::TFMessage_>, reader_qos(true, true, 1));
  auto t0 = peer::now_ns();
  while (peer::now_ns() - t0 < a.duration_s * 1e9) {
    if (a.min_samples > 0 && out.count("/kinect2/sd/image_depth") >= size_t(a.min_samples)) break;
    peer::sleep_s(0.05);
  }
  peer::sleep_s(0.2);
  return 0;
}

int main(int argc, char** argv) { return peer::run_main(argc, argv, "peer_fastdds", camera, listen); }
