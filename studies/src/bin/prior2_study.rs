//! Study: higher-order learned force priors for the causal Kalman–Bucy filter.
//!
//! The force part of the design model is replaced by a prior learned offline from the
//! simulated truth forces of training runs (seeds 2, 3; 60 s; dry, wet, low, very low;
//! irregularity ×1 at the study speed), pooled with each run weighted by 1/rms of its
//! forces. Held-out runs (seeds `TSEEDS`, 30 s) are then estimated with the causal filter
//! (Kalman–Bucy, ZOH) and the 0.3 s fixed-lag smoother; the minimum R² over the 8
//! channels is printed per run.
//!
//! Priors (`VARIANT`):
//!
//! * `gm1`: coupled first-order vector Gauss–Markov `ḟ = A f + w` at lag `h`:
//!   `Φ_h = C_h C_0⁻¹`, `A = logm(Φ_h)/(h Ts)`, `Q = −(A C_0 + C_0 Aᵀ)` projected on PSD
//!   (the lead's `prior_study`).
//! * `varP` (`var2`, `var3`): a vector AR(P) at lag `h`, `f_{k+Ph} = Σ Φ_i f_{k+(P−i)h} + e`,
//!   by Yule–Walker (autocovariances at lags 0, h, …, Ph matched exactly), embedded in
//!   continuous time through its companion matrix `M`: `A_z = logm(M)/(h Ts)` on the
//!   state `z = [f; g_1; …; g_{P−1}]` (8P states; the `g` are hidden states that at the
//!   sample instants behave like the delayed forces), stationary covariance the
//!   block-Toeplitz `Σ_z`, intensity `Q_z = −(A_z Σ_z + Σ_z A_zᵀ)` projected on PSD.
//! * `cd2`: continuous second order `f̈ = A_1 f + A_2 ḟ + w` with the hidden derivative
//!   states, `[A_1 A_2]` by least squares of central second differences on
//!   `[f; central first difference]`, both at lag `h`; `Q` on the derivative block
//!   only, from the stationary Lyapunov equation with the empirical covariance.
//!
//! Run: `VARIANT=var2 LAGDIST=1.2 just study-prior2`
//! (or `VARIANT=var2 LAGDIST=1.2 cargo run --release -p adhesion-studies --bin prior2_study`).
//!
//! Environment: `VARIANT` (gm1), `SPEEDS` (30) \[m/s\], `LAGDIST` (1.5) \[m\] (the lag in
//! samples is `round(LAGDIST / (v Ts))`, 10 at 30 m/s) or `LAG` (samples, overrides),
//! `TSEEDS` (1), `TSCALES` (1), `EIGFLOOR` (1e-6, PSD floor relative to the largest
//! eigenvalue of `Q`), `QSCALE` (1, factor on the learned intensity), `VARMATCH` (0; 1
//! rescales `Q ← D Q D` so the model's stationary variances equal the empirical ones),
//! `NEGFIX` (`abs`: a negative real companion eigenvalue `λ` is moved to `|λ|`; `tiny`:
//! to 1e-3).
//!
//! # Findings (2026-12-13, held-out seeds 1, 4, 5; min R² over the 8 channels)
//!
//! Best: `VARIANT=var2 LAGDIST=1.2 QSCALE=1` (lag 8 samples at 30 m/s, chosen on seed 1):
//! passes issue #4 at 30 m/s ×1 on seeds 1, 4, 5 (wet 0.77/0.74/0.71 against 0.69/0.68/
//! 0.60 for `gm1`), and is better than `gm1` at ×0.5 and ×2 on every condition and
//! seed. Weak points: the lag dependence is erratic (lag 7 and 9 are much worse than
//! 8 and 10 at 30 m/s), the Lyapunov intensity is strongly indefinite (min/max
//! eigenvalue ≈ −0.9) and its PSD projection inflates the prior's variance 1.1–2.5×,
//! and very low is worse than `gm1` at 20 m/s (both lag distances) and at 50 m/s with
//! lag 5 (1.2 m; better with lag 6, 1.5 m). `QSCALE=0.5` gives more
//! margin at ×1 but is worse than `gm1` at ×2 on low and very low. `cd2` is unstable,
//! `QMODE=f|hidden` and `VARMATCH=1` are much worse, `var3` is not better.
use std::error::Error;
use std::sync::Arc;

