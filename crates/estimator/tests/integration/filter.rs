//! Discrete Riccati, steady-state filter, NaN policy, smoother, design-model checks.
#![allow(clippy::unwrap_used)]

use std::sync::Arc;

use estimator::design::{FORCE_STATE0, N_DESIGN_STATES, sensor_ws_gyro};
use estimator::{
    DesignModel, Discretisation, Estimator, EstimatorError, EstimatorGains, EstimatorTuning,
    FixedLagSmoother, N_SENSORS, SensorLayout, solve_filter_dare,
};
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vehicle_dynamics::Vehicle;

fn m1(v: f64) -> DMatrix<f64> {
    DMatrix::from_element(1, 1, v)
}

/// Steady-state discrete gains (the DARE filter).
fn gains() -> Arc<EstimatorGains> {
    gains_with(Discretisation::SteadyStateDiscrete)
}

fn gains_with(d: Discretisation) -> Arc<EstimatorGains> {
    Arc::new(
        EstimatorGains::with_discretisation(
            &Vehicle::mk3(),
            &EstimatorTuning::default(),
            &SensorLayout::all(),
            d,
        )
        .unwrap(),
    )
}

/// Seeded sensor rows of plausible size (0.1 m/s², 0.01 rad/s).
fn random_rows(seed: u64, n: usize) -> Vec<[f64; N_SENSORS]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            std::array::from_fn(|k| {
                let s = if estimator::design::is_gyro(k) {
                    0.01
                } else {
                    0.1
                };
                s * rng.random_range(-1.0..1.0)
            })
        })
        .collect()
}

/// Scalar DARE p = φ²p − φ²p²/(p + r) + q has the closed form
/// p = (b + √(b² + 4qr))/2 with b = q + φ²r − r.
#[test]
fn scalar_dare_closed_form() {
    for &(phi, q, r) in &[
        (0.9, 1.0, 2.0),
        (1.0, 0.01, 1.0),
        (1.5, 3.0, 0.5),
        (0.0, 2.0, 1.0),
    ] {
        let sol = solve_filter_dare(&m1(phi), &m1(1.0), &m1(q), &m1(r), &[1.0]).unwrap();
        let b = q + phi * phi * r - r;
        let p = (b + (b * b + 4.0 * q * r).sqrt()) / 2.0;
        // Doubling converges quadratically to rounding; 1e-12 relative allows the
        // cancellation in b for φ ≈ 1.
        assert!(
            ((sol.p_prior[(0, 0)] - p) / p).abs() < 1e-12,
            "{phi}: {} vs {p}",
            sol.p_prior[(0, 0)]
        );
        let l = p / (p + r);
        assert!((sol.gain[(0, 0)] - l).abs() < 1e-12);
        assert!((sol.p_posterior[(0, 0)] - (1.0 - l) * p).abs() < 1e-12 * p);
        assert!((sol.spectral_radius - (phi * (1.0 - l)).abs()).abs() < 1e-12);
    }
}

/// An unobservable unstable mode has no stabilising solution.
#[test]
fn dare_undetectable_fails() {
    let phi = DMatrix::from_row_slice(2, 2, &[1.2, 0.0, 0.0, 0.5]);
    let c = DMatrix::from_row_slice(1, 2, &[0.0, 1.0]);
    let q = DMatrix::identity(2, 2);
    let r = m1(1.0);
    let e = solve_filter_dare(&phi, &c, &q, &r, &[1.0, 1.0]).unwrap_err();
    assert!(
        matches!(
            e,
            EstimatorError::DareNotConverged { .. } | EstimatorError::DiscreteFilterUnstable { .. }
        ),
        "{e:?}"
    );
}

