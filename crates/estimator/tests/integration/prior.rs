//! Matrix logarithm and the coupled force prior: closed forms, a naive least-squares
//! control, scipy reference values, tuning/schedule integration and bad input.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use estimator::prior::fit_from_covariances;
use estimator::{
    CoupledPrior, Discretisation, Estimator, EstimatorError, EstimatorGains, EstimatorTuning,
    PriorFitOptions, RunWeighting, SchedulePoint, SensorLayout, SpeedSchedule,
    discrete_process_noise, expm, fit_coupled_prior, logm,
};
use nalgebra::DMatrix;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use vehicle_dynamics::Vehicle;

mod reference {
    #![allow(clippy::unreadable_literal, clippy::excessive_precision, dead_code)]
    include!("../../../../tools/reference/prior/reference_values.rs");
}

fn m<const R: usize, const C: usize>(a: &[[f64; C]; R]) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |i, j| a[i][j])
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * 2f64.powi(-53) * 2.0 - 1.0
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    // Box–Muller on two uniforms in (0, 1].
    let u1 = ((rng.next_u64() >> 11) as f64 + 1.0) * 2f64.powi(-53);
    let u2 = (rng.next_u64() >> 11) as f64 * 2f64.powi(-53);
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// A stable coupled 8×8 drift (rates 5–60 1/s) and a full-rank intensity.
fn coupled_model(seed: u64) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let a = DMatrix::from_fn(8, 8, |i, j| {
        let u = uniform(&mut rng);
        if i == j {
            -20.0 - 15.0 * u.abs()
        } else {
            6.0 * u
        }
    });
    let l = DMatrix::from_fn(8, 8, |_, _| uniform(&mut rng) * 300.0);
    let q = &l * l.transpose() + DMatrix::<f64>::identity(8, 8) * 1e4;
    (a, q)
}

#[test]
fn logm_closed_forms() {
    // Diagonal: log of each entry.
    let d = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1e-3, 0.5, 1.0, 40.0]));
    let l = logm(&d).unwrap();
    for (i, v) in [1e-3_f64, 0.5, 1.0, 40.0].iter().enumerate() {
        assert!((l[(i, i)] - v.ln()).abs() < 1e-13, "{i}");
    }
    assert!((l.sum() - l.diagonal().sum()).abs() < 1e-13);
    // Rotation-scaling r(cos θ, −sin θ; sin θ, cos θ): log = (ln r, −θ; θ, ln r), |θ| < π.
    for &(r, th) in &[(0.3_f64, 0.4_f64), (2.0, 2.5), (1.0, -3.0)] {
        let x = DMatrix::from_row_slice(
            2,
            2,
            &[r * th.cos(), -r * th.sin(), r * th.sin(), r * th.cos()],
        );
        let l = logm(&x).unwrap();
        let want = DMatrix::from_row_slice(2, 2, &[r.ln(), -th, th, r.ln()]);
        assert!((&l - &want).amax() < 1e-12, "r {r} θ {th}: {l}");
    }
}

#[test]
fn logm_inverts_expm() {
    // log(e^A) = A when every eigenvalue of A has |Im| < π (principal branch).
    let (a, _) = coupled_model(3);
    let a = a * 0.05;
    let back = logm(&expm(&a).unwrap()).unwrap();
    assert!(rel(&back, &a) < 1e-12, "{}", rel(&back, &a));
    // e^{log X} = X for a non-normal matrix with a complex pair.
    let x = m(&reference::LOGM_IN1);
    let again = expm(&logm(&x).unwrap()).unwrap();
    assert!(rel(&again, &x) < 1e-12);
}

#[test]
fn logm_matches_scipy() {
    // scipy.linalg.logm (tools/reference/prior/make_reference.py): Schur–Padé, an
    // independent algorithm. Agreement to 1e-11 relative: both are backward stable, these
    // matrices have condition numbers of the logarithm below ~1e3.
    for (x, want) in [
        (m(&reference::LOGM_IN1), m(&reference::LOGM_OUT1)),
        (m(&reference::LOGM_IN2), m(&reference::LOGM_OUT2)),
    ] {
        let got = logm(&x).unwrap();
        assert!(rel(&got, &want) < 1e-11, "{}", rel(&got, &want));
    }
}

