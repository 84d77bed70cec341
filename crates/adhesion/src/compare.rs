//! Two runs over the same section of track (e.g. yesterday's and today's estimates)
//! aligned by distance and compared by moving R² and Sprague & Geers metrics
//! (`fusion::traversal`, `docs/compare.md`): the comparison as values, its report and its
//! per-distance CSV.
//!
//! Both runs need `distance_m` (strictly increasing; a row that is not is refused naming
//! its line) and the compared columns (default: every estimate column
//! `ws{1..4}_force_lat_est_n`, `ws{1..4}_torque_yaw_est_nm` present in both, see
//! [`default_columns`]). Values must be finite.
//!
//! CSV columns: `distance_m` (reference frame), then per compared column `<col>_r2`,
//! `<col>_sg_m`, `<col>_sg_p`, `<col>_sg_c` (dimensionless), and `sg_c_max` (largest C
//! over the columns, what the regions are found on).

use crate::bail;
use crate::error::{Error, Result, ResultExt as _};
use crate::io::ColumnReader;
use fusion::traversal::{CompareParams, Run, compare_runs};
use fusion::{FusionError, TraversalComparison};
use postproc::metrics::{SpragueGeers, r_squared, sprague_geers};
use std::fmt::Write as _;
use std::io::Write;

/// One run: distances and the compared columns, with the line of each row.
#[derive(Debug, Clone)]
pub struct RunData {
    /// The source's name for messages.
    pub name: String,
    /// `distance_m` of each row \[m\].
    pub distance_m: Vec<f64>,
    /// One vector per compared column.
    pub columns: Vec<Vec<f64>>,
    /// The line number of each row.
    pub lines: Vec<u64>,
}

impl RunData {
    /// Reads `distance_m` and `columns` from `reader` (opened with no wanted columns).
    ///
    /// # Errors
    /// A missing column (the columns present listed), a cell that is not a finite number
    /// (its line and column named), fewer than 2 rows.
    pub fn read(mut reader: ColumnReader, columns: &[String]) -> Result<Self> {
        let name = reader.name().to_string();
        let mut wanted: Vec<&str> = vec!["distance_m"];
        wanted.extend(columns.iter().map(String::as_str));
        let mut idx = Vec::with_capacity(wanted.len());
        for w in &wanted {
            match reader.position(w) {
                Some(i) => idx.push(i),
                None => bail!(
                    "{name}: missing column '{w}' (columns present: {})",
                    reader.headers().join(", ")
                ),
            }
        }
        let mut row = vec![0.0; wanted.len()];
        let mut distance = Vec::new();
        let mut cols = vec![Vec::new(); columns.len()];
        let mut lines = Vec::new();
        while let Some(line) = reader.next_row(&mut [])? {
            reader.numbers_at(&idx, &mut row)?;
            for (j, v) in row.iter().enumerate() {
                if !v.is_finite() {
                    bail!(
                        "{name}: line {line}, column '{}': {v} is not a finite number; compare needs finite values (fill or cut the gap first)",
                        wanted[j]
                    );
                }
            }
            distance.push(row[0]);
            for (c, v) in cols.iter_mut().zip(&row[1..]) {
                c.push(*v);
            }
            lines.push(line);
        }
        if lines.len() < 2 {
            bail!("{name}: needs at least 2 data rows");
        }
        Ok(Self {
            name,
            distance_m: distance,
            columns: cols,
            lines,
        })
    }
}

/// The default compared columns: the [`crate::schema::estimate_force_columns`] present in both runs. Each run
/// is `(name, header)`; a header of `None` (not known yet, e.g. standard input, whose
/// header cannot be read twice) accepts every column, and reading that run then reports
/// a missing one.
///
/// # Errors
/// No estimate column in both.
pub fn default_columns(
    reference: (&str, Option<&[String]>),
    other: (&str, Option<&[String]>),
) -> Result<Vec<String>> {
    let chosen: Vec<String> = crate::schema::estimate_force_columns()
        .into_iter()
        .filter(|c| {
            [reference.1, other.1]
                .iter()
                .all(|h| h.is_none_or(|h| h.contains(c)))
        })
        .collect();
    if chosen.is_empty() {
        bail!(
            "no estimate columns (ws1_force_lat_est_n ... ws4_torque_yaw_est_nm) in both {} and {}; name the columns with --column",
            reference.0,
            other.0
        );
    }
    Ok(chosen)
}

/// A comparison of two runs.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// The compared columns.
    pub columns: Vec<String>,
    /// The parameters.
    pub params: CompareParams,
    /// The reference run's name.
    pub reference_name: String,
    /// The other run's name.
    pub other_name: String,
    /// The aligned runs, moving metrics and regions of change.
    pub result: TraversalComparison,
}

