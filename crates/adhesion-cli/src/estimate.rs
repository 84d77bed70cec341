//! `adhesion-cli estimate`: sensor CSV in, estimated wheel/rail forces CSV out, row by row.
//!
//! The estimator sees only the 14 sensor columns (never the truth columns, the adhesion
//! label or any creep law). When the truth columns are present, R² per wheelset channel is
//! computed after a settling time and printed (and written with `--r2-output`).
//!
//! Input policy: `time_s` must be uniform (the sample interval is taken from the first two
//! rows; a row whose step differs is refused with its line number); an empty or NaN sensor
//! cell is a gap: the filter skips that sample's measurement update and keeps predicting
//! (documented in the estimator crate); an infinite value is refused.
//!
//! Plausibility (cheap unit checks, one comparison per cell): an accelerometer beyond
//! ±[`MAX_ACCEL_MPS2`] (≈ 100 g), a gyro beyond ±[`MAX_GYRO_RADPS`] (≈ 2000 °/s, the
//! widest common MEMS range) or a `speed_mps` beyond ±[`MAX_SPEED_MPS`] (the toolkit's
//! speed range; a km/h column trips it above 100 km/h) is refused with the line, the
//! column and the likely cause (`adhesion::input`).

use crate::args::float_in;
use adhesion::input::{MAX_SPEED_MPS, magnitude_limit};
use adhesion::io::{ColumnReader, Output, OutputTarget};
use adhesion::schema::{channel_names, estimates_header};
use adhesion::scores::R2Acc;
use anyhow::{Context, Result, bail};
use clap::Args;
use estimator::Estimate;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;
use vehicle_dynamics::sensor_column_names;

/// Arguments of `estimate`.
#[derive(Debug, Args)]
pub struct EstimateArgs {
    /// Sensor CSV (the columns of `simulate`; truth columns optional), or - for stdin.
    #[arg(long, short, default_value = "-")]
    pub input: String,
    /// Estimates CSV, or - for standard output (files are written atomically).
    #[arg(long, short, default_value = "-")]
    pub output: String,
    /// Vehicle TOML used to build the filter's design model; default the bundled Mk3.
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
    #[arg(long, default_value = "2", value_parser = float_in(0.0, 600.0, "s"))]
    pub settle: f64,
    /// Do not print the summary (R², gaps) on standard error.
    #[arg(long, short)]
    pub quiet: bool,
}

/// A row read ahead: (line, wanted values, pass-through values, truth values).
type BufferedRow = (u64, Vec<f64>, Vec<f64>, Option<Vec<f64>>);

/// Scores (after the settling time) and writes one estimate row.
#[allow(clippy::too_many_arguments)]
fn emit_row(
    settle_from: f64,
    t: f64,
    passv: &[f64],
    truth: Option<&[f64]>,
    e: &Estimate,
    acc: &mut [R2Acc; 8],
    line_buf: &mut String,
    out: &mut Output,
) -> Result<()> {
    if let Some(tr) = truth
        && t >= settle_from
    {
        for (k, (a, b)) in tr.iter().zip(e.channels()).enumerate() {
            acc[k].push(*a, b);
        }
    }
    line_buf.clear();
    let _ = write!(line_buf, "{}", t + 0.0);
    for v in passv {
        let _ = write!(line_buf, ",{}", v + 0.0);
    }
    for v in e.channels() {
        let _ = write!(line_buf, ",{}", v + 0.0);
    }
    line_buf.push('\n');
    out.write_all(line_buf.as_bytes())?;
    Ok(())
}

