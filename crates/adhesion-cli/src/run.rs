//! `adhesion-cli run`: the whole chain in memory on one scenario — simulate the bundled (or
//! given) vehicle, estimate the wheel/rail forces from the simulated sensors alone, and
//! score the estimates against the truth. Classification and evaluation against the
//! adhesion truth join this chain with the fusion layer (issue 6).

use crate::estimate::{Filter, R2Acc, channel_names};
use crate::output::{Output, OutputTarget};
use crate::simulate::{SimulateArgs, resolve};
use anyhow::{Context, Result};
use clap::Args;
use std::io::Write as _;
use std::ops::ControlFlow;
use vehicle_dynamics::Simulation;

/// Arguments of `run`: every `simulate` option, plus scoring options.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario (same options as `simulate`; its --output is ignored here).
    #[command(flatten)]
    pub scenario: SimulateArgs,
    /// Estimator tuning TOML; default fixtures/estimator/default.toml.
    #[arg(long)]
    pub tuning: Option<std::path::PathBuf>,
    /// Gains scheduled by speed: the bundled schedule or the given TOML (see `estimate`).
    #[arg(long, num_args = 0..=1)]
    pub schedule: Option<Option<std::path::PathBuf>>,
    /// Settling time excluded from the scores [s].
    #[arg(long, default_value = "2", value_parser = crate::args::float_in(0.0, 600.0, "s"))]
    pub score_settle: f64,
    /// Write the per-channel scores to this CSV (channel, r2, rms_true, rms_error).
    #[arg(long)]
    pub scores: Option<std::path::PathBuf>,
}

/// The estimator's scores on one simulated run.
pub struct Scores {
    /// R² accumulators per channel (F1..F4, M1..M4).
    pub r2: [R2Acc; 8],
    /// The simulation's statistics.
    pub summary: vehicle_dynamics::SimulationSummary,
}

/// Simulates `sim`, estimates from its sensor readings alone (sample by sample, nothing
/// stored) and scores the estimates after `settle_s`.
pub fn score(sim: &Simulation<'_>, mut est: Filter, settle_s: f64) -> Result<Scores> {
    let mut acc = [R2Acc::default(); 8];
    let summary = sim.run(|s| {
        // Only the sensor readings reach the estimator.
        let e = est.update(&s.sensors.values(), s.speed_mps);
        if s.time_s >= settle_s {
            let truth: [f64; 8] = std::array::from_fn(|k| {
                if k < 4 {
                    s.truth.force_lat_n[k]
                } else {
                    s.truth.torque_yaw_nm[k - 4]
                }
            });
            for (k, (t, e)) in truth.iter().zip(e.channels()).enumerate() {
                acc[k].push(*t, e);
            }
        }
        ControlFlow::Continue(())
    })?;
    Ok(Scores { r2: acc, summary })
}

/// Runs the command.
pub fn run(args: &RunArgs) -> Result<()> {
    let resolved = resolve(&args.scenario)?;
    let sc = &resolved.scenario;
    let sim = Simulation::new(sc).context("simulation")?;
    let dt = 1.0 / sc.sample_rate_hz;
    let filter = Filter::new(
        args.scenario.vehicle.as_ref(),
        args.tuning.as_ref(),
        args.schedule.as_ref().map(Option::as_ref),
        dt,
    )?;
    let started = std::time::Instant::now();
    let scores = score(&sim, filter, args.score_settle)?;
    let summary = &scores.summary;
    let acc = scores.r2;
    let elapsed = started.elapsed().as_secs_f64();
    let names = channel_names();
    let mut out = String::new();
    out.push_str("channel,r2,rms_true,rms_error\n");
    for k in 0..8 {
        out.push_str(&format!(
            "{},{},{},{}\n",
            names[k],
            acc[k].value(),
            acc[k].rms_true(),
            acc[k].rms_error()
        ));
    }
    if let Some(p) = &args.scores {
        let mut o = Output::open(&OutputTarget::File(p.clone()))?;
        o.write_all(out.as_bytes())?;
        o.commit()?;
    }
    if !args.scenario.quiet {
        let (v0, v1) = sc.speed.range();
        eprintln!(
            "run: {} s at {v0}-{v1} m/s, adhesion default '{}', irregularity x{} (seed {}); simulate + estimate {:.2} s ({:.0}x real time)",
            sc.duration_s,
            sc.adhesion.names[0],
            sc.irregularity_scale,
            sc.seed,
            elapsed,
            sc.duration_s / elapsed.max(1e-9)
        );
        for (i, first) in summary.first_flange_contact.iter().enumerate() {
            if let Some((t, x)) = first {
                eprintln!(
                    "flange contact: wheelset {} first at t = {t:.2} s, {x:.0} m",
                    i + 1
                );
            }
        }
    }
    // Through a locked handle with errors propagated (a closed pipe ends quietly in main).
    let mut so = std::io::stdout().lock();
    writeln!(
        so,
        "estimator scores after {} s (R² = 1 − SSE/SST against the simulated truth):",
        args.score_settle
    )?;
    writeln!(
        so,
        "{:<18} {:>8} {:>12} {:>12}",
        "channel", "R²", "rms true", "rms error"
    )?;
    for k in 0..8 {
        let unit = if k < 4 { "N" } else { "N·m" };
        writeln!(
            so,
            "{:<18} {:>8.3} {:>10.0} {unit:<3} {:>8.0} {unit}",
            names[k],
            acc[k].value(),
            acc[k].rms_true(),
            acc[k].rms_error()
        )?;
    }
    Ok(())
}
