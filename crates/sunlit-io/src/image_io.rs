//! PNG (8/16-bit) and JPEG into typed images, and back.
//!
//! Decoding looks at the file's bytes, not its extension. A file whose bit depth or channel count does not match the
//! requested type is an error naming the file, what was expected and what was found — 8-bit data is never silently
//! widened into depth, and 16-bit depth is never silently narrowed. Writes are atomic (temporary file + rename), so a
//! failed write leaves nothing half-written.

use crate::{IoError, Result};
use image::{DynamicImage, ImageFormat};
use std::io::Cursor;
use std::path::{Path, PathBuf};
use sunlit_core::{DepthMm, Gray8, Image, Ir16, Limit, Limits, Pixel, Rgb8};

fn describe(img: &DynamicImage) -> String {
    format!("{:?} {}x{}", img.color(), img.width(), img.height())
}

/// Where a JPEG ends short of its end-of-image marker, if it does. The decoder fills a cut JPEG with grey
/// without a word, so the marker structure is walked here: segments with lengths up to each scan, the scan's
/// entropy-coded data up to the next marker (`FF` followed by anything but a stuffed `00` or a restart marker).
fn jpeg_truncated_at(b: &[u8]) -> Option<usize> {
    let mut i = 2; // after SOI
    loop {
        // a marker, after any fill bytes
        if i >= b.len() || b[i] != 0xFF {
            return Some(i.min(b.len()));
        }
        while i < b.len() && b[i] == 0xFF {
            i += 1;
        }
        let Some(&m) = b.get(i) else {
            return Some(b.len());
        };
        i += 1;
        match m {
            0xD9 => return None,
            0x01 | 0xD0..=0xD7 => continue,
            _ => {}
        }
        let Some(len) = b
            .get(i..i + 2)
            .map(|l| u16::from_be_bytes([l[0], l[1]]) as usize)
        else {
            return Some(b.len());
        };
        if len < 2 || i + len > b.len() {
            return Some(b.len());
        }
        i += len;
        if m == 0xDA {
            // entropy-coded data up to the next real marker
            loop {
                let Some(off) = b[i..].iter().position(|&x| x == 0xFF) else {
                    return Some(b.len());
                };
                i += off;
                match b.get(i + 1) {
                    None => return Some(b.len()),
                    Some(0x00 | 0xD0..=0xD7) => i += 2,
                    Some(0xFF) => i += 1,
                    Some(_) => break,
                }
            }
        }
    }
}

/// Decodes PNG or JPEG bytes (`name` is used in errors) within `limits`: the pixel count is read from the header
/// and checked before anything is decoded, and a JPEG cut short is an error (not a grey-filled image).
pub fn decode_image_with(name: &Path, bytes: &[u8], limits: &Limits) -> Result<DynamicImage> {
    let decode_err = |reason: String| IoError::Decode {
        path: name.to_path_buf(),
        reason,
    };
    let format = image::guess_format(bytes)
        .map_err(|e| decode_err(format!("unknown image format ({e})")))?;
    if !matches!(format, ImageFormat::Png | ImageFormat::Jpeg) {
        return Err(IoError::Format {
            path: name.to_path_buf(),
            expected: "PNG or JPEG".into(),
            found: format!("{format:?}"),
        });
    }
    let reader = || image::ImageReader::with_format(Cursor::new(bytes), format);
    let (w, h) = reader()
        .into_dimensions()
        .map_err(|e| decode_err(e.to_string()))?;
    limits
        .check(Limit::Pixels, w as u64 * h as u64)
        .map_err(|e| crate::files::limit_err(name, e))?;
    if format == ImageFormat::Jpeg {
        if let Some(at) = jpeg_truncated_at(bytes) {
            return Err(decode_err(format!(
                "JPEG ends at byte {at} of {} without its end-of-image marker (truncated)",
                bytes.len()
            )));
        }
    }
    let mut r = reader();
    let mut il = image::Limits::no_limits();
    // the widest decoded pixel is 16-bit RGBA (8 bytes); the pixel check above is the real bound
    il.max_alloc = Some((w as u64 * h as u64).saturating_mul(8).max(1 << 20));
    r.limits(il);
    r.decode().map_err(|e| decode_err(e.to_string()))
}

