//! Moving-window statistics against naive recomputation.
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas
use crate::common;

use postproc::moving::{
    MovingMean, MovingStats, MovingStatsParams, VarianceNormalisation, moving_mean_variance,
};

fn naive(x: &[f64], t: usize, w: usize, ddof: usize) -> (f64, f64) {
    let lo = (t + 1).saturating_sub(w);
    let win = &x[lo..=t];
    let n = win.len() as f64;
    let mean = win.iter().sum::<f64>() / n;
    let ss = win.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>();
    let d = n - ddof as f64;
    (mean, if d > 0.0 { ss / d } else { 0.0 })
}

#[test]
fn moving_variance_matches_naive_two_pass_with_large_offset() {
    // A 1e6 offset on unit-variance noise is the case naive running sums get wrong
    // (Σx² − (Σx)²/n loses ~12 digits); sliding Welford plus periodic recompute must not.
    let mut rng = common::Rng::new(7);
    let x: Vec<f64> = (0..5000).map(|_| 1e6 + rng.normal()).collect();
    for (norm, ddof) in [
        (VarianceNormalisation::Population, 0),
        (VarianceNormalisation::Sample, 1),
    ] {
        let w = 137;
        let mut s = MovingStats::with_window_samples(w, norm);
        for t in 0..x.len() {
            let m = s.push(x[t]);
            let (mean, var) = naive(&x, t, w, ddof);
            // Mean: rounding of a 1e6 quantity, ~1e-10 absolute. Variance of O(1) data
            // whose values are O(1e6): each update carries ~1e6·1e-16 = 1e-10 error and at
            // most W updates accumulate between exact recomputes, so ≤ 1e-7 absolute.
            assert!((m.mean - mean).abs() < 1e-8, "t={t}");
            assert!(
                (m.variance - var).abs() < 1e-7,
                "t={t}: {} vs {var}",
                m.variance
            );
            assert_eq!(m.count, (t + 1).min(w));
        }
    }
}

#[test]
fn moving_mean_matches_naive() {
    let mut rng = common::Rng::new(11);
    let x = rng.normals(3000);
    let w = 400;
    let mut m = MovingMean::with_window_samples(w);
    for t in 0..x.len() {
        let got = m.push(x[t]);
        // Running sum of O(1) values over ≤ W steps between recomputes: ~W·1e-16.
        assert!((got - naive(&x, t, w, 0).0).abs() < 1e-12);
    }
}

#[test]
fn window_from_seconds_and_constant_signal() {
    let p = MovingStatsParams {
        window_s: 3.0,
        normalisation: VarianceNormalisation::Population,
    };
    let (mean, var) = moving_mean_variance(&[2.5; 1000], &p, 0.005).expect("valid");
    assert_eq!(
        MovingStats::new(&p, 0.005).expect("valid").window_samples(),
        600
    );
    // A constant signal: exact mean, variance clamped at exactly zero (never negative).
    assert!(mean.iter().all(|m| *m == 2.5));
    assert!(var.iter().all(|v| *v == 0.0));
}

#[test]
fn invalid_parameters_are_typed_errors() {
    let bad = MovingStatsParams {
        window_s: -1.0,
        ..MovingStatsParams::default()
    };
    assert!(matches!(
        bad.check(),
        Err(postproc::PostprocError::ParameterOutOfRange {
            parameter: "window_s",
            ..
        })
    ));
    assert!(matches!(
        MovingStats::new(&MovingStatsParams::default(), 0.0),
        Err(postproc::PostprocError::InvalidSampleInterval { .. })
    ));
    let tiny = MovingStatsParams {
        window_s: 1e-6,
        ..MovingStatsParams::default()
    };
    assert!(matches!(
        MovingStats::new(&tiny, 0.005),
        Err(postproc::PostprocError::WindowTooShort { samples: 0, .. })
    ));
}
