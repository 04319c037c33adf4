//! XYZ / XYZRGB point clouds from depth, encoded as PLY (ASCII, binary little-endian) and PCD (ASCII, binary).

use std::io::Write;

use sunlit_core::{DepthMm, Image};

use crate::registration::{ColorOnDepth, Registration};
use crate::{RegisterError, Result};

/// An unorganised point cloud in the depth camera's frame (metres, OpenCV axes: x right, y down, z forward).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PointCloud {
    /// Point positions `[x, y, z]`, metres.
    pub points: Vec<[f32; 3]>,
    /// One colour per point when the cloud is XYZRGB.
    pub colors: Option<Vec<[u8; 3]>>,
}

/// A point-cloud file encoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CloudFormat {
    /// PLY, one text line per point.
    PlyAscii,
    /// PLY, little-endian binary.
    PlyBinary,
    /// PCL's PCD, one text line per point.
    PcdAscii,
    /// PCL's PCD, binary (uncompressed).
    PcdBinary,
}

impl CloudFormat {
    fn name(self) -> &'static str {
        match self {
            Self::PlyAscii | Self::PlyBinary => "PLY",
            Self::PcdAscii | Self::PcdBinary => "PCD",
        }
    }
}

impl Registration {
    /// Every measured depth pixel as a 3D point (depth shift applied, lens distortion removed via the ray table).
    /// With `colors` (from [`Registration::color_on_depth`]) the cloud is XYZRGB and only points the colour camera
    /// sees are kept, so no point carries a colour that belongs to something in front of it.
    pub fn point_cloud(
        &self,
        depth: &Image<DepthMm>,
        colors: Option<&ColorOnDepth>,
    ) -> Result<PointCloud> {
        let (dw, dh) = self.depth_size();
        self.calibration().depth.intrinsics.check_image_size(
            "depth image",
            depth.width(),
            depth.height(),
        )?;
        if let Some(c) = colors {
            c.color.check_size("colour on depth", dw, dh)?;
            c.valid.check_size("colour-on-depth mask", dw, dh)?;
        }
        let shift = self.shift_mm();
        let mut points = Vec::with_capacity(dw * dh);
        let mut rgb = colors.map(|_| Vec::with_capacity(dw * dh));
        for (i, (&raw, r)) in depth.as_slice().iter().zip(self.plain_rays()).enumerate() {
            let z = (raw as f32 + shift) * 0.001;
            if raw == 0 || z.is_nan() || z <= 0.0 {
                continue;
            }
            if let (Some(c), Some(out)) = (colors, rgb.as_mut()) {
                if c.valid.as_slice()[i] == 0 {
                    continue;
                }
                let s = &c.color.as_slice()[3 * i..3 * i + 3];
                out.push([s[0], s[1], s[2]]);
            }
            points.push([r[0] * z, r[1] * z, z]);
        }
        Ok(PointCloud {
            points,
            colors: rgb,
        })
    }
}

