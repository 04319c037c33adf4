//! MCAP: the scanner that indexes a mapped file (see the module docs of `bag` for why it is not `mcap`'s reader).

use super::{ChunkLoc, Compression, Connection, Loc, Scan};
use crate::ros::{MsgKind, Wire};
use mcap::records::Record;
use std::collections::HashMap;

pub(super) const MAGIC: &[u8] = b"\x89MCAP0\r\n";

const OP_SCHEMA: u8 = 0x03;
const OP_CHANNEL: u8 = 0x04;
const OP_MESSAGE: u8 = 0x05;
const OP_CHUNK: u8 = 0x06;
const OP_FOOTER: u8 = 0x02;
const OP_DATA_END: u8 = 0x0F;
/// channel id, sequence, log time, publish time
const MESSAGE_PREFIX: usize = 2 + 4 + 8 + 8;

#[derive(Default)]
struct State {
    scan: Scan,
    schemas: HashMap<u16, String>,
    channels: HashMap<u16, usize>,
    unknown_channel: usize,
}

/// Records of one region: `(opcode, body offset, body length)`; stops with a warning at a record that runs past
/// the region.
fn records(
    buf: &[u8],
    mut pos: usize,
    what: &str,
    warnings: &mut Vec<String>,
) -> Vec<(u8, usize, usize)> {
    let mut out = Vec::new();
    while pos < buf.len() {
        let Some(h) = buf.get(pos..pos + 9) else {
            warnings.push(format!(
                "{what}: ends inside a record header at byte {pos} (truncated?); what follows is lost"
            ));
            break;
        };
        let op = h[0];
        let len = u64::from_le_bytes([h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]]);
        let start = pos + 9;
        match usize::try_from(len)
            .ok()
            .and_then(|l| start.checked_add(l))
            .filter(|&e| e <= buf.len())
        {
            Some(end) => {
                out.push((op, start, end - start));
                pos = end;
                if op == OP_DATA_END || op == OP_FOOTER {
                    break;
                }
            }
            None => {
                warnings.push(format!(
                    "{what}: record at byte {pos} (opcode {op:#04x}, {len} bytes) runs past the end at byte {} (truncated?); what follows is lost",
                    buf.len()
                ));
                break;
            }
        }
    }
    out
}

impl State {
    /// One record of the data section or of a chunk. `base` says where the region's bytes live.
    fn record(&mut self, op: u8, body: &[u8], loc: impl Fn(usize, usize) -> Loc, at: &str) {
        match op {
            OP_SCHEMA | OP_CHANNEL | OP_MESSAGE => {}
            _ => return,
        }
        let rec = match mcap::read::parse_record(op, body) {
            Ok(r) => r,
            Err(e) => {
                self.scan.warnings.push(format!("{at}: bad record: {e}"));
                return;
            }
        };
        match rec {
            Record::Schema { header, .. } => {
                self.schemas.insert(header.id, header.name);
            }
            Record::Channel(c) => {
                let msg_type = self.schemas.get(&c.schema_id).cloned().unwrap_or_default();
                let wire = match c.message_encoding.as_str() {
                    "cdr" => Some(Wire::Cdr),
                    "ros1" => Some(Wire::Ros1),
                    _ => None,
                };
                let kind = MsgKind::from_type_name(&msg_type);
                self.scan.connections.push(Connection {
                    topic: c.topic,
                    msg_type,
                    wire,
                    kind,
                });
                self.channels.insert(c.id, self.scan.connections.len() - 1);
            }
            Record::Message { header, data } => {
                let Some(&conn) = self.channels.get(&header.channel_id) else {
                    self.unknown_channel += 1;
                    return;
                };
                let bytes = &data[..];
                self.scan.add_message(
                    conn,
                    header.log_time,
                    loc(MESSAGE_PREFIX, bytes.len()),
                    bytes,
                );
            }
            _ => {}
        }
    }
}

