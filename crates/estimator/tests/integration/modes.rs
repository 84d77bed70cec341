//! Adhesion models (`estimator::modes`): stability and detectability over the speed
//! schedule, the alignment prior against the ERRI spectrum, input validation.

#![allow(clippy::unwrap_used)]

use contact_model::Preset;
use estimator::modes::{
    N_MODE_STATES, alignment_prior, alignment_prior_rms_m, shaping_d, shaping_u,
};
use estimator::{AdhesionModel, EstimatorError, ModeDesign, SensorLayout};
use nalgebra::DMatrix;
use vehicle_dynamics::Vehicle;
use vehicle_dynamics::irregularity::IrregularityLevel;

/// The design speeds of the default schedule: 10, 15, …, 60 m/s.
fn design_speeds() -> Vec<f64> {
    (0..=10).map(|k| 10.0 + 5.0 * k as f64).collect()
}

#[test]
fn every_model_of_the_schedule_is_stable_and_detectable() {
    // All four presets × 11 design speeds, all 14 sensors. Stable continuous A (every
    // eigenvalue in the open left half-plane, margin 1e-3 1/s) implies detectable; the
    // DARE then has a stabilising solution whose error dynamics Φ(I − LH) must have
    // spectral radius < 1 (checked by the solver, re-checked here), with a small
    // Riccati residual.
    let vehicle = Vehicle::mk3();
    let design = ModeDesign::default();
    for p in Preset::ALL {
        let s = p.params().initial_slope_factor();
        for v in design_speeds() {
            let m = AdhesionModel::new(&vehicle, s, v, &design)
                .unwrap_or_else(|e| panic!("{} at {v} m/s: {e}", p.name()));
            let n = N_MODE_STATES + 2 * m.sensors().len(); // a bias and a bias rate per sensor
            assert_eq!(m.phi.shape(), (n, n));
            assert!(
                m.max_real_eigenvalue < -1e-3,
                "{} at {v} m/s: max Re λ = {}",
                p.name(),
                m.max_real_eigenvalue
            );
            assert!(m.spectral_radius < 1.0);
            // Discrete Φ is then a contraction in spectrum too, on the vehicle and
            // alignment block: the bias states (random walks, and their rates) evolve on
            // their own, exactly at 1 (Φ is block diagonal: the vehicle does not see the
            // biases, only the sensors do).
            let nv = N_MODE_STATES;
            assert!(m.phi.view((0, nv), (nv, n - nv)).iter().all(|&x| x == 0.0));
            assert!(m.phi.view((nv, 0), (n - nv, nv)).iter().all(|&x| x == 0.0));
            let rho = m
                .phi
                .view((0, 0), (nv, nv))
                .into_owned()
                .complex_eigenvalues()
                .iter()
                .map(|z| z.norm())
                .fold(0.0, f64::max);
            assert!(rho < 1.0, "{} at {v} m/s: ρ(Φ) = {rho}", p.name());
            // Innovation covariance is positive definite.
            assert!(nalgebra::Cholesky::new(m.innovation_covariance.clone()).is_some());
        }
    }
}

#[test]
fn detectable_with_the_wheelset_sensors_only() {
    // A documented subset: the 8 wheelset sensors. Still a stabilising filter.
    let design = ModeDesign {
        sensors: SensorLayout::wheelsets_only(),
        ..ModeDesign::default()
    };
    let m = AdhesionModel::new(&Vehicle::mk3(), 0.2, 30.0, &design).unwrap();
    assert_eq!(m.h.nrows(), 8);
    assert!(m.spectral_radius < 1.0);
}

#[test]
fn alignment_prior_matches_the_erri_spectrum() {
    // (1) Closed form: ∫₀^∞ S dΩ = A Ω_c² π / (2 Ω_r Ω_c (Ω_r + Ω_c)) equals the
    // prior's stationary variance q/(2ab(a+b)) at any speed (the speed cancels).
    let a_e = IrregularityLevel::Low.constant_m_rad();
    let total = IrregularityLevel::Low.band_variance(0.0, 1e12);
    let rms = alignment_prior_rms_m(a_e);
    assert!(
        (rms * rms / total - 1.0).abs() < 1e-9,
        "{} vs {total}",
        rms * rms
    );
    // (2) Spectrum at a few frequencies: |G(jω)|² q / π = S(ω/V)/V (one-sided, per
    // rad/s), G = 1/((s + a)(s + b)).
    for v in [10.0, 30.0, 60.0] {
        let (a, b, q) = alignment_prior(a_e, v);
        for omega_sp in [0.01, 0.1, 0.8, 3.0] {
            let w: f64 = omega_sp * v;
            let g2 = 1.0 / ((w * w + a * a) * (w * w + b * b));
            let lhs = g2 * q / std::f64::consts::PI;
            let rhs = IrregularityLevel::Low.psd(omega_sp) / v;
            assert!((lhs / rhs - 1.0).abs() < 1e-12, "V {v}, Ω {omega_sp}");
        }
    }
    // (3) The discretised shaping block (Van Loan) has the same stationary variance:
    // iterate P ← Φ P Φᵀ + Q_d on the (u, d) block of wheelset 1 to convergence
    // (ρ(Φ) = e^{−VΩ_r Ts} ≈ 0.997 at 30 m/s: 2e5 steps reach 1e-12).
    let m = AdhesionModel::new(&Vehicle::mk3(), 0.7, 30.0, &ModeDesign::default()).unwrap();
    let idx = [shaping_u(0), shaping_d(0)];
    let phi = DMatrix::from_fn(2, 2, |r, c| m.phi[(idx[r], idx[c])]);
    let qd = DMatrix::from_fn(2, 2, |r, c| m.qd[(idx[r], idx[c])]);
    // The shaping block does not depend on the vehicle states.
    for r in idx {
        for c in 0..28 {
            assert_eq!(m.phi[(r, c)], 0.0);
        }
    }
    let mut p = DMatrix::zeros(2, 2);
    for _ in 0..200_000 {
        p = &phi * &p * phi.transpose() + &qd;
    }
    // Tolerance: 1e-6 relative (Van Loan exact; the iteration's residual
    // ρ^(2·2e5) is far below that).
    assert!(
        (p[(1, 1)] / (rms * rms) - 1.0).abs() < 1e-6,
        "{} vs {}",
        p[(1, 1)],
        rms * rms
    );
}

