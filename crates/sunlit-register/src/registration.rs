//! Depth → colour registration with precomputed ray tables, z-buffer, patch rasterisation and upsampling.

use rayon::prelude::*;
use sunlit_camera::{CameraModel, RgbdCalibration};
use sunlit_core::{DepthMm, Gray8, Image, Ir16, Rgb8};

use crate::error::option;
use crate::spec::{Occlusion, RegisterSpec, Upsample};
use crate::{RegisterError, Result};

/// Float type of the projection: f64 costs little here (the loop is scalar) and keeps the rounding to the target
/// pixel in step with OpenCV's double-precision transform.
type F = f64;

/// Z-buffer cells hold the bits of 1/z (positive floats order like their bits, so the nearest surface is the
/// largest key: no division per rasterised pixel, one per output pixel in [`decode`]). Empty cell: 0.
const EMPTY: u32 = 0;
/// Low bit of a key: set for a surface patch; clear for a patch across a depth edge, which hides what lies
/// behind it but has no depth of its own. At equal depth the surface wins.
const SURFACE: u32 = 1;

#[inline(always)]
fn surface_key(iz: f32) -> u32 {
    iz.to_bits() | SURFACE
}
#[inline(always)]
fn occluder_key(iz: f32) -> u32 {
    iz.to_bits() & !SURFACE
}
/// 1/z of a non-empty key.
#[inline(always)]
fn key_iz(c: u32) -> f32 {
    f32::from_bits(c & !SURFACE)
}
/// Patches whose bounding box exceeds this many colour pixels are skipped (degenerate or wrapping geometry).
const MAX_PATCH_PIXELS: usize = 1 << 14;

/// A depth pixel projected into the colour image: pixel `(u, v)` and depth `z` (metres, colour frame); `z = 0` when
/// the pixel has no measurement or does not land in front of the colour camera.
#[derive(Debug, Clone, Copy, Default)]
struct Proj {
    u: F,
    v: F,
    z: F,
    /// Depth in the depth camera's frame (metres).
    zd: F,
}

/// Projection of depth-camera points given as (rotated ray, depth) into the colour image.
#[derive(Debug, Clone, Copy)]
struct Projector {
    k: [F; 4],
    t: [F; 3],
    dist: Option<[F; 5]>,
    r2_max: F,
}

impl Projector {
    #[inline(always)]
    fn project(&self, a: &[F; 3], zd: F) -> Proj {
        let [fx, fy, cx, cy] = self.k;
        let [tx, ty, tz] = self.t;
        let pz = a[2] * zd + tz;
        if zd.is_nan() || zd <= 0.0 || pz.is_nan() || pz <= 0.0 {
            return Proj::default();
        }
        let inv = 1.0 / pz;
        let x = (a[0] * zd + tx) * inv;
        let y = (a[1] * zd + ty) * inv;
        let (xd, yd) = match &self.dist {
            None => (x, y),
            Some(d) => {
                if x * x + y * y > self.r2_max {
                    return Proj::default();
                }
                distort(d, x, y)
            }
        };
        Proj {
            u: fx * xd + cx,
            v: fy * yd + cy,
            z: pz,
            zd,
        }
    }
}