/// Decodes an image file (PNG or JPEG) within the process's limits ([`crate::limits`]).
pub fn read_dynamic(path: &Path) -> Result<DynamicImage> {
    let limits = crate::limits();
    let bytes = crate::files::read_file_with(path, &limits)?;
    decode_image_with(path, &bytes, &limits)
}

fn wrap<P: Pixel>(path: &Path, w: u32, h: u32, data: Vec<P::Channel>) -> Result<Image<P>> {
    Image::from_vec(w as usize, h as usize, data).map_err(|source| IoError::Core {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads an 8-bit colour image (RGB; RGBA drops alpha; 8-bit grey is replicated to three channels).
pub fn read_rgb8(path: &Path) -> Result<Image<Rgb8>> {
    let img = read_dynamic(path)?;
    match img {
        DynamicImage::ImageRgb8(_)
        | DynamicImage::ImageRgba8(_)
        | DynamicImage::ImageLuma8(_)
        | DynamicImage::ImageLumaA8(_) => {
            let rgb = img.to_rgb8();
            let (w, h) = rgb.dimensions();
            wrap(path, w, h, rgb.into_raw())
        }
        other => Err(IoError::Format {
            path: path.to_path_buf(),
            expected: "8-bit RGB, RGBA or grey".into(),
            found: describe(&other),
        }),
    }
}

/// Reads an 8-bit grey image (colour input is converted to luma, as `cv2.imread(..., IMREAD_GRAYSCALE)` users expect
/// a grey image from any 8-bit file).
pub fn read_gray8(path: &Path) -> Result<Image<Gray8>> {
    let img = read_dynamic(path)?;
    match img {
        DynamicImage::ImageLuma8(g) => {
            let (w, h) = g.dimensions();
            wrap(path, w, h, g.into_raw())
        }
        DynamicImage::ImageRgb8(_) | DynamicImage::ImageRgba8(_) | DynamicImage::ImageLumaA8(_) => {
            let rgb = img.to_rgb8();
            let (w, h) = rgb.dimensions();
            Ok(wrap::<Rgb8>(path, w, h, rgb.into_raw())?.to_gray())
        }
        other => Err(IoError::Format {
            path: path.to_path_buf(),
            expected: "8-bit grey or colour".into(),
            found: describe(&other),
        }),
    }
}

/// An 8-bit image as stored: grey files stay grey (cheaper for grey-only algorithms), colour becomes RGB.
#[derive(Debug, Clone, PartialEq)]
pub enum Image8 {
    /// A grey file.
    Gray(Image<Gray8>),
    /// A colour file (RGB, or RGBA without its alpha).
    Rgb(Image<Rgb8>),
}

/// Reads an 8-bit image, keeping grey files grey (RGBA drops alpha; grey + alpha is read as grey).
pub fn read_image8(path: &Path) -> Result<Image8> {
    let img = read_dynamic(path)?;
    match img {
        DynamicImage::ImageLuma8(_) | DynamicImage::ImageLumaA8(_) => {
            let g = img.to_luma8();
            let (w, h) = g.dimensions();
            Ok(Image8::Gray(wrap(path, w, h, g.into_raw())?))
        }
        DynamicImage::ImageRgb8(_) | DynamicImage::ImageRgba8(_) => {
            let rgb = img.to_rgb8();
            let (w, h) = rgb.dimensions();
            Ok(Image8::Rgb(wrap(path, w, h, rgb.into_raw())?))
        }
        other => Err(IoError::Format {
            path: path.to_path_buf(),
            expected: "8-bit grey or colour".into(),
            found: describe(&other),
        }),
    }
}

fn read_u16_single<P: Pixel<Channel = u16>>(path: &Path) -> Result<Image<P>> {
    let img = read_dynamic(path)?;
    match img {
        DynamicImage::ImageLuma16(g) => {
            let (w, h) = g.dimensions();
            wrap(path, w, h, g.into_raw())
        }
        other => Err(IoError::Format {
            path: path.to_path_buf(),
            expected: format!("16-bit single-channel PNG ({})", P::NAME),
            found: describe(&other),
        }),
    }
}

/// Reads depth in millimetres from a 16-bit single-channel PNG (0 = no measurement).
pub fn read_depth_mm(path: &Path) -> Result<Image<DepthMm>> {
    read_u16_single(path)
}

/// Reads a 16-bit infrared image from a 16-bit single-channel PNG.
pub fn read_ir16(path: &Path) -> Result<Image<Ir16>> {
    read_u16_single(path)
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp: PathBuf = {
        let mut name = path
            .file_name()
            .map(|n| n.to_os_string())
            .unwrap_or_default();
        name.push(format!(".tmp-{}", std::process::id()));
        path.with_file_name(name)
    };
    std::fs::write(&tmp, bytes).map_err(|e| IoError::fs(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        IoError::fs(path, e)
    })
}

fn encode(path: &Path, img: DynamicImage, format: ImageFormat) -> Result<Vec<u8>> {
    let mut buf = Cursor::new(Vec::new());
    img.write_to(&mut buf, format)
        .map_err(|e| IoError::Encode {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
    Ok(buf.into_inner())
}

/// Something that can be written as PNG.
pub trait PngImage {
    /// Encodes to PNG bytes.
    fn to_png(&self) -> Result<Vec<u8>>;
}

fn buffer_err(path: &str) -> IoError {
    IoError::Encode {
        path: PathBuf::from(path),
        reason: "image buffer size mismatch".into(),
    }
}

impl PngImage for Image<Gray8> {
    fn to_png(&self) -> Result<Vec<u8>> {
        let b = image::GrayImage::from_raw(
            self.width() as u32,
            self.height() as u32,
            self.as_slice().to_vec(),
        )
        .ok_or_else(|| buffer_err("<gray8>"))?;
        encode(
            Path::new("<png>"),
            DynamicImage::ImageLuma8(b),
            ImageFormat::Png,
        )
    }
}

impl PngImage for Image<Rgb8> {
    fn to_png(&self) -> Result<Vec<u8>> {
        let b = image::RgbImage::from_raw(
            self.width() as u32,
            self.height() as u32,
            self.as_slice().to_vec(),
        )
        .ok_or_else(|| buffer_err("<rgb8>"))?;
        encode(
            Path::new("<png>"),
            DynamicImage::ImageRgb8(b),
            ImageFormat::Png,
        )
    }
}

fn u16_png<P: Pixel<Channel = u16>>(img: &Image<P>) -> Result<Vec<u8>> {
    let b = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(
        img.width() as u32,
        img.height() as u32,
        img.as_slice().to_vec(),
    )
    .ok_or_else(|| buffer_err(P::NAME))?;
    encode(
        Path::new("<png>"),
        DynamicImage::ImageLuma16(b),
        ImageFormat::Png,
    )
}

impl PngImage for Image<DepthMm> {
    fn to_png(&self) -> Result<Vec<u8>> {
        u16_png(self)
    }
}

impl PngImage for Image<Ir16> {
    fn to_png(&self) -> Result<Vec<u8>> {
        u16_png(self)
    }
}

/// Writes a PNG atomically.
pub fn write_png(path: &Path, img: &impl PngImage) -> Result<()> {
    let bytes = img.to_png().map_err(|e| match e {
        IoError::Encode { reason, .. } => IoError::Encode {
            path: path.to_path_buf(),
            reason,
        },
        other => other,
    })?;
    write_atomic(path, &bytes)
}

/// Writes an RGB image as JPEG (quality 0–100) atomically.
pub fn write_jpeg(path: &Path, img: &Image<Rgb8>, quality: u8) -> Result<()> {
    let b = image::RgbImage::from_raw(
        img.width() as u32,
        img.height() as u32,
        img.as_slice().to_vec(),
    )
    .ok_or_else(|| buffer_err("<rgb8>"))?;
    let mut buf = Vec::new();
    let enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut buf, quality.clamp(1, 100));
    DynamicImage::ImageRgb8(b)
        .write_with_encoder(enc)
        .map_err(|e| IoError::Encode {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
    write_atomic(path, &buf)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sunlit_testdata::TempDir;

    #[test]
    fn depth_png_round_trips_exactly() {
        let dir = TempDir::new("png16");
        let depth = Image::<DepthMm>::from_fn(7, 5, |x, y| (x * 9000 + y * 13) as u16);
        let p = dir.path().join("d.png");
        write_png(&p, &depth).unwrap();
        assert_eq!(read_depth_mm(&p).unwrap(), depth);
        // 16-bit data is not an 8-bit image
        let e = read_rgb8(&p).unwrap_err().to_string();
        assert!(e.contains("d.png") && e.contains("expected 8-bit"), "{e}");
    }

    #[test]
    fn eight_bit_is_not_depth() {
        let dir = TempDir::new("png8");
        let g = Image::<Gray8>::from_fn(4, 3, |x, y| (x + 10 * y) as u8);
        let p = dir.path().join("g.png");
        write_png(&p, &g).unwrap();
        assert_eq!(read_gray8(&p).unwrap(), g);
        assert_eq!(read_rgb8(&p).unwrap().as_slice()[..3], [0, 0, 0]);
        let e = read_depth_mm(&p).unwrap_err().to_string();
        assert!(
            e.contains("g.png")
                && e.contains("16-bit single-channel PNG (depth_mm)")
                && e.contains("found L8 4x3"),
            "{e}"
        );
    }

    #[test]
    fn truncated_and_garbage_files_are_errors() {
        let dir = TempDir::new("bad");
        let g = Image::<Rgb8>::from_fn(16, 16, |x, _| x as u8);
        let p = dir.path().join("c.png");
        write_png(&p, &g).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        let t = dir.path().join("truncated.png");
        std::fs::write(&t, &bytes[..bytes.len() / 2]).unwrap();
        let e = read_rgb8(&t).unwrap_err().to_string();
        assert!(
            e.contains("truncated.png") && e.contains("cannot decode"),
            "{e}"
        );
        let z = dir.path().join("zero.png");
        std::fs::write(&z, b"not an image at all").unwrap();
        assert!(read_rgb8(&z).unwrap_err().to_string().contains("zero.png"));
        let missing = dir.path().join("missing.png");
        assert!(read_depth_mm(&missing)
            .unwrap_err()
            .to_string()
            .contains("missing.png"));
    }

    #[test]
    fn jpeg_round_trip_is_close() {
        let dir = TempDir::new("jpg");
        let c = Image::<Rgb8>::from_fn(32, 16, |_, _| 128);
        let p = dir.path().join("c.jpg");
        write_jpeg(&p, &c, 95).unwrap();
        let back = read_rgb8(&p).unwrap();
        assert_eq!(back.size(), (32, 16));
        assert!(back.as_slice().iter().all(|&v| (v as i32 - 128).abs() <= 2));
    }

    /// A PNG of `w x h` whose header is real and whose pixel data is one empty IDAT: enough for the header check.
    fn png_header_only(w: u32, h: u32) -> Vec<u8> {
        let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
        let chunk = |out: &mut Vec<u8>, kind: &[u8], data: &[u8]| {
            out.extend((data.len() as u32).to_be_bytes());
            let mut c = kind.to_vec();
            c.extend_from_slice(data);
            out.extend_from_slice(&c);
            out.extend(crc32fast::hash(&c).to_be_bytes());
        };
        let mut ihdr = Vec::new();
        ihdr.extend(w.to_be_bytes());
        ihdr.extend(h.to_be_bytes());
        ihdr.extend([8, 0, 0, 0, 0]); // 8-bit grey
        chunk(&mut out, b"IHDR", &ihdr);
        chunk(
            &mut out,
            b"IDAT",
            &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01],
        );
        chunk(&mut out, b"IEND", &[]);
        out
    }

    #[test]
    fn pixel_cap_is_checked_from_the_header_before_decoding() {
        let dir = TempDir::new("pixels");
        // 13000x13000 (169 M pixels) in a few bytes: refused from its header, nothing decoded
        let p = dir.path().join("huge.png");
        std::fs::write(&p, png_header_only(13000, 13000)).unwrap();
        let e = read_gray8(&p).unwrap_err().to_string();
        assert!(
            e.contains("huge.png") && e.contains("169000000 pixels") && e.contains("--max-pixels"),
            "{e}"
        );
        // the same cap, lowered, on a real image; a raised cap lets it through
        let q = dir.path().join("small.png");
        write_png(&q, &Image::<Gray8>::filled(16, 16, 7)).unwrap();
        let bytes = std::fs::read(&q).unwrap();
        let low = Limits {
            max_pixels: 255,
            ..Limits::DEFAULT
        };
        let e = decode_image_with(&q, &bytes, &low).unwrap_err().to_string();
        assert!(e.contains("256 pixels"), "{e}");
        let ok = Limits {
            max_pixels: 256,
            ..Limits::DEFAULT
        };
        assert_eq!(decode_image_with(&q, &bytes, &ok).unwrap().width(), 16);
    }

    #[test]
    fn truncated_jpeg_is_an_error_not_a_grey_image() {
        let dir = TempDir::new("jpg-cut");
        let img = Image::<Rgb8>::from_fn(64, 48, |x, y| ((x * 37 + y * 11) % 251) as u8);
        let p = dir.path().join("c.jpg");
        write_jpeg(&p, &img, 90).unwrap();
        let full = std::fs::read(&p).unwrap();
        assert!(jpeg_truncated_at(&full).is_none());
        // trailing bytes after the end marker are not truncation
        let mut tail = full.clone();
        tail.extend_from_slice(b"trailer");
        assert!(jpeg_truncated_at(&tail).is_none());
        // cut inside the headers: the decoder itself says so
        let h = dir.path().join("head.jpg");
        std::fs::write(&h, &full[..200]).unwrap();
        assert!(read_rgb8(&h).unwrap_err().to_string().contains("head.jpg"));
        // cut inside the scan: the decoder would return a grey-filled image
        for cut in [full.len() - 2, full.len() * 2 / 3, full.len() / 2] {
            let t = dir.path().join(format!("cut{cut}.jpg"));
            std::fs::write(&t, &full[..cut]).unwrap();
            let e = read_rgb8(&t).unwrap_err().to_string();
            assert!(
                e.contains(&format!("cut{cut}.jpg")) && e.contains("truncated"),
                "{cut}: {e}"
            );
        }
    }

    #[test]
    fn real_jpegs_are_complete() {
        for rel in [
            "data/opencv-samples/messi5.jpg",
            "data/azure-kinect/color_0.jpg",
        ] {
            let Some(p) = sunlit_testdata::shared(rel) else {
                continue;
            };
            let bytes = std::fs::read(&p).unwrap();
            assert_eq!(jpeg_truncated_at(&bytes), None, "{rel}");
            assert!(read_rgb8(&p).unwrap().width() > 100);
        }
    }

    #[test]
    fn failed_write_leaves_nothing() {
        let dir = TempDir::new("atomic");
        let p = dir.path().join("no-such-dir").join("x.png");
        assert!(write_png(&p, &Image::<Gray8>::new(2, 2)).is_err());
        assert!(!p.exists());
    }
}
