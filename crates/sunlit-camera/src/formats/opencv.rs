//! OpenCV `FileStorage`: a small, tolerant reader of the YAML and XML subsets OpenCV writes, and a YAML writer.
//!
//! OpenCV's YAML (`%YAML:1.0`, `!!opencv-matrix`) is not YAML 1.2, so instead of a YAML crate this reads exactly what
//! OpenCV (and ROS' camera_calibration_parsers) produce: block maps and sequences by indentation, flow sequences and
//! maps that may span lines, plain / quoted scalars, `#` comments, `%YAML:1.0` or `%YAML 1.0` directives, `---`.
//! Matrices (`!!opencv-matrix` in YAML, `type_id="opencv-matrix"` in XML) become [`FsNode::Mat`].
//!
//! ```
//! use sunlit_camera::formats::opencv::{parse_yaml, write_yaml};
//! let text = "%YAML:1.0\n---\nK: !!opencv-matrix\n   rows: 1\n   cols: 2\n   dt: d\n   data: [ 1., 2.5 ]\nn: 3\n";
//! let root = parse_yaml(text).unwrap();
//! assert_eq!(root.mat("K").unwrap().data, vec![1.0, 2.5]);
//! assert_eq!(root.i64("n").unwrap(), 3);
//! assert_eq!(parse_yaml(&write_yaml(&root)).unwrap(), root);
//! ```

use crate::error::{invalid, missing};
use crate::{CameraError, Mat3, Result};

/// Nesting deeper than this is rejected (a guard against stack exhaustion on hostile input).
const MAX_DEPTH: usize = 64;

/// One node of a FileStorage tree.
#[derive(Debug, Clone, PartialEq)]
pub enum FsNode {
    /// An empty value (`key:` with nothing after it, `<key/>`).
    None,
    /// An integer.
    Int(i64),
    /// A floating-point number.
    Real(f64),
    /// A string (quoted or bare).
    Str(String),
    /// A sequence (`[...]`, `- ` items, `<_>` elements), in file order.
    Seq(Vec<FsNode>),
    /// Keys in file order.
    Map(Vec<(String, FsNode)>),
    /// An `opencv-matrix`.
    Mat(FsMat),
}

/// An `opencv-matrix`: `rows x cols` elements of `channels` values each, row-major, as f64 whatever `dt` says.
#[derive(Debug, Clone, PartialEq)]
pub struct FsMat {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// OpenCV's element type code: `d`, `f`, `i`, `u`, `3d`, ...
    pub dt: String,
    /// `rows * cols * channels` values, row-major, channels interleaved.
    pub data: Vec<f64>,
}

impl FsMat {
    /// A single-channel double matrix; fails unless `data.len() == rows * cols`.
    pub fn new(rows: usize, cols: usize, data: Vec<f64>) -> Result<Self> {
        if rows.checked_mul(cols) != Some(data.len()) {
            return Err(invalid(
                "data",
                format!("{} values for a {rows}x{cols} matrix", data.len()),
            ));
        }
        Ok(Self {
            rows,
            cols,
            dt: "d".into(),
            data,
        })
    }

    /// The values, checked to be `rows x cols` and finite; `field` names the matrix in errors.
    pub fn values(&self, rows: usize, cols: usize, field: &str) -> Result<&[f64]> {
        if self.rows != rows || self.cols != cols || self.data.len() != rows * cols {
            return Err(invalid(
                field,
                format!(
                    "expected a {rows}x{cols} matrix, got {}x{} with {} values",
                    self.rows,
                    self.cols,
                    self.data.len()
                ),
            ));
        }
        if let Some(i) = self.data.iter().position(|v| !v.is_finite()) {
            return Err(invalid(
                field,
                format!("element {i} is not finite ({})", self.data[i]),
            ));
        }
        Ok(&self.data)
    }

    /// A finite 3x3 matrix, row-major.
    pub fn mat3(&self, field: &str) -> Result<Mat3> {
        let d = self.values(3, 3, field)?;
        Ok([[d[0], d[1], d[2]], [d[3], d[4], d[5]], [d[6], d[7], d[8]]])
    }

    /// A finite vector of `n` values stored as `n x 1` or `1 x n`.
    pub fn vector(&self, n: usize, field: &str) -> Result<&[f64]> {
        if self.rows == 1 {
            self.values(1, n, field)
        } else {
            self.values(n, 1, field)
        }
    }
}

impl FsNode {
    /// The value under `key` of a map; `None` for other nodes or absent keys.
    pub fn get(&self, key: &str) -> Option<&FsNode> {
        match self {
            FsNode::Map(entries) => entries.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }

    fn require(&self, key: &str) -> Result<&FsNode> {
        match self.get(key) {
            Some(FsNode::None) | None => Err(missing(key)),
            Some(v) => Ok(v),
        }
    }

    /// The matrix under `key`.
    pub fn mat(&self, key: &str) -> Result<&FsMat> {
        match self.require(key)? {
            FsNode::Mat(m) => Ok(m),
            other => Err(invalid(
                key,
                format!("expected an opencv-matrix, found {}", other.kind()),
            )),
        }
    }

    /// The number under `key` (integers are accepted).
    pub fn f64(&self, key: &str) -> Result<f64> {
        self.require(key)?.as_f64().ok_or_else(|| {
            invalid(
                key,
                format!("expected a number, found {}", self.kind_of(key)),
            )
        })
    }

    /// The integer under `key`.
    pub fn i64(&self, key: &str) -> Result<i64> {
        match self.require(key)? {
            FsNode::Int(v) => Ok(*v),
            other => Err(invalid(
                key,
                format!("expected an integer, found {}", other.kind()),
            )),
        }
    }

    /// The string under `key`.
    pub fn str(&self, key: &str) -> Result<&str> {
        match self.require(key)? {
            FsNode::Str(s) => Ok(s),
            other => Err(invalid(
                key,
                format!("expected a string, found {}", other.kind()),
            )),
        }
    }

    /// The sequence under `key`.
    pub fn seq(&self, key: &str) -> Result<&[FsNode]> {
        match self.require(key)? {
            FsNode::Seq(items) => Ok(items),
            other => Err(invalid(
                key,
                format!("expected a sequence, found {}", other.kind()),
            )),
        }
    }

    /// The nested map under `key`.
    pub fn map(&self, key: &str) -> Result<&FsNode> {
        match self.require(key)? {
            m @ FsNode::Map(_) => Ok(m),
            other => Err(invalid(
                key,
                format!("expected a map, found {}", other.kind()),
            )),
        }
    }

    /// The numbers of a sequence (or a lone number, as XML writes one-element sequences) under `key`.
    pub fn f64_vec(&self, key: &str) -> Result<Vec<f64>> {
        let node = self.require(key)?;
        let items: &[FsNode] = match node {
            FsNode::Seq(items) => items,
            single @ (FsNode::Int(_) | FsNode::Real(_)) => std::slice::from_ref(single),
            other => {
                return Err(invalid(
                    key,
                    format!("expected a sequence of numbers, found {}", other.kind()),
                ))
            }
        };
        items
            .iter()
            .enumerate()
            .map(|(i, v)| {
                v.as_f64().ok_or_else(|| {
                    invalid(key, format!("element {i} is {}, not a number", v.kind()))
                })
            })
            .collect()
    }

    /// The node's value as a number (an `Int` or a `Real`); `None` for any other node.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            FsNode::Int(v) => Some(*v as f64),
            FsNode::Real(v) => Some(*v),
            _ => None,
        }
    }

    /// `"a map"`, `"a string"`, ... for error messages.
    pub fn kind(&self) -> &'static str {
        match self {
            FsNode::None => "nothing",
            FsNode::Int(_) => "an integer",
            FsNode::Real(_) => "a real",
            FsNode::Str(_) => "a string",
            FsNode::Seq(_) => "a sequence",
            FsNode::Map(_) => "a map",
            FsNode::Mat(_) => "a matrix",
        }
    }

    fn kind_of(&self, key: &str) -> &'static str {
        self.get(key).map_or("nothing", FsNode::kind)
    }
}

