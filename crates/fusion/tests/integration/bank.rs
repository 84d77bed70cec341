//! Multiple-model bank: picks the true model; window and tie rules.

#![allow(clippy::unwrap_used)]

use fusion::{BankParams, FusionError, ModelBank};

use crate::common;
use common::{oscillator, scalar, simulate};

#[test]
fn picks_the_true_model_on_clean_data() {
    // Three damped oscillators (1, 1.5, 2 Hz at 50 Hz), precise position measurement
    // (R = 1e-6 against Q = 1e-2: "clean" data). For each truth in turn, once the 2 s
    // window has filled, the bank must pick it at every sample.
    let dt = 0.02;
    let models = || {
        vec![
            oscillator(1.0, dt, 0.01, 1e-6),
            oscillator(1.5, dt, 0.01, 1e-6),
            oscillator(2.0, dt, 0.01, 1e-6),
        ]
    };
    let params = BankParams {
        window_s: 2.0,
        sample_rate_hz: 1.0 / dt,
    };
    for truth in 0..3 {
        let data = simulate(&models()[truth], 500, 100 + truth as u64);
        let mut bank = ModelBank::new(models(), params).expect("valid");
        assert_eq!(bank.window_samples(), 100);
        for (k, z) in data.iter().enumerate() {
            let chosen = bank.step(z).expect("finite");
            if k >= 100 {
                assert_eq!(
                    chosen,
                    truth,
                    "truth {truth}, sample {k}: {:?}",
                    bank.window_energies()
                );
            }
        }
    }
}

#[test]
fn ties_go_to_the_lowest_index() {
    // Identical models give identical energies: the tie rule picks model 0.
    let models = vec![scalar(0.5, 1.0, 1.0), scalar(0.5, 1.0, 1.0)];
    let mut bank = ModelBank::new(
        models,
        BankParams {
            window_s: 1.0,
            sample_rate_hz: 10.0,
        },
    )
    .expect("valid");
    for z in simulate(&scalar(0.5, 1.0, 1.0), 30, 3) {
        assert_eq!(bank.step(&z).expect("finite"), 0);
    }
}

#[test]
fn window_sums_match_direct_sums() {
    // Control for the running window sum: keep every energy and sum the last N directly.
    let models = vec![scalar(0.9, 1.0, 0.1), scalar(0.2, 1.0, 0.1)];
    let data = simulate(&models[0], 57, 5);
    let params = BankParams {
        window_s: 0.7,
        sample_rate_hz: 10.0,
    };
    let mut bank = ModelBank::new(models.clone(), params).expect("valid");
    let mut single: Vec<ModelBank> = models
        .iter()
        .map(|m| {
            ModelBank::new(
                vec![m.clone()],
                BankParams {
                    window_s: 0.1,
                    sample_rate_hz: 10.0,
                },
            )
            .expect("valid")
        })
        .collect();
    let mut history: Vec<[f64; 2]> = Vec::new();
    for z in &data {
        bank.step(z).expect("finite");
        let mut e = [0.0; 2];
        for (j, b) in single.iter_mut().enumerate() {
            b.step(z).expect("finite");
            e[j] = b.window_energies()[0]; // window of 1 sample = this step's energy
        }
        history.push(e);
        let start = history.len().saturating_sub(7);
        for j in 0..2 {
            let direct: f64 = history[start..].iter().map(|h| h[j]).sum();
            // Running add/subtract vs. fresh sum of ≤ 7 terms O(1–10): rounding only.
            approx::assert_abs_diff_eq!(bank.window_energies()[j], direct, epsilon = 1e-10);
        }
    }
}

#[test]
fn invalid_window_is_rejected() {
    let err = ModelBank::new(
        vec![scalar(0.5, 1.0, 1.0)],
        BankParams {
            window_s: 0.01,
            sample_rate_hz: 10.0,
        },
    )
    .unwrap_err();
    assert!(matches!(err, FusionError::InvalidWindow { samples: 0, .. }));
    assert!(
        ModelBank::new(
            vec![scalar(0.5, 1.0, 1.0)],
            BankParams {
                window_s: f64::NAN,
                sample_rate_hz: 10.0,
            },
        )
        .is_err()
    );
}
