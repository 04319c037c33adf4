//! Writing bags: MCAP through the `mcap` crate (CDR messages, `ros2msg` schemas, chunk and message indexes), ROS 1
//! through [`super::ros1::Ros1Writer`]. Written to a temporary file beside the target and renamed on
//! [`BagWriter::finish`], so a failed conversion leaves nothing half-written.

use super::ros1::Ros1Writer;
use super::BagFormat;
use crate::ros::{MsgKind, Wire};
use crate::{IoError, Result};
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Chunk compression of written MCAP files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum McapCompression {
    /// Uncompressed chunks: messages are read in place (fastest to read).
    #[default]
    None,
    /// Zstandard chunks (smallest files).
    Zstd,
    /// LZ4 chunks (faster to compress and decompress than Zstandard, larger).
    Lz4,
}

enum Inner {
    Mcap {
        w: Box<mcap::Writer<BufWriter<File>>>,
        channels: HashMap<(String, MsgKind), u16>,
        seq: HashMap<u16, u32>,
    },
    Ros1(Ros1Writer<BufWriter<File>>),
}

/// A bag being written. Messages are given already serialised in [`BagWriter::wire`].
pub struct BagWriter {
    inner: Option<Inner>,
    path: PathBuf,
    tmp: PathBuf,
    /// Messages per (topic, type), in the order the topics first appeared.
    counts: Vec<((String, MsgKind), u64)>,
    first_ns: Option<u64>,
    last_ns: u64,
}

/// One topic of a bag: its ROS 2 type (`sensor_msgs/msg/Image`) and how many messages it has.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicCount {
    /// The topic.
    pub topic: String,
    /// Its message type.
    pub kind: MsgKind,
    /// Messages written on it.
    pub count: u64,
}

/// What a bag holds so far: topics (in the order they first appeared: MCAP channel ids 1, 2, ...) and the log
/// times of the first and last message.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct BagSummary {
    /// The topics.
    pub topics: Vec<TopicCount>,
    /// Log time of the first message, nanoseconds (0 before any).
    pub first_ns: u64,
    /// Log time of the last message, nanoseconds.
    pub last_ns: u64,
}

/// rosbag2's QoS of a recorded topic (a YAML list of profiles, Humble's integer encoding), as `ros2 bag record`
/// stores it in `metadata.yaml` and in each MCAP channel's `offered_qos_profiles`: reliable, and transient local
/// for `/tf_static` so `ros2 bag play` republishes it latched. Readers pair a folder's topics with the file's
/// channels by topic, type and this profile.
fn offered_qos(topic: &str) -> String {
    let durability = if topic == "/tf_static" { 1 } else { 2 };
    let never = "\n    sec: 9223372036\n    nsec: 854775807";
    format!(
        "- history: 3\n  depth: 0\n  reliability: 1\n  durability: {durability}\n  deadline:{never}\n  \
         lifespan:{never}\n  liveliness: 1\n  liveliness_lease_duration:{never}\n  \
         avoid_ros_namespace_conventions: false"
    )
}

/// `s` as a double-quoted YAML scalar.
fn yaml_quoted(s: &str) -> String {
    let mut q = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            '\n' => q.push_str("\\n"),
            c => q.push(c),
        }
    }
    q.push('"');
    q
}

/// The `metadata.yaml` of a rosbag2 bag folder holding the one MCAP file `file` (relative to the folder). Version 5
/// (Humble's) of the format, which Humble and later read.
pub fn rosbag2_metadata(s: &BagSummary, file: &str) -> String {
    let total: u64 = s.topics.iter().map(|t| t.count).sum();
    let duration = s.last_ns.saturating_sub(s.first_ns);
    let mut y = format!(
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n  duration:\n    nanoseconds: {duration}\n  \
         starting_time:\n    nanoseconds_since_epoch: {}\n  message_count: {total}\n  topics_with_message_count:\n",
        s.first_ns
    );
    for t in &s.topics {
        y.push_str(&format!(
            "    - topic_metadata:\n        name: {}\n        type: {}\n        serialization_format: cdr\n        \
             offered_qos_profiles: {}\n      message_count: {}\n",
            t.topic,
            t.kind.ros2_name(),
            yaml_quoted(&offered_qos(&t.topic)),
            t.count
        ));
    }
    y.push_str(&format!(
        "  compression_format: \"\"\n  compression_mode: \"\"\n  relative_file_paths:\n    - {file}\n  files:\n    \
         - path: {file}\n      starting_time:\n        nanoseconds_since_epoch: {}\n      duration:\n        \
         nanoseconds: {duration}\n      message_count: {total}\n",
        s.first_ns
    ));
    y
}

