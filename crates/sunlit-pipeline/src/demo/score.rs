//! Scoring a run on the demo recording against its generated ground truth, as a [`Sink`].

use super::Segment;
use crate::options::TrackGrid;
use crate::pipeline::{DetectionModality, FrameResult, Pipeline};
use crate::runner::Sink;
use crate::RunError;
use crate::RunSpec;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;
use sunlit_core::{BBox, Frame, Modality};
use sunlit_eval::annotations::{GroundTruth, GtFrame, PredBox};
use sunlit_eval::matching::{match_frame, MatchSpec};
use sunlit_eval::mot::{evaluate_tracks, TrackBox};

/// Detection figures of one run on one grid (IoU ≥ 0.5 on the person box).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct DetectionScore {
    /// Kept detections / (kept detections + false ones).
    pub precision: f64,
    /// People found by kept detections / people.
    pub recall: f64,
    /// Harmonic mean of precision and recall.
    pub f1: f64,
    /// People found by kept detections.
    pub tp: usize,
    /// Kept detections of no person (a poster, nothing).
    pub fp: usize,
    /// People no kept detection found.
    #[serde(rename = "fn")]
    pub fn_: usize,
    /// Frames scored (colour: the frames with a colour image).
    pub frames: usize,
    /// Detections of this detector in those frames, kept or not.
    pub detections: usize,
    /// People found by any detection, kept or not.
    pub people_detected: usize,
    /// People found by a kept detection.
    pub people_kept: usize,
    /// Posters some detection fired on.
    pub posters_detected: usize,
    /// Of those, detections the depth filter rejected.
    pub posters_rejected: usize,
}

/// Tracking figures of one run on its track grid.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct TrackingScore {
    /// CLEAR-MOT accuracy.
    pub mota: f64,
    /// CLEAR-MOT precision (1 − IoU of matches).
    pub motp: f64,
    /// Identity F1.
    pub idf1: f64,
    /// Identity switches.
    pub id_switches: usize,
    /// Track boxes of nobody.
    pub false_positives: usize,
    /// People no track covered.
    pub misses: usize,
    /// Frames in which a target was followed.
    pub follow_frames: usize,
    /// Of those, frames in which the followed track was on the worker (ground-truth id 1, IoU ≥ 0.5).
    pub follow_on_worker: usize,
}

/// How the follow target did in one segment of the demo's timeline.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SegmentScore {
    /// Frames of the segment the run processed.
    pub frames: usize,
    /// Of those, frames in which a target was followed (seen this frame).
    pub follow_frames: usize,
    /// Of those, frames in which the followed track was on the worker: its box overlaps the worker's whole-body
    /// box on the track grid with IoU ≥ 0.5 (the worker's box counts even where the image cuts it).
    pub on_worker: usize,
    /// `on_worker / frames`.
    pub on_worker_share: f64,
}

#[derive(Default)]
struct Counts {
    tp: usize,
    fp: usize,
    fn_: usize,
    frames: usize,
    detections: usize,
    people_found: usize,
    people_kept: usize,
    posters_found: usize,
    posters_rejected: usize,
}

impl Counts {
    fn score(&self) -> DetectionScore {
        let p = self.tp as f64 / (self.tp + self.fp).max(1) as f64;
        let r = self.tp as f64 / (self.tp + self.fn_).max(1) as f64;
        DetectionScore {
            precision: p,
            recall: r,
            f1: if p + r > 0.0 {
                2.0 * p * r / (p + r)
            } else {
                0.0
            },
            tp: self.tp,
            fp: self.fp,
            fn_: self.fn_,
            frames: self.frames,
            detections: self.detections,
            people_detected: self.people_found,
            people_kept: self.people_kept,
            posters_detected: self.posters_found,
            posters_rejected: self.posters_rejected,
        }
    }
}

/// People and posters of one detector's grid.
struct Grid {
    modality: DetectionModality,
    people: GroundTruth,
    posters: GroundTruth,
    counts: Counts,
}

/// Scores one run on the demo recording as it goes: detections of each detector the run uses (depth detections
/// on the depth grid), tracks on the run's track grid, and the follow target per [`Segment`] of the timeline.
/// Colour is scored only on frames with a colour image.
pub struct DemoScorer {
    grids: Vec<Grid>,
    track_gt: Vec<TrackBox>,
    /// The worker's boxes on the track grid, in every frame (also where less than half is visible).
    worker: Vec<TrackBox>,
    /// The segment of each ToF frame (1-based), from `segments.csv`.
    segments: BTreeMap<u64, Segment>,
    track_grid: Modality,
    hyp: Vec<TrackBox>,
    processed: Vec<u64>,
    following: Vec<(u64, u64)>,
    follow_frames: usize,
    spec: MatchSpec,
}

