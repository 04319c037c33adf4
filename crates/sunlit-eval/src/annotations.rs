//! Ground-truth and prediction formats, parsed from strings (see `FORMATS.md` beside this crate).
//!
//! Ground truth: MOTChallenge `gt.txt`, CVML XML (PETS), Sunlit GT JSON lines. Predictions: `sunlit detect` JSON
//! lines, `sunlit run` `detections.jsonl`, MOTChallenge results / `sunlit run` `tracks.txt`. Every error names
//! the 1-based line; lines that are right to skip (e.g. MOT classes that are not people) are skipped silently
//! when the format says so, and counted as [`Warning`]s when they are doubtful.
//!
//! ```
//! use sunlit_eval::annotations::parse_ground_truth;
//! let gt = parse_ground_truth("1,1,10,20,30,60,1,1,1.0\n3,1,12,20,30,60,1,1,1.0\n").unwrap();
//! assert_eq!(gt.frames.len(), 3); // frame 2 has nobody in it but is still a frame
//! assert_eq!(gt.frames[0].boxes[0].bbox.w, 30.0);
//! let bad = parse_ground_truth("1,1,10,20,-30,60\n").unwrap_err();
//! assert_eq!(bad.line(), Some(1));
//! ```

use crate::EvalError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use sunlit_core::{BBox, Limit, Limits};

/// A doubtful line that was skipped (reported with its line so users can fix their files).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Warning {
    /// 1-based line of the skipped input.
    pub line: usize,
    /// Why it was skipped.
    pub message: String,
}

/// One labelled box. `ignore` boxes (not visible, crowds, distractors) need not be found, and detections on them
/// are neither true nor false positives.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GtBox {
    /// The person's box, image pixels.
    pub bbox: BBox,
    /// Identity across frames (MOT / CVML object id), when the format gives one.
    pub id: Option<u64>,
    /// True when the box need not be found.
    pub ignore: bool,
}

/// One labelled frame. It is identified by `frame` (number) and/or `image` (file name, matched by file stem).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GtFrame {
    /// Frame number, as the file gives it.
    pub frame: Option<u64>,
    /// Image file name.
    pub image: Option<String>,
    /// The labelled people.
    pub boxes: Vec<GtBox>,
    /// Areas where detections count neither way (those whose area lies inside by at least the IoU threshold).
    pub ignore_regions: Vec<BBox>,
    /// Lighting (or other) condition label, e.g. `dark`, `diffuse`, `direct`.
    pub condition: Option<String>,
    /// Measured illuminance, lux.
    pub illuminance_lux: Option<f64>,
    /// Which camera the frame is from (`color`, `ir`), when the file says.
    pub modality: Option<String>,
    /// First line of the frame in its file (0 for frames implied by a gap in frame numbers).
    pub line: usize,
}

impl GtFrame {
    fn numbered(frame: u64, line: usize) -> Self {
        GtFrame {
            frame: Some(frame),
            image: None,
            boxes: Vec::new(),
            ignore_regions: Vec::new(),
            condition: None,
            illuminance_lux: None,
            modality: None,
            line,
        }
    }
}

/// Which ground-truth format a file was read as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GtFormat {
    /// MOTChallenge `gt.txt`.
    Mot,
    /// CVML XML (PETS).
    Cvml,
    /// Sunlit GT JSON lines.
    Sunlit,
}

/// Parsed ground truth: frames in file order (numbered formats: sorted by frame, gaps filled with empty frames).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroundTruth {
    /// The format the text was read as.
    pub format: GtFormat,
    /// The frames.
    pub frames: Vec<GtFrame>,
    /// Doubtful lines that were skipped.
    pub warnings: Vec<Warning>,
}

/// One predicted box: the detector `window`, the person `bbox` inside it, a score, and a track id for trackers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PredBox {
    /// The detector window, image pixels (equal to `bbox` for formats that give one box).
    pub window: BBox,
    /// The person's box, image pixels.
    pub bbox: BBox,
    /// Detector score or track confidence; higher is surer.
    pub score: f64,
    /// Track id, for tracker output.
    pub track_id: Option<u64>,
}