/// Naive control: the time-varying Kalman filter's Riccati recursion on the vehicle
/// design model, run long from P₀ = Q_d, converges to the doubling solution.
#[test]
fn time_varying_kf_converges_to_dare() {
    let g = gains();
    let dare = g.dare();
    let (phi, c, qd) = (g.phi(), &g.model().c, g.qd());
    let rd = &g.model().r_discrete;
    let mut p = qd.clone();
    // The slowest error mode decays as ρ² per sample with ρ ≈ 0.9995 (the body-yaw-rate
    // integrator): 2^15 samples shrink it by e^-30, far below the tolerance.
    for _ in 0..(1 << 15) {
        let s = c * &p * c.transpose() + rd;
        let k = &p * c.transpose() * s.try_inverse().unwrap();
        let post = &p - &k * c * &p;
        p = phi * post * phi.transpose() + qd;
        p = (&p + p.transpose()) * 0.5;
    }
    // Compare in the scale of each state (√P_ii √P_jj) so that 1e-4 m and 1e3 N states
    // weigh alike; 1e-6 is the residual of the recursion after 2^15 steps plus the
    // rounding of 33×33 products in badly scaled units.
    let n = p.nrows();
    let mut worst = 0.0_f64;
    for i in 0..n {
        for j in 0..n {
            let s = (dare.p_prior[(i, i)] * dare.p_prior[(j, j)]).sqrt();
            worst = worst.max((p[(i, j)] - dare.p_prior[(i, j)]).abs() / s);
        }
    }
    assert!(worst < 1e-6, "worst scaled difference {worst:e}");
    assert!(dare.relative_residual < 1e-10);
}

/// As T_s → 0 the prior covariance of the sampled filter (R_d = σ², R_c = σ²/f_s) tends
/// to the Kalman–Bucy solution of the CARE.
#[test]
fn discrete_filter_tends_to_kalman_bucy() {
    let vehicle = Vehicle::mk3();
    let mut tuning = EstimatorTuning::default();
    let mut last = f64::INFINITY;
    for fs in [200.0, 2000.0] {
        tuning.sample_rate_hz = fs;
        let g = EstimatorGains::new(&vehicle, &tuning, &SensorLayout::all()).unwrap();
        let pc = &g.care().p;
        let pd = &g.dare().p_prior;
        let worst = (FORCE_STATE0..N_DESIGN_STATES)
            .map(|i| ((pd[(i, i)] - pc[(i, i)]) / pc[(i, i)]).abs())
            .fold(0.0, f64::max);
        // Observed: the force-state variances of the one-step prior differ from the
        // CARE's by 4.9 (relative) at 200 Hz and 1.2 at 2 kHz, i.e. roughly O(√T_s)
        // (the forces feed the accelerometers directly, so the prior's extra q·T_s per
        // step is large against the posterior). The test asserts the trend: at least a
        // factor 2.5 per decade of T_s.
        assert!(worst < last / 2.5, "fs {fs}: {worst} vs {last}");
        last = worst;
    }
}

/// Naive control for the per-sample filter: x⁺ = x⁻ + L(y − Cx⁻), x⁻ ← Φx⁺ with
/// nalgebra matrices.
#[test]
fn estimator_matches_naive_filter() {
    let g = gains();
    let dare = g.dare();
    let c = &g.model().c;
    let rows = random_rows(3, 300);
    let mut est = Estimator::new(g.clone());
    let mut x = DVector::<f64>::zeros(g.n_states());
    for row in &rows {
        let y = DVector::from_iterator(g.sensors().len(), g.sensors().iter().map(|&k| row[k]));
        let post = &x + &dare.gain * (y - c * &x);
        let e = est.update(row).channels();
        for ch in 0..8 {
            let want = post[FORCE_STATE0 + ch];
            // Same arithmetic in a different order: 1e-9 of the channel's scale.
            assert!(
                (e[ch] - want).abs() < 1e-9 * (1.0 + want.abs()),
                "{ch}: {} vs {want}",
                e[ch]
            );
        }
        x = g.phi() * post;
    }
    // Determinism and reset: a second pass after reset gives identical output.
    est.reset();
    let a = est.estimate(&rows);
    est.reset();
    let b = est.estimate(&rows);
    assert_eq!(a, b);
}

