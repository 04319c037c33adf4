//! Reading image messages from bags: open + index, then decode every image into typed images.
//! Throughput is in bytes of image message payload. Kinect v2 sizes: depth + IR 512x424 16UC1, colour 1920x1080 rgb8.
//!
//!   nice -n 15 cargo bench -p sunlit-io --bench bag_read

use divan::counter::BytesCount;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use sunlit_core::{DepthMm, Image, Rgb8};
use sunlit_io::bag::{BagFormat, BagWriter, McapCompression};
use sunlit_io::recording::{Recording, Stream};
use sunlit_io::ros::*;

const FRAMES: u64 = 30;

fn write(path: &Path, format: BagFormat, comp: McapCompression) -> u64 {
    let mut w = BagWriter::create(path, format, comp).unwrap();
    let wire = w.wire();
    let d = Image::<DepthMm>::from_fn(512, 424, |x, y| ((x * 7 + y * 13) % 4500) as u16);
    let c = Image::<Rgb8>::from_fn(1920, 1080, |x, y| ((x + y) % 251) as u8);
    let mut bytes = 0;
    for k in 0..FRAMES {
        let t = 1_000_000_000 + k * 33_000_000;
        let h = |f: &str| Header {
            stamp: Time::from_ns(t),
            frame_id: f.into(),
            seq: 0,
        };
        for (topic, m) in [
            ("/kinect2/sd/image_depth_rect", image_from_u16(&d, h("ir"))),
            ("/kinect2/sd/image_ir_rect", image_from_u16(&d, h("ir"))),
            ("/kinect2/hd/image_color", image_from_rgb(&c, h("rgb"))),
        ] {
            bytes += m.data.len() as u64;
            w.write(topic, MsgKind::Image, t, &m.encode(wire)).unwrap();
        }
    }
    w.finish().unwrap();
    bytes
}

struct Fixture {
    _dir: PathBuf,
    mcap: PathBuf,
    mcap_zstd: PathBuf,
    ros1: PathBuf,
    bytes: u64,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("sunlit-bench-bags-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let mcap = dir.join("a.mcap");
        let mcap_zstd = dir.join("z.mcap");
        let ros1 = dir.join("r.bag");
        let bytes = write(&mcap, BagFormat::Mcap, McapCompression::None);
        write(&mcap_zstd, BagFormat::Mcap, McapCompression::Zstd);
        write(&ros1, BagFormat::Ros1, McapCompression::None);
        Fixture {
            _dir: dir,
            mcap,
            mcap_zstd,
            ros1,
            bytes,
        }
    })
}

/// Opens, indexes, and decodes every depth, IR and colour frame.
fn read_all(path: &Path) -> usize {
    let rec = Recording::open(path).unwrap();
    let mut n = 0;
    for s in Stream::ALL {
        for f in rec.stream(s) {
            divan::black_box(rec.load_one(s, &f.source).unwrap());
            n += 1;
        }
    }
    n
}

#[divan::bench(sample_count = 10)]
fn mcap_uncompressed(b: divan::Bencher) {
    let f = fixture();
    b.counter(BytesCount::new(f.bytes))
        .bench(|| assert_eq!(read_all(&f.mcap), 90));
}

#[divan::bench(sample_count = 5)]
fn mcap_zstd(b: divan::Bencher) {
    let f = fixture();
    b.counter(BytesCount::new(f.bytes))
        .bench(|| assert_eq!(read_all(&f.mcap_zstd), 90));
}

#[divan::bench(sample_count = 10)]
fn ros1_uncompressed(b: divan::Bencher) {
    let f = fixture();
    b.counter(BytesCount::new(f.bytes))
        .bench(|| assert_eq!(read_all(&f.ros1), 90));
}

/// The `mcap` crate's own streaming reader over the same file (raw message bytes, no image decode), for scale.
#[divan::bench(sample_count = 10)]
fn mcap_crate_message_stream(b: divan::Bencher) {
    let f = fixture();
    let bytes = std::fs::read(&f.mcap).unwrap();
    b.counter(BytesCount::new(f.bytes)).bench(|| {
        let mut n = 0;
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            divan::black_box(m.unwrap().data.len());
            n += 1;
        }
        assert_eq!(n, 90);
    });
}

fn main() {
    divan::main();
    let _ = std::fs::remove_dir_all(&fixture()._dir);
}
