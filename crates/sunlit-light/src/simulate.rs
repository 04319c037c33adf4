//! Lighting simulation: a clean 8-bit image re-exposed under another light, seeded and physically motivated.
//!
//! The clean image is taken as a correct exposure of the scene. Its sRGB codes are decoded to linear light, the
//! condition acts there (exposure in stops, white balance, contrast of flat light, veiling glare, a light source
//! in or near the view with its bloom, halo, ghosts and streaks, a bright sky behind the subject), a sensor adds
//! photon shot noise (Poisson, as a Gaussian of variance = electrons) and read noise in electrons, and the result
//! is clipped, sRGB-encoded and quantised to 8 bits like a camera's JPEG or PNG. [`render_ir`] renders the same
//! scene as an actively lit near-infrared camera (Kinect-v2-like 16-bit amplitude) sees it: independent of the
//! ambient light, which is the point of the IR path.
//!
//! Every random choice comes from the seed: one `(image, condition, seed)` is one output, on every platform.

use crate::color::{linear_to_srgb8, srgb_to_linear_lut};
use crate::error::{check_range, nonempty, LightError};
use crate::rng::rng;
use crate::LightingCondition;
use serde::{Deserialize, Serialize};
use sunlit_core::rng::SplitMix64;
use sunlit_core::{BBox, Image, Ir16, Rgb8};

/// A simulated lighting condition (the paper's conditions and more).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SimCondition {
    /// The image as it is (sensor noise only).
    Clean,
    /// Night / deep shade: −2 … −4 stops, shot and read noise, 8-bit quantisation.
    Dark,
    /// Low sun: −0.5 … −1.5 stops and a warm (or blue-hour) colour cast.
    Dusk,
    /// Overcast: flat light, shadows lifted, a slight blue cast.
    Diffuse,
    /// Light aimed into the lens: bloom, veiling glare, halo, lens-flare ghosts and streaks.
    Direct,
    /// +2 … +3.5 stops, highlights clipped per channel.
    Overexposed,
    /// A bright sky / sun behind the people: the background clips, the subjects fall into shadow.
    Backlit,
}

impl SimCondition {
    /// Every condition, `Clean` first.
    pub const ALL: [SimCondition; 7] = [
        SimCondition::Clean,
        SimCondition::Dark,
        SimCondition::Dusk,
        SimCondition::Diffuse,
        SimCondition::Direct,
        SimCondition::Overexposed,
        SimCondition::Backlit,
    ];

    /// The snake_case name serde writes and [`SimCondition::parse`] reads.
    pub fn name(self) -> &'static str {
        match self {
            SimCondition::Clean => "clean",
            SimCondition::Dark => "dark",
            SimCondition::Dusk => "dusk",
            SimCondition::Diffuse => "diffuse",
            SimCondition::Direct => "direct",
            SimCondition::Overexposed => "overexposed",
            SimCondition::Backlit => "backlit",
        }
    }

    /// Parses a name of [`SimCondition::name`].
    pub fn parse(name: &str) -> Result<Self, LightError> {
        Self::ALL
            .into_iter()
            .find(|c| c.name() == name.trim())
            .ok_or_else(|| LightError::UnknownCondition {
                name: name.into(),
                known: Self::ALL.map(|c| c.name()).join(", "),
            })
    }

    /// What the per-frame analysis should call a frame of this condition.
    pub fn expected(self) -> LightingCondition {
        match self {
            SimCondition::Clean | SimCondition::Dusk | SimCondition::Diffuse => {
                LightingCondition::Normal
            }
            SimCondition::Dark => LightingCondition::Dark,
            SimCondition::Direct | SimCondition::Backlit => LightingCondition::Glare,
            SimCondition::Overexposed => LightingCondition::Overexposed,
        }
    }
}

/// A light source in or near the view (pixel coordinates; may lie outside the image).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sun {
    /// Centre x, pixels.
    pub x: f64,
    /// Centre y, pixels.
    pub y: f64,
    /// Peak of the bloom core in units of full scale (> 1 clips).
    pub strength: f64,
    /// Core radius (pixels) of the `r0² / (r0² + r²)` point-spread tail.
    pub core_px: f64,
    /// Amplitude of the wide halo (linear).
    pub halo: f64,
    /// Gaussian σ of the halo, pixels.
    pub halo_px: f64,
    /// Lens-flare ghosts: centre, radius (pixels), amplitude, RGB tint.
    pub ghosts: Vec<([f64; 2], f64, f64, [f64; 3])>,
    /// Streak directions, radians.
    pub streaks: Vec<f64>,
    /// Amplitude of the streaks (linear).
    pub streak_amp: f64,
}

