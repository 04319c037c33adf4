//! The tracker and the follow target on simulated walks: people born and leaving at random times, walking and
//! turning on the ground, crossing in front of and behind each other (a person whose box is more than half covered
//! by nearer people is neither detected nor in the ground truth). Ground positions are projected to image boxes
//! with a Kinect-v2-like camera 1.2 m up, tilted 10° down, and scored with CLEAR-MOT (sunlit-eval).

mod common;

use common::{ir_camera, Rng};
use sunlit_camera::CameraModel;
use sunlit_core::BBox;
use sunlit_eval::mot::{evaluate_tracks, MotMetrics, TrackBox};
use sunlit_people::{
    ColorHistogram, DepthNoise, FollowSpec, FollowStatus, FollowTarget, GroundPlane, Observation,
    Tracker, TrackerSpec,
};

const FPS: f64 = 20.0;
const FRAME_NS: u64 = 50_000_000;

#[derive(Clone)]
struct Walker {
    id: u64,
    height: f64,
    shirt: [u8; 3],
    /// Waypoints (time s, x, z); absent outside [first, last].
    path: Vec<(f64, f64, f64)>,
    /// Ease in and out of waypoints (stop and turn) instead of constant velocity.
    smooth: bool,
}

impl Walker {
    fn at(&self, t: f64) -> Option<[f64; 2]> {
        let w = self.path.windows(2).find(|w| t >= w[0].0 && t <= w[1].0)?;
        let a = (t - w[0].0) / (w[1].0 - w[0].0);
        let a = if self.smooth {
            a * a * (3.0 - 2.0 * a)
        } else {
            a
        };
        Some([
            w[0].1 + a * (w[1].1 - w[0].1),
            w[0].2 + a * (w[1].2 - w[0].2),
        ])
    }
}

fn shirt(rng: &mut Rng, i: usize) -> [u8; 3] {
    // Distinct hues around the wheel, with a random offset per scenario.
    let h = (i as f64 * 0.618_034 + rng.f()).fract() * 6.0;
    let x = (1.0 - (h % 2.0 - 1.0).abs()) * 200.0;
    let (r, g, b) = match h as u32 {
        0 => (200.0, x, 0.0),
        1 => (x, 200.0, 0.0),
        2 => (0.0, 200.0, x),
        3 => (0.0, x, 200.0),
        4 => (x, 0.0, 200.0),
        _ => (200.0, 0.0, x),
    };
    [r as u8 + 20, g as u8 + 20, b as u8 + 20]
}

/// One scenario: a target who walks back and forth across the view at 3 m for the whole time (the person to
/// follow), and others who enter, cross the view in front of or behind the target at other depths, and leave.
fn scenario(rng: &mut Rng, seconds: f64, others: usize) -> Vec<Walker> {
    let mut walkers = Vec::new();
    let mut path = Vec::new();
    let (mut t, mut x, mut dir) = (0.0, -1.2, 1.0);
    let z0 = 3.0;
    path.push((t, x, z0));
    while t < seconds {
        // Within ±1.5 m at 3 m the whole body stays in the 70° view.
        let nx = dir * rng.range(0.8, 1.5);
        let speed = rng.range(0.6, 1.0);
        t += (nx - x).abs() / speed;
        x = nx;
        dir = -dir;
        path.push((t, x, z0 + rng.range(-0.3, 0.3)));
    }
    walkers.push(Walker {
        id: 1,
        height: rng.range(1.6, 1.9),
        shirt: shirt(rng, 0),
        path,
        smooth: true,
    });
    for i in 0..others {
        // People do not walk through each other: redraw a walk that comes within 0.6 m of anyone.
        for _ in 0..100 {
            // Nobody else in the first 3 s, so the follow target locks on the target (the nearest then).
            let start = rng.range(3.0, seconds - 4.0);
            let z = if rng.chance(0.3) {
                rng.range(1.8, 2.4)
            } else {
                rng.range(3.8, 7.0)
            };
            let speed = rng.range(0.8, 1.5);
            let (x0, x1) = if rng.chance(0.5) {
                (-4.0, 4.0)
            } else {
                (4.0, -4.0)
            };
            let dz = rng.range(-0.8, 0.8);
            let dur = 8.0 / speed;
            let w = Walker {
                id: i as u64 + 2,
                height: rng.range(1.1, 1.95),
                shirt: shirt(rng, i + 1),
                path: vec![(start, x0, z), (start + dur, x1, z + dz)],
                smooth: false,
            };
            let clear = (0..(dur * 10.0) as usize).all(|k| {
                let t = start + k as f64 / 10.0;
                let Some(p) = w.at(t) else { return true };
                walkers.iter().all(|o: &Walker| {
                    o.at(t).is_none_or(|q| {
                        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() >= 0.6
                    })
                })
            });
            if clear {
                walkers.push(w);
                break;
            }
        }
    }
    walkers
}