#[test]
fn logm_refuses_the_negative_axis_and_singular_matrices() {
    let neg = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, 2.0]);
    assert!(matches!(
        logm(&neg),
        Err(EstimatorError::LogarithmUndefined { .. })
    ));
    let sing = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0]);
    assert!(matches!(
        logm(&sing),
        Err(EstimatorError::LogarithmUndefined { .. })
    ));
    let nan = DMatrix::from_row_slice(1, 1, &[f64::NAN]);
    assert!(matches!(logm(&nan), Err(EstimatorError::NonFinite { .. })));
}

#[test]
fn fit_from_exact_covariances_recovers_the_model() {
    // Closed form: for ḟ = A f + w the stationary covariance S solves AS + SAᵀ + Q = 0 and
    // E[f(t+τ) f(t)ᵀ] = e^{Aτ} S; the fit must return A and Q (no sampling error).
    let (a, q) = coupled_model(1);
    let probe = CoupledPrior::new(
        std::array::from_fn(|i| std::array::from_fn(|j| a[(i, j)])),
        std::array::from_fn(|i| std::array::from_fn(|j| q[(i, j)])),
    )
    .unwrap();
    let s = probe.stationary_covariance().unwrap();
    // S solves the Lyapunov equation.
    let res = &a * &s + &s * a.transpose() + &q;
    assert!(res.norm() < 1e-9 * q.norm());
    for lag in [0.005, 0.02, 0.05] {
        let c_lag = expm(&(&a * lag)).unwrap() * &s;
        let (fit, clipped, decay) = fit_from_covariances(&s, &c_lag, lag).unwrap();
        assert_eq!(clipped, 0);
        assert!(decay < 0.0);
        assert!(
            rel(&fit.drift(), &a) < 1e-9,
            "lag {lag}: {}",
            rel(&fit.drift(), &a)
        );
        assert!(rel(&fit.intensity_matrix(), &q) < 1e-8, "lag {lag}");
    }
}

/// Exact samples of the model at `ts` (x_{k+1} = Φ x_k + chol(Q_d) n_k).
fn simulate(a: &DMatrix<f64>, q: &DMatrix<f64>, ts: f64, n: usize, seed: u64) -> Vec<[f64; 8]> {
    let g = DMatrix::<f64>::identity(8, 8);
    let d = discrete_process_noise(a, &g, q, ts).unwrap();
    let l = d.qd.clone().cholesky().unwrap().l();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = nalgebra::DVector::<f64>::zeros(8);
    let mut out = Vec::with_capacity(n);
    for k in 0..n + 2000 {
        let w = nalgebra::DVector::from_fn(8, |_, _| gauss(&mut rng));
        x = &d.phi * &x + &l * w;
        if k >= 2000 {
            out.push(std::array::from_fn(|c| x[c]));
        }
    }
    out
}

#[test]
fn fit_recovers_a_sampled_vector_gauss_markov_process() {
    // 400 000 samples at 200 Hz of a known coupled model (drift rates 20–35 1/s), fitted
    // at a lag of 0.02 s. The error is sampling error: relative Frobenius error of the
    // drift measured over seeds 20–25 0.023–0.033 (mean 0.029, sd 0.004), of Q
    // 0.004–0.009; it halves at 4× the samples (√N). Bounds 0.045 and 0.015 are ~4 sd
    // above the mean: a wrong formula (e.g. Φ_h − I instead of log Φ_h, 20 % off) fails.
    let (a, q) = coupled_model(2);
    let ts = 0.005;
    let run = simulate(&a, &q, ts, 400_000, 9);
    let fit = fit_coupled_prior(
        &[&run],
        ts,
        &PriorFitOptions::new(0.02).with_weighting(RunWeighting::Equal),
    )
    .unwrap();
    assert_eq!(fit.lag_samples, 4);
    assert_eq!(fit.clipped_eigenvalues, 0);
    let ea = rel(&fit.prior.drift(), &a);
    let eq = rel(&fit.prior.intensity_matrix(), &q);
    assert!(ea < 0.045, "drift error {ea}");
    assert!(eq < 0.015, "intensity error {eq}");
}