/// Every parameter of one degradation; [`Degradation::sample`] draws them for a condition from a seed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Degradation {
    /// The condition drawn for.
    pub condition: SimCondition,
    /// Exposure change in stops (negative: darker).
    pub exposure_stops: f64,
    /// Multipliers of linear R, G, B.
    pub white_balance: [f64; 3],
    /// 1 keeps the contrast; smaller pulls linear values towards the mean (flat light).
    pub contrast: f64,
    /// Uniform veiling glare (linear, added).
    pub veil: f64,
    /// A light source in or near the view (direct light).
    pub sun: Option<Sun>,
    /// Backlight: linear brightness added at the top row, falling to 0 at `sky_extent · height`.
    pub sky: f64,
    /// How far down the backlight reaches, as a share of the image height.
    pub sky_extent: f64,
    /// Electrons at full scale (sets the shot noise); no noise at all when 0.
    pub full_well_e: f64,
    /// Read noise, electrons RMS.
    pub read_noise_e: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl Degradation {
    /// Draws the parameters of `condition` for an image of `width x height` from `seed`.
    pub fn sample(condition: SimCondition, width: usize, height: usize, seed: u64) -> Self {
        Self::sample_draw(condition, width, height, seed, 0)
    }

    /// As [`Degradation::sample`], for a scene whose people stand at `subjects` (person boxes): a light source
    /// cannot shine through someone standing in front of it, so a draw whose source centre lies inside a
    /// subject (the ellipse of its box) is redrawn — up to 32 times, then the first draw is kept. Draws with
    /// the source clear of everyone are the same as [`Degradation::sample`]'s.
    pub fn sample_in_view(
        condition: SimCondition,
        width: usize,
        height: usize,
        seed: u64,
        subjects: &[BBox],
    ) -> Self {
        let first = Self::sample(condition, width, height, seed);
        let hidden = |d: &Degradation| {
            d.sun
                .as_ref()
                .is_some_and(|s| occluded_by(subjects, s.x, s.y))
        };
        if !hidden(&first) {
            return first;
        }
        (1..32)
            .map(|k| Self::sample_draw(condition, width, height, seed, k))
            .find(|d| !hidden(d))
            .unwrap_or(first)
    }

    fn sample_draw(
        condition: SimCondition,
        width: usize,
        height: usize,
        seed: u64,
        draw: u64,
    ) -> Self {
        let tag = 0x11_6417 + condition as u64 + (draw << 32);
        let mut r = rng(seed, tag);
        let diag = ((width * width + height * height) as f64).sqrt().max(1.0);
        let mut d = Degradation {
            condition,
            exposure_stops: 0.0,
            white_balance: [1.0; 3],
            contrast: 1.0,
            veil: 0.0,
            sun: None,
            sky: 0.0,
            sky_extent: 0.0,
            // A small-pixel outdoor camera: ~3000 e- full well, 3 e- read noise.
            full_well_e: 3000.0,
            read_noise_e: 3.0,
            seed,
        };
        match condition {
            SimCondition::Clean => {}
            SimCondition::Dark => {
                d.exposure_stops = -r.range(2.0, 4.0);
                d.read_noise_e = 4.0;
            }
            SimCondition::Dusk => {
                d.exposure_stops = -r.range(0.5, 1.5);
                d.white_balance = if r.unit() < 0.7 {
                    [1.0, r.range(0.7, 0.85), r.range(0.45, 0.65)]
                } else {
                    [r.range(0.55, 0.7), r.range(0.7, 0.85), 1.0]
                };
            }
            SimCondition::Diffuse => {
                d.contrast = r.range(0.55, 0.75);
                d.exposure_stops = r.range(-0.3, 0.2);
                d.white_balance = [0.95, 1.0, r.range(1.02, 1.1)];
            }
            SimCondition::Direct => {
                // The auto-exposure reacts to the sun: the scene itself darkens a little.
                d.exposure_stops = -r.range(0.3, 1.0);
                d.veil = r.range(0.02, 0.08);
                d.sun = Some(sample_sun(&mut r, width, height, diag, -0.15, 0.5));
            }
            SimCondition::Overexposed => {
                d.exposure_stops = r.range(2.0, 3.5);
            }
            SimCondition::Backlit => {
                d.exposure_stops = -r.range(1.0, 2.0);
                d.sky = r.range(0.7, 1.6);
                d.sky_extent = r.range(0.35, 0.65);
                d.veil = r.range(0.02, 0.06);
                let mut sun = sample_sun(&mut r, width, height, diag, -0.25, 0.05);
                sun.ghosts.truncate(1);
                d.sun = Some(sun);
            }
        }
        d
    }

    /// Checks the parameters (finite, in physical ranges).
    pub fn validate(&self) -> Result<(), LightError> {
        check_range("exposure_stops", self.exposure_stops, -12.0, 12.0)?;
        for v in self.white_balance {
            check_range("white_balance", v, 0.0, 16.0)?;
        }
        check_range("contrast", self.contrast, 0.0, 4.0)?;
        check_range("veil", self.veil, 0.0, 4.0)?;
        check_range("sky", self.sky, 0.0, 16.0)?;
        check_range("sky_extent", self.sky_extent, 0.0, 4.0)?;
        check_range("full_well_e", self.full_well_e, 0.0, 1e7)?;
        check_range("read_noise_e", self.read_noise_e, 0.0, 1e4)?;
        if let Some(s) = &self.sun {
            check_range("sun.x", s.x, -1e6, 1e6)?;
            check_range("sun.y", s.y, -1e6, 1e6)?;
            check_range("sun.strength", s.strength, 0.0, 1e4)?;
            check_range("sun.core_px", s.core_px, 1e-3, 1e6)?;
            check_range("sun.halo", s.halo, 0.0, 16.0)?;
            check_range("sun.halo_px", s.halo_px, 1e-3, 1e6)?;
            check_range("sun.streak_amp", s.streak_amp, 0.0, 16.0)?;
        }
        Ok(())
    }
}

