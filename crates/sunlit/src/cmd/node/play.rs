//! `sunlit node play RECORDING`: a recording (folder or bag) published as camera topics, like a live Kinect v2:
//! `CameraInfo` beside every image, the depth camera's pose on `/tf_static`, stamps from the wall clock.

use super::{now_ns, publish_err, Common};
use anyhow::Context as _;
use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use sunlit_io::calib::load_calibration;
use sunlit_io::recording::{Recording, Stream, StreamImage};
use sunlit_io::ros;
use sunlit_io::ros2::msg;
use sunlit_io::ros2::{camera_publisher_qos, latched_qos, Publisher, Ros2Node};

#[derive(clap::Args, Debug)]
pub struct PlayArgs {
    #[command(flatten)]
    pub common: Common,
    /// Recording folder or bag.
    pub recording: PathBuf,
    /// Frames per second of the depth stream (other streams keep their offsets to it).
    #[arg(long, default_value_t = 30.0)]
    pub rate: f64,
    /// Play the recording this many times.
    #[arg(long, default_value_t = 1)]
    pub repeat: usize,
    /// Wait up to this many seconds for a subscriber before publishing.
    #[arg(long, default_value_t = 10.0)]
    pub wait_s: f64,
    /// Streams to publish: depth, ir, color (default: depth and IR).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "depth,ir")]
    pub streams: Vec<crate::cmd::record::StreamArg>,
    /// Write `frame,stream,stamp_ns` of every published image here.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Calibration published as `CameraInfo` + `/tf_static` (default: the recording's own).
    #[arg(long)]
    pub calib: Option<PathBuf>,
    /// Also publish each stream as `sensor_msgs/CompressedImage` on `<topic>/compressed` (16-bit PNG depth and
    /// IR, JPEG colour), as image_transport does beside the raw topic.
    #[arg(long)]
    pub compressed: bool,
}

/// One image of the recording, ready to publish (stamped when published).
struct PlayEvent {
    offset_ns: u64,
    publisher: usize,
    frame: usize,
    raw: msg::Image,
    compressed: Option<msg::CompressedImage>,
}

