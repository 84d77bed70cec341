//! Trailing moving-window mean and variance, O(1) per sample.
//!
//! # Method
//! A ring buffer holds the last `W` samples. While the window fills, Welford's update adds
//! one sample at a time; once full, each new sample replaces the oldest with the sliding
//! form of Welford's update (Welford 1962; the replacement form as in Chan, Golub &
//! LeVeque 1983):
//!
//! ```text
//! mean' = mean + (x_new − x_old)/W
//! M2'   = M2 + (x_new − x_old)·(x_new − mean' + x_old − mean)
//! ```
//!
//! To stop rounding errors from accumulating over long records, mean and `M2` are
//! recomputed exactly (two-pass over the buffer) once every `W` replacements, which keeps
//! the cost O(1) amortised per sample and needs no allocation after construction.
//!
//! # Conventions
//! * The window is **trailing**: the value at sample `n` uses samples `n−W+1 ..= n`, so it
//!   is causal; read as a centred statistic it is delayed by `(W−1)/2` samples.
//! * Warm-up: for `n < W−1` the statistics are over the `n+1` samples seen so far (a
//!   growing window), so the output is never NaN. [`MovingStats::is_full`] and
//!   [`MovingStats::window_samples`] tell the caller from which sample on the window is
//!   complete (`n ≥ W−1`).
//! * [`VarianceNormalisation::Population`] divides `M2` by the number of samples in the
//!   window (numpy `ddof=0`); [`VarianceNormalisation::Sample`] divides by one less
//!   (`ddof=1`), and gives 0 for a single sample.

use crate::error::{PostprocError, Result, check_len, check_sample_interval, window_samples};

/// Which denominator the variance uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum VarianceNormalisation {
    /// Divide by the number of samples `n` (numpy `ddof=0`). Default.
    #[default]
    Population,
    /// Divide by `n − 1` (numpy `ddof=1`).
    Sample,
}

/// Parameters of a moving-window statistic.
///
/// | field | unit | default | range |
/// |---|---|---|---|
/// | `window_s` | s | 3.0 (the paper's wavelet-variance window) | ≥ 1 sample |
/// | `normalisation` | — | `Population` | — |
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovingStatsParams {
    /// Window length in seconds (rounded to the nearest whole number of samples).
    pub window_s: f64,
    /// Variance denominator.
    pub normalisation: VarianceNormalisation,
}

impl Default for MovingStatsParams {
    fn default() -> Self {
        Self {
            window_s: 3.0,
            normalisation: VarianceNormalisation::Population,
        }
    }
}

impl MovingStatsParams {
    /// Validates the parameters on their own (the window against the sample rate is checked
    /// by [`MovingStats::new`]).
    pub fn check(&self) -> Result<()> {
        if !(self.window_s.is_finite() && self.window_s > 0.0) {
            return Err(PostprocError::ParameterOutOfRange {
                parameter: "window_s",
                value: self.window_s,
                expected: "a finite window length > 0 s",
            });
        }
        Ok(())
    }
}

/// Mean and variance of the current window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moments {
    /// Mean over the window, in the signal's unit.
    pub mean: f64,
    /// Variance over the window, in the signal's unit squared.
    pub variance: f64,
    /// Number of samples the statistics cover (`W` once the window is full).
    pub count: usize,
}

/// Streaming trailing-window mean and variance.
#[derive(Debug, Clone)]
pub struct MovingStats {
    buf: Vec<f64>,
    head: usize,
    count: usize,
    mean: f64,
    m2: f64,
    since_recompute: usize,
    normalisation: VarianceNormalisation,
}

impl MovingStats {
    /// Builds the statistic for a sample interval (the window is rounded to whole samples).
    pub fn new(params: &MovingStatsParams, sample_interval_s: f64) -> Result<Self> {
        params.check()?;
        let ts = check_sample_interval(sample_interval_s)?;
        let w = window_samples("window_s", params.window_s, ts, 1)?;
        Ok(Self::with_window_samples(w, params.normalisation))
    }

    /// Builds the statistic for a window given directly in samples (at least 1; 0 is
    /// treated as 1).
    pub fn with_window_samples(window: usize, normalisation: VarianceNormalisation) -> Self {
        Self {
            buf: vec![0.0; window.max(1)],
            head: 0,
            count: 0,
            mean: 0.0,
            m2: 0.0,
            since_recompute: 0,
            normalisation,
        }
    }

    /// Window length in samples.
    pub fn window_samples(&self) -> usize {
        self.buf.len()
    }

    /// True once `W` samples have been pushed.
    pub fn is_full(&self) -> bool {
        self.count == self.buf.len()
    }

