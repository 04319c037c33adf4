//! A bag as a recording: which topics are the depth, IR and colour streams, the rig calibration from
//! `CameraInfo` + TF, and writing a recording into a bag.
//!
//! Default topics (the first present wins; each also as `<topic>/compressed`):
//!
//! | stream | topics tried |
//! |---|---|
//! | depth | `/kinect2/sd/image_depth_rect`, `/kinect2/sd/image_depth`, `/camera/depth/image_rect_raw`, `/camera/depth/image_raw`, `/depth/image_raw` |
//! | IR | `/kinect2/sd/image_ir_rect`, `/kinect2/sd/image_ir`, `/camera/ir/image_raw`, `/ir/image_raw` |
//! | colour | `/kinect2/hd/image_color_rect`, `/kinect2/hd/image_color`, `/kinect2/qhd/image_color`, `/camera/color/image_raw`, `/rgb/image_raw` |
//!
//! Each image topic's `CameraInfo` is the ROS convention: `camera_info` beside it (`/kinect2/sd/image_depth_rect`
//! → `/kinect2/sd/camera_info`). The depth-to-colour pose comes from `/tf_static` or `/tf` (one transform between
//! the image messages' frame ids, either direction). Stamps: `header.stamp`, or the log time when it is zero.

use super::{Bag, BagFormat, BagWriter, McapCompression};
use crate::calib::SizeHint;
use crate::recording::{Recording, Stream, StreamImage};
use crate::ros::*;
use crate::{IoError, Result};
use std::path::Path;
use sunlit_camera::{RgbdCalibration, RigidTransform};

/// Topic choice; `None` = the defaults above.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct BagTopics {
    /// The depth image topic.
    pub depth: Option<String>,
    /// The IR image topic.
    pub ir: Option<String>,
    /// The colour image topic.
    pub color: Option<String>,
}

const DEPTH: &[&str] = &[
    "/kinect2/sd/image_depth_rect",
    "/kinect2/sd/image_depth",
    "/camera/depth/image_rect_raw",
    "/camera/depth/image_raw",
    "/depth/image_raw",
];
const IR: &[&str] = &[
    "/kinect2/sd/image_ir_rect",
    "/kinect2/sd/image_ir",
    "/camera/ir/image_raw",
    "/ir/image_raw",
];
const COLOR: &[&str] = &[
    "/kinect2/hd/image_color_rect",
    "/kinect2/hd/image_color",
    "/kinect2/qhd/image_color",
    "/camera/color/image_raw",
    "/rgb/image_raw",
];

/// The depth topic Sunlit writes (iai_kinect2's names and frame ids, as the constants below).
pub const WRITE_DEPTH: &str = "/kinect2/sd/image_depth";
/// The IR topic Sunlit writes.
pub const WRITE_IR: &str = "/kinect2/sd/image_ir";
/// The colour topic Sunlit writes.
pub const WRITE_COLOR: &str = "/kinect2/hd/image_color";
/// Frame id of the depth and IR images Sunlit writes.
pub const DEPTH_FRAME: &str = "kinect2_ir_optical_frame";
/// Frame id of the colour images Sunlit writes.
pub const COLOR_FRAME: &str = "kinect2_rgb_optical_frame";

/// The `camera_info` topic beside an image topic.
pub fn info_topic(image_topic: &str) -> String {
    let t = image_topic
        .strip_suffix("/compressed")
        .unwrap_or(image_topic);
    match t.rsplit_once('/') {
        Some((ns, _)) => format!("{ns}/camera_info"),
        None => "camera_info".into(),
    }
}

/// One stream of a bag.
#[derive(Debug, Clone)]
pub struct BagStream {
    /// The image topic chosen.
    pub topic: String,
    /// Message indexes in the bag, in file order.
    pub messages: Vec<usize>,
}

/// The streams chosen in a bag.
#[derive(Debug)]
pub struct BagSource {
    /// The opened bag.
    pub bag: Bag,
    /// The depth stream, when the bag has one.
    pub depth: Option<BagStream>,
    /// The IR stream, when the bag has one.
    pub ir: Option<BagStream>,
    /// The colour stream, when the bag has one.
    pub color: Option<BagStream>,
}

