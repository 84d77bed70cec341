//! Benchmarks: one IMM step (4 models, 10 states, 6 measurements), one bank step (same),
//! one fuzzy inference (4 inputs × 3 terms, 20 rules, 201-point output grid).
//!
//! `CARGO_TARGET_DIR=/work/target-fusion cargo bench -p fusion -- --warm-up-time 1 --measurement-time 2`

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use fusion::{
    BankParams, FuzzySystem, Imm, LinearModel, LinguisticVariable, MembershipFunction as Mf,
    ModelBank, Rule, Universe,
};
use nalgebra::DMatrix;

const N: usize = 10;
const M: usize = 6;
const R: usize = 4;

fn models() -> Vec<LinearModel> {
    (0..R)
        .map(|j| {
            // Stable, dense-ish Φ: diagonal decay plus weak coupling, different per model.
            let phi = DMatrix::from_fn(N, N, |a, b| {
                if a == b {
                    0.9 - 0.05 * j as f64
                } else {
                    0.01 * ((a * 7 + b * 3 + j) % 5) as f64 - 0.02
                }
            });
            let h = DMatrix::from_fn(M, N, |a, b| if (a + b) % 3 == 0 { 1.0 } else { 0.1 });
            LinearModel {
                phi,
                h,
                q: DMatrix::identity(N, N) * 0.01,
                r: DMatrix::identity(M, M) * 0.1,
            }
        })
        .collect()
}

fn measurements() -> Vec<Vec<f64>> {
    (0..256)
        .map(|k| {
            (0..M)
                .map(|i| ((k * 13 + i * 7) % 17) as f64 / 17.0 - 0.5)
                .collect()
        })
        .collect()
}

fn bench_imm(c: &mut Criterion) {
    let mut pi = DMatrix::from_element(R, R, 0.02 / (R - 1) as f64);
    pi.fill_diagonal(0.98);
    let mut imm = Imm::new(models(), pi, vec![1.0 / R as f64; R]).expect("valid");
    let zs = measurements();
    let mut k = 0;
    c.bench_function("imm_step_4models_10states_6meas", |b| {
        b.iter(|| {
            k = (k + 1) % zs.len();
            let mu = imm.step(black_box(&zs[k])).expect("finite");
            black_box(mu[0]);
        });
    });
    let mut bank = ModelBank::new(
        models(),
        BankParams {
            window_s: 3.0,
            sample_rate_hz: 100.0,
        },
    )
    .expect("valid");
    c.bench_function("bank_step_4models_10states_6meas", |b| {
        b.iter(|| {
            k = (k + 1) % zs.len();
            black_box(bank.step(black_box(&zs[k])).expect("finite"));
        });
    });
}

fn fuzzy_system() -> FuzzySystem {
    let unit = |points| Universe {
        min: 0.0,
        max: 1.0,
        points,
    };
    let three = [
        (
            "low",
            Mf::LeftShoulder {
                full_until: 0.2,
                zero_from: 0.5,
            },
        ),
        (
            "mid",
            Mf::Gaussian {
                mean: 0.5,
                sigma: 0.15,
            },
        ),
        (
            "high",
            Mf::RightShoulder {
                zero_until: 0.5,
                full_from: 0.8,
            },
        ),
    ];
    let names = ["wavelet", "eigen", "creep", "imm"];
    let inputs = names
        .iter()
        .map(|n| LinguisticVariable::new(n, unit(101), &three))
        .collect();
    let output = LinguisticVariable::new(
        "adhesion",
        unit(201),
        &[
            (
                "very_low",
                Mf::Trapezoidal {
                    a: 0.0,
                    b: 0.0,
                    c: 0.1,
                    d: 0.25,
                },
            ),
            (
                "low",
                Mf::Triangular {
                    a: 0.1,
                    b: 0.3,
                    c: 0.5,
                },
            ),
            (
                "wet",
                Mf::Triangular {
                    a: 0.4,
                    b: 0.6,
                    c: 0.8,
                },
            ),
            (
                "dry",
                Mf::Trapezoidal {
                    a: 0.7,
                    b: 0.85,
                    c: 1.0,
                    d: 1.0,
                },
            ),
        ],
    );
    let terms = ["low", "mid", "high"];
    let outs = ["very_low", "low", "wet", "dry"];
    let rules: Vec<Rule> = (0..20)
        .map(|r| {
            let clauses: Vec<(&str, &str)> = names
                .iter()
                .enumerate()
                .map(|(i, n)| (*n, terms[(r + i * (r / 3 + 1)) % 3]))
                .collect();
            Rule::all(&clauses, "adhesion", outs[r % 4])
        })
        .collect();
    FuzzySystem::new(inputs, output, &rules).expect("valid")
}

fn bench_fuzzy(c: &mut Criterion) {
    let sys = fuzzy_system();
    let mut out = sys.new_output();
    let mut k = 0usize;
    c.bench_function("fuzzy_infer_4inputs_20rules_201grid", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let t = (k % 97) as f64 / 97.0;
            let x = [t, 1.0 - t, 0.5 * t + 0.25, (3.0 * t) % 1.0];
            sys.infer_into(black_box(&x), &mut out).expect("finite");
            black_box(out.crisp);
        });
    });
}

criterion_group!(benches, bench_imm, bench_fuzzy);
criterion_main!(benches);