/// Predictions of one frame, identified like [`GtFrame`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PredFrame {
    /// Frame number.
    pub frame: Option<u64>,
    /// Image file name.
    pub image: Option<String>,
    /// Which camera's detections (`color`, `ir`), when the file says.
    pub modality: Option<String>,
    /// The predicted people.
    pub boxes: Vec<PredBox>,
    /// First line of the frame in its file.
    pub line: usize,
}

/// Which prediction format a file was read as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PredFormat {
    /// `sunlit detect` JSON lines.
    Detect,
    /// `sunlit run` `detections.jsonl`.
    Run,
    /// MOTChallenge results or `sunlit run` `tracks.txt`.
    MotResults,
}

/// Parsed predictions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Predictions {
    /// The format the text was read as.
    pub format: PredFormat,
    /// The frames, in file order.
    pub frames: Vec<PredFrame>,
    /// Doubtful lines that were skipped.
    pub warnings: Vec<Warning>,
}

impl Predictions {
    /// The modality named by every frame, if they agree (used to label a prediction file).
    pub fn modality(&self) -> Option<&str> {
        let mut it = self.frames.iter().map(|f| f.modality.as_deref());
        let first = it.next()??;
        it.all(|m| m == Some(first)).then_some(first)
    }
}

/// The file stem of an image path (`a/b/img_001.png` → `img_001`), the key frames are matched by.
pub fn image_key(path: &str) -> &str {
    let name = path.rsplit(['/', '\\']).next().unwrap_or(path);
    match name.rfind('.') {
        Some(i) if i > 0 => &name[..i],
        _ => name,
    }
}

fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
}

fn number(line: usize, field: &'static str, s: &str) -> Result<f64, EvalError> {
    let v: f64 = s.trim().parse().map_err(|_| EvalError::Field {
        line,
        field,
        reason: format!("`{s}` is not a number"),
    })?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(EvalError::Field {
            line,
            field,
            reason: format!("`{s}` is not finite"),
        })
    }
}

fn index(line: usize, field: &'static str, s: &str) -> Result<u64, EvalError> {
    let v = number(line, field, s)?;
    // MOT files written by some tools carry ids as `3.000000`
    if v < 0.0 || v.fract() != 0.0 || v > 9.0e15 {
        return Err(EvalError::Field {
            line,
            field,
            reason: format!("`{s}` is not a non-negative integer"),
        });
    }
    Ok(v as u64)
}

/// The largest coordinate or size a box may have, in pixels: a frame of a million pixels on a side is beyond any
/// camera; past it a box is a unit mix-up or garbage (1e308 would also overflow the areas the matching computes).
pub const MAX_BOX_COORD: f64 = 1.0e6;

fn checked_box(line: usize, b: [f64; 4]) -> Result<BBox, EvalError> {
    if b.iter().any(|v| !v.is_finite()) {
        return Err(EvalError::Field {
            line,
            field: "box",
            reason: format!("{b:?} is not finite"),
        });
    }
    if b.iter().any(|v| v.abs() > MAX_BOX_COORD) {
        return Err(EvalError::Field {
            line,
            field: "box",
            reason: format!("{b:?} lies beyond ±{MAX_BOX_COORD} pixels"),
        });
    }
    if b[2] <= 0.0 || b[3] <= 0.0 {
        return Err(EvalError::NegativeSize {
            line,
            w: b[2],
            h: b[3],
        });
    }
    Ok(BBox::new(b[0], b[1], b[2], b[3]))
}

fn split_fields(l: &str) -> Vec<&str> {
    if l.contains(',') {
        l.split(',').map(str::trim).collect()
    } else {
        l.split_whitespace().collect()
    }
}

/// Longest run of frame numbers a numbered file may span (gaps are filled with empty frames): 9 hours at
/// 30 fps; a typo in a frame number must not allocate gigabytes.
pub const MAX_FRAME_SPAN: u64 = 1_000_000;

