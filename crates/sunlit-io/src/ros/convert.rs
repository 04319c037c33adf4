//! ROS image and camera messages ⇄ Sunlit's typed images and camera models.
//!
//! | stream | `sensor_msgs/Image` encodings read | written |
//! |---|---|---|
//! | depth | `16UC1`, `mono16` (millimetres); `32FC1` (metres → mm, rounded; NaN, ≤ 0 or > 65.535 m → 0) | `16UC1` |
//! | IR | `16UC1`, `mono16`; `32FC1` (clamped to 0..65535); `mono8` (× 257) | `16UC1` |
//! | colour | `rgb8`, `bgr8`, `rgba8`, `bgra8`, `mono8` | `rgb8` |
//!
//! `sensor_msgs/CompressedImage`: JPEG or PNG (colour; 16-bit PNG for depth and IR), including image_transport's
//! `compressedDepth` PNG (its 12-byte config header is skipped). Big-endian 16-bit data and padded rows (`step`)
//! are handled; any size mismatch is an error naming the field.

use super::msgs::{
    CameraInfoMsg, CompressedImageMsg, Header, ImageMsg, PointCloud2Msg, PointField, Roi,
};
use crate::IoError;
use sunlit_camera::formats::ros::CameraInfo;
use sunlit_camera::{CameraModel, Distortion, Intrinsics};
use sunlit_core::{DepthMm, Image, Ir16, Rgb8};
use sunlit_register::PointCloud;

fn msg_err(ty: &str, field: &str, reason: String) -> IoError {
    super::wire::msg_error(ty, field, reason)
}

fn img_err(field: &str, reason: String) -> IoError {
    msg_err(ImageMsg::TYPE, field, reason)
}

/// Rows of `bpp`-byte pixels, checked against `step` and the data length.
fn rows<'m>(m: &'m ImageMsg, bpp: usize) -> Result<impl Iterator<Item = &'m [u8]>, IoError> {
    let (w, h, step) = (m.width as usize, m.height as usize, m.step as usize);
    if w == 0 || h == 0 {
        return Err(img_err("width", format!("empty image {w}x{h}")));
    }
    crate::limits()
        .check(sunlit_core::Limit::Pixels, w as u64 * h as u64)
        .map_err(|e| img_err("width", e.to_string()))?;
    let row = w
        .checked_mul(bpp)
        .ok_or_else(|| img_err("width", format!("{w} overflows")))?;
    if step < row {
        return Err(img_err(
            "step",
            format!(
                "{step} bytes per row, {row} needed for {w} pixels of `{}`",
                m.encoding
            ),
        ));
    }
    let need = step
        .checked_mul(h - 1)
        .and_then(|v| v.checked_add(row))
        .ok_or_else(|| img_err("height", format!("{h} rows overflow")))?;
    if m.data.len() < need {
        return Err(img_err(
            "data",
            format!(
                "{} bytes for a {w}x{h} `{}` image with step {step} ({need} needed)",
                m.data.len(),
                m.encoding
            ),
        ));
    }
    Ok((0..h).map(move |y| &m.data[y * step..y * step + row]))
}

fn u16_image<P: sunlit_core::Pixel<Channel = u16>>(m: &ImageMsg) -> Result<Image<P>, IoError> {
    // rows() checks the sizes against the data first: nothing is allocated for sizes the message cannot hold
    let rows = rows(m, 2)?;
    let mut v = Vec::with_capacity(m.width as usize * m.height as usize);
    for r in rows {
        if m.is_bigendian {
            v.extend(r.chunks_exact(2).map(|c| u16::from_be_bytes([c[0], c[1]])));
        } else {
            v.extend(r.chunks_exact(2).map(|c| u16::from_le_bytes([c[0], c[1]])));
        }
    }
    Image::from_vec(m.width as usize, m.height as usize, v)
        .map_err(|e| img_err("data", e.to_string()))
}