// ------------------------------------------------------------------------------------------------------------------
// YAML reader

const YAML: &str = "OpenCV YAML";

fn perr(line: usize, reason: impl Into<String>) -> CameraError {
    CameraError::Parse {
        format: YAML,
        line,
        reason: reason.into(),
    }
}

struct Line {
    indent: usize,
    text: String,
    line: usize,
}

/// Parses OpenCV FileStorage YAML (or plain block YAML of the same shape) into its root node, normally a map.
pub fn parse_yaml(text: &str) -> Result<FsNode> {
    let lines = logical_lines(text)?;
    if lines.is_empty() {
        return Ok(FsNode::Map(Vec::new()));
    }
    let mut p = Block { lines, pos: 0 };
    let first = p.lines[0].indent;
    let root = p.node(first, 0)?;
    if let Some(l) = p.lines.get(p.pos) {
        return Err(perr(
            l.line,
            format!("unexpected content `{}`", short(&l.text)),
        ));
    }
    Ok(root)
}

fn short(s: &str) -> String {
    s.chars().take(40).collect()
}

/// Strips comments and directives, and joins flow collections that span lines into one logical line.
fn logical_lines(text: &str) -> Result<Vec<Line>> {
    let mut out: Vec<Line> = Vec::new();
    let mut open: Option<(Line, i64)> = None;
    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        let content = strip_comment(raw.trim_end_matches('\r'));
        if let Some((mut l, depth)) = open.take() {
            l.text.push(' ');
            l.text.push_str(content.trim());
            let depth = depth + bracket_balance(content);
            if depth > 0 {
                open = Some((l, depth));
            } else {
                out.push(l);
            }
            continue;
        }
        let trimmed = content.trim_end();
        let body = trimmed.trim_start_matches([' ', '\t']);
        if body.is_empty() {
            continue;
        }
        let indent = trimmed.len() - body.len();
        if indent == 0
            && (body.starts_with('%') || body == "---" || body.starts_with("--- ") || body == "...")
        {
            continue;
        }
        let l = Line {
            indent,
            text: body.to_string(),
            line: n,
        };
        let depth = bracket_balance(body);
        if depth > 0 {
            open = Some((l, depth));
        } else {
            out.push(l);
        }
    }
    if let Some((l, _)) = open {
        return Err(perr(l.line, "unclosed `[` or `{` (truncated file?)"));
    }
    Ok(out)
}

/// Scans one line the way the reader will parse it: a quote opens a quoted scalar only where a value starts (line
/// start, after `- `, `: `, `[`, `{` or `,`), so `a'b` stays plain. Returns the start of a `#` comment, if any, and
/// the bracket balance of the line.
fn scan_line(s: &str) -> (Option<usize>, i64) {
    let mut quote: Option<char> = None;
    let mut depth = 0i64;
    let (mut value_start, mut line_start) = (true, true);
    let mut prev: Option<char> = None;
    let mut chars = s.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        if let Some(q) = quote {
            let escaped = (q == '"' && c == '\\')
                || (c == q && q == '\'' && chars.peek().is_some_and(|&(_, n)| n == '\''));
            if escaped {
                chars.next();
            } else if c == q {
                quote = None;
            }
            prev = Some(c);
            continue;
        }
        match c {
            '"' | '\'' if value_start => quote = Some(c),
            '#' if prev.is_none_or(|p| p == ' ' || p == '\t') => return (Some(i), depth),
            '[' | '{' => depth += 1,
            ']' | '}' => depth -= 1,
            _ => {}
        }
        value_start = match c {
            '[' | '{' | ',' => true,
            ' ' | '\t' => value_start || prev == Some(':') || (prev == Some('-') && line_start),
            _ => false,
        };
        line_start = line_start && matches!(c, ' ' | '\t' | '-');
        prev = Some(c);
    }
    (None, depth)
}

fn strip_comment(s: &str) -> &str {
    match scan_line(s).0 {
        Some(i) => &s[..i],
        None => s,
    }
}

fn bracket_balance(s: &str) -> i64 {
    scan_line(s).1
}

fn is_seq_item(text: &str) -> bool {
    text == "-" || text.starts_with("- ")
}

