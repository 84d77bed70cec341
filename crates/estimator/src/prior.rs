//! Coupled force prior: a vector first-order Gauss–Markov model of the eight force
//! channels, learned offline from simulated (or measured) force histories.
//!
//! # What is modelled
//!
//! The channels `f = [F₁ … F₄, M₁ … M₄]` (lateral force \[N\] and yaw torque \[N·m\] of
//! the rail on each wheelset) as one stationary process
//!
//! ```text
//! ḟ = A_f f + w,   E[w(t) w(s)ᵀ] = Q δ(t − s)
//! ```
//!
//! with a full 8×8 drift `A_f` and intensity `Q`. The per-channel Gauss–Markov prior of
//! [`crate::tuning::ForceModel`] is the special case of a diagonal `A_f = −I/τ`,
//! `Q = diag(2σ²/τ)`. The coupled prior carries what one channel says about another: on
//! a bogie the leading and trailing wheelsets' forces and the yaw torques are driven by the
//! same track and suspension, and the filter's weak direction — the split, per bogie,
//! between the lateral-force couple and the yaw torques (`docs/estimator.md`) — is exactly
//! what these correlations pin down.
//!
//! # How it is fitted ([`fit_coupled_prior`])
//!
//! From training force histories sampled at `Ts`, each run centred on its own mean:
//!
//! 1. `C₀ = Σ_r w_r Σ_k f_k f_kᵀ`, `C_h = Σ_r w_r Σ_k f_{k+h} f_kᵀ` (lag `h` samples; the
//!    same `k` range for both);
//! 2. `Φ_h = C_h C₀⁻¹` — the least-squares regression of `f_{k+h}` on `f_k`, which for a
//!    process of this model equals `e^{A_f h Ts}`;
//! 3. `A_f = log(Φ_h) / (h Ts)` (principal logarithm, [`crate::expm::logm`]); refused if
//!    an eigenvalue of `A_f` has a real part ≥ 0 (the data do not decay over the lag);
//! 4. `Σ` = the weighted covariance, `Q = −(A_f Σ + Σ A_fᵀ)` (the stationary Lyapunov
//!    equation solved for `Q`), symmetrised, its eigenvalues raised to at least `10⁻⁶`
//!    of the largest (the model process is then exactly stationary only up to that
//!    clipping; [`CoupledPriorFit::clipped_eigenvalues`] says how many were raised).
//!
//! A first-order model matches the autocovariance at lags `0` and `h` exactly and
//! extrapolates exponentially in between and beyond: the lag sets the time scale the
//! prior is faithful at. Measured (`docs/estimator.md`): a lag of 1.5 m of track
//! (`h Ts = 1.5 m / V`, 0.05 s at 30 m/s) serves 20–50 m/s; longer lags let low-frequency
//! drift in.
//!
//! # Assumptions
//!
//! The training runs represent the operating envelope the prior is for (vehicle, speed,
//! track quality, the mix of adhesion conditions) — the prior is a property of the
//! vehicle and its service, like a suspension parameter, and is not adapted at run time.
//! It never sees the adhesion label, the creep law or the truth of the data it is used
//! on; the bundled priors are fitted on the simulated Mk3 with seeds the acceptance tests
//! do not use.
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::design::N_CHANNELS;
use crate::error::EstimatorError;
use crate::expm::logm;
use crate::validate;

/// A coupled first-order Gauss–Markov prior of the 8 force channels
/// `[F₁ … F₄, M₁ … M₄]` (module docs).
///
/// | Name | Unit (row i, column j) | Condition |
/// |---|---|---|
/// | `drift_1ps` | `unit_i / (unit_j · s)` (N, N·m) | finite, within ±1e6; every eigenvalue Re < 0 |
/// | `intensity` | `unit_i · unit_j / s` | finite, within ±1e20, symmetric, positive semidefinite, non-zero |
/// | stationary rms `√Σ_cc` | N (F), N·m (M) | within [1e-3, 1e6] N, [1e-3, 1e7] N·m (the per-channel prior's ranges) |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct CoupledPrior {
    /// Drift `A_f`, row-major: `drift_1ps[i][j]` = ∂ḟᵢ/∂fⱼ.
    pub drift_1ps: [[f64; N_CHANNELS]; N_CHANNELS],
    /// White-noise intensity `Q`, row-major, symmetric.
    pub intensity: [[f64; N_CHANNELS]; N_CHANNELS],
}

