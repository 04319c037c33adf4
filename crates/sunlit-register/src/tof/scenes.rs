//! Seeded random ToF scenes for evaluating people detectors: the situations a field robot meets, people at every
//! range band (0.5–8 m), touching each other, plant rows and walls, among things that must not be taken for people.
//!
//! `generate(camera, seed, i)` is a pure function of its arguments: frame `i` of set `seed` is always the same
//! scene, so a development set and a held-out set are two seeds.

use sunlit_camera::CameraModel;

use super::body::{self, Outfit, PersonSpec, WallSpec};
use super::{Rng, TofEffects, TofMaterial, TofRig, TofScene};
use crate::Result;

/// The kind of situation a generated frame shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Situation {
    /// A few people anywhere in 0.5–8 m, with poles and boxes.
    Open,
    /// Following a worker 0.6–1.6 m ahead down an aisle between plant rows (legs, sometimes the head, out).
    Follow,
    /// Two or three people side by side, shoulders touching.
    Group,
    /// A wall with posters; a person standing against it; a free-standing person-shaped cut-out.
    Wall,
    /// Workers and children at plant rows, touching the plants.
    PlantRows,
    /// No people: poles, posters, plants, boxes, walls, the robot's parts.
    Empty,
    /// One person 0.5–1 m away, robot parts at the image border.
    Close,
}

impl Situation {
    /// Every situation; frame `i` of a set shows `ALL[i % 7]` ([`generate`]).
    pub const ALL: [Situation; 7] = [
        Situation::Open,
        Situation::Follow,
        Situation::Group,
        Situation::Wall,
        Situation::PlantRows,
        Situation::Empty,
        Situation::Close,
    ];
    /// Lowercase name for reports (`"open"`, `"plant rows"`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Situation::Open => "open",
            Situation::Follow => "follow",
            Situation::Group => "group",
            Situation::Wall => "wall",
            Situation::PlantRows => "plant rows",
            Situation::Empty => "empty",
            Situation::Close => "close",
        }
    }
}

/// One generated frame's scene, camera and sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct Generated {
    /// The situation drawn for this frame.
    pub situation: Situation,
    /// Items, people and ground.
    pub scene: TofScene,
    /// The camera's height, tilt and roll drawn for this frame.
    pub rig: TofRig,
    /// The sensor's faults drawn for this frame.
    pub effects: TofEffects,
    /// Seed for [`super::render_tof`].
    pub noise_seed: u64,
}

/// Range bands people are drawn from, equally often.
const BANDS: [(f64, f64); 4] = [(0.55, 1.0), (1.0, 2.0), (2.0, 4.0), (4.0, 7.8)];

fn person_spec(rng: &mut Rng, foot: [f64; 2]) -> PersonSpec {
    let child = rng.chance(0.15);
    let height = if child {
        rng.range(0.9, 1.35)
    } else {
        rng.range(1.5, 1.95)
    };
    PersonSpec {
        foot,
        height_m: height,
        heading_rad: rng.range(-std::f64::consts::PI, std::f64::consts::PI),
        phase_rad: rng.range(0.0, std::f64::consts::TAU),
        stride: if rng.chance(0.3) {
            0.0
        } else {
            rng.range(0.3, 1.0)
        },
        carrying: !child && rng.chance(0.15),
        coat: rng.chance(0.2),
        outfit: Outfit::random(rng),
    }
}

/// A ground point at range `r` and bearing `a` (radians, 0 = straight ahead, positive right).
fn at(r: f64, a: f64) -> [f64; 2] {
    [r * a.sin(), r * a.cos()]
}

fn far_enough(p: [f64; 2], taken: &[[f64; 2]], d: f64) -> bool {
    taken
        .iter()
        .all(|q| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() >= d)
}

