//! Power spectral density by Welch's method.
//!
//! # Method and scaling
//! The record is cut into segments of `L` samples (`segment_s / Ts`, rounded) starting every
//! `L − O` samples, `O = ⌊overlap_fraction·L⌋`; only whole segments are used (trailing
//! samples that do not fill one are dropped). Each segment is detrended
//! ([`Detrend::Constant`] removes its mean), multiplied by the window `w`, and transformed
//! (`L`-point FFT, no zero padding). The one-sided density is
//!
//! ```text
//! P[k] = g_k · |X[k]|² / (fs · Σ w²),   k = 0 … ⌊L/2⌋,   f_k = k·fs/L
//! ```
//!
//! with `g_k = 2` except at DC and (for even `L`) Nyquist where `g_k = 1`, averaged
//! (arithmetic mean) over segments. The unit is **signal unit² per Hz**, and
//! `Σ P[k]·fs/L` ≈ the signal variance (Parseval). This is exactly
//! `scipy.signal.welch(x, fs, window, nperseg=L, noverlap=O, detrend='constant',
//! scaling='density', average='mean')` with scipy's periodic (DFT-even) windows.
//!
//! # References
//! * P. D. Welch, "The use of fast Fourier transform for the estimation of power spectra",
//!   IEEE Trans. Audio Electroacoust. 15(2), 1967.
//! * SciPy `scipy.signal.welch` documentation.

use std::sync::Arc;

use num_complex::Complex64;
use rustfft::{Fft, FftPlanner};

use crate::error::{
    PostprocError, Result, check_finite, check_len, check_sample_interval, window_samples,
};

/// Segment taper (periodic, as `scipy.signal.get_window`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum WindowKind {
    /// `0.5 − 0.5·cos(2πn/L)`. Default.
    #[default]
    Hann,
    /// `0.54 − 0.46·cos(2πn/L)`.
    Hamming,
    /// All ones (boxcar).
    Rectangular,
}

/// Per-segment detrending.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Detrend {
    /// Subtract the segment mean. Default.
    #[default]
    Constant,
    /// No detrending.
    None,
}

/// Welch parameters.
///
/// | field | unit | default | range |
/// |---|---|---|---|
/// | `segment_s` | s | 10.0 | ≥ 4 samples |
/// | `overlap_fraction` | — | 0.5 | 0 ≤ x < 1 (and `O < L`) |
/// | `window` | — | `Hann` | — |
/// | `detrend` | — | `Constant` | — |
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WelchParams {
    /// Segment length, s.
    pub segment_s: f64,
    /// Overlap between segments as a fraction of the segment.
    pub overlap_fraction: f64,
    /// Taper.
    pub window: WindowKind,
    /// Detrending.
    pub detrend: Detrend,
}

impl Default for WelchParams {
    fn default() -> Self {
        Self {
            segment_s: 10.0,
            overlap_fraction: 0.5,
            window: WindowKind::Hann,
            detrend: Detrend::Constant,
        }
    }
}

impl WelchParams {
    /// Validates the parameters on their own.
    pub fn check(&self) -> Result<()> {
        if !(self.segment_s.is_finite() && self.segment_s > 0.0) {
            return Err(PostprocError::ParameterOutOfRange {
                parameter: "segment_s",
                value: self.segment_s,
                expected: "a finite segment length > 0 s",
            });
        }
        if !(self.overlap_fraction.is_finite() && (0.0..1.0).contains(&self.overlap_fraction)) {
            return Err(PostprocError::ParameterOutOfRange {
                parameter: "overlap_fraction",
                value: self.overlap_fraction,
                expected: "0 <= overlap_fraction < 1",
            });
        }
        Ok(())
    }
}

/// A Welch estimator planned for a segment length.
pub struct WelchPlan {
    fs: f64,
    seg: usize,
    step: usize,
    detrend: Detrend,
    window: Vec<f64>,
    scale: f64,
    fft: Arc<dyn Fft<f64>>,
    buf: Vec<Complex64>,
    scratch: Vec<Complex64>,
}

