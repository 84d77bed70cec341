//! The crate's error type.

use thiserror::Error;

/// Everything that can go wrong in `postproc`.
///
/// Every variant carries the offending value and what was accepted, so a front end can
/// print a useful message without knowing the method.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PostprocError {
    /// The sample interval is not a finite positive number.
    #[error("sample interval must be finite and > 0 s, got {value_s} s")]
    InvalidSampleInterval {
        /// The value supplied, in seconds.
        value_s: f64,
    },
    /// A scalar parameter is outside its accepted range.
    #[error("parameter `{parameter}` = {value} is out of range: expected {expected}")]
    ParameterOutOfRange {
        /// Name of the parameter (field name of the parameter struct).
        parameter: &'static str,
        /// The value supplied.
        value: f64,
        /// The accepted range, in words.
        expected: &'static str,
    },
    /// A window given in seconds covers too few samples at this sample rate.
    #[error(
        "window `{parameter}` = {value_s} s is {samples} samples at this sample rate; at least {min_samples} needed"
    )]
    WindowTooShort {
        /// Name of the window parameter.
        parameter: &'static str,
        /// The window length supplied, in seconds.
        value_s: f64,
        /// The window length in samples (rounded).
        samples: usize,
        /// The minimum number of samples the method needs.
        min_samples: usize,
    },
    /// A signal or buffer has the wrong length.
    #[error("`{what}` has length {actual}, expected {expected}")]
    LengthMismatch {
        /// Which input or output.
        what: &'static str,
        /// The length the plan was built for.
        expected: usize,
        /// The length supplied.
        actual: usize,
    },
    /// A signal is too short for the method.
    #[error("`{what}` has {len} samples, at least {min} needed")]
    SignalTooShort {
        /// Which input.
        what: &'static str,
        /// Its length.
        len: usize,
        /// The minimum length.
        min: usize,
    },
    /// A signal contains NaN or infinity.
    #[error("`{what}` is not finite at sample {index}")]
    NonFiniteInput {
        /// Which input.
        what: &'static str,
        /// The first bad sample.
        index: usize,
    },
    /// The regression in one moving window is singular (e.g. a constant-zero regressor).
    #[error(
        "singular least-squares window `{what}` starting at sample {start_sample} (t = {start_time_s} s)"
    )]
    SingularWindow {
        /// Which regression.
        what: &'static str,
        /// First sample of the window.
        start_sample: usize,
        /// Time of the first sample of the window, in seconds from the record start.
        start_time_s: f64,
    },
    /// A reference signal has zero energy or zero variance where the metric divides by it.
    #[error(
        "`{what}` has zero {quantity}; the metric is undefined (window starting at sample {start_sample})"
    )]
    Degenerate {
        /// Which input.
        what: &'static str,
        /// The quantity that vanished ("variance", "energy").
        quantity: &'static str,
        /// First sample of the offending window (0 for whole-record metrics).
        start_sample: usize,
    },
    /// A scale set is empty, or a scale index is out of range.
    #[error("scale index {index} out of range: the scale set has {count} scales")]
    ScaleIndexOutOfRange {
        /// The index supplied.
        index: usize,
        /// Number of scales in the set.
        count: usize,
    },
    /// The symmetric eigen-decomposition did not produce finite values.
    #[error("eigen-decomposition of the {size}x{size} covariance matrix failed")]
    EigenDecompositionFailed {
        /// Matrix size (number of channels).
        size: usize,
    },
}

/// Shorthand for this crate's results.
pub type Result<T> = std::result::Result<T, PostprocError>;

/// Checks that a sample interval is finite and positive.
pub(crate) fn check_sample_interval(value_s: f64) -> Result<f64> {
    if value_s.is_finite() && value_s > 0.0 {
        Ok(value_s)
    } else {
        Err(PostprocError::InvalidSampleInterval { value_s })
    }
}

/// Converts a window in seconds to a whole number of samples (rounded to nearest) and
/// checks it against a minimum.
pub(crate) fn window_samples(
    parameter: &'static str,
    value_s: f64,
    sample_interval_s: f64,
    min_samples: usize,
) -> Result<usize> {
    if !(value_s.is_finite() && value_s > 0.0) {
        return Err(PostprocError::ParameterOutOfRange {
            parameter,
            value: value_s,
            expected: "a finite window length > 0 s",
        });
    }
    let samples_f = (value_s / sample_interval_s).round();
    // Windows beyond ~1e9 samples are not meaningful here and would not fit in memory.
    let samples = if samples_f > 1e9 {
        usize::MAX
    } else {
        samples_f as usize
    };
    if samples < min_samples {
        return Err(PostprocError::WindowTooShort {
            parameter,
            value_s,
            samples,
            min_samples,
        });
    }
    if samples == usize::MAX {
        return Err(PostprocError::ParameterOutOfRange {
            parameter,
            value: value_s,
            expected: "a window of at most 1e9 samples",
        });
    }
    Ok(samples)
}

/// Checks that every sample is finite.
pub(crate) fn check_finite(what: &'static str, x: &[f64]) -> Result<()> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(PostprocError::NonFiniteInput { what, index }),
        None => Ok(()),
    }
}

/// Checks a buffer length.
pub(crate) fn check_len(what: &'static str, expected: usize, actual: usize) -> Result<()> {
    if expected == actual {
        Ok(())
    } else {
        Err(PostprocError::LengthMismatch {
            what,
            expected,
            actual,
        })
    }
}
