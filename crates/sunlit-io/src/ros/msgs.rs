//! The ROS messages Sunlit reads and writes, in both wire formats: `sensor_msgs/Image`, `sensor_msgs/CompressedImage`,
//! `sensor_msgs/CameraInfo` and `tf2_msgs/TFMessage` (ROS 1 `tf/tfMessage` has the same layout).
//!
//! ```
//! use sunlit_io::ros::{ImageMsg, Header, Time, Wire};
//! let msg = ImageMsg { header: Header { stamp: Time::from_ns(1_500_000_000), frame_id: "ir".into(), seq: 0 },
//!                      height: 1, width: 2, encoding: "16UC1".into(), is_bigendian: false, step: 4,
//!                      data: vec![1, 0, 2, 0].into() };
//! for wire in [Wire::Cdr, Wire::Ros1] {
//!     let bytes = msg.encode(wire);
//!     assert_eq!(ImageMsg::decode(&bytes, wire).unwrap(), msg);
//! }
//! ```

use super::wire::{err, Reader, Wire, Writer};
use crate::IoError;
use std::borrow::Cow;

/// `builtin_interfaces/Time` (ROS 2) / `time` (ROS 1).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Time {
    /// Whole seconds since the epoch (`uint32` in ROS 1, `int32` in ROS 2; clamped to it when written).
    pub sec: i64,
    /// Nanoseconds within the second (< 1e9).
    pub nanosec: u32,
}

impl Time {
    /// From nanoseconds since the epoch.
    pub fn from_ns(ns: u64) -> Self {
        Self {
            sec: (ns / 1_000_000_000) as i64,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }
    /// Nanoseconds since the epoch; `None` before it.
    pub fn to_ns(&self) -> Option<u64> {
        u64::try_from(self.sec)
            .ok()?
            .checked_mul(1_000_000_000)?
            .checked_add(self.nanosec as u64)
    }
    fn read(r: &mut Reader, field: &str) -> Result<Self, IoError> {
        let sec = match r.wire() {
            Wire::Ros1 => r.u32(field)? as i64,
            Wire::Cdr => r.i32(field)? as i64,
        };
        let nanosec = r.u32(field)?;
        if nanosec >= 1_000_000_000 {
            return Err(err(field, format!("nanoseconds {nanosec} >= 1e9")));
        }
        Ok(Self { sec, nanosec })
    }
    fn write(&self, w: &mut Writer) {
        match w.wire() {
            Wire::Ros1 => w.u32(self.sec.clamp(0, u32::MAX as i64) as u32),
            Wire::Cdr => w.i32(self.sec.clamp(i32::MIN as i64, i32::MAX as i64) as i32),
        }
        w.u32(self.nanosec);
    }
}

/// `std_msgs/Header`. `seq` exists in ROS 1 only (written as given, read as found; 0 in ROS 2).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Header {
    /// Capture time.
    pub stamp: Time,
    /// TF frame of the data (e.g. `kinect2_ir_optical_frame`).
    pub frame_id: String,
    /// ROS 1 sequence number.
    pub seq: u32,
}

impl Header {
    fn read(r: &mut Reader) -> Result<Self, IoError> {
        let seq = if r.wire() == Wire::Ros1 {
            r.u32("header.seq")?
        } else {
            0
        };
        Ok(Self {
            seq,
            stamp: Time::read(r, "header.stamp")?,
            frame_id: r.string("header.frame_id")?,
        })
    }
    pub(crate) fn write(&self, w: &mut Writer) {
        if w.wire() == Wire::Ros1 {
            w.u32(self.seq);
        }
        self.stamp.write(w);
        w.string(&self.frame_id);
    }
}

/// The `header` that starts an image, compressed image or camera info message.
pub fn leading_header(buf: &[u8], wire: Wire) -> Result<Header, IoError> {
    let mut r = Reader::new(buf, wire)?;
    Header::read(&mut r)
}

fn typed<T>(r: Result<T, IoError>, ty: &str) -> Result<T, IoError> {
    r.map_err(|e| match e {
        IoError::Message {
            origin,
            field,
            reason,
            ..
        } => IoError::Message {
            origin,
            msg_type: ty.into(),
            field,
            reason,
        },
        other => other,
    })
}

