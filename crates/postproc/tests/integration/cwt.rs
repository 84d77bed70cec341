//! CWT: FFT path against direct convolution, sinusoid peaks against the scale ↔ frequency
//! mapping, the default scale set, and the wavelet-variance indicator.
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas
use crate::common;

use num_complex::Complex64;
use postproc::cwt::{
    CoefficientPart, CwtParams, CwtPlan, EdgeMode, KernelSampling, Normalisation, ScaleSet,
    Wavelet, WaveletVariance, WaveletVarianceParams, kernel,
};
use postproc::moving::{MovingStats, VarianceNormalisation};

const CMOR: Wavelet = Wavelet::ComplexMorlet {
    bandwidth: 1.5,
    centre_frequency: 1.0,
};

fn direct(params: &CwtParams, scale: f64, x: &[f64]) -> Vec<Complex64> {
    let k = kernel(params, scale);
    let n = x.len() as i64;
    let ext = |i: i64| -> f64 {
        if (0..n).contains(&i) {
            return x[i as usize];
        }
        match params.edge {
            EdgeMode::Zero => 0.0,
            _ => {
                // Half-sample symmetric, period 2n.
                let r = i.rem_euclid(2 * n);
                x[(if r < n { r } else { 2 * n - 1 - r }) as usize]
            }
        }
    };
    (0..n)
        .map(|i| {
            k.taps
                .iter()
                .enumerate()
                .map(|(j, t)| t * ext(i + k.first_offset + j as i64))
                .sum()
        })
        .collect()
}

#[test]
fn fft_transform_matches_direct_convolution() {
    let mut rng = common::Rng::new(3);
    let x = rng.normals(300);
    // Scale 40 reaches 320 samples, longer than the record: exercises repeated reflection.
    let scales = vec![3.0, 12.7, 40.0];
    for wavelet in [Wavelet::Morlet, CMOR] {
        for edge in [EdgeMode::Zero, EdgeMode::Symmetric] {
            for sampling in [KernelSampling::Point, KernelSampling::PyWavelets] {
                for normalisation in [Normalisation::L2, Normalisation::L1] {
                    let params = CwtParams {
                        wavelet,
                        scales: ScaleSet::Samples(scales.clone()),
                        normalisation,
                        edge,
                        support_half_width: 8.0,
                        sampling,
                    };
                    let mut plan = CwtPlan::new(&params, 0.005, x.len()).expect("valid");
                    let w = plan.transform(&x).expect("length");
                    for (k, &s) in scales.iter().enumerate() {
                        let d = direct(&params, s, &x);
                        let bound: f64 = kernel(&params, s)
                            .taps
                            .iter()
                            .map(|t| t.norm())
                            .sum::<f64>()
                            * 4.0;
                        for i in 0..x.len() {
                            // FFT rounding ~1e-16·log2(N) relative to Σ|taps|·max|x|
                            // (max|x| < 4 for 300 normal draws); 1e-12 of that is ample.
                            assert!(
                                (w[k * x.len() + i] - d[i]).norm() < 1e-12 * bound,
                                "{wavelet:?} {edge:?} {sampling:?} scale {s} sample {i}"
                            );
                        }
                    }
                }
            }
        }
    }
}

/// Pseudo-frequency of the scale with the largest rms |W| over the interior.
fn peak_frequency(params: &CwtParams, f0: f64) -> (f64, f64) {
    let ts = 0.005;
    let n = 4000;
    let x: Vec<f64> = (0..n)
        .map(|k| (2.0 * std::f64::consts::PI * f0 * k as f64 * ts).sin())
        .collect();
    let mut plan = CwtPlan::new(params, ts, n).expect("valid");
    let w = plan.transform(&x).expect("length");
    let freqs = plan.frequencies_hz();
    let (lo, hi) = (1400, n - 1400); // beyond 8·s_max = 1300 samples of either edge
    let mut best = (0.0, 0.0);
    for k in 0..plan.n_scales() {
        let row = &w[k * n + lo..k * n + hi];
        let rms = (row.iter().map(|c| c.norm_sqr()).sum::<f64>() / row.len() as f64).sqrt();
        if rms > best.1 {
            best = (freqs[k], rms);
        }
    }
    best
}

fn fine_scales(wavelet: Wavelet, normalisation: Normalisation) -> CwtParams {
    CwtParams {
        wavelet,
        scales: ScaleSet::Geometric {
            count: 401,
            min_frequency_hz: 1.0,
            max_frequency_hz: 2.25,
        },
        normalisation,
        edge: EdgeMode::Symmetric,
        ..CwtParams::default()
    }
}

// Grid: 401 geometric scales over a 2.25 ratio, 0.2 % apart, so the argmax is within 0.1 %
// of the true peak; tolerances below are 0.3 % = grid + margin.

#[test]
fn complex_morlet_l1_peaks_at_mapped_frequency_with_unit_amplitude() {
    let f0 = 1.5;
    let (f, amp) = peak_frequency(&fine_scales(CMOR, Normalisation::L1), f0);
    assert!((f / f0 - 1.0).abs() < 3e-3, "peak at {f} Hz");
    // L1 complex Morlet returns the analytic amplitude, A/2 = 0.5 for a unit sine; sampling the Gaussian at
    // ≥ 133 samples per unit width makes the discrete sum equal the integral to ~1e-12,
    // and the 0.1 % frequency offset costs exp(−B(2π·0.001)²/4) ≈ 1 − 1.5e-5.
    assert!((amp - 0.5).abs() < 1e-3, "amplitude {amp}");
}

