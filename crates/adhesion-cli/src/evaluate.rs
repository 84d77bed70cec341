//! `adhesion-cli evaluate`: score an adhesion CSV (the output of `classify`) against the
//! truth of a sensor CSV (the output of `simulate`), row by row.
//!
//! Rows are joined in order and must have equal `time_s` (within 1e-9 s, or 1e-12
//! relative for large times: both files are written with round-trip decimals, so any real
//! difference is a different run or a dropped row); the first row that differs, or a file
//! that ends before the other, is refused naming both lines. Condition names are checked
//! against `--classes`; an unknown name is refused naming the file, line and the accepted
//! names. The truth of a row is the condition common to `ws1..4_adhesion_true`, or a
//! transition when they differ (definitions in `fusion::evaluate` and
//! `docs/evaluate.md`). Distances are the truth file's `distance_m`.
//!
//! Outputs: a readable report (standard output, or standard error when a CSV goes to
//! standard output); `--output` the summary as `metric,value` rows; `--confusion` the
//! confusion matrix; `--changes` the table of changes with their delays. Each is written
//! atomically.

use crate::args::float_in;
use adhesion::io::{ColumnReader, OutputTarget, write_all};
use adhesion::report::{changes_csv, confusion_csv, report, summary_csv};
use anyhow::{Result, bail};
use clap::Args;
use fusion::evaluate::EvaluateParams;

/// Arguments of `evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// Adhesion CSV (time_s, condition, ...: the output of `classify`), or - for stdin.
    #[arg(long, short, default_value = "-")]
    pub input: String,
    /// Sensor CSV with the truth columns ws1..4_adhesion_true and distance_m (the output
    /// of `simulate`), with the same rows as --input.
    #[arg(long)]
    pub truth: String,
    /// Settling time from the first row, excluded from accuracy and false alarms [s],
    /// 0–1e6.
    #[arg(long, default_value = "10", value_parser = float_in(0.0, 1e6, "s"))]
    pub settle: f64,
    /// How long a class must hold to detect a change or to count as a false alarm [s],
    /// 0–1e6.
    #[arg(long, default_value = "1", value_parser = float_in(0.0, 1e6, "s"))]
    pub min_alarm: f64,
    /// The condition names, comma separated (the classes of the classifier and of the
    /// truth; order of the confusion matrix).
    #[arg(long, value_delimiter = ',', default_value = "dry,wet,low,very-low")]
    pub classes: Vec<String>,
    /// Which of --classes raise the low-adhesion alarm, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "low,very-low")]
    pub low_classes: Vec<String>,
    /// Summary CSV (metric,value rows), or - for standard output. Written atomically.
    #[arg(long, short)]
    pub output: Option<String>,
    /// Confusion matrix CSV (truth_condition, predicted_<class>...: sample counts), or -.
    #[arg(long)]
    pub confusion: Option<String>,
    /// Changes CSV (one row per change of truth, conditions and low alarm), or -.
    #[arg(long)]
    pub changes: Option<String>,
    /// Do not print the report.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Runs the command.
pub fn run(args: &EvaluateArgs) -> Result<()> {
    if args.input == "-" && args.truth == "-" {
        bail!("--input and --truth cannot both be standard input");
    }
    let stdout_csvs = [&args.output, &args.confusion, &args.changes]
        .iter()
        .filter(|o| o.as_deref() == Some("-"))
        .count();
    if stdout_csvs > 1 {
        bail!("only one of --output, --confusion, --changes can be - (standard output)");
    }
    let params = EvaluateParams {
        settle_s: args.settle,
        min_alarm_s: args.min_alarm,
    };
    let ev = adhesion::scores::evaluator(&args.classes, &args.low_classes, params)?;
    let adh = ColumnReader::open(&args.input, &["time_s"])?;
    let truth = ColumnReader::open(&args.truth, &["time_s", "distance_m"])?;
    let e = adhesion::scores::evaluate_csv(adh, truth, &args.classes, ev)?;

    for (target, text) in [
        (&args.output, args.output.as_ref().map(|_| summary_csv(&e))),
        (
            &args.confusion,
            args.confusion.as_ref().map(|_| confusion_csv(&e.classes)),
        ),
        (
            &args.changes,
            args.changes.as_ref().map(|_| changes_csv(&e)),
        ),
    ] {
        if let (Some(t), Some(text)) = (target, text) {
            write_all(&OutputTarget::parse(t), &text)?;
        }
    }
    if !args.quiet {
        let text = report(&e);
        if stdout_csvs > 0 {
            eprint!("{text}");
        } else {
            write_all(&OutputTarget::Stdout, &text)?;
        }
    }
    Ok(())
}
