//! Runtime CPU dispatch on stable Rust: hot kernels are written once as `#[inline(always)]` plain loops with
//! several accumulators (which LLVM vectorises) and compiled three times: baseline, AVX2+FMA, and AVX-512.

/// What the CPU offers: 2 = AVX-512 (F, BW, VL) with AVX2 and FMA, 1 = AVX2 and FMA, 0 = neither.
pub(crate) fn cpu_level() -> u8 {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512bw")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
        {
            return 2;
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return 1;
        }
    }
    0
}

/// The cap `SUNLIT_SIMD` asks for: `avx512` (or unset: the widest), `avx2`, `scalar`. Anything else is an
/// error, and the kernels then run the portable path (never wider than asked).
fn requested() -> Result<u8, String> {
    parse_request(std::env::var("SUNLIT_SIMD").ok().as_deref())
}

fn parse_request(v: Option<&str>) -> Result<u8, String> {
    match v {
        None | Some("") | Some("avx512") => Ok(2),
        Some("avx2") => Ok(1),
        Some("scalar") => Ok(0),
        Some(other) => Err(format!(
            "SUNLIT_SIMD=`{other}` is not one of avx512, avx2, scalar"
        )),
    }
}

/// The widest instruction set the kernels may use: detected once, capped by `SUNLIT_SIMD=avx2|scalar` so the
/// narrower paths can be tested (and compared) on a CPU that has more.
fn level() -> u8 {
    static LEVEL: std::sync::OnceLock<u8> = std::sync::OnceLock::new();
    *LEVEL.get_or_init(|| requested().unwrap_or(0).min(cpu_level()))
}

/// The instruction set the HOG kernels use in this process (`avx512`, `avx2` or `scalar`), or why `SUNLIT_SIMD`
/// was refused (the portable path is then used). Callers that print may report it; the crate itself prints
/// nothing.
pub fn simd_level() -> Result<&'static str, String> {
    requested()?;
    Ok(match level() {
        2 => "avx512",
        1 => "avx2",
        _ => "scalar",
    })
}

/// True when the kernels may use AVX2 and FMA.
#[inline]
pub(crate) fn has_avx2() -> bool {
    level() >= 1
}

/// True when the kernels may use AVX-512 F, BW and VL (with AVX2 and FMA).
#[inline]
pub(crate) fn has_avx512() -> bool {
    level() >= 2
}

