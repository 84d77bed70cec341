//! `adhesion-cli classify`: sensor CSV (or estimates CSV) in, adhesion CSV out, row by row
//! (`adhesion::stream::classify_csv`).
//!
//! Input: a sensor CSV with the 14 sensor columns (the estimator runs inside), or an
//! estimates CSV from `adhesion-cli estimate` carrying `ws1..4_torque_yaw_est_nm` and the
//! wheelset gyros `ws1..4_yaw_rate_radps` (`estimate --keep ws1_yaw_rate_radps,...`).
//! `time_s` (uniform) and `speed_mps` are required; `distance_m` is copied when present and
//! otherwise integrated from the speed. Truth columns, if present, are never read.
//!
//! Output (adhesion CSV): `time_s, distance_m, speed_mps, condition, confidence,
//! crisp_class, <indicators>, <method>_coord …` — see docs/classify.md.

use crate::args::float_in;
use adhesion::design::EstimatorOptions;
use adhesion::io::{ColumnReader, OutputTarget, TableOutput};
use adhesion::stream::{ClassifyOptions, classify_csv};
use anyhow::Result;
use clap::Args;
use estimator::EstimatorTuning;
use std::path::PathBuf;
use std::sync::Arc;

/// Arguments of `classify`.
#[derive(Debug, Args)]
pub struct ClassifyArgs {
    /// Sensor or estimates CSV, or - for standard input; a FILE ending in .parquet is
    /// read as Parquet (the same columns).
    #[arg(long, short, default_value = "-")]
    pub input: String,
    /// Adhesion CSV, or - for standard output (files are written atomically); Parquet
    /// when FILE ends in .parquet.
    #[arg(long, short, default_value = "-")]
    pub output: String,
    /// Classification options.
    #[command(flatten)]
    pub classify: crate::args::ClassifyOptions,
    /// Vehicle TOML for the estimator, the mode models and the wheelset offsets; default
    /// the bundled Mk3. The calibration, and the speed schedule or tuning whose prior is
    /// used, must have been made for it (`calibrate --vehicle FILE`, `fit-prior --vehicle
    /// FILE`).
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Estimator tuning TOML (sensor input only).
    #[arg(long)]
    pub tuning: Option<PathBuf>,
    /// Force prior scheduled by speed, from this TOML (sensor input only; default: the
    /// bundled schedule unless --tuning or --fixed-prior; see `estimate`).
    #[arg(long, num_args = 0..=1, conflicts_with = "fixed_prior")]
    pub schedule: Option<Option<PathBuf>>,
    /// Use the one force prior of the tuning at every speed (sensor input only).
    #[arg(long)]
    pub fixed_prior: bool,
    /// Track-data mode: measured alignment CSV (distance_m, alignment_m) along the
    /// input's distance_m, looked up at each wheelset.
    #[arg(long, conflicts_with = "track_from_input")]
    pub track: Option<PathBuf>,
    /// Route geometry CSV (distance_m, curvature_1pm, cant_rad; docs/file-formats.md)
    /// along the input's distance_m (sensor input only): the quasi-static curving terms
    /// under each sensor (V·κ in the gyros, V²κ·cos φ − g·sin φ in the accelerometers)
    /// are removed before the chain; every sensor's distance must lie inside the table.
    #[arg(long)]
    pub track_geometry: Option<PathBuf>,
    /// Track-data mode with the alignment from the input's ws1..4_irregularity_m
    /// columns (a simulated run's track, standing in for a track-recording profile).
    #[arg(long)]
    pub track_from_input: bool,
    /// Do not print the summary on standard error.
    #[arg(long, short)]
    pub quiet: bool,
    /// Settling time for the summary's class shares [s].
    #[arg(long, default_value = "0", value_parser = float_in(0.0, 600.0, "s"))]
    pub summary_settle: f64,
    /// How the input is read: sensor map, timing, resampling, dead sensors.
    #[command(flatten)]
    pub measured: crate::args::MeasuredArgs,
    /// Artefacts made for another vehicle.
    #[command(flatten)]
    pub vehicle_check: crate::args::VehicleCheckArgs,
}

/// Runs the command.
pub fn run(args: &ClassifyArgs) -> Result<()> {
    let policy = args.vehicle_check.policy();
    let vehicle = adhesion::io::load_vehicle_in_use(args.vehicle.as_deref())?;
    let (cal, mismatch) =
        adhesion::io::load_calibration_for(args.classify.calibration.as_deref(), &vehicle, policy)?
            .into_parts();
    crate::config::warn_mismatch(mismatch.as_ref());
    let cal = Arc::new(cal);
    let reader = ColumnReader::open(&args.input, &[])?;
    let track = match &args.track {
        Some(p) => Some(adhesion::io::read_track_profile(
            &p.display().to_string(),
            "track profile",
        )?),
        None => None,
    };
    let geometry = match &args.track_geometry {
        Some(p) => Some(adhesion::io::read_track_geometry(&p.display().to_string())?),
        None => None,
    };
    let opts = ClassifyOptions {
        calibration: cal.clone(),
        vehicle: vehicle.vehicle().clone(),
        imm: !args.classify.no_imm,
        track,
        track_from_input: args.track_from_input,
        geometry,
        estimator_options_given: args.tuning.is_some()
            || args.schedule.is_some()
            || args.fixed_prior,
        summary_settle_s: args.summary_settle,
        input: args.measured.options()?,
    };
    let estimator = EstimatorOptions {
        vehicle: args.vehicle.clone(),
        tuning: args.tuning.clone(),
        schedule: args.schedule.clone(),
        fixed_prior: args.fixed_prior,
        mismatch: policy,
    };
    let warned = std::cell::Cell::new(false);
    let mut out = TableOutput::open(&OutputTarget::parse(&args.output))?;
    let summary = classify_csv(reader, &mut out, &opts, &|dt, sensor_mode, sensors| {
        if sensor_mode {
            crate::config::estimator_design(&estimator, true, dt, sensors, &warned)
        } else {
            // Not used in estimates mode; a plain filter keeps the chain type simple (the
            // per-channel default prior, which belongs to no vehicle).
            let tuning = adhesion::design::with_sample_interval(EstimatorTuning::default(), dt)?;
            adhesion::design::design_for(
                vehicle.vehicle(),
                &tuning,
                adhesion::design::PriorChoice::Fixed,
                &sensors.layout(),
            )
        }
    })?;
    out.commit()?;
    if !args.quiet {
        for l in summary.input.lines() {
            eprintln!("{l}");
        }
        eprintln!("{}", summary.report(&cal.classes));
    }
    Ok(())
}