fn add_negatives(
    rng: &mut Rng,
    scene: &mut TofScene,
    rig: &TofRig,
    taken: &mut Vec<[f64; 2]>,
    many: bool,
) {
    let n_poles = if many { 1 + rng.below(3) } else { rng.below(2) };
    for _ in 0..n_poles {
        let p = at(rng.range(1.0, 8.0), rng.range(-0.55, 0.55));
        if far_enough(p, taken, 0.6) {
            taken.push(p);
            let m = TofMaterial::new(rng.range(0.15, 0.7), [150, 150, 150]);
            scene.add(body::pole(p, rng.range(1.0, 3.0), rng.range(0.03, 0.15), m));
        }
    }
    let n_boxes = if many { 1 + rng.below(3) } else { rng.below(2) };
    for _ in 0..n_boxes {
        let p = at(rng.range(1.0, 7.0), rng.range(-0.55, 0.55));
        if far_enough(p, taken, 0.9) {
            taken.push(p);
            let size = [
                rng.range(0.3, 0.9),
                rng.range(0.3, 1.1),
                rng.range(0.3, 0.8),
            ];
            let m = TofMaterial::new(rng.range(0.2, 0.7), [160, 120, 70]);
            scene.add(body::clutter(p, size, rng.range(-1.0, 1.0), m));
        }
    }
    if rng.chance(if many { 0.8 } else { 0.25 }) {
        let p = at(rng.range(1.2, 7.0), rng.range(-0.5, 0.5));
        if far_enough(p, taken, 0.7) {
            taken.push(p);
            let h = rng.range(1.0, 1.9);
            let m = TofMaterial::new(rng.range(0.2, 0.8), [200, 180, 160]);
            // Facing the camera, more or less.
            let yaw = rng.range(-0.5, 0.5) + p[0].atan2(p[1]);
            scene.add(body::poster(p, h, yaw, 0.0, m));
        }
    }
    if rng.chance(if many { 0.6 } else { 0.3 }) {
        add_robot_part(rng, scene, rig);
    }
}

fn add_robot_part(rng: &mut Rng, scene: &mut TofScene, rig: &TofRig) {
    let k = rig.camera.intrinsics;
    let (hx, hy) = (k.cx / k.fx, k.cy / k.fy);
    // At the bottom border (a bumper, a tray) or at a side (an arm, a gripper).
    let (dir, size) = if rng.chance(0.5) {
        (
            [rng.range(-0.5, 0.5) * hx, hy * rng.range(0.95, 1.15)],
            [rng.range(0.2, 0.5), 0.12, 0.2],
        )
    } else {
        let side = if rng.chance(0.5) { -1.0 } else { 1.0 };
        (
            [side * hx * rng.range(0.95, 1.15), rng.range(-0.3, 0.6) * hy],
            [0.1, rng.range(0.1, 0.35), 0.25],
        )
    };
    let range = rng.range(0.15, 0.45);
    scene.add(body::robot_part(dir, range, size, |p| rig.to_world(p)));
}

fn ground_material(rng: &mut Rng) -> TofMaterial {
    let g = rng.range(70.0, 150.0) as u8;
    TofMaterial::new(
        rng.range(0.12, 0.45),
        [g, g.saturating_sub(10), g.saturating_sub(30)],
    )
}

