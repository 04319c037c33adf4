//! Degradation model B: the scene photographed by a small camera, from the physics of light and the behaviour of
//! camera hardware and firmware. Written apart from model A ([`crate::simulate`]) so that a measure tuned on one can
//! be scored on the other.
//!
//! The clean image is the scene's radiance (sRGB decoded to linear light, white = a white surface in the reference
//! light). In order:
//! 1. **Scene light**: illuminance (stops below the reference), the illuminant's colour, overcast light's flat
//!    relief (a power below 1 on luminance about its mean) and haze (airlight), a bright sky behind the people with
//!    everything facing the camera in shade (backlight), the sun's disc in view.
//! 2. **Lens**: the source's veiling glare through a long-tailed scatter PSF (Moffat, slope β), polygonal ghosts on
//!    the line from the source through the optical centre (each spreads its reflected flux over its own area), a
//!    uniform flare veil in proportion to all light entering, natural (cos⁴) vignetting partly corrected by the ISP.
//! 3. **Auto-exposure** meters the image centre-weighted, with the meter clipping where the sensor does, so a bright
//!    sky or sun pulls exposure down and drops the subject into the shadows. It lengthens the shutter to its limit,
//!    then raises the gain to its limit; what is still missing stays under-exposed.
//! 4. **Sensor**: an RGGB Bayer mosaic behind the sensor's own colour response (the inverse of a typical colour
//!    matrix, weak red and blue), photon shot noise (Poisson), hot pixels, read noise before the gain with row
//!    (banding) noise, ADC noise after it, 10-bit quantisation. A full well overflows: a CCD blooms along its
//!    column and smears every column by its share of the light during frame transfer; a CMOS sensor with an
//!    anti-blooming drain spills a little to its neighbours.
//! 5. **ISP**: bilinear demosaic, white balance (auto white balance removes part of the illuminant's tint) and the
//!    highlight clip, colour matrix, a soft-knee tone curve, sRGB encoding, noise reduction that grows with the gain
//!    (chroma more than luma), unsharp-mask sharpening, then baseline JPEG (4:2:0).
//!
//! Every random choice comes from the seed. The camera body (sensor, lens, firmware settings) is drawn from the
//! seed alone, so one scene under every condition is one camera.

use crate::color::srgb_to_linear_lut;
use crate::error::{check_range, nonempty, LightError};
use crate::jpeg;
use crate::rng::rng;
use crate::simulate::{simulate_with_subjects, SimCondition};
use serde::Serialize;
use sunlit_core::rng::SplitMix64;
use sunlit_core::{BBox, Image, Rgb8};

/// The camera's colour matrix (camera RGB → linear sRGB; rows sum to 1, white stays white): a typical small
/// sensor's, whose colour filters overlap, so the matrix amplifies noise and mixes channels.
const CCM: [[f64; 3]; 3] = [
    [1.72, -0.56, -0.16],
    [-0.22, 1.47, -0.25],
    [0.03, -0.55, 1.52],
];
/// Raw response of the red, green and blue photosites to white daylight (green = 1).
const SENSITIVITY: [f64; 3] = [0.48, 1.0, 0.62];
/// Linear mean the auto-exposure aims at (mid grey).
const AE_TARGET: f64 = 0.18;
/// The sun's angular radius.
const SUN_RADIUS_DEG: f64 = 0.267;

/// A lens-flare ghost: a reflection between lens surfaces that images the aperture.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ghost {
    /// Where on the line from the optical centre through the source: centre + m · (source − centre).
    pub magnification: f64,
    /// Circumradius of the hexagonal aperture image (pixels).
    pub radius_px: f64,
    /// Turn of the hexagon, radians.
    pub rotation: f64,
    /// Share of the source's flux the ghost carries (spread over its area).
    pub reflectance: f64,
    /// Colour of the coating's reflection.
    pub tint: [f64; 3],
}

/// A bright source (the sun): its disc where it lies in the frame, and the light the lens scatters from it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LightSource {
    /// Centre in pixels (may lie outside the frame: its light still enters the lens).
    pub x: f64,
    /// Centre y in pixels (may lie outside the frame).
    pub y: f64,
    /// Radius of the source's disc, pixels.
    pub radius_px: f64,
    /// Radiance relative to a white surface in the reference light.
    pub radiance: f64,
    /// Share of its flux the lens scatters into the PSF (veiling glare).
    pub scatter: f64,
    /// Core radius of the Moffat scatter PSF, pixels.
    pub psf_core_px: f64,
    /// Slope β of the Moffat PSF (> 1; near 1 is a long tail).
    pub psf_slope: f64,
    /// Lens-flare ghosts of the source.
    pub ghosts: Vec<Ghost>,
}

/// A bright sky behind the people (backlight).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sky {
    /// Horizon height at the left edge, as a share of the image height from the top.
    pub horizon: f64,
    /// Slope of the horizon, pixels down per pixel right.
    pub tilt: f64,
    /// Radiance relative to a white surface in the reference light.
    pub radiance: f64,
    /// Share of the background above the horizon through which the sky shows.
    pub cover: f64,
    /// Everything facing the camera is in its own shadow, lit by the sky alone: this share of the light.
    pub shade: f64,
}