/// Result of [`fit_coupled_prior`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct CoupledPriorFit {
    /// The fitted prior.
    pub prior: CoupledPrior,
    /// Lag used \[samples\].
    pub lag_samples: usize,
    /// Samples used (over all runs).
    pub samples: usize,
    /// Eigenvalues of `Q` raised to the floor (0 = the data were exactly consistent).
    pub clipped_eigenvalues: usize,
    /// Largest real part of the drift's eigenvalues \[1/s\] (< 0).
    pub slowest_decay_1ps: f64,
    /// Weighted covariance of the training data (channels × channels).
    pub covariance: [[f64; N_CHANNELS]; N_CHANNELS],
}

/// How the training runs are weighted in the pooled covariances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum RunWeighting {
    /// Every sample counts once: loud runs dominate.
    Equal,
    /// Each run's samples by `1 / rms` (rms over all 8 channels of that run, in N and
    /// N·m): quiet runs (wet, low adhesion) are heard, yet louder ones still count more.
    /// Measured better than equal weights or `1/rms²` (`docs/estimator.md`).
    #[default]
    InverseRms,
}

/// Options of [`fit_coupled_prior`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct PriorFitOptions {
    /// Lag of the fit \[s\], > 0; rounded to whole samples (at least one).
    pub lag_s: f64,
    /// Run weighting.
    pub weighting: RunWeighting,
}

impl PriorFitOptions {
    /// Options from a lag \[s\] and the default weighting.
    #[must_use]
    pub fn new(lag_s: f64) -> Self {
        Self {
            lag_s,
            weighting: RunWeighting::default(),
        }
    }

    /// The same options with another run weighting.
    #[must_use]
    pub fn with_weighting(mut self, weighting: RunWeighting) -> Self {
        self.weighting = weighting;
        self
    }

    /// Options with the lag given as a distance of track at speed `speed_mps`
    /// (`lag_s = distance / speed`).
    #[must_use]
    pub fn from_distance(lag_distance_m: f64, speed_mps: f64) -> Self {
        Self::new(lag_distance_m / speed_mps)
    }
}

/// The lag distance the bundled priors are fitted with \[m\] (module docs).
pub const DEFAULT_LAG_DISTANCE_M: f64 = 1.5;

/// Largest accepted drift entry \[1/s\] (physical drifts are ≲ 1e4 1/s).
const MAX_DRIFT_1PS: f64 = 1e6;
/// Largest accepted intensity entry (physical intensities are ≲ 1e12 N²/s).
const MAX_INTENSITY: f64 = 1e20;

/// Smallest accepted stationary rms of a channel (N or N·m).
const MIN_STATIONARY_RMS: f64 = 1e-3;
/// Largest accepted stationary rms of a force channel \[N\] (as `force_rms_n`).
const MAX_FORCE_RMS_N: f64 = 1e6;
/// Largest accepted stationary rms of a torque channel \[N·m\] (as `torque_rms_nm`).
const MAX_TORQUE_RMS_NM: f64 = 1e7;

/// Floor of `Q`'s eigenvalues relative to its largest.
const INTENSITY_FLOOR: f64 = 1e-6;

fn to_matrix(m: &[[f64; N_CHANNELS]; N_CHANNELS]) -> DMatrix<f64> {
    DMatrix::from_fn(N_CHANNELS, N_CHANNELS, |i, j| m[i][j])
}

fn to_array(m: &DMatrix<f64>) -> [[f64; N_CHANNELS]; N_CHANNELS] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

