//! Sunlit's outputs on ROS 2, as a sink of the run loop: people, tracks and the follow target with every frame;
//! registered depth and the point cloud (optional) on a thread of their own.

use super::run::RunArgs;
use super::{publish_err, topic};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use sunlit_camera::{CameraModel, RgbdCalibration};
use sunlit_core::{DepthMm, Frame, Image, Ir16, Rgb8};
use sunlit_hog::{ir_to_gray8, IrMapping};
use sunlit_io::ros;
use sunlit_io::ros2::camera::OpticalFrames;
use sunlit_io::ros2::msg;
use sunlit_io::ros2::{output_qos, PersonBox, Publisher, Ros2Node, TrackMark};
use sunlit_pipeline::{DetectionModality, FrameResult, Pipeline, RunError, RunStart, Sink};
use sunlit_register::{ColorOnDepth, RegisterSpec, Registration, Upsample};

fn sink_err(e: anyhow::Error) -> RunError {
    RunError::Sink {
        sink: "ROS 2 publisher",
        reason: format!("{e:#}"),
    }
}

/// The per-frame outputs.
struct Outputs {
    det: Publisher<msg::Detection2DArray>,
    people: Publisher<msg::PoseArray>,
    markers: Publisher<msg::MarkerArray>,
    target: Publisher<msg::PointStamped>,
    state: Publisher<msg::StringMsg>,
}

impl Outputs {
    fn new(node: &mut Ros2Node, ns: &str) -> anyhow::Result<Self> {
        Ok(Self {
            det: node.publisher(
                &topic(ns, "detections"),
                "vision_msgs",
                "Detection2DArray",
                output_qos(),
            )?,
            people: node.publisher(
                &topic(ns, "people"),
                "geometry_msgs",
                "PoseArray",
                output_qos(),
            )?,
            markers: node.publisher(
                &topic(ns, "tracks/markers"),
                "visualization_msgs",
                "MarkerArray",
                output_qos(),
            )?,
            target: node.publisher(
                &topic(ns, "follow/target"),
                "geometry_msgs",
                "PointStamped",
                output_qos(),
            )?,
            state: node.publisher(
                &topic(ns, "follow/state"),
                "std_msgs",
                "String",
                output_qos(),
            )?,
        })
    }

    fn publish(&self, r: &FrameResult, frames: &OpticalFrames) -> anyhow::Result<()> {
        let stamp = r.timestamp_ns;
        let tracked: std::collections::BTreeMap<u64, [f64; 3]> = r
            .tracks
            .iter()
            .filter_map(|t| t.camera_m.map(|p| (t.id, p)))
            .collect();
        let boxes: Vec<PersonBox> = r
            .detections
            .iter()
            .filter(|d| d.kept)
            .map(|d| PersonBox {
                frame_id: if d.modality == DetectionModality::Color {
                    &frames.color
                } else {
                    &frames.depth
                },
                bbox: d.person,
                score: d.score,
                track_id: d.track_id,
                position_m: d.track_id.and_then(|id| tracked.get(&id).copied()),
            })
            .collect();
        self.det
            .publish(msg::Detection2DArray::people(stamp, &frames.depth, &boxes))
            .map_err(publish_err)?;
        self.people
            .publish(msg::PoseArray::points(
                stamp,
                &frames.depth,
                tracked.values().copied(),
            ))
            .map_err(publish_err)?;
        let marks: Vec<TrackMark> = tracked
            .iter()
            .map(|(&id, &p)| TrackMark {
                id,
                position_m: p,
                target: r.follow.track_id == Some(id),
            })
            .collect();
        self.markers
            .publish(msg::MarkerArray::tracks(stamp, &frames.depth, &marks))
            .map_err(publish_err)?;
        let f = &r.follow;
        if let Some(g) = f.position_m {
            self.target
                .publish(msg::PointStamped::on_ground(stamp, g))
                .map_err(publish_err)?;
        }
        self.state
            .publish(msg::StringMsg {
                data: serde_json::json!({
                    "stamp_ns": stamp,
                    "status": f.status.as_str(),
                    "track_id": f.track_id,
                    "people_in_view": f.people_in_view,
                })
                .to_string(),
            })
            .map_err(publish_err)?;
        Ok(())
    }
}

