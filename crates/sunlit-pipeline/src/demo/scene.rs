//! The sample recording behind `sunlit demo`: a greenhouse aisle seen by a Kinect-v2-like rig.
//!
//! People are built from upright capsules (legs, torso, arms, neck, head) at true scale, so they are exact in depth
//! and shaped enough for a HOG people detector (checked: OpenCV's default model fires on them from about 110 px of
//! height). The scene has a worker to follow, a second person who crosses behind, a third who enters late, and two
//! "posters": person figures at the wrong size for their depth (a 0.8 m cut-out near the camera and a 2.9 m figure
//! on the back wall) that the depth filter must reject. Ground truth is written in MOTChallenge form for both grids.
//!
//! The recording runs through four [`Segment`]s: the aisle (the scene above, 0–6 s); the robot closing in on the
//! worker (6–7.5 s); close following (7.5–10.5 s: the worker 1.0–1.5 m ahead, feet and shins below the image,
//! the top of the head cut at the nearest, turning side-on and back); and the dark (10.5–13 s: no visible light,
//! the colour image black, IR and depth as before, the worker 1.2–2 m ahead while the colleague crosses behind).

use sunlit_camera::{CameraModel, Distortion, Intrinsics, RgbdCalibration, RigidTransform};
use sunlit_core::{BBox, Frame};
use sunlit_register::synth::{render, Material, Scene, Shape};

/// Camera height above the ground (the rig looks horizontally).
pub const CAMERA_HEIGHT_M: f64 = 1.0;

/// A Kinect-v2-like rig: colour 1920x1080 (or scaled), ToF 512x424, 52 mm baseline, typical lens distortion.
pub fn calibration(color_width: usize, color_height: usize) -> RgbdCalibration {
    let color_full = Intrinsics {
        width: 1920,
        height: 1080,
        fx: 1060.0,
        fy: 1060.0,
        cx: 959.5,
        cy: 539.5,
    };
    let color = if (color_width, color_height) == (1920, 1080) {
        color_full
    } else {
        color_full
            .scaled_to(color_width, color_height)
            .unwrap_or(color_full)
    };
    RgbdCalibration {
        color: CameraModel::new(
            color,
            Distortion {
                k1: 0.02,
                k2: -0.01,
                p1: 0.0,
                p2: 0.0,
                k3: 0.0,
            },
        ),
        depth: CameraModel::new(
            Intrinsics {
                width: 512,
                height: 424,
                fx: 365.0,
                fy: 365.0,
                cx: 255.5,
                cy: 211.5,
            },
            Distortion {
                k1: 0.09,
                k2: -0.27,
                p1: 0.0,
                p2: 0.0,
                k3: 0.09,
            },
        ),
        color_from_depth: RigidTransform::from_rodrigues([0.0, 0.002, 0.0], [-0.052, 0.0, 0.0]),
        depth_shift_mm: 0.0,
    }
}

/// One figure in the scene.
#[derive(Debug, Clone, Copy)]
pub struct Figure {
    /// MOT id in the ground truth (posters get ids too, marked as non-persons).
    pub id: u64,
    /// A person (`false`: a poster, which the depth filter must reject).
    pub is_person: bool,
    /// Height in metres.
    pub height_m: f64,
    /// Shirt colour (sRGB).
    pub shirt: [u8; 3],
    /// Trousers colour (sRGB).
    pub trousers: [u8; 3],
    /// Ground position (x right, z forward, metres) of the feet at time t (s); `None` = not in the scene.
    pub path: fn(f64) -> Option<[f64; 2]>,
    /// Height of the feet above the ground (posters hang on the wall).
    pub lift_m: f64,
    /// Heading at time t (s): 0 faces the camera's axis (front or back), ±π/2 is side-on (radians).
    pub yaw: fn(f64) -> f64,
}

fn lerp(a: [f64; 2], b: [f64; 2], s: f64) -> [f64; 2] {
    let s = s.clamp(0.0, 1.0);
    [a[0] + (b[0] - a[0]) * s, a[1] + (b[1] - a[1]) * s]
}

/// Duration of the demo recording in seconds.
pub const DURATION_S: f64 = 13.0;

/// A part of the demo recording's timeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Segment {
    /// The greenhouse aisle: people at 3–8 m, posters.
    Aisle,
    /// The robot closes in on the worker.
    Approach,
    /// The worker 1.0–1.5 m ahead, legs out of view, turning.
    CloseFollow,
    /// No visible light: colour black, IR and depth still there.
    Dark,
}

