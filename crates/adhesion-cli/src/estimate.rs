//! `adhesion-cli estimate`: sensor CSV in, estimated wheel/rail forces CSV out, row by row
//! (`adhesion::stream::estimate_csv`; input policy and plausibility checks there).
//!
//! The estimator sees only the 14 sensor columns (never the truth columns, the adhesion
//! label or any creep law). When the truth columns are present, R² per wheelset channel is
//! computed after a settling time and printed (and written with `--r2-output`).

use crate::args::float_in;
use adhesion::design::EstimatorOptions;
use adhesion::io::{ColumnReader, OutputTarget, TableOutput};
use adhesion::stream::{EstimateOptions, estimate_csv};
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `estimate`.
#[derive(Debug, Args)]
pub struct EstimateArgs {
    /// Sensor CSV (the columns of `simulate`; truth columns optional), or - for stdin; a
    /// FILE ending in .parquet is read as Parquet (the same columns).
    #[arg(long, short, default_value = "-")]
    pub input: String,
    /// Estimates CSV, or - for standard output (files are written atomically); Parquet
    /// when FILE ends in .parquet.
    #[arg(long, short, default_value = "-")]
    pub output: String,
    /// Vehicle TOML used to build the filter's design model; default the bundled Mk3. The
    /// speed schedule or tuning whose prior is used must have been made for it
    /// (`fit-prior --vehicle FILE`).
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Estimator tuning TOML (see fixtures/estimator/default.toml); its sample rate is
    /// replaced by the input's.
    #[arg(long)]
    pub tuning: Option<PathBuf>,
    /// When truth columns are present: write R² per channel to this CSV.
    #[arg(long)]
    pub r2_output: Option<PathBuf>,
    /// A fixed-lag (Rauch–Tung–Striebel) smoother with this lag [s], 0–10 (0 = the causal
    /// filter). Still streaming: each row's estimate is written `lag` later (the last rows
    /// at the end of the input, smoothed with the future there is); a
    /// lag of 0.3 s lifts R² markedly (docs/estimator.md).
    #[arg(long, default_value = "0", value_parser = float_in(0.0, 10.0, "s"))]
    pub lag: f64,
    /// Force prior scheduled by speed (the `speed_mps` column): the bundled schedule
    /// (fixtures/estimator/speed_schedule.toml, the default whenever the input has
    /// speed_mps and no --tuning is given) or the given TOML (docs/estimator.md); with
    /// --lag, every design point's smoother runs and each row takes the one of its speed.
    #[arg(long, num_args = 0..=1, conflicts_with = "fixed_prior")]
    pub schedule: Option<Option<PathBuf>>,
    /// Use the one force prior of the tuning (bundled default.toml or --tuning) at every
    /// speed instead of the speed schedule.
    #[arg(long)]
    pub fixed_prior: bool,
    /// Extra numeric input columns to copy to the output (comma separated), e.g. truth
    /// states for a later `analyze traction`. distance_m and speed_mps are always copied
    /// when present.
    #[arg(long, value_delimiter = ',')]
    pub keep: Vec<String>,
    /// Settling time excluded from R² [s], 0–600.
    #[arg(long, default_value_t = adhesion::scores::DEFAULT_R2_SETTLE_S, value_parser = float_in(0.0, 600.0, "s"))]
    pub settle: f64,
    /// Do not print the summary (R², gaps) on standard error.
    #[arg(long, short)]
    pub quiet: bool,
    /// How the input is read: sensor map, timing, resampling, dead sensors.
    #[command(flatten)]
    pub measured: crate::args::MeasuredArgs,
    /// Artefacts made for another vehicle.
    #[command(flatten)]
    pub vehicle_check: crate::args::VehicleCheckArgs,
}

/// Runs the command.
pub fn run(args: &EstimateArgs) -> Result<()> {
    let reader = ColumnReader::open(&args.input, &[])?;
    let opts = EstimateOptions {
        keep: args.keep.clone(),
        lag_s: args.lag,
        settle_s: args.settle,
        need_truth: args.r2_output.is_some(),
        schedule_requested: args.schedule.is_some(),
        input: args.measured.options()?,
    };
    let estimator = EstimatorOptions {
        vehicle: args.vehicle.clone(),
        tuning: args.tuning.clone(),
        schedule: args.schedule.clone(),
        fixed_prior: args.fixed_prior,
        mismatch: args.vehicle_check.policy(),
    };
    let warned = std::cell::Cell::new(false);
    let mut out = TableOutput::open(&OutputTarget::parse(&args.output))?;
    let summary = estimate_csv(reader, &mut out, &opts, &|dt, have_speed, sensors| {
        crate::config::estimator_design(&estimator, have_speed, dt, sensors, &warned)
    })?;
    out.commit()?;

    if let (Some(acc), Some(p)) = (&summary.r2, &args.r2_output) {
        let text = adhesion::report::r2_samples_csv(acc);
        adhesion::io::write_all(&OutputTarget::File(p.clone()), &text)?;
    }
    if !args.quiet {
        eprint!(
            "{}",
            adhesion::report::estimate_summary(&summary, args.settle)
        );
    }
    Ok(())
}
