//! Logging a run to the [Rerun](https://rerun.io) viewer (feature `rerun`): RGB-D frames, the point cloud,
//! detections, 3D people, tracks and the follow target, on a `frame` timeline and a `capture_time` timeline, to an
//! `.rrd` file or a live viewer.
//!
//! Entity layout (REP 103 is not Rerun's default; the ToF camera's optical frame is the world: x right, y down,
//! z forward, metres):
//! - `world/tof` — pinhole of the depth/IR camera; `world/tof/depth` (depth image, mm), `world/tof/ir` (16-bit),
//!   `world/tof/detections` (boxes on the IR grid).
//! - `world/color` — colour camera pose (`color_from_depth`) and pinhole; `world/color/image`,
//!   `world/color/detections`.
//! - `world/cloud` — the depth frame as points (coloured when registered colour is given).
//! - `world/people` — one point per confirmed track (labelled with its id), `world/people/trails` their recent
//!   ground paths, `world/follow` the target, `follow/status` a text log of the follow state.
//! - `timings/<stage>` — per-frame stage times (ms) as scalar series.

use std::path::PathBuf;

use sunlit_camera::{CameraModel, RigidTransform};
use sunlit_core::{BBox, Frame};

use crate::{IoError, Result};

/// A box to draw on one camera's image.
#[derive(Debug, Clone)]
pub struct BoxMark {
    /// The person box, in that image's pixels.
    pub bbox: BBox,
    /// Text drawn beside it (track id and score, or the reason it was rejected).
    pub label: String,
    /// Kept by the depth filter (drawn green) or rejected (red).
    pub kept: bool,
}

/// A person in 3D, in the ToF camera's frame (metres).
#[derive(Debug, Clone)]
pub struct PersonMark {
    /// The confirmed track's id.
    pub track_id: u64,
    /// Torso point `[x, y, z]`, metres.
    pub position_m: [f32; 3],
}

/// The follow target's state for the viewer.
#[derive(Debug, Clone)]
pub struct FollowMark {
    /// `following`, `occluded`, `lost` or `searching`.
    pub status: String,
    /// The followed track, when there is a target.
    pub track_id: Option<u64>,
    /// The target's position in the ToF camera's frame, metres, when known.
    pub position_m: Option<[f32; 3]>,
}

/// Where the log goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ViewerTarget {
    /// An `.rrd` file, written as the run goes (open it later with `rerun FILE.rrd`).
    File(PathBuf),
    /// A running viewer at this gRPC URL (`rerun+http://127.0.0.1:9876/proxy` is the default of `rerun`).
    Connect(String),
    /// Start the `rerun` viewer binary (it must be on PATH: `pip install rerun-sdk==0.36.3`) and stream to it.
    Spawn,
}

/// An open log. Every call is cheap to skip: the sunlit pipeline never waits on the viewer.
pub struct Viewer {
    rec: rerun::RecordingStream,
    target: String,
    trails: std::collections::BTreeMap<u64, Vec<[f32; 3]>>,
}

const TRAIL_LEN: usize = 60;

fn err(target: &str, e: impl std::fmt::Display) -> IoError {
    IoError::Viewer {
        target: target.to_string(),
        reason: e.to_string(),
    }
}

