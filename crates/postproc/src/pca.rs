//! Principal component analysis of multichannel records.
//!
//! # Method
//! The record is an `n × p` matrix, rows = samples, columns = channels. Each channel is
//! centred (its mean removed) and, with [`PcaScaling::Standardised`], divided by its
//! sample standard deviation (`ddof = 1`), so PCA then diagonalises the correlation
//! matrix. The covariance `S = XᵀX/(n − 1)` is decomposed with nalgebra's symmetric
//! eigen-solver; components are sorted by descending eigenvalue (explained variance, in
//! the channels' unit² or dimensionless when standardised), and
//! `explained_variance_ratio = λ_k/Σλ`.
//!
//! **Sign convention** (deterministic): each loading vector is flipped so that its entry
//! of largest absolute value is positive (the first such entry on an exact tie), as
//! scikit-learn's `svd_flip(u_based_decision=False)`. Scores are `X·V` (the centred,
//! possibly scaled record times the loadings), as `PCA.transform`.
//!
//! # References
//! * I. T. Jolliffe, *Principal Component Analysis*, 2nd ed., Springer, 2002.
//! * scikit-learn `sklearn.decomposition.PCA`.

use nalgebra::DMatrix;
use ndarray::{Array1, Array2, ArrayView2, ArrayViewMut2};

use crate::error::{PostprocError, Result, check_len};

/// Channel scaling before the decomposition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum PcaScaling {
    /// Centre only (covariance PCA). Default.
    #[default]
    Centred,
    /// Centre and divide by the sample standard deviation (correlation PCA).
    Standardised,
}

/// PCA parameters.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PcaParams {
    /// Channel scaling.
    pub scaling: PcaScaling,
}

impl PcaParams {
    /// Validates the parameters (nothing can be out of range today; kept for uniformity).
    pub fn check(&self) -> Result<()> {
        Ok(())
    }
}

/// A fitted PCA.
#[derive(Debug, Clone, PartialEq)]
pub struct PcaModel {
    /// Channel means.
    pub mean: Array1<f64>,
    /// Channel divisors (standard deviations, or ones when only centred).
    pub scale: Array1<f64>,
    /// Eigenvalues of the covariance, descending.
    pub explained_variance: Array1<f64>,
    /// `explained_variance / Σ explained_variance`.
    pub explained_variance_ratio: Array1<f64>,
    /// Loadings, `p × p`: column `k` is component `k` (unit length).
    pub loadings: Array2<f64>,
}

impl PcaModel {
    /// Fits the model to a record (rows = samples, columns = channels).
    pub fn fit(record: ArrayView2<'_, f64>, params: &PcaParams) -> Result<Self> {
        params.check()?;
        let (n, p) = record.dim();
        if p == 0 {
            return Err(PostprocError::SignalTooShort {
                what: "channels",
                len: 0,
                min: 1,
            });
        }
        if n < 2 {
            return Err(PostprocError::SignalTooShort {
                what: "record rows",
                len: n,
                min: 2,
            });
        }
        if let Some((idx, _)) = record.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(PostprocError::NonFiniteInput {
                what: "record",
                index: idx / p,
            });
        }
        let nf = n as f64;
        let mean: Array1<f64> = (0..p).map(|j| record.column(j).sum() / nf).collect();
        let scale: Array1<f64> = match params.scaling {
            PcaScaling::Centred => Array1::ones(p),
            PcaScaling::Standardised => (0..p)
                .map(|j| {
                    let m = mean[j];
                    let v = record
                        .column(j)
                        .iter()
                        .map(|x| (x - m) * (x - m))
                        .sum::<f64>()
                        / (nf - 1.0);
                    v.sqrt()
                })
                .collect(),
        };
        if let Some(j) = scale.iter().position(|s| s.is_nan() || *s <= 0.0) {
            return Err(PostprocError::Degenerate {
                what: "record channel (constant, cannot standardise)",
                quantity: "variance",
                start_sample: j,
            });
        }
        let mut cov = DMatrix::<f64>::zeros(p, p);
        for row in record.rows() {
            for i in 0..p {
                let xi = (row[i] - mean[i]) / scale[i];
                for j in 0..=i {
                    cov[(i, j)] += xi * (row[j] - mean[j]) / scale[j];
                }
            }
        }
        for i in 0..p {
            for j in 0..=i {
                let v = cov[(i, j)] / (nf - 1.0);
                cov[(i, j)] = v;
                cov[(j, i)] = v;
            }
        }
        let eig = cov.symmetric_eigen();
        let mut order: Vec<usize> = (0..p).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let mut loadings = Array2::<f64>::zeros((p, p));
        let mut explained = Array1::<f64>::zeros(p);
        for (k, &src) in order.iter().enumerate() {
            // Rounding can make a zero eigenvalue slightly negative.
            explained[k] = eig.eigenvalues[src].max(0.0);
            let col = eig.eigenvectors.column(src);
            let mut arg = 0;
            for i in 1..p {
                if col[i].abs() > col[arg].abs() {
                    arg = i;
                }
            }
            let sign = if col[arg] < 0.0 { -1.0 } else { 1.0 };
            for i in 0..p {
                loadings[(i, k)] = sign * col[i];
            }
        }
        if explained.iter().any(|v| !v.is_finite()) || loadings.iter().any(|v| !v.is_finite()) {
            return Err(PostprocError::EigenDecompositionFailed { size: p });
        }
        let total: f64 = explained.sum();
        let ratio = if total > 0.0 {
            explained.mapv(|v| v / total)
        } else {
            Array1::zeros(p)
        };
        Ok(Self {
            mean,
            scale,
            explained_variance: explained,
            explained_variance_ratio: ratio,
            loadings,
        })
    }

    /// Number of channels.
    pub fn n_channels(&self) -> usize {
        self.mean.len()
    }

    /// Scores `(x − mean)/scale · V` of a record with the same channels, into `out`
    /// (`n × p`, column `k` = component `k`).
    pub fn scores_into(
        &self,
        record: ArrayView2<'_, f64>,
        mut out: ArrayViewMut2<'_, f64>,
    ) -> Result<()> {
        let p = self.n_channels();
        check_len("record channels", p, record.ncols())?;
        check_len("scores rows", record.nrows(), out.nrows())?;
        check_len("scores columns", p, out.ncols())?;
        for (row, mut o) in record.rows().into_iter().zip(out.rows_mut()) {
            for k in 0..p {
                let mut acc = 0.0;
                for i in 0..p {
                    acc += (row[i] - self.mean[i]) / self.scale[i] * self.loadings[(i, k)];
                }
                o[k] = acc;
            }
        }
        Ok(())
    }

    /// Allocating convenience for [`PcaModel::scores_into`].
    pub fn scores(&self, record: ArrayView2<'_, f64>) -> Result<Array2<f64>> {
        let mut out = Array2::zeros((record.nrows(), self.n_channels()));
        self.scores_into(record, out.view_mut())?;
        Ok(out)
    }
}