fn sample_sun(r: &mut SplitMix64, w: usize, h: usize, diag: f64, y_lo: f64, y_hi: f64) -> Sun {
    let (wf, hf) = (w as f64, h as f64);
    let (x, y) = (r.range(0.1, 0.9) * wf, r.range(y_lo, y_hi) * hf);
    let (cx, cy) = (wf / 2.0, hf / 2.0);
    let n = 3 + (r.unit() * 3.0) as usize;
    let tints = [
        [1.0, 0.6, 0.3],
        [0.4, 1.0, 0.5],
        [0.6, 0.45, 1.0],
        [1.0, 0.9, 0.6],
    ];
    let ghosts = (0..n)
        .map(|_| {
            // Ghosts lie on the line from the source through the optical centre.
            let t = r.range(0.5, 1.6);
            (
                [x + 2.0 * t * (cx - x) * 0.5, y + 2.0 * t * (cy - y) * 0.5],
                r.range(0.015, 0.07) * diag,
                r.range(0.03, 0.15),
                tints[(r.unit() * tints.len() as f64) as usize % tints.len()],
            )
        })
        .collect();
    let k = 4 + 2 * ((r.unit() * 2.0) as usize);
    let phase = r.range(0.0, std::f64::consts::PI);
    Sun {
        x,
        y,
        strength: r.range(4.0, 12.0),
        core_px: r.range(0.008, 0.02) * diag,
        halo: r.range(0.08, 0.3),
        halo_px: r.range(0.15, 0.35) * diag,
        ghosts,
        streaks: (0..k)
            .map(|i| phase + i as f64 * std::f64::consts::PI / k as f64)
            .collect(),
        streak_amp: r.range(0.03, 0.12),
    }
}

/// `image` under a freshly sampled degradation of `condition` (see [`Degradation::sample`]); with
/// `subjects`, see [`apply_with_subjects`].
///
/// ```
/// use sunlit_core::{Image, Rgb8};
/// use sunlit_light::{simulate, SimCondition};
/// let img = Image::<Rgb8>::filled(64, 48, 118); // mid grey, linear ≈ 0.18
/// let dark = simulate(&img, SimCondition::Dark, 7).unwrap();
/// let mean = |i: &Image<Rgb8>| i.as_slice().iter().map(|&v| v as f64).sum::<f64>() / i.as_slice().len() as f64;
/// assert!(mean(&dark) < 0.55 * mean(&img));
/// assert_eq!(dark, simulate(&img, SimCondition::Dark, 7).unwrap()); // seeded
/// ```
pub fn simulate(
    image: &Image<Rgb8>,
    condition: SimCondition,
    seed: u64,
) -> Result<Image<Rgb8>, LightError> {
    simulate_with_subjects(image, condition, seed, &[])
}