    /// Forgets all samples.
    pub fn reset(&mut self) {
        self.head = 0;
        self.count = 0;
        self.mean = 0.0;
        self.m2 = 0.0;
        self.since_recompute = 0;
    }

    /// Adds one sample and returns the statistics of the window ending at it.
    pub fn push(&mut self, x: f64) -> Moments {
        let w = self.buf.len();
        if self.count < w {
            // Welford's growing update.
            self.buf[self.head] = x;
            self.head = (self.head + 1) % w;
            self.count += 1;
            let delta = x - self.mean;
            self.mean += delta / self.count as f64;
            self.m2 += delta * (x - self.mean);
        } else {
            let old = self.buf[self.head];
            self.buf[self.head] = x;
            self.head = (self.head + 1) % w;
            self.since_recompute += 1;
            if self.since_recompute >= w {
                self.recompute();
            } else {
                let mean_old = self.mean;
                let mean_new = mean_old + (x - old) / w as f64;
                self.m2 += (x - old) * (x - mean_new + old - mean_old);
                self.mean = mean_new;
            }
        }
        if self.m2 < 0.0 {
            // Rounding can push M2 a hair below zero for a constant window.
            self.m2 = 0.0;
        }
        self.moments()
    }

    /// Statistics of the current window (zeros before the first sample).
    pub fn moments(&self) -> Moments {
        let n = self.count;
        let denom = match self.normalisation {
            VarianceNormalisation::Population => n as f64,
            VarianceNormalisation::Sample => n.saturating_sub(1) as f64,
        };
        let variance = if denom > 0.0 { self.m2 / denom } else { 0.0 };
        Moments {
            mean: self.mean,
            variance,
            count: n,
        }
    }

    fn recompute(&mut self) {
        let w = self.buf.len() as f64;
        let mean = self.buf.iter().sum::<f64>() / w;
        let m2 = self
            .buf
            .iter()
            .map(|v| (v - mean) * (v - mean))
            .sum::<f64>();
        self.mean = mean;
        self.m2 = m2;
        self.since_recompute = 0;
    }

    /// Runs the statistic over a whole slice from a fresh state, writing the trailing mean
    /// and variance at every sample. The state is reset first and left at the slice end.
    pub fn process_into(
        &mut self,
        x: &[f64],
        mean: &mut [f64],
        variance: &mut [f64],
    ) -> Result<()> {
        check_len("mean", x.len(), mean.len())?;
        check_len("variance", x.len(), variance.len())?;
        self.reset();
        for ((xi, m), v) in x.iter().zip(mean.iter_mut()).zip(variance.iter_mut()) {
            let s = self.push(*xi);
            *m = s.mean;
            *v = s.variance;
        }
        Ok(())
    }
}

/// Allocating convenience: trailing moving mean and variance of a whole slice.
///
/// Returns `(mean, variance)`, each as long as `x`.
pub fn moving_mean_variance(
    x: &[f64],
    params: &MovingStatsParams,
    sample_interval_s: f64,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let mut stats = MovingStats::new(params, sample_interval_s)?;
    let mut mean = vec![0.0; x.len()];
    let mut var = vec![0.0; x.len()];
    stats.process_into(x, &mut mean, &mut var)?;
    Ok((mean, var))
}

/// Trailing moving mean only, O(1) per sample (a running sum with the same periodic exact
/// recompute as [`MovingStats`]). Used for the 2 s average of the AR eigenvalue.
#[derive(Debug, Clone)]
pub struct MovingMean {
    buf: Vec<f64>,
    head: usize,
    count: usize,
    sum: f64,
    since_recompute: usize,
}

impl MovingMean {
    /// A moving mean over `window` samples (0 is treated as 1).
    pub fn with_window_samples(window: usize) -> Self {
        Self {
            buf: vec![0.0; window.max(1)],
            head: 0,
            count: 0,
            sum: 0.0,
            since_recompute: 0,
        }
    }

    /// Window length in samples.
    pub fn window_samples(&self) -> usize {
        self.buf.len()
    }

    /// Forgets all samples.
    pub fn reset(&mut self) {
        self.head = 0;
        self.count = 0;
        self.sum = 0.0;
        self.since_recompute = 0;
    }

    /// Adds a sample; returns the mean over the last `min(W, samples seen)` samples.
    pub fn push(&mut self, x: f64) -> f64 {
        let w = self.buf.len();
        if self.count < w {
            self.count += 1;
            self.sum += x;
        } else {
            self.sum += x - self.buf[self.head];
            self.since_recompute += 1;
        }
        self.buf[self.head] = x;
        self.head = (self.head + 1) % w;
        if self.since_recompute >= w {
            self.sum = self.buf.iter().sum();
            self.since_recompute = 0;
        }
        self.sum / self.count as f64
    }
}
