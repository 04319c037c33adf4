//! The two wire formats of ROS messages: ROS 2's CDR (XCDR1, 4-byte encapsulation header, primitives aligned to
//! their size from the end of that header) and ROS 1's packed little-endian serialisation.
//!
//! Differences the message code must know: ROS 1 strings carry no terminating NUL and `Header` starts with a `seq`;
//! ROS 2 strings count and carry a NUL, `builtin_interfaces/Time` is `int32 sec, uint32 nanosec` (ROS 1: `uint32`,
//! `uint32`). Every read is bounds-checked; a sequence length is checked against the bytes left before anything is
//! allocated, so a hostile length cannot make the reader allocate more than the input size.

use crate::IoError;

/// Which serialisation a message uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wire {
    /// ROS 1 (rosbag v2.0, TCPROS).
    Ros1,
    /// ROS 2 CDR (MCAP `cdr` message encoding, DDS).
    Cdr,
}

pub(crate) fn err(field: impl Into<String>, reason: impl Into<String>) -> IoError {
    IoError::Message {
        origin: String::new(),
        msg_type: String::new(),
        field: field.into(),
        reason: reason.into(),
    }
}

/// An error in field `field` of a message of type `msg_type`.
pub(crate) fn msg_error(msg_type: &str, field: &str, reason: impl Into<String>) -> IoError {
    IoError::Message {
        origin: String::new(),
        msg_type: msg_type.into(),
        field: field.into(),
        reason: reason.into(),
    }
}

/// A bounds-checked reader over one serialised message.
pub(crate) struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
    /// Start of the aligned body (CDR: after the encapsulation header).
    origin: usize,
    wire: Wire,
    big_endian: bool,
}

impl<'a> Reader<'a> {
    pub fn new(buf: &'a [u8], wire: Wire) -> Result<Self, IoError> {
        match wire {
            Wire::Ros1 => Ok(Self {
                buf,
                pos: 0,
                origin: 0,
                wire,
                big_endian: false,
            }),
            Wire::Cdr => {
                let h = buf.get(..4).ok_or_else(|| {
                    err(
                        "encapsulation",
                        "message shorter than the 4-byte CDR header",
                    )
                })?;
                let big_endian = match (h[0], h[1]) {
                    (0, 0) => true,
                    (0, 1) => false,
                    (a, b) => {
                        return Err(err(
                            "encapsulation",
                            format!("{a:#04x} {b:#04x} is not plain CDR (big- or little-endian)"),
                        ))
                    }
                };
                Ok(Self {
                    buf,
                    pos: 4,
                    origin: 4,
                    wire,
                    big_endian,
                })
            }
        }
    }

    pub fn wire(&self) -> Wire {
        self.wire
    }

    fn align(&mut self, n: usize) {
        if self.wire == Wire::Cdr {
            let off = (self.pos - self.origin) % n;
            if off != 0 {
                self.pos += n - off;
            }
        }
    }

    fn take(&mut self, n: usize, field: &str) -> Result<&'a [u8], IoError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len());
        match end {
            Some(end) => {
                let s = &self.buf[self.pos..end];
                self.pos = end;
                Ok(s)
            }
            None => Err(err(
                field,
                format!(
                    "message ends after {} bytes, {n} more needed",
                    self.buf.len()
                ),
            )),
        }
    }

    fn fixed<const N: usize>(&mut self, field: &str) -> Result<[u8; N], IoError> {
        self.align(N);
        let s = self.take(N, field)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        if self.big_endian {
            a.reverse();
        }
        Ok(a)
    }

    pub fn u8(&mut self, field: &str) -> Result<u8, IoError> {
        Ok(self.take(1, field)?[0])
    }
    pub fn bool(&mut self, field: &str) -> Result<bool, IoError> {
        Ok(self.u8(field)? != 0)
    }
    pub fn u32(&mut self, field: &str) -> Result<u32, IoError> {
        Ok(u32::from_le_bytes(self.fixed(field)?))
    }
    pub fn i32(&mut self, field: &str) -> Result<i32, IoError> {
        Ok(i32::from_le_bytes(self.fixed(field)?))
    }
    pub fn f64(&mut self, field: &str) -> Result<f64, IoError> {
        Ok(f64::from_le_bytes(self.fixed(field)?))
    }

    /// A sequence length, checked against the bytes left for `elem` bytes per element.
    pub fn len(&mut self, field: &str, elem: usize) -> Result<usize, IoError> {
        let n = self.u32(field)? as usize;
        let left = self.buf.len() - self.pos;
        if n.saturating_mul(elem.max(1)) > left {
            return Err(err(
                field,
                format!("length {n} but only {left} bytes left in the message"),
            ));
        }
        Ok(n)
    }

    pub fn string(&mut self, field: &str) -> Result<String, IoError> {
        let n = self.len(field, 1)?;
        let mut s = self.take(n, field)?;
        if self.wire == Wire::Cdr {
            // the length counts a terminating NUL (some writers omit it for empty strings)
            if let Some((&0, rest)) = s.split_last() {
                s = rest;
            }
        }
        std::str::from_utf8(s)
            .map(str::to_owned)
            .map_err(|_| err(field, "not UTF-8"))
    }

    /// `uint8[]` without a copy.
    pub fn bytes(&mut self, field: &str) -> Result<&'a [u8], IoError> {
        let n = self.len(field, 1)?;
        self.take(n, field)
    }

    pub fn f64_seq(&mut self, field: &str) -> Result<Vec<f64>, IoError> {
        let n = self.len(field, 8)?;
        (0..n).map(|_| self.f64(field)).collect()
    }

    pub fn f64_array<const N: usize>(&mut self, field: &str) -> Result<[f64; N], IoError> {
        let mut a = [0.0; N];
        for v in &mut a {
            *v = self.f64(field)?;
        }
        Ok(a)
    }
}