/// Splits `key: value` (value may be empty); `None` if the line is not a map entry.
fn split_key(text: &str) -> Option<(String, &str)> {
    if text.starts_with(['[', '{', '!']) {
        return None;
    }
    if let Some(q) = text.bytes().next().filter(|c| *c == b'"' || *c == b'\'') {
        // A quoted key, escapes and all.
        let mut f = Flow {
            s: text.as_bytes(),
            text,
            i: 0,
            line: 0,
            flow: 0,
        };
        let Ok(FsNode::Str(key)) = f.quoted(q) else {
            return None;
        };
        let rest = text[f.i..].trim_start();
        let value = rest.strip_prefix(':')?;
        if !(value.is_empty() || value.starts_with(' ')) {
            return None;
        }
        return Some((key, value.trim()));
    }
    let bytes = text.as_bytes();
    for (i, &b) in bytes.iter().enumerate() {
        if b == b':' && (i + 1 == bytes.len() || bytes[i + 1] == b' ' || bytes[i + 1] == b'\t') {
            let key = text[..i].trim_end();
            // `[a: b]`-like text is a flow value, not a key.
            if key.is_empty() || key.contains(['[', ']', '{', '}']) {
                return None;
            }
            return Some((key.to_string(), text[i + 1..].trim()));
        }
    }
    None
}

/// Splits a leading `!!tag` / `!<tag>` from a value.
fn strip_tag(v: &str) -> (Option<&str>, &str) {
    if let Some(rest) = v.strip_prefix("!<") {
        if let Some(end) = rest.find('>') {
            return (Some(&rest[..end]), rest[end + 1..].trim_start());
        }
    }
    if v.starts_with('!') {
        let end = v.find([' ', '\t']).unwrap_or(v.len());
        return (Some(&v[..end]), v[end..].trim_start());
    }
    (None, v)
}

struct Block {
    lines: Vec<Line>,
    pos: usize,
}

impl Block {
    fn node(&mut self, indent: usize, depth: usize) -> Result<FsNode> {
        let Some(l) = self.lines.get(self.pos) else {
            return Ok(FsNode::None);
        };
        if depth > MAX_DEPTH {
            return Err(perr(l.line, "nesting too deep"));
        }
        if is_seq_item(&l.text) {
            self.seq(indent, depth)
        } else if split_key(&l.text).is_some() {
            self.map(indent, depth)
        } else {
            let (line, text) = (l.line, l.text.clone());
            self.pos += 1;
            let (tag, v) = strip_tag(&text);
            apply_tag(tag, inline(v, line, depth)?, line, "-")
        }
    }

    fn seq(&mut self, indent: usize, depth: usize) -> Result<FsNode> {
        let mut items = Vec::new();
        while let Some(l) = self.lines.get(self.pos) {
            if l.indent != indent || !is_seq_item(&l.text) {
                break;
            }
            let rest = l.text[1..].trim_start();
            if rest.is_empty() {
                self.pos += 1;
                match self.lines.get(self.pos) {
                    Some(next) if next.indent > indent => {
                        let ind = next.indent;
                        items.push(self.node(ind, depth + 1)?);
                    }
                    _ => items.push(FsNode::None),
                }
            } else {
                // `- key: v` or `- - x`: the rest is a node at the column where it starts.
                let offset = indent + (l.text.len() - rest.len());
                let rest = rest.to_string();
                self.lines[self.pos].indent = offset;
                self.lines[self.pos].text = rest;
                items.push(self.node(offset, depth + 1)?);
            }
        }
        self.check_dedent(indent)?;
        Ok(FsNode::Seq(items))
    }

    fn map(&mut self, indent: usize, depth: usize) -> Result<FsNode> {
        let mut entries = Vec::new();
        let mut lines_of: std::collections::HashMap<String, usize> = Default::default();
        while let Some(l) = self.lines.get(self.pos) {
            if l.indent != indent {
                break;
            }
            let line = l.line;
            let Some((key, value)) = split_key(&l.text) else {
                return Err(perr(
                    line,
                    format!("expected `key: value`, found `{}`", short(&l.text)),
                ));
            };
            let value = value.to_string();
            self.pos += 1;
            let (tag, v) = strip_tag(&value);
            let node = if v.is_empty() {
                match self.lines.get(self.pos) {
                    Some(next) if next.indent > indent => {
                        let ind = next.indent;
                        self.node(ind, depth + 1)?
                    }
                    Some(next) if next.indent == indent && is_seq_item(&next.text) => {
                        self.seq(indent, depth + 1)?
                    }
                    _ => FsNode::None,
                }
            } else {
                inline(v, line, depth)?
            };
            let node = apply_tag(tag, node, line, &key)?;
            if let Some(first) = lines_of.get(&key) {
                // OpenCV keeps one of them silently; which one a reader gets is not a guess to make
                return Err(perr(
                    line,
                    format!("key `{key}` appears twice (first at line {first})"),
                ));
            }
            lines_of.insert(key.clone(), line);
            entries.push((key, node));
        }
        self.check_dedent(indent)?;
        Ok(FsNode::Map(entries))
    }

    fn check_dedent(&self, indent: usize) -> Result<()> {
        match self.lines.get(self.pos) {
            Some(l) if l.indent > indent => Err(perr(
                l.line,
                format!("unexpected indentation at `{}`", short(&l.text)),
            )),
            _ => Ok(()),
        }
    }
}

fn apply_tag(tag: Option<&str>, node: FsNode, line: usize, key: &str) -> Result<FsNode> {
    match tag {
        Some(t) if t.ends_with("opencv-matrix") => {
            to_mat(&node).map(FsNode::Mat).map_err(|e| match e {
                CameraError::InvalidParameter { field, reason } => {
                    perr(line, format!("`{key}` (opencv-matrix) {field}: {reason}"))
                }
                CameraError::MissingField { field } => {
                    perr(line, format!("`{key}` (opencv-matrix) has no `{field}`"))
                }
                other => other,
            })
        }
        _ => Ok(node),
    }
}

