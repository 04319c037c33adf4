//! Camera topics as a [`FrameStream`]: a live ROS 2 camera read like a recording.
//!
//! Depth frames are the reference stream; IR and colour messages are paired to them by the recordings' rule
//! ([`nearest_within`]: the nearest within the tolerance). A depth frame is delivered once its pairing is decided —
//! every other wanted stream has a message stamped at or after it, or the tolerance has passed in wall time since
//! the depth frame arrived — and only the newest decided frame is delivered: older ones are dropped and counted
//! (the consumer keeps up with the camera rather than fall behind). The stream blocks on its subscriptions (mio)
//! with a timeout; it never busy-polls.
//!
//! Without a calibration given, the rig calibration is assembled from the image topics' `camera_info` and
//! `/tf_static` ([`crate::ros::rig_calibration`], as for a bag) and becomes [`FrameStream::calibration`] once every
//! part has arrived; a `CameraInfo` that disagrees with the images is rejected (counted, warned once per reason).

use super::wait::Waiter;
use super::{camera_qos, latched_qos, msg, take_all, take_all_received, Ros2Node, Subscription};
use crate::calib::SizeHint;
use crate::recording::nearest_within;
use crate::stream::FrameStream;
use crate::{ros, IoError, Result};
use ros2_client::QosProfile;
use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use sunlit_camera::RgbdCalibration;
use sunlit_core::{DepthMm, Frame, Image, Ir16, Rgb8};

/// image_transport's convention: the transport is the last name of the topic.
pub fn is_compressed_topic(t: &str) -> bool {
    t.ends_with("/compressed") || t.ends_with("/compressedDepth")
}

/// `t` with `/compressed` appended when `on` (and it is not a compressed topic already).
pub fn with_compressed(t: &str, on: bool) -> String {
    if on && !is_compressed_topic(t) {
        format!("{}/compressed", t.trim_end_matches('/'))
    } else {
        t.to_string()
    }
}

/// The `camera_info` topic beside an image topic (raw or compressed).
pub fn info_topic(image_topic: &str) -> String {
    let t = image_topic
        .strip_suffix("/compressedDepth")
        .unwrap_or(image_topic);
    crate::bag::info_topic(t)
}

/// A camera image as it arrived: raw or compressed (decoded by the same converters the bag readers use).
pub enum CamMsg {
    /// `sensor_msgs/Image`.
    Raw(msg::Image),
    /// `sensor_msgs/CompressedImage`.
    Compressed(msg::CompressedImage),
}

impl CamMsg {
    fn header(&self) -> &msg::Header {
        match self {
            CamMsg::Raw(m) => &m.header,
            CamMsg::Compressed(m) => &m.header,
        }
    }
    fn stamp(&self) -> u64 {
        self.header().stamp.to_ns()
    }
    fn depth(&self) -> Result<Image<DepthMm>> {
        match self {
            CamMsg::Raw(m) => ros::depth_from_image(&m.as_image_msg()),
            CamMsg::Compressed(m) => ros::depth_from_compressed(&m.as_compressed_msg()),
        }
    }
    fn ir(&self) -> Result<Image<Ir16>> {
        match self {
            CamMsg::Raw(m) => ros::ir_from_image(&m.as_image_msg()),
            CamMsg::Compressed(m) => ros::ir_from_compressed(&m.as_compressed_msg()),
        }
    }
    fn color(&self) -> Result<Image<Rgb8>> {
        match self {
            CamMsg::Raw(m) => ros::color_from_image(&m.as_image_msg()),
            CamMsg::Compressed(m) => ros::color_from_compressed(&m.as_compressed_msg()),
        }
    }
}

enum ImageSub {
    Raw(Subscription<msg::Image>),
    Compressed(Subscription<msg::CompressedImage>),
}

