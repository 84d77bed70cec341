//! `adhesion-cli classify`: sensor CSV (or estimates CSV) in, adhesion CSV out, row by row.
//!
//! Input: a sensor CSV with the 14 sensor columns (the estimator runs inside), or an
//! estimates CSV from `adhesion-cli estimate` carrying `ws1..4_torque_yaw_est_nm` and the
//! wheelset gyros `ws1..4_yaw_rate_radps` (`estimate --keep ws1_yaw_rate_radps,...`).
//! `time_s` (uniform) and `speed_mps` are required; `distance_m` is copied when present and
//! otherwise integrated from the speed. Truth columns, if present, are never read.
//!
//! Output (adhesion CSV): `time_s, distance_m, speed_mps, condition, confidence,
//! crisp_class, <indicators>, <method>_coord …` — see docs/classify.md.

use crate::args::{ClassifyOptions, float_in};
use adhesion::chain::{Chain, Track, mode_models, remove_track_terms};
use adhesion::input::check_speed;
use adhesion::io::{ColumnReader, Output, OutputTarget};
use adhesion::schema::{adhesion_header, format_adhesion_row};
use anyhow::{Context, Result, bail};
use clap::Args;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;
use std::sync::Arc;
use vehicle_dynamics::sensor_column_names;

/// Arguments of `classify`.
#[derive(Debug, Args)]
pub struct ClassifyArgs {
    /// Sensor or estimates CSV, or - for standard input.
    #[arg(long, short, default_value = "-")]
    pub input: String,
    /// Adhesion CSV, or - for standard output (files are written atomically).
    #[arg(long, short, default_value = "-")]
    pub output: String,
    /// Classification options.
    #[command(flatten)]
    pub classify: ClassifyOptions,
    /// Vehicle TOML for the estimator and the wheelset offsets; default the bundled Mk3.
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
}

/// A row read before the sample interval is known: line, (time, speed), values,
/// distance, alignment.
type BufferedRow = (u64, [f64; 2], Vec<f64>, f64, Option<[f64; 4]>);

/// Parses the current row's cells at `idx` into `out`; an empty cell is a gap (NaN), as
/// for the columns the reader reads itself (`set_empty_as_nan`). Errors name the line and
/// column.
fn numbers_or_gaps(r: &ColumnReader, idx: &[usize], out: &mut [f64]) -> Result<()> {
    for (slot, &i) in out.iter_mut().zip(idx) {
        if r.text(i).is_empty() {
            *slot = f64::NAN;
        } else {
            r.numbers_at(&[i], std::slice::from_mut(slot))?;
        }
    }
    Ok(())
}