impl CoupledPrior {
    /// A prior from its matrices (checked).
    ///
    /// # Errors
    ///
    /// As [`CoupledPrior::check`].
    pub fn new(
        drift_1ps: [[f64; N_CHANNELS]; N_CHANNELS],
        intensity: [[f64; N_CHANNELS]; N_CHANNELS],
    ) -> Result<Self, EstimatorError> {
        let p = Self {
            drift_1ps,
            intensity,
        };
        p.check()?;
        Ok(p)
    }

    /// The diagonal special case: channel `c` a Gauss–Markov process of correlation time
    /// `tau_s` and stationary rms `rms[c]`.
    #[must_use]
    pub fn diagonal(tau_s: f64, rms: &[f64; N_CHANNELS]) -> Self {
        let mut drift_1ps = [[0.0; N_CHANNELS]; N_CHANNELS];
        let mut intensity = [[0.0; N_CHANNELS]; N_CHANNELS];
        for c in 0..N_CHANNELS {
            drift_1ps[c][c] = -1.0 / tau_s;
            intensity[c][c] = 2.0 * rms[c] * rms[c] / tau_s;
        }
        Self {
            drift_1ps,
            intensity,
        }
    }

    /// Drift `A_f` as a matrix.
    #[must_use]
    pub fn drift(&self) -> DMatrix<f64> {
        to_matrix(&self.drift_1ps)
    }

    /// Intensity `Q` as a matrix.
    #[must_use]
    pub fn intensity_matrix(&self) -> DMatrix<f64> {
        to_matrix(&self.intensity)
    }

