//! Throughput of every method on a 60 s, 200 Hz, 8-channel record (96 000 samples).
//!
//! `CARGO_TARGET_DIR=/work/target-postproc cargo bench -p postproc --bench postproc -- --warm-up-time 1 --measurement-time 2`
//! Criterion reports elements/s = samples per second over all 8 channels.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ndarray::Array2;
use num_complex::Complex64;
use postproc::ar::{ArIdentifier, ArParams};
use postproc::cwt::{CwtParams, CwtPlan, WaveletVariance, WaveletVarianceParams};
use postproc::metrics::{moving_r_squared_into, sprague_geers};
use postproc::moving::{MovingStats, MovingStatsParams};
use postproc::pca::{PcaModel, PcaParams};
use postproc::psd::{WelchParams, WelchPlan};
use postproc::traction::{
    LateralInputs, LateralSeries, TractionIdentifier, TractionParams, YawInputs, YawSeries,
};
use std::hint::black_box;

const TS: f64 = 0.005;
const N: usize = 12_000;
const CH: usize = 8;

fn channels() -> Vec<Vec<f64>> {
    let mut state = 0x1234_5678_u64;
    (0..CH)
        .map(|c| {
            (0..N)
                .map(|k| {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    let noise = ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
                    let t = k as f64 * TS;
                    (2.0 * std::f64::consts::PI * (0.8 + 0.1 * c as f64) * t).sin() + 0.3 * noise
                })
                .collect()
        })
        .collect()
}

fn benches(c: &mut Criterion) {
    let x = channels();
    let mut g = c.benchmark_group("postproc_60s_200Hz_8ch");
    g.throughput(Throughput::Elements((N * CH) as u64));

    let mut welch = WelchPlan::new(&WelchParams::default(), TS).expect("valid");
    let mut psd = vec![0.0; welch.n_bins()];
    g.bench_function("welch_psd_10s_segments", |b| {
        b.iter(|| {
            for ch in &x {
                welch.psd_into(black_box(ch), &mut psd).expect("ok");
            }
        })
    });

    let mut cwt = CwtPlan::new(&CwtParams::default(), TS, N).expect("valid");
    let mut out = vec![Complex64::new(0.0, 0.0); N * cwt.n_scales()];
    g.bench_function("cwt_morlet_20_scales", |b| {
        b.iter(|| {
            for ch in &x {
                cwt.transform_into(black_box(ch), &mut out).expect("ok");
            }
        })
    });

    let mut wv = WaveletVariance::new(&WaveletVarianceParams::default(), TS, N).expect("valid");
    let (mut coef, mut var) = (vec![0.0; N], vec![0.0; N]);
    g.bench_function("wavelet_variance_scale16_3s", |b| {
        b.iter(|| {
            for ch in &x {
                wv.process_into(black_box(ch), &mut coef, &mut var)
                    .expect("ok");
            }
        })
    });

    let mut ms = MovingStats::new(&MovingStatsParams::default(), TS).expect("valid");
    let (mut mean, mut mvar) = (vec![0.0; N], vec![0.0; N]);
    g.bench_function("moving_mean_variance_3s", |b| {
        b.iter(|| {
            for ch in &x {
                ms.process_into(black_box(ch), &mut mean, &mut mvar)
                    .expect("ok");
            }
        })
    });

    let mut ar = ArIdentifier::new(&ArParams::default(), TS).expect("valid");
    let (mut re, mut avg) = (vec![0.0; N], vec![0.0; N]);
    g.bench_function("ar1_moving_5s_avg_2s", |b| {
        b.iter(|| {
            for ch in &x {
                ar.process_into(black_box(ch), &mut re, &mut avg, None)
                    .expect("ok");
            }
        })
    });

    let mut tr =
        TractionIdentifier::new(&TractionParams::new(40.0, 0.15, 0.457, 0.75), TS).expect("valid");
    let mut lat = LateralSeries::zeros(N);
    let mut yaw = YawSeries::zeros(N);
    // 4 wheelsets × (lateral + yaw) fits = 8 channel-fits per iteration.
    g.bench_function("traction_lateral_and_yaw_5s_4_wheelsets", |b| {
        b.iter(|| {
            for w in 0..4 {
                let (a, bb) = (&x[2 * w], &x[2 * w + 1]);
                tr.lateral_into(
                    &LateralInputs {
                        lateral_force_n: a,
                        lateral_velocity_mps: bb,
                        yaw_angle_rad: &x[(2 * w + 2) % CH],
                    },
                    &mut lat,
                )
                .expect("ok");
                tr.yaw_into(
                    &YawInputs {
                        yaw_torque_nm: bb,
                        yaw_rate_radps: a,
                        lateral_displacement_m: &x[(2 * w + 3) % CH],
                        irregularity_m: &x[(2 * w + 4) % CH],
                    },
                    &mut yaw,
                )
                .expect("ok");
            }
        })
    });

    let mut r2 = vec![0.0; N];
    g.bench_function("moving_r2_5s_and_sprague_geers", |b| {
        b.iter(|| {
            for i in 0..CH {
                let (m, cc) = (&x[i], &x[(i + 1) % CH]);
                moving_r_squared_into(m, cc, 5.0, TS, &mut r2).expect("ok");
                black_box(sprague_geers(m, cc).expect("ok"));
            }
        })
    });

    let rec = Array2::from_shape_fn((N, CH), |(i, j)| x[j][i]);
    let mut scores = Array2::zeros((N, CH));
    g.bench_function("pca_fit_and_scores", |b| {
        b.iter(|| {
            let m = PcaModel::fit(black_box(rec.view()), &PcaParams::default()).expect("ok");
            m.scores_into(rec.view(), scores.view_mut()).expect("ok");
        })
    });
    g.finish();

    // Direct FIR per sample: O(kernel length) = 5 700 taps for the 16th scale; slow, so
    // fewer samples.
    let mut g = c.benchmark_group("postproc_60s_200Hz_8ch_streaming");
    g.throughput(Throughput::Elements((N * CH) as u64));
    g.sample_size(10);
    let mut st = postproc::cwt::CwtStream::new(&CwtParams::default(), TS, 15).expect("valid");
    g.bench_function("cwt_stream_scale16_per_sample", |b| {
        b.iter(|| {
            for ch in &x {
                st.reset();
                for v in ch {
                    black_box(st.push(*v));
                }
            }
        })
    });
    g.finish();
}

criterion_group!(postproc_benches, benches);
criterion_main!(postproc_benches);
