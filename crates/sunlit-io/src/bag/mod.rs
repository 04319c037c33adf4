//! ROS bags: ROS 2 MCAP (`.mcap`) and ROS 1 (`.bag`, format 2.0), read by random access and written.
//!
//! [`Bag::open`] maps the file and indexes every message once (connection, log time, header stamp, where its bytes
//! are); messages in uncompressed chunks are then read in place, compressed chunks (MCAP zstd / lz4, ROS 1 lz4 /
//! bz2) are decompressed on demand with the last chunk cached. A damaged file is read up to the damage: the
//! messages before it are kept and what was lost is said in [`Bag::warnings`]; nothing panics.
//!
//! Why not the `mcap` crate's readers for reading: they copy every record into their own buffer and do not say where
//! a message lies in the file, which random access (pairing streams by stamp, then loading frames out of order)
//! needs. The scanner here walks MCAP's record layout (opcode, length, body) and parses each record with
//! `mcap::read::parse_record`; the `mcap` crate's `Writer` writes. ROS 1 bags are read and written here (the format
//! is small: records of `name=value` header fields and data). [`write_rosbag2`] writes a rosbag2 bag folder (the
//! MCAP file and its `metadata.yaml`), with rosbag2's channel numbering and recorded QoS.
//!
//! ```no_run
//! use sunlit_io::bag::Bag;
//! let bag = Bag::open(std::path::Path::new("run.mcap")).unwrap();
//! for t in bag.topics() {
//!     println!("{} {} {}", t.topic, t.msg_type, t.count);
//! }
//! ```

mod mcap_file;
mod ros1;
mod source;
mod writer;

pub use source::{
    info_topic, quaternion, write_bag, write_rosbag2, BagSource, BagStream, BagTopics, WriteStats,
    COLOR_FRAME, DEPTH_FRAME, WRITE_COLOR, WRITE_DEPTH, WRITE_IR,
};
pub use writer::{rosbag2_metadata, BagSummary, BagWriter, McapCompression, TopicCount};

use crate::ros::{MsgKind, Wire};
use crate::{IoError, Result};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use sunlit_core::{Limit, Limits};

/// The two bag formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BagFormat {
    /// ROS 2 MCAP.
    Mcap,
    /// ROS 1 bag 2.0.
    Ros1,
}

impl BagFormat {
    /// From a file name: `.mcap` or `.bag`.
    pub fn from_path(path: &Path) -> Option<Self> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref()
        {
            Some("mcap") => Some(Self::Mcap),
            Some("bag") => Some(Self::Ros1),
            _ => None,
        }
    }
}

/// One connection (ROS 1) or channel (MCAP): a topic with its message type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Connection {
    /// The topic.
    pub topic: String,
    /// As the file names it (`sensor_msgs/Image`, `sensor_msgs/msg/Image`).
    pub msg_type: String,
    /// `None` for message encodings other than CDR and ROS 1 (e.g. JSON, protobuf).
    pub wire: Option<Wire>,
    /// The message type, when Sunlit knows it.
    pub kind: Option<MsgKind>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Loc {
    /// Bytes in the mapped file.
    File { start: usize, len: usize },
    /// Bytes in a decompressed chunk.
    Chunk {
        chunk: usize,
        start: usize,
        len: usize,
    },
}

/// One indexed message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MessageEntry {
    /// Index into [`Bag::connections`].
    pub conn: usize,
    /// When the recorder logged the message, nanoseconds since the epoch.
    pub log_time_ns: u64,
    /// `header.stamp` for message types that start with a header (images, camera info), when readable.
    pub stamp_ns: Option<u64>,
    loc: Loc,
}

impl MessageEntry {
    /// The header stamp when set, else the log time.
    pub fn timestamp_ns(&self) -> u64 {
        match self.stamp_ns {
            Some(t) if t > 0 => t,
            _ => self.log_time_ns,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Compression {
    None,
    Zstd,
    Lz4,
    Bz2,
}

#[derive(Debug, Clone, Copy)]
struct ChunkLoc {
    start: usize,
    len: usize,
    compression: Compression,
    uncompressed: u64,
}

/// Message count of one topic.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    /// The topic.
    pub topic: String,
    /// Its message type, as the file names it.
    pub msg_type: String,
    /// Messages on it.
    pub count: usize,
}

enum Data {
    Map(memmap2::Mmap),
    Owned(Vec<u8>),
}

impl std::ops::Deref for Data {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            Data::Map(m) => m,
            Data::Owned(v) => v,
        }
    }
}

