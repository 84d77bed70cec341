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

    /// The Padé denominator in the matrix exponential is singular (only possible for
    /// non-finite or astronomically large inputs).
    #[error("Padé denominator V - U of the matrix exponential is singular")]
    SingularPadeDenominator,
}