impl ImageSub {
    fn new(node: &mut Ros2Node, topic: &str, q: &QosProfile) -> Result<Self> {
        Ok(if is_compressed_topic(topic) {
            ImageSub::Compressed(node.subscription(
                topic,
                "sensor_msgs",
                "CompressedImage",
                q.clone(),
            )?)
        } else {
            ImageSub::Raw(node.subscription(topic, "sensor_msgs", "Image", q.clone())?)
        })
    }
    fn take(&self, errors: &mut usize) -> Vec<CamMsg> {
        match self {
            ImageSub::Raw(s) => take_all(s, errors).into_iter().map(CamMsg::Raw).collect(),
            ImageSub::Compressed(s) => take_all(s, errors)
                .into_iter()
                .map(CamMsg::Compressed)
                .collect(),
        }
    }
    /// With the time DDS received each image (ns since the epoch).
    fn take_received(&self, errors: &mut usize) -> Vec<(CamMsg, Option<u64>)> {
        match self {
            ImageSub::Raw(s) => take_all_received(s, errors)
                .into_iter()
                .map(|(m, t)| (CamMsg::Raw(m), t))
                .collect(),
            ImageSub::Compressed(s) => take_all_received(s, errors)
                .into_iter()
                .map(|(m, t)| (CamMsg::Compressed(m), t))
                .collect(),
        }
    }
    fn wake(&mut self, waiter: &mut Waiter) -> Result<()> {
        match self {
            ImageSub::Raw(s) => waiter.add(s),
            ImageSub::Compressed(s) => waiter.add(s),
        }
    }
}

/// The camera topics to read.
#[derive(Debug, Clone)]
pub struct CameraTopics {
    /// Depth images (the reference stream).
    pub depth: String,
    /// IR images, when IR is wanted.
    pub ir: Option<String>,
    /// Colour images, when colour is wanted.
    pub color: Option<String>,
}

/// How a [`CameraStream`] subscribes.
#[derive(Debug, Clone)]
pub struct CameraStreamOptions {
    /// The topics.
    pub topics: CameraTopics,
    /// Reliable subscriptions. `false` (the default of `sunlit node run`): best effort, which matches
    /// `sensor_data` (best-effort) and reliable cameras alike; a reliable one never matches a best-effort camera.
    pub reliable: bool,
    /// Pairing tolerance of IR and colour to the depth frames (ns).
    pub tolerance_ns: u64,
    /// The rig calibration; `None`: assembled from `camera_info` and `/tf_static`.
    pub calibration: Option<RgbdCalibration>,
    /// The colour image topic whose `camera_info` gives the colour camera's calibration (when it is assembled
    /// from topics): the colour topic, or one beside it when colour images are not wanted but the colour camera is
    /// (an IR-only node publishing depth registered onto it). `None`: a depth-only calibration.
    pub color_info_topic: Option<String>,
}

/// What a [`CameraStream`] has counted so far (shared with whoever reports it, e.g. a `--stats` file).
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct CameraCounters {
    /// Images received, per stream (`depth`, `ir`, `color`).
    pub images_received: BTreeMap<String, usize>,
    /// Samples that could not be taken from a subscription.
    pub take_errors: usize,
    /// Decided depth frames not delivered because a newer one was decided too (the consumer was behind).
    pub frames_dropped_behind: usize,
    /// `CameraInfo` messages rejected (size disagreeing with the images, unusable model); each is waited past.
    pub camera_info_rejected: usize,
    /// Where the calibration comes from: the topics it is built from (empty when it was given).
    pub calibration_topics: String,
    /// Depth image stamp → received by DDS (ms) of the latest depth images (at most [`RECEIVE_SAMPLES`]):
    /// the transport's latency, before any queueing here.
    #[serde(skip)]
    pub receive_ms: VecDeque<f64>,
}

/// How many depth images [`CameraCounters::receive_ms`] remembers (memory stays flat on a long run).
pub const RECEIVE_SAMPLES: usize = 4096;

/// The optical frame ids of the last delivered frame (for outputs stamped in them).
#[derive(Debug, Clone, Default)]
pub struct OpticalFrames {
    /// The depth/IR image's frame id.
    pub depth: String,
    /// The colour camera's frame id (of the paired image, the last colour image, its `camera_info`, or
    /// iai_kinect2's default).
    pub color: String,
}

/// A depth message waiting for its partners.
struct Pending {
    msg: CamMsg,
    arrived: Instant,
}

