//! CARE solver: closed forms, failure modes, a naive Riccati-ODE control, scaling.
#![allow(clippy::unwrap_used)]

use crate::common;

use common::{dmd, mat, random_problem, rel_err};
use estimator::riccati::relative_residual;
use estimator::{
    CareOptions, CareProblem, EstimatorError, FilterCareProblem, SignScaling, StateScaling,
    solve_care, solve_filter_care,
};
use nalgebra::{DMatrix, SMatrix};

fn m1(v: f64) -> DMatrix<f64> {
    DMatrix::from_element(1, 1, v)
}

fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    opts: &CareOptions,
) -> Result<estimator::CareSolution, EstimatorError> {
    solve_care(&CareProblem { a, b, q, r }, opts)
}

/// x = (a + √(a² + b²q/r))·r/b², closed-loop pole a − b²x/r = −√(a² + b²q/r).
#[test]
fn scalar_closed_form() {
    for &(a, b, q, r) in &[
        (1.5, 2.0, 3.0, 0.5),
        (-0.7, 0.3, 10.0, 2.0),
        (0.0, 1.0, 1.0, 1.0),
        (40.0, 1e-2, 1e-3, 1e2),
    ] {
        let sol = care(&m1(a), &m1(b), &m1(q), &m1(r), &CareOptions::default()).unwrap();
        let root = (a * a + b * b * q / r).sqrt();
        let x = (a + root) * r / (b * b);
        // The sign iteration stops at relative change 1e-10 with quadratic convergence, so
        // the solution is accurate to a few ulps; 1e-12 leaves room for the 1/b² scaling.
        assert!(
            ((sol.x[(0, 0)] - x) / x).abs() < 1e-12,
            "a={a}: {} vs {x}",
            sol.x[(0, 0)]
        );
        assert!(((sol.gain[(0, 0)] - b * x / r) / (b * x / r)).abs() < 1e-12);
        let pole = sol.statistics.closed_loop_eigenvalues[0];
        // Same accuracy argument as above for the pole a − b·K.
        assert!((pole.re + root).abs() < 1e-12 * root && pole.im.abs() < 1e-12 * root);
        assert!((sol.statistics.max_real_part + root).abs() < 1e-12 * root);
        assert!(sol.statistics.iterations >= 1 && sol.statistics.iterations < 100);
        // A relative residual is 0 in exact arithmetic; a few ε for a scalar.
        assert!(sol.statistics.relative_residual < 1e-14);
    }
}

/// Double integrator, Q = diag(q1, q2), R = r:
/// x12 = √(q1 r), x22 = √(r (q2 + 2 x12)), x11 = x12 x22 / r.
#[test]
fn double_integrator_closed_form() {
    let (q1, q2, r) = (4.0, 0.5, 0.25);
    let a = mat(&[&[0.0, 1.0], &[0.0, 0.0]]);
    let b = mat(&[&[0.0], &[1.0]]);
    let q = mat(&[&[q1, 0.0], &[0.0, q2]]);
    let sol = care(&a, &b, &q, &m1(r), &CareOptions::default()).unwrap();
    let x12 = (q1 * r).sqrt();
    let x22 = (r * (q2 + 2.0 * x12)).sqrt();
    let x11 = x12 * x22 / r;
    let want = mat(&[&[x11, x12], &[x12, x22]]);
    // Well-conditioned 2×2 problem: agreement to ~1e-15; 1e-12 for margin.
    assert!(rel_err(&sol.x, &want) < 1e-12, "{}", sol.x);
    assert!(sol.statistics.max_real_part < 0.0);
    // Symmetric by construction (explicit symmetrisation).
    assert_eq!(sol.x[(0, 1)], sol.x[(1, 0)]);
}

/// Scalar filter: p = (a + √(a² + c²w/r))·r/c², K = p c / r.
#[test]
fn scalar_filter_closed_form() {
    let (a, g, c, qn, r) = (0.8, 2.0, 3.0, 0.5, 0.1);
    let w = g * g * qn;
    let sol = solve_filter_care(
        &FilterCareProblem {
            a: &m1(a),
            g: &m1(g),
            c: &m1(c),
            q: &m1(qn),
            r: &m1(r),
        },
        &CareOptions::default(),
    )
    .unwrap();
    let p = (a + (a * a + c * c * w / r).sqrt()) * r / (c * c);
    // Same accuracy argument as the control scalar case.
    assert!(((sol.p[(0, 0)] - p) / p).abs() < 1e-12);
    assert!(((sol.gain[(0, 0)] - p * c / r) / (p * c / r)).abs() < 1e-12);
    assert!(sol.statistics.max_real_part < 0.0);
}

