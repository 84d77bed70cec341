//! `figures`: draw the paper's figures (SVG + PNG) from CSV files.
//!
//! ```text
//! figures render SPEC.toml [SPEC.toml ...] [--output-dir DIR]
//! figures quick --input FILE --x COL --y COL[,COL...] [--group-by COL] --output PATH [--title T]
//! figures check SPEC.toml [SPEC.toml ...]
//! ```
//! Exits 0 on success (printing the files written, or `ok` per checked spec), 2 on a
//! usage error and 1 on any other error or failed check, with a message naming the file,
//! line and column at fault.

use std::path::PathBuf;
use std::process::ExitCode;

use adhesion_figures::{
    FigureError, FigureSpec, QuickSpec, SeriesStyle, check_spec_file, render_figure,
    render_spec_file,
};
use anyhow::Context;
use clap::{Parser, Subcommand, ValueEnum};

/// Draws figures (SVG and PNG) from CSV files.
#[derive(Debug, Parser)]
#[command(name = "figures", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Render one or more figure specs (TOML).
    Render {
        /// Figure spec files.
        #[arg(required = true)]
        specs: Vec<PathBuf>,
        /// Write into this folder (keeping each output's file name) instead of the
        /// spec's `output` folder.
        #[arg(long)]
        output_dir: Option<PathBuf>,
    },
    /// Check specs without writing anything: lay out every text with the renderer's font
    /// metrics and report text outside the canvas (a clipped title), axes without a label
    /// and numeric axes without a unit. Needs the specs' CSV files.
    Check {
        /// Figure spec files.
        #[arg(required = true)]
        specs: Vec<PathBuf>,
    },
    /// Plot columns of one CSV file without writing a spec.
    Quick {
        /// CSV file with a header row.
        #[arg(long)]
        input: PathBuf,
        /// x column.
        #[arg(long)]
        x: String,
        /// y column(s), comma separated.
        #[arg(long, value_delimiter = ',', required = true)]
        y: Vec<String>,
        /// One series per distinct value of this column.
        #[arg(long)]
        group_by: Option<String>,
        /// Output path without extension (`.svg` and `.png` are written).
        #[arg(long)]
        output: PathBuf,
        /// Figure title.
        #[arg(long)]
        title: Option<String>,
        /// Image width in pixels.
        #[arg(long, default_value_t = 1000)]
        width_px: u32,
        /// Image height in pixels.
        #[arg(long, default_value_t = 700)]
        height_px: u32,
        /// How points are joined.
        #[arg(long, value_enum, default_value_t = StyleArg::Line)]
        style: StyleArg,
    },
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum StyleArg {
    Line,
    Step,
    Points,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", message(&e));
            ExitCode::FAILURE
        }
    }
}

/// The context chain down to the first `FigureError`, whose message already contains
/// its own causes (so they are not repeated).
fn message(e: &anyhow::Error) -> String {
    let mut parts = Vec::new();
    for cause in e.chain() {
        parts.push(cause.to_string().trim_end().to_string());
        if cause.is::<FigureError>() {
            break;
        }
    }
    parts.join(": ")
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Render { specs, output_dir } => {
            for spec in &specs {
                let out = render_spec_file(spec, output_dir.as_deref())
                    .with_context(|| format!("rendering {}", spec.display()))?;
                println!("{}\n{}", out.svg.display(), out.png.display());
            }
        }
        Command::Check { specs } => {
            let mut failed = 0;
            for spec in &specs {
                // A spec that cannot be loaded counts as failed; the others are still checked.
                let findings = match check_spec_file(spec) {
                    Ok(f) => f,
                    Err(e) => {
                        let e =
                            anyhow::Error::new(e).context(format!("checking {}", spec.display()));
                        eprintln!("error: {}", message(&e));
                        failed += 1;
                        continue;
                    }
                };
                if findings.is_empty() {
                    println!("ok {}", spec.display());
                }
                for f in &findings {
                    eprintln!("{}: {f}", spec.display());
                }
                failed += usize::from(!findings.is_empty());
            }
            if failed > 0 {
                anyhow::bail!("{failed} of {} figure specs failed the check", specs.len());
            }
        }
        Command::Quick {
            input,
            x,
            y,
            group_by,
            output,
            title,
            width_px,
            height_px,
            style,
        } => {
            let mut q = QuickSpec::new(input, x, y, output);
            q.group_by = group_by;
            q.title = title;
            q.width_px = width_px;
            q.height_px = height_px;
            q.style = match style {
                StyleArg::Line => SeriesStyle::Line,
                StyleArg::Step => SeriesStyle::Step,
                StyleArg::Points => SeriesStyle::Points,
            };
            let spec = FigureSpec::quick(&q);
            spec.validate()?;
            let base = spec.base_dir(None);
            let stem = spec.output_stem(&base, None);
            let out = render_figure(&spec, &base, &stem)?;
            println!("{}\n{}", out.svg.display(), out.png.display());
        }
    }
    Ok(())
}