impl BagWriter {
    /// Creates a bag of `format` at `path` (an existing file is an error: nothing is overwritten).
    pub fn create(path: &Path, format: BagFormat, compression: McapCompression) -> Result<Self> {
        if path.exists() {
            return Err(IoError::Invalid {
                path: path.to_path_buf(),
                reason: "exists; not overwritten".into(),
            });
        }
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let tmp = path.with_file_name(format!(".{name}.partial"));
        let file = File::create(&tmp).map_err(|e| IoError::fs(&tmp, e))?;
        let out = BufWriter::with_capacity(1 << 20, file);
        let inner = match format {
            BagFormat::Mcap => {
                let opts = mcap::WriteOptions::new()
                    .profile("ros2")
                    .library("sunlit")
                    .compression(match compression {
                        McapCompression::None => None,
                        McapCompression::Zstd => Some(mcap::Compression::Zstd),
                        McapCompression::Lz4 => Some(mcap::Compression::Lz4),
                    });
                let w = opts.create(out).map_err(|e| IoError::Invalid {
                    path: tmp.clone(),
                    reason: e.to_string(),
                })?;
                Inner::Mcap {
                    w: Box::new(w),
                    channels: HashMap::new(),
                    seq: HashMap::new(),
                }
            }
            BagFormat::Ros1 => Inner::Ros1(Ros1Writer::new(out).map_err(|e| IoError::fs(&tmp, e))?),
        };
        Ok(Self {
            inner: Some(inner),
            path: path.to_path_buf(),
            tmp,
            counts: Vec::new(),
            first_ns: None,
            last_ns: 0,
        })
    }

    /// The topics and times written so far.
    pub fn summary(&self) -> BagSummary {
        let topics = self
            .counts
            .iter()
            .map(|((topic, kind), count)| TopicCount {
                topic: topic.clone(),
                kind: *kind,
                count: *count,
            })
            .collect();
        BagSummary {
            topics,
            first_ns: self.first_ns.unwrap_or(0),
            last_ns: self.last_ns,
        }
    }

    /// The serialisation messages must be in.
    pub fn wire(&self) -> Wire {
        match self.inner {
            Some(Inner::Ros1(_)) => Wire::Ros1,
            _ => Wire::Cdr,
        }
    }

    /// Appends one serialised message of `kind` on `topic`, logged at `time_ns`.
    pub fn write(&mut self, topic: &str, kind: MsgKind, time_ns: u64, data: &[u8]) -> Result<()> {
        match self
            .counts
            .iter_mut()
            .find(|((t, k), _)| t == topic && *k == kind)
        {
            Some((_, n)) => *n += 1,
            None => self.counts.push(((topic.to_string(), kind), 1)),
        }
        self.first_ns = Some(self.first_ns.map_or(time_ns, |f| f.min(time_ns)));
        self.last_ns = self.last_ns.max(time_ns);
        let tmp = self.tmp.clone();
        let mcap_err = |e: mcap::McapError| IoError::Invalid {
            path: tmp.clone(),
            reason: e.to_string(),
        };
        match self.inner.as_mut() {
            Some(Inner::Mcap { w, channels, seq }) => {
                let id = match channels.get(&(topic.to_string(), kind)) {
                    Some(&id) => id,
                    None => {
                        let schema = w
                            .add_schema(
                                kind.ros2_name(),
                                "ros2msg",
                                kind.definition(Wire::Cdr).as_bytes(),
                            )
                            .map_err(mcap_err)?;
                        // channel ids 1, 2, ... in order of creation, as rosbag2 numbers them
                        let id = w
                            .add_channel_with_id(
                                channels.len() as u16 + 1,
                                schema,
                                topic,
                                "cdr",
                                &BTreeMap::from([(
                                    "offered_qos_profiles".to_string(),
                                    offered_qos(topic),
                                )]),
                            )
                            .map_err(mcap_err)?;
                        channels.insert((topic.to_string(), kind), id);
                        id
                    }
                };
                let s = seq.entry(id).or_insert(0);
                *s += 1;
                w.write_to_known_channel(
                    &mcap::records::MessageHeader {
                        channel_id: id,
                        sequence: *s,
                        log_time: time_ns,
                        publish_time: time_ns,
                    },
                    data,
                )
                .map_err(mcap_err)
            }
            Some(Inner::Ros1(w)) => {
                let c = w.connection(topic, kind);
                w.write(c, time_ns, data).map_err(|e| IoError::fs(&tmp, e))
            }
            None => Ok(()),
        }
    }

    /// Writes the indexes and moves the file into place.
    pub fn finish(mut self) -> Result<PathBuf> {
        let tmp = self.tmp.clone();
        match self.inner.take() {
            Some(Inner::Mcap { mut w, .. }) => {
                w.finish().map_err(|e| IoError::Invalid {
                    path: tmp.clone(),
                    reason: e.to_string(),
                })?;
                w.into_inner()
                    .into_inner()
                    .map_err(|e| IoError::fs(&tmp, e.into_error()))?
                    .sync_all()
                    .map_err(|e| IoError::fs(&tmp, e))?;
            }
            Some(Inner::Ros1(w)) => {
                let out = w.finish().map_err(|e| IoError::fs(&tmp, e))?;
                out.into_inner()
                    .map_err(|e| IoError::fs(&tmp, e.into_error()))?
                    .sync_all()
                    .map_err(|e| IoError::fs(&tmp, e))?;
            }
            None => {}
        }
        std::fs::rename(&tmp, &self.path).map_err(|e| IoError::fs(&self.path, e))?;
        Ok(self.path.clone())
    }
}

impl Drop for BagWriter {
    fn drop(&mut self) {
        if self.inner.is_some() {
            // not finished: drop the partial file
            self.inner = None;
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}
