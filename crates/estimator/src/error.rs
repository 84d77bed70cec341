//! Typed errors of the estimator numerics.
//!
//! Every variant names the matrix (by its textbook symbol, e.g. `"R"`) or the
//! parameter concerned, the offending value and, where there is one, the accepted range.

use thiserror::Error;

/// Errors returned by the Riccati solver, the matrix exponential and the
/// discretisation routines.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum EstimatorError {
    /// A matrix has zero rows or columns.
    #[error("matrix {matrix} is empty ({rows}x{cols}); at least 1x1 is required")]
    EmptyMatrix {
        /// Symbol of the matrix, e.g. `"A"`.
        matrix: &'static str,
        /// Number of rows given.
        rows: usize,
        /// Number of columns given.
        cols: usize,
    },

    /// A matrix does not have the shape the problem requires.
    #[error("matrix {matrix} has shape {rows}x{cols}, expected {expected_rows}x{expected_cols}")]
    DimensionMismatch {
        /// Symbol of the matrix, e.g. `"B"`.
        matrix: &'static str,
        /// Rows required.
        expected_rows: usize,
        /// Columns required.
        expected_cols: usize,
        /// Rows given.
        rows: usize,
        /// Columns given.
        cols: usize,
    },

    /// A matrix entry is NaN or infinite.
    #[error(
        "matrix {matrix} has a non-finite entry {value} at ({row}, {col}); all entries must be finite"
    )]
    NonFinite {
        /// Symbol of the matrix.
        matrix: &'static str,
        /// Row of the first offending entry.
        row: usize,
        /// Column of the first offending entry.
        col: usize,
        /// The offending value.
        value: f64,
    },

    /// A matrix that must be symmetric is not, within the tolerance.
    #[error(
        "matrix {matrix} is not symmetric: |m[{row},{col}] - m[{col},{row}]| = {asymmetry:e} exceeds \
         {tolerance:e} (relative tolerance times the largest entry magnitude)"
    )]
    NotSymmetric {
        /// Symbol of the matrix.
        matrix: &'static str,
        /// Row of the worst asymmetric pair.
        row: usize,
        /// Column of the worst asymmetric pair.
        col: usize,
        /// Absolute asymmetry found.
        asymmetry: f64,
        /// Absolute tolerance applied.
        tolerance: f64,
    },

    /// A matrix that must be positive definite (the weight/noise intensity `R`) is not:
    /// its Cholesky factorisation failed.
    #[error("matrix {matrix} is not positive definite (Cholesky factorisation failed)")]
    NotPositiveDefinite {
        /// Symbol of the matrix.
        matrix: &'static str,
    },

    /// A user-given state scale factor is not finite and strictly positive.
    #[error("state scale factor d[{index}] = {value} is invalid; it must be finite and > 0")]
    InvalidStateScale {
        /// Index of the state.
        index: usize,
        /// The offending value.
        value: f64,
    },

    /// A numerical option is outside its accepted range.
    #[error("option {name} = {value} is invalid; expected {expected}")]
    InvalidOption {
        /// Name of the option field.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// The accepted range, in words.
        expected: &'static str,
    },

    /// The sample interval is not finite and strictly positive.
    #[error("sample interval Ts = {value_s} s is invalid; it must be finite and > 0 s")]
    InvalidSampleInterval {
        /// The offending value \[s\].
        value_s: f64,
    },

    /// The Hamiltonian (or an iterate of the sign iteration) is numerically singular:
    /// it has an eigenvalue at or very near the origin, hence on the imaginary axis.
    /// No stabilising solution exists (e.g. an unstabilisable or undetectable pair with a
    /// mode on the imaginary axis, such as `A = [0]`, `B = [0]`).
    #[error(
        "the Hamiltonian has eigenvalues on or near the imaginary axis (iterate {iteration} is \
         singular, pivot ratio {pivot_ratio:e}): no stabilising solution \
         (check stabilisability of (A, B) and detectability of (A, Q)), or a badly scaled \
         problem solved without state scaling"
    )]
    HamiltonianSingular {
        /// Sign-iteration step at which the singular iterate appeared (0 = the Hamiltonian).
        iteration: usize,
        /// Smallest over largest LU pivot magnitude.
        pivot_ratio: f64,
    },

    /// The matrix-sign iteration did not converge within the iteration cap, typically
    /// because the Hamiltonian has eigenvalues on or near the imaginary axis.
    #[error(
        "matrix-sign iteration did not converge in {iterations} iterations (last relative change \
         {relative_change:e}, tolerance {tolerance:e}); the Hamiltonian probably has eigenvalues \
         on or near the imaginary axis"
    )]
    SignNotConverged {
        /// Iterations performed.
        iterations: usize,
        /// Last relative change ||Z_k+1 - Z_k||_1 / ||Z_k+1||_1.
        relative_change: f64,
        /// Convergence tolerance requested.
        tolerance: f64,
    },

    /// The converged sign matrix does not split the spectrum n/n (its trace should be 0):
    /// eigenvalues on the imaginary axis were pushed to one side.
    #[error(
        "the sign of the Hamiltonian has trace {trace} (expected 0 for an n/n split of its \
         eigenvalues): no stabilising solution"
    )]
    SpectrumNotSplit {
        /// Trace of the computed sign matrix.
        trace: f64,
    },

    /// The stable invariant subspace of the Hamiltonian is not the graph of a matrix
    /// (its top block is singular): the pair is unstabilisable or undetectable.
    #[error(
        "the stable invariant subspace of the Hamiltonian is not of the form [I; X] \
         (reciprocal condition {reciprocal_condition:e} of the least-squares system is below \
         {threshold:e}): no stabilising solution (check stabilisability of (A, B) and \
         detectability of (A, Q)), or a badly scaled problem solved without state scaling"
    )]
    NoStabilisingSolution {
        /// Estimated reciprocal condition of the least-squares matrix.
        reciprocal_condition: f64,
        /// Threshold under which the solution is rejected.
        threshold: f64,
    },

    /// The computed solution does not make the closed loop asymptotically stable.
    #[error(
        "the closed loop is not asymptotically stable: largest eigenvalue real part \
         {max_real_part} 1/s >= 0"
    )]
    ClosedLoopUnstable {
        /// Largest real part of the closed-loop eigenvalues \[1/s\].
        max_real_part: f64,
    },

    /// The relative Riccati residual of the computed solution is above the tolerance.
    #[error("relative Riccati residual {residual:e} exceeds the tolerance {tolerance:e}")]
    ResidualTooLarge {
        /// Relative residual found (see the `riccati` module docs for its definition).
        residual: f64,
        /// Tolerance requested.
        tolerance: f64,
    },

    /// No real principal logarithm could be computed.
    #[error("matrix logarithm undefined: {reason}")]
    LogarithmUndefined {
        /// What failed.
        reason: &'static str,
    },

    /// An eigenvalue iteration (Francis QR, symmetric QR or SVD) did not converge within
    /// its bounded number of sweeps, or met a non-finite entry. nalgebra's own entry
    /// points iterate without a bound and hang on some finite matrices (a cyclic
    /// permutation, nalgebra issue #611), so the crate never calls them on input data.
    #[error(
        "the eigenvalue iteration on {matrix} did not converge within {sweeps} sweeps (or the matrix has a non-finite entry)"
    )]
    EigenNotConverged {
        /// Matrix symbol.
        matrix: &'static str,
        /// Sweep bound used.
        sweeps: usize,
    },

    /// A force prior could not be fitted to the training data.
    #[error("force-prior fit: {what}")]
    PriorFit {
        /// What is wrong, with the run, sample or value concerned.
        what: String,
    },

    /// The Padé denominator in the matrix exponential is singular (only possible for
    /// non-finite or astronomically large inputs).
    #[error("Padé denominator V - U of the matrix exponential is singular")]
    SingularPadeDenominator,

    /// A tuning value is outside its accepted range (or not finite).
    #[error("tuning {field} = {value} is invalid; expected {expected}")]
    InvalidTuning {
        /// TOML key of the field, e.g. `"sensors.accel_noise_mps2"`.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// The accepted range, with its unit.
        expected: &'static str,
    },

    /// A tuning TOML document could not be parsed (syntax, unknown key, wrong type).
    #[error("estimator tuning file: {message}")]
    TuningToml {
        /// The parser's message (names the line and the key).
        message: String,
    },

    /// A tuning or schedule gives one of `vehicle_name` and `vehicle_fingerprint`
    /// without the other.
    #[error(
        "{missing} is missing: vehicle_name and vehicle_fingerprint record the vehicle together (give both, or neither)"
    )]
    IncompleteVehicleRecord {
        /// The key that is missing.
        missing: &'static str,
    },

    /// The vehicle's suspension cannot be written in deflection coordinates (the
    /// deflections plus the body's lateral and yaw coordinates are not independent), or
    /// the reduction to deflection coordinates is not exact.
    #[error(
        "design model: {what} (coupling {coupling:e} relative to the largest entry; must be 0)"
    )]
    DesignModel {
        /// What failed.
        what: &'static str,
        /// The offending relative magnitude.
        coupling: f64,
    },

    /// The design model is not detectable with the chosen sensors: a mode with
    /// non-negative real part is invisible to every sensor (PBH test).
    #[error(
        "design model not detectable: mode at {eigenvalue_re} {eigenvalue_im:+}i 1/s is \
         unobservable (PBH ratio {pbh_ratio:e} < {threshold:e}); it involves mostly state \
         {state}. Sensors enabled: {sensors}"
    )]
    Undetectable {
        /// Real part of the mode's eigenvalue \[1/s\].
        eigenvalue_re: f64,
        /// Imaginary part \[rad/s\].
        eigenvalue_im: f64,
        /// σ_min of the scaled PBH matrix over its norm.
        pbh_ratio: f64,
        /// Threshold applied.
        threshold: f64,
        /// Name of the state with the largest (scaled) eigenvector component.
        state: &'static str,
        /// Number of sensors enabled.
        sensors: usize,
    },

    /// A force or torque channel is unobservable with the chosen sensors: a (stable)
    /// mode of the force prior is invisible to every sensor, so the filter would only
    /// ever return its prior (zero) for it.
    #[error(
        "force channel {state} is unobservable with the chosen sensors (mode at \
         {eigenvalue_re} 1/s, PBH ratio {pbh_ratio:e} < {threshold:e}); the yaw torques need \
         the wheelset yaw-rate gyros"
    )]
    ForceUnobservable {
        /// Name of the force state with the largest eigenvector component.
        state: &'static str,
        /// Real part of the mode's eigenvalue \[1/s\].
        eigenvalue_re: f64,
        /// σ_min of the scaled PBH matrix over its norm.
        pbh_ratio: f64,
        /// Threshold applied.
        threshold: f64,
    },

    /// The doubling iteration for the discrete Riccati equation did not converge.
    #[error(
        "discrete Riccati doubling did not converge in {iterations} iterations (relative \
         change {relative_change:e}); the sampled model is probably not detectable"
    )]
    DareNotConverged {
        /// Iterations performed.
        iterations: usize,
        /// Last relative change.
        relative_change: f64,
    },

    /// The discrete filter is not stable (spectral radius of `Φ(I − LC)` ≥ 1).
    #[error("discrete filter unstable: spectral radius {spectral_radius} >= 1")]
    DiscreteFilterUnstable {
        /// Largest eigenvalue magnitude of `Φ(I − LC)`.
        spectral_radius: f64,
    },

    /// A batch input and output do not have the same number of rows.
    #[error("batch output has {output_rows} rows, input has {input_rows}; they must match")]
    BatchLength {
        /// Input rows.
        input_rows: usize,
        /// Output rows.
        output_rows: usize,
    },

    /// No sensor is enabled.
    #[error("no sensor enabled; the estimator needs at least the wheelset sensors")]
    NoSensors,
}
