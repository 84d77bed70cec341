//! Comparisons with independent implementations: scipy (Welch), PyWavelets (CWT),
//! scikit-learn (PCA). The values come from `tools/reference/postproc/make_reference.py`
//! (package versions at the top of the generated table).
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas

use approx::assert_relative_eq;
use ndarray::ArrayView2;
use num_complex::Complex64;
use postproc::cwt::{
    CwtParams, CwtPlan, EdgeMode, KernelSampling, Normalisation, ScaleSet, Wavelet,
};
use postproc::pca::{PcaModel, PcaParams, PcaScaling};
use postproc::psd::{Detrend, WelchParams, WelchPlan, WindowKind};

#[allow(dead_code, clippy::excessive_precision, clippy::unreadable_literal)]
mod refv {
    include!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tools/reference/postproc/reference_values.rs"
    ));
}

/// Same formula as `welch_signal` in the generator.
fn welch_signal(n: usize, fs: f64) -> Vec<f64> {
    use std::f64::consts::PI;
    (0..n)
        .map(|k| {
            let t = k as f64 / fs;
            0.7 + (2.0 * PI * 1.3 * t).sin()
                + 0.5 * (2.0 * PI * 7.1 * t + 0.3).cos()
                + 0.2 * (2.0 * PI * (0.5 + 3.0 * t) * t).sin()
                + 0.05 * (2.0 * PI * 41.0 * t * t).sin()
        })
        .collect()
}

/// Same formula as `cwt_signal` in the generator.
fn cwt_signal(n: usize) -> Vec<f64> {
    use std::f64::consts::PI;
    (0..n)
        .map(|k| {
            let k = k as f64;
            (2.0 * PI * k / 23.0).sin()
                + 0.6 * (2.0 * PI * k / 61.0 + 0.4).cos()
                + 0.3 * (-((k - 120.0) / 15.0).powi(2)).exp()
        })
        .collect()
}

fn check_welch(
    segment_s: f64,
    overlap: f64,
    window: WindowKind,
    detrend: Detrend,
    f_ref: &[f64],
    p_ref: &[f64],
) {
    let ts = 1.0 / refv::WELCH_FS_HZ;
    let x = welch_signal(refv::WELCH_N, refv::WELCH_FS_HZ);
    let mut plan = WelchPlan::new(
        &WelchParams {
            segment_s,
            overlap_fraction: overlap,
            window,
            detrend,
        },
        ts,
    )
    .expect("valid Welch parameters");
    let (f, p) = plan.psd(&x).expect("record longer than a segment");
    assert_eq!(f.len(), f_ref.len());
    let peak = p_ref.iter().cloned().fold(0.0, f64::max);
    for k in 0..f.len() {
        // Frequencies are k·fs/L in both: exact up to one rounding.
        assert_relative_eq!(f[k], f_ref[k], epsilon = 1e-12);
        // Same arithmetic up to FFT summation order: 1e-10 of the peak covers the
        // accumulated rounding (~1e-16·L·segments) with a wide margin, while any scaling
        // or window mistake would be off by O(1).
        assert!(
            (p[k] - p_ref[k]).abs() <= 1e-10 * peak,
            "bin {k}: {} vs scipy {}",
            p[k],
            p_ref[k]
        );
    }
}

#[test]
fn welch_matches_scipy_hann_constant_detrend() {
    check_welch(
        1.28,
        0.5,
        WindowKind::Hann,
        Detrend::Constant,
        &refv::WELCH_A_F_HZ,
        &refv::WELCH_A_PSD,
    );
}

#[test]
fn welch_matches_scipy_hamming_odd_segment_no_detrend() {
    // nperseg = 201 (odd: no Nyquist bin), noverlap = ⌊0.25·201⌋ = 50.
    check_welch(
        1.005,
        0.25,
        WindowKind::Hamming,
        Detrend::None,
        &refv::WELCH_B_F_HZ,
        &refv::WELCH_B_PSD,
    );
}

#[test]
fn welch_matches_scipy_boxcar_no_overlap() {
    check_welch(
        0.5,
        0.0,
        WindowKind::Rectangular,
        Detrend::Constant,
        &refv::WELCH_C_F_HZ,
        &refv::WELCH_C_PSD,
    );
}

fn pywt_params(wavelet: Wavelet) -> CwtParams {
    CwtParams {
        wavelet,
        scales: ScaleSet::Samples(refv::CWT_SCALES.to_vec()),
        normalisation: Normalisation::L2,
        edge: EdgeMode::Zero,
        support_half_width: 8.0,
        sampling: KernelSampling::PyWavelets,
    }
}