/// The rig calibration as it arrives on `camera_info` and `/tf_static`.
struct CalibInbox {
    depth_topic: String,
    depth_info: Subscription<msg::CameraInfo>,
    /// The colour camera's `camera_info`.
    color: Option<(String, Subscription<msg::CameraInfo>)>,
    tf: Subscription<msg::TfMessage>,
    last_depth: Option<ros::CameraInfoMsg>,
    last_color: Option<ros::CameraInfoMsg>,
    transforms: Vec<ros::TransformStampedMsg>,
    warned: BTreeSet<String>,
}

impl CalibInbox {
    fn new(
        node: &mut Ros2Node,
        depth_topic: &str,
        color_topic: Option<&str>,
        reliable: bool,
    ) -> Result<Self> {
        // volatile camera_info (matches per-frame publishers, latched ones too); /tf_static transient-local as
        // tf2's static listener asks, since it is published once
        let q = camera_qos(reliable);
        let depth_topic = info_topic(depth_topic);
        let depth_info = node.subscription(&depth_topic, "sensor_msgs", "CameraInfo", q.clone())?;
        let color = match color_topic {
            Some(ct) => {
                let t = info_topic(ct);
                let s = node.subscription(&t, "sensor_msgs", "CameraInfo", q)?;
                Some((t, s))
            }
            None => None,
        };
        let tf = node.subscription("/tf_static", "tf2_msgs", "TFMessage", latched_qos())?;
        Ok(Self {
            depth_topic,
            depth_info,
            color,
            tf,
            last_depth: None,
            last_color: None,
            transforms: Vec::new(),
            warned: BTreeSet::new(),
        })
    }

    fn poll(&mut self, errors: &mut usize) {
        if let Some(m) = take_all(&self.depth_info, errors).pop() {
            self.last_depth = Some(m.to_msg());
        }
        if let Some((_, s)) = &self.color {
            if let Some(m) = take_all(s, errors).pop() {
                self.last_color = Some(m.to_msg());
            }
        }
        for m in take_all(&self.tf, errors) {
            self.transforms.extend(m.to_msg().transforms);
        }
    }

    fn describe(&self) -> String {
        let mut v = vec![self.depth_topic.clone()];
        if let Some((t, _)) = &self.color {
            v.push(t.clone());
            v.push("/tf_static".into());
        }
        v.join(" + ")
    }

    /// The calibration for a frame with these images, once every part has arrived. A `CameraInfo` that does not
    /// fit the images is dropped (counted, warned once per reason) and a newer one awaited.
    fn try_build(
        &mut self,
        frame: &Frame,
        depth_frame: &str,
        color_frame: Option<&str>,
        rejected: &mut usize,
    ) -> Option<RgbdCalibration> {
        let depth_info = self.last_depth.as_ref()?;
        let color_info = match &self.color {
            Some(_) => Some(self.last_color.as_ref()?),
            None => None,
        };
        let color_frame = color_frame
            .map(str::to_string)
            .or_else(|| color_info.map(|c| c.header.frame_id.clone()))
            .unwrap_or_default();
        // the transform not there yet: wait (rig_calibration would call it an error)
        if color_info.is_some()
            && color_frame != depth_frame
            && matches!(
                ros::find_transform(&self.transforms, &color_frame, depth_frame),
                Ok(None)
            )
        {
            return None;
        }
        let color_topic = self
            .color
            .as_ref()
            .map(|(t, _)| t.clone())
            .unwrap_or_default();
        let hint = SizeHint {
            depth: frame.depth_mm.as_ref().map(|d| d.size()),
            color: frame.color.as_ref().map(|c| c.size()),
        };
        let transforms = &self.transforms;
        let r = ros::rig_calibration(
            ros::RigCamera {
                info: depth_info,
                frame_id: depth_frame,
                origin: &self.depth_topic,
            },
            color_info.map(|info| ros::RigCamera {
                info,
                frame_id: &color_frame,
                origin: &color_topic,
            }),
            hint,
            |cf, df| {
                ros::find_transform(transforms, cf, df)?.ok_or_else(|| IoError::Invalid {
                    path: "/tf_static".into(),
                    reason: format!("no transform between `{cf}` and `{df}`"),
                })
            },
        );
        match r {
            Ok(c) => Some(c),
            Err(e) => {
                *rejected += 1;
                let e = e.to_string();
                if self.warned.insert(e.clone()) {
                    eprintln!("warning: camera_info rejected, waiting for another: {e}");
                }
                // both infos may be at fault; a fresh pair is awaited
                self.last_depth = None;
                self.last_color = None;
                None
            }
        }
    }
}