fn topic_list(bag: &Bag) -> String {
    bag.topics()
        .iter()
        .map(|t| format!("{} ({}, {})", t.topic, t.msg_type, t.count))
        .collect::<Vec<_>>()
        .join(", ")
}

impl BagSource {
    /// Opens the bag at `path` and chooses its streams ([`BagSource::from_bag`]).
    pub fn open(path: &Path, topics: &BagTopics) -> Result<Self> {
        Self::from_bag(Bag::open(path)?, topics)
    }

    /// Chooses the streams of an opened bag.
    pub fn from_bag(bag: Bag, topics: &BagTopics) -> Result<Self> {
        let path = bag.path.clone();
        let path = path.as_path();
        let pick = |explicit: &Option<String>,
                    defaults: &[&str],
                    what: &str|
         -> Result<Option<BagStream>> {
            let candidates: Vec<String> = match explicit {
                Some(t) => vec![t.clone()],
                None => defaults
                    .iter()
                    .flat_map(|t| [t.to_string(), format!("{t}/compressed")])
                    .collect(),
            };
            for t in &candidates {
                let messages = bag.messages_on(t);
                if messages.is_empty() {
                    continue;
                }
                let c = bag.connection_of(messages[0]);
                if !matches!(c.kind, Some(MsgKind::Image | MsgKind::CompressedImage)) {
                    return Err(IoError::Invalid {
                        path: path.to_path_buf(),
                        reason: format!(
                            "{what} topic {t} holds {}, expected sensor_msgs/Image or sensor_msgs/CompressedImage",
                            c.msg_type
                        ),
                    });
                }
                if c.wire.is_none() {
                    return Err(IoError::Invalid {
                        path: path.to_path_buf(),
                        reason: format!(
                            "{what} topic {t}: message encoding is neither CDR nor ROS 1"
                        ),
                    });
                }
                return Ok(Some(BagStream {
                    topic: t.clone(),
                    messages,
                }));
            }
            match explicit {
                Some(t) => Err(IoError::Invalid {
                    path: path.to_path_buf(),
                    reason: format!("no {what} topic {t}; the bag has: {}", topic_list(&bag)),
                }),
                None => Ok(None),
            }
        };
        let depth = pick(&topics.depth, DEPTH, "depth")?;
        let ir = pick(&topics.ir, IR, "IR")?;
        let color = pick(&topics.color, COLOR, "colour")?;
        if depth.is_none() && ir.is_none() && color.is_none() {
            return Err(IoError::Invalid {
                path: path.to_path_buf(),
                reason: format!(
                    "no image topic found (give --depth-topic / --ir-topic / --color-topic); the bag has: {}{}",
                    topic_list(&bag),
                    if bag.warnings.is_empty() { String::new() } else { format!("; {}", bag.warnings.join("; ")) }
                ),
            });
        }
        Ok(Self {
            bag,
            depth,
            ir,
            color,
        })
    }

    /// The chosen stream of `s`.
    pub fn stream(&self, s: Stream) -> Option<&BagStream> {
        match s {
            Stream::Depth => self.depth.as_ref(),
            Stream::Ir => self.ir.as_ref(),
            Stream::Color => self.color.as_ref(),
        }
    }

    /// Decodes message `i` as an image of stream `s`.
    pub fn load(&self, s: Stream, i: usize) -> Result<StreamImage> {
        let c = self.bag.connection_of(i);
        let (Some(wire), Some(kind)) = (c.wire, c.kind) else {
            return Err(IoError::Invalid {
                path: self.bag.path.clone(),
                reason: format!("message {i} on {} is not an image", c.topic),
            });
        };
        let r = self.bag.with_message(i, |b| -> Result<StreamImage> {
            Ok(match (kind, s) {
                (MsgKind::Image, _) => {
                    let m = ImageMsg::decode(b, wire)?;
                    match s {
                        Stream::Depth => StreamImage::Depth(depth_from_image(&m)?),
                        Stream::Ir => StreamImage::Ir(ir_from_image(&m)?),
                        Stream::Color => StreamImage::Color(color_from_image(&m)?),
                    }
                }
                (MsgKind::CompressedImage, _) => {
                    let m = CompressedImageMsg::decode(b, wire)?;
                    match s {
                        Stream::Depth => StreamImage::Depth(depth_from_compressed(&m)?),
                        Stream::Ir => StreamImage::Ir(ir_from_compressed(&m)?),
                        Stream::Color => StreamImage::Color(color_from_compressed(&m)?),
                    }
                }
                _ => {
                    return Err(IoError::Invalid {
                        path: self.bag.path.clone(),
                        reason: format!("{} holds {}, not images", c.topic, c.msg_type),
                    })
                }
            })
        })?;
        r.map_err(|e| e.at(self.bag.describe(i)))
    }

