//! Point-cloud files: PLY (binary little-endian or ASCII) and PCD (binary or ASCII), chosen by extension.

use crate::{IoError, Result};
use std::path::Path;
use sunlit_register::{CloudFormat, PointCloud};

/// The format for `path` (`.ply` / `.pcd`), ASCII when `ascii`.
pub fn format_for(path: &Path, ascii: bool) -> Result<CloudFormat> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("ply") => Ok(if ascii {
            CloudFormat::PlyAscii
        } else {
            CloudFormat::PlyBinary
        }),
        Some("pcd") => Ok(if ascii {
            CloudFormat::PcdAscii
        } else {
            CloudFormat::PcdBinary
        }),
        _ => Err(IoError::Invalid {
            path: path.to_path_buf(),
            reason: "point clouds are written as .ply or .pcd".into(),
        }),
    }
}

/// Writes a cloud atomically in the format its extension names.
pub fn write_cloud(path: &Path, cloud: &PointCloud, ascii: bool) -> Result<()> {
    let format = format_for(path, ascii)?;
    let bytes = cloud.encode(format).map_err(|e| IoError::Invalid {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    crate::image_io::write_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sunlit_testdata::TempDir;

    #[test]
    fn writes_by_extension() {
        let dir = TempDir::new("cloud");
        let c = PointCloud {
            points: vec![[1.0, 2.0, 3.0]],
            colors: Some(vec![[9, 8, 7]]),
        };
        let p = dir.path().join("c.ply");
        write_cloud(&p, &c, true).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(
            text.starts_with("ply") && text.contains("element vertex 1"),
            "{text}"
        );
        let q = dir.path().join("c.pcd");
        write_cloud(&q, &c, false).unwrap();
        assert!(std::fs::read(&q).unwrap().starts_with(b"# .PCD"));
        assert!(write_cloud(&dir.path().join("c.xyz"), &c, false)
            .unwrap_err()
            .to_string()
            .contains("c.xyz"));
    }
}
