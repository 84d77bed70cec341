//! `adhesion-cli fit-prior`: fit the estimator's coupled force prior
//! ([`estimator::prior`]) to training force histories and write it as a speed schedule
//! (and optionally a complete tuning file).
//!
//! Training data are either the built-in set — the bundled vehicle simulated over the
//! adhesion conditions × seeds at each design speed — or sensor CSVs with truth columns
//! (`ws1..4_force_lat_true_n`, `ws1..4_torque_yaw_true_nm`, `time_s`, `speed_mps`), one
//! run per file, e.g. from `simulate` or from another multibody code. Runs are grouped by
//! speed; each group gives one design point, fitted at a lag of `--lag-distance` metres of
//! track. The truth is only used here, offline: the estimator that reads the prior never
//! sees truth, labels or the creep law.
//!
//! The bundled `fixtures/estimator/speed_schedule.toml` and the prior in
//! `fixtures/estimator/default.toml` are this command's output with its defaults
//! (`just fit-prior`; a test checks that they are reproduced exactly).

use crate::args::{SeedList, parse_seeds};
use adhesion::input::uniform_interval;
use adhesion::io::Columns;
use adhesion::io::{Output, OutputTarget};
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use estimator::{CoupledPrior, CoupledPriorFit, PriorFitOptions, RunWeighting, fit_coupled_prior};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::io::Write as _;
use vehicle_dynamics::{ScenarioFile, Simulation};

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
    /// Built-in set: vehicle TOML (default the bundled Mk3).
    #[arg(long)]
    pub vehicle: Option<String>,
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

/// One training run: its speed, sample interval and the 8 truth channels.
struct TrainingRun {
    label: String,
    speed_mps: f64,
    dt_s: f64,
    forces: Vec<[f64; 8]>,
}

/// The 8 truth columns, in channel order.
fn truth_columns() -> Vec<String> {
    (1..=4)
        .map(|w| format!("ws{w}_force_lat_true_n"))
        .chain((1..=4).map(|w| format!("ws{w}_torque_yaw_true_nm")))
        .collect()
}

