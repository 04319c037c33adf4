//! ROS 2 over DDS without a ROS install (feature `ros2`): a node on `ros2-client` (pure Rust, RustDDS), the
//! messages Sunlit exchanges as serde types in their ROS 2 (Jazzy) layouts, and conversion from camera messages to
//! typed images.
//!
//! Why DDS (ros2-client / RustDDS) and not Zenoh: a stock ROS 2 install talks DDS (RTPS) out of the box
//! (rmw_fastrtps / rmw_cyclonedds, the default RMWs of Humble and Jazzy), so Sunlit's topics show up in
//! `ros2 topic list` and rviz with no bridge; Zenoh needs `rmw_zenoh` and a router on the ROS side. ros2-client
//! also publishes the ROS graph information (`ros_discovery_info`), so the node is listed by `ros2 node list`.
//!
//! QoS (see [`camera_qos`], [`output_qos`]): cameras in best effort, keep-last 5 (a best-effort subscriber matches
//! reliable and best-effort publishers alike; most ROS 2 camera drivers publish on the best-effort `sensor_data`
//! profile, which a reliable subscriber never matches); outputs reliable, keep-last 10, volatile. DDS refuses an
//! incompatible match silently, so [`Ros2Node::check_matching`] compares every discovered remote endpoint on our
//! topics with what we offer or request and names the topic and the policy.
//!
//! Interfaces ([`NetworkInterfaces`]): by default DDS announces itself on every interface (as ROS 2 does);
//! `--interface lo` keeps discovery, multicast and the advertised locators on the named ones.

use crate::ros::{
    CameraInfoMsg, CompressedImageMsg, Header as RosHeader, ImageMsg, PointCloud2Msg, Roi,
    TfMessage, Time as RosTime, TransformStampedMsg,
};
use crate::{IoError, Result};
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, QosProfile,
};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::collections::BTreeSet;
use std::net::IpAddr;

pub use ros2_client::Subscription;

/// A sample serialized with trailing zero bytes up to a multiple of 4 bytes. RustDDS 0.15 pads a DATA submessage to
/// 4 bytes but not the last DATA_FRAG of a fragmented sample, and Cyclone DDS drops such a submessage as malformed
/// (RTPS submessages are 4-byte aligned), so a large sample of odd size (a `PointCloud2` ends with a bool) never
/// arrives there. Padding the sample itself keeps every fragment aligned; DDS readers ignore the trailing zeros (the
/// same bytes RustDDS appends to unfragmented samples).
struct Padded<M>(M);

impl<M> std::fmt::Debug for Padded<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("sample")
    }
}

/// Counts the bytes written to it.
struct Count(usize);

impl std::io::Write for Count {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.0 += b.len();
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The CDR body size of `m` (alignment from the body's start, after the 4-byte encapsulation header).
fn cdr_len<M: Serialize>(m: &M) -> std::result::Result<usize, String> {
    let mut c = Count(0);
    ros2_client::dds::rustdds::cdr_encoding::to_writer::<_, byteorder::LittleEndian, _>(&mut c, m)
        .map_err(|e| e.to_string())?;
    Ok(c.0)
}

impl<M: Serialize> Serialize for Padded<M> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::{Error, SerializeTuple};
        let pad = (4 - cdr_len(&self.0).map_err(S::Error::custom)? % 4) % 4;
        let mut t = s.serialize_tuple(1 + pad)?;
        t.serialize_element(&self.0)?;
        for _ in 0..pad {
            t.serialize_element(&0u8)?;
        }
        t.end()
    }
}

/// A publisher of `M` (samples padded to 4 bytes, see `Padded`).
pub struct Publisher<M: Serialize> {
    inner: ros2_client::Publisher<Padded<M>>,
}

impl<M: Serialize> Publisher<M> {
    /// Sends one sample to every matched subscription.
    pub fn publish(&self, m: M) -> Result<()> {
        self.inner
            .publish(Padded(m))
            .map_err(|e| mw("publish", format!("{e:?}")))
    }

    /// Matched subscriptions; `node` must be the one that created this publisher.
    pub fn get_subscription_count(&self, node: &Node) -> usize {
        self.inner.get_subscription_count(node)
    }
}

mod build;
pub mod camera;
mod wait;

pub use build::{PersonBox, TrackMark, GROUND_FRAME};
pub use wait::Waiter;

fn mw(what: impl Into<String>, e: impl std::fmt::Display) -> IoError {
    IoError::Middleware {
        what: what.into(),
        reason: e.to_string(),
    }
}

/// The serde forms of the ROS 2 messages (field order = wire order).
// Fields are undocumented on purpose: each struct mirrors the ROS 2 message definition it names (its `.msg` file in
// builtin_interfaces, std_msgs, geometry_msgs, sensor_msgs, vision_msgs, visualization_msgs, tf2_msgs), field for
// field, and the meaning of every field is that definition's.
#[allow(missing_docs)]
pub mod msg {
    use serde::{Deserialize, Serialize};