/// Frames numbered in a file, sorted, with missing numbers between the first and the last filled in as empty
/// frames (MOT files list only frames with somebody in them). `last_line` is the line of the highest frame.
fn fill_numbered(map: BTreeMap<u64, GtFrame>) -> Result<Vec<GtFrame>, EvalError> {
    let (Some(&first), Some((&last, last_frame))) = (map.keys().next(), map.iter().next_back())
    else {
        return Ok(Vec::new());
    };
    let first = first.min(1);
    if last - first > MAX_FRAME_SPAN {
        return Err(EvalError::Field {
            line: last_frame.line,
            field: "frame",
            reason: format!(
                "frame {last} is more than {MAX_FRAME_SPAN} frames after frame {first}"
            ),
        });
    }
    let mut map = map;
    Ok((first..=last)
        .map(|f| map.remove(&f).unwrap_or_else(|| GtFrame::numbered(f, 0)))
        .collect())
}

fn duplicate_id(line: usize, frame: u64, id: u64) -> Warning {
    // both boxes still count for detection metrics; identities will be ambiguous for tracking metrics
    Warning {
        line,
        message: format!("id {id} appears twice in frame {frame} (both boxes kept)"),
    }
}

/// The `frame,id,left,top,width,height` prefix that MOT ground truth and results share, checked; returns all
/// fields for the format-specific rest.
fn mot_prefix(line: usize, l: &str) -> Result<(Vec<&str>, u64, u64, BBox), EvalError> {
    let f = split_fields(l);
    if f.len() < 6 {
        return Err(EvalError::FieldCount {
            line,
            expected: 6,
            found: f.len(),
        });
    }
    let frame = index(line, "frame", f[0])?;
    let id = index(line, "id", f[1])?;
    let bbox = checked_box(
        line,
        [
            number(line, "left", f[2])?,
            number(line, "top", f[3])?,
            number(line, "width", f[4])?,
            number(line, "height", f[5])?,
        ],
    )?;
    Ok((f, frame, id, bbox))
}