#[test]
fn only_the_creep_terms_differ_between_conditions() {
    // Same prior, same suspension: A differs only in the wheelset rows and columns
    // touched by creep (wheelset lateral/yaw accelerations).
    let vehicle = Vehicle::mk3();
    let design = ModeDesign::default();
    let dry = AdhesionModel::new(&vehicle, 0.7, 30.0, &design).unwrap();
    let low = AdhesionModel::new(&vehicle, 0.065, 30.0, &design).unwrap();
    let diff = &dry.continuous.a - &low.continuous.a;
    for r in 0..N_MODE_STATES {
        for c in 0..N_MODE_STATES {
            if diff[(r, c)] != 0.0 {
                assert!((14..22).contains(&r), "row {r} col {c} differs");
            }
        }
    }
    assert_eq!(dry.continuous.q, low.continuous.q);
    assert_eq!(dry.continuous.g, low.continuous.g);
    assert_eq!(dry.r, low.r);
}

#[test]
fn bad_parameters_are_rejected_with_the_field_name() {
    let vehicle = Vehicle::mk3();
    let design = ModeDesign::default();
    let bad = |r: Result<AdhesionModel, EstimatorError>, field: &str| match r {
        Err(EstimatorError::InvalidOption { name, .. }) => assert_eq!(name, field),
        other => panic!("expected InvalidOption {field}, got {other:?}"),
    };
    bad(
        AdhesionModel::new(&vehicle, 0.0, 30.0, &design),
        "slope_factor",
    );
    bad(
        AdhesionModel::new(&vehicle, f64::NAN, 30.0, &design),
        "slope_factor",
    );
    bad(AdhesionModel::new(&vehicle, 0.7, 1.0, &design), "speed_mps");
    bad(
        AdhesionModel::new(
            &vehicle,
            0.7,
            30.0,
            &ModeDesign {
                sample_rate_hz: 5.0,
                ..design
            },
        ),
        "sample_rate_hz",
    );
    bad(
        AdhesionModel::new(
            &vehicle,
            0.7,
            30.0,
            &ModeDesign {
                accel_noise_mps2: 0.0,
                ..design
            },
        ),
        "accel_noise_mps2",
    );
    assert!(matches!(
        AdhesionModel::new(
            &vehicle,
            0.7,
            30.0,
            &ModeDesign {
                sensors: SensorLayout::from_mask([false; 14]),
                ..design
            }
        ),
        Err(EstimatorError::NoSensors)
    ));
}

#[test]
fn bias_rate_states_follow_a_ramp_without_lag() {
    // A transition spiral at 30 m/s into R = 1000 m over 3 s adds a ramp of V·κ/3 s
    // = 0.01 rad/s² to every gyro. Feed one gyro such a ramp (nothing else moves) to the
    // steady-state filter: with bias rates (an integrated random walk, type-2 tracking)
    // the innovation decays to zero; with the bias random walk alone (type 1) it settles
    // at a constant lag error slope/ω. Control: the same filter without rate states.
    let vehicle = Vehicle::mk3();
    let with = ModeDesign::default();
    let without = ModeDesign {
        bias_rate_walk: (0.0, 0.0),
        ..ModeDesign::default()
    };
    let slope = 0.01; // rad/s²
    let k = 13; // body gyro
    let mut last = [0.0; 2];
    for (d, design) in [with, without].iter().enumerate() {
        let m = AdhesionModel::new(&vehicle, 0.35, 30.0, design).unwrap();
        let row = m.sensors().iter().position(|&s| s == k).unwrap();
        let n = m.phi.nrows();
        let mut x = nalgebra::DVector::zeros(n);
        let ts = 1.0 / design.sample_rate_hz;
        for step in 0..(60.0 / ts) as usize {
            let t = step as f64 * ts;
            let mut z = nalgebra::DVector::zeros(m.sensors().len());
            z[row] = slope * t;
            let xp = &m.phi * &x;
            let nu = &z - &m.h * &xp;
            last[d] = nu[row];
            x = &xp + &m.gain * &nu;
        }
    }
    // Type 1: a lag error of the order of slope·Ts/(gain) ≫ 0; type 2: rounding only.
    assert!(last[1].abs() > 1e-6, "without rates: {}", last[1]);
    assert!(
        last[0].abs() < 1e-3 * last[1].abs(),
        "with rates {} vs without {}",
        last[0],
        last[1]
    );
}
