//! Output-regressor (AR) identification: recovery of known coefficients, fast running
//! normal equations against a naive per-window solve, eigenvalue conventions, singular
//! windows.
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas
use crate::common;

use num_complex::Complex64;
use postproc::PostprocError;
use postproc::ar::{ArEstimate, ArIdentifier, ArParams, ar_roots};
use postproc::lsq::SingularPolicy;

const TS: f64 = 0.005;

fn whole_record_fit(theta: &[f64], n: usize, seed: u64) -> Vec<f64> {
    let y = common::simulate_ar(theta, n, seed);
    let p = theta.len();
    let params = ArParams {
        order: p,
        // One window covering every equation of the record.
        window_s: (n - p) as f64 * TS,
        average_s: TS,
        singular: SingularPolicy::Error,
    };
    let mut id = ArIdentifier::new(&params, TS).expect("valid");
    let mut last = None;
    for v in &y {
        if let Some(step) = id.push(*v).expect("non-singular") {
            last = Some(step.estimate);
        }
    }
    last.expect("one full window").coefficients().to_vec()
}

#[test]
fn recovers_ar1_coefficient_within_four_standard_errors() {
    let n = 20_000;
    let got = whole_record_fit(&[0.9], n, 42);
    // Asymptotic LS standard error for AR(1): √((1 − θ²)/N) = 0.0031 (Ljung 1999, §9).
    // 4σ: a false failure once in ~16 000 seeds; the seed is fixed anyway.
    let se = ((1.0 - 0.81) / n as f64).sqrt();
    assert!((got[0] - 0.9).abs() < 4.0 * se, "θ1 = {}", got[0]);
}

#[test]
fn recovers_ar2_coefficients_within_four_standard_errors() {
    let n = 20_000;
    let theta = [1.5, -0.7];
    let got = whole_record_fit(&theta, n, 43);
    // For AR(2) both coefficients have asymptotic variance (1 − θ2²)/N.
    let se = ((1.0 - 0.49) / n as f64).sqrt();
    for k in 0..2 {
        assert!(
            (got[k] - theta[k]).abs() < 4.0 * se,
            "θ{} = {}",
            k + 1,
            got[k]
        );
    }
}

fn naive_window_fit(y: &[f64], t: usize, w: usize, p: usize) -> Vec<f64> {
    // Normal equations summed from scratch over targets t−w+1 ..= t, solved by nalgebra LU.
    let mut a = nalgebra::DMatrix::<f64>::zeros(p, p);
    let mut b = nalgebra::DVector::<f64>::zeros(p);
    for s in t + 1 - w..=t {
        for i in 0..p {
            b[i] += y[s - 1 - i] * y[s];
            for j in 0..p {
                a[(i, j)] += y[s - 1 - i] * y[s - 1 - j];
            }
        }
    }
    a.lu().solve(&b).expect("regular").iter().cloned().collect()
}

#[test]
fn running_normal_equations_match_naive_per_window_solve() {
    for theta in [vec![0.95], vec![1.5, -0.7], vec![0.5, 0.2, -0.3]] {
        let p = theta.len();
        let y = common::simulate_ar(&theta, 6000, 9);
        let params = ArParams {
            order: p,
            window_s: 1.0, // 200 equations
            average_s: 0.1,
            singular: SingularPolicy::Error,
        };
        let mut id = ArIdentifier::new(&params, TS).expect("valid");
        let w = id.window_samples();
        for (t, v) in y.iter().enumerate() {
            let step = id.push(*v).expect("regular");
            if t + 1 < w + p {
                assert!(step.is_none(), "no estimate before the first full window");
                continue;
            }
            if t % 37 == 0 {
                let got = step.expect("full window").estimate;
                let want = naive_window_fit(&y, t, w, p);
                for k in 0..p {
                    // Running sums over ≤ 200 rows between recomputes, condition number of
                    // XᵀX ≲ 1e2: agreement to ~1e-12; 1e-9 leaves margin.
                    assert!(
                        (got.coefficients()[k] - want[k]).abs() < 1e-9,
                        "t={t} k={k}"
                    );
                }
            }
        }
    }
}

