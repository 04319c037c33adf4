//! The files a run writes into its output folder, as a [`Sink`]:
//!
//! | file | content |
//! |---|---|
//! | `detections.jsonl` | one [`FrameResult`] per line (every detection, kept or rejected, with the depth filter's verdict; `modality` `ir`, `color` or `depth`) |
//! | `tracks.txt` | MOTChallenge `frame,id,x,y,w,h,conf,X,Y,Z`: confirmed tracks on the run's track grid, `X,Y,Z` the torso point in the ToF camera (m; −1 when unknown) |
//! | `follow.csv` | the follow target per frame |
//! | `lighting.csv` | the colour image's lighting measure per frame with colour |
//! | `frames/NNNNNN.png` | annotated frames (every `draw_every`th) |
//! | `summary.json` | the run's [`Summary`] and the output folder |

use crate::draw;
use crate::pipeline::{FrameResult, Pipeline};
use crate::runner::{RunStart, Sink, Summary};
use crate::RunError;
use serde::Serialize;
use std::path::{Path, PathBuf};
use sunlit_core::Frame;
use sunlit_io::output::{LineWriter, OutputDir, OutputLayout};

const FOLLOW_HEADER: &str =
    "frame,timestamp_ns,status,track_id,x_m,z_m,vx_mps,vz_mps,people_in_view";
const LIGHTING_HEADER: &str = "frame,timestamp_ns,mean_luminance,exposure_ev,clipped_share,crushed_share,noise_sigma,noise_floor,glare_share,condition,weight_color,weight_ir";

/// Everything [`RunOutputs`] writes: a folder holding nothing else is an earlier run's, which a new run replaces.
pub const RUN_LAYOUT: OutputLayout<'static> = OutputLayout {
    files: &[
        "detections.jsonl",
        "tracks.txt",
        "follow.csv",
        "lighting.csv",
        "summary.json",
    ],
    folders: &[("frames", "png")],
};

/// The writers of a run's output folder, as one transaction: the folder is checked when the writers are created
/// (before any work), the files are written into a staging folder beside it, and [`Sink::finish`] moves the
/// finished folder into place — also after a stop (Ctrl-C, a frame limit), whose `summary.json` says
/// `"interrupted": true`. A run that fails leaves nothing; an earlier run's folder is replaced only when it holds
/// nothing but [`RUN_LAYOUT`]'s files (a user's file there makes the target refused). Every line is written whole.
pub struct RunOutputs {
    target: PathBuf,
    draw_every: usize,
    dir: Option<OutputDir>,
    files: Option<Files>,
}

struct Files {
    detections: LineWriter,
    tracks: LineWriter,
    follow: LineWriter,
    lighting: LineWriter,
}

impl RunOutputs {
    /// Writers into the folder `target`, with an annotated picture every `draw_every` frames (0: none). Fails
    /// now when `target` lies inside (or holds) one of `inputs`, its parent folder is missing, or it holds files
    /// another program wrote.
    pub fn create(target: &Path, inputs: &[&Path], draw_every: usize) -> Result<Self, RunError> {
        let dir = OutputDir::create_replacing(target, inputs, &RUN_LAYOUT)?;
        Ok(Self {
            target: target.to_path_buf(),
            draw_every,
            dir: Some(dir),
            files: None,
        })
    }

    /// The output folder (where it is once the run has finished).
    pub fn dir(&self) -> &Path {
        &self.target
    }

    fn out(&self) -> Result<&OutputDir, RunError> {
        self.dir.as_ref().ok_or_else(|| RunError::Sink {
            sink: "outputs",
            reason: format!("{} was already committed", self.target.display()),
        })
    }

    fn staging(&self) -> Result<&Path, RunError> {
        self.out().map(OutputDir::path)
    }
}

impl Files {
    /// Creates the files in `dir` (and `dir/frames` when `draw_every > 0`), with their headers.
    fn create(out: &OutputDir, draw_every: usize) -> Result<Self, RunError> {
        if draw_every > 0 {
            out.create_folder("frames")?;
        }
        let dir = out.path();
        let mut o = Self {
            detections: LineWriter::create(&dir.join("detections.jsonl"))?,
            tracks: LineWriter::create(&dir.join("tracks.txt"))?,
            follow: LineWriter::create(&dir.join("follow.csv"))?,
            lighting: LineWriter::create(&dir.join("lighting.csv"))?,
        };
        o.follow.line(FOLLOW_HEADER)?;
        o.lighting.line(LIGHTING_HEADER)?;
        Ok(o)
    }