/// An `opencv-matrix` map (rows, cols, dt, data) as a matrix.
fn to_mat(node: &FsNode) -> Result<FsMat> {
    let dim = |key: &str| -> Result<usize> {
        let v = match node.require(key)? {
            FsNode::Int(v) => *v,
            other => {
                return Err(invalid(
                    key,
                    format!("expected an integer, found {}", other.kind()),
                ))
            }
        };
        usize::try_from(v)
            .ok()
            .filter(|&v| v <= 1 << 24)
            .ok_or_else(|| invalid(key, format!("{v} is not a valid size")))
    };
    let rows = dim("rows")?;
    let cols = dim("cols")?;
    let dt = match node.require("dt")? {
        FsNode::Str(s) => s.clone(),
        other => {
            return Err(invalid(
                "dt",
                format!("expected a type code, found {}", other.kind()),
            ))
        }
    };
    let digits: String = dt.chars().take_while(char::is_ascii_digit).collect();
    let channels: usize = if digits.is_empty() {
        1
    } else {
        digits
            .parse()
            .ok()
            .filter(|&c| (1..=512).contains(&c))
            .ok_or_else(|| invalid("dt", format!("bad type code `{dt}`")))?
    };
    // the element type: integers must be integers in its range, floats within f32 for `f`
    let (lo, hi, integer) = match &dt[digits.len()..] {
        "u" => (0.0, 255.0, true),
        "c" => (-128.0, 127.0, true),
        "w" => (0.0, 65535.0, true),
        "s" => (-32768.0, 32767.0, true),
        "i" => (i32::MIN as f64, i32::MAX as f64, true),
        "f" => (f32::MIN as f64, f32::MAX as f64, false),
        "d" => (f64::MIN, f64::MAX, false),
        other => {
            return Err(invalid(
                "dt",
                format!("unknown element type `{other}` in `{dt}` (u, c, w, s, i, f or d)"),
            ))
        }
    };
    let data = match node.get("data") {
        None | Some(FsNode::None) if rows * cols == 0 => Vec::new(),
        _ => node.f64_vec("data")?,
    };
    let want = rows.saturating_mul(cols).saturating_mul(channels);
    if data.len() != want {
        return Err(invalid(
            "data",
            format!(
                "{} values for {rows}x{cols} elements of type `{dt}` (needs {want})",
                data.len()
            ),
        ));
    }
    if let Some((k, v)) = data
        .iter()
        .enumerate()
        // non-finite floats are left to the fields that read them (they say which value is not finite)
        .find(|(_, v)| {
            if integer {
                v.fract() != 0.0 || !(lo..=hi).contains(*v)
            } else {
                v.is_finite() && !(lo..=hi).contains(*v)
            }
        })
    {
        return Err(invalid(
            "data",
            format!("value {k} ({v}) is not of the element type `{dt}`"),
        ));
    }
    Ok(FsMat {
        rows,
        cols,
        dt,
        data,
    })
}

/// A value on one logical line: a flow collection, a quoted string or a plain scalar.
fn inline(v: &str, line: usize, depth: usize) -> Result<FsNode> {
    let mut f = Flow {
        s: v.as_bytes(),
        text: v,
        i: 0,
        line,
        flow: 0,
    };
    let node = f.value(depth)?;
    f.ws();
    if f.i < f.s.len() {
        return Err(perr(
            line,
            format!("unexpected `{}` after a value", short(&v[f.i..])),
        ));
    }
    Ok(node)
}

struct Flow<'a> {
    s: &'a [u8],
    text: &'a str,
    i: usize,
    line: usize,
    /// Open `[` / `{` around the cursor: only inside them do `,` `]` `}` end a plain scalar.
    flow: usize,
}

impl Flow<'_> {
    fn ws(&mut self) {
        while self.i < self.s.len() && (self.s[self.i] == b' ' || self.s[self.i] == b'\t') {
            self.i += 1;
        }
    }

    fn value(&mut self, depth: usize) -> Result<FsNode> {
        if depth > MAX_DEPTH {
            return Err(perr(self.line, "nesting too deep"));
        }
        self.ws();
        if self.s.get(self.i) == Some(&b'!') {
            let rest = &self.text[self.i..];
            let (tag, after) = strip_tag(rest);
            self.i += rest.len() - after.len();
            self.ws();
            let v = match self.s.get(self.i) {
                None | Some(b',' | b']' | b'}') => FsNode::None,
                _ => self.value(depth + 1)?,
            };
            return apply_tag(tag, v, self.line, "-");
        }
        match self.s.get(self.i) {
            Some(b'[') => {
                self.i += 1;
                self.flow += 1;
                let mut items = Vec::new();
                loop {
                    self.ws();
                    match self.s.get(self.i) {
                        Some(b']') => {
                            self.i += 1;
                            self.flow -= 1;
                            return Ok(FsNode::Seq(items));
                        }
                        None => return Err(perr(self.line, "unclosed `[`")),
                        _ => {}
                    }
                    items.push(self.value(depth + 1)?);
                    self.ws();
                    match self.s.get(self.i) {
                        Some(b',') => self.i += 1,
                        Some(b']') => {}
                        _ => return Err(perr(self.line, "expected `,` or `]` in a flow sequence")),
                    }
                }
            }
            Some(b'{') => {
                self.i += 1;
                self.flow += 1;
                let mut entries = Vec::new();
                loop {
                    self.ws();
                    match self.s.get(self.i) {
                        Some(b'}') => {
                            self.i += 1;
                            self.flow -= 1;
                            return Ok(FsNode::Map(entries));
                        }
                        None => return Err(perr(self.line, "unclosed `{`")),
                        _ => {}
                    }
                    let key = match self.value(depth + 1)? {
                        FsNode::Str(s) => s,
                        FsNode::Int(v) => v.to_string(),
                        other => {
                            return Err(perr(
                                self.line,
                                format!("a flow map key cannot be {}", other.kind()),
                            ))
                        }
                    };
                    self.ws();
                    if self.s.get(self.i) != Some(&b':') {
                        return Err(perr(self.line, format!("expected `:` after key `{key}`")));
                    }
                    self.i += 1;
                    self.ws();
                    let v = match self.s.get(self.i) {
                        Some(b',') | Some(b'}') => FsNode::None,
                        _ => self.value(depth + 1)?,
                    };
                    entries.push((key, v));
                    self.ws();
                    match self.s.get(self.i) {
                        Some(b',') => self.i += 1,
                        Some(b'}') => {}
                        _ => return Err(perr(self.line, "expected `,` or `}` in a flow map")),
                    }
                }
            }
            Some(&q @ (b'"' | b'\'')) => self.quoted(q),
            Some(_) => {
                let start = self.i;
                while self.i < self.s.len() && self.flow > 0 {
                    let c = self.s[self.i];
                    if c == b',' || c == b']' || c == b'}' {
                        break;
                    }
                    if c == b':' && self.s.get(self.i + 1).is_none_or(|n| *n == b' ') {
                        break;
                    }
                    self.i += 1;
                }
                if self.flow == 0 {
                    self.i = self.s.len();
                }
                Ok(plain(self.text[start..self.i].trim()))
            }
            None => Ok(FsNode::None),
        }
    }

    fn quoted(&mut self, q: u8) -> Result<FsNode> {
        self.i += 1;
        let mut out = String::new();
        let mut start = self.i;
        while self.i < self.s.len() {
            let c = self.s[self.i];
            if c == q {
                if q == b'\'' && self.s.get(self.i + 1) == Some(&b'\'') {
                    out.push_str(&self.text[start..=self.i]);
                    self.i += 2;
                    start = self.i;
                    continue;
                }
                out.push_str(&self.text[start..self.i]);
                self.i += 1;
                return Ok(FsNode::Str(out));
            }
            if c == b'\\' && q == b'"' {
                out.push_str(&self.text[start..self.i]);
                let e = self
                    .s
                    .get(self.i + 1)
                    .copied()
                    .ok_or_else(|| perr(self.line, "unfinished escape"))?;
                out.push(match e {
                    b'n' => '\n',
                    b't' => '\t',
                    b'r' => '\r',
                    b'0' => '\0',
                    b'"' => '"',
                    b'\\' => '\\',
                    b'/' => '/',
                    b'x' | b'u' => {
                        let n = if e == b'x' { 2 } else { 4 };
                        let hex = self
                            .text
                            .get(self.i + 2..self.i + 2 + n)
                            .ok_or_else(|| perr(self.line, "short `\\x` / `\\u` escape"))?;
                        let code = u32::from_str_radix(hex, 16)
                            .map_err(|_| perr(self.line, format!("bad escape `{hex}`")))?;
                        self.i += n;
                        char::from_u32(code).ok_or_else(|| {
                            perr(self.line, format!("escape {code:#x} is not a character"))
                        })?
                    }
                    _ => return Err(perr(self.line, format!("unknown escape `\\{}`", e as char))),
                });
                self.i += 2;
                start = self.i;
                continue;
            }
            self.i += 1;
        }
        Err(perr(self.line, "unclosed quoted string"))
    }
}

