//! Energy properties of the vehicle model (proptest, fixed seed).
//!
//! What is actually true, and tested:
//! * Suspension only (no wheel/rail forces, no irregularity, no input): the mechanical
//!   energy E = ½q̇ᵀMq̇ + ½qᵀKq never grows when every damper is positive, since
//!   dE/dt = −q̇ᵀCq̇ ≤ 0. Checked step by step along an RK4 trajectory, together with the
//!   balance E(T) + ∫q̇ᵀCq̇ dt = E(0) (which would fail if E or the integration were wrong).
//! * The full linearised model with creep forces is NOT energy-dissipative: the creep
//!   force −2f₂₂(ẏ/V − ψ) has a circulatory part that can feed energy in (hunting above the
//!   critical speed, transient growth below it). What holds below the critical speed is
//!   asymptotic decay: with max Re λ(A) = σ < 0 at 30 m/s the energy of any initial state
//!   falls to a small fraction after many time constants. Checked at 30 m/s.
#![allow(clippy::unwrap_used)]

use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use vehicle_dynamics::{N_DOF, Vehicle, VehicleParams};

/// Mechanical energy of state x = [q; q̇] for mass diagonal m and stiffness K.
fn energy(x: &DVector<f64>, m: &[f64], k: &DMatrix<f64>) -> f64 {
    let q = x.rows(0, N_DOF);
    let v = x.rows(N_DOF, N_DOF);
    let kinetic: f64 = (0..N_DOF).map(|i| 0.5 * m[i] * v[i] * v[i]).sum();
    kinetic + 0.5 * (q.transpose() * k * q)[(0, 0)]
}

fn rk4(a: &DMatrix<f64>, x: &DVector<f64>, h: f64) -> DVector<f64> {
    rk4_with(a, x, h, |_| 0.0).0
}

/// One RK4 step of ẋ = A·x augmented with a quadrature state dD/dt = p(x): returns
/// (x(t + h), ∫p dt over the step), both fourth-order accurate.
fn rk4_with(
    a: &DMatrix<f64>,
    x: &DVector<f64>,
    h: f64,
    p: impl Fn(&DVector<f64>) -> f64,
) -> (DVector<f64>, f64) {
    let k1 = a * x;
    let x2 = x + &k1 * (0.5 * h);
    let k2 = a * &x2;
    let x3 = x + &k2 * (0.5 * h);
    let k3 = a * &x3;
    let x4 = x + &k3 * h;
    let k4 = a * &x4;
    let d = (p(x) + 2.0 * p(&x2) + 2.0 * p(&x3) + p(&x4)) * (h / 6.0);
    (x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0), d)
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]),
    )
}

/// Initial states: displacements up to ±10 mm / ±10 mrad, rates up to ±0.1 m/s, rad/s.
fn initial_state() -> impl Strategy<Value = Vec<f64>> {
    (
        prop::collection::vec(-0.01f64..0.01, N_DOF),
        prop::collection::vec(-0.1f64..0.1, N_DOF),
    )
        .prop_map(|(q, v)| q.into_iter().chain(v).collect())
}

#[test]
fn suspension_energy_never_grows_with_positive_damping() {
    let strategy = (
        initial_state(),
        prop::collection::vec(0.05f64..20.0, 4), // damper scale factors
    );
    runner(24)
        .run(&strategy, |(x0, scale)| {
            let mut p = VehicleParams::mk3();
            p.primary.lateral_damping_ns_per_m *= scale[0];
            p.primary.longitudinal_damping_ns_per_m *= scale[1];
            p.secondary.lateral_damping_ns_per_m *= scale[2];
            p.secondary.yaw_damping_nms_per_rad *= scale[3];
            let v = Vehicle::new(p).unwrap();
            let (a, _) = v.suspension_state_space();
            let (k, c) = v.suspension_matrices();
            let m = v.masses().to_vec();
            // Step well inside RK4's stability region: h·|λ|max ≤ 0.1.
            let lam = a
                .complex_eigenvalues()
                .iter()
                .map(|z| z.norm())
                .fold(0.0, f64::max);
            let h = (0.1 / lam).min(1e-3);
            let steps = (0.5 / h).ceil() as usize;
            let mut x = DVector::from_vec(x0);
            let e0 = energy(&x, &m, &k);
            let mut e_prev = e0;
            let mut dissipated = 0.0;
            let power = |x: &DVector<f64>| {
                let v = x.rows(N_DOF, N_DOF);
                (v.transpose() * &c * v)[(0, 0)]
            };
            for _ in 0..steps {
                // ∫ q̇ᵀCq̇ dt integrated with the state (RK4): the balance below holds to
                // O((h·λ)⁴) ≈ 1e-4 · 1e-1 of E(0) at worst; 1e-4 is asserted.
                let (x1, d) = rk4_with(&a, &x, h, power);
                dissipated += d;
                x = x1;
                let e = energy(&x, &m, &k);
                // RK4 is itself slightly dissipative at this step; 1e-12·E(0) is rounding.
                prop_assert!(e <= e_prev + 1e-12 * e0, "energy grew: {e_prev} -> {e}");
                e_prev = e;
            }
            // (A state moving only in the free rigid-body modes dissipates nothing.)
            prop_assert!(e_prev <= e0);
            let balance = (e_prev + dissipated - e0).abs();
            prop_assert!(
                balance <= 1e-4 * e0,
                "energy balance off by {balance:e} J (E(0) = {e0} J)"
            );
            Ok(())
        })
        .unwrap();
}

#[test]
fn full_linear_model_decays_below_the_critical_speed() {
    let v = Vehicle::mk3();
    let (a, _) = v.linearised(1.0, 30.0);
    let sigma = v.max_real_eigenvalue(1.0, 30.0);
    assert!(
        sigma < 0.0,
        "Mk3 at 30 m/s must be stable, max Re λ = {sigma}"
    );
    let (k, _) = v.suspension_matrices();
    let m = v.masses().to_vec();
    let lam = a
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    let h = 0.5 / lam;
    // Ten time constants of the slowest mode: the envelope falls by e^(−20) in energy; a
    // non-normal transient can lift it, so only 1e-3 of E(0) is asserted.
    let t_end = 10.0 / -sigma;
    let steps = (t_end / h).ceil() as usize;
    runner(6)
        .run(&initial_state(), |x0| {
            let mut x = DVector::from_vec(x0);
            // Energy of the suspension plus wheelset kinetic energy: a norm of the state
            // that is zero only at rest (K alone is singular: the free lateral/yaw modes).
            let norm = |x: &DVector<f64>| energy(x, &m, &k) + x.rows(0, N_DOF).norm_squared();
            let e0 = norm(&x);
            for _ in 0..steps {
                x = rk4(&a, &x, h);
            }
            let e = norm(&x);
            prop_assert!(e < 1e-3 * e0, "no decay: {e0} -> {e} over {t_end} s");
            Ok(())
        })
        .unwrap();
}