/// The filter form equals the control form of the dual problem.
#[test]
fn filter_is_dual_of_control() {
    let (a, b, q, r) = random_problem(7, 5, 2);
    // Use B as Cᵀ, Q as the noise intensity with G = I.
    let c = b.transpose();
    let g = DMatrix::identity(5, 5);
    let f = solve_filter_care(
        &FilterCareProblem {
            a: &a,
            g: &g,
            c: &c,
            q: &q,
            r: &r,
        },
        &CareOptions::default(),
    )
    .unwrap();
    let x = care(&a.transpose(), &b, &q, &r, &CareOptions::default()).unwrap();
    // Same arithmetic on the same data: agreement to rounding.
    assert!(rel_err(&f.p, &x.x) < 1e-13);
    assert!(rel_err(&f.gain, &x.gain.transpose()) < 1e-13);
    let k_direct = &f.p * c.transpose() * r.clone().try_inverse().unwrap();
    assert!(rel_err(&f.gain, &k_direct) < 1e-12);
}

/// A = [0], B = [0]: the Hamiltonian is nilpotent, no stabilising solution.
#[test]
fn unstabilisable_zero_system_is_an_error() {
    let err = care(
        &m1(0.0),
        &m1(0.0),
        &m1(1.0),
        &m1(1.0),
        &CareOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            EstimatorError::HamiltonianSingular { iteration: 0, .. }
        ),
        "{err:?}"
    );
}

/// Filter with an unstable mode that the measurement does not see: undetectable.
#[test]
fn undetectable_filter_is_an_error() {
    // Scalar: A = 1, C = 0.
    let err = solve_filter_care(
        &FilterCareProblem {
            a: &m1(1.0),
            g: &m1(1.0),
            c: &m1(0.0),
            q: &m1(1.0),
            r: &m1(1.0),
        },
        &CareOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(err, EstimatorError::NoStabilisingSolution { .. }),
        "{err:?}"
    );
    // Two states, the unstable one unobserved: A = diag(1, −1), C = [0, 1].
    let a = mat(&[&[1.0, 0.0], &[0.0, -1.0]]);
    let c = mat(&[&[0.0, 1.0]]);
    let g = DMatrix::identity(2, 2);
    let q = DMatrix::identity(2, 2);
    let err = solve_filter_care(
        &FilterCareProblem {
            a: &a,
            g: &g,
            c: &c,
            q: &q,
            r: &m1(1.0),
        },
        &CareOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(err, EstimatorError::NoStabilisingSolution { .. }),
        "{err:?}"
    );
}

/// Undamped oscillator with no input: Hamiltonian eigenvalues ±i on the imaginary axis.
#[test]
fn imaginary_axis_eigenvalues_are_an_error() {
    let a = mat(&[&[0.0, 1.0], &[-1.0, 0.0]]);
    let b = DMatrix::zeros(2, 1);
    let q = DMatrix::identity(2, 2);
    let err = care(&a, &b, &q, &m1(1.0), &CareOptions::default()).unwrap_err();
    assert!(
        matches!(
            err,
            EstimatorError::HamiltonianSingular { .. }
                | EstimatorError::SignNotConverged { .. }
                | EstimatorError::SpectrumNotSplit { .. }
                | EstimatorError::NoStabilisingSolution { .. }
        ),
        "{err:?}"
    );
}

