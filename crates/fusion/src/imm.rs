//! Interacting multiple model filter (Blom & Bar-Shalom 1988).
//!
//! # Model
//! `r` linear Gaussian [`LinearModel`]s share the state dimension `n` and measurement
//! dimension `m`. The mode follows a Markov chain with row-stochastic transition matrix
//! `Π`, `π_ij = P(mode j at k | mode i at k−1)`. Each [`Imm::step`] with measurement `z`:
//!
//! 1. **Mixing probabilities**: `c̄_j = Σ_i π_ij μ_i`, `μ_{i|j} = π_ij μ_i / c̄_j`.
//! 2. **Mixed initial conditions**: `x0_j = Σ_i μ_{i|j} x_i`,
//!    `P0_j = Σ_i μ_{i|j} [P_i + (x_i − x0_j)(x_i − x0_j)ᵀ]`.
//! 3. **Per-model Kalman cycle**: `x⁻ = Φ_j x0_j`, `P⁻ = Φ_j P0_j Φ_jᵀ + Q_j`,
//!    `ν = z − H_j x⁻`, `S = H_j P⁻ H_jᵀ + R_j`, `K = P⁻ H_jᵀ S⁻¹`, `x = x⁻ + Kν`, and
//!    `P` in Joseph form `(I−KH)P⁻(I−KH)ᵀ + KRKᵀ`.
//! 4. **Likelihood** (log domain): `ln Λ_j = −½ (νᵀS⁻¹ν + ln det S + m ln 2π)` from the
//!    Cholesky factor of `S`.
//! 5. **Mode probabilities**: `μ_j ∝ Λ_j c̄_j`, normalised in the log domain
//!    (`w_j = ln Λ_j + ln c̄_j − max_k(…)`, `μ_j = e^{w_j} / Σ e^{w_k}`), so likelihoods far
//!    below the smallest `f64` do not underflow to 0/0.
//! 6. **Combined estimate**: `x = Σ μ_j x_j`, `P = Σ μ_j [P_j + (x_j − x)(x_j − x)ᵀ]`.
//!
//! # Policies
//! * If `c̄_j = 0` (no mode can enter `j`), `j` keeps its own estimate as initial
//!   condition and its probability stays 0.
//! * Initial state: zero mean and identity covariance for every model unless
//!   [`Imm::with_initial_state`] is used.
//! * A measurement with NaN/∞ or the wrong length is rejected and the filter is left
//!   unchanged; an innovation covariance that is not positive definite is an error (the
//!   filter state is then partly updated: rebuild or reset it).
//!
//! # Cost
//! All matrices are preallocated in [`Imm::new`]; [`Imm::step`] does not allocate.
//! Per step: `O(r² n²)` for mixing plus `r` Kalman cycles, `O(r (n³ + n² m + m³))`.

use nalgebra::{DMatrix, DVector};

use crate::FusionError;
use crate::linear::{
    LinearModel, ModelFilter, check_measurement, check_models, set_initial_state, symmetrise,
};

/// Tolerance on row sums of the transition matrix and on the sum of initial probabilities.
pub const STOCHASTIC_TOLERANCE: f64 = 1e-12;

/// Interacting multiple model filter.
#[derive(Debug, Clone)]
pub struct Imm {
    filters: Vec<ModelFilter>,
    transition: DMatrix<f64>,
    probs: Vec<f64>,
    /// `c̄_j`.
    c_bar: Vec<f64>,
    /// `μ_{i|j}`, stored `[i][j]` as an `r×r` matrix.
    mix: DMatrix<f64>,
    log_w: Vec<f64>,
    x_mix: Vec<DVector<f64>>,
    p_mix: Vec<DMatrix<f64>>,
    x: DVector<f64>,
    p: DMatrix<f64>,
    diff: DVector<f64>,
    m: usize,
}