/// One frame's inputs of the optional outputs, handed to their publishing thread.
struct ExtrasJob {
    stamp: u64,
    depth_frame: String,
    color_frame: String,
    /// The depth registered onto the colour camera at the detection size, and that camera.
    registered: Option<(Image<DepthMm>, CameraModel)>,
    cloud: Option<CloudJob>,
}

struct CloudJob {
    stride: usize,
    calib: RgbdCalibration,
    ir_mapping: IrMapping,
    depth: Image<DepthMm>,
    ir: Option<Image<Ir16>>,
    color: Option<Image<Rgb8>>,
}

/// The optional outputs (registered depth, point cloud), built and published on a thread of their own so the
/// people outputs never wait for a 3 MB cloud; a frame arriving while the previous one is still being sent is
/// skipped for them (counted).
struct Extras {
    tx: Option<std::sync::mpsc::SyncSender<ExtrasJob>>,
    registered: bool,
    cloud: bool,
    cloud_stride: usize,
}

type RegisteredPubs = (Publisher<msg::Image>, Publisher<msg::CameraInfo>);

impl Extras {
    fn new(node: &mut Ros2Node, a: &RunArgs) -> anyhow::Result<Self> {
        let ns = &a.common.namespace;
        let registered: Option<RegisteredPubs> = if a.publish_registered_depth {
            Some((
                node.publisher(
                    &topic(ns, "registered/image_depth"),
                    "sensor_msgs",
                    "Image",
                    output_qos(),
                )?,
                node.publisher(
                    &topic(ns, "registered/camera_info"),
                    "sensor_msgs",
                    "CameraInfo",
                    output_qos(),
                )?,
            ))
        } else {
            None
        };
        let cloud: Option<Publisher<msg::PointCloud2>> = if a.publish_cloud {
            Some(node.publisher(
                &topic(ns, "cloud"),
                "sensor_msgs",
                "PointCloud2",
                output_qos(),
            )?)
        } else {
            None
        };
        let (want_registered, want_cloud) = (registered.is_some(), cloud.is_some());
        if !want_registered && !want_cloud {
            return Ok(Self {
                tx: None,
                registered: false,
                cloud: false,
                cloud_stride: 1,
            });
        }
        let (tx, rx) = std::sync::mpsc::sync_channel::<ExtrasJob>(1);
        std::thread::Builder::new()
            .name("sunlit-extras".into())
            .spawn(move || {
                let mut reg: Option<Registration> = None;
                let mut warned = false;
                for job in rx {
                    if let Err(e) =
                        publish_extras(&job, registered.as_ref(), cloud.as_ref(), &mut reg)
                    {
                        if !warned {
                            eprintln!("warning: registered depth / cloud not published: {e}");
                            warned = true;
                        }
                    }
                }
            })?;
        Ok(Self {
            tx: Some(tx),
            registered: want_registered,
            cloud: want_cloud,
            cloud_stride: a.cloud_stride as usize,
        })
    }

    /// Hands this frame to the publishing thread; `false` when it was still busy (the frame is skipped for them).
    fn send(
        &self,
        pipeline: &mut Pipeline,
        frame: &Frame,
        frames: &OpticalFrames,
    ) -> anyhow::Result<bool> {
        let Some(tx) = &self.tx else { return Ok(true) };
        let registered = if self.registered {
            let cam = *pipeline.color_detect_camera();
            pipeline.registered_depth()?.map(|r| (r.clone(), cam))
        } else {
            None
        };
        let cloud = match (self.cloud, pipeline.depth()) {
            (true, Some(d)) => Some(CloudJob {
                stride: self.cloud_stride,
                calib: *pipeline.calibration(),
                ir_mapping: pipeline.spec().ir_mapping,
                depth: d.clone(),
                ir: frame.ir.clone(),
                color: frame.color.clone(),
            }),
            _ => None,
        };
        let job = ExtrasJob {
            stamp: frame.timestamp_ns,
            depth_frame: frames.depth.clone(),
            color_frame: frames.color.clone(),
            registered,
            cloud,
        };
        match tx.try_send(job) {
            Ok(()) => Ok(true),
            Err(std::sync::mpsc::TrySendError::Full(_)) => Ok(false),
            Err(std::sync::mpsc::TrySendError::Disconnected(_)) => {
                anyhow::bail!("the registered depth / cloud thread ended")
            }
        }
    }
}

