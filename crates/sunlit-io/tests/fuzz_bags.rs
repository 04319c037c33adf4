//! Stable stand-in for the cargo-fuzz targets in `fuzz/`: bags written by Sunlit (MCAP plain / zstd / lz4, ROS 1)
//! and single messages of every type in both wire formats are mutated (bit flips, byte runs, cuts, splices,
//! length fields set to extremes) and must index / decode to `Ok` or `Err`, never panic.
//!
//! `SUNLIT_FUZZ_ITERS` (default 2000 per seed) runs it longer.

use std::path::Path;
use sunlit_core::{DepthMm, Image, Rgb8};
use sunlit_io::bag::{Bag, BagFormat, BagSource, BagTopics, BagWriter, McapCompression};
use sunlit_io::recording::Stream;
use sunlit_io::ros::*;
use sunlit_testdata::TempDir;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn iters() -> usize {
    std::env::var("SUNLIT_FUZZ_ITERS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000)
}

fn mutate(rng: &mut Rng, seed: &[u8]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        if b.is_empty() {
            break;
        }
        let i = rng.below(b.len());
        match rng.below(6) {
            0 => b[i] ^= 1 << rng.below(8),
            1 => {
                let v = [0u8, 0xff, 0x7f, 0x80][rng.below(4)];
                for x in b.iter_mut().skip(i).take(1 + rng.below(8)) {
                    *x = v;
                }
            }
            2 => b.truncate(i),
            3 => {
                let j = rng.below(b.len());
                let run: Vec<u8> = b[j..(j + 1 + rng.below(64)).min(b.len())].to_vec();
                b.splice(i..i, run);
            }
            4 => {
                // a little-endian length field set to an extreme
                let v = [u32::MAX, 0, 1 << 31, 0x0100_0000][rng.below(4)].to_le_bytes();
                for (k, x) in b.iter_mut().skip(i).take(4).enumerate() {
                    *x = v[k];
                }
            }
            _ => {
                let n = rng.below(16).min(b.len() - i);
                b.drain(i..i + n);
            }
        }
    }
    b
}

/// How far one input got: 0 not a bag, 1 indexed, 2 read as a recording, 3 at least one frame decoded.
fn exercise_bag(bytes: Vec<u8>) -> usize {
    let Ok(bag) = Bag::from_bytes(Path::new("fuzz.bag"), bytes) else {
        return 0;
    };
    for i in 0..bag.messages.len() {
        let _ = bag.with_message(i, |b| b.len());
    }
    let Ok(src) = BagSource::from_bag(bag, &BagTopics::default()) else {
        return 1;
    };
    let mut stage = 2;
    for s in Stream::ALL {
        if let Some(st) = src.stream(s) {
            for &i in &st.messages {
                if src.load(s, i).is_ok() {
                    stage = 3;
                }
            }
        }
    }
    let _ = src.calibration(Default::default());
    stage
}

/// The unmutated seed must go all the way: indexed without warnings, every frame and the calibration read.
fn check_seed(bytes: &[u8]) {
    let bag = Bag::from_bytes(Path::new("seed.bag"), bytes.to_vec()).unwrap();
    assert!(bag.warnings.is_empty(), "{:?}", bag.warnings);
    assert_eq!(bag.messages.len(), 15);
    let src = BagSource::from_bag(bag, &BagTopics::default()).unwrap();
    let mut frames = 0;
    for s in Stream::ALL {
        let st = src
            .stream(s)
            .unwrap_or_else(|| panic!("no {s:?} stream in the seed"));
        for &i in &st.messages {
            src.load(s, i).unwrap();
            frames += 1;
        }
    }
    assert_eq!(frames, 9);
    src.calibration(Default::default()).unwrap();
}

