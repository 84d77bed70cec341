//! Track lateral alignment irregularity: the ERRI B176 spectrum, seeded synthesis, measured
//! profiles, and fast interpolation along the track.
//!
//! ## Spectrum
//! ERRI B176 (ORE/ERRI report B176/RP1, 1989), one-sided, in m²/(rad/m):
//! S(Ω) = A·Ω_c² / ((Ω² + Ω_r²)·(Ω² + Ω_c²)), Ω_c = 0.8246 rad/m, Ω_r = 0.0206 rad/m,
//! A = 2.119e-7 m·rad (low level, good track) or 6.125e-7 m·rad (high level).
//! The variance of the alignment is ∫ S(Ω) dΩ over the synthesised band.
//!
//! ## Synthesis
//! A sum of cosines at the harmonics Ω_k = k·ΔΩ of a periodic grid, ΔΩ = 2π/(N·Δx), with
//! amplitudes √(2·S(Ω_k)·ΔΩ) for Ω_k in [0.01, 3] rad/m and seeded uniform random phases,
//! evaluated by one inverse FFT (exactly the sum of cosines at the grid points). The grid is
//! Δx = 0.05 m (more than 40 points per wavelength at 3 rad/m) over at least 6.5 km
//! (N ≥ 2¹⁷), so the realisation for a seed is the same for every run up to that length
//! whatever its speed or duration; longer runs use a longer grid (and another realisation).
//! Between grid points the profile is interpolated by Catmull–Rom cubics.

use crate::error::VehicleError;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use rustfft::FftPlanner;
use rustfft::num_complex::Complex;

/// Ω_c of ERRI B176 \[rad/m\].
pub const ERRI_OMEGA_C: f64 = 0.8246;
/// Ω_r of ERRI B176 \[rad/m\].
pub const ERRI_OMEGA_R: f64 = 0.0206;
/// Lowest synthesised spatial frequency \[rad/m\] (wavelength 628 m).
pub const OMEGA_MIN: f64 = 0.01;
/// Highest synthesised spatial frequency \[rad/m\] (wavelength 2.1 m).
pub const OMEGA_MAX: f64 = 3.0;
/// Grid spacing of synthesised profiles \[m\].
pub const GRID_DX_M: f64 = 0.05;
/// Smallest synthesis grid (points).
pub const MIN_GRID_POINTS: usize = 1 << 17;

/// ERRI B176 irregularity level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IrregularityLevel {
    /// Low level (good track): A = 2.119e-7 m·rad.
    Low,
    /// High level: A = 6.125e-7 m·rad.
    High,
}

impl IrregularityLevel {
    /// Both levels, best track first.
    pub const ALL: [IrregularityLevel; 2] = [IrregularityLevel::Low, IrregularityLevel::High];

    /// Name as written in TOML and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            IrregularityLevel::Low => "low",
            IrregularityLevel::High => "high",
        }
    }

    /// The level called `name` (`low`, `high`).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.name() == name)
    }

    /// The spectrum constant A \[m·rad\].
    pub fn constant_m_rad(self) -> f64 {
        match self {
            IrregularityLevel::Low => 2.119e-7,
            IrregularityLevel::High => 6.125e-7,
        }
    }

    /// One-sided PSD S(Ω) \[m²/(rad/m)\] at spatial frequency `omega` \[rad/m\].
    pub fn psd(self, omega: f64) -> f64 {
        erri_psd(self.constant_m_rad(), omega)
    }

    /// Closed-form variance ∫ S dΩ between `lo` and `hi` \[rad/m\] → \[m²\].
    pub fn band_variance(self, lo: f64, hi: f64) -> f64 {
        let (wc, wr) = (ERRI_OMEGA_C, ERRI_OMEGA_R);
        let prim = |w: f64| (w / wr).atan() / wr - (w / wc).atan() / wc;
        self.constant_m_rad() * wc * wc / (wc * wc - wr * wr) * (prim(hi) - prim(lo))
    }
}