    /// builtin_interfaces/msg/Time
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct Time {
        pub sec: i32,
        pub nanosec: u32,
    }
    impl Time {
        /// From nanoseconds since the epoch (seconds wrap past 2038, as `int32` does).
        pub fn from_ns(ns: u64) -> Self {
            Self {
                sec: (ns / 1_000_000_000) as i32,
                nanosec: (ns % 1_000_000_000) as u32,
            }
        }
        /// Nanoseconds since the epoch (negative seconds count as 0).
        pub fn to_ns(&self) -> u64 {
            (self.sec.max(0) as u64) * 1_000_000_000 + self.nanosec as u64
        }
    }
    /// std_msgs/msg/Header
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct Header {
        pub stamp: Time,
        pub frame_id: String,
    }
    /// sensor_msgs/msg/Image
    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    pub struct Image {
        pub header: Header,
        pub height: u32,
        pub width: u32,
        pub encoding: String,
        pub is_bigendian: u8,
        pub step: u32,
        #[serde(with = "serde_bytes")]
        pub data: Vec<u8>,
    }
    /// geometry_msgs/msg/Point
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct Point {
        pub x: f64,
        pub y: f64,
        pub z: f64,
    }
    /// geometry_msgs/msg/Quaternion
    #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
    pub struct Quaternion {
        pub x: f64,
        pub y: f64,
        pub z: f64,
        pub w: f64,
    }
    impl Default for Quaternion {
        fn default() -> Self {
            Self {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            }
        }
    }
    /// geometry_msgs/msg/Pose
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct Pose {
        pub position: Point,
        pub orientation: Quaternion,
    }
    /// geometry_msgs/msg/PoseArray
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct PoseArray {
        pub header: Header,
        pub poses: Vec<Pose>,
    }
    /// geometry_msgs/msg/PointStamped
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct PointStamped {
        pub header: Header,
        pub point: Point,
    }
    /// std_msgs/msg/String
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct StringMsg {
        pub data: String,
    }
    /// A `float64[36]` (serde derives stop at 32 elements).
    #[derive(Debug, Clone, PartialEq)]
    pub struct Covariance(pub [f64; 36]);
    impl Default for Covariance {
        fn default() -> Self {
            Self([0.0; 36])
        }
    }
    impl Serialize for Covariance {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            use serde::ser::SerializeTuple;
            let mut t = s.serialize_tuple(36)?;
            for v in &self.0 {
                t.serialize_element(v)?;
            }
            t.end()
        }
    }
    impl<'de> Deserialize<'de> for Covariance {
        fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct V;
            impl<'de> serde::de::Visitor<'de> for V {
                type Value = Covariance;
                fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                    f.write_str("36 float64")
                }
                fn visit_seq<A: serde::de::SeqAccess<'de>>(
                    self,
                    mut a: A,
                ) -> Result<Covariance, A::Error> {
                    let mut c = [0.0; 36];
                    for (i, v) in c.iter_mut().enumerate() {
                        *v = a
                            .next_element()?
                            .ok_or_else(|| serde::de::Error::invalid_length(i, &self))?;
                    }
                    Ok(Covariance(c))
                }
            }
            d.deserialize_tuple(36, V)
        }
    }
    /// geometry_msgs/msg/PoseWithCovariance
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct PoseWithCovariance {
        pub pose: Pose,
        pub covariance: Covariance,
    }
    /// vision_msgs/msg/ObjectHypothesis
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct ObjectHypothesis {
        pub class_id: String,
        pub score: f64,
    }
    /// vision_msgs/msg/ObjectHypothesisWithPose
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct ObjectHypothesisWithPose {
        pub hypothesis: ObjectHypothesis,
        pub pose: PoseWithCovariance,
    }
    /// vision_msgs/msg/Point2D
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct Point2D {
        pub x: f64,
        pub y: f64,
    }
    /// vision_msgs/msg/Pose2D (vision_msgs 4.x)
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct Pose2D {
        pub position: Point2D,
        pub theta: f64,
    }
    /// vision_msgs/msg/BoundingBox2D
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct BoundingBox2D {
        pub center: Pose2D,
        pub size_x: f64,
        pub size_y: f64,
    }
    /// vision_msgs/msg/Detection2D (vision_msgs 4.x, Humble and later)
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct Detection2D {
        pub header: Header,
        pub results: Vec<ObjectHypothesisWithPose>,
        pub bbox: BoundingBox2D,
        pub id: String,
    }
    /// vision_msgs/msg/Detection2DArray
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct Detection2DArray {
        pub header: Header,
        pub detections: Vec<Detection2D>,
    }
    /// std_msgs/msg/ColorRGBA
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct ColorRgba {
        pub r: f32,
        pub g: f32,
        pub b: f32,
        pub a: f32,
    }
    /// builtin_interfaces/msg/Duration
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct Duration {
        pub sec: i32,
        pub nanosec: u32,
    }
    /// sensor_msgs/msg/CompressedImage
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct CompressedImage {
        pub header: Header,
        pub format: String,
        #[serde(with = "serde_bytes")]
        pub data: Vec<u8>,
    }
    /// visualization_msgs/msg/UVCoordinate
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct UvCoordinate {
        pub uv: [f32; 2],
    }
    /// visualization_msgs/msg/MeshFile
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct MeshFile {
        pub filename: String,
        #[serde(with = "serde_bytes")]
        pub data: Vec<u8>,
    }
    /// visualization_msgs/msg/Marker in its Iron / Jazzy layout (texture and mesh_file fields; Humble's lacks them)
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct Marker {
        pub header: Header,
        pub ns: String,
        pub id: i32,
        #[serde(rename = "type")]
        pub kind: i32,
        pub action: i32,
        pub pose: Pose,
        pub scale: Point,
        pub color: ColorRgba,
        pub lifetime: Duration,
        pub frame_locked: bool,
        pub points: Vec<Point>,
        pub colors: Vec<ColorRgba>,
        pub texture_resource: String,
        pub texture: CompressedImage,
        pub uv_coordinates: Vec<UvCoordinate>,
        pub text: String,
        pub mesh_resource: String,
        pub mesh_file: MeshFile,
        pub mesh_use_embedded_materials: bool,
    }
    impl Marker {
        /// `type`: a cylinder (`scale` x, y = diameters, z = height).
        pub const CYLINDER: i32 = 3;
        /// `type`: text facing the viewer (`scale.z` = letter height).
        pub const TEXT_VIEW_FACING: i32 = 9;
        /// `action`: add or modify the marker.
        pub const ADD: i32 = 0;
        /// `action`: delete all markers (only those of `ns` when it is set).
        pub const DELETEALL: i32 = 3;
    }
    /// sensor_msgs/msg/RegionOfInterest
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct RegionOfInterest {
        pub x_offset: u32,
        pub y_offset: u32,
        pub height: u32,
        pub width: u32,
        pub do_rectify: bool,
    }
    /// sensor_msgs/msg/CameraInfo
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct CameraInfo {
        pub header: Header,
        pub height: u32,
        pub width: u32,
        pub distortion_model: String,
        pub d: Vec<f64>,
        pub k: [f64; 9],
        pub r: [f64; 9],
        pub p: [f64; 12],
        pub binning_x: u32,
        pub binning_y: u32,
        pub roi: RegionOfInterest,
    }
    /// geometry_msgs/msg/Transform
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct Transform {
        pub translation: Point,
        pub rotation: Quaternion,
    }
    /// geometry_msgs/msg/TransformStamped
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct TransformStamped {
        pub header: Header,
        pub child_frame_id: String,
        pub transform: Transform,
    }
    /// tf2_msgs/msg/TFMessage
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct TfMessage {
        pub transforms: Vec<TransformStamped>,
    }
    /// sensor_msgs/msg/PointField
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct PointField {
        pub name: String,
        pub offset: u32,
        pub datatype: u8,
        pub count: u32,
    }
    /// sensor_msgs/msg/PointCloud2
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct PointCloud2 {
        pub header: Header,
        pub height: u32,
        pub width: u32,
        pub fields: Vec<PointField>,
        pub is_bigendian: bool,
        pub point_step: u32,
        pub row_step: u32,
        #[serde(with = "serde_bytes")]
        pub data: Vec<u8>,
        pub is_dense: bool,
    }
    /// visualization_msgs/msg/MarkerArray
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct MarkerArray {
        pub markers: Vec<Marker>,
    }
}