/// MOTChallenge `gt.txt`: `frame,id,left,top,w,h[,conf,class,visibility,...]` (commas or whitespace).
///
/// `conf = 0` marks a box to ignore; class 1 (pedestrian) or -1 are people, classes 2, 7, 8, 12 (person on
/// vehicle, static person, distractor, reflection) are ignore boxes, other classes (vehicles, objects) are skipped.
pub fn parse_mot_gt(text: &str) -> Result<GroundTruth, EvalError> {
    let mut seen = std::collections::HashSet::new();
    let mut warnings = Vec::new();
    let mut frames: BTreeMap<u64, GtFrame> = BTreeMap::new();
    for (line, l) in lines(text) {
        let (f, frame, id, bbox) = mot_prefix(line, l)?;
        let conf = f.get(6).map(|s| number(line, "conf", s)).transpose()?;
        let class = f.get(7).map(|s| number(line, "class", s)).transpose()?;
        if let Some(v) = f.get(8) {
            number(line, "visibility", v)?;
        }
        let ignore = match class.map(|c| c as i64) {
            None | Some(-1) | Some(1) => conf == Some(0.0),
            Some(2 | 7 | 8 | 12) => true,
            Some(_) => continue,
        };
        if !seen.insert((frame, id)) {
            warnings.push(duplicate_id(line, frame, id));
        }
        frames
            .entry(frame)
            .or_insert_with(|| GtFrame::numbered(frame, line))
            .boxes
            .push(GtBox {
                bbox,
                id: Some(id),
                ignore,
            });
    }
    Ok(GroundTruth {
        format: GtFormat::Mot,
        frames: fill_numbered(frames)?,
        warnings,
    })
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGtBox {
    #[serde(rename = "box")]
    bbox: [f64; 4],
    #[serde(default)]
    id: Option<u64>,
    #[serde(default)]
    visible: Option<bool>,
    #[serde(default)]
    ignore: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGtFrame {
    #[serde(default)]
    frame: Option<u64>,
    #[serde(default)]
    image: Option<String>,
    #[serde(default)]
    boxes: Vec<RawGtBox>,
    #[serde(default)]
    ignore_regions: Vec<[f64; 4]>,
    #[serde(default)]
    condition: Option<String>,
    #[serde(default)]
    illuminance_lux: Option<f64>,
    #[serde(default)]
    modality: Option<String>,
}

fn json_line<'a, T: Deserialize<'a>>(line: usize, l: &'a str) -> Result<T, EvalError> {
    serde_json::from_str(l).map_err(|e| EvalError::Json {
        line,
        reason: e.to_string(),
    })
}

/// Sunlit GT JSON lines: one frame per line,
/// `{"frame":1,"image":"f1.png","condition":"dark","illuminance_lux":2.5,"modality":"ir",
///   "boxes":[{"box":[x,y,w,h],"id":3,"visible":true,"ignore":false}],"ignore_regions":[[x,y,w,h]]}`.
/// `frame` or `image` is required; `visible: false` or `ignore: true` make an ignore box.
pub fn parse_sunlit_gt(text: &str) -> Result<GroundTruth, EvalError> {
    let mut frames = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for (line, l) in lines(text) {
        let raw: RawGtFrame = json_line(line, l)?;
        if raw.frame.is_none() && raw.image.is_none() {
            return Err(EvalError::Field {
                line,
                field: "frame",
                reason: "a frame needs `frame` or `image`".into(),
            });
        }
        let key = (
            raw.frame,
            raw.image.as_deref().map(image_key).map(str::to_owned),
            raw.modality.clone(),
        );
        if !seen.insert(key.clone()) {
            return Err(EvalError::DuplicateFrame {
                line,
                frame: frame_label(key.0, key.1.as_deref()),
            });
        }
        if let Some(lux) = raw.illuminance_lux {
            if !(lux.is_finite() && lux >= 0.0) {
                return Err(EvalError::Field {
                    line,
                    field: "illuminance_lux",
                    reason: format!("{lux} is not a non-negative number"),
                });
            }
        }
        let boxes = raw
            .boxes
            .iter()
            .map(|b| {
                let bbox = checked_box(line, b.bbox)?;
                Ok(GtBox {
                    bbox,
                    id: b.id,
                    ignore: b.ignore == Some(true) || b.visible == Some(false),
                })
            })
            .collect::<Result<Vec<_>, EvalError>>()?;
        let ignore_regions = raw
            .ignore_regions
            .iter()
            .map(|&r| checked_box(line, r))
            .collect::<Result<Vec<_>, _>>()?;
        frames.push(GtFrame {
            frame: raw.frame,
            image: raw.image,
            boxes,
            ignore_regions,
            condition: raw.condition,
            illuminance_lux: raw.illuminance_lux,
            modality: raw.modality,
            line,
        });
    }
    Ok(GroundTruth {
        format: GtFormat::Sunlit,
        frames,
        warnings: Vec::new(),
    })
}

pub(crate) fn frame_label(frame: Option<u64>, image: Option<&str>) -> String {
    match (frame, image) {
        (Some(f), Some(i)) => format!("{f} ({i})"),
        (Some(f), None) => f.to_string(),
        (None, Some(i)) => format!("`{i}`"),
        (None, None) => "?".into(),
    }
}

/// A tag of the small XML subset CVML needs: name, attributes, and whether it opens, closes or is empty.
struct Tag<'a> {
    name: &'a str,
    attrs: Vec<(&'a str, &'a str)>,
    closing: bool,
    empty: bool,
    line: usize,
}

fn xml_tags(text: &str) -> impl Iterator<Item = Result<Tag<'_>, EvalError>> {
    let mut pos = 0usize;
    let mut line = 1usize;
    std::iter::from_fn(move || {
        let rest = &text[pos..];
        let start = rest.find('<')?;
        line += rest[..start].matches('\n').count();
        let body_start = pos + start;
        let tail = &text[body_start..];
        // comments, declarations, processing instructions and CDATA carry no boxes
        let end_marker = if tail.starts_with("<!--") {
            "-->"
        } else if tail.starts_with("<![CDATA[") {
            "]]>"
        } else {
            ">"
        };
        let Some(end) = tail.find(end_marker) else {
            pos = text.len();
            return Some(Err(EvalError::Xml {
                line,
                reason: "unterminated tag".into(),
            }));
        };
        let inner = &tail[1..end];
        let tag_line = line;
        line += inner.matches('\n').count();
        pos = body_start + end + end_marker.len();
        if end_marker != ">" || inner.starts_with('?') || inner.starts_with('!') {
            return Some(Ok(Tag {
                name: "",
                attrs: Vec::new(),
                closing: false,
                empty: true,
                line: tag_line,
            }));
        }
        Some(parse_tag(inner, tag_line))
    })
}