impl PointCloud {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }
    /// True when the cloud has no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The encoded file as bytes.
    ///
    /// ```
    /// use sunlit_register::{CloudFormat, PointCloud};
    /// let c = PointCloud { points: vec![[0.0, 0.5, 2.0]], colors: Some(vec![[255, 0, 10]]) };
    /// let ply = String::from_utf8(c.encode(CloudFormat::PlyAscii).unwrap()).unwrap();
    /// assert!(ply.starts_with("ply\nformat ascii 1.0\nelement vertex 1\n"));
    /// assert!(ply.ends_with("0 0.5 2 255 0 10\n"));
    /// ```
    pub fn encode(&self, format: CloudFormat) -> Result<Vec<u8>> {
        let mut v = Vec::with_capacity(self.points.len() * 16 + 256);
        self.write(format, &mut v)?;
        Ok(v)
    }

    /// Writes the encoded file to `w`.
    pub fn write(&self, format: CloudFormat, w: &mut impl Write) -> Result<()> {
        if let Some(c) = &self.colors {
            if c.len() != self.points.len() {
                return Err(crate::error::option(
                    "colors",
                    format!("{} colours for {} points", c.len(), self.points.len()),
                ));
            }
        }
        let err = |e: std::io::Error| RegisterError::Write {
            format: format.name(),
            message: e.to_string(),
        };
        let mut w = std::io::BufWriter::with_capacity(1 << 16, w);
        let n = self.points.len();
        let rgb = self.colors.as_deref();
        match format {
            CloudFormat::PlyAscii | CloudFormat::PlyBinary => {
                let kind = if format == CloudFormat::PlyAscii {
                    "ascii"
                } else {
                    "binary_little_endian"
                };
                let mut h = format!(
                    "ply\nformat {kind} 1.0\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\n"
                );
                if rgb.is_some() {
                    h.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
                }
                h.push_str("end_header\n");
                w.write_all(h.as_bytes()).map_err(err)?;
                for (i, p) in self.points.iter().enumerate() {
                    if format == CloudFormat::PlyAscii {
                        match rgb {
                            Some(c) => writeln!(
                                w,
                                "{} {} {} {} {} {}",
                                p[0], p[1], p[2], c[i][0], c[i][1], c[i][2]
                            ),
                            None => writeln!(w, "{} {} {}", p[0], p[1], p[2]),
                        }
                        .map_err(err)?;
                    } else {
                        let mut b = [0u8; 15];
                        for k in 0..3 {
                            b[4 * k..4 * k + 4].copy_from_slice(&p[k].to_le_bytes());
                        }
                        let len = match rgb {
                            Some(c) => {
                                b[12..15].copy_from_slice(&c[i]);
                                15
                            }
                            None => 12,
                        };
                        w.write_all(&b[..len]).map_err(err)?;
                    }
                }
            }
            CloudFormat::PcdAscii | CloudFormat::PcdBinary => {
                let (fields, size, ty, count) = if rgb.is_some() {
                    ("x y z rgb", "4 4 4 4", "F F F F", "1 1 1 1")
                } else {
                    ("x y z", "4 4 4", "F F F", "1 1 1")
                };
                let data = if format == CloudFormat::PcdAscii {
                    "ascii"
                } else {
                    "binary"
                };
                let h = format!(
                    "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {fields}\nSIZE {size}\nTYPE {ty}\n\
                     COUNT {count}\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n"
                );
                w.write_all(h.as_bytes()).map_err(err)?;
                // PCL packs colour as the bits of a float: 0x00RRGGBB.
                let packed = |c: [u8; 3]| {
                    f32::from_bits((c[0] as u32) << 16 | (c[1] as u32) << 8 | c[2] as u32)
                };
                for (i, p) in self.points.iter().enumerate() {
                    if format == CloudFormat::PcdAscii {
                        match rgb {
                            Some(c) => writeln!(w, "{} {} {} {:e}", p[0], p[1], p[2], packed(c[i])),
                            None => writeln!(w, "{} {} {}", p[0], p[1], p[2]),
                        }
                        .map_err(err)?;
                    } else {
                        let mut b = [0u8; 16];
                        for k in 0..3 {
                            b[4 * k..4 * k + 4].copy_from_slice(&p[k].to_le_bytes());
                        }
                        let len = match rgb {
                            Some(c) => {
                                b[12..16].copy_from_slice(&packed(c[i]).to_le_bytes());
                                16
                            }
                            None => 12,
                        };
                        w.write_all(&b[..len]).map_err(err)?;
                    }
                }
            }
        }
        w.flush().map_err(err)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud(rgb: bool) -> PointCloud {
        PointCloud {
            points: vec![[1.0, -2.5, 3.25], [0.0, 0.0, 0.5]],
            colors: rgb.then(|| vec![[1, 2, 3], [250, 128, 0]]),
        }
    }

    #[test]
    fn binary_ply_layout() {
        let b = cloud(true).encode(CloudFormat::PlyBinary).unwrap();
        let end = b"end_header\n";
        let pos = b.windows(end.len()).position(|w| w == end).unwrap() + end.len();
        let body = &b[pos..];
        assert_eq!(body.len(), 2 * 15);
        assert_eq!(f32::from_le_bytes(body[4..8].try_into().unwrap()), -2.5);
        assert_eq!(&body[12..15], &[1, 2, 3]);
        assert_eq!(f32::from_le_bytes(body[23..27].try_into().unwrap()), 0.5);
    }

    #[test]
    fn pcd_headers_and_bodies() {
        let a = String::from_utf8(cloud(false).encode(CloudFormat::PcdAscii).unwrap()).unwrap();
        assert!(
            a.contains("FIELDS x y z\n")
                && a.contains("POINTS 2\n")
                && a.ends_with("DATA ascii\n1 -2.5 3.25\n0 0 0.5\n")
        );
        let b = cloud(true).encode(CloudFormat::PcdBinary).unwrap();
        let end = b"DATA binary\n";
        let pos = b.windows(end.len()).position(|w| w == end).unwrap() + end.len();
        assert_eq!(b.len() - pos, 32);
        let rgb = u32::from_le_bytes(b[pos + 28..pos + 32].try_into().unwrap());
        assert_eq!(rgb, 250 << 16 | 128 << 8);
        let asc = String::from_utf8(cloud(true).encode(CloudFormat::PcdAscii).unwrap()).unwrap();
        let last: f32 = asc
            .lines()
            .last()
            .unwrap()
            .split(' ')
            .nth(3)
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(
            last.to_bits(),
            250 << 16 | 128 << 8,
            "ascii rgb round-trips the packed bits"
        );
    }

    #[test]
    fn mismatched_colours_are_an_error() {
        let mut c = cloud(true);
        c.colors.as_mut().unwrap().pop();
        assert!(c.encode(CloudFormat::PlyAscii).is_err());
    }
}