/// Runs the command.
pub fn run(args: &ClassifyArgs) -> Result<()> {
    let cal = Arc::new(adhesion::io::load_calibration(
        args.classify.calibration.as_deref(),
    )?);
    let sensor_names = sensor_column_names();
    let (src, name) = adhesion::io::open_source(&args.input)?;
    // Peek at the header to choose the mode: open with no wanted columns, then re-resolve.
    let mut reader = ColumnReader::from_reader(src, name.clone(), &["time_s", "speed_mps"])?;
    reader.set_empty_as_nan(true);
    let has = |c: &str| reader.position(c).is_some();
    let sensor_mode = sensor_names.iter().all(|c| has(c));
    let torque_names: Vec<String> = (1..=4)
        .map(|i| format!("ws{i}_torque_yaw_est_nm"))
        .collect();
    let gyro_names: Vec<String> = (1..=4)
        .map(|i| format!("ws{i}_acc_lat_mps2"))
        .chain((1..=4).map(|i| format!("ws{i}_yaw_rate_radps")))
        .collect();
    if !sensor_mode {
        let missing: Vec<&String> = torque_names
            .iter()
            .chain(&gyro_names)
            .filter(|c| !has(c))
            .collect();
        if !missing.is_empty() {
            bail!(
                "{name}: neither a sensor CSV (the 14 sensor columns of `simulate`) nor an estimates CSV with the wheelset gyros: missing {} (make the estimates with `estimate --keep ws1_acc_lat_mps2,…,ws4_acc_lat_mps2,ws1_yaw_rate_radps,…,ws4_yaw_rate_radps`)",
                missing
                    .iter()
                    .map(|s| s.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    if !sensor_mode && (args.tuning.is_some() || args.schedule.is_some() || args.fixed_prior) {
        bail!(
            "{name}: --tuning/--schedule/--fixed-prior apply to sensor input only (this is an estimates CSV)"
        );
    }
    let value_idx: Vec<usize> = if sensor_mode {
        sensor_names
            .iter()
            .filter_map(|c| reader.position(c))
            .collect()
    } else {
        torque_names
            .iter()
            .chain(&gyro_names)
            .filter_map(|c| reader.position(c))
            .collect()
    };
    let value_names: Vec<String> = value_idx
        .iter()
        .map(|&i| reader.headers()[i].clone())
        .collect();
    let dist_idx = reader.position("distance_m");
    let track_idx: Option<Vec<usize>> = if args.track_from_input {
        let names: Vec<String> = (1..=4).map(|i| format!("ws{i}_irregularity_m")).collect();
        let idx: Option<Vec<usize>> = names.iter().map(|c| reader.position(c)).collect();
        match idx {
            Some(i) => Some(i),
            None => bail!(
                "{name}: --track-from-input needs the columns {} (from `simulate`)",
                names.join(", ")
            ),
        }
    } else {
        None
    };
    let vehicle = adhesion::io::load_vehicle(args.vehicle.as_deref())?;
    let track = match &args.track {
        Some(p) => {
            if dist_idx.is_none() {
                bail!("{name}: --track needs a distance_m column in the input");
            }
            {
                let p = p.display().to_string();
                let profile = adhesion::io::read_track_profile(&p, "track profile")?;
                Some(Track::new(profile, &vehicle))
            }
        }
        None => None,
    };
    let track_mode = track.is_some() || track_idx.is_some();
    let geometry = match &args.track_geometry {
        Some(p) => {
            if !sensor_mode {
                bail!("{name}: --track-geometry needs sensor input (it corrects the sensors)");
            }
            if dist_idx.is_none() {
                bail!("{name}: --track-geometry needs a distance_m column in the input");
            }
            Some(adhesion::io::read_track_geometry(&p.display().to_string())?)
        }
        None => None,
    };
    let offsets = *vehicle.site_offsets_m();
    let behind = offsets.iter().copied().fold(0.0, f64::max);

    let mut row = [0.0; 2];
    let mut vals = vec![0.0; value_idx.len()];
    let mut trk = [0.0; 4];
    let mut d1 = [0.0];
    let mut first: Vec<BufferedRow> = Vec::new();
    let read_extra = |r: &ColumnReader,
                      vals: &mut [f64],
                      d1: &mut [f64; 1],
                      trk: &mut [f64; 4]|
     -> Result<(f64, Option<[f64; 4]>)> {
        numbers_or_gaps(r, &value_idx, vals)?;
        let d = match dist_idx {
            Some(i) => {
                numbers_or_gaps(r, &[i], d1)?;
                d1[0]
            }
            None => f64::NAN,
        };
        let t = match &track_idx {
            Some(ix) => {
                numbers_or_gaps(r, ix, trk)?;
                Some(*trk)
            }
            None => None,
        };
        Ok((d, t))
    };
    while first.len() < 2 {
        match reader.next_row(&mut row)? {
            Some(line) => {
                let (d, t) = read_extra(&reader, &mut vals, &mut d1, &mut trk)?;
                first.push((line, row, vals.clone(), d, t));
            }
            None => bail!("{name}: needs at least 2 data rows to know the sample interval"),
        }
    }
    let t0 = first[0].1[0];
    let dt = first[1].1[0] - t0;
    if !(dt.is_finite() && dt > 0.0) {
        bail!(
            "{name}: line {}: time_s must increase (got {} after {t0})",
            first[1].0,
            first[1].1[0]
        );
    }
    let gains = if sensor_mode {
        crate::config::estimator_design(
            args.vehicle.as_deref(),
            args.tuning.as_deref(),
            args.schedule.as_ref(),
            args.fixed_prior,
            true,
            dt,
        )?
    } else {
        // Not used in estimates mode; a plain filter keeps the chain type simple.
        crate::config::estimator_design(args.vehicle.as_deref(), None, None, true, false, dt)?
    };
    let modes = if sensor_mode && !args.classify.no_imm {
        Some(mode_models(&cal.classes, &vehicle, dt)?)
    } else {
        None
    };
    let mut pipe = Chain::classifying(gains.filter(), cal.clone(), dt, track_mode, modes)?;
    let classes = cal.classes.clone();
    let methods_used: Vec<&str> = pipe
        .classifier()
        .context("a classifying chain")?
        .methods_used()
        .map(|m| m.name())
        .collect();

    let mut out = Output::open(&OutputTarget::parse(&args.output))?;
    writeln!(out, "{}", adhesion_header(&classes))?;
    let mut line_buf = String::with_capacity(512);
    let mut prev_t = t0 - dt;
    let tol = (1e-6 * dt).max(1e-9);
    let mut distance = 0.0;
    let mut counts = vec![0u64; classes.len()];
    let mut rows = 0u64;
    let mut sensors = [0.0; 14];
    let mut handle = |line: u64,
                      r: &[f64; 2],
                      v: &[f64],
                      d: f64,
                      tr: Option<[f64; 4]>,
                      out: &mut Output|
     -> Result<()> {
        let (t, speed) = (r[0], r[1]);
        if !t.is_finite() || ((t - prev_t) - dt).abs() > tol.max(1e-9 * t.abs()) {
            bail!(
                "{name}: line {line}: non-uniform time step ({t} s after {prev_t} s; the sample interval is {dt} s)"
            );
        }
        check_speed(&format!("{name}: line {line}"), speed)?;
        if let Some((k, _)) = v.iter().enumerate().find(|(_, x)| x.is_infinite()) {
            bail!(
                "{name}: line {line}, column '{}': infinite value (sensor and estimate values must be finite; leave a cell empty for a gap)",
                value_names[k]
            );
        }
        prev_t = t;
        distance = if dist_idx.is_some() {
            if !d.is_finite() {
                bail!("{name}: line {line}: distance_m is not a finite number");
            }
            d
        } else if rows == 0 {
            0.0
        } else {
            distance + speed * dt
        };
        let alignment = match (&track, tr) {
            (Some(tk), _) => tk.at(distance),
            (None, Some(a)) if a.iter().all(|x| x.is_finite()) => Some(a),
            _ => None,
        };
        if track_mode && alignment.is_none() {
            bail!(
                "{name}: line {line}: no track alignment at distance {distance} m (outside the track profile or not finite)"
            );
        }
        let c = if sensor_mode {
            sensors.copy_from_slice(v);
            if let Some(g) = &geometry {
                let ds = g.distances_m();
                let (first, last) = (ds[0], ds[ds.len() - 1]);
                if distance - behind < first || distance > last {
                    bail!(
                        "{name}: line {line}: the sensors at {:.3} … {distance} m are outside the route geometry ({first} … {last} m along distance_m)",
                        distance - behind
                    );
                }
                let tp = vehicle.track_at_sites(g, distance);
                let kappa = std::array::from_fn(|k| tp[k].curvature_1pm);
                let cant = std::array::from_fn(|k| tp[k].cant_rad);
                remove_track_terms(&mut sensors, &kappa, &cant, speed);
            }
            pipe.step(&sensors, speed, alignment.as_ref())
                .classification
        } else {
            let torque: [f64; 4] = std::array::from_fn(|i| v[i]);
            let acc: [f64; 4] = std::array::from_fn(|i| v[4 + i]);
            let gyro: [f64; 4] = std::array::from_fn(|i| v[8 + i]);
            if torque.iter().any(|x| x.is_nan()) {
                bail!("{name}: line {line}: an estimated torque is empty or NaN");
            }
            pipe.step_estimates(&torque, &acc, &gyro, speed, alignment.as_ref())
                .classification
        };
        let c = c.context("a classifying chain")?;
        if c.settled && t - t0 >= args.summary_settle {
            counts[c.condition] += 1;
        }
        rows += 1;
        format_adhesion_row(&mut line_buf, t, distance, speed, &classes, c);
        line_buf.push('\n');
        out.write_all(line_buf.as_bytes())?;
        Ok(())
    };
    for (line, r, v, d, tr) in &first {
        handle(*line, r, v, *d, *tr, &mut out)?;
    }
    while let Some(line) = reader.next_row(&mut row)? {
        let (d, tr) = read_extra(&reader, &mut vals, &mut d1, &mut trk)?;
        handle(line, &row, &vals, d, tr, &mut out)?;
    }
    out.commit()?;
    if !args.quiet {
        let total: u64 = counts.iter().sum();
        let mut s = format!(
            "classified {rows} samples ({} input, {} mode); settled samples by class:",
            if sensor_mode { "sensor" } else { "estimates" },
            if track_mode {
                "track-data"
            } else {
                "standalone"
            }
        );
        for (c, n) in classes.iter().zip(&counts) {
            let _ = write!(s, " {c} {:.1} %", 100.0 * *n as f64 / total.max(1) as f64);
        }
        let _ = write!(s, "; methods used: {}", methods_used.join(", "));
        eprintln!("{s}");
    }
    Ok(())
}
