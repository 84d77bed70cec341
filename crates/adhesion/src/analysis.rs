//! The signal methods of `postproc` on columns of any CSV record — Welch PSD
//! ([`psd()`]), continuous wavelet transform and its moving variance ([`wavelet()`]), the
//! output-regressor AR identification ([`regressor()`]), the traction-coefficient fits
//! ([`traction()`]), signal comparison metrics ([`compare()`]) and principal components
//! ([`pca()`]) — as `adhesion-cli analyze` runs them.
//!
//! A [`Table`] holds the input columns (all finite; read from a
//! [`ColumnReader`], or built from values). Each method takes the
//! table and its configuration, checks its windows against the record before any work, and
//! returns its output as values: a [`ColumnsOut`] (header and columns, written as CSV by
//! [`ColumnsOut::write_csv`] with the toolkit's number format) and the figures of its
//! summary (`summary()` gives the text the command line prints). Errors that point at a
//! sample name the line and time of the input. Messages name a parameter by its
//! command-line option (`--segment`, `--window`, …).
//!
//! ```
//! # fn main() -> adhesion::Result<()> {
//! use adhesion::analysis::{PsdConfig, Table, psd};
//! use adhesion::io::Columns;
//! let time: Vec<f64> = (0..1000).map(|k| k as f64 * 0.01).collect();
//! let x: Vec<f64> = time.iter().map(|t| (2.0 * std::f64::consts::PI * 5.0 * t).sin()).collect();
//! let table = Table::from_columns(
//!     "example",
//!     Columns { names: vec!["time_s".into(), "x".into()], data: vec![time, x], lines: (2..1002).collect() },
//! );
//! let cfg = PsdConfig { columns: vec!["x".into()], ..PsdConfig::default() };
//! let out = psd(&table, &cfg)?;
//! assert_eq!(out.columns.header, ["frequency_hz", "x_psd"]);
//! let mut csv = Vec::new();
//! out.columns.write_csv(&mut csv)?;
//! # Ok(())
//! # }
//! ```

mod compare;
mod pca;
mod psd;
mod regressor;
mod traction;
mod wavelet;

pub use compare::{CompareConfig, CompareOut, compare};
pub use pca::{PcaConfig, PcaOut, pca};
pub use psd::{Peak, PsdConfig, PsdOut, psd};
pub use regressor::{RegressorColumn, RegressorConfig, RegressorOut, regressor};
pub use traction::{LateralFit, SpeedSource, TractionConfig, TractionOut, YawFit, traction};
pub use wavelet::{ScaleChoice, WaveletConfig, WaveletOut, wavelet};

use crate::bail;
use crate::error::{Error, Result};
use crate::input::uniform_interval;
use crate::io::{ColumnReader, Columns};
use postproc::PostprocError;
use std::fmt::Write as _;

/// Columns of an input record (all finite when [read](Table::read)), with the source's
/// name for messages.
#[derive(Debug, Clone)]
pub struct Table {
    source: String,
    cols: Columns,
}

impl Table {
    /// Reads every row of `reader`, opened with the column names `wanted` (duplicates
    /// allowed, in that order), refusing NaN and infinity with the line, the column and the
    /// cell's text.
    ///
    /// # Errors
    /// A row that does not read, a value that is not finite, no data rows.
    pub fn read(mut reader: ColumnReader, wanted: &[&str]) -> Result<Self> {
        let source = reader.name().to_string();
        // File column of each wanted name (all present: `open` checked), for the raw text.
        let file_index: Vec<usize> = wanted
            .iter()
            .map(|w| reader.position(w).unwrap_or(0))
            .collect();
        let mut data = vec![Vec::new(); wanted.len()];
        let mut lines = Vec::new();
        let mut row = vec![0.0; wanted.len()];
        while let Some(line) = reader.next_row(&mut row)? {
            for (j, v) in row.iter().enumerate() {
                if !v.is_finite() {
                    bail!(
                        "{source}: line {line}, column '{}': '{}' is not a finite number; analyze needs finite values (fill or cut the gap first)",
                        wanted[j],
                        reader.text(file_index[j])
                    );
                }
                data[j].push(*v);
            }
            lines.push(line);
        }
        if lines.is_empty() {
            bail!("{source}: no data rows after the header");
        }
        let names = wanted.iter().map(|w| w.to_string()).collect();
        Ok(Self::from_columns(source, Columns { names, data, lines }))
    }