/// Runs the command.
pub fn run(args: &EstimateArgs) -> Result<()> {
    let sensor_names = sensor_column_names();
    let mut wanted: Vec<&str> = vec!["time_s"];
    wanted.extend(sensor_names.iter().map(String::as_str));
    let mut reader = ColumnReader::open(&args.input, &wanted)?;
    reader.set_empty_as_nan(true);
    let name = reader.name().to_string();

    // Optional pass-through and truth columns.
    let mut pass: Vec<&str> = ["distance_m", "speed_mps"]
        .into_iter()
        .filter(|c| reader.position(c).is_some())
        .collect();
    for k in &args.keep {
        if reader.position(k).is_none() {
            bail!(
                "{name}: --keep column '{k}' is not in the input (columns present: {})",
                reader.headers().join(", ")
            );
        }
        if !pass.contains(&k.as_str()) {
            pass.push(k.as_str());
        }
    }
    let truth_names: Vec<String> = (1..=4)
        .map(|i| format!("ws{i}_force_lat_true_n"))
        .chain((1..=4).map(|i| format!("ws{i}_torque_yaw_true_nm")))
        .collect();
    let truth_idx: Option<Vec<usize>> = truth_names.iter().map(|c| reader.position(c)).collect();
    let pass_idx: Vec<usize> = pass.iter().filter_map(|c| reader.position(c)).collect();
    if args.r2_output.is_some() && truth_idx.is_none() {
        bail!(
            "{name}: --r2-output needs the truth columns (ws1_force_lat_true_n ... ws4_torque_yaw_true_nm), which the input does not have"
        );
    }

    let mut row = vec![0.0; wanted.len()];
    let mut first: Vec<BufferedRow> = Vec::with_capacity(2);
    let extra = |r: &ColumnReader, idx: &[usize]| -> Result<Vec<f64>> {
        let mut v = vec![0.0; idx.len()];
        r.numbers_at(idx, &mut v)?;
        Ok(v)
    };
    while first.len() < 2 {
        match reader.next_row(&mut row)? {
            Some(line) => {
                let p = extra(&reader, &pass_idx)?;
                let t = match &truth_idx {
                    Some(ix) => Some(extra(&reader, ix)?),
                    None => None,
                };
                first.push((line, row.clone(), p, t));
            }
            None => bail!("{name}: needs at least 2 data rows to know the sample interval"),
        }
    }
    let t0 = first[0].1[0];
    let dt = first[1].1[0] - t0;
    if !t0.is_finite() {
        bail!(
            "{name}: line {}, column 'time_s': {t0} is not a finite time",
            first[0].0
        );
    }
    if !(dt.is_finite() && dt > 0.0) {
        bail!(
            "{name}: line {}: time_s must increase (got {} after {t0})",
            first[1].0,
            first[1].1[0]
        );
    }
    let rate = 1.0 / dt;
    if !(10.0..=2000.0).contains(&rate) {
        bail!(
            "{name}: lines {} and {}: sample rate {rate} Hz (time step {dt} s) is outside the accepted range [10, 2000] Hz (is time_s in ms?)",
            first[0].0,
            first[1].0
        );
    }
    let speed_pos = pass.iter().position(|c| *c == "speed_mps");
    if args.schedule.is_some() && speed_pos.is_none() {
        bail!("{name}: --schedule needs a speed_mps column in the input");
    }
    let lag_samples = (args.lag / dt).round() as usize;
    let shared = crate::config::estimator_design(
        args.vehicle.as_deref(),
        args.tuning.as_deref(),
        args.schedule.as_ref(),
        args.fixed_prior,
        speed_pos.is_some(),
        dt,
    )?;
    let mut est = shared.filter();
    let mut smoother = match lag_samples {
        0 => None,
        n => Some(shared.smoother(n)?),
    };
    // Smoother mode: the rows waiting for their estimate (time, pass-through, truth),
    // oldest first, at most `lag + 1`; their buffers are recycled.
    type Waiting = (f64, Vec<f64>, Option<Vec<f64>>);
    let mut waiting: std::collections::VecDeque<Waiting> =
        std::collections::VecDeque::with_capacity(lag_samples + 1);
    let mut spare: Vec<Waiting> = Vec::new();

    let mut out = Output::open(&OutputTarget::parse(&args.output))?;
    writeln!(out, "{}", estimates_header(&pass))?;
    let mut acc = [R2Acc::default(); 8];
    let mut line_buf = String::with_capacity(512);
    let mut gaps = 0u64;
    let mut rows = 0u64;
    let mut prev_t = t0 - dt;
    let tol = (1e-6 * dt).max(1e-9);
    let mut sensors = [0.0; 14];
    let limits: [(f64, &str); 14] =
        std::array::from_fn(|k| magnitude_limit(&sensor_names[k]).unwrap_or((f64::INFINITY, "")));
    let settle_from = t0 + args.settle;
    let emit = |t: f64,
                passv: &[f64],
                truth: Option<&[f64]>,
                e: &Estimate,
                acc: &mut [R2Acc; 8],
                line_buf: &mut String,
                out: &mut Output| {
        emit_row(settle_from, t, passv, truth, e, acc, line_buf, out)
    };
    let mut handle = |line: u64,
                      vals: &[f64],
                      passv: &[f64],
                      truth: Option<&[f64]>,
                      out: &mut Output|
     -> Result<()> {
        let t = vals[0];
        if !t.is_finite() {
            bail!("{name}: line {line}, column 'time_s': {t} is not a finite time");
        }
        if ((t - prev_t) - dt).abs() > tol.max(1e-9 * t.abs()) {
            bail!(
                "{name}: line {line}: non-uniform time step ({t} s after {prev_t} s; the sample interval is {dt} s)"
            );
        }
        prev_t = t;
        sensors.copy_from_slice(&vals[1..15]);
        for (k, v) in sensors.iter().enumerate() {
            if v.is_infinite() {
                bail!(
                    "{name}: line {line}, column '{}': infinite value",
                    sensor_names[k]
                );
            }
            if v.abs() > limits[k].0 {
                bail!(
                    "{name}: line {line}, column '{}': {v} is beyond ±{} ({})",
                    sensor_names[k],
                    limits[k].0,
                    limits[k].1
                );
            }
        }
        if let Some(i) = speed_pos
            && passv[i].abs() > MAX_SPEED_MPS
        {
            bail!(
                "{name}: line {line}, column 'speed_mps': {} m/s is beyond ±{MAX_SPEED_MPS} m/s (is the column in km/h?)",
                passv[i]
            );
        }
        if sensors.iter().any(|v| v.is_nan()) {
            gaps += 1;
        }
        rows += 1;
        if let Some(sm) = smoother.as_mut() {
            let mut w = spare.pop().unwrap_or_default();
            w.0 = t;
            w.1.clear();
            w.1.extend_from_slice(passv);
            match (truth, &mut w.2) {
                (Some(tr), Some(buf)) => {
                    buf.clear();
                    buf.extend_from_slice(tr);
                }
                (Some(tr), slot) => *slot = Some(tr.to_vec()),
                (None, slot) => *slot = None,
            }
            waiting.push_back(w);
            if let Some(e) = sm.push(&sensors, speed_pos.map_or(f64::NAN, |i| passv[i])) {
                let w = waiting
                    .pop_front()
                    .context("smoother returned an estimate for no waiting row (a bug)")?;
                emit(w.0, &w.1, w.2.as_deref(), &e, &mut acc, &mut line_buf, out)?;
                spare.push(w);
            }
            return Ok(());
        }
        let speed = speed_pos.map_or(f64::NAN, |i| passv[i]);
        let e: Estimate = est.update(&sensors, speed);
        emit(t, passv, truth, &e, &mut acc, &mut line_buf, out)
    };
    for (line, vals, p, t) in &first {
        handle(*line, vals, p, t.as_deref(), &mut out)?;
    }
    let mut passv = vec![0.0; pass_idx.len()];
    let mut truthv = vec![0.0; 8];
    while let Some(line) = reader.next_row(&mut row)? {
        reader.numbers_at(&pass_idx, &mut passv)?;
        let truth = match &truth_idx {
            Some(ix) => {
                reader.numbers_at(ix, &mut truthv)?;
                Some(truthv.as_slice())
            }
            None => None,
        };
        handle(line, &row, &passv, truth, &mut out)?;
    }
    if let Some(sm) = smoother.as_mut() {
        let mut result = Ok(());
        sm.finish(|e| {
            if result.is_err() {
                return;
            }
            result = match waiting.pop_front() {
                Some(w) => emit(
                    w.0,
                    &w.1,
                    w.2.as_deref(),
                    &e,
                    &mut acc,
                    &mut line_buf,
                    &mut out,
                ),
                None => Err(anyhow::anyhow!(
                    "smoother tail longer than the waiting rows (a bug)"
                )),
            };
        });
        result?;
    }
    out.commit()?;

    if truth_idx.is_some() {
        let names = channel_names();
        if let Some(p) = &args.r2_output {
            let mut o = Output::open(&OutputTarget::File(p.clone()))?;
            writeln!(o, "channel,r2,samples")?;
            for (n, a) in names.iter().zip(&acc) {
                writeln!(o, "{n},{},{}", a.value(), a.samples())?;
            }
            o.commit()?;
        }
        if !args.quiet {
            let mut s = format!("R² after {} s settling:", args.settle);
            for (n, a) in names.iter().zip(&acc) {
                let _ = write!(s, " {n}={:.3}", a.value());
            }
            eprintln!("{s}");
        }
    }
    if !args.quiet {
        eprintln!(
            "estimated {rows} samples at {:.0} Hz; {gaps} rows with gaps (measurement update skipped)",
            1.0 / dt
        );
    }
    Ok(())
}