fn parse_tag(inner: &str, line: usize) -> Result<Tag<'_>, EvalError> {
    let (closing, inner) = match inner.strip_prefix('/') {
        Some(s) => (true, s),
        None => (false, inner),
    };
    let (empty, inner) = match inner.strip_suffix('/') {
        Some(s) => (true, s),
        None => (false, inner),
    };
    let inner = inner.trim();
    let name_end = inner.find(char::is_whitespace).unwrap_or(inner.len());
    let name = &inner[..name_end];
    if name.is_empty() {
        return Err(EvalError::Xml {
            line,
            reason: "tag without a name".into(),
        });
    }
    let mut attrs = Vec::new();
    let mut rest = inner[name_end..].trim_start();
    while !rest.is_empty() {
        let eq = rest.find('=').ok_or_else(|| EvalError::Xml {
            line,
            reason: format!("attribute without value in <{name}>"),
        })?;
        let key = rest[..eq].trim();
        let after = rest[eq + 1..].trim_start();
        let quote = after
            .chars()
            .next()
            .filter(|c| *c == '"' || *c == '\'')
            .ok_or_else(|| EvalError::Xml {
                line,
                reason: format!("attribute `{key}` of <{name}> is not quoted"),
            })?;
        let close = after[1..].find(quote).ok_or_else(|| EvalError::Xml {
            line,
            reason: format!("attribute `{key}` of <{name}> is not closed"),
        })?;
        attrs.push((key, &after[1..1 + close]));
        rest = after[close + 2..].trim_start();
    }
    Ok(Tag {
        name,
        attrs,
        closing,
        empty,
        line,
    })
}

fn attr<'a>(tag: &Tag<'a>, key: &str) -> Option<&'a str> {
    tag.attrs.iter().find(|(k, _)| *k == key).map(|(_, v)| *v)
}

/// CVML XML (PETS 2009, CAVIAR): `<frame number="N"><objectlist><object id="K"><box xc yc w h/>`.
/// Boxes are given by their centre. Frame numbers are kept as written (PETS counts from 0).
pub fn parse_cvml(text: &str) -> Result<GroundTruth, EvalError> {
    let mut warnings = Vec::new();
    let mut object_boxed = false;
    let mut frames: BTreeMap<u64, GtFrame> = BTreeMap::new();
    let mut frame: Option<u64> = None;
    let mut object: Option<Option<u64>> = None;
    let mut any_dataset = false;
    for tag in xml_tags(text) {
        let tag = tag?;
        let line = tag.line;
        match (tag.name, tag.closing) {
            ("dataset", false) => any_dataset = true,
            ("frame", false) => {
                let n = attr(&tag, "number").ok_or(EvalError::Field {
                    line,
                    field: "number",
                    reason: "<frame> without `number`".into(),
                })?;
                let n = index(line, "number", n)?;
                if frames.contains_key(&n) {
                    return Err(EvalError::DuplicateFrame {
                        line,
                        frame: n.to_string(),
                    });
                }
                frames.insert(n, GtFrame::numbered(n, line));
                frame = if tag.empty { None } else { Some(n) };
            }
            ("frame", true) => frame = None,
            ("object", false) => {
                if frame.is_none() {
                    return Err(EvalError::Xml {
                        line,
                        reason: "<object> outside a <frame>".into(),
                    });
                }
                let id = attr(&tag, "id").map(|s| index(line, "id", s)).transpose()?;
                object = if tag.empty { None } else { Some(id) };
                object_boxed = false;
            }
            ("object", true) => {
                if let Some(id) = object.take() {
                    if !object_boxed {
                        let id = id.map_or_else(|| "without id".to_string(), |i| i.to_string());
                        warnings.push(Warning {
                            line,
                            message: format!("object {id} has no <box>: skipped"),
                        });
                    }
                }
            }
            ("box", false) => {
                let (Some(f), Some(id)) = (frame, object) else {
                    return Err(EvalError::Xml {
                        line,
                        reason: "<box> outside an <object>".into(),
                    });
                };
                let get = |k: &'static str| {
                    attr(&tag, k)
                        .ok_or(EvalError::Field {
                            line,
                            field: k,
                            reason: "missing in <box>".into(),
                        })
                        .and_then(|v| number(line, k, v))
                };
                let (xc, yc, w, h) = (get("xc")?, get("yc")?, get("w")?, get("h")?);
                let b = checked_box(line, [xc - w / 2.0, yc - h / 2.0, w, h])?;
                if let Some(fr) = frames.get_mut(&f) {
                    fr.boxes.push(GtBox {
                        bbox: b,
                        id,
                        ignore: false,
                    });
                    object_boxed = true;
                }
            }
            _ => {}
        }
    }
    if !any_dataset && frames.is_empty() {
        return Err(EvalError::Xml {
            line: 1,
            reason: "no <dataset> or <frame> element: not CVML".into(),
        });
    }
    let mut frames: Vec<GtFrame> = frames.into_values().collect();
    frames.sort_by_key(|f| f.frame);
    Ok(GroundTruth {
        format: GtFormat::Cvml,
        frames,
        warnings,
    })
}