fn publish_extras(
    job: &ExtrasJob,
    registered: Option<&RegisteredPubs>,
    cloud: Option<&Publisher<msg::PointCloud2>>,
    reg: &mut Option<Registration>,
) -> anyhow::Result<()> {
    let h = |f: &str| ros::Header {
        stamp: ros::Time::from_ns(job.stamp),
        frame_id: f.into(),
        seq: 0,
    };
    if let (Some((img, info)), Some((r, cam))) = (registered, &job.registered) {
        img.publish(msg::Image::from_image_msg(ros::image_from_u16(
            r,
            h(&job.color_frame),
        )))
        .map_err(publish_err)?;
        info.publish(msg::CameraInfo::from_msg(&ros::camera_info_msg(
            cam,
            h(&job.color_frame),
        )))
        .map_err(publish_err)?;
    }
    let (Some(p), Some(c)) = (cloud, &job.cloud) else {
        return Ok(());
    };
    if reg.is_none() {
        *reg = Some(Registration::new(
            &c.calib,
            RegisterSpec::with_upsample(Upsample::Nearest),
        )?);
    }
    let Some(reg) = reg.as_mut() else {
        return Ok(());
    };
    let ck = c.calib.color.intrinsics;
    let colors = match (&c.color, &c.ir) {
        (Some(col), _) if col.size() == (ck.width, ck.height) => {
            Some(reg.color_on_depth(&c.depth, col)?)
        }
        (_, Some(ir)) if ir.size() == c.depth.size() => {
            // no colour: IR as grey, as the IR detector sees it
            let g = ir_to_gray8(ir, &c.ir_mapping);
            let rgb: Vec<u8> = g.as_slice().iter().flat_map(|&v| [v, v, v]).collect();
            Some(ColorOnDepth {
                color: Image::from_vec(ir.width(), ir.height(), rgb)?,
                valid: Image::filled(ir.width(), ir.height(), 255),
            })
        }
        _ => None,
    };
    let points = if c.stride > 1 {
        // pixels off the stride grid read as "no measurement", which the cloud skips
        let (w, st) = (c.depth.width(), c.stride);
        let mut d = c.depth.clone();
        for (i, v) in d.as_mut_slice().iter_mut().enumerate() {
            if (i % w) % st != 0 || (i / w) % st != 0 {
                *v = 0;
            }
        }
        reg.point_cloud(&d, colors.as_ref())?
    } else {
        reg.point_cloud(&c.depth, colors.as_ref())?
    };
    p.publish(msg::PointCloud2::from_msg(ros::point_cloud2_msg(
        &points,
        h(&job.depth_frame),
    )))
    .map_err(publish_err)?;
    Ok(())
}

/// The publisher sink: every frame's outputs, in the optical frames of the images they came from.
pub struct Publish {
    outputs: Outputs,
    extras: Extras,
    frames: Arc<Mutex<OpticalFrames>>,
    extras_skipped: Arc<AtomicUsize>,
    calibration_from: Option<String>,
}

impl Publish {
    /// Publishers under the node's namespace; `frames` the optical frames of the stream's last frame;
    /// `extras_skipped` counts frames the optional outputs were too busy for.
    pub fn new(
        node: &mut Ros2Node,
        a: &RunArgs,
        frames: Arc<Mutex<OpticalFrames>>,
        extras_skipped: Arc<AtomicUsize>,
    ) -> anyhow::Result<Self> {
        Ok(Self {
            outputs: Outputs::new(node, &a.common.namespace)?,
            extras: Extras::new(node, a)?,
            frames,
            extras_skipped,
            calibration_from: a.calib.is_none().then(|| "camera_info + /tf_static".into()),
        })
    }
}

impl Sink for Publish {
    fn start(&mut self, _: &RunStart<'_>) -> Result<(), RunError> {
        if let Some(c) = &self.calibration_from {
            eprintln!("calibration from {c}");
        }
        Ok(())
    }

    fn frame(
        &mut self,
        frame: &Frame,
        r: &FrameResult,
        pipeline: &mut Pipeline,
    ) -> Result<(), RunError> {
        let frames = self.frames.lock().map(|f| f.clone()).unwrap_or_default();
        self.outputs.publish(r, &frames).map_err(sink_err)?;
        if !self
            .extras
            .send(pipeline, frame, &frames)
            .map_err(sink_err)?
        {
            self.extras_skipped.fetch_add(1, Ordering::Relaxed);
        }
        Ok(())
    }
}