fn f32_values(m: &ImageMsg) -> Result<Vec<f32>, IoError> {
    let rows = rows(m, 4)?;
    let mut v = Vec::with_capacity(m.width as usize * m.height as usize);
    for r in rows {
        v.extend(r.chunks_exact(4).map(|c| {
            let b = [c[0], c[1], c[2], c[3]];
            if m.is_bigendian {
                f32::from_be_bytes(b)
            } else {
                f32::from_le_bytes(b)
            }
        }));
    }
    Ok(v)
}

fn unknown(m: &ImageMsg, what: &str, known: &str) -> IoError {
    img_err(
        "encoding",
        format!("`{}` is not a {what} encoding ({known})", m.encoding),
    )
}

/// A depth image from a `sensor_msgs/Image`.
pub fn depth_from_image(m: &ImageMsg) -> Result<Image<DepthMm>, IoError> {
    match m.encoding.as_str() {
        "16UC1" | "mono16" => u16_image(m),
        "32FC1" => {
            let v = f32_values(m)?
                .into_iter()
                .map(|z| {
                    let mm = (z as f64 * 1000.0).round();
                    if mm.is_finite() && mm > 0.0 && mm <= u16::MAX as f64 {
                        mm as u16
                    } else {
                        0
                    }
                })
                .collect();
            Image::from_vec(m.width as usize, m.height as usize, v)
                .map_err(|e| img_err("data", e.to_string()))
        }
        _ => Err(unknown(m, "depth", "16UC1, mono16, 32FC1")),
    }
}

/// An IR image from a `sensor_msgs/Image`.
pub fn ir_from_image(m: &ImageMsg) -> Result<Image<Ir16>, IoError> {
    match m.encoding.as_str() {
        "16UC1" | "mono16" => u16_image(m),
        "32FC1" => {
            let v = f32_values(m)?
                .into_iter()
                .map(|x| {
                    if x.is_finite() {
                        x.round().clamp(0.0, 65535.0) as u16
                    } else {
                        0
                    }
                })
                .collect();
            Image::from_vec(m.width as usize, m.height as usize, v)
                .map_err(|e| img_err("data", e.to_string()))
        }
        "mono8" | "8UC1" => {
            let rows = rows(m, 1)?;
            let mut v = Vec::with_capacity(m.width as usize * m.height as usize);
            for r in rows {
                v.extend(r.iter().map(|&b| b as u16 * 257));
            }
            Image::from_vec(m.width as usize, m.height as usize, v)
                .map_err(|e| img_err("data", e.to_string()))
        }
        _ => Err(unknown(m, "IR", "16UC1, mono16, 32FC1, mono8")),
    }
}

/// A colour image from a `sensor_msgs/Image`.
pub fn color_from_image(m: &ImageMsg) -> Result<Image<Rgb8>, IoError> {
    let (bpp, order): (usize, [usize; 3]) = match m.encoding.as_str() {
        "rgb8" | "8UC3" => (3, [0, 1, 2]),
        "bgr8" => (3, [2, 1, 0]),
        "rgba8" | "8UC4" => (4, [0, 1, 2]),
        "bgra8" => (4, [2, 1, 0]),
        "mono8" | "8UC1" => (1, [0, 0, 0]),
        _ => return Err(unknown(m, "colour", "rgb8, bgr8, rgba8, bgra8, mono8")),
    };
    let rows = rows(m, bpp)?;
    let mut v = Vec::with_capacity(m.width as usize * m.height as usize * 3);
    for r in rows {
        if bpp == 3 && order == [0, 1, 2] {
            v.extend_from_slice(r);
        } else {
            for px in r.chunks_exact(bpp) {
                v.extend_from_slice(&[px[order[0]], px[order[1]], px[order[2]]]);
            }
        }
    }
    Image::from_vec(m.width as usize, m.height as usize, v)
        .map_err(|e| img_err("data", e.to_string()))
}

