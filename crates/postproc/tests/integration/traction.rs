//! Traction-coefficient identification on synthetic data from the linear creep law.
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas
use crate::common;

use postproc::PostprocError;
use postproc::traction::{
    BandLimitedIntegrator, IntegratorParams, LateralInputs, LateralSeries, TractionIdentifier,
    TractionParams, YawInputs, YawSeries,
};
use std::f64::consts::PI;

const TS: f64 = 0.005;
const V: f64 = 40.0;
const LAMBDA: f64 = 0.15;
const R0: f64 = 0.457;
const L: f64 = 0.75;
const F11: f64 = 8.0e6;
const F22: f64 = 7.0e6;

/// Sum of sinusoids with its analytic derivative: (value, derivative).
fn multisine(t: f64, comps: &[(f64, f64, f64)]) -> (f64, f64) {
    comps.iter().fold((0.0, 0.0), |(v, d), &(a, f, ph)| {
        let w = 2.0 * PI * f;
        (v + a * (w * t + ph).sin(), d + a * w * (w * t + ph).cos())
    })
}

struct Motion {
    y: Vec<f64>,
    yd: Vec<f64>,
    ydd: Vec<f64>,
    psi: Vec<f64>,
    psid: Vec<f64>,
    psidd: Vec<f64>,
    d: Vec<f64>,
}

fn motion(n: usize) -> Motion {
    let yc = [(3e-3, 0.9, 0.1), (1.5e-3, 1.7, 1.3), (0.8e-3, 2.6, 2.0)];
    let pc = [(1.0e-3, 1.1, 0.5), (0.6e-3, 2.1, 2.9), (0.3e-3, 3.0, 0.7)];
    let dc = [(2e-3, 0.4, 0.0), (1e-3, 1.3, 1.0)];
    let mut m = Motion {
        y: vec![],
        yd: vec![],
        ydd: vec![],
        psi: vec![],
        psid: vec![],
        psidd: vec![],
        d: vec![],
    };
    for k in 0..n {
        let t = k as f64 * TS;
        let (y, yd) = multisine(t, &yc);
        let ydd: f64 = yc
            .iter()
            .map(|&(a, f, ph)| -a * (2.0 * PI * f).powi(2) * (2.0 * PI * f * t + ph).sin())
            .sum();
        let (p, pd) = multisine(t, &pc);
        let pdd: f64 = pc
            .iter()
            .map(|&(a, f, ph)| -a * (2.0 * PI * f).powi(2) * (2.0 * PI * f * t + ph).sin())
            .sum();
        m.y.push(y);
        m.yd.push(yd);
        m.ydd.push(ydd);
        m.psi.push(p);
        m.psid.push(pd);
        m.psidd.push(pdd);
        m.d.push(multisine(t, &dc).0);
    }
    m
}

fn forces(m: &Motion) -> (Vec<f64>, Vec<f64>) {
    let f = (0..m.y.len())
        .map(|k| -2.0 * F22 * (m.yd[k] / V - m.psi[k]))
        .collect();
    let mm = (0..m.y.len())
        .map(|k| -2.0 * F11 * L * (L * m.psid[k] / V + LAMBDA * (m.y[k] - m.d[k]) / R0))
        .collect();
    (f, mm)
}

fn params() -> TractionParams {
    TractionParams::new(V, LAMBDA, R0, L)
}

#[test]
fn noiseless_linear_law_recovers_both_coefficients_both_ways() {
    let n = 4000;
    let m = motion(n);
    let (f, mt) = forces(&m);
    let mut id = TractionIdentifier::new(&params(), TS).expect("valid");
    let mut lat = LateralSeries::zeros(n);
    let first = id
        .lateral_into(
            &LateralInputs {
                lateral_force_n: &f,
                lateral_velocity_mps: &m.yd,
                yaw_angle_rad: &m.psi,
            },
            &mut lat,
        )
        .expect("regular");
    assert_eq!(first, 999); // 5 s = 1000 samples
    let mut yaw = YawSeries::zeros(n);
    id.yaw_into(
        &YawInputs {
            yaw_torque_nm: &mt,
            yaw_rate_radps: &m.psid,
            lateral_displacement_m: &m.y,
            irregularity_m: &m.d,
        },
        &mut yaw,
    )
    .expect("regular");
    for k in (0..n).step_by(97) {
        // Exact data: only rounding in the running normal equations (condition number of
        // the 2×2 scaled system ~10) — 1e-8 relative is generous.
        assert!(
            (lat.f22_from_velocity_n[k] / F22 - 1.0).abs() < 1e-8,
            "k={k}"
        );
        assert!((lat.f22_from_yaw_n[k] / F22 - 1.0).abs() < 1e-8, "k={k}");
        assert!(
            (yaw.f11_from_yaw_rate_n[k] / F11 - 1.0).abs() < 1e-8,
            "k={k}"
        );
        assert!(
            (yaw.f11_from_displacement_n[k] / F11 - 1.0).abs() < 1e-8,
            "k={k}"
        );
        assert!(lat.f22_consistency[k].abs() < 1e-8 && yaw.f11_consistency[k].abs() < 1e-8);
    }
}

