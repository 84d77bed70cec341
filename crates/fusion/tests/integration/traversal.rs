//! Traversal comparison on synthetic runs with known answers.

use fusion::FusionError;
use fusion::traversal::{
    CompareParams, Run, WindowAlignment, align, compare_runs, regions_of_change,
};
use std::f64::consts::PI;

/// A signal of the track position: wavelengths 37 m and 11.3 m (the band of the force
/// estimates' content at 30 m/s is 1–3 Hz, i.e. 10–30 m).
fn f(d: f64) -> f64 {
    (2.0 * PI * d / 37.0).sin() + 0.5 * (2.0 * PI * d / 11.3 + 1.0).sin()
}

/// |f''| ≤ (2π/37)² + 0.5·(2π/11.3)² = 0.184 m⁻²: linear interpolation at spacing h is
/// exact to h²/8·0.184.
const F2_MAX: f64 = 0.184;

fn samples(from: f64, spacing: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| from + k as f64 * spacing).collect()
}

fn params() -> CompareParams {
    CompareParams::default()
}

#[test]
fn identical_runs_agree_everywhere() {
    let d = samples(0.0, 0.15, 6000);
    let y: Vec<f64> = d.iter().map(|&x| f(x)).collect();
    let cols = [y.as_slice()];
    let run = Run {
        distance_m: &d,
        columns: &cols,
    };
    let r = compare_runs(&run, &run, &params()).expect("comparable");
    let m = &r.columns[0];
    assert!(m.r_squared.iter().all(|v| *v == 1.0));
    assert!(m.sg_m.iter().all(|v| *v == 0.0));
    // P = arccos(1 − ε)/π: rounding ε ~ 1e-16 gives up to √(2ε)/π ≈ 5e-9.
    assert!(m.sg_c.iter().all(|v| *v < 1e-7));
    assert!(r.regions.is_empty());
    // Grid = the samples (same spacing, same start): 0.15 m, 6000 points, 333 per window.
    assert_eq!(r.aligned.distance_m.len(), 6000);
    assert!((r.aligned.step_m - 0.15).abs() < 1e-12);
    assert_eq!(r.window_points, 333);
}

#[test]
fn amplitude_scaling_gives_sprague_geers_magnitude() {
    let d = samples(0.0, 0.15, 4000);
    let y: Vec<f64> = d.iter().map(|&x| f(x)).collect();
    for (scale, want_m) in [(1.2, 0.2), (0.8, -0.2)] {
        let z: Vec<f64> = y.iter().map(|v| scale * v).collect();
        let (cy, cz) = ([y.as_slice()], [z.as_slice()]);
        let a = Run {
            distance_m: &d,
            columns: &cy,
        };
        let b = Run {
            distance_m: &d,
            columns: &cz,
        };
        let r = compare_runs(&a, &b, &params()).expect("comparable");
        let m = &r.columns[0];
        for i in 0..m.sg_m.len() {
            // M = √(s²·I_mm/I_mm) − 1: exact to rounding of the running sums (1e-12).
            assert!((m.sg_m[i] - want_m).abs() < 1e-12, "{}", m.sg_m[i]);
            assert!(m.sg_p[i] < 1e-7);
            assert!((m.sg_c[i] - want_m.abs()).abs() < 1e-7);
        }
        // C = 0.2 < 0.6: no region; with a threshold of 0.1 the whole overlap is one.
        assert!(r.regions.is_empty());
        let low = CompareParams {
            threshold_c: 0.1,
            ..params()
        };
        let r = compare_runs(&a, &b, &low).expect("comparable");
        assert_eq!(r.regions.len(), 1);
        assert_eq!(r.regions[0].start_m, 0.0);
        assert!((r.regions[0].end_m - d[3999]).abs() < 1e-9);
    }
}

#[test]
fn runs_at_different_speeds_and_rates_align_by_distance() {
    // Reference at 30 m/s and 200 Hz (0.15 m), from 0 m; the other at 20 m/s (0.1 m), from 20 m.
    let rd = samples(0.0, 0.15, 6667);
    let od = samples(20.0, 0.1, 12000);
    let ry: Vec<f64> = rd.iter().map(|&x| f(x)).collect();
    let oy: Vec<f64> = od.iter().map(|&x| f(x)).collect();
    let (rc, oc) = ([ry.as_slice()], [oy.as_slice()]);
    let a = Run {
        distance_m: &rd,
        columns: &rc,
    };
    let b = Run {
        distance_m: &od,
        columns: &oc,
    };
    let al = align(&a, &b, None, 0.0, 50.0).expect("overlap");
    // Overlap [20, 999.9] m at the coarser spacing.
    assert!((al.step_m - 0.15).abs() < 1e-9);
    assert_eq!(al.distance_m[0], 20.0);
    assert!(*al.distance_m.last().expect("points") <= rd[6666] + 1e-9);
    let bound_ref = 0.15f64.powi(2) / 8.0 * F2_MAX;
    let bound_other = 0.1f64.powi(2) / 8.0 * F2_MAX;
    for (i, &x) in al.distance_m.iter().enumerate() {
        assert!((al.reference[0][i] - f(x)).abs() <= bound_ref + 1e-12);
        assert!((al.other[0][i] - f(x)).abs() <= bound_other + 1e-12);
    }
    let r = compare_runs(&a, &b, &params()).expect("comparable");
    // Interpolation error ≤ 7.5e-4 against a signal variance of 0.625: R² ≥ 1 − 1e-6.
    assert!(r.columns[0].r_squared.iter().all(|v| *v > 1.0 - 1e-5));
    assert!(r.columns[0].sg_c.iter().all(|v| *v < 1e-2));
    assert!(r.regions.is_empty());
}

