//! Welch power spectral density of columns.

use super::{ColumnsOut, Table, window_samples};
use crate::error::{Result, ResultExt as _};
use postproc::psd::{WelchParams, WelchPlan};
use std::fmt::Write as _;

/// What [`psd()`] computes.
#[derive(Debug, Clone, PartialEq)]
pub struct PsdConfig {
    /// The time column \[s\] (uniform).
    pub time_column: String,
    /// The columns to analyse.
    pub columns: Vec<String>,
    /// Segment, overlap, taper, detrending.
    pub welch: WelchParams,
}

impl Default for PsdConfig {
    fn default() -> Self {
        Self {
            time_column: "time_s".into(),
            columns: Vec::new(),
            welch: WelchParams::default(),
        }
    }
}

impl PsdConfig {
    /// The input columns to read, in order: the time, then the analysed columns.
    pub fn columns_to_read(&self) -> Vec<&str> {
        let mut w = vec![self.time_column.as_str()];
        w.extend(self.columns.iter().map(String::as_str));
        w
    }
}

/// What [`psd()`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct PsdOut {
    /// `frequency_hz` \[Hz\], then `<col>_psd` \[unit²/Hz\] per column (one-sided density).
    pub columns: ColumnsOut,
    /// Sample interval \[s\].
    pub sample_interval_s: f64,
    /// Number of segments averaged.
    pub segments: usize,
    /// Segment length in samples.
    pub segment_samples: usize,
    /// Overlap in samples.
    pub overlap_samples: usize,
    /// Per column, its largest bin (DC excluded).
    pub peaks: Vec<Peak>,
}

/// The largest bin of a spectrum.
#[derive(Debug, Clone, PartialEq)]
pub struct Peak {
    /// The column.
    pub column: String,
    /// Its frequency \[Hz\].
    pub frequency_hz: f64,
    /// Its density \[unit²/Hz\].
    pub density: f64,
}

/// Welch PSD of each of `cfg.columns`; the segment must hold 4 samples and fit the record.
///
/// # Errors
/// A missing column, a non-uniform time, a segment out of range, a `postproc` error (with
/// the line and time of the sample it names).
pub fn psd(table: &Table, cfg: &PsdConfig) -> Result<PsdOut> {
    let time = table.column(&cfg.time_column)?;
    let ts = table.interval(&cfg.time_column)?;
    let n = table.len();
    window_samples(
        "--segment",
        cfg.welch.segment_s,
        ts,
        n,
        4,
        "a Welch segment",
    )?;
    let mut plan = WelchPlan::new(&cfg.welch, ts).context("psd")?;
    let freqs = plan.frequencies_hz();
    let mut columns = ColumnsOut::new();
    let mut peaks = Vec::with_capacity(cfg.columns.len());
    columns.push("frequency_hz", freqs.clone());
    for name in &cfg.columns {
        let mut p = vec![0.0; plan.n_bins()];
        plan.psd_into(table.column(name)?, &mut p)
            .map_err(|e| table.explain(e, Some(time), &format!("psd of {name}")))?;
        let k = (1..p.len())
            .max_by(|&i, &j| p[i].total_cmp(&p[j]))
            .unwrap_or(0);
        peaks.push(Peak {
            column: name.clone(),
            frequency_hz: freqs[k],
            density: p[k],
        });
        columns.push(format!("{name}_psd"), p);
    }
    Ok(PsdOut {
        columns,
        sample_interval_s: ts,
        segments: plan.n_segments(n),
        segment_samples: plan.segment_samples(),
        overlap_samples: plan.overlap_samples(),
        peaks,
    })
}

impl PsdOut {
    /// The summary the command line prints (segments, resolution, each column's peak).
    pub fn summary(&self) -> String {
        let seg_s = self.segment_samples as f64 * self.sample_interval_s;
        let mut s = format!(
            "psd: {} segments of {} samples ({} s), overlap {} samples, resolution {} Hz\n",
            self.segments,
            self.segment_samples,
            seg_s,
            self.overlap_samples,
            1.0 / seg_s
        );
        for p in &self.peaks {
            let _ = writeln!(
                s,
                "  {}: peak {} {} at {} Hz (DC excluded)",
                p.column,
                p.density,
                crate::schema::psd_unit_of(&p.column),
                p.frequency_hz
            );
        }
        s
    }
}