/// Ground truth in any supported format, told apart by the first character (`<` CVML, `{` Sunlit, else MOT).
/// Ground truth without a single frame (an empty file, only comments) is an error: nothing could be scored.
pub fn parse_ground_truth(text: &str) -> Result<GroundTruth, EvalError> {
    parse_ground_truth_with(text, &Limits::DEFAULT)
}

/// [`parse_ground_truth`] within `limits` (boxes per frame).
pub fn parse_ground_truth_with(text: &str, limits: &Limits) -> Result<GroundTruth, EvalError> {
    let gt = match text.trim_start().chars().next() {
        Some('<') => parse_cvml(text),
        Some('{') => parse_sunlit_gt(text),
        _ => parse_mot_gt(text),
    }?;
    if gt.frames.is_empty() {
        return Err(EvalError::Empty {
            what: "ground-truth frames",
        });
    }
    for f in &gt.frames {
        check_boxes(f.line, f.boxes.len() + f.ignore_regions.len(), limits)?;
    }
    Ok(gt)
}

fn check_boxes(line: usize, n: usize, limits: &Limits) -> Result<(), EvalError> {
    limits
        .check(Limit::BoxesPerFrame, n as u64)
        .map_err(|source| EvalError::LineLimit { line, source })
}

#[derive(Deserialize)]
struct RawDet {
    window: Option<[f64; 4]>,
    #[serde(rename = "box")]
    bbox: Option<[f64; 4]>,
    score: f64,
    #[serde(default)]
    modality: Option<String>,
    #[serde(default)]
    kept: Option<bool>,
    #[serde(default)]
    track_id: Option<u64>,
}

#[derive(Deserialize)]
struct RawPredFrame {
    #[serde(default)]
    image: Option<String>,
    #[serde(default)]
    frame: Option<u64>,
    #[serde(default)]
    modality: Option<String>,
    #[serde(default)]
    detections: Vec<RawDet>,
}

fn pred_box(line: usize, d: &RawDet) -> Result<PredBox, EvalError> {
    let (window, bbox) = match (d.window, d.bbox) {
        (Some(w), Some(b)) => (checked_box(line, w)?, checked_box(line, b)?),
        (Some(w), None) => {
            let w = checked_box(line, w)?;
            (w, w)
        }
        (None, Some(b)) => {
            let b = checked_box(line, b)?;
            (b, b)
        }
        (None, None) => {
            return Err(EvalError::Field {
                line,
                field: "box",
                reason: "a detection needs `box` or `window`".into(),
            })
        }
    };
    if !d.score.is_finite() {
        return Err(EvalError::Field {
            line,
            field: "score",
            reason: "not finite".into(),
        });
    }
    Ok(PredBox {
        window,
        bbox,
        score: d.score,
        track_id: d.track_id,
    })
}

/// `sunlit detect` / `sunlit run` JSON lines (one frame per line). Only `kept: true` (or unmarked) detections
/// count; `sunlit run` frames are numbered from 1.
pub fn parse_prediction_jsonl(text: &str) -> Result<Predictions, EvalError> {
    prediction_jsonl(text, None)
}

