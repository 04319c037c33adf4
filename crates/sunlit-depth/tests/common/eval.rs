//! Scoring depth people detectors on generated ToF scenes: matching on the ground, tallies by range band and
//! visibility. Shared by the tests and `examples/depth_eval.rs`.
#![allow(dead_code)]

use sunlit_camera::{CameraModel, Distortion, Intrinsics};
use sunlit_core::assign;
use sunlit_depth::{DepthCandidate, DepthDetector};
use sunlit_people::GroundPlane;
use sunlit_register::tof::scenes::{generate, Generated, Situation};
use sunlit_register::tof::{render_tof, PersonTruth, TofFrame, Visibility};

/// A Kinect v2 depth camera (512x424, fx = fy = 365, a typical IR lens).
pub fn kinect2() -> CameraModel {
    CameraModel::new(
        Intrinsics::new(512, 424, 365.0, 365.0, 255.5, 211.5).unwrap(),
        Distortion {
            k1: 0.09,
            k2: -0.27,
            p1: 0.0,
            p2: 0.0,
            k3: 0.09,
        },
    )
}

pub const BANDS: [(f64, f64, &str); 4] = [
    (0.5, 1.0, "0.5–1 m"),
    (1.0, 2.0, "1–2 m"),
    (2.0, 4.0, "2–4 m"),
    (4.0, 8.0, "4–8 m"),
];
pub const VIS: [Visibility; 3] = [Visibility::Whole, Visibility::LegsOut, Visibility::HeadOut];

pub fn band_of(r: f64) -> Option<usize> {
    BANDS.iter().position(|(lo, hi, _)| r >= *lo && r < *hi)
}
pub fn vis_index(v: Visibility) -> usize {
    VIS.iter().position(|x| *x == v).unwrap_or(0)
}

/// One detection from any detector, on the true ground.
#[derive(Debug, Clone, Copy)]
pub struct Det {
    /// Camera-frame point the detector reports for the person.
    pub camera_m: [f64; 3],
    pub visibility: Visibility,
    pub score: f64,
}

impl Det {
    pub fn from_candidate(c: &DepthCandidate) -> Self {
        let visibility = if c.head_out {
            Visibility::HeadOut
        } else if c.legs_out {
            Visibility::LegsOut
        } else {
            Visibility::Whole
        };
        Self {
            camera_m: c.camera_m,
            visibility,
            score: c.confidence,
        }
    }
}

/// A rendered frame and its true plane.
pub struct Rendered {
    pub generated: Generated,
    pub frame: TofFrame,
    pub plane: GroundPlane,
}

pub fn render(camera: &CameraModel, seed: u64, index: usize) -> Rendered {
    let g = generate(camera, seed, index).unwrap();
    let frame = render_tof(&g.scene, &g.rig, &g.effects, g.noise_seed).unwrap();
    let plane =
        GroundPlane::from_normal_height(g.rig.ground_normal_camera(), g.rig.height_m()).unwrap();
    Rendered {
        generated: g,
        frame,
        plane,
    }
}

/// How a frame's detections met its people.
#[derive(Debug, Clone, Default)]
pub struct FrameScore {
    /// Per person: must a detector find them, and did one (matched detection index)?
    pub people: Vec<(PersonTruth, bool, Option<usize>)>,
    /// Per detection: the person it matched (None = a false person), or `ignored` when it matched someone no
    /// detector must find.
    pub dets: Vec<(Det, Option<usize>, bool)>,
}

/// Matches within `max_m` on the ground (true plane), minimum total distance.
pub fn score_frame(
    truth: &[PersonTruth],
    dets: &[Det],
    plane: &GroundPlane,
    min_score: f64,
    max_m: f64,
) -> FrameScore {
    let dets: Vec<Det> = dets
        .iter()
        .copied()
        .filter(|d| d.score >= min_score)
        .collect();
    let tg: Vec<[f64; 2]> = truth
        .iter()
        .map(|t| plane.to_ground(t.torso_camera_m))
        .collect();
    let dg: Vec<[f64; 2]> = dets.iter().map(|d| plane.to_ground(d.camera_m)).collect();
    let mut costs = vec![f64::INFINITY; truth.len() * dets.len()];
    for (a, t) in tg.iter().enumerate() {
        for (b, d) in dg.iter().enumerate() {
            let e = ((t[0] - d[0]).powi(2) + (t[1] - d[1]).powi(2)).sqrt();
            if e <= max_m {
                costs[a * dets.len() + b] = e;
            }
        }
    }
    let pairs = assign(&costs, truth.len(), dets.len()).unwrap();
    let mut out = FrameScore::default();
    let mut det_of = vec![None; dets.len()];
    for (a, t) in truth.iter().enumerate() {
        let m = pairs[a];
        if let Some(b) = m {
            det_of[b] = Some(a);
        }
        out.people.push((*t, t.must_find(), m));
    }
    for (b, d) in dets.iter().enumerate() {
        let ignored = det_of[b].is_some_and(|a| !truth[a].must_find());
        out.dets.push((*d, det_of[b], ignored));
    }
    out
}

