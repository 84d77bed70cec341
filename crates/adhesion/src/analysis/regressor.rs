//! Output-regressor identification: a moving-window AR(n) fit of a column from its own
//! lagged values and the real part of its dominant continuous-time eigenvalue.

use super::{ColumnsOut, Table, median_of, window_samples};
use crate::bail;
use crate::error::{Result, ResultExt as _};
use postproc::ar::{ArIdentifier, ArParams};

/// What [`regressor()`] computes.
#[derive(Debug, Clone, PartialEq)]
pub struct RegressorConfig {
    /// The time column \[s\] (uniform).
    pub time_column: String,
    /// The columns to analyse.
    pub columns: Vec<String>,
    /// Order, window, averaging, singular-window policy.
    pub params: ArParams,
    /// Also return the coefficients θ1 … θn.
    pub coefficients: bool,
}

impl Default for RegressorConfig {
    fn default() -> Self {
        Self {
            time_column: "time_s".into(),
            columns: Vec::new(),
            params: ArParams::default(),
            coefficients: false,
        }
    }
}

impl RegressorConfig {
    /// The input columns to read, in order: the time, then the analysed columns.
    pub fn columns_to_read(&self) -> Vec<&str> {
        let mut w = vec![self.time_column.as_str()];
        w.extend(self.columns.iter().map(String::as_str));
        w
    }
}

/// The figures of one column's fit.
#[derive(Debug, Clone, PartialEq)]
pub struct RegressorColumn {
    /// The column.
    pub column: String,
    /// First sample with a complete, solvable window (earlier samples repeat its value).
    pub first_valid_sample: usize,
    /// "line L, time_s = T s" of that sample.
    pub first_valid_at: String,
    /// Singular windows that held the previous estimate.
    pub singular_windows: usize,
    /// Median of the eigenvalue's real part from the first valid sample on \[1/s\].
    pub median_re_per_s: f64,
}

/// What [`regressor()`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct RegressorOut {
    /// The time \[s\], then per column `<col>_ar_eig_re_per_s` and
    /// `<col>_ar_eig_re_avg_per_s` \[1/s\] (and `<col>_ar_theta<k>` with coefficients).
    pub columns: ColumnsOut,
    /// Equations per window.
    pub window_samples: usize,
    /// The model order.
    pub order: usize,
    /// One entry per analysed column.
    pub per_column: Vec<RegressorColumn>,
}

/// The AR fit of each of `cfg.columns` over trailing windows.
///
/// # Errors
/// A missing column, a non-uniform time, a window out of range or too few samples for the
/// order, a singular window under [`SingularPolicy::Error`](postproc::lsq::SingularPolicy),
/// another `postproc` error (each naming the line and time of the sample).
pub fn regressor(table: &Table, cfg: &RegressorConfig) -> Result<RegressorOut> {
    let time = table.column(&cfg.time_column)?;
    let ts = table.interval(&cfg.time_column)?;
    let n = table.len();
    let order = cfg.params.order;
    let w = window_samples(
        "--window",
        cfg.params.window_s,
        ts,
        n,
        order + 1,
        &format!("an AR({order}) fit (order + 1 equations)"),
    )?;
    if n < w + order {
        bail!(
            "too few samples for the order: the record has {n} samples; an AR({order}) fit over a {w}-sample window needs at least {} (window + order); shorten --window or lower --order",
            w + order
        );
    }
    window_samples(
        "--average",
        cfg.params.average_s,
        ts,
        n,
        1,
        "a moving average",
    )?;
    let mut id = ArIdentifier::new(&cfg.params, ts).context("regressor")?;
    let mut columns = ColumnsOut::new();
    columns.push(cfg.time_column.clone(), time.to_vec());
    let mut per_column = Vec::with_capacity(cfg.columns.len());
    for name in &cfg.columns {
        let mut re = vec![0.0; n];
        let mut avg = vec![0.0; n];
        let mut theta = cfg.coefficients.then(|| vec![0.0; n * order]);
        let summary = id
            .process_into(table.column(name)?, &mut re, &mut avg, theta.as_deref_mut())
            .map_err(|e| table.explain(e, Some(time), &format!("regressor on {name}")))?;
        let first = summary.first_valid_sample;
        per_column.push(RegressorColumn {
            column: name.clone(),
            first_valid_sample: first,
            first_valid_at: table.locate(first, Some(time)),
            singular_windows: summary.singular_windows,
            median_re_per_s: median_of(&re[first..]),
        });
        columns.push(format!("{name}_ar_eig_re_per_s"), re);
        columns.push(format!("{name}_ar_eig_re_avg_per_s"), avg);
        if let Some(th) = theta {
            for k in 0..order {
                let col = th.iter().skip(k).step_by(order).copied().collect();
                columns.push(format!("{name}_ar_theta{}", k + 1), col);
            }
        }
    }
    Ok(RegressorOut {
        columns,
        window_samples: w,
        order,
        per_column,
    })
}

impl RegressorOut {
    /// The summary the command line prints, one line per column.
    pub fn summary(&self) -> String {
        let (order, w) = (self.order, self.window_samples);
        self.per_column
            .iter()
            .map(|c| {
                format!(
                    "regressor {}: AR({order}), {w} equations per window, first complete window ends at sample {} ({}), {} singular windows held; median Re λ {} 1/s\n",
                    c.column,
                    c.first_valid_sample,
                    c.first_valid_at,
                    c.singular_windows,
                    c.median_re_per_s
                )
            })
            .collect()
    }
}