/// JSON lines, keeping only the detections of modality `only` (a detection's own `modality`, else its line's)
/// when given; the frames are then labelled with it.
fn prediction_jsonl(text: &str, only: Option<&str>) -> Result<Predictions, EvalError> {
    let mut frames = Vec::new();
    let mut format = None;
    for (line, l) in lines(text) {
        let raw: RawPredFrame = json_line(line, l)?;
        let this = match (&raw.frame, &raw.image) {
            (Some(_), _) => PredFormat::Run,
            (None, Some(_)) => PredFormat::Detect,
            (None, None) => {
                return Err(EvalError::Field {
                    line,
                    field: "frame",
                    reason: "a line needs `frame` or `image`".into(),
                })
            }
        };
        format.get_or_insert(this);
        let mut boxes = Vec::with_capacity(raw.detections.len());
        let mut modality = match only {
            Some(m) => Some(m.to_owned()),
            None => raw.modality.clone(),
        };
        for d in &raw.detections {
            if d.kept == Some(false) {
                continue;
            }
            if let Some(m) = only {
                if d.modality.as_deref().or(raw.modality.as_deref()) != Some(m) {
                    continue;
                }
            }
            if modality.is_none() {
                modality.clone_from(&d.modality);
            }
            boxes.push(pred_box(line, d)?);
        }
        frames.push(PredFrame {
            frame: raw.frame,
            image: raw.image,
            modality,
            boxes,
            line,
        });
    }
    Ok(Predictions {
        format: format.unwrap_or(PredFormat::Detect),
        frames,
        warnings: Vec::new(),
    })
}

/// MOTChallenge results `frame,id,x,y,w,h,conf,...` and `sunlit run` `tracks.txt` (`frame,id,x,y,w,h,conf,X,Y,Z`).
/// A missing `conf` counts as 1.
pub fn parse_mot_results(text: &str) -> Result<Predictions, EvalError> {
    let mut seen = std::collections::HashSet::new();
    let mut warnings = Vec::new();
    let mut frames: BTreeMap<u64, PredFrame> = BTreeMap::new();
    for (line, l) in lines(text) {
        let (f, frame, id, b) = mot_prefix(line, l)?;
        let score = f
            .get(6)
            .map(|s| number(line, "conf", s))
            .transpose()?
            .unwrap_or(1.0);
        if !seen.insert((frame, id)) {
            warnings.push(duplicate_id(line, frame, id));
        }
        frames
            .entry(frame)
            .or_insert_with(|| PredFrame {
                frame: Some(frame),
                image: None,
                modality: None,
                boxes: Vec::new(),
                line,
            })
            .boxes
            .push(PredBox {
                window: b,
                bbox: b,
                score,
                track_id: Some(id),
            });
    }
    Ok(Predictions {
        format: PredFormat::MotResults,
        frames: frames.into_values().collect(),
        warnings,
    })
}

/// Predictions in any supported format (`{` JSON lines, else MOT results). A file without a single prediction
/// line is read as "nothing detected" with a warning (it is more often the wrong file than an honest result).
pub fn parse_predictions(text: &str) -> Result<Predictions, EvalError> {
    parse_predictions_with(text, &Limits::DEFAULT)
}

/// [`parse_predictions`] within `limits` (boxes per frame).
pub fn parse_predictions_with(text: &str, limits: &Limits) -> Result<Predictions, EvalError> {
    parse_predictions_of(text, limits, None)
}