    /// Checks the conditions of the table on [`CoupledPrior`].
    ///
    /// # Errors
    ///
    /// [`EstimatorError::InvalidTuning`] naming `force_model.coupled.drift_1ps` or
    /// `force_model.coupled.intensity`, the offending value and the condition.
    pub fn check(&self) -> Result<(), EstimatorError> {
        let bad = |field, value, expected| EstimatorError::InvalidTuning {
            field,
            value,
            expected,
        };
        for row in &self.drift_1ps {
            for &v in row {
                if !(v.is_finite() && v.abs() <= MAX_DRIFT_1PS) {
                    return Err(bad(
                        "force_model.coupled.drift_1ps",
                        v,
                        "finite entries within ±1e6 1/s",
                    ));
                }
            }
        }
        let mut qmax = 0.0_f64;
        for (i, row) in self.intensity.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                if !(v.is_finite() && v.abs() <= MAX_INTENSITY) {
                    return Err(bad(
                        "force_model.coupled.intensity",
                        v,
                        "finite entries within ±1e20",
                    ));
                }
                qmax = qmax.max(v.abs());
                let t = self.intensity[j][i];
                if (v - t).abs() > 1e-9 * (v.abs().max(t.abs())) {
                    return Err(bad(
                        "force_model.coupled.intensity",
                        v,
                        "a symmetric matrix (intensity[i][j] = intensity[j][i])",
                    ));
                }
            }
        }
        if qmax <= 0.0 {
            return Err(bad(
                "force_model.coupled.intensity",
                qmax,
                "a non-zero matrix",
            ));
        }
        // Bounded iterations (nalgebra's unbounded QR never returns on some finite
        // matrices, e.g. a cyclic permutation drift).
        let Ok(eig) = validate::symmetric_eigen(&self.intensity_matrix(), "Q (coupled prior)")
        else {
            return Err(bad(
                "force_model.coupled.intensity",
                f64::NAN,
                "a matrix whose eigenvalues can be computed",
            ));
        };
        let lmax = eig.eigenvalues.max();
        let lmin = eig.eigenvalues.min();
        if lmin < -1e-9 * lmax {
            return Err(bad(
                "force_model.coupled.intensity",
                lmin,
                "a positive semidefinite matrix (eigenvalue >= 0)",
            ));
        }
        let Ok(re) = slowest_decay(&self.drift(), "A_f (coupled prior)") else {
            return Err(bad(
                "force_model.coupled.drift_1ps",
                f64::NAN,
                "a matrix whose eigenvalues can be computed (the QR iteration did not converge)",
            ));
        };
        if re.is_nan() || re >= 0.0 {
            return Err(bad(
                "force_model.coupled.drift_1ps",
                re,
                "a stable matrix (every eigenvalue with real part < 0)",
            ));
        }
        // The stationary rms sets the filter's state scale: it must be finite and within
        // the per-channel prior's ranges (a barely stable drift, e.g. a rate of 1e-300
        // 1/s, or a channel the intensity never reaches, gives an infinite or zero rms and
        // non-finite design matrices).
        let rms = self.stationary_rms().map_err(|_| {
            bad(
                "force_model.coupled.drift_1ps",
                re,
                "a drift whose stationary Lyapunov equation is solvable",
            )
        })?;
        for (c, &v) in rms.iter().enumerate() {
            // Channels 0..4 are forces, 4..8 torques.
            let hi = if c < N_CHANNELS / 2 {
                MAX_FORCE_RMS_N
            } else {
                MAX_TORQUE_RMS_NM
            };
            if !(v.is_finite() && (MIN_STATIONARY_RMS..=hi).contains(&v)) {
                return Err(bad(
                    "force_model.coupled",
                    v,
                    "a stationary rms per channel within [1e-3, 1e6] N (forces) and [1e-3, 1e7] N·m (torques)",
                ));
            }
        }
        Ok(())
    }

    /// Stationary covariance `Σ` of the prior: the solution of
    /// `A_f Σ + Σ A_fᵀ + Q = 0` (Kronecker form, 64 unknowns, LU).
    ///
    /// # Errors
    ///
    /// [`EstimatorError::PriorFit`] if the Lyapunov operator is singular (a drift
    /// eigenvalue pair summing to zero; excluded by [`CoupledPrior::check`]).
    pub fn stationary_covariance(&self) -> Result<DMatrix<f64>, EstimatorError> {
        lyapunov(&self.drift(), &self.intensity_matrix())
    }

    /// Stationary rms per channel, `√Σ_cc` (N, N·m).
    ///
    /// # Errors
    ///
    /// As [`CoupledPrior::stationary_covariance`].
    pub fn stationary_rms(&self) -> Result<[f64; N_CHANNELS], EstimatorError> {
        let s = self.stationary_covariance()?;
        Ok(std::array::from_fn(|c| s[(c, c)].max(0.0).sqrt()))
    }
}

/// The largest real part of the eigenvalues of `a` (NaN if any is NaN), by the bounded
/// QR iteration.
fn slowest_decay(a: &DMatrix<f64>, matrix: &'static str) -> Result<f64, EstimatorError> {
    Ok(validate::complex_eigenvalues(a, matrix)?
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, |m, r| {
            if r.is_nan() || m.is_nan() {
                f64::NAN
            } else {
                m.max(r)
            }
        }))
}

/// Solves `A X + X Aᵀ + Q = 0` for `X` (small dense systems only).
fn lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, EstimatorError> {
    let n = a.nrows();
    // vec(A X + X Aᵀ) = (I ⊗ A + A ⊗ I) vec(X), column-major vec.
    let mut k = DMatrix::<f64>::zeros(n * n, n * n);
    for j in 0..n {
        for i in 0..n {
            let row = j * n + i;
            for m in 0..n {
                k[(row, j * n + m)] += a[(i, m)];
                k[(row, m * n + i)] += a[(j, m)];
            }
        }
    }
    let rhs = DMatrix::from_fn(n * n, 1, |r, _| -q[(r % n, r / n)]);
    let x = k.lu().solve(&rhs).ok_or_else(|| EstimatorError::PriorFit {
        what: "the Lyapunov equation of the drift is singular".into(),
    })?;
    let x = DMatrix::from_fn(n, n, |i, j| x[(j * n + i, 0)]);
    Ok((&x + x.transpose()) * 0.5)
}

