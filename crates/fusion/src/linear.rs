//! Linear Gaussian models and the per-model Kalman filter shared by the IMM and the bank.

use nalgebra::{DMatrix, DVector};

use crate::FusionError;

/// A discrete linear Gaussian model
/// `x[k+1] = Φ x[k] + w[k]`, `z[k] = H x[k] + v[k]`, `w ~ N(0, Q)`, `v ~ N(0, R)`.
///
/// Φ is `n×n`, H is `m×n`, Q is `n×n` (symmetric, positive semi-definite), R is `m×m`
/// (symmetric positive definite). Symmetry and definiteness of Q and R are not checked
/// beyond what the innovation covariance factorisation catches.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    /// State transition Φ (`n×n`).
    pub phi: DMatrix<f64>,
    /// Measurement matrix H (`m×n`).
    pub h: DMatrix<f64>,
    /// Process noise covariance Q (`n×n`).
    pub q: DMatrix<f64>,
    /// Measurement noise covariance R (`m×m`).
    pub r: DMatrix<f64>,
}

impl LinearModel {
    /// State dimension n.
    #[must_use]
    pub fn state_dim(&self) -> usize {
        self.phi.nrows()
    }

    /// Measurement dimension m.
    #[must_use]
    pub fn measurement_dim(&self) -> usize {
        self.h.nrows()
    }

    /// Check the shapes against each other and that every entry is finite.
    ///
    /// # Errors
    /// [`FusionError::DimensionMismatch`] or [`FusionError::NonFiniteInput`].
    pub fn check(&self) -> Result<(), FusionError> {
        let n = self.phi.nrows();
        let m = self.h.nrows();
        let shape = |what, mat: &DMatrix<f64>, r: usize, c: usize| {
            if mat.shape() == (r, c) {
                Ok(())
            } else {
                Err(FusionError::DimensionMismatch {
                    what,
                    expected: format!("{r}×{c}"),
                    actual: format!("{}×{}", mat.nrows(), mat.ncols()),
                })
            }
        };
        shape("phi", &self.phi, n, n)?;
        shape("h", &self.h, m, n)?;
        shape("q", &self.q, n, n)?;
        shape("r", &self.r, m, m)?;
        if n == 0 || m == 0 {
            return Err(FusionError::DimensionMismatch {
                what: "model",
                expected: "n ≥ 1 states and m ≥ 1 measurements".to_owned(),
                actual: format!("n = {n}, m = {m}"),
            });
        }
        for (what, mat) in [
            ("phi", &self.phi),
            ("h", &self.h),
            ("q", &self.q),
            ("r", &self.r),
        ] {
            if let Some((index, &value)) = mat.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(FusionError::NonFiniteInput { what, index, value });
            }
        }
        Ok(())
    }
}

/// Checks a list of models for a common state and measurement dimension.
pub(crate) fn check_models(models: &[LinearModel]) -> Result<(usize, usize), FusionError> {
    let first = models.first().ok_or(FusionError::NoModels)?;
    let (n, m) = (first.state_dim(), first.measurement_dim());
    for model in models {
        model.check()?;
        if model.state_dim() != n || model.measurement_dim() != m {
            return Err(FusionError::DimensionMismatch {
                what: "model dimensions (all models share n and m)",
                expected: format!("n = {n}, m = {m}"),
                actual: format!("n = {}, m = {}", model.state_dim(), model.measurement_dim()),
            });
        }
    }
    Ok((n, m))
}