/// Every parameter of one exposure; [`CameraShot::sample`] draws them for a condition from a seed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CameraShot {
    /// The condition drawn for.
    pub condition: SimCondition,
    /// Scene illuminance in stops relative to the reference light.
    pub light_stops: f64,
    /// Colour of the light (multipliers of linear R, G, B).
    pub illuminant: [f64; 3],
    /// Share (in log terms) of the illuminant's tint the auto white balance removes.
    pub awb: f64,
    /// Power on luminance about its mean: 1 keeps the scene's relief, < 1 is flat (overcast) light.
    pub relief: f64,
    /// Airlight added, as a share of the mean radiance.
    pub haze: f64,
    /// A bright sky behind the people (backlit frames).
    pub sky: Option<Sky>,
    /// A bright source in or near the view (direct light).
    pub source: Option<LightSource>,
    /// Uniform veil: this share of the mean light entering the lens.
    pub lens_flare: f64,
    /// Horizontal field of view (degrees), which sets the vignetting and the sun's size.
    pub hfov_deg: f64,
    /// Share of the natural vignetting the ISP's lens-shading correction leaves.
    pub shading_left: f64,
    /// Exposure error of the auto-exposure (stops; positive: over).
    pub ae_bias_stops: f64,
    /// How far the shutter may lengthen beyond the reference exposure, stops.
    pub max_shutter_stops: f64,
    /// The highest analogue gain the auto-exposure may use (a factor, ≥ 1).
    pub max_gain: f64,
    /// Photosite capacity, electrons (sets the shot noise).
    pub full_well_e: f64,
    /// Read noise, electrons RMS (before the gain).
    pub read_noise_e: f64,
    /// Per-row offset noise (electrons, before the gain).
    pub row_noise_e: f64,
    /// ADC noise in 10-bit codes (after the gain).
    pub adc_noise_dn: f64,
    /// Share of photosites with a dark-current defect.
    pub hot_pixels: f64,
    /// A CCD blooms along columns and smears (`smear`: share of the column's mean light added to every pixel).
    pub ccd: bool,
    /// CCD smear: share of the column's mean light added to every pixel of it (0 for CMOS).
    pub smear: f64,
    /// Soft knee of the tone curve (linear value where the shoulder starts).
    pub knee: f64,
    /// Unsharp-mask amount on the luma (0 = none).
    pub sharpen: f64,
    /// Noise-reduction strength at base gain (it grows with the gain).
    pub noise_reduction: f64,
    /// Quality (1..=100) of the JPEG the ISP writes.
    pub jpeg_quality: u8,
    /// Seed of the sensor noise.
    pub seed: u64,
}

fn occluded(subjects: &[BBox], x: f64, y: f64, grow: f64) -> bool {
    subjects.iter().any(|b| {
        let (cx, cy) = b.center();
        let (ex, ey) = ((x - cx) / (0.5 * b.w + grow), (y - cy) / (0.5 * b.h + grow));
        ex * ex + ey * ey <= 1.0
    })
}

impl CameraShot {
    /// Draws the exposure of `condition` for a `width x height` image from `seed`; a source in view is placed clear
    /// of the people at `subjects` (person boxes): someone standing in front of the sun hides it.
    pub fn sample(
        condition: SimCondition,
        width: usize,
        height: usize,
        seed: u64,
        subjects: &[BBox],
    ) -> Self {
        let (w, h) = (width.max(1) as f64, height.max(1) as f64);
        // The camera body, the same for every condition of one seed.
        let mut body = rng(seed, 0xCA_3E4A);
        let ccd = body.unit() < 0.35;
        let mut s = CameraShot {
            condition,
            light_stops: 0.0,
            illuminant: [1.0; 3],
            awb: 0.9,
            relief: 1.0,
            haze: 0.0,
            sky: None,
            source: None,
            lens_flare: body.range(0.002, 0.006),
            hfov_deg: body.range(45.0, 85.0),
            shading_left: body.range(0.3, 0.7),
            ae_bias_stops: 0.0,
            max_shutter_stops: body.range(1.0, 3.0),
            max_gain: 2f64.powf(body.range(3.0, 5.0)),
            full_well_e: body.range(4000.0, 12000.0),
            read_noise_e: body.range(1.5, 3.5),
            row_noise_e: body.range(0.0, 1.5),
            adc_noise_dn: body.range(0.3, 1.0),
            hot_pixels: 0.0,
            ccd,
            smear: if ccd { body.range(1e-4, 1e-3) } else { 0.0 },
            knee: body.range(0.65, 0.9),
            sharpen: body.range(0.2, 0.9),
            noise_reduction: body.range(0.0, 0.5),
            jpeg_quality: body.range(60.0, 92.0).round() as u8,
            seed,
        };
        let mut r = rng(seed, 0xB0_5107 + condition as u64);
        let px_per_deg = w / s.hfov_deg;
        match condition {
            SimCondition::Clean => {}
            SimCondition::Dark => {
                s.light_stops = -r.range(4.5, 8.0);
                s.illuminant = if r.unit() < 0.5 {
                    [1.0, r.range(0.7, 0.85), r.range(0.4, 0.6)] // sodium / warm street light
                } else {
                    [r.range(0.85, 0.95), 1.0, r.range(1.0, 1.1)] // LED
                };
                s.awb = r.range(0.6, 0.9);
                s.hot_pixels = 2e-4;
            }
            SimCondition::Dusk => {
                s.light_stops = -r.range(1.5, 3.5);
                s.illuminant = if r.unit() < 0.7 {
                    [1.0, r.range(0.7, 0.85), r.range(0.4, 0.6)]
                } else {
                    [r.range(0.6, 0.75), r.range(0.8, 0.9), 1.0] // blue hour
                };
                s.awb = r.range(0.3, 0.7);
            }
            SimCondition::Diffuse => {
                s.light_stops = -r.range(1.0, 2.5);
                s.relief = r.range(0.5, 0.75);
                s.haze = r.range(0.03, 0.12);
                s.illuminant = [0.93, 1.0, r.range(1.03, 1.1)];
                s.awb = 0.7;
            }
            SimCondition::Direct => {
                let mut src = sample_source(&mut r, w, h, px_per_deg, (0.02, 0.55), true);
                for _ in 0..32 {
                    if !occluded(subjects, src.x, src.y, 2.0 * src.radius_px) {
                        break;
                    }
                    src = sample_source(&mut r, w, h, px_per_deg, (0.02, 0.55), true);
                }
                s.source = Some(src);
            }
            SimCondition::Overexposed => {
                s.ae_bias_stops = r.range(1.5, 3.0);
            }
            SimCondition::Backlit => {
                s.sky = Some(Sky {
                    horizon: r.range(0.3, 0.6),
                    tilt: r.range(-0.1, 0.1),
                    radiance: r.range(1.5, 4.0),
                    cover: r.range(0.7, 1.0),
                    shade: r.range(0.15, 0.4),
                });
                s.source = Some(sample_source(
                    &mut r,
                    w,
                    h,
                    px_per_deg,
                    (-0.35, -0.05),
                    false,
                ));
            }
        }
        s
    }

