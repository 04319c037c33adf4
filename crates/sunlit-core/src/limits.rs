//! Resource limits: the one place that says how much a single input may cost.
//!
//! Every decoder and parser of untrusted input checks its work against a [`Limits`] before it allocates or loops:
//! `sunlit-io` (file size, decoded pixels, decompressed bag chunks), the model and calibration parsers (elements
//! per file) and the evaluation (boxes per frame, search steps of one frame's assignment). The defaults are far above any
//! real input (a 1920x1080 frame is 2 M pixels, a Kinect v2 bag chunk a few MB, a crowd frame a few hundred
//! boxes) and far below what would exhaust a machine; each is overridable where a real user could need more (the
//! CLI's `--max-*` flags, [`Limits::from_env`]).
//!
//! A limit exceeded is an error naming the limit and how to raise it ([`LimitExceeded`]); never a truncation.

use serde::{Deserialize, Serialize};

/// Caps on the cost of one input. Plain data: algorithm crates take it by reference, `sunlit-io` holds the
/// process-wide setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Limits {
    /// Bytes of one file read into memory (images, calibrations, models, annotations, `frames.csv`). Bags are
    /// mapped, not read, and are not bound by this.
    pub max_file_bytes: u64,
    /// Pixels (width × height) of one decoded image, checked from its header before decoding.
    pub max_pixels: u64,
    /// Bytes one compressed bag chunk or message may inflate to.
    pub max_decompressed_bytes: u64,
    /// Boxes in one frame of ground truth or predictions.
    pub max_boxes_per_frame: u64,
    /// Search steps (edges relaxed) of the assignments of one frame in `eval`: bounds the time of a frame whose
    /// boxes all overlap one another (real crowds need a few per box).
    pub max_assignment_steps: u64,
    /// Elements of one model or calibration file (XML elements, YAML entries, numbers).
    pub max_elements: u64,
}

impl Limits {
    /// The defaults (see the module docs for why these values).
    pub const DEFAULT: Limits = Limits {
        max_file_bytes: 512 << 20,
        max_pixels: 1 << 26,
        max_decompressed_bytes: 512 << 20,
        max_boxes_per_frame: 100_000,
        max_assignment_steps: 200_000_000,
        max_elements: 1_000_000,
    };

    /// No limit at all (tests of the limits themselves; never for untrusted input).
    pub const NONE: Limits = Limits {
        max_file_bytes: u64::MAX,
        max_pixels: u64::MAX,
        max_decompressed_bytes: u64::MAX,
        max_boxes_per_frame: u64::MAX,
        max_assignment_steps: u64::MAX,
        max_elements: u64::MAX,
    };

    /// The environment variable that overrides each limit, by field name.
    pub const ENV: [(&'static str, &'static str); 6] = [
        ("max_file_bytes", "SUNLIT_MAX_FILE_BYTES"),
        ("max_pixels", "SUNLIT_MAX_PIXELS"),
        ("max_decompressed_bytes", "SUNLIT_MAX_DECOMPRESSED_BYTES"),
        ("max_boxes_per_frame", "SUNLIT_MAX_BOXES_PER_FRAME"),
        ("max_assignment_steps", "SUNLIT_MAX_ASSIGNMENT_STEPS"),
        ("max_elements", "SUNLIT_MAX_ELEMENTS"),
    ];

    fn field_mut(&mut self, name: &str) -> Option<&mut u64> {
        Some(match name {
            "max_file_bytes" => &mut self.max_file_bytes,
            "max_pixels" => &mut self.max_pixels,
            "max_decompressed_bytes" => &mut self.max_decompressed_bytes,
            "max_boxes_per_frame" => &mut self.max_boxes_per_frame,
            "max_assignment_steps" => &mut self.max_assignment_steps,
            "max_elements" => &mut self.max_elements,
            _ => return None,
        })
    }

    /// Sets the limit named `name` (a field name) from `value`: a positive integer with an optional binary
    /// suffix (`K`, `M`, `G`: 1024-based), e.g. `2G`.
    pub fn set(&mut self, name: &str, value: &str) -> Result<(), String> {
        let v = parse_amount(value).ok_or_else(|| {
            format!(
                "limit `{name}`: `{value}` is not a positive integer (suffix K, M or G allowed)"
            )
        })?;
        let slot = self
            .field_mut(name)
            .ok_or_else(|| format!("no limit named `{name}`"))?;
        *slot = v;
        Ok(())
    }

    /// These limits with every `SUNLIT_MAX_*` variable that is set applied ([`Limits::ENV`]). A variable that
    /// does not parse is an error naming it.
    pub fn from_env(mut self, get: impl Fn(&str) -> Option<String>) -> Result<Self, String> {
        for (field, var) in Self::ENV {
            if let Some(v) = get(var) {
                self.set(field, &v).map_err(|e| format!("{var}: {e}"))?;
            }
        }
        Ok(self)
    }

    /// `Err` unless `amount ≤` the limit `which` (one of these fields, by name) allows.
    pub fn check(&self, which: Limit, amount: u64) -> Result<(), LimitExceeded> {
        let max = self.get(which);
        if amount > max {
            return Err(LimitExceeded {
                limit: which,
                amount,
                max,
            });
        }
        Ok(())
    }

    /// The value of one limit.
    pub fn get(&self, which: Limit) -> u64 {
        match which {
            Limit::FileBytes => self.max_file_bytes,
            Limit::Pixels => self.max_pixels,
            Limit::DecompressedBytes => self.max_decompressed_bytes,
            Limit::BoxesPerFrame => self.max_boxes_per_frame,
            Limit::AssignmentSteps => self.max_assignment_steps,
            Limit::Elements => self.max_elements,
        }
    }
}

