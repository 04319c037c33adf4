//! Bad input gives a structured error naming what is wrong, never a panic.

mod common;

use proptest::prelude::*;
use sunlit_camera::{
    CameraError, CameraModel, Distortion, Intrinsics, RgbdCalibration, RigidTransform,
};
use sunlit_core::{DepthMm, Image, Ir16, Rgb8};
use sunlit_register::synth::{Material, Scene, Shape};
use sunlit_register::{
    Occlusion, RegisterError, RegisterOptions, RegisterSpec, Registration, Upsample,
};

fn small_rig() -> RgbdCalibration {
    RgbdCalibration {
        color: CameraModel::new(
            Intrinsics::new(96, 54, 53.0, 53.0, 47.5, 26.5).unwrap(),
            Distortion::default(),
        ),
        depth: CameraModel::new(
            Intrinsics::new(64, 53, 45.6, 45.6, 31.5, 26.0).unwrap(),
            Distortion::default(),
        ),
        color_from_depth: RigidTransform::from_translation([-0.052, 0.0, 0.0]),
        depth_shift_mm: 0.0,
    }
}

fn field_of(e: &RegisterError) -> String {
    match e {
        RegisterError::Camera(CameraError::InvalidParameter { field, .. }) => field.clone(),
        other => panic!("expected an invalid calibration field, got {other:?}"),
    }
}

#[test]
fn degenerate_calibrations_are_rejected_naming_the_field() {
    let mut c = small_rig();
    c.depth.intrinsics.fx = 0.0;
    assert_eq!(
        field_of(&Registration::new(&c, RegisterSpec::default()).unwrap_err()),
        "depth.fx"
    );
    let mut c = small_rig();
    c.color.intrinsics.cy = f64::NAN;
    assert_eq!(
        field_of(&Registration::new(&c, RegisterSpec::default()).unwrap_err()),
        "color.cy"
    );
    let mut c = small_rig();
    c.color.distortion.k2 = f64::INFINITY;
    assert_eq!(
        field_of(&Registration::new(&c, RegisterSpec::default()).unwrap_err()),
        "color.k2"
    );
    let mut c = small_rig();
    c.color_from_depth = RigidTransform::from_rodrigues([f64::NAN, 0.0, 0.0], [0.0; 3]);
    assert_eq!(
        field_of(&Registration::new(&c, RegisterSpec::default()).unwrap_err()),
        "color_from_depth"
    );
    let mut c = small_rig();
    c.depth_shift_mm = f64::NAN;
    assert_eq!(
        field_of(&Registration::new(&c, RegisterSpec::default()).unwrap_err()),
        "depth_shift_mm"
    );
    let mut c = small_rig();
    c.depth.intrinsics.width = 0;
    assert!(Registration::new(&c, RegisterSpec::default()).is_err());
}

#[test]
fn image_sizes_that_disagree_with_the_calibration() {
    let c = small_rig();
    let mut reg =
        Registration::new(&c, RegisterSpec::with_upsample(Upsample::JointBilateral)).unwrap();
    let depth = Image::<DepthMm>::filled(64, 53, 2000);
    let color = Image::<Rgb8>::new(96, 54);
    let e = reg
        .depth_to_color(&Image::<DepthMm>::new(512, 424), Some(&color))
        .unwrap_err();
    assert!(
        matches!(&e, RegisterError::Camera(CameraError::ImageSize { what, actual_width: 512, .. }) if what == "depth image"),
        "{e}"
    );
    assert!(e.to_string().contains("depth image"), "{e}");
    let e = reg
        .depth_to_color(&depth, Some(&Image::<Rgb8>::new(95, 54)))
        .unwrap_err();
    assert!(e.to_string().contains("color image"), "{e}");
    assert_eq!(
        reg.depth_to_color(&depth, None).unwrap_err(),
        RegisterError::MissingGuide
    );
    let mut wrong_out = Image::<DepthMm>::new(10, 10);
    assert!(reg
        .depth_to_color_into(&depth, Some(&color), &mut wrong_out)
        .is_err());
    assert!(reg
        .color_on_depth(&depth, &Image::<Rgb8>::new(10, 10))
        .is_err());
    assert!(reg
        .color_on_depth(&Image::<DepthMm>::new(3, 3), &color)
        .is_err());
    let on_color = Image::<DepthMm>::new(96, 54);
    assert!(reg
        .ir_on_color(&on_color, &Image::<Ir16>::new(10, 10))
        .is_err());
    assert!(reg
        .ir_on_color(&depth, &Image::<Ir16>::new(64, 53))
        .is_err());
    assert!(reg.point_cloud(&Image::<DepthMm>::new(1, 1), None).is_err());
}