impl msg::Image {
    /// As a borrowed [`ImageMsg`] for the converters in `crate::ros`.
    pub fn as_image_msg(&self) -> ImageMsg<'_> {
        ImageMsg {
            header: RosHeader {
                stamp: RosTime {
                    sec: self.header.stamp.sec as i64,
                    nanosec: self.header.stamp.nanosec,
                },
                frame_id: self.header.frame_id.clone(),
                seq: 0,
            },
            height: self.height,
            width: self.width,
            encoding: self.encoding.clone(),
            is_bigendian: self.is_bigendian != 0,
            step: self.step,
            data: Cow::Borrowed(&self.data),
        }
    }
    /// From a decoded [`ImageMsg`] (its ROS 1 `seq` dropped).
    pub fn from_image_msg(m: ImageMsg) -> Self {
        Self {
            header: msg::Header {
                stamp: msg::Time {
                    sec: m.header.stamp.sec as i32,
                    nanosec: m.header.stamp.nanosec,
                },
                frame_id: m.header.frame_id,
            },
            height: m.height,
            width: m.width,
            encoding: m.encoding,
            is_bigendian: m.is_bigendian as u8,
            step: m.step,
            data: m.data.into_owned(),
        }
    }
}

fn header_from(h: &RosHeader) -> msg::Header {
    msg::Header {
        stamp: msg::Time {
            sec: h.stamp.sec.clamp(i32::MIN as i64, i32::MAX as i64) as i32,
            nanosec: h.stamp.nanosec,
        },
        frame_id: h.frame_id.clone(),
    }
}

fn header_to(h: &msg::Header) -> RosHeader {
    RosHeader {
        stamp: RosTime {
            sec: h.stamp.sec as i64,
            nanosec: h.stamp.nanosec,
        },
        frame_id: h.frame_id.clone(),
        seq: 0,
    }
}

impl msg::CompressedImage {
    /// As a borrowed [`CompressedImageMsg`] for the decoders in `crate::ros` (the bag readers' decoders).
    pub fn as_compressed_msg(&self) -> CompressedImageMsg<'_> {
        CompressedImageMsg {
            header: header_to(&self.header),
            format: self.format.clone(),
            data: Cow::Borrowed(&self.data),
        }
    }
}

