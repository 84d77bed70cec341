//! Continuous wavelet transform of columns at one scale (or all) and the trailing moving
//! variance of the coefficient (the paper's wavelet indicator).

use super::{ColumnsOut, Table, window_samples};
use crate::bail;
use crate::error::{Error, Result};
use postproc::PostprocError;
use postproc::cwt::{CoefficientPart, CwtParams, CwtPlan};
use postproc::moving::{MovingStats, VarianceNormalisation};
use std::fmt::Write as _;

/// Which scales [`wavelet()`] writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScaleChoice {
    /// One scale, 1-based (the paper's 16th is 0.456 Hz with the default set).
    One(usize),
    /// Every scale of the set.
    All,
}

/// What [`wavelet()`] computes.
#[derive(Debug, Clone, PartialEq)]
pub struct WaveletConfig {
    /// The time column \[s\] (uniform).
    pub time_column: String,
    /// The columns to analyse.
    pub columns: Vec<String>,
    /// Wavelet, scale set, normalisation, edges, kernel.
    pub cwt: CwtParams,
    /// The scales written.
    pub scales: ScaleChoice,
    /// Trailing moving-variance window \[s\]: at least 2 samples and at most the record.
    pub variance_window_s: f64,
    /// Known irregularity rms \[m\] the coefficient is divided by before the variance.
    pub irregularity_rms: Option<f64>,
    /// The part of the coefficient written and fed to the variance.
    pub part: CoefficientPart,
}

impl Default for WaveletConfig {
    fn default() -> Self {
        Self {
            time_column: "time_s".into(),
            columns: Vec::new(),
            cwt: CwtParams::default(),
            scales: ScaleChoice::One(16),
            variance_window_s: 3.0,
            irregularity_rms: None,
            part: CoefficientPart::Real,
        }
    }
}

impl WaveletConfig {
    /// The input columns to read, in order: the time, then the analysed columns.
    pub fn columns_to_read(&self) -> Vec<&str> {
        let mut w = vec![self.time_column.as_str()];
        w.extend(self.columns.iter().map(String::as_str));
        w
    }
}

/// What [`wavelet()`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct WaveletOut {
    /// The time \[s\], then per column and written scale K (1-based) `<col>_cwt_s<K>` and
    /// `<col>_cwt_var_s<K>`.
    pub columns: ColumnsOut,
    /// Sample interval \[s\].
    pub sample_interval_s: f64,
    /// The variance window in samples.
    pub variance_window_samples: usize,
    /// The irregularity rms the coefficients were divided by \[m\].
    pub irregularity_rms: Option<f64>,
    /// Every scale of the set, in samples.
    pub scales_samples: Vec<f64>,
    /// Their pseudo-frequencies \[Hz\].
    pub frequencies_hz: Vec<f64>,
    /// The written scales, 0-based.
    pub written: Vec<usize>,
}

/// The CWT of each of `cfg.columns` over the whole record (centred, non-causal) and the
/// trailing population variance of the chosen part of the coefficient.
///
/// # Errors
/// A missing column, a non-uniform time, a window or scale out of range (a maximum
/// frequency above Nyquist is named as such), a `postproc` error (with the line and time of
/// the sample it names).
pub fn wavelet(table: &Table, cfg: &WaveletConfig) -> Result<WaveletOut> {
    let time = table.column(&cfg.time_column)?;
    let ts = table.interval(&cfg.time_column)?;
    let n = table.len();
    let var_w = window_samples(
        "--variance-window",
        cfg.variance_window_s,
        ts,
        n,
        2,
        "a moving variance",
    )?;
    let mut plan = CwtPlan::new(&cfg.cwt, ts, n).map_err(|e| match e {
        PostprocError::ParameterOutOfRange {
            parameter: "max_frequency_hz",
            value,
            ..
        } => crate::invalid!(
            "--max-frequency {value} Hz is above the Nyquist frequency {} Hz of this record (Ts = {ts} s)",
            0.5 / ts
        ),
        other => Error::from(other).context("wavelet"),
    })?;
    let count = plan.n_scales();
    let written: Vec<usize> = match cfg.scales {
        ScaleChoice::All => (0..count).collect(),
        ScaleChoice::One(k) if (1..=count).contains(&k) => vec![k - 1],
        ScaleChoice::One(k) => bail!(
            "--scale-index {k} is out of range: the scale set has {count} scales (1 to {count})"
        ),
    };
    let inv_rms = cfg.irregularity_rms.map_or(1.0, |r| 1.0 / r);
    let mut stats = MovingStats::with_window_samples(var_w, VarianceNormalisation::Population);

    let mut columns = ColumnsOut::new();
    columns.push(cfg.time_column.clone(), time.to_vec());
    let mut coef = vec![Default::default(); n];
    for name in &cfg.columns {
        let x = table.column(name)?;
        let explain = |e| table.explain(e, Some(time), &format!("wavelet of {name}"));
        let all = match cfg.scales {
            ScaleChoice::All => Some(plan.transform(x).map_err(explain)?),
            ScaleChoice::One(_) => {
                plan.scale_into(x, written[0], &mut coef).map_err(explain)?;
                None
            }
        };
        for &k in &written {
            let w: &[_] = match &all {
                Some(all) => &all[k * n..(k + 1) * n],
                None => &coef,
            };
            let mut c_out = vec![0.0; n];
            let mut v_out = vec![0.0; n];
            stats.reset();
            for ((c, co), vo) in w.iter().zip(c_out.iter_mut()).zip(v_out.iter_mut()) {
                let v = match cfg.part {
                    CoefficientPart::Magnitude => c.norm(),
                    _ => c.re,
                } * inv_rms;
                *co = v;
                *vo = stats.push(v).variance;
            }
            columns.push(format!("{name}_cwt_s{}", k + 1), c_out);
            columns.push(format!("{name}_cwt_var_s{}", k + 1), v_out);
        }
    }
    Ok(WaveletOut {
        columns,
        sample_interval_s: ts,
        variance_window_samples: var_w,
        irregularity_rms: cfg.irregularity_rms,
        scales_samples: plan.scales_samples().to_vec(),
        frequencies_hz: plan.frequencies_hz(),
        written,
    })
}

impl WaveletOut {
    /// The summary the command line prints: the scales and their pseudo-frequencies, the
    /// written ones marked `*`.
    pub fn summary(&self) -> String {
        let var_w = self.variance_window_samples;
        let mut s = format!(
            "wavelet: {} scales, variance window {var_w} samples ({} s){}\n",
            self.scales_samples.len(),
            var_w as f64 * self.sample_interval_s,
            self.irregularity_rms
                .map_or_else(String::new, |r| format!(", coefficients divided by {r} m"))
        );
        for (k, (sc, f)) in self
            .scales_samples
            .iter()
            .zip(&self.frequencies_hz)
            .enumerate()
        {
            let mark = if self.written.contains(&k) { " *" } else { "" };
            let _ = writeln!(
                s,
                "  scale {:>3}: {sc:.4} samples, pseudo-frequency {f:.6} Hz{mark}",
                k + 1
            );
        }
        s
    }
}
