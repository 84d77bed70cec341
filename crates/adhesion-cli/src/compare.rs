//! `adhesion-cli compare`: two runs over the same section of track (e.g. yesterday's and
//! today's `estimate` output) aligned by distance and compared by moving R² and Sprague &
//! Geers metrics; prints the regions where they differ and writes the per-distance CSV.
//!
//! Method, defaults, conventions and the CSV columns: `adhesion::compare`,
//! `fusion::traversal` and `docs/compare.md`.

use crate::args::{float_above, float_in};
use adhesion::align::{AlignParams, AlignSignal, align_signals};
use adhesion::compare::{RunData, compare, default_columns};
use adhesion::io::{ColumnReader, Output, OutputTarget};
use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use fusion::traversal::{CompareParams, WindowAlignment};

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
    /// reference's), -1e7–1e7: a manual alignment, overriding the automatic one.
    #[arg(long, value_parser = float_in(-1e7, 1e7, "m"))]
    pub offset_m: Option<f64>,
    /// Track-fixed signal the runs are aligned on (offset and scale of the input's
    /// odometer, by cross-correlation; docs/map.md), when both files have it (keep it in an
    /// estimates CSV with `estimate --keep bogie1_acc_lat_mps2`). Without it in both, or
    /// with standard input, the runs are compared as their distance_m says.
    #[arg(long, default_value = "bogie1_acc_lat_mps2")]
    pub align_column: String,
    /// Largest odometer offset searched by the alignment [m], 0–10000.
    #[arg(long, default_value = "60", value_parser = float_in(0.0, 1e4, "m"))]
    pub max_offset_m: f64,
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

/// Runs the command.
pub fn run(args: &CompareArgs) -> Result<()> {
    if args.reference == "-" && args.input == "-" {
        bail!("--reference and --input cannot both be standard input");
    }
    let columns: Vec<String> = if args.column.is_empty() {
        // Reading the headers of standard input would consume it: leave them unknown and
        // let the reader of standard input report a missing column.
        let header_of = |p: &str| -> Result<Option<Vec<String>>> {
            if p == "-" {
                Ok(None)
            } else {
                Ok(Some(ColumnReader::open(p, &[])?.headers().to_vec()))
            }
        };
        let (in_ref, in_input) = (header_of(&args.reference)?, header_of(&args.input)?);
        default_columns(
            (&args.reference, in_ref.as_deref()),
            (&args.input, in_input.as_deref()),
        )?
    } else {
        args.column.clone()
    };
    let reference = RunData::read(ColumnReader::open(&args.reference, &[])?, &columns)?;
    let mut other = RunData::read(ColumnReader::open(&args.input, &[])?, &columns)?;
    let (offset_m, alignment_note) = match args.offset_m {
        Some(o) => (o, format!("manual offset {o} m (--offset-m)")),
        None => {
            let has = |p: &str| -> Result<bool> {
                Ok(p != "-"
                    && ColumnReader::open(p, &[])?
                        .position(&args.align_column)
                        .is_some())
            };
            if has(&args.reference)? && has(&args.input)? {
                let sig =
                    |p: &str| AlignSignal::read(ColumnReader::open(p, &[])?, &args.align_column);
                let params = AlignParams {
                    max_offset_m: args.max_offset_m,
                    ..AlignParams::default()
                };
                let a = align_signals(&sig(&args.reference)?, &sig(&args.input)?, &params)?;
                // The scale is applied to the input's distances, the offset by compare.
                for d in &mut other.distance_m {
                    *d *= a.scale;
                }
                (
                    a.offset_m,
                    format!(
                        "aligned on {}: offset {:+.2} m, scale {:.5}, correlation {:.3}",
                        args.align_column, a.offset_m, a.scale, a.correlation
                    ),
                )
            } else {
                (
                    0.0,
                    format!(
                        "not aligned: {} is not in both files (or one is standard input); distance_m taken as it is (give --offset-m, or keep the column)",
                        args.align_column
                    ),
                )
            }
        }
    };
    let params = CompareParams {
        window_m: args.window_m,
        step_m: args.step_m,
        offset_m,
        alignment: match args.alignment {
            AlignmentChoice::Centred => WindowAlignment::Centred,
            AlignmentChoice::Trailing => WindowAlignment::Trailing,
        },
        threshold_c: args.threshold_c,
        min_region_m: args.min_length_m,
    };
    let cmp = compare(&reference, &other, &columns, &params)?;
    let target = args.output.as_deref().map(OutputTarget::parse);
    if let Some(t) = &target {
        let mut out = Output::open(t)?;
        cmp.write_csv(&mut out)?;
        out.commit()?;
    }
    let text = format!("{alignment_note}\n{}", cmp.report()?);
    if target == Some(OutputTarget::Stdout) {
        eprint!("{text}");
    } else {
        adhesion::io::write_all(&OutputTarget::Stdout, &text)?;
    }
    Ok(())
}