impl msg::CameraInfo {
    /// From the codec's [`CameraInfoMsg`].
    pub fn from_msg(m: &CameraInfoMsg) -> Self {
        Self {
            header: header_from(&m.header),
            height: m.height,
            width: m.width,
            distortion_model: m.distortion_model.clone(),
            d: m.d.clone(),
            k: m.k,
            r: m.r,
            p: m.p,
            binning_x: m.binning_x,
            binning_y: m.binning_y,
            roi: msg::RegionOfInterest {
                x_offset: m.roi.x_offset,
                y_offset: m.roi.y_offset,
                height: m.roi.height,
                width: m.roi.width,
                do_rectify: m.roi.do_rectify,
            },
        }
    }
    /// As the codec's [`CameraInfoMsg`] (for `crate::ros::rig_calibration`).
    pub fn to_msg(&self) -> CameraInfoMsg {
        CameraInfoMsg {
            header: header_to(&self.header),
            height: self.height,
            width: self.width,
            distortion_model: self.distortion_model.clone(),
            d: self.d.clone(),
            k: self.k,
            r: self.r,
            p: self.p,
            binning_x: self.binning_x,
            binning_y: self.binning_y,
            roi: Roi {
                x_offset: self.roi.x_offset,
                y_offset: self.roi.y_offset,
                height: self.roi.height,
                width: self.roi.width,
                do_rectify: self.roi.do_rectify,
            },
        }
    }
}

impl msg::TfMessage {
    /// From the codec's [`TfMessage`].
    pub fn from_msg(m: &TfMessage) -> Self {
        Self {
            transforms: m
                .transforms
                .iter()
                .map(|t| msg::TransformStamped {
                    header: header_from(&t.header),
                    child_frame_id: t.child_frame_id.clone(),
                    transform: msg::Transform {
                        translation: msg::Point {
                            x: t.translation[0],
                            y: t.translation[1],
                            z: t.translation[2],
                        },
                        rotation: msg::Quaternion {
                            x: t.rotation[0],
                            y: t.rotation[1],
                            z: t.rotation[2],
                            w: t.rotation[3],
                        },
                    },
                })
                .collect(),
        }
    }
    /// As the codec's [`TfMessage`].
    pub fn to_msg(&self) -> TfMessage {
        TfMessage {
            transforms: self
                .transforms
                .iter()
                .map(|t| {
                    let (p, q) = (t.transform.translation, t.transform.rotation);
                    TransformStampedMsg {
                        header: header_to(&t.header),
                        child_frame_id: t.child_frame_id.clone(),
                        translation: [p.x, p.y, p.z],
                        rotation: [q.x, q.y, q.z, q.w],
                    }
                })
                .collect(),
        }
    }
}

impl msg::PointCloud2 {
    /// From the codec's [`PointCloud2Msg`] (its data copied).
    pub fn from_msg(m: PointCloud2Msg) -> Self {
        Self {
            header: header_from(&m.header),
            height: m.height,
            width: m.width,
            fields: m
                .fields
                .into_iter()
                .map(|f| msg::PointField {
                    name: f.name,
                    offset: f.offset,
                    datatype: f.datatype,
                    count: f.count,
                })
                .collect(),
            is_bigendian: m.is_bigendian,
            point_step: m.point_step,
            row_step: m.row_step,
            data: m.data.into_owned(),
            is_dense: m.is_dense,
        }
    }
}

/// QoS of the camera calibration the player publishes (`camera_info`, `/tf_static`): reliable, transient-local,
/// keep last 1 — ROS 1's latched topics, so a node that starts late still gets it (tf2's static listener asks for
/// exactly this on `/tf_static`).
pub fn latched_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(ros2_client::qos::WhenFull::DEFAULT)
        .durability(ros2_client::qos::Durability::TransientLocal)
        .history(ros2_client::qos::History::KeepLast { depth: 1 })
}

/// QoS of subscribed camera topics (images, `camera_info`): best effort, keep last 5, volatile, which matches both
/// `sensor_data` (best-effort) and reliable publishers; `reliable` insists on reliable delivery (and then matches
/// reliable publishers only).
pub fn camera_qos(reliable: bool) -> QosProfile {
    let q = QosProfile::subscription_default()
        .durability(ros2_client::qos::Durability::Volatile)
        .history(ros2_client::qos::History::KeepLast { depth: 5 });
    if reliable {
        q.reliability_reliable(ros2_client::qos::WhenFull::DEFAULT)
    } else {
        q.reliability_best_effort()
    }
}

/// QoS of published camera images (`sunlit node play`): reliable, keep last 5, volatile — a reliable writer serves
/// best-effort and reliable readers alike.
pub fn camera_publisher_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(ros2_client::qos::WhenFull::DEFAULT)
        .durability(ros2_client::qos::Durability::Volatile)
        .history(ros2_client::qos::History::KeepLast { depth: 5 })
}

/// QoS of Sunlit's outputs: reliable, keep last 10, volatile.
pub fn output_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(ros2_client::qos::WhenFull::DEFAULT)
        .durability(ros2_client::qos::Durability::Volatile)
        .history(ros2_client::qos::History::KeepLast { depth: 10 })
}

/// The network interfaces DDS may use: all (the default, as ROS 2), or the named ones (`lo`, `eth0`) or addresses.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub enum NetworkInterfaces {
    /// Every interface.
    #[default]
    All,
    /// Only these interfaces (names or addresses).
    Only(Vec<String>),
}

