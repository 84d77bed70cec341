//! `adhesion-cli compare`: two runs over the same section of track (e.g. yesterday's and
//! today's `estimate` output) aligned by distance and compared by moving R² and Sprague &
//! Geers metrics; prints the regions where they differ and writes the per-distance CSV.
//!
//! Method, defaults and conventions: `fusion::traversal` and `docs/compare.md`. Both files
//! need `distance_m` (strictly increasing; a row that is not is refused naming its line)
//! and the compared columns (default: every estimate column `ws{1..4}_force_lat_est_n`,
//! `ws{1..4}_torque_yaw_est_nm` present in both). Values must be finite.
//!
//! Output columns: `distance_m` (reference frame), then per compared column `<col>_r2`,
//! `<col>_sg_m`, `<col>_sg_p`, `<col>_sg_c` (dimensionless), and `sg_c_max` (largest C
//! over the columns, what the regions are found on).

use crate::args::{float_above, float_in};
use adhesion::io::ColumnReader;
use adhesion::io::{Output, OutputTarget};
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use fusion::FusionError;
use fusion::traversal::{CompareParams, Run, WindowAlignment, compare_runs};
use postproc::metrics::{r_squared, sprague_geers};
use std::fmt::Write as _;
use std::io::Write as _;

/// Window placement, for the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AlignmentChoice {
    /// Centred on each point: regions are where the change is.
    Centred,
    /// Ending at each point (what is known on board there): regions lag half a window.
    Trailing,
}

/// Arguments of `compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Reference run CSV (e.g. yesterday's estimates): the "measured" signal of R² and
    /// Sprague & Geers.
    #[arg(long, short)]
    pub reference: String,
    /// The run compared with it (e.g. today's), or - for standard input.
    #[arg(long, short, default_value = "-")]
    pub input: String,
    /// Columns to compare, comma separated; default every estimate force/torque column
    /// present in both files.
    #[arg(long, value_delimiter = ',')]
    pub column: Vec<String>,
    /// Moving window length [m], (0, 1e6]; at least 3 grid points.
    #[arg(long, default_value = "50", value_parser = float_above(0.0, 1e6, "m"))]
    pub window_m: f64,
    /// Grid spacing [m], (0, window/3]; default the coarser run's mean sample spacing.
    #[arg(long, value_parser = float_above(0.0, 1e6, "m"))]
    pub step_m: Option<f64>,
    /// Added to the input run's distance_m [m] (its odometer origin relative to the
    /// reference's), -1e7–1e7.
    #[arg(long, default_value = "0", value_parser = float_in(-1e7, 1e7, "m"))]
    pub offset_m: f64,
    /// Window placement.
    #[arg(long, value_enum, default_value = "centred")]
    pub alignment: AlignmentChoice,
    /// Sprague & Geers comprehensive error C above which a point has changed, (0, 10].
    /// The default is above what sensor noise alone gives between two dry runs at the same
    /// speed (0.37-0.47) and well below a low patch (about 2); see docs/compare.md.
    #[arg(long, default_value = "0.6", value_parser = float_above(0.0, 10.0, "-"))]
    pub threshold_c: f64,
    /// Shortest region of change reported [m], 0–1e6.
    #[arg(long, default_value = "10", value_parser = float_in(0.0, 1e6, "m"))]
    pub min_length_m: f64,
    /// Per-distance CSV, or - for standard output (the report then goes to standard
    /// error). Written atomically.
    #[arg(long, short)]
    pub output: Option<String>,
}

/// One run read from a file.
struct RunFile {
    name: String,
    distance: Vec<f64>,
    columns: Vec<Vec<f64>>,
    lines: Vec<u64>,
}