    /// Checks the parameters (finite, in physical ranges).
    pub fn validate(&self) -> Result<(), LightError> {
        check_range("light_stops", self.light_stops, -16.0, 4.0)?;
        for v in self.illuminant {
            check_range("illuminant", v, 0.01, 16.0)?;
        }
        check_range("awb", self.awb, 0.0, 1.0)?;
        check_range("relief", self.relief, 0.05, 4.0)?;
        check_range("haze", self.haze, 0.0, 4.0)?;
        check_range("lens_flare", self.lens_flare, 0.0, 1.0)?;
        check_range("hfov_deg", self.hfov_deg, 5.0, 170.0)?;
        check_range("shading_left", self.shading_left, 0.0, 1.0)?;
        check_range("ae_bias_stops", self.ae_bias_stops, -8.0, 8.0)?;
        check_range("max_shutter_stops", self.max_shutter_stops, 0.0, 12.0)?;
        check_range("max_gain", self.max_gain, 1.0, 4096.0)?;
        check_range("full_well_e", self.full_well_e, 100.0, 1e7)?;
        check_range("read_noise_e", self.read_noise_e, 0.0, 1e3)?;
        check_range("row_noise_e", self.row_noise_e, 0.0, 1e3)?;
        check_range("adc_noise_dn", self.adc_noise_dn, 0.0, 1e3)?;
        check_range("hot_pixels", self.hot_pixels, 0.0, 1.0)?;
        check_range("smear", self.smear, 0.0, 1.0)?;
        check_range("knee", self.knee, 0.1, 1.0)?;
        check_range("sharpen", self.sharpen, 0.0, 4.0)?;
        check_range("noise_reduction", self.noise_reduction, 0.0, 1.0)?;
        check_range("jpeg_quality", self.jpeg_quality as f64, 1.0, 100.0)?;
        if let Some(k) = &self.sky {
            check_range("sky.horizon", k.horizon, -1.0, 2.0)?;
            check_range("sky.tilt", k.tilt, -10.0, 10.0)?;
            check_range("sky.radiance", k.radiance, 0.0, 1e3)?;
            check_range("sky.cover", k.cover, 0.0, 1.0)?;
            check_range("sky.shade", k.shade, 0.0, 1.0)?;
        }
        if let Some(s) = &self.source {
            check_range("source.x", s.x, -1e6, 1e6)?;
            check_range("source.y", s.y, -1e6, 1e6)?;
            check_range("source.radius_px", s.radius_px, 0.1, 1e5)?;
            check_range("source.radiance", s.radiance, 0.0, 1e9)?;
            check_range("source.scatter", s.scatter, 0.0, 1.0)?;
            check_range("source.psf_core_px", s.psf_core_px, 0.1, 1e5)?;
            check_range("source.psf_slope", s.psf_slope, 1.01, 10.0)?;
            for g in &s.ghosts {
                check_range("ghost.magnification", g.magnification, -10.0, 10.0)?;
                check_range("ghost.radius_px", g.radius_px, 0.5, 1e5)?;
                check_range("ghost.reflectance", g.reflectance, 0.0, 1.0)?;
                for t in g.tint {
                    check_range("ghost.tint", t, 0.0, 1.0)?;
                }
            }
        }
        Ok(())
    }
}

fn sample_source(
    r: &mut SplitMix64,
    w: f64,
    h: f64,
    px_per_deg: f64,
    y_range: (f64, f64),
    in_view: bool,
) -> LightSource {
    let x = if in_view {
        r.range(0.05, 0.95)
    } else {
        r.range(-0.2, 1.2)
    } * w;
    let y = r.range(y_range.0, y_range.1) * h;
    let scale = w / 640.0;
    let ghosts = (0..if in_view {
        3 + (r.unit() * 4.0) as usize
    } else {
        (r.unit() * 3.0) as usize
    })
        .map(|_| {
            let m = if r.unit() < 0.7 {
                r.range(-1.4, -0.15)
            } else {
                r.range(0.2, 0.8)
            };
            let tints = [
                [0.3, 1.0, 0.4],
                [0.9, 0.3, 1.0],
                [1.0, 0.7, 0.2],
                [0.3, 0.6, 1.0],
            ];
            Ghost {
                magnification: m,
                radius_px: ((r.range(6.0, 14.0) + 40.0 * m.abs()) * scale).max(1.0),
                rotation: r.range(0.0, std::f64::consts::FRAC_PI_3),
                reflectance: r.range(2e-5, 2e-4),
                tint: tints[(r.unit() * 4.0) as usize % 4],
            }
        })
        .collect();
    LightSource {
        x,
        y,
        radius_px: (SUN_RADIUS_DEG * px_per_deg).max(1.0),
        radiance: 10f64.powf(r.range(4.3, 5.0)),
        scatter: r.range(0.01, 0.08),
        psf_core_px: (r.range(2.0, 6.0) * scale).max(0.5),
        psf_slope: r.range(1.15, 1.6),
        ghosts,
    }
}