/// A plain scalar: integer, real (OpenCV's `1.`, `.5`, `.Inf`, `.Nan` included) or string.
fn plain(s: &str) -> FsNode {
    if s.is_empty() || s == "~" || s == "null" {
        return FsNode::None;
    }
    if let Ok(v) = s.parse::<i64>() {
        return FsNode::Int(v);
    }
    let (sign, body) = match s.strip_prefix('-') {
        Some(b) => (-1.0, b),
        None => (1.0, s.strip_prefix('+').unwrap_or(s)),
    };
    match body {
        ".Inf" | ".inf" | ".INF" => return FsNode::Real(sign * f64::INFINITY),
        ".Nan" | ".nan" | ".NaN" | ".NAN" => return FsNode::Real(f64::NAN),
        _ => {}
    }
    // Only digits, '.', 'e' and signs: Rust would otherwise also accept `inf` / `NaN` words as numbers.
    let numeric = body.starts_with(|c: char| c.is_ascii_digit() || c == '.')
        && body
            .chars()
            .all(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '+' | '-'));
    if numeric {
        if let Ok(v) = s.parse::<f64>() {
            return FsNode::Real(v);
        }
    }
    FsNode::Str(s.to_string())
}

// ------------------------------------------------------------------------------------------------------------------
// XML reader

const XML: &str = "OpenCV XML";

fn xerr(text: &str, at: usize, reason: impl Into<String>) -> CameraError {
    let line = text.as_bytes()[..at.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1;
    CameraError::Parse {
        format: XML,
        line,
        reason: reason.into(),
    }
}

/// Parses OpenCV FileStorage XML (`<opencv_storage>`) into its root map. Elements named `_` are sequence items,
/// whitespace-separated text is a sequence of scalars, `type_id="opencv-matrix"` elements are matrices.
pub fn parse_xml(text: &str) -> Result<FsNode> {
    let mut x = Xml { t: text, i: 0 };
    x.misc()?;
    let (name, attrs, empty) = x.open_tag()?;
    if name != "opencv_storage" {
        return Err(xerr(
            text,
            x.i,
            format!("root element is `<{name}>`, expected `<opencv_storage>`"),
        ));
    }
    let root = if empty {
        FsNode::Map(Vec::new())
    } else {
        x.content(&name, &attrs, 0)?
    };
    x.misc()?;
    if x.i < text.len() {
        return Err(xerr(text, x.i, "content after `</opencv_storage>`"));
    }
    match root {
        FsNode::None => Ok(FsNode::Map(Vec::new())),
        m @ FsNode::Map(_) => Ok(m),
        other => Err(xerr(
            text,
            x.i,
            format!(
                "`<opencv_storage>` holds {}, expected named elements",
                other.kind()
            ),
        )),
    }
}

type Attrs = Vec<(String, String)>;

struct Xml<'a> {
    t: &'a str,
    i: usize,
}