/// [`simulate`] with the people's boxes known: the light source is drawn clear of them
/// ([`Degradation::sample_in_view`]) and a backlit sky lies behind them ([`apply_with_subjects`]).
pub fn simulate_with_subjects(
    image: &Image<Rgb8>,
    condition: SimCondition,
    seed: u64,
    subjects: &[BBox],
) -> Result<Image<Rgb8>, LightError> {
    let d = Degradation::sample_in_view(condition, image.width(), image.height(), seed, subjects);
    apply_with_subjects(image, &d, subjects)
}

/// `image` under the degradation `d`.
pub fn apply(image: &Image<Rgb8>, d: &Degradation) -> Result<Image<Rgb8>, LightError> {
    apply_with_subjects(image, d, &[])
}

/// As [`apply`], knowing where the people are (person boxes, image pixels): a backlit sky lies *behind* them, so
/// inside the ellipse of each box only the veil and the lens's glare reach the sensor, not the sky.
pub fn apply_with_subjects(
    image: &Image<Rgb8>,
    d: &Degradation,
    subjects: &[BBox],
) -> Result<Image<Rgb8>, LightError> {
    let (w, h) = image.size();
    nonempty("image to degrade", w, h)?;
    d.validate()?;
    let lut = srgb_to_linear_lut();
    let src = image.as_slice();
    let gain = 2f64.powf(d.exposure_stops);
    let wb = d.white_balance.map(|v| (v * gain) as f32);
    // Flat light pulls every channel towards the image's mean (shadows fill in, highlights soften).
    let mut mean = [0f64; 3];
    if d.contrast != 1.0 {
        for p in src.chunks_exact(3) {
            for c in 0..3 {
                mean[c] += lut[p[c] as usize] as f64;
            }
        }
        mean.iter_mut().for_each(|m| *m /= (w * h) as f64);
    }
    let contrast = d.contrast as f32;
    let mut rng = rng(d.seed, 0x5E_7508);
    let fw = d.full_well_e as f32;
    let read = d.read_noise_e as f32;
    let mut spare: Option<f32> = None;
    let mut normal = move || -> f32 {
        if let Some(v) = spare.take() {
            return v;
        }
        let (a, b) = rng.normal_pair();
        let (a, b) = (a as f32, b as f32);
        spare = Some(b);
        a
    };
    let mut out = Vec::with_capacity(src.len());
    for y in 0..h {
        let sky = if d.sky > 0.0 && d.sky_extent > 0.0 {
            let t = 1.0 - y as f64 / (d.sky_extent * h as f64);
            (d.sky * t.max(0.0).powi(2)) as f32
        } else {
            0.0
        };
        for x in 0..w {
            let i = (y * w + x) * 3;
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            let occluded = sky > 0.0 && occluded_by(subjects, px, py);
            let mut add = [d.veil as f32 + if occluded { 0.0 } else { sky }; 3];
            if let Some(s) = &d.sun {
                let light = sun_light(s, x as f64 + 0.5, y as f64 + 0.5);
                for c in 0..3 {
                    add[c] += light[c];
                }
            }
            for c in 0..3 {
                let mut v = lut[src[i + c] as usize];
                if contrast != 1.0 {
                    v = mean[c] as f32 + contrast * (v - mean[c] as f32);
                }
                v = v * wb[c] + add[c];
                if fw > 0.0 {
                    let e = (v * fw).max(0.0);
                    v = (e + e.sqrt() * normal() + read * normal()) / fw;
                }
                out.push(linear_to_srgb8(v));
            }
        }
    }
    Ok(Image::from_vec(w, h, out).expect("size kept"))
}

/// True when `(x, y)` lies inside the ellipse of one of the person boxes `subjects`.
fn occluded_by(subjects: &[BBox], x: f64, y: f64) -> bool {
    subjects.iter().any(|b| {
        let (cx, cy) = b.center();
        let (ex, ey) = ((x - cx) / (0.5 * b.w), (y - cy) / (0.5 * b.h));
        ex * ex + ey * ey <= 1.0
    })
}

