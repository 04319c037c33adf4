//! Linear SVM people models: OpenCV HOGDescriptor YAML/XML, plain vectors, and the two built-in OpenCV models.
use sunlit_core::{BBox, Limit, Limits};

use crate::error::{HogError, Result};
use crate::params::{HogParams, HogSpec};
use crate::storage::{numbers, xml_leaves, yaml_leaves, Leaf};

const DEFAULT_TXT: &str = include_str!("../models/opencv_default_people_detector_64x128.txt");
const DAIMLER_TXT: &str = include_str!("../models/opencv_daimler_people_detector_48x96.txt");
const BUILTINS: [&str; 2] = ["opencv-default", "opencv-daimler"];

/// A linear SVM over HOG descriptors: `score = weights · descriptor + bias`, plus where the person lies in the window.
///
/// ```
/// let m = sunlit_hog::Model::builtin("opencv-default").unwrap();
/// assert_eq!(m.window(), (64, 128));
/// assert_eq!(m.weights().len(), 3780);
/// assert!((m.bias() + 6.66579151).abs() < 1e-6);
/// let back = sunlit_hog::Model::from_opencv_yaml(&m.to_opencv_yaml()).unwrap();
/// assert_eq!(back.weights(), m.weights());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    spec: HogSpec,
    weights: Vec<f32>,
    bias: f32,
    person: BBox,
    nlevels: usize,
}

/// The default tight person box inside a window: a margin of 1/8 of the window height on every side.
///
/// INRIA's 64x128 windows hold a 96 px tall person with ~16 px margins (Dalal & Triggs), so the person is
/// window `x+16..x+48, y+16..y+112`; Daimler's 48x96 samples hold a 72 px person with 12 px borders, the
/// same rule: `x+12..x+36, y+12..y+84`.
pub fn default_person_box(window: (usize, usize)) -> BBox {
    let m = window.1 as f64 / 8.0;
    let w = (window.0 as f64 - 2.0 * m).max(1.0);
    BBox::new(
        if w > 1.0 { m } else { 0.0 },
        m,
        w,
        window.1 as f64 - 2.0 * m,
    )
}