/// Checks an initial state (length `n`) and covariance (`n×n`, finite) and copies them into
/// every filter.
pub(crate) fn set_initial_state(
    filters: &mut [ModelFilter],
    n: usize,
    x0: &DVector<f64>,
    p0: &DMatrix<f64>,
) -> Result<(), FusionError> {
    if x0.len() != n || p0.shape() != (n, n) {
        return Err(FusionError::DimensionMismatch {
            what: "initial state / covariance",
            expected: format!("{n} and {n}×{n}"),
            actual: format!("{} and {}×{}", x0.len(), p0.nrows(), p0.ncols()),
        });
    }
    if let Some((index, &value)) = x0
        .iter()
        .chain(p0.iter())
        .enumerate()
        .find(|(_, v)| !v.is_finite())
    {
        return Err(FusionError::NonFiniteInput {
            what: "initial state / covariance",
            index,
            value,
        });
    }
    for f in filters {
        f.x.copy_from(x0);
        f.p.copy_from(p0);
    }
    Ok(())
}

pub(crate) fn check_measurement(z: &[f64], m: usize) -> Result<(), FusionError> {
    if z.len() != m {
        return Err(FusionError::DimensionMismatch {
            what: "measurement",
            expected: m.to_string(),
            actual: z.len().to_string(),
        });
    }
    if let Some((index, &value)) = z.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(FusionError::NonFiniteInput {
            what: "measurement",
            index,
            value,
        });
    }
    Ok(())
}

/// One Kalman filter with all its workspace preallocated.
#[derive(Debug, Clone)]
pub(crate) struct ModelFilter {
    phi: DMatrix<f64>,
    phi_t: DMatrix<f64>,
    h: DMatrix<f64>,
    q: DMatrix<f64>,
    r: DMatrix<f64>,
    /// Posterior state and covariance.
    pub x: DVector<f64>,
    pub p: DMatrix<f64>,
    /// Initial condition of the next cycle (mixed in the IMM, a copy of x/P in the bank).
    pub x0: DVector<f64>,
    pub p0: DMatrix<f64>,
    // workspace
    x_pred: DVector<f64>,
    p_pred: DMatrix<f64>,
    tmp_nn: DMatrix<f64>,
    a: DMatrix<f64>,
    a_t: DMatrix<f64>,
    pht: DMatrix<f64>,
    s: DMatrix<f64>,
    l: DMatrix<f64>,
    kt: DMatrix<f64>,
    k: DMatrix<f64>,
    kr: DMatrix<f64>,
    nu: DVector<f64>,
    s_inv_nu: DVector<f64>,
    z: DVector<f64>,
    /// νᵀS⁻¹ν of the last update.
    pub energy: f64,
    /// ln N(ν; 0, S) of the last update.
    pub log_likelihood: f64,
}

impl ModelFilter {
    pub(crate) fn new(model: &LinearModel, x: &DVector<f64>, p: &DMatrix<f64>) -> Self {
        let n = model.state_dim();
        let m = model.measurement_dim();
        Self {
            phi: model.phi.clone(),
            phi_t: model.phi.transpose(),
            h: model.h.clone(),
            q: model.q.clone(),
            r: model.r.clone(),
            x: x.clone(),
            p: p.clone(),
            x0: x.clone(),
            p0: p.clone(),
            x_pred: DVector::zeros(n),
            p_pred: DMatrix::zeros(n, n),
            tmp_nn: DMatrix::zeros(n, n),
            a: DMatrix::zeros(n, n),
            a_t: DMatrix::zeros(n, n),
            pht: DMatrix::zeros(n, m),
            s: DMatrix::zeros(m, m),
            l: DMatrix::zeros(m, m),
            kt: DMatrix::zeros(m, n),
            k: DMatrix::zeros(n, m),
            kr: DMatrix::zeros(n, m),
            nu: DVector::zeros(m),
            s_inv_nu: DVector::zeros(m),
            z: DVector::zeros(m),
            energy: 0.0,
            log_likelihood: 0.0,
        }
    }

