#![allow(missing_docs)]
//! CARE solve time (sign function, default options) and expm/ZOH for n = 20, 40, 60.
//!
//! `CARGO_TARGET_DIR=/work/target-estimator cargo bench -p estimator --bench care -- --warm-up-time 1 --measurement-time 2`

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use estimator::{CareOptions, CareProblem, discretise_zoh, solve_care};
use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Seeded random stabilisable/detectable problem with states spread over 1e-4 … 1e3.
fn problem(n: usize) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let m = (n / 4).max(1);
    let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
    let mut rnd = |r: usize, c: usize| DMatrix::from_fn(r, c, |_, _| rng.random_range(-1.0..1.0));
    let a0 = rnd(n, n);
    let b0 = rnd(n, m);
    let c0 = rnd(n, n);
    let q0 = c0.transpose() * &c0 + DMatrix::identity(n, n) * 0.1;
    let d: Vec<f64> = (0..n)
        .map(|i| 10f64.powf(-4.0 + 7.0 * i as f64 / (n - 1) as f64))
        .collect();
    let a = DMatrix::from_fn(n, n, |i, j| d[i] * a0[(i, j)] / d[j]);
    let b = DMatrix::from_fn(n, m, |i, j| d[i] * b0[(i, j)]);
    let q = DMatrix::from_fn(n, n, |i, j| q0[(i, j)] / (d[i] * d[j]));
    (a, b, q, DMatrix::identity(m, m))
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("care_sign");
    group.sample_size(10);
    for n in [20, 40, 60] {
        let (a, b, q, r) = problem(n);
        let opts = CareOptions::default();
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |bch, _| {
            bch.iter(|| {
                let p = CareProblem {
                    a: &a,
                    b: &b,
                    q: &q,
                    r: &r,
                };
                black_box(solve_care(black_box(&p), &opts).expect("benchmark problem solves"))
            });
        });
    }
    group.finish();

    let mut group = c.benchmark_group("zoh");
    for n in [20, 60] {
        let (a, b, _, _) = problem(n);
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |bch, _| {
            bch.iter(|| black_box(discretise_zoh(&a, &b, 0.005).expect("valid input")));
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