/// Messages kept per partner stream (a second of a 15–30 Hz camera).
const KEEP: usize = 32;
/// How long the stream sleeps on its subscriptions when nothing is pending.
const IDLE_WAIT: Duration = Duration::from_millis(200);

/// Live camera topics as a [`FrameStream`] (see the module documentation).
pub struct CameraStream {
    name: String,
    depth_topic: String,
    ir_topic: Option<String>,
    color_topic: Option<String>,
    depth_sub: ImageSub,
    ir_sub: Option<ImageSub>,
    color_sub: Option<ImageSub>,
    waiter: Waiter,
    depth: VecDeque<Pending>,
    ir: VecDeque<CamMsg>,
    color: VecDeque<CamMsg>,
    inbox: Option<CalibInbox>,
    calibration: Option<RgbdCalibration>,
    tolerance: Duration,
    tolerance_ns: u64,
    index: usize,
    counters: Arc<Mutex<CameraCounters>>,
    frames: Arc<Mutex<OpticalFrames>>,
}

impl CameraStream {
    /// Subscribes to the camera topics (and, without a calibration, to `camera_info` and `/tf_static`).
    pub fn new(node: &mut Ros2Node, o: &CameraStreamOptions) -> Result<Self> {
        let q = camera_qos(o.reliable);
        let mut waiter = Waiter::new()?;
        let mut depth_sub = ImageSub::new(node, &o.topics.depth, &q)?;
        let mut ir_sub = match &o.topics.ir {
            Some(t) => Some(ImageSub::new(node, t, &q)?),
            None => None,
        };
        let mut color_sub = match &o.topics.color {
            Some(t) => Some(ImageSub::new(node, t, &q)?),
            None => None,
        };
        for s in [Some(&mut depth_sub), ir_sub.as_mut(), color_sub.as_mut()]
            .into_iter()
            .flatten()
        {
            s.wake(&mut waiter)?;
        }
        let inbox = match o.calibration {
            Some(_) => None,
            None => Some(CalibInbox::new(
                node,
                &o.topics.depth,
                o.color_info_topic.as_deref(),
                o.reliable,
            )?),
        };
        let counters = CameraCounters {
            calibration_topics: inbox.as_ref().map(|i| i.describe()).unwrap_or_default(),
            ..Default::default()
        };
        Ok(Self {
            name: o.topics.depth.clone(),
            depth_topic: o.topics.depth.clone(),
            ir_topic: o.topics.ir.clone(),
            color_topic: o.topics.color.clone(),
            depth_sub,
            ir_sub,
            color_sub,
            waiter,
            depth: VecDeque::new(),
            ir: VecDeque::new(),
            color: VecDeque::new(),
            inbox,
            calibration: o.calibration,
            tolerance: Duration::from_nanos(o.tolerance_ns),
            tolerance_ns: o.tolerance_ns,
            index: 0,
            counters: Arc::new(Mutex::new(counters)),
            frames: Arc::new(Mutex::new(OpticalFrames::default())),
        })
    }

    /// The counters, shared: they keep changing while the stream runs.
    pub fn counters_handle(&self) -> Arc<Mutex<CameraCounters>> {
        self.counters.clone()
    }

    /// The optical frame ids of the last delivered frame, shared.
    pub fn frames_handle(&self) -> Arc<Mutex<OpticalFrames>> {
        self.frames.clone()
    }

    fn count(&self, f: impl FnOnce(&mut CameraCounters)) {
        if let Ok(mut c) = self.counters.lock() {
            f(&mut c);
        }
    }

