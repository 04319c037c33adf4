use super::*;
use crate::ros::*;
use sunlit_core::{DepthMm, Image, Limits, Rgb8};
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

/// The ROS 1 record writer, again, for hand-made bags (the crate's writer only writes uncompressed chunks).
fn ros1_field(out: &mut Vec<u8>, name: &str, value: &[u8]) {
    out.extend_from_slice(&((name.len() + 1 + value.len()) as u32).to_le_bytes());
    out.extend_from_slice(name.as_bytes());
    out.push(b'=');
    out.extend_from_slice(value);
}

fn ros1_record(out: &mut Vec<u8>, fields: &[(&str, &[u8])], data: &[u8]) {
    let mut h = Vec::new();
    for (n, v) in fields {
        ros1_field(&mut h, n, v);
    }
    out.extend_from_slice(&(h.len() as u32).to_le_bytes());
    out.extend_from_slice(&h);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
}

/// A ROS 1 bag with one bz2 chunk holding one depth image message; the chunk's `size` field says `declared`
/// (`None`: the truth).
fn ros1_bz2_bag(pixels: usize, declared: Option<u32>) -> Vec<u8> {
    let mut chunk = Vec::new();
    let mut conn = Vec::new();
    ros1_field(&mut conn, "topic", b"/kinect2/sd/image_depth_rect");
    ros1_field(&mut conn, "type", b"sensor_msgs/Image");
    ros1_record(
        &mut chunk,
        &[
            ("op", &[0x07]),
            ("conn", &0u32.to_le_bytes()),
            ("topic", b"/kinect2/sd/image_depth_rect"),
        ],
        &conn,
    );
    let img = Image::<DepthMm>::filled(pixels, 1, 1500);
    let msg = image_from_u16(&img, hdr(1_000_000_000, "ir")).encode(Wire::Ros1);
    let mut time = [0u8; 8];
    time[..4].copy_from_slice(&1u32.to_le_bytes());
    ros1_record(
        &mut chunk,
        &[
            ("op", &[0x02]),
            ("conn", &0u32.to_le_bytes()),
            ("time", &time),
        ],
        &msg,
    );
    let mut z = Vec::new();
    std::io::copy(
        &mut bzip2::read::BzEncoder::new(&chunk[..], bzip2::Compression::best()),
        &mut z,
    )
    .unwrap();
    let mut out = b"#ROSBAG V2.0\n".to_vec();
    let size = declared.unwrap_or(chunk.len() as u32);
    let mut body = Vec::new();
    ros1_record(
        &mut body,
        &[
            ("op", &[0x05]),
            ("compression", b"bz2"),
            ("size", &size.to_le_bytes()),
        ],
        &z,
    );
    let index_pos = (out.len() + 4096 + body.len()) as u64;
    let mut h = Vec::new();
    ros1_record(
        &mut h,
        &[
            ("op", &[0x03]),
            ("index_pos", &index_pos.to_le_bytes()),
            ("conn_count", &1u32.to_le_bytes()),
            ("chunk_count", &1u32.to_le_bytes()),
        ],
        &[],
    );
    // the bag header record is padded to 4096 bytes, as rosbag writes it
    let pad = 4096 - h.len();
    let mut hdr_rec = Vec::new();
    let hl = u32::from_le_bytes([h[0], h[1], h[2], h[3]]) as usize;
    hdr_rec.extend_from_slice(&h[..4 + hl]);
    hdr_rec.extend_from_slice(&(pad as u32).to_le_bytes());
    hdr_rec.extend(std::iter::repeat_n(b' ', pad));
    out.extend_from_slice(&hdr_rec);
    out.extend_from_slice(&body);
    // connection record of the index, where index_pos points
    ros1_record(
        &mut out,
        &[
            ("op", &[0x07]),
            ("conn", &0u32.to_le_bytes()),
            ("topic", b"/kinect2/sd/image_depth_rect"),
        ],
        &conn,
    );
    out
}

