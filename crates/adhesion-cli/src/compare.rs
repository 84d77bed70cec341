//! `adhesion-cli compare`: two runs over the same section of track (e.g. yesterday's and
//! today's `estimate` output) aligned by distance and compared by moving R² and Sprague &
//! Geers metrics; prints the regions where they differ and writes the per-distance CSV.
//!
//! Method, defaults, conventions and the CSV columns: `adhesion::compare`,
//! `fusion::traversal` and `docs/compare.md`.

use crate::args::{float_above, float_in};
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
    let other = RunData::read(ColumnReader::open(&args.input, &[])?, &columns)?;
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
    let cmp = compare(&reference, &other, &columns, &params)?;
    let target = args.output.as_deref().map(OutputTarget::parse);
    if let Some(t) = &target {
        let mut out = Output::open(t)?;
        cmp.write_csv(&mut out)?;
        out.commit()?;
    }
    let text = cmp.report()?;
    if target == Some(OutputTarget::Stdout) {
        eprint!("{text}");
    } else {
        adhesion::io::write_all(&OutputTarget::Stdout, &text)?;
    }
    Ok(())
}