/// `image` photographed under a freshly drawn exposure of `condition` ([`CameraShot::sample`]).
///
/// ```
/// use sunlit_core::{Image, Rgb8};
/// use sunlit_light::{capture, SimCondition};
/// let img = Image::<Rgb8>::filled(64, 48, 118);
/// let night = capture(&img, SimCondition::Dark, 7, &[]).unwrap();
/// assert_eq!(night, capture(&img, SimCondition::Dark, 7, &[]).unwrap()); // seeded
/// ```
pub fn capture(
    image: &Image<Rgb8>,
    condition: SimCondition,
    seed: u64,
    subjects: &[BBox],
) -> Result<Image<Rgb8>, LightError> {
    let (w, h) = image.size();
    capture_with(
        image,
        &CameraShot::sample(condition, w, h, seed, subjects),
        subjects,
    )
}

/// The scene's irradiance on the sensor (linear sRGB primaries, reference units), before the exposure.
fn irradiance(image: &Image<Rgb8>, s: &CameraShot, subjects: &[BBox]) -> Vec<f32> {
    let (w, h) = image.size();
    let lut = srgb_to_linear_lut();
    let mut e: Vec<f32> = image
        .as_slice()
        .chunks_exact(3)
        .flat_map(|p| [0, 1, 2].map(|c| lut[p[c] as usize] * s.illuminant[c] as f32))
        .collect();
    let luma = |p: &[f32]| 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
    if s.relief != 1.0 || s.haze > 0.0 {
        let mean = (e.chunks_exact(3).map(|p| luma(p) as f64).sum::<f64>() / (w * h) as f64)
            .max(1e-6) as f32;
        let (k, air) = (s.relief as f32, (s.haze as f32) * mean);
        for p in e.chunks_exact_mut(3) {
            let y = luma(p);
            let f = if y > 0.0 {
                mean * (y / mean).powf(k) / y
            } else {
                1.0
            };
            for (c, v) in p.iter_mut().enumerate() {
                *v = *v * f + air * [0.95, 1.0, 1.08][c];
            }
        }
    }
    if let Some(k) = &s.sky {
        for y in 0..h {
            for x in 0..w {
                let p = &mut e[(y * w + x) * 3..][..3];
                p.iter_mut().for_each(|v| *v *= k.shade as f32);
                let horizon = k.horizon * h as f64 + k.tilt * x as f64;
                let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
                if fy < horizon && !occluded(subjects, fx, fy, 0.0) {
                    // Brighter towards the top; a soft edge of a few pixels at the horizon.
                    let t = ((horizon - fy) / 4.0).min(1.0) * k.cover;
                    let lum = k.radiance * (0.7 + 0.3 * (1.0 - fy / horizon.max(1.0)));
                    for (c, v) in p.iter_mut().enumerate() {
                        let sky = lum * [0.85, 0.95, 1.1][c];
                        *v = (*v as f64 * (1.0 - t) + sky * t) as f32;
                    }
                }
            }
        }
    }
    let total: f64 = e.iter().map(|&v| v as f64).sum::<f64>() / 3.0;
    let mut flux = total;
    if let Some(src) = &s.source {
        let r = src.radius_px;
        flux += std::f64::consts::PI * r * r * src.radiance;
        let sun = [1.0, 0.96, 0.9];
        let (b, c) = (src.psf_slope, src.psf_core_px);
        let norm = (b - 1.0) / (std::f64::consts::PI * c * c)
            * src.radiance
            * src.scatter
            * std::f64::consts::PI
            * r
            * r;
        let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
        let ghosts: Vec<_> = src
            .ghosts
            .iter()
            .map(|g| {
                let (gx, gy) = (
                    cx + g.magnification * (src.x - cx),
                    cy + g.magnification * (src.y - cy),
                );
                let apothem = g.radius_px * (std::f64::consts::PI / 6.0).cos();
                let area = 3.0 * 3f64.sqrt() / 2.0 * g.radius_px * g.radius_px;
                let level = std::f64::consts::PI * r * r * src.radiance * g.reflectance / area;
                (gx, gy, apothem, g.rotation, level, g.tint)
            })
            .collect();
        for y in 0..h {
            for x in 0..w {
                let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
                let d2 = (fx - src.x).powi(2) + (fy - src.y).powi(2);
                let cover = (r + 0.5 - d2.sqrt()).clamp(0.0, 1.0);
                let glare = norm * (1.0 + d2 / (c * c)).powf(-b);
                let p = &mut e[(y * w + x) * 3..][..3];
                for (k, v) in p.iter_mut().enumerate() {
                    let disc = cover * src.radiance;
                    *v = ((*v as f64) * (1.0 - cover) + (disc + glare) * sun[k]) as f32;
                }
                for &(gx, gy, apothem, rot, level, tint) in &ghosts {
                    let (dx, dy) = (fx - gx, fy - gy);
                    if dx.abs() > apothem * 1.3 || dy.abs() > apothem * 1.3 {
                        continue;
                    }
                    // Hexagon: the largest projection on its six edge normals against the apothem.
                    let proj = (0..6)
                        .map(|i| {
                            let a = rot + i as f64 * std::f64::consts::FRAC_PI_3;
                            dx * a.cos() + dy * a.sin()
                        })
                        .fold(f64::MIN, f64::max);
                    let inside = ((apothem - proj) / 1.5 + 0.5).clamp(0.0, 1.0);
                    if inside > 0.0 {
                        for (k, v) in p.iter_mut().enumerate() {
                            *v += (inside * level * tint[k]) as f32;
                        }
                    }
                }
            }
        }
    }
    // Uniform flare veil and vignetting (cos⁴ law, partly corrected).
    let veil = (s.lens_flare * flux / (w * h) as f64) as f32;
    let f = (w as f64 / 2.0) / (s.hfov_deg.to_radians() / 2.0).tan();
    let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
    for y in 0..h {
        for x in 0..w {
            let r2 = ((x as f64 + 0.5 - cx).powi(2) + (y as f64 + 0.5 - cy).powi(2)) / (f * f);
            let vig = (-2.0 * s.shading_left * (1.0 + r2).ln()).exp() as f32;
            for v in &mut e[(y * w + x) * 3..][..3] {
                *v = (*v + veil) * vig;
            }
        }
    }
    e
}

