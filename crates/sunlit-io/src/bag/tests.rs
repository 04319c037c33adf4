use super::*;
use crate::ros::*;
use sunlit_core::{DepthMm, Image, Rgb8};
use sunlit_testdata::TempDir;

fn depth(k: u16) -> Image<DepthMm> {
    Image::from_fn(64, 48, |x, y| (x as u16 * 31 + y as u16 * 7 + k) % 9000)
}

fn hdr(t: u64, frame: &str) -> Header {
    Header {
        stamp: Time::from_ns(t),
        frame_id: frame.into(),
        seq: 0,
    }
}

/// Writes `n` depth frames (100 ms apart, stamps 5 ms before the log time) and colour frames every other one.
fn write_bag(path: &Path, format: BagFormat, comp: McapCompression, n: u16) {
    let mut w = BagWriter::create(path, format, comp).unwrap();
    let wire = w.wire();
    for k in 0..n {
        let t = 1_000_000_000 + k as u64 * 100_000_000;
        let m = image_from_u16(&depth(k), hdr(t - 5_000_000, "ir"));
        w.write(
            "/kinect2/sd/image_depth_rect",
            MsgKind::Image,
            t,
            &m.encode(wire),
        )
        .unwrap();
        if k % 2 == 0 {
            let c = Image::<Rgb8>::filled(8, 4, k as u8);
            let m = image_from_rgb(&c, hdr(t, "rgb"));
            w.write(
                "/kinect2/hd/image_color",
                MsgKind::Image,
                t,
                &m.encode(wire),
            )
            .unwrap();
        }
    }
    w.finish().unwrap();
}

fn check(bag: &Bag, n: u16) {
    assert!(bag.warnings.is_empty(), "{:?}", bag.warnings);
    let d = bag.messages_on("/kinect2/sd/image_depth_rect");
    assert_eq!(d.len(), n as usize);
    for (k, &i) in d.iter().enumerate() {
        let wire = bag.connection_of(i).wire.unwrap();
        let img = bag
            .with_message(i, |b| depth_from_image(&ImageMsg::decode(b, wire)?))
            .unwrap()
            .unwrap();
        assert_eq!(img, depth(k as u16));
        let m = bag.messages[i];
        assert_eq!(m.timestamp_ns(), m.log_time_ns - 5_000_000);
    }
    assert_eq!(
        bag.messages_on("/kinect2/hd/image_color").len(),
        n.div_ceil(2) as usize
    );
    assert_eq!(bag.topics().len(), 2);
}

#[test]
fn mcap_and_ros1_round_trip_every_compression() {
    let dir = TempDir::new("bags");
    for (name, format, comp) in [
        ("a.mcap", BagFormat::Mcap, McapCompression::None),
        ("z.mcap", BagFormat::Mcap, McapCompression::Zstd),
        ("l.mcap", BagFormat::Mcap, McapCompression::Lz4),
        ("r.bag", BagFormat::Ros1, McapCompression::None),
    ] {
        let p = dir.path().join(name);
        write_bag(&p, format, comp, 60);
        let bag = Bag::open(&p).unwrap();
        assert_eq!(bag.format, format);
        check(&bag, 60);
        assert_eq!(
            bag.topics()[1].msg_type,
            if format == BagFormat::Mcap {
                "sensor_msgs/msg/Image"
            } else {
                "sensor_msgs/Image"
            }
        );
    }
}

#[test]
fn our_mcap_reads_like_the_mcap_crate_reads_it() {
    let dir = TempDir::new("bags-x");
    let p = dir.path().join("z.mcap");
    write_bag(&p, BagFormat::Mcap, McapCompression::Zstd, 30);
    let bytes = std::fs::read(&p).unwrap();
    let theirs: Vec<(String, u64, Vec<u8>)> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            (m.channel.topic.clone(), m.log_time, m.data.into_owned())
        })
        .collect();
    let bag = Bag::open(&p).unwrap();
    let ours: Vec<(String, u64, Vec<u8>)> = (0..bag.messages.len())
        .map(|i| {
            (
                bag.connection_of(i).topic.clone(),
                bag.messages[i].log_time_ns,
                bag.with_message(i, |b| b.to_vec()).unwrap(),
            )
        })
        .collect();
    assert_eq!(ours.len(), 45);
    assert_eq!(ours, theirs);
    // and mcap's own summary finds the chunk and message indexes we wrote
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert!(!summary.chunk_indexes.is_empty());
}

#[test]
fn truncated_bags_keep_what_came_before_and_say_so() {
    let dir = TempDir::new("bags-t");
    for (name, format) in [("a.mcap", BagFormat::Mcap), ("r.bag", BagFormat::Ros1)] {
        let p = dir.path().join(name);
        write_bag(&p, format, McapCompression::None, 40);
        let full = std::fs::read(&p).unwrap();
        for cut in [full.len() * 2 / 3, full.len() / 3, 20] {
            let t = dir.path().join(format!("cut-{cut}-{name}"));
            std::fs::write(&t, &full[..cut]).unwrap();
            let bag = Bag::open(&t).unwrap();
            assert!(!bag.warnings.is_empty(), "{name} cut at {cut}");
            assert!(bag.messages.len() < 60);
            for i in 0..bag.messages.len() {
                bag.with_message(i, |b| b.len()).unwrap();
            }
        }
        // a zstd MCAP whose chunk data is damaged: the chunk is skipped with a warning
        let z = dir.path().join(format!("z-{name}.mcap"));
        write_bag(&z, BagFormat::Mcap, McapCompression::Zstd, 10);
        let mut b = std::fs::read(&z).unwrap();
        let mid = 150; // inside the first chunk's compressed records
        for v in &mut b[mid..mid + 64] {
            *v ^= 0x5a;
        }
        std::fs::write(&z, &b).unwrap();
        let bag = Bag::open(&z).unwrap();
        assert!(!bag.warnings.is_empty());
    }
    let junk = dir.path().join("junk.bag");
    std::fs::write(&junk, b"hello").unwrap();
    assert!(Bag::open(&junk)
        .unwrap_err()
        .to_string()
        .contains("not a bag"));
}

#[test]
fn unfinished_writer_leaves_nothing() {
    let dir = TempDir::new("bags-w");
    let p = dir.path().join("a.mcap");
    {
        let mut w = BagWriter::create(&p, BagFormat::Mcap, McapCompression::None).unwrap();
        w.write("/x", MsgKind::Image, 1, &[0, 1, 0, 0]).unwrap();
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    write_bag(&p, BagFormat::Mcap, McapCompression::None, 1);
    assert!(BagWriter::create(&p, BagFormat::Mcap, McapCompression::None).is_err());
}