/// Fits a [`CoupledPrior`] to training force histories (module docs).
///
/// `runs[r][k]` is sample `k` of run `r`: `[F₁ … F₄, M₁ … M₄]` in N and N·m, sampled
/// every `sample_interval_s`.
///
/// # Errors
///
/// [`EstimatorError::PriorFit`] naming the run and sample of a non-finite value, a run
/// too short for the lag (it needs more than `lag + 8` samples), a constant channel
/// (singular covariance), or data whose fitted drift does not decay;
/// [`EstimatorError::LogarithmUndefined`] if `Φ_h` has no real logarithm (a negative
/// eigenvalue: the lag is longer than half a period of an oscillation in the data).
pub fn fit_coupled_prior(
    runs: &[&[[f64; N_CHANNELS]]],
    sample_interval_s: f64,
    options: &PriorFitOptions,
) -> Result<CoupledPriorFit, EstimatorError> {
    let err = |what: String| EstimatorError::PriorFit { what };
    if !(sample_interval_s.is_finite() && sample_interval_s > 0.0) {
        return Err(EstimatorError::InvalidSampleInterval {
            value_s: sample_interval_s,
        });
    }
    if !(options.lag_s.is_finite() && options.lag_s > 0.0) {
        return Err(err(format!(
            "lag {} s is invalid; it must be finite and > 0",
            options.lag_s
        )));
    }
    if runs.is_empty() {
        return Err(err("no training runs".into()));
    }
    let h = ((options.lag_s / sample_interval_s).round() as usize).max(1);
    let mut c0 = DMatrix::<f64>::zeros(N_CHANNELS, N_CHANNELS);
    let mut ch = DMatrix::<f64>::zeros(N_CHANNELS, N_CHANNELS);
    let mut weight_sum = 0.0;
    let mut samples = 0;
    for (r, run) in runs.iter().enumerate() {
        if run.len() <= h + N_CHANNELS {
            return Err(err(format!(
                "run {r} has {} samples; the lag of {h} samples needs more than {}",
                run.len(),
                h + N_CHANNELS
            )));
        }
        let mut mean = [0.0; N_CHANNELS];
        for (k, row) in run.iter().enumerate() {
            for (c, &v) in row.iter().enumerate() {
                if !v.is_finite() {
                    return Err(err(format!(
                        "run {r}, sample {k}, channel {c}: value {v} is not finite"
                    )));
                }
                mean[c] += v;
            }
        }
        let n = run.len() as f64;
        for m in &mut mean {
            *m /= n;
        }
        let var: f64 = run
            .iter()
            .map(|row| {
                row.iter()
                    .zip(&mean)
                    .map(|(v, m)| (v - m) * (v - m))
                    .sum::<f64>()
            })
            .sum::<f64>()
            / n;
        let w = match options.weighting {
            RunWeighting::Equal => 1.0,
            RunWeighting::InverseRms => {
                if var <= 0.0 {
                    return Err(err(format!("run {r} is constant in every channel")));
                }
                1.0 / var.sqrt()
            }
        };
        for k in 0..run.len() - h {
            let x: [f64; N_CHANNELS] = std::array::from_fn(|c| run[k][c] - mean[c]);
            let y: [f64; N_CHANNELS] = std::array::from_fn(|c| run[k + h][c] - mean[c]);
            for i in 0..N_CHANNELS {
                for j in 0..N_CHANNELS {
                    c0[(i, j)] += w * x[i] * x[j];
                    ch[(i, j)] += w * y[i] * x[j];
                }
            }
        }
        weight_sum += w * (run.len() - h) as f64;
        samples += run.len();
    }
    let sigma = &c0 / weight_sum;
    let lag_s = h as f64 * sample_interval_s;
    fit_from_covariances(&sigma, &(&ch / weight_sum), lag_s).map(|(prior, clipped, decay)| {
        CoupledPriorFit {
            prior,
            lag_samples: h,
            samples,
            clipped_eigenvalues: clipped,
            slowest_decay_1ps: decay,
            covariance: to_array(&sigma),
        }
    })
}

