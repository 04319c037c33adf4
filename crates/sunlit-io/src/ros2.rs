//! ROS 2 over DDS without a ROS install (feature `ros2`): a node on `ros2-client` (pure Rust, RustDDS), the
//! messages Sunlit exchanges as serde types in their ROS 2 (Jazzy) layouts, and conversion from camera messages to
//! typed images.
//!
//! Why DDS (ros2-client / RustDDS) and not Zenoh: a stock ROS 2 install talks DDS (RTPS) out of the box
//! (rmw_fastrtps / rmw_cyclonedds, the default RMWs of Humble and Jazzy), so Sunlit's topics show up in
//! `ros2 topic list` and rviz with no bridge; Zenoh needs `rmw_zenoh` and a router on the ROS side. ros2-client
//! also publishes the ROS graph information (`ros_discovery_info`), so the node is listed by `ros2 node list`.
//!
//! QoS (see [`camera_qos`], [`output_qos`]): cameras in reliable, keep-last 5 (a reliable subscriber matches reliable
//! publishers only: image publishers on `sensor_data` best-effort QoS need `--best-effort`); outputs reliable,
//! keep-last 10, volatile.

use crate::ros::{Header as RosHeader, ImageMsg, Time as RosTime};
use crate::{IoError, Result};
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, QosProfile,
};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

pub use ros2_client::{Publisher, Subscription};

fn mw(what: impl Into<String>, e: impl std::fmt::Display) -> IoError {
    IoError::Middleware {
        what: what.into(),
        reason: e.to_string(),
    }
}

/// The serde forms of the ROS 2 messages (field order = wire order).
pub mod msg {
    use serde::{Deserialize, Serialize};

    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct Time {
        pub sec: i32,
        pub nanosec: u32,
    }
    impl Time {
        pub fn from_ns(ns: u64) -> Self {
            Self {
                sec: (ns / 1_000_000_000) as i32,
                nanosec: (ns % 1_000_000_000) as u32,
            }
        }
        pub fn to_ns(&self) -> u64 {
            (self.sec.max(0) as u64) * 1_000_000_000 + self.nanosec as u64
        }
    }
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
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct Point {
        pub x: f64,
        pub y: f64,
        pub z: f64,
    }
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
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct PoseWithCovariance {
        pub pose: Pose,
        pub covariance: Covariance,
    }
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct ObjectHypothesis {
        pub class_id: String,
        pub score: f64,
    }
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct ObjectHypothesisWithPose {
        pub hypothesis: ObjectHypothesis,
        pub pose: PoseWithCovariance,
    }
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
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct ColorRgba {
        pub r: f32,
        pub g: f32,
        pub b: f32,
        pub a: f32,
    }
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct Duration {
        pub sec: i32,
        pub nanosec: u32,
    }
    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    pub struct CompressedImage {
        pub header: Header,
        pub format: String,
        #[serde(with = "serde_bytes")]
        pub data: Vec<u8>,
    }
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct UvCoordinate {
        pub uv: [f32; 2],
    }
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
        pub const CYLINDER: i32 = 3;
        pub const TEXT_VIEW_FACING: i32 = 9;
        pub const ADD: i32 = 0;
        pub const DELETEALL: i32 = 3;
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

/// QoS of camera topics: reliable, keep last 5 (or best effort, for `sensor_data` publishers).
pub fn camera_qos(best_effort: bool) -> QosProfile {
    let q = QosProfile::subscription_default()
        .durability(ros2_client::qos::Durability::Volatile)
        .history(ros2_client::qos::History::KeepLast { depth: 5 });
    if best_effort {
        q.reliability_best_effort()
    } else {
        q.reliability_reliable(ros2_client::qos::WhenFull::DEFAULT)
    }
}

/// QoS of Sunlit's outputs: reliable, keep last 10, volatile.
pub fn output_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(ros2_client::qos::WhenFull::DEFAULT)
        .durability(ros2_client::qos::Durability::Volatile)
        .history(ros2_client::qos::History::KeepLast { depth: 10 })
}

/// A ROS 2 node.
pub struct Ros2Node {
    node: Node,
}

fn split(topic: &str) -> (String, String) {
    match topic.rsplit_once('/') {
        Some(("", b)) => ("/".into(), b.into()),
        Some((ns, b)) => (ns.into(), b.into()),
        None => ("/".into(), topic.into()),
    }
}

impl Ros2Node {
    /// Joins DDS domain `domain_id` as node `name` in `namespace`.
    pub fn new(namespace: &str, name: &str, domain_id: u16) -> Result<Self> {
        let ctx = Context::with_options(ContextOptions::new().domain_id(domain_id))
            .map_err(|e| mw("DDS participant", e))?;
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
        Ok(Self { node })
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
        self.node
            .create_publisher(&t, Some(qos))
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
    let mut out = Vec::new();
    // a bounded number of failed takes per call, so a stream of bad samples cannot stall the caller
    for _ in 0..1000 {
        match sub.take() {
            Ok(Some((m, _))) => out.push(m),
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
}
