//! The depth filter on generated depth scenes: real-size people (adults and children, 1–8 m, with ToF noise,
//! flying pixels, depth holes and detector box jitter) against posters (person figures whose pixel size implies a
//! wrong height for their depth) and screens (figures with almost no depth). Sunlit's rule must keep ≥ 95% of the
//! people and reject ≥ 95% of the posters; the paper's rule is measured beside it.

mod common;

use common::{ir_camera, Rng};
use sunlit_core::{BBox, DepthMm, Detection, Image};
use sunlit_people::{DepthFilter, DepthFilterSpec, DepthNoise, RejectReason};

const CAM_HEIGHT: f64 = 1.0;

struct Scene {
    depth: Image<DepthMm>,
    detection: Detection,
    is_person: bool,
    /// True height of the person (0 for posters).
    height: f64,
}

/// Background: a wall at `wall` m and the floor `CAM_HEIGHT` below a level camera.
fn background(wall: f64) -> Image<DepthMm> {
    let k = ir_camera().intrinsics;
    Image::from_fn(512, 424, |_, y| {
        let dv = y as f64 - k.cy;
        let floor = if dv > 0.5 {
            CAM_HEIGHT * k.fy / dv
        } else {
            f64::INFINITY
        };
        let z = floor.min(wall);
        if z < 12.0 {
            (z * 1000.0) as u16
        } else {
            0
        }
    })
}

/// Is (u, v) on a person silhouette whose full-body box is `b` (head, torso, arms, legs)?
fn on_body(b: &BBox, u: f64, v: f64) -> bool {
    let h = b.h;
    let cx = b.x + b.w / 2.0;
    let (dx, dy) = (u - cx, v - b.y);
    let head = (dx * dx + (dy - 0.065 * h).powi(2)).sqrt() <= 0.065 * h;
    let torso = dx.abs() <= 0.13 * h && (0.13 * h..0.53 * h).contains(&dy);
    let arms = (dx.abs() - 0.155 * h).abs() <= 0.025 * h && (0.15 * h..0.5 * h).contains(&dy);
    let legs = (dx.abs() - 0.07 * h).abs() <= 0.045 * h && (0.53 * h..h).contains(&dy);
    head || torso || arms || legs
}

fn person_scene(rng: &mut Rng, noise: &DepthNoise) -> Scene {
    let k = ir_camera().intrinsics;
    let height = if rng.chance(0.35) {
        rng.range(1.05, 1.45)
    } else {
        rng.range(1.5, 1.98)
    };
    let z = rng.range((k.fy * height / 400.0).max(1.0), 8.0);
    let wall = (z + rng.range(0.8, 5.0)).min(11.0);
    let mut depth = background(wall);
    let h_px = k.fy * height / z;
    let w_px = 0.41 * h_px;
    let top = k.cy + k.fy * (CAM_HEIGHT - height) / z;
    let left = rng.range(2.0, 510.0 - w_px);
    let truth = BBox::new(left, top, w_px, h_px);
    let holes = if rng.chance(0.3) {
        rng.range(0.2, 0.6)
    } else {
        0.0
    };
    let (x0, x1) = (
        truth.x.floor() as usize,
        (truth.right().ceil() as usize).min(512),
    );
    let (y0, y1) = (
        truth.y.max(0.0).floor() as usize,
        (truth.bottom().ceil() as usize).min(424),
    );
    for y in y0..y1 {
        for x in x0..x1 {
            if !on_body(&truth, x as f64, y as f64) {
                continue;
            }
            let bg = depth.get(x, y).unwrap_or(0) as f64 / 1000.0;
            // Body curvature: the sides of the torso are up to 10 cm further than its front.
            let side = ((x as f64 - (truth.x + truth.w / 2.0)) / (0.13 * h_px))
                .abs()
                .min(1.0);
            let mut d = z + 0.1 * side * side + noise.sigma_z(z) * rng.normal();
            if rng.chance(0.03) {
                d = rng.range(z, if bg > 0.0 { bg } else { z + 3.0 }); // flying pixel between body and background
            }
            let v = if rng.chance(holes) {
                0
            } else {
                (d * 1000.0).round().clamp(1.0, 65535.0) as u16
            };
            depth.set(x, y, v);
        }
    }
    // The detector's box: shifted and scaled as HOG boxes are (stride 8 px, scale steps 1.05).
    let s = rng.range(0.92, 1.08);
    let (cx, cy) = truth.center();
    let cx = cx + rng.range(-0.15, 0.15) * w_px;
    let cy = cy + rng.range(-0.05, 0.05) * h_px;
    let person = BBox::from_center(cx, cy, w_px * s, h_px * s);
    Scene {
        depth,
        detection: Detection {
            window: person,
            person,
            score: 1.0,
        },
        is_person: true,
        height,
    }
}

fn poster_scene(rng: &mut Rng) -> Scene {
    let k = ir_camera().intrinsics;
    let screen = rng.chance(0.25);
    // Printed figures are toy-sized or billboard-sized; a screen shows a life-size person.
    let implied = if screen {
        rng.range(1.5, 1.9)
    } else if rng.chance(0.5) {
        rng.range(0.25, 0.85)
    } else {
        rng.range(2.4, 4.0)
    };
    // As near as 1 m, but the whole figure in view (a billboard is seen from further away).
    let z = rng.range((k.fy * implied / 400.0).max(1.0), 8.0);
    let h_px = k.fy * implied / z;
    let w_px = 0.41 * h_px;
    let left = rng.range(2.0, 510.0 - w_px);
    let top = rng.range(2.0, 422.0 - h_px);
    let b = BBox::new(left, top, w_px, h_px);
    let mut depth = background(z); // the poster hangs on a wall at z
    let sz = DepthNoise::default().sigma_z(z);
    for y in (b.y as usize)..(b.bottom() as usize).min(424) {
        for x in (b.x as usize)..(b.right() as usize).min(512) {
            let v = if screen {
                // Black glass returns almost nothing; the few pixels that do are multipath at any depth.
                if rng.chance(0.05) {
                    (rng.range(0.5, 8.0) * 1000.0) as u16
                } else {
                    0
                }
            } else {
                ((z + sz * rng.normal()) * 1000.0) as u16
            };
            depth.set(x, y, v);
        }
    }
    Scene {
        depth,
        detection: Detection {
            window: b,
            person: b,
            score: 1.0,
        },
        is_person: false,
        height: 0.0,
    }
}

