//! Recording folders: the format, a reader that pairs streams by timestamp, and a writer.
//!
//! ## Format
//! ```text
//! RECORDING/
//!   color/<timestamp_ns>.png|.jpg   8-bit RGB (any size; Kinect v2: 1920x1080)
//!   depth/<timestamp_ns>.png        16-bit grey, millimetres along the optical axis, 0 = no measurement
//!   ir/<timestamp_ns>.png           16-bit grey infrared amplitude, same grid as depth
//!   frames.csv                      optional: `stream,timestamp_ns,file` rows (header line first); when present it
//!                                   replaces the directory listing, so files may have any names
//!   calibration.toml | calib/       the rig's calibration in any format `sunlit_io::calib` reads
//!                                   (Sunlit TOML, an iai_kinect2 folder, Azure Kinect calibration.json)
//! ```
//! A ROS bag (`.mcap`, `.bag`) opens as a recording too ([`Recording::open_with`] picks its topics, see
//! `crate::bag`): its frames are messages instead of files, and everything below (pairing, loading) is the same.
//!
//! Streams may run at different rates (the paper: colour ~10 fps, IR ~20 fps). [`Recording::pair`] walks a
//! reference stream and attaches to each of its frames the nearest frame of every other stream within a tolerance;
//! what could not be paired is counted in [`PairingStats`], never silently dropped.

use crate::bag::{BagSource, BagTopics};
use crate::calib::SizeHint;
use crate::image_io::{read_depth_mm, read_ir16, read_rgb8, write_atomic, write_png, PngImage};
use crate::{IoError, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, SyncSender};
use std::sync::Arc;
use std::sync::Mutex;
use std::thread::JoinHandle;
use sunlit_camera::RgbdCalibration;
use sunlit_core::{DepthMm, Frame, Image, Ir16, Rgb8};

/// One image stream of a recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Stream {
    /// The colour camera's images.
    Color,
    /// The ToF camera's depth images (mm).
    Depth,
    /// The ToF camera's IR amplitude images.
    Ir,
}

impl Stream {
    /// Every stream.
    pub const ALL: [Stream; 3] = [Stream::Color, Stream::Depth, Stream::Ir];
    /// Folder (and `frames.csv` stream) name.
    pub fn dir_name(&self) -> &'static str {
        match self {
            Stream::Color => "color",
            Stream::Depth => "depth",
            Stream::Ir => "ir",
        }
    }
    fn parse(s: &str) -> Option<Stream> {
        match s.trim() {
            "color" | "colour" | "rgb" => Some(Stream::Color),
            "depth" => Some(Stream::Depth),
            "ir" | "infrared" => Some(Stream::Ir),
            _ => None,
        }
    }
}

/// Where one frame of a stream lies: a file of a recording folder, or a message of a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FrameSource {
    /// An image file of a recording folder.
    File(PathBuf),
    /// Index of the message in the bag (`crate::bag::Bag::messages`).
    Message(usize),
}

impl FrameSource {
    /// The file, for recording folders.
    pub fn path(&self) -> Option<&Path> {
        match self {
            FrameSource::File(p) => Some(p),
            FrameSource::Message(_) => None,
        }
    }
}

/// One image of one stream, decoded.
#[derive(Debug, Clone, PartialEq)]
pub enum StreamImage {
    /// A colour image.
    Color(Image<Rgb8>),
    /// A depth image (mm, 0 = no measurement).
    Depth(Image<DepthMm>),
    /// An IR amplitude image.
    Ir(Image<Ir16>),
}

/// One frame of a stream.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StreamFrame {
    /// Capture time, nanoseconds.
    pub timestamp_ns: u64,
    /// Where its image lies.
    pub source: FrameSource,
}

/// The files of one reference frame and its paired partners.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FramePlan {
    /// 0-based index in the paired sequence.
    pub index: usize,
    /// Capture time of the reference frame, nanoseconds.
    pub timestamp_ns: u64,
    /// The colour image paired with it.
    pub color: Option<FrameSource>,
    /// The depth image paired with it.
    pub depth: Option<FrameSource>,
    /// The IR image paired with it.
    pub ir: Option<FrameSource>,
}

