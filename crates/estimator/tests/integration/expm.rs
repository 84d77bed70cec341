//! Matrix exponential and discretisation: closed forms and naive controls.
#![allow(clippy::unwrap_used)]

use crate::common;

use common::{mat, random_matrix, rel_err};
use estimator::expm::pade_coefficients;
use estimator::{EstimatorError, discrete_process_noise, discretise_zoh, expm};
use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// `b_j = c · (2m − j)! / (j! (m − j)!)`, normalised so that `b_m = 1`.
#[test]
fn pade_coefficients_follow_the_factorial_formula() {
    fn fact(k: usize) -> f64 {
        (1..=k).map(|i| i as f64).product()
    }
    for m in [3, 5, 7, 9, 13] {
        let b = pade_coefficients(m).unwrap();
        let raw = |j: usize| fact(2 * m - j) / (fact(j) * fact(m - j));
        for (j, bj) in b.iter().enumerate() {
            let want = raw(j) / raw(m);
            // Factorials up to 26! are exact to ~1 ulp in f64; the tables are integers.
            assert!(((bj - want) / want).abs() < 1e-14, "m={m} j={j}");
        }
    }
    assert!(pade_coefficients(4).is_none());
}

#[test]
fn diagonal_closed_form() {
    let d = [1.0, -2.0, 0.5, 10.0, -30.0, 1e-3];
    let a = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&d));
    let e = expm(&a).unwrap();
    for (i, di) in d.iter().enumerate() {
        // ‖A‖₁ = 30 forces s = 3 squarings; each squaring of a diagonal entry doubles its
        // relative error, so ~10 ulps; 1e-13 margin.
        assert!(((e[(i, i)] - di.exp()) / di.exp()).abs() < 1e-13, "i={i}");
    }
    assert_eq!(e[(0, 1)], 0.0);
}

#[test]
fn nilpotent_closed_form() {
    // Strictly upper triangular: e^N = I + N + N²/2 + N³/6 exactly (N⁴ = 0).
    let n = mat(&[
        &[0.0, 2.0, -1.0, 3.0],
        &[0.0, 0.0, 4.0, 0.5],
        &[0.0, 0.0, 0.0, -6.0],
        &[0.0, 0.0, 0.0, 0.0],
    ]);
    let n2 = &n * &n;
    let n3 = &n2 * &n;
    let want = DMatrix::identity(4, 4) + &n + &n2 * 0.5 + &n3 / 6.0;
    let e = expm(&n).unwrap();
    // ‖N‖₁ ≈ 9.5 means one squaring of a non-normal matrix: a few ulps of ‖e^N‖.
    assert!(rel_err(&e, &want) < 1e-14, "{}", rel_err(&e, &want));
}

#[test]
fn rotation_generator_closed_form() {
    for wt in [0.01, 0.3, 2.0, 30.0] {
        let a = mat(&[&[0.0, -wt], &[wt, 0.0]]);
        let e = expm(&a).unwrap();
        let want = mat(&[&[wt.cos(), -wt.sin()], &[wt.sin(), wt.cos()]]);
        // For ωt = 30 there are 3 squarings of an orthogonal matrix, so the error grows
        // like 2³ ulps of ‖e^A‖ ≈ 1, plus the ulp of ωt itself.
        assert!((&e - &want).amax() < 1e-13, "wt={wt}");
    }
}

/// Naive control: Taylor series `Σ A^k/k!` to convergence, valid for small norms, with
/// 2^s scaling and squaring done in the test for a moderate norm.
#[test]
fn random_matrices_match_taylor_series() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for (n, norm_scale) in [(3, 0.01), (5, 0.3), (8, 1.0), (10, 4.0)] {
        let a = random_matrix(&mut rng, n, n) * norm_scale;
        let s = 4;
        let a_s = &a / 2.0_f64.powi(s);
        let mut term = DMatrix::identity(n, n);
        let mut sum = term.clone();
        for k in 1..40 {
            term = &term * &a_s / k as f64;
            sum += &term;
        }
        for _ in 0..s {
            sum = &sum * &sum;
        }
        let e = expm(&a).unwrap();
        // Taylor with 40 terms at ‖A/16‖ < 3 converges below 1e-17; 4 squarings add
        // ~16 ulps; 1e-13 covers both methods.
        assert!(rel_err(&e, &sum) < 1e-13, "n={n}: {}", rel_err(&e, &sum));
        // e^A e^{−A} = I, up to the forward error of each factor times the other's norm
        // (~ε‖e^A‖‖e^{−A}‖, large when A has eigenvalues with big real parts): 1e3·ε.
        let e_neg = expm(&(-&a)).unwrap();
        let bound = 1e3 * f64::EPSILON * e.norm() * e_neg.norm();
        let prod = &e * &e_neg;
        assert!((prod - DMatrix::identity(n, n)).amax() < bound, "n={n}");
    }
}

#[test]
fn expm_input_errors() {
    assert!(matches!(
        expm(&DMatrix::zeros(2, 3)),
        Err(EstimatorError::DimensionMismatch { matrix: "A", .. })
    ));
    let mut a = DMatrix::zeros(2, 2);
    a[(0, 1)] = f64::INFINITY;
    assert!(matches!(
        expm(&a),
        Err(EstimatorError::NonFinite {
            matrix: "A",
            row: 0,
            col: 1,
            ..
        })
    ));
}