impl Default for Limits {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// One of the [`Limits`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Limit {
    /// [`Limits::max_file_bytes`].
    FileBytes,
    /// [`Limits::max_pixels`].
    Pixels,
    /// [`Limits::max_decompressed_bytes`].
    DecompressedBytes,
    /// [`Limits::max_boxes_per_frame`].
    BoxesPerFrame,
    /// [`Limits::max_assignment_steps`].
    AssignmentSteps,
    /// [`Limits::max_elements`].
    Elements,
}

impl Limit {
    /// What is counted, for messages.
    pub fn what(&self) -> &'static str {
        match self {
            Limit::FileBytes => "bytes in the file",
            Limit::Pixels => "pixels in the image",
            Limit::DecompressedBytes => "bytes after decompression",
            Limit::BoxesPerFrame => "boxes in one frame",
            Limit::AssignmentSteps => "steps of the box assignment of one frame",
            Limit::Elements => "elements in the file",
        }
    }
    /// The CLI flag and environment variable that raise it.
    pub fn flag(&self) -> (&'static str, &'static str) {
        let name = self.field();
        let var = Limits::ENV
            .iter()
            .find(|(f, _)| *f == name)
            .map(|(_, v)| *v)
            .unwrap_or("");
        (
            match self {
                Limit::FileBytes => "--max-file-bytes",
                Limit::Pixels => "--max-pixels",
                Limit::DecompressedBytes => "--max-decompressed-bytes",
                Limit::BoxesPerFrame => "--max-boxes-per-frame",
                Limit::AssignmentSteps => "--max-assignment-steps",
                Limit::Elements => "--max-elements",
            },
            var,
        )
    }
    /// The field of [`Limits`].
    pub fn field(&self) -> &'static str {
        match self {
            Limit::FileBytes => "max_file_bytes",
            Limit::Pixels => "max_pixels",
            Limit::DecompressedBytes => "max_decompressed_bytes",
            Limit::BoxesPerFrame => "max_boxes_per_frame",
            Limit::AssignmentSteps => "max_assignment_steps",
            Limit::Elements => "max_elements",
        }
    }
}

/// A limit was exceeded: what, by how much, and how to raise it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{amount} {} exceeds the limit of {max} (raise it with {} or {})", limit.what(), limit.flag().0, limit.flag().1)]
pub struct LimitExceeded {
    /// Which limit.
    pub limit: Limit,
    /// The amount the input needed (or had reached when the check stopped it).
    pub amount: u64,
    /// The limit's value in force.
    pub max: u64,
}

fn parse_amount(s: &str) -> Option<u64> {
    let s = s.trim();
    let (digits, shift) = match s.char_indices().last()? {
        (i, 'k' | 'K') => (&s[..i], 10),
        (i, 'm' | 'M') => (&s[..i], 20),
        (i, 'g' | 'G') => (&s[..i], 30),
        _ => (s, 0),
    };
    let v: u64 = digits.replace('_', "").parse().ok()?;
    (v > 0).then_some(v)?.checked_mul(1u64 << shift)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn amounts_parse_with_binary_suffixes() {
        assert_eq!(parse_amount("2G"), Some(2 << 30));
        assert_eq!(parse_amount("512k"), Some(512 << 10));
        assert_eq!(parse_amount("1_000"), Some(1000));
        assert_eq!(parse_amount("0"), None);
        assert_eq!(parse_amount("-1"), None);
        assert_eq!(parse_amount("1T"), None);
        assert_eq!(parse_amount("99999999999999G"), None);
    }

    #[test]
    fn exceeding_names_the_limit_and_the_flag() {
        let l = Limits::DEFAULT;
        assert!(l.check(Limit::Pixels, 1 << 26).is_ok());
        let e = l.check(Limit::Pixels, 169_000_000).unwrap_err().to_string();
        assert!(
            e.contains("169000000 pixels")
                && e.contains("--max-pixels")
                && e.contains("SUNLIT_MAX_PIXELS"),
            "{e}"
        );
    }

    #[test]
    fn env_and_set_override_one_limit_each() {
        let l = Limits::DEFAULT
            .from_env(|v| (v == "SUNLIT_MAX_PIXELS").then(|| "1M".to_string()))
            .unwrap();
        assert_eq!(l.max_pixels, 1 << 20);
        assert_eq!(l.max_file_bytes, Limits::DEFAULT.max_file_bytes);
        let e = Limits::DEFAULT
            .from_env(|v| (v == "SUNLIT_MAX_ELEMENTS").then(|| "lots".to_string()))
            .unwrap_err();
        assert!(
            e.contains("SUNLIT_MAX_ELEMENTS") && e.contains("lots"),
            "{e}"
        );
        let mut l = Limits::DEFAULT;
        assert!(l.set("max_nothing", "1").is_err());
        l.set("max_boxes_per_frame", "7").unwrap();
        assert_eq!(l.max_boxes_per_frame, 7);
        // every field has its variable, and the names agree
        for (field, var) in Limits::ENV {
            let mut l = Limits::DEFAULT;
            l.set(field, "3").unwrap();
            assert_ne!(l, Limits::DEFAULT, "{field}");
            assert!(var.ends_with(&field.to_ascii_uppercase()), "{var}");
        }
    }
}