/// The exposure multiplier the auto-exposure wants: the centre-weighted mean of the metered luminance, each
/// sample clipped where the sensor clips, at [`AE_TARGET`].
fn meter(e: &[f32], w: usize, h: usize) -> f64 {
    let step = ((w * h) as f64 / 6000.0).sqrt().ceil().max(1.0) as usize;
    let (cx, cy, d2) = (
        w as f64 / 2.0,
        h as f64 / 2.0,
        (0.35 * ((w * w + h * h) as f64).sqrt()).powi(2),
    );
    let mut samples = Vec::new();
    for y in (step / 2..h).step_by(step) {
        for x in (step / 2..w).step_by(step) {
            let p = &e[(y * w + x) * 3..][..3];
            let l = 0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64;
            let r2 = (x as f64 - cx).powi(2) + (y as f64 - cy).powi(2);
            samples.push((l, 1.0 + 2.0 * (-r2 / (2.0 * d2)).exp()));
        }
    }
    let wsum: f64 = samples.iter().map(|s| s.1).sum();
    let mean_at = |k: f64| {
        samples
            .iter()
            .map(|s| (s.0 * k).min(1.0) * s.1)
            .sum::<f64>()
            / wsum
    };
    // Monotone in the exposure: bisect in stops.
    let (mut lo, mut hi) = (-20.0f64, 20.0f64);
    if mean_at(2f64.powf(hi)) < AE_TARGET {
        return 2f64.powf(hi);
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if mean_at(2f64.powf(mid)) < AE_TARGET {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    2f64.powf(0.5 * (lo + hi))
}

/// Poisson sample of mean `mu` (Knuth's product below 30, a rounded Gaussian above).
fn poisson(r: &mut SplitMix64, mu: f64) -> f64 {
    if mu <= 0.0 {
        return 0.0;
    }
    if mu < 30.0 {
        let limit = (-mu).exp();
        let (mut k, mut p) = (0.0, r.unit());
        while p > limit {
            k += 1.0;
            p *= r.unit();
        }
        k
    } else {
        (mu + mu.sqrt() * normal2(r).0 as f64).round().max(0.0)
    }
}

/// `image` photographed with the exposure `s`; `subjects` (person boxes) hide a backlit sky behind them.
pub fn capture_with(
    image: &Image<Rgb8>,
    s: &CameraShot,
    subjects: &[BBox],
) -> Result<Image<Rgb8>, LightError> {
    let (w, h) = image.size();
    nonempty("image to photograph", w, h)?;
    s.validate()?;
    let e = irradiance(image, s, subjects);
    // Auto-exposure: shutter first, then gain; the rest is missing.
    let want = meter(&e, w, h) * 2f64.powf(s.ae_bias_stops);
    let light = 2f64.powf(s.light_stops);
    let shutter = (want / light).min(2f64.powf(s.max_shutter_stops));
    let gain = (want / (light * shutter)).clamp(1.0, s.max_gain);
    let photons = light * shutter * s.full_well_e;
    // Camera RGB seen by each photosite of an RGGB mosaic.
    let inv = invert(&CCM);
    let site = |x: usize, y: usize| [[0, 1], [1, 2]][y % 2][x % 2];
    let mut mean_e = vec![0f64; w * h];
    for y in 0..h {
        for x in 0..w {
            let c = site(x, y);
            let p = &e[(y * w + x) * 3..][..3];
            let cam: f64 = (0..3).map(|k| inv[c][k] * p[k] as f64).sum();
            mean_e[y * w + x] = cam.max(0.0) * SENSITIVITY[c] * photons;
        }
    }
    let fw = s.full_well_e;
    if s.ccd && s.smear > 0.0 {
        for x in 0..w {
            let col: f64 = (0..h).map(|y| mean_e[y * w + x]).sum::<f64>() / h as f64;
            for y in 0..h {
                mean_e[y * w + x] += s.smear * col;
            }
        }
    }
    let mut rng = rng(s.seed, 0x5E_4503 + s.condition as u64);
    let mut n: Vec<f64> = mean_e.iter().map(|&m| poisson(&mut rng, m)).collect();
    if s.hot_pixels > 0.0 {
        for v in n.iter_mut() {
            if rng.unit() < s.hot_pixels {
                *v += rng.range(0.02, 0.3) * fw * shutter;
            }
        }
    }
    bloom(&mut n, w, h, fw, s.ccd);
    let rows: Vec<f64> = (0..h)
        .map(|_| s.row_noise_e * normal2(&mut rng).0 as f64)
        .collect();
    let mut raw = vec![0f32; w * h];
    for ((out, charge), row) in raw.chunks_exact_mut(w).zip(n.chunks_exact(w)).zip(&rows) {
        for (o, &e) in out.iter_mut().zip(charge) {
            let (a, b) = normal2(&mut rng);
            let el = e.min(fw) + s.read_noise_e * a as f64 + row;
            let dn = el * gain / fw + s.adc_noise_dn / 1023.0 * b as f64;
            *o = ((dn * 1023.0).round() / 1023.0).clamp(0.0, 1.0) as f32;
        }
    }
    let rgb = demosaic(&raw, w, h, site);
    // White balance: the sensor's response undone, and the auto white balance's share of the illuminant's tint.
    let wb: [f64; 3] = std::array::from_fn(|c| {
        let awb = (s.illuminant[1] / s.illuminant[c]).powf(s.awb);
        awb / SENSITIVITY[c]
    });
    let mut lin = vec![0f32; w * h * 3];
    for (o, p) in lin.chunks_exact_mut(3).zip(rgb.chunks_exact(3)) {
        let cam: [f64; 3] = std::array::from_fn(|c| (p[c] as f64 * wb[c]).min(1.0));
        for (k, v) in o.iter_mut().enumerate() {
            *v = (0..3)
                .map(|j| CCM[k][j] * cam[j])
                .sum::<f64>()
                .clamp(0.0, 1.0) as f32;
        }
    }
    let nr = (s.noise_reduction + 0.25 * gain.log2()).clamp(0.0, 1.0) as f32;
    let out = finish(&lin, w, h, s, nr);
    Ok(jpeg::round_trip(&out, s.jpeg_quality))
}

/// Charge over the full well flows on: along the column both ways on a CCD (until absorbed), to the four
/// neighbours on a CMOS sensor with anti-blooming (a fifth of the excess; the drain takes the rest).
fn bloom(n: &mut [f64], w: usize, h: usize, fw: f64, ccd: bool) {
    if ccd {
        for x in 0..w {
            for y in 0..h {
                let i = y * w + x;
                if n[i] <= fw {
                    continue;
                }
                let excess = n[i] - fw;
                n[i] = fw;
                for dir in [-1isize, 1] {
                    let mut carry = excess / 2.0;
                    let mut yy = y as isize + dir;
                    while carry > 0.0 && yy >= 0 && (yy as usize) < h {
                        let j = yy as usize * w + x;
                        let room = (fw - n[j]).max(0.0);
                        let take = room.min(carry);
                        n[j] += take;
                        carry -= take;
                        yy += dir;
                    }
                }
            }
        }
    } else {
        let over: Vec<(usize, f64)> = n
            .iter()
            .enumerate()
            .filter(|(_, &v)| v > fw)
            .map(|(i, &v)| (i, v - fw))
            .collect();
        for (i, excess) in over {
            let (x, y) = (i % w, i / w);
            let share = 0.05 * excess;
            if x > 0 {
                n[i - 1] += share;
            }
            if x + 1 < w {
                n[i + 1] += share;
            }
            if y > 0 {
                n[i - w] += share;
            }
            if y + 1 < h {
                n[i + w] += share;
            }
        }
    }
}

fn invert(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    let c = |a: usize, b: usize, d: usize, e: usize| m[a][b] * m[d][e] - m[a][e] * m[d][b];
    [
        [c(1, 1, 2, 2), -c(0, 1, 2, 2), c(0, 1, 1, 2)],
        [-c(1, 0, 2, 2), c(0, 0, 2, 2), -c(0, 0, 1, 2)],
        [c(1, 0, 2, 1), -c(0, 0, 2, 1), c(0, 0, 1, 1)],
    ]
    .map(|row| row.map(|v| v / det))
}

/// Bilinear demosaic: each missing colour is the mean of the photosites of that colour in the 3x3 neighbourhood
/// (for RGGB this is exactly the bilinear interpolation).
fn demosaic(raw: &[f32], w: usize, h: usize, site: impl Fn(usize, usize) -> usize) -> Vec<f32> {
    let mut out = vec![0f32; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            let own = site(x, y);
            let mut sum = [0f32; 3];
            let mut cnt = [0u32; 3];
            for yy in y.saturating_sub(1)..(y + 2).min(h) {
                for xx in x.saturating_sub(1)..(x + 2).min(w) {
                    let c = site(xx, yy);
                    sum[c] += raw[yy * w + xx];
                    cnt[c] += 1;
                }
            }
            let o = &mut out[(y * w + x) * 3..][..3];
            for c in 0..3 {
                o[c] = if c == own {
                    raw[y * w + x]
                } else if cnt[c] > 0 {
                    sum[c] / cnt[c] as f32
                } else {
                    // A 1-pixel-wide image has no neighbour of some colour.
                    raw[y * w + x]
                };
            }
        }
    }
    out
}

/// [1 2 1]/4 in both directions, borders replicated.
fn binomial(p: &[f32], w: usize, h: usize) -> Vec<f32> {
    let mut t = vec![0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let (l, r) = (x.saturating_sub(1), (x + 1).min(w - 1));
            t[y * w + x] = 0.25 * (p[y * w + l] + 2.0 * p[y * w + x] + p[y * w + r]);
        }
    }
    let mut o = vec![0f32; w * h];
    for y in 0..h {
        let (u, d) = (y.saturating_sub(1), (y + 1).min(h - 1));
        for x in 0..w {
            o[y * w + x] = 0.25 * (t[u * w + x] + 2.0 * t[y * w + x] + t[d * w + x]);
        }
    }
    o
}

