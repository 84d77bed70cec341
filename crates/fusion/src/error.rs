//! The crate's error type.

use thiserror::Error;

/// Everything that can go wrong in `fusion`.
///
/// Every variant carries the offending value and what was accepted, so a front end can
/// print a useful message without knowing the method.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum FusionError {
    /// A membership-function parameter is out of order or not finite.
    #[error("membership function of term `{term}` is invalid: {reason}")]
    InvalidMembership {
        /// Name of the term.
        term: String,
        /// What is wrong, in words (with the accepted form).
        reason: &'static str,
    },
    /// A universe of discourse is empty, not finite, or too coarsely discretised.
    #[error(
        "universe of variable `{variable}` is [{min}, {max}] with {points} points; expected finite min < max and at least 2 points"
    )]
    InvalidUniverse {
        /// Name of the variable.
        variable: String,
        /// Lower end supplied.
        min: f64,
        /// Upper end supplied.
        max: f64,
        /// Number of discretisation points supplied.
        points: usize,
    },
    /// A variable has no terms, or two terms / variables share a name.
    #[error("variable `{variable}`: {reason}")]
    InvalidVariable {
        /// Name of the variable.
        variable: String,
        /// What is wrong, in words.
        reason: &'static str,
    },
    /// A rule names a variable that is not an input (antecedent) or the output (consequent).
    #[error("rule {rule}: unknown variable `{variable}`")]
    UnknownVariable {
        /// Index of the rule in the rule list.
        rule: usize,
        /// The name used.
        variable: String,
    },
    /// A rule names a term the variable does not have.
    #[error("rule {rule}: variable `{variable}` has no term `{term}`")]
    UnknownTerm {
        /// Index of the rule in the rule list.
        rule: usize,
        /// The variable.
        variable: String,
        /// The term name used.
        term: String,
    },
    /// The rule base is empty, or a rule has an empty AND/OR list.
    #[error("rule base is invalid: {reason}")]
    InvalidRuleBase {
        /// What is wrong, in words.
        reason: &'static str,
    },
    /// An input, measurement or parameter is NaN or infinite.
    #[error("`{what}` is not finite at index {index} (value {value})")]
    NonFiniteInput {
        /// Which input.
        what: &'static str,
        /// Index of the first bad element.
        index: usize,
        /// The bad value.
        value: f64,
    },
    /// A vector or matrix has the wrong size.
    #[error("`{what}` has size {actual}, expected {expected}")]
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// The expected size, as text (`rows×cols` or a length).
        expected: String,
        /// The size supplied.
        actual: String,
    },
    /// A model list is empty.
    #[error("at least one model is needed")]
    NoModels,
    /// A scalar parameter of evaluation or traversal comparison is out of range.
    #[error("parameter `{name}` = {value} is out of range: expected {accepted}")]
    ParameterOutOfRange {
        /// Name of the parameter (field name of the parameter struct).
        name: &'static str,
        /// The value supplied.
        value: f64,
        /// The accepted range, in words.
        accepted: &'static str,
    },
    /// The class list of an evaluation is empty, has duplicate names, or its low-adhesion
    /// flags do not match it.
    #[error("evaluation classes: {reason}")]
    InvalidClasses {
        /// What is wrong, in words.
        reason: String,
    },
    /// A class index pushed into an evaluation is not one of its classes.
    #[error(
        "sample {sample}: {what} class index {class} is out of range; {classes} classes (0..{classes})"
    )]
    ClassOutOfRange {
        /// Which argument (`truth`, `leading` or `predicted`).
        what: &'static str,
        /// 0-based index of the sample.
        sample: u64,
        /// The index supplied.
        class: usize,
        /// Number of classes.
        classes: usize,
    },
    /// Sample times (or distances) do not increase strictly, or are not finite.
    #[error(
        "{what}: sample {sample} is at {value} after {previous}; expected finite, strictly increasing values"
    )]
    NotIncreasing {
        /// Which series (`time_s`, or the run's `distance_m`).
        what: &'static str,
        /// 0-based index of the sample.
        sample: u64,
        /// The value supplied.
        value: f64,
        /// The value of the previous sample.
        previous: f64,
    },
    /// Two runs to compare do not overlap in distance by at least one window.
    #[error(
        "the runs do not overlap enough: reference covers [{reference_start_m}, {reference_end_m}] m, the other run (after the offset) [{other_start_m}, {other_end_m}] m; at least {needed_m} m of overlap needed"
    )]
    NoOverlap {
        /// First distance of the reference run, m.
        reference_start_m: f64,
        /// Last distance of the reference run, m.
        reference_end_m: f64,
        /// First distance of the other run (offset applied), m.
        other_start_m: f64,
        /// Last distance of the other run (offset applied), m.
        other_end_m: f64,
        /// The overlap needed (one window), m.
        needed_m: f64,
    },
    /// A comparison metric is undefined on the aligned data (e.g. a window where the
    /// reference is constant).
    #[error("column {column}, window starting at grid point {grid_index}, distance {distance_m} m")]
    Metric {
        /// Index of the compared column.
        column: usize,
        /// First grid point of the first window where the metric is undefined.
        grid_index: usize,
        /// Distance of that grid point (reference run's frame), m.
        distance_m: f64,
        /// The underlying error.
        source: postproc::PostprocError,
    },
    /// The mode transition matrix is not row-stochastic.
    #[error(
        "transition matrix row {row}: {reason} (entry/sum = {value}); expected entries in [0, 1] and rows summing to 1 within 1e-12"
    )]
    NotRowStochastic {
        /// The offending row.
        row: usize,
        /// What is wrong, in words.
        reason: &'static str,
        /// The offending entry or row sum.
        value: f64,
    },
    /// The initial mode probabilities are not a probability vector.
    #[error(
        "initial mode probabilities: {reason} (value {value}); expected entries in [0, 1] summing to 1 within 1e-12"
    )]
    InvalidProbabilities {
        /// What is wrong, in words.
        reason: &'static str,
        /// The offending entry or sum.
        value: f64,
    },
    /// A covariance that must be positive definite is not (Cholesky failed).
    #[error("model {model}: `{what}` is not positive definite (Cholesky pivot {pivot} = {value})")]
    NotPositiveDefinite {
        /// Index of the model.
        model: usize,
        /// Which matrix.
        what: &'static str,
        /// Index of the failing pivot.
        pivot: usize,
        /// Value of the failing pivot.
        value: f64,
    },
    /// A window given in seconds covers too few samples at this sample rate.
    #[error(
        "window of {window_s} s at {sample_rate_hz} Hz is {samples} samples; at least 1 needed"
    )]
    InvalidWindow {
        /// The window length supplied, in seconds.
        window_s: f64,
        /// The sample rate supplied, in hertz.
        sample_rate_hz: f64,
        /// The window length in samples (rounded).
        samples: usize,
    },
    /// A parameter is outside its accepted range.
    #[error("parameter `{name}` = {value} is out of range (accepted: {expected})")]
    InvalidParameter {
        /// Parameter (field) name.
        name: &'static str,
        /// The value supplied.
        value: f64,
        /// The accepted range.
        expected: String,
    },
    /// A calibration is inconsistent or incomplete.
    #[error("calibration: {0}")]
    InvalidCalibration(String),
    /// Building an adhesion model failed (bad design parameter, or no stabilising filter).
    #[error("adhesion model `{condition}` at {speed_mps} m/s")]
    AdhesionModel {
        /// Condition name.
        condition: String,
        /// Design speed \[m/s\].
        speed_mps: f64,
        /// The estimator's error.
        source: estimator::EstimatorError,
    },
    /// A mode-tracker setting is outside its accepted range.
    #[error("mode tracker `{field}` = {value} is invalid; expected {expected}")]
    InvalidSetting {
        /// Name of the setting.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// The accepted range, with its unit.
        expected: String,
    },
}