    /// Takes what the subscriptions hold into the buffers.
    fn drain(&mut self) {
        let mut errors = 0;
        let now = Instant::now();
        let depth = self.depth_sub.take_received(&mut errors);
        let received: Vec<f64> = depth
            .iter()
            .filter_map(|(m, r)| r.map(|r| r.saturating_sub(m.stamp()) as f64 / 1e6))
            .collect();
        let depth: Vec<CamMsg> = depth.into_iter().map(|(m, _)| m).collect();
        let ir = self
            .ir_sub
            .as_ref()
            .map(|s| s.take(&mut errors))
            .unwrap_or_default();
        let color = self
            .color_sub
            .as_ref()
            .map(|s| s.take(&mut errors))
            .unwrap_or_default();
        if let Some(i) = self.inbox.as_mut() {
            i.poll(&mut errors);
        }
        let (nd, ni, nc) = (depth.len(), ir.len(), color.len());
        self.count(|c| {
            c.take_errors += errors;
            c.receive_ms.extend(received);
            while c.receive_ms.len() > RECEIVE_SAMPLES {
                c.receive_ms.pop_front();
            }
            for (k, n) in [("depth", nd), ("ir", ni), ("color", nc)] {
                if n > 0 {
                    *c.images_received.entry(k.into()).or_default() += n;
                }
            }
        });
        self.depth
            .extend(depth.into_iter().map(|msg| Pending { msg, arrived: now }));
        self.ir.extend(ir);
        self.color.extend(color);
        for q in [&mut self.ir, &mut self.color] {
            // arrival order is stamp order on one topic, but a restarted camera may go back in time
            q.make_contiguous().sort_by_key(CamMsg::stamp);
            while q.len() > KEEP {
                q.pop_front();
            }
        }
        self.depth.make_contiguous().sort_by_key(|p| p.msg.stamp());
        while self.depth.len() > KEEP {
            self.depth.pop_front();
            self.count(|c| c.frames_dropped_behind += 1);
        }
    }

    /// Whether the pairing of the depth frame `p` is decided: each partner stream has a message at or after its
    /// stamp, or the tolerance has passed since it arrived.
    fn decided(&self, p: &Pending) -> bool {
        let t = p.msg.stamp();
        let waited = p.arrived.elapsed() >= self.tolerance;
        let done = |q: &VecDeque<CamMsg>, wanted: bool| {
            !wanted || waited || q.back().is_some_and(|m| m.stamp() >= t)
        };
        done(&self.ir, self.ir_sub.is_some()) && done(&self.color, self.color_sub.is_some())
    }

    /// The newest decided depth frame; older depth frames are dropped (counted).
    fn take_ready(&mut self) -> Option<CamMsg> {
        let k = self.depth.iter().rposition(|p| self.decided(p))?;
        if k > 0 {
            self.count(|c| c.frames_dropped_behind += k);
        }
        self.depth.drain(..=k).next_back().map(|p| p.msg)
    }

    /// Decodes the depth frame `d` with its nearest partners, then forgets partners too old for any later frame
    /// (a partner may serve several depth frames, as in a recording: colour often runs at half the rate).
    fn frame_of(&mut self, d: &CamMsg) -> Result<(Frame, Option<String>)> {
        let t = d.stamp();
        let tol = self.tolerance_ns;
        let ir = nearest_within(self.ir.make_contiguous(), CamMsg::stamp, t, tol);
        let color = nearest_within(self.color.make_contiguous(), CamMsg::stamp, t, tol);
        let (ir_topic, color_topic) = (
            self.ir_topic.clone().unwrap_or_default(),
            self.color_topic.clone().unwrap_or_default(),
        );
        let frame = (|| -> Result<Frame> {
            Ok(Frame {
                index: self.index,
                timestamp_ns: t,
                depth_mm: Some(d.depth().map_err(|e| e.at(&self.depth_topic))?),
                ir: ir
                    .map(|j| self.ir[j].ir().map_err(|e| e.at(&ir_topic)))
                    .transpose()?,
                color: color
                    .map(|j| self.color[j].color().map_err(|e| e.at(&color_topic)))
                    .transpose()?,
            })
        })();
        let color_frame = color.map(|j| self.color[j].header().frame_id.clone());
        for q in [&mut self.ir, &mut self.color] {
            while q.front().is_some_and(|m| m.stamp().saturating_add(tol) < t) {
                q.pop_front();
            }
        }
        Ok((frame?, color_frame))
    }
}