/// What pairing found.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct PairingStats {
    /// Frames of the reference stream.
    pub reference_frames: usize,
    /// Reference frames for which a wanted stream had no frame within the tolerance, per stream.
    pub unpaired: BTreeMap<String, usize>,
    /// Frames of other streams never used by any reference frame, per stream.
    pub unused: BTreeMap<String, usize>,
}

/// An opened recording folder or bag (nothing decoded yet).
#[derive(Debug, Clone)]
pub struct Recording {
    /// The recording folder, or the bag file.
    pub root: PathBuf,
    streams: BTreeMap<Stream, Vec<StreamFrame>>,
    /// Entries that were skipped while listing (bad names, unknown streams, damaged bag records), with the reason.
    pub listing_warnings: Vec<String>,
    bag: Option<Arc<BagSource>>,
}

fn is_image(p: &Path) -> bool {
    matches!(
        p.extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref(),
        Some("png" | "jpg" | "jpeg")
    )
}

impl Recording {
    /// Opens `root`, listing `frames.csv` if present, else the stream folders; a bag file opens with the default
    /// topics. An unreadable folder, or one with no frames in any stream, is an error.
    pub fn open(root: &Path) -> Result<Self> {
        Self::open_with(root, &BagTopics::default())
    }

    /// Like [`Recording::open`], with the topics to read when `root` is a bag.
    pub fn open_with(root: &Path, topics: &BagTopics) -> Result<Self> {
        let meta = std::fs::metadata(root).map_err(|e| IoError::fs(root, e))?;
        if !meta.is_dir() {
            if meta.is_file() {
                return Self::open_bag(root, topics);
            }
            return Err(IoError::Invalid {
                path: root.to_path_buf(),
                reason: "a recording is a folder or a bag (.mcap, .bag)".into(),
            });
        }
        let mut rec = Recording {
            root: root.to_path_buf(),
            streams: BTreeMap::new(),
            listing_warnings: Vec::new(),
            bag: None,
        };
        // an unreadable folder is said so here, not found empty below
        std::fs::read_dir(root).map_err(|e| IoError::fs(root, e))?;
        let csv = root.join("frames.csv");
        if present(&csv)?.is_some() {
            rec.list_csv(&csv)?;
        } else {
            for s in Stream::ALL {
                let dir = root.join(s.dir_name());
                match present(&dir)? {
                    Some(m) if m.is_dir() => rec.list_dir(s, &dir)?,
                    Some(_) => rec
                        .listing_warnings
                        .push(format!("{}: not a folder, skipped", dir.display())),
                    None => {}
                }
            }
            rec.drop_duplicate_timestamps();
        }
        for v in rec.streams.values_mut() {
            v.sort_by_key(|f| f.timestamp_ns);
        }
        rec.streams.retain(|_, v| !v.is_empty());
        if rec.streams.is_empty() {
            return Err(IoError::Invalid {
                path: root.to_path_buf(),
                reason: "no frames: expected color/, depth/ or ir/ with <timestamp_ns>.png files, or a frames.csv".into(),
            });
        }
        Ok(rec)
    }

    fn open_bag(path: &Path, topics: &BagTopics) -> Result<Self> {
        let src = BagSource::open(path, topics)?;
        let mut streams = BTreeMap::new();
        for s in Stream::ALL {
            if let Some(bs) = src.stream(s) {
                let mut v: Vec<StreamFrame> = bs
                    .messages
                    .iter()
                    .map(|&i| StreamFrame {
                        timestamp_ns: src.bag.messages[i].timestamp_ns(),
                        source: FrameSource::Message(i),
                    })
                    .collect();
                v.sort_by_key(|f| f.timestamp_ns);
                streams.insert(s, v);
            }
        }
        Ok(Recording {
            root: path.to_path_buf(),
            streams,
            listing_warnings: src.bag.warnings.clone(),
            bag: Some(Arc::new(src)),
        })
    }

    /// The bag behind this recording, if it is one.
    pub fn bag(&self) -> Option<&BagSource> {
        self.bag.as_deref()
    }

    /// The calibration a bag carries (`CameraInfo` + TF); `None` for folders.
    pub fn bag_calibration(&self, hint: SizeHint) -> Option<Result<RgbdCalibration>> {
        self.bag.as_ref().map(|b| b.calibration(hint))
    }