/// ERRI B176 one-sided PSD with constant `a` \[m·rad\] at `omega` \[rad/m\].
pub fn erri_psd(a: f64, omega: f64) -> f64 {
    let (wc, wr) = (ERRI_OMEGA_C, ERRI_OMEGA_R);
    a * wc * wc / ((omega * omega + wr * wr) * (omega * omega + wc * wc))
}

/// A lateral alignment profile on a uniform distance grid.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackProfile {
    start_m: f64,
    dx_m: f64,
    values_m: Vec<f64>,
}

/// The largest resampled grid of a measured profile (2·10⁷ points, 160 MB).
pub const MAX_PROFILE_POINTS: usize = 20_000_000;

impl TrackProfile {
    /// A seeded ERRI B176 realisation covering at least `from_m`..`to_m` (distance along
    /// the track, m; negative distances are behind the start, where the trailing wheelsets
    /// are at t = 0). The realisation starts at `from_m`.
    pub fn synthesize(level: IrregularityLevel, seed: u64, from_m: f64, to_m: f64) -> Self {
        let dx = GRID_DX_M;
        let needed = ((to_m - from_m) / dx).ceil().max(1.0) as usize + 4;
        let n = needed.next_power_of_two().max(MIN_GRID_POINTS);
        let d_omega = 2.0 * std::f64::consts::PI / (n as f64 * dx);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut spec = vec![Complex::new(0.0, 0.0); n];
        for k in 1..n / 2 {
            // Draw a phase for every harmonic, used or not, so that the band limits do not
            // shift the random stream.
            let phase = 2.0 * std::f64::consts::PI * unit_f64(&mut rng);
            let omega = k as f64 * d_omega;
            if !(OMEGA_MIN..=OMEGA_MAX).contains(&omega) {
                continue;
            }
            let amp = (2.0 * level.psd(omega) * d_omega).sqrt();
            let c = Complex::from_polar(0.5 * amp, phase);
            spec[k] = c;
            spec[n - k] = c.conj();
        }
        FftPlanner::new().plan_fft_inverse(n).process(&mut spec);
        Self {
            start_m: from_m,
            dx_m: dx,
            values_m: spec.iter().map(|c| c.re).collect(),
        }
    }

    /// A measured profile: strictly increasing `distance_m`, finite `alignment_m`, at least
    /// 4 points. It is resampled (linearly) onto a uniform grid of the median spacing,
    /// clamped to [0.005, 0.5] m.
    pub fn from_samples(distance_m: &[f64], alignment_m: &[f64]) -> Result<Self, VehicleError> {
        if distance_m.len() != alignment_m.len() {
            return Err(VehicleError::Irregularity(format!(
                "{} distances but {} alignments",
                distance_m.len(),
                alignment_m.len()
            )));
        }
        if distance_m.len() < 4 {
            return Err(VehicleError::Irregularity(format!(
                "needs at least 4 points, got {}",
                distance_m.len()
            )));
        }
        for (i, (&x, &y)) in distance_m.iter().zip(alignment_m).enumerate() {
            if !x.is_finite() || !y.is_finite() {
                return Err(VehicleError::Irregularity(format!(
                    "point {} (data row {}) is not finite: distance {x} m, alignment {y} m",
                    i,
                    i + 1
                )));
            }
            if y.abs() > 0.1 {
                return Err(VehicleError::Irregularity(format!(
                    "point {i} (data row {}): alignment {y} m exceeds 0.1 m; is the column in metres (not mm)?",
                    i + 1
                )));
            }
            if i > 0 && x <= distance_m[i - 1] {
                return Err(VehicleError::Irregularity(format!(
                    "distance must increase strictly: data row {} has {x} m after {} m",
                    i + 1,
                    distance_m[i - 1]
                )));
            }
        }
        let mut gaps: Vec<f64> = distance_m.windows(2).map(|w| w[1] - w[0]).collect();
        gaps.sort_by(f64::total_cmp);
        let dx = gaps[gaps.len() / 2].clamp(0.005, 0.5);
        let (x0, x1) = (distance_m[0], distance_m[distance_m.len() - 1]);
        // Bound the grid (memory) before allocating it: 2·10⁷ points is 160 MB, 100 km at
        // the finest 5 mm spacing or 10 000 km at 0.5 m.
        let points = (x1 - x0) / dx;
        if points.is_nan() || points >= MAX_PROFILE_POINTS as f64 {
            return Err(VehicleError::Irregularity(format!(
                "the profile spans {} m at a median spacing of {dx} m: more than {MAX_PROFILE_POINTS} grid points (distances in mm? or far fewer points than the span needs?)",
                x1 - x0
            )));
        }
        let n = points.floor() as usize + 1;
        let mut values = Vec::with_capacity(n);
        let mut j = 0;
        for k in 0..n {
            let x = x0 + k as f64 * dx;
            while j + 2 < distance_m.len() && distance_m[j + 1] < x {
                j += 1;
            }
            let t = ((x - distance_m[j]) / (distance_m[j + 1] - distance_m[j])).clamp(0.0, 1.0);
            values.push(alignment_m[j] + t * (alignment_m[j + 1] - alignment_m[j]));
        }
        Ok(Self {
            start_m: x0,
            dx_m: dx,
            values_m: values,
        })
    }