/// Counts by band (rows) and visibility.
#[derive(Debug, Clone, Default)]
pub struct Tally {
    pub tp_band: [usize; 4],
    pub gt_band: [usize; 4],
    pub det_band: [usize; 4],
    pub dtp_band: [usize; 4],
    pub tp_vis: [usize; 3],
    pub gt_vis: [usize; 3],
    pub det_vis: [usize; 3],
    pub dtp_vis: [usize; 3],
    pub frames: usize,
    pub fp: usize,
    pub empty_frames: usize,
    pub empty_fp: usize,
    /// Recall of people touching another person, a plant row or a wall; of children.
    pub touching: (usize, usize),
    pub children: (usize, usize),
    pub by_situation: Vec<(Situation, usize, usize, usize)>,
}

impl Tally {
    pub fn add(&mut self, s: &FrameScore, plane: &GroundPlane, situation: Option<Situation>) {
        self.frames += 1;
        let mut fp_here = 0;
        let (mut tp_here, mut gt_here) = (0, 0);
        for (t, must, m) in &s.people {
            if !must {
                continue;
            }
            let found = m.is_some();
            gt_here += 1;
            tp_here += found as usize;
            if let Some(b) = band_of(t.distance_m) {
                self.gt_band[b] += 1;
                self.tp_band[b] += found as usize;
            }
            let v = vis_index(t.visibility);
            self.gt_vis[v] += 1;
            self.tp_vis[v] += found as usize;
            if t.placement.touching {
                self.touching.1 += 1;
                self.touching.0 += found as usize;
            }
            if t.placement.child {
                self.children.1 += 1;
                self.children.0 += found as usize;
            }
        }
        for (d, m, ignored) in &s.dets {
            if *ignored {
                continue;
            }
            let g = plane.to_ground(d.camera_m);
            let r = (g[0] * g[0] + g[1] * g[1]).sqrt();
            let tp = m.is_some();
            if !tp {
                fp_here += 1;
            }
            if let Some(b) = band_of(r.max(0.5)) {
                self.det_band[b] += 1;
                self.dtp_band[b] += tp as usize;
            }
            let v = vis_index(d.visibility);
            self.det_vis[v] += 1;
            self.dtp_vis[v] += tp as usize;
        }
        self.fp += fp_here;
        if let Some(sit) = situation {
            if sit == Situation::Empty {
                self.empty_frames += 1;
                self.empty_fp += fp_here;
            }
            match self.by_situation.iter_mut().find(|e| e.0 == sit) {
                Some(e) => {
                    e.1 += tp_here;
                    e.2 += gt_here;
                    e.3 += fp_here;
                }
                None => self.by_situation.push((sit, tp_here, gt_here, fp_here)),
            }
        }
    }
    pub fn recall(&self) -> f64 {
        ratio(self.tp_vis.iter().sum(), self.gt_vis.iter().sum())
    }
    pub fn precision(&self) -> f64 {
        ratio(self.dtp_vis.iter().sum(), self.det_vis.iter().sum())
    }
}

pub fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 {
        f64::NAN
    } else {
        a as f64 / b as f64
    }
}

/// Runs the detector on frames `0..n` of set `seed` with the true ground given (or none), tallying.
pub fn run_set(
    det: &DepthDetector,
    camera: &CameraModel,
    seed: u64,
    n: usize,
    give_ground: bool,
) -> Tally {
    let mut t = Tally::default();
    for i in 0..n {
        let r = render(camera, seed, i);
        let out = det
            .detect(&r.frame.depth, give_ground.then_some(&r.plane))
            .unwrap();
        let dets: Vec<Det> = out.candidates.iter().map(Det::from_candidate).collect();
        let s = score_frame(&r.frame.people, &dets, &r.plane, 0.0, 0.5);
        t.add(&s, &r.plane, Some(r.generated.situation));
    }
    t
}