#[test]
fn fit_is_the_least_squares_regression_naive_control() {
    // The fit's Φ_h = C_h C₀⁻¹ is the least-squares regression of f_{k+h} on f_k; a naive
    // SVD solve of the stacked regression gives the same Φ_h, hence the same drift.
    let (a, q) = coupled_model(4);
    let ts = 0.005;
    let h = 7;
    let run = simulate(&a, &q, ts, 5000, 10);
    let mean: Vec<f64> = (0..8)
        .map(|c| run.iter().map(|r| r[c]).sum::<f64>() / run.len() as f64)
        .collect();
    let n = run.len() - h;
    let xa = DMatrix::from_fn(n, 8, |k, c| run[k][c] - mean[c]);
    let xb = DMatrix::from_fn(n, 8, |k, c| run[k + h][c] - mean[c]);
    let phi_t = xa.clone().svd(true, true).solve(&xb, 1e-14).unwrap();
    let naive_drift = logm(&phi_t.transpose()).unwrap() / (h as f64 * ts);
    let fit = fit_coupled_prior(
        &[&run],
        ts,
        &PriorFitOptions::new(h as f64 * ts).with_weighting(RunWeighting::Equal),
    )
    .unwrap();
    assert!(rel(&fit.prior.drift(), &naive_drift) < 1e-9);
}

/// splitmix64 uniform in [-1, 1), as in tools/reference/prior/make_reference.py.
struct SplitMix(u64);
impl SplitMix {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 * 2f64.powi(-53) * 2.0 - 1.0
    }
}

#[test]
fn fit_matches_an_independent_numpy_scipy_fit() {
    // The same series regenerated (splitmix64 seed 2026), fitted by numpy lstsq + scipy
    // logm in the reference script. 1e-8 relative: the regression and the logarithm are
    // computed by different algorithms; Φ_h is well conditioned (ρ ≈ 0.6).
    let mut g = SplitMix(2026);
    let mix = DMatrix::from_fn(8, 8, |_, _| 0.0);
    let mut mix = mix;
    for i in 0..8 {
        for j in 0..8 {
            mix[(i, j)] = g.uniform();
        }
    }
    mix += DMatrix::<f64>::identity(8, 8) * 3.0;
    let (n, burn) = (4000, 200);
    let mut x = nalgebra::DVector::<f64>::zeros(8);
    let mut run = Vec::with_capacity(n);
    for k in 1..n + burn {
        let e = nalgebra::DVector::from_fn(8, |_, _| g.uniform());
        x = &x * 0.95 + (&mix * e) * 10.0;
        if k >= burn {
            run.push(std::array::from_fn(|c| x[c]));
        }
    }
    // Python keeps rows burn..n+burn of an array whose row 0 is the zero start.
    assert_eq!(run.len(), n);
    let fit = fit_coupled_prior(
        &[&run],
        0.005,
        &PriorFitOptions::new(0.05).with_weighting(RunWeighting::Equal),
    )
    .unwrap();
    assert_eq!(fit.clipped_eigenvalues, 0);
    let e1 = rel(&fit.prior.drift(), &m(&reference::FIT_DRIFT));
    let e2 = rel(&fit.prior.intensity_matrix(), &m(&reference::FIT_Q));
    assert!(e1 < 1e-8 && e2 < 1e-8, "drift {e1}, intensity {e2}");
}