/// The projection of a whole frame, branch-free so the compiler can keep the pipeline full (and vectorise).
#[inline(always)]
fn project_all_body(pr: &Projector, shift: F, proj: &mut [Proj], depth: &[u16], rays: &[[F; 3]]) {
    let [fx, fy, cx, cy] = pr.k;
    let [tx, ty, tz] = pr.t;
    let d = pr.dist.unwrap_or([0.0; 5]);
    let r2_max = if pr.dist.is_some() {
        pr.r2_max
    } else {
        F::INFINITY
    };
    for ((p, &raw), a) in proj.iter_mut().zip(depth).zip(rays) {
        let zd = (raw as F + shift) * 0.001;
        let pz = a[2] * zd + tz;
        let inv = 1.0 / pz;
        let x = (a[0] * zd + tx) * inv;
        let y = (a[1] * zd + ty) * inv;
        let (xd, yd) = distort(&d, x, y);
        let ok = (raw != 0) & (zd > 0.0) & (pz > 0.0) & (x * x + y * y <= r2_max);
        *p = if ok {
            Proj {
                u: fx * xd + cx,
                v: fy * yd + cy,
                z: pz,
                zd,
            }
        } else {
            Proj::default()
        };
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn project_all_avx2(
    pr: &Projector,
    shift: F,
    proj: &mut [Proj],
    depth: &[u16],
    rays: &[[F; 3]],
) {
    project_all_body(pr, shift, proj, depth, rays)
}

/// Colour pixels seen by a depth pixel, and whether the colour camera sees it there.
///
/// Produced by [`Registration::color_on_depth`].
#[derive(Debug, Clone, PartialEq)]
pub struct ColorOnDepth {
    /// Colour sampled (bilinearly) at each depth pixel's projection; black where not valid.
    pub color: Image<Rgb8>,
    /// 255 where the depth pixel is measured, projects inside the colour image and is not hidden from the colour
    /// camera by a nearer surface; 0 otherwise.
    pub valid: Image<Gray8>,
}

/// Registration between the depth (ToF) camera and the colour camera of one rig.
///
/// Built once per calibration (it precomputes, for every depth pixel, the undistorted ray rotated into the colour
/// frame), then applied per frame. A frame's depth point at raw value `d` is `z = (d + depth_shift_mm) / 1000` along
/// that ray, so its colour-frame position is `z·a + t` and its colour pixel is the distorted projection of
/// `(z·a + t) / (z·a_z + t_z)`: no matrix product per pixel.
///
/// Conventions are OpenCV's: pixel centres at integer coordinates, target pixel rounded to nearest, depth
/// written as `(u16)(z·1000 + 0.5)`.
///
/// ```
/// use sunlit_camera::{CameraModel, Distortion, Intrinsics, RgbdCalibration, RigidTransform};
/// use sunlit_core::{DepthMm, Image};
/// use sunlit_register::{Registration, RegisterSpec, Upsample};
///
/// let depth_cam = CameraModel::new(Intrinsics::new(64, 48, 50.0, 50.0, 31.5, 23.5).unwrap(), Distortion::default());
/// let color_cam = CameraModel::new(Intrinsics::new(128, 96, 100.0, 100.0, 63.5, 47.5).unwrap(), Distortion::default());
/// let calib = RgbdCalibration {
///     color: color_cam,
///     depth: depth_cam,
///     color_from_depth: RigidTransform::from_translation([-0.05, 0.0, 0.0]),
///     depth_shift_mm: 0.0,
/// };
/// let mut reg = Registration::new(&calib, RegisterSpec::with_upsample(Upsample::Bilinear)).unwrap();
/// let depth = Image::<DepthMm>::filled(64, 48, 2000);
/// let on_color = reg.depth_to_color(&depth, None).unwrap();
/// assert_eq!(on_color.size(), (128, 96));
/// assert_eq!(on_color.get(64, 48), Some(2000));
/// // a depth image of the wrong size is an error, not a panic
/// assert!(reg.depth_to_color(&Image::<DepthMm>::new(10, 10), None).is_err());
/// ```
#[derive(Debug, Clone)]
pub struct Registration {
    calib: RgbdCalibration,
    spec: RegisterSpec,
    dw: usize,
    dh: usize,
    cw: usize,
    ch: usize,
    /// Per depth pixel: `R · (x, y, 1)` with `(x, y)` the undistorted normalised ray.
    rays: Vec<[F; 3]>,
    /// Per depth pixel: the undistorted normalised ray `(x, y)` (point clouds, in the depth frame).
    plain_rays: Vec<[f32; 2]>,
    t: [F; 3],
    k: [F; 4],
    dist: Option<[F; 5]>,
    /// Points with a squared normalised radius beyond this are outside the colour image; not distorting them keeps
    /// the distortion polynomial from folding far-away points back into the image.
    r2_max: F,
    shift_mm: f32,
    proj: Vec<Proj>,
    zbuf: Vec<u32>,
    /// Per colour pixel undistorted rays, built on first use by [`Registration::ir_on_color`].
    color_rays: Option<Vec<[f32; 2]>>,
}

/// Checks every field of a calibration (its fields are public, so they may not have gone through the validating
/// constructors): the one set of rules, `RgbdCalibration::validate`.
pub(crate) fn validate_calibration(calib: &RgbdCalibration) -> Result<()> {
    Ok(calib.validate()?)
}

/// Largest squared undistorted radius over the border of a camera's image.
fn border_r2(cam: &CameraModel) -> f64 {
    let (w, h) = (cam.width() as f64, cam.height() as f64);
    let mut m: f64 = 0.0;
    let n = 64;
    for i in 0..=n {
        let s = i as f64 / n as f64;
        for (u, v) in [
            (s * w - 0.5, -0.5),
            (s * w - 0.5, h - 0.5),
            (-0.5, s * h - 0.5),
            (w - 0.5, s * h - 0.5),
        ] {
            let (x, y) = cam.ray(u, v);
            m = m.max(x * x + y * y);
        }
    }
    m
}

#[inline(always)]
fn distort(d: &[F; 5], x: F, y: F) -> (F, F) {
    let [k1, k2, p1, p2, k3] = *d;
    let r2 = x * x + y * y;
    let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    let xy2 = 2.0 * x * y;
    (
        x * radial + p1 * xy2 + p2 * (r2 + 2.0 * x * x),
        y * radial + p1 * (r2 + 2.0 * y * y) + p2 * xy2,
    )
}

impl Registration {
    /// Validates the calibration and precomputes the ray tables (about 5 MB for a 512x424 depth camera).
    pub fn new(calib: &RgbdCalibration, spec: RegisterSpec) -> Result<Self> {
        validate_calibration(calib)?;
        let (dw, dh) = (calib.depth.width(), calib.depth.height());
        let (cw, ch) = (calib.color.width(), calib.color.height());
        let n = dw
            .checked_mul(dh)
            .ok_or_else(|| option("depth size", "overflows"))?;
        let nc = cw
            .checked_mul(ch)
            .ok_or_else(|| option("color size", "overflows"))?;
        if n > (1 << 26) || nc > (1 << 28) {
            return Err(option(
                "image size",
                "camera images larger than 64 Mpx (depth) / 256 Mpx (colour)",
            ));
        }
        let r = calib.color_from_depth.rotation();
        let mut rays = Vec::with_capacity(n);
        let mut plain_rays = Vec::with_capacity(n);
        for v in 0..dh {
            for u in 0..dw {
                let (x, y) = calib.depth.ray(u as f64, v as f64);
                plain_rays.push([x as f32, y as f32]);
                let a = [
                    r[0][0] * x + r[0][1] * y + r[0][2],
                    r[1][0] * x + r[1][1] * y + r[1][2],
                    r[2][0] * x + r[2][1] * y + r[2][2],
                ];
                rays.push(a);
            }
        }
        let t = calib.color_from_depth.translation();
        let k = &calib.color.intrinsics;
        let d = calib.color.distortion;
        let dist = (!d.is_zero()).then(|| d.coeffs());
        // Margin beyond the border so points just outside still round into the edge pixels correctly.
        let r2_max = border_r2(&calib.color) * 1.21;
        Ok(Self {
            calib: *calib,
            spec,
            dw,
            dh,
            cw,
            ch,
            rays,
            plain_rays,
            t: *t,
            k: [k.fx, k.fy, k.cx, k.cy],
            dist,
            r2_max,
            shift_mm: calib.depth_shift_mm as f32,
            proj: vec![Proj::default(); n],
            zbuf: Vec::new(),
            color_rays: None,
        })
    }

    /// The rig this registration was built for.
    pub fn calibration(&self) -> &RgbdCalibration {
        &self.calib
    }
    /// The options it registers with.
    pub fn spec(&self) -> &RegisterSpec {
        &self.spec
    }
    /// `(width, height)` of the depth grid.
    pub fn depth_size(&self) -> (usize, usize) {
        (self.dw, self.dh)
    }
    /// `(width, height)` of the colour grid.
    pub fn color_size(&self) -> (usize, usize) {
        (self.cw, self.ch)
    }
    pub(crate) fn plain_rays(&self) -> &[[f32; 2]] {
        &self.plain_rays
    }
    pub(crate) fn shift_mm(&self) -> f32 {
        self.shift_mm
    }

    fn check_depth(&self, depth: &Image<DepthMm>) -> Result<()> {
        self.calib.depth.intrinsics.check_image_size(
            "depth image",
            depth.width(),
            depth.height(),
        )?;
        Ok(())
    }

    /// Registered depth at colour resolution (mm, 0 = none), using the spec's upsampling mode. `color` is needed
    /// for [`Upsample::JointBilateral`] and ignored otherwise.
    pub fn depth_to_color(
        &mut self,
        depth: &Image<DepthMm>,
        color: Option<&Image<Rgb8>>,
    ) -> Result<Image<DepthMm>> {
        let mut out = Image::<DepthMm>::new(self.cw, self.ch);
        self.depth_to_color_into(depth, color, &mut out)?;
        Ok(out)
    }

    /// As [`Registration::depth_to_color`], writing into `out` (colour-sized), which avoids a 4 MB allocation per
    /// frame.
    pub fn depth_to_color_into(
        &mut self,
        depth: &Image<DepthMm>,
        color: Option<&Image<Rgb8>>,
        out: &mut Image<DepthMm>,
    ) -> Result<()> {
        self.check_depth(depth)?;
        out.check_size("registered depth output", self.cw, self.ch)?;
        let guide = match (self.spec.upsample(), color) {
            (Upsample::JointBilateral, None) => return Err(RegisterError::MissingGuide),
            (_, Some(c)) => {
                self.calib.color.intrinsics.check_image_size(
                    "color image",
                    c.width(),
                    c.height(),
                )?;
                Some(c)
            }
            (_, None) => None,
        };
        self.project_all(depth.as_slice());
        let o = self.spec.opts;
        match o.upsample {
            Upsample::None => {
                let buf = out.as_mut_slice();
                buf.fill(0);
                match o.occlusion {
                    Occlusion::PixelZBuffer => self.splat_zbuffer(buf),
                    Occlusion::Footprint => {
                        self.rasterize(false);
                        self.splat_visible(buf);
                    }
                }
            }
            Upsample::Nearest | Upsample::Bilinear => {
                self.rasterize(o.upsample == Upsample::Nearest);
                decode(&self.zbuf, out.as_mut_slice());
            }
            Upsample::JointBilateral => {
                self.rasterize(false);
                decode(&self.zbuf, out.as_mut_slice());
                if let Some(g) = guide {
                    crate::jbu::fill_holes(out, g, &self.spec)?;
                }
            }
        }
        Ok(())
    }

    fn projector(&self) -> Projector {
        Projector {
            k: self.k,
            t: self.t,
            dist: self.dist,
            r2_max: self.r2_max,
        }
    }

    /// Projects every depth pixel into the colour image.
    fn project_all(&mut self, depth: &[u16]) {
        let pr = self.projector();
        let shift = self.shift_mm as F;
        // Single-threaded on purpose: it is memory-light and fast; callers may run frames in parallel.
        #[cfg(target_arch = "x86_64")]
        if sunlit_core::simd::has_avx2() {
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { project_all_avx2(&pr, shift, &mut self.proj, depth, &self.rays) };
            return;
        }
        project_all_body(&pr, shift, &mut self.proj, depth, &self.rays);
    }

    /// Nearest colour pixel of a projection, if inside the image.
    #[inline(always)]
    fn target(&self, p: &Proj) -> Option<usize> {
        let iu = round_even(p.u);
        let iv = round_even(p.v);
        if iu >= 0.0 && iv >= 0.0 && iu < self.cw as F && iv < self.ch as F {
            Some(iv as usize * self.cw + iu as usize)
        } else {
            None
        }
    }

    /// OpenCV's registration: one pixel per point, nearest depth wins.
    fn splat_zbuffer(&self, out: &mut [u16]) {
        for p in &self.proj {
            if p.z <= 0.0 {
                continue;
            }
            let Some(i) = self.target(p) else { continue };
            let mm = p.z * 1000.0 + 0.5;
            if !(1.0..65536.0).contains(&mm) {
                continue;
            }
            let z = mm as u16;
            let o = &mut out[i];
            if *o == 0 || z < *o {
                *o = z;
            }
        }
    }

    /// One pixel per point, but only points not hidden by a nearer patch (after [`Self::rasterize`]).
    fn splat_visible(&self, out: &mut [u16]) {
        let tol = 1.0 + self.spec.opts.occlusion_tolerance;
        for p in &self.proj {
            if p.z <= 0.0 {
                continue;
            }
            let Some(i) = self.target(p) else { continue };
            let c = self.zbuf[i];
            if c != EMPTY && p.z * key_iz(c) as F > tol {
                continue;
            }
            let mm = p.z * 1000.0 + 0.5;
            if !(1.0..65536.0).contains(&mm) {
                continue;
            }
            let z = mm as u16;
            let o = &mut out[i];
            if *o == 0 || z < *o {
                *o = z;
            }
        }
    }

    /// Rasterises the depth grid's triangles into the packed z-buffer: continuous patches carry their depth
    /// (interpolated in 1/z, or the nearest vertex's), patches across a depth edge only occlude (flat, at their
    /// nearest depth). Parallel over horizontal bands of the colour image.
    fn rasterize(&mut self, nearest_vertex: bool) {
        let nc = self.cw * self.ch;
        if self.zbuf.len() != nc {
            self.zbuf = vec![EMPTY; nc];
        }
        let (dw, dh, cw, ch) = (self.dw, self.dh, self.cw, self.ch);
        // Colour rows touched by each strip of depth rows (y, y+1).
        let spans: Vec<(F, F)> = (0..dh.saturating_sub(1))
            .map(|y| {
                let mut lo = F::INFINITY;
                let mut hi = F::NEG_INFINITY;
                for p in self.proj[y * dw..(y + 2) * dw].iter().filter(|p| p.z > 0.0) {
                    lo = lo.min(p.v);
                    hi = hi.max(p.v);
                }
                // Occluders across edges are moved to the nearer depth, which shifts them by parallax: margin.
                (lo - 16.0, hi + 16.0)
            })
            .collect();
        let jump = 1.0 + self.spec.opts.max_jump;
        let tol = 1.0 + self.spec.opts.occlusion_tolerance;
        let proj = &self.proj;
        let rays = &self.rays;
        let pr = self.projector();
        let threads = rayon::current_num_threads().max(1);
        let band_rows = ch.div_ceil(threads * 4).max(16);
        self.zbuf
            .par_chunks_mut(band_rows * cw)
            .enumerate()
            .for_each(|(b, band)| {
                band.fill(EMPTY);
                let v0 = b * band_rows;
                let v1 = v0 + band.len() / cw;
                let ctx = Ctx {
                    proj,
                    rays,
                    pr: &pr,
                    jump,
                    tol,
                    nearest_vertex,
                };
                #[cfg(target_arch = "x86_64")]
                if sunlit_core::simd::has_avx2() {
                    // SAFETY: the CPU supports AVX2 (checked just above).
                    unsafe { raster_band_avx2(&ctx, band, v0, v1, cw, dw, &spans) };
                    return;
                }
                raster_band(&ctx, band, v0, v1, cw, dw, &spans);
            });
    }

    /// Colour sampled onto the depth grid, occlusion-aware: a depth pixel hidden from the colour camera by a
    /// nearer surface gets no colour.
    pub fn color_on_depth(
        &mut self,
        depth: &Image<DepthMm>,
        color: &Image<Rgb8>,
    ) -> Result<ColorOnDepth> {
        self.check_depth(depth)?;
        self.calib.color.intrinsics.check_image_size(
            "color image",
            color.width(),
            color.height(),
        )?;
        self.project_all(depth.as_slice());
        self.rasterize(false);
        let tol = 1.0 + self.spec.opts.occlusion_tolerance;
        let mut out = Image::<Rgb8>::new(self.dw, self.dh);
        let mut valid = Image::<Gray8>::new(self.dw, self.dh);
        let src = color.as_slice();
        let (cw, ch) = (self.cw, self.ch);
        for (i, p) in self.proj.iter().enumerate() {
            if p.z <= 0.0 {
                continue;
            }
            let Some(t) = self.target(p) else { continue };
            let c = self.zbuf[t];
            if c != EMPTY && p.z * key_iz(c) as F > tol {
                continue;
            }
            let Some(rgb) = bilinear_rgb(src, cw, ch, p.u as f32, p.v as f32) else {
                continue;
            };
            out.as_mut_slice()[3 * i..3 * i + 3].copy_from_slice(&rgb);
            valid.as_mut_slice()[i] = 255;
        }
        Ok(ColorOnDepth { color: out, valid })
    }

    /// IR (depth-camera grid) resampled onto the colour grid, through a registered depth image at colour
    /// resolution (from [`Registration::depth_to_color`]): each colour pixel with depth is back-projected, moved into
    /// the depth camera and the IR is sampled bilinearly there. Pixels without depth get 0.
    pub fn ir_on_color(
        &mut self,
        registered_depth: &Image<DepthMm>,
        ir: &Image<Ir16>,
    ) -> Result<Image<Ir16>> {
        self.calib.color.intrinsics.check_image_size(
            "registered depth",
            registered_depth.width(),
            registered_depth.height(),
        )?;
        self.calib
            .depth
            .intrinsics
            .check_image_size("IR image", ir.width(), ir.height())?;
        let (cw, ch, dw, dh) = (self.cw, self.ch, self.dw, self.dh);
        if self.color_rays.is_none() {
            let cam = self.calib.color;
            let rays: Vec<[f32; 2]> = (0..cw * ch)
                .into_par_iter()
                .map(|i| {
                    let (x, y) = cam.ray((i % cw) as f64, (i / cw) as f64);
                    [x as f32, y as f32]
                })
                .collect();
            self.color_rays = Some(rays);
        }
        let rays = self.color_rays.as_deref().unwrap_or(&[]);
        let depth_from_color = self.calib.color_from_depth.inverse();
        let dcam = self.calib.depth;
        let src = ir.as_slice();
        let mut out = Image::<Ir16>::new(cw, ch);
        out.as_mut_slice()
            .par_chunks_mut(cw)
            .enumerate()
            .for_each(|(v, row)| {
                for (u, o) in row.iter_mut().enumerate() {
                    let i = v * cw + u;
                    let z = registered_depth.as_slice()[i];
                    if z == 0 {
                        continue;
                    }
                    let Some(r) = rays.get(i) else { continue };
                    let zm = z as f64 * 0.001;
                    let p = depth_from_color.apply([r[0] as f64 * zm, r[1] as f64 * zm, zm]);
                    let Some([ud, vd]) = dcam.project(p) else {
                        continue;
                    };
                    if let Some(val) = bilinear_u16(src, dw, dh, ud as f32, vd as f32) {
                        *o = val;
                    }
                }
            });
        Ok(out)
    }
}

/// Registered depth (mm) from the packed z-buffer.
fn decode(zbuf: &[u32], out: &mut [u16]) {
    out.par_chunks_mut(1 << 16)
        .zip(zbuf.par_chunks(1 << 16))
        .for_each(|(o, z)| {
            for (o, &c) in o.iter_mut().zip(z) {
                *o = if c & SURFACE != 0 {
                    let mm = 1000.0 / key_iz(c) + 0.5;
                    if mm < 65536.0 {
                        mm as u16
                    } else {
                        0
                    }
                } else {
                    0
                };
            }
        });
}

/// All cells of the depth grid that may touch colour rows `v0..v1` (`band`).
#[inline(always)]
fn raster_band(
    ctx: &Ctx,
    band: &mut [u32],
    v0: usize,
    v1: usize,
    cw: usize,
    dw: usize,
    spans: &[(F, F)],
) {
    let (bv0, bv1) = (v0 as F - 0.5, v1 as F - 0.5);
    for (y, &(lo, hi)) in spans.iter().enumerate() {
        if hi < bv0 || lo > bv1 {
            continue;
        }
        for x in 0..dw - 1 {
            let i = y * dw + x;
            ctx.quad(band, v0, v1, cw, [i, i + 1, i + dw, i + dw + 1]);
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn raster_band_avx2(
    ctx: &Ctx,
    band: &mut [u32],
    v0: usize,
    v1: usize,
    cw: usize,
    dw: usize,
    spans: &[(F, F)],
) {
    raster_band(ctx, band, v0, v1, cw, dw, spans)
}

/// What rasterising one triangle of the depth grid needs.
struct Ctx<'a> {
    proj: &'a [Proj],
    rays: &'a [[F; 3]],
    pr: &'a Projector,
    jump: F,
    /// 1 + occlusion tolerance.
    tol: F,
    nearest_vertex: bool,
}

impl Ctx<'_> {
    /// One cell of the depth grid: corners `[a, b, c, d]` = (x, y), (x+1, y), (x, y+1), (x+1, y+1), split into the
    /// triangles (a, b, c) and (b, d, c).
    #[inline(always)]
    fn quad(&self, band: &mut [u32], v0: usize, v1: usize, cw: usize, idx: [usize; 4]) {
        const TRIS: [[usize; 3]; 2] = [[0, 1, 2], [1, 3, 2]];
        let q = idx.map(|i| self.proj[i]);
        let (mut zmin, mut zmax, mut near, mut valid) = (F::INFINITY, 0.0 as F, q[0], 0);
        for p in &q {
            if p.z > 0.0 {
                valid += 1;
                zmax = zmax.max(p.z);
                if p.z < zmin {
                    zmin = p.z;
                    near = *p;
                }
            }
        }
        if valid < 3 {
            return;
        }
        if valid == 4 && zmax <= zmin * self.jump {
            raster_cell(band, v0, v1, cw, &q, self.nearest_vertex);
            return;
        }
        // Continuous triangles are surface patches.
        for t in TRIS {
            let [p0, p1, p2] = t.map(|k| &q[k]);
            if p0.z <= 0.0 || p1.z <= 0.0 || p2.z <= 0.0 {
                continue;
            }
            let lo = p0.z.min(p1.z).min(p2.z);
            let hi = p0.z.max(p1.z).max(p2.z);
            if hi <= lo * self.jump {
                raster(
                    band,
                    v0,
                    v1,
                    cw,
                    [p0, p1, p2],
                    true,
                    self.nearest_vertex,
                    lo,
                );
            }
        }
        if zmax <= zmin * self.jump && valid == 4 {
            return;
        }
        // Across a depth edge (or next to a missing measurement) the nearer surface ends somewhere inside the cell,
        // at a depth between its nearest corner's and the far side's: a far corner's ray may hold that surface
        // anywhere from the nearest depth to its own, so the occluder is the convex hull of the corners at their
        // own positions and of the far / missing corners' rays taken at the nearest depth. It hides what lies
        // behind the edge on either side, corners included, and shares the near corners with the patches beside
        // it (no cracks).
        let far = zmin * self.jump;
        let mut pts = [Proj::default(); 8];
        let mut n = 0;
        for k in 0..4 {
            if q[k].z > 0.0 {
                pts[n] = q[k];
                n += 1;
            }
            if !(q[k].z > 0.0 && q[k].z <= far) {
                let p = self.pr.project(&self.rays[idx[k]], near.zd as F);
                if p.z > 0.0 {
                    pts[n] = p;
                    n += 1;
                }
            }
        }
        // Held back by the occlusion tolerance, so the cell's own continuous patches (a little behind its nearest
        // corner) still win over it.
        let zo = zmin * self.tol;
        let mut hull = [Proj::default(); 9];
        let m = convex_hull(&mut pts[..n], &mut hull);
        for k in 1..m.saturating_sub(1) {
            raster(
                band,
                v0,
                v1,
                cw,
                [&hull[0], &hull[k], &hull[k + 1]],
                false,
                false,
                zo,
            );
        }
    }
}

/// Convex hull (Andrew's monotone chain) of `pts` in (u, v), counter-clockwise, into `out`; returns its length.
fn convex_hull(pts: &mut [Proj], out: &mut [Proj; 9]) -> usize {
    pts.sort_unstable_by(|a, b| a.u.total_cmp(&b.u).then(a.v.total_cmp(&b.v)));
    let cross =
        |o: &Proj, a: &Proj, b: &Proj| (a.u - o.u) * (b.v - o.v) - (a.v - o.v) * (b.u - o.u);
    let mut k = 0;
    for p in pts.iter() {
        while k >= 2 && cross(&out[k - 2], &out[k - 1], p) <= 0.0 {
            k -= 1;
        }
        out[k] = *p;
        k += 1;
    }
    let lower = k + 1;
    for p in pts.iter().rev().skip(1) {
        while k >= lower && cross(&out[k - 2], &out[k - 1], p) <= 0.0 {
            k -= 1;
        }
        out[k] = *p;
        k += 1;
    }
    k.saturating_sub(1)
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn raster(
    band: &mut [u32],
    v0: usize,
    v1: usize,
    cw: usize,
    t: [&Proj; 3],
    continuous: bool,
    nearest_vertex: bool,
    zmin: F,
) {
    let [p0, p1, p2] = t;
    let umin = ceil_i(p0.u.min(p1.u).min(p2.u)).max(0);
    let umax = floor_i(p0.u.max(p1.u).max(p2.u)).min(cw as i64 - 1);
    let vmin = ceil_i(p0.v.min(p1.v).min(p2.v)).max(v0 as i64);
    let vmax = floor_i(p0.v.max(p1.v).max(p2.v)).min(v1 as i64 - 1);
    if umin > umax || vmin > vmax {
        return;
    }
    let (x0, x1, y0, y1) = (umin as usize, umax as usize, vmin as usize, vmax as usize);
    if (x1 - x0 + 1) * (y1 - y0 + 1) > MAX_PATCH_PIXELS {
        return;
    }
    // Barycentric coordinates in f32 relative to p0 (small numbers, so f32 keeps ~1e-6 px), stepped along x.
    let (e1u, e1v) = ((p1.u - p0.u) as f32, (p1.v - p0.v) as f32);
    let (e2u, e2v) = ((p2.u - p0.u) as f32, (p2.v - p0.v) as f32);
    let area = e1u * e2v - e1v * e2u;
    if area.abs() < 1e-9 {
        return;
    }
    let inv_area = 1.0 / area;
    let (a1, b1) = (e2v * inv_area, -e2u * inv_area);
    let (a2, b2) = (-e1v * inv_area, e1u * inv_area);
    let (iz0, iz1, iz2) = (1.0 / p0.z as f32, 1.0 / p1.z as f32, 1.0 / p2.z as f32);
    const EPS: f32 = -1e-5;
    let flat = if continuous {
        0
    } else {
        occluder_key(1.0 / zmin as f32)
    };
    let du0 = (x0 as F - p0.u) as f32;
    for y in y0..=y1 {
        let dv = (y as F - p0.v) as f32;
        let row = &mut band[(y - v0) * cw + x0..(y - v0) * cw + x1 + 1];
        let mut l1 = du0 * a1 + dv * b1;
        let mut l2 = du0 * a2 + dv * b2;
        for c in row.iter_mut() {
            let l0 = 1.0 - l1 - l2;
            if l0 >= EPS && l1 >= EPS && l2 >= EPS {
                let packed = if continuous {
                    let iz = if nearest_vertex {
                        if l0 >= l1 && l0 >= l2 {
                            iz0
                        } else if l1 >= l2 {
                            iz1
                        } else {
                            iz2
                        }
                    } else {
                        l0 * iz0 + l1 * iz1 + l2 * iz2
                    };
                    surface_key(iz)
                } else {
                    flat
                };
                if packed > *c {
                    *c = packed;
                }
            }
            l1 += a1;
            l2 += a2;
        }
    }
}

/// A continuous cell: both triangles (0, 1, 2) and (1, 3, 2) in one pass over the cell's bounding box (the common
/// case, so it avoids half of the per-triangle setup and pixel tests).
#[inline(always)]
fn raster_cell(
    band: &mut [u32],
    v0: usize,
    v1: usize,
    cw: usize,
    q: &[Proj; 4],
    nearest_vertex: bool,
) {
    let umin = ceil_i(q[0].u.min(q[1].u).min(q[2].u).min(q[3].u)).max(0);
    let umax = floor_i(q[0].u.max(q[1].u).max(q[2].u).max(q[3].u)).min(cw as i64 - 1);
    let vmin = ceil_i(q[0].v.min(q[1].v).min(q[2].v).min(q[3].v)).max(v0 as i64);
    let vmax = floor_i(q[0].v.max(q[1].v).max(q[2].v).max(q[3].v)).min(v1 as i64 - 1);
    if umin > umax || vmin > vmax {
        return;
    }
    let (x0, x1, y0, y1) = (umin as usize, umax as usize, vmin as usize, vmax as usize);
    if (x1 - x0 + 1) * (y1 - y0 + 1) > MAX_PATCH_PIXELS {
        return;
    }
    // Corners relative to q[1] (shared by both triangles), in f32.
    let o = &q[1];
    let rel = |p: &Proj| ((p.u - o.u) as f32, (p.v - o.v) as f32);
    let (pa, pc, pd) = (rel(&q[0]), rel(&q[2]), rel(&q[3]));
    let iz = q.map(|p| 1.0 / p.z as f32);
    // Triangle A = (1, 0, 2) and B = (1, 3, 2), both with origin q[1]: barycentrics of the 2nd / 3rd corner.
    let setup = |e1: (f32, f32), e2: (f32, f32)| {
        let area = e1.0 * e2.1 - e1.1 * e2.0;
        if area.abs() < 1e-9 {
            return None;
        }
        let inv = 1.0 / area;
        Some((e2.1 * inv, -e2.0 * inv, -e1.1 * inv, e1.0 * inv))
    };
    let ta = setup(pa, pc);
    let tb = setup(pd, pc);
    const EPS: f32 = -1e-5;
    let du0 = (x0 as F - o.u) as f32;
    // 1/z at a pixel: the nearest corner's, or interpolated (linear in 1/z is exact for planes).
    let pick = |l: [f32; 3], izv: [f32; 3]| -> f32 {
        if nearest_vertex {
            if l[0] >= l[1] && l[0] >= l[2] {
                izv[0]
            } else if l[1] >= l[2] {
                izv[1]
            } else {
                izv[2]
            }
        } else {
            l[0] * izv[0] + l[1] * izv[1] + l[2] * izv[2]
        }
    };
    for y in y0..=y1 {
        let dv = (y as F - o.v) as f32;
        let row = &mut band[(y - v0) * cw + x0..(y - v0) * cw + x1 + 1];
        let (mut a1, mut a2, sa1, sa2) = match ta {
            Some((ax, ay, bx, by)) => (du0 * ax + dv * ay, du0 * bx + dv * by, ax, bx),
            None => (-1.0, -1.0, 0.0, 0.0),
        };
        let (mut b1, mut b2, sb1, sb2) = match tb {
            Some((ax, ay, bx, by)) => (du0 * ax + dv * ay, du0 * bx + dv * by, ax, bx),
            None => (-1.0, -1.0, 0.0, 0.0),
        };
        if !nearest_vertex {
            // Branch-free: inside/outside is unpredictable pixel to pixel.
            for c in row.iter_mut() {
                let a0 = 1.0 - a1 - a2;
                let b0 = 1.0 - b1 - b2;
                let ina = (a0 >= EPS) & (a1 >= EPS) & (a2 >= EPS);
                let inb = (b0 >= EPS) & (b1 >= EPS) & (b2 >= EPS);
                let sa = a0 * iz[1] + a1 * iz[0] + a2 * iz[2];
                let sb = b0 * iz[1] + b1 * iz[3] + b2 * iz[2];
                let packed = if ina | inb {
                    surface_key(if ina { sa } else { sb })
                } else {
                    EMPTY
                };
                *c = (*c).max(packed);
                a1 += sa1;
                a2 += sa2;
                b1 += sb1;
                b2 += sb2;
            }
            continue;
        }
        for c in row.iter_mut() {
            let a0 = 1.0 - a1 - a2;
            let b0 = 1.0 - b1 - b2;
            let iz = if a0 >= EPS && a1 >= EPS && a2 >= EPS {
                Some(pick([a0, a1, a2], [iz[1], iz[0], iz[2]]))
            } else if b0 >= EPS && b1 >= EPS && b2 >= EPS {
                Some(pick([b0, b1, b2], [iz[1], iz[3], iz[2]]))
            } else {
                None
            };
            if let Some(iz) = iz {
                let packed = surface_key(iz);
                if packed > *c {
                    *c = packed;
                }
            }
            a1 += sa1;
            a2 += sa2;
            b1 += sb1;
            b2 += sb2;
        }
    }
}

// Baseline x86-64 has no SSE4.1 rounding instructions, so `f64::floor` / `ceil` / `round_ties_even` are library
// calls; these are plain conversions (inputs are finite pixel coordinates, far inside i64).
#[inline(always)]
fn floor_i(x: F) -> i64 {
    let t = x as i64;
    t - ((t as F) > x) as i64
}
#[inline(always)]
fn ceil_i(x: F) -> i64 {
    let t = x as i64;
    t + ((t as F) < x) as i64
}
/// Round half to even, as OpenCV's `cvRound` (via `lrint`): the 1.5·2^52 trick, exact for |x| < 2^51.
#[inline(always)]
fn round_even(x: F) -> F {
    const M: F = 6755399441055744.0;
    (x + M) - M
}

/// Bilinear colour at `(u, v)` (pixel centres at integers); `None` outside the image.
#[inline]
pub(crate) fn bilinear_rgb(src: &[u8], w: usize, h: usize, u: f32, v: f32) -> Option<[u8; 3]> {
    if !(u >= 0.0 && v >= 0.0 && u <= (w - 1) as f32 && v <= (h - 1) as f32) {
        return None;
    }
    let x0 = (u as usize).min(w.saturating_sub(2));
    let y0 = (v as usize).min(h.saturating_sub(2));
    let (fx, fy) = (u - x0 as f32, v - y0 as f32);
    let x1 = (x0 + 1).min(w - 1);
    let y1 = (y0 + 1).min(h - 1);
    let px = |x: usize, y: usize, c: usize| src[3 * (y * w + x) + c] as f32;
    let mut o = [0u8; 3];
    for (c, oc) in o.iter_mut().enumerate() {
        let top = px(x0, y0, c) * (1.0 - fx) + px(x1, y0, c) * fx;
        let bot = px(x0, y1, c) * (1.0 - fx) + px(x1, y1, c) * fx;
        *oc = (top * (1.0 - fy) + bot * fy + 0.5).min(255.0) as u8;
    }
    Some(o)
}

#[inline]
fn bilinear_u16(src: &[u16], w: usize, h: usize, u: f32, v: f32) -> Option<u16> {
    if !(u >= 0.0 && v >= 0.0 && u <= (w - 1) as f32 && v <= (h - 1) as f32) {
        return None;
    }
    let x0 = (u as usize).min(w.saturating_sub(2));
    let y0 = (v as usize).min(h.saturating_sub(2));
    let (fx, fy) = (u - x0 as f32, v - y0 as f32);
    let x1 = (x0 + 1).min(w - 1);
    let y1 = (y0 + 1).min(h - 1);
    let px = |x: usize, y: usize| src[y * w + x] as f32;
    let top = px(x0, y0) * (1.0 - fx) + px(x1, y0) * fx;
    let bot = px(x0, y1) * (1.0 - fx) + px(x1, y1) * fx;
    Some((top * (1.0 - fy) + bot * fy + 0.5).min(65535.0) as u16)
}