    fn first_header(&self, s: &BagStream) -> Result<Header> {
        let i = s.messages[0];
        let wire = self.bag.connection_of(i).wire.unwrap_or(Wire::Cdr);
        self.bag
            .with_message(i, |b| leading_header(b, wire))?
            .map_err(|e| e.at(self.bag.describe(i)))
    }

    fn camera_info(&self, image_topic: &str) -> Result<Option<CameraInfoMsg>> {
        let t = info_topic(image_topic);
        let Some(&i) = self.bag.messages_on(&t).first() else {
            return Ok(None);
        };
        let c = self.bag.connection_of(i);
        if c.kind != Some(MsgKind::CameraInfo) {
            return Err(IoError::Invalid {
                path: self.bag.path.clone(),
                reason: format!("{t} holds {}, expected sensor_msgs/CameraInfo", c.msg_type),
            });
        }
        let wire = c.wire.unwrap_or(Wire::Cdr);
        Ok(Some(
            self.bag
                .with_message(i, |b| CameraInfoMsg::decode(b, wire))?
                .map_err(|e| e.at(self.bag.describe(i)))?,
        ))
    }

    /// Looks up `parent_from_child` on `/tf_static` and `/tf` (one hop, either direction).
    fn transform(&self, parent: &str, child: &str) -> Result<Option<RigidTransform>> {
        for (i, m) in self.bag.messages.iter().enumerate() {
            let c = &self.bag.connections[m.conn];
            if c.kind != Some(MsgKind::Tf) {
                continue;
            }
            let wire = c.wire.unwrap_or(Wire::Cdr);
            let tf = self
                .bag
                .with_message(i, |b| TfMessage::decode(b, wire))?
                .map_err(|e| e.at(self.bag.describe(i)))?;
            if let Some(x) = find_transform(&tf.transforms, parent, child)
                .map_err(|e| e.at(self.bag.describe(i)))?
            {
                return Ok(Some(x));
            }
        }
        Ok(None)
    }

    /// The rig calibration the bag's `CameraInfo` and TF messages give, checked against the image sizes in `hint`
    /// (built by [`rig_calibration`], as the live node builds it). Without a colour stream the colour camera is
    /// taken to be the depth camera (an IR + depth rig).
    pub fn calibration(&self, hint: SizeHint) -> Result<RgbdCalibration> {
        let invalid = |reason: String| IoError::Invalid {
            path: self.bag.path.clone(),
            reason,
        };
        let grid = self
            .depth
            .as_ref()
            .or(self.ir.as_ref())
            .ok_or_else(|| invalid("a calibration needs a depth or IR stream".into()))?;
        let info_of = |s: &BagStream| -> Result<CameraInfoMsg> {
            self.camera_info(&s.topic)?.ok_or_else(|| {
                invalid(format!(
                    "no CameraInfo on {} for {}; give a calibration file (--calib)",
                    info_topic(&s.topic),
                    s.topic
                ))
            })
        };
        let at = |t: &str| format!("{}: {}", self.bag.path.display(), info_topic(t));
        let info = info_of(grid)?;
        let df = self.first_header(grid)?.frame_id;
        let grid_at = at(&grid.topic);
        let depth = RigCamera {
            info: &info,
            frame_id: &df,
            origin: &grid_at,
        };
        let Some(cs) = &self.color else {
            return rig_calibration(depth, None, hint, |_, _| Ok(RigidTransform::identity()));
        };
        let cinfo = info_of(cs)?;
        let cf = self.first_header(cs)?.frame_id;
        let color_at = at(&cs.topic);
        let color = RigCamera {
            info: &cinfo,
            frame_id: &cf,
            origin: &color_at,
        };
        rig_calibration(depth, Some(color), hint, |cf, df| {
            self.transform(cf, df)?.ok_or_else(|| {
                invalid(format!(
                    "no transform between `{cf}` and `{df}` on /tf or /tf_static; give a calibration file (--calib)"
                ))
            })
        })
    }
}

