//! Bad input gives a clear error, never a panic: images, models, and mutated model files (the stable,
//! CI-run counterpart of the cargo-fuzz targets in `fuzz/`).
use sunlit_core::{Gray8, Image, Rgb8};
use sunlit_hog::{Detector, DetectorSpec, HogError, HogParams, Model};

#[test]
fn images_too_small_or_empty() {
    let det = Detector::new(
        Model::builtin("opencv-default").unwrap(),
        DetectorSpec::default(),
    )
    .unwrap();
    assert!(matches!(
        det.detect_gray(&Image::<Gray8>::new(0, 0)),
        Err(HogError::EmptyImage { .. })
    ));
    let e = det.detect_rgb(&Image::<Rgb8>::new(63, 200)).unwrap_err();
    assert!(
        matches!(
            e,
            HogError::ImageTooSmall {
                width: 63,
                height: 200,
                win_width: 64,
                win_height: 128,
                ..
            }
        ),
        "{e}"
    );
    assert!(
        e.to_string().contains("smaller than the 64x128 window"),
        "{e}"
    );
    let spec = HogParams::default().validate().unwrap();
    assert!(matches!(
        spec.compute_gray(&Image::<Gray8>::new(64, 127)),
        Err(HogError::ImageTooSmall { .. })
    ));
    assert!(spec
        .block_map_gray(&Image::<Gray8>::new(64, 128), (0, 0), (3, 8))
        .is_err());
    // Upscaling rescues a small image (far people), and the detections come back in input coordinates.
    let up = Detector::new(
        Model::builtin("opencv-default").unwrap(),
        DetectorSpec::builder().upscale(2.0).build().unwrap(),
    )
    .unwrap();
    assert!(up
        .detect_gray(&Image::<Gray8>::filled(40, 70, 9))
        .unwrap()
        .is_empty());
    // A window outside the map or off its grid is an error, not a panic.
    let map = spec
        .block_map_gray(&Image::<Gray8>::new(64, 128), (0, 0), (8, 8))
        .unwrap();
    let mut d = vec![0f32; 3780];
    assert!(matches!(
        map.window_descriptor(&spec, 8, 0, &mut d),
        Err(HogError::WindowOutside { .. })
    ));
    assert!(map.window_descriptor(&spec, 0, 0, &mut d[..10]).is_err());
}

#[test]
fn model_geometry_and_values() {
    let e = Model::new(HogParams::default(), vec![0.0; 1980], 0.0).unwrap_err();
    assert!(
        matches!(
            e,
            HogError::ModelLength {
                actual: 1980,
                expected: 3780,
                ..
            }
        ),
        "{e}"
    );
    let mut w = vec![0.1f32; 3780];
    w[100] = f32::NAN;
    assert!(matches!(
        Model::new(HogParams::default(), w, 0.0),
        Err(HogError::NonFinite { index: 100, .. })
    ));
    let yaml = Model::builtin("opencv-default")
        .unwrap()
        .to_opencv_yaml()
        .replace("winSize: [ 64, 128 ]", "winSize: [ 48, 96 ]");
    assert!(matches!(
        Model::from_opencv_yaml(&yaml),
        Err(HogError::ModelLength {
            actual: 3781,
            expected: 1980,
            ..
        })
    ));
    let xml = Model::builtin("opencv-daimler")
        .unwrap()
        .to_opencv_xml()
        .replace("<nbins>9</nbins>", "<nbins>nine</nbins>");
    let e = Model::from_opencv_xml(&xml).unwrap_err();
    assert!(
        matches!(&e, HogError::Parse { field, .. } if field == "nbins"),
        "{e}"
    );
    assert!(Model::from_opencv_xml("<opencv_storage><h><winSize>64 128</winSize></h>").is_err());
    assert!(matches!(
        Model::from_plain("", (64, 128)),
        Err(HogError::ModelLength { actual: 0, .. })
    ));
}

/// xorshift64*: deterministic mutations without a dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Byte-level mutations of a real file: flips, deletions, insertions of syntax characters, truncation, splices.
fn mutate(rng: &mut Rng, base: &[u8]) -> Vec<u8> {
    let mut b = base.to_vec();
    for _ in 0..1 + rng.below(4) {
        if b.is_empty() {
            break;
        }
        let i = rng.below(b.len());
        match rng.below(6) {
            0 => b[i] ^= 1 << rng.below(8),
            1 => {
                let n = rng.below(64).min(b.len() - i);
                b.drain(i..i + n);
            }
            2 => b.insert(i, b"[]{}<>/:,-.e#\n 9nan"[rng.below(19)]),
            3 => b.truncate(i),
            4 => {
                let j = rng.below(b.len());
                let n = rng.below(200).min(b.len() - j);
                let chunk = b[j..j + n].to_vec();
                b.splice(i..i, chunk);
            }
            _ => b[i] = rng.next() as u8,
        }
    }
    b
}

fn fuzz(name: &str, base: String, iters: usize, parse: impl Fn(&str) -> Result<Model, HogError>) {
    let mut rng = Rng(0x5EED_0000 ^ name.len() as u64);
    let (mut ok, mut err) = (0, 0);
    for _ in 0..iters {
        let bytes = mutate(&mut rng, base.as_bytes());
        let Ok(text) = std::str::from_utf8(&bytes) else {
            continue;
        };
        match parse(text) {
            Ok(_) => ok += 1,
            Err(e) => {
                assert!(!e.to_string().is_empty());
                err += 1;
            }
        }
    }
    eprintln!("{name}: {iters} mutations, {ok} parsed, {err} clear errors, 0 panics");
    assert!(
        err > 0,
        "{name}: mutations never produced an error, the fuzzer is not reaching the parser"
    );
}

#[test]
fn fuzz_model_yaml() {
    let m = Model::builtin("opencv-daimler").unwrap();
    fuzz("yaml", m.to_opencv_yaml(), 1500, Model::from_opencv_yaml);
}

#[test]
fn fuzz_model_xml() {
    let m = Model::builtin("opencv-daimler").unwrap();
    fuzz("xml", m.to_opencv_xml(), 1500, Model::from_opencv_xml);
}

#[test]
fn fuzz_model_plain() {
    let m = Model::builtin("opencv-daimler").unwrap();
    fuzz("plain", m.to_plain(), 1500, |t| {
        Model::from_plain(t, (48, 96))
    });
}

/// The seeds of the cargo-fuzz model targets: a small (16x32 window) model in each OpenCV format and plain.
#[test]
fn fuzz_seeds_are_current() {
    let params = HogParams {
        window: (16, 32),
        ..HogParams::default()
    };
    let n = params.validate().unwrap().descriptor_len();
    let m = Model::new(
        params,
        (0..n)
            .map(|i| ((i * 37 % 17) as f32 - 8.0) / 64.0)
            .collect(),
        -0.5,
    )
    .unwrap();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    sunlit_testdata::check_fuzz_seeds(
        &dir,
        &[
            ("model_yaml", "small.yml", m.to_opencv_yaml().into_bytes()),
            ("model_xml", "small.xml", m.to_opencv_xml().into_bytes()),
            ("model_plain", "small.txt", m.to_plain().into_bytes()),
        ],
    );
}