    /// A table of columns already in memory; `source` names it in messages. The methods
    /// refuse non-finite values where they use them.
    pub fn from_columns(source: impl Into<String>, cols: Columns) -> Self {
        Self {
            source: source.into(),
            cols,
        }
    }

    /// The source's name for messages (a file name, "standard input").
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.cols.lines.len()
    }

    /// True without rows.
    pub fn is_empty(&self) -> bool {
        self.cols.lines.is_empty()
    }

    /// The column of that name (the first, if a name was read twice).
    ///
    /// # Errors
    /// No column of that name.
    pub fn column(&self, name: &str) -> Result<&[f64]> {
        match self.cols.names.iter().position(|n| n == name) {
            Some(i) => Ok(&self.cols.data[i]),
            None => bail!(
                "{}: missing column '{name}' (columns present: {})",
                self.source,
                self.cols.names.join(", ")
            ),
        }
    }

    /// The uniform sample interval of the time column `name` \[s\].
    ///
    /// # Errors
    /// A missing column, fewer than 2 rows, a non-uniform or decreasing time.
    pub fn interval(&self, name: &str) -> Result<f64> {
        uniform_interval(&self.source, self.column(name)?, &self.cols.lines)
    }

    /// "line L, time_s = T s" of sample `k` (without the time when `time` is `None`), for
    /// messages.
    pub fn locate(&self, k: usize, time: Option<&[f64]>) -> String {
        let line = self
            .cols
            .lines
            .get(k)
            .map_or_else(|| "?".to_string(), |l| l.to_string());
        match time.and_then(|t| t.get(k)) {
            Some(t) => format!("line {line}, time_s = {t} s"),
            None => format!("line {line}"),
        }
    }

    /// A `postproc` error in terms of the input: the line and time of the sample it names,
    /// after `what` ("psd of x_n").
    pub fn explain(&self, e: PostprocError, time: Option<&[f64]>, what: &str) -> Error {
        match e {
            PostprocError::SingularWindow {
                what: regression,
                start_sample,
                ..
            } => crate::invalid!(
                "{what}: singular regression ({regression}) in the window starting at sample {start_sample} ({}): the regressors are zero or linearly dependent there; use --singular hold to keep the previous window's estimate",
                self.locate(start_sample, time)
            ),
            PostprocError::Degenerate {
                what: signal,
                quantity,
                start_sample,
            } => crate::invalid!(
                "{what}: {signal} has zero {quantity} in the window starting at sample {start_sample} ({}); the metric is undefined there",
                self.locate(start_sample, time)
            ),
            PostprocError::NonFiniteInput {
                what: signal,
                index,
            } => crate::invalid!(
                "{what}: {signal} is not finite at sample {index} ({})",
                self.locate(index, time)
            ),
            other => Error::from(other).context(what),
        }
    }
}

/// Output columns of equal length with their header names.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ColumnsOut {
    /// Column names, one per column.
    pub header: Vec<String>,
    /// The columns.
    pub columns: Vec<Vec<f64>>,
}

impl ColumnsOut {
    /// An empty table to [`push`](Self::push) columns to.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a column.
    pub fn push(&mut self, name: impl Into<String>, column: Vec<f64>) {
        self.header.push(name.into());
        self.columns.push(column);
    }

