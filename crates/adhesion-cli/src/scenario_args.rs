//! The scenario flags shared by `simulate` and `run` (`--scenario FILE` and the flags that
//! override it) and their resolution into a scenario with every file it names loaded
//! (`adhesion::io::resolve_scenario`).

use crate::args::{float_above, float_in};
use adhesion::io::{ResolvedScenario, resolve_scenario};
use adhesion::scenarios::ScenarioOptions;
use anyhow::{Context, Result};
use clap::Args;
use std::path::{Path, PathBuf};
use vehicle_dynamics::scenario::CreepLawChoice;
use vehicle_dynamics::{IrregularityLevel, ScenarioFile, SensorPreset};

/// Arguments of `simulate`. Flags override the values of `--scenario`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Scenario TOML (see `docs/file-formats.md`); flags below override its values. File
    /// names inside it are relative to its folder.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Vehicle TOML; default the bundled BR Mk3 (fixtures/vehicles/mk3.toml).
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Constant speed [m/s], 2–100. Default 30.
    #[arg(long, value_parser = float_in(2.0, 100.0, "m/s"))]
    pub speed: Option<f64>,
    /// Speed profile instead of a constant speed: TIME_S:SPEED_MPS pairs, comma separated,
    /// linear between points, first at time 0 (e.g. 0:20,30:40).
    #[arg(long)]
    pub speed_profile: Option<String>,
    /// Recorded duration [s], (0, 3600]. Default 60.
    #[arg(long, value_parser = float_above(0.0, 3600.0, "s"))]
    pub duration: Option<f64>,
    /// Adhesion condition outside patches (dry, wet, low, very-low or a --conditions-file
    /// name). Default dry.
    #[arg(long)]
    pub condition: Option<String>,
    /// TOML of extra adhesion conditions ([conditions.<name>] Polach sets).
    #[arg(long)]
    pub conditions_file: Option<PathBuf>,
    /// The paper's step test: time [s] at which the leading wheelset enters NAME (--step-to)
    /// to the end of the run; each following wheelset enters it in turn.
    #[arg(long, value_parser = float_in(0.0, 3600.0, "s"), requires = "step_to")]
    pub step_at: Option<f64>,
    /// Condition after --step-at.
    #[arg(long, requires = "step_at")]
    pub step_to: Option<String>,
    /// An adhesion patch START_M:END_M:NAME along the track (distance of the leading
    /// wheelset from its position at t = 0); repeatable; later patches win.
    #[arg(long = "patch")]
    pub patches: Vec<String>,
    /// Seed of every random choice (irregularity phases, sensor noise). Default 1.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Irregularity scale factor, 0–10 (0.5 / 1 / 2 = half / full / double). Default 1.
    #[arg(long, value_parser = float_in(0.0, 10.0, "-"))]
    pub irregularity_scale: Option<f64>,
    /// ERRI B176 irregularity level: low or high. Default low.
    #[arg(long, value_parser = crate::args::parse_level)]
    pub irregularity_level: Option<IrregularityLevel>,
    /// Seed of the irregularity alone (default: --seed), e.g. to keep the track while
    /// changing the sensor noise.
    #[arg(long)]
    pub irregularity_seed: Option<u64>,
    /// Measured alignment CSV with columns distance_m, alignment_m (instead of ERRI).
    #[arg(long)]
    pub irregularity_file: Option<PathBuf>,
    /// Output sample rate [Hz], 10–2000. Default 200.
    #[arg(long, value_parser = float_in(10.0, 2000.0, "Hz"))]
    pub sample_rate: Option<f64>,
    /// Accelerometer noise, rms per sample [m/s²], 0–10. Default 0.02.
    #[arg(long, value_parser = float_in(0.0, 10.0, "m/s²"))]
    pub accel_noise: Option<f64>,
    /// Gyro noise, rms per sample [rad/s], 0–1. Default 0.001.
    #[arg(long, value_parser = float_in(0.0, 1.0, "rad/s"))]
    pub gyro_noise: Option<f64>,
    /// Constant accelerometer bias [m/s²], −10–10. Default 0.
    #[arg(long, value_parser = float_in(-10.0, 10.0, "m/s²"))]
    pub accel_bias: Option<f64>,
    /// Constant gyro bias [rad/s], −1–1. Default 0.
    #[arg(long, value_parser = float_in(-1.0, 1.0, "rad/s"))]
    pub gyro_bias: Option<f64>,
    /// Sensor error preset: ideal (white noise and the biases above only), mems (a low-cost uncalibrated MEMS IMU: per-sensor offsets ±0.3 m/s² and ±17.5
    /// mrad/s, scale factor ±2 %, misalignment ±0.02 rad, bias random walk and
    /// instability, drift, quantisation, noise ×1.5 plus the data-sheet density) or
    /// tactical (an ADIS16495-class IMU). Per-sensor values are drawn from --seed; the
    /// scenario's [sensors] section overrides any of them (docs/file-formats.md), the
    /// values and their sources are in docs/vehicle-dynamics.md. Default ideal.
    #[arg(long, value_parser = crate::args::parse_preset)]
    pub sensor_preset: Option<SensorPreset>,
    /// Run-in simulated before t = 0 and not recorded [s], 0–60. Default 3.
    #[arg(long, value_parser = float_in(0.0, 60.0, "s"))]
    pub settle: Option<f64>,
    /// Creep law at the contacts: polach (default) or linear (Kalker × (k_A + k_S)/2).
    #[arg(long, value_parser = adhesion::scenarios::parse_creep_law)]
    pub creep_law: Option<CreepLawChoice>,
    /// A curve START_M:TRANSITION_M:LENGTH_M:RADIUS_M:CANT_MM (entry and exit clothoids of
    /// TRANSITION_M, constant radius over LENGTH_M; RADIUS_M + left-hand, − right-hand,
    /// |R| ≥ 150; cant 0–180 mm over 1500 mm); repeatable, in order, not overlapping.
    #[arg(long = "curve", allow_hyphen_values = true)]
    pub curves: Vec<String>,
    /// Track geometry CSV with columns distance_m, curvature_1pm, cant_rad (instead of
    /// --curve); it must cover the whole run.
    #[arg(long, conflicts_with = "curves")]
    pub track_file: Option<PathBuf>,
    /// Output CSV file, or - for standard output. `simulate`: the sensor CSV (default -;
    /// Parquet when FILE ends in .parquet), written atomically with a sidecar
    /// FILE.scenario.toml (and FILE.vehicle.toml, FILE.conditions.toml). `run`: the per-sample classification (the `classify`
    /// columns plus truth_ws1; default none).
    #[arg(long, short)]
    pub output: Option<String>,
    /// Do not print the run summary on standard error.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Merges `--scenario` and the flags and loads every file they name.