pub fn play(a: &PlayArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        a.rate.is_finite() && a.rate > 0.0,
        "--rate must be positive"
    );
    let rec = Recording::open(&a.recording)?;
    let hint = crate::cmd::convert::size_hint(&rec);
    let calib = match &a.calib {
        Some(p) => Some(load_calibration(p, hint)?),
        None => match rec
            .bag_calibration(hint)
            .unwrap_or_else(|| load_calibration(&a.recording, hint))
        {
            Ok(c) => Some(c),
            Err(e) => {
                eprintln!("warning: no CameraInfo or /tf_static published: {e}");
                None
            }
        },
    };
    let mut node = a.common.node("/", "sunlit_player")?;
    // reliable, as ROS 2 camera drivers publish by default: matches reliable and best-effort readers
    let q = camera_publisher_qos();
    type Pubs<'a> = Vec<(
        Stream,
        &'a str,
        Publisher<msg::Image>,
        Option<Publisher<msg::CompressedImage>>,
    )>;
    let mut pubs: Pubs = Vec::new();
    for s in &a.streams {
        let stream = Stream::from(*s);
        let (t, frame) = match stream {
            Stream::Depth => ("/kinect2/sd/image_depth", sunlit_io::bag::DEPTH_FRAME),
            Stream::Ir => ("/kinect2/sd/image_ir", sunlit_io::bag::DEPTH_FRAME),
            Stream::Color => ("/kinect2/hd/image_color", sunlit_io::bag::COLOR_FRAME),
        };
        let compressed = if a.compressed {
            Some(node.publisher(
                &format!("{t}/compressed"),
                "sensor_msgs",
                "CompressedImage",
                q.clone(),
            )?)
        } else {
            None
        };
        pubs.push((
            stream,
            frame,
            node.publisher(t, "sensor_msgs", "Image", q.clone())?,
            compressed,
        ));
    }
    anyhow::ensure!(!pubs.is_empty(), "--streams: nothing to publish");
    // the rig's calibration as a camera driver publishes it: CameraInfo of both cameras with every frame (latched
    // too, for late subscribers that ask for it) and the depth camera's pose in the colour camera on /tf_static
    let infos = match &calib {
        Some(c) => {
            let h = |f: &str| ros::Header {
                frame_id: f.into(),
                ..Default::default()
            };
            let tf = node.publisher::<msg::TfMessage>(
                "/tf_static",
                "tf2_msgs",
                "TFMessage",
                latched_qos(),
            )?;
            let tf_msg = ros::TfMessage {
                transforms: vec![ros::TransformStampedMsg {
                    header: ros::Header {
                        stamp: ros::Time::from_ns(now_ns()),
                        ..h(sunlit_io::bag::COLOR_FRAME)
                    },
                    child_frame_id: sunlit_io::bag::DEPTH_FRAME.into(),
                    translation: *c.color_from_depth.translation(),
                    rotation: sunlit_io::bag::quaternion(c.color_from_depth.rotation()),
                }],
            };
            tf.publish(msg::TfMessage::from_msg(&tf_msg))
                .map_err(|e| anyhow::anyhow!("publish /tf_static: {e:?}"))?;
            let mut v = Vec::new();
            for (t, cam, f) in [
                (
                    "/kinect2/sd/camera_info",
                    c.depth,
                    sunlit_io::bag::DEPTH_FRAME,
                ),
                (
                    "/kinect2/hd/camera_info",
                    c.color,
                    sunlit_io::bag::COLOR_FRAME,
                ),
            ] {
                let p: Publisher<msg::CameraInfo> =
                    node.publisher(t, "sensor_msgs", "CameraInfo", latched_qos())?;
                v.push((
                    p,
                    msg::CameraInfo::from_msg(&ros::camera_info_msg(&cam, h(f))),
                ));
            }
            Some((tf, v))
        }
        None => None,
    };
    // decode everything up front so publishing keeps the rate
    let depth = rec.stream(Stream::Depth);
    anyhow::ensure!(
        !depth.is_empty(),
        "{}: no depth stream",
        a.recording.display()
    );
    let t_first = depth[0].timestamp_ns;
    let period = 1e9 / a.rate;
    let src_period = if depth.len() > 1 {
        (depth[depth.len() - 1].timestamp_ns - t_first) as f64 / (depth.len() - 1) as f64
    } else {
        period
    };
    let mut events: Vec<PlayEvent> = Vec::new();
    for (pi, (s, frame, _, cpub)) in pubs.iter().enumerate() {
        for (k, f) in rec.stream(*s).iter().enumerate() {
            let offset =
                ((f.timestamp_ns.saturating_sub(t_first)) as f64 / src_period * period) as u64;
            let h = ros::Header {
                stamp: ros::Time::default(),
                frame_id: (*frame).into(),
                seq: 0,
            };
            let img = rec.load_one(*s, &f.source)?;
            let m = match &img {
                StreamImage::Depth(d) => ros::image_from_u16(d, h.clone()),
                StreamImage::Ir(d) => ros::image_from_u16(d, h.clone()),
                StreamImage::Color(c) => ros::image_from_rgb(c, h.clone()),
            };
            // lossless PNG for every stream, so a compressed subscriber sees exactly the raw images
            let compressed = match cpub {
                Some(_) => {
                    use sunlit_io::image_io::PngImage;
                    let (format, data) = match &img {
                        StreamImage::Depth(d) => ("16UC1; png compressed", d.to_png()?),
                        StreamImage::Ir(d) => ("16UC1; png compressed", d.to_png()?),
                        StreamImage::Color(c) => ("rgb8; png compressed rgb8", c.to_png()?),
                    };
                    Some(msg::CompressedImage {
                        header: msg::Header {
                            stamp: msg::Time::default(),
                            frame_id: (*frame).into(),
                        },
                        format: format.into(),
                        data,
                    })
                }
                None => None,
            };
            events.push(PlayEvent {
                offset_ns: offset,
                publisher: pi,
                frame: k,
                raw: msg::Image::from_image_msg(m),
                compressed,
            });
        }
    }
    events.sort_by_key(|e| (e.offset_ns, e.publisher));
    // a subscriber of the first stream, raw or compressed
    let subscribers = || {
        let (_, _, p, c) = &pubs[0];
        p.get_subscription_count(node_ref(&node))
            + c.as_ref()
                .map_or(0, |c| c.get_subscription_count(node_ref(&node)))
    };
    let start_wait = Instant::now();
    while subscribers() == 0 && start_wait.elapsed().as_secs_f64() < a.wait_s {
        std::thread::sleep(Duration::from_millis(20));
    }
    eprintln!(
        "{} subscriber(s) after {:.1} s",
        subscribers(),
        start_wait.elapsed().as_secs_f64()
    );
    super::warn_matching(&mut node);
    let mut log = match &a.log {
        Some(p) => Some(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?,
        )),
        None => None,
    };
    if let Some(l) = log.as_mut() {
        writeln!(l, "frame,stream,stamp_ns")?;
    }
    let cycle = events.last().map(|e| e.offset_ns).unwrap_or(0) + period as u64;
    let t0 = Instant::now();
    let mut published = 0usize;
    let mut tick = ((usize::MAX, 0u64), 0u64);
    for rep in 0..a.repeat {
        for ev in &events {
            let due = Duration::from_nanos(rep as u64 * cycle + ev.offset_ns);
            if let Some(w) = due.checked_sub(t0.elapsed()) {
                std::thread::sleep(w);
            }
            // like a live camera: stamped with the clock at capture (now); one stamp for all streams of a tick
            let key = (rep, ev.offset_ns);
            if tick.0 != key {
                let n = now_ns();
                tick = (key, n - n % 1000);
                if let Some((_, v)) = &infos {
                    for (p, info) in v {
                        let mut info = info.clone();
                        info.header.stamp = msg::Time::from_ns(tick.1);
                        p.publish(info).map_err(publish_err)?;
                    }
                }
            }
            let stamp = tick.1;
            let (s, _, p, cp) = &pubs[ev.publisher];
            let mut raw = ev.raw.clone();
            raw.header.stamp = msg::Time::from_ns(stamp);
            p.publish(raw).map_err(publish_err)?;
            if let (Some(cp), Some(c)) = (cp, &ev.compressed) {
                let mut c = c.clone();
                c.header.stamp = msg::Time::from_ns(stamp);
                cp.publish(c).map_err(publish_err)?;
            }
            published += 1;
            if let Some(l) = log.as_mut() {
                writeln!(l, "{},{},{}", ev.frame, s.dir_name(), stamp)?;
            }
        }
    }
    if let Some(mut l) = log {
        l.flush()?;
    }
    eprintln!("published {published} images");
    super::warn_matching(&mut node);
    // let reliable delivery finish before the participant goes away
    std::thread::sleep(Duration::from_millis(500));
    Ok(())
}

fn node_ref(n: &Ros2Node) -> &ros2_client::Node {
    n.inner()
}
