//! Seeded test signals (no external RNG crate: a SplitMix64 stream and Box–Muller).
#![allow(dead_code)]

/// Deterministic pseudo-random generator (SplitMix64, Steele et al. 2014).
pub struct Rng(u64);

impl Rng {
    /// A generator with a fixed seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    /// `n` standard normal samples.
    pub fn normals(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.normal()).collect()
    }
}

/// Simulates `y_t = Σ θ_k y_{t−k} + e_t`, unit-variance white `e`, after a burn-in.
pub fn simulate_ar(theta: &[f64], n: usize, seed: u64) -> Vec<f64> {
    let mut rng = Rng::new(seed);
    let burn = 2000;
    let p = theta.len();
    let mut y = vec![0.0; n + burn];
    for t in 0..n + burn {
        let mut v = rng.normal();
        for k in 0..p {
            if t > k {
                v += theta[k] * y[t - 1 - k];
            }
        }
        y[t] = v;
    }
    y.split_off(burn)
}
