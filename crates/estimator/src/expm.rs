//! Matrix exponential and exact discretisation of linear time-invariant models.
//!
//! # Matrix exponential
//!
//! [`expm`] is the scaling-and-squaring algorithm of Higham (2005) with Padé approximants
//! of degree 3, 5, 7, 9 or 13 chosen from the 1-norm of `A` (thresholds θ_m of Higham's
//! Table 2.3, which bound the backward error by the unit roundoff 2⁻⁵³): for
//! `‖A‖₁ > θ₁₃`, `A` is divided by `2^s` with `s = ⌈log₂(‖A‖₁/θ₁₃)⌉`, the degree-13
//! approximant `r₁₃(A/2^s) = (V − U)⁻¹(V + U)` is formed, and the result is squared `s`
//! times. (Higham's later refinement of `s` by norm estimates of powers of `A`,
//! Al-Mohy & Higham 2009, is not implemented: for strongly non-normal matrices this can
//! over-scale and lose a few digits.)
//!
//! # Discretisation (sample interval `Ts` \[s\])
//!
//! * Zero-order hold, `ẋ = Ax + Bu` with `u` constant over each interval:
//!   `Φ = e^{A Ts}`, `Γ = ∫₀^{Ts} e^{Aτ} dτ B`, both read from
//!   `exp([A, B; 0, 0] Ts) = [Φ, Γ; 0, I]` ([`discretise_zoh`]).
//! * Process noise `ẋ = Ax + Gw`, `w` white with intensity `Q`: the discrete covariance
//!   `Q_d = ∫₀^{Ts} e^{Aτ} GQGᵀ e^{Aᵀτ} dτ` by Van Loan (1978):
//!   `exp([−A, GQGᵀ; 0, Aᵀ] Ts) = [·, F₁₂; 0, F₂₂]`, `Φ = F₂₂ᵀ`, `Q_d = Φ F₁₂`
//!   ([`discrete_process_noise`]).
//!
//! # Matrix logarithm
//!
//! [`logm`] (principal logarithm, used to turn a sampled autocovariance into a drift
//! matrix, [`crate::prior`]) is the inverse scaling-and-squaring method (Kenney & Laub
//! 1989; Higham, *Functions of Matrices*, 2008, §11.5): square roots by the
//! Denman–Beavers iteration until `‖X − I‖₁ ≤ 1/4`, then the series
//! `log(I + E) = Σ (−1)^{j+1} E^j / j` to convergence, times `2^k`. Defined when no
//! eigenvalue lies on the closed negative real axis.
//!
//! These are design-time routines (they allocate); the per-sample filter uses the
//! matrices they return.

use nalgebra::DMatrix;

use crate::error::EstimatorError;
use crate::validate;

/// Padé coefficients of degree 3, `b_j ∝ (2m−j)! / (j! (m−j)!)` (Higham 2005, §2), `b_m = 1`.
const B3: [f64; 4] = [120.0, 60.0, 12.0, 1.0];
/// Padé coefficients for degree 5.
const B5: [f64; 6] = [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0];
/// Padé coefficients for degree 7.
const B7: [f64; 8] = [
    17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0,
];
/// Padé coefficients for degree 9.
const B9: [f64; 10] = [
    17643225600.0,
    8821612800.0,
    2075673600.0,
    302702400.0,
    30270240.0,
    2162160.0,
    110880.0,
    3960.0,
    90.0,
    1.0,
];
/// Padé coefficients for degree 13.
const B13: [f64; 14] = [
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
];

/// θ_m of Higham (2005), Table 2.3, for m = 3, 5, 7, 9, 13.
const THETA: [(usize, f64); 5] = [
    (3, 1.495585217958292e-2),
    (5, 2.539_398_330_063_23e-1),
    (7, 9.504178996162932e-1),
    (9, 2.097847961257068e0),
    (13, 5.371920351148152e0),
];

/// Padé coefficients of degree `m` (one of 3, 5, 7, 9, 13), for tests and documentation.
#[must_use]
pub fn pade_coefficients(m: usize) -> Option<&'static [f64]> {
    match m {
        3 => Some(&B3),
        5 => Some(&B5),
        7 => Some(&B7),
        9 => Some(&B9),
        13 => Some(&B13),
        _ => None,
    }
}

/// Matrix exponential `e^A` (scaling and squaring, Padé; see the module docs).
///
/// # Errors
///
/// [`EstimatorError::EmptyMatrix`], [`EstimatorError::DimensionMismatch`] (not square),
/// [`EstimatorError::NonFinite`], or [`EstimatorError::SingularPadeDenominator`].
pub fn expm(a: &DMatrix<f64>) -> Result<DMatrix<f64>, EstimatorError> {
    validate::square(a, "A")?;
    validate::finite(a, "A")?;
    expm_unchecked(a)
}

