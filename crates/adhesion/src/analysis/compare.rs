//! Comparison of a column with a reference column: R², Sprague & Geers M, P, C and
//! Russell's RM, RP, RC over the whole record, and optionally their trailing moving form.

use super::{ColumnsOut, Table, window_samples};
use crate::error::Result;
use postproc::metrics::{
    SpragueGeers, moving_r_squared_into, moving_sprague_geers_into, r_squared, russell,
    sprague_geers,
};
use std::fmt::Write as _;

/// What [`compare()`] computes.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareConfig {
    /// The time column \[s\] (uniform; read only with a window).
    pub time_column: String,
    /// The reference ("measured") column.
    pub reference: String,
    /// The compared ("computed") column.
    pub column: String,
    /// Trailing window of the moving metrics \[s\]: at least 2 samples and at most the
    /// record; `None` for the whole-record figures only.
    pub window_s: Option<f64>,
}

impl CompareConfig {
    /// The input columns to read, in order: the reference, the column, the time (with a
    /// window).
    pub fn columns_to_read(&self) -> Vec<&str> {
        let mut w = vec![self.reference.as_str(), self.column.as_str()];
        if self.window_s.is_some() {
            w.push(self.time_column.as_str());
        }
        w
    }
}

/// What [`compare()`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareOut {
    /// The reference column.
    pub reference: String,
    /// The compared column.
    pub column: String,
    /// Number of samples.
    pub samples: usize,
    /// The whole-record figures by name: `r_squared`, `sprague_geers_m`, `_p`, `_c`,
    /// `russell_rm`, `_rp`, `_rc` (dimensionless).
    pub figures: Vec<(&'static str, f64)>,
    /// With a window: the time \[s\], `r_squared_moving`, `sprague_geers_m_moving`,
    /// `sprague_geers_p_moving`, `sprague_geers_c_moving`.
    pub moving: Option<ColumnsOut>,
}

/// The metrics of `cfg.column` against `cfg.reference`.
///
/// # Errors
/// A missing column, a degenerate signal (zero variance or energy, named with the line of
/// the window), a non-uniform time or a window out of range (with a window).
pub fn compare(table: &Table, cfg: &CompareConfig) -> Result<CompareOut> {
    let (m, c) = (table.column(&cfg.reference)?, table.column(&cfg.column)?);
    let time = match cfg.window_s {
        Some(_) => Some(table.column(&cfg.time_column)?),
        None => None,
    };
    let what = format!("compare {} against {}", cfg.column, cfg.reference);
    let explain = |e| table.explain(e, time, &what);
    let r2 = r_squared(m, c).map_err(explain)?;
    let sg = sprague_geers(m, c).map_err(explain)?;
    let ru = russell(m, c).map_err(explain)?;
    let figures = vec![
        ("r_squared", r2),
        ("sprague_geers_m", sg.magnitude),
        ("sprague_geers_p", sg.phase),
        ("sprague_geers_c", sg.comprehensive),
        ("russell_rm", ru.magnitude),
        ("russell_rp", ru.phase),
        ("russell_rc", ru.comprehensive),
    ];
    let n = table.len();
    let moving = match (cfg.window_s, time) {
        (Some(window_s), Some(time)) => {
            let ts = table.interval(&cfg.time_column)?;
            window_samples("--window", window_s, ts, n, 2, "a moving metric")?;
            let mut r2m = vec![0.0; n];
            moving_r_squared_into(m, c, window_s, ts, &mut r2m).map_err(explain)?;
            let mut sgm = vec![SpragueGeers::default(); n];
            moving_sprague_geers_into(m, c, window_s, ts, &mut sgm).map_err(explain)?;
            let mut out = ColumnsOut::new();
            out.push(cfg.time_column.clone(), time.to_vec());
            out.push("r_squared_moving", r2m);
            out.push(
                "sprague_geers_m_moving",
                sgm.iter().map(|g| g.magnitude).collect(),
            );
            out.push(
                "sprague_geers_p_moving",
                sgm.iter().map(|g| g.phase).collect(),
            );
            out.push(
                "sprague_geers_c_moving",
                sgm.iter().map(|g| g.comprehensive).collect(),
            );
            Some(out)
        }
        _ => None,
    };
    Ok(CompareOut {
        reference: cfg.reference.clone(),
        column: cfg.column.clone(),
        samples: n,
        figures,
        moving,
    })
}

impl CompareOut {
    /// The whole-record figures as `name = value` lines (what the command line prints).
    pub fn report(&self) -> String {
        let mut s = format!(
            "reference = {}\ncolumn = {}\nsamples = {}\n",
            self.reference, self.column, self.samples
        );
        for (name, v) in &self.figures {
            let _ = writeln!(s, "{name} = {}", v + 0.0);
        }
        s
    }
}
