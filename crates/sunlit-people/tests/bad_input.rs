//! Bad input never panics: random and hostile values (NaN, ±inf, huge, negative, zero-size, wrong-size images)
//! through every public entry point. Each case must return a value or an error.

mod common;

use common::ir_camera;
use proptest::prelude::*;
use sunlit_camera::RigidTransform;
use sunlit_core::{BBox, DepthMm, Detection, Image, Rgb8};
use sunlit_people::*;

fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1000.0..1000.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
        1 => Just(-1e300),
        1 => Just(0.0),
    ]
}

fn bbox() -> impl Strategy<Value = BBox> {
    (wild(), wild(), wild(), wild()).prop_map(|(x, y, w, h)| BBox::new(x, y, w, h))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn depth_filter_and_locate(b in bbox(), fill in 0u16..20000, w in 0usize..40, h in 0usize..40, paper in any::<bool>()) {
        let cam = ir_camera();
        let spec = if paper { DepthFilterSpec::paper(1.7, 0.1).unwrap() } else { DepthFilterSpec::default() };
        let f = DepthFilter::new(spec);
        let det = Detection { window: b, person: b, score: 0.0 };
        let full = Image::<DepthMm>::filled(512, 424, fill);
        if let Ok(out) = f.apply(&det, &full, &cam.intrinsics) {
            prop_assert_eq!(out.kept, out.reason.is_none());
            prop_assert!((0.0..=1.0).contains(&out.valid_share));
            let g = GroundPlane::from_height_tilt(1.0, 0.1).unwrap();
            if let Some(p) = locate(&out, &cam, Some(&g), &DepthNoise::default()) {
                prop_assert!(p.camera_m[2] > 0.0);
            }
        }
        // Wrong-size depth is an error, not a panic.
        prop_assert!(f.apply(&det, &Image::<DepthMm>::filled(w, h, fill), &cam.intrinsics).is_err());
    }

    #[test]
    fn specs_reject_nonsense(a in wild(), b in wild(), c in wild(), d in wild()) {
        let finite = [a, b, c, d].iter().all(|v| v.is_finite());
        let inside = |v: f64, lo: f64, hi: f64| v.is_finite() && (lo..=hi).contains(&v);
        // options validated once into a spec: a non-finite value never becomes one
        if !finite {
            prop_assert!(DepthFilterSpec::band(a, b, c, d).is_err());
            prop_assert!(GroundPlane::from_normal_height([a, b, c], d).is_err());
            let n = DepthNoise::new(a, b, c);
            prop_assert!(n.is_err() || [a, b, c].iter().all(|v| v.is_finite()));
        }
        if !(a.is_finite() && b.is_finite()) {
            prop_assert!(DepthFilterSpec::paper(a, b).is_err());
            prop_assert!(GroundPlane::from_height_tilt(a, b).is_err());
            let l = LightingSpec::new(LightingOptions { dark_ev: a, glare_share: b, ..Default::default() });
            prop_assert!(l.is_err());
        }
        if !a.is_finite() {
            prop_assert!(FusionSpec::new(a).is_err());
        }
        // the tracker and follow options: accepted exactly inside their documented ranges
        let opts = TrackerOptions { accel_sigma: a, gate_chi2: b, max_coast_s: c, appearance_gate: d, ..Default::default() };
        let t = TrackerSpec::new(opts);
        prop_assert_eq!(
            t.is_ok(),
            inside(a, 1e-6, 100.0) && inside(b, 1e-6, 1e6) && inside(c, 0.0, 3600.0) && inside(d, 0.0, 1.0)
        );
        let opts = FollowOptions { gate_m: a, max_gate_m: b, max_occluded_s: c, max_lost_s: d, ..Default::default() };
        let f = FollowSpec::new(opts);
        prop_assert_eq!(
            f.is_ok(),
            inside(a, 0.0, 100.0) && inside(b, a, 1000.0) && inside(c, 0.0, 3600.0) && inside(d, c, 36000.0)
        );
        if let Ok(s) = DepthFilterSpec::band(a, b, c, d) {
            prop_assert!(a < b && (0.0..=1.0).contains(&c) && d > 0.0);
            let _ = s;
        }
    }

    #[test]
    fn assignment_with_hostile_costs(rows in 0usize..6, cols in 0usize..6, vals in proptest::collection::vec(wild(), 36)) {
        let c = &vals[..rows * cols];
        if let Ok(a) = assign(c, rows, cols) {
            prop_assert_eq!(a.len(), rows);
            for (i, j) in a.iter().enumerate() {
                if let Some(j) = j {
                    prop_assert!(*j < cols && c[i * cols + j].is_finite());
                }
            }
        }
    }

    #[test]
    fn tracker_and_follow(steps in proptest::collection::vec((0u64..200_000_000, proptest::collection::vec((wild(), wild(), bbox()), 0..6)), 1..25)) {
        let mut t = Tracker::new(TrackerSpec::default());
        let mut f = FollowTarget::new(FollowSpec::default());
        let mut ns = 0u64;
        for (dt, obs) in steps {
            ns = ns.saturating_add(dt);
            let obs: Vec<Observation> = obs.into_iter().map(|(x, z, b)| Observation::at([x, z], b)).collect();
            let finite = obs.iter().all(|o| o.ground_m.iter().all(|v| v.is_finite()));
            match t.update(ns, &obs) {
                Ok(tracks) => {
                    prop_assert!(finite);
                    let tracks = tracks.to_vec();
                    let s = f.update(ns, &tracks);
                    prop_assert!(s.people_in_view <= tracks.len());
                }
                Err(_) => prop_assert!(!finite),
            }
        }
    }

    #[test]
    fn fusion_lighting_and_histograms(b in bbox(), z in wild(), w in 0usize..30, h in 0usize..30, v in any::<u8>()) {
        let cam = ir_camera();
        let mapped = map_box(&b, z, &cam, &cam, &RigidTransform::from_translation([0.05, 0.0, 0.0]));
        if !(z.is_finite() && z > 0.0 && b.is_valid()) {
            prop_assert!(mapped.is_none());
        }
        if let Some(m) = mapped {
            prop_assert!(m.is_valid());
        }
        let img = Image::<Rgb8>::filled(w, h, v);
        let s = LightingStats::measure(&img);
        prop_assert_eq!(s.is_err(), w == 0 || h == 0);
        let hist = ColorHistogram::from_torso(&img, &b);
        if !b.is_valid() || w == 0 || h == 0 {
            prop_assert!(hist.is_none());
        }
        let p = Person3d { camera_m: [z, z, z], camera_cov: [[z; 3]; 3], ground_m: None, ground_cov: None, sigma_z_m: z };
        let l = Located { detection: Detection { window: b, person: b, score: z }, person: p };
        let out = fuse(&[l], &[l, l], &RigidTransform::identity(), ModalityWeights { color: 1.0, ir: 1.0 }, &FusionSpec::default());
        prop_assert!(out.len() <= 3);
    }
}