/// Principal matrix logarithm `log A` (inverse scaling and squaring; module docs).
///
/// # Errors
///
/// [`EstimatorError::EmptyMatrix`], [`EstimatorError::DimensionMismatch`] (not square),
/// [`EstimatorError::NonFinite`], or [`EstimatorError::LogarithmUndefined`] when the
/// square-root iteration fails (a singular matrix, or an eigenvalue on or near the
/// negative real axis, where no real principal logarithm exists).
pub fn logm(a: &DMatrix<f64>) -> Result<DMatrix<f64>, EstimatorError> {
    let n = validate::square(a, "A")?;
    validate::finite(a, "A")?;
    let ident = DMatrix::<f64>::identity(n, n);
    let mut x = a.clone();
    let mut k = 0_i32;
    // Each square root halves the eigenvalues' arguments and takes their moduli to the
    // power 1/2; 64 roots reach ‖X − I‖ ≤ 1/4 for any moduli in f64's range.
    while validate::norm1(&(&x - &ident)) > 0.25 {
        if k >= 64 {
            return Err(EstimatorError::LogarithmUndefined {
                reason: "64 square roots did not bring the matrix near the identity",
            });
        }
        x = sqrtm_denman_beavers(&x)?;
        k += 1;
    }
    let e = &x - &ident;
    let mut term = e.clone();
    let mut sum = DMatrix::<f64>::zeros(n, n);
    // ‖E‖₁ ≤ 1/4: term j is bounded by 4^{−j}/j; 60 terms are far past f64 resolution.
    for j in 1..=60 {
        let sign = if j % 2 == 1 { 1.0 } else { -1.0 };
        let add = &term * (sign / f64::from(j));
        let small = validate::norm1(&add) <= f64::EPSILON * validate::norm1(&sum) * 0.1;
        sum += add;
        if small {
            break;
        }
        term = &term * &e;
    }
    Ok(sum * 2f64.powi(k))
}

/// Principal square root by the Denman–Beavers iteration `Y ← (Y + Z⁻¹)/2`,
/// `Z ← (Z + Y⁻¹)/2` (Y → A^{1/2}, Z → A^{−1/2}; quadratic convergence).
fn sqrtm_denman_beavers(a: &DMatrix<f64>) -> Result<DMatrix<f64>, EstimatorError> {
    let n = a.nrows();
    let mut y = a.clone();
    let mut z = DMatrix::<f64>::identity(n, n);
    let mut prev_step = f64::INFINITY;
    for _ in 0..100 {
        let (Some(yi), Some(zi)) = (y.clone().try_inverse(), z.clone().try_inverse()) else {
            return Err(EstimatorError::LogarithmUndefined {
                reason: "the square-root iteration met a singular matrix",
            });
        };
        let y_next = (&y + &zi) * 0.5;
        let z_next = (&z + &yi) * 0.5;
        let step = validate::norm1(&(&y_next - &y));
        y = y_next;
        z = z_next;
        if !step.is_finite() {
            break;
        }
        let size = validate::norm1(&y);
        // Converged, or stagnating at rounding level (the update stopped shrinking once
        // already tiny: the iteration cannot resolve the root any better in f64).
        if step <= 1e-15 * size || (step <= 1e-9 * size && step >= prev_step) {
            return Ok(y);
        }
        prev_step = step;
    }
    Err(EstimatorError::LogarithmUndefined {
        reason: "the square-root iteration did not converge (eigenvalue on or near the negative real axis?)",
    })
}

fn expm_unchecked(a: &DMatrix<f64>) -> Result<DMatrix<f64>, EstimatorError> {
    let n = a.nrows();
    let norm = validate::norm1(a);
    let ident = DMatrix::<f64>::identity(n, n);
    for &(m, theta) in &THETA[..4] {
        if norm <= theta {
            let (u, v) = pade_low(a, m, &ident);
            return pade_solve(&u, &v);
        }
    }
    let theta13 = THETA[4].1;
    let s = if norm > theta13 {
        (norm / theta13).log2().ceil().max(0.0) as i32
    } else {
        0
    };
    let a_s = a * 2.0_f64.powi(-s);
    let (u, v) = pade13(&a_s, &ident);
    let mut r = pade_solve(&u, &v)?;
    for _ in 0..s {
        r = &r * &r;
    }
    Ok(r)
}

/// `U` and `V` of the degree-m approximant, m ∈ {3, 5, 7, 9}.
fn pade_low(a: &DMatrix<f64>, m: usize, ident: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let b: &[f64] = match m {
        3 => &B3,
        5 => &B5,
        7 => &B7,
        _ => &B9,
    };
    let a2 = a * a;
    // Even powers A⁰, A², A⁴, … up to A^{m−1}.
    let mut powers = vec![ident.clone(), a2.clone()];
    while powers.len() < m.div_ceil(2) {
        let next = powers[powers.len() - 1].clone() * &a2;
        powers.push(next);
    }
    let mut u_inner = DMatrix::<f64>::zeros(a.nrows(), a.ncols());
    let mut v = DMatrix::<f64>::zeros(a.nrows(), a.ncols());
    for (k, p) in powers.iter().enumerate() {
        u_inner += p * b[2 * k + 1];
        v += p * b[2 * k];
    }
    (a * u_inner, v)
}