/// (people kept, posters rejected) as shares, and the reasons of the poster rejections.
/// Share of the adults (1.5 m and taller) kept.
fn adults_kept(filter: &DepthFilter, scenes: &[Scene]) -> f64 {
    let k = ir_camera().intrinsics;
    let adults: Vec<&Scene> = scenes
        .iter()
        .filter(|s| s.is_person && s.height >= 1.5)
        .collect();
    let kept = adults
        .iter()
        .filter(|s| filter.apply(&s.detection, &s.depth, &k).unwrap().kept)
        .count();
    kept as f64 / adults.len() as f64
}

fn score(filter: &DepthFilter, scenes: &[Scene]) -> (f64, f64, Vec<RejectReason>) {
    let k = ir_camera().intrinsics;
    let (mut kept, mut people, mut rejected, mut posters) = (0, 0, 0, 0);
    let mut reasons = Vec::new();
    for s in scenes {
        let out = filter.apply(&s.detection, &s.depth, &k).unwrap();
        assert_eq!(out.kept, out.reason.is_none());
        if s.is_person {
            people += 1;
            kept += usize::from(out.kept);
        } else {
            posters += 1;
            rejected += usize::from(!out.kept);
            reasons.extend(out.reason);
        }
    }
    (
        kept as f64 / people as f64,
        rejected as f64 / posters as f64,
        reasons,
    )
}

#[test]
fn sunlit_rule_keeps_people_and_rejects_posters_paper_rule_measured_beside() {
    let mut rng = Rng::new(2026);
    let noise = DepthNoise::default();
    let mut scenes: Vec<Scene> = (0..300).map(|_| person_scene(&mut rng, &noise)).collect();
    scenes.extend((0..300).map(|_| poster_scene(&mut rng)));

    let sunlit = DepthFilter::new(DepthFilterSpec::default());
    let paper = DepthFilter::new(DepthFilterSpec::paper(1.7, 0.10).unwrap());
    // Ablation: the paper's mean with Sunlit's band, to separate what the median and the band each bring.
    let mean_band = DepthFilter::new(DepthFilterSpec::paper(1.55, 0.355).unwrap()); // 1.0 .. 2.1 m

    let (s_kept, s_rej, s_reasons) = score(&sunlit, &scenes);
    let (p_kept, p_rej, _) = score(&paper, &scenes);
    let (m_kept, m_rej, _) = score(&mean_band, &scenes);

    assert!(s_kept >= 0.95, "Sunlit rule kept {s_kept:.3} of the people");
    assert!(
        s_rej >= 0.95,
        "Sunlit rule rejected {s_rej:.3} of the posters"
    );
    // Every reason is used where it should be: screens give no depth, prints are too small or too tall.
    for r in [
        RejectReason::NoDepth,
        RejectReason::TooSmall,
        RejectReason::TooTall,
    ] {
        assert!(s_reasons.contains(&r), "{r:?} never given: {s_reasons:?}");
    }
    // Measured values (seed 2026); exact because everything is seeded.
    let measured = [s_kept, s_rej, p_kept, p_rej, m_kept, m_rej];
    let expected = [
        SUNLIT_KEPT,
        SUNLIT_REJ,
        PAPER_KEPT,
        PAPER_REJ,
        MEAN_BAND_KEPT,
        MEAN_BAND_REJ,
    ];
    for (m, e) in measured.iter().zip(expected) {
        assert!(
            (m - e).abs() < 1e-9,
            "measured {measured:?}, recorded {expected:?}"
        );
    }
    assert!(p_kept < s_kept && m_kept < s_kept);
    // Adults only: the paper's rule is not just losing the children.
    let (s_adults, p_adults) = (adults_kept(&sunlit, &scenes), adults_kept(&paper, &scenes));
    assert!(
        (s_adults - SUNLIT_ADULTS).abs() < 1e-9 && (p_adults - PAPER_ADULTS).abs() < 1e-9,
        "adults kept: Sunlit {s_adults}, paper {p_adults}"
    );
}

// 300 people (35% children), 300 posters (25% screens). Sunlit: median, 1.0–2.1 m, ≥ 25% valid, ≤ 8 m.
const SUNLIT_KEPT: f64 = 298.0 / 300.0;
const SUNLIT_REJ: f64 = 1.0; // 300 of 300
                             // Paper: mean, 1.7 m ± 10%: loses the children and the adults whose box is a few scale steps off.
const PAPER_KEPT: f64 = 120.0 / 300.0;
const PAPER_REJ: f64 = 285.0 / 300.0;
// 207 adults (1.5–1.98 m) among the 300 people.
const SUNLIT_ADULTS: f64 = 206.0 / 207.0;
const PAPER_ADULTS: f64 = 114.0 / 207.0;
// Mean with Sunlit's band and no valid-share test: fooled by the few multipath pixels of screens.
const MEAN_BAND_KEPT: f64 = 285.0 / 300.0;
const MEAN_BAND_REJ: f64 = 264.0 / 300.0;