    /// Two files of one stream with the same timestamp (`x.png` beside `x.jpg`, `0001066666667.png` beside
    /// `1066666667.png`) would become two frames: the first by name is kept, the others skipped with a warning.
    fn drop_duplicate_timestamps(&mut self) {
        for (s, frames) in self.streams.iter_mut() {
            frames.sort_by(|a, b| {
                (a.timestamp_ns, a.source.path()).cmp(&(b.timestamp_ns, b.source.path()))
            });
            let mut kept: Vec<StreamFrame> = Vec::with_capacity(frames.len());
            for f in frames.drain(..) {
                match kept.last() {
                    Some(k) if k.timestamp_ns == f.timestamp_ns => {
                        let name = |f: &StreamFrame| {
                            f.source
                                .path()
                                .map(|p| p.display().to_string())
                                .unwrap_or_default()
                        };
                        self.listing_warnings.push(format!(
                            "{}: same timestamp {} ns as {} in stream {}, skipped",
                            name(&f),
                            f.timestamp_ns,
                            name(k),
                            s.dir_name()
                        ));
                    }
                    _ => kept.push(f),
                }
            }
            *frames = kept;
        }
    }

    fn list_dir(&mut self, s: Stream, dir: &Path) -> Result<()> {
        let entries = std::fs::read_dir(dir).map_err(|e| IoError::fs(dir, e))?;
        for entry in entries {
            let entry = entry.map_err(|e| IoError::fs(dir, e))?;
            let path = entry.path();
            if !is_image(&path) {
                continue;
            }
            let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
            match stem.parse::<u64>() {
                Ok(timestamp_ns) => self.streams.entry(s).or_default().push(StreamFrame {
                    timestamp_ns,
                    source: FrameSource::File(path),
                }),
                Err(_) => self.listing_warnings.push(format!(
                    "{}: name is not a timestamp in nanoseconds, skipped",
                    path.display()
                )),
            }
        }
        Ok(())
    }

