//! Properties of the estimator (proptest, fixed seed) and the regression cases found by
//! fuzzing (docs/fuzzing.md).
//!
//! * The CARE solution P and the DARE's prior/posterior covariances are symmetric positive
//!   semi-definite for any tuning in the documented ranges, and one step of covariance
//!   propagation P⁻' = Φ P⁺ Φᵀ + Q_d from them stays so (and equals P⁻: the steady state).
//! * The state and every estimate stay finite whatever the input (the NaN policy of
//!   `estimator::filter`), and the filter forgets garbage: after absurd rows, clean rows
//!   bring it back to the fresh filter's estimates.
#![allow(clippy::unwrap_used)]

use std::sync::Arc;

use estimator::{
    Estimator, EstimatorGains, EstimatorTuning, FixedLagSmoother, N_SENSORS, SensorLayout,
};
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use vehicle_dynamics::Vehicle;

/// Asserts symmetry and positive semi-definiteness of `p`. Tolerances relative to the
/// largest eigenvalue: 1e-9 for symmetry (the solvers symmetrise; rounding of n² sums),
/// −1e-9 for the smallest eigenvalue (the force states are driven, so P is in fact
/// definite; only rounding can make an eigenvalue negative).
fn assert_psd(p: &DMatrix<f64>, what: &str) -> Result<(), TestCaseError> {
    let scale = p.amax();
    prop_assert!(scale.is_finite() && scale > 0.0, "{what}: scale {scale}");
    let asym = (p - p.transpose()).amax();
    prop_assert!(
        asym <= 1e-9 * scale,
        "{what}: asymmetry {asym:e} of {scale:e}"
    );
    let eig = ((p + p.transpose()) * 0.5).symmetric_eigenvalues();
    let (min, max) = (eig.min(), eig.max());
    prop_assert!(
        min >= -1e-9 * max,
        "{what}: eigenvalue {min:e} (largest {max:e})"
    );
    Ok(())
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[11; 32]),
    )
}

#[test]
fn covariances_are_symmetric_positive_semidefinite() {
    let vehicle = Vehicle::mk3();
    let strategy = (
        prop::sample::select(vec![50.0, 100.0, 200.0, 500.0]),
        0.002f64..0.5, // accelerometer noise [m/s²]
        1e-4f64..0.01, // gyro noise [rad/s]
        0.01f64..1.0,  // correlation time [s]
        prop::collection::vec(50.0f64..5000.0, 4),
        prop::collection::vec(100.0f64..5000.0, 4),
    );
    runner(10)
        .run(&strategy, |(rate, acc, gyro, tau, f, m)| {
            let mut t = EstimatorTuning::bundled_default().unwrap();
            t.sample_rate_hz = rate;
            t.sensors.accel_noise_mps2 = acc;
            t.sensors.gyro_noise_radps = gyro;
            t.force_model.correlation_time_s = tau;
            t.force_model.force_rms_n.copy_from_slice(&f);
            t.force_model.torque_rms_nm.copy_from_slice(&m);
            let g = EstimatorGains::new(&vehicle, &t, &SensorLayout::default()).unwrap();
            assert_psd(&g.care().p, "CARE P")?;
            let d = g.dare();
            assert_psd(&d.p_prior, "DARE P⁻")?;
            assert_psd(&d.p_posterior, "DARE P⁺")?;
            let next = g.phi() * &d.p_posterior * g.phi().transpose() + g.qd();
            assert_psd(&next, "Φ P⁺ Φᵀ + Q_d")?;
            // Steady state: one propagation returns P⁻ (to the DARE's own residual).
            let err = (&next - &d.p_prior).amax() / d.p_prior.amax();
            prop_assert!(err < 1e-6, "propagation moved P⁻ by {err:e}");
            Ok(())
        })
        .unwrap();
}

fn gains() -> Arc<EstimatorGains> {
    let t = EstimatorTuning::bundled_default().unwrap();
    Arc::new(EstimatorGains::new(&Vehicle::mk3(), &t, &SensorLayout::default()).unwrap())
}

/// The fuzz harness's decoder (fuzz/src/lib.rs `value`): specials by byte 0..=7, raw f64
/// after 0xff, otherwise a small value.
fn decode(data: &[u8]) -> Vec<[f64; N_SENSORS]> {
    let mut it = data.iter();
    let mut value = || -> Option<f64> {
        let b = *it.next()?;
        Some(match b {
            0xff => {
                let mut raw = [0u8; 8];
                for r in &mut raw {
                    *r = *it.next()?;
                }
                f64::from_le_bytes(raw)
            }
            0..=7 => [
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::MAX,
                -f64::MAX,
                1e300,
                -1e300,
                f64::MIN_POSITIVE / 4.0,
            ][usize::from(b)],
            _ => f64::from(b as i8) * 0.05,
        })
    };
    let mut rows = Vec::new();
    'rows: loop {
        let mut s = [0.0; N_SENSORS];
        for v in &mut s {
            match value() {
                Some(x) => *v = x,
                None => break 'rows,
            }
        }
        let _speed = value();
        rows.push(s);
    }
    rows
}

fn all_finite(rows: &[[f64; N_SENSORS]], g: &Arc<EstimatorGains>) {
    let mut f = Estimator::new(g.clone());
    let mut s = FixedLagSmoother::new(g.clone(), 20).unwrap();
    for (k, r) in rows.iter().enumerate() {
        let e = f.update(r);
        assert!(e.channels().iter().all(|v| v.is_finite()), "row {k}: {e:?}");
        assert!(f.state().iter().all(|v| v.is_finite()), "row {k}: state");
        if let Some(e) = s.push(r) {
            assert!(
                e.channels().iter().all(|v| v.is_finite()),
                "smoother row {k}: {e:?}"
            );
        }
    }
}

/// Fuzzing found (estimator_stream, crash-bb57a46d): rows near f64::MAX made the
/// smoother's correction overflow to ±inf (the filter itself was guarded already).
#[test]
fn regression_smoother_overflow_on_huge_rows() {
    let data = include_bytes!("../../../../fuzz/corpus/estimator_stream/regression-crash-bb57a46d");
    let rows = decode(data);
    assert!(!rows.is_empty());
    all_finite(&rows, &gains());
}

#[test]
fn state_stays_finite_and_garbage_is_forgotten() {
    let g = gains();
    let strategy = prop::collection::vec(
        prop::collection::vec(
            prop_oneof![
                Just(f64::NAN),
                Just(f64::INFINITY),
                Just(f64::MAX),
                Just(-f64::MAX),
                Just(1e300),
                -1e6f64..1e6,
                -1.0f64..1.0,
            ],
            N_SENSORS,
        ),
        1..40,
    );
    runner(48)
        .run(&strategy, |garbage| {
            let rows: Vec<[f64; N_SENSORS]> = garbage
                .iter()
                .map(|r| std::array::from_fn(|k| r[k]))
                .collect();
            all_finite(&rows, &g);
            // Then 20 s of zero rows: the state returns to (numerically) zero, i.e. the
            // estimates agree with a fresh filter's (zero) within 1e-6 of the garbage
            // scale. 20 s is 40 settling times (~0.5 s).
            let mut f = Estimator::new(g.clone());
            for r in &rows {
                f.update(r);
            }
            let peak = f.state().iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for _ in 0..4000 {
                f.update(&[0.0; N_SENSORS]);
            }
            let left = f.state().iter().fold(0.0f64, |m, v| m.max(v.abs()));
            prop_assert!(
                left <= 1e-6 * peak.max(1.0),
                "not forgotten: {peak:e} -> {left:e}"
            );
            Ok(())
        })
        .unwrap();
}