/// A 16-bit image as a `16UC1` message.
pub fn image_from_u16<P: sunlit_core::Pixel<Channel = u16>>(
    img: &Image<P>,
    header: Header,
) -> ImageMsg<'static> {
    let mut data = Vec::with_capacity(img.len() * 2);
    for v in img.as_slice() {
        data.extend_from_slice(&v.to_le_bytes());
    }
    ImageMsg {
        header,
        height: img.height() as u32,
        width: img.width() as u32,
        encoding: "16UC1".into(),
        is_bigendian: false,
        step: img.width() as u32 * 2,
        data: data.into(),
    }
}

/// A colour image as an `rgb8` message.
pub fn image_from_rgb(img: &Image<Rgb8>, header: Header) -> ImageMsg<'static> {
    ImageMsg {
        header,
        height: img.height() as u32,
        width: img.width() as u32,
        encoding: "rgb8".into(),
        is_bigendian: false,
        step: img.width() as u32 * 3,
        data: img.as_slice().to_vec().into(),
    }
}

/// A point cloud as an unorganised `PointCloud2` (height 1, every point finite, so `is_dense`): `x y z` float32 in
/// metres, plus `rgb` when the cloud has colours — a float32 whose bits are `0x00RRGGBB` (PCL's and rviz's packing;
/// the top byte 0 keeps the float finite), 16 bytes a point.
pub fn point_cloud2_msg(cloud: &PointCloud, header: Header) -> PointCloud2Msg<'static> {
    let f = |name: &str, offset: u32| PointField {
        name: name.into(),
        offset,
        datatype: PointField::FLOAT32,
        count: 1,
    };
    let mut fields = vec![f("x", 0), f("y", 4), f("z", 8)];
    let colors = cloud
        .colors
        .as_deref()
        .filter(|c| c.len() == cloud.points.len());
    if colors.is_some() {
        fields.push(f("rgb", 12));
    }
    let step = if colors.is_some() { 16 } else { 12 };
    let mut data = Vec::with_capacity(cloud.points.len() * step);
    for (i, p) in cloud.points.iter().enumerate() {
        for v in p {
            data.extend_from_slice(&v.to_le_bytes());
        }
        if let Some(c) = colors {
            let [r, g, b] = c[i];
            data.extend_from_slice(
                &(((r as u32) << 16) | ((g as u32) << 8) | b as u32).to_le_bytes(),
            );
        }
    }
    PointCloud2Msg {
        header,
        height: 1,
        width: cloud.points.len() as u32,
        fields,
        is_bigendian: false,
        point_step: step as u32,
        row_step: (step * cloud.points.len()) as u32,
        data: data.into(),
        is_dense: true,
    }
}

fn payload<'m>(m: &'m CompressedImageMsg) -> &'m [u8] {
    // image_transport's compressedDepth prefixes a 12-byte config header (format + depth quantisation)
    if m.format.contains("compressedDepth") && m.data.len() > 12 && !m.data.starts_with(b"\x89PNG")
    {
        &m.data[12..]
    } else {
        &m.data
    }
}

fn decode_compressed(m: &CompressedImageMsg) -> Result<image::DynamicImage, IoError> {
    let f = m.format.to_ascii_lowercase();
    if !(f.contains("jpeg") || f.contains("jpg") || f.contains("png")) {
        return Err(msg_err(
            CompressedImageMsg::TYPE,
            "format",
            format!("`{}` is neither JPEG nor PNG", m.format),
        ));
    }
    // the same decoder as image files: pixel limit from the header, truncated JPEG refused
    crate::image_io::decode_image_with(
        std::path::Path::new(&m.format),
        payload(m),
        &crate::limits(),
    )
    .map_err(|e| {
        let reason = match e {
            IoError::Decode { reason, .. } => reason,
            IoError::Limit { source, .. } => source.to_string(),
            other => other.to_string(),
        };
        msg_err(
            CompressedImageMsg::TYPE,
            "data",
            format!("cannot decode `{}`: {reason}", m.format),
        )
    })
}