/// `sensor_msgs/Image`. `data` borrows from the serialised message where it can.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImageMsg<'a> {
    /// Stamp and frame id.
    pub header: Header,
    /// Rows, pixels.
    pub height: u32,
    /// Columns, pixels.
    pub width: u32,
    /// Pixel encoding (`16UC1`, `rgb8`, `bgr8`, `mono8`, ...).
    pub encoding: String,
    /// True when multi-byte values are big-endian.
    pub is_bigendian: bool,
    /// Bytes per row (at least `width * bytes per pixel`).
    pub step: u32,
    /// `height * step` bytes of pixels.
    pub data: Cow<'a, [u8]>,
}

impl<'a> ImageMsg<'a> {
    /// The type's name, ROS 1 spelling (errors name it).
    pub const TYPE: &'static str = "sensor_msgs/Image";
    /// Decodes a serialised message (bounds-checked); errors name the type and field.
    pub fn decode(buf: &'a [u8], wire: Wire) -> Result<Self, IoError> {
        typed(Self::read(buf, wire), Self::TYPE)
    }
    fn read(buf: &'a [u8], wire: Wire) -> Result<Self, IoError> {
        let mut r = Reader::new(buf, wire)?;
        Ok(Self {
            header: Header::read(&mut r)?,
            height: r.u32("height")?,
            width: r.u32("width")?,
            encoding: r.string("encoding")?,
            is_bigendian: r.bool("is_bigendian")?,
            step: r.u32("step")?,
            data: Cow::Borrowed(r.bytes("data")?),
        })
    }
    /// Serialises the message in `wire`'s format.
    pub fn encode(&self, wire: Wire) -> Vec<u8> {
        let mut w = Writer::new(wire, self.data.len());
        self.header.write(&mut w);
        w.u32(self.height);
        w.u32(self.width);
        w.string(&self.encoding);
        w.bool(self.is_bigendian);
        w.u32(self.step);
        w.bytes(&self.data);
        w.buf
    }
}

/// `sensor_msgs/CompressedImage`: `format` is e.g. `jpeg`, `png`, `rgb8; jpeg compressed bgr8`,
/// `16UC1; compressedDepth png`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CompressedImageMsg<'a> {
    /// Stamp and frame id.
    pub header: Header,
    /// What `data` holds (`jpeg`, `png`, `16UC1; compressedDepth png`, ...).
    pub format: String,
    /// The compressed image (for `compressedDepth`, a 12-byte header before the PNG).
    pub data: Cow<'a, [u8]>,
}

impl<'a> CompressedImageMsg<'a> {
    /// The type's name, ROS 1 spelling (errors name it).
    pub const TYPE: &'static str = "sensor_msgs/CompressedImage";
    /// Decodes a serialised message (bounds-checked); errors name the type and field.
    pub fn decode(buf: &'a [u8], wire: Wire) -> Result<Self, IoError> {
        typed(
            (|| {
                let mut r = Reader::new(buf, wire)?;
                Ok(Self {
                    header: Header::read(&mut r)?,
                    format: r.string("format")?,
                    data: Cow::Borrowed(r.bytes("data")?),
                })
            })(),
            Self::TYPE,
        )
    }
    /// Serialises the message in `wire`'s format.
    pub fn encode(&self, wire: Wire) -> Vec<u8> {
        let mut w = Writer::new(wire, self.data.len());
        self.header.write(&mut w);
        w.string(&self.format);
        w.bytes(&self.data);
        w.buf
    }
}

/// `sensor_msgs/RegionOfInterest`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Roi {
    /// Left edge, pixels.
    pub x_offset: u32,
    /// Top edge, pixels.
    pub y_offset: u32,
    /// Height, pixels (0 = the full image).
    pub height: u32,
    /// Width, pixels (0 = the full image).
    pub width: u32,
    /// True when the region is to be rectified.
    pub do_rectify: bool,
}

/// `sensor_msgs/CameraInfo` (ROS 1 names its matrices `D K R P`, ROS 2 `d k r p`; same layout otherwise).
#[derive(Debug, Clone, PartialEq)]
pub struct CameraInfoMsg {
    /// Stamp and the camera's frame id.
    pub header: Header,
    /// Image rows the calibration is for, pixels.
    pub height: u32,
    /// Image columns the calibration is for, pixels.
    pub width: u32,
    /// `plumb_bob`, `rational_polynomial`, ...
    pub distortion_model: String,
    /// Distortion coefficients (`k1, k2, p1, p2, k3[, k4, k5, k6]`).
    pub d: Vec<f64>,
    /// Intrinsic matrix, row-major 3x3, pixels.
    pub k: [f64; 9],
    /// Rectification rotation, row-major 3x3.
    pub r: [f64; 9],
    /// Projection matrix of the rectified image, row-major 3x4.
    pub p: [f64; 12],
    /// Horizontal binning (0 or 1 = none).
    pub binning_x: u32,
    /// Vertical binning (0 or 1 = none).
    pub binning_y: u32,
    /// Region of interest (all zero = the full image).
    pub roi: Roi,
}