use contact_model::AdhesionSet;
use estimator::{
    DesignModel, Discretisation, Estimate, Estimator, EstimatorGains, EstimatorTuning,
    FixedLagSmoother, SensorLayout, r_squared,
};
use nalgebra::DMatrix;
use vehicle_dynamics::{Scenario, ScenarioFile, Simulation, Vehicle, VehicleParams};

/// Samples dropped at the start of every run (filter settling, 2 s).
const SETTLE: usize = 400;
const F0: usize = estimator::design::FORCE_STATE0;
const N33: usize = estimator::design::N_DESIGN_STATES;
const NC: usize = 8;
const TS: f64 = 1.0 / 200.0;
const CONDS: [&str; 4] = ["dry", "wet", "low", "very-low"];

type Res<T> = Result<T, Box<dyn Error>>;

struct Run {
    rows: Vec<[f64; 14]>,
    truth: Vec<[f64; NC]>,
}

fn sim(cond: &str, seed: u64, speed: f64, scale: f64, dur: f64) -> Res<Run> {
    let mut f = ScenarioFile::default();
    f.adhesion.default = cond.to_string();
    f.duration_s = dur;
    f.seed = seed;
    f.speed.constant_mps = Some(speed);
    f.irregularity.scale = scale;
    let sc = Scenario::from_file(&f, VehicleParams::mk3(), AdhesionSet::presets(), None)?;
    let (s, _) = Simulation::new(&sc)?.run_collect()?;
    Ok(Run {
        rows: s.iter().map(|x| x.sensors.values()).collect(),
        truth: s
            .iter()
            .map(|x| {
                let mut c = [0.0; NC];
                c[..4].copy_from_slice(&x.truth.force_lat_n);
                c[4..].copy_from_slice(&x.truth.torque_yaw_nm);
                c
            })
            .collect(),
    })
}

fn inv(a: &DMatrix<f64>) -> Res<DMatrix<f64>> {
    a.clone()
        .try_inverse()
        .ok_or_else(|| "singular matrix".into())
}

/// Principal square root by the Denman–Beavers iteration.
/// The library's principal logarithm ([`estimator::logm`]).
fn logm(a: &DMatrix<f64>) -> Res<DMatrix<f64>> {
    Ok(estimator::logm(a)?)
}

fn psd(q: &DMatrix<f64>, floor: f64) -> (DMatrix<f64>, f64) {
    let q = (q + q.transpose()) * 0.5;
    let eig = q.symmetric_eigen();
    let mut vals = eig.eigenvalues.clone();
    let maxv = vals.max();
    let minv = vals.min();
    for v in vals.iter_mut() {
        *v = v.max(floor * maxv);
    }
    (
        &eig.eigenvectors * DMatrix::from_diagonal(&vals) * eig.eigenvectors.transpose(),
        minv / maxv,
    )
}