#[test]
fn decompression_is_bounded_by_the_declared_size_and_the_limit() {
    let small = Limits {
        max_decompressed_bytes: 1 << 20,
        ..Limits::DEFAULT
    };
    // ROS 1 bz2: a chunk of ~4 MB that compresses to a few hundred bytes
    let bag = ros1_bz2_bag(2 << 20, None);
    assert!(bag.len() < 10_000, "{}", bag.len());
    let b = Bag::from_bytes_with(Path::new("bz2.bag"), bag.clone(), &Limits::DEFAULT).unwrap();
    assert!(b.warnings.is_empty(), "{:?}", b.warnings);
    assert_eq!(b.messages.len(), 1);
    let img = b
        .with_message(0, |m| depth_from_image(&ImageMsg::decode(m, Wire::Ros1)?))
        .unwrap()
        .unwrap();
    assert_eq!(img.size(), (2 << 20, 1));
    let b = Bag::from_bytes_with(Path::new("bz2.bag"), bag, &small).unwrap();
    assert_eq!(b.messages.len(), 0);
    let w = b.warnings.join("\n");
    assert!(
        w.contains("exceeds the limit") && w.contains("--max-decompressed-bytes"),
        "{w}"
    );
    // a size field claiming 3 GiB is refused before anything is decompressed; one that lies low is caught after
    let b = Bag::from_bytes_with(
        Path::new("lie.bag"),
        ros1_bz2_bag(64, Some(3 << 30)),
        &Limits::DEFAULT,
    )
    .unwrap();
    assert_eq!(b.messages.len(), 0);
    assert!(
        b.warnings.join("\n").contains("3221225472"),
        "{:?}",
        b.warnings
    );
    let b = Bag::from_bytes_with(
        Path::new("low.bag"),
        ros1_bz2_bag(64, Some(10)),
        &Limits::DEFAULT,
    )
    .unwrap();
    assert_eq!(b.messages.len(), 0);
    assert!(
        b.warnings.join("\n").contains("more than 10 bytes"),
        "{:?}",
        b.warnings
    );
    // MCAP zstd: the same bound
    let dir = TempDir::new("bags-bomb");
    let p = dir.path().join("z.mcap");
    let mut w = BagWriter::create(&p, BagFormat::Mcap, McapCompression::Zstd).unwrap();
    let m = image_from_u16(&Image::<DepthMm>::filled(1 << 20, 1, 7), hdr(5, "ir"));
    w.write(
        "/kinect2/sd/image_depth_rect",
        MsgKind::Image,
        5,
        &m.encode(w.wire()),
    )
    .unwrap();
    w.finish().unwrap();
    assert!(std::fs::metadata(&p).unwrap().len() < 20_000);
    assert_eq!(Bag::open(&p).unwrap().messages.len(), 1);
    let b = Bag::open_with(&p, &small).unwrap();
    assert_eq!(b.messages.len(), 0);
    assert!(
        b.warnings.join("\n").contains("exceeds the limit"),
        "{:?}",
        b.warnings
    );
}

#[test]
fn uncompressed_mcap_chunks_have_their_crc_and_sizes_checked() {
    let dir = TempDir::new("bags-crc");
    let p = dir.path().join("a.mcap");
    write_bag(&p, BagFormat::Mcap, McapCompression::None, 6);
    let full = std::fs::read(&p).unwrap();
    assert_eq!(Bag::from_bytes(&p, full.clone()).unwrap().messages.len(), 9);
    // a flipped byte inside the first depth image's pixels
    let bag = Bag::from_bytes(&p, full.clone()).unwrap();
    let Loc::File { start, len } = bag.messages[0].loc else {
        panic!("uncompressed messages are read in place")
    };
    let mut b = full.clone();
    b[start + len - 10] ^= 0x01;
    let bag = Bag::from_bytes(&p, b).unwrap();
    assert!(bag.messages.len() < 9);
    assert!(
        bag.warnings.join("\n").contains("CRC mismatch"),
        "{:?}",
        bag.warnings
    );
    // the chunk's uncompressed size field changed: the chunk is damaged
    let mut chunk_at = 8;
    while full[chunk_at] != 0x06 {
        let len = u64::from_le_bytes(full[chunk_at + 1..chunk_at + 9].try_into().unwrap());
        chunk_at += 9 + len as usize;
    }
    let mut b = full.clone();
    // opcode, record length (8), start, end (16): the uncompressed size follows
    b[chunk_at + 9 + 16] ^= 0x40;
    let bag = Bag::from_bytes(&p, b).unwrap();
    assert!(
        bag.warnings.join("\n").contains("uncompressed size"),
        "{:?}",
        bag.warnings
    );
}

#[test]
fn ros1_bags_cut_at_a_record_boundary_or_with_wrong_sizes_say_so() {
    let dir = TempDir::new("bags-idx");
    let p = dir.path().join("r.bag");
    write_bag(&p, BagFormat::Ros1, McapCompression::None, 8);
    let full = std::fs::read(&p).unwrap();
    let at = full.windows(10).position(|w| w == b"index_pos=").unwrap() + 10;
    let index_pos = u64::from_le_bytes(full[at..at + 8].try_into().unwrap()) as usize;
    assert!(index_pos < full.len());
    // cut exactly where the index begins: every record before it is whole
    let bag = Bag::from_bytes(&p, full[..index_pos].to_vec()).unwrap();
    assert_eq!(bag.messages.len(), 12);
    let w = bag.warnings.join("\n");
    assert!(
        w.contains("truncated") && w.contains(&index_pos.to_string()),
        "{w}"
    );
    // an index_pos of 0: never closed
    let mut b = full.clone();
    b[at..at + 8].copy_from_slice(&0u64.to_le_bytes());
    assert!(Bag::from_bytes(&p, b)
        .unwrap()
        .warnings
        .join("\n")
        .contains("never closed"));
    // the uncompressed chunk's size field disagrees with its data
    let s = full.windows(5).position(|w| w == b"size=").unwrap() + 5;
    let mut b = full.clone();
    b[s] ^= 0x01;
    let bag = Bag::from_bytes(&p, b).unwrap();
    assert_eq!(bag.messages.len(), 0);
    assert!(
        bag.warnings.join("\n").contains("size field"),
        "{:?}",
        bag.warnings
    );
}
