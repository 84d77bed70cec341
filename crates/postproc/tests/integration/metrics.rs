//! Comparison metrics: closed-form cases and moving R² against naive recomputation.
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas
use crate::common;

use postproc::PostprocError;
use postproc::metrics::{
    SpragueGeers, moving_r_squared, moving_sprague_geers_into, r_squared, russell, sprague_geers,
};
use std::f64::consts::PI;

/// Ten whole periods of a unit sinusoid, so that cross terms vanish over the record.
fn sine(shift: f64) -> Vec<f64> {
    (0..1000)
        .map(|k| (2.0 * PI * k as f64 / 100.0 + shift).sin())
        .collect()
}

// arccos has an infinite slope at ±1, so rounding of 1e-16 in its argument shows up as
// √(2e-16)/π ≈ 5e-9 in the phase: 1e-7 tolerances on P at 0 and 1.

#[test]
fn sprague_geers_closed_forms() {
    let m = sine(0.0);
    for (gain, want) in [(1.2, 0.2), (0.8, -0.2)] {
        let c: Vec<f64> = m.iter().map(|v| gain * v).collect();
        let sg = sprague_geers(&m, &c).expect("energetic");
        // √(I_cc/I_mm) = |gain| exactly up to rounding in the sums.
        assert!((sg.magnitude - want).abs() < 1e-12);
        assert!(sg.phase.abs() < 1e-7);
        assert!((sg.comprehensive - want.abs()).abs() < 1e-7);
    }
    let inv: Vec<f64> = m.iter().map(|v| -v).collect();
    let sg = sprague_geers(&m, &inv).expect("energetic");
    assert!((sg.phase - 1.0).abs() < 1e-7 && sg.magnitude.abs() < 1e-12);
    let quarter = sine(PI / 2.0);
    let sg = sprague_geers(&m, &quarter).expect("energetic");
    // I_mc vanishes over whole periods (to ~1e-15); arccos is well conditioned at 0.
    assert!((sg.phase - 0.5).abs() < 1e-12);
    assert!(matches!(
        sprague_geers(&[0.0; 10], &[1.0; 10]),
        Err(PostprocError::Degenerate {
            quantity: "energy",
            ..
        })
    ));
}

#[test]
fn russell_closed_forms() {
    let m = sine(0.0);
    let same = russell(&m, &m).expect("energetic");
    assert!(same.magnitude.abs() < 1e-12 && same.phase.abs() < 1e-7);
    let c: Vec<f64> = m.iter().map(|v| 2.0 * v).collect();
    let r = russell(&m, &c).expect("energetic");
    // m_r = (4 − 1)/√4 = 1.5, RM = log10(2.5).
    assert!((r.magnitude - 2.5f64.log10()).abs() < 1e-12);
    let inv: Vec<f64> = m.iter().map(|v| -v).collect();
    let r = russell(&m, &inv).expect("energetic");
    assert!((r.phase - 1.0).abs() < 1e-7);
    assert!((r.comprehensive - (PI / 4.0).sqrt()).abs() < 1e-7);
}

#[test]
fn r_squared_closed_forms() {
    let m = sine(0.0);
    assert!((r_squared(&m, &m).expect("varies") - 1.0).abs() < 1e-15);
    let mean = m.iter().sum::<f64>() / m.len() as f64;
    assert!(r_squared(&m, &vec![mean; m.len()]).expect("varies").abs() < 1e-12);
    assert!(matches!(
        r_squared(&[1.0; 5], &[1.0; 5]),
        Err(PostprocError::Degenerate {
            quantity: "variance",
            ..
        })
    ));
}

#[test]
fn moving_r_squared_matches_naive() {
    let mut rng = common::Rng::new(23);
    let m: Vec<f64> = (0..4000)
        .map(|k| (k as f64 * 0.01).sin() + 0.2 * rng.normal())
        .collect();
    let c: Vec<f64> = m.iter().map(|v| 0.9 * v + 0.1 * rng.normal()).collect();
    let ts = 0.005;
    let r = moving_r_squared(&m, &c, 2.0, ts).expect("varies");
    let w = 400;
    for t in (w - 1..m.len()).step_by(13) {
        let want = r_squared(&m[t + 1 - w..=t], &c[t + 1 - w..=t]).expect("varies");
        // Sliding sums with exact recompute every W samples: ~1e-13 agreement.
        assert!((r[t] - want).abs() < 1e-10, "t={t}: {} vs {want}", r[t]);
    }
    assert!(r[..w - 1].iter().all(|v| *v == r[w - 1]));
}

#[test]
fn moving_sprague_geers_matches_naive() {
    let mut rng = common::Rng::new(29);
    let m: Vec<f64> = (0..3000)
        .map(|k| (k as f64 * 0.013).sin() + 0.3 * rng.normal())
        .collect();
    // Magnitude and phase errors that change along the record.
    let c: Vec<f64> = m
        .iter()
        .enumerate()
        .map(|(k, v)| (1.0 + 0.3 * (k as f64 * 0.002).sin()) * v + 0.2 * rng.normal())
        .collect();
    let ts = 0.01;
    let mut out = vec![SpragueGeers::default(); m.len()];
    moving_sprague_geers_into(&m, &c, 1.5, ts, &mut out).expect("energy everywhere");
    let w = 150;
    for t in (w - 1..m.len()).step_by(7) {
        let want = sprague_geers(&m[t + 1 - w..=t], &c[t + 1 - w..=t]).expect("energy");
        // Sliding means with exact recompute every W samples agree to ~1e-14 relative; the
        // arccos in P amplifies that only near P = 0 (not reached here, P > 0.05).
        for (a, b) in [
            (out[t].magnitude, want.magnitude),
            (out[t].phase, want.phase),
            (out[t].comprehensive, want.comprehensive),
        ] {
            assert!((a - b).abs() < 1e-10, "t={t}: {a} vs {b}");
        }
    }
    assert!(out[..w - 1].iter().all(|v| *v == out[w - 1]));
    // A window of zeros in the computed signal is refused, naming its first sample.
    let mut z = c.clone();
    z[1000..1200].iter_mut().for_each(|v| *v = 0.0);
    let err = moving_sprague_geers_into(&m, &z, 1.5, ts, &mut out).expect_err("zero energy");
    assert_eq!(
        err,
        PostprocError::Degenerate {
            what: "computed",
            quantity: "energy",
            start_sample: 1000
        }
    );
}

#[test]
fn moving_r_squared_refuses_a_constant_window_exactly() {
    // A sliding variance over a constant stretch keeps a rounding residue (~1e-17, not 0);
    // the first window lying wholly in the stretch must still be refused, by its start.
    let mut rng = common::Rng::new(31);
    let mut m: Vec<f64> = (0..3000)
        .map(|k| 3.0 + (k as f64 * 0.01).sin() + 0.2 * rng.normal())
        .collect();
    m[1000..1500].iter_mut().for_each(|v| *v = 0.25);
    let c = m.clone();
    let err = moving_r_squared(&m, &c, 2.0, 0.005).expect_err("constant window");
    assert_eq!(
        err,
        PostprocError::Degenerate {
            what: "measured",
            quantity: "variance",
            start_sample: 1000
        }
    );
    // A window ending one sample before the stretch's end is not constant: fine.
    let r = moving_r_squared(&m[..1399], &c[..1399], 2.0, 0.005).expect("varies");
    assert!(r.iter().all(|v| v.is_finite()));
}