/// A colour image from a `sensor_msgs/CompressedImage` (JPEG or PNG).
pub fn color_from_compressed(m: &CompressedImageMsg) -> Result<Image<Rgb8>, IoError> {
    let img = decode_compressed(m)?.to_rgb8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    Image::from_vec(w, h, img.into_raw())
        .map_err(|e| msg_err(CompressedImageMsg::TYPE, "data", e.to_string()))
}

fn u16_from_compressed<P: sunlit_core::Pixel<Channel = u16>>(
    m: &CompressedImageMsg,
) -> Result<Image<P>, IoError> {
    let img = decode_compressed(m)?;
    if !matches!(img, image::DynamicImage::ImageLuma16(_)) {
        return Err(msg_err(
            CompressedImageMsg::TYPE,
            "data",
            format!(
                "`{}` holds {:?}, a 16-bit grey PNG is needed",
                m.format,
                img.color()
            ),
        ));
    }
    let img = img.to_luma16();
    let (w, h) = (img.width() as usize, img.height() as usize);
    Image::from_vec(w, h, img.into_raw())
        .map_err(|e| msg_err(CompressedImageMsg::TYPE, "data", e.to_string()))
}

/// A depth image from a 16-bit PNG `CompressedImage` (e.g. `compressedDepth`).
pub fn depth_from_compressed(m: &CompressedImageMsg) -> Result<Image<DepthMm>, IoError> {
    u16_from_compressed(m)
}

/// An IR image from a 16-bit PNG `CompressedImage`.
pub fn ir_from_compressed(m: &CompressedImageMsg) -> Result<Image<Ir16>, IoError> {
    u16_from_compressed(m)
}

/// A camera model (and the rest of the message's calibration) from a `CameraInfo` message. Distortion models:
/// `plumb_bob` (4 or 5 coefficients, or none) and `rational_polynomial` with k4..k6 = 0.
pub fn camera_info_from_msg(m: &CameraInfoMsg) -> Result<CameraInfo, IoError> {
    let e = |field: &str, reason: String| msg_err(CameraInfoMsg::TYPE, field, reason);
    let k = &m.k;
    if k[1] != 0.0 || k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0 {
        return Err(e(
            "k",
            format!("{k:?} is not a pinhole camera matrix [fx 0 cx; 0 fy cy; 0 0 1]"),
        ));
    }
    let intrinsics = Intrinsics::new(m.width as usize, m.height as usize, k[0], k[4], k[2], k[5])
        .map_err(|x| e("k", x.to_string()))?;
    let model = m.distortion_model.as_str();
    let distortion = match (model, m.d.len()) {
        (_, 0) if matches!(model, "" | "plumb_bob" | "rational_polynomial") => {
            Distortion::default()
        }
        ("plumb_bob" | "", 4 | 5) | ("rational_polynomial", 5 | 8) => {
            Distortion::from_coeffs(&m.d, "d").map_err(|x| e("d", x.to_string()))?
        }
        ("plumb_bob" | "rational_polynomial" | "", n) => {
            return Err(e(
                "d",
                format!("{n} coefficients for distortion model `{model}`"),
            ))
        }
        (other, _) => {
            return Err(e(
                "distortion_model",
                format!("`{other}` is not supported (plumb_bob, rational_polynomial)"),
            ))
        }
    };
    let model = CameraModel::new(intrinsics, distortion);
    model.check_plausible().map_err(|x| match &x {
        sunlit_camera::CameraError::InvalidParameter { field, .. }
            if field.starts_with('k') || field.starts_with('p') =>
        {
            e("d", x.to_string())
        }
        _ => e("k", x.to_string()),
    })?;
    let r = &m.r;
    let p = &m.p;
    let all_zero = |v: &[f64]| v.iter().all(|x| *x == 0.0);
    Ok(CameraInfo {
        camera_name: m.header.frame_id.clone(),
        model,
        // an uncalibrated publisher leaves R and P zero
        rectification: if all_zero(r) {
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        } else {
            [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]]
        },
        projection: if all_zero(p) {
            [
                [k[0], 0.0, k[2], 0.0],
                [0.0, k[4], k[5], 0.0],
                [0.0, 0.0, 1.0, 0.0],
            ]
        } else {
            [
                [p[0], p[1], p[2], p[3]],
                [p[4], p[5], p[6], p[7]],
                [p[8], p[9], p[10], p[11]],
            ]
        },
    })
}

