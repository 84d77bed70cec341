//! Signal methods on estimated creep forces (the paper's section 4), usable on any signal.
//!
//! # What is modelled
//! Post-processing of uniformly sampled signals, typically the Kalman–Bucy estimates of a
//! wheelset's lateral creep force and yaw torque, into indicators of the adhesion level:
//!
//! | module | method |
//! |---|---|
//! | [`psd`] | Welch power spectral density (one-sided, unit²/Hz, scipy-compatible) |
//! | [`cwt`] | continuous wavelet transform (Morlet, complex Morlet) by FFT; moving variance of one scale, optionally scaled by a known irregularity rms |
//! | [`iir`] | biquads (transposed direct form II) and the Butterworth low-pass as a cascade of them |
//! | [`moving`] | trailing moving mean and variance, O(1) per sample |
//! | [`lsq`] | moving-window least squares from running normal equations |
//! | [`ar`] | output-regressor AR(n) identification, eigenvalues as `ln(z)/Ts`, moving average |
//! | [`traction`] | traction-coefficient (f11, f22) identification; band-limited integration of wheelset sensors |
//! | [`metrics`] | R² (whole record and moving), Sprague & Geers, Russell |
//! | [`pca`] | principal component analysis of multichannel records |
//!
//! # Assumptions
//! * Uniform sampling; every method takes the sample interval `Ts` in seconds and window
//!   lengths in seconds, rounded to the nearest whole number of samples.
//! * Inputs are finite (checked; a NaN or infinity is an error naming the first bad
//!   sample).
//! * The traction identification assumes the paper's linear creep model on straight track
//!   with constant speed and conicity over the record.
//!
//! # Conventions
//! * Every method has a parameter struct with `check()`, a processor built once for a
//!   sample rate (and, for the CWT, a record length), and `*_into` methods that write into
//!   caller buffers without allocating per sample, plus allocating conveniences.
//! * Moving windows are **trailing** (causal): the value at sample `n` uses samples up to
//!   and including `n`. How each method fills samples before its first complete window is
//!   stated in its module (growing window for moving statistics; back-fill with the first
//!   complete window for regressions and moving R²).
//! * Time index 0 is the first sample; `t = n·Ts`.
//!
//! # Not covered
//! Multi-taper or Lomb–Scargle spectra; wavelets other than the two Morlets; recursive
//! (forgetting-factor) least squares; non-uniform sampling.
//!
//! ## References
//! * C. P. Ward, P. D. Hubbard, R. M. Goodall, et al., the seed paper on on-board detection
//!   of low adhesion (RSSB T959), section 4.
//! * P. D. Welch, IEEE Trans. Audio Electroacoust. 15(2), 1967.
//! * C. Torrence, G. P. Compo, "A practical guide to wavelet analysis", BAMS 79(1), 1998;
//!   PyWavelets (Lee et al., JOSS 4(36), 2019).
//! * B. P. Welford, Technometrics 4(3), 1962 (running variance).
//! * L. Ljung, *System Identification*, 2nd ed., 1999.
//! * M. A. Sprague, T. L. Geers, IJNME 60(15), 2004; D. M. Russell, 68th Shock and
//!   Vibration Symposium, 1997; L. E. Schwer, Engineering with Computers 23, 2007.
//! * I. T. Jolliffe, *Principal Component Analysis*, 2nd ed., 2002.

pub mod ar;
pub mod cwt;
mod error;
pub mod iir;
pub mod lsq;
pub mod metrics;
pub mod moving;
pub mod pca;
pub mod psd;
pub mod traction;

pub use error::{PostprocError, Result};