    fn list_csv(&mut self, csv: &Path) -> Result<()> {
        let text = crate::files::read_text(csv)?;
        let mut seen: std::collections::HashMap<(Stream, u64), usize> = Default::default();
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') || (i == 0 && line.starts_with("stream")) {
                continue;
            }
            let bad = |reason: String| IoError::Invalid {
                path: csv.to_path_buf(),
                reason: format!("line {}: {reason}", i + 1),
            };
            let mut parts = line.splitn(3, ',');
            let (Some(s), Some(t), Some(f)) = (parts.next(), parts.next(), parts.next()) else {
                return Err(bad("expected `stream,timestamp_ns,file`".into()));
            };
            let stream = Stream::parse(s)
                .ok_or_else(|| bad(format!("unknown stream `{s}` (color, depth, ir)")))?;
            let timestamp_ns = t
                .trim()
                .parse::<u64>()
                .map_err(|_| bad(format!("timestamp_ns `{t}` is not an integer")))?;
            let rel = Path::new(f.trim());
            if !stays_inside(rel) {
                return Err(bad(format!(
                    "file `{}` leaves the recording (only relative paths without `..` are allowed)",
                    f.trim()
                )));
            }
            let frames = self.streams.entry(stream).or_default();
            if let Some(line0) = seen.insert((stream, timestamp_ns), i + 1) {
                return Err(bad(format!(
                    "timestamp_ns {timestamp_ns} of stream `{}` is already on line {line0}",
                    stream.dir_name()
                )));
            }
            frames.push(StreamFrame {
                timestamp_ns,
                source: FrameSource::File(self.root.join(rel)),
            });
        }
        Ok(())
    }

    /// Streams present, with their frame counts.
    pub fn streams(&self) -> impl Iterator<Item = (Stream, usize)> + '_ {
        self.streams.iter().map(|(s, v)| (*s, v.len()))
    }

    /// The frames of one stream, sorted by time.
    pub fn stream(&self, s: Stream) -> &[StreamFrame] {
        self.streams.get(&s).map(Vec::as_slice).unwrap_or(&[])
    }

    /// Pairs `wanted` streams around `reference` by nearest timestamp within `tolerance_ns`.
    /// Each partner frame is used at most once per reference frame but may serve several reference frames
    /// (a 10 fps colour stream serves a 20 fps IR stream only when within tolerance).
    pub fn pair(
        &self,
        reference: Stream,
        wanted: &[Stream],
        tolerance_ns: u64,
    ) -> Result<(Vec<FramePlan>, PairingStats)> {
        let refs = self.stream(reference);
        if refs.is_empty() {
            return Err(IoError::Invalid {
                path: self.root.clone(),
                reason: format!("reference stream `{}` has no frames", reference.dir_name()),
            });
        }
        let mut stats = PairingStats {
            reference_frames: refs.len(),
            ..Default::default()
        };
        let mut plans: Vec<FramePlan> = refs
            .iter()
            .enumerate()
            .map(|(index, f)| FramePlan {
                index,
                timestamp_ns: f.timestamp_ns,
                color: None,
                depth: None,
                ir: None,
            })
            .collect();
        for (plan, f) in plans.iter_mut().zip(refs) {
            set(plan, reference, f.source.clone());
        }
        for &s in wanted.iter().filter(|&&s| s != reference) {
            let frames = self.stream(s);
            let mut used = vec![false; frames.len()];
            let mut unpaired = 0;
            for plan in plans.iter_mut() {
                match nearest_within(frames, |f| f.timestamp_ns, plan.timestamp_ns, tolerance_ns) {
                    Some(j) => {
                        used[j] = true;
                        set(plan, s, frames[j].source.clone());
                    }
                    None => unpaired += 1,
                }
            }
            stats.unpaired.insert(s.dir_name().into(), unpaired);
            stats
                .unused
                .insert(s.dir_name().into(), used.iter().filter(|u| !**u).count());
        }
        Ok((plans, stats))
    }

    /// Decodes one image of stream `s`. An unreadable or undecodable file or message is an error naming it.
    pub fn load_one(&self, s: Stream, src: &FrameSource) -> Result<StreamImage> {
        match (src, &self.bag) {
            (FrameSource::File(p), _) => Ok(match s {
                Stream::Color => StreamImage::Color(read_rgb8(p)?),
                Stream::Depth => StreamImage::Depth(read_depth_mm(p)?),
                Stream::Ir => StreamImage::Ir(read_ir16(p)?),
            }),
            (FrameSource::Message(i), Some(b)) => b.load(s, *i),
            (FrameSource::Message(i), None) => Err(IoError::Invalid {
                path: self.root.clone(),
                reason: format!("message {i} asked of a recording folder"),
            }),
        }
    }

    /// Decodes the images of one planned frame. Any unreadable or undecodable file or message is an error naming
    /// it (the caller decides whether to skip the frame).
    pub fn load(&self, plan: &FramePlan) -> Result<Frame> {
        let mut f = Frame {
            index: plan.index,
            timestamp_ns: plan.timestamp_ns,
            color: None,
            depth_mm: None,
            ir: None,
        };
        for (s, src) in [
            (Stream::Color, &plan.color),
            (Stream::Depth, &plan.depth),
            (Stream::Ir, &plan.ir),
        ] {
            if let Some(src) = src {
                match self.load_one(s, src)? {
                    StreamImage::Color(c) => f.color = Some(c),
                    StreamImage::Depth(d) => f.depth_mm = Some(d),
                    StreamImage::Ir(i) => f.ir = Some(i),
                }
            }
        }
        Ok(f)
    }
}

/// The metadata of `p`, `None` if nothing is there; any other failure (no permission, a symlink loop) is an
/// error naming it, so an unreadable recording is not mistaken for an empty one.
fn present(p: &Path) -> Result<Option<std::fs::Metadata>> {
    match std::fs::metadata(p) {
        Ok(m) => Ok(Some(m)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(IoError::fs(p, e)),
    }
}

/// A `frames.csv` path names a file inside the recording: relative, no `..`, no root or drive prefix.
fn stays_inside(rel: &Path) -> bool {
    use std::path::Component;
    !rel.as_os_str().is_empty()
        && rel
            .components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
}

fn set(plan: &mut FramePlan, s: Stream, p: FrameSource) {
    match s {
        Stream::Color => plan.color = Some(p),
        Stream::Depth => plan.depth = Some(p),
        Stream::Ir => plan.ir = Some(p),
    }
}

/// The pairing rule of recordings, bags and live streams alike: the index of the item of `items` (sorted by
/// `stamp`) nearest in time to `t`, when it is within `tolerance_ns` of it; of two equally near, the earlier.
///
/// ```
/// use sunlit_io::recording::nearest_within;
/// let stamps = [10u64, 20, 30];
/// assert_eq!(nearest_within(&stamps, |s| *s, 24, 5), Some(1));
/// assert_eq!(nearest_within(&stamps, |s| *s, 25, 5), Some(1));
/// assert_eq!(nearest_within(&stamps, |s| *s, 45, 5), None);
/// ```
pub fn nearest_within<T>(
    items: &[T],
    stamp: impl Fn(&T) -> u64,
    t: u64,
    tolerance_ns: u64,
) -> Option<usize> {
    let i = items.partition_point(|f| stamp(f) < t);
    let mut best: Option<(usize, u64)> = None;
    for j in [i.wrapping_sub(1), i] {
        if let Some(f) = items.get(j) {
            let d = stamp(f).abs_diff(t);
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some((j, d));
            }
        }
    }
    best.filter(|&(_, d)| d <= tolerance_ns).map(|(j, _)| j)
}