/// NaN policy: a NaN in an enabled sensor skips the whole update (output = prediction,
/// state propagated open loop); a NaN in a disabled sensor is ignored.
#[test]
fn nan_policy() {
    let g = gains();
    let rows = random_rows(5, 50);
    let mut est = Estimator::new(g.clone());
    for row in &rows[..20] {
        est.update(row);
    }
    let prior: Vec<f64> = est.state().to_vec();
    let mut bad = rows[20];
    bad[2] = f64::NAN;
    let e = est.update(&bad).channels();
    for ch in 0..8 {
        assert_eq!(e[ch], prior[FORCE_STATE0 + ch]);
    }
    let phi = g.phi();
    let xp = phi * DVector::from_column_slice(&prior);
    for (a, b) in est.state().iter().zip(xp.iter()) {
        assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()));
    }
    assert_eq!(est.skipped_updates(), 1);
    // Infinity counts as missing too.
    let mut inf = rows[21];
    inf[13] = f64::INFINITY;
    est.update(&inf);
    assert_eq!(est.skipped_updates(), 2);

    // Disabled sensor: NaN there changes nothing.
    let layout = SensorLayout::all().without(estimator::design::SENSOR_BODY_GYRO);
    let g2 = Arc::new(
        EstimatorGains::new(&Vehicle::mk3(), &EstimatorTuning::default(), &layout).unwrap(),
    );
    let mut e1 = Estimator::new(g2.clone());
    let mut e2 = Estimator::new(g2);
    for row in &rows {
        let mut r2 = *row;
        r2[13] = f64::NAN;
        assert_eq!(e1.update(row), e2.update(&r2));
    }
    assert_eq!(e2.skipped_updates(), 0);
}

