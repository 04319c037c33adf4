use crate::error::option;
use crate::Result;

/// How registered depth fills the colour grid, which is about 3x denser than the depth grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Upsample {
    /// One colour pixel per depth pixel (the nearest to its projection); the rest stay 0. OpenCV's `registerDepth`.
    None,
    /// Every colour pixel inside a continuous surface patch (a triangle of three neighbouring depth pixels without a
    /// depth jump) gets the depth of the patch's nearest depth pixel.
    Nearest,
    /// As `Nearest`, but the depth is interpolated across the patch (linear in 1/z, which is exact for planes);
    /// patches spanning a depth discontinuity are not filled.
    Bilinear,
    /// `Bilinear`, then the holes near surfaces (depth edges, shadows) are filled by a joint-bilateral filter guided
    /// by the colour image, so depth edges follow colour edges.
    JointBilateral,
}

impl std::str::FromStr for Upsample {
    type Err = crate::RegisterError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "none" => Ok(Self::None),
            "nearest" => Ok(Self::Nearest),
            "bilinear" => Ok(Self::Bilinear),
            "joint-bilateral" => Ok(Self::JointBilateral),
            other => Err(option(
                "upsample",
                format!("`{other}` is not one of none, nearest, bilinear, joint-bilateral"),
            )),
        }
    }
}

/// How hidden depth points are kept out of the colour view when [`Upsample::None`] is used (the other modes
/// always rasterise surface patches, which hides them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Occlusion {
    /// A z-buffer per colour pixel only (OpenCV's behaviour). With sparse splats, background points can land in the
    /// gaps between foreground points and show through the foreground.
    PixelZBuffer,
    /// A point is dropped when the surface patches (including those across depth edges) put something nearer
    /// than it at its colour pixel (like libfreenect2's filter, but with exact patch footprints).
    Footprint,
}

impl std::str::FromStr for Occlusion {
    type Err = crate::RegisterError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "zbuffer" => Ok(Self::PixelZBuffer),
            "footprint" => Ok(Self::Footprint),
            other => Err(option(
                "occlusion",
                format!("`{other}` is not one of zbuffer, footprint"),
            )),
        }
    }
}

/// Registration options as a user gives them; validate with [`RegisterSpec::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegisterOptions {
    /// How registered depth fills the colour grid.
    pub upsample: Upsample,
    /// Only used with [`Upsample::None`].
    pub occlusion: Occlusion,
    /// A patch whose depths differ by more than this fraction of its nearest depth spans a discontinuity.
    pub max_jump: f64,
    /// A point more than this fraction behind the surface in front of it is hidden.
    pub occlusion_tolerance: f64,
    /// Joint-bilateral window radius, colour pixels.
    pub jbu_radius: usize,
    /// Joint-bilateral spatial sigma, colour pixels.
    pub jbu_sigma_space: f64,
    /// Joint-bilateral range sigma on the colour difference (sum of |dR|+|dG|+|dB|, 8-bit levels).
    pub jbu_sigma_color: f64,
}

impl Default for RegisterOptions {
    fn default() -> Self {
        Self {
            upsample: Upsample::Bilinear,
            occlusion: Occlusion::Footprint,
            max_jump: 0.03,
            occlusion_tolerance: 0.01,
            jbu_radius: 3,
            jbu_sigma_space: 2.5,
            jbu_sigma_color: 24.0,
        }
    }
}

/// Validated registration options.
///
/// ```
/// use sunlit_register::{RegisterOptions, RegisterSpec, Upsample};
/// let spec = RegisterSpec::new(RegisterOptions { upsample: Upsample::Nearest, ..Default::default() }).unwrap();
/// assert_eq!(spec.upsample(), Upsample::Nearest);
/// assert!(RegisterSpec::new(RegisterOptions { max_jump: f64::NAN, ..Default::default() }).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RegisterSpec {
    pub(crate) opts: RegisterOptions,
}

impl RegisterSpec {
    /// Validates `opts`: the fractions finite in (0, 1), the joint-bilateral radius 1..=8, its sigmas finite and > 0;
    /// otherwise [`crate::RegisterError::InvalidOption`] naming the field.
    pub fn new(opts: RegisterOptions) -> Result<Self> {
        let frac = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 && v < 1.0 {
                Ok(())
            } else {
                Err(option(field, format!("must be in (0, 1), got {v}")))
            }
        };
        frac("max_jump", opts.max_jump)?;
        frac("occlusion_tolerance", opts.occlusion_tolerance)?;
        if opts.jbu_radius == 0 || opts.jbu_radius > 8 {
            return Err(option(
                "jbu_radius",
                format!("must be 1..=8 px, got {}", opts.jbu_radius),
            ));
        }
        for (field, v) in [
            ("jbu_sigma_space", opts.jbu_sigma_space),
            ("jbu_sigma_color", opts.jbu_sigma_color),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(option(field, format!("must be finite and > 0, got {v}")));
            }
        }
        Ok(Self { opts })
    }

    /// OpenCV `registerDepth` conventions: no upsampling, per-pixel z-buffer only (for parity tests).
    pub fn opencv() -> Self {
        Self {
            opts: RegisterOptions {
                upsample: Upsample::None,
                occlusion: Occlusion::PixelZBuffer,
                ..RegisterOptions::default()
            },
        }
    }

    /// The default options with another upsampling mode.
    pub fn with_upsample(upsample: Upsample) -> Self {
        Self {
            opts: RegisterOptions {
                upsample,
                ..RegisterOptions::default()
            },
        }
    }

    /// The upsampling mode.
    pub fn upsample(&self) -> Upsample {
        self.opts.upsample
    }
    /// The validated options.
    pub fn options(&self) -> &RegisterOptions {
        &self.opts
    }
}