impl Segment {
    /// Every segment, in timeline order.
    pub const ALL: [Segment; 4] = [
        Segment::Aisle,
        Segment::Approach,
        Segment::CloseFollow,
        Segment::Dark,
    ];
    /// The name in `segments.csv` and scores.
    pub fn as_str(self) -> &'static str {
        match self {
            Segment::Aisle => "aisle",
            Segment::Approach => "approach",
            Segment::CloseFollow => "close_follow",
            Segment::Dark => "dark",
        }
    }
    /// The segment a name in `segments.csv` stands for.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|g| g.as_str() == s)
    }
    /// The segment at time `t_s`.
    pub fn at(t_s: f64) -> Self {
        if t_s < AISLE_END_S {
            Segment::Aisle
        } else if t_s < CLOSE_START_S {
            Segment::Approach
        } else if t_s < DARK_START_S {
            Segment::CloseFollow
        } else {
            Segment::Dark
        }
    }
}

/// End of the aisle segment (s).
const AISLE_END_S: f64 = 6.0;
/// Start of close following (s).
const CLOSE_START_S: f64 = 7.5;
/// Start of the dark segment (s).
const DARK_START_S: f64 = 10.5;

/// The worker's feet at time `t` (s).
fn worker_path(t: f64) -> Option<[f64; 2]> {
    let close_at = |t: f64| {
        // close following: 1.0–1.5 m ahead, drifting across the view as the aisle bends
        let u = t - CLOSE_START_S;
        [
            0.35 * (u * 1.3).sin(),
            1.25 + 0.25 * (u * 2.1 + std::f64::consts::FRAC_PI_2).sin(),
        ]
    };
    Some(if t < AISLE_END_S {
        lerp([-1.4, 4.2], [1.3, 3.6], t / AISLE_END_S)
    } else if t < CLOSE_START_S {
        // eased: the gap closes smoothly, as a robot catching up would close it
        let u = (t - AISLE_END_S) / (CLOSE_START_S - AISLE_END_S);
        lerp([1.3, 3.6], close_at(CLOSE_START_S), u * u * (3.0 - 2.0 * u))
    } else if t < DARK_START_S {
        close_at(t)
    } else {
        // in the dark: from where close following ended, slowly opening the gap to 2 m
        lerp(
            close_at(DARK_START_S),
            [-0.2, 2.0],
            (t - DARK_START_S) / (DURATION_S - DARK_START_S),
        )
    })
}

/// The worker's heading: facing the camera's axis, turning side-on and back while followed closely.
fn worker_yaw(t: f64) -> f64 {
    if (CLOSE_START_S..DARK_START_S).contains(&t) {
        let u = (t - CLOSE_START_S) / (DARK_START_S - CLOSE_START_S);
        1.3 * (u * std::f64::consts::PI).sin()
    } else {
        0.0
    }
}

/// Whether the scene has no visible light at time `t_s` (the colour camera sees black).
pub fn dark_at(t_s: f64) -> bool {
    Segment::at(t_s) == Segment::Dark
}

/// The figures of the demo scene.
pub fn figures() -> Vec<Figure> {
    vec![
        // the worker the robot follows: walks across and slightly towards the camera
        Figure {
            id: 1,
            is_person: true,
            height_m: 1.78,
            shirt: [40, 90, 170],
            trousers: [45, 45, 70],
            path: worker_path,
            lift_m: 0.0,
            yaw: worker_yaw,
        },
        // a colleague crossing the other way, behind the worker
        Figure {
            id: 2,
            is_person: true,
            height_m: 1.65,
            shirt: [170, 60, 40],
            trousers: [60, 50, 40],
            path: |t| {
                Some(if t < DARK_START_S {
                    lerp([1.8, 5.6], [-1.8, 5.2], t / AISLE_END_S)
                } else {
                    // crosses back behind the worker in the dark
                    lerp(
                        [-1.8, 5.2],
                        [1.6, 3.6],
                        (t - DARK_START_S) / (DURATION_S - DARK_START_S),
                    )
                })
            },
            lift_m: 0.0,
            yaw: |_| 0.0,
        },
        // a child entering from the right half-way through
        Figure {
            id: 3,
            is_person: true,
            height_m: 1.30,
            shirt: [200, 170, 40],
            trousers: [40, 60, 90],
            path: |t| match t {
                t if t < 2.5 => None,
                t if t < AISLE_END_S => Some(lerp([2.4, 3.4], [1.6, 3.2], (t - 2.5) / 3.5)),
                // leaves to the right while the robot closes in
                t if t < 8.0 => Some(lerp([1.6, 3.2], [3.6, 3.0], (t - AISLE_END_S) / 2.0)),
                _ => None,
            },
            lift_m: 0.0,
            yaw: |_| 0.0,
        },
        // a 0.8 m cardboard cut-out near the camera: a person shape, far too small for its depth
        Figure {
            id: 101,
            is_person: false,
            height_m: 0.80,
            shirt: [60, 140, 60],
            trousers: [50, 50, 50],
            path: |_| Some([-1.15, 2.6]),
            lift_m: 0.0,
            yaw: |_| 0.0,
        },
        // a 2.9 m figure printed on the back wall: far too tall for its depth
        Figure {
            id: 102,
            is_person: false,
            height_m: 2.9,
            shirt: [120, 60, 130],
            trousers: [50, 40, 60],
            path: |_| Some([2.3, 7.6]),
            lift_m: 0.05,
            yaw: |_| 0.0,
        },
    ]
}