/// The `CameraInfo` message of a monocular camera (R = identity, P = [K | 0]).
pub fn camera_info_msg(camera: &CameraModel, header: Header) -> CameraInfoMsg {
    let k = &camera.intrinsics;
    CameraInfoMsg {
        header,
        height: k.height as u32,
        width: k.width as u32,
        distortion_model: "plumb_bob".into(),
        d: camera.distortion.coeffs().to_vec(),
        k: [k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [
            k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0,
        ],
        binning_x: 0,
        binning_y: 0,
        roi: Roi::default(),
    }
}

/// Checks that an image has the size its `CameraInfo` says.
pub fn check_info_size(
    info: &CameraInfoMsg,
    what: &str,
    size: (usize, usize),
) -> Result<(), IoError> {
    if (info.width as usize, info.height as usize) != size {
        return Err(msg_err(
            CameraInfoMsg::TYPE,
            "width",
            format!(
                "CameraInfo says {}x{} but the {what} images are {}x{}",
                info.width, info.height, size.0, size.1
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::Time;

    fn hdr() -> Header {
        Header {
            stamp: Time::from_ns(5),
            frame_id: "f".into(),
            seq: 0,
        }
    }

    #[test]
    fn sixteen_bit_round_trips_and_honours_endianness_and_step() {
        let d = Image::<DepthMm>::from_fn(5, 3, |x, y| (x * 1000 + y) as u16);
        let m = image_from_u16(&d, hdr());
        assert_eq!(depth_from_image(&m).unwrap(), d);
        // big-endian with two bytes of padding per row
        let mut data = Vec::new();
        for y in 0..3 {
            for x in 0..5 {
                data.extend_from_slice(&((x * 1000 + y) as u16).to_be_bytes());
            }
            data.extend_from_slice(&[9, 9]);
        }
        let be = ImageMsg {
            is_bigendian: true,
            step: 12,
            data: data.into(),
            encoding: "mono16".into(),
            ..m.clone()
        };
        assert_eq!(depth_from_image(&be).unwrap(), d);
    }

    #[test]
    fn float_depth_becomes_millimetres() {
        let vals = [1.2345f32, f32::NAN, -1.0, 70.0];
        let data: Vec<u8> = vals.iter().flat_map(|v| v.to_le_bytes()).collect();
        let m = ImageMsg {
            header: hdr(),
            height: 1,
            width: 4,
            encoding: "32FC1".into(),
            is_bigendian: false,
            step: 16,
            data: data.into(),
        };
        assert_eq!(depth_from_image(&m).unwrap().as_slice(), &[1235, 0, 0, 0]);
    }

    #[test]
    fn colour_orders_and_bad_images() {
        let m = ImageMsg {
            header: hdr(),
            height: 1,
            width: 2,
            encoding: "bgr8".into(),
            is_bigendian: false,
            step: 6,
            data: vec![1, 2, 3, 4, 5, 6].into(),
        };
        assert_eq!(
            color_from_image(&m).unwrap().as_slice(),
            &[3, 2, 1, 6, 5, 4]
        );
        let e = color_from_image(&ImageMsg {
            encoding: "yuv422".into(),
            ..m.clone()
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("encoding") && e.contains("yuv422"), "{e}");
        let e = color_from_image(&ImageMsg {
            width: 3,
            ..m.clone()
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("step"), "{e}");
        let e = color_from_image(&ImageMsg {
            height: 2,
            ..m.clone()
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("data"), "{e}");
        assert!(depth_from_image(&m).is_err());
        assert!(color_from_image(&ImageMsg {
            width: u32::MAX,
            step: u32::MAX,
            ..m
        })
        .is_err());
    }

    #[test]
    fn compressed_png_and_jpeg() {
        let mut png = Vec::new();
        let g =
            image::ImageBuffer::<image::Luma<u16>, _>::from_raw(2, 1, vec![500u16, 60000]).unwrap();
        image::DynamicImage::ImageLuma16(g)
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        let m = CompressedImageMsg {
            header: hdr(),
            format: "16UC1; png compressed".into(),
            data: png.into(),
        };
        assert_eq!(depth_from_compressed(&m).unwrap().as_slice(), &[500, 60000]);
        // an 8-bit picture is not depth
        let mut jpg = Vec::new();
        image::DynamicImage::new_rgb8(8, 8)
            .write_to(
                &mut std::io::Cursor::new(&mut jpg),
                image::ImageFormat::Jpeg,
            )
            .unwrap();
        let j = CompressedImageMsg {
            format: "jpeg".into(),
            data: jpg.into(),
            ..m.clone()
        };
        assert_eq!(color_from_compressed(&j).unwrap().size(), (8, 8));
        assert!(depth_from_compressed(&j).is_err());
        let bad = CompressedImageMsg {
            format: "theora".into(),
            ..j
        };
        assert!(color_from_compressed(&bad)
            .unwrap_err()
            .to_string()
            .contains("theora"));
    }

    #[test]
    fn camera_info_round_trips_through_the_model() {
        let cam = CameraModel::new(
            Intrinsics::new(512, 424, 365.1, 365.2, 256.5, 212.5).unwrap(),
            Distortion::from_coeffs(&[0.1, -0.2, 0.001, 0.002, 0.05], "d").unwrap(),
        );
        let m = camera_info_msg(&cam, hdr());
        assert_eq!(camera_info_from_msg(&m).unwrap().model, cam);
        let bad = CameraInfoMsg {
            distortion_model: "equidistant".into(),
            ..m.clone()
        };
        assert!(camera_info_from_msg(&bad)
            .unwrap_err()
            .to_string()
            .contains("equidistant"));
        assert!(check_info_size(&m, "depth", (640, 480)).is_err());
        assert!(check_info_size(&m, "depth", (512, 424)).is_ok());
    }

    #[test]
    fn point_cloud2_packs_xyz_and_rgb() {
        let c = PointCloud {
            points: vec![[0.5, -1.0, 2.0], [0.0, 0.0, 1.25]],
            colors: Some(vec![[255, 128, 1], [0, 0, 0]]),
        };
        let m = point_cloud2_msg(&c, hdr());
        assert_eq!(
            (m.height, m.width, m.point_step, m.row_step),
            (1, 2, 16, 32)
        );
        let names: Vec<(&str, u32, u8, u32)> = m
            .fields
            .iter()
            .map(|f| (f.name.as_str(), f.offset, f.datatype, f.count))
            .collect();
        assert_eq!(
            names,
            [
                ("x", 0, 7, 1),
                ("y", 4, 7, 1),
                ("z", 8, 7, 1),
                ("rgb", 12, 7, 1)
            ]
        );
        assert!(m.is_dense && !m.is_bigendian);
        let mut want = Vec::new();
        for v in [0.5f32, -1.0, 2.0] {
            want.extend(v.to_le_bytes());
        }
        want.extend([1, 128, 255, 0]); // 0x00FF8001 little-endian: b, g, r, 0
        for v in [0.0f32, 0.0, 1.25] {
            want.extend(v.to_le_bytes());
        }
        want.extend([0, 0, 0, 0]);
        assert_eq!(&m.data[..], &want[..]);
        // readers that take `rgb` as a float (PCL) must not see a NaN: the written field, read back as one
        let rgb = f32::from_le_bytes([m.data[12], m.data[13], m.data[14], m.data[15]]);
        assert!(rgb.is_finite() && rgb.to_bits() == 0x00FF_8001, "{rgb}");
        // without colours: x y z only
        let m = point_cloud2_msg(
            &PointCloud {
                points: c.points,
                colors: None,
            },
            hdr(),
        );
        assert_eq!((m.fields.len(), m.point_step, m.data.len()), (3, 12, 24));
    }
}