impl std::fmt::Debug for WelchPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WelchPlan")
            .field("fs", &self.fs)
            .field("segment_samples", &self.seg)
            .field("step", &self.step)
            .field("detrend", &self.detrend)
            .finish()
    }
}

impl WelchPlan {
    /// Plans the estimator for a sample interval.
    pub fn new(params: &WelchParams, sample_interval_s: f64) -> Result<Self> {
        params.check()?;
        let ts = check_sample_interval(sample_interval_s)?;
        let seg = window_samples("segment_s", params.segment_s, ts, 4)?;
        let overlap = (params.overlap_fraction * seg as f64).floor() as usize;
        let step = seg - overlap.min(seg - 1);
        let window: Vec<f64> = (0..seg)
            .map(|n| {
                let c = (2.0 * std::f64::consts::PI * n as f64 / seg as f64).cos();
                match params.window {
                    WindowKind::Hann => 0.5 - 0.5 * c,
                    WindowKind::Hamming => 0.54 - 0.46 * c,
                    WindowKind::Rectangular => 1.0,
                }
            })
            .collect();
        let fs = 1.0 / ts;
        let scale = 1.0 / (fs * window.iter().map(|w| w * w).sum::<f64>());
        let fft = FftPlanner::new().plan_fft_forward(seg);
        let scratch = vec![Complex64::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        Ok(Self {
            fs,
            seg,
            step,
            detrend: params.detrend,
            window,
            scale,
            fft,
            buf: vec![Complex64::new(0.0, 0.0); seg],
            scratch,
        })
    }

    /// Segment length `L` in samples.
    pub fn segment_samples(&self) -> usize {
        self.seg
    }

    /// Overlap `O` in samples.
    pub fn overlap_samples(&self) -> usize {
        self.seg - self.step
    }

    /// Number of one-sided bins, `⌊L/2⌋ + 1`.
    pub fn n_bins(&self) -> usize {
        self.seg / 2 + 1
    }

    /// Bin frequencies `k·fs/L`, Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        (0..self.n_bins())
            .map(|k| k as f64 * self.fs / self.seg as f64)
            .collect()
    }

    /// Number of segments a record of `len` samples gives (0 if shorter than a segment).
    pub fn n_segments(&self, len: usize) -> usize {
        if len < self.seg {
            0
        } else {
            (len - self.seg) / self.step + 1
        }
    }

    /// One-sided PSD of `x` into `psd` (length [`WelchPlan::n_bins`]), unit² / Hz.
    pub fn psd_into(&mut self, x: &[f64], psd: &mut [f64]) -> Result<()> {
        check_len("psd", self.n_bins(), psd.len())?;
        check_finite("signal", x)?;
        let nseg = self.n_segments(x.len());
        if nseg == 0 {
            return Err(PostprocError::SignalTooShort {
                what: "signal",
                len: x.len(),
                min: self.seg,
            });
        }
        psd.iter_mut().for_each(|p| *p = 0.0);
        for s in 0..nseg {
            let seg = &x[s * self.step..s * self.step + self.seg];
            let mean = match self.detrend {
                Detrend::Constant => seg.iter().sum::<f64>() / self.seg as f64,
                Detrend::None => 0.0,
            };
            for ((b, v), w) in self.buf.iter_mut().zip(seg).zip(&self.window) {
                *b = Complex64::new((v - mean) * w, 0.0);
            }
            self.fft
                .process_with_scratch(&mut self.buf, &mut self.scratch);
            for (p, b) in psd.iter_mut().zip(&self.buf) {
                *p += b.norm_sqr();
            }
        }
        let norm = self.scale / nseg as f64;
        let last = self.n_bins() - 1;
        let even = self.seg & 1 == 0;
        for (k, p) in psd.iter_mut().enumerate() {
            let g = if k == 0 || (even && k == last) {
                1.0
            } else {
                2.0
            };
            *p *= g * norm;
        }
        Ok(())
    }

    /// Allocating convenience: `(frequencies_hz, psd)`.
    pub fn psd(&mut self, x: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
        let mut p = vec![0.0; self.n_bins()];
        self.psd_into(x, &mut p)?;
        Ok((self.frequencies_hz(), p))
    }
}
