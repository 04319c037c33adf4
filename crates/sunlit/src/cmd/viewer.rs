//! `sunlit run --rerun FILE.rrd | --rerun-connect URL | --rerun-spawn` (feature `rerun`): every frame's images,
//! point cloud, detections, people, tracks and follow target go to the Rerun viewer as the run goes.

use std::path::PathBuf;
use sunlit_camera::RgbdCalibration;
use sunlit_core::{BBox, Frame, Modality};
use sunlit_io::viewer::{BoxMark, FollowMark, PersonMark, Viewer, ViewerTarget};
use sunlit_pipeline::{FrameResult, Pipeline, RunError, RunStart, Sink, Summary};
use sunlit_register::{RegisterSpec, Registration, Upsample};

/// Where a run is shown.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ViewerArgs {
    /// Log the run to a Rerun `.rrd` file (open it with `rerun FILE.rrd`).
    #[arg(long, value_name = "FILE.rrd", conflicts_with_all = ["rerun_connect", "rerun_spawn"])]
    pub rerun: Option<PathBuf>,
    /// Stream the run to a running Rerun viewer at this URL (e.g. rerun+http://127.0.0.1:9876/proxy).
    #[arg(long, value_name = "URL", conflicts_with = "rerun_spawn")]
    pub rerun_connect: Option<String>,
    /// Start the Rerun viewer (`rerun` on PATH) and stream the run to it.
    #[arg(long)]
    pub rerun_spawn: bool,
}

impl ViewerArgs {
    fn target(&self) -> Option<ViewerTarget> {
        match (&self.rerun, &self.rerun_connect, self.rerun_spawn) {
            (Some(p), _, _) => Some(ViewerTarget::File(p.clone())),
            (None, Some(u), _) => Some(ViewerTarget::Connect(u.clone())),
            (None, None, true) => Some(ViewerTarget::Spawn),
            _ => None,
        }
    }
}

/// The viewer as a run's sink: opened when the run starts (it needs the calibration), when one was asked for.
pub struct ViewerSink {
    target: Option<ViewerTarget>,
    viewer: Option<RunViewer>,
}

impl ViewerSink {
    pub fn new(args: &ViewerArgs) -> Self {
        Self {
            target: args.target(),
            viewer: None,
        }
    }
}

fn sink_err(e: anyhow::Error) -> RunError {
    RunError::Sink {
        sink: "rerun viewer",
        reason: format!("{e:#}"),
    }
}

impl Sink for ViewerSink {
    fn start(&mut self, run: &RunStart<'_>) -> Result<(), RunError> {
        if let Some(t) = &self.target {
            self.viewer = Some(RunViewer::open(t, run.calibration).map_err(sink_err)?);
        }
        Ok(())
    }
    fn frame(&mut self, frame: &Frame, r: &FrameResult, _: &mut Pipeline) -> Result<(), RunError> {
        match self.viewer.as_mut() {
            Some(v) => v.log(frame, r).map_err(sink_err),
            None => Ok(()),
        }
    }
    fn finish(&mut self, _: &Summary) -> Result<(), RunError> {
        match self.viewer.take() {
            Some(v) => v.finish().map_err(sink_err),
            None => Ok(()),
        }
    }
}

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
        for (grid, camera) in [(Modality::Ir, "tof"), (Modality::Color, "color")] {
            let marks: Vec<BoxMark> = r
                .detections
                .iter()
                .filter(|d| d.modality.grid() == grid)
                .map(|d| BoxMark {
                    bbox: BBox::new(d.person[0], d.person[1], d.person[2], d.person[3]),
                    label: match (d.track_id, d.reject_reason) {
                        (_, Some(why)) => why.as_str().to_string(),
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