/// Tone curve, sRGB encoding, noise reduction and sharpening in the encoded domain (as an ISP does on YCbCr).
fn finish(lin: &[f32], w: usize, h: usize, s: &CameraShot, nr: f32) -> Image<Rgb8> {
    let k = s.knee;
    let shoulder = |v: f64| {
        if v <= k {
            v
        } else {
            k + (1.0 - k) * ((v - k) / (1.0 - k)).tanh()
        }
    };
    let top = shoulder(1.0);
    // Encoded value (0..1) of each linear value, by a 4096-entry table (sRGB's curve, kept in floats until the
    // 8-bit output).
    let table: Vec<f32> = (0..4096)
        .map(|i| {
            let l = shoulder(i as f64 / 4095.0) / top;
            (if l <= 0.003_130_8 {
                12.92 * l
            } else {
                1.055 * l.powf(1.0 / 2.4) - 0.055
            }) as f32
        })
        .collect();
    let enc = |v: f32| table[((v * 4095.0).round() as usize).min(4095)];
    let n = w * h;
    let (mut yp, mut cb, mut cr) = (vec![0f32; n], vec![0f32; n], vec![0f32; n]);
    for (i, p) in lin.chunks_exact(3).enumerate() {
        let (r, g, b) = (enc(p[0]), enc(p[1]), enc(p[2]));
        yp[i] = 0.299 * r + 0.587 * g + 0.114 * b;
        cb[i] = b - yp[i];
        cr[i] = r - yp[i];
    }
    if nr > 0.0 {
        let smooth = binomial(&yp, w, h);
        let a = 0.7 * nr;
        for (v, s) in yp.iter_mut().zip(&smooth) {
            *v = (1.0 - a) * *v + a * s;
        }
        // Chroma noise goes first: twice (or, strong, four times) the binomial.
        for _ in 0..if nr > 0.5 { 4 } else { 2 } {
            cb = binomial(&cb, w, h);
            cr = binomial(&cr, w, h);
        }
    }
    if s.sharpen > 0.0 {
        let blur = binomial(&yp, w, h);
        let a = s.sharpen as f32;
        for (v, b) in yp.iter_mut().zip(&blur) {
            *v += a * (*v - b);
        }
    }
    let mut out = Vec::with_capacity(n * 3);
    for i in 0..n {
        let (l, u, v) = (yp[i], cb[i], cr[i]);
        let g = l - (0.299 * v + 0.114 * u) / 0.587;
        for c in [l + v, g, l + u] {
            out.push((c * 255.0).round().clamp(0.0, 255.0) as u8);
        }
    }
    Image::from_vec(w, h, out).expect("size kept")
}