#[test]
fn weighting_does_not_change_the_dynamics_of_scaled_copies() {
    // Two runs with the same dynamics, one ×10: the drift is the same whatever the
    // weights (both regressions agree); only the covariance (and so Q) is weighted.
    let (a, q) = coupled_model(5);
    let run = simulate(&a, &q, 0.005, 20_000, 11);
    let loud: Vec<[f64; 8]> = run.iter().map(|r| r.map(|v| v * 10.0)).collect();
    let fits: Vec<_> = [RunWeighting::Equal, RunWeighting::InverseRms]
        .iter()
        .map(|&w| {
            fit_coupled_prior(
                &[&run, &loud],
                0.005,
                &PriorFitOptions::new(0.05).with_weighting(w),
            )
            .unwrap()
        })
        .collect();
    let single = fit_coupled_prior(&[&run], 0.005, &PriorFitOptions::new(0.05)).unwrap();
    for f in &fits {
        assert!(rel(&f.prior.drift(), &single.prior.drift()) < 1e-9);
    }
    // Equal weights: covariance = (1 + 100)/2 × the quiet run's; 1/rms weights: (1·1 +
    // 0.1·100)/(1 + 0.1) = 10 × — the loud run counts, but less.
    let c = |f: &estimator::CoupledPriorFit| f.covariance[0][0];
    assert!((c(&fits[0]) / c(&single) - 50.5).abs() < 1e-6);
    assert!((c(&fits[1]) / c(&single) - 10.0).abs() < 1e-6);
}

#[test]
fn fit_bad_input_is_named() {
    let (a, q) = coupled_model(6);
    let mut run = simulate(&a, &q, 0.005, 2000, 12);
    let opts = PriorFitOptions::new(0.05);
    let short = &run[..15];
    let msg = fit_coupled_prior(&[&run, short], 0.005, &opts)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("run 1 has 15 samples"), "{msg}");
    run[1234][5] = f64::NAN;
    let msg = fit_coupled_prior(&[&run], 0.005, &opts)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("run 0, sample 1234, channel 5"), "{msg}");
    // A constant channel: singular covariance.
    let flat: Vec<[f64; 8]> = simulate(&a, &q, 0.005, 2000, 13)
        .into_iter()
        .map(|mut r| {
            r[3] = 7.0;
            r
        })
        .collect();
    let msg = fit_coupled_prior(&[&flat], 0.005, &opts)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("singular"), "{msg}");
    // Data that grow over the lag (x_k ∝ 1.002^k plus noise): the fitted drift does not
    // decay, refused.
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let grow: Vec<[f64; 8]> = (0..4000)
        .map(|k| {
            std::array::from_fn(|c| 1.002_f64.powi(k) * (1.0 + c as f64) + 0.01 * gauss(&mut rng))
        })
        .collect();
    let err = fit_coupled_prior(&[&grow], 0.005, &opts).unwrap_err();
    assert!(
        matches!(
            err,
            EstimatorError::PriorFit { .. } | EstimatorError::LogarithmUndefined { .. }
        ),
        "{err}"
    );
    for lag in [0.0, -1.0, f64::NAN] {
        assert!(fit_coupled_prior(&[&flat], 0.005, &PriorFitOptions::new(lag)).is_err());
    }
    assert!(fit_coupled_prior(&[], 0.005, &opts).is_err());
}

#[test]
fn diagonal_coupled_prior_gives_the_gauss_markov_gains() {
    // The coupled path with A = −I/τ, Q = diag(2σ²/τ) is the per-channel prior: the same
    // gains to rounding (state scales are powers of two of the same √diag P).
    let vehicle = Vehicle::mk3();
    let base = EstimatorTuning::default();
    let fm = &base.force_model;
    let rms: [f64; 8] = std::array::from_fn(|c| {
        if c < 4 {
            fm.force_rms_n[c]
        } else {
            fm.torque_rms_nm[c - 4]
        }
    });
    let mut coupled = base.clone();
    coupled.force_model.coupled = Some(CoupledPrior::diagonal(fm.correlation_time_s, &rms));
    let g0 = EstimatorGains::new(&vehicle, &base, &SensorLayout::all()).unwrap();
    let g1 = EstimatorGains::new(&vehicle, &coupled, &SensorLayout::all()).unwrap();
    assert!(rel(&g1.care().gain, &g0.care().gain) < 1e-9);
    assert!(rel(g1.phi(), g0.phi()) < 1e-12);
}

const COUPLED_TOML_HEAD: &str = "[force_model.coupled]\n";