fn read_csv(path: &str, settle_s: f64) -> Result<TrainingRun> {
    let truth = truth_columns();
    let mut wanted: Vec<&str> = vec!["time_s", "speed_mps"];
    wanted.extend(truth.iter().map(String::as_str));
    let cols = Columns::read(path, &wanted)?;
    let time = cols.get("time_s");
    let dt = uniform_interval(path, time, &cols.lines)?;
    let speed = cols.get("speed_mps");
    for (k, &v) in speed.iter().enumerate() {
        if !(v.is_finite() && (2.0..=100.0).contains(&v)) {
            bail!(
                "{path}: line {}: speed_mps = {v} is outside the accepted range [2, 100] m/s",
                cols.lines[k]
            );
        }
    }
    let mean = speed.iter().sum::<f64>() / speed.len() as f64;
    if let Some(k) = speed.iter().position(|v| (v - mean).abs() > 0.02 * mean) {
        bail!(
            "{path}: line {}: speed {} m/s differs from the run's mean {mean:.3} m/s by more than 2 %; the prior is fitted per speed, so give constant-speed runs",
            cols.lines[k],
            speed[k]
        );
    }
    let skip = (settle_s / dt).round() as usize;
    let n = time.len();
    if n <= skip + 1 {
        bail!("{path}: {n} rows, none left after the {settle_s} s settling time");
    }
    let forces = (skip..n)
        .map(|k| {
            let mut row = [0.0; 8];
            for (c, name) in truth.iter().enumerate() {
                let v = cols.get(name)[k];
                if !v.is_finite() {
                    bail!("{path}: line {}: {name} = {v} is not finite", cols.lines[k]);
                }
                row[c] = v;
            }
            Ok(row)
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(TrainingRun {
        label: path.to_string(),
        speed_mps: mean,
        dt_s: dt,
        forces,
    })
}

fn simulate_run(a: &FitPriorArgs, cond: &str, speed: f64, seed: u64) -> Result<TrainingRun> {
    let mut f = ScenarioFile {
        duration_s: a.duration + a.settle,
        seed,
        vehicle_file: a.vehicle.clone(),
        ..ScenarioFile::default()
    };
    f.speed.constant_mps = Some(speed);
    f.adhesion.default = cond.to_string();
    f.irregularity.scale = a.irregularity_scale;
    let resolved = adhesion::io::resolve_scenario(f)?;
    let sc = &resolved.scenario;
    let dt = 1.0 / sc.sample_rate_hz;
    let skip = (a.settle / dt).round() as usize;
    let mut forces = Vec::with_capacity(sc.sample_count());
    let mut k = 0usize;
    Simulation::new(sc).context("simulation")?.run(|s| {
        if k >= skip {
            let mut row = [0.0; 8];
            row[..4].copy_from_slice(&s.truth.force_lat_n);
            row[4..].copy_from_slice(&s.truth.torque_yaw_nm);
            forces.push(row);
        }
        k += 1;
        std::ops::ControlFlow::Continue(())
    })?;
    Ok(TrainingRun {
        label: format!("{cond} at {speed} m/s, seed {seed}"),
        speed_mps: speed,
        dt_s: dt,
        forces,
    })
}

/// A fitted design point.
struct Point {
    speed_mps: f64,
    runs: Vec<String>,
    fit: CoupledPriorFit,
    rms: [f64; 8],
}

fn matrix_toml(m: &[[f64; 8]; 8]) -> String {
    let mut s = String::from("[\n");
    for row in m {
        let cells: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
        let _ = writeln!(s, "  [{}],", cells.join(", "));
    }
    s.push(']');
    s
}

fn coupled_toml(table: &str, p: &CoupledPrior) -> String {
    format!(
        "[{table}]\ndrift_1ps = {}\nintensity = {}\n",
        matrix_toml(&p.drift_1ps),
        matrix_toml(&p.intensity)
    )
}

fn point_comment(p: &Point, dt: f64) -> String {
    format!(
        "# {} m/s: lag {} samples ({:.4} s), {} samples from {} runs, slowest decay {:.3} 1/s, {} eigenvalue(s) of Q raised to the floor;\n# stationary rms F1..F4 [N] {:.0?}, M1..M4 [N m] {:.0?}\n",
        p.speed_mps,
        p.fit.lag_samples,
        p.fit.lag_samples as f64 * dt,
        p.fit.samples,
        p.runs.len(),
        p.fit.slowest_decay_1ps,
        p.fit.clipped_eigenvalues,
        &p.rms[..4],
        &p.rms[4..]
    )
}

fn provenance(a: &FitPriorArgs) -> String {
    let set = if a.inputs.is_empty() {
        format!(
            "the built-in training set: {} vehicle, conditions {}, seeds {:?}, {} s runs after {} s settling, irregularity x{}",
            a.vehicle.as_deref().unwrap_or("bundled Mk3"),
            a.conditions.join(", "),
            a.seeds.0,
            a.duration,
            a.settle,
            a.irregularity_scale
        )
    } else {
        format!(
            "{} CSV file(s) after {} s settling",
            a.inputs.len(),
            a.settle
        )
    };
    let weighting = match a.weighting {
        Weighting::InverseRms => "inverse-rms",
        Weighting::Equal => "equal",
    };
    format!(
        "# Fitted by `adhesion-cli fit-prior` ({set}; lag {} m of track, weighting {weighting}).\n",
        a.lag_distance
    )
}

/// Runs `fit-prior`.
pub fn run(a: &FitPriorArgs) -> Result<()> {
    let started = std::time::Instant::now();
    let runs: Vec<TrainingRun> = if a.inputs.is_empty() {
        for &v in &a.speeds {
            if !(5.0..=60.0).contains(&v) {
                bail!("--speeds: {v} m/s is outside the accepted range [5, 60] m/s");
            }
        }
        let mut cases = Vec::new();
        for &v in &a.speeds {
            for c in &a.conditions {
                for &s in &a.seeds.0 {
                    cases.push((c.clone(), v, s));
                }
            }
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(a.jobs.map_or(0, usize::from))
            .build()
            .context("thread pool")?;
        pool.install(|| {
            cases
                .par_iter()
                .map(|(c, v, s)| {
                    simulate_run(a, c, *v, *s)
                        .with_context(|| format!("training run {c} at {v} m/s, seed {s}"))
                })
                .collect::<Result<Vec<_>>>()
        })?
    } else {
        a.inputs
            .iter()
            .map(|p| read_csv(p, a.settle))
            .collect::<Result<Vec<_>>>()?
    };
    let Some(first) = runs.first() else {
        bail!("no training runs (give --input files, or at least one speed, condition and seed)");
    };
    let dt = first.dt_s;
    if let Some(r) = runs.iter().find(|r| (r.dt_s - dt).abs() > 1e-9 * dt) {
        bail!(
            "{}: sample interval {} s differs from {} s of {}; give runs at one sample rate",
            r.label,
            r.dt_s,
            dt,
            first.label
        );
    }
    // Group by speed (to 0.5 m/s).
    let mut groups: Vec<(f64, Vec<&TrainingRun>)> = Vec::new();
    for r in &runs {
        let key = (r.speed_mps * 2.0).round() / 2.0;
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, g)) => g.push(r),
            None => groups.push((key, vec![r])),
        }
    }
    groups.sort_by(|x, y| x.0.total_cmp(&y.0));
    let weighting = match a.weighting {
        Weighting::InverseRms => RunWeighting::InverseRms,
        Weighting::Equal => RunWeighting::Equal,
    };
    let mut points = Vec::new();
    for (speed, g) in &groups {
        let mean_speed = g.iter().map(|r| r.speed_mps).sum::<f64>() / g.len() as f64;
        let data: Vec<&[[f64; 8]]> = g.iter().map(|r| r.forces.as_slice()).collect();
        let opts =
            PriorFitOptions::from_distance(a.lag_distance, mean_speed).with_weighting(weighting);
        let fit = fit_coupled_prior(&data, dt, &opts)
            .with_context(|| format!("fitting the prior at {speed} m/s"))?;
        let rms = fit.prior.stationary_rms()?;
        points.push(Point {
            speed_mps: *speed,
            runs: g.iter().map(|r| r.label.clone()).collect(),
            fit,
            rms,
        });
    }
    let mut text = String::from(
        "# Speed schedule of the creep-force estimator's force prior (crates/estimator,\n# `SpeedSchedule`, used by `ScheduledGains` / `ScheduledEstimator`, `estimate --schedule`).\n# One [[point]] per design speed, strictly increasing; the filter of the design point\n# nearest to the current speed runs (state kept across switches). Sample rate and sensor\n# noise come from the base tuning. Each point carries a coupled first-order Gauss-Markov\n# prior of the 8 force channels [F1..F4 (N), M1..M4 (N m)]: df/dt = A f + w, E[w w^T] =\n# Q delta: drift_1ps = A (row i, column j in unit_i / (unit_j s)), intensity = Q\n# (unit_i unit_j / s). See docs/estimator.md and crates/estimator/src/prior.rs.\n# Regenerate with `just fit-prior`; do not edit by hand.\n",
    );
    text.push_str(&provenance(a));
    for p in &points {
        let _ = write!(
            text,
            "\n{}[[point]]\nspeed_mps = {:?}\n\n{}",
            point_comment(p, dt),
            p.speed_mps,
            coupled_toml("point.coupled", &p.fit.prior)
        );
    }
    // Parse back: what we write must load.
    estimator::SpeedSchedule::from_toml_str(&text)
        .context("the written schedule does not parse back (a bug)")?;
    let tuning_text = match &a.tuning_output {
        Some(_) => {
            let p = points
                .iter()
                .min_by(|x, y| {
                    (x.speed_mps - a.tuning_speed)
                        .abs()
                        .total_cmp(&(y.speed_mps - a.tuning_speed).abs())
                })
                .context("no design point")?;
            let t = tuning_toml(a, p, dt);
            estimator::EstimatorTuning::from_toml_str(&t)
                .context("the written tuning does not parse back (a bug)")?;
            Some(t)
        }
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
        eprintln!(
            "fitted {} design point(s) from {} runs in {:.1} s",
            points.len(),
            runs.len(),
            started.elapsed().as_secs_f64()
        );
        for p in &points {
            eprint!("  {}", point_comment(p, dt).replace("\n#", "\n   "));
        }
    }
    Ok(())
}

