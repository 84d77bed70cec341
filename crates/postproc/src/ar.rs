//! Output-regressor identification: a moving-window AR(n) model and its eigenvalues.
//!
//! # Model (the paper's eq. 7)
//! `y_t = θ1·y_{t−1} + θ2·y_{t−2} + … + θn·y_{t−n} + e_t`, fitted by least squares over a
//! trailing window of `W` equations (targets `y_{t−W+1} … y_t`, so the window touches
//! `W + n` samples). The paper uses `n = 1` and a 5 s window.
//!
//! # Eigenvalues
//! The model's discrete eigenvalues are the roots `z` of
//! `zⁿ − θ1·zⁿ⁻¹ − … − θn` (closed form for `n ≤ 2`, Durand–Kerner iteration above), sorted
//! by descending `|z|`. They are reported as continuous-time equivalents
//! `λ = ln(z)/Ts` on the **principal branch**: `Re λ = ln|z|/Ts` (always well defined, the
//! decay rate in 1/s) and `Im λ = arg(z)/Ts` with `arg ∈ (−π, π]`; so for `n = 1` a
//! negative `θ1` gives `Im λ = π/Ts` (the Nyquist frequency). A root `z = 0` is reported
//! with `|z|` clamped to `f64::MIN_POSITIVE` (`Re λ ≈ −708/Ts`) so the output is never
//! infinite. The indicator is `Re λ` of the dominant (largest-`|z|`) eigenvalue, then a
//! trailing moving average (the paper: 2 s).
//!
//! # Timing
//! The estimate at sample `t` uses samples `t−W−n+1 ..= t` (causal). Whole-record methods
//! back-fill samples before the first complete window with the first estimate and report
//! where that window ended ([`ArSummary::first_valid_sample`]).
//!
//! # References
//! * L. Ljung, *System Identification: Theory for the User*, 2nd ed., Prentice Hall, 1999
//!   (least-squares ARX estimation; asymptotic covariance `σ²·(XᵀX)⁻¹`).

use num_complex::Complex64;

use crate::error::{
    PostprocError, Result, check_finite, check_len, check_sample_interval, window_samples,
};
use crate::lsq::{MovingLeastSquares, SingularPolicy};
use crate::moving::MovingMean;

/// Highest supported model order.
pub const MAX_AR_ORDER: usize = 8;

/// AR identification parameters.
///
/// | field | unit | default | range |
/// |---|---|---|---|
/// | `order` | — | 1 | 1 ..= 8 |
/// | `window_s` | s | 5.0 | ≥ `order + 1` samples |
/// | `average_s` | s | 2.0 | ≥ 1 sample |
/// | `singular` | — | `Error` | — |
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArParams {
    /// Model order `n`.
    pub order: usize,
    /// Regression window (number of equations × Ts), s.
    pub window_s: f64,
    /// Moving average of the dominant eigenvalue's real part, s.
    pub average_s: f64,
    /// Singular-window policy.
    pub singular: SingularPolicy,
}

impl Default for ArParams {
    fn default() -> Self {
        Self {
            order: 1,
            window_s: 5.0,
            average_s: 2.0,
            singular: SingularPolicy::Error,
        }
    }
}

impl ArParams {
    /// Validates the parameters on their own.
    pub fn check(&self) -> Result<()> {
        if !(1..=MAX_AR_ORDER).contains(&self.order) {
            return Err(PostprocError::ParameterOutOfRange {
                parameter: "order",
                value: self.order as f64,
                expected: "1 ..= 8",
            });
        }
        for (name, v) in [("window_s", self.window_s), ("average_s", self.average_s)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(PostprocError::ParameterOutOfRange {
                    parameter: name,
                    value: v,
                    expected: "a finite window length > 0 s",
                });
            }
        }
        Ok(())
    }
}

/// One window's model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArEstimate {
    order: usize,
    theta: [f64; MAX_AR_ORDER],
    z: [Complex64; MAX_AR_ORDER],
    sample_interval_s: f64,
}

impl ArEstimate {
    /// Builds the estimate (and its eigenvalues) from coefficients `θ1 … θn`.
    pub fn from_coefficients(theta: &[f64], sample_interval_s: f64) -> Result<Self> {
        if theta.is_empty() || theta.len() > MAX_AR_ORDER {
            return Err(PostprocError::ParameterOutOfRange {
                parameter: "order",
                value: theta.len() as f64,
                expected: "1 ..= 8",
            });
        }
        let ts = check_sample_interval(sample_interval_s)?;
        let mut e = Self {
            order: theta.len(),
            theta: [0.0; MAX_AR_ORDER],
            z: [Complex64::new(0.0, 0.0); MAX_AR_ORDER],
            sample_interval_s: ts,
        };
        e.theta[..theta.len()].copy_from_slice(theta);
        ar_roots(theta, &mut e.z[..theta.len()]);
        Ok(e)
    }