/// An opened, indexed bag.
pub struct Bag {
    /// The bag file.
    pub path: PathBuf,
    /// MCAP or ROS 1.
    pub format: BagFormat,
    data: Data,
    /// Connections (ROS 1) or channels (MCAP), in file order.
    pub connections: Vec<Connection>,
    /// In file order.
    pub messages: Vec<MessageEntry>,
    chunks: Vec<ChunkLoc>,
    cache: Mutex<Option<(usize, Arc<Vec<u8>>)>>,
    limits: Limits,
    /// What could not be read (damaged records, unknown chunk compression), one line each.
    pub warnings: Vec<String>,
}

impl std::fmt::Debug for Bag {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bag")
            .field("path", &self.path)
            .field("format", &self.format)
            .field("connections", &self.connections)
            .field("messages", &self.messages.len())
            .field("warnings", &self.warnings)
            .finish()
    }
}

/// What a format scanner found.
#[derive(Default)]
struct Scan {
    connections: Vec<Connection>,
    messages: Vec<MessageEntry>,
    chunks: Vec<ChunkLoc>,
    warnings: Vec<String>,
}

impl Scan {
    fn add_message(&mut self, conn: usize, log_time_ns: u64, loc: Loc, bytes: &[u8]) {
        let c = &self.connections[conn];
        let stamp_ns = match (c.kind, c.wire) {
            (Some(MsgKind::Image | MsgKind::CompressedImage | MsgKind::CameraInfo), Some(w)) => {
                header_stamp(bytes, w)
            }
            _ => None,
        };
        self.messages.push(MessageEntry {
            conn,
            log_time_ns,
            stamp_ns,
            loc,
        });
    }
}

fn header_stamp(bytes: &[u8], wire: Wire) -> Option<u64> {
    crate::ros::leading_header(bytes, wire)
        .ok()
        .and_then(|h| h.stamp.to_ns())
}

/// Decompresses `data` into exactly `size` bytes. The declared size is checked against the limit before anything
/// is decompressed, and the output grows only with what the stream yields (never reserved from the header), so
/// neither a hostile size field nor a decompression bomb can make it allocate more than the limit.
fn decompress(
    c: Compression,
    data: &[u8],
    size: u64,
    limits: &Limits,
) -> std::result::Result<Vec<u8>, String> {
    limits
        .check(Limit::DecompressedBytes, size)
        .map_err(|e| format!("declared uncompressed size: {e}"))?;
    let mut out = Vec::new();
    let limit = size.saturating_add(1);
    let r = match c {
        Compression::None => {
            out.extend_from_slice(data);
            Ok(0)
        }
        Compression::Zstd => {
            zstd::stream::read::Decoder::new(data).and_then(|d| d.take(limit).read_to_end(&mut out))
        }
        Compression::Lz4 => {
            lz4::Decoder::new(data).and_then(|d| d.take(limit).read_to_end(&mut out))
        }
        Compression::Bz2 => bzip2::read::BzDecoder::new(data)
            .take(limit)
            .read_to_end(&mut out),
    };
    r.map_err(|e| format!("cannot decompress: {e}"))?;
    if out.len() as u64 != size {
        return Err(format!(
            "decompressed to {}{} bytes, the chunk header says {size}",
            if out.len() as u64 > size {
                "more than "
            } else {
                ""
            },
            out.len().min(size as usize)
        ));
    }
    Ok(out)
}

impl Bag {
    /// Opens and indexes a bag; the format comes from the file's first bytes (MCAP magic or `#ROSBAG V2.0`).
    pub fn open(path: &Path) -> Result<Self> {
        Self::open_with(path, &crate::limits())
    }

    /// [`Bag::open`] within `limits` (decompressed chunk sizes).
    pub fn open_with(path: &Path, limits: &Limits) -> Result<Self> {
        let (file, _) = crate::files::open_regular_any_size(path)?;
        // SAFETY: the map is read-only; a bag being written to while it is read may show torn records, which
        // the scanner treats like any damaged record (bounds-checked, never trusted).
        let data = unsafe { memmap2::Mmap::map(&file) }.map_err(|e| IoError::fs(path, e))?;
        Self::index(path, Data::Map(data), limits)
    }