#[test]
fn eigenvalue_conventions() {
    // AR(1): z = θ, Re λ = ln|θ|/Ts; negative θ gives the principal branch Im λ = π/Ts.
    let e = ArEstimate::from_coefficients(&[0.9], TS).expect("valid");
    assert!((e.dominant_real_part_per_s() - 0.9f64.ln() / TS).abs() < 1e-12);
    let e = ArEstimate::from_coefficients(&[-0.5], TS).expect("valid");
    let l = e.continuous_eigenvalue(0);
    assert!((l.re - 0.5f64.ln() / TS).abs() < 1e-12);
    assert!((l.im - std::f64::consts::PI / TS).abs() < 1e-9);
    // z = 0 is clamped, never infinite.
    let e = ArEstimate::from_coefficients(&[0.0], TS).expect("valid");
    assert!(e.dominant_real_part_per_s().is_finite());
    // AR(2) with complex roots 0.75 ± 0.3708i: |z| = √0.7.
    let e = ArEstimate::from_coefficients(&[1.5, -0.7], TS).expect("valid");
    assert!((e.eigenvalues_z()[0].norm() - 0.7f64.sqrt()).abs() < 1e-12);
    assert!((e.eigenvalues_z()[0].re - 0.75).abs() < 1e-12);
    // AR(3) via Durand–Kerner: roots 0.8, 0.5, −0.3 → z³ − 1.0z² + 0.01z + 0.12, θ = [1, −0.01, −0.12].
    let mut z = [Complex64::new(0.0, 0.0); 3];
    ar_roots(&[1.0, -0.01, -0.12], &mut z);
    for (got, want) in z.iter().zip([0.8, 0.5, -0.3]) {
        // Simple, well-separated roots: Durand–Kerner converges to rounding.
        assert!(
            (got - Complex64::new(want, 0.0)).norm() < 1e-10,
            "{got} vs {want}"
        );
    }
}

#[test]
fn singular_window_is_a_typed_error_naming_the_window() {
    // 2 s of signal, then 3 s of exact zeros: the first all-zero 1 s window starts at 2 s.
    let mut y = common::simulate_ar(&[0.9], 1000, 1);
    y[400..].iter_mut().for_each(|v| *v = 0.0);
    let params = ArParams {
        order: 1,
        window_s: 1.0,
        average_s: 0.5,
        singular: SingularPolicy::Error,
    };
    let mut id = ArIdentifier::new(&params, TS).expect("valid");
    let (mut r, mut a) = (vec![0.0; y.len()], vec![0.0; y.len()]);
    let err = id
        .process_into(&y, &mut r, &mut a, None)
        .expect_err("singular");
    // The regressor y_{t−1} is zero for targets t ≥ 401, so the window of targets
    // 401 ..= 600 is the first singular one.
    assert_eq!(
        err,
        PostprocError::SingularWindow {
            what: "AR regression",
            start_sample: 401,
            start_time_s: 401.0 * TS
        }
    );
    let mut hold = ArIdentifier::new(
        &ArParams {
            singular: SingularPolicy::HoldPrevious,
            ..params
        },
        TS,
    )
    .expect("valid");
    let summary = hold.process_into(&y, &mut r, &mut a, None).expect("held");
    assert_eq!(summary.first_valid_sample, 200);
    assert_eq!(summary.singular_windows, 1000 - 600);
    assert!(r.iter().chain(&a).all(|v| v.is_finite()));
    assert!(matches!(
        hold.process_into(&[0.0; 500], &mut r[..500], &mut a[..500], None),
        Err(PostprocError::SingularWindow { .. })
    ));
}

#[test]
fn whole_record_outputs_backfill_and_average() {
    let y = common::simulate_ar(&[0.8], 3000, 2);
    let params = ArParams::default(); // order 1, 5 s window, 2 s average
    let mut id = ArIdentifier::new(&params, TS).expect("valid");
    let (mut r, mut a) = (vec![0.0; y.len()], vec![0.0; y.len()]);
    let mut theta = vec![0.0; y.len()];
    let s = id
        .process_into(&y, &mut r, &mut a, Some(&mut theta))
        .expect("regular");
    assert_eq!(s.first_valid_sample, 1000); // 1000 equations need samples 0 ..= 1000
    assert!(r[..1000].iter().all(|v| *v == r[1000]));
    for t in 1000..y.len() {
        // Real part is ln|θ|/Ts by definition.
        assert!((r[t] - theta[t].abs().ln() / TS).abs() < 1e-9);
    }
    // The average at t is the mean of the last 400 raw values (once 400 exist).
    let t = 2500;
    let mean = r[t + 1 - 400..=t].iter().sum::<f64>() / 400.0;
    assert!((a[t] - mean).abs() < 1e-9 * mean.abs());
}