impl Viewer {
    /// Opens a log named `app` (shown in the viewer) at `target`.
    pub fn open(app: &'static str, target: &ViewerTarget) -> Result<Self> {
        let b = rerun::RecordingStreamBuilder::new(app);
        let (rec, name) = match target {
            ViewerTarget::File(p) => {
                if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(dir).map_err(|e| IoError::fs(dir, e))?;
                }
                let name = p.display().to_string();
                (b.save(p).map_err(|e| err(&name, e))?, name)
            }
            ViewerTarget::Connect(url) => (
                b.connect_grpc_opts(url.clone()).map_err(|e| err(url, e))?,
                url.clone(),
            ),
            ViewerTarget::Spawn => (
                b.spawn().map_err(|e| err("rerun viewer", e))?,
                "rerun viewer".into(),
            ),
        };
        // The ToF optical frame as the world: x right, y down, z forward.
        rec.log_static("world", &rerun::ViewCoordinates::RDF())
            .map_err(|e| err(&name, e))?;
        Ok(Self {
            rec,
            target: name,
            trails: Default::default(),
        })
    }

    fn ok<T>(&self, r: std::result::Result<T, rerun::RecordingStreamError>) -> Result<()> {
        r.map(|_| ()).map_err(|e| err(&self.target, e))
    }

    /// Camera models: the ToF camera at the origin, the colour camera at `color_from_depth`.
    pub fn log_cameras(
        &self,
        depth: &CameraModel,
        color: Option<(&CameraModel, &RigidTransform)>,
    ) -> Result<()> {
        self.ok(self.rec.log_static("world/tof", &pinhole(depth)))?;
        if let Some((cam, color_from_depth)) = color {
            // Rerun places a child entity by parent_from_child: the colour camera in ToF coordinates.
            let depth_from_color = color_from_depth.inverse();
            let (r, t) = (depth_from_color.rotation(), depth_from_color.translation());
            // Column-major, as Rerun stores 3x3 matrices.
            let cols = [0, 1, 2].map(|j| [0, 1, 2].map(|i| r[i][j] as f32));
            self.ok(self.rec.log_static(
                "world/color",
                &rerun::Transform3D::from_translation_mat3x3(
                    [t[0] as f32, t[1] as f32, t[2] as f32],
                    rerun::datatypes::Mat3x3(cols.concat().try_into().unwrap_or([0.0; 9])),
                ),
            ))?;
            self.ok(self.rec.log_static("world/color", &pinhole(cam)))?;
        }
        Ok(())
    }

    /// Moves both timelines to this frame.
    pub fn set_frame(&self, frame: usize, timestamp_ns: u64) {
        self.rec.set_time_sequence("frame", frame as i64);
        self.rec
            .set_duration_secs("capture_time", timestamp_ns as f64 * 1e-9);
    }

    /// The frame's images: depth (mm), IR (16-bit) and colour.
    pub fn log_frame(&self, f: &Frame) -> Result<()> {
        if let Some(d) = &f.depth_mm {
            let img = rerun::DepthImage::new(
                bytes_u16(d.as_slice()),
                rerun::ImageFormat::depth(
                    [d.width() as u32, d.height() as u32],
                    rerun::ChannelDatatype::U16,
                ),
            )
            .with_meter(1000.0);
            self.ok(self.rec.log("world/tof/depth", &img))?;
        }
        if let Some(ir) = &f.ir {
            let img = rerun::Image::from_elements(
                ir.as_slice(),
                [ir.width() as u32, ir.height() as u32],
                rerun::ColorModel::L,
            );
            self.ok(self.rec.log("world/tof/ir", &img))?;
        }
        if let Some(c) = &f.color {
            let img = rerun::Image::from_rgb24(
                c.as_slice().to_vec(),
                [c.width() as u32, c.height() as u32],
            );
            self.ok(self.rec.log("world/color/image", &img))?;
        }
        Ok(())
    }

    /// A point cloud in the ToF frame (metres), coloured when `colors` has one colour per point.
    pub fn log_cloud(&self, points_m: &[[f32; 3]], colors: Option<&[[u8; 3]]>) -> Result<()> {
        let mut p = rerun::Points3D::new(points_m.iter().copied()).with_radii([0.004f32]);
        if let Some(c) = colors.filter(|c| c.len() == points_m.len()) {
            p = p.with_colors(c.iter().map(|c| rerun::Color::from_rgb(c[0], c[1], c[2])));
        }
        self.ok(self.rec.log("world/cloud", &p))
    }

    /// Detections on the ToF grid (`camera = "tof"`) or the colour image (`"color"`).
    pub fn log_detections(&self, camera: &str, boxes: &[BoxMark]) -> Result<()> {
        let b = rerun::Boxes2D::from_mins_and_sizes(
            boxes.iter().map(|m| (m.bbox.x as f32, m.bbox.y as f32)),
            boxes.iter().map(|m| (m.bbox.w as f32, m.bbox.h as f32)),
        )
        .with_labels(boxes.iter().map(|m| m.label.clone()))
        .with_colors(boxes.iter().map(|m| {
            if m.kept {
                rerun::Color::from_rgb(40, 220, 60)
            } else {
                rerun::Color::from_rgb(230, 50, 40)
            }
        }));
        let entity = match camera {
            "color" => "world/color/detections",
            _ => "world/tof/detections",
        };
        self.ok(self.rec.log(entity, &b))
    }

    /// Confirmed people (one point each, labelled by track id) and their recent paths.
    pub fn log_people(&mut self, people: &[PersonMark]) -> Result<()> {
        let live: std::collections::BTreeSet<u64> = people.iter().map(|p| p.track_id).collect();
        self.trails.retain(|id, _| live.contains(id));
        for p in people {
            let t = self.trails.entry(p.track_id).or_default();
            t.push(p.position_m);
            if t.len() > TRAIL_LEN {
                t.remove(0);
            }
        }
        let pts = rerun::Points3D::new(people.iter().map(|p| p.position_m))
            .with_radii([0.08f32])
            .with_labels(people.iter().map(|p| format!("track {}", p.track_id)))
            .with_class_ids(people.iter().map(|p| p.track_id as u16));
        self.ok(self.rec.log("world/people", &pts))?;
        let strips = rerun::LineStrips3D::new(self.trails.values().cloned())
            .with_class_ids(self.trails.keys().map(|&id| id as u16));
        self.ok(self.rec.log("world/people/trails", &strips))
    }

    /// The follow target: a text log of the state and, when known, a marker at its position.
    pub fn log_follow(&self, f: &FollowMark) -> Result<()> {
        let text = match f.track_id {
            Some(id) => format!("{} (track {id})", f.status),
            None => f.status.clone(),
        };
        self.ok(self.rec.log("follow/status", &rerun::TextLog::new(text)))?;
        match f.position_m {
            Some(p) => self.ok(self.rec.log(
                "world/follow",
                &rerun::Points3D::new([p])
                    .with_radii([0.15f32])
                    .with_colors([rerun::Color::from_rgb(255, 200, 0)])
                    .with_labels([f.status.clone()]),
            )),
            None => self.ok(self.rec.log("world/follow", &rerun::Clear::flat())),
        }
    }

    /// One scalar series value, e.g. a stage time: `timings/<name>`.
    pub fn log_scalar(&self, name: &str, value: f64) -> Result<()> {
        self.ok(self
            .rec
            .log(format!("timings/{name}"), &rerun::Scalars::new([value])))
    }

    /// Flushes what is buffered (the file is complete once this returns).
    pub fn finish(self) -> Result<()> {
        self.rec.flush_blocking().map_err(|e| err(&self.target, e))
    }
}

fn pinhole(cam: &CameraModel) -> rerun::Pinhole {
    let k = &cam.intrinsics;
    rerun::Pinhole::from_focal_length_and_resolution(
        [k.fx as f32, k.fy as f32],
        [k.width as f32, k.height as f32],
    )
    .with_principal_point([k.cx as f32, k.cy as f32])
}

fn bytes_u16(v: &[u16]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Where an `.rrd` is written, for messages.
pub fn describe(target: &ViewerTarget) -> String {
    match target {
        ViewerTarget::File(p) => p.display().to_string(),
        ViewerTarget::Connect(u) => u.clone(),
        ViewerTarget::Spawn => "a spawned rerun viewer".into(),
    }
}