fn check_cwt(wavelet: Wavelet, re: &[f64], im: Option<&[f64]>, freq: &[f64]) {
    let x = cwt_signal(refv::CWT_N);
    let mut plan = CwtPlan::new(&pywt_params(wavelet), 0.005, refv::CWT_N).expect("valid CWT");
    let w = plan.transform(&x).expect("right length");
    let peak = re.iter().map(|v| v.abs()).fold(0.0, f64::max);
    for (k, (got, want_re)) in w.iter().zip(re).enumerate() {
        let want = Complex64::new(*want_re, im.map_or(0.0, |i| i[k]));
        // Same kernel, FFT instead of numpy's direct convolution: rounding only, ~1e-15
        // relative per tap times a few hundred taps; 1e-11 of the peak leaves a margin.
        assert!(
            (got - want).norm() <= 1e-11 * peak,
            "coefficient {k}: {got} vs pywt {want}"
        );
    }
    for (f, fr) in plan.frequencies_hz().iter().zip(freq) {
        // pywt's centre frequency (0.8125 for morl, C for cmor) is a short decimal: exact
        // up to the division's rounding.
        assert_relative_eq!(*f, *fr, max_relative = 1e-12);
    }
}

#[test]
fn cwt_morlet_reproduces_pywavelets() {
    check_cwt(
        Wavelet::Morlet,
        &refv::CWT_MORL,
        None,
        &refv::CWT_MORL_FREQ_HZ,
    );
}

#[test]
fn cwt_complex_morlet_reproduces_pywavelets() {
    check_cwt(
        Wavelet::ComplexMorlet {
            bandwidth: 1.5,
            centre_frequency: 1.0,
        },
        &refv::CWT_CMOR_RE,
        Some(&refv::CWT_CMOR_IM),
        &refv::CWT_CMOR_FREQ_HZ,
    );
}

/// The documented relation between the default point-sampled transform and PyWavelets:
/// `pywt[i] ≈ W[s, i − ½]`. Evaluate the point-sampled definition directly at half-sample
/// positions and compare with pywt in the interior (away from the zero-padded edges).
#[test]
fn point_sampled_definition_at_half_sample_matches_pywavelets_at_large_scale() {
    let x = cwt_signal(refv::CWT_N);
    let s = refv::CWT_SCALES[2]; // 25 samples
    let k_scale = 2;
    let n = refv::CWT_N;
    let w_half = |i: usize| -> f64 {
        let b = i as f64 - 0.5;
        x.iter()
            .enumerate()
            .map(|(k, v)| {
                let t = (k as f64 - b) / s;
                if t.abs() <= 8.0 {
                    v * (-0.5 * t * t).exp() * (5.0 * t).cos()
                } else {
                    0.0
                }
            })
            .sum::<f64>()
            / s.sqrt()
    };
    let peak = refv::CWT_MORL[k_scale * n..(k_scale + 1) * n]
        .iter()
        .map(|v| v.abs())
        .fold(0.0, f64::max);
    for i in 0..n {
        let got = w_half(i);
        let want = refv::CWT_MORL[k_scale * n + i];
        // pywt's taps are one-sample cell averages of ψ, which attenuate a component at
        // ν cycles/sample by sinc(πν) ≈ 1 − (πν)²/6; at s = 25 the wavelet's band is
        // ν ≈ 0.8125/25 = 0.033, so ≈ 0.2 %; its index flooring on a 4096-point table
        // adds ≲ 16/4096·s⁻¹ relative; 0.6 % of the peak bounds both (0.37 % observed;
        // without the half-sample shift the difference is 10.5 %, so the test is sharp).
        assert!(
            (got - want).abs() <= 0.006 * peak,
            "sample {i}: {got} vs pywt {want}"
        );
    }
}

fn check_pca(scaling: PcaScaling, ev: &[f64], ratio: &[f64], comps: &[f64], scores_head: &[f64]) {
    let p = refv::PCA_P;
    let rec =
        ArrayView2::from_shape((refv::PCA_N, p), &refv::PCA_RECORD).expect("row-major record");
    let model = PcaModel::fit(rec, &PcaParams { scaling }).expect("well-conditioned record");
    // Different algorithms (symmetric eigen vs SVD) on the same 300×4 data: agreement to
    // ~1e-12 relative is rounding; 1e-9 leaves margin for the smallest component.
    for k in 0..p {
        assert_relative_eq!(model.explained_variance[k], ev[k], max_relative = 1e-9);
        assert_relative_eq!(
            model.explained_variance_ratio[k],
            ratio[k],
            max_relative = 1e-9
        );
        for i in 0..p {
            // sklearn stores components as rows; ours are columns.
            assert_relative_eq!(model.loadings[(i, k)], comps[k * p + i], epsilon = 1e-9);
        }
    }
    let scores = model.scores(rec).expect("same channels");
    for r in 0..5 {
        for k in 0..p {
            assert_relative_eq!(scores[(r, k)], scores_head[r * p + k], epsilon = 1e-9);
        }
    }
}

#[test]
fn pca_matches_scikit_learn_centred() {
    check_pca(
        PcaScaling::Centred,
        &refv::PCA_CENTRED_EXPLAINED_VARIANCE,
        &refv::PCA_CENTRED_RATIO,
        &refv::PCA_CENTRED_COMPONENTS,
        &refv::PCA_CENTRED_SCORES_HEAD,
    );
}

#[test]
fn pca_matches_scikit_learn_standardised() {
    check_pca(
        PcaScaling::Standardised,
        &refv::PCA_STD_EXPLAINED_VARIANCE,
        &refv::PCA_STD_RATIO,
        &refv::PCA_STD_COMPONENTS,
        &refv::PCA_STD_SCORES_HEAD,
    );
}