/// The quaternion `x, y, z, w` of a rotation matrix.
pub fn quaternion(r: &[[f64; 3]; 3]) -> [f64; 4] {
    let tr = r[0][0] + r[1][1] + r[2][2];
    let q = if tr > 0.0 {
        let s = (tr + 1.0).sqrt() * 2.0;
        [
            (r[2][1] - r[1][2]) / s,
            (r[0][2] - r[2][0]) / s,
            (r[1][0] - r[0][1]) / s,
            0.25 * s,
        ]
    } else if r[0][0] > r[1][1] && r[0][0] > r[2][2] {
        let s = (1.0 + r[0][0] - r[1][1] - r[2][2]).sqrt() * 2.0;
        [
            0.25 * s,
            (r[0][1] + r[1][0]) / s,
            (r[0][2] + r[2][0]) / s,
            (r[2][1] - r[1][2]) / s,
        ]
    } else if r[1][1] > r[2][2] {
        let s = (1.0 + r[1][1] - r[0][0] - r[2][2]).sqrt() * 2.0;
        [
            (r[0][1] + r[1][0]) / s,
            0.25 * s,
            (r[1][2] + r[2][1]) / s,
            (r[0][2] - r[2][0]) / s,
        ]
    } else {
        let s = (1.0 + r[2][2] - r[0][0] - r[1][1]).sqrt() * 2.0;
        [
            (r[0][2] + r[2][0]) / s,
            (r[1][2] + r[2][1]) / s,
            0.25 * s,
            (r[1][0] - r[0][1]) / s,
        ]
    };
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    q.map(|v| v / n)
}

/// What [`write_bag`] wrote.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct WriteStats {
    /// Image messages written.
    pub images: usize,
    /// Frames that could not be decoded (skipped), with the reason.
    pub skipped: Vec<String>,
    /// `CameraInfo` messages written.
    pub camera_infos: usize,
    /// Transforms written on `/tf_static`.
    pub transforms: usize,
}

/// Writes a recording (folder or bag) as a bag: each stream as `sensor_msgs/Image` (depth and IR `16UC1`, colour
/// `rgb8`) on iai_kinect2's topics with a `CameraInfo` beside every image, and the depth camera's pose in the
/// colour camera on `/tf_static`. Frames that do not decode are skipped and listed in [`WriteStats::skipped`].
/// `progress` is called after every image; returning `Break` stops the writing (Ctrl-C): the partial bag is removed
/// and the error is [`IoError::Interrupted`].
pub fn write_bag(
    rec: &Recording,
    calib: Option<&RgbdCalibration>,
    out: &Path,
    format: BagFormat,
    compression: McapCompression,
    progress: impl FnMut(usize) -> std::ops::ControlFlow<()>,
) -> Result<WriteStats> {
    let mut w = BagWriter::create(out, format, compression)?;
    let stats = fill_bag(&mut w, rec, calib, out, progress)?;
    w.finish()?;
    Ok(stats)
}

