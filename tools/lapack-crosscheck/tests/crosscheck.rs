//! Cross-check of the estimator's sign-function CARE solver against an independent
//! algorithm through LAPACK: the eigenvector method (Laub 1979 / MacFarlane 1963). The
//! stable invariant subspace of the Hamiltonian is spanned by the eigenvectors `[U₁; U₂]`
//! of its n eigenvalues with negative real part (LAPACK `dgeev`, [`eig_general`]), and
//! `X = U₂ U₁⁻¹`.
//!
//! Only built with `--features lapack` (needs libopenblas-dev; see
//! `tools/lapack-crosscheck.sh`).
#![cfg(feature = "lapack")]
#![allow(clippy::unwrap_used)]

#[path = "../../../crates/estimator/tests/common/mod.rs"]
mod common;

#[allow(dead_code)]
mod reference {
    include!("../../reference/riccati/reference_values.rs");
}

use common::{dmd, mat, random_problem, rel_err};
use estimator::{CareOptions, CareProblem, solve_care};
use lapack_crosscheck::eig_general;
use nalgebra::{Complex, DMatrix};

/// Eigenvector method through LAPACK.
fn care_eigenvector(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> DMatrix<f64> {
    let n = a.nrows();
    let g = b * r.clone().try_inverse().unwrap() * b.transpose();
    let h = DMatrix::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => a[(i, j)],
        (true, false) => -g[(i, j - n)],
        (false, true) => -q[(i - n, j)],
        (false, false) => -a[(j - n, i - n)],
    });
    let (vals, vecs) = eig_general(&h).unwrap();
    let stable: Vec<usize> = (0..2 * n).filter(|&k| vals[k].re < 0.0).collect();
    assert_eq!(stable.len(), n, "Hamiltonian must split n/n");
    let u1 = DMatrix::from_fn(n, n, |i, k| vecs[(i, stable[k])]);
    let u2 = DMatrix::from_fn(n, n, |i, k| vecs[(n + i, stable[k])]);
    let x: DMatrix<Complex<f64>> = u2 * u1.try_inverse().unwrap();
    let max_im = x.iter().map(|z| z.im.abs()).fold(0.0, f64::max);
    let max_re = x.iter().map(|z| z.re.abs()).fold(0.0, f64::max);
    // Conjugate eigenvector pairs make X real up to rounding amplified by cond(U₁).
    assert!(max_im < 1e-8 * max_re, "imaginary part {max_im}");
    let x = DMatrix::from_fn(n, n, |i, j| x[(i, j)].re);
    (&x + x.transpose()) * 0.5
}

#[test]
fn sign_function_matches_lapack_eigenvector_method() {
    for (seed, n, m) in [(1, 4, 1), (2, 8, 2), (3, 15, 4), (4, 30, 6)] {
        let (a, b, q, r) = random_problem(seed, n, m);
        let sign = solve_care(
            &CareProblem {
                a: &a,
                b: &b,
                q: &q,
                r: &r,
            },
            &CareOptions::default(),
        )
        .unwrap();
        let eig = care_eigenvector(&a, &b, &q, &r);
        let e = rel_err(&sign.x, &eig);
        // Two different algorithms; the eigenvector method's error grows with cond(U₁)
        // (non-normal Hamiltonians): 1e-14 (n = 4) … 3e-13 (n = 30) observed; 1e-10 allows
        // for other LAPACK builds.
        assert!(e < 1e-10, "seed {seed}, n {n}: relative difference {e}");
    }
}

#[test]
fn mixed_scale_reference_matches_lapack_in_scaled_units() {
    let (a, b, q, r) = (
        mat(reference::CARE10_A),
        mat(reference::CARE10_B),
        mat(reference::CARE10_Q),
        mat(reference::CARE10_R),
    );
    let d = reference::CARE10_D[0];
    // The eigenvector method has no scaling of its own: give it the problem in order-one
    // units (Ã = D⁻¹AD, B̃ = D⁻¹B, Q̃ = DQD) and compare X̃ = DXD.
    let n = a.nrows();
    let a_s = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]);
    let b_s = DMatrix::from_fn(n, b.ncols(), |i, j| b[(i, j)] / d[i]);
    let q_s = dmd(d, &q);
    let eig = care_eigenvector(&a_s, &b_s, &q_s, &r);
    let sign = solve_care(
        &CareProblem {
            a: &a,
            b: &b,
            q: &q,
            r: &r,
        },
        &CareOptions::default(),
    )
    .unwrap();
    let e = rel_err(&dmd(d, &sign.x), &eig);
    // As above (4e-14 observed).
    assert!(e < 1e-10, "relative difference {e}");
}

/// The wrapper itself on a closed form: a rotation-like 2×2 block with eigenvalues
/// −1 ± 2i and a real eigenvalue 3.
#[test]
fn dgeev_wrapper_unpacks_a_complex_pair() {
    let a = DMatrix::from_row_slice(3, 3, &[-1.0, -2.0, 0.0, 2.0, -1.0, 0.0, 0.0, 0.0, 3.0]);
    let (vals, vecs) = eig_general(&a).unwrap();
    let ac = a.map(|v| Complex::new(v, 0.0));
    let mut got: Vec<(f64, f64)> = vals.iter().map(|z| (z.re, z.im)).collect();
    got.sort_by(|p, q| p.partial_cmp(q).unwrap());
    let want = [(-1.0, -2.0), (-1.0, 2.0), (3.0, 0.0)];
    for (g, w) in got.iter().zip(want) {
        assert!(
            (g.0 - w.0).abs() < 1e-14 && (g.1 - w.1).abs() < 1e-14,
            "{got:?}"
        );
    }
    for (k, &lambda) in vals.iter().enumerate() {
        let v = vecs.column(k);
        let res = (&ac * v - v * lambda).norm();
        assert!(res < 1e-14, "column {k}: residual {res}");
    }
}