impl<'a> Xml<'a> {
    fn rest(&self) -> &'a str {
        &self.t[self.i..]
    }

    /// Skips whitespace, comments, `<?...?>` and `<!DOCTYPE ...>`.
    fn misc(&mut self) -> Result<()> {
        loop {
            let r = self.rest();
            let trimmed = r.trim_start();
            self.i += r.len() - trimmed.len();
            let (open, close) = if trimmed.starts_with("<!--") {
                ("<!--", "-->")
            } else if trimmed.starts_with("<?") {
                ("<?", "?>")
            } else if trimmed.starts_with("<!") {
                ("<!", ">")
            } else {
                return Ok(());
            };
            match trimmed[open.len()..].find(close) {
                Some(end) => self.i += open.len() + end + close.len(),
                None => return Err(xerr(self.t, self.i, format!("unclosed `{open}`"))),
            }
        }
    }

    /// Reads `<name attr="v" ...>` or `<name .../>`; returns (name, attributes, self-closing).
    fn open_tag(&mut self) -> Result<(String, Attrs, bool)> {
        let start = self.i;
        let r = self.rest();
        if !r.starts_with('<') {
            return Err(xerr(self.t, start, "expected an element"));
        }
        let end = r
            .find('>')
            .ok_or_else(|| xerr(self.t, start, "unclosed tag (truncated file?)"))?;
        let inner = &r[1..end];
        self.i += end + 1;
        let (inner, empty) = match inner.strip_suffix('/') {
            Some(s) => (s, true),
            None => (inner, false),
        };
        let name_end = inner
            .find(|c: char| c.is_whitespace())
            .unwrap_or(inner.len());
        let name = &inner[..name_end];
        if name.is_empty() || name.starts_with('/') {
            return Err(xerr(self.t, start, format!("bad tag `<{}>`", short(inner))));
        }
        let mut attrs = Vec::new();
        let mut a = inner[name_end..].trim();
        while !a.is_empty() {
            let eq = a
                .find('=')
                .ok_or_else(|| xerr(self.t, start, format!("bad attribute in `<{name}>`")))?;
            let key = a[..eq].trim().to_string();
            let v = a[eq + 1..].trim_start();
            let q = v.chars().next().filter(|c| *c == '"' || *c == '\'');
            let q = q.ok_or_else(|| {
                xerr(
                    self.t,
                    start,
                    format!("unquoted attribute `{key}` in `<{name}>`"),
                )
            })?;
            let close = v[1..]
                .find(q)
                .ok_or_else(|| xerr(self.t, start, "unclosed attribute value"))?;
            attrs.push((key, unescape(&v[1..close + 1])));
            a = v[close + 2..].trim_start();
        }
        Ok((name.to_string(), attrs, empty))
    }

    /// The content of an open element up to and including its closing tag.
    fn content(&mut self, name: &str, attrs: &[(String, String)], depth: usize) -> Result<FsNode> {
        if depth > MAX_DEPTH {
            return Err(xerr(self.t, self.i, "nesting too deep"));
        }
        let mut children: Vec<(String, FsNode)> = Vec::new();
        let mut text = String::new();
        loop {
            let r = self.rest();
            let lt = r.find('<').ok_or_else(|| {
                xerr(
                    self.t,
                    self.i,
                    format!("`<{name}>` is never closed (truncated file?)"),
                )
            })?;
            text.push_str(&r[..lt]);
            self.i += lt;
            let r = self.rest();
            if r.starts_with("<!--") || r.starts_with("<?") {
                self.misc()?;
                continue;
            }
            if let Some(close) = r.strip_prefix("</") {
                let end = close
                    .find('>')
                    .ok_or_else(|| xerr(self.t, self.i, "unclosed end tag"))?;
                if close[..end].trim() != name {
                    return Err(xerr(
                        self.t,
                        self.i,
                        format!("`</{}>` closes `<{name}>`", &close[..end]),
                    ));
                }
                self.i += 2 + end + 1;
                break;
            }
            let (child, child_attrs, empty) = self.open_tag()?;
            let node = if empty {
                FsNode::None
            } else {
                self.content(&child, &child_attrs, depth + 1)?
            };
            children.push((child, node));
        }
        let node = if children.is_empty() {
            let tokens = xml_tokens(&text).map_err(|reason| xerr(self.t, self.i, reason))?;
            match tokens.len() {
                0 => FsNode::None,
                1 => tokens.into_iter().next().unwrap_or(FsNode::None),
                _ => FsNode::Seq(tokens),
            }
        } else if !text.trim().is_empty() {
            return Err(xerr(
                self.t,
                self.i,
                format!("`<{name}>` mixes text and elements"),
            ));
        } else if children.iter().all(|(k, _)| k == "_") {
            FsNode::Seq(children.into_iter().map(|(_, v)| v).collect())
        } else {
            let mut seen = std::collections::HashSet::new();
            if let Some((k, _)) = children.iter().find(|(k, _)| !seen.insert(k.as_str())) {
                return Err(xerr(
                    self.t,
                    self.i,
                    format!("`<{name}>` holds `<{k}>` twice"),
                ));
            }
            FsNode::Map(children)
        };
        if attrs
            .iter()
            .any(|(k, v)| k == "type_id" && v == "opencv-matrix")
        {
            return to_mat(&node)
                .map(FsNode::Mat)
                .map_err(|e| xerr(self.t, self.i, format!("`<{name}>`: {e}")));
        }
        Ok(node)
    }
}

/// Whitespace-separated scalars, `"..."` strings kept whole.
fn xml_tokens(text: &str) -> std::result::Result<Vec<FsNode>, String> {
    let mut out = Vec::new();
    let mut rest = text.trim_start();
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix('"') {
            let end = r.find('"').ok_or("unclosed quoted string")?;
            out.push(FsNode::Str(unescape(&r[..end])));
            rest = r[end + 1..].trim_start();
        } else {
            let end = rest.find(char::is_whitespace).unwrap_or(rest.len());
            match plain(&unescape(&rest[..end])) {
                FsNode::Str(s) => out.push(FsNode::Str(s)),
                other => out.push(other),
            }
            rest = rest[end..].trim_start();
        }
    }
    Ok(out)
}