/// [`parse_predictions_with`], keeping only the detections of `modality` when given: a `sunlit run`
/// `detections.jsonl` holds every detector's (`ir`, `color`, `depth`), each on its own grid, and a `sunlit detect`
/// line names its image's. MOT results name no modality: asking for one is an error.
///
/// ```
/// use sunlit_core::Limits;
/// use sunlit_eval::annotations::parse_predictions_of;
/// let line = r#"{"frame":1,"modality":"both","detections":[
///   {"modality":"ir","window":[0,0,10,20],"box":[1,2,8,16],"score":1.0,"kept":true},
///   {"modality":"depth","window":[5,0,10,20],"box":[5,0,10,20],"score":0.7,"kept":true}]}"#.replace('\n', "");
/// let depth = parse_predictions_of(&line, &Limits::DEFAULT, Some("depth")).unwrap();
/// assert_eq!((depth.frames[0].boxes.len(), depth.modality()), (1, Some("depth")));
/// assert_eq!(depth.frames[0].boxes[0].score, 0.7);
/// assert!(parse_predictions_of("1,1,0,0,10,20,1", &Limits::DEFAULT, Some("ir")).is_err());
/// ```
pub fn parse_predictions_of(
    text: &str,
    limits: &Limits,
    modality: Option<&str>,
) -> Result<Predictions, EvalError> {
    let mut p = match text.trim_start().chars().next() {
        Some('{') => prediction_jsonl(text, modality),
        _ => match modality {
            Some(m) => {
                return Err(EvalError::Spec {
                    field: "modality",
                    reason: format!(
                        "`{m}` asked for, but MOT results / tracks.txt name no modality (give a JSON-lines file)"
                    ),
                })
            }
            None => parse_mot_results(text),
        },
    }?;
    for f in &p.frames {
        check_boxes(f.line, f.boxes.len(), limits)?;
    }
    if p.frames.is_empty() {
        p.warnings.push(Warning {
            line: 0,
            message:
                "no predictions in the file (empty?): every frame is scored as nothing detected"
                    .into(),
        });
    }
    Ok(p)
}

/// Condition labels by frame range, for ground truth that carries none (MOT, CVML):
/// lines `first[-last] condition [illuminance_lux]`, commas or whitespace, `#` comments. Later lines win.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConditionRange {
    /// First frame of the range.
    pub first: u64,
    /// Last frame of the range (inclusive; `first` for a single frame).
    pub last: u64,
    /// The condition label.
    pub condition: String,
    /// Illuminance of the range, lux.
    pub illuminance_lux: Option<f64>,
    /// 1-based line in the conditions file.
    pub line: usize,
}

/// Parses a conditions file (see [`ConditionRange`]).
pub fn parse_conditions(text: &str) -> Result<Vec<ConditionRange>, EvalError> {
    let mut out = Vec::new();
    for (line, l) in lines(text) {
        let f = split_fields(l);
        if f.len() < 2 || f.len() > 3 {
            return Err(EvalError::FieldCount {
                line,
                expected: 2,
                found: f.len(),
            });
        }
        let (first, last) = match f[0].split_once('-') {
            Some((a, b)) => (index(line, "first", a)?, index(line, "last", b)?),
            None => {
                let v = index(line, "frame", f[0])?;
                (v, v)
            }
        };
        if last < first {
            return Err(EvalError::Field {
                line,
                field: "last",
                reason: format!("range {first}-{last} runs backwards"),
            });
        }
        if last - first > 10_000_000 {
            return Err(EvalError::Field {
                line,
                field: "last",
                reason: "range longer than 10 million frames".into(),
            });
        }
        let lux = f
            .get(2)
            .map(|s| number(line, "illuminance_lux", s))
            .transpose()?;
        if lux.is_some_and(|v| v < 0.0) {
            return Err(EvalError::Field {
                line,
                field: "illuminance_lux",
                reason: "negative".into(),
            });
        }
        out.push(ConditionRange {
            first,
            last,
            condition: f[1].to_string(),
            illuminance_lux: lux,
            line,
        });
    }
    Ok(out)
}

impl GroundTruth {
    /// Labels numbered frames with conditions; frames named by a range but missing (nobody in them) are added
    /// as empty frames, so they count in the per-frame ratio.
    pub fn apply_conditions(&mut self, ranges: &[ConditionRange]) {
        let mut by_frame: BTreeMap<u64, usize> = BTreeMap::new();
        for (k, f) in self.frames.iter().enumerate() {
            if let Some(n) = f.frame {
                by_frame.insert(n, k);
            }
        }
        for r in ranges {
            for n in r.first..=r.last {
                let k = *by_frame.entry(n).or_insert_with(|| {
                    self.frames.push(GtFrame::numbered(n, 0));
                    self.frames.len() - 1
                });
                let fr = &mut self.frames[k];
                fr.condition = Some(r.condition.clone());
                fr.illuminance_lux = r.illuminance_lux;
            }
        }
        if self.frames.iter().all(|f| f.frame.is_some()) {
            self.frames.sort_by_key(|f| f.frame);
        }
    }
}