#[test]
fn input_validation() {
    let a = DMatrix::identity(2, 2);
    let b = DMatrix::from_element(2, 1, 1.0);
    let q = DMatrix::identity(2, 2);
    let r = m1(1.0);
    let o = CareOptions::default();
    let bad_b = DMatrix::from_element(3, 1, 1.0);
    assert!(matches!(
        care(&a, &bad_b, &q, &r, &o),
        Err(EstimatorError::DimensionMismatch {
            matrix: "B",
            rows: 3,
            ..
        })
    ));
    let mut nan_a = a.clone();
    nan_a[(1, 0)] = f64::NAN;
    assert!(matches!(
        care(&nan_a, &b, &q, &r, &o),
        Err(EstimatorError::NonFinite {
            matrix: "A",
            row: 1,
            col: 0,
            ..
        })
    ));
    let asym_q = mat(&[&[1.0, 0.5], &[0.0, 1.0]]);
    assert!(matches!(
        care(&a, &b, &asym_q, &r, &o),
        Err(EstimatorError::NotSymmetric { matrix: "Q", .. })
    ));
    assert!(matches!(
        care(&a, &b, &q, &m1(-1.0), &o),
        Err(EstimatorError::NotPositiveDefinite { matrix: "R" })
    ));
    assert!(matches!(
        care(&DMatrix::zeros(0, 0), &b, &q, &r, &o),
        Err(EstimatorError::EmptyMatrix { matrix: "A", .. })
    ));
    let mut bad_scale = CareOptions::default();
    bad_scale.state_scaling = StateScaling::Diagonal(vec![1.0, -2.0]);
    assert!(matches!(
        care(&a, &b, &q, &r, &bad_scale),
        Err(EstimatorError::InvalidStateScale {
            index: 1,
            value: -2.0
        })
    ));
    let mut bad_tol = CareOptions::default();
    bad_tol.sign_tolerance = f64::NAN;
    assert!(matches!(
        care(&a, &b, &q, &r, &bad_tol),
        Err(EstimatorError::InvalidOption {
            name: "sign_tolerance",
            ..
        })
    ));
    // Errors print the matrix and the problem.
    let msg = care(&a, &b, &q, &m1(-1.0), &o).unwrap_err().to_string();
    assert!(
        msg.contains('R') && msg.contains("positive definite"),
        "{msg}"
    );
}

#[test]
fn iteration_cap_and_residual_check_report_errors() {
    let (a, b, q, r) = random_problem(11, 6, 2);
    let mut capped = CareOptions::default();
    capped.max_iterations = 1;
    assert!(matches!(
        care(&a, &b, &q, &r, &capped),
        Err(EstimatorError::SignNotConverged { iterations: 1, .. })
    ));
    let mut strict = CareOptions::default();
    strict.residual_tolerance = 1e-300;
    assert!(matches!(
        care(&a, &b, &q, &r, &strict),
        Err(EstimatorError::ResidualTooLarge { .. })
    ));
}

type M5 = SMatrix<f64, 5, 5>;

/// Naive control: integrate Ẋ = AᵀX + XA − XGX + Q from X(0) = 0 with RK4 until the
/// derivative vanishes. Its fixed point is the stabilising solution when (A, B) is
/// stabilisable and (A, Q) detectable.
fn riccati_ode_steady_state(a: &M5, g: &M5, q: &M5) -> M5 {
    let f = |x: &M5| a.transpose() * x + x * a - x * g * x + q;
    let mut x = M5::zeros();
    let dt = 1e-3;
    for _ in 0..2_000_000 {
        let k1 = f(&x);
        let k2 = f(&(x + k1 * (dt / 2.0)));
        let k3 = f(&(x + k2 * (dt / 2.0)));
        let k4 = f(&(x + k3 * dt));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        if f(&x).norm() < 1e-13 * x.norm() {
            return x;
        }
    }
    panic!("Riccati ODE did not reach steady state");
}