    /// Coefficients `θ1 … θn`.
    pub fn coefficients(&self) -> &[f64] {
        &self.theta[..self.order]
    }

    /// Discrete eigenvalues `z`, by descending modulus.
    pub fn eigenvalues_z(&self) -> &[Complex64] {
        &self.z[..self.order]
    }

    /// Continuous-time equivalent `ln(z_k)/Ts` of eigenvalue `k` (principal branch), 1/s.
    pub fn continuous_eigenvalue(&self, k: usize) -> Complex64 {
        let z = self.z[k.min(self.order - 1)];
        let r = z.norm().max(f64::MIN_POSITIVE);
        Complex64::new(r.ln(), z.im.atan2(z.re)) / self.sample_interval_s
    }

    /// `Re(ln(z)/Ts)` of the dominant eigenvalue, 1/s: the indicator.
    pub fn dominant_real_part_per_s(&self) -> f64 {
        self.continuous_eigenvalue(0).re
    }
}

/// Roots of `zⁿ − θ1·zⁿ⁻¹ − … − θn`, written into `out` (len n) by descending modulus.
pub fn ar_roots(theta: &[f64], out: &mut [Complex64]) {
    let n = theta.len();
    match n {
        0 => {}
        1 => out[0] = Complex64::new(theta[0], 0.0),
        2 => {
            // z² − θ1 z − θ2 = 0
            let (b, c) = (theta[0], theta[1]);
            let disc = b * b + 4.0 * c;
            if disc >= 0.0 {
                let sq = disc.sqrt();
                // Numerically stable pair: q = (b + sign(b)·√disc)/2, roots q and −θ2/q.
                let q = 0.5 * (b + if b >= 0.0 { sq } else { -sq });
                let r1 = q;
                let r2 = if q != 0.0 { -c / q } else { 0.0 };
                out[0] = Complex64::new(r1, 0.0);
                out[1] = Complex64::new(r2, 0.0);
            } else {
                let im = 0.5 * (-disc).sqrt();
                out[0] = Complex64::new(0.5 * b, im);
                out[1] = Complex64::new(0.5 * b, -im);
            }
        }
        _ => durand_kerner(theta, out),
    }
    out.sort_unstable_by(|a, b| b.norm().total_cmp(&a.norm()).then(b.im.total_cmp(&a.im)));
}

fn durand_kerner(theta: &[f64], out: &mut [Complex64]) {
    let n = theta.len();
    let eval = |z: Complex64| {
        // Horner on zⁿ − θ1 zⁿ⁻¹ − … − θn.
        let mut acc = Complex64::new(1.0, 0.0);
        for t in theta {
            acc = acc * z - *t;
        }
        acc
    };
    let bound = 1.0 + theta.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    let seed = Complex64::new(0.4, 0.9);
    let mut w = Complex64::new(1.0, 0.0);
    for o in out.iter_mut() {
        *o = w * bound * 0.5;
        w *= seed;
    }
    for _ in 0..1000 {
        let mut change = 0.0f64;
        for i in 0..n {
            let zi = out[i];
            let mut den = Complex64::new(1.0, 0.0);
            for (j, zj) in out.iter().enumerate() {
                if j != i {
                    den *= zi - zj;
                }
            }
            if den.norm() == 0.0 {
                den = Complex64::new(1e-300, 0.0);
            }
            let step = eval(zi) / den;
            out[i] = zi - step;
            change = change.max(step.norm());
        }
        if change <= 1e-15 * bound {
            break;
        }
    }
}

/// Result of one pushed sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArStep {
    /// The model of the window ending at this sample.
    pub estimate: ArEstimate,
    /// `estimate.dominant_real_part_per_s()` averaged over the trailing average window.
    pub averaged_real_part_per_s: f64,
    /// True if this window was singular and the previous estimate is held.
    pub held: bool,
}

/// Summary of a whole-record run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ArSummary {
    /// First sample with a complete, solvable window; earlier samples are back-filled.
    pub first_valid_sample: usize,
    /// Number of windows that were singular and held the previous estimate.
    pub singular_windows: usize,
}

/// Streaming moving-window AR identifier.
#[derive(Debug, Clone)]
pub struct ArIdentifier {
    order: usize,
    ts: f64,
    lsq: MovingLeastSquares,
    lags: [f64; MAX_AR_ORDER],
    seen: usize,
    avg: MovingMean,
    policy: SingularPolicy,
    last: Option<ArEstimate>,
}

