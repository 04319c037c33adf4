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
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use sunlit_core::Frame;

fn create_dir(dir: &Path) -> Result<(), RunError> {
    std::fs::create_dir_all(dir).map_err(|e| RunError::output(dir, e))
}

fn create_file(path: &Path) -> Result<BufWriter<File>, RunError> {
    File::create(path)
        .map(BufWriter::new)
        .map_err(|e| RunError::output(path, e))
}

const FOLLOW_HEADER: &str =
    "frame,timestamp_ns,status,track_id,x_m,z_m,vx_mps,vz_mps,people_in_view";
const LIGHTING_HEADER: &str = "frame,timestamp_ns,mean_luminance,exposure_ev,clipped_share,crushed_share,noise_sigma,noise_floor,glare_share,condition,weight_color,weight_ir";

/// The writers of a run's output folder. Nothing is created before the run starts (its pipeline is built), so a
/// run that cannot start leaves no files.
pub struct RunOutputs {
    dir: PathBuf,
    draw_every: usize,
    files: Option<Files>,
}

struct Files {
    detections: BufWriter<File>,
    tracks: BufWriter<File>,
    follow: BufWriter<File>,
    lighting: BufWriter<File>,
}

impl RunOutputs {
    /// Writers into `dir`, with an annotated picture every `draw_every` frames (0: none).
    pub fn new(dir: &Path, draw_every: usize) -> Self {
        Self {
            dir: dir.to_path_buf(),
            draw_every,
            files: None,
        }
    }

    /// The output folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

impl Files {
    /// Creates `dir` (and `dir/frames` when `draw_every > 0`) and the files, with their headers.
    fn create(dir: &Path, draw_every: usize) -> Result<Self, RunError> {
        create_dir(dir)?;
        if draw_every > 0 {
            create_dir(&dir.join("frames"))?;
        }
        let mut o = Self {
            detections: create_file(&dir.join("detections.jsonl"))?,
            tracks: create_file(&dir.join("tracks.txt"))?,
            follow: create_file(&dir.join("follow.csv"))?,
            lighting: create_file(&dir.join("lighting.csv"))?,
        };
        let (f, l) = (dir.join("follow.csv"), dir.join("lighting.csv"));
        writeln!(o.follow, "{FOLLOW_HEADER}").map_err(|e| RunError::output(&f, e))?;
        writeln!(o.lighting, "{LIGHTING_HEADER}").map_err(|e| RunError::output(&l, e))?;
        Ok(o)
    }

    fn write(&mut self, r: &FrameResult) -> std::io::Result<()> {
        serde_json::to_writer(&mut self.detections, r)?;
        writeln!(self.detections)?;
        for t in &r.tracks {
            let [x, y, w, h] = t.bbox;
            let (cx, cy, cz) = t
                .camera_m
                .map(|p| (p[0], p[1], p[2]))
                .unwrap_or((-1.0, -1.0, -1.0));
            writeln!(
                self.tracks,
                "{},{},{x:.2},{y:.2},{w:.2},{h:.2},{:.4},{cx:.3},{cy:.3},{cz:.3}",
                r.frame, t.id, t.score
            )?;
        }
        let f = &r.follow;
        let opt = |v: Option<f64>| v.map(|x| format!("{x:.3}")).unwrap_or_default();
        writeln!(
            self.follow,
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
        )?;
        if let Some(l) = &r.lighting {
            let s = &l.stats;
            writeln!(
                self.lighting,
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
            )?;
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
        self.files = Some(Files::create(&self.dir, self.draw_every)?);
        Ok(())
    }

    fn frame(
        &mut self,
        frame: &Frame,
        r: &FrameResult,
        pipeline: &mut Pipeline,
    ) -> Result<(), RunError> {
        if let Some(f) = self.files.as_mut() {
            f.write(r).map_err(|e| RunError::output(&self.dir, e))?;
        }
        if self.draw_every > 0 && (r.frame - 1).is_multiple_of(self.draw_every) {
            if let Some(img) = draw::annotate(frame, r, pipeline) {
                sunlit_io::image_io::write_png(
                    &self.dir.join("frames").join(format!("{:06}.png", r.frame)),
                    &img,
                )?;
            }
        }
        Ok(())
    }

    fn finish(&mut self, summary: &Summary) -> Result<(), RunError> {
        if let Some(f) = self.files.as_mut() {
            for (w, name) in [
                (&mut f.detections, "detections.jsonl"),
                (&mut f.tracks, "tracks.txt"),
                (&mut f.follow, "follow.csv"),
                (&mut f.lighting, "lighting.csv"),
            ] {
                w.flush()
                    .map_err(|e| RunError::output(self.dir.join(name), e))?;
            }
        }
        let json = serde_json::to_string_pretty(&SummaryFile {
            summary,
            out: &self.dir,
        })
        .map_err(|e| RunError::output(self.dir.join("summary.json"), e.into()))?;
        sunlit_io::image_io::write_atomic(&self.dir.join("summary.json"), json.as_bytes())?;
        Ok(())
    }
}
