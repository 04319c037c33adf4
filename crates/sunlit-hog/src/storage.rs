//! A small, tolerant reader for the subset of OpenCV FileStorage (YAML and XML) that HOGDescriptor writes:
//! scalar and sequence leaves inside one map. Returns `(key, line, raw text)` triples; the model module
//! interprets them. OpenCV's YAML (`%YAML:1.0`, `!!opencv-...` tags) is not YAML 1.2, hence no YAML crate.
use crate::error::{HogError, Result};
use sunlit_core::{Limit, Limits};

/// One leaf: key, 1-based line of the key, raw value text (sequence brackets and commas kept for YAML).
pub(crate) type Leaf = (String, usize, String);

fn parse_err(line: usize, field: &str, reason: impl Into<String>) -> HogError {
    HogError::Parse {
        line,
        field: field.to_string(),
        reason: reason.into(),
    }
}

fn too_many(line: usize, e: sunlit_core::LimitExceeded) -> HogError {
    parse_err(line, "file", e.to_string())
}

/// Leaves of an OpenCV FileStorage YAML document; at most `limits.max_elements` entries (lines).
pub(crate) fn yaml_leaves(text: &str, limits: &Limits) -> Result<Vec<Leaf>> {
    let mut out: Vec<Leaf> = Vec::new();
    let mut open: Option<(String, usize, String, i32)> = None; // a sequence spanning lines
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        limits
            .check(Limit::Elements, line_no as u64)
            .map_err(|e| too_many(line_no, e))?;
        let line = strip_comment(raw);
        if let Some((key, l0, mut val, mut depth)) = open.take() {
            depth += bracket_delta(line);
            val.push(' ');
            val.push_str(line.trim());
            if depth <= 0 {
                out.push((key, l0, val));
            } else {
                open = Some((key, l0, val, depth));
            }
            continue;
        }
        let t = line.trim();
        if t.is_empty() || t.starts_with('%') || t == "---" || t == "..." {
            continue;
        }
        let Some(colon) = t.find(':') else {
            return Err(parse_err(line_no, t, "expected `key: value`"));
        };
        let key = t[..colon].trim().trim_matches('"').to_string();
        let val = t[colon + 1..].trim();
        if key.is_empty() {
            return Err(parse_err(line_no, t, "empty key"));
        }
        if val.is_empty() || val.starts_with("!!") || val == "{" {
            continue; // a map opening (the HOG node itself)
        }
        let depth = bracket_delta(val);
        if depth > 0 {
            open = Some((key, line_no, val.to_string(), depth));
        } else {
            out.push((key, line_no, val.to_string()));
        }
    }
    if let Some((key, l0, _, _)) = open {
        return Err(parse_err(l0, &key, "sequence is not closed with `]`"));
    }
    Ok(out)
}

fn strip_comment(line: &str) -> &str {
    match line.find('#') {
        Some(p) => &line[..p],
        None => line,
    }
}

fn bracket_delta(s: &str) -> i32 {
    s.chars()
        .map(|c| match c {
            '[' => 1,
            ']' => -1,
            _ => 0,
        })
        .sum()
}

/// Leaves (elements without child elements) of an OpenCV FileStorage XML document; at most
/// `limits.max_elements` elements. Linear in the text: line numbers are counted incrementally.
pub(crate) fn xml_leaves(text: &str, limits: &Limits) -> Result<Vec<Leaf>> {
    // (byte position counted up to, line there): positions asked for only grow
    let mut counted = (0usize, 1usize);
    let mut line_of = |pos: usize| {
        let (from, line) = counted;
        let line = line
            + text.as_bytes()[from..pos]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
        counted = (pos, line);
        line
    };
    let mut out = Vec::new();
    let mut stack: Vec<(String, usize, usize, bool)> = Vec::new(); // name, start of content, line, has children
    let mut pos = 0;
    let mut elements = 0u64;
    while let Some(off) = text[pos..].find('<') {
        let lt = pos + off;
        let line = line_of(lt);
        let Some(gt_off) = text[lt..].find('>') else {
            return Err(parse_err(line, "xml", "tag is not closed with `>`"));
        };
        let gt = lt + gt_off;
        let inner = &text[lt + 1..gt];
        pos = gt + 1;
        if inner.starts_with('?') || inner.starts_with('!') {
            continue;
        }
        if let Some(name) = inner.strip_prefix('/') {
            let name = name.trim();
            let Some((open, start, open_line, children)) = stack.pop() else {
                return Err(parse_err(line, name, "closing tag without an opening tag"));
            };
            if open != name {
                return Err(parse_err(
                    line,
                    name,
                    format!("closes `<{open}>` opened at line {open_line}"),
                ));
            }
            if !children {
                out.push((open, open_line, text[start..lt].trim().to_string()));
            }
            continue;
        }
        elements += 1;
        limits
            .check(Limit::Elements, elements)
            .map_err(|e| too_many(line, e))?;
        if let Some(top) = stack.last_mut() {
            top.3 = true;
        }
        let self_closing = inner.ends_with('/');
        let name = inner
            .trim_end_matches('/')
            .split_whitespace()
            .next()
            .unwrap_or("")
            .to_string();
        if name.is_empty()
            || !name
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-' || b == b'.')
        {
            return Err(parse_err(line, &name, "bad tag name"));
        }
        if !self_closing {
            stack.push((name, pos, line, false));
        }
    }
    if let Some((name, _, line, _)) = stack.pop() {
        return Err(parse_err(line, &name, "element is never closed"));
    }
    Ok(out)
}