impl FrameStream for CameraStream {
    fn name(&self) -> &str {
        &self.name
    }
    fn calibration(&self) -> Option<&RgbdCalibration> {
        self.calibration.as_ref()
    }
    fn sizes(&self) -> SizeHint {
        SizeHint::default()
    }
    fn remaining(&self) -> Option<usize> {
        None
    }
    fn prefers_latest(&self) -> bool {
        true
    }
    fn counters(&self) -> BTreeMap<String, u64> {
        let Ok(c) = self.counters.lock() else {
            return BTreeMap::new();
        };
        let mut m: BTreeMap<String, u64> = c
            .images_received
            .iter()
            .map(|(k, v)| (format!("{k}_received"), *v as u64))
            .collect();
        m.insert("take_errors".into(), c.take_errors as u64);
        m.insert(
            "frames_dropped_behind".into(),
            c.frames_dropped_behind as u64,
        );
        m.insert("camera_info_rejected".into(), c.camera_info_rejected as u64);
        m
    }

    /// Blocks until a frame is decided (a live camera has no end).
    fn next_frame(&mut self) -> Result<Option<Frame>> {
        loop {
            self.drain();
            if let Some(d) = self.take_ready() {
                let depth_frame = d.header().frame_id.clone();
                let decoded = self.frame_of(&d);
                self.index += 1;
                let paired_color = decoded.as_ref().ok().and_then(|(_, c)| c.clone());
                let color_frame = paired_color
                    .clone()
                    .or_else(|| self.color.back().map(|c| c.header().frame_id.clone()))
                    .or_else(|| {
                        self.inbox
                            .as_ref()
                            .and_then(|i| i.last_color.as_ref())
                            .map(|c| c.header.frame_id.clone())
                    })
                    .unwrap_or_else(|| crate::bag::COLOR_FRAME.into());
                if let Ok(mut f) = self.frames.lock() {
                    f.depth = depth_frame.clone();
                    f.color = color_frame;
                }
                let (frame, _) = decoded?;
                if self.calibration.is_none() {
                    let mut rejected = 0;
                    if let Some(i) = self.inbox.as_mut() {
                        self.calibration = i.try_build(
                            &frame,
                            &depth_frame,
                            paired_color.as_deref(),
                            &mut rejected,
                        );
                    }
                    if rejected > 0 {
                        self.count(|c| c.camera_info_rejected += rejected);
                    }
                }
                return Ok(Some(frame));
            }
            let wait = match self.depth.front() {
                // a frame is waiting for its partners: come back when its tolerance has passed
                Some(p) => self
                    .tolerance
                    .saturating_sub(p.arrived.elapsed())
                    .max(Duration::from_millis(1)),
                None => IDLE_WAIT,
            };
            self.waiter.wait(wait)?;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compressed_topics_and_their_camera_info() {
        assert!(is_compressed_topic("/kinect2/hd/image_color/compressed"));
        assert!(is_compressed_topic(
            "/camera/depth/image_raw/compressedDepth"
        ));
        assert!(!is_compressed_topic("/kinect2/sd/image_depth"));
        assert_eq!(
            with_compressed("/kinect2/sd/image_ir", true),
            "/kinect2/sd/image_ir/compressed"
        );
        assert_eq!(
            with_compressed("/a/image/compressed", true),
            "/a/image/compressed"
        );
        assert_eq!(with_compressed("/a/image", false), "/a/image");
        assert_eq!(
            info_topic("/kinect2/hd/image_color/compressed"),
            "/kinect2/hd/camera_info"
        );
        assert_eq!(
            info_topic("/camera/depth/image_raw/compressedDepth"),
            "/camera/depth/camera_info"
        );
    }
}