fn sun_light(s: &Sun, x: f64, y: f64) -> [f32; 3] {
    let (dx, dy) = (x - s.x, y - s.y);
    let r2 = dx * dx + dy * dy;
    let core = s.strength * s.core_px * s.core_px / (s.core_px * s.core_px + r2);
    let halo = s.halo * (-r2 / (2.0 * s.halo_px * s.halo_px)).exp();
    let r = r2.sqrt();
    let mut streak = 0.0;
    for &a in &s.streaks {
        // Distance across the ray through the source at angle `a`; the ray fades with distance.
        let across = (-dx * a.sin() + dy * a.cos()).abs();
        streak += (-(across * across) / 2.0).exp() * (-r / (1.5 * s.halo_px)).exp();
    }
    let white = core + halo + s.streak_amp * streak;
    // The sun's light is a little warm.
    let mut c = [white * 1.0, white * 0.97, white * 0.9];
    for (g, radius, amp, tint) in &s.ghosts {
        let dg = ((x - g[0]).powi(2) + (y - g[1]).powi(2)).sqrt() / radius;
        if dg < 1.2 {
            // A soft-edged disc.
            let a = amp * (1.0 - smoothstep(0.8, 1.2, dg));
            for k in 0..3 {
                c[k] += a * tint[k];
            }
        }
    }
    c.map(|v| v as f32)
}