    /// The column of that name, if any.
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        let i = self.header.iter().position(|h| h == name)?;
        Some(&self.columns[i])
    }

    /// Number of rows (the length of the first column).
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// Writes the header and the rows as CSV, each value as [`format_value`] writes it.
    ///
    /// # Errors
    /// Writing fails.
    pub fn write_csv<W: std::io::Write>(&self, out: W) -> Result<()> {
        let mut w = csv::Writer::from_writer(out);
        w.write_record(&self.header)?;
        let mut buf = String::new();
        for r in 0..self.rows() {
            for c in &self.columns {
                format_value(c[r], &mut buf);
                w.write_field(&buf)?;
            }
            w.write_record(None::<&[u8]>)?;
        }
        w.flush()?;
        Ok(())
    }
}

/// Writes `v` into `buf` (cleared first) as the shortest text that reads back as the same
/// f64: plain decimals for magnitudes in \[1e-5, 1e15) and zero, exponent notation
/// otherwise (so 1e-20 is not written as 20 zeros). Negative zero is written as 0.
pub fn format_value(v: f64, buf: &mut String) {
    buf.clear();
    let v = v + 0.0;
    let a = v.abs();
    if a == 0.0 || (1e-5..1e15).contains(&a) {
        let _ = write!(buf, "{v}");
    } else {
        let _ = write!(buf, "{v:e}");
    }
}

/// A window in seconds as whole samples (rounded, as `postproc` rounds), checked against
/// the record length and a minimum; `flag` names it in messages.
fn window_samples(
    flag: &str,
    value_s: f64,
    ts: f64,
    record: usize,
    min: usize,
    why_min: &str,
) -> Result<usize> {
    let samples_f = (value_s / ts).round();
    let samples = if samples_f >= 1e12 {
        usize::MAX
    } else {
        samples_f as usize
    };
    if samples > record {
        bail!(
            "{flag} {value_s} s is {samples_f} samples at Ts = {ts} s, longer than the record ({record} samples, {} s)",
            record as f64 * ts
        );
    }
    if samples < min {
        bail!(
            "{flag} {value_s} s is {samples} samples at Ts = {ts} s; {why_min} needs at least {min}"
        );
    }
    Ok(samples)
}

/// Median of a copy of `x` (the project's one median, `fusion::evaluate::median`).
fn median_of(x: &[f64]) -> f64 {
    fusion::evaluate::median(&mut x.to_vec())
}

/// A wavelet as named on the command line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WaveletName {
    /// Real Morlet.
    Morlet,
    /// Complex Morlet; `None` parts come from --bandwidth / --centre-frequency.
    Cmor(Option<(f64, f64)>),
}

/// A wavelet name: `morlet` (`morl`), `cmor`, or `cmorB-C` with B, C > 0.
///
/// # Errors
/// Anything else.
pub fn parse_wavelet_name(s: &str) -> std::result::Result<WaveletName, String> {
    let bad = || format!("'{s}': use morlet, cmor, or cmorB-C with B, C > 0 (e.g. cmor1.5-1.0)");
    match s {
        "morlet" | "morl" => Ok(WaveletName::Morlet),
        "cmor" => Ok(WaveletName::Cmor(None)),
        _ => {
            let rest = s.strip_prefix("cmor").ok_or_else(bad)?;
            let (b, c) = rest.split_once('-').ok_or_else(bad)?;
            let b: f64 = b.parse().map_err(|_| bad())?;
            let c: f64 = c.parse().map_err(|_| bad())?;
            if !(b.is_finite() && b > 0.0 && c.is_finite() && c > 0.0) {
                return Err(bad());
            }
            Ok(WaveletName::Cmor(Some((b, c))))
        }
    }
}