#[test]
fn zoh_scalar_closed_form() {
    let (b, ts) = (3.0, 0.1);
    for a in [-2.0, 0.5, 0.0] {
        let z = discretise_zoh(
            &DMatrix::from_element(1, 1, a),
            &DMatrix::from_element(1, 1, b),
            ts,
        )
        .unwrap();
        let phi = f64::exp(a * ts);
        let gamma = if a == 0.0 {
            b * ts
        } else {
            (phi - 1.0) / a * b
        };
        // Padé of a tiny 2×2 augmented matrix: ~1 ulp.
        assert!((z.phi[(0, 0)] - phi).abs() < 1e-15);
        assert!((z.gamma[(0, 0)] - gamma).abs() < 1e-15 * gamma.abs().max(1.0));
    }
}

#[test]
fn zoh_double_integrator_closed_form() {
    let a = mat(&[&[0.0, 1.0], &[0.0, 0.0]]);
    let b = mat(&[&[0.0], &[1.0]]);
    let ts = 0.25;
    let z = discretise_zoh(&a, &b, ts).unwrap();
    let phi = mat(&[&[1.0, ts], &[0.0, 1.0]]);
    let gamma = mat(&[&[ts * ts / 2.0], &[ts]]);
    // Nilpotent augmented matrix: the Padé approximant is exact up to rounding.
    assert!((&z.phi - phi).amax() < 1e-15);
    assert!((&z.gamma - gamma).amax() < 1e-15);
    assert_eq!(z.ts_s, ts);
}

#[test]
fn van_loan_closed_forms() {
    // Scalar: Qd = g² q (e^{2aT} − 1)/(2a).
    let (a, g, q, ts) = (-1.5, 2.0, 0.7, 0.3);
    let n = discrete_process_noise(
        &DMatrix::from_element(1, 1, a),
        &DMatrix::from_element(1, 1, g),
        &DMatrix::from_element(1, 1, q),
        ts,
    )
    .unwrap();
    let want = g * g * q * ((2.0 * a * ts).exp() - 1.0) / (2.0 * a);
    // Product of two exponential blocks: a few ulps.
    assert!(((n.qd[(0, 0)] - want) / want).abs() < 1e-14);
    assert!(((n.phi[(0, 0)] - (a * ts).exp()) / (a * ts).exp()).abs() < 1e-15);

    // Double integrator driven by acceleration noise of intensity q:
    // Qd = q [T³/3, T²/2; T²/2, T].
    let a = mat(&[&[0.0, 1.0], &[0.0, 0.0]]);
    let g = mat(&[&[0.0], &[1.0]]);
    let (q, ts) = (4.0, 0.1);
    let n = discrete_process_noise(&a, &g, &DMatrix::from_element(1, 1, q), ts).unwrap();
    let t = ts;
    let want = mat(&[
        &[q * t.powi(3) / 3.0, q * t * t / 2.0],
        &[q * t * t / 2.0, q * t],
    ]);
    // Entries from 1e-3 to 0.4, polynomial in T: exact up to rounding.
    assert!(rel_err(&n.qd, &want) < 1e-14);
}

/// Naive control: Simpson's rule on ∫ e^{Aτ} W e^{Aᵀτ} dτ.
#[test]
fn van_loan_matches_simpson_quadrature() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let n = 4;
    let a = random_matrix(&mut rng, n, n) * 2.0;
    let g = random_matrix(&mut rng, n, 2);
    let q = mat(&[&[1.0, 0.2], &[0.2, 0.5]]);
    let ts = 0.2;
    let got = discrete_process_noise(&a, &g, &q, ts).unwrap();
    let w = &g * &q * g.transpose();
    let steps = 200;
    let h = ts / steps as f64;
    let f = |t: f64| {
        let e = expm(&(&a * t)).unwrap();
        &e * &w * e.transpose()
    };
    let mut sum = f(0.0) + f(ts);
    for k in 1..steps {
        sum += f(k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    let simpson = sum * (h / 3.0);
    // Simpson's error ~ T h⁴ max‖f⁗‖/180 with ‖A‖ ≈ 4: (1e-3)⁴·4⁴·0.2/180 ≈ 3e-13
    // relative; 1e-10 margin.
    assert!(
        rel_err(&got.qd, &simpson) < 1e-10,
        "{}",
        rel_err(&got.qd, &simpson)
    );
    // Symmetric by construction.
    assert_eq!(got.qd, got.qd.transpose());
}

#[test]
fn discretisation_input_errors() {
    let a = DMatrix::identity(2, 2);
    let b = DMatrix::from_element(2, 1, 1.0);
    for ts in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            discretise_zoh(&a, &b, ts),
            Err(EstimatorError::InvalidSampleInterval { .. })
        ));
    }
    assert!(matches!(
        discretise_zoh(&a, &DMatrix::zeros(3, 1), 0.1),
        Err(EstimatorError::DimensionMismatch { matrix: "B", .. })
    ));
    let asym = mat(&[&[1.0, 0.3], &[0.0, 1.0]]);
    assert!(matches!(
        discrete_process_noise(&a, &a, &asym, 0.1),
        Err(EstimatorError::NotSymmetric { matrix: "Q", .. })
    ));
}