impl ArIdentifier {
    /// Builds the identifier for a sample interval.
    pub fn new(params: &ArParams, sample_interval_s: f64) -> Result<Self> {
        params.check()?;
        let ts = check_sample_interval(sample_interval_s)?;
        let w = window_samples("window_s", params.window_s, ts, params.order + 1)?;
        let a = window_samples("average_s", params.average_s, ts, 1)?;
        Ok(Self {
            order: params.order,
            ts,
            lsq: MovingLeastSquares::new(params.order, w)?,
            lags: [0.0; MAX_AR_ORDER],
            seen: 0,
            avg: MovingMean::with_window_samples(a),
            policy: params.singular,
            last: None,
        })
    }

    /// Regression window in equations (samples).
    pub fn window_samples(&self) -> usize {
        self.lsq.window()
    }

    /// Forgets all samples.
    pub fn reset(&mut self) {
        self.lsq.reset();
        self.lags = [0.0; MAX_AR_ORDER];
        self.seen = 0;
        self.avg.reset();
        self.last = None;
    }

    /// Adds the next sample `y` (not checked for finiteness here; the whole-record method
    /// checks). Returns `None` until the first window
    /// is complete and solvable (with [`SingularPolicy::HoldPrevious`], also while every
    /// window so far was singular).
    pub fn push(&mut self, y: f64) -> Result<Option<ArStep>> {
        let n = self.order;
        let index = self.seen;
        if self.seen >= n {
            self.lsq.push(&self.lags[..n], y);
        }
        // Shift the lag line: lags[0] = y_t for the next sample's y_{t−1}.
        for k in (1..n).rev() {
            self.lags[k] = self.lags[k - 1];
        }
        self.lags[0] = y;
        self.seen += 1;
        if !self.lsq.is_full() {
            return Ok(None);
        }
        let (estimate, held) = match self.lsq.solve() {
            Some(theta) => (ArEstimate::from_coefficients(theta, self.ts)?, false),
            None => match (self.policy, self.last) {
                (SingularPolicy::HoldPrevious, Some(prev)) => (prev, true),
                (SingularPolicy::HoldPrevious, None) => return Ok(None),
                _ => {
                    let start = index + 1 - self.lsq.window();
                    return Err(PostprocError::SingularWindow {
                        what: "AR regression",
                        start_sample: start,
                        start_time_s: start as f64 * self.ts,
                    });
                }
            },
        };
        self.last = Some(estimate);
        let averaged = self.avg.push(estimate.dominant_real_part_per_s());
        Ok(Some(ArStep {
            estimate,
            averaged_real_part_per_s: averaged,
            held,
        }))
    }

    /// Whole record: writes the dominant eigenvalue's real part (1/s) and its moving average
    /// at every sample, and optionally the coefficients (`theta[t·n + k]` = θ_{k+1} at `t`).
    /// Resets the identifier first.
    pub fn process_into(
        &mut self,
        y: &[f64],
        real_part_per_s: &mut [f64],
        averaged_per_s: &mut [f64],
        mut theta: Option<&mut [f64]>,
    ) -> Result<ArSummary> {
        check_finite("signal", y)?;
        check_len("real_part_per_s", y.len(), real_part_per_s.len())?;
        check_len("averaged_per_s", y.len(), averaged_per_s.len())?;
        if let Some(th) = theta.as_deref() {
            check_len("theta", y.len() * self.order, th.len())?;
        }
        self.reset();
        let n = self.order;
        let mut first: Option<usize> = None;
        let mut singular = 0;
        for (t, &v) in y.iter().enumerate() {
            if let Some(step) = self.push(v)? {
                if first.is_none() {
                    first = Some(t);
                }
                singular += usize::from(step.held);
                real_part_per_s[t] = step.estimate.dominant_real_part_per_s();
                averaged_per_s[t] = step.averaged_real_part_per_s;
                if let Some(th) = theta.as_deref_mut() {
                    th[t * n..(t + 1) * n].copy_from_slice(step.estimate.coefficients());
                }
            }
        }
        let Some(f) = first else {
            let w = self.lsq.window();
            if y.len() < w + n {
                return Err(PostprocError::SignalTooShort {
                    what: "signal",
                    len: y.len(),
                    min: w + n,
                });
            }
            return Err(PostprocError::SingularWindow {
                what: "AR regression (no window solvable)",
                start_sample: 0,
                start_time_s: 0.0,
            });
        };
        let (r0, a0) = (real_part_per_s[f], averaged_per_s[f]);
        real_part_per_s[..f].iter_mut().for_each(|v| *v = r0);
        averaged_per_s[..f].iter_mut().for_each(|v| *v = a0);
        if let Some(th) = theta {
            let (head, tail) = th.split_at_mut(f * n);
            for chunk in head.chunks_mut(n) {
                chunk.copy_from_slice(&tail[..n]);
            }
        }
        Ok(ArSummary {
            first_valid_sample: f,
            singular_windows: singular,
        })
    }
}
