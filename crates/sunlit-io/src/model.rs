//! Detector models by name or path.
//!
//! A name is a built-in model (`opencv-default`, `opencv-daimler`, and Sunlit's own trained models when shipped);
//! anything else is a file: `.json` (Sunlit's model format, with training metadata), `.yml` / `.yaml` / `.xml`
//! (OpenCV `HOGDescriptor` files with `SVMDetector`), or `.txt` (one float per line, bias last; the window is
//! inferred from the length: 3781 → 64x128, 1981 → 48x96).

use crate::{IoError, Result};
use std::path::Path;
use sunlit_hog::Model;

fn hog_err(path: &Path) -> impl FnOnce(sunlit_hog::HogError) -> IoError + '_ {
    move |e| IoError::Invalid {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// Names accepted by [`load_model`] besides paths.
pub fn builtin_names() -> Vec<&'static str> {
    Model::builtin_names().to_vec()
}

/// Loads a model by built-in name or path.
pub fn load_model(name_or_path: &str) -> Result<Model> {
    let name_path = Path::new(name_or_path);
    if Model::builtin_names().contains(&name_or_path) {
        return Model::builtin(name_or_path).map_err(hog_err(name_path));
    }
    let path = name_path;
    if !path.exists() {
        return Err(IoError::Invalid {
            path: path.to_path_buf(),
            reason: format!(
                "no such model file, and not a built-in model ({})",
                builtin_names().join(", ")
            ),
        });
    }
    let text = crate::files::read_text(path)?;
    match path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref() {
        Some("json") => sunlit_hog::ModelFile::<serde_json::Value>::from_json(&text)
            .and_then(|m| m.to_hog_model())
            .map_err(hog_err(path)),
        Some("yml" | "yaml" | "xml") => {
            Model::from_opencv_with(&text, &crate::limits()).map_err(hog_err(path))
        }
        Some("txt") => {
            let n = text.lines().filter(|l| !l.trim().is_empty()).count();
            let window = match n {
                3781 => (64, 128),
                1981 => (48, 96),
                _ => {
                    return Err(IoError::Invalid {
                        path: path.to_path_buf(),
                        reason: format!("{n} values: a plain model needs 3781 (64x128) or 1981 (48x96) — use OpenCV YAML for other windows"),
                    })
                }
            };
            Model::from_plain_with(&text, window, &crate::limits()).map_err(hog_err(path))
        }
        _ => Err(IoError::Invalid {
            path: path.to_path_buf(),
            reason: "unknown model file type: use .json (Sunlit), .yml/.yaml/.xml (OpenCV) or .txt (plain vector)".into(),
        }),
    }
}

/// Writes a model as OpenCV YAML, atomically.
pub fn write_opencv_yaml(path: &Path, m: &Model) -> Result<()> {
    crate::image_io::write_atomic(path, m.to_opencv_yaml().as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use sunlit_testdata::TempDir;

    #[test]
    fn builtins_and_files_load_and_bad_files_name_themselves() {
        let m = load_model("opencv-default").unwrap();
        assert_eq!(m.window(), (64, 128));
        let dir = TempDir::new("model");
        let y = dir.path().join("m.yml");
        write_opencv_yaml(&y, &m).unwrap();
        let back = load_model(y.to_str().unwrap()).unwrap();
        assert_eq!(back.weights(), m.weights());
        let t = dir.path().join("m.txt");
        std::fs::write(&t, m.to_plain()).unwrap();
        assert_eq!(load_model(t.to_str().unwrap()).unwrap().bias(), m.bias());
        std::fs::write(&t, "1.0\n2.0\n").unwrap();
        let e = load_model(t.to_str().unwrap()).unwrap_err().to_string();
        assert!(e.contains("m.txt") && e.contains("2 values"), "{e}");
        let e = load_model("no-such-model").unwrap_err().to_string();
        assert!(e.contains("opencv-default"), "{e}");
        let bad = dir.path().join("bad.yml");
        std::fs::write(&bad, "%YAML:1.0\nfoo: [1, 2\n").unwrap();
        assert!(load_model(bad.to_str().unwrap())
            .unwrap_err()
            .to_string()
            .contains("bad.yml"));
    }
}