impl WaveletName {
    /// The wavelet, with the complex Morlet's bandwidth and centre frequency from the name
    /// or else from `bandwidth` / `centre_frequency` (defaults 1.5 and 1.0).
    ///
    /// # Errors
    /// Parts given for the real Morlet, or given twice (in the name and separately).
    pub fn resolve(
        self,
        bandwidth: Option<f64>,
        centre_frequency: Option<f64>,
    ) -> Result<postproc::cwt::Wavelet> {
        use postproc::cwt::Wavelet;
        let cmor_parts = bandwidth.is_some() || centre_frequency.is_some();
        Ok(match self {
            WaveletName::Morlet if cmor_parts => {
                bail!("--bandwidth and --centre-frequency apply to --wavelet cmor only")
            }
            WaveletName::Morlet => Wavelet::Morlet,
            WaveletName::Cmor(Some(_)) if cmor_parts => bail!(
                "--wavelet cmorB-C already sets B and C; use --wavelet cmor with --bandwidth and --centre-frequency, or one of them"
            ),
            WaveletName::Cmor(parts) => {
                let (b, c) =
                    parts.unwrap_or((bandwidth.unwrap_or(1.5), centre_frequency.unwrap_or(1.0)));
                Wavelet::ComplexMorlet {
                    bandwidth: b,
                    centre_frequency: c,
                }
            }
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A table of `time_s` (k·ts, lines 2, 3, …) and the given columns.
    fn table(ts: f64, cols: &[(&str, Vec<f64>)]) -> Table {
        let n = cols[0].1.len();
        let mut names = vec!["time_s".to_string()];
        let mut data = vec![(0..n).map(|k| k as f64 * ts).collect::<Vec<_>>()];
        for (name, c) in cols {
            names.push(name.to_string());
            data.push(c.clone());
        }
        let lines = (2..n as u64 + 2).collect();
        Table::from_columns("test", Columns { names, data, lines })
    }

    #[test]
    fn values_are_written_shortest_with_exponents_outside_the_plain_range() {
        let mut b = String::new();
        for (v, want) in [
            (0.1, "0.1"),
            (-0.0, "0"),
            (0.0, "0"),
            (1e-5, "0.00001"),
            (9.99e-6, "9.99e-6"),
            (1e-20, "1e-20"),
            (123456.75, "123456.75"),
            (1e15, "1e15"),
            (-2.5e17, "-2.5e17"),
        ] {
            format_value(v, &mut b);
            assert_eq!(b, want, "{v}");
        }
        let mut out = ColumnsOut::new();
        out.push("a", vec![1.0, -0.0]);
        out.push("b", vec![1e-20, 0.5]);
        let mut csv = Vec::new();
        out.write_csv(&mut csv).unwrap();
        assert_eq!(String::from_utf8(csv).unwrap(), "a,b\n1,1e-20\n0,0.5\n");
    }

    #[test]
    fn reading_refuses_non_finite_values_naming_line_and_cell() {
        let text = "time_s,x\n0,1\n0.01,inf\n";
        let reader = ColumnReader::from_reader(
            Box::new(std::io::Cursor::new(text)),
            "t.csv".into(),
            &["time_s", "x"],
        )
        .unwrap();
        let e = Table::read(reader, &["time_s", "x"]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.csv: line 3, column 'x': 'inf' is not a finite number; analyze needs finite values (fill or cut the gap first)"
        );
        let reader = ColumnReader::from_reader(
            Box::new(std::io::Cursor::new("time_s,x\n0,1\n0.01,2\n")),
            "t.csv".into(),
            &["x", "time_s"],
        )
        .unwrap();
        let t = Table::read(reader, &["x", "time_s"]).unwrap();
        assert_eq!(t.column("x").unwrap(), [1.0, 2.0]);
        assert_eq!(t.interval("time_s").unwrap(), 0.01);
        assert_eq!(
            t.locate(1, Some(t.column("time_s").unwrap())),
            "line 3, time_s = 0.01 s"
        );
    }

    #[test]
    fn psd_of_a_sine_has_its_closed_form_peak_and_parseval_total() {
        // A·sin(2π·f0·t) with f0 on a bin (segment 2 s → 0.5 Hz bins, f0 = 5 Hz): the
        // one-sided density integrates to the variance A²/2, and with a Hann taper the
        // peak bin holds A²/2 ÷ (1.5·Δf) (equivalent noise bandwidth 1.5 bins).
        let (ts, amp, f0) = (0.01, 3.0, 5.0);
        let x: Vec<f64> = (0..4000)
            .map(|k| amp * (2.0 * PI * f0 * k as f64 * ts).sin())
            .collect();
        let t = table(ts, &[("x", x)]);
        let cfg = PsdConfig {
            columns: vec!["x".into()],
            welch: postproc::psd::WelchParams {
                segment_s: 2.0,
                ..Default::default()
            },
            ..PsdConfig::default()
        };
        let out = psd(&t, &cfg).unwrap();
        let f = out.columns.get("frequency_hz").unwrap();
        let p = out.columns.get("x_psd").unwrap();
        let df = f[1] - f[0];
        assert!((df - 0.5).abs() < 1e-12);
        let total: f64 = p.iter().sum::<f64>() * df;
        assert!((total / (amp * amp / 2.0) - 1.0).abs() < 1e-9, "{total}");
        let (f_peak, p_peak) = (out.peaks[0].frequency_hz, out.peaks[0].density);
        assert!((f_peak - f0).abs() < 1e-12);
        let want = amp * amp / 2.0 / (1.5 * df);
        assert!((p_peak / want - 1.0).abs() < 1e-9, "{p_peak} vs {want}");
        assert_eq!(out.segments, 1 + (4000 - 200) / 100);
    }

    #[test]
    fn regressor_of_a_geometric_sequence_gives_ln_r_over_ts() {
        let (ts, r) = (0.01, 0.99f64);
        let y: Vec<f64> = (0..600).map(|k| r.powi(k)).collect();
        let t = table(ts, &[("y", y)]);
        let cfg = RegressorConfig {
            columns: vec!["y".into()],
            ..RegressorConfig::default()
        };
        let out = regressor(&t, &cfg).unwrap();
        let want = r.ln() / ts;
        for v in out.columns.get("y_ar_eig_re_per_s").unwrap() {
            assert!((v - want).abs() < 1e-9 * want.abs(), "{v} vs {want}");
        }
        assert!((out.per_column[0].median_re_per_s - want).abs() < 1e-9 * want.abs());
        // The window check names the option and the record.
        let long = RegressorConfig {
            params: postproc::ar::ArParams {
                window_s: 100.0,
                ..Default::default()
            },
            ..cfg
        };
        let e = regressor(&t, &long).unwrap_err().to_string();
        assert!(e.starts_with("--window 100 s is 10000 samples"), "{e}");
    }

    #[test]
    fn compare_of_a_scaled_copy_has_the_closed_form_magnitude_error() {
        // c = 1.2·m: Sprague & Geers M = √(Σc²/Σm²) − 1 = 0.2, no phase error, and
        // R² = 1 − Σ(0.2·m)²/Σ(m − m̄)² for a zero-mean m.
        let m: Vec<f64> = (0..1000).map(|k| (k as f64 * 0.05).sin()).collect();
        let mean = m.iter().sum::<f64>() / m.len() as f64;
        let sst: f64 = m.iter().map(|v| (v - mean).powi(2)).sum();
        let sse: f64 = m.iter().map(|v| (0.2 * v).powi(2)).sum();
        let c: Vec<f64> = m.iter().map(|v| 1.2 * v).collect();
        let t = table(0.01, &[("m", m), ("c", c)]);
        let cfg = CompareConfig {
            time_column: "time_s".into(),
            reference: "m".into(),
            column: "c".into(),
            window_s: Some(1.0),
        };
        let out = compare(&t, &cfg).unwrap();
        let fig = |name: &str| out.figures.iter().find(|f| f.0 == name).unwrap().1;
        assert!((fig("sprague_geers_m") - 0.2).abs() < 1e-12);
        assert!(fig("sprague_geers_p").abs() < 1e-6);
        assert!((fig("r_squared") - (1.0 - sse / sst)).abs() < 1e-12);
        let moving = out.moving.as_ref().unwrap();
        let mm = moving.get("sprague_geers_m_moving").unwrap();
        assert!(mm[100..].iter().all(|v| (v - 0.2).abs() < 1e-9));
        assert!(out.report().contains("samples = 1000\n"));
    }

    #[test]
    fn median_of_keeps_the_summary_semantics() {
        assert_eq!(median_of(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median_of(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median_of(&[]).is_nan());
    }
}