fn prior_toml(p: &CoupledPrior) -> String {
    let rows = |m: &[[f64; 8]; 8]| {
        m.iter()
            .map(|r| {
                format!(
                    "[{}]",
                    r.iter()
                        .map(|v| format!("{v:e}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
            .collect::<Vec<_>>()
            .join(",\n  ")
    };
    format!(
        "{COUPLED_TOML_HEAD}drift_1ps = [\n  {}\n]\nintensity = [\n  {}\n]\n",
        rows(&p.drift_1ps),
        rows(&p.intensity)
    )
}

#[test]
fn tuning_toml_with_a_coupled_prior_and_its_checks() {
    let (a, q) = coupled_model(7);
    let p = CoupledPrior::new(
        std::array::from_fn(|i| std::array::from_fn(|j| a[(i, j)])),
        std::array::from_fn(|i| std::array::from_fn(|j| q[(i, j)])),
    )
    .unwrap();
    let t = EstimatorTuning::from_toml_str(&prior_toml(&p)).unwrap();
    let got = t.force_model.coupled.unwrap();
    assert!(rel(&got.drift(), &a) < 1e-15);
    // Round trip through the tuning's own TOML writer.
    let again = EstimatorTuning::from_toml_str(&t.to_toml_string()).unwrap();
    assert_eq!(again, t);
    // The filter builds and runs.
    let g = Arc::new(EstimatorGains::new(&Vehicle::mk3(), &t, &SensorLayout::all()).unwrap());
    let est = Estimator::new(g).update(&[0.0; 14]);
    assert!(est.channels().iter().all(|v| v.is_finite()));
    // Asymmetric intensity, unstable drift, NaN, band-pass shapes: each named.
    let mut bad = p;
    bad.intensity[0][1] += 1.0;
    let e = EstimatorTuning::from_toml_str(&prior_toml(&bad))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("force_model.coupled.intensity") && e.contains("symmetric"),
        "{e}"
    );
    let mut bad = p;
    bad.drift_1ps[2][2] = 500.0;
    let e = EstimatorTuning::from_toml_str(&prior_toml(&bad))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("force_model.coupled.drift_1ps") && e.contains("stable"),
        "{e}"
    );
    let mut bad = p;
    bad.intensity[4][4] = -1e9;
    let e = EstimatorTuning::from_toml_str(&prior_toml(&bad))
        .unwrap_err()
        .to_string();
    assert!(e.contains("positive semidefinite"), "{e}");
    // Absurd magnitudes are refused before any eigenvalue computation (which could
    // overflow): the range is named.
    let mut bad = p;
    bad.intensity[1][2] = 1e300;
    bad.intensity[2][1] = 1e300;
    let e = EstimatorTuning::from_toml_str(&prior_toml(&bad))
        .unwrap_err()
        .to_string();
    assert!(e.contains("within ±1e20"), "{e}");
    let mut bad = p;
    bad.drift_1ps[0][7] = -1e200;
    let e = EstimatorTuning::from_toml_str(&prior_toml(&bad))
        .unwrap_err()
        .to_string();
    assert!(e.contains("within ±1e6"), "{e}");
    let text = format!(
        "[force_model]\nyaw_shape = \"band-pass\"\n{}",
        prior_toml(&p)
    );
    let e = EstimatorTuning::from_toml_str(&text)
        .unwrap_err()
        .to_string();
    assert!(e.contains("gauss-markov"), "{e}");
    let text = prior_toml(&p).replace("intensity", "intensty");
    assert!(EstimatorTuning::from_toml_str(&text).is_err());
}

#[test]
fn schedule_points_take_one_kind_of_prior() {
    let (a, q) = coupled_model(8);
    let p = CoupledPrior::new(
        std::array::from_fn(|i| std::array::from_fn(|j| a[(i, j)])),
        std::array::from_fn(|i| std::array::from_fn(|j| q[(i, j)])),
    )
    .unwrap();
    let ok = SpeedSchedule::new(vec![
        SchedulePoint::new(20.0, 0.05, [300.0; 4], [1000.0; 4]),
        SchedulePoint::coupled(30.0, p),
    ])
    .unwrap();
    // The coupled point's gains carry its drift.
    let g = estimator::ScheduledGains::new(
        &Vehicle::mk3(),
        &EstimatorTuning::default(),
        &SensorLayout::all(),
        &ok,
    )
    .unwrap();
    let f0 = estimator::design::FORCE_STATE0;
    assert_eq!(g.gains()[1].model().a[(f0, f0 + 1)], a[(0, 1)]);
    assert_eq!(g.gains()[0].model().a[(f0, f0 + 1)], 0.0);
    let _ = Discretisation::default();
    // Both kinds, or an incomplete Gauss–Markov point: refused with the point's speed.
    let mut both = SchedulePoint::coupled(30.0, p);
    both.correlation_time_s = Some(0.05);
    let e = SpeedSchedule::new(vec![both]).unwrap_err().to_string();
    assert!(e.contains("either") && e.contains("30"), "{e}");
    let text = "[[point]]\nspeed_mps = 25.0\ncorrelation_time_s = 0.05\nforce_rms_n = [1.0, 1.0, 1.0, 1.0]\n";
    let e = SpeedSchedule::from_toml_str(text).unwrap_err().to_string();
    assert!(e.contains("either"), "{e}");
}

/// Runs `f` on a thread and fails (rather than hanging the test run) if it has not
/// returned within a generous 60 s; the cases below return in milliseconds when fixed.
fn within_a_minute<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(std::time::Duration::from_secs(60))
        .expect("did not return: an unbounded eigenvalue iteration hangs")
}

#[test]
fn regression_permutation_drift_is_refused_not_hung() {
    // Found while writing the fuzz harness (fuzz/corpus/toml_loaders/coupled_permutation):
    // a cyclic-permutation drift made nalgebra's unbounded Francis QR
    // (`complex_eigenvalues`) loop forever inside `CoupledPrior::check`, so loading the
    // TOML never returned. Its eigenvalues are the 8th roots of unity (unstable): refused.
    let text = include_str!("../../../../fuzz/corpus/toml_loaders/coupled_permutation");
    let e = within_a_minute(move || EstimatorTuning::from_toml_str(text))
        .unwrap_err()
        .to_string();
    assert!(e.contains("force_model.coupled.drift_1ps"), "{e}");
    // The same matrix through the fit's entry point: Φ = P is refused, not hung.
    let perm = DMatrix::from_fn(8, 8, |i, j| if j == (i + 7) % 8 { 1.0 } else { 0.0 });
    let eye = DMatrix::<f64>::identity(8, 8);
    let r = within_a_minute(move || fit_from_covariances(&eye, &perm, 0.05));
    assert!(r.is_err());
}

#[test]
fn regression_barely_stable_drift_is_refused() {
    // fuzz/corpus/toml_loaders/coupled_slow: drift −1e-300·I, Q = 1e20·I passed the check
    // (stable, entries in range); its stationary rms is infinite, the design model's
    // state scale non-finite, and `EstimatorGains::new` hung in the observability QR.
    // Now the check needs a stationary rms within the per-channel ranges.
    let text = include_str!("../../../../fuzz/corpus/toml_loaders/coupled_slow");
    let e = within_a_minute(move || EstimatorTuning::from_toml_str(text))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("force_model.coupled") && e.contains("stationary rms"),
        "{e}"
    );
    // A channel the intensity never drives has a zero stationary rms: refused too.
    let mut q = [[0.0; 8]; 8];
    q[0][0] = 1e6;
    let drift = std::array::from_fn(|i| std::array::from_fn(|j| if i == j { -20.0 } else { 0.0 }));
    let e = CoupledPrior::new(drift, q).unwrap_err().to_string();
    assert!(e.contains("stationary rms"), "{e}");
    // Near the bound: the diagonal prior of rms 0.99e6 on every channel is accepted
    // (1 % margin for the Lyapunov solve's rounding); 1.01e6 exceeds the force channels'
    // 1e6 N and is refused.
    let ok = CoupledPrior::diagonal(0.05, &[0.99e6; 8]);
    ok.check().unwrap();
    let over = CoupledPrior::diagonal(0.05, &[1.01e6; 8]);
    assert!(over.check().is_err());
}
