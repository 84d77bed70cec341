//! IMM: hand-computed two-model case, convergence, probability invariants, naive control.

#![allow(clippy::unwrap_used)]

use approx::assert_abs_diff_eq;
use fusion::{FusionError, Imm, LinearModel};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

use crate::common;
use common::{Normal, scalar, simulate};

#[test]
fn two_model_scalar_hand_computed() {
    // Model 1: x' = x (Q = 0), model 2: x' = x + w (Q = 1); both z = x + v, R = 1.
    // Π = [[0.9, 0.1], [0.2, 0.8]], μ = [0.5, 0.5], x = 0, P = 1 for both.
    let models = vec![scalar(1.0, 0.0, 1.0), scalar(1.0, 1.0, 1.0)];
    let pi = DMatrix::from_row_slice(2, 2, &[0.9, 0.1, 0.2, 0.8]);
    let mut imm = Imm::new(models, pi, vec![0.5, 0.5]).expect("valid");

    // Step 1, z = 1.
    // c̄1 = 0.9·0.5 + 0.2·0.5 = 0.55, c̄2 = 0.1·0.5 + 0.8·0.5 = 0.45. Both models start at
    // x = 0, P = 1, so the mixed conditions are x0 = 0, P0 = 1.
    // Model 1: P⁻ = 1, S = 2, ν = 1, Λ1 = e^{−1/4}/√(4π) = 0.7788008/3.5449077 = 0.2196956;
    //          K = 1/2, x = 0.5, P = 0.5.
    // Model 2: P⁻ = 2, S = 3, ν = 1, Λ2 = e^{−1/6}/√(6π) = 0.8464817/4.3416075 = 0.1949697;
    //          K = 2/3, x = 2/3, P = 2/3.
    // μ1 = 0.55·0.2196956 / (0.55·0.2196956 + 0.45·0.1949697)
    //    = 0.1208326 / (0.1208326 + 0.0877364) = 0.5793413, μ2 = 0.4206587.
    let mu = imm.step(&[1.0]).expect("finite").to_vec();
    // The hand values carry 7 significant digits: tolerance 5e-7.
    assert_abs_diff_eq!(mu[0], 0.579_341_3, epsilon = 5e-7);
    assert_abs_diff_eq!(mu[1], 0.420_658_7, epsilon = 5e-7);
    // Combined x = 0.5793413·0.5 + 0.4206587·(2/3) = 0.2896706 + 0.2804391 = 0.5701098.
    assert_abs_diff_eq!(imm.combined_state()[0], 0.570_109_8, epsilon = 5e-7);

    // Step 2, z = 2.
    // c̄1 = 0.9·0.5793413 + 0.2·0.4206587 = 0.5214072 + 0.0841317 = 0.6055389,
    // c̄2 = 0.1·0.5793413 + 0.8·0.4206587 = 0.0579341 + 0.3365270 = 0.3944611.
    // μ_{1|1} = 0.5214072/0.6055389 = 0.8610630, μ_{2|1} = 0.1389370,
    // μ_{1|2} = 0.0579341/0.3944611 = 0.1468691, μ_{2|2} = 0.8531309.
    // x0_1 = 0.8610630·0.5 + 0.1389370·0.6666667 = 0.5231562,
    // P0_1 = 0.8610630·(0.5 + 0.0231562²) + 0.1389370·(0.6666667 + 0.1435105²) = 0.5264793,
    // x0_2 = 0.1468691·0.5 + 0.8531309·0.6666667 = 0.6421885,
    // P0_2 = 0.1468691·(0.5 + 0.1421885²) + 0.8531309·(0.6666667 + 0.0244782²) = 0.6456690.
    // Model 1: S = P0_1 + 1 = 1.5264793, ν = 2 − 0.5231562 = 1.4768438,
    //          Λ1 = exp(−½·1.4768438²/1.5264793)/√(2π·1.5264793) = 0.1580519.
    // Model 2: S = P0_2 + 1 + 1 = 2.6456690, ν = 2 − 0.6421885 = 1.3578115,
    //          Λ2 = exp(−½·1.3578115²/2.6456690)/√(2π·2.6456690) = 0.1731099.
    // μ1 = 0.6055389·0.1580519 / (0.6055389·0.1580519 + 0.3944611·0.1731099)
    //    = 0.0957066 / (0.0957066 + 0.0682851) = 0.5836063, μ2 = 0.4163937.
    let mu = imm.step(&[2.0]).expect("finite").to_vec();
    assert_abs_diff_eq!(mu[0], 0.583_606_3, epsilon = 5e-7);
    assert_abs_diff_eq!(mu[1], 0.416_393_7, epsilon = 5e-7);
    // Posteriors: x1 = 0.5231562 + (0.5264793/1.5264793)·1.4768438 = 1.0325163,
    // x2 = 0.6421885 + (1.6456690/2.6456690)·1.3578115 = 1.4867795;
    // combined = 0.5836063·1.0325163 + 0.4163937·1.4867795 = 1.2216686.
    assert_abs_diff_eq!(imm.combined_state()[0], 1.221_668_6, epsilon = 5e-7);
}