/// Writes a recording folder in the format above (PNG for every stream; 16-bit for depth and IR).
///
/// Clones write into the same folder, so several threads can encode frames at once; each file is written
/// atomically (a temporary name, then a rename), so a reader never sees half a file.
#[derive(Debug, Clone)]
pub struct RecordingWriter {
    root: PathBuf,
}

impl RecordingWriter {
    /// Creates `root` and its stream folders. An existing non-empty folder is an error (nothing is overwritten).
    pub fn create(root: &Path) -> Result<Self> {
        if root.exists()
            && std::fs::read_dir(root)
                .map_err(|e| IoError::fs(root, e))?
                .next()
                .is_some()
        {
            return Err(IoError::Invalid {
                path: root.to_path_buf(),
                reason: "folder exists and is not empty".into(),
            });
        }
        for s in Stream::ALL {
            let d = root.join(s.dir_name());
            std::fs::create_dir_all(&d).map_err(|e| IoError::fs(&d, e))?;
        }
        Ok(Self {
            root: root.to_path_buf(),
        })
    }

    /// The recording folder being written.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Writes whichever streams the frame holds, each named by `timestamp_ns`.
    pub fn write_frame(&mut self, frame: &Frame) -> Result<()> {
        self.write_stream(Stream::Color, frame.timestamp_ns, frame.color.as_ref())?;
        self.write_stream(Stream::Depth, frame.timestamp_ns, frame.depth_mm.as_ref())?;
        self.write_stream(Stream::Ir, frame.timestamp_ns, frame.ir.as_ref())
    }

    /// Writes one image of one stream at `timestamp_ns` (for streams at their own rates).
    pub fn write_stream(
        &mut self,
        s: Stream,
        timestamp_ns: u64,
        img: Option<&impl PngImage>,
    ) -> Result<()> {
        if let Some(img) = img {
            write_png(
                &self
                    .root
                    .join(s.dir_name())
                    .join(format!("{timestamp_ns}.png")),
                img,
            )?;
        }
        Ok(())
    }

    /// Writes an arbitrary file at the recording root (e.g. the calibration), atomically.
    pub fn write_file(&mut self, name: &str, bytes: &[u8]) -> Result<()> {
        write_atomic(&self.root.join(name), bytes)
    }
}

/// PNG encoding on every core behind a short queue: one thread takes ~100 ms for a 1080p colour frame, a third of a
/// Kinect's frame rate. Files are named by timestamp, so the order they land in does not matter.
pub struct ParallelWriter {
    tx: Option<SyncSender<Frame>>,
    threads: Vec<JoinHandle<()>>,
    error: Arc<Mutex<Option<IoError>>>,
}

impl ParallelWriter {
    /// Writer threads (one per core, at most 8) into `w`'s folder.
    pub fn start(w: &RecordingWriter) -> Self {
        let n = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(2)
            .clamp(1, 8);
        let (tx, rx) = sync_channel::<Frame>(n);
        let rx = Arc::new(Mutex::new(rx));
        let error = Arc::new(Mutex::new(None));
        let threads = (0..n)
            .map(|_| {
                let (rx, mut w, error) = (rx.clone(), w.clone(), error.clone());
                std::thread::spawn(move || loop {
                    let next = match rx.lock() {
                        Ok(r) => r.recv(),
                        Err(_) => return,
                    };
                    let Ok(f) = next else { return };
                    if let Err(e) = w.write_frame(&f) {
                        if let Ok(mut slot) = error.lock() {
                            slot.get_or_insert(e);
                        }
                        return;
                    }
                })
            })
            .collect();
        Self {
            tx: Some(tx),
            threads,
            error,
        }
    }