fn frame_of(gt: &GroundTruth, frame: u64) -> Option<&GtFrame> {
    gt.frames.iter().find(|f| f.frame == Some(frame))
}

fn pred(d: &crate::pipeline::DetectionRecord) -> PredBox {
    let b = |a: [f64; 4]| BBox::new(a[0], a[1], a[2], a[3]);
    PredBox {
        window: b(d.window),
        bbox: b(d.person),
        score: d.score,
        track_id: None,
    }
}

impl DemoScorer {
    /// A scorer for a run of `spec` on the demo recording in `recording` (reads its `gt_*.txt`,
    /// `posters_*.txt` and `segments.csv`).
    pub fn new(recording: &Path, spec: &RunSpec) -> Result<Self, RunError> {
        let modality = spec.pipeline.modality;
        let read = |name: &str| sunlit_io::annotations::read_ground_truth(&recording.join(name));
        let mut grids = Vec::new();
        for (m, used, name) in [
            (DetectionModality::Ir, modality.uses_ir(), "ir"),
            (DetectionModality::Color, modality.uses_color(), "color"),
            (
                DetectionModality::Depth,
                spec.pipeline.depth.is_some(),
                "ir",
            ),
        ] {
            if used {
                grids.push(Grid {
                    modality: m,
                    people: read(&format!("gt_{name}.txt"))?,
                    posters: read(&format!("posters_{name}.txt"))?,
                    counts: Counts::default(),
                });
            }
        }
        let track_grid = match modality.track_grid() {
            TrackGrid::Depth => Modality::Ir,
            TrackGrid::Color => Modality::Color,
        };
        let track_gt_file = match track_grid {
            Modality::Ir => "gt_ir.txt",
            Modality::Color => "gt_color.txt",
        };
        let gt = read(track_gt_file)?;
        let worker = gt
            .frames
            .iter()
            .flat_map(|f| {
                f.boxes
                    .iter()
                    .filter(|b| b.id == Some(WORKER_ID))
                    .map(move |b| TrackBox {
                        frame: f.frame.unwrap_or(0),
                        id: WORKER_ID,
                        bbox: b.bbox,
                    })
            })
            .collect();
        let segments = read_segments(&recording.join("segments.csv"))?;
        let track_gt = gt
            .frames
            .iter()
            .flat_map(|f| {
                f.boxes.iter().filter(|b| !b.ignore).map(move |b| TrackBox {
                    frame: f.frame.unwrap_or(0),
                    id: b.id.unwrap_or(0),
                    bbox: b.bbox,
                })
            })
            .collect();
        Ok(Self {
            grids,
            track_gt,
            worker,
            segments,
            track_grid,
            hyp: Vec::new(),
            processed: Vec::new(),
            following: Vec::new(),
            follow_frames: 0,
            spec: MatchSpec::default(),
        })
    }

    /// Detection figures per detector the run used (`ir`, `color`, `depth`).
    pub fn detection_scores(&self) -> Vec<(DetectionModality, DetectionScore)> {
        self.grids
            .iter()
            .map(|g| (g.modality, g.counts.score()))
            .collect()
    }

    /// The grid the tracks were scored on.
    pub fn track_grid(&self) -> Modality {
        self.track_grid
    }

    /// Tracking figures on the run's track grid, over the frames the run processed.
    pub fn tracking_score(&self) -> TrackingScore {
        let gt: Vec<TrackBox> = self
            .track_gt
            .iter()
            .filter(|b| self.processed.binary_search(&b.frame).is_ok())
            .copied()
            .collect();
        let m = evaluate_tracks(&gt, &self.hyp, 0.5);
        let on_worker = self
            .following
            .iter()
            .filter(|&&(frame, id)| {
                let t = self.hyp.iter().find(|h| h.frame == frame && h.id == id);
                let w = gt.iter().find(|g| g.frame == frame && g.id == WORKER_ID);
                matches!((t, w), (Some(t), Some(w)) if t.bbox.iou(&w.bbox) >= 0.5)
            })
            .count();
        TrackingScore {
            mota: m.mota,
            motp: m.motp,
            idf1: m.idf1,
            id_switches: m.id_switches,
            false_positives: m.num_false_positives,
            misses: m.num_misses,
            follow_frames: self.follow_frames,
            follow_on_worker: on_worker,
        }
    }
}