/// `U` and `V` of the degree-13 approximant (Higham 2005, §2: six matrix products).
fn pade13(a: &DMatrix<f64>, ident: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let b = &B13;
    let a2 = a * a;
    let a4 = &a2 * &a2;
    let a6 = &a4 * &a2;
    let u_hi = &a6 * (&a6 * b[13] + &a4 * b[11] + &a2 * b[9]);
    let u = a * (u_hi + &a6 * b[7] + &a4 * b[5] + &a2 * b[3] + ident * b[1]);
    let v_hi = &a6 * (&a6 * b[12] + &a4 * b[10] + &a2 * b[8]);
    let v = v_hi + &a6 * b[6] + &a4 * b[4] + &a2 * b[2] + ident * b[0];
    (u, v)
}

/// `(V − U)⁻¹ (V + U)`.
fn pade_solve(u: &DMatrix<f64>, v: &DMatrix<f64>) -> Result<DMatrix<f64>, EstimatorError> {
    let den = v - u;
    let num = v + u;
    let r = den
        .lu()
        .solve(&num)
        .ok_or(EstimatorError::SingularPadeDenominator)?;
    if r.iter().all(|x| x.is_finite()) {
        Ok(r)
    } else {
        Err(EstimatorError::SingularPadeDenominator)
    }
}

/// Exact zero-order-hold discretisation `x[k+1] = Φ x[k] + Γ u[k]`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ZohModel {
    /// State transition `Φ = e^{A Ts}` (n × n).
    pub phi: DMatrix<f64>,
    /// Input matrix `Γ = ∫₀^{Ts} e^{Aτ} dτ B` (n × m).
    pub gamma: DMatrix<f64>,
    /// Sample interval \[s\].
    pub ts_s: f64,
}

/// Discrete process noise by Van Loan's method.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct DiscreteNoise {
    /// State transition `Φ = e^{A Ts}` (n × n).
    pub phi: DMatrix<f64>,
    /// Discrete covariance `Q_d = ∫₀^{Ts} e^{Aτ} GQGᵀ e^{Aᵀτ} dτ` (n × n, symmetric),
    /// in (state unit)².
    pub qd: DMatrix<f64>,
    /// Sample interval \[s\].
    pub ts_s: f64,
}

fn check_ts(ts_s: f64) -> Result<(), EstimatorError> {
    if ts_s.is_finite() && ts_s > 0.0 {
        Ok(())
    } else {
        Err(EstimatorError::InvalidSampleInterval { value_s: ts_s })
    }
}

/// Zero-order-hold discretisation of `ẋ = Ax + Bu` for the sample interval `ts_s` \[s\].
///
/// # Errors
///
/// Shape or non-finite input, an invalid `ts_s`, or a failure of [`expm`].
pub fn discretise_zoh(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    ts_s: f64,
) -> Result<ZohModel, EstimatorError> {
    check_ts(ts_s)?;
    let n = validate::square(a, "A")?;
    let m = b.ncols();
    validate::shape(b, "B", n, m)?;
    validate::finite(a, "A")?;
    validate::finite(b, "B")?;
    let mut aug = DMatrix::<f64>::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * ts_s));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * ts_s));
    let e = expm_unchecked(&aug)?;
    Ok(ZohModel {
        phi: e.view((0, 0), (n, n)).into_owned(),
        gamma: e.view((0, n), (n, m)).into_owned(),
        ts_s,
    })
}

/// Discrete process-noise covariance of `ẋ = Ax + Gw`, `E[w(t)w(τ)ᵀ] = Q δ(t − τ)`,
/// over the sample interval `ts_s` \[s\] (Van Loan's method).
///
/// # Errors
///
/// Shape or non-finite input, `Q` not symmetric (relative tolerance 1e-10), an invalid
/// `ts_s`, or a failure of [`expm`].
pub fn discrete_process_noise(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    ts_s: f64,
) -> Result<DiscreteNoise, EstimatorError> {
    check_ts(ts_s)?;
    let n = validate::square(a, "A")?;
    let p = g.ncols();
    validate::shape(g, "G", n, p)?;
    validate::shape(q, "Q", p, p)?;
    validate::finite(a, "A")?;
    validate::finite(g, "G")?;
    validate::finite(q, "Q")?;
    validate::symmetric(q, "Q", 1e-10)?;
    let w = validate::symmetrise(&(g * validate::symmetrise(q) * g.transpose()));
    let mut m = DMatrix::<f64>::zeros(2 * n, 2 * n);
    m.view_mut((0, 0), (n, n)).copy_from(&(a * (-ts_s)));
    m.view_mut((0, n), (n, n)).copy_from(&(w * ts_s));
    m.view_mut((n, n), (n, n))
        .copy_from(&(a.transpose() * ts_s));
    let e = expm_unchecked(&m)?;
    let phi = e.view((n, n), (n, n)).transpose();
    let f12 = e.view((0, n), (n, n)).into_owned();
    let qd = validate::symmetrise(&(&phi * f12));
    Ok(DiscreteNoise { phi, qd, ts_s })
}