#[test]
fn offset_puts_a_shifted_odometer_back_in_place() {
    // The other run's odometer reads 5 m less at the same place.
    let rd = samples(0.0, 0.15, 4000);
    let od = samples(0.0, 0.15, 4000);
    let ry: Vec<f64> = rd.iter().map(|&x| f(x)).collect();
    let oy: Vec<f64> = od.iter().map(|&x| f(x + 5.0)).collect();
    let (rc, oc) = ([ry.as_slice()], [oy.as_slice()]);
    let a = Run {
        distance_m: &rd,
        columns: &rc,
    };
    let b = Run {
        distance_m: &od,
        columns: &oc,
    };
    let r = compare_runs(&a, &b, &params()).expect("comparable");
    let worst = r.columns[0]
        .r_squared
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min);
    assert!(
        worst < 0.5,
        "a 5 m shift of an 11 m wave is a big error: {worst}"
    );
    let shifted = CompareParams {
        offset_m: 5.0,
        ..params()
    };
    let r = compare_runs(&a, &b, &shifted).expect("comparable");
    // Back in place; the grid (from 5 m, 0.15 m) falls between the samples, so only the
    // interpolation error (≤ 5e-4 of a signal of variance 0.625) remains: R² ≥ 1 − 1e-6.
    assert!(r.columns[0].r_squared.iter().all(|v| *v > 1.0 - 1e-5));
    assert_eq!(r.aligned.distance_m[0], 5.0);
}

#[test]
fn a_changed_stretch_is_found_where_it_is() {
    // The other run's signal is halved between 400 and 500 m.
    let d = samples(0.0, 0.15, 8000); // 0-1200 m
    let y: Vec<f64> = d.iter().map(|&x| f(x)).collect();
    let z: Vec<f64> = d
        .iter()
        .map(|&x| {
            if (400.0..500.0).contains(&x) {
                0.5 * f(x)
            } else {
                f(x)
            }
        })
        .collect();
    let (cy, cz) = ([y.as_slice(), y.as_slice()], [y.as_slice(), z.as_slice()]);
    let a = Run {
        distance_m: &d,
        columns: &cy,
    };
    let b = Run {
        distance_m: &d,
        columns: &cz,
    };
    let p = CompareParams {
        threshold_c: 0.3,
        ..params()
    };
    let r = compare_runs(&a, &b, &p).expect("comparable");
    assert_eq!(r.regions.len(), 1, "{:?}", r.regions);
    let g = r.regions[0];
    // With a 50 m centred window, C > 0.3 needs M < −0.3, i.e. more than 68 % of the
    // window (34 m) in the patch: the region is [409, 491] m up to the signal's
    // non-uniform energy; it lies inside the patch and within a window of its ends.
    assert!(g.start_m > 400.0 && g.start_m < 425.0, "{g:?}");
    assert!(g.end_m < 500.0 && g.end_m > 475.0, "{g:?}");
    assert_eq!(g.peak_column, 1);
    assert!(
        g.peak_c > 0.45 && g.peak_c < 0.55,
        "fully inside: |M| = 0.5: {g:?}"
    );
    // Trailing windows report the same region half a window (25 m) later.
    let trailing = CompareParams {
        alignment: WindowAlignment::Trailing,
        ..p
    };
    let t = compare_runs(&a, &b, &trailing).expect("comparable");
    assert_eq!(t.regions.len(), 1);
    let shift = t.regions[0].start_m - g.start_m;
    assert!((shift - 25.0).abs() <= 0.15 + 1e-9, "{shift}");
}

