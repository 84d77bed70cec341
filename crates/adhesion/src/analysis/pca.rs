//! Principal component analysis of several columns.

use super::{ColumnsOut, Table};
use crate::error::{Result, ResultExt as _};
use postproc::PostprocError;
use postproc::pca::{PcaModel, PcaParams, PcaScaling};

/// What [`pca()`] computes.
#[derive(Debug, Clone, PartialEq)]
pub struct PcaConfig {
    /// The time column \[s\] (read only for the scores).
    pub time_column: String,
    /// The channels.
    pub columns: Vec<String>,
    /// Centred (covariance) or standardised (correlation) PCA.
    pub scaling: PcaScaling,
    /// Also compute the scores per sample.
    pub scores: bool,
}

impl Default for PcaConfig {
    fn default() -> Self {
        Self {
            time_column: "time_s".into(),
            columns: Vec::new(),
            scaling: PcaScaling::Centred,
            scores: false,
        }
    }
}

impl PcaConfig {
    /// The input columns to read, in order: the channels, then the time (with scores).
    pub fn columns_to_read(&self) -> Vec<&str> {
        let mut w: Vec<&str> = self.columns.iter().map(String::as_str).collect();
        if self.scores {
            w.push(self.time_column.as_str());
        }
        w
    }
}

/// What [`pca()`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct PcaOut {
    /// One row per component: `component` (1-based), `explained_variance` (channel unit²,
    /// dimensionless when standardised), `explained_variance_ratio` \[-\], then
    /// `<col>_loading` \[-\] per channel (unit vectors, largest entry positive).
    pub components: ColumnsOut,
    /// With scores: the time \[s\] and `pc<k>_score` (channel unit) per sample.
    pub scores: Option<ColumnsOut>,
    /// Number of samples.
    pub samples: usize,
    /// The scaling used.
    pub scaling: PcaScaling,
    /// Explained variance ratio per component.
    pub explained_variance_ratio: Vec<f64>,
}

/// The PCA of `cfg.columns`.
///
/// # Errors
/// A missing column; a constant column with standardisation (named); another `postproc`
/// error.
pub fn pca(table: &Table, cfg: &PcaConfig) -> Result<PcaOut> {
    let (n, p) = (table.len(), cfg.columns.len());
    let channels = cfg
        .columns
        .iter()
        .map(|c| table.column(c))
        .collect::<Result<Vec<_>>>()?;
    let record = ndarray::Array2::from_shape_fn((n, p), |(r, j)| channels[j][r]);
    let params = PcaParams {
        scaling: cfg.scaling,
    };
    let model = PcaModel::fit(record.view(), &params).map_err(|e| match e {
        PostprocError::Degenerate { start_sample, .. } => crate::invalid!(
            "pca: column '{}' is constant and cannot be standardised (drop it or leave out --standardise)",
            cfg.columns.get(start_sample).map_or("?", String::as_str)
        ),
        other => table.explain(other, None, "pca"),
    })?;
    let evr = model.explained_variance_ratio.to_vec();
    let mut components = ColumnsOut::new();
    components.push("component", (1..=p).map(|k| k as f64).collect());
    components.push("explained_variance", model.explained_variance.to_vec());
    components.push("explained_variance_ratio", evr.clone());
    for (i, name) in cfg.columns.iter().enumerate() {
        let loading = (0..p).map(|k| model.loadings[(i, k)]).collect();
        components.push(format!("{name}_loading"), loading);
    }
    let scores = if cfg.scores {
        let s = model.scores(record.view()).context("pca scores")?;
        let mut out = ColumnsOut::new();
        out.push(
            cfg.time_column.clone(),
            table.column(&cfg.time_column)?.to_vec(),
        );
        for k in 0..p {
            out.push(format!("pc{}_score", k + 1), s.column(k).to_vec());
        }
        Some(out)
    } else {
        None
    };
    Ok(PcaOut {
        components,
        scores,
        samples: n,
        scaling: cfg.scaling,
        explained_variance_ratio: evr,
    })
}

impl PcaOut {
    /// The summary the command line prints.
    pub fn summary(&self) -> String {
        let ratios: Vec<String> = self
            .explained_variance_ratio
            .iter()
            .map(|v| format!("{v:.6}"))
            .collect();
        format!(
            "pca: {} samples × {} channels ({}); explained variance ratio: {}\n",
            self.samples,
            self.explained_variance_ratio.len(),
            match self.scaling {
                PcaScaling::Standardised => "standardised",
                _ => "centred",
            },
            ratios.join(", ")
        )
    }
}