fn max_re(a: &DMatrix<f64>) -> f64 {
    a.clone()
        .complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Unit vector spanning the (numerical) null space of `a`: the right singular vector of
/// the smallest singular value.
fn null_vector(a: &DMatrix<f64>) -> Res<nalgebra::DVector<f64>> {
    let svd = a.clone().svd(false, true);
    let vt = svd.v_t.ok_or("svd")?;
    let (k, _) = svd
        .singular_values
        .iter()
        .enumerate()
        .fold(
            (0, f64::INFINITY),
            |b, (i, &s)| if s < b.1 { (i, s) } else { b },
        );
    Ok(vt.row(k).transpose())
}

/// What a negative real companion eigenvalue is moved to.
#[derive(Clone, Copy)]
enum NegFix {
    /// `|λ|`: same decay per lag, no alternation.
    Abs,
    /// `1e-3`: the mode decays within one lag.
    Tiny,
}

/// Stationary covariance of `ż = A z + w`, `E[w wᵀ] = Q δ`: `A Σ + Σ Aᵀ + Q = 0` by
/// the Kronecker form.
fn lyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Res<DMatrix<f64>> {
    let n = a.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let k = id.kronecker(a) + a.kronecker(&id);
    let rhs = nalgebra::DVector::from_iterator(n * n, q.iter().map(|x| -x));
    let x = k.lu().solve(&rhs).ok_or("lyapunov singular")?;
    let s = DMatrix::from_iterator(n, n, x.iter().copied());
    Ok((&s + s.transpose()) * 0.5)
}

/// Rescales `Q ← D Q D` (D diagonal) until the model's stationary variances match
/// `target` on the diagonal (a few fixed-point steps).
fn match_variance(a: &DMatrix<f64>, q: &mut DMatrix<f64>, target: &DMatrix<f64>) -> Res<()> {
    let n = a.nrows();
    for it in 0..20 {
        let s = lyap(a, q)?;
        let d: Vec<f64> = (0..n)
            .map(|i| (target[(i, i)] / s[(i, i)]).sqrt().powf(0.7))
            .collect();
        let worst = d.iter().map(|x| (x - 1.0).abs()).fold(0.0, f64::max);
        for i in 0..n {
            for j in 0..n {
                q[(i, j)] *= d[i] * d[j];
            }
        }
        if worst < 1e-3 {
            eprintln!("variance matched in {it} steps");
            break;
        }
    }
    Ok(())
}

/// Intensity acting on the states `block` of `z` only (`Q = E Q_b Eᵀ`), with `Q_b`
/// (symmetric) solved so that the model's stationary covariance equals `target` on the
/// f block (8 × 8: 36 linear equations in the 36 entries of `Q_b`, by least squares),
/// then projected on PSD.
fn block_q(
    a: &DMatrix<f64>,
    target: &DMatrix<f64>,
    block: std::ops::Range<usize>,
    floor: f64,
) -> Res<(DMatrix<f64>, f64)> {
    let n = a.nrows();
    let nb = block.len();
    let id = DMatrix::<f64>::identity(n, n);
    let lu = (id.kronecker(a) + a.kronecker(&id)).lu();
    let pairs: Vec<(usize, usize)> = (0..nb).flat_map(|i| (i..nb).map(move |j| (i, j))).collect();
    let eqs: Vec<(usize, usize)> = (0..NC).flat_map(|i| (i..NC).map(move |j| (i, j))).collect();
    let mut lin = DMatrix::<f64>::zeros(eqs.len(), pairs.len());
    for (col, &(i, j)) in pairs.iter().enumerate() {
        let mut q = DMatrix::<f64>::zeros(n, n);
        q[(block.start + i, block.start + j)] = 1.0;
        q[(block.start + j, block.start + i)] = 1.0;
        let rhs = nalgebra::DVector::from_iterator(n * n, q.iter().map(|x| -x));
        let x = lu.solve(&rhs).ok_or("lyapunov singular")?;
        for (row, &(r, c)) in eqs.iter().enumerate() {
            lin[(row, col)] = x[r + c * n];
        }
    }
    let b = nalgebra::DVector::from_iterator(eqs.len(), eqs.iter().map(|&(r, c)| target[(r, c)]));
    let sol = lin
        .svd(true, true)
        .solve(&b, 1e-12)
        .map_err(|e| e.to_string())?;
    let mut qb = DMatrix::<f64>::zeros(nb, nb);
    for (col, &(i, j)) in pairs.iter().enumerate() {
        qb[(i, j)] = sol[col];
        qb[(j, i)] = sol[col];
    }
    let (qb, qmin) = psd(&qb, floor);
    let mut q = DMatrix::<f64>::zeros(n, n);
    q.view_mut((block.start, block.start), (nb, nb))
        .copy_from(&qb);
    Ok((q, qmin))
}

/// Ratio of the model's stationary standard deviation to the target's, per state.
fn sd_ratio(a: &DMatrix<f64>, q: &DMatrix<f64>, target: &DMatrix<f64>) -> Res<Vec<f64>> {
    let s = lyap(a, q)?;
    Ok((0..a.nrows())
        .map(|i| (s[(i, i)] / target[(i, i)]).sqrt())
        .collect())
}

/// Weighted pooled autocovariances `C_l = E[(f_{k+l} − μ)(f_k − μ)ᵀ]` for the lags given.
fn autocov(runs: &[(&Run, f64)], lags: &[usize]) -> Vec<DMatrix<f64>> {
    let mut mean = [0.0; NC];
    let mut cnt = 0.0;
    for (r, w) in runs {
        for t in &r.truth[SETTLE..] {
            for i in 0..NC {
                mean[i] += w * t[i];
            }
            cnt += w;
        }
    }
    for m in &mut mean {
        *m /= cnt;
    }
    lags.iter()
        .map(|&l| {
            let mut c = DMatrix::<f64>::zeros(NC, NC);
            let mut wsum = 0.0;
            for (r, w) in runs {
                let tr = &r.truth[SETTLE..];
                for k in 0..tr.len() - l {
                    for i in 0..NC {
                        for j in 0..NC {
                            c[(i, j)] += w * (tr[k + l][i] - mean[i]) * (tr[k][j] - mean[j]);
                        }
                    }
                }
                wsum += w * (tr.len() - l) as f64;
            }
            c / wsum
        })
        .collect()
}

/// A learned force prior on `z = [f; hidden]`: `ż = A z + w`, `E[w wᵀ] = Q δ`.
struct Prior {
    a: DMatrix<f64>,
    q: DMatrix<f64>,
    /// Typical magnitude of every state of `z`.
    mag: Vec<f64>,
    /// Empirical covariance of `z` the fit aimed at.
    sigma: DMatrix<f64>,
}

fn fit_gm1(c: &[DMatrix<f64>], h: usize, floor: f64) -> Res<Prior> {
    let phi = &c[1] * inv(&c[0])?;
    let a = logm(&phi)? / (h as f64 * TS);
    let q = -(&a * &c[0] + &c[0] * a.transpose());
    let (q, qmin) = psd(&q, floor);
    eprintln!(
        "gm1: max Re eig {:.2}, Q min/max eig {qmin:.2e}",
        max_re(&a)
    );
    let mag = (0..NC).map(|i| c[0][(i, i)].sqrt()).collect();
    Ok(Prior {
        a,
        q,
        mag,
        sigma: c[0].clone(),
    })
}

/// Vector AR(p) at lag h by Yule–Walker, embedded through the companion's logarithm.
fn fit_var(c: &[DMatrix<f64>], p: usize, h: usize, floor: f64, negfix: NegFix) -> Res<Prior> {
    let n = NC * p;
    // Σ_z = E[z zᵀ], z_k = [f_{k+(p−1)h}; …; f_k]: block (i, j) = C_{(j−i)h} (i ≤ j).
    let blk = |i: usize, j: usize| -> DMatrix<f64> {
        if j >= i {
            c[j - i].clone()
        } else {
            c[i - j].transpose()
        }
    };
    let mut sigma = DMatrix::<f64>::zeros(n, n);
    for i in 0..p {
        for j in 0..p {
            sigma
                .view_mut((i * NC, j * NC), (NC, NC))
                .copy_from(&blk(i, j));
        }
    }
    // E[f_{k+ph} z_kᵀ] = [C_h, C_2h, …, C_ph].
    let mut rhs = DMatrix::<f64>::zeros(NC, n);
    for j in 0..p {
        rhs.view_mut((0, j * NC), (NC, NC)).copy_from(&c[j + 1]);
    }
    let phis = &rhs * inv(&sigma)?;
    let mut m = DMatrix::<f64>::zeros(n, n);
    m.view_mut((0, 0), (NC, n)).copy_from(&phis);
    for i in 1..p {
        for k in 0..NC {
            m[(i * NC + k, (i - 1) * NC + k)] = 1.0;
        }
    }
    let ev = m.clone().complex_eigenvalues();
    let max_abs = ev.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let neg: Vec<f64> = ev
        .iter()
        .filter(|z| z.im.abs() < 1e-9 && z.re < 0.0)
        .map(|z| z.re)
        .collect();
    eprintln!("var{p}: companion max |eig| {max_abs:.3}, negative real eigenvalues {neg:.3?}");
    // A negative real eigenvalue (a mode that alternates sign every h samples) has no
    // real logarithm: move it to `negfix(λ)` by a rank-one change along its right and
    // left eigenvectors, which leaves the other eigenpairs untouched.
    for &lambda in &neg {
        let new = match negfix {
            NegFix::Abs => lambda.abs(),
            NegFix::Tiny => 1e-3,
        };
        let v = null_vector(&(&m - DMatrix::identity(n, n) * lambda))?;
        let u = null_vector(&(m.transpose() - DMatrix::identity(n, n) * lambda))?;
        let uv = u.dot(&v);
        m += (&v * u.transpose()) * ((new - lambda) / uv);
    }
    let a = logm(&m)? / (h as f64 * TS);
    let q = -(&a * &sigma + &sigma * a.transpose());
    let (q, qmin) = psd(&q, floor);
    eprintln!(
        "var{p}: max Re eig {:.2}, Q min/max eig {qmin:.2e}",
        max_re(&a)
    );
    let mag = (0..n).map(|i| sigma[(i, i)].sqrt()).collect();
    Ok(Prior { a, q, mag, sigma })
}

/// Continuous second order by least squares on central differences at lag h.
fn fit_cd2(runs: &[(&Run, f64)], h: usize, floor: f64) -> Res<Prior> {
    let dt = h as f64 * TS;
    let mut szz = DMatrix::<f64>::zeros(2 * NC, 2 * NC);
    let mut sdz = DMatrix::<f64>::zeros(NC, 2 * NC);
    let mut wsum = 0.0;
    for (r, w) in runs {
        let tr = &r.truth[SETTLE..];
        for k in h..tr.len() - h {
            let mut z = [0.0; 2 * NC];
            let mut dd = [0.0; NC];
            for i in 0..NC {
                z[i] = tr[k][i];
                z[NC + i] = (tr[k + h][i] - tr[k - h][i]) / (2.0 * dt);
                dd[i] = (tr[k + h][i] - 2.0 * tr[k][i] + tr[k - h][i]) / (dt * dt);
            }
            for i in 0..2 * NC {
                for j in 0..2 * NC {
                    szz[(i, j)] += w * z[i] * z[j];
                }
            }
            for i in 0..NC {
                for j in 0..2 * NC {
                    sdz[(i, j)] += w * dd[i] * z[j];
                }
            }
            wsum += w;
        }
    }
    let szz = szz / wsum;
    let sdz = sdz / wsum;
    let a12 = &sdz * inv(&szz)?;
    let n = 2 * NC;
    let mut a = DMatrix::<f64>::zeros(n, n);
    for i in 0..NC {
        a[(i, NC + i)] = 1.0;
    }
    a.view_mut((NC, 0), (NC, n)).copy_from(&a12);
    let full = -(&a * &szz + &szz * a.transpose());
    let (q22, qmin) = psd(&full.view((NC, NC), (NC, NC)).into_owned(), floor);
    let mut q = DMatrix::<f64>::zeros(n, n);
    q.view_mut((NC, NC), (NC, NC)).copy_from(&q22);
    eprintln!(
        "cd2: max Re eig {:.2}, Q22 min/max eig {qmin:.2e}",
        max_re(&a)
    );
    let mag = (0..n).map(|i| szz[(i, i)].sqrt()).collect();
    Ok(Prior {
        a,
        q,
        mag,
        sigma: szz,
    })
}

/// The default design model with its force block replaced by `prior` (hidden states
/// appended after the 33).
fn gains(vehicle: &Vehicle, prior: &Prior, qscale: f64) -> Res<Arc<EstimatorGains>> {
    let t = EstimatorTuning::default();
    let base = DesignModel::new(vehicle, &t, &SensorLayout::all())?;
    let nz = prior.a.nrows();
    let nh = nz - NC;
    let n = N33 + nh;
    // z index → design-model state index.
    let idx = |i: usize| if i < NC { F0 + i } else { N33 + i - NC };
    let mut m = base.clone();
    let mut a = DMatrix::<f64>::zeros(n, n);
    a.view_mut((0, 0), (N33, N33)).copy_from(&base.a);
    let mut g = DMatrix::<f64>::zeros(n, nz);
    for i in 0..nz {
        for j in 0..nz {
            a[(idx(i), idx(j))] = prior.a[(i, j)];
        }
        g[(idx(i), i)] = 1.0;
    }
    let mut c = DMatrix::<f64>::zeros(base.c.nrows(), n);
    c.view_mut((0, 0), (base.c.nrows(), N33)).copy_from(&base.c);
    let mut mag = base.typical_magnitude.clone();
    mag.resize(n, 0.0);
    for i in 0..nz {
        mag[idx(i)] = prior.mag[i];
    }
    m.a = a;
    m.g = g;
    m.q = &prior.q * qscale;
    m.c = c;
    m.typical_magnitude = mag;
    m.hidden_channels = (0..nh).map(|i| i % NC).collect();
    Ok(Arc::new(EstimatorGains::from_model(
        m,
        Discretisation::KalmanBucyZoh,
    )?))
}

fn r2(run: &Run, est: &[Estimate]) -> [f64; NC] {
    std::array::from_fn(|ch| {
        let t: Vec<f64> = run.truth[SETTLE..].iter().map(|r| r[ch]).collect();
        let e: Vec<f64> = est[SETTLE..].iter().map(|x| x.channels()[ch]).collect();
        r_squared(&t, &e)
    })
}

fn env<T: std::str::FromStr>(k: &str, d: T) -> T {
    std::env::var(k)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(d)
}

fn list(k: &str, d: &str) -> Res<Vec<f64>> {
    std::env::var(k)
        .unwrap_or_else(|_| d.into())
        .split(',')
        .map(|x| {
            x.trim()
                .parse::<f64>()
                .map_err(|e| format!("{k}: {x:?}: {e}").into())
        })
        .collect()
}

fn target(cond: &str) -> f64 {
    match cond {
        "dry" | "wet" => 0.7,
        "low" => 0.5,
        _ => 0.35,
    }
}

fn main() -> Res<()> {
    let vehicle = Vehicle::mk3();
    let variant: String = env("VARIANT", "gm1".to_string());
    let lagdist: f64 = env("LAGDIST", 1.5);
    let lag_fixed: usize = env("LAG", 0);
    let floor: f64 = env("EIGFLOOR", 1e-6);
    let qscale: f64 = env("QSCALE", 1.0);
    let speeds = list("SPEEDS", "30")?;
    let varmatch = env("VARMATCH", 0u8) == 1;
    let negfix = match env("NEGFIX", "abs".to_string()).as_str() {
        "abs" => NegFix::Abs,
        "tiny" => NegFix::Tiny,
        v => return Err(format!("NEGFIX {v:?}: abs or tiny").into()),
    };
    let tseeds = list("TSEEDS", "1")?;
    let tscales = list("TSCALES", "1")?;
    let mut margin_f = f64::INFINITY;
    let mut margin_s = f64::INFINITY;
    for &speed in &speeds {
        let h = if lag_fixed > 0 {
            lag_fixed
        } else {
            ((lagdist / (speed * TS)).round() as usize).max(1)
        };
        let mut train = Vec::new();
        for c in CONDS {
            for seed in [2, 3] {
                let r = sim(c, seed, speed, 1.0, 60.0)?;
                let var: f64 = (0..NC)
                    .map(|ch| {
                        let n = r.truth.len() as f64;
                        let m = r.truth.iter().map(|t| t[ch]).sum::<f64>() / n;
                        r.truth.iter().map(|t| (t[ch] - m).powi(2)).sum::<f64>() / n
                    })
                    .sum();
                train.push((r, 1e3 / var.sqrt()));
            }
        }
        let refs: Vec<(&Run, f64)> = train.iter().map(|(r, w)| (r, *w)).collect();
        let prior = match variant.as_str() {
            "gm1" => fit_gm1(&autocov(&refs, &[0, h]), h, floor)?,
            "cd2" => fit_cd2(&refs, h, floor)?,
            v if v.starts_with("var") => {
                let p: usize = v[3..].parse()?;
                let lags: Vec<usize> = (0..=p).map(|i| i * h).collect();
                fit_var(&autocov(&refs, &lags), p, h, floor, negfix)?
            }
            v => return Err(format!("VARIANT {v:?}: gm1, cd2, var2, var3, …").into()),
        };
        let mut prior = prior;
        let ratio = sd_ratio(&prior.a, &prior.q, &prior.sigma)?;
        eprintln!("model sd / empirical sd of f: {:.2?}", &ratio[..NC]);
        if varmatch {
            match_variance(&prior.a, &mut prior.q, &prior.sigma)?;
        }
        let nz = prior.a.nrows();
        let qmode: String = env("QMODE", "clip".to_string());
        let block = match qmode.as_str() {
            "clip" => None,
            "f" => Some(0..NC),
            "hidden" => Some(NC..nz),
            v => return Err(format!("QMODE {v:?}: clip, f, hidden").into()),
        };
        if let Some(block) = block {
            let (q, qmin) = block_q(&prior.a, &prior.sigma, block, floor)?;
            eprintln!("QMODE {qmode}: Q block min/max eig {qmin:.2e}");
            prior.q = q;
            let ratio = sd_ratio(&prior.a, &prior.q, &prior.sigma)?;
            eprintln!("model sd / empirical sd: {ratio:.2?}");
        }
        let g = gains(&vehicle, &prior, qscale)?;
        let cl = g.care().statistics.max_real_part;
        eprintln!(
            "speed {speed} lag {h}: n = {}, closed-loop max Re {cl:.3}",
            g.n_states()
        );
        for &tseed in &tseeds {
            for &sc in &tscales {
                for c in CONDS {
                    let run = sim(c, tseed as u64, speed, sc, 30.0)?;
                    let f = r2(&run, &Estimator::new(g.clone()).estimate(&run.rows));
                    let s = r2(
                        &run,
                        &FixedLagSmoother::new(g.clone(), 60)?.smooth(&run.rows),
                    );
                    let mf = f.iter().copied().fold(1.0, f64::min);
                    let ms = s.iter().copied().fold(1.0, f64::min);
                    if sc == 1.0 {
                        margin_f = margin_f.min(mf - target(c));
                        margin_s = margin_s.min(ms - target(c));
                    }
                    println!(
                        "{variant} v{speed} seed{tseed} x{sc} {c:8} filter {mf:.3} {f:.2?} smoother {ms:.3}"
                    );
                }
            }
        }
    }
    println!("{variant} margin x1: filter {margin_f:.3} smoother {margin_s:.3}");
    Ok(())
}