/// Defines `pub(crate) fn $name(args) -> ret` that calls `$imp` compiled with AVX2+FMA when available.
macro_rules! dispatch {
    ($(#[$m:meta])* fn $name:ident($($a:ident: $t:ty),*) -> $r:ty = $imp:path) => {
        $(#[$m])*
        pub(crate) fn $name($($a: $t),*) -> $r {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2,fma")]
                unsafe fn avx512($($a: $t),*) -> $r {
                    $imp($($a),*)
                }
                if $crate::simd::has_avx512() {
                    // SAFETY: the CPU supports every feature `avx512` was compiled with (checked just above).
                    return unsafe { avx512($($a),*) };
                }
            }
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
    let mut t4 = [0f32; 4];
    let (qa, qb) = (ra.chunks_exact(4), rb.chunks_exact(4));
    let (ta, tb) = (qa.remainder(), qb.remainder());
    for (x, y) in qa.zip(qb) {
        for i in 0..4 {
            t4[i] += x[i] * y[i];
        }
    }
    let mut tail = (t4[0] + t4[1]) + (t4[2] + t4[3]);
    for (x, y) in ta.iter().zip(tb) {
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

/// Four dot products of `w` with `a[k][off[k]..]`, sharing each load of `w` (register blocking).
#[inline(always)]
pub(crate) fn dot4_impl(w: &[f32], a: &[f32], off: [usize; 4]) -> [f32; 4] {
    let n = w.len();
    if off.iter().any(|&o| o + n > a.len()) {
        return [0.0; 4];
    }
    let s: [&[f32]; 4] = [
        &a[off[0]..off[0] + n],
        &a[off[1]..off[1] + n],
        &a[off[2]..off[2] + n],
        &a[off[3]..off[3] + n],
    ];
    let mut acc = [[0f32; 8]; 4];
    let n8 = n - n % 8;
    let mut k = 0;
    while k < n8 {
        let wk = &w[k..k + 8];
        for (acc_i, si) in acc.iter_mut().zip(&s) {
            let x = &si[k..k + 8];
            for l in 0..8 {
                acc_i[l] += x[l] * wk[l];
            }
        }
        k += 8;
    }
    let mut out = [0f32; 4];
    for i in 0..4 {
        let a = &acc[i];
        let mut t = ((a[0] + a[4]) + (a[1] + a[5])) + ((a[2] + a[6]) + (a[3] + a[7]));
        for j in n8..n {
            t += s[i][j] * w[j];
        }
        out[i] = t;
    }
    out
}

/// Four dot products of `w` with windows of `a` at offsets `off` (all must fit; zeros otherwise).
pub(crate) fn dot4(w: &[f32], a: &[f32], off: [usize; 4]) -> [f32; 4] {
    #[cfg(target_arch = "x86_64")]
    {
        if has_avx2() && off.iter().all(|&o| o + w.len() <= a.len()) {
            // SAFETY: AVX2 and FMA are present (checked) and every load stays inside `w` and `a` (checked).
            return unsafe { dot4_avx2(w, a, off) };
        }
    }
    dot4_impl(w, a, off)
}

/// Linear scores of four windows without bias: block row `by` of each window is `rows[by][off[k]..][..row_len]`,
/// its weights `w[by * row_len..][..row_len]`. `None` (nothing computed) without AVX-512, with more than 32 block
/// rows, or when a slice is too short.
pub(crate) fn window_dots4(
    w: &[f32],
    row_len: usize,
    rows: &[&[f32]],
    off: [usize; 4],
) -> Option<[f32; 4]> {
    #[cfg(target_arch = "x86_64")]
    {
        let fits = rows.len() <= 32
            && w.len() >= rows.len() * row_len
            && rows
                .iter()
                .all(|r| off.iter().all(|&o| o + row_len <= r.len()));
        if fits && has_avx512() {
            // SAFETY: AVX-512 F present; every (masked) load stays inside `w` and the rows (checked above).
            return Some(unsafe { window_dots4_avx512(w, row_len, rows, off) });
        }
    }
    let _ = (w, row_len, rows, off);
    None
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn window_dots4_avx512(
    w: &[f32],
    row_len: usize,
    rows: &[&[f32]],
    off: [usize; 4],
) -> [f32; 4] {
    use std::arch::x86_64::*;
    let mut c = [_mm512_setzero_ps(); 4];
    let tail = row_len % 16;
    let tail_mask: __mmask16 = ((1u32 << tail) - 1) as __mmask16;
    for (by, row) in rows.iter().enumerate() {
        let wp = w.as_ptr().add(by * row_len);
        let rp = row.as_ptr();
        let p = [
            rp.add(off[0]),
            rp.add(off[1]),
            rp.add(off[2]),
            rp.add(off[3]),
        ];
        let mut k = 0;
        while k + 16 <= row_len {
            let wk = _mm512_loadu_ps(wp.add(k));
            for i in 0..4 {
                c[i] = _mm512_fmadd_ps(_mm512_loadu_ps(p[i].add(k)), wk, c[i]);
            }
            k += 16;
        }
        if tail != 0 {
            let wk = _mm512_maskz_loadu_ps(tail_mask, wp.add(k));
            for i in 0..4 {
                c[i] = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(tail_mask, p[i].add(k)), wk, c[i]);
            }
        }
    }
    [
        _mm512_reduce_add_ps(c[0]),
        _mm512_reduce_add_ps(c[1]),
        _mm512_reduce_add_ps(c[2]),
        _mm512_reduce_add_ps(c[3]),
    ]
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn dot4_avx2(w: &[f32], a: &[f32], off: [usize; 4]) -> [f32; 4] {
    use std::arch::x86_64::*;
    let n = w.len();
    let n8 = n - n % 8;
    let wp = w.as_ptr();
    let ap = a.as_ptr();
    let p = [
        ap.add(off[0]),
        ap.add(off[1]),
        ap.add(off[2]),
        ap.add(off[3]),
    ];
    let (mut c0, mut c1, mut c2, mut c3) = (
        _mm256_setzero_ps(),
        _mm256_setzero_ps(),
        _mm256_setzero_ps(),
        _mm256_setzero_ps(),
    );
    let mut k = 0;
    while k < n8 {
        let wk = _mm256_loadu_ps(wp.add(k));
        c0 = _mm256_fmadd_ps(_mm256_loadu_ps(p[0].add(k)), wk, c0);
        c1 = _mm256_fmadd_ps(_mm256_loadu_ps(p[1].add(k)), wk, c1);
        c2 = _mm256_fmadd_ps(_mm256_loadu_ps(p[2].add(k)), wk, c2);
        c3 = _mm256_fmadd_ps(_mm256_loadu_ps(p[3].add(k)), wk, c3);
        k += 8;
    }
    let mut out = [0f32; 4];
    for (i, c) in [c0, c1, c2, c3].into_iter().enumerate() {
        let mut lanes = [0f32; 8];
        _mm256_storeu_ps(lanes.as_mut_ptr(), c);
        let mut t = ((lanes[0] + lanes[4]) + (lanes[1] + lanes[5]))
            + ((lanes[2] + lanes[6]) + (lanes[3] + lanes[7]));
        for j in n8..n {
            t += *p[i].add(j) * *wp.add(j);
        }
        out[i] = t;
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_level_in_use_is_the_one_asked_for() {
        assert_eq!(super::parse_request(Some("avx2")), Ok(1));
        assert_eq!(super::parse_request(None), Ok(2));
        let e = super::parse_request(Some("avx-2")).unwrap_err();
        assert!(e.contains("avx-2"), "{e}");
        // this process: the scripts/test.sh passes run with SUNLIT_SIMD=avx2 and scalar
        match super::requested() {
            Ok(want) => {
                let names = ["scalar", "avx2", "avx512"];
                let level = want.min(super::cpu_level()) as usize;
                assert_eq!(super::simd_level().unwrap(), names[level]);
            }
            Err(_) => assert!(super::simd_level().is_err() && !super::has_avx2()),
        }
    }

    #[test]
    fn dot_matches_naive() {
        let a: Vec<f32> = (0..253).map(|i| (i as f32 * 0.37).sin()).collect();
        let b: Vec<f32> = (0..253).map(|i| (i as f32 * 0.11).cos()).collect();
        let naive: f64 = a.iter().zip(&b).map(|(x, y)| *x as f64 * *y as f64).sum();
        assert!((super::dot(&a, &b) as f64 - naive).abs() < 1e-4);
        assert_eq!(super::dot(&a[..3], &b), super::dot_impl(&a[..3], &b[..3]));
    }
}