/// Validate a row-stochastic matrix (entries in [0, 1], rows sum to 1 within 1e-12).
///
/// # Errors
/// [`FusionError::NotRowStochastic`] naming the row, or a dimension mismatch if not square.
pub fn check_transition(t: &DMatrix<f64>) -> Result<(), FusionError> {
    if t.nrows() != t.ncols() || t.nrows() == 0 {
        return Err(FusionError::DimensionMismatch {
            what: "transition matrix",
            expected: "square r×r, r ≥ 1".to_owned(),
            actual: format!("{}×{}", t.nrows(), t.ncols()),
        });
    }
    for (i, row) in t.row_iter().enumerate() {
        if let Some(&v) = row.iter().find(|v| !(0.0..=1.0).contains(*v)) {
            return Err(FusionError::NotRowStochastic {
                row: i,
                reason: "entry outside [0, 1] or not finite",
                value: v,
            });
        }
        let s: f64 = row.iter().sum();
        if (s - 1.0).abs() > STOCHASTIC_TOLERANCE {
            return Err(FusionError::NotRowStochastic {
                row: i,
                reason: "row does not sum to 1",
                value: s,
            });
        }
    }
    Ok(())
}

fn check_probabilities(p: &[f64]) -> Result<(), FusionError> {
    if let Some(&v) = p.iter().find(|v| !(0.0..=1.0).contains(*v)) {
        return Err(FusionError::InvalidProbabilities {
            reason: "entry outside [0, 1] or not finite",
            value: v,
        });
    }
    let s: f64 = p.iter().sum();
    if (s - 1.0).abs() > STOCHASTIC_TOLERANCE {
        return Err(FusionError::InvalidProbabilities {
            reason: "entries do not sum to 1",
            value: s,
        });
    }
    Ok(())
}

impl Imm {
    /// Build the filter: `models` (r ≥ 1, common n and m), `transition` (`r×r`,
    /// row-stochastic), `initial_probs` (length r, summing to 1).
    ///
    /// # Errors
    /// Dimension mismatches, non-finite model entries, a transition matrix that is not
    /// row-stochastic, initial probabilities that are not a probability vector.
    pub fn new(
        models: Vec<LinearModel>,
        transition: DMatrix<f64>,
        initial_probs: Vec<f64>,
    ) -> Result<Self, FusionError> {
        let (n, m) = check_models(&models)?;
        let r = models.len();
        check_transition(&transition)?;
        if transition.nrows() != r {
            return Err(FusionError::DimensionMismatch {
                what: "transition matrix",
                expected: format!("{r}×{r}"),
                actual: format!("{}×{}", transition.nrows(), transition.ncols()),
            });
        }
        if initial_probs.len() != r {
            return Err(FusionError::DimensionMismatch {
                what: "initial probabilities",
                expected: r.to_string(),
                actual: initial_probs.len().to_string(),
            });
        }
        check_probabilities(&initial_probs)?;
        let x0 = DVector::zeros(n);
        let p0 = DMatrix::identity(n, n);
        let filters = models
            .iter()
            .map(|md| ModelFilter::new(md, &x0, &p0))
            .collect();
        Ok(Self {
            filters,
            transition,
            probs: initial_probs,
            c_bar: vec![0.0; r],
            mix: DMatrix::zeros(r, r),
            log_w: vec![0.0; r],
            x_mix: vec![x0.clone(); r],
            p_mix: vec![p0.clone(); r],
            x: x0,
            p: p0,
            diff: DVector::zeros(n),
            m,
        })
    }

    /// Set the same initial state mean `x0` (length n) and covariance `p0` (`n×n`) for every
    /// model (and the combined estimate).
    ///
    /// # Errors
    /// Dimension mismatch or non-finite entries.
    pub fn with_initial_state(
        mut self,
        x0: &DVector<f64>,
        p0: &DMatrix<f64>,
    ) -> Result<Self, FusionError> {
        let n = self.x.len();
        set_initial_state(&mut self.filters, n, x0, p0)?;
        self.x.copy_from(x0);
        self.p.copy_from(p0);
        Ok(self)
    }

    /// Number of models r.
    #[must_use]
    pub fn n_models(&self) -> usize {
        self.filters.len()
    }