pub(super) fn scan(buf: &[u8], limits: &sunlit_core::Limits) -> Result<Scan, String> {
    let mut st = State::default();
    let mut warnings = Vec::new();
    let recs = records(buf, MAGIC.len(), "data section", &mut warnings);
    st.scan.warnings.append(&mut warnings);
    for (op, start, len) in recs {
        let body = &buf[start..start + len];
        let at = format!("record at byte {}", start - 9);
        if op != OP_CHUNK {
            st.record(
                op,
                body,
                |off, l| Loc::File {
                    start: start + off,
                    len: l,
                },
                &at,
            );
            continue;
        }
        let header = match mcap::read::parse_record(op, body) {
            Ok(Record::Chunk { header, .. }) => header,
            Ok(_) => continue,
            Err(e) => {
                st.scan.warnings.push(format!(
                    "chunk at byte {}: bad chunk header: {e}; skipped",
                    start - 9
                ));
                continue;
            }
        };
        // message start/end time, uncompressed size, crc, compression string, records length
        let data_off = 8 + 8 + 8 + 4 + 4 + header.compression.len() + 8;
        let at_chunk = format!("chunk at byte {}", start - 9);
        // parse_record checked that the records length fits in the record
        let d_start = start + data_off;
        let d_len = usize::try_from(header.compressed_size).unwrap_or(usize::MAX);
        if d_start.checked_add(d_len) != Some(start + len) {
            st.scan.warnings.push(format!(
                "{at_chunk}: records length {} leaves {} bytes of the chunk record unused (damaged?); its messages are skipped",
                header.compressed_size,
                (start + len).saturating_sub(d_start.saturating_add(d_len))
            ));
            continue;
        }
        let compression = match header.compression.as_str() {
            "" => Compression::None,
            "zstd" => Compression::Zstd,
            "lz4" => Compression::Lz4,
            other => {
                st.scan.warnings.push(format!(
                    "{at_chunk}: compression `{other}` is not supported (zstd, lz4); its messages are skipped"
                ));
                continue;
            }
        };
        let records_bytes = &buf[d_start..d_start + d_len];
        if compression == Compression::None {
            if header.uncompressed_size != d_len as u64 {
                st.scan.warnings.push(format!(
                    "{at_chunk}: uncompressed size {} differs from its {d_len} bytes of records (damaged); its messages are skipped",
                    header.uncompressed_size
                ));
                continue;
            }
            if header.uncompressed_crc != 0
                && crc32fast::hash(records_bytes) != header.uncompressed_crc
            {
                st.scan.warnings.push(format!(
                    "{at_chunk}: CRC mismatch (damaged); its messages are skipped"
                ));
                continue;
            }
            let inner = records(
                &buf[..d_start + d_len],
                d_start,
                &at_chunk,
                &mut st.scan.warnings,
            );
            for (op, s, l) in inner {
                st.record(
                    op,
                    &buf[s..s + l],
                    |off, ml| Loc::File {
                        start: s + off,
                        len: ml,
                    },
                    &at_chunk,
                );
            }
            continue;
        }
        let size = header.uncompressed_size;
        let data = match super::decompress(compression, records_bytes, size, limits) {
            Ok(d) => d,
            Err(e) => {
                st.scan
                    .warnings
                    .push(format!("{at_chunk}: {e}; its messages are skipped"));
                continue;
            }
        };
        if header.uncompressed_crc != 0 && crc32fast::hash(&data) != header.uncompressed_crc {
            st.scan.warnings.push(format!(
                "{at_chunk}: CRC mismatch after decompression (damaged); its messages are skipped"
            ));
            continue;
        }
        let chunk = st.scan.chunks.len();
        st.scan.chunks.push(ChunkLoc {
            start: d_start,
            len: d_len,
            compression,
            uncompressed: size,
        });
        let inner = records(&data, 0, &at_chunk, &mut st.scan.warnings);
        for (op, s, l) in inner {
            st.record(
                op,
                &data[s..s + l],
                |off, ml| Loc::Chunk {
                    chunk,
                    start: s + off,
                    len: ml,
                },
                &at_chunk,
            );
        }
    }
    if st.unknown_channel > 0 {
        st.scan.warnings.push(format!(
            "{} messages on channels never declared were skipped",
            st.unknown_channel
        ));
    }
    Ok(st.scan)
}