/// One column's metrics over the whole overlap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WholeOverlap {
    /// R² (reference as measured).
    pub r_squared: f64,
    /// Sprague & Geers metrics.
    pub sprague_geers: SpragueGeers,
    /// Smallest moving R².
    pub min_moving_r2: f64,
}

/// Compares `other` with `reference` over their `columns` (the columns the runs were read
/// with, [`RunData::read`]).
///
/// # Errors
/// A distance that does not increase strictly (file and line named), a failing metric
/// (column and window named), parameters out of range or runs that do not overlap.
pub fn compare(
    reference: &RunData,
    other: &RunData,
    columns: &[String],
    params: &CompareParams,
) -> Result<Comparison> {
    let rc: Vec<&[f64]> = reference.columns.iter().map(Vec::as_slice).collect();
    let oc: Vec<&[f64]> = other.columns.iter().map(Vec::as_slice).collect();
    let ref_run = Run {
        distance_m: &reference.distance_m,
        columns: &rc,
    };
    let other_run = Run {
        distance_m: &other.distance_m,
        columns: &oc,
    };
    let result = compare_runs(&ref_run, &other_run, params).map_err(|e| match e {
        FusionError::NotIncreasing {
            what,
            sample,
            value,
            previous,
        } => {
            let f = if what.starts_with("reference") {
                reference
            } else {
                other
            };
            crate::invalid!(
                "{}: line {}: distance_m = {value} after {previous}; distance must increase strictly (cut standstills first)",
                f.name,
                f.lines[sample as usize]
            )
        }
        FusionError::Metric {
            column,
            distance_m,
            source,
            ..
        } => crate::invalid!(
            "column '{}': {source} in the window starting at {distance_m} m",
            columns[column]
        ),
        e => Error::from(e).context("compare"),
    })?;
    Ok(Comparison {
        columns: columns.to_vec(),
        params: *params,
        reference_name: reference.name.clone(),
        other_name: other.name.clone(),
        result,
    })
}

impl Comparison {
    /// Writes the per-distance CSV (see the module docs) to `out`, line by line.
    ///
    /// # Errors
    /// A write error.
    pub fn write_csv(&self, out: &mut dyn Write) -> Result<()> {
        let r = &self.result;
        let mut line = String::from("distance_m");
        for c in &self.columns {
            let _ = write!(line, ",{c}_r2,{c}_sg_m,{c}_sg_p,{c}_sg_c");
        }
        line.push_str(",sg_c_max\n");
        out.write_all(line.as_bytes())?;
        for (i, d) in r.aligned.distance_m.iter().enumerate() {
            line.clear();
            let _ = write!(line, "{}", d + 0.0);
            let mut cmax = f64::NEG_INFINITY;
            for m in &r.columns {
                let _ = write!(
                    line,
                    ",{},{},{},{}",
                    m.r_squared[i] + 0.0,
                    m.sg_m[i] + 0.0,
                    m.sg_p[i] + 0.0,
                    m.sg_c[i] + 0.0
                );
                cmax = cmax.max(m.sg_c[i]);
            }
            let _ = writeln!(line, ",{}", cmax + 0.0);
            out.write_all(line.as_bytes())?;
        }
        Ok(())
    }