impl NetworkInterfaces {
    /// From `--interface` values (empty: all).
    pub fn from_args(names: &[String]) -> Self {
        if names.is_empty() {
            Self::All
        } else {
            Self::Only(names.to_vec())
        }
    }

    /// The IPv4 and IPv6 addresses of the named interfaces (`None`: all). A name that is neither a local interface
    /// nor an address is an error listing the interfaces there are.
    pub fn addresses(&self) -> Result<Option<Vec<IpAddr>>> {
        let Self::Only(names) = self else {
            return Ok(None);
        };
        let ifaces = netdev::get_interfaces();
        let mut out = Vec::new();
        for n in names {
            if let Ok(ip) = n.parse::<IpAddr>() {
                out.push(ip);
                continue;
            }
            let Some(i) = ifaces.iter().find(|i| &i.name == n) else {
                let have: Vec<&str> = ifaces.iter().map(|i| i.name.as_str()).collect();
                return Err(IoError::Middleware {
                    what: format!("--interface {n}"),
                    reason: format!("no such network interface (there are: {})", have.join(", ")),
                });
            };
            let before = out.len();
            out.extend(i.ipv4.iter().map(|a| IpAddr::V4(a.addr())));
            out.extend(i.ipv6.iter().map(|a| IpAddr::V6(a.addr())));
            if out.len() == before {
                return Err(IoError::Middleware {
                    what: format!("--interface {n}"),
                    reason: "the interface has no IP address".into(),
                });
            }
        }
        Ok(Some(out))
    }
}

/// A remote endpoint on one of our topics that DDS will not match with ours.
#[derive(Debug, Clone, PartialEq)]
pub struct MatchProblem {
    /// The ROS topic name (`/kinect2/sd/image_depth`).
    pub topic: String,
    /// `"reliability"`, `"durability"`, … or `"type"` (same topic, another message type).
    pub policy: String,
    /// What the remote endpoint offers (a writer) or requests (a reader), and what ours does.
    pub remote: String,
    /// See `remote`: what our endpoint offers or requests.
    pub local: String,
    /// True when ours is a subscription (the remote is a publisher).
    pub local_is_reader: bool,
}

impl std::fmt::Display for MatchProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (remote, local) = if self.local_is_reader {
            ("a publisher offers", "this subscription requests")
        } else {
            ("a subscriber requests", "this publisher offers")
        };
        write!(
            f,
            "incompatible {} on {}: {remote} {}, {local} {} — DDS will not deliver between them",
            self.policy, self.topic, self.remote, self.local
        )
    }
}

struct Endpoint {
    ros_topic: String,
    dds_topic: String,
    type_name: String,
    qos: ros2_client::dds::rustdds::QosPolicies,
    reader: bool,
}

/// A ROS 2 node.
pub struct Ros2Node {
    node: Node,
    participant: ros2_client::dds::rustdds::DomainParticipant,
    endpoints: Vec<Endpoint>,
    /// (remote endpoint, our endpoint index) pairs already reported.
    reported: BTreeSet<(ros2_client::dds::rustdds::GUID, usize)>,
}

fn policy_name(p: ros2_client::dds::rustdds::qos::QosPolicyId) -> String {
    format!("{p:?}").to_lowercase()
}

/// One QoS policy's value as a ROS user names it.
fn policy_value(q: &ros2_client::dds::rustdds::QosPolicies, policy: &str) -> String {
    use ros2_client::dds::rustdds::policy;
    match policy {
        "reliability" => match q.reliability() {
            Some(policy::Reliability::Reliable { .. }) => "reliable".into(),
            Some(policy::Reliability::BestEffort) | None => "best effort".into(),
        },
        "durability" => match q.durability() {
            Some(policy::Durability::Volatile) | None => "volatile".into(),
            Some(policy::Durability::TransientLocal) => "transient local".into(),
            Some(d) => format!("{d:?}").to_lowercase(),
        },
        "deadline" => format!("{:?}", q.deadline()),
        "liveliness" => format!("{:?}", q.liveliness()),
        "ownership" => format!("{:?}", q.ownership()),
        "destinationorder" => format!("{:?}", q.destination_order()),
        "presentation" => format!("{:?}", q.presentation()),
        _ => "(see the DDS log)".into(),
    }
}

fn split(topic: &str) -> (String, String) {
    match topic.rsplit_once('/') {
        Some(("", b)) => ("/".into(), b.into()),
        Some((ns, b)) => (ns.into(), b.into()),
        None => ("/".into(), topic.into()),
    }
}

impl Ros2Node {
    /// Joins DDS domain `domain_id` as node `name` in `namespace`, on every network interface.
    pub fn new(namespace: &str, name: &str, domain_id: u16) -> Result<Self> {
        Self::on(namespace, name, domain_id, &NetworkInterfaces::All)
    }