    fn write(&mut self, r: &FrameResult) -> Result<(), RunError> {
        let json = serde_json::to_string(r).map_err(|e| RunError::Sink {
            sink: "detections.jsonl",
            reason: e.to_string(),
        })?;
        self.detections.line(&json)?;
        for t in &r.tracks {
            let [x, y, w, h] = t.bbox;
            let (cx, cy, cz) = t
                .camera_m
                .map(|p| (p[0], p[1], p[2]))
                .unwrap_or((-1.0, -1.0, -1.0));
            self.tracks.line(&format!(
                "{},{},{x:.2},{y:.2},{w:.2},{h:.2},{:.4},{cx:.3},{cy:.3},{cz:.3}",
                r.frame, t.id, t.score
            ))?;
        }
        let f = &r.follow;
        let opt = |v: Option<f64>| v.map(|x| format!("{x:.3}")).unwrap_or_default();
        self.follow.line(&format!(
            "{},{},{},{},{},{},{},{},{}",
            r.frame,
            r.timestamp_ns,
            f.status.as_str(),
            f.track_id.map(|i| i.to_string()).unwrap_or_default(),
            opt(f.position_m.map(|p| p[0])),
            opt(f.position_m.map(|p| p[1])),
            opt(f.velocity_mps.map(|v| v[0])),
            opt(f.velocity_mps.map(|v| v[1])),
            f.people_in_view
        ))?;
        if let Some(l) = &r.lighting {
            let s = &l.stats;
            self.lighting.line(&format!(
                "{},{},{:.2},{:.3},{:.4},{:.4},{:.3},{:.3},{:.4},{},{:.2},{:.2}",
                r.frame,
                r.timestamp_ns,
                s.mean_luminance,
                s.exposure_ev,
                s.clipped_share,
                s.crushed_share,
                s.noise_sigma,
                s.noise_floor,
                s.glare_share,
                l.condition.name(),
                l.weights.color,
                l.weights.ir
            ))?;
        }
        Ok(())
    }

    fn finish(self) -> Result<(), RunError> {
        for w in [self.detections, self.tracks, self.follow, self.lighting] {
            w.finish()?;
        }
        Ok(())
    }
}

/// `summary.json`: the summary and where the outputs are.
#[derive(Serialize)]
struct SummaryFile<'a> {
    #[serde(flatten)]
    summary: &'a Summary,
    out: &'a Path,
}

impl Sink for RunOutputs {
    fn start(&mut self, _run: &RunStart<'_>) -> Result<(), RunError> {
        self.files = Some(Files::create(self.out()?, self.draw_every)?);
        Ok(())
    }

    fn frame(
        &mut self,
        frame: &Frame,
        r: &FrameResult,
        pipeline: &mut Pipeline,
    ) -> Result<(), RunError> {
        if let Some(f) = self.files.as_mut() {
            f.write(r)?;
        }
        if self.draw_every > 0 && (r.frame - 1).is_multiple_of(self.draw_every) {
            if let Some(img) = draw::annotate(frame, r, pipeline) {
                let path = self
                    .staging()?
                    .join("frames")
                    .join(format!("{:06}.png", r.frame));
                sunlit_io::image_io::write_png(&path, &img)?;
            }
        }
        Ok(())
    }

    fn finish(&mut self, summary: &Summary) -> Result<(), RunError> {
        if let Some(f) = self.files.take() {
            f.finish()?;
        }
        let json = serde_json::to_string_pretty(&SummaryFile {
            summary,
            out: &self.target,
        })
        .map_err(|e| RunError::output(self.target.join("summary.json"), e.into()))?;
        sunlit_io::image_io::write_atomic(&self.staging()?.join("summary.json"), json.as_bytes())?;
        if let Some(dir) = self.dir.take() {
            dir.commit()?;
        }
        Ok(())
    }
}