struct View {
    id: u64,
    ground: [f64; 2],
    bbox: BBox,
    shirt: [u8; 3],
    /// Who covers most of this person's torso, and how much.
    occluder: Option<([u8; 3], f64)>,
}

fn project(cam: &CameraModel, g: &GroundPlane, pos: [f64; 2], height: f64) -> Option<BBox> {
    let feet = cam.project(g.from_ground(pos, 0.0))?;
    let head = cam.project(g.from_ground(pos, height))?;
    let h = feet[1] - head[1];
    let b = BBox::from_center(
        (feet[0] + head[0]) / 2.0,
        (feet[1] + head[1]) / 2.0,
        0.41 * h,
        h,
    );
    // Fully inside the image, as the detector needs the whole window.
    (b.x >= 0.0
        && b.y >= -0.05 * h
        && b.right() <= cam.width() as f64
        && b.bottom() <= cam.height() as f64 + 0.05 * h)
        .then_some(b)
}

/// Visible people at time `t`: in view and at most half covered by nearer people.
fn visible(walkers: &[Walker], t: f64, cam: &CameraModel, g: &GroundPlane) -> Vec<View> {
    let mut all: Vec<(f64, View)> = walkers
        .iter()
        .filter_map(|w| {
            let p = w.at(t)?;
            let b = project(cam, g, p, w.height)?;
            Some((
                p[1],
                View {
                    id: w.id,
                    ground: p,
                    bbox: b,
                    shirt: w.shirt,
                    occluder: None,
                },
            ))
        })
        .collect();
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<View> = Vec::new();
    let boxes: Vec<(f64, BBox, [u8; 3])> = all.iter().map(|(z, v)| (*z, v.bbox, v.shirt)).collect();
    for (z, mut v) in all {
        // Covered share (upper bound by summing overlaps with every nearer box, capped at 1).
        let mut covered = 0.0;
        let mut worst: Option<([u8; 3], f64)> = None;
        for (z2, b2, s2) in &boxes {
            if *z2 < z - 0.2 {
                let share = v.bbox.intersection(b2) / v.bbox.area();
                covered += share;
                if worst.is_none_or(|(_, s)| share > s) && share > 0.0 {
                    worst = Some((*s2, share));
                }
            }
        }
        if covered.min(1.0) <= 0.5 {
            v.occluder = worst;
            out.push(v);
        }
    }
    out
}

/// Torso histogram: the shirt colour with sensor noise, mixed with the occluder's colour by the covered share.
fn appearance(rng: &mut Rng, v: &View) -> Option<ColorHistogram> {
    let px: Vec<[u8; 3]> = (0..64)
        .map(|_| {
            let c = match v.occluder {
                Some((s, share)) if rng.chance(share) => s,
                _ => v.shirt,
            };
            c.map(|ch| (ch as f64 + 12.0 * rng.normal()).clamp(0.0, 255.0) as u8)
        })
        .collect();
    ColorHistogram::from_pixels(&px)
}

struct Outcome {
    metrics: MotMetrics,
    crossings: usize,
    follow_kept: usize,
    follow_crossings: usize,
}