impl CameraInfoMsg {
    /// The type's name, ROS 1 spelling (errors name it).
    pub const TYPE: &'static str = "sensor_msgs/CameraInfo";
    /// Decodes a serialised message (bounds-checked); errors name the type and field.
    pub fn decode(buf: &[u8], wire: Wire) -> Result<Self, IoError> {
        typed(
            (|| {
                let mut r = Reader::new(buf, wire)?;
                Ok(Self {
                    header: Header::read(&mut r)?,
                    height: r.u32("height")?,
                    width: r.u32("width")?,
                    distortion_model: r.string("distortion_model")?,
                    d: r.f64_seq("d")?,
                    k: r.f64_array("k")?,
                    r: r.f64_array("r")?,
                    p: r.f64_array("p")?,
                    binning_x: r.u32("binning_x")?,
                    binning_y: r.u32("binning_y")?,
                    roi: Roi {
                        x_offset: r.u32("roi.x_offset")?,
                        y_offset: r.u32("roi.y_offset")?,
                        height: r.u32("roi.height")?,
                        width: r.u32("roi.width")?,
                        do_rectify: r.bool("roi.do_rectify")?,
                    },
                })
            })(),
            Self::TYPE,
        )
    }
    /// Serialises the message in `wire`'s format.
    pub fn encode(&self, wire: Wire) -> Vec<u8> {
        let mut w = Writer::new(wire, 400);
        self.header.write(&mut w);
        w.u32(self.height);
        w.u32(self.width);
        w.string(&self.distortion_model);
        w.f64_seq(&self.d);
        w.f64s(&self.k);
        w.f64s(&self.r);
        w.f64s(&self.p);
        w.u32(self.binning_x);
        w.u32(self.binning_y);
        w.u32(self.roi.x_offset);
        w.u32(self.roi.y_offset);
        w.u32(self.roi.height);
        w.u32(self.roi.width);
        w.bool(self.roi.do_rectify);
        w.buf
    }
}

/// `geometry_msgs/TransformStamped`: the pose of `child_frame_id` in `header.frame_id`
/// (maps points in the child frame into the parent frame).
#[derive(Debug, Clone, PartialEq)]
pub struct TransformStampedMsg {
    /// Stamp and the parent frame.
    pub header: Header,
    /// The child frame.
    pub child_frame_id: String,
    /// `transform.translation`, metres.
    pub translation: [f64; 3],
    /// Quaternion `x, y, z, w`.
    pub rotation: [f64; 4],
}

/// `tf2_msgs/TFMessage` (ROS 1 also `tf/tfMessage`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStampedMsg>,
}

impl TfMessage {
    /// The type's name, ROS 1 spelling (errors name it).
    pub const TYPE: &'static str = "tf2_msgs/TFMessage";
    /// Decodes a serialised message (bounds-checked); errors name the type and field.
    pub fn decode(buf: &[u8], wire: Wire) -> Result<Self, IoError> {
        typed(
            (|| {
                let mut r = Reader::new(buf, wire)?;
                // a transform is at least 4 + 8 + 4 + 4 + 7 * 8 bytes
                let n = r.len("transforms", 76)?;
                let mut transforms = Vec::with_capacity(n);
                for _ in 0..n {
                    transforms.push(TransformStampedMsg {
                        header: Header::read(&mut r)?,
                        child_frame_id: r.string("child_frame_id")?,
                        translation: r.f64_array("transform.translation")?,
                        rotation: r.f64_array("transform.rotation")?,
                    });
                }
                Ok(Self { transforms })
            })(),
            Self::TYPE,
        )
    }
    /// Serialises the message in `wire`'s format.
    pub fn encode(&self, wire: Wire) -> Vec<u8> {
        let mut w = Writer::new(wire, 128 * self.transforms.len());
        w.u32(self.transforms.len() as u32);
        for t in &self.transforms {
            t.header.write(&mut w);
            w.string(&t.child_frame_id);
            w.f64s(&t.translation);
            w.f64s(&t.rotation);
        }
        w.buf
    }
}