fn unescape(s: &str) -> String {
    if !s.contains('&') {
        return s.to_string();
    }
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

// ------------------------------------------------------------------------------------------------------------------
// YAML writer

/// Writes a map as OpenCV FileStorage YAML (`%YAML:1.0`, `!!opencv-matrix`), readable by `cv::FileStorage`.
/// Reals are written in Rust's shortest round-trip form, so [`parse_yaml`] gives back the same values exactly.
pub fn write_yaml(root: &FsNode) -> String {
    let mut out = String::from("%YAML:1.0\n---\n");
    match root {
        FsNode::Map(entries) => write_entries(&mut out, entries, 0),
        FsNode::None => {}
        other => {
            write_inline(&mut out, other);
            out.push('\n');
        }
    }
    out
}

fn write_entries(out: &mut String, entries: &[(String, FsNode)], indent: usize) {
    for (k, v) in entries {
        out.push_str(&" ".repeat(indent));
        out.push_str(&yaml_key(k));
        out.push(':');
        write_value(out, v, indent);
    }
}

/// Writes after `key:` (or `-`): inline scalars and flat sequences, blocks for the rest.
fn write_value(out: &mut String, v: &FsNode, indent: usize) {
    let pad = " ".repeat(indent + 3);
    match v {
        FsNode::Mat(m) => {
            out.push_str(" !!opencv-matrix\n");
            out.push_str(&format!(
                "{pad}rows: {}\n{pad}cols: {}\n{pad}dt: {}\n{pad}data: [ ",
                m.rows,
                m.cols,
                yaml_str(&m.dt)
            ));
            for (i, x) in m.data.iter().enumerate() {
                if i > 0 {
                    out.push_str(if i % 4 == 0 { ",\n" } else { ", " });
                    if i % 4 == 0 {
                        out.push_str(&" ".repeat(indent + 7));
                    }
                }
                out.push_str(&real(*x));
            }
            out.push_str(" ]\n");
        }
        FsNode::Map(entries) if !entries.is_empty() => {
            out.push('\n');
            write_entries(out, entries, indent + 3);
        }
        FsNode::Seq(items)
            if !items.is_empty()
                && items
                    .iter()
                    .any(|i| matches!(i, FsNode::Map(_) | FsNode::Mat(_) | FsNode::Seq(_))) =>
        {
            out.push('\n');
            for item in items {
                out.push_str(&pad);
                out.push('-');
                match item {
                    FsNode::Map(entries) if !entries.is_empty() => {
                        // First entry on the dash line, the others aligned with it.
                        let mut first = String::new();
                        write_entries(&mut first, entries, indent + 5);
                        out.push(' ');
                        out.push_str(first.trim_start());
                    }
                    other => write_value(out, other, indent + 3),
                }
            }
        }
        other => {
            if !matches!(other, FsNode::None) {
                out.push(' ');
                write_inline(out, other);
            }
            out.push('\n');
        }
    }
}

fn write_inline(out: &mut String, v: &FsNode) {
    match v {
        // Inside a flow collection an empty item must stay visible (`[ 1, , ]` would lose it).
        FsNode::None => out.push('~'),
        FsNode::Int(i) => out.push_str(&i.to_string()),
        FsNode::Real(x) => out.push_str(&real(*x)),
        FsNode::Str(s) => out.push_str(&yaml_str(s)),
        FsNode::Seq(items) => {
            out.push_str("[ ");
            for (i, item) in items.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                write_inline(out, item);
            }
            out.push_str(" ]");
        }
        FsNode::Map(entries) => {
            out.push_str("{ ");
            for (i, (k, v)) in entries.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                out.push_str(&yaml_key(k));
                out.push_str(": ");
                write_inline(out, v);
            }
            out.push_str(" }");
        }
        FsNode::Mat(m) => {
            let data: Vec<String> = m.data.iter().map(|x| real(*x)).collect();
            out.push_str(&format!(
                "!!opencv-matrix {{ rows: {}, cols: {}, dt: {}, data: [ {} ] }}",
                m.rows,
                m.cols,
                yaml_str(&m.dt),
                data.join(", ")
            ));
        }
    }
}

/// Shortest round-trip form, always recognisable as a real (`1.0`, not `1`).
pub(crate) fn real(x: f64) -> String {
    if x.is_nan() {
        ".Nan".into()
    } else if x.is_infinite() {
        if x > 0.0 {
            ".Inf".into()
        } else {
            "-.Inf".into()
        }
    } else {
        format!("{x:?}")
    }
}

fn yaml_key(k: &str) -> String {
    let plain_ok = !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.');
    // Number-like keys are quoted: inside a flow map they would read back as numbers.
    let reads_as_string = matches!(plain(k), FsNode::Str(ref p) if p == k);
    if plain_ok && reads_as_string && !k.starts_with('-') {
        k.to_string()
    } else {
        quote(k)
    }
}

fn yaml_str(s: &str) -> String {
    let reads_back = matches!(plain(s), FsNode::Str(ref p) if p == s);
    let safe = reads_back
        && !s.starts_with([
            ' ', '-', '!', '[', '{', '"', '\'', '#', '%', '&', '*', '|', '>', '@', '`', '?', ':',
        ])
        && !s.ends_with(|c: char| c.is_whitespace() || c == ':')
        && !s.starts_with(char::is_whitespace)
        && !s.contains(char::is_control)
        // `---` / `...` at a line start are document markers.
        && !s.starts_with("---")
        && !s.starts_with("...")
        && !s.contains(": ")
        && !s.contains(" #")
        && !s.contains([',', '[', ']', '{', '}', '\n', '\t', '\r']);
    if safe {
        s.to_string()
    } else {
        quote(s)
    }
}

fn quote(s: &str) -> String {
    let mut q = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            '\n' => q.push_str("\\n"),
            '\t' => q.push_str("\\t"),
            '\r' => q.push_str("\\r"),
            c if c.is_control() => q.push_str(&format!("\\u{:04x}", c as u32)),
            c => q.push(c),
        }
    }
    q.push('"');
    q
}

#[cfg(test)]
#[allow(clippy::excessive_precision)] // values copied from real files
mod tests {
    use super::*;

    #[test]
    fn reads_opencv_shapes() {
        let t = "%YAML 1.0\n---\n# comment\nM: !!opencv-matrix\n   rows: 2\n   cols: 2\n   dt: d\n   data: [ 1., 2.,\n       3.,\n  4.5e-01 ] # tail\n\
                 name: \"a b\"\nplain: hello world\nn: -7\nx: .5\nup: .Inf\nnested:\n   a: 1\n   b: [ 1, 2 ]\nlist:\n   - 1\n   - { k: v, m: 2 }\n   - c: 3\n     d: 4\n";
        let r = parse_yaml(t).unwrap();
        assert_eq!(r.mat("M").unwrap().data, vec![1.0, 2.0, 3.0, 0.45]);
        assert_eq!(r.str("name").unwrap(), "a b");
        assert_eq!(r.str("plain").unwrap(), "hello world");
        assert_eq!(r.i64("n").unwrap(), -7);
        assert_eq!(r.f64("x").unwrap(), 0.5);
        assert_eq!(r.f64("up").unwrap(), f64::INFINITY);
        assert_eq!(
            r.map("nested").unwrap().f64_vec("b").unwrap(),
            vec![1.0, 2.0]
        );
        let list = r.seq("list").unwrap();
        assert_eq!(list.len(), 3);
        assert_eq!(list[1].str("k").unwrap(), "v");
        assert_eq!(list[2].i64("d").unwrap(), 4);
        assert_eq!(parse_yaml(&write_yaml(&r)).unwrap(), r);
    }