    /// The same profile multiplied by `factor` (half/full/double scale: 0.5, 1, 2).
    pub fn scaled(mut self, factor: f64) -> Self {
        for v in &mut self.values_m {
            *v *= factor;
        }
        self
    }

    /// First covered distance \[m\].
    pub fn start_m(&self) -> f64 {
        self.start_m
    }
    /// Last covered distance \[m\].
    pub fn end_m(&self) -> f64 {
        self.start_m + (self.values_m.len() - 1) as f64 * self.dx_m
    }
    /// Grid spacing \[m\].
    pub fn dx_m(&self) -> f64 {
        self.dx_m
    }
    /// Grid values \[m\].
    pub fn values_m(&self) -> &[f64] {
        &self.values_m
    }

    /// Checks that the profile covers `from_m`..`to_m`.
    pub fn check_covers(&self, from_m: f64, to_m: f64) -> Result<(), VehicleError> {
        if from_m < self.start_m() - 1e-9 || to_m > self.end_m() + 1e-9 {
            return Err(VehicleError::IrregularityTooShort {
                have_from_m: self.start_m(),
                have_to_m: self.end_m(),
                need_from_m: from_m,
                need_to_m: to_m,
            });
        }
        Ok(())
    }

    /// Alignment at distance `x_m` \[m\] (Catmull–Rom interpolation; held constant beyond
    /// the ends).
    #[inline]
    pub fn at(&self, x_m: f64) -> f64 {
        let n = self.values_m.len();
        let u = (x_m - self.start_m) / self.dx_m;
        if u <= 0.0 {
            return self.values_m[0];
        }
        let i = u.floor() as usize;
        if i + 1 >= n {
            return self.values_m[n - 1];
        }
        let t = u - i as f64;
        let p1 = self.values_m[i];
        let p2 = self.values_m[i + 1];
        let p0 = if i > 0 {
            self.values_m[i - 1]
        } else {
            2.0 * p1 - p2
        };
        let p3 = if i + 2 < n {
            self.values_m[i + 2]
        } else {
            2.0 * p2 - p1
        };
        let t2 = t * t;
        let t3 = t2 * t;
        0.5 * ((2.0 * p1)
            + (-p0 + p2) * t
            + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t2
            + (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * t3)
    }
}

/// A uniform random number in [0, 1) from the top 53 bits.
pub(crate) fn unit_f64(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}