fn exercise_message(data: &[u8]) {
    for wire in [Wire::Cdr, Wire::Ros1] {
        if let Ok(m) = ImageMsg::decode(data, wire) {
            let _ = depth_from_image(&m);
            let _ = ir_from_image(&m);
            let _ = color_from_image(&m);
            assert_eq!(ImageMsg::decode(&m.encode(wire), wire).unwrap(), m);
        }
        if let Ok(m) = CompressedImageMsg::decode(data, wire) {
            let _ = color_from_compressed(&m);
            let _ = depth_from_compressed(&m);
        }
        if let Ok(m) = CameraInfoMsg::decode(data, wire) {
            let _ = camera_info_from_msg(&m);
        }
        let _ = TfMessage::decode(data, wire);
    }
}

fn header(t: u64) -> Header {
    Header {
        stamp: Time::from_ns(t),
        frame_id: "kinect2_ir_optical_frame".into(),
        seq: 3,
    }
}

fn seed_bags(dir: &Path) -> Vec<Vec<u8>> {
    let cam = sunlit_camera::CameraModel::new(
        sunlit_camera::Intrinsics::new(16, 12, 20.0, 20.0, 8.0, 6.0).unwrap(),
        Default::default(),
    );
    let color_cam = sunlit_camera::CameraModel::new(
        sunlit_camera::Intrinsics::new(8, 6, 10.0, 10.0, 4.0, 3.0).unwrap(),
        Default::default(),
    );
    let mut out = Vec::new();
    for (name, f, c) in [
        ("a.mcap", BagFormat::Mcap, McapCompression::None),
        ("z.mcap", BagFormat::Mcap, McapCompression::Zstd),
        ("l.mcap", BagFormat::Mcap, McapCompression::Lz4),
        ("r.bag", BagFormat::Ros1, McapCompression::None),
    ] {
        let p = dir.join(name);
        let mut w = BagWriter::create(&p, f, c).unwrap();
        let wire = w.wire();
        for k in 0..3u64 {
            let t = 1_000_000_000 + k * 50_000_000;
            let d = Image::<DepthMm>::from_fn(16, 12, |x, y| (x * 100 + y) as u16);
            let c = Image::<Rgb8>::filled(8, 6, 9);
            let msgs = [
                (
                    "/kinect2/sd/image_depth_rect",
                    MsgKind::Image,
                    image_from_u16(&d, header(t)).encode(wire),
                ),
                (
                    "/kinect2/sd/image_ir_rect",
                    MsgKind::Image,
                    image_from_u16(&d, header(t)).encode(wire),
                ),
                (
                    "/kinect2/hd/image_color",
                    MsgKind::Image,
                    image_from_rgb(&c, header(t)).encode(wire),
                ),
                (
                    "/kinect2/sd/camera_info",
                    MsgKind::CameraInfo,
                    camera_info_msg(&cam, header(t)).encode(wire),
                ),
                (
                    "/kinect2/hd/camera_info",
                    MsgKind::CameraInfo,
                    camera_info_msg(&color_cam, header(t)).encode(wire),
                ),
            ];
            for (topic, kind, bytes) in msgs {
                w.write(topic, kind, t, &bytes).unwrap();
            }
        }
        w.finish().unwrap();
        out.push(std::fs::read(&p).unwrap());
    }
    out
}

#[test]
fn mutated_bags_never_panic() {
    let dir = TempDir::new("fuzz-bags");
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for seed in seed_bags(dir.path()) {
        check_seed(&seed);
        let mut reached = [0usize; 4];
        for _ in 0..iters() {
            reached[exercise_bag(mutate(&mut rng, &seed))] += 1;
        }
        // Mutants must reach every stage: ones that all stop at the first check would test nothing past it. A
        // flipped byte inside a chunk fails its CRC (as it should), so most stop at indexing; the share that
        // still decodes frames is small but must not be zero.
        eprintln!("stages reached (not a bag, indexed, recording, frames decoded): {reached:?}");
        assert!(
            reached[3] * 100 >= iters() && reached[0] + reached[1] > 0,
            "stages reached {reached:?}"
        );
    }
}