    /// Joins DDS domain `domain_id` as node `name` in `namespace`, announcing itself and joining multicast only on
    /// `interfaces`.
    pub fn on(
        namespace: &str,
        name: &str,
        domain_id: u16,
        interfaces: &NetworkInterfaces,
    ) -> Result<Self> {
        let ctx = match interfaces.addresses()? {
            None => Context::with_options(ContextOptions::new().domain_id(domain_id)),
            Some(addrs) => {
                let dp = ros2_client::dds::rustdds::DomainParticipantBuilder::new(domain_id)
                    .with_only_networks(addrs)
                    .build()
                    .map_err(|e| mw("DDS participant", e))?;
                Context::from_domain_participant(dp)
            }
        }
        .map_err(|e| mw("DDS participant", e))?;
        let participant = ctx.domain_participant();
        let mut node = ctx
            .new_node(
                NodeName::new(namespace, name).map_err(|e| mw("node name", e))?,
                NodeOptions::new().enable_rosout(false),
            )
            .map_err(|e| mw("node", e))?;
        // the spinner keeps the ROS graph (ros_discovery_info, matched counts); it ends when the node is dropped
        let spinner = node.spinner().map_err(|e| mw("spinner", e))?;
        std::thread::Builder::new()
            .name("ros2-spinner".into())
            .spawn(move || {
                let _ = futures::executor::block_on(spinner.spin());
            })
            .map_err(|e| mw("spinner thread", e))?;
        Ok(Self {
            node,
            participant,
            endpoints: Vec::new(),
            reported: BTreeSet::new(),
        })
    }

    fn remember(
        &mut self,
        topic: &str,
        t: &ros2_client::dds::rustdds::Topic,
        qos: &QosProfile,
        reader: bool,
    ) {
        use ros2_client::dds::rustdds::TopicDescription;
        self.endpoints.push(Endpoint {
            ros_topic: topic.into(),
            dds_topic: t.name(),
            type_name: t.get_type().name().to_string(),
            qos: qos.into(),
            reader,
        });
    }

    /// Remote endpoints discovered on our topics that DDS refuses to match with ours (an incompatible QoS policy, or
    /// another message type), each reported once. Cheap enough to call about once a second.
    pub fn check_matching(&mut self) -> Vec<MatchProblem> {
        use ros2_client::dds::rustdds::RTPSEntity;
        let own = self.participant.guid().prefix;
        let mut out = Vec::new();
        let writers = self.participant.discovered_writers();
        let readers = self.participant.discovered_readers();
        let remote = writers
            .iter()
            .map(|w| {
                let d = &w.publication_topic_data;
                (d.key, &d.topic_name, &d.type_name, d.qos(), true)
            })
            .chain(readers.iter().map(|r| {
                let d = &r.subscription_topic_data;
                (d.key(), d.topic_name(), d.type_name(), d.qos(), false)
            }));
        for (guid, topic, ty, qos, is_writer) in remote {
            if guid.prefix == own {
                continue;
            }
            for (i, e) in self.endpoints.iter().enumerate() {
                // a remote writer matters to our readers, a remote reader to our writers
                if e.reader != is_writer || &e.dds_topic != topic {
                    continue;
                }
                let problem = if ty != &e.type_name {
                    Some(("type".to_string(), ty.clone(), e.type_name.clone()))
                } else {
                    let (offered, requested) = if e.reader {
                        (&qos, &e.qos)
                    } else {
                        (&e.qos, &qos)
                    };
                    offered.compliance_failure_wrt(requested).map(|p| {
                        let p = policy_name(p);
                        (p.clone(), policy_value(&qos, &p), policy_value(&e.qos, &p))
                    })
                };
                if let Some((policy, remote, local)) = problem {
                    if self.reported.insert((guid, i)) {
                        out.push(MatchProblem {
                            topic: e.ros_topic.clone(),
                            policy,
                            remote,
                            local,
                            local_is_reader: e.reader,
                        });
                    }
                }
            }
        }
        out
    }

    fn topic(
        &mut self,
        topic: &str,
        pkg: &str,
        ty: &str,
        qos: &QosProfile,
    ) -> Result<ros2_client::dds::rustdds::Topic> {
        let (ns, base) = split(topic);
        let name = Name::new(&ns, &base).map_err(|e| mw(format!("topic name {topic}"), e))?;
        self.node
            .create_topic(&name, MessageTypeName::new(pkg, ty), qos)
            .map_err(|e| mw(format!("topic {topic}"), e))
    }

    /// The ros2-client node (e.g. for subscription counts).
    pub fn inner(&self) -> &Node {
        &self.node
    }

    /// A publisher of `pkg/msg/ty` on `topic`.
    pub fn publisher<M: Serialize>(
        &mut self,
        topic: &str,
        pkg: &str,
        ty: &str,
        qos: QosProfile,
    ) -> Result<Publisher<M>> {
        let t = self.topic(topic, pkg, ty, &qos)?;
        self.remember(topic, &t, &qos, false);
        self.node
            .create_publisher(&t, Some(qos))
            .map(|inner| Publisher { inner })
            .map_err(|e| mw(format!("publisher {topic}"), e))
    }

    /// A subscription to `pkg/msg/ty` on `topic`.
    pub fn subscription<M: 'static + for<'de> Deserialize<'de>>(
        &mut self,
        topic: &str,
        pkg: &str,
        ty: &str,
        qos: QosProfile,
    ) -> Result<Subscription<M>> {
        let t = self.topic(topic, pkg, ty, &qos)?;
        self.remember(topic, &t, &qos, true);
        self.node
            .create_subscription(&t, Some(qos))
            .map_err(|e| mw(format!("subscription {topic}"), e))
    }
}