#[test]
fn converges_to_the_true_model() {
    // Two AR(1) models, poles 0.9 and 0.2, process noise 1, measurement noise 0.01: the
    // one-step predictions differ by 0.7·x (x has std ≈ 2.3 under the 0.9 model, ≈ 1 under
    // the 0.2 model), a clear but not trivial signal. Data simulated from the 0.9 model.
    let models = vec![scalar(0.9, 1.0, 0.01), scalar(0.2, 1.0, 0.01)];
    let data = simulate(&models[0], 600, 7);
    let pi = DMatrix::from_row_slice(2, 2, &[0.98, 0.02, 0.02, 0.98]);
    let mut imm = Imm::new(models, pi, vec![0.5, 0.5]).expect("valid");
    let mut late = 0.0;
    for (k, z) in data.iter().enumerate() {
        let mu = imm.step(z).expect("finite");
        if k >= 300 {
            late += mu[0];
        }
    }
    let mean = late / 300.0;
    // With a 2 % switching prior the probability cannot exceed ~0.98 for long, and single
    // ambiguous samples (x near 0, where both models predict alike) pull it down; this seed
    // gives 0.918. A mean above 0.85 over the second half is a clear win: a filter that
    // could not tell the models apart would sit near 0.5.
    assert!(mean > 0.85, "mean μ(true) over the last 300 steps = {mean}");
}

#[test]
fn transition_and_probabilities_are_validated() {
    let models = || vec![scalar(1.0, 0.1, 1.0), scalar(0.5, 0.1, 1.0)];
    let bad_sum = DMatrix::from_row_slice(2, 2, &[0.9, 0.1, 0.2, 0.7]);
    assert!(matches!(
        Imm::new(models(), bad_sum, vec![0.5, 0.5]),
        Err(FusionError::NotRowStochastic { row: 1, .. })
    ));
    let negative = DMatrix::from_row_slice(2, 2, &[1.1, -0.1, 0.2, 0.8]);
    assert!(matches!(
        Imm::new(models(), negative, vec![0.5, 0.5]),
        Err(FusionError::NotRowStochastic { row: 0, .. })
    ));
    // A row off by 1e-11 (more than the 1e-12 tolerance) is rejected.
    let off = DMatrix::from_row_slice(2, 2, &[0.9, 0.1 + 1e-11, 0.2, 0.8]);
    assert!(Imm::new(models(), off, vec![0.5, 0.5]).is_err());
    let ok = DMatrix::from_row_slice(2, 2, &[0.9, 0.1, 0.2, 0.8]);
    assert!(matches!(
        Imm::new(models(), ok.clone(), vec![0.6, 0.5]),
        Err(FusionError::InvalidProbabilities { .. })
    ));
    assert!(matches!(
        Imm::new(vec![], DMatrix::zeros(0, 0), vec![]),
        Err(FusionError::NoModels)
    ));
    let mut imm = Imm::new(models(), ok, vec![0.5, 0.5]).expect("valid");
    assert!(matches!(
        imm.step(&[f64::NAN]),
        Err(FusionError::NonFiniteInput { .. })
    ));
    assert!(matches!(
        imm.step(&[1.0, 2.0]),
        Err(FusionError::DimensionMismatch { .. })
    ));
    assert_eq!(imm.mode_probabilities(), &[0.5, 0.5]);
}

