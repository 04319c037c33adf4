//! `sunlit run --rerun FILE.rrd | --rerun-connect URL | --rerun-spawn` (feature `rerun`): every frame's images,
//! point cloud, detections, people, tracks and follow target go to the Rerun viewer as the run goes.

use sunlit::pipeline::FrameResult;
use sunlit_camera::RgbdCalibration;
use sunlit_core::{BBox, Frame, Modality};
use sunlit_io::viewer::{BoxMark, FollowMark, PersonMark, Viewer, ViewerTarget};
use sunlit_register::{RegisterSpec, Registration, Upsample};

/// The viewer of one run, with the registration that colours its point cloud.
pub struct RunViewer {
    viewer: Viewer,
    registration: Option<Registration>,
}

impl RunViewer {
    pub fn open(target: &ViewerTarget, calib: &RgbdCalibration) -> anyhow::Result<Self> {
        let viewer = Viewer::open("sunlit", target)?;
        viewer.log_cameras(&calib.depth, Some((&calib.color, &calib.color_from_depth)))?;
        let registration =
            Registration::new(calib, RegisterSpec::with_upsample(Upsample::None)).ok();
        Ok(Self {
            viewer,
            registration,
        })
    }

    /// Logs one processed frame; `track_grid` is the grid the tracks' boxes are on ("depth" or "color").
    pub fn log(&mut self, frame: &Frame, r: &FrameResult) -> anyhow::Result<()> {
        let v = &mut self.viewer;
        v.set_frame(r.frame, r.timestamp_ns);
        v.log_frame(frame)?;
        if let (Some(reg), Some(depth)) = (self.registration.as_mut(), frame.depth_mm.as_ref()) {
            let colors = frame
                .color
                .as_ref()
                .and_then(|c| reg.color_on_depth(depth, c).ok());
            if let Ok(cloud) = reg.point_cloud(depth, colors.as_ref()) {
                v.log_cloud(&cloud.points, cloud.colors.as_deref())?;
            }
        }
        for (modality, camera) in [(Modality::Ir, "tof"), (Modality::Color, "color")] {
            let marks: Vec<BoxMark> = r
                .detections
                .iter()
                .filter(|d| d.modality == modality)
                .map(|d| BoxMark {
                    bbox: BBox::new(d.person[0], d.person[1], d.person[2], d.person[3]),
                    label: match (d.track_id, d.reject_reason) {
                        (_, Some(why)) => why.to_string(),
                        (Some(id), None) => format!("track {id} {:.2}", d.score),
                        (None, None) => format!("{:.2}", d.score),
                    },
                    kept: d.kept,
                })
                .collect();
            v.log_detections(camera, &marks)?;
        }
        let people: Vec<PersonMark> = r
            .tracks
            .iter()
            .filter_map(|t| {
                t.camera_m.map(|p| PersonMark {
                    track_id: t.id,
                    position_m: p.map(|c| c as f32),
                })
            })
            .collect();
        v.log_people(&people)?;
        let target = r.follow.track_id.and_then(|id| {
            r.tracks
                .iter()
                .find(|t| t.id == id)
                .and_then(|t| t.camera_m)
        });
        v.log_follow(&FollowMark {
            status: r.follow.status.as_str().to_string(),
            track_id: r.follow.track_id,
            position_m: target.map(|p| p.map(|c| c as f32)),
        })?;
        let t = &r.timings_ms;
        for (name, ms) in [
            ("ir_detect", t.ir_detect),
            ("color_detect", t.color_detect),
            ("color_register", t.color_register),
            ("people", t.people),
        ] {
            v.log_scalar(name, ms)?;
        }
        Ok(())
    }

    pub fn finish(self) -> anyhow::Result<()> {
        Ok(self.viewer.finish()?)
    }
}