/// Takes every message waiting on `sub` (errors counted, not fatal: a malformed sample must not stop the node).
pub fn take_all<M: 'static + for<'de> Deserialize<'de>>(
    sub: &Subscription<M>,
    errors: &mut usize,
) -> Vec<M> {
    take_all_received(sub, errors)
        .into_iter()
        .map(|(m, _)| m)
        .collect()
}

/// [`take_all`], each message with the time RustDDS received it (ns since the UNIX epoch; the last fragment's
/// arrival for a fragmented sample), which a late take does not change.
pub fn take_all_received<M: 'static + for<'de> Deserialize<'de>>(
    sub: &Subscription<M>,
    errors: &mut usize,
) -> Vec<(M, Option<u64>)> {
    let mut out = Vec::new();
    // a bounded number of failed takes per call, so a stream of bad samples cannot stall the caller
    for _ in 0..1000 {
        match sub.take() {
            Ok(Some((m, info))) => out.push((
                m,
                info.received_timestamp()
                    .and_then(|t| u64::try_from(t.to_nanos()).ok()),
            )),
            Ok(None) => return out,
            Err(e) => {
                if *errors == 0 {
                    eprintln!("warning: a sample could not be read: {e:?}");
                }
                *errors += 1;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::{image_from_u16, Wire};
    use sunlit_core::{DepthMm, Image};

    /// The serde layout ros2-client sends is byte for byte the hand-written CDR codec's (which rosbags reads).
    #[test]
    fn serde_image_is_the_cdr_codec_layout() {
        let d = Image::<DepthMm>::from_fn(5, 3, |x, y| (x * 10 + y) as u16);
        let m = image_from_u16(
            &d,
            RosHeader {
                stamp: RosTime::from_ns(1_234_000_000_567),
                frame_id: "kinect2_ir_optical_frame".into(),
                seq: 0,
            },
        );
        let ours = m.encode(Wire::Cdr);
        let s = msg::Image::from_image_msg(m.clone());
        let mut theirs = vec![0u8, 1, 0, 0];
        theirs.extend(cdr_encoding::to_vec::<_, byteorder::LittleEndian>(&s).unwrap());
        assert_eq!(theirs, ours);
        assert_eq!(s.as_image_msg(), m);
    }

    fn serde_cdr<M: Serialize>(m: &M) -> Vec<u8> {
        let mut b = vec![0u8, 1, 0, 0];
        b.extend(cdr_encoding::to_vec::<_, byteorder::LittleEndian>(m).unwrap());
        b
    }

    fn hdr(frame: &str) -> RosHeader {
        RosHeader {
            stamp: RosTime::from_ns(7_000_000_123),
            frame_id: frame.into(),
            seq: 0,
        }
    }

    /// CameraInfo, TFMessage and PointCloud2 as ros2-client sends them are the hand-written codec's bytes, and
    /// decode back with it.
    #[test]
    fn serde_calibration_and_cloud_are_the_cdr_codec_layout() {
        use crate::ros::{camera_info_msg, point_cloud2_msg};
        use sunlit_camera::{CameraModel, Distortion, Intrinsics};
        let cam = CameraModel::new(
            Intrinsics::new(512, 424, 365.1, 364.9, 255.5, 211.25).unwrap(),
            Distortion::from_coeffs(&[0.09, -0.27, 0.001, -0.002, 0.1], "d").unwrap(),
        );
        let info = camera_info_msg(&cam, hdr("kinect2_ir_optical_frame"));
        let s = msg::CameraInfo::from_msg(&info);
        assert_eq!(serde_cdr(&s), info.encode(Wire::Cdr));
        assert_eq!(s.to_msg(), info);
        let back: msg::CameraInfo =
            cdr_encoding::from_bytes::<_, byteorder::LittleEndian>(&info.encode(Wire::Cdr)[4..])
                .unwrap()
                .0;
        assert_eq!(back, s);

        let tf = TfMessage {
            transforms: vec![TransformStampedMsg {
                header: hdr("kinect2_rgb_optical_frame"),
                child_frame_id: "kinect2_ir_optical_frame".into(),
                translation: [-0.052, 0.001, 0.002],
                rotation: [0.001, -0.002, 0.0005, 0.99999],
            }],
        };
        let s = msg::TfMessage::from_msg(&tf);
        assert_eq!(serde_cdr(&s), tf.encode(Wire::Cdr));
        assert_eq!(s.to_msg(), tf);

        let cloud = sunlit_register::PointCloud {
            points: vec![[0.25, -0.5, 1.5], [1.0, 2.0, 3.0], [0.0, 0.0, 0.5]],
            colors: Some(vec![[10, 20, 30], [255, 255, 255], [0, 1, 2]]),
        };
        let m = point_cloud2_msg(&cloud, hdr("kinect2_ir_optical_frame"));
        let bytes = m.encode(Wire::Cdr);
        let s = msg::PointCloud2::from_msg(m.clone());
        assert_eq!(serde_cdr(&s), bytes);
        assert_eq!(PointCloud2Msg::decode(&bytes, Wire::Cdr).unwrap(), m);
    }

    /// A published sample is the CDR codec's bytes plus zeros up to a multiple of 4 (odd-sized clouds included).
    #[test]
    fn samples_are_padded_to_four_bytes() {
        let cloud = msg::PointCloud2 {
            header: msg::Header {
                stamp: msg::Time::default(),
                frame_id: "kinect2_ir_optical_frame".into(),
            },
            height: 1,
            width: 1,
            data: vec![7; 16],
            is_dense: true,
            ..Default::default()
        };
        let plain = cdr_encoding::to_vec::<_, byteorder::LittleEndian>(&cloud).unwrap();
        assert_ne!(plain.len() % 4, 0, "the test needs an odd-sized sample");
        let padded =
            cdr_encoding::to_vec::<_, byteorder::LittleEndian>(&Padded(cloud.clone())).unwrap();
        assert_eq!(padded.len() % 4, 0);
        assert_eq!(&padded[..plain.len()], &plain[..]);
        assert!(padded[plain.len()..].iter().all(|&b| b == 0));
        // and it still decodes as the message
        let back: msg::PointCloud2 =
            cdr_encoding::from_bytes::<_, byteorder::LittleEndian>(&padded)
                .unwrap()
                .0;
        assert_eq!(back, cloud);
    }

    /// `--interface` values: a name resolves to that interface's addresses, an address stands for itself, anything
    /// else is an error that lists the interfaces there are; no value means all.
    #[test]
    fn interfaces_resolve_by_name_or_address() {
        assert_eq!(NetworkInterfaces::from_args(&[]).addresses().unwrap(), None);
        let lo = NetworkInterfaces::from_args(&["lo".into()])
            .addresses()
            .unwrap()
            .unwrap();
        assert!(lo.contains(&"127.0.0.1".parse().unwrap()), "{lo:?}");
        let ip = NetworkInterfaces::from_args(&["10.1.2.3".into()])
            .addresses()
            .unwrap();
        assert_eq!(ip, Some(vec!["10.1.2.3".parse().unwrap()]));
        let e = NetworkInterfaces::from_args(&["nosuch9".into()])
            .addresses()
            .unwrap_err()
            .to_string();
        assert!(e.contains("--interface nosuch9") && e.contains("lo"), "{e}");
    }

    #[test]
    fn a_refused_match_names_topic_policy_and_both_sides() {
        let p = MatchProblem {
            topic: "/kinect2/sd/image_depth".into(),
            policy: "reliability".into(),
            remote: "best effort".into(),
            local: "reliable".into(),
            local_is_reader: true,
        };
        assert_eq!(
            p.to_string(),
            "incompatible reliability on /kinect2/sd/image_depth: a publisher offers best effort, this subscription \
             requests reliable — DDS will not deliver between them"
        );
        // the policy values as a ROS user names them
        let be: ros2_client::dds::rustdds::QosPolicies = (&camera_qos(false)).into();
        let rel: ros2_client::dds::rustdds::QosPolicies = (&camera_qos(true)).into();
        assert_eq!(policy_value(&be, "reliability"), "best effort");
        assert_eq!(policy_value(&rel, "reliability"), "reliable");
        let latched: ros2_client::dds::rustdds::QosPolicies = (&latched_qos()).into();
        assert_eq!(policy_value(&latched, "durability"), "transient local");
        // a best-effort writer does not satisfy a reliable reader; a reliable writer satisfies both
        let out: ros2_client::dds::rustdds::QosPolicies = (&camera_publisher_qos()).into();
        assert!(be.compliance_failure_wrt(&rel).is_some());
        assert!(out.compliance_failure_wrt(&rel).is_none());
        assert!(out.compliance_failure_wrt(&be).is_none());
    }

    /// A CompressedImage as the node receives it decodes through the bag readers' decoders (PNG 16-bit depth,
    /// image_transport's compressedDepth with its 12-byte header, JPEG colour); garbage is an error, not a panic.
    #[test]
    fn compressed_images_decode() {
        use crate::ros::{color_from_compressed, depth_from_compressed};
        let d = Image::<DepthMm>::from_fn(6, 4, |x, y| (x * 1000 + y * 7) as u16);
        let mut png = Vec::new();
        image::ImageBuffer::<image::Luma<u16>, _>::from_raw(6, 4, d.as_slice().to_vec())
            .unwrap()
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        let mk = |format: &str, data: Vec<u8>| msg::CompressedImage {
            header: msg::Header::default(),
            format: format.into(),
            data,
        };
        let m = mk("16UC1; png compressed", png.clone());
        assert_eq!(depth_from_compressed(&m.as_compressed_msg()).unwrap(), d);
        let mut cd = vec![0u8; 12];
        cd.extend(&png);
        let m = mk("16UC1; compressedDepth png", cd);
        assert_eq!(depth_from_compressed(&m.as_compressed_msg()).unwrap(), d);
        let mut jpg = Vec::new();
        image::RgbImage::from_pixel(8, 8, image::Rgb([200, 100, 50]))
            .write_to(
                &mut std::io::Cursor::new(&mut jpg),
                image::ImageFormat::Jpeg,
            )
            .unwrap();
        let c = color_from_compressed(&mk("rgb8; jpeg compressed bgr8", jpg).as_compressed_msg())
            .unwrap();
        assert_eq!(c.size(), (8, 8));
        assert!(depth_from_compressed(&mk("png", vec![1, 2, 3]).as_compressed_msg()).is_err());
    }
}