#[test]
fn noisy_force_recovers_f22_within_statistical_tolerance() {
    let n = 4000;
    let m = motion(n);
    let (f, _) = forces(&m);
    let mut rng = common::Rng::new(17);
    let sigma = 5.0e2; // N, about 4 % of the force rms (≈ 1.4e4 N)
    let fnoisy: Vec<f64> = f.iter().map(|v| v + sigma * rng.normal()).collect();
    let mut id = TractionIdentifier::new(&params(), TS).expect("valid");
    let w = id.window_samples();
    let mut lat = LateralSeries::zeros(n);
    id.lateral_into(
        &LateralInputs {
            lateral_force_n: &fnoisy,
            lateral_velocity_mps: &m.yd,
            yaw_angle_rad: &m.psi,
        },
        &mut lat,
    )
    .expect("regular");
    let t = n - 1;
    // Standard errors of θ from σ²·(XᵀX)⁻¹ over the last window (white noise in F).
    let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
    for k in t + 1 - w..=t {
        a += m.yd[k] * m.yd[k];
        b += m.yd[k] * m.psi[k];
        c += m.psi[k] * m.psi[k];
    }
    let det = a * c - b * b;
    let se1 = sigma * (c / det).sqrt();
    let se2 = sigma * (a / det).sqrt();
    // 4 standard errors, mapped through f22 = −θ1·V/2 and θ2/2.
    assert!((lat.f22_from_velocity_n[t] - F22).abs() < 4.0 * se1 * V / 2.0);
    assert!((lat.f22_from_yaw_n[t] - F22).abs() < 4.0 * se2 / 2.0);
    // And the tolerance is meaningful: well under 1 % of f22.
    assert!(4.0 * se1 * V / 2.0 < 0.01 * F22 && 4.0 * se2 / 2.0 < 0.01 * F22);
}

#[test]
fn integrator_matches_continuous_response_above_corner() {
    let integ = BandLimitedIntegrator::new(&IntegratorParams::default(), TS).expect("valid");
    let f = 2.0;
    let w = 2.0 * PI * f;
    let n = 8000;
    let acc: Vec<f64> = (0..n).map(|k| (w * k as f64 * TS).cos()).collect();
    let mut out = vec![0.0; n];
    integ.integrate_into(&acc, &mut out).expect("length");
    // Continuous H(jω) = jω/(ωc² − ω² + j√2·ωc·ω); the steady state is Re(H·e^{jωt}).
    let wc = 2.0 * PI * 0.1;
    let h = num_complex::Complex64::new(0.0, w)
        / num_complex::Complex64::new(wc * wc - w * w, 2f64.sqrt() * wc * w);
    for k in 6000..n {
        let t = k as f64 * TS;
        let want = (h * num_complex::Complex64::from_polar(1.0, w * t)).re;
        // Bilinear warping at 2 Hz, 200 Hz: (ωT)²/12 ≈ 1e-4 relative; the start-up
        // transient has decayed by e^(−0.44·30) ≈ 2e-6. Bound: 1e-3 of |H|.
        assert!((out[k] - want).abs() < 1e-3 * h.norm(), "k={k}");
    }
    // A constant bias does not accumulate (zero DC gain).
    let mut biased = vec![0.0; n];
    integ
        .integrate_into(&vec![0.3; n], &mut biased)
        .expect("length");
    assert!(biased[n - 1].abs() < 1e-3);
}