/// Naive control for the default (Kalman–Bucy, ZOH) filter: the continuous filter
/// x̂̇ = (A − KC)x̂ + Ky with each sample held over its interval, integrated by RK4 with
/// 64 steps per sample; the reported estimate for sample k is x̂(t_{k+1}).
#[test]
fn kalman_bucy_zoh_matches_fine_integration() {
    let g = gains_with(Discretisation::KalmanBucyZoh);
    let model = g.model();
    let k = &g.care().gain;
    let closed = &model.a - k * &model.c;
    let ts = model.sample_interval_s;
    // Steps so that RK4 sees the fastest closed-loop rate at |λ|h ≤ 0.05.
    let fastest = g
        .care()
        .statistics
        .closed_loop_eigenvalues
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    let steps = ((fastest * ts / 0.05).ceil() as usize).max(8);
    eprintln!("fastest closed-loop rate {fastest:.3e} 1/s, {steps} RK4 steps per sample");
    let h = ts / steps as f64;
    let rows = random_rows(13, 40);
    let mut est = Estimator::new(g.clone());
    let mut x = DVector::<f64>::zeros(g.n_states());
    for row in &rows {
        let y = DVector::from_iterator(g.sensors().len(), g.sensors().iter().map(|&s| row[s]));
        let u = k * y;
        for _ in 0..steps {
            let f = |x: &DVector<f64>| &closed * x + &u;
            let k1 = f(&x);
            let k2 = f(&(&x + &k1 * (h / 2.0)));
            let k3 = f(&(&x + &k2 * (h / 2.0)));
            let k4 = f(&(&x + &k3 * h));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        let e = est.update(row).channels();
        for ch in 0..8 {
            let want = x[FORCE_STATE0 + ch];
            // RK4 local error ~ (|λ|h)^5/120 ≈ 3e-9 per step at |λ|h = 0.05, over
            // ~100 × steps steps: ≲ 1e-5 of the channels' running magnitude; 1e-4 margin.
            let scale = 1.0 + x.rows(FORCE_STATE0, 8).amax();
            assert!(
                (e[ch] - want).abs() < 1e-4 * scale,
                "ch {ch}: {} vs {want}",
                e[ch]
            );
        }
    }
}

/// Batch API equals the per-sample API and checks lengths.
#[test]
fn batch_api() {
    let g = gains();
    let rows = random_rows(7, 100);
    let mut a = Estimator::new(g.clone());
    let per: Vec<_> = rows.iter().map(|r| a.update(r)).collect();
    let mut b = Estimator::new(g);
    let mut out = vec![estimator::Estimate::default(); rows.len()];
    b.estimate_into(&rows, &mut out).unwrap();
    assert_eq!(per, out);
    let mut short = vec![estimator::Estimate::default(); 3];
    assert!(matches!(
        b.estimate_into(&rows, &mut short),
        Err(EstimatorError::BatchLength {
            input_rows: 100,
            output_rows: 3
        })
    ));
}

/// Detectability: without the wheelset gyros the yaw torques are unobservable (the
/// bogie only feels M_1 + M_2); without any gyro the body yaw rate (an integrator) is
/// undetectable. The default layout and the wheelset sensors alone are fine.
#[test]
fn required_sensors() {
    let v = Vehicle::mk3();
    let t = EstimatorTuning::default();
    let e = EstimatorGains::new(&v, &t, &SensorLayout::all().without_wheelset_gyros()).unwrap_err();
    assert!(
        matches!(e, EstimatorError::ForceUnobservable { state, .. } if state.starts_with("yaw torque")),
        "{e}"
    );
    // One wheelset gyro missing is still observable: M_1 = (M_1 + M_2) − M_2 through the
    // bogie gyro.
    EstimatorGains::new(&v, &t, &SensorLayout::all().without(sensor_ws_gyro(0))).unwrap();
    let mut no_gyro = SensorLayout::all();
    for k in 0..N_SENSORS {
        if estimator::design::is_gyro(k) {
            no_gyro = no_gyro.without(k);
        }
    }
    let e = EstimatorGains::new(&v, &t, &no_gyro).unwrap_err();
    assert!(matches!(e, EstimatorError::Undetectable { .. }), "{e}");
    EstimatorGains::new(&v, &t, &SensorLayout::wheelsets_only()).unwrap();
    let model = DesignModel::new(&v, &t, &SensorLayout::all()).unwrap();
    model.check_observability().unwrap();
    assert!(matches!(
        DesignModel::new(&v, &t, &SensorLayout::from_mask([false; N_SENSORS])),
        Err(EstimatorError::NoSensors)
    ));
}

/// The smoother's streaming output equals its batch output, and both equal a naive
/// fixed-interval RTS pass (steady-state J) restricted to the lag.
#[test]
fn smoother_matches_naive_rts() {
    let g = gains();
    let dare = g.dare();
    let lag = 15;
    let rows = random_rows(11, 80);
    let batch = FixedLagSmoother::new(g.clone(), lag).unwrap().smooth(&rows);
    let mut s = FixedLagSmoother::new(g.clone(), lag).unwrap();
    let mut stream: Vec<_> = rows.iter().filter_map(|r| s.push(r)).collect();
    assert_eq!(stream.len(), rows.len() - lag);
    assert_eq!(&batch[..stream.len()], &stream[..]);
    // Streaming end: `finish` hands over the last `lag` samples, equal to the batch tail
    // (the newest = the discrete filter's posterior); then the delay starts again.
    assert_eq!(s.pending(), lag);
    s.finish(|e| stream.push(e));
    assert_eq!(stream, batch);
    assert_eq!(s.pending(), 0);
    assert!(s.push(&rows[0]).is_none());
    assert_eq!(s.pending(), 1);

    // Naive: filter storing x⁺, x⁻; J = P⁺Φᵀ(P⁻)⁻¹; x[j|k] = x⁺_j + J(x[j+1|k] − x⁻_{j+1}).
    let c = &g.model().c;
    let phi = g.phi();
    let n = g.n_states();
    let j_mat = &dare.p_posterior * phi.transpose() * dare.p_prior.clone().try_inverse().unwrap();
    let mut xm = vec![DVector::<f64>::zeros(n)];
    let mut xp = Vec::new();
    for row in &rows {
        let y = DVector::from_iterator(g.sensors().len(), g.sensors().iter().map(|&k| row[k]));
        let x_minus = xm.last().unwrap().clone();
        let post = &x_minus + &dare.gain * (y - c * &x_minus);
        xm.push(phi * &post);
        xp.push(post);
    }
    for j in [0usize, 10, 40, 64] {
        let k = (j + lag).min(rows.len() - 1);
        let mut xs = xp[k].clone();
        for t in (j..k).rev() {
            xs = &xp[t] + &j_mat * (xs - &xm[t + 1]);
        }
        let e = batch[j].channels();
        for ch in 0..8 {
            let want = xs[FORCE_STATE0 + ch];
            // P⁻ inverted unscaled in the naive version (condition ~1e12): 1e-5 of the
            // channel's scale is what that inversion leaves.
            assert!(
                (e[ch] - want).abs() < 1e-5 * (1.0 + want.abs()),
                "j {j} ch {ch}: {} vs {want}",
                e[ch]
            );
        }
    }
    // On Kalman–Bucy ZOH gains the smoother runs the same discrete filter; zero lag is
    // refused.
    let zoh = gains_with(Discretisation::KalmanBucyZoh);
    assert_eq!(
        FixedLagSmoother::new(zoh, lag).unwrap().smooth(&rows),
        batch
    );
    assert!(FixedLagSmoother::new(g, 0).is_err());
}

/// Tuning TOML: the bundled file is the default plus the fitted coupled prior and the
/// vehicle it was fitted for; unknown keys and bad values are refused with the field
/// named.
#[test]
fn tuning_toml() {
    let mut bundled = EstimatorTuning::bundled_default().unwrap();
    assert!(
        bundled.force_model.coupled.is_some(),
        "the bundled prior is coupled"
    );
    bundled.force_model.coupled = None;
    assert_eq!(
        bundled.vehicle(),
        Some(vehicle_dynamics::Vehicle::mk3().id())
    );
    bundled.vehicle_name = None;
    bundled.vehicle_fingerprint = None;
    assert_eq!(bundled, EstimatorTuning::default());
    let t = EstimatorTuning::from_toml_str("[sensors]\naccel_noise_mps2 = 0.01\n").unwrap();
    assert_eq!(t.sensors.accel_noise_mps2, 0.01);
    assert!(matches!(
        EstimatorTuning::from_toml_str("bogus = 1\n"),
        Err(EstimatorError::TuningToml { .. })
    ));
    let e =
        EstimatorTuning::from_toml_str("[force_model]\ncorrelation_time_s = 0.0\n").unwrap_err();
    assert!(
        matches!(
            e,
            EstimatorError::InvalidTuning {
                field: "force_model.correlation_time_s",
                ..
            }
        ),
        "{e}"
    );
    let e = EstimatorTuning::from_toml_str("[sensors]\ngyro_noise_radps = -1.0\n").unwrap_err();
    assert!(e.to_string().contains("sensors.gyro_noise_radps"));
    let round = EstimatorTuning::from_toml_str(&t.to_toml_string()).unwrap();
    assert_eq!(round, t);
}

#[test]
fn send_sync() {
    fn check<T: Send + Sync>() {}
    check::<EstimatorGains>();
    check::<Estimator>();
    check::<FixedLagSmoother>();
}

#[allow(dead_code)]
mod dare_reference {
    include!("../../../../tools/reference/estimator/reference_values.rs");
}

fn from_rows<const R: usize, const C: usize>(m: &[[f64; C]; R]) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |i, j| m[i][j])
}