fn tuning_toml(a: &FitPriorArgs, p: &Point, dt: f64) -> String {
    let d = estimator::EstimatorTuning::default();
    let fm = &d.force_model;
    format!(
        "# Default tuning of the Kalman-Bucy creep-force estimator (crates/estimator).\n# Every key is optional; unknown keys are rejected. Regenerate with `just fit-prior`.\n\n# Sample rate of the sensor stream [Hz], [10, 2000] (replaced by the input's rate).\nsample_rate_hz = {:?}\n\n[sensors]\n# White noise, rms per sample at sample_rate_hz (the sensor model of vehicle-dynamics:\n# modest-cost MEMS). Continuous intensity used by the CARE: sigma^2 / sample_rate_hz.\naccel_noise_mps2 = {:?}   # lateral accelerometers [m/s^2], (0, 10]\ngyro_noise_radps = {:?}  # yaw-rate gyros [rad/s], (0, 1]\n\n[force_model]\n# Per-channel first-order Gauss-Markov prior (df/dt = -f/tau + w, q = 2 rms^2 / tau),\n# used only without the coupled table below.\ncorrelation_time_s = {:?}                         # tau [s], [1e-3, 10]\nforce_rms_n = {:?}      # lateral force, wheelsets 1-4 [N], (0, 1e6]\ntorque_rms_nm = {:?}  # yaw torque, wheelsets 1-4 [N m], (0, 1e7]\n\n# Coupled prior of the 8 channels [F1..F4 (N), M1..M4 (N m)]: df/dt = A f + w,\n# E[w w^T] = Q delta; drift_1ps = A (unit_i / (unit_j s)), intensity = Q (unit_i unit_j / s).\n# It replaces the per-channel prior. crates/estimator/src/prior.rs, docs/estimator.md.\n{}{}{}",
        (1e6 / dt).round() / 1e6,
        d.sensors.accel_noise_mps2,
        d.sensors.gyro_noise_radps,
        fm.correlation_time_s,
        fm.force_rms_n,
        fm.torque_rms_nm,
        provenance(a),
        point_comment(p, dt),
        coupled_toml("force_model.coupled", &p.fit.prior)
    )
}