#[test]
fn lateral_fit_from_own_sensors_with_matched_high_pass() {
    let n = 12_000; // 60 s; skip 30 s of filter transient
    let m = motion(n);
    let (f, _) = forces(&m);
    let integ = BandLimitedIntegrator::new(&IntegratorParams::default(), TS).expect("valid");
    let (mut yd, mut psi, mut fhp) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    integ
        .kinematics_into(&m.ydd, &m.psid, &mut yd, &mut psi)
        .expect("length");
    integ.high_pass_only(&f, &mut fhp).expect("length");
    let skip = 6000;
    let mut id = TractionIdentifier::new(&params(), TS).expect("valid");
    let mut lat = LateralSeries::zeros(n - skip);
    id.lateral_into(
        &LateralInputs {
            lateral_force_n: &fhp[skip..],
            lateral_velocity_mps: &yd[skip..],
            yaw_angle_rad: &psi[skip..],
        },
        &mut lat,
    )
    .expect("regular");
    for k in (1000..n - skip).step_by(101) {
        // The same linear filter on every signal keeps the law exact up to the bilinear
        // integrator's warping, (ωT)²/12 ≤ 7e-4 at 3 Hz, and the decayed transient; 1 %.
        assert!(
            (lat.f22_from_velocity_n[k] / F22 - 1.0).abs() < 0.01,
            "k={k}"
        );
        assert!((lat.f22_from_yaw_n[k] / F22 - 1.0).abs() < 0.01, "k={k}");
    }
}

#[test]
fn zero_regressor_window_is_a_typed_error() {
    let n = 3000;
    let zeros = vec![0.0; n];
    let f = vec![1.0; n];
    let mut id = TractionIdentifier::new(&params(), TS).expect("valid");
    let mut lat = LateralSeries::zeros(n);
    let err = id
        .lateral_into(
            &LateralInputs {
                lateral_force_n: &f,
                lateral_velocity_mps: &zeros,
                yaw_angle_rad: &zeros,
            },
            &mut lat,
        )
        .expect_err("singular");
    assert!(matches!(
        err,
        PostprocError::SingularWindow {
            start_sample: 0,
            ..
        }
    ));
    assert!(matches!(
        TractionParams::new(-1.0, LAMBDA, R0, L).check(),
        Err(PostprocError::ParameterOutOfRange {
            parameter: "speed_mps",
            ..
        })
    ));
}

/// The streaming integrator is the batch integrator sample by sample (same arithmetic).
#[test]
fn integrator_stream_equals_batch() {
    use postproc::traction::{BandLimitedIntegrator, IntegratorParams};
    let bl = BandLimitedIntegrator::new(&IntegratorParams::default(), 0.005).expect("design");
    let x: Vec<f64> = (0..2000)
        .map(|n| (0.013 * n as f64).sin() + 0.1 * (0.9 * n as f64).cos())
        .collect();
    let mut batch = vec![0.0; x.len()];
    bl.integrate_into(&x, &mut batch).expect("batch");
    let mut st = bl.integrator_stream();
    for (xi, bi) in x.iter().zip(&batch) {
        assert_eq!(st.push(*xi), *bi);
    }
}

/// The streaming high-pass is the batch high-pass sample by sample, and it removes an
/// offset and a ramp: its two zeros at DC leave (closed form) no steady response to
/// `c + r·t`, so after ten corner time constants the output is the transient's tail only.
#[test]
fn high_pass_stream_equals_batch_and_blocks_offset_and_ramp() {
    use postproc::traction::{BandLimitedIntegrator, IntegratorParams};
    let ts = 0.005;
    let bl = BandLimitedIntegrator::new(&IntegratorParams::default(), ts).expect("design");
    let x: Vec<f64> = (0..4000)
        .map(|n| 0.3 + 0.02 * n as f64 * ts + 0.1 * (0.9 * n as f64).cos())
        .collect();
    let mut batch = vec![0.0; x.len()];
    bl.high_pass_only(&x, &mut batch).expect("batch");
    let mut st = bl.high_pass_stream();
    for (xi, bi) in x.iter().zip(&batch) {
        assert_eq!(st.push(*xi), *bi);
    }
    // Offset 0.3 and ramp 0.02/s in, a 0.1-amplitude tone at 0.9 rad/sample (28.6 Hz, far
    // above the 0.1 Hz corner: gain 1 to 1e-4) through. From 16 s on (10 time constants
    // 1/(ωc/√2) = 2.25 s, transient e^-7 ≈ 1e-3 of 0.3), the output is the tone alone.
    let from = (16.0 / ts) as usize;
    for (n, y) in batch.iter().enumerate().skip(from) {
        let tone = 0.1 * (0.9 * n as f64).cos();
        assert!((y - tone).abs() < 2e-3, "sample {n}: {y} vs tone {tone}");
    }
}