/// Independent reference: `scipy.linalg.solve_discrete_are` (scipy 1.17.1, see
/// `tools/reference/estimator/`) on a 4-state, mixed-scale (1e-3 … 1e3) filter problem
/// with an unstable (1.19) and a marginal (1.0) mode.
#[test]
fn dare_matches_scipy() {
    use dare_reference::*;
    let phi = from_rows(&PHI1);
    let c = from_rows(&C1);
    let qd = from_rows(&QD1);
    let rd = from_rows(&RD1);
    let want_p = from_rows(&P1);
    let want_l = from_rows(&L1);
    let sol = solve_filter_dare(&phi, &c, &qd, &rd, &[1e-3, 1e-1, 1e1, 1e3]).unwrap();
    // Compare in each state's own scale (the states span 1e-3 … 1e3). Two backward-stable
    // solvers (scipy's QZ-based one, doubling here) on this small problem agree to well
    // under 1e-12; 1e-9 leaves margin for other BLAS/rounding orders.
    for i in 0..4 {
        for j in 0..4 {
            let s = (want_p[(i, i)] * want_p[(j, j)]).sqrt();
            assert!(
                (sol.p_prior[(i, j)] - want_p[(i, j)]).abs() < 1e-9 * s,
                "P[{i},{j}] {} vs {}",
                sol.p_prior[(i, j)],
                want_p[(i, j)]
            );
        }
        for j in 0..2 {
            let s = want_l.row(i).amax();
            assert!((sol.gain[(i, j)] - want_l[(i, j)]).abs() < 1e-9 * s);
        }
    }
}