/// Writes a recording as a rosbag2 bag folder, as `ros2 bag record -s mcap` leaves one: `dir/<name>_0.mcap` (what
/// [`write_bag`] writes) and `dir/metadata.yaml` (topics, types, counts, times), which `ros2 bag info` and `ros2 bag
/// play` read. `dir` must not exist; on an error it is removed again.
pub fn write_rosbag2(
    rec: &Recording,
    calib: Option<&RgbdCalibration>,
    dir: &Path,
    compression: McapCompression,
    progress: impl FnMut(usize) -> std::ops::ControlFlow<()>,
) -> Result<WriteStats> {
    if dir.exists() {
        return Err(IoError::Invalid {
            path: dir.to_path_buf(),
            reason: "exists; not overwritten".into(),
        });
    }
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "bag".into());
    std::fs::create_dir_all(dir).map_err(|e| IoError::fs(dir, e))?;
    let file = format!("{name}_0.mcap");
    let r = (|| {
        let mut w = BagWriter::create(&dir.join(&file), BagFormat::Mcap, compression)?;
        let stats = fill_bag(&mut w, rec, calib, dir, progress)?;
        let yaml = super::writer::rosbag2_metadata(&w.summary(), &file);
        w.finish()?;
        crate::image_io::write_atomic(&dir.join("metadata.yaml"), yaml.as_bytes())?;
        Ok(stats)
    })();
    if r.is_err() {
        let _ = std::fs::remove_dir_all(dir);
    }
    r
}

fn fill_bag(
    w: &mut BagWriter,
    rec: &Recording,
    calib: Option<&RgbdCalibration>,
    out: &Path,
    mut progress: impl FnMut(usize) -> std::ops::ControlFlow<()>,
) -> Result<WriteStats> {
    let wire = w.wire();
    let mut all: Vec<(u64, Stream, usize)> = Vec::new();
    for (s, _) in rec.streams() {
        for (k, f) in rec.stream(s).iter().enumerate() {
            all.push((f.timestamp_ns, s, k));
        }
    }
    all.sort();
    let mut stats = WriteStats::default();
    if let (Some(c), Some(&(t0, _, _))) = (calib, all.first()) {
        let r = c.color_from_depth.rotation();
        let tf = TfMessage {
            transforms: vec![TransformStampedMsg {
                header: Header {
                    stamp: Time::from_ns(t0),
                    frame_id: COLOR_FRAME.into(),
                    seq: 0,
                },
                child_frame_id: DEPTH_FRAME.into(),
                translation: *c.color_from_depth.translation(),
                rotation: quaternion(r),
            }],
        };
        w.write("/tf_static", MsgKind::Tf, t0, &tf.encode(wire))?;
        stats.transforms += 1;
    }
    let mut seq = [0u32; 3];
    // the depth grid's camera_info goes with the depth images (with IR only when there is no depth)
    let ir_info = rec.stream(Stream::Depth).is_empty();
    for (t, s, k) in all {
        let img = match rec.load_one(s, &rec.stream(s)[k].source) {
            Ok(i) => i,
            Err(e) => {
                stats.skipped.push(e.to_string());
                continue;
            }
        };
        let n = &mut seq[s as usize];
        let header = Header {
            stamp: Time::from_ns(t),
            frame_id: if s == Stream::Color {
                COLOR_FRAME
            } else {
                DEPTH_FRAME
            }
            .into(),
            seq: *n,
        };
        *n += 1;
        let (topic, msg, camera) = match &img {
            StreamImage::Depth(d) => (
                WRITE_DEPTH,
                image_from_u16(d, header.clone()),
                calib.map(|c| c.depth),
            ),
            StreamImage::Ir(d) => (
                WRITE_IR,
                image_from_u16(d, header.clone()),
                calib.filter(|_| ir_info).map(|c| c.depth),
            ),
            StreamImage::Color(c) => (
                WRITE_COLOR,
                image_from_rgb(c, header.clone()),
                calib.map(|c| c.color),
            ),
        };
        w.write(topic, MsgKind::Image, t, &msg.encode(wire))?;
        stats.images += 1;
        if let Some(cam) = camera {
            let info = camera_info_msg(&cam, header);
            w.write(
                &info_topic(topic),
                MsgKind::CameraInfo,
                t,
                &info.encode(wire),
            )?;
            stats.camera_infos += 1;
        }
        if progress(stats.images).is_break() {
            // the writer, dropped unfinished, removes its partial file
            return Err(IoError::Interrupted {
                path: out.to_path_buf(),
            });
        }
    }
    Ok(stats)
}
