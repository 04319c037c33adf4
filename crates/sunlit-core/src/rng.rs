//! The one seeded generator of Sunlit (SplitMix64, Steele et al. 2014): small, fast, and the same stream on every
//! platform, so a seed names a result (a RANSAC plane, a trained model, a simulated image). No OS entropy.

/// Deterministic pseudo-random numbers from a 64-bit seed.
///
/// ```
/// use sunlit_core::rng::SplitMix64;
/// let mut a = SplitMix64::new(0);
/// assert_eq!(a.next_u64(), 0xE220_A839_7B1D_CDAF); // SplitMix64's reference value for seed 0
/// let mut b = SplitMix64::derive(7, 1);
/// assert!(b.below(10) < 10 && (0.0..1.0).contains(&b.unit()));
/// ```
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// The stream of `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// An independent stream for sub-task `tag` of `seed` (so adding draws in one stage does not shift another).
    pub fn derive(seed: u64, tag: u64) -> Self {
        Self::derive_with(seed, tag, 0xA076_1D64_78BD_642F)
    }

    /// [`Self::derive`] with the tag mixed in by `multiplier` instead of its default odd constant (a different
    /// `multiplier` gives a different family of streams).
    pub fn derive_with(seed: u64, tag: u64, multiplier: u64) -> Self {
        let mut g = Self::new(seed ^ tag.wrapping_mul(multiplier));
        g.next_u64();
        g
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (0 when `n <= 1`), without modulo bias.
    pub fn below(&mut self, n: usize) -> usize {
        if n <= 1 {
            return 0;
        }
        let n = n as u64;
        let zone = u64::MAX - u64::MAX % n;
        loop {
            let v = self.next_u64();
            if v < zone {
                return (v % n) as usize;
            }
        }
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `(0, 1)` (never 0: safe under a logarithm).
    pub fn unit_open(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// One standard normal sample (Box–Muller on two open-interval draws).
    pub fn normal(&mut self) -> f64 {
        let (a, b) = (self.unit_open(), self.unit_open());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }

    /// Two independent standard normal samples (both Box–Muller outputs).
    pub fn normal_pair(&mut self) -> (f64, f64) {
        let u1 = self.unit().max(1e-300);
        let u2 = self.unit();
        let r = (-2.0 * u1.ln()).sqrt();
        let t = std::f64::consts::TAU * u2;
        (r * t.cos(), r * t.sin())
    }

    /// Fisher–Yates shuffle.
    pub fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            let j = self.below(i + 1);
            items.swap(i, j);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_known_first_value() {
        let mut a = SplitMix64::new(0);
        let mut b = SplitMix64::new(0);
        assert_eq!(a.next_u64(), 0xE220_A839_7B1D_CDAF);
        b.next_u64();
        assert_eq!(a.next_u64(), b.next_u64());
        let (mut c, mut d) = (SplitMix64::derive(5, 1), SplitMix64::derive(5, 2));
        assert_ne!(c.next_u64(), d.next_u64());
    }

    #[test]
    fn below_is_in_range_and_roughly_uniform() {
        let mut g = SplitMix64::new(7);
        let mut counts = [0usize; 5];
        for _ in 0..50_000 {
            counts[g.below(5)] += 1;
        }
        for c in counts {
            assert!((9_000..11_000).contains(&c), "{counts:?}");
        }
        assert_eq!(g.below(0), 0);
        assert!((0.0..1.0).contains(&g.unit()));
        let u = g.unit_open();
        assert!(u > 0.0 && u < 1.0);
    }

    #[test]
    fn normals_have_unit_variance() {
        let mut g = SplitMix64::new(11);
        let n = 40_000;
        let (mut s, mut s2) = (0.0, 0.0);
        for _ in 0..n / 2 {
            let (a, b) = g.normal_pair();
            let c = g.normal();
            for v in [a, b, c] {
                s += v;
                s2 += v * v;
            }
        }
        let m = s / (1.5 * n as f64);
        let var = s2 / (1.5 * n as f64) - m * m;
        assert!(m.abs() < 0.02 && (var - 1.0).abs() < 0.03, "{m} {var}");
    }

    #[test]
    fn shuffle_is_a_permutation() {
        let mut g = SplitMix64::new(3);
        let mut v: Vec<usize> = (0..100).collect();
        g.shuffle(&mut v);
        assert_ne!(v, (0..100).collect::<Vec<_>>());
        v.sort_unstable();
        assert_eq!(v, (0..100).collect::<Vec<_>>());
    }
}
