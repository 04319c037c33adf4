//! Registration speed on a Kinect-v2-sized frame (512x424 → 1920x1080). Run through `benches/compare.sh` to get
//! OpenCV's registerDepth timed on the same frame in the same run.
//!
//! With `SUNLIT_BENCH_DUMP=DIR` the frame and rig are written there first (for the peer script).

use std::sync::OnceLock;

use sunlit_camera::{CameraModel, Distortion, Intrinsics, RgbdCalibration, RigidTransform};
use sunlit_core::{DepthMm, Image, Rgb8};
use sunlit_register::synth::{render_rig, Scene};
use sunlit_register::{Occlusion, RegisterOptions, RegisterSpec, Registration, Upsample};

fn main() {
    if let Some(dir) = std::env::var_os("SUNLIT_BENCH_DUMP") {
        dump(std::path::Path::new(&dir));
    }
    if std::env::var_os("SUNLIT_BENCH_CPU").is_some() {
        cpu_times();
        return;
    }
    divan::main();
}

/// On a machine shared with compilers, wall time is mostly waiting: this prints the median *CPU* time of the
/// calling thread per call (`CLOCK_THREAD_CPUTIME_ID`), everything run on one thread.
fn cpu_times() {
    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
    }
    fn thread_ns() -> u64 {
        const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
        let mut t = Timespec { sec: 0, nsec: 0 };
        // SAFETY: a valid pointer to a timespec-layout struct; Linux x86-64 / aarch64 ABI.
        unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
        t.sec as u64 * 1_000_000_000 + t.nsec as u64
    }
    let f = frame();
    let one = pool(1);
    let cases: Vec<(&str, RegisterSpec, bool)> = vec![
        ("opencv_mode_no_distortion", RegisterSpec::opencv(), false),
        ("opencv_mode_color_distortion", RegisterSpec::opencv(), true),
        (
            "footprint_occlusion",
            RegisterSpec::new(RegisterOptions {
                upsample: Upsample::None,
                occlusion: Occlusion::Footprint,
                ..Default::default()
            })
            .unwrap(),
            true,
        ),
        (
            "bilinear",
            RegisterSpec::with_upsample(Upsample::Bilinear),
            true,
        ),
        (
            "joint_bilateral",
            RegisterSpec::with_upsample(Upsample::JointBilateral),
            true,
        ),
    ];
    for (name, spec, dist) in cases {
        let mut reg = Registration::new(&rig(dist), spec).unwrap();
        let mut out = Image::<DepthMm>::new(1920, 1080);
        let mut t: Vec<u64> = (0..30)
            .map(|_| {
                // Run inside a one-thread pool so all work stays on one thread, measured from inside it.
                one.install(|| {
                    let t0 = thread_ns();
                    reg.depth_to_color_into(&f.depth, Some(&f.color), &mut out)
                        .unwrap();
                    thread_ns() - t0
                })
            })
            .collect();
        t.sort_unstable();
        println!("cpu_median_ms {name} {:.3}", t[t.len() / 2] as f64 / 1e6);
    }
    let reg = Registration::new(&rig(true), RegisterSpec::default()).unwrap();
    let mut t: Vec<u64> = (0..30)
        .map(|_| {
            let t0 = thread_ns();
            divan::black_box(reg.point_cloud(&f.depth, None).unwrap());
            thread_ns() - t0
        })
        .collect();
    t.sort_unstable();
    println!(
        "cpu_median_ms point_cloud_xyz {:.3}",
        t[t.len() / 2] as f64 / 1e6
    );
}

/// Kinect-v2-like rig. The depth camera has no distortion and no depth shift, so OpenCV gets the same problem.
fn rig(color_distortion: bool) -> RgbdCalibration {
    RgbdCalibration {
        color: CameraModel::new(
            Intrinsics::new(1920, 1080, 1060.0, 1059.0, 955.0, 538.0).unwrap(),
            if color_distortion {
                Distortion {
                    k1: 0.04,
                    k2: -0.06,
                    p1: 0.001,
                    p2: -0.0005,
                    k3: 0.02,
                }
            } else {
                Distortion::default()
            },
        ),
        depth: CameraModel::new(
            Intrinsics::new(512, 424, 365.0, 365.5, 256.5, 208.0).unwrap(),
            Distortion::default(),
        ),
        color_from_depth: RigidTransform::from_rodrigues(
            [0.002, -0.003, 0.001],
            [-0.052, 0.0005, 0.0],
        ),
        depth_shift_mm: 0.0,
    }
}

struct Frame {
    depth: Image<DepthMm>,
    color: Image<Rgb8>,
}

fn frame() -> &'static Frame {
    static F: OnceLock<Frame> = OnceLock::new();
    F.get_or_init(|| {
        let f = render_rig(
            &Scene::person_in_front_of_wall(2.0, 4.0),
            &rig(true),
            &RigidTransform::identity(),
        )
        .unwrap();
        Frame {
            depth: f.depth,
            color: f.color,
        }
    })
}