/// Which degradation model makes the simulated frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SimModel {
    /// Model A ([`crate::simulate_with_subjects`]): the condition acts on linear light, then shot and read noise.
    Scene,
    /// Model B ([`capture`]): the scene through a camera's lens, auto-exposure, sensor and ISP.
    Camera,
}

impl SimModel {
    /// Both models, A first.
    pub const ALL: [SimModel; 2] = [SimModel::Scene, SimModel::Camera];

    /// The short name used in reports and on the command line: `"a"` or `"b"`.
    pub fn name(self) -> &'static str {
        match self {
            SimModel::Scene => "a",
            SimModel::Camera => "b",
        }
    }

    /// `a` / `scene` or `b` / `camera`.
    pub fn parse(name: &str) -> Result<Self, LightError> {
        match name.trim() {
            "a" | "scene" => Ok(SimModel::Scene),
            "b" | "camera" => Ok(SimModel::Camera),
            other => Err(LightError::UnknownCondition {
                name: other.into(),
                known: "a (scene), b (camera)".into(),
            }),
        }
    }

    /// `image` under `condition` by this model; `subjects` are the people's boxes.
    pub fn degrade(
        self,
        image: &Image<Rgb8>,
        condition: SimCondition,
        seed: u64,
        subjects: &[BBox],
    ) -> Result<Image<Rgb8>, LightError> {
        match self {
            SimModel::Scene => simulate_with_subjects(image, condition, seed, subjects),
            SimModel::Camera => capture(image, condition, seed, subjects),
        }
    }
}

impl std::str::FromStr for SimModel {
    type Err = LightError;
    fn from_str(name: &str) -> Result<Self, LightError> {
        SimModel::parse(name)
    }
}

