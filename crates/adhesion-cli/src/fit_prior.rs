//! `adhesion-cli fit-prior`: fit the estimator's coupled force prior
//! ([`estimator::prior`]) to training force histories and write it as a speed schedule
//! (and optionally a complete tuning file); the method is `adhesion::prior`.
//!
//! Training data are either the built-in set — the bundled vehicle simulated over the
//! adhesion conditions × seeds at each design speed — or sensor CSVs with truth columns
//! (`ws1..4_force_lat_true_n`, `ws1..4_torque_yaw_true_nm`, `time_s`, `speed_mps`), one
//! run per file, e.g. from `simulate` or from another multibody code.
//!
//! The bundled `fixtures/estimator/speed_schedule.toml` and the prior in
//! `fixtures/estimator/default.toml` are this command's output with its defaults
//! (`just fit-prior`; a test checks that they are reproduced exactly).

use crate::args::{SeedList, parse_seeds};
use adhesion::io::{Columns, Output, OutputTarget};
use adhesion::prior::{self, PriorPlan, SimulatedSet, TrainingRun, TrainingSet};
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use estimator::RunWeighting;
use std::io::Write as _;
use std::path::PathBuf;

/// Run weighting of the fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Weighting {
    /// Each run's samples weighted by 1/rms (quiet runs heard; the measured choice).
    InverseRms,
    /// Every sample counts once.
    Equal,
}

/// Arguments of `fit-prior`.
#[derive(Debug, Args)]
pub struct FitPriorArgs {
    /// Training CSV with truth columns (repeatable; one run per file, constant speed).
    /// Without any, the built-in training set is simulated.
    #[arg(long = "input", short = 'i')]
    pub inputs: Vec<String>,
    /// Built-in set: design speeds [m/s] (comma separated), each 5–60.
    #[arg(long, value_delimiter = ',', default_value = "20,25,30,40,50")]
    pub speeds: Vec<f64>,
    /// Built-in set: adhesion conditions (comma separated).
    #[arg(long, value_delimiter = ',', default_value = "dry,wet,low,very-low")]
    pub conditions: Vec<String>,
    /// Built-in set: seeds, a list or an inclusive range (keep them apart from the seeds
    /// you evaluate on; the acceptance tests use 1).
    #[arg(long, default_value = "2..3", value_parser = parse_seeds)]
    pub seeds: SeedList,
    /// Built-in set: duration of each run [s].
    #[arg(long, default_value = "60", value_parser = crate::args::float_above(5.0, 3600.0, "s"))]
    pub duration: f64,
    /// Built-in set: irregularity scale (1 = the ERRI spectrum of the bundled track).
    #[arg(long, default_value = "1", value_parser = crate::args::float_above(0.0, 5.0, "-"))]
    pub irregularity_scale: f64,
    /// Vehicle TOML the prior is for (default the bundled Mk3): the vehicle simulated for
    /// the built-in set, or the one the --input runs are of. The schedule and tuning
    /// written record it, and are refused for any other vehicle.
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Start of each run left out (initial transient) [s].
    #[arg(long, default_value = "2", value_parser = crate::args::float_in(0.0, 600.0, "s"))]
    pub settle: f64,
    /// Lag of the fit as a distance of track [m]: lag = distance / speed.
    #[arg(long, default_value = "1.5", value_parser = crate::args::float_above(0.0, 100.0, "m"))]
    pub lag_distance: f64,
    /// Run weighting.
    #[arg(long, value_enum, default_value = "inverse-rms")]
    pub weighting: Weighting,
    /// Worker threads for the built-in set (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub jobs: Option<u16>,
    /// Speed schedule TOML to write (atomically), or - for standard output.
    #[arg(long, short, default_value = "-")]
    pub output: String,
    /// Also write a complete estimator tuning TOML with the design point nearest to
    /// --tuning-speed as its prior.
    #[arg(long)]
    pub tuning_output: Option<String>,
    /// Design speed of --tuning-output [m/s].
    #[arg(long, default_value = "30", value_parser = crate::args::float_in(2.0, 100.0, "m/s"))]
    pub tuning_speed: f64,
    /// Do not print the fit summary.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Runs `fit-prior`.
pub fn run(a: &FitPriorArgs) -> Result<()> {
    let started = std::time::Instant::now();
    let training = if a.inputs.is_empty() {
        TrainingSet::Simulated(SimulatedSet {
            speeds_mps: a.speeds.clone(),
            conditions: a.conditions.clone(),
            seeds: a.seeds.0.clone(),
            duration_s: a.duration,
            irregularity_scale: a.irregularity_scale,
        })
    } else {
        let runs = a.inputs.iter().map(|p| {
            TrainingRun::from_columns(p, &Columns::read(p, &prior::CSV_COLUMNS)?, a.settle)
        });
        TrainingSet::Recorded(runs.collect::<adhesion::Result<_>>()?)
    };
    let plan = PriorPlan {
        vehicle: adhesion::io::load_vehicle_in_use(a.vehicle.as_deref())?,
        training,
        settle_s: a.settle,
        lag_distance_m: a.lag_distance,
        weighting: match a.weighting {
            Weighting::InverseRms => RunWeighting::InverseRms,
            Weighting::Equal => RunWeighting::Equal,
        },
    };
    let fit = match &plan.training {
        TrainingSet::Simulated(_) => rayon::ThreadPoolBuilder::new()
            .num_threads(a.jobs.map_or(0, usize::from))
            .build()
            .context("thread pool")?
            .install(|| plan.fit())?,
        TrainingSet::Recorded(_) => plan.fit()?,
    };
    let text = fit.schedule_toml()?;
    let tuning_text = match &a.tuning_output {
        Some(_) => Some(fit.tuning_toml(a.tuning_speed)?),
        None => None,
    };
    let mut out = Output::open(&OutputTarget::parse(&a.output))?;
    out.write_all(text.as_bytes())?;
    if let (Some(path), Some(t)) = (&a.tuning_output, &tuning_text) {
        let mut tout = Output::open(&OutputTarget::parse(path))?;
        tout.write_all(t.as_bytes())?;
        out.commit()?;
        tout.commit()?;
    } else {
        out.commit()?;
    }
    if !a.quiet {
        eprint!("{}", fit.summary(started.elapsed().as_secs_f64()));
    }
    Ok(())
}