impl Model {
    /// A model from HOG parameters, weights in OpenCV's descriptor order, and a bias.
    pub fn new(params: HogParams, weights: Vec<f32>, bias: f32) -> Result<Self> {
        let spec = params.validate()?;
        let expected = spec.descriptor_len();
        if weights.len() != expected {
            return Err(HogError::ModelLength {
                actual: weights.len(),
                expected,
                win_width: params.window.0,
                win_height: params.window.1,
            });
        }
        if let Some((i, &v)) = weights.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(HogError::NonFinite {
                field: "weight",
                index: i,
                value: v,
            });
        }
        if !bias.is_finite() {
            return Err(HogError::NonFinite {
                field: "bias",
                index: expected,
                value: bias,
            });
        }
        let person = default_person_box(params.window);
        Ok(Self {
            spec,
            weights,
            bias,
            person,
            nlevels: 64,
        })
    }

    /// OpenCV's `setSVMDetector` convention: `descriptor_len` weights, optionally followed by the bias (rho).
    pub fn from_svm_vector(params: HogParams, mut v: Vec<f32>) -> Result<Self> {
        let spec = params.validate()?;
        let n = spec.descriptor_len();
        if v.len() != n && v.len() != n + 1 {
            return Err(HogError::ModelLength {
                actual: v.len(),
                expected: n,
                win_width: params.window.0,
                win_height: params.window.1,
            });
        }
        let bias = if v.len() == n + 1 {
            v.pop().unwrap_or(0.0)
        } else {
            0.0
        };
        Self::new(params, v, bias)
    }

    /// Plain text: one float per line, weights in OpenCV's order, bias last (the `shared/data/hog-models` format).
    /// The window must be given; the other HOG parameters are OpenCV's defaults. `#` starts a comment.
    pub fn from_plain(text: &str, window: (usize, usize)) -> Result<Self> {
        Self::from_plain_with(text, window, &Limits::DEFAULT)
    }

    /// [`Model::from_plain`] with at most `limits.max_elements` values.
    pub fn from_plain_with(text: &str, window: (usize, usize), limits: &Limits) -> Result<Self> {
        let mut v = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let t = line.split('#').next().unwrap_or("").trim();
            if t.is_empty() {
                continue;
            }
            limits
                .check(Limit::Elements, v.len() as u64 + 1)
                .map_err(|e| HogError::Parse {
                    line: i + 1,
                    field: "weight".into(),
                    reason: e.to_string(),
                })?;
            let x: f32 = t.parse().map_err(|_| HogError::Parse {
                line: i + 1,
                field: "weight".into(),
                reason: format!("`{t}` is not a number"),
            })?;
            if !x.is_finite() {
                return Err(HogError::NonFinite {
                    field: "weight",
                    index: v.len(),
                    value: x,
                });
            }
            v.push(x);
        }
        let params = HogParams {
            window,
            ..HogParams::default()
        };
        let spec = params.validate()?;
        if v.len() != spec.descriptor_len() + 1 {
            return Err(HogError::ModelLength {
                actual: v.len(),
                expected: spec.descriptor_len(),
                win_width: window.0,
                win_height: window.1,
            });
        }
        Self::from_svm_vector(params, v)
    }

    /// An OpenCV `HOGDescriptor::save` YAML file (`%YAML:1.0`, winSize, ..., SVMDetector).
    pub fn from_opencv_yaml(text: &str) -> Result<Self> {
        Self::from_opencv_yaml_with(text, &Limits::DEFAULT)
    }

    /// [`Model::from_opencv_yaml`] within `limits` (entries and numbers per file).
    pub fn from_opencv_yaml_with(text: &str, limits: &Limits) -> Result<Self> {
        Self::from_leaves(&yaml_leaves(text, limits)?, limits)
    }

    /// An OpenCV `HOGDescriptor::save` XML file.
    pub fn from_opencv_xml(text: &str) -> Result<Self> {
        Self::from_opencv_xml_with(text, &Limits::DEFAULT)
    }

    /// [`Model::from_opencv_xml`] within `limits` (elements and numbers per file).
    pub fn from_opencv_xml_with(text: &str, limits: &Limits) -> Result<Self> {
        Self::from_leaves(&xml_leaves(text, limits)?, limits)
    }

    /// YAML or XML, told apart by the first non-blank character.
    pub fn from_opencv(text: &str) -> Result<Self> {
        Self::from_opencv_with(text, &Limits::DEFAULT)
    }

    /// [`Model::from_opencv`] within `limits`.
    pub fn from_opencv_with(text: &str, limits: &Limits) -> Result<Self> {
        if text.trim_start().starts_with('<') {
            Self::from_opencv_xml_with(text, limits)
        } else {
            Self::from_opencv_yaml_with(text, limits)
        }
    }

    fn from_leaves(leaves: &[Leaf], limits: &Limits) -> Result<Self> {
        let find = |k: &str| {
            leaves
                .iter()
                .find(|l| l.0 == k || l.0.eq_ignore_ascii_case(k))
        };
        let nums = |k: &'static str| -> Result<Option<(usize, Vec<f64>)>> {
            match find(k) {
                Some((_, line, raw)) => Ok(Some((*line, numbers(k, *line, raw, limits)?))),
                None => Ok(None),
            }
        };
        let size = |k: &'static str, d: (usize, usize)| -> Result<(usize, usize)> {
            match nums(k)? {
                None => Ok(d),
                Some((line, v)) => match v.as_slice() {
                    [w, h]
                        if *w >= 1.0
                            && *h >= 1.0
                            && w.fract() == 0.0
                            && h.fract() == 0.0
                            && *w <= 4096.0
                            && *h <= 4096.0 =>
                    {
                        Ok((*w as usize, *h as usize))
                    }
                    _ => Err(HogError::Parse {
                        line,
                        field: k.into(),
                        reason: format!("expected two positive integers, got {v:?}"),
                    }),
                },
            }
        };
        let scalar = |k: &'static str| -> Result<Option<(usize, f64)>> {
            match nums(k)? {
                None => Ok(None),
                Some((line, v)) if v.len() == 1 => Ok(Some((line, v[0]))),
                Some((line, v)) => Err(HogError::Parse {
                    line,
                    field: k.into(),
                    reason: format!("expected one number, got {}", v.len()),
                }),
            }
        };
        let d = HogParams::default();
        if find("winSize").is_none() {
            return Err(HogError::MissingField { field: "winSize" });
        }
        let mut p = HogParams {
            window: size("winSize", d.window)?,
            block: size("blockSize", d.block)?,
            block_stride: size("blockStride", d.block_stride)?,
            cell: size("cellSize", d.cell)?,
            ..d
        };
        if let Some((line, v)) = scalar("nbins")? {
            if !(1.0..=255.0).contains(&v) || v.fract() != 0.0 {
                return Err(HogError::Parse {
                    line,
                    field: "nbins".into(),
                    reason: format!("{v} is not an integer in 1..=255"),
                });
            }
            p.nbins = v as usize;
        }
        if let Some((line, v)) = scalar("histogramNormType")? {
            if v != 0.0 {
                return Err(HogError::Parse {
                    line,
                    field: "histogramNormType".into(),
                    reason: format!("{v}: only 0 (L2Hys) exists"),
                });
            }
        }
        if let Some((_, v)) = scalar("winSigma")? {
            // OpenCV writes the effective sigma; keep "default" as None so files round-trip to equal models.
            let default_sigma = (p.block.0 + p.block.1) as f64 / 8.0;
            p.win_sigma = if v < 0.0 || v == default_sigma {
                None
            } else {
                Some(v)
            };
        }
        if let Some((_, v)) = scalar("L2HysThreshold")? {
            p.l2hys_threshold = v as f32;
        }
        if let Some((_, v)) = scalar("gammaCorrection")? {
            p.gamma_correction = v != 0.0;
        }
        if let Some((_, v)) = scalar("signedGradient")? {
            p.signed_gradient = v != 0.0;
        }
        let nlevels = match scalar("nlevels")? {
            Some((line, v)) if !(1.0..=1024.0).contains(&v) || v.fract() != 0.0 => {
                return Err(HogError::Parse {
                    line,
                    field: "nlevels".into(),
                    reason: format!("{v} is not an integer in 1..=1024"),
                })
            }
            Some((_, v)) => v as usize,
            None => 64,
        };
        let Some((_, svm)) = nums("SVMDetector")? else {
            return Err(HogError::MissingField {
                field: "SVMDetector",
            });
        };
        let v: Vec<f32> = svm.iter().map(|&x| x as f32).collect();
        if let Some((i, &x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(HogError::NonFinite {
                field: "SVMDetector",
                index: i,
                value: x,
            });
        }
        let mut m = Self::from_svm_vector(p, v)?;
        m.nlevels = nlevels;
        if let Some((line, b)) = nums("sunlitPersonBox")? {
            match b.as_slice() {
                [x, y, w, h] if b.iter().all(|v| v.is_finite()) && *w > 0.0 && *h > 0.0 => {
                    m.person = BBox::new(*x, *y, *w, *h)
                }
                _ => {
                    return Err(HogError::Parse {
                        line,
                        field: "sunlitPersonBox".into(),
                        reason: format!("expected x, y, w > 0, h > 0, got {b:?}"),
                    })
                }
            }
        }
        Ok(m)
    }

    /// A built-in model: `opencv-default` (64x128, OpenCV's `getDefaultPeopleDetector`) or `opencv-daimler`
    /// (48x96, `getDaimlerPeopleDetector`). Coefficients from OpenCV; see `models/NOTICE`.
    pub fn builtin(name: &str) -> Result<Self> {
        match name {
            "opencv-default" => Self::from_plain(DEFAULT_TXT, (64, 128)),
            "opencv-daimler" => {
                let plain = Self::from_plain(DAIMLER_TXT, (48, 96))?;
                let mut m = Self::new(HogParams::daimler(), plain.weights, plain.bias)?;
                m.nlevels = plain.nlevels;
                Ok(m)
            }
            _ => Err(HogError::UnknownModel {
                name: name.to_string(),
                known: BUILTINS.join(", "),
            }),
        }
    }

    /// Names accepted by [`Model::builtin`].
    pub fn builtin_names() -> &'static [&'static str] {
        &BUILTINS
    }

    /// Replaces the tight person box (window pixel coordinates).
    pub fn with_person_box(mut self, person: BBox) -> Result<Self> {
        if !person.is_valid() {
            return Err(HogError::InvalidParam {
                field: "person_box",
                reason: format!("{person:?} must have a finite, positive size"),
            });
        }
        self.person = person;
        Ok(self)
    }

    /// The descriptor geometry the weights belong to.
    pub fn spec(&self) -> &HogSpec {
        &self.spec
    }
    /// The HOG parameters (window, block, cell, bins, ...).
    pub fn params(&self) -> &HogParams {
        self.spec.params()
    }
    /// Window `(width, height)`.
    pub fn window(&self) -> (usize, usize) {
        self.spec.window()
    }
    /// Weights in OpenCV's descriptor order.
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }
    /// The bias added to every window's dot product.
    pub fn bias(&self) -> f32 {
        self.bias
    }
    /// The person's box inside the window (window pixel coordinates).
    pub fn person_box(&self) -> BBox {
        self.person
    }
    /// `nlevels` from the model file (OpenCV's pyramid cap; 64 by default).
    pub fn nlevels(&self) -> usize {
        self.nlevels
    }

    /// `weights · descriptor + bias` (descriptor in OpenCV order).
    pub fn score(&self, descriptor: &[f32]) -> Result<f64> {
        if descriptor.len() != self.weights.len() {
            return Err(HogError::InvalidParam {
                field: "descriptor",
                reason: format!(
                    "{} values, model needs {}",
                    descriptor.len(),
                    self.weights.len()
                ),
            });
        }
        Ok(crate::simd::dot(descriptor, &self.weights) as f64 + self.bias as f64)
    }

    fn header_values(&self) -> Vec<(&'static str, String)> {
        let p = self.params();
        let pair = |v: (usize, usize)| (v.0.to_string(), v.1.to_string());
        let s = |v: (usize, usize)| pair(v);
        let b = |x: bool| if x { "1" } else { "0" }.to_string();
        vec![
            ("winSize", format!("{} {}", s(p.window).0, s(p.window).1)),
            ("blockSize", format!("{} {}", p.block.0, p.block.1)),
            (
                "blockStride",
                format!("{} {}", p.block_stride.0, p.block_stride.1),
            ),
            ("cellSize", format!("{} {}", p.cell.0, p.cell.1)),
            ("nbins", p.nbins.to_string()),
            ("derivAperture", "1".into()),
            ("winSigma", format!("{:?}", self.spec.win_sigma())),
            ("histogramNormType", "0".into()),
            ("L2HysThreshold", format!("{:?}", p.l2hys_threshold as f64)),
            ("gammaCorrection", b(p.gamma_correction)),
            ("nlevels", self.nlevels.to_string()),
            ("signedGradient", b(p.signed_gradient)),
        ]
    }

    fn svm_values(&self) -> Vec<String> {
        self.weights
            .iter()
            .chain(std::iter::once(&self.bias))
            .map(|v| format!("{v:?}"))
            .collect()
    }

    /// OpenCV FileStorage YAML readable by `cv2.HOGDescriptor().load()` (plus a `sunlitPersonBox` key OpenCV ignores).
    pub fn to_opencv_yaml(&self) -> String {
        let mut s = String::from("%YAML:1.0\n---\nhog: !!opencv-object-detector-hog\n");
        for (k, v) in self.header_values() {
            if v.contains(' ') {
                s += &format!("   {k}: [ {} ]\n", v.replace(' ', ", "));
            } else {
                s += &format!("   {k}: {v}\n");
            }
        }
        let pb = self.person;
        s += &format!(
            "   sunlitPersonBox: [ {:?}, {:?}, {:?}, {:?} ]\n",
            pb.x, pb.y, pb.w, pb.h
        );
        s += "   SVMDetector: [ ";
        s += &self
            .svm_values()
            .chunks(6)
            .map(|c| c.join(", "))
            .collect::<Vec<_>>()
            .join(",\n       ");
        s += " ]\n";
        s
    }

    /// OpenCV FileStorage XML readable by `cv2.HOGDescriptor().load()`.
    pub fn to_opencv_xml(&self) -> String {
        let mut s = String::from("<?xml version=\"1.0\"?>\n<opencv_storage>\n<hog type_id=\"opencv-object-detector-hog\">\n");
        for (k, v) in self.header_values() {
            s += &format!("  <{k}>{v}</{k}>\n");
        }
        let pb = self.person;
        s += &format!(
            "  <sunlitPersonBox>{:?} {:?} {:?} {:?}</sunlitPersonBox>\n",
            pb.x, pb.y, pb.w, pb.h
        );
        s += "  <SVMDetector>\n    ";
        s += &self
            .svm_values()
            .chunks(6)
            .map(|c| c.join(" "))
            .collect::<Vec<_>>()
            .join("\n    ");
        s += "</SVMDetector></hog>\n</opencv_storage>\n";
        s
    }

    /// The plain format: one float per line, bias last.
    pub fn to_plain(&self) -> String {
        let mut s = self.svm_values().join("\n");
        s.push('\n');
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_load() {
        let d = Model::builtin("opencv-default").unwrap();
        assert_eq!(d.weights().len(), 3780);
        assert_eq!(d.person_box(), BBox::new(16.0, 16.0, 32.0, 96.0));
        let m = Model::builtin("opencv-daimler").unwrap();
        assert_eq!(m.window(), (48, 96));
        assert_eq!(m.weights().len(), 1980);
        assert!((m.bias() + 9.063785).abs() < 1e-5);
        assert_eq!(m.person_box(), BBox::new(12.0, 12.0, 24.0, 72.0));
        assert!(matches!(
            Model::builtin("nope"),
            Err(HogError::UnknownModel { .. })
        ));
        assert_eq!(Model::builtin_names().len(), 2);
    }

    #[test]
    fn round_trips() {
        let m = Model::builtin("opencv-daimler")
            .unwrap()
            .with_person_box(BBox::new(10.0, 8.0, 28.0, 80.0))
            .unwrap();
        let y = Model::from_opencv_yaml(&m.to_opencv_yaml()).unwrap();
        assert!(y == m, "YAML round trip changed the model");
        let x = Model::from_opencv_xml(&m.to_opencv_xml()).unwrap();
        assert!(x == m, "XML round trip changed the model");
        assert!(Model::from_opencv(&m.to_opencv_xml()).unwrap() == m);
        let p = Model::from_plain(&m.to_plain(), (48, 96)).unwrap();
        assert_eq!(p.weights(), m.weights());
        assert_eq!(p.bias(), m.bias());
    }

    #[test]
    fn bad_models_are_errors() {
        let m = Model::builtin("opencv-default").unwrap();
        // Wrong length for the geometry.
        let e = Model::from_plain(&m.to_plain(), (48, 96)).unwrap_err();
        assert!(
            matches!(
                e,
                HogError::ModelLength {
                    actual: 3781,
                    expected: 1980,
                    ..
                }
            ),
            "{e}"
        );
        // NaN in a plain model names its index.
        let mut t: Vec<String> = m.to_plain().lines().map(String::from).collect();
        t[7] = "nan".into();
        let e = Model::from_plain(&t.join("\n"), (64, 128)).unwrap_err();
        assert!(matches!(e, HogError::NonFinite { index: 7, .. }), "{e}");
        t[7] = "0.1x".into();
        assert!(matches!(
            Model::from_plain(&t.join("\n"), (64, 128)),
            Err(HogError::Parse { line: 8, .. })
        ));
        // NaN in YAML.
        let y = m
            .to_opencv_yaml()
            .replacen("SVMDetector: [ ", "SVMDetector: [ .nan, ", 1);
        assert!(Model::from_opencv_yaml(&y).is_err());
        let y = m
            .to_opencv_yaml()
            .replace("winSize: [ 64, 128 ]", "winSize: [ 64 ]");
        assert!(matches!(
            Model::from_opencv_yaml(&y),
            Err(HogError::Parse { line: 4, .. })
        ));
        assert!(matches!(
            Model::from_opencv_yaml("%YAML:1.0\n---\n"),
            Err(HogError::MissingField { field: "winSize" })
        ));
        let e = Model::new(HogParams::default(), vec![0.0; 3780], f32::INFINITY).unwrap_err();
        assert!(matches!(e, HogError::NonFinite { field: "bias", .. }));
    }
}