/// `sensor_msgs/PointField`: one field of a point (`datatype` one of the `PointField::*` constants).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PointField {
    /// Field name (`x`, `y`, `z`, `rgb`, ...).
    pub name: String,
    /// Byte offset within a point.
    pub offset: u32,
    /// Element type (one of the constants below).
    pub datatype: u8,
    /// Elements in the field.
    pub count: u32,
}

impl PointField {
    /// `uint8`.
    pub const UINT8: u8 = 2;
    /// `uint32`.
    pub const UINT32: u8 = 6;
    /// `float32`.
    pub const FLOAT32: u8 = 7;
    /// `float64`.
    pub const FLOAT64: u8 = 8;
}

/// `sensor_msgs/PointCloud2`: `height` rows of `width` points, `point_step` bytes each, laid out by `fields`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PointCloud2Msg<'a> {
    /// Stamp and the points' frame.
    pub header: Header,
    /// Rows (1 for an unorganised cloud).
    pub height: u32,
    /// Points per row.
    pub width: u32,
    /// Layout of one point.
    pub fields: Vec<PointField>,
    /// True when multi-byte values are big-endian.
    pub is_bigendian: bool,
    /// Bytes per point.
    pub point_step: u32,
    /// Bytes per row.
    pub row_step: u32,
    /// `height * row_step` bytes of points.
    pub data: Cow<'a, [u8]>,
    /// No invalid (NaN) points.
    pub is_dense: bool,
}

impl<'a> PointCloud2Msg<'a> {
    /// The type's name, ROS 1 spelling (errors name it).
    pub const TYPE: &'static str = "sensor_msgs/PointCloud2";
    /// Decodes a serialised message (bounds-checked); errors name the type and field.
    pub fn decode(buf: &'a [u8], wire: Wire) -> Result<Self, IoError> {
        typed(
            (|| {
                let mut r = Reader::new(buf, wire)?;
                let header = Header::read(&mut r)?;
                let height = r.u32("height")?;
                let width = r.u32("width")?;
                // a field is at least a length, an offset, a type and a count
                let n = r.len("fields", 13)?;
                let mut fields = Vec::with_capacity(n);
                for _ in 0..n {
                    fields.push(PointField {
                        name: r.string("fields.name")?,
                        offset: r.u32("fields.offset")?,
                        datatype: r.u8("fields.datatype")?,
                        count: r.u32("fields.count")?,
                    });
                }
                Ok(Self {
                    header,
                    height,
                    width,
                    fields,
                    is_bigendian: r.bool("is_bigendian")?,
                    point_step: r.u32("point_step")?,
                    row_step: r.u32("row_step")?,
                    data: Cow::Borrowed(r.bytes("data")?),
                    is_dense: r.bool("is_dense")?,
                })
            })(),
            Self::TYPE,
        )
    }
    /// Serialises the message in `wire`'s format.
    pub fn encode(&self, wire: Wire) -> Vec<u8> {
        let mut w = Writer::new(wire, self.data.len() + 32 * self.fields.len());
        self.header.write(&mut w);
        w.u32(self.height);
        w.u32(self.width);
        w.u32(self.fields.len() as u32);
        for f in &self.fields {
            w.string(&f.name);
            w.u32(f.offset);
            w.u8(f.datatype);
            w.u32(f.count);
        }
        w.bool(self.is_bigendian);
        w.u32(self.point_step);
        w.u32(self.row_step);
        w.bytes(&self.data);
        w.bool(self.is_dense);
        w.buf
    }
}

/// The message types Sunlit knows, with their names in both ROS versions, ROS 1 MD5 sums and definitions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MsgKind {
    /// `sensor_msgs/Image`.
    Image,
    /// `sensor_msgs/CompressedImage`.
    CompressedImage,
    /// `sensor_msgs/CameraInfo`.
    CameraInfo,
    /// `tf2_msgs/TFMessage`.
    Tf,
}