/// Numbers of a leaf value: YAML `[ a, b ]` or XML `a b`; at most `limits.max_elements` of them.
pub(crate) fn numbers(field: &str, line: usize, raw: &str, limits: &Limits) -> Result<Vec<f64>> {
    let body = raw.trim().trim_start_matches('[').trim_end_matches(']');
    let mut out = Vec::new();
    for s in body
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
    {
        limits
            .check(Limit::Elements, out.len() as u64 + 1)
            .map_err(|e| parse_err(line, field, e.to_string()))?;
        out.push(
            s.parse::<f64>()
                .map_err(|_| parse_err(line, field, format!("`{s}` is not a number")))?,
        );
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_sequence_across_lines() {
        let t = "%YAML:1.0\n---\nh: !!opencv-object-detector-hog\n   winSize: [ 64, 128 ]\n   SVMDetector: [ 1., 2.,\n      3. ]\n   nbins: 9\n";
        let l = yaml_leaves(t, &Limits::DEFAULT).unwrap();
        assert_eq!(l.len(), 3);
        assert_eq!(l[1].0, "SVMDetector");
        assert_eq!(
            numbers("x", 5, &l[1].2, &Limits::DEFAULT).unwrap(),
            vec![1.0, 2.0, 3.0]
        );
        assert_eq!(l[2], ("nbins".to_string(), 7, "9".to_string()));
        assert!(matches!(
            yaml_leaves("a: [ 1, 2\n", &Limits::DEFAULT),
            Err(HogError::Parse { line: 1, .. })
        ));
    }

    #[test]
    fn xml_leaves_and_errors() {
        let t = "<?xml version=\"1.0\"?>\n<opencv_storage>\n<h type_id=\"x\">\n<winSize>\n 64 128</winSize>\n<nbins>9</nbins></h>\n</opencv_storage>\n";
        let l = xml_leaves(t, &Limits::DEFAULT).unwrap();
        assert_eq!(
            l,
            vec![
                ("winSize".into(), 4, "64 128".into()),
                ("nbins".into(), 6, "9".into())
            ]
        );
        assert!(matches!(
            xml_leaves("<a><b>1</a>", &Limits::DEFAULT),
            Err(HogError::Parse { .. })
        ));
        assert!(matches!(
            xml_leaves("<a><b>1</b>", &Limits::DEFAULT),
            Err(HogError::Parse { .. })
        ));
        assert!(numbers("n", 1, "1 x", &Limits::DEFAULT).is_err());
    }

    /// 200,000 sibling elements (1.6 MB) once took minutes (every tag counted lines from the start); the count
    /// of line scans is what makes it quadratic, so the test counts work, not time: the parse must give every
    /// element its right line, and the element cap must stop a file at the cap.
    #[test]
    fn many_siblings_parse_with_their_lines_and_the_cap_stops_them() {
        let n = 200_000;
        let mut t = String::from("<opencv_storage>\n<h>\n");
        for k in 0..n {
            t.push_str(&format!("<e{}>1</e{}>\n", k % 10, k % 10));
        }
        t.push_str("</h>\n</opencv_storage>\n");
        let l = xml_leaves(&t, &Limits::DEFAULT).unwrap();
        assert_eq!(l.len(), n);
        assert_eq!(l[0].1, 3);
        assert_eq!(l[n - 1].1, n + 2);
        let small = Limits {
            max_elements: 1000,
            ..Limits::DEFAULT
        };
        let e = xml_leaves(&t, &small).unwrap_err().to_string();
        assert!(
            e.contains("1001 elements") && e.contains("--max-elements"),
            "{e}"
        );
        let e = yaml_leaves(&"a: 1\n".repeat(1001), &small)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1001") && e.contains("elements"), "{e}");
        let e = numbers("SVMDetector", 4, &"1 ".repeat(1001), &small)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("SVMDetector") && e.contains("1001 elements"),
            "{e}"
        );
    }
}
