//! ROS 1 bag format 2.0: the scanner and a writer.
//!
//! A bag is `#ROSBAG V2.0\n` then records: `header_len: u32, header (fields: len: u32, name=value), data_len: u32,
//! data`. The `op` field says the kind: 0x03 bag header, 0x05 chunk (`compression` none / bz2 / lz4, `size`), 0x07
//! connection (`conn`, `topic`; data = connection header with `type`, `md5sum`, `message_definition`), 0x02 message
//! data (`conn`, `time`), 0x04 index data, 0x06 chunk info.

use super::{ChunkLoc, Compression, Connection, Loc, Scan};
use crate::ros::MsgKind;
use crate::ros::Wire;
use std::collections::{BTreeMap, HashMap};
use std::io::{Seek, SeekFrom, Write};

pub(super) const MAGIC: &[u8] = b"#ROSBAG V2.0\n";

const OP_MSG: u8 = 0x02;
const OP_BAG: u8 = 0x03;
const OP_INDEX: u8 = 0x04;
const OP_CHUNK: u8 = 0x05;
const OP_CHUNK_INFO: u8 = 0x06;
const OP_CONN: u8 = 0x07;

struct Rec<'a> {
    fields: Vec<(&'a [u8], &'a [u8])>,
    data_start: usize,
    data_len: usize,
}

impl<'a> Rec<'a> {
    fn field(&self, name: &str) -> Option<&'a [u8]> {
        self.fields
            .iter()
            .find(|(n, _)| *n == name.as_bytes())
            .map(|(_, v)| *v)
    }
    fn u32(&self, name: &str) -> Option<u32> {
        self.field(name)
            .and_then(|v| v.try_into().ok())
            .map(u32::from_le_bytes)
    }
    fn op(&self) -> Option<u8> {
        self.field("op").and_then(|v| v.first().copied())
    }
}