    /// Each column's metrics over the whole overlap.
    ///
    /// # Errors
    /// A metric that cannot be computed (e.g. a constant reference), the column named.
    pub fn whole_overlap(&self) -> Result<Vec<WholeOverlap>> {
        let a = &self.result.aligned;
        self.columns
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let what = || format!("column '{c}' over the whole overlap");
                Ok(WholeOverlap {
                    r_squared: r_squared(&a.reference[k], &a.other[k]).with_context(what)?,
                    sprague_geers: sprague_geers(&a.reference[k], &a.other[k])
                        .with_context(what)?,
                    min_moving_r2: self.result.columns[k]
                        .r_squared
                        .iter()
                        .copied()
                        .fold(f64::INFINITY, f64::min),
                })
            })
            .collect()
    }

    /// The readable report: the runs and the grid, the whole-overlap metrics per column,
    /// and the regions of change.
    ///
    /// # Errors
    /// As [`Comparison::whole_overlap`].
    pub fn report(&self) -> Result<String> {
        let (r, p) = (&self.result, &self.params);
        let a = &r.aligned;
        let n = a.distance_m.len();
        let mut s = String::new();
        let _ = writeln!(
            s,
            "reference {}, compared {} (offset {} m)",
            self.reference_name, self.other_name, p.offset_m
        );
        let _ = writeln!(
            s,
            "overlap {:.2}–{:.2} m: {n} points every {:.4} m; {:?} window of {} m = {} points",
            a.distance_m[0],
            a.distance_m[n - 1],
            a.step_m,
            p.alignment,
            p.window_m,
            r.window_points
        );
        let _ = writeln!(s, "whole overlap:");
        let _ = writeln!(
            s,
            "  {:<24} {:>8} {:>8} {:>8} {:>8} {:>12}",
            "column", "r2", "sg_m", "sg_p", "sg_c", "min_r2"
        );
        for (c, w) in self.columns.iter().zip(self.whole_overlap()?) {
            let sg = w.sprague_geers;
            let _ = writeln!(
                s,
                "  {c:<24} {:>8.4} {:>8.4} {:>8.4} {:>8.4} {:>12.4}",
                w.r_squared, sg.magnitude, sg.phase, sg.comprehensive, w.min_moving_r2
            );
        }
        let _ = writeln!(
            s,
            "regions of change (Sprague & Geers C > {} over at least {} m): {}",
            p.threshold_c,
            p.min_region_m,
            r.regions.len()
        );
        for g in &r.regions {
            let _ = writeln!(
                s,
                "  {:.1}–{:.1} m ({:.1} m): peak C {:.3} at {:.1} m in {}",
                g.start_m,
                g.end_m,
                g.end_m - g.start_m,
                g.peak_c,
                g.peak_m,
                self.columns[g.peak_column]
            );
        }
        Ok(s)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn reader(text: String) -> ColumnReader {
        ColumnReader::from_reader(Box::new(std::io::Cursor::new(text)), "t.csv".into(), &[])
            .unwrap()
    }

    /// A run of 401 points every 0.5 m of `f(d)` in column `x`.
    fn run(f: impl Fn(f64) -> f64) -> RunData {
        let mut s = String::from("distance_m,x,y\n");
        for i in 0..401 {
            let d = 0.5 * i as f64;
            let _ = writeln!(s, "{d},{},0", f(d));
        }
        RunData::read(reader(s), &["x".to_string()]).unwrap()
    }

    /// Identical runs agree everywhere; a run that differs over 100–140 m has one region
    /// of change there.
    #[test]
    fn finds_the_region_where_two_runs_differ() {
        let wave = |d: f64| (0.7 * d).sin() + 0.5 * (1.9 * d).sin();
        let reference = run(wave);
        let params = CompareParams {
            window_m: 10.0,
            ..CompareParams::default()
        };
        let cols = ["x".to_string()];
        let same = compare(&reference, &reference, &cols, &params).unwrap();
        assert!(same.result.regions.is_empty());
        let w = &same.whole_overlap().unwrap()[0];
        assert!((w.r_squared - 1.0).abs() < 1e-12 && w.sprague_geers.comprehensive < 1e-9);
        let changed = run(|d| {
            if (100.0..140.0).contains(&d) {
                -3.0 * wave(d)
            } else {
                wave(d)
            }
        });
        let c = compare(&reference, &changed, &cols, &params).unwrap();
        assert_eq!(c.result.regions.len(), 1, "{:?}", c.result.regions);
        let g = c.result.regions[0];
        assert!(g.start_m > 85.0 && g.end_m < 155.0, "{g:?}");
        let mut csv = Vec::new();
        c.write_csv(&mut csv).unwrap();
        let csv = String::from_utf8(csv).unwrap();
        assert!(csv.starts_with("distance_m,x_r2,x_sg_m,x_sg_p,x_sg_c,sg_c_max\n"));
        assert_eq!(csv.lines().count(), c.result.aligned.distance_m.len() + 1);
        assert!(c.report().unwrap().contains("regions of change"));
    }

    #[test]
    fn refuses_bad_runs_naming_the_line() {
        let e =
            RunData::read(reader("distance_m,x\n0,1\n1,nan\n".into()), &["x".into()]).unwrap_err();
        assert!(
            e.to_string().starts_with("t.csv: line 3, column 'x': NaN"),
            "{e}"
        );
        let e = RunData::read(reader("distance_m,x\n0,1\n".into()), &["z".into()]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.csv: missing column 'z' (columns present: distance_m, x)"
        );
        let back = RunData::read(
            reader("distance_m,x\n0,1\n2,2\n1,3\n".into()),
            &["x".into()],
        )
        .unwrap();
        let e = compare(&back, &back, &["x".into()], &CompareParams::default()).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("t.csv: line 4: distance_m = 1 after 2"),
            "{e}"
        );
        let h: Vec<String> = vec!["distance_m".into(), "ws2_force_lat_est_n".into()];
        assert_eq!(
            default_columns(("a", Some(&h)), ("-", None)).unwrap(),
            ["ws2_force_lat_est_n"]
        );
        assert!(default_columns(("a", Some(&h)), ("b", Some(&h[..1]))).is_err());
    }
}