fn smoothstep(a: f64, b: f64, x: f64) -> f64 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The scene of a clean colour image as an actively lit near-infrared ToF camera records it (16-bit amplitude,
/// Kinect-v2-like range): a near-infrared reflectance guess from the colour (foliage is bright in NIR), the
/// emitter's fall-off towards the corners, shot and read noise. Ambient light plays no part.
pub fn render_ir(image: &Image<Rgb8>, seed: u64) -> Result<Image<Ir16>, LightError> {
    let (w, h) = image.size();
    nonempty("image to render as IR", w, h)?;
    let lut = srgb_to_linear_lut();
    let mut rng = rng(seed, 0x1A_0001);
    let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
    let rmax2 = cx * cx + cy * cy;
    // Amplitude of a white, centred surface; Kinect v2 IR of a person at 2–4 m is a few thousand counts.
    const PEAK: f64 = 6000.0;
    let mut out = Vec::with_capacity(w * h);
    for (i, p) in image.as_slice().chunks_exact(3).enumerate() {
        let (x, y) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
        let (r, g, b) = (
            lut[p[0] as usize] as f64,
            lut[p[1] as usize] as f64,
            lut[p[2] as usize] as f64,
        );
        let mut refl = 0.55 * r + 0.3 * g + 0.15 * b;
        if g > r && g > b {
            // Chlorophyll reflects near-infrared strongly (the "red edge").
            refl = (refl * 1.8).min(1.0);
        }
        let fall = 1.0 - 0.5 * ((x - cx).powi(2) + (y - cy).powi(2)) / rmax2;
        let e = (PEAK * refl.sqrt() * fall).max(0.0);
        let (n1, n2) = rng.normal_pair();
        let (n1, n2) = (n1 as f32, n2 as f32);
        let v = e + e.sqrt() * n1 as f64 + 8.0 * n2 as f64;
        out.push(v.round().clamp(0.0, 65535.0) as u16);
    }
    Ok(Image::from_vec(w, h, out).expect("size kept"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(w: usize, h: usize) -> Image<Rgb8> {
        let data = (0..w * h)
            .flat_map(|i| [((i % w * 255) / w) as u8, ((i / w * 255) / h) as u8, 128])
            .collect();
        Image::from_vec(w, h, data).unwrap()
    }

    fn mean_luma(i: &Image<Rgb8>) -> f64 {
        let g = i.to_gray();
        g.as_slice().iter().map(|&v| v as f64).sum::<f64>() / g.len() as f64
    }

    #[test]
    fn names_round_trip_and_unknown_is_an_error() {
        for c in SimCondition::ALL {
            assert_eq!(SimCondition::parse(c.name()).unwrap(), c);
        }
        let e = SimCondition::parse("fog").unwrap_err();
        assert!(e.to_string().contains("dark"), "{e}");
    }

    #[test]
    fn every_condition_is_seeded_and_sized() {
        let img = ramp(80, 60);
        for c in SimCondition::ALL {
            let a = simulate(&img, c, 3).unwrap();
            assert_eq!(a.size(), img.size());
            assert_eq!(a, simulate(&img, c, 3).unwrap(), "{c:?}");
            if c != SimCondition::Clean {
                assert_ne!(a, simulate(&img, c, 4).unwrap(), "{c:?}");
            }
        }
        assert!(simulate(&Image::new(0, 0), SimCondition::Dark, 0).is_err());
    }

    #[test]
    fn exposure_follows_stops_in_linear_light() {
        let img = Image::<Rgb8>::filled(100, 100, 118);
        let lut = srgb_to_linear_lut();
        for stops in [-1.0, -3.0] {
            let d = Degradation {
                exposure_stops: stops,
                full_well_e: 0.0,
                ..Degradation::sample(SimCondition::Clean, 100, 100, 0)
            };
            let out = apply(&img, &d).unwrap();
            let got = lut[out.as_slice()[0] as usize] as f64;
            let want = lut[118] as f64 * 2f64.powf(stops);
            assert!((got / want - 1.0).abs() < 0.06, "{stops}: {got} vs {want}");
        }
    }

    #[test]
    fn dark_is_noisier_relative_to_signal_and_overexposure_clips() {
        let img = Image::<Rgb8>::filled(200, 100, 118);
        let dark = simulate(&img, SimCondition::Dark, 1).unwrap();
        let v: Vec<f64> = dark.as_slice().iter().map(|&v| v as f64).collect();
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
        assert!(
            sd / m > 0.05,
            "dark frame should be visibly noisy: mean {m} sd {sd}"
        );
        let over = simulate(&ramp(200, 100), SimCondition::Overexposed, 1).unwrap();
        let clipped = over.as_slice().iter().filter(|&&v| v == 255).count();
        assert!(clipped as f64 > 0.3 * over.as_slice().len() as f64);
    }

    #[test]
    fn direct_light_brightens_near_the_source_and_lifts_shadows() {
        let img = Image::<Rgb8>::filled(160, 120, 30);
        let d = Degradation::sample(SimCondition::Direct, 160, 120, 5);
        let s = d.sun.clone().unwrap();
        let out = apply(&img, &d).unwrap();
        let (sx, sy) = (
            s.x.clamp(0.0, 159.0) as usize,
            s.y.clamp(0.0, 119.0) as usize,
        );
        let near = out.pixel(sx, sy).unwrap()[0];
        assert!(near > 200, "{near}");
        assert!(mean_luma(&out) > 35.0);
    }

    #[test]
    fn a_light_source_is_never_drawn_behind_a_person() {
        // A person filling the middle of a 320x240 frame: many plain draws put the sun inside them.
        let people = [BBox::new(60.0, -40.0, 200.0, 280.0)];
        let mut redrawn = 0;
        for c in [SimCondition::Direct, SimCondition::Backlit] {
            for seed in 0..60 {
                let plain = Degradation::sample(c, 320, 240, seed);
                let d = Degradation::sample_in_view(c, 320, 240, seed, &people);
                let s = d.sun.as_ref().unwrap();
                assert!(!occluded_by(&people, s.x, s.y), "{c:?} {seed}");
                let p = plain.sun.as_ref().unwrap();
                if occluded_by(&people, p.x, p.y) {
                    redrawn += 1;
                } else {
                    assert_eq!(d, plain);
                }
            }
        }
        assert!(redrawn > 10, "{redrawn}");
        // Nobody in view: the plain draw.
        let d = Degradation::sample_in_view(SimCondition::Direct, 320, 240, 3, &[]);
        assert_eq!(d, Degradation::sample(SimCondition::Direct, 320, 240, 3));
    }

    #[test]
    fn backlight_clips_the_top_and_darkens_the_bottom() {
        let img = Image::<Rgb8>::filled(100, 100, 118);
        let out = simulate(&img, SimCondition::Backlit, 2).unwrap();
        let top = out.pixel(50, 0).unwrap()[1];
        let bottom = out.pixel(50, 99).unwrap()[1];
        assert!(top > 240 && bottom < 110, "{top} {bottom}");
    }

    #[test]
    fn ir_ignores_colour_casts_and_is_16_bit() {
        let img = ramp(64, 64);
        let ir = render_ir(&img, 0).unwrap();
        assert_eq!(ir.size(), (64, 64));
        let max = *ir.as_slice().iter().max().unwrap();
        assert!(max > 1000 && max < 10_000, "{max}");
        assert!(render_ir(&Image::new(3, 0), 0).is_err());
    }

    #[test]
    fn bad_parameters_are_errors() {
        let img = Image::<Rgb8>::filled(8, 8, 100);
        let mut d = Degradation::sample(SimCondition::Dark, 8, 8, 0);
        d.exposure_stops = f64::NAN;
        assert!(matches!(
            apply(&img, &d),
            Err(LightError::InvalidSpec {
                field: "exposure_stops",
                ..
            })
        ));
    }
}
