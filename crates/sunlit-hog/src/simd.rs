//! Runtime CPU dispatch on stable Rust: hot kernels are written once as `#[inline(always)]` plain loops with
//! several accumulators (which LLVM vectorises) and compiled twice, for the baseline target and for AVX2+FMA.

/// True when the CPU has AVX2 and FMA (checked once; std caches the answer).
#[inline]
pub(crate) fn has_avx2() -> bool {
    #[cfg(any(target_arch = "x86_64", target_arch = "x86"))]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "x86")))]
    {
        false
    }
}

/// Defines `pub(crate) fn $name(args) -> ret` that calls `$imp` compiled with AVX2+FMA when available.
macro_rules! dispatch {
    ($(#[$m:meta])* fn $name:ident($($a:ident: $t:ty),*) -> $r:ty = $imp:path) => {
        $(#[$m])*
        pub(crate) fn $name($($a: $t),*) -> $r {
            #[cfg(any(target_arch = "x86_64", target_arch = "x86"))]
            {
                #[target_feature(enable = "avx2,fma")]
                unsafe fn avx2($($a: $t),*) -> $r {
                    $imp($($a),*)
                }
                if $crate::simd::has_avx2() {
                    // SAFETY: the CPU supports every feature `avx2` was compiled with (checked just above).
                    return unsafe { avx2($($a),*) };
                }
            }
            $imp($($a),*)
        }
    };
}
pub(crate) use dispatch;

/// Dot product with 16 independent accumulators (vectorises to 2x8 lanes).
#[inline(always)]
pub(crate) fn dot_impl(a: &[f32], b: &[f32]) -> f32 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0f32; 16];
    let ca = a.chunks_exact(16);
    let cb = b.chunks_exact(16);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for i in 0..16 {
            acc[i] += x[i] * y[i];
        }
    }
    let mut tail = 0f32;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    let mut s8 = [0f32; 8];
    for i in 0..8 {
        s8[i] = acc[i] + acc[i + 8];
    }
    ((s8[0] + s8[4]) + (s8[1] + s8[5])) + ((s8[2] + s8[6]) + (s8[3] + s8[7])) + tail
}

dispatch!(
    /// `sum a[i] * b[i]` over the shorter length.
    fn dot(a: &[f32], b: &[f32]) -> f32 = dot_impl
);

#[cfg(test)]
mod tests {
    #[test]
    fn dot_matches_naive() {
        let a: Vec<f32> = (0..253).map(|i| (i as f32 * 0.37).sin()).collect();
        let b: Vec<f32> = (0..253).map(|i| (i as f32 * 0.11).cos()).collect();
        let naive: f64 = a.iter().zip(&b).map(|(x, y)| *x as f64 * *y as f64).sum();
        assert!((super::dot(&a, &b) as f64 - naive).abs() < 1e-4);
        assert_eq!(super::dot(&a[..3], &b), super::dot_impl(&a[..3], &b[..3]));
    }
}