fn read_run(path: &str, columns: &[String]) -> Result<RunFile> {
    let mut wanted: Vec<&str> = vec!["distance_m"];
    wanted.extend(columns.iter().map(String::as_str));
    let mut r = ColumnReader::open(path, &wanted)?;
    let name = r.name().to_string();
    let mut row = vec![0.0; wanted.len()];
    let mut distance = Vec::new();
    let mut cols = vec![Vec::new(); columns.len()];
    let mut lines = Vec::new();
    while let Some(line) = r.next_row(&mut row)? {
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
    Ok(RunFile {
        name,
        distance,
        columns: cols,
        lines,
    })
}

/// Header names of a file (for choosing the default columns).
fn headers(path: &str) -> Result<Vec<String>> {
    Ok(ColumnReader::open(path, &[])?.headers().to_vec())
}

/// The estimate columns `estimate` writes, in its order.
fn estimate_columns() -> Vec<String> {
    (1..=4)
        .map(|i| format!("ws{i}_force_lat_est_n"))
        .chain((1..=4).map(|i| format!("ws{i}_torque_yaw_est_nm")))
        .collect()
}

/// Runs the command.
pub fn run(args: &CompareArgs) -> Result<()> {
    if args.reference == "-" && args.input == "-" {
        bail!("--reference and --input cannot both be standard input");
    }
    let columns: Vec<String> = if args.column.is_empty() {
        // Reading the headers of standard input would consume it: use the other file's
        // and let the reader of standard input report a missing column.
        let header_of = |p: &str| -> Result<Option<Vec<String>>> {
            if p == "-" {
                Ok(None)
            } else {
                headers(p).map(Some)
            }
        };
        let in_ref = header_of(&args.reference)?;
        let in_input = header_of(&args.input)?;
        let chosen: Vec<String> = estimate_columns()
            .into_iter()
            .filter(|c| {
                [&in_ref, &in_input]
                    .iter()
                    .all(|h| h.as_ref().is_none_or(|h| h.contains(c)))
            })
            .collect();
        if chosen.is_empty() {
            bail!(
                "no estimate columns (ws1_force_lat_est_n ... ws4_torque_yaw_est_nm) in both {} and {}; name the columns with --column",
                args.reference,
                args.input
            );
        }
        chosen
    } else {
        args.column.clone()
    };
    let reference = read_run(&args.reference, &columns)?;
    let other = read_run(&args.input, &columns)?;
    let params = CompareParams {
        window_m: args.window_m,
        step_m: args.step_m,
        offset_m: args.offset_m,
        alignment: match args.alignment {
            AlignmentChoice::Centred => WindowAlignment::Centred,
            AlignmentChoice::Trailing => WindowAlignment::Trailing,
        },
        threshold_c: args.threshold_c,
        min_region_m: args.min_length_m,
    };
    let rc: Vec<&[f64]> = reference.columns.iter().map(Vec::as_slice).collect();
    let oc: Vec<&[f64]> = other.columns.iter().map(Vec::as_slice).collect();
    let ref_run = Run {
        distance_m: &reference.distance,
        columns: &rc,
    };
    let other_run = Run {
        distance_m: &other.distance,
        columns: &oc,
    };
    let result = compare_runs(&ref_run, &other_run, &params).map_err(|e| match e {
        FusionError::NotIncreasing {
            what,
            sample,
            value,
            previous,
        } => {
            let f = if what.starts_with("reference") {
                &reference
            } else {
                &other
            };
            anyhow::anyhow!(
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
        } => anyhow::anyhow!(
            "column '{}': {source} in the window starting at {distance_m} m",
            columns[column]
        ),
        other => anyhow::Error::new(other).context("compare"),
    })?;

    let target = args.output.as_deref().map(OutputTarget::parse);
    if let Some(t) = &target {
        write_csv(t, &columns, &result)?;
    }
    let text = report(args, &columns, &result, &reference.name, &other.name)?;
    if target == Some(OutputTarget::Stdout) {
        eprint!("{text}");
    } else {
        let mut out = Output::open(&OutputTarget::Stdout)?;
        out.write_all(text.as_bytes())?;
        out.commit()?;
    }
    Ok(())
}

fn write_csv(
    target: &OutputTarget,
    columns: &[String],
    r: &fusion::TraversalComparison,
) -> Result<()> {
    let mut out = Output::open(target)?;
    let mut line = String::from("distance_m");
    for c in columns {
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
    Ok(out.commit()?)
}

fn report(
    args: &CompareArgs,
    columns: &[String],
    r: &fusion::TraversalComparison,
    ref_name: &str,
    other_name: &str,
) -> Result<String> {
    let a = &r.aligned;
    let n = a.distance_m.len();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "reference {ref_name}, compared {other_name} (offset {} m)",
        args.offset_m
    );
    let _ = writeln!(
        s,
        "overlap {:.2}–{:.2} m: {n} points every {:.4} m; {:?} window of {} m = {} points",
        a.distance_m[0],
        a.distance_m[n - 1],
        a.step_m,
        args.alignment,
        args.window_m,
        r.window_points
    );
    let _ = writeln!(s, "whole overlap:");
    let _ = writeln!(
        s,
        "  {:<24} {:>8} {:>8} {:>8} {:>8} {:>12}",
        "column", "r2", "sg_m", "sg_p", "sg_c", "min_r2"
    );
    for (k, c) in columns.iter().enumerate() {
        let r2 = r_squared(&a.reference[k], &a.other[k])
            .with_context(|| format!("column '{c}' over the whole overlap"))?;
        let sg = sprague_geers(&a.reference[k], &a.other[k])
            .with_context(|| format!("column '{c}' over the whole overlap"))?;
        let min_r2 = r.columns[k]
            .r_squared
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let _ = writeln!(
            s,
            "  {c:<24} {r2:>8.4} {:>8.4} {:>8.4} {:>8.4} {min_r2:>12.4}",
            sg.magnitude, sg.phase, sg.comprehensive
        );
    }
    let _ = writeln!(
        s,
        "regions of change (Sprague & Geers C > {} over at least {} m): {}",
        args.threshold_c,
        args.min_length_m,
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
            columns[g.peak_column]
        );
    }
    Ok(s)
}