#[test]
fn invalid_options_are_rejected_naming_the_option() {
    let bad = |o: RegisterOptions| match RegisterSpec::new(o).unwrap_err() {
        RegisterError::InvalidOption { field, .. } => field,
        other => panic!("{other:?}"),
    };
    assert_eq!(
        bad(RegisterOptions {
            max_jump: 0.0,
            ..Default::default()
        }),
        "max_jump"
    );
    assert_eq!(
        bad(RegisterOptions {
            occlusion_tolerance: f64::NAN,
            ..Default::default()
        }),
        "occlusion_tolerance"
    );
    assert_eq!(
        bad(RegisterOptions {
            jbu_radius: 0,
            ..Default::default()
        }),
        "jbu_radius"
    );
    assert_eq!(
        bad(RegisterOptions {
            jbu_sigma_color: -1.0,
            ..Default::default()
        }),
        "jbu_sigma_color"
    );
    assert!("joint-bilateral".parse::<Upsample>().is_ok());
    let e = "cubic".parse::<Upsample>().unwrap_err();
    assert!(
        e.to_string().contains("`upsample`") && e.to_string().contains("cubic"),
        "{e}"
    );
}

#[test]
fn invalid_scenes_are_rejected() {
    let s = Scene::new().with(
        Shape::Box {
            center: [0.0; 3],
            half_size: [0.1, -0.1, 0.1],
            yaw: 0.0,
        },
        Material::flat([0; 3], 0.5),
    );
    let e = sunlit_register::synth::render_rig(&s, &small_rig(), &RigidTransform::identity())
        .unwrap_err();
    assert!(
        matches!(
            e,
            RegisterError::InvalidScene {
                index: 0,
                field: "box",
                ..
            }
        ),
        "{e}"
    );
    let s = Scene::new().with(
        Shape::Plane {
            point: [0.0; 3],
            normal: [0.0, 0.0, 1.0],
        },
        Material::flat([0; 3], 1.5),
    );
    assert!(s.validate().is_err());
}

fn spec(i: u8) -> RegisterSpec {
    match i % 5 {
        0 => RegisterSpec::opencv(),
        1 => RegisterSpec::new(RegisterOptions {
            upsample: Upsample::None,
            occlusion: Occlusion::Footprint,
            ..Default::default()
        })
        .unwrap(),
        2 => RegisterSpec::with_upsample(Upsample::Nearest),
        3 => RegisterSpec::with_upsample(Upsample::Bilinear),
        _ => RegisterSpec::with_upsample(Upsample::JointBilateral),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]
    /// Fuzz-style: any depth values, extreme but valid rigs (strong distortion, large rotations / baselines,
    /// depth shifts), every mode: registration never panics and output stays colour-sized.
    #[test]
    fn arbitrary_frames_and_rigs_never_panic(
        depth in proptest::collection::vec(any::<u16>(), 64 * 53),
        k in proptest::array::uniform5(-2.0..2.0f64),
        r in proptest::array::uniform3(-3.2..3.2f64),
        t in proptest::array::uniform3(-2.0..2.0f64),
        shift in -500.0..500.0f64,
        mode in any::<u8>(),
    ) {
        let mut c = small_rig();
        c.color.distortion = Distortion { k1: k[0], k2: k[1], p1: k[2] * 0.1, p2: k[3] * 0.1, k3: k[4] };
        c.depth.distortion = Distortion { k1: k[1] * 0.2, k2: k[0] * 0.1, p1: 0.0, p2: 0.0, k3: 0.0 };
        c.color_from_depth = RigidTransform::from_rodrigues(r, t);
        c.depth_shift_mm = shift;
        let mut reg = Registration::new(&c, spec(mode)).unwrap();
        let depth = Image::<DepthMm>::from_vec(64, 53, depth).unwrap();
        let color = Image::<Rgb8>::from_fn(96, 54, |x, y| (x * 7 + y * 3) as u8);
        let out = reg.depth_to_color(&depth, Some(&color)).unwrap();
        prop_assert_eq!(out.size(), (96, 54));
        let cod = reg.color_on_depth(&depth, &color).unwrap();
        prop_assert_eq!(cod.valid.size(), (64, 53));
        let ir = reg.ir_on_color(&out, &Image::<Ir16>::filled(64, 53, 100)).unwrap();
        prop_assert_eq!(ir.size(), (96, 54));
        let cloud = reg.point_cloud(&depth, Some(&cod)).unwrap();
        prop_assert!(cloud.len() <= 64 * 53);
    }
}