#[test]
fn regions_follow_threshold_and_minimum_length() {
    let d: Vec<f64> = (0..12).map(f64::from).collect();
    let c0 = [0.0, 0.5, 0.6, 0.0, 0.0, 0.4, 0.0, 0.0, 0.1, 0.1, 0.2, 0.2];
    let c1 = [0.0, 0.1, 0.7, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.1, 0.9, 0.35];
    let r = regions_of_change(&d, 1.0, &[&c0, &c1], 0.3, 2.0);
    assert_eq!(r.len(), 2, "{r:?}");
    assert_eq!(
        (r[0].start_m, r[0].end_m, r[0].peak_c, r[0].peak_m),
        (1.0, 2.0, 0.7, 2.0)
    );
    assert_eq!(r[0].peak_column, 1);
    // The region running into the end of the grid is closed there.
    assert_eq!((r[1].start_m, r[1].end_m, r[1].peak_c), (10.0, 11.0, 0.9));
    // The single point at 5 m (1 m < 2 m) is dropped, kept with a 1 m minimum.
    let r = regions_of_change(&d, 1.0, &[&c0, &c1], 0.3, 1.0);
    assert_eq!(r.len(), 3);
    assert_eq!(r[1].start_m, 5.0);
    // Threshold is strict: 0.35 is not above 0.35.
    let r = regions_of_change(&d, 1.0, &[&c1], 0.35, 0.0);
    assert_eq!(r.iter().map(|g| g.start_m).collect::<Vec<_>>(), [2.0, 10.0]);
}

#[test]
fn bad_input_is_refused() {
    let d = samples(0.0, 0.15, 2000);
    let y: Vec<f64> = d.iter().map(|&x| f(x)).collect();
    let cy = [y.as_slice()];
    let good = Run {
        distance_m: &d,
        columns: &cy,
    };
    // Non-monotonic distance, named by sample.
    let mut bad_d = d.clone();
    bad_d[700] = bad_d[698];
    let bad = Run {
        distance_m: &bad_d,
        columns: &cy,
    };
    assert!(matches!(
        compare_runs(&good, &bad, &params()),
        Err(FusionError::NotIncreasing {
            what: "other distance_m",
            sample: 700,
            ..
        })
    ));
    // No overlap (the other run lies 1 km further on).
    let far: Vec<f64> = d.iter().map(|x| x + 1000.0).collect();
    let far_run = Run {
        distance_m: &far,
        columns: &cy,
    };
    assert!(matches!(
        compare_runs(&good, &far_run, &params()),
        Err(FusionError::NoOverlap { .. })
    ));
    // Overlap shorter than the window: 300 m runs overlapping 30 m.
    let near: Vec<f64> = d.iter().map(|x| x + 270.0).collect();
    let near_run = Run {
        distance_m: &near,
        columns: &cy,
    };
    assert!(matches!(
        compare_runs(&good, &near_run, &params()),
        Err(FusionError::NoOverlap { .. })
    ));
    // A missing column (column counts differ), a short column, a NaN.
    let two = [y.as_slice(), y.as_slice()];
    let two_run = Run {
        distance_m: &d,
        columns: &two,
    };
    assert!(matches!(
        compare_runs(&good, &two_run, &params()),
        Err(FusionError::DimensionMismatch { what: "other", .. })
    ));
    let short = [&y[..100]];
    assert!(matches!(
        compare_runs(
            &good,
            &Run {
                distance_m: &d,
                columns: &short
            },
            &params()
        ),
        Err(FusionError::DimensionMismatch { .. })
    ));
    let mut nan = y.clone();
    nan[5] = f64::NAN;
    let cn = [nan.as_slice()];
    assert!(matches!(
        compare_runs(
            &Run {
                distance_m: &d,
                columns: &cn
            },
            &good,
            &params()
        ),
        Err(FusionError::NonFiniteInput {
            what: "reference",
            index: 5,
            ..
        })
    ));
    // A stretch where the reference is constant: R² undefined there, located.
    let mut flat = y.clone();
    flat[1000..1500].iter_mut().for_each(|v| *v = 0.25);
    let cf = [flat.as_slice()];
    match compare_runs(
        &Run {
            distance_m: &d,
            columns: &cf,
        },
        &good,
        &params(),
    ) {
        Err(FusionError::Metric {
            column: 0,
            grid_index,
            distance_m,
            ..
        }) => {
            assert_eq!(grid_index, 1000);
            assert!((distance_m - 150.0).abs() < 1e-9);
        }
        Err(e) => panic!("expected a metric error, got {e}"),
        Ok(r) => panic!("expected a metric error, got {} regions", r.regions.len()),
    }
    // Parameters.
    for p in [
        CompareParams {
            window_m: 0.0,
            ..params()
        },
        CompareParams {
            step_m: Some(20.0),
            ..params()
        },
        CompareParams {
            threshold_c: f64::NAN,
            ..params()
        },
        CompareParams {
            offset_m: f64::INFINITY,
            ..params()
        },
        CompareParams {
            min_region_m: -1.0,
            ..params()
        },
    ] {
        assert!(matches!(
            compare_runs(&good, &good, &p),
            Err(FusionError::ParameterOutOfRange { .. })
        ));
    }
}
