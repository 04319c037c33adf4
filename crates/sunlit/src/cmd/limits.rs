//! `--max-*`: the resource limits of every command (`sunlit_core::Limits`), as global flags. Each overrides its
//! `SUNLIT_MAX_*` variable, which overrides the default; a value takes a K, M or G suffix (1024-based).

use sunlit_core::Limits;

/// The limits a real input may need raised (a huge image, a big bag chunk, a dense crowd, a large model).
#[derive(clap::Args, Debug, Default)]
pub struct LimitArgs {
    /// Largest file read into memory (images, calibrations, models, annotations) [default: 512M].
    #[arg(long, global = true, value_name = "BYTES")]
    pub max_file_bytes: Option<String>,
    /// Largest image, in pixels, checked before decoding [default: 64M].
    #[arg(long, global = true, value_name = "PIXELS")]
    pub max_pixels: Option<String>,
    /// Largest size a compressed bag chunk may inflate to [default: 512M].
    #[arg(long, global = true, value_name = "BYTES")]
    pub max_decompressed_bytes: Option<String>,
    /// Most boxes in one frame of ground truth or predictions [default: 100000].
    #[arg(long, global = true, value_name = "N")]
    pub max_boxes_per_frame: Option<String>,
    /// Most search steps of one frame's box assignment in `eval` [default: 200000000].
    #[arg(long, global = true, value_name = "N")]
    pub max_assignment_steps: Option<String>,
    /// Most elements (XML elements, YAML entries, numbers) in one model file [default: 1000000].
    #[arg(long, global = true, value_name = "N")]
    pub max_elements: Option<String>,
}

impl LimitArgs {
    /// The defaults, then the `SUNLIT_MAX_*` variables, then these flags.
    pub fn resolve(&self) -> anyhow::Result<Limits> {
        let mut l = Limits::DEFAULT
            .from_env(|v| std::env::var(v).ok())
            .map_err(anyhow::Error::msg)?;
        for (field, v) in [
            ("max_file_bytes", &self.max_file_bytes),
            ("max_pixels", &self.max_pixels),
            ("max_decompressed_bytes", &self.max_decompressed_bytes),
            ("max_boxes_per_frame", &self.max_boxes_per_frame),
            ("max_assignment_steps", &self.max_assignment_steps),
            ("max_elements", &self.max_elements),
        ] {
            if let Some(v) = v {
                l.set(field, v)
                    .map_err(|e| anyhow::anyhow!("--{}: {e}", field.replace('_', "-")))?;
            }
        }
        Ok(l)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_override_the_defaults_and_name_themselves_when_wrong() {
        let a = LimitArgs {
            max_pixels: Some("2M".into()),
            ..Default::default()
        };
        let l = a.resolve().unwrap();
        assert_eq!(l.max_pixels, 2 << 20);
        assert_eq!(l.max_elements, Limits::DEFAULT.max_elements);
        let bad = LimitArgs {
            max_elements: Some("many".into()),
            ..Default::default()
        };
        let e = bad.resolve().unwrap_err().to_string();
        assert!(e.contains("--max-elements") && e.contains("many"), "{e}");
    }
}