    /// Predict from (x0, P0) and update with `z`; writes x, P, energy and log-likelihood.
    /// Does not allocate.
    pub(crate) fn cycle(&mut self, z: &[f64], model_index: usize) -> Result<(), FusionError> {
        let m = self.h.nrows();
        self.z.as_mut_slice().copy_from_slice(z);
        // Predict: x⁻ = Φ x0, P⁻ = Φ P0 Φᵀ + Q.
        self.x_pred.gemv(1.0, &self.phi, &self.x0, 0.0);
        self.tmp_nn.gemm(1.0, &self.phi, &self.p0, 0.0);
        self.p_pred.copy_from(&self.q);
        self.p_pred.gemm(1.0, &self.tmp_nn, &self.phi_t, 1.0);
        // Innovation ν = z − H x⁻, S = H P⁻ Hᵀ + R.
        self.nu.copy_from(&self.z);
        self.nu.gemv(-1.0, &self.h, &self.x_pred, 1.0);
        // P⁻Hᵀ = (H P⁻)ᵀ since P⁻ is symmetric; computed as (H P⁻)ᵀ via kt as scratch.
        self.kt.gemm(1.0, &self.h, &self.p_pred, 0.0); // H P⁻ (m×n)
        self.kt.transpose_to(&mut self.pht); // P⁻ Hᵀ (n×m)
        self.s.copy_from(&self.r);
        self.s.gemm(1.0, &self.h, &self.pht, 1.0);
        symmetrise(&mut self.s);
        self.l.copy_from(&self.s);
        cholesky_in_place(&mut self.l).map_err(|(pivot, value)| {
            FusionError::NotPositiveDefinite {
                model: model_index,
                what: "innovation covariance S",
                pivot,
                value,
            }
        })?;
        // Kᵀ = S⁻¹ (H P⁻): solve column by column (kt holds H P⁻ already).
        for col in self.kt.as_mut_slice().chunks_exact_mut(m) {
            cholesky_solve(&self.l, col);
        }
        self.kt.transpose_to(&mut self.k);
        // Normalised innovation energy and log-likelihood.
        self.s_inv_nu.copy_from(&self.nu);
        cholesky_solve(&self.l, self.s_inv_nu.as_mut_slice());
        self.energy = self.nu.dot(&self.s_inv_nu);
        let log_det: f64 = (0..m).map(|i| 2.0 * self.l[(i, i)].ln()).sum();
        self.log_likelihood =
            -0.5 * (self.energy + log_det + m as f64 * (2.0 * std::f64::consts::PI).ln());
        // x = x⁻ + K ν.
        self.x.copy_from(&self.x_pred);
        self.x.gemv(1.0, &self.k, &self.nu, 1.0);
        // Joseph form P = (I − KH) P⁻ (I − KH)ᵀ + K R Kᵀ (keeps P symmetric PSD).
        self.a.fill_with_identity();
        self.a.gemm(-1.0, &self.k, &self.h, 1.0);
        self.a.transpose_to(&mut self.a_t);
        self.tmp_nn.gemm(1.0, &self.a, &self.p_pred, 0.0);
        self.p.gemm(1.0, &self.tmp_nn, &self.a_t, 0.0);
        self.kr.gemm(1.0, &self.k, &self.r, 0.0);
        self.p.gemm(1.0, &self.kr, &self.kt, 1.0);
        symmetrise(&mut self.p);
        Ok(())
    }
}

/// `M ← (M + Mᵀ)/2` in place.
pub(crate) fn symmetrise(mat: &mut DMatrix<f64>) {
    let n = mat.nrows();
    for i in 0..n {
        for j in (i + 1)..n {
            let v = 0.5 * (mat[(i, j)] + mat[(j, i)]);
            mat[(i, j)] = v;
            mat[(j, i)] = v;
        }
    }
}

/// Lower Cholesky factor in place (upper triangle zeroed). Error: (pivot index, pivot value).
fn cholesky_in_place(a: &mut DMatrix<f64>) -> Result<(), (usize, f64)> {
    let n = a.nrows();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if !(d > 0.0 && d.is_finite()) {
            return Err((j, d));
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in (j + 1)..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
        for i in 0..j {
            a[(i, j)] = 0.0;
        }
    }
    Ok(())
}

/// Solve `L Lᵀ y = b` in place.
fn cholesky_solve(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}