impl DemoScorer {
    /// The follow target per segment of the timeline (segments the run processed frames of), in timeline order.
    pub fn segment_scores(&self) -> Vec<(Segment, SegmentScore)> {
        let mut by: BTreeMap<Segment, SegmentScore> = BTreeMap::new();
        for f in &self.processed {
            if let Some(g) = self.segments.get(f) {
                by.entry(*g).or_default().frames += 1;
            }
        }
        for &(frame, id) in &self.following {
            let Some(g) = self.segments.get(&frame) else {
                continue;
            };
            let e = by.entry(*g).or_default();
            e.follow_frames += 1;
            let t = self.hyp.iter().find(|h| h.frame == frame && h.id == id);
            let w = self.worker.iter().find(|w| w.frame == frame);
            if matches!((t, w), (Some(t), Some(w)) if t.bbox.iou(&w.bbox) >= 0.5) {
                e.on_worker += 1;
            }
        }
        by.into_iter()
            .map(|(g, mut s)| {
                s.on_worker_share = s.on_worker as f64 / s.frames.max(1) as f64;
                (g, s)
            })
            .collect()
    }
}

/// The ground-truth id of the worker the robot follows.
const WORKER_ID: u64 = 1;

/// `segments.csv` (`frame,segment` per ToF frame, 1-based); a recording without one has no segments.
fn read_segments(path: &Path) -> Result<BTreeMap<u64, Segment>, RunError> {
    let mut out = BTreeMap::new();
    if !path.exists() {
        return Ok(out);
    }
    let text = sunlit_io::files::read_text(path)?;
    for (k, line) in text.lines().enumerate().skip(1) {
        let bad = || RunError::Option {
            option: "segments.csv",
            reason: format!(
                "{}: line {}: `{line}` is not FRAME,SEGMENT",
                path.display(),
                k + 1
            ),
        };
        let (f, g) = line.split_once(',').ok_or_else(bad)?;
        let frame = f.trim().parse::<u64>().map_err(|_| bad())?;
        out.insert(frame, Segment::from_name(g.trim()).ok_or_else(bad)?);
    }
    Ok(out)
}

impl Sink for DemoScorer {
    fn frame(&mut self, _: &Frame, r: &FrameResult, _: &mut Pipeline) -> Result<(), RunError> {
        let frame = r.frame as u64;
        for g in &mut self.grids {
            // colour runs only on frames with a colour image: the others are not scored for colour
            if g.modality == DetectionModality::Color && r.lighting.is_none() {
                continue;
            }
            let dets: Vec<_> = r
                .detections
                .iter()
                .filter(|d| d.modality == g.modality)
                .collect();
            let all: Vec<PredBox> = dets.iter().map(|d| pred(d)).collect();
            let kept: Vec<PredBox> = dets.iter().filter(|d| d.kept).map(|d| pred(d)).collect();
            let c = &mut g.counts;
            c.frames += 1;
            c.detections += dets.len();
            match frame_of(&g.people, frame) {
                Some(gt) => {
                    let m = match_frame(gt, &kept, &self.spec);
                    c.tp += m.tp;
                    c.fn_ += m.fn_;
                    // a kept detection on a poster or on nothing is false; on a hidden person it is ignored
                    c.fp += m.fp;
                    c.people_found += match_frame(gt, &all, &self.spec).tp;
                    c.people_kept += m.tp;
                }
                None => c.fp += kept.len(),
            }
            if let Some(p) = frame_of(&g.posters, frame) {
                let m = match_frame(p, &all, &self.spec);
                for (k, gi) in m.gt_of.iter().enumerate() {
                    if gi.is_some() {
                        c.posters_found += 1;
                        if !dets[k].kept {
                            c.posters_rejected += 1;
                        }
                    }
                }
            }
        }
        self.processed.push(frame);
        self.hyp.extend(r.tracks.iter().map(|t| TrackBox {
            frame,
            id: t.id,
            bbox: BBox::new(t.bbox[0], t.bbox[1], t.bbox[2], t.bbox[3]),
        }));
        if r.follow.status == sunlit_people::FollowStatus::Following {
            self.follow_frames += 1;
            if let Some(id) = r.follow.track_id {
                self.following.push((frame, id));
            }
        }
        Ok(())
    }
}