/// Direct IMM with owned nalgebra arithmetic, explicit inverses and linear-domain
/// likelihoods: the textbook algorithm line by line.
fn naive_imm(
    models: &[LinearModel],
    pi: &DMatrix<f64>,
    mu0: &[f64],
    data: &[Vec<f64>],
) -> Vec<(Vec<f64>, DVector<f64>)> {
    let r = models.len();
    let n = models[0].state_dim();
    let mut mu = mu0.to_vec();
    let mut xs = vec![DVector::<f64>::zeros(n); r];
    let mut ps = vec![DMatrix::<f64>::identity(n, n); r];
    let mut out = Vec::new();
    for z in data {
        let z = DVector::from_column_slice(z);
        let cbar: Vec<f64> = (0..r)
            .map(|j| (0..r).map(|i| pi[(i, j)] * mu[i]).sum())
            .collect();
        let mut x0 = Vec::new();
        let mut p0 = Vec::new();
        for j in 0..r {
            let w: Vec<f64> = (0..r).map(|i| pi[(i, j)] * mu[i] / cbar[j]).collect();
            let xm = (0..r).fold(DVector::zeros(n), |a, i| a + &xs[i] * w[i]);
            let pm = (0..r).fold(DMatrix::zeros(n, n), |a, i| {
                let d = &xs[i] - &xm;
                a + (&ps[i] + &d * d.transpose()) * w[i]
            });
            x0.push(xm);
            p0.push(pm);
        }
        let mut lik = vec![0.0; r];
        for (j, md) in models.iter().enumerate() {
            let xp = &md.phi * &x0[j];
            let pp = &md.phi * &p0[j] * md.phi.transpose() + &md.q;
            let s = &md.h * &pp * md.h.transpose() + &md.r;
            let si = s.clone().try_inverse().expect("S invertible");
            let k = &pp * md.h.transpose() * &si;
            let nu = &z - &md.h * &xp;
            xs[j] = &xp + &k * &nu;
            ps[j] = (DMatrix::identity(n, n) - &k * &md.h) * &pp;
            let e = (nu.transpose() * &si * &nu)[(0, 0)];
            let m = z.len() as f64;
            lik[j] =
                (-0.5 * e).exp() / ((2.0 * std::f64::consts::PI).powf(m) * s.determinant()).sqrt();
        }
        let tot: f64 = (0..r).map(|j| lik[j] * cbar[j]).sum();
        mu = (0..r).map(|j| lik[j] * cbar[j] / tot).collect();
        let x = (0..r).fold(DVector::zeros(n), |a, j| a + &xs[j] * mu[j]);
        out.push((mu.clone(), x));
    }
    out
}

#[test]
fn matches_naive_imm_two_states_three_models() {
    let mk = |f: f64, q: f64| common::oscillator(f, 0.02, q, 0.05);
    let models = vec![mk(1.0, 0.01), mk(1.5, 0.02), mk(2.0, 0.01)];
    let data = simulate(&models[1], 200, 11);
    let pi = DMatrix::from_row_slice(3, 3, &[0.9, 0.05, 0.05, 0.1, 0.8, 0.1, 0.0, 0.3, 0.7]);
    let mu0 = vec![0.2, 0.3, 0.5];
    let want = naive_imm(&models, &pi, &mu0, &data);
    let mut imm = Imm::new(models, pi, mu0).expect("valid");
    for (z, (mu_w, x_w)) in data.iter().zip(&want) {
        let mu = imm.step(z).expect("finite").to_vec();
        // Joseph vs. short covariance form, Cholesky vs. explicit inverse, log vs. linear
        // likelihoods: equal in exact arithmetic, they differ by rounding that the stable
        // filter does not amplify; 1e-9 is ~1e6 ulps of O(1) numbers after 200 steps.
        for (a, b) in mu.iter().zip(mu_w) {
            assert_abs_diff_eq!(*a, *b, epsilon = 1e-9);
        }
        for (a, b) in imm.combined_state().iter().zip(x_w.iter()) {
            assert_abs_diff_eq!(*a, *b, epsilon = 1e-9);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn probabilities_stay_a_distribution(
        seed in 0u64..1000,
        stay in 0.0f64..=1.0,
        scale in prop::sample::select(vec![1e-3, 1.0, 1e3, 1e6]),
        steps in 1usize..40,
    ) {
        let models = vec![scalar(1.0, 0.0, 1.0), scalar(0.5, 1.0, 0.1), scalar(-0.9, 0.1, 2.0)];
        let leave = (1.0 - stay) / 2.0;
        let pi = DMatrix::from_row_slice(3, 3, &[
            stay, leave, 1.0 - stay - leave,
            leave, stay, 1.0 - stay - leave,
            leave, 1.0 - stay - leave, stay,
        ]);
        let mut imm = Imm::new(models, pi, vec![1.0, 0.0, 0.0]).expect("valid");
        let mut noise = Normal::new(seed);
        for _ in 0..steps {
            let mu = imm.step(&[scale * noise.sample()]).expect("finite");
            let s: f64 = mu.iter().sum();
            // Normalisation divides by the sum: only a few ulps of error remain.
            prop_assert!((s - 1.0).abs() < 1e-12, "sum = {}", s);
            prop_assert!(mu.iter().all(|p| (0.0..=1.0).contains(p)), "{:?}", mu);
        }
    }
}