/// The capsules of one figure standing with its feet at `(x, z)` turned by `yaw`, in the camera frame (y down,
/// ground at y = CAMERA_HEIGHT_M). Proportions of a 1.75 m adult, scaled to `height_m`.
fn add_figure(scene: &mut Scene, f: &Figure, at: [f64; 2], yaw: f64) {
    let s = f.height_m / 1.75;
    let skin = [185, 150, 125];
    let ground_y = CAMERA_HEIGHT_M - f.lift_m;
    let (sin, cos) = yaw.sin_cos();
    let mut capsule = |dx: f64, y0: f64, y1: f64, r: f64, color: [u8; 3], albedo: f64| {
        scene.objects.push((
            Shape::Capsule {
                foot: [
                    at[0] + dx * s * cos,
                    ground_y - y0 * s,
                    at[1] + dx * s * sin,
                ],
                height: (y1 - y0) * s,
                radius: r * s,
            },
            Material::flat(color, albedo),
        ));
    };
    capsule(-0.09, 0.0, 0.88, 0.075, f.trousers, 0.55);
    capsule(0.09, 0.0, 0.88, 0.075, f.trousers, 0.55);
    capsule(0.0, 0.80, 1.47, 0.17, f.shirt, 0.8);
    capsule(-0.23, 0.82, 1.45, 0.055, f.shirt, 0.8);
    capsule(0.23, 0.82, 1.45, 0.055, f.shirt, 0.8);
    capsule(0.0, 1.44, 1.56, 0.05, skin, 0.7);
    capsule(0.0, 1.52, 1.75, 0.10, skin, 0.7);
}

/// The static part of the scene: ground, back wall, two growing benches.
fn base_scene() -> Scene {
    Scene::default()
        .with(
            Shape::Plane {
                point: [0.0, CAMERA_HEIGHT_M, 0.0],
                normal: [0.0, -1.0, 0.0],
            },
            Material::checker([120, 105, 80], 0.35, 0.5),
        )
        .with(
            Shape::Plane {
                point: [0.0, 0.0, 7.8],
                normal: [0.0, 0.0, -1.0],
            },
            Material::checker([170, 180, 175], 0.45, 0.8),
        )
        .with(
            Shape::Box {
                center: [-3.1, CAMERA_HEIGHT_M - 0.45, 5.0],
                half_size: [0.5, 0.45, 3.0],
                yaw: 0.0,
            },
            Material::checker([60, 120, 50], 0.6, 0.25),
        )
        .with(
            Shape::Box {
                center: [3.3, CAMERA_HEIGHT_M - 0.45, 5.0],
                half_size: [0.5, 0.45, 3.0],
                yaw: 0.0,
            },
            Material::checker([70, 130, 60], 0.6, 0.25),
        )
}

/// The scene at time `t_s`, and for each object index the figure id it belongs to (0 = background).
pub fn scene_at(t_s: f64) -> (Scene, Vec<u64>) {
    let mut scene = base_scene();
    let mut owner = vec![0u64; scene.objects.len()];
    for f in figures() {
        if let Some(at) = (f.path)(t_s) {
            add_figure(&mut scene, &f, at, (f.yaw)(t_s));
            owner.resize(scene.objects.len(), f.id);
        }
    }
    (scene, owner)
}

/// A ground-truth box of one figure in one camera.
#[derive(Debug, Clone, Copy)]
pub struct GtBox {
    /// The figure's MOT id.
    pub id: u64,
    /// A person (`false`: a poster).
    pub is_person: bool,
    /// Tight person box: top of head to feet, width 0.41 of the height (the usual pedestrian aspect), centred.
    pub bbox: BBox,
    /// Share of the figure's projected area that is visible (from the rendered object ids).
    pub visibility: f64,
}

