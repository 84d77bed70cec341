//! Typed errors of the contact model. Every variant carries the offending value and, where
//! there is one, the accepted range, so that a message can be shown to a user unchanged.

use thiserror::Error;

/// Everything that can go wrong when building a contact or a creep law.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ContactError {
    /// A value that must be a finite number was NaN or infinite.
    #[error("{field} must be a finite number, got {value}")]
    NotFinite {
        /// Name of the parameter (with its unit suffix).
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A value that must be strictly positive was zero or negative.
    #[error("{field} must be > 0, got {value}")]
    NotPositive {
        /// Name of the parameter (with its unit suffix).
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A value outside its accepted closed or open interval.
    #[error("{field} = {value} is outside the accepted range {range}")]
    OutOfRange {
        /// Name of the parameter (with its unit suffix).
        field: &'static str,
        /// The value given.
        value: f64,
        /// The accepted range, written as an interval, e.g. `(0, 0.5)`.
        range: &'static str,
    },
    /// The semi-axis ratio lies outside Kalker's table (0.1 ≤ a/b ≤ 10).
    #[error(
        "contact semi-axis ratio a/b = {ratio} is outside Kalker's table (accepted 0.1 ≤ a/b ≤ 10); \
         the contact ellipse is too slender for the tabulated linear coefficients"
    )]
    OutsideKalkerTable {
        /// The ratio a/b given.
        ratio: f64,
    },
    /// The relative curvature in one direction is not positive: Hertz theory needs a convex
    /// gap between the bodies (a conformal or concave pair would not give an ellipse).
    #[error(
        "relative curvature {direction} = {value_per_m} 1/m must be > 0 (the wheel/rail gap must be convex for a Hertz contact)"
    )]
    NonConvexContact {
        /// `"longitudinal"` or `"lateral"`.
        direction: &'static str,
        /// The relative curvature A or B in 1/m.
        value_per_m: f64,
    },
    /// An adhesion condition name that is neither a preset nor in the loaded set.
    #[error("unknown adhesion condition '{name}' (known: {known})")]
    UnknownCondition {
        /// The name asked for.
        name: String,
        /// Comma-separated list of the names that exist.
        known: String,
    },
    /// A condition name that is not lower-case letters, digits and '-'.
    #[error(
        "invalid adhesion condition name '{name}': use lower-case letters, digits and '-' (e.g. 'very-low')"
    )]
    InvalidConditionName {
        /// The name given.
        name: String,
    },
    /// A parameter of a named adhesion condition is invalid.
    #[error("adhesion condition '{condition}'")]
    InCondition {
        /// The condition whose parameters are wrong.
        condition: String,
        /// What is wrong with them.
        #[source]
        source: Box<ContactError>,
    },
    /// A TOML document of adhesion conditions could not be parsed.
    #[error("adhesion condition TOML: {message}")]
    Toml {
        /// The parser's message, which names the line and the key.
        message: String,
    },
}

/// Checks that `value` is finite.
pub(crate) fn finite(field: &'static str, value: f64) -> Result<f64, ContactError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ContactError::NotFinite { field, value })
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, ContactError> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(ContactError::NotPositive { field, value })
    }
}

/// Checks that `value` is finite and inside `[lo, hi]` (`open` excludes both ends).
pub(crate) fn in_range(
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    open: bool,
    range: &'static str,
) -> Result<f64, ContactError> {
    finite(field, value)?;
    let ok = if open {
        value > lo && value < hi
    } else {
        value >= lo && value <= hi
    };
    if ok {
        Ok(value)
    } else {
        Err(ContactError::OutOfRange {
            field,
            value,
            range,
        })
    }
}