    /// Indexes a bag held in memory (`name` is used in messages); for tests and fuzzing.
    pub fn from_bytes(name: &Path, bytes: Vec<u8>) -> Result<Self> {
        Self::index(name, Data::Owned(bytes), &crate::limits())
    }

    /// [`Bag::from_bytes`] within `limits`.
    pub fn from_bytes_with(name: &Path, bytes: Vec<u8>, limits: &Limits) -> Result<Self> {
        Self::index(name, Data::Owned(bytes), limits)
    }

    fn index(path: &Path, data: Data, limits: &Limits) -> Result<Self> {
        let invalid = |reason: String| IoError::Invalid {
            path: path.to_path_buf(),
            reason,
        };
        let (format, scan) = if data.starts_with(mcap_file::MAGIC) {
            (
                BagFormat::Mcap,
                mcap_file::scan(&data, limits).map_err(invalid)?,
            )
        } else if data.starts_with(ros1::MAGIC) {
            (BagFormat::Ros1, ros1::scan(&data, limits).map_err(invalid)?)
        } else {
            return Err(invalid(
                "not a bag: expected the MCAP magic or `#ROSBAG V2.0` at the start".into(),
            ));
        };
        Ok(Self {
            path: path.to_path_buf(),
            format,
            data,
            connections: scan.connections,
            messages: scan.messages,
            chunks: scan.chunks,
            cache: Mutex::new(None),
            limits: *limits,
            warnings: scan.warnings,
        })
    }

    /// Topics with their types and message counts, sorted by topic.
    pub fn topics(&self) -> Vec<TopicInfo> {
        let mut counts = vec![0usize; self.connections.len()];
        for m in &self.messages {
            counts[m.conn] += 1;
        }
        let mut by_topic: std::collections::BTreeMap<(String, String), usize> = Default::default();
        for (c, n) in self.connections.iter().zip(counts) {
            *by_topic
                .entry((c.topic.clone(), c.msg_type.clone()))
                .or_default() += n;
        }
        by_topic
            .into_iter()
            .map(|((topic, msg_type), count)| TopicInfo {
                topic,
                msg_type,
                count,
            })
            .collect()
    }

    /// Indexes of the messages on `topic`, in file order.
    pub fn messages_on(&self, topic: &str) -> Vec<usize> {
        self.messages
            .iter()
            .enumerate()
            .filter(|(_, m)| self.connections[m.conn].topic == topic)
            .map(|(i, _)| i)
            .collect()
    }

    /// The connection of message `i`.
    pub fn connection_of(&self, i: usize) -> &Connection {
        &self.connections[self.messages[i].conn]
    }

    /// Names message `i` in errors: `file: message N on /topic`.
    pub fn describe(&self, i: usize) -> String {
        format!(
            "{}: message {} on {}",
            self.path.display(),
            i,
            self.connection_of(i).topic
        )
    }

    /// Calls `f` with the serialised bytes of message `i`.
    pub fn with_message<R>(&self, i: usize, f: impl FnOnce(&[u8]) -> R) -> Result<R> {
        let m = self.messages.get(i).ok_or_else(|| IoError::Invalid {
            path: self.path.clone(),
            reason: format!("no message {i}"),
        })?;
        match m.loc {
            Loc::File { start, len } => Ok(f(&self.data[start..start + len])),
            Loc::Chunk { chunk, start, len } => {
                let buf = self.chunk(chunk)?;
                Ok(f(&buf[start..start + len]))
            }
        }
    }

    fn chunk(&self, i: usize) -> Result<Arc<Vec<u8>>> {
        let mut cache = self.cache.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((j, buf)) = cache.as_ref() {
            if *j == i {
                return Ok(buf.clone());
            }
        }
        let c = self.chunks[i];
        let buf = Arc::new(
            decompress(
                c.compression,
                &self.data[c.start..c.start + c.len],
                c.uncompressed,
                &self.limits,
            )
            .map_err(|reason| IoError::Invalid {
                path: self.path.clone(),
                reason: format!("chunk at byte {}: {reason}", c.start),
            })?,
        );
        *cache = Some((i, buf.clone()));
        Ok(buf)
    }
}

#[cfg(test)]
mod tests;