    #[test]
    fn errors_name_line_and_key() {
        let e = parse_yaml(
            "a: 1\nM: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 2. ]\n",
        )
        .unwrap_err();
        assert!(matches!(e, CameraError::Parse { line: 2, .. }), "{e}");
        assert!(e.to_string().contains("2 values"), "{e}");
        let e = parse_yaml("a: [ 1, 2,\n   3\n").unwrap_err();
        assert!(e.to_string().contains("unclosed"), "{e}");
        let e = parse_yaml("a: 1\n    b: 2\n").unwrap_err();
        assert!(matches!(e, CameraError::Parse { line: 2, .. }), "{e}");
        let r = parse_yaml("a: 1\n").unwrap();
        assert_eq!(
            r.mat("K").unwrap_err(),
            CameraError::MissingField { field: "K".into() }
        );
        assert!(r
            .mat("a")
            .unwrap_err()
            .to_string()
            .contains("expected an opencv-matrix"));
        let deep = "[".repeat(10_000) + &"]".repeat(10_000);
        assert!(parse_yaml(&format!("a: {deep}\n")).is_err());
        let deep_block: String = (0..500)
            .map(|i| format!("{}- \n", " ".repeat(i * 2)))
            .collect();
        let e = parse_yaml(&deep_block).unwrap_err().to_string();
        assert!(e.contains("nesting too deep"), "{e}");
        // just under the guard, the same shape parses: 30 nested sequences around one empty item
        let shallow: String = (0..30)
            .map(|i| format!("{}- \n", " ".repeat(i * 2)))
            .collect();
        let mut n = parse_yaml(&shallow).unwrap();
        let mut levels = 0;
        while let FsNode::Seq(mut v) = n {
            levels += 1;
            n = v.pop().unwrap_or(FsNode::None);
        }
        assert_eq!(levels, 30);
    }

    #[test]
    fn duplicate_keys_and_mistyped_matrices_are_errors() {
        let t = "%YAML:1.0\nK: !!opencv-matrix\n   rows: 1\n   cols: 1\n   dt: d\n   data: [ 1. ]\nn: 3\nK: 4\n";
        let e = parse_yaml(t).unwrap_err().to_string();
        assert!(
            e.contains("line 8") && e.contains("`K` appears twice (first at line 2)"),
            "{e}"
        );
        let x = "<opencv_storage><K>1</K><K>2</K></opencv_storage>";
        assert!(parse_xml(x)
            .unwrap_err()
            .to_string()
            .contains("`<K>` twice"));
        // sequences of `_` items repeat by design
        assert!(parse_xml("<opencv_storage><s><_>1</_><_>2</_></s></opencv_storage>").is_ok());
        let mat = |dt: &str, data: &str| {
            parse_yaml(&format!(
                "M: !!opencv-matrix\n   rows: 1\n   cols: 2\n   dt: {dt}\n   data: [ {data} ]\n"
            ))
        };
        assert!(mat("u", "0, 255").is_ok());
        assert!(mat("d", "0.5, 1e300").is_ok());
        for (dt, data, what) in [
            ("u", "0.5, 1", "element type `u`"),
            ("u", "256, 1", "element type `u`"),
            ("c", "-129, 1", "element type `c`"),
            ("i", "1, 3e9", "element type `i`"),
            ("f", "1, 1e300", "element type `f`"),
            ("q", "1, 2", "unknown element type"),
            ("0d", "1, 2", "bad type code"),
        ] {
            let e = mat(dt, data).unwrap_err().to_string();
            assert!(e.contains(what) && e.contains("line 1"), "{dt} {data}: {e}");
        }
    }

    #[test]
    fn reads_xml() {
        let t = "<?xml version=\"1.0\"?>\n<opencv_storage>\n<!-- c -->\n<imagelist>\n\"left01.jpg\"\n\"right 01.jpg\"</imagelist>\n\
                 <K type_id=\"opencv-matrix\"><rows>1</rows><cols>3</cols><dt>d</dt><data>\n 1. 2.5 -3e-1</data></K>\n\
                 <win>64 128</win><n>5</n><s>word</s><items><_>1</_><_><a>2</a></_></items><e/></opencv_storage>\n";
        let r = parse_xml(t).unwrap();
        let list = r.seq("imagelist").unwrap();
        assert_eq!(
            list,
            &[
                FsNode::Str("left01.jpg".into()),
                FsNode::Str("right 01.jpg".into())
            ]
        );
        assert_eq!(r.mat("K").unwrap().data, vec![1.0, 2.5, -0.3]);
        assert_eq!(r.f64_vec("win").unwrap(), vec![64.0, 128.0]);
        assert_eq!(r.i64("n").unwrap(), 5);
        assert_eq!(r.str("s").unwrap(), "word");
        assert_eq!(r.seq("items").unwrap()[1].i64("a").unwrap(), 2);
        assert_eq!(r.get("e"), Some(&FsNode::None));
        assert!(parse_xml("<opencv_storage><a>1</a>").is_err());
        assert!(parse_xml("<other></other>").is_err());
        assert!(parse_xml("<opencv_storage><a>1</b></opencv_storage>").is_err());
    }

    #[test]
    fn writer_round_trips_awkward_values() {
        let root = FsNode::Map(vec![
            ("s".into(), FsNode::Str("12".into())),
            ("t".into(), FsNode::Str("a: b # c".into())),
            ("e".into(), FsNode::Str(String::new())),
            ("r".into(), FsNode::Real(1.0)),
            ("tiny".into(), FsNode::Real(-7.2104157879948616e-5)),
            (
                "seq".into(),
                FsNode::Seq(vec![FsNode::Int(1), FsNode::Str("x y".into())]),
            ),
            (
                "maps".into(),
                FsNode::Seq(vec![FsNode::Map(vec![
                    ("a".into(), FsNode::Int(1)),
                    ("b".into(), FsNode::Int(2)),
                ])]),
            ),
        ]);
        let text = write_yaml(&root);
        let back = parse_yaml(&text).unwrap();
        assert_eq!(back.get("e"), Some(&FsNode::Str(String::new())), "{text}");
        assert_eq!(back, root, "{text}");
        let m = FsNode::Mat(FsMat {
            rows: 1,
            cols: 2,
            dt: "3u".into(),
            data: vec![1.0; 6],
        });
        for root in [
            m.clone(),
            FsNode::Seq(vec![m.clone(), FsNode::Map(vec![("k".into(), m.clone())])]),
            FsNode::Int(5),
        ] {
            let text = write_yaml(&root);
            assert_eq!(parse_yaml(&text).unwrap(), root, "{text}");
        }
        let map = FsNode::Map(vec![("m".into(), m)]);
        assert_eq!(parse_yaml(&write_yaml(&map)).unwrap(), map);
    }
}