/// Runs tracker + follow target over the scenarios; `miss` and `fp` are per-detection rates, `jitter` adds the ToF
/// noise model to positions and box jitter.
fn run(seed: u64, scenarios: usize, miss: f64, fp: f64, jitter: bool) -> Outcome {
    let cam = ir_camera();
    let g = GroundPlane::from_height_tilt(1.2, 10f64.to_radians()).unwrap();
    let noise = DepthNoise::default();
    let mut rng = Rng::new(seed);
    let (mut gt, mut hyp) = (Vec::new(), Vec::new());
    let (mut crossings, mut follow_kept, mut follow_crossings) = (0, 0, 0);
    let mut frame_base = 0u64;
    let mut id_base = 0u64;
    for _ in 0..scenarios {
        let seconds = 40.0;
        let walkers = scenario(&mut rng, seconds, 12);
        let mut tracker = Tracker::new(TrackerSpec::default());
        let mut follow = FollowTarget::new(FollowSpec::default());
        let frames = (seconds * FPS) as u64;
        // Per frame: is the target's box overlapping another visible or hidden person's box, and where is the target.
        let mut overlap = Vec::new();
        let mut follow_ok = Vec::new();
        let mut prev_pairs: Vec<(u64, u64)> = Vec::new();
        let mut max_id = 0;
        for f in 0..frames {
            let t = f as f64 / FPS;
            let views = visible(&walkers, t, &cam, &g);
            // Crossings: pairs of people (visible or not) whose boxes stop overlapping this frame.
            let boxes: Vec<(u64, BBox)> = walkers
                .iter()
                .filter_map(|w| Some((w.id, project(&cam, &g, w.at(t)?, w.height)?)))
                .collect();
            let mut pairs = Vec::new();
            for (i, (a, ba)) in boxes.iter().enumerate() {
                for (b, bb) in &boxes[i + 1..] {
                    if ba.intersection(bb) > 0.0 {
                        pairs.push((*a.min(b), *a.max(b)));
                    }
                }
            }
            for p in &prev_pairs {
                if !pairs.contains(p)
                    && boxes.iter().any(|b| b.0 == p.0)
                    && boxes.iter().any(|b| b.0 == p.1)
                {
                    crossings += 1;
                }
            }
            prev_pairs = pairs.clone();
            overlap.push(pairs.iter().any(|p| p.0 == 1));

            let mut obs = Vec::new();
            for v in &views {
                gt.push(TrackBox {
                    frame: frame_base + f,
                    id: id_base + v.id,
                    bbox: v.bbox,
                });
                max_id = max_id.max(v.id);
                if rng.chance(miss) {
                    continue;
                }
                let z = v.ground[1];
                let (sx, sz) = (
                    z * noise.pixel_sigma() / cam.intrinsics.fx,
                    noise.sigma_z(z),
                );
                let (mut p, mut b) = (v.ground, v.bbox);
                if jitter {
                    p = [p[0] + sx * rng.normal(), p[1] + sz * rng.normal()];
                    b = BBox::new(b.x + 2.0 * rng.normal(), b.y + 2.0 * rng.normal(), b.w, b.h);
                }
                obs.push(Observation {
                    ground_cov: Some([[sx * sx + 1e-4, 0.0], [0.0, sz * sz + 1e-4]]),
                    appearance: appearance(&mut rng, v),
                    ..Observation::at(p, b)
                });
            }
            // False positives: random person-sized things anywhere in view (5% of the true detections on average).
            let n_fp = {
                let lambda = fp * views.len().max(1) as f64;
                let mut n = 0;
                let mut acc = rng.f();
                while acc < lambda {
                    n += 1;
                    acc += rng.f() * 2.0;
                }
                n
            };
            for _ in 0..n_fp {
                let p = [rng.range(-3.0, 3.0), rng.range(2.0, 7.0)];
                if let Some(b) = project(&cam, &g, p, rng.range(1.0, 2.0)) {
                    let px = [[
                        rng.range(0.0, 255.0) as u8,
                        rng.range(0.0, 255.0) as u8,
                        rng.range(0.0, 255.0) as u8,
                    ]; 8];
                    obs.push(Observation {
                        appearance: ColorHistogram::from_pixels(&px),
                        ..Observation::at(p, b)
                    });
                }
            }
            let ns = f * FRAME_NS;
            let tracks = tracker.update(ns, &obs).unwrap();
            for tr in tracks.iter().filter(|t| t.updated) {
                hyp.push(TrackBox {
                    frame: frame_base + f,
                    id: id_base + tr.id,
                    bbox: tr.bbox,
                });
            }
            let state = follow.update(ns, tracks);
            let target = walkers[0].at(t);
            // Kept = the lock is on the target (seen this frame, or coasting through a missed detection).
            let ok = matches!(
                state.status,
                FollowStatus::Following | FollowStatus::Occluded
            ) && matches!((state.position_m, target), (Some(p), Some(q)) if ((p[0]-q[0]).powi(2) + (p[1]-q[1]).powi(2)).sqrt() < 0.5);
            follow_ok.push(ok);
        }
        // A crossing of the target: a run of overlapping frames; kept if the follow target is on the target person
        // 1 s after the overlap ends.
        let mut f = 0;
        while f < overlap.len() {
            if overlap[f] {
                let start = f;
                while f < overlap.len() && overlap[f] {
                    f += 1;
                }
                let check = f + FPS as usize;
                if start > 0 && check < follow_ok.len() {
                    follow_crossings += 1;
                    follow_kept += usize::from(follow_ok[check]);
                }
            }
            f += 1;
        }
        frame_base += frames;
        id_base += 10_000.max(max_id + 1);
    }
    let metrics = evaluate_tracks(&gt, &hyp, 0.5);
    Outcome {
        metrics,
        crossings,
        follow_kept,
        follow_crossings,
    }
}