pub fn resolve(args: &SimulateArgs) -> Result<ResolvedScenario> {
    resolve_over(args, ScenarioFile::default())
}

/// The library's scenario options of the flags (the compact forms parsed here, in flag
/// order, so that the first bad one is reported).
pub fn options(args: &SimulateArgs) -> Result<ScenarioOptions> {
    Ok(ScenarioOptions {
        vehicle_file: args.vehicle.clone(),
        speed_mps: args.speed,
        speed_profile: match &args.speed_profile {
            Some(p) => Some(adhesion::scenarios::parse_speed_profile(p)?),
            None => None,
        },
        duration_s: args.duration,
        condition: args.condition.clone(),
        conditions_file: args.conditions_file.clone(),
        step: args.step_at.zip(args.step_to.clone()),
        patches: args
            .patches
            .iter()
            .map(|p| adhesion::scenarios::parse_patch(p))
            .collect::<adhesion::Result<_>>()?,
        seed: args.seed,
        irregularity_scale: args.irregularity_scale,
        irregularity_level: args.irregularity_level,
        irregularity_seed: args.irregularity_seed,
        irregularity_file: args.irregularity_file.clone(),
        sample_rate_hz: args.sample_rate,
        accel_noise_mps2: args.accel_noise,
        gyro_noise_radps: args.gyro_noise,
        accel_bias_mps2: args.accel_bias,
        gyro_bias_radps: args.gyro_bias,
        sensor_preset: args.sensor_preset,
        settle_s: args.settle,
        creep_law: args.creep_law,
        curves: args
            .curves
            .iter()
            .map(|c| adhesion::scenarios::parse_curve(c))
            .collect::<adhesion::Result<_>>()?,
        track_file: args.track_file.clone(),
    })
}

/// As [`resolve`], with `default` as the scenario when `--scenario` is not given.
pub fn resolve_over(args: &SimulateArgs, default: ScenarioFile) -> Result<ResolvedScenario> {
    let (file, base) = match &args.scenario {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read scenario file {}", p.display()))?;
            let f = ScenarioFile::from_toml_str(&text)
                .with_context(|| format!("in scenario file {}", p.display()))?;
            (f, p.parent().map(Path::to_path_buf).unwrap_or_default())
        }
        None => (default, PathBuf::new()),
    };
    let file = options(args)?.apply(file, &base);
    match &args.scenario {
        Some(p) => resolve_scenario(file)
            .with_context(|| format!("in scenario file {} (with the flags given)", p.display())),
        None => resolve_scenario(file).map_err(|e| name_the_flag(e, args)),
    }
}

/// A condition name refused while no scenario file was given came from a flag: say
/// which (`--condition`, the k-th `--patch`, `--step-to`) instead of the scenario key.
fn name_the_flag(e: adhesion::Error, args: &SimulateArgs) -> anyhow::Error {
    let Some(vehicle_dynamics::VehicleError::Condition { field, source }) =
        e.find::<vehicle_dynamics::VehicleError>()
    else {
        return e.into();
    };
    let flag = match field.as_str() {
        "adhesion.default" => "--condition".to_string(),
        "adhesion.step_to" => "--step-to".to_string(),
        f => match f
            .strip_prefix("adhesion.patches[")
            .and_then(|r| r.split(']').next())
            .and_then(|k| k.parse::<usize>().ok())
            .and_then(|k| args.patches.get(k).map(|p| (k, p)))
        {
            Some((k, p)) => format!("--patch {p} (patch {})", k + 1),
            None => return e.into(),
        },
    };
    let hint = if args.conditions_file.is_some() {
        ""
    } else {
        "; add a condition with --conditions-file"
    };
    anyhow::anyhow!("{flag}: {source}{hint}")
}
