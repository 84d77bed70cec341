//! Multiple-model bank: independent Kalman filters, lowest windowed residual wins.
//!
//! # Model
//! The same [`LinearModel`]s as the IMM, each run as its own Kalman filter (no mixing,
//! no mode probabilities). After every step each model's **normalised innovation energy**
//! `e_j[k] = ν_jᵀ S_j⁻¹ ν_j` is kept in a trailing window of
//! `N = round(window_s · sample_rate_hz)` samples; the chosen model is the one with the
//! smallest windowed sum `E_j = Σ e_j` (a growing window until `N` samples exist).
//!
//! # Ties
//! Exact ties go to the **lowest model index** (models are expected in order of
//! decreasing adhesion, dry first, so a tie resolves to the less alarming class). No
//! tolerance is applied to the comparison.
//!
//! # Cost
//! The window sums are updated by adding the new and subtracting the dropped energy, and
//! recomputed from the ring buffer every `N` steps so rounding does not drift. No
//! allocation per step.

use nalgebra::{DMatrix, DVector};

use crate::FusionError;
use crate::linear::{LinearModel, ModelFilter, check_measurement, check_models, set_initial_state};

/// Trailing window of the residual comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BankParams {
    /// Window length in seconds (> 0).
    pub window_s: f64,
    /// Sample rate of the measurements in hertz (> 0).
    pub sample_rate_hz: f64,
}

impl BankParams {
    /// Window length in samples; at least 1.
    ///
    /// # Errors
    /// [`FusionError::InvalidWindow`] for non-finite or non-positive values or a window
    /// rounding to zero samples.
    pub fn window_samples(&self) -> Result<usize, FusionError> {
        let bad = |samples| FusionError::InvalidWindow {
            window_s: self.window_s,
            sample_rate_hz: self.sample_rate_hz,
            samples,
        };
        if !(self.window_s.is_finite()
            && self.sample_rate_hz.is_finite()
            && self.window_s > 0.0
            && self.sample_rate_hz > 0.0)
        {
            return Err(bad(0));
        }
        let n = (self.window_s * self.sample_rate_hz).round();
        if !(1.0..=1e9).contains(&n) {
            return Err(bad(if n < 1.0 { 0 } else { usize::MAX }));
        }
        Ok(n as usize)
    }
}

/// Bank of independent filters with a lowest-residual choice.
#[derive(Debug, Clone)]
pub struct ModelBank {
    filters: Vec<ModelFilter>,
    /// Ring buffer of energies, `window × r`, sample-major.
    ring: Vec<f64>,
    sums: Vec<f64>,
    window: usize,
    head: usize,
    filled: usize,
    since_recompute: usize,
    chosen: usize,
    m: usize,
}

impl ModelBank {
    /// Build the bank; every filter starts from zero mean and identity covariance.
    ///
    /// # Errors
    /// As [`crate::Imm::new`] for the models; [`FusionError::InvalidWindow`].
    pub fn new(models: Vec<LinearModel>, params: BankParams) -> Result<Self, FusionError> {
        let (n, m) = check_models(&models)?;
        let window = params.window_samples()?;
        let r = models.len();
        let x0 = DVector::zeros(n);
        let p0 = DMatrix::identity(n, n);
        Ok(Self {
            filters: models
                .iter()
                .map(|md| ModelFilter::new(md, &x0, &p0))
                .collect(),
            ring: vec![0.0; window * r],
            sums: vec![0.0; r],
            window,
            head: 0,
            filled: 0,
            since_recompute: 0,
            chosen: 0,
            m,
        })
    }

    /// Set the same initial state mean `x0` (length n) and covariance `p0` (`n×n`) for every
    /// filter (default zero and identity).
    ///
    /// # Errors
    /// Dimension mismatch or non-finite entries.
    pub fn with_initial_state(
        mut self,
        x0: &DVector<f64>,
        p0: &DMatrix<f64>,
    ) -> Result<Self, FusionError> {
        let n = self.filters.first().map_or(0, |f| f.x.len());
        set_initial_state(&mut self.filters, n, x0, p0)?;
        Ok(self)
    }

    /// One step of every filter with measurement `z`; returns the chosen model index.
    ///
    /// # Errors
    /// Wrong length or non-finite `z` (bank unchanged); innovation covariance not positive
    /// definite.
    pub fn step(&mut self, z: &[f64]) -> Result<usize, FusionError> {
        check_measurement(z, self.m)?;
        let r = self.filters.len();
        for (j, f) in self.filters.iter_mut().enumerate() {
            f.x0.copy_from(&f.x);
            f.p0.copy_from(&f.p);
            f.cycle(z, j)?;
        }
        let slot = &mut self.ring[self.head * r..(self.head + 1) * r];
        for ((old, s), f) in slot.iter_mut().zip(&mut self.sums).zip(&self.filters) {
            if self.filled == self.window {
                *s -= *old;
            }
            *old = f.energy;
            *s += f.energy;
        }
        self.head = (self.head + 1) % self.window;
        self.filled = (self.filled + 1).min(self.window);
        self.since_recompute += 1;
        if self.since_recompute >= self.window {
            self.since_recompute = 0;
            self.sums.fill(0.0);
            for row in self.ring[..self.filled * r].chunks_exact(r) {
                for (s, e) in self.sums.iter_mut().zip(row) {
                    *s += e;
                }
            }
        }
        let mut best = 0;
        for j in 1..r {
            if self.sums[j] < self.sums[best] {
                best = j;
            }
        }
        self.chosen = best;
        Ok(best)
    }

    /// Index of the model chosen at the last step (0 before the first step).
    #[must_use]
    pub fn chosen(&self) -> usize {
        self.chosen
    }

    /// Windowed normalised innovation energies `E_j`.
    #[must_use]
    pub fn window_energies(&self) -> &[f64] {
        &self.sums
    }

    /// Window length in samples.
    #[must_use]
    pub fn window_samples(&self) -> usize {
        self.window
    }

    /// Posterior state of model `j` (panics if `j ≥ r`).
    #[must_use]
    pub fn model_state(&self, j: usize) -> &DVector<f64> {
        &self.filters[j].x
    }
}
