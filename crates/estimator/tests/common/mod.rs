//! Helpers shared by the integration tests.
#![allow(dead_code)]

use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Builds a matrix from row slices (the layout of the reference tables).
pub fn mat(rows: &[&[f64]]) -> DMatrix<f64> {
    let r = rows.len();
    let c = rows[0].len();
    DMatrix::from_fn(r, c, |i, j| rows[i][j])
}

/// Relative Frobenius distance `‖x − y‖_F / ‖y‖_F`.
pub fn rel_err(x: &DMatrix<f64>, y: &DMatrix<f64>) -> f64 {
    (x - y).norm() / y.norm()
}

/// Seeded random matrix with entries uniform in (−1, 1).
pub fn random_matrix(rng: &mut ChaCha8Rng, rows: usize, cols: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |_, _| rng.random_range(-1.0..1.0))
}

/// Seeded random control problem (A, B, Q, R): generic, hence stabilisable and (Q > 0)
/// detectable.
pub fn random_problem(
    seed: u64,
    n: usize,
    m: usize,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let a = random_matrix(&mut rng, n, n);
    let b = random_matrix(&mut rng, n, m);
    let c = random_matrix(&mut rng, n, n);
    let q = c.transpose() * &c + DMatrix::identity(n, n) * 0.1;
    let l = random_matrix(&mut rng, m, m);
    let r = &l * l.transpose() + DMatrix::identity(m, m);
    (a, b, q, r)
}

/// `D M D` for a diagonal `D = diag(d)`.
pub fn dmd(d: &[f64], m: &DMatrix<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| d[i] * m[(i, j)] * d[j])
}