/// Ground-truth boxes of every figure in `camera` (placed at `world_from_camera`) at time `t_s`; visibility from
/// the rendered `object_ids` of that camera (all 1.0 when `None`).
pub fn ground_truth(
    t_s: f64,
    camera: &CameraModel,
    world_from_camera: &RigidTransform,
    object_ids: Option<&[u16]>,
    owner: &[u64],
) -> Vec<GtBox> {
    let camera_from_world = world_from_camera.inverse();
    let (w, h) = (camera.width() as f64, camera.height() as f64);
    let mut visible = std::collections::HashMap::<u64, usize>::new();
    for &o in object_ids.unwrap_or(&[]) {
        if o > 0 {
            if let Some(&fid) = owner.get(o as usize - 1) {
                if fid > 0 {
                    *visible.entry(fid).or_default() += 1;
                }
            }
        }
    }
    let mut out = Vec::new();
    for f in figures() {
        let Some(at) = (f.path)(t_s) else { continue };
        let ground_y = CAMERA_HEIGHT_M - f.lift_m;
        let feet = camera_from_world.apply([at[0], ground_y, at[1]]);
        let head = camera_from_world.apply([at[0], ground_y - f.height_m, at[1]]);
        let (Some(pf), Some(ph)) = (camera.project(feet), camera.project(head)) else {
            continue;
        };
        let hh = pf[1] - ph[1];
        if hh <= 1.0 {
            continue;
        }
        let bw = 0.41 * hh;
        let cx = 0.5 * (pf[0] + ph[0]);
        let bbox = BBox::new(cx - bw / 2.0, ph[1], bw, hh);
        let Some(clipped) = bbox.clip(w, h) else {
            continue;
        };
        // approximate projected area of the figure: 0.3 of its box
        let expected = (0.3 * bbox.area()).max(1.0);
        let inside = clipped.area() / bbox.area();
        let vis = match object_ids {
            Some(_) => (*visible.get(&f.id).unwrap_or(&0) as f64 / expected).min(1.0) * inside,
            None => inside,
        };
        out.push(GtBox {
            id: f.id,
            is_person: f.is_person,
            bbox,
            visibility: vis,
        });
    }
    out
}

/// One rendered frame of the demo with its ground truth on both grids.
pub struct DemoFrame {
    /// The camera frame (depth in mm, IR, colour on colour frames).
    pub frame: Frame,
    /// Ground truth on the ToF (depth / IR) image grid.
    pub gt_depth: Vec<GtBox>,
    /// Ground truth on the colour image grid.
    pub gt_color: Vec<GtBox>,
}

/// Renders the depth camera (depth + IR) at `t_s`; the colour image only when `with_color` (black in the dark
/// segment, [`dark_at`]).
pub fn render_frame(
    calib: &RgbdCalibration,
    index: usize,
    t_s: f64,
    with_color: bool,
) -> Result<DemoFrame, sunlit_register::RegisterError> {
    let (scene, owner) = scene_at(t_s);
    let world_from_color = RigidTransform::identity();
    let world_from_depth = world_from_color.then(&calib.color_from_depth);
    let dv = render(&scene, &calib.depth, &world_from_depth)?;
    let depth_mm = dv.depth.to_millimetres();
    let gt_depth = ground_truth(
        t_s,
        &calib.depth,
        &world_from_depth,
        Some(&dv.object),
        &owner,
    );
    let (color, gt_color) = if with_color {
        let cv = render(&scene, &calib.color, &world_from_color)?;
        let gt = ground_truth(
            t_s,
            &calib.color,
            &world_from_color,
            Some(&cv.object),
            &owner,
        );
        let mut image = cv.color;
        if dark_at(t_s) {
            image.as_mut_slice().fill(0);
        }
        (Some(image), gt)
    } else {
        // boxes by projection; visibility as the depth camera (5 cm away) saw it
        let mut gt = ground_truth(t_s, &calib.color, &world_from_color, None, &owner);
        for g in &mut gt {
            if let Some(d) = gt_depth.iter().find(|d| d.id == g.id) {
                g.visibility = g.visibility.min(d.visibility);
            }
        }
        (None, gt)
    };
    Ok(DemoFrame {
        frame: Frame {
            index,
            timestamp_ns: (t_s * 1e9).round() as u64,
            color,
            depth_mm: Some(depth_mm),
            ir: Some(dv.ir),
        },
        gt_depth,
        gt_color,
    })
}

/// Visibility below which a person is not expected to be found (mostly hidden or outside the image).
pub const MIN_VISIBILITY: f64 = 0.5;

/// MOTChallenge `gt.txt` lines for one frame (1-based `frame`) of the boxes with `is_person == people`: class 1,
/// conf 1, or conf 0 (ignore) when less than [`MIN_VISIBILITY`] is visible.
pub fn mot_gt_lines(frame: usize, boxes: &[GtBox], people: bool) -> String {
    let mut s = String::new();
    for b in boxes.iter().filter(|b| b.is_person == people) {
        let conf = if b.visibility >= MIN_VISIBILITY { 1 } else { 0 };
        s.push_str(&format!(
            "{frame},{},{:.2},{:.2},{:.2},{:.2},{conf},1,{:.3}\n",
            b.id, b.bbox.x, b.bbox.y, b.bbox.w, b.bbox.h, b.visibility
        ));
    }
    s
}