#[test]
fn random_case_matches_riccati_ode_and_has_small_residual() {
    let (a, b, q, r) = random_problem(20261213, 5, 2);
    let sol = care(&a, &b, &q, &r, &CareOptions::default()).unwrap();
    let g = &b * r.clone().try_inverse().unwrap() * b.transpose();
    // Backward-stable solver on a well-conditioned 5-state problem: residual ~1e-15.
    let res = relative_residual(&a, &g, &q, &sol.x);
    assert!(res < 1e-13, "residual {res}");
    assert!((res - sol.statistics.relative_residual).abs() < 1e-15);
    assert!(sol.statistics.max_real_part < 0.0);
    // Closed-loop eigenvalues are those of A − BK.
    let acl = &a - &b * &sol.gain;
    let mut want: Vec<f64> = acl.complex_eigenvalues().iter().map(|l| l.re).collect();
    let mut got: Vec<f64> = sol
        .statistics
        .closed_loop_eigenvalues
        .iter()
        .map(|l| l.re)
        .collect();
    want.sort_by(f64::total_cmp);
    got.sort_by(f64::total_cmp);
    for (w, g) in want.iter().zip(&got) {
        // Eigenvalues of a matrix and of its diagonal similarity: agree to ~1e-14·‖Acl‖.
        assert!((w - g).abs() < 1e-10, "{w} vs {g}");
    }

    let to5 = |m: &DMatrix<f64>| M5::from_fn(|i, j| m[(i, j)]);
    let x_ode = riccati_ode_steady_state(&to5(&a), &to5(&g), &to5(&q));
    let x_ode = DMatrix::from_fn(5, 5, |i, j| x_ode[(i, j)]);
    // The ODE stops when ‖Ẋ‖ < 1e-13‖X‖; the distance to the fixed point is about
    // ‖Ẋ‖/(2|Re λ_slowest|), well below 1e-9 relative for this problem's poles
    // (|Re λ| > 0.1); RK4 has no bias at a fixed point.
    let e = rel_err(&sol.x, &x_ode);
    assert!(e < 1e-9, "sign vs ODE relative error {e}");
}

#[test]
fn sign_scalings_agree() {
    let (a, b, q, r) = random_problem(3, 8, 3);
    let mut results = Vec::new();
    for s in [
        SignScaling::Determinant,
        SignScaling::Frobenius,
        SignScaling::Unscaled,
    ] {
        let mut o = CareOptions::default();
        o.sign_scaling = s;
        let sol = care(&a, &b, &q, &r, &o).unwrap();
        results.push((sol.x, sol.statistics.iterations));
    }
    for (x, _) in &results[1..] {
        // Three runs of a backward-stable method on a well-conditioned problem.
        assert!(rel_err(x, &results[0].0) < 1e-11);
    }
    // Scaling exists to cut the iteration count.
    assert!(
        results[0].1 <= results[2].1,
        "{:?}",
        results.iter().map(|r| r.1).collect::<Vec<_>>()
    );
}

/// States in units 1e-4 … 1e3 apart: the equivalent problem with x' = D x̃ must give
/// X' = D⁻¹ X D⁻¹ under every automatic and the user scaling.
#[test]
fn badly_scaled_equivalent_problem_gives_same_answer() {
    let n = 6;
    let (a, b, q, r) = random_problem(99, n, 2);
    let reference = care(&a, &b, &q, &r, &CareOptions::default()).unwrap();
    let d = [1e-4, 3e-3, 1.0, 7.0, 2e2, 1e3];
    let dinv: Vec<f64> = d.iter().map(|v| 1.0 / v).collect();
    // x_phys = D x: A' = D A D⁻¹, B' = D B, Q' = D⁻¹ Q D⁻¹.
    let a_p = DMatrix::from_fn(n, n, |i, j| d[i] * a[(i, j)] / d[j]);
    let b_p = DMatrix::from_fn(n, 2, |i, j| d[i] * b[(i, j)]);
    let q_p = dmd(&dinv, &q);
    for scaling in [
        StateScaling::BalanceHamiltonian,
        StateScaling::WeightDiagonal,
        StateScaling::Diagonal(d.to_vec()),
    ] {
        let mut o = CareOptions::default();
        o.state_scaling = scaling.clone();
        let sol = care(&a_p, &b_p, &q_p, &r, &o).unwrap();
        // Back to the reference units: X = D X' D.
        let x_back = dmd(&d, &sol.x);
        let e = rel_err(&x_back, &reference.x);
        // In scaled units the problem is the reference one (up to power-of-two rounding
        // of the automatic scales), so agreement is limited by the conditioning of the
        // reference problem (~1e-14 observed); 1e-10 leaves margin.
        assert!(e < 1e-10, "{scaling:?}: relative error {e}");
        assert!(sol.statistics.max_real_part < 0.0);
    }
}