/// An image, a CameraInfo, a CompressedImage and a TF message, in CDR then ROS 1.
fn message_seeds() -> Vec<Vec<u8>> {
    let cam = sunlit_camera::CameraModel::new(
        sunlit_camera::Intrinsics::new(512, 424, 365.0, 365.0, 256.0, 212.0).unwrap(),
        Default::default(),
    );
    let d = Image::<DepthMm>::from_fn(6, 4, |x, y| (x + y) as u16);
    let mut png = Vec::new();
    image::DynamicImage::new_rgb8(4, 4)
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    let mut out = Vec::new();
    for wire in [Wire::Cdr, Wire::Ros1] {
        out.extend([
            image_from_u16(&d, header(5)).encode(wire),
            camera_info_msg(&cam, header(5)).encode(wire),
            CompressedImageMsg {
                header: header(5),
                format: "png".into(),
                data: png.clone().into(),
            }
            .encode(wire),
            TfMessage {
                transforms: vec![TransformStampedMsg {
                    header: header(5),
                    child_frame_id: "b".into(),
                    translation: [0.0; 3],
                    rotation: [0.0, 0.0, 0.0, 1.0],
                }],
            }
            .encode(wire),
        ]);
    }
    out
}

#[test]
fn mutated_messages_never_panic() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let all = message_seeds();
    for (k, wire) in [Wire::Cdr, Wire::Ros1].into_iter().enumerate() {
        let seeds = &all[4 * k..4 * k + 4];
        // each seed decodes as what it is, so the mutants start from a message that reaches the converters
        depth_from_image(&ImageMsg::decode(&seeds[0], wire).unwrap()).unwrap();
        camera_info_from_msg(&CameraInfoMsg::decode(&seeds[1], wire).unwrap()).unwrap();
        color_from_compressed(&CompressedImageMsg::decode(&seeds[2], wire).unwrap()).unwrap();
        assert_eq!(
            TfMessage::decode(&seeds[3], wire).unwrap().transforms.len(),
            1
        );
        for seed in seeds {
            exercise_message(seed);
            for _ in 0..iters() * 5 {
                exercise_message(&mutate(&mut rng, seed));
            }
        }
    }
}

/// The seeds of the cargo-fuzz targets: the four bags and the messages above, and small images of every kind the
/// decoder reads.
#[test]
fn fuzz_seeds_are_current() {
    let dir = TempDir::new("fuzz-seeds");
    let mut seeds: Vec<(&str, &str, Vec<u8>)> = Vec::new();
    for (name, bytes) in ["a.mcap", "z.mcap", "l.mcap", "r.bag"]
        .into_iter()
        .zip(seed_bags(dir.path()))
    {
        seeds.push(("bag_file", name, bytes));
    }
    for (k, m) in message_seeds().into_iter().enumerate() {
        seeds.push((
            "ros_messages",
            [
                "image",
                "camera_info",
                "compressed",
                "tf",
                "image-ros1",
                "camera_info-ros1",
                "compressed-ros1",
                "tf-ros1",
            ][k],
            m,
        ));
    }
    use sunlit_io::image_io::PngImage;
    let g = Image::<sunlit_core::Gray8>::from_fn(12, 10, |x, y| (x * 20 + y) as u8);
    let d = Image::<DepthMm>::from_fn(12, 10, |x, y| (x * 700 + y) as u16);
    let c = Image::<Rgb8>::from_fn(12, 10, |x, y| (x * 9 + y * 3) as u8);
    seeds.push(("image_decode", "gray8.png", g.to_png().unwrap()));
    seeds.push(("image_decode", "depth16.png", d.to_png().unwrap()));
    seeds.push(("image_decode", "rgb8.png", c.to_png().unwrap()));
    let jpg = dir.path().join("c.jpg");
    sunlit_io::image_io::write_jpeg(&jpg, &c, 90).unwrap();
    seeds.push(("image_decode", "rgb8.jpg", std::fs::read(&jpg).unwrap()));
    let fuzz = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    sunlit_testdata::check_fuzz_seeds(&fuzz, &seeds);
}
