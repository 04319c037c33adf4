//! The one SIMD dispatch of Sunlit: which instruction set the hot kernels (HOG, resizing, registration) may use.
//!
//! Detected once per process, capped by the environment variable `SUNLIT_SIMD` (`scalar`, `avx2`, `avx512`), so the
//! narrower paths can be tested and compared on a CPU that has more. An unknown value is reported by
//! [`env_cap`] (the command line refuses it); the kernels then use what the CPU has.

/// An instruction-set level, narrowest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum SimdLevel {
    /// Portable code only.
    Scalar,
    /// AVX2 and FMA.
    Avx2,
    /// AVX-512 F, BW and VL (with AVX2 and FMA).
    Avx512,
}

impl SimdLevel {
    /// The name `SUNLIT_SIMD` takes.
    pub fn as_str(self) -> &'static str {
        match self {
            SimdLevel::Scalar => "scalar",
            SimdLevel::Avx2 => "avx2",
            SimdLevel::Avx512 => "avx512",
        }
    }
}

/// The cap `SUNLIT_SIMD` sets: `Ok(None)` when unset, `Err` naming the value when it is not a level.
pub fn env_cap() -> Result<Option<SimdLevel>, String> {
    parse_cap(std::env::var("SUNLIT_SIMD").ok().as_deref())
}

fn parse_cap(value: Option<&str>) -> Result<Option<SimdLevel>, String> {
    match value {
        None => Ok(None),
        Some(v) => match v {
            "scalar" => Ok(Some(SimdLevel::Scalar)),
            "avx2" => Ok(Some(SimdLevel::Avx2)),
            "avx512" => Ok(Some(SimdLevel::Avx512)),
            other => Err(format!(
                "SUNLIT_SIMD=`{other}` is not one of scalar, avx2, avx512"
            )),
        },
    }
}

/// What this CPU supports.
pub fn detected() -> SimdLevel {
    #[cfg(target_arch = "x86_64")]
    {
        let avx2 = std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma");
        if avx2
            && std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512bw")
            && std::arch::is_x86_feature_detected!("avx512vl")
        {
            return SimdLevel::Avx512;
        }
        if avx2 {
            return SimdLevel::Avx2;
        }
    }
    SimdLevel::Scalar
}

/// The level the kernels use: [`detected`], capped by `SUNLIT_SIMD` (decided once per process). A value that
/// is not a level means the portable path: never wider than asked (the CLI refuses it through [`env_cap`]).
pub fn level() -> SimdLevel {
    static LEVEL: std::sync::OnceLock<SimdLevel> = std::sync::OnceLock::new();
    *LEVEL.get_or_init(|| match env_cap() {
        Ok(Some(cap)) => cap.min(detected()),
        Ok(None) => detected(),
        Err(_) => SimdLevel::Scalar,
    })
}

/// Whether kernels may use AVX2 and FMA.
#[inline]
pub fn has_avx2() -> bool {
    level() >= SimdLevel::Avx2
}

/// Whether kernels may use AVX-512 F, BW and VL.
#[inline]
pub fn has_avx512() -> bool {
    level() >= SimdLevel::Avx512
}

/// Whether kernels may use AVX-512 VBMI (byte permutes) besides [`has_avx512`].
#[inline]
pub fn has_avx512_vbmi() -> bool {
    static VBMI: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    has_avx512()
        && *VBMI.get_or_init(|| {
            #[cfg(target_arch = "x86_64")]
            {
                std::arch::is_x86_feature_detected!("avx512vbmi")
            }
            #[cfg(not(target_arch = "x86_64"))]
            {
                false
            }
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_level_never_exceeds_the_cpu_or_the_cap() {
        assert!(level() <= detected());
        if let Ok(Some(cap)) = env_cap() {
            assert!(level() <= cap);
        }
        assert!(!has_avx512() || has_avx2());
        assert!(!has_avx512_vbmi() || has_avx512());
        assert!(SimdLevel::Scalar < SimdLevel::Avx2 && SimdLevel::Avx2 < SimdLevel::Avx512);
        // an unknown value runs the portable path, never the widest
        if env_cap().is_err() {
            assert_eq!(level(), SimdLevel::Scalar);
        }
    }

    #[test]
    fn the_cap_names_a_level_or_is_refused() {
        assert_eq!(parse_cap(None), Ok(None));
        assert_eq!(parse_cap(Some("avx2")), Ok(Some(SimdLevel::Avx2)));
        assert_eq!(parse_cap(Some("scalar")), Ok(Some(SimdLevel::Scalar)));
        let e = parse_cap(Some("avx-2")).unwrap_err();
        assert!(e.contains("avx-2"), "{e}");
    }
}