/// Steps 2–4 of the fit from the lag-0 and lag-`lag_s` covariances `E[f fᵀ]`,
/// `E[f(t + lag) f(t)ᵀ]`. Returns the prior, the number of clipped eigenvalues of `Q`
/// and the slowest decay rate.
///
/// # Errors
///
/// As [`fit_coupled_prior`].
pub fn fit_from_covariances(
    c0: &DMatrix<f64>,
    c_lag: &DMatrix<f64>,
    lag_s: f64,
) -> Result<(CoupledPrior, usize, f64), EstimatorError> {
    let err = |what: String| EstimatorError::PriorFit { what };
    // Φ = C_h C₀⁻¹  ⇔  C₀ Φᵀ = C_hᵀ (C₀ symmetric).
    let chol = c0.clone().cholesky().ok_or_else(|| {
        err("the training covariance is singular (a constant or duplicated channel)".into())
    })?;
    let phi = chol.solve(&c_lag.transpose()).transpose();
    // A negative real eigenvalue of Φ_h (a sign flip over the lag: an oscillation near
    // 1/(2·lag) or faster) has no real logarithm: refuse with the remedy.
    let phi_eig = validate::complex_eigenvalues(&phi, "Φ_h (prior fit)")?;
    if let Some(z) = phi_eig
        .iter()
        .find(|z| z.re <= 0.0 && z.im.abs() <= 1e-12 * z.norm().max(f64::MIN_POSITIVE))
    {
        return Err(err(format!(
            "the lag-{lag_s} s regression has the eigenvalue {:.4} on the negative real axis (the data change sign over the lag, an oscillation a first-order model cannot represent at this lag); use a shorter lag",
            z.re
        )));
    }
    let a = logm(&phi)? / lag_s;
    let decay = slowest_decay(&a, "A_f (prior fit)")?;
    if decay.is_nan() || decay >= 0.0 {
        return Err(err(format!(
            "the fitted drift does not decay (largest eigenvalue real part {decay} 1/s); \
             the training data are not stationary over the lag"
        )));
    }
    let q = -(&a * c0 + c0 * a.transpose());
    let q = (&q + q.transpose()) * 0.5;
    let eig = validate::symmetric_eigen(&q, "Q (prior fit)")?;
    let floor = INTENSITY_FLOOR * eig.eigenvalues.max().max(f64::MIN_POSITIVE);
    let mut values = eig.eigenvalues.clone();
    let mut clipped = 0;
    for v in values.iter_mut() {
        if *v < floor {
            *v = floor;
            clipped += 1;
        }
    }
    let q = &eig.eigenvectors * DMatrix::from_diagonal(&values) * eig.eigenvectors.transpose();
    let q = (&q + q.transpose()) * 0.5;
    let prior = CoupledPrior {
        drift_1ps: to_array(&a),
        intensity: to_array(&q),
    };
    prior.check()?;
    Ok((prior, clipped, decay))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lyapunov_scalar_closed_form() {
        // a x + x a + q = 0 → x = −q / (2a).
        let x = lyapunov(
            &DMatrix::from_element(1, 1, -4.0),
            &DMatrix::from_element(1, 1, 2.0),
        )
        .expect("solve");
        assert!((x[(0, 0)] - 0.25).abs() < 1e-15);
    }

    #[test]
    fn diagonal_prior_has_the_requested_rms() {
        let rms = [300.0, 1200.0, 300.0, 1200.0, 1000.0, 1000.0, 900.0, 800.0];
        let p = CoupledPrior::diagonal(0.05, &rms);
        p.check().expect("valid");
        let got = p.stationary_rms().expect("rms");
        for c in 0..N_CHANNELS {
            assert!((got[c] - rms[c]).abs() < 1e-9 * rms[c], "{c}: {}", got[c]);
        }
    }
}
