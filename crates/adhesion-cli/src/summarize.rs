//! `adhesion-cli summarize`: the acceptance tables of a sweep summary CSV, as Markdown
//! (`adhesion::summary`: the classes are the summary's own confusion columns).

use adhesion::io::{OutputTarget, open_source};
use anyhow::Result;
use clap::Args;

/// Arguments of `summarize`.
#[derive(Debug, Args)]
pub struct SummarizeArgs {
    /// Sweep summary CSV (from `adhesion-cli sweep` or `merge`), or - for standard input.
    #[arg(long, short)]
    pub input: String,
    /// Markdown report, or - for standard output (files are written atomically).
    #[arg(long, short, default_value = "-")]
    pub output: String,
    /// Classes of the low-adhesion alarm (comma separated; the calibration's
    /// `low_classes`).
    #[arg(long, value_delimiter = ',', default_value = "low,very-low")]
    pub low_classes: Vec<String>,
}

/// Runs the command.
pub fn run(a: &SummarizeArgs) -> Result<()> {
    let (reader, name) = open_source(&a.input)?;
    let text = adhesion::summary::summarize_sweep(reader, &name, &a.low_classes)?;
    Ok(adhesion::io::write_all(
        &OutputTarget::parse(&a.output),
        &text,
    )?)
}