fn dump(dir: &std::path::Path) {
    std::fs::create_dir_all(dir).unwrap();
    let bytes: Vec<u8> = frame()
        .depth
        .as_slice()
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    std::fs::write(dir.join("depth.u16"), bytes).unwrap();
    for (name, dist) in [("nodist", false), ("dist", true)] {
        let c = rig(dist);
        let (k, kc) = (&c.depth.intrinsics, &c.color.intrinsics);
        let r = c.color_from_depth.rotation();
        let t = c.color_from_depth.translation();
        let rt: Vec<String> = [
            r[0][0], r[0][1], r[0][2], t[0], r[1][0], r[1][1], r[1][2], t[1], r[2][0], r[2][1],
            r[2][2], t[2], 0.0, 0.0, 0.0, 1.0,
        ]
        .iter()
        .map(|v| format!("{v:e}"))
        .collect();
        let d: Vec<String> = c
            .color
            .distortion
            .coeffs()
            .iter()
            .map(|v| format!("{v:e}"))
            .collect();
        let json = format!(
            "{{\"depth_w\": {}, \"depth_h\": {}, \"color_w\": {}, \"color_h\": {}, \"k_depth\": [{:e}, {:e}, {:e}, {:e}], \
             \"k_color\": [{:e}, {:e}, {:e}, {:e}], \"dist_color\": [{}], \"rt\": [{}]}}",
            k.width, k.height, kc.width, kc.height, k.fx, k.fy, k.cx, k.cy, kc.fx, kc.fy, kc.cx, kc.cy, d.join(", "),
            rt.join(", ")
        );
        std::fs::write(dir.join(format!("params_{name}.json")), json).unwrap();
    }
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

fn bench_mode(b: divan::Bencher, spec: RegisterSpec, dist: bool, threads: usize) {
    let f = frame();
    let mut reg = Registration::new(&rig(dist), spec).unwrap();
    let mut out = Image::<DepthMm>::new(1920, 1080);
    let p = pool(threads);
    // `install` per call (a few µs): divan's bencher cannot move into the pool.
    b.bench_local(|| {
        p.install(|| {
            reg.depth_to_color_into(divan::black_box(&f.depth), Some(&f.color), &mut out)
                .unwrap()
        })
    });
}

/// OpenCV's problem: no upsampling, per-pixel z-buffer, one thread.
#[divan::bench]
fn opencv_mode_no_distortion_1t(b: divan::Bencher) {
    bench_mode(b, RegisterSpec::opencv(), false, 1);
}

#[divan::bench]
fn opencv_mode_color_distortion_1t(b: divan::Bencher) {
    bench_mode(b, RegisterSpec::opencv(), true, 1);
}

/// The same, allocating the 4 MB output each frame.
#[divan::bench]
fn opencv_mode_color_distortion_alloc_1t(b: divan::Bencher) {
    let f = frame();
    let mut reg = Registration::new(&rig(true), RegisterSpec::opencv()).unwrap();
    b.bench_local(|| {
        reg.depth_to_color(divan::black_box(&f.depth), None)
            .unwrap()
    });
}

#[divan::bench(args = [1, 2])]
fn footprint_occlusion(b: divan::Bencher, threads: usize) {
    let spec = RegisterSpec::new(RegisterOptions {
        upsample: Upsample::None,
        occlusion: Occlusion::Footprint,
        ..Default::default()
    })
    .unwrap();
    bench_mode(b, spec, true, threads);
}

#[divan::bench(args = [1, 2])]
fn bilinear(b: divan::Bencher, threads: usize) {
    bench_mode(
        b,
        RegisterSpec::with_upsample(Upsample::Bilinear),
        true,
        threads,
    );
}

#[divan::bench(args = [1, 2])]
fn joint_bilateral(b: divan::Bencher, threads: usize) {
    bench_mode(
        b,
        RegisterSpec::with_upsample(Upsample::JointBilateral),
        true,
        threads,
    );
}

#[divan::bench]
fn color_on_depth_2t(b: divan::Bencher) {
    let f = frame();
    let mut reg = Registration::new(&rig(true), RegisterSpec::default()).unwrap();
    let p = pool(2);
    b.bench_local(|| {
        p.install(|| {
            reg.color_on_depth(divan::black_box(&f.depth), &f.color)
                .unwrap()
        })
    });
}

#[divan::bench]
fn point_cloud_xyz_1t(b: divan::Bencher) {
    let f = frame();
    let reg = Registration::new(&rig(true), RegisterSpec::default()).unwrap();
    b.bench_local(|| reg.point_cloud(divan::black_box(&f.depth), None).unwrap());
}

#[divan::bench]
fn point_cloud_encode_ply_binary(b: divan::Bencher) {
    let f = frame();
    let reg = Registration::new(&rig(true), RegisterSpec::default()).unwrap();
    let cloud = reg.point_cloud(&f.depth, None).unwrap();
    b.bench_local(|| {
        cloud
            .encode(sunlit_register::CloudFormat::PlyBinary)
            .unwrap()
    });
}