#[test]
fn complex_morlet_l2_peak_is_offset_as_documented() {
    let f0 = 1.5;
    let (f, _) = peak_frequency(&fine_scales(CMOR, Normalisation::L2), f0);
    let pi = std::f64::consts::PI;
    // Documented: s·ω = πC + √(π²C² + 1/B) at the L2 peak, so f_map = f0·2πC/(s·ω).
    let expected = f0 * 2.0 * pi / (pi + (pi * pi + 1.0 / 1.5).sqrt());
    assert!(
        (f / expected - 1.0).abs() < 3e-3,
        "peak at {f} Hz, expected {expected}"
    );
}

#[test]
fn real_morlet_l2_peaks_at_mapped_frequency() {
    let f0 = 1.5;
    let (f, _) = peak_frequency(&fine_scales(Wavelet::Morlet, Normalisation::L2), f0);
    // Documented bias: 2π·0.8125/5.098 = 1.0014; plus the grid.
    let expected = f0 * 2.0 * std::f64::consts::PI * 0.8125 / ((5.0 + 27f64.sqrt()) / 2.0);
    assert!(
        (f / expected - 1.0).abs() < 3e-3,
        "peak at {f} Hz, expected {expected}"
    );
}

#[test]
fn default_scale_set_spans_10_to_0_2_hz() {
    let plan = CwtPlan::new(&CwtParams::default(), 0.005, 1000).expect("valid");
    let f = plan.frequencies_hz();
    assert_eq!(f.len(), 20);
    // Geometric set: exact up to pow/division rounding.
    assert!((f[0] - 10.0).abs() < 1e-9 && (f[19] - 0.2).abs() < 1e-12);
    assert!((f[15] - 10.0 * 0.02f64.powf(15.0 / 19.0)).abs() < 1e-12);
    assert!((plan.scales_samples()[0] - 16.25).abs() < 1e-9);
    assert!((plan.scales_samples()[19] - 812.5).abs() < 1e-9);
}

#[test]
fn wavelet_variance_is_moving_variance_of_the_coefficient_and_scales_with_rms() {
    let mut rng = common::Rng::new(5);
    let x = rng.normals(2000);
    let ts = 0.005;
    let base = WaveletVarianceParams {
        cwt: CwtParams {
            wavelet: CMOR,
            ..CwtParams::default()
        },
        part: CoefficientPart::Magnitude,
        ..WaveletVarianceParams::default()
    };
    let mut wv = WaveletVariance::new(&base, ts, x.len()).expect("valid");
    let (c, v) = wv.process(&x).expect("length");
    let mut plan = CwtPlan::new(&base.cwt, ts, x.len()).expect("valid");
    let w = plan.transform(&x).expect("length");
    let mut ms = MovingStats::with_window_samples(600, VarianceNormalisation::Population);
    for i in 0..x.len() {
        let mag = w[15 * x.len() + i].norm();
        // Same arithmetic, the same plan type: identical up to a few ulps.
        assert!((c[i] - mag).abs() <= 1e-12 * mag.max(1.0));
        assert!((v[i] - ms.push(mag).variance).abs() <= 1e-12 * v[i].max(1e-3));
    }
    let scaled = WaveletVarianceParams {
        irregularity_rms: Some(2.0),
        ..base.clone()
    };
    let (c2, v2) = WaveletVariance::new(&scaled, ts, x.len())
        .expect("valid")
        .process(&x)
        .expect("length");
    for i in 0..x.len() {
        // Dividing by 2 is exact in binary; the variance is then exactly a quarter up to
        // the moving recompute's rounding.
        assert_eq!(c2[i], c[i] / 2.0);
        assert!((v2[i] - v[i] / 4.0).abs() <= 1e-12 * v[i].max(1e-3));
    }
    assert!(matches!(
        WaveletVariance::new(
            &WaveletVarianceParams {
                scale_index: 20,
                ..base.clone()
            },
            ts,
            100
        ),
        Err(postproc::PostprocError::ScaleIndexOutOfRange {
            index: 20,
            count: 20
        })
    ));
}

#[test]
fn processors_are_send_and_sync_for_parallel_sweeps() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<CwtPlan>();
    assert_send_sync::<WaveletVariance>();
    assert_send_sync::<postproc::psd::WelchPlan>();
    assert_send_sync::<postproc::ar::ArIdentifier>();
    assert_send_sync::<postproc::traction::TractionIdentifier>();
    assert_send_sync::<postproc::pca::PcaModel>();
}

#[test]
fn streaming_scale_equals_whole_record_zero_edges_delayed() {
    let mut rng = common::Rng::new(8);
    let x = rng.normals(600);
    for sampling in [KernelSampling::Point, KernelSampling::PyWavelets] {
        let params = CwtParams {
            wavelet: CMOR,
            scales: ScaleSet::Samples(vec![5.0, 11.3]),
            edge: EdgeMode::Zero,
            sampling,
            ..CwtParams::default()
        };
        let mut plan = CwtPlan::new(&params, 0.005, x.len()).expect("valid");
        let mut whole = vec![Complex64::new(0.0, 0.0); x.len()];
        plan.scale_into(&x, 1, &mut whole).expect("length");
        let mut st = postproc::cwt::CwtStream::new(&params, 0.005, 1).expect("valid");
        let d = st.delay_samples();
        for (n, v) in x.iter().enumerate() {
            let got = st.push(*v);
            if n >= d {
                // Direct sum vs FFT: rounding only, ~1e-16 per tap over ≤ 200 taps of O(1)
                // data with Σ|taps| ≈ 3; 1e-11 absolute leaves a wide margin.
                assert!((got - whole[n - d]).norm() < 1e-11, "{sampling:?} n={n}");
            }
        }
    }
}