/// A writer of one serialised message (always little-endian).
pub(crate) struct Writer {
    pub buf: Vec<u8>,
    origin: usize,
    wire: Wire,
}

impl Writer {
    pub fn new(wire: Wire, capacity: usize) -> Self {
        let mut buf = Vec::with_capacity(capacity + 64);
        let origin = match wire {
            Wire::Ros1 => 0,
            Wire::Cdr => {
                buf.extend_from_slice(&[0, 1, 0, 0]);
                4
            }
        };
        Self { buf, origin, wire }
    }

    pub fn wire(&self) -> Wire {
        self.wire
    }

    fn align(&mut self, n: usize) {
        if self.wire == Wire::Cdr {
            let off = (self.buf.len() - self.origin) % n;
            if off != 0 {
                self.buf.resize(self.buf.len() + n - off, 0);
            }
        }
    }

    pub fn bool(&mut self, v: bool) {
        self.buf.push(v as u8);
    }
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn string(&mut self, s: &str) {
        match self.wire {
            Wire::Ros1 => {
                self.u32(s.len() as u32);
                self.buf.extend_from_slice(s.as_bytes());
            }
            Wire::Cdr => {
                self.u32(s.len() as u32 + 1);
                self.buf.extend_from_slice(s.as_bytes());
                self.buf.push(0);
            }
        }
    }
    pub fn bytes(&mut self, b: &[u8]) {
        self.u32(b.len() as u32);
        self.buf.extend_from_slice(b);
    }
    pub fn f64_seq(&mut self, v: &[f64]) {
        self.u32(v.len() as u32);
        for &x in v {
            self.f64(x);
        }
    }
    pub fn f64s(&mut self, v: &[f64]) {
        for &x in v {
            self.f64(x);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cdr_aligns_from_the_encapsulation_header() {
        let mut w = Writer::new(Wire::Cdr, 0);
        w.bool(true);
        w.f64(1.5);
        w.string("ab");
        // header 4, u8 at 0, pad to 8, f64 8..16, len 16..20, "ab\0"
        assert_eq!(w.buf.len(), 4 + 16 + 4 + 3);
        let mut r = Reader::new(&w.buf, Wire::Cdr).unwrap();
        assert_eq!(r.u8("a").unwrap(), 1);
        assert_eq!(r.f64("b").unwrap(), 1.5);
        assert_eq!(r.string("c").unwrap(), "ab");
        assert!(r.u8("d").is_err());
    }

    #[test]
    fn ros1_is_packed_and_strings_have_no_nul() {
        let mut w = Writer::new(Wire::Ros1, 0);
        w.bool(true);
        w.f64(1.5);
        w.string("ab");
        assert_eq!(w.buf.len(), 1 + 8 + 4 + 2);
        let mut r = Reader::new(&w.buf, Wire::Ros1).unwrap();
        assert_eq!(r.u8("a").unwrap(), 1);
        assert_eq!(r.f64("b").unwrap(), 1.5);
        assert_eq!(r.string("c").unwrap(), "ab");
    }

    #[test]
    fn hostile_lengths_are_errors_not_allocations() {
        let mut w = Writer::new(Wire::Cdr, 0);
        w.u32(u32::MAX);
        let mut r = Reader::new(&w.buf, Wire::Cdr).unwrap();
        let e = r.f64_seq("d").unwrap_err().to_string();
        assert!(e.contains("length 4294967295"), "{e}");
        assert!(Reader::new(&[1, 2], Wire::Cdr).is_err());
        assert!(Reader::new(&[7, 7, 0, 0], Wire::Cdr).is_err());
    }

    #[test]
    fn big_endian_cdr_reads() {
        let buf = [0u8, 0, 0, 0, 0, 0, 0, 5];
        let mut r = Reader::new(&buf, Wire::Cdr).unwrap();
        assert_eq!(r.u32("x").unwrap(), 5);
    }
}