impl MsgKind {
    /// From a type name in either spelling (`sensor_msgs/Image`, `sensor_msgs/msg/Image`).
    pub fn from_type_name(name: &str) -> Option<Self> {
        match name.replace("/msg/", "/").as_str() {
            "sensor_msgs/Image" => Some(Self::Image),
            "sensor_msgs/CompressedImage" => Some(Self::CompressedImage),
            "sensor_msgs/CameraInfo" => Some(Self::CameraInfo),
            "tf2_msgs/TFMessage" | "tf/tfMessage" => Some(Self::Tf),
            _ => None,
        }
    }
    /// The ROS 1 spelling (`sensor_msgs/Image`).
    pub fn ros1_name(&self) -> &'static str {
        match self {
            Self::Image => "sensor_msgs/Image",
            Self::CompressedImage => "sensor_msgs/CompressedImage",
            Self::CameraInfo => "sensor_msgs/CameraInfo",
            Self::Tf => "tf2_msgs/TFMessage",
        }
    }
    /// The ROS 2 spelling (`sensor_msgs/msg/Image`).
    pub fn ros2_name(&self) -> &'static str {
        match self {
            Self::Image => "sensor_msgs/msg/Image",
            Self::CompressedImage => "sensor_msgs/msg/CompressedImage",
            Self::CameraInfo => "sensor_msgs/msg/CameraInfo",
            Self::Tf => "tf2_msgs/msg/TFMessage",
        }
    }
    /// The MD5 sum a ROS 1 bag's connection header carries for the type.
    pub fn ros1_md5(&self) -> &'static str {
        match self {
            Self::Image => "060021388200f6f0f447d0fcd9c64743",
            Self::CompressedImage => "8f7a12909da2c9d3332d540a0977563f",
            Self::CameraInfo => "c9a58c1b0b154e0e6da7578cb991d214",
            Self::Tf => "94810edda583a504dfda3829e70d7eec",
        }
    }
    /// The message definition (ROS 1 `message_definition` / MCAP `ros2msg` schema), dependencies appended.
    pub fn definition(&self, wire: Wire) -> String {
        let sep = "\n================================================================================\nMSG: ";
        let (header, time) = match wire {
            Wire::Ros1 => ("uint32 seq\ntime stamp\nstring frame_id\n", None),
            Wire::Cdr => (
                "builtin_interfaces/Time stamp\nstring frame_id\n",
                Some("int32 sec\nuint32 nanosec\n"),
            ),
        };
        let hdr_ty = match wire {
            Wire::Ros1 => "Header",
            Wire::Cdr => "std_msgs/Header",
        };
        let m = |name: &str| match wire {
            Wire::Ros1 => name.to_uppercase(),
            Wire::Cdr => name.to_string(),
        };
        let mut deps: Vec<(String, String)> = Vec::new();
        let body = match self {
            Self::Image => format!("{hdr_ty} header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data\n"),
            Self::CompressedImage => format!("{hdr_ty} header\nstring format\nuint8[] data\n"),
            Self::CameraInfo => {
                deps.push(("sensor_msgs/RegionOfInterest".into(), "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n".into()));
                format!(
                    "{hdr_ty} header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] {}\nfloat64[9] {}\nfloat64[9] {}\nfloat64[12] {}\nuint32 binning_x\nuint32 binning_y\nRegionOfInterest roi\n",
                    m("d"), m("k"), m("r"), m("p")
                )
            }
            Self::Tf => {
                deps.push(("geometry_msgs/TransformStamped".into(), format!("{hdr_ty} header\nstring child_frame_id\nTransform transform\n")));
                deps.push(("geometry_msgs/Transform".into(), "Vector3 translation\nQuaternion rotation\n".into()));
                deps.push(("geometry_msgs/Vector3".into(), "float64 x\nfloat64 y\nfloat64 z\n".into()));
                deps.push(("geometry_msgs/Quaternion".into(), "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n".into()));
                "geometry_msgs/TransformStamped[] transforms\n".into()
            }
        };
        let mut out = body;
        deps.push(("std_msgs/Header".into(), header.into()));
        if let Some(t) = time {
            deps.push(("builtin_interfaces/Time".into(), t.into()));
        }
        for (name, def) in deps {
            out.push_str(sep);
            out.push_str(&name);
            out.push('\n');
            out.push_str(&def);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> Header {
        Header {
            stamp: Time {
                sec: 12,
                nanosec: 345,
            },
            frame_id: "kinect2_ir_optical_frame".into(),
            seq: 0,
        }
    }

    #[test]
    fn every_message_round_trips_in_both_wires() {
        let info = CameraInfoMsg {
            header: header(),
            height: 424,
            width: 512,
            distortion_model: "plumb_bob".into(),
            d: vec![0.1, -0.2, 0.0, 0.0, 0.05],
            k: [365.0, 0.0, 256.0, 0.0, 365.0, 212.0, 0.0, 0.0, 1.0],
            r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: [
                365.0, 0.0, 256.0, 0.0, 0.0, 365.0, 212.0, 0.0, 0.0, 0.0, 1.0, 0.0,
            ],
            binning_x: 0,
            binning_y: 0,
            roi: Roi::default(),
        };
        let tf = TfMessage {
            transforms: vec![TransformStampedMsg {
                header: header(),
                child_frame_id: "b".into(),
                translation: [0.05, 0.0, 0.0],
                rotation: [0.0, 0.0, 0.0, 1.0],
            }],
        };
        let c = CompressedImageMsg {
            header: header(),
            format: "jpeg".into(),
            data: vec![1, 2, 3].into(),
        };
        for wire in [Wire::Cdr, Wire::Ros1] {
            assert_eq!(
                CameraInfoMsg::decode(&info.encode(wire), wire).unwrap(),
                info
            );
            assert_eq!(TfMessage::decode(&tf.encode(wire), wire).unwrap(), tf);
            assert_eq!(
                CompressedImageMsg::decode(&c.encode(wire), wire).unwrap(),
                c
            );
        }
    }

    /// One XYZ point by hand: every offset of the CDR layout (little-endian, aligned from after the 4-byte header).
    #[test]
    fn point_cloud2_cdr_layout_by_hand() {
        let m = PointCloud2Msg {
            header: Header {
                stamp: Time { sec: 1, nanosec: 2 },
                frame_id: "f".into(),
                seq: 0,
            },
            height: 1,
            width: 1,
            fields: vec![PointField {
                name: "x".into(),
                offset: 0,
                datatype: PointField::FLOAT32,
                count: 1,
            }],
            is_bigendian: false,
            point_step: 4,
            row_step: 4,
            data: 1.5f32.to_le_bytes().to_vec().into(),
            is_dense: true,
        };
        let b = m.encode(Wire::Cdr);
        let mut want: Vec<u8> = vec![0, 1, 0, 0];
        let u = |v: u32| v.to_le_bytes();
        want.extend(u(1)); // stamp.sec            @0
        want.extend(u(2)); // stamp.nanosec        @4
        want.extend(u(2)); // frame_id length      @8
        want.extend(b"f\0"); //                    @12
        want.extend([0, 0]); // pad to 4           @14
        want.extend(u(1)); // height               @16
        want.extend(u(1)); // width                @20
        want.extend(u(1)); // fields length        @24
        want.extend(u(2)); // name length          @28
        want.extend(b"x\0"); //                    @32
        want.extend([0, 0]); // pad                @34
        want.extend(u(0)); // offset               @36
        want.push(7); // datatype FLOAT32          @40
        want.extend([0, 0, 0]); // pad             @41
        want.extend(u(1)); // count                @44
        want.push(0); // is_bigendian              @48
        want.extend([0, 0, 0]); // pad             @49
        want.extend(u(4)); // point_step           @52
        want.extend(u(4)); // row_step             @56
        want.extend(u(4)); // data length          @60
        want.extend(1.5f32.to_le_bytes()); //      @64
        want.push(1); // is_dense                  @68
        assert_eq!(b, want);
        for wire in [Wire::Cdr, Wire::Ros1] {
            assert_eq!(PointCloud2Msg::decode(&m.encode(wire), wire).unwrap(), m);
        }
        // truncated: an error naming the field, never a panic
        for cut in 0..b.len() {
            assert!(PointCloud2Msg::decode(&b[..cut], Wire::Cdr).is_err());
        }
    }

    #[test]
    fn truncated_messages_name_type_and_field() {
        let img = ImageMsg {
            header: header(),
            height: 2,
            width: 2,
            encoding: "mono8".into(),
            is_bigendian: false,
            step: 2,
            data: vec![0; 4].into(),
        };
        let b = img.encode(Wire::Cdr);
        let e = ImageMsg::decode(&b[..b.len() - 1], Wire::Cdr)
            .unwrap_err()
            .to_string();
        assert!(e.contains("sensor_msgs/Image") && e.contains("data"), "{e}");
        // a CDR message read as ROS 1 fails rather than producing garbage sizes
        assert!(ImageMsg::decode(&b, Wire::Ros1).is_err());
    }

    #[test]
    fn type_names_in_both_spellings() {
        assert_eq!(
            MsgKind::from_type_name("sensor_msgs/msg/Image"),
            Some(MsgKind::Image)
        );
        assert_eq!(MsgKind::from_type_name("tf/tfMessage"), Some(MsgKind::Tf));
        assert_eq!(MsgKind::from_type_name("std_msgs/String"), None);
        assert!(MsgKind::CameraInfo
            .definition(Wire::Ros1)
            .contains("float64[9] K"));
        assert!(MsgKind::CameraInfo
            .definition(Wire::Cdr)
            .contains("MSG: builtin_interfaces/Time"));
    }
}