impl std::fmt::Display for SimModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Two standard normal samples at the simulation's f32 precision.
fn normal2(r: &mut SplitMix64) -> (f32, f32) {
    let (a, b) = r.normal_pair();
    (a as f32, b as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(w: usize, h: usize) -> Image<Rgb8> {
        Image::from_vec(
            w,
            h,
            (0..w * h)
                .flat_map(|i| {
                    let (x, y) = (i % w, i / w);
                    let v =
                        (40 + (x * 160) / w + if (x / 8 + y / 8) % 2 == 0 { 30 } else { 0 }) as u8;
                    [v, v.saturating_sub(10), v / 2 + 40]
                })
                .collect(),
        )
        .unwrap()
    }

    fn mean(i: &Image<Rgb8>) -> f64 {
        i.as_slice().iter().map(|&v| v as f64).sum::<f64>() / i.as_slice().len() as f64
    }

    #[test]
    fn every_condition_is_seeded_sized_and_valid() {
        let img = scene(96, 72);
        for c in SimCondition::ALL {
            let a = capture(&img, c, 3, &[]).unwrap();
            assert_eq!(a.size(), img.size());
            assert_eq!(a, capture(&img, c, 3, &[]).unwrap(), "{c:?}");
            assert_ne!(a, capture(&img, c, 4, &[]).unwrap(), "{c:?}");
            CameraShot::sample(c, 96, 72, 3, &[]).validate().unwrap();
        }
        for (w, h) in [(1, 1), (1, 9), (9, 1), (2, 2)] {
            assert_eq!(
                capture(&Image::filled(w, h, 90), SimCondition::Direct, 0, &[])
                    .unwrap()
                    .size(),
                (w, h)
            );
        }
        assert!(capture(&Image::new(0, 3), SimCondition::Dark, 0, &[]).is_err());
    }

    #[test]
    fn the_body_is_the_same_camera_in_every_condition() {
        let a = CameraShot::sample(SimCondition::Clean, 64, 48, 11, &[]);
        let b = CameraShot::sample(SimCondition::Dark, 64, 48, 11, &[]);
        assert_eq!(
            (a.full_well_e, a.jpeg_quality, a.ccd, a.knee),
            (b.full_well_e, b.jpeg_quality, b.ccd, b.knee)
        );
    }

    #[test]
    fn darkness_is_gain_and_noise_not_just_a_darker_image() {
        // A smooth ramp: what the noise estimates see is noise.
        let img = Image::<Rgb8>::from_vec(
            160,
            120,
            (0..160 * 120)
                .flat_map(|i| {
                    let v = (50 + i % 160) as u8;
                    [v, v, v.saturating_sub(20)]
                })
                .collect(),
        )
        .unwrap();
        for seed in [5, 6, 7] {
            let clean = capture(&img, SimCondition::Clean, seed, &[]).unwrap();
            let mut s = CameraShot::sample(SimCondition::Dark, 160, 120, seed, &[]);
            let dark = capture_with(&img, &s, &[]).unwrap();
            // The auto-exposure makes up at most shutter + gain; the picture is never brighter than clean.
            assert!(mean(&dark) <= mean(&clean) + 3.0, "{seed}");
            let made_up = s.max_shutter_stops + s.max_gain.log2();
            if -s.light_stops < made_up - 0.5 {
                assert!(
                    mean(&dark) > 0.7 * mean(&clean),
                    "{seed}: {} {}",
                    mean(&dark),
                    mean(&clean)
                );
            }
            // Deep night: the gain at its limit, noise reduction at full strength, coarse noise (blotches)
            // well above the clean frame's.
            s.light_stops = -7.5;
            let night = capture_with(&img, &s, &[]).unwrap();
            let (c, d) = (
                crate::LightingStats::measure(&clean).unwrap(),
                crate::LightingStats::measure(&night).unwrap(),
            );
            assert!(
                d.noise_coarse > 2.0 * c.noise_coarse + 0.5,
                "{seed}: {c:?} {d:?}"
            );
            assert!(mean(&night) < mean(&dark) + 1.0);
        }
    }

    #[test]
    fn a_sun_in_view_pulls_exposure_down_clips_its_disc_and_veils_the_frame() {
        let img = scene(320, 240);
        let mut s = CameraShot::sample(SimCondition::Direct, 320, 240, 2, &[]);
        s.jpeg_quality = 95;
        let src = s.source.clone().unwrap();
        let out = capture_with(&img, &s, &[]).unwrap();
        let (sx, sy) = (src.x as usize, src.y as usize);
        assert!(out.pixel(sx, sy).unwrap().iter().all(|&v| v >= 250));
        let mut plain = s.clone();
        plain.source = None;
        let base = capture_with(&img, &plain, &[]).unwrap();
        // Far from the source: the veil lifts the darkest values, and the exposure came down.
        let far = |i: &Image<Rgb8>| {
            let (fx, fy) = (
                if sx < 160 { 300 } else { 20 },
                if sy < 120 { 220 } else { 20 },
            );
            i.pixel(fx, fy).unwrap()[1] as i32
        };
        assert_ne!(far(&out), far(&base));
        // Not behind a person: a person box over the first draw's source moves it.
        let person = BBox::from_center(src.x, src.y, 60.0, 120.0);
        let moved = CameraShot::sample(SimCondition::Direct, 320, 240, 2, &[person]);
        let m = moved.source.unwrap();
        assert!(!occluded(&[person], m.x, m.y, 0.0));
    }

    #[test]
    fn backlight_darkens_the_subject_and_the_sky_stays_behind_people() {
        let img = Image::<Rgb8>::filled(200, 150, 118);
        let person = BBox::new(80.0, 10.0, 40.0, 130.0);
        let lit = capture(&img, SimCondition::Clean, 9, &[]).unwrap();
        let back = capture(&img, SimCondition::Backlit, 9, &[person]).unwrap();
        let at = |i: &Image<Rgb8>, x, y| i.pixel(x, y).unwrap()[1];
        assert!(
            at(&back, 100, 30) + 20 < at(&lit, 100, 30),
            "person in shadow"
        );
        assert!(
            at(&back, 10, 3) > at(&back, 100, 30) + 60,
            "sky beside them is bright"
        );
    }

    #[test]
    fn overexposure_clips_and_blooms_on_a_ccd() {
        let img = scene(120, 90);
        let mut s = CameraShot::sample(SimCondition::Overexposed, 120, 90, 1, &[]);
        s.ae_bias_stops = 3.0;
        let out = capture_with(&img, &s, &[]).unwrap();
        let clipped = out.as_slice().iter().filter(|&&v| v >= 250).count();
        assert!(clipped as f64 > 0.2 * out.as_slice().len() as f64);
        let mut n = vec![0.0, 0.0, 30.0, 0.0, 0.0];
        bloom(&mut n, 1, 5, 10.0, true);
        assert_eq!(n, vec![0.0, 10.0, 10.0, 10.0, 0.0]);
        let total: f64 = n.iter().sum();
        assert_eq!(total, 30.0);
    }

    #[test]
    fn colour_matrix_inverse_and_demosaic_of_a_flat_field() {
        let inv = invert(&CCM);
        for ij in 0..9 {
            let (i, j) = (ij / 3, ij % 3);
            let v: f64 = (0..3).map(|k| CCM[i][k] * inv[k][j]).sum();
            assert!((v - f64::from(i == j)).abs() < 1e-9);
        }
        let site = |x: usize, y: usize| [[0, 1], [1, 2]][y % 2][x % 2];
        let raw: Vec<f32> = (0..36)
            .map(|i| [0.2, 0.5, 0.8][site(i % 6, i / 6)])
            .collect();
        let rgb = demosaic(&raw, 6, 6, site);
        for p in rgb.chunks_exact(3) {
            assert_eq!(p, [0.2, 0.5, 0.8]);
        }
    }

    #[test]
    fn bad_parameters_and_model_names() {
        let img = Image::<Rgb8>::filled(8, 8, 100);
        let mut s = CameraShot::sample(SimCondition::Dark, 8, 8, 0, &[]);
        s.full_well_e = f64::NAN;
        assert!(matches!(
            capture_with(&img, &s, &[]),
            Err(LightError::InvalidSpec {
                field: "full_well_e",
                ..
            })
        ));
        assert_eq!(SimModel::parse("b").unwrap(), SimModel::Camera);
        assert_eq!(SimModel::parse("scene").unwrap(), SimModel::Scene);
        assert!(SimModel::parse("c").is_err());
        for m in SimModel::ALL {
            assert_eq!(SimModel::parse(m.name()).unwrap(), m);
        }
    }
}