/// Frame `index` of the set `seed` on `camera`.
pub fn generate(camera: &CameraModel, seed: u64, index: usize) -> Result<Generated> {
    let mut rng = Rng::new(seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ index as u64);
    let situation = Situation::ALL[index % Situation::ALL.len()];
    let rig = TofRig::new(
        *camera,
        rng.range(0.6, 1.4),
        rng.range(-5.0, 15.0f64).to_radians(),
        rng.range(-3.0, 3.0f64).to_radians(),
    )?;
    let sun = rng.range(0.7, 2.0);
    let d = TofEffects::default();
    let effects = TofEffects {
        noise_a_m: d.noise_a_m * sun,
        noise_b_per_m: d.noise_b_per_m * sun,
        min_amplitude: d.min_amplitude * rng.range(0.7, 1.5),
        multipath_m: rng.range(0.015, 0.05),
        random_dropout: rng.range(0.001, 0.01),
        ..d
    };
    let mut scene = TofScene::new();
    scene.ground = Some(ground_material(&mut rng));
    let mut taken: Vec<[f64; 2]> = Vec::new();
    let band = |rng: &mut Rng| {
        let (lo, hi) = BANDS[rng.below(BANDS.len())];
        rng.range(lo, hi)
    };
    fn place(
        rng: &mut Rng,
        scene: &mut TofScene,
        taken: &mut Vec<[f64; 2]>,
        p: [f64; 2],
        touching: bool,
    ) {
        let spec = person_spec(rng, p);
        let i = scene.add_person(spec);
        scene.people[i].touching = touching;
        taken.push(p);
    }
    match situation {
        Situation::Open => {
            for _ in 0..1 + rng.below(4) {
                let p = at(band(&mut rng), rng.range(-0.5, 0.5));
                if far_enough(p, &taken, 0.6) {
                    place(&mut rng, &mut scene, &mut taken, p, false);
                }
            }
            add_negatives(&mut rng, &mut scene, &rig, &mut taken, false);
        }
        Situation::Follow => {
            let aisle = rng.range(0.9, 1.6);
            let h = rng.range(0.8, 2.0);
            for side in [-1.0, 1.0] {
                let x = side * (aisle / 2.0 + 0.3);
                for it in body::plant_row([x, 0.3], [x, 12.0], h, 0.6, &mut rng) {
                    scene.add(it);
                }
            }
            let p = [rng.range(-0.15, 0.15), rng.range(0.6, 1.6)];
            place(&mut rng, &mut scene, &mut taken, p, false);
            if rng.chance(0.5) {
                let p2 = [rng.range(-0.2, 0.2), rng.range(3.0, 7.5)];
                if far_enough(p2, &taken, 0.6) {
                    place(&mut rng, &mut scene, &mut taken, p2, false);
                }
            }
            if rng.chance(0.4) {
                add_robot_part(&mut rng, &mut scene, &rig);
            }
        }
        Situation::Group => {
            let r = rng.range(1.3, 7.0);
            let a = rng.range(-0.35, 0.35);
            let n = 2 + rng.below(2);
            let gap = rng.range(0.42, 0.55);
            let base = at(r, a);
            // Side by side across the view, all touching.
            for k in 0..n {
                let off = (k as f64 - (n - 1) as f64 / 2.0) * gap;
                let p = [
                    base[0] + off * a.cos(),
                    base[1] - off * a.sin() + rng.range(-0.08, 0.08),
                ];
                place(&mut rng, &mut scene, &mut taken, p, true);
            }
            add_negatives(&mut rng, &mut scene, &rig, &mut taken, false);
        }
        Situation::Wall => {
            let wz = rng.range(2.0, 7.5);
            let yaw = rng.range(-0.4, 0.4);
            let m = TofMaterial::new(rng.range(0.3, 0.8), [190, 185, 170]);
            scene.add_wall(WallSpec {
                center: [rng.range(-0.5, 0.5), wz],
                length_m: 14.0,
                height_m: rng.range(2.2, 4.0),
                yaw,
                material: m,
            });
            // Posters on the wall, a person standing against it, another in front.
            let (face, n) = *scene.reflectors.last().expect("wall added");
            let along = [n[2], -n[0]];
            for _ in 0..1 + rng.below(2) {
                let t = rng.range(-2.0, 2.0);
                let foot = [
                    face[0] + along[0] * t + n[0] * 0.01,
                    face[2] + along[1] * t + n[2] * 0.01,
                ];
                let h = rng.range(0.8, 1.6);
                let mp = TofMaterial::new(rng.range(0.2, 0.9), [220, 60, 60]);
                scene.add(body::poster(
                    foot,
                    h,
                    n[0].atan2(n[2]),
                    rng.range(0.2, 0.6),
                    mp,
                ));
            }
            let t = rng.range(-1.5, 1.5);
            let off = rng.range(0.13, 0.22);
            let p = [
                face[0] + along[0] * t + n[0] * off,
                face[2] + along[1] * t + n[2] * off,
            ];
            place(&mut rng, &mut scene, &mut taken, p, true);
            if rng.chance(0.6) {
                let p = at(rng.range(0.8, (wz - 0.8).max(1.0)), rng.range(-0.4, 0.4));
                if far_enough(p, &taken, 0.7) {
                    place(&mut rng, &mut scene, &mut taken, p, false);
                }
            }
            add_negatives(&mut rng, &mut scene, &rig, &mut taken, false);
        }
        Situation::PlantRows => {
            let n_rows = 1 + rng.below(3);
            let spacing = rng.range(1.2, 2.2);
            let h = rng.range(0.5, 1.9);
            let x0 = rng.range(-1.5, 0.5);
            for k in 0..n_rows {
                let x = x0 + k as f64 * spacing;
                let hr = h * rng.range(0.85, 1.15);
                for it in body::plant_row([x, 1.0], [x, 10.0], hr, 0.6, &mut rng) {
                    scene.add(it);
                }
                // A worker at the row's edge, touching the plants.
                if rng.chance(0.8) {
                    let side = if rng.chance(0.5) { -1.0 } else { 1.0 };
                    let p = [x + side * rng.range(0.42, 0.5), band(&mut rng).max(1.2)];
                    if far_enough(p, &taken, 0.6) {
                        place(&mut rng, &mut scene, &mut taken, p, true);
                    }
                }
            }
            add_negatives(&mut rng, &mut scene, &rig, &mut taken, false);
        }
        Situation::Empty => {
            if rng.chance(0.5) {
                let wz = rng.range(3.0, 8.0);
                scene.add_wall(WallSpec {
                    center: [0.0, wz],
                    length_m: 14.0,
                    height_m: rng.range(2.0, 4.0),
                    yaw: rng.range(-0.5, 0.5),
                    material: TofMaterial::new(rng.range(0.3, 0.8), [180, 180, 170]),
                });
            }
            if rng.chance(0.5) {
                let x = rng.range(-2.0, 2.0);
                let (x1, hr) = (x + rng.range(-1.0, 1.0), rng.range(0.5, 2.0));
                for it in body::plant_row([x, 1.5], [x1, 9.0], hr, 0.6, &mut rng) {
                    scene.add(it);
                }
            }
            add_negatives(&mut rng, &mut scene, &rig, &mut taken, true);
        }
        Situation::Close => {
            let p = at(rng.range(0.55, 1.0), rng.range(-0.25, 0.25));
            place(&mut rng, &mut scene, &mut taken, p, false);
            add_robot_part(&mut rng, &mut scene, &rig);
            if rng.chance(0.5) {
                add_robot_part(&mut rng, &mut scene, &rig);
            }
        }
    }
    Ok(Generated {
        situation,
        scene,
        rig,
        effects,
        noise_seed: rng.next_u64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tof::render_tof;
    use sunlit_camera::{Distortion, Intrinsics};

    #[test]
    fn sets_are_reproducible_and_cover_every_band() {
        let cam = CameraModel::new(
            Intrinsics::new(128, 106, 91.0, 91.0, 63.5, 52.5).unwrap(),
            Distortion::default(),
        );
        let a = generate(&cam, 1, 5).unwrap();
        assert_eq!(a, generate(&cam, 1, 5).unwrap());
        assert_ne!(a.scene, generate(&cam, 2, 5).unwrap().scene);
        let mut bands = [0usize; 4];
        for i in 0..70 {
            let g = generate(&cam, 3, i).unwrap();
            assert_eq!(g.situation, Situation::ALL[i % 7]);
            for p in &g.scene.people {
                let r = (p.foot[0].powi(2) + p.foot[1].powi(2)).sqrt();
                if let Some(b) = BANDS.iter().position(|(lo, hi)| r >= *lo && r < *hi) {
                    bands[b] += 1;
                }
            }
            if i < 7 {
                render_tof(&g.scene, &g.rig, &g.effects, g.noise_seed).unwrap();
            }
        }
        assert!(bands.iter().all(|&n| n >= 5), "{bands:?}");
    }
}