    /// Whether a write has failed (the rest are dropped).
    pub fn failed(&self) -> bool {
        self.error.lock().map(|e| e.is_some()).unwrap_or(true)
    }

    /// Queues a frame (waits while the queue is full); false once writing has failed.
    pub fn send(&self, f: Frame) -> bool {
        !self.failed() && self.tx.as_ref().is_some_and(|tx| tx.send(f).is_ok())
    }

    /// Writes what is queued, then reports the first write error.
    pub fn finish(mut self) -> Result<()> {
        self.tx = None;
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
        match self.error.lock() {
            Ok(mut e) => e.take().map_or(Ok(()), Err),
            Err(_) => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sunlit_core::{DepthMm, Image, Ir16, Rgb8};
    use sunlit_testdata::TempDir;

    fn make(dir: &Path) {
        let mut w = RecordingWriter::create(dir).unwrap();
        // IR + depth at 20 fps (50 ms), colour at 10 fps offset by 3 ms
        for k in 0..6u64 {
            let t = 1_000_000_000 + k * 50_000_000;
            let d = Image::<DepthMm>::filled(8, 6, 1000 + k as u16);
            let ir = Image::<Ir16>::filled(8, 6, 300);
            w.write_stream(Stream::Depth, t, Some(&d)).unwrap();
            w.write_stream(Stream::Ir, t, Some(&ir)).unwrap();
            if k % 2 == 0 {
                w.write_stream(
                    Stream::Color,
                    t + 3_000_000,
                    Some(&Image::<Rgb8>::filled(4, 3, 9)),
                )
                .unwrap();
            }
        }
    }

    #[test]
    fn pairs_streams_at_different_rates() {
        let dir = TempDir::new("rec");
        make(dir.path());
        let rec = Recording::open(dir.path()).unwrap();
        assert_eq!(
            rec.streams().collect::<Vec<_>>(),
            vec![(Stream::Color, 3), (Stream::Depth, 6), (Stream::Ir, 6)]
        );
        let (plans, stats) = rec
            .pair(Stream::Ir, &[Stream::Depth, Stream::Color], 10_000_000)
            .unwrap();
        assert_eq!(plans.len(), 6);
        assert_eq!(stats.unpaired["depth"], 0);
        // colour at t+3ms pairs with IR frames 0, 2, 4; frames 1, 3, 5 are 47 ms away
        assert_eq!(stats.unpaired["color"], 3);
        assert_eq!(stats.unused["color"], 0);
        assert!(plans[0].color.is_some() && plans[1].color.is_none());
        let f = rec.load(&plans[2]).unwrap();
        assert_eq!(f.depth_mm.unwrap().get(0, 0), Some(1002));
        assert_eq!(f.color.unwrap().size(), (4, 3));
        // a wider tolerance pairs every IR frame, reusing colour frames
        let (_, stats) = rec.pair(Stream::Ir, &[Stream::Color], 60_000_000).unwrap();
        assert_eq!(stats.unpaired["color"], 0);
    }

    #[test]
    fn frames_csv_and_bad_names() {
        let dir = TempDir::new("csv");
        make(dir.path());
        std::fs::write(dir.path().join("depth").join("notatime.png"), b"x").unwrap();
        let rec = Recording::open(dir.path()).unwrap();
        assert_eq!(rec.listing_warnings.len(), 1);
        std::fs::write(
            dir.path().join("frames.csv"),
            "stream,timestamp_ns,file\ndepth,5,depth/1000000000.png\n",
        )
        .unwrap();
        let rec = Recording::open(dir.path()).unwrap();
        assert_eq!(rec.stream(Stream::Depth).len(), 1);
        assert_eq!(rec.stream(Stream::Ir).len(), 0);
        std::fs::write(
            dir.path().join("frames.csv"),
            "stream,timestamp_ns,file\nsonar,5,x.png\n",
        )
        .unwrap();
        let e = Recording::open(dir.path()).unwrap_err().to_string();
        assert!(
            e.contains("frames.csv") && e.contains("line 2") && e.contains("sonar"),
            "{e}"
        );
    }

    #[test]
    fn frames_csv_paths_may_not_leave_the_recording() {
        let dir = TempDir::new("csv-escape");
        make(dir.path());
        for (f, ok) in [
            ("depth/1000000000.png", true),
            ("./depth/1000000000.png", true),
            ("../../../etc/passwd", false),
            ("depth/../../x.png", false),
            ("/etc/passwd", false),
            ("", false),
        ] {
            std::fs::write(
                dir.path().join("frames.csv"),
                format!("stream,timestamp_ns,file\ndepth,5,{f}\n"),
            )
            .unwrap();
            match Recording::open(dir.path()) {
                Ok(r) => {
                    assert!(ok, "{f} accepted");
                    assert_eq!(r.stream(Stream::Depth).len(), 1);
                }
                Err(e) => {
                    let e = e.to_string();
                    assert!(!ok, "{f}: {e}");
                    assert!(e.contains("frames.csv") && e.contains("line 2"), "{f}: {e}");
                }
            }
        }
        // the same timestamp twice in one stream is an error naming both lines
        std::fs::write(
            dir.path().join("frames.csv"),
            "stream,timestamp_ns,file\ndepth,5,depth/1000000000.png\nir,5,ir/1000000000.png\ndepth,5,depth/1050000000.png\n",
        )
        .unwrap();
        let e = Recording::open(dir.path()).unwrap_err().to_string();
        assert!(
            e.contains("line 4") && e.contains("already on line 2"),
            "{e}"
        );
    }

    #[test]
    fn duplicate_timestamps_in_a_folder_are_one_frame_and_a_warning() {
        let dir = TempDir::new("dup-ts");
        make(dir.path());
        let d = dir.path().join("depth");
        std::fs::copy(d.join("1000000000.png"), d.join("0001000000000.png")).unwrap();
        std::fs::copy(d.join("1050000000.png"), d.join("1050000000.jpg")).unwrap();
        let rec = Recording::open(dir.path()).unwrap();
        assert_eq!(rec.stream(Stream::Depth).len(), 6);
        assert_eq!(rec.listing_warnings.len(), 2, "{:?}", rec.listing_warnings);
        let w = rec.listing_warnings.join("\n");
        assert!(
            w.contains("1000000000.png: same timestamp 1000000000 ns as")
                && w.contains("0001000000000.png")
                && w.contains("1050000000.png: same timestamp"),
            "{w}"
        );
    }

    #[test]
    fn an_unreadable_stream_folder_is_an_error_not_no_frames() {
        let dir = TempDir::new("unreadable");
        make(dir.path());
        // a symlink loop cannot be read by anyone (root included)
        std::fs::remove_dir_all(dir.path().join("ir")).unwrap();
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink("ir", dir.path().join("ir")).unwrap();
            let e = Recording::open(dir.path()).unwrap_err().to_string();
            assert!(e.contains("ir") && !e.contains("no frames"), "{e}");
        }
        // a folder without read permission (only testable when not running as root)
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let locked = dir.path().join("locked");
            make(&locked);
            std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o000)).unwrap();
            let readable = std::fs::read_dir(&locked).is_ok();
            let r = Recording::open(&locked);
            std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).unwrap();
            if !readable {
                let e = r.unwrap_err().to_string();
                assert!(e.contains("locked") && e.contains("ermission"), "{e}");
            }
        }
    }

    #[test]
    fn empty_or_missing_recording_is_an_error() {
        let dir = TempDir::new("empty");
        let e = Recording::open(dir.path()).unwrap_err().to_string();
        assert!(e.contains("no frames"), "{e}");
        assert!(Recording::open(&dir.path().join("nope")).is_err());
        make(&dir.path().join("r"));
        assert!(RecordingWriter::create(&dir.path().join("r")).is_err());
    }

    #[test]
    fn corrupt_frame_names_the_file() {
        let dir = TempDir::new("corrupt");
        make(dir.path());
        let rec = Recording::open(dir.path()).unwrap();
        let (plans, _) = rec.pair(Stream::Depth, &[], 0).unwrap();
        std::fs::write(
            plans[1].depth.as_ref().and_then(FrameSource::path).unwrap(),
            b"\x89PNG garbage",
        )
        .unwrap();
        let e = rec.load(&plans[1]).unwrap_err().to_string();
        assert!(e.contains("1050000000.png"), "{e}");
    }
}