    /// One IMM cycle with measurement `z` (length m); returns the mode probabilities μ.
    ///
    /// # Errors
    /// Wrong length or non-finite `z` (filter unchanged); innovation covariance not
    /// positive definite.
    pub fn step(&mut self, z: &[f64]) -> Result<&[f64], FusionError> {
        check_measurement(z, self.m)?;
        let r = self.filters.len();
        // 1. Mixing probabilities.
        for j in 0..r {
            let mut c = 0.0;
            for i in 0..r {
                c += self.transition[(i, j)] * self.probs[i];
            }
            self.c_bar[j] = c;
            for i in 0..r {
                self.mix[(i, j)] = if c > 0.0 {
                    self.transition[(i, j)] * self.probs[i] / c
                } else if i == j {
                    1.0
                } else {
                    0.0
                };
            }
        }
        // 2. Mixed initial conditions, all from the previous posteriors, written to the
        // IMM's own buffers first and then handed to each filter.
        for j in 0..r {
            let xm = &mut self.x_mix[j];
            xm.fill(0.0);
            for (i, f) in self.filters.iter().enumerate() {
                let w = self.mix[(i, j)];
                if w != 0.0 {
                    xm.axpy(w, &f.x, 1.0);
                }
            }
            let pm = &mut self.p_mix[j];
            pm.fill(0.0);
            for (i, f) in self.filters.iter().enumerate() {
                let w = self.mix[(i, j)];
                if w != 0.0 {
                    self.diff.copy_from(&f.x);
                    self.diff -= &*xm;
                    pm.ger(w, &self.diff, &self.diff, 1.0);
                    add_scaled(pm, w, &f.p);
                }
            }
            symmetrise(pm);
        }
        for ((f, xm), pm) in self.filters.iter_mut().zip(&self.x_mix).zip(&self.p_mix) {
            f.x0.copy_from(xm);
            f.p0.copy_from(pm);
        }
        // 3.–4. Kalman cycles and log-likelihoods.
        for (j, f) in self.filters.iter_mut().enumerate() {
            f.cycle(z, j)?;
        }
        // 5. Mode probabilities in the log domain.
        let mut max_w = f64::NEG_INFINITY;
        for j in 0..r {
            let w = if self.c_bar[j] > 0.0 {
                self.filters[j].log_likelihood + self.c_bar[j].ln()
            } else {
                f64::NEG_INFINITY
            };
            self.log_w[j] = w;
            max_w = max_w.max(w);
        }
        let mut sum = 0.0;
        for j in 0..r {
            let e = (self.log_w[j] - max_w).exp();
            self.probs[j] = e;
            sum += e;
        }
        for p in &mut self.probs {
            *p /= sum;
        }
        // 6. Combined estimate.
        self.x.fill(0.0);
        for (f, &mu) in self.filters.iter().zip(&self.probs) {
            self.x.axpy(mu, &f.x, 1.0);
        }
        self.p.fill(0.0);
        for (f, &mu) in self.filters.iter().zip(&self.probs) {
            self.diff.copy_from(&f.x);
            self.diff -= &self.x;
            self.p.ger(mu, &self.diff, &self.diff, 1.0);
            add_scaled(&mut self.p, mu, &f.p);
        }
        symmetrise(&mut self.p);
        Ok(&self.probs)
    }

    /// Current mode probabilities μ (sum to 1).
    #[must_use]
    pub fn mode_probabilities(&self) -> &[f64] {
        &self.probs
    }

    /// Combined state estimate `Σ μ_j x_j`.
    #[must_use]
    pub fn combined_state(&self) -> &DVector<f64> {
        &self.x
    }

    /// Combined covariance `Σ μ_j [P_j + (x_j − x)(x_j − x)ᵀ]`.
    #[must_use]
    pub fn combined_covariance(&self) -> &DMatrix<f64> {
        &self.p
    }

    /// Posterior state of model `j` (panics if `j ≥ r`).
    #[must_use]
    pub fn model_state(&self, j: usize) -> &DVector<f64> {
        &self.filters[j].x
    }

    /// Log-likelihood `ln Λ_j` of model `j` at the last step (panics if `j ≥ r`).
    #[must_use]
    pub fn log_likelihood(&self, j: usize) -> f64 {
        self.filters[j].log_likelihood
    }
}

/// `dst ← dst + w·src` for equally sized matrices.
fn add_scaled(dst: &mut DMatrix<f64>, w: f64, src: &DMatrix<f64>) {
    for (d, s) in dst.as_mut_slice().iter_mut().zip(src.as_slice()) {
        *d += w * s;
    }
}