/// The same for the filter form (the scaling is applied to the dual problem).
#[test]
fn badly_scaled_filter_gives_same_answer() {
    let n = 5;
    let (a, b, q, r) = random_problem(5, n, 2);
    let c = b.transpose();
    let g = DMatrix::identity(n, n);
    let reference = solve_filter_care(
        &FilterCareProblem {
            a: &a,
            g: &g,
            c: &c,
            q: &q,
            r: &r,
        },
        &CareOptions::default(),
    )
    .unwrap();
    let d = [1e-4, 1e-1, 1.0, 50.0, 1e3];
    // x_phys = D x: A' = D A D⁻¹, G' = D G, C' = C D⁻¹ → P' = D P D.
    let a_p = DMatrix::from_fn(n, n, |i, j| d[i] * a[(i, j)] / d[j]);
    let g_p = DMatrix::from_fn(n, n, |i, j| d[i] * g[(i, j)]);
    let c_p = DMatrix::from_fn(2, n, |i, j| c[(i, j)] / d[j]);
    let dinv: Vec<f64> = d.iter().map(|v| 1.0 / v).collect();
    for scaling in [
        StateScaling::BalanceHamiltonian,
        StateScaling::WeightDiagonal,
        StateScaling::Diagonal(d.to_vec()),
    ] {
        let mut o = CareOptions::default();
        o.state_scaling = scaling.clone();
        let sol = solve_filter_care(
            &FilterCareProblem {
                a: &a_p,
                g: &g_p,
                c: &c_p,
                q: &q,
                r: &r,
            },
            &o,
        )
        .unwrap();
        let p_back = dmd(&dinv, &sol.p);
        let e = rel_err(&p_back, &reference.p);
        // As in the control case.
        assert!(e < 1e-10, "{scaling:?}: relative error {e}");
    }
}

/// The target size (up to 60 states) with states spread over 1e-4 … 1e3, solved with the
/// default options: residual and stability checked (timing is in `benches/care.rs`).
#[test]
fn sixty_state_mixed_scale_problem_solves() {
    for n in [40, 60] {
        let m = n / 4;
        let (a0, b0, q0, r) = random_problem(n as u64, n, m);
        let d: Vec<f64> = (0..n)
            .map(|i| 10f64.powf(-4.0 + 7.0 * i as f64 / (n - 1) as f64))
            .collect();
        let dinv: Vec<f64> = d.iter().map(|v| 1.0 / v).collect();
        let a = DMatrix::from_fn(n, n, |i, j| d[i] * a0[(i, j)] / d[j]);
        let b = DMatrix::from_fn(n, m, |i, j| d[i] * b0[(i, j)]);
        let q = dmd(&dinv, &q0);
        let sol = care(&a, &b, &q, &r, &CareOptions::default()).unwrap();
        let s = &sol.statistics;
        // Backward-stable solve of a well-conditioned (after scaling) problem: the
        // residual is a modest multiple of n·ε ≈ 1e-14.
        assert!(
            s.relative_residual_scaled < 1e-12 && s.relative_residual < 1e-12,
            "n={n}: {s:?}"
        );
        assert!(s.max_real_part < 0.0);
        assert!(s.iterations < 30, "n={n}: {} iterations", s.iterations);
        // Same answer as the unscaled-units problem, compared in order-one units.
        let reference = care(&a0, &b0, &q0, &r, &CareOptions::default()).unwrap();
        let e = rel_err(&dmd(&d, &sol.x), &reference.x);
        // Conditioning of a random 60-state CARE: ~1e-13 observed; 1e-10 margin.
        assert!(e < 1e-10, "n={n}: {e}");
    }
}

/// Weight-diagonal scaling with a zero on the diagonal of Q (that state gets the
/// geometric mean of the others): double integrator with Q = diag(q1, 0).
#[test]
fn weight_scaling_with_zero_diagonal() {
    let (q1, r) = (9.0, 4.0);
    let a = mat(&[&[0.0, 1.0], &[0.0, 0.0]]);
    let b = mat(&[&[0.0], &[1.0]]);
    let q = mat(&[&[q1, 0.0], &[0.0, 0.0]]);
    let mut o = CareOptions::default();
    o.state_scaling = StateScaling::WeightDiagonal;
    let sol = care(&a, &b, &q, &m1(r), &o).unwrap();
    let x12 = (q1 * r).sqrt();
    let x22 = (r * 2.0 * x12).sqrt();
    let want = mat(&[&[x12 * x22 / r, x12], &[x12, x22]]);
    // Closed form, well conditioned: as in `double_integrator_closed_form`.
    assert!(rel_err(&sol.x, &want) < 1e-12);
    // 1/√9 rounds to the power of two 0.25; the zero diagonal gets the same fill.
    assert_eq!(sol.statistics.state_scale, vec![0.25, 0.25]);
}
