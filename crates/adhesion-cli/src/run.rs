//! `adhesion-cli run`: the whole chain in memory on one scenario — simulate the bundled (or
//! given) vehicle, estimate the wheel/rail forces from the simulated sensors alone,
//! classify the adhesion condition, and score both against the truth: R² of the estimates,
//! and accuracy, confusion, detection delays and false alarms of the classification (for
//! the fusion and for each method alone).
//!
//! Without `--scenario` the scenario is the built-in main job
//! (fixtures/scenarios/main-job.toml: 160 s at 30 m/s, ERRI-low track, dry with a wet, a
//! low and a very-low patch); every `simulate` flag modifies it. The adhesion flags
//! (`--condition`, `--patch`, `--step-at`, `--conditions-file`) replace its adhesion layout
//! (dry and no patches unless the flags say otherwise); the other flags (speed, duration,
//! seed, track, sensors, …) change only what they name. The first line on standard error
//! says which scenario ran and which of its conditions the run reached.

use crate::args::ClassifyOptions;
use crate::scenario_args::SimulateArgs;
use adhesion::Feed;
use adhesion::design::EstimatorOptions;
use adhesion::io::{Output, OutputTarget, write_all};
use adhesion::sweep::ChainSetup;
use adhesion::vehicle::VehicleInUse;
use anyhow::{Context, Result, bail};
use clap::Args;
use fusion::EvaluateParams;
use std::io::Write as _;
use std::path::PathBuf;
use vehicle_dynamics::Simulation;

/// Arguments of `run`: every `simulate` option, plus estimation, classification and
/// scoring options.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario (the options of `simulate`; --output is the per-sample classification).
    #[command(flatten)]
    pub scenario: SimulateArgs,
    /// Estimator tuning TOML; default fixtures/estimator/default.toml.
    #[arg(long)]
    pub tuning: Option<std::path::PathBuf>,
    /// Force prior scheduled by speed: the given TOML (default: the bundled schedule,
    /// unless --tuning or --fixed-prior; see `estimate`).
    #[arg(long, num_args = 0..=1, conflicts_with = "fixed_prior")]
    pub schedule: Option<Option<std::path::PathBuf>>,
    /// Use the one force prior of the tuning at every speed (see `estimate`).
    #[arg(long)]
    pub fixed_prior: bool,
    /// Classification options.
    #[command(flatten)]
    pub classify: ClassifyOptions,
    /// Track-data mode: the classifier also gets the track alignment at each wheelset
    /// (the simulated track, standing in for a track-recording profile).
    #[arg(long)]
    pub track: bool,
    /// Settling time excluded from the estimator's R² [s].
    #[arg(long, default_value_t = adhesion::scores::DEFAULT_R2_SETTLE_S, value_parser = crate::args::float_in(0.0, 600.0, "s"))]
    pub score_settle: f64,
    /// Settling time excluded from the classification scores [s].
    #[arg(long, default_value_t = EvaluateParams::default().settle_s, value_parser = crate::args::float_in(0.0, 600.0, "s"))]
    pub evaluate_settle: f64,
    /// A classification must hold this long to count as a detection or a false alarm [s].
    #[arg(long, default_value_t = EvaluateParams::default().min_alarm_s, value_parser = crate::args::float_in(0.0, 60.0, "s"))]
    pub min_alarm: f64,
    /// Write the per-channel estimator scores to this CSV (channel, r2, rms_true, rms_error).
    #[arg(long)]
    pub scores: Option<std::path::PathBuf>,
    /// Write the classification summary (metric,value) to this CSV.
    #[arg(long)]
    pub classification_scores: Option<std::path::PathBuf>,
    /// Artefacts made for another vehicle.
    #[command(flatten)]
    pub vehicle_check: crate::args::VehicleCheckArgs,
}

/// Runs the command.
pub fn run(args: &RunArgs) -> Result<()> {
    // The main job, its adhesion layout replaced when an adhesion flag is given (one
    // definition with the Python `run_chain`: `ScenarioOptions::run_base`).
    let options = crate::scenario_args::options(&args.scenario)?;
    let main_job = options.run_base()?;
    let label = if args.scenario.scenario.is_some() {
        "the given scenario"
    } else if options.sets_adhesion() {
        "the main job with the adhesion of the flags"
    } else {
        "the built-in main job"
    };
    let output = match args.scenario.output.as_deref() {
        Some("-") => bail!(
            "run --output: give a file for the per-sample classification (the report is on standard output)"
        ),
        Some(p) => Some(Output::open(&OutputTarget::parse(p))?),
        None => None,
    };
    let resolved = crate::scenario_args::resolve_over(&args.scenario, main_job)?;
    let sc = &resolved.scenario;
    let sim = Simulation::new(sc).context("simulation")?;
    let dt = 1.0 / sc.sample_rate_hz;
    // The scenario's vehicle (--vehicle, or the one a --scenario file names) is the one
    // the estimator, the calibration and the mode models are for.
    let vehicle_file = resolved.file.vehicle_file.as_ref().map(PathBuf::from);
    let policy = args.vehicle_check.policy();
    let estimator = EstimatorOptions {
        vehicle: vehicle_file.clone(),
        tuning: args.tuning.clone(),
        schedule: args.schedule.clone(),
        fixed_prior: args.fixed_prior,
        mismatch: policy,
    };
    let gains = crate::config::estimator_design(
        &estimator,
        true,
        dt,
        &adhesion::sensor_map::SensorSet::all(),
        &std::cell::Cell::new(false),
    )?;
    let vehicle = VehicleInUse::new(
        vehicle_dynamics::Vehicle::new(sc.vehicle.clone()).context("vehicle")?,
        vehicle_file,
    );
    let started = std::time::Instant::now();
    let (calibration, modes) =
        crate::config::calibration_and_modes(&args.classify, &vehicle, policy, dt)?;
    let setup = ChainSetup {
        gains,
        calibration,
        modes,
        track: args.track,
        feed: Feed::default(),
        evaluate: EvaluateParams {
            settle_s: args.evaluate_settle,
            min_alarm_s: args.min_alarm,
        },
        r2_settle_s: args.score_settle,
        sensor_layout: estimator::SensorLayout::all(),
        layouts: Vec::new(),
    };
    let build_s = started.elapsed().as_secs_f64();
    let started = std::time::Instant::now();
    let (out, rows) = match output {
        Some(mut file) => {
            let out = setup.run(&sim, sc, Some(&mut file))?;
            (out, Some(file))
        }
        None => (setup.run(&sim, sc, None)?, None),
    };
    let elapsed = started.elapsed().as_secs_f64();
    if out.fused.samples == 0 {
        bail!("the run produced no samples");
    }
    if let Some(file) = rows {
        file.commit()?;
    }
    if let Some(p) = &args.scores {
        write_all(
            &OutputTarget::File(p.clone()),
            &adhesion::report::r2_csv(&out),
        )?;
    }
    if let Some(p) = &args.classification_scores {
        let text = adhesion::report::summary_csv(&out.fused);
        write_all(&OutputTarget::File(p.clone()), &text)?;
    }
    if !args.scenario.quiet {
        eprint!(
            "{}",
            adhesion::report::run_banner(
                label,
                sc,
                &out,
                args.track,
                !args.classify.no_imm,
                build_s,
                elapsed
            )
        );
    }
    // Through a locked handle with errors propagated (a closed pipe ends quietly in main).
    let text = adhesion::report::run_report(&out, &setup.calibration, args.score_settle);
    std::io::stdout().lock().write_all(text.as_bytes())?;
    Ok(())
}