#[test]
fn exact_detections() {
    let o = run(7, 6, 0.0, 0.0, false);
    let m = &o.metrics;
    assert!(o.crossings >= 100, "only {} crossings", o.crossings);
    assert!(m.mota >= 0.95, "{m:?}");
    assert!(
        m.id_switches * 10 <= o.crossings,
        "{} switches in {} crossings",
        m.id_switches,
        o.crossings
    );
    assert!(o.follow_crossings >= 30, "{}", o.follow_crossings);
    assert!(
        o.follow_kept * 10 >= o.follow_crossings * 9,
        "follow kept {}/{}",
        o.follow_kept,
        o.follow_crossings
    );
    check_recorded(&o, MEASURED_EXACT);
}

#[test]
fn noisy_detections_with_misses_and_false_positives() {
    let o = run(11, 6, 0.10, 0.05, true);
    let m = &o.metrics;
    assert!(m.mota >= 0.8, "{m:?}");
    assert!(
        o.follow_kept * 10 >= o.follow_crossings * 9,
        "follow kept {}/{}",
        o.follow_kept,
        o.follow_crossings
    );
    check_recorded(&o, MEASURED_NOISY);
}

/// The run is seeded; these are its numbers (MOTA, ID switches, crossings, follow kept, target crossings), checked
/// loosely (a different libm could move a switch) so a real change in behaviour shows.
fn check_recorded(o: &Outcome, r: (f64, usize, usize, usize, usize)) {
    let got = (
        o.metrics.mota,
        o.metrics.id_switches,
        o.crossings,
        o.follow_kept,
        o.follow_crossings,
    );
    let close = (got.0 - r.0).abs() < 0.005
        && got.1.abs_diff(r.1) <= 2
        && got.2.abs_diff(r.2) <= 2
        && got.3.abs_diff(r.3) <= 2
        && got.4.abs_diff(r.4) <= 2;
    assert!(close, "measured {got:?}, recorded {r:?}");
}

// 6 scenarios x 40 s at 20 frames/s, 13 people each.
const MEASURED_EXACT: (f64, usize, usize, usize, usize) = (0.9833, 4, 140, 55, 55);
const MEASURED_NOISY: (f64, usize, usize, usize, usize) = (0.8849, 9, 139, 57, 57);