fn u32_at(buf: &[u8], pos: usize) -> Option<u32> {
    buf.get(pos..pos.checked_add(4)?)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

fn parse_fields(h: &[u8]) -> Option<Vec<(&[u8], &[u8])>> {
    let mut out = Vec::new();
    let mut p = 0;
    while p < h.len() {
        let n = u32_at(h, p)? as usize;
        let f = h.get(p + 4..(p + 4).checked_add(n)?)?;
        let eq = f.iter().position(|&b| b == b'=')?;
        out.push((&f[..eq], &f[eq + 1..]));
        p += 4 + n;
    }
    Some(out)
}

/// Parses the record at `pos`; `None` if it runs past the buffer or its header is malformed.
fn record(buf: &[u8], pos: usize) -> Option<(Rec<'_>, usize)> {
    let hl = u32_at(buf, pos)? as usize;
    let hs = pos + 4;
    let header = buf.get(hs..hs.checked_add(hl)?)?;
    let fields = parse_fields(header)?;
    let dl = u32_at(buf, hs + hl)? as usize;
    let ds = hs + hl + 4;
    buf.get(ds..ds.checked_add(dl)?)?;
    Some((
        Rec {
            fields,
            data_start: ds,
            data_len: dl,
        },
        ds + dl,
    ))
}

fn time_ns(v: &[u8]) -> Option<u64> {
    if v.len() != 8 {
        return None;
    }
    let s = u32::from_le_bytes([v[0], v[1], v[2], v[3]]) as u64;
    let n = u32::from_le_bytes([v[4], v[5], v[6], v[7]]) as u64;
    Some(s * 1_000_000_000 + n)
}

#[derive(Default)]
struct State {
    scan: Scan,
    conns: HashMap<u32, usize>,
    unknown_conn: usize,
}

impl State {
    /// Records of one region (the file, or a chunk's data); `loc` maps a byte range of `buf` to where it lives.
    fn region(&mut self, buf: &[u8], start: usize, what: &str, loc: &dyn Fn(usize, usize) -> Loc) {
        let mut pos = start;
        while pos < buf.len() {
            let Some((r, next)) = record(buf, pos) else {
                self.scan.warnings.push(format!(
                    "{what}: damaged or truncated record at byte {pos}; what follows is lost"
                ));
                return;
            };
            self.one(buf, &r, pos, loc);
            pos = next;
        }
    }

    fn one(&mut self, buf: &[u8], r: &Rec, pos: usize, loc: &dyn Fn(usize, usize) -> Loc) {
        let data = &buf[r.data_start..r.data_start + r.data_len];
        match r.op() {
            Some(OP_CONN) => {
                let (Some(id), Some(topic)) = (r.u32("conn"), r.field("topic")) else {
                    self.scan.warnings.push(format!(
                        "connection record at byte {pos} lacks conn or topic"
                    ));
                    return;
                };
                if self.conns.contains_key(&id) {
                    return;
                }
                let ch = parse_fields(data).unwrap_or_default();
                let get = |n: &str| {
                    ch.iter()
                        .find(|(k, _)| *k == n.as_bytes())
                        .map(|(_, v)| String::from_utf8_lossy(v).into_owned())
                };
                let msg_type = get("type").unwrap_or_default();
                self.scan.connections.push(Connection {
                    topic: String::from_utf8_lossy(topic).into_owned(),
                    kind: MsgKind::from_type_name(&msg_type),
                    msg_type,
                    wire: Some(Wire::Ros1),
                });
                self.conns.insert(id, self.scan.connections.len() - 1);
            }
            Some(OP_MSG) => {
                let (Some(id), Some(t)) = (r.u32("conn"), r.field("time").and_then(time_ns)) else {
                    self.scan
                        .warnings
                        .push(format!("message record at byte {pos} lacks conn or time"));
                    return;
                };
                match self.conns.get(&id) {
                    Some(&c) => self
                        .scan
                        .add_message(c, t, loc(r.data_start, r.data_len), data),
                    None => self.unknown_conn += 1,
                }
            }
            _ => {}
        }
    }
}

pub(super) fn scan(buf: &[u8], limits: &sunlit_core::Limits) -> Result<Scan, String> {
    let mut st = State::default();
    let mut pos = MAGIC.len();
    // bag header: index_pos, and whether it announces any connection or chunk
    let mut index_pos: Option<(u64, bool)> = None;
    while pos < buf.len() {
        let Some((r, next)) = record(buf, pos) else {
            st.scan.warnings.push(format!(
                "damaged or truncated record at byte {pos} of {}; what follows is lost",
                buf.len()
            ));
            break;
        };
        match r.op() {
            Some(OP_CHUNK) => {
                let at = format!("chunk at byte {pos}");
                let comp = match r.field("compression") {
                    Some(b"none") => Compression::None,
                    Some(b"lz4") => Compression::Lz4,
                    Some(b"bz2") => Compression::Bz2,
                    other => {
                        st.scan.warnings.push(format!(
                            "{at}: compression {:?} is not supported (none, lz4, bz2); its messages are skipped",
                            other.map(String::from_utf8_lossy)
                        ));
                        pos = next;
                        continue;
                    }
                };
                let data = &buf[r.data_start..r.data_start + r.data_len];
                let size = r.u32("size");
                if comp == Compression::None {
                    if size != Some(r.data_len as u32) {
                        st.scan.warnings.push(format!(
                            "{at}: size field {size:?} differs from its {} bytes of data (damaged); its messages are skipped",
                            r.data_len
                        ));
                        pos = next;
                        continue;
                    }
                    let base = r.data_start;
                    st.region(&buf[..base + r.data_len], base, &at, &|s, l| Loc::File {
                        start: s,
                        len: l,
                    });
                } else {
                    let Some(size) = size else {
                        st.scan
                            .warnings
                            .push(format!("{at}: no size field; its messages are skipped"));
                        pos = next;
                        continue;
                    };
                    match super::decompress(comp, data, size as u64, limits) {
                        Ok(d) => {
                            let chunk = st.scan.chunks.len();
                            st.scan.chunks.push(ChunkLoc {
                                start: r.data_start,
                                len: r.data_len,
                                compression: comp,
                                uncompressed: size as u64,
                            });
                            st.region(&d, 0, &at, &|s, l| Loc::Chunk {
                                chunk,
                                start: s,
                                len: l,
                            });
                        }
                        Err(e) => st
                            .scan
                            .warnings
                            .push(format!("{at}: {e}; its messages are skipped")),
                    }
                }
            }
            Some(OP_CONN) | Some(OP_MSG) => {
                st.one(buf, &r, pos, &|s, l| Loc::File { start: s, len: l })
            }
            Some(OP_BAG) => {
                let announced =
                    r.u32("conn_count").unwrap_or(1) > 0 || r.u32("chunk_count").unwrap_or(1) > 0;
                index_pos = r
                    .field("index_pos")
                    .and_then(|v| v.try_into().ok())
                    .map(|v| (u64::from_le_bytes(v), announced));
            }
            Some(OP_INDEX) | Some(OP_CHUNK_INFO) => {}
            other => st.scan.warnings.push(format!(
                "record at byte {pos} has unknown op {other:?}; skipped"
            )),
        }
        pos = next;
    }
    if st.unknown_conn > 0 {
        st.scan.warnings.push(format!(
            "{} messages on connections never declared were skipped",
            st.unknown_conn
        ));
    }
    // the writer patches index_pos when it closes the bag: 0 means it never did, a position past the end means
    // the file was cut (perhaps at a record boundary, where the scan above saw nothing wrong)
    match index_pos {
        None => st
            .scan
            .warnings
            .push("no bag header record with index_pos (damaged?)".into()),
        Some((0, _)) => st.scan.warnings.push(
            "index_pos is 0: the bag was never closed (recording interrupted?); its index is missing".into(),
        ),
        Some((p, announced)) if p > buf.len() as u64 || (p == buf.len() as u64 && announced) => st.scan.warnings.push(format!(
            "the index should start at byte {p} but the file ends at byte {} (truncated); messages after the cut are lost",
            buf.len()
        )),
        Some(_) => {}
    }
    Ok(st.scan)
}

fn field(out: &mut Vec<u8>, name: &str, value: &[u8]) {
    out.extend_from_slice(&((name.len() + 1 + value.len()) as u32).to_le_bytes());
    out.extend_from_slice(name.as_bytes());
    out.push(b'=');
    out.extend_from_slice(value);
}

fn write_record(out: &mut Vec<u8>, header: &[u8], data: &[u8]) {
    out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    out.extend_from_slice(header);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
}

fn time_bytes(ns: u64) -> [u8; 8] {
    let mut b = [0u8; 8];
    b[..4].copy_from_slice(&((ns / 1_000_000_000) as u32).to_le_bytes());
    b[4..].copy_from_slice(&((ns % 1_000_000_000) as u32).to_le_bytes());
    b
}

struct Conn {
    topic: String,
    kind: MsgKind,
}

fn conn_record(out: &mut Vec<u8>, id: u32, c: &Conn) {
    let mut h = Vec::new();
    field(&mut h, "op", &[OP_CONN]);
    field(&mut h, "conn", &id.to_le_bytes());
    field(&mut h, "topic", c.topic.as_bytes());
    let mut d = Vec::new();
    field(&mut d, "topic", c.topic.as_bytes());
    field(&mut d, "type", c.kind.ros1_name().as_bytes());
    field(&mut d, "md5sum", c.kind.ros1_md5().as_bytes());
    field(
        &mut d,
        "message_definition",
        c.kind.definition(Wire::Ros1).as_bytes(),
    );
    field(&mut d, "callerid", b"/sunlit");
    field(&mut d, "latching", b"0");
    write_record(out, &h, &d);
}

/// Writes an uncompressed ROS 1 bag with the index rosbag's tools expect (index data per chunk, connection and
/// chunk info records at the end, the bag header patched last).
pub(super) struct Ros1Writer<W: Write + Seek> {
    out: W,
    pos: u64,
    conns: Vec<Conn>,
    chunk: Vec<u8>,
    /// per connection in the open chunk: (time, offset in chunk)
    chunk_index: BTreeMap<u32, Vec<(u64, u32)>>,
    chunk_times: Option<(u64, u64)>,
    chunk_infos: Vec<ChunkInfo>,
    chunk_limit: usize,
}

const BAG_HEADER_LEN: usize = 4096;

/// A written chunk: position, start and end time, `(connection, message count)` pairs.
type ChunkInfo = (u64, u64, u64, Vec<(u32, u32)>);

impl<W: Write + Seek> Ros1Writer<W> {
    pub fn new(mut out: W) -> std::io::Result<Self> {
        out.write_all(MAGIC)?;
        out.write_all(&Self::bag_header(0, 0, 0))?;
        Ok(Self {
            out,
            pos: (MAGIC.len() + BAG_HEADER_LEN) as u64,
            conns: Vec::new(),
            chunk: Vec::new(),
            chunk_index: BTreeMap::new(),
            chunk_times: None,
            chunk_infos: Vec::new(),
            chunk_limit: 768 * 1024,
        })
    }

    fn bag_header(index_pos: u64, conns: u32, chunks: u32) -> Vec<u8> {
        let mut h = Vec::new();
        field(&mut h, "op", &[OP_BAG]);
        field(&mut h, "index_pos", &index_pos.to_le_bytes());
        field(&mut h, "conn_count", &conns.to_le_bytes());
        field(&mut h, "chunk_count", &chunks.to_le_bytes());
        let pad = BAG_HEADER_LEN - 8 - h.len();
        let mut out = Vec::with_capacity(BAG_HEADER_LEN);
        write_record(&mut out, &h, &vec![b' '; pad]);
        out
    }

    pub fn connection(&mut self, topic: &str, kind: MsgKind) -> u32 {
        if let Some(i) = self
            .conns
            .iter()
            .position(|c| c.topic == topic && c.kind == kind)
        {
            return i as u32;
        }
        self.conns.push(Conn {
            topic: topic.into(),
            kind,
        });
        (self.conns.len() - 1) as u32
    }

    pub fn write(&mut self, conn: u32, time_ns: u64, data: &[u8]) -> std::io::Result<()> {
        if !self.chunk_index.contains_key(&conn) {
            conn_record(&mut self.chunk, conn, &self.conns[conn as usize]);
            self.chunk_index.insert(conn, Vec::new());
        }
        let offset = self.chunk.len() as u32;
        let mut h = Vec::new();
        field(&mut h, "op", &[OP_MSG]);
        field(&mut h, "conn", &conn.to_le_bytes());
        field(&mut h, "time", &time_bytes(time_ns));
        write_record(&mut self.chunk, &h, data);
        if let Some(v) = self.chunk_index.get_mut(&conn) {
            v.push((time_ns, offset));
        }
        self.chunk_times = Some(match self.chunk_times {
            None => (time_ns, time_ns),
            Some((a, b)) => (a.min(time_ns), b.max(time_ns)),
        });
        if self.chunk.len() >= self.chunk_limit {
            self.flush_chunk()?;
        }
        Ok(())
    }

    fn flush_chunk(&mut self) -> std::io::Result<()> {
        let Some((t0, t1)) = self.chunk_times.take() else {
            return Ok(());
        };
        let chunk_pos = self.pos;
        let mut out = Vec::with_capacity(self.chunk.len() + 256);
        let mut h = Vec::new();
        field(&mut h, "op", &[OP_CHUNK]);
        field(&mut h, "compression", b"none");
        field(&mut h, "size", &(self.chunk.len() as u32).to_le_bytes());
        write_record(&mut out, &h, &self.chunk);
        let mut counts = Vec::new();
        for (conn, entries) in std::mem::take(&mut self.chunk_index) {
            let mut h = Vec::new();
            field(&mut h, "op", &[OP_INDEX]);
            field(&mut h, "ver", &1u32.to_le_bytes());
            field(&mut h, "conn", &conn.to_le_bytes());
            field(&mut h, "count", &(entries.len() as u32).to_le_bytes());
            let mut d = Vec::with_capacity(entries.len() * 12);
            for (t, off) in &entries {
                d.extend_from_slice(&time_bytes(*t));
                d.extend_from_slice(&off.to_le_bytes());
            }
            write_record(&mut out, &h, &d);
            counts.push((conn, entries.len() as u32));
        }
        self.out.write_all(&out)?;
        self.pos += out.len() as u64;
        self.chunk.clear();
        self.chunk_infos.push((chunk_pos, t0, t1, counts));
        Ok(())
    }

    pub fn finish(mut self) -> std::io::Result<W> {
        self.flush_chunk()?;
        let index_pos = self.pos;
        let mut out = Vec::new();
        for (i, c) in self.conns.iter().enumerate() {
            conn_record(&mut out, i as u32, c);
        }
        for (chunk_pos, t0, t1, counts) in &self.chunk_infos {
            let mut h = Vec::new();
            field(&mut h, "op", &[OP_CHUNK_INFO]);
            field(&mut h, "ver", &1u32.to_le_bytes());
            field(&mut h, "chunk_pos", &chunk_pos.to_le_bytes());
            field(&mut h, "start_time", &time_bytes(*t0));
            field(&mut h, "end_time", &time_bytes(*t1));
            field(&mut h, "count", &(counts.len() as u32).to_le_bytes());
            let mut d = Vec::new();
            for (c, n) in counts {
                d.extend_from_slice(&c.to_le_bytes());
                d.extend_from_slice(&n.to_le_bytes());
            }
            write_record(&mut out, &h, &d);
        }
        self.out.write_all(&out)?;
        self.out.seek(SeekFrom::Start(MAGIC.len() as u64))?;
        self.out.write_all(&Self::bag_header(
            index_pos,
            self.conns.len() as u32,
            self.chunk_infos.len() as u32,
        ))?;
        self.out.flush()?;
        Ok(self.out)
    }
}
