//! Streaming commands over CSV input, row by row (nothing but the smoother's lag and the
//! first two rows buffered): estimates from a sensor CSV ([`estimate_csv`]) and the
//! adhesion classification of a sensor or estimates CSV ([`classify_csv`]), with the input
//! policy of `docs/input-catalogue.md` (uniform time, gaps, plausibility; errors naming
//! the file, the line and the column).
//!
//! Estimate input policy: `time_s` must be uniform (the sample interval is taken from the
//! first two rows; a row whose step differs is refused with its line number); an empty or
//! NaN sensor cell is a gap: the filter skips that sample's measurement update and keeps
//! predicting (documented in the estimator crate); an infinite value is refused;
//! magnitudes are checked ([`crate::input`]).

use crate::bail;
use crate::chain::{Chain, Track, mode_models, remove_track_terms};
use crate::design::EstimatorDesign;
use crate::error::{Result, ResultExt as _};
use crate::input::MAX_SPEED_MPS;
use crate::input::check_speed;
use crate::io::ColumnReader;
use crate::schema::estimates_header;
use crate::schema::{adhesion_header, format_adhesion_row};
use crate::scores::R2Acc;
use estimator::Estimate;
use fusion::Calibration;
use std::fmt::Write as _;
use std::io::Write;
use std::sync::Arc;
use vehicle_dynamics::sensor_column_names;
use vehicle_dynamics::{TrackGeometry, TrackProfile, Vehicle};

/// The columns an estimate input must have: `time_s` and the 14 sensors.
pub fn estimate_input_columns() -> Vec<String> {
    let mut wanted = vec!["time_s".to_string()];
    wanted.extend(sensor_column_names().iter().map(|s| s.to_string()));
    wanted
}

/// Options of [`estimate_csv`].
#[derive(Debug, Clone, Default)]
pub struct EstimateOptions {
    /// Extra numeric input columns copied to the output (distance_m and speed_mps are
    /// always copied when present).
    pub keep: Vec<String>,
    /// Fixed-lag smoother lag \[s\] (0: the causal filter).
    pub lag_s: f64,
    /// Settling time excluded from R² \[s\].
    pub settle_s: f64,
    /// Refuse an input without the truth columns (R² is wanted).
    pub need_truth: bool,
    /// A speed schedule was asked for: refuse an input without `speed_mps`.
    pub schedule_requested: bool,
}

/// What [`estimate_csv`] did.
#[derive(Debug, Clone)]
pub struct EstimateSummary {
    /// Rows estimated.
    pub rows: u64,
    /// Rows with a gap (measurement update skipped).
    pub gaps: u64,
    /// Sample interval \[s\].
    pub dt_s: f64,
    /// R² accumulators per channel when the input has the truth columns.
    pub r2: Option<[R2Acc; 8]>,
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
    out: &mut dyn Write,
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

/// Estimates the wheel/rail forces of every row of a sensor CSV (`reader`, opened with
/// [`estimate_input_columns`]) and writes the estimates CSV to `out`; `design` builds the
/// estimator for the input's sample interval and whether it has a `speed_mps` column.
///
/// # Errors
/// Input refused by the policy (named by file, line and column); a write error.
pub fn estimate_csv(
    mut reader: ColumnReader,
    out: &mut dyn Write,
    opts: &EstimateOptions,
    design: impl FnOnce(f64, bool) -> Result<EstimatorDesign>,
) -> Result<EstimateSummary> {
    reader.set_empty_as_nan(true);
    let wanted = estimate_input_columns();
    let name = reader.name().to_string();

    // Optional pass-through and truth columns.
    let mut pass: Vec<&str> = ["distance_m", "speed_mps"]
        .into_iter()
        .filter(|c| reader.position(c).is_some())
        .collect();
    for k in &opts.keep {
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
    let truth_names = crate::schema::truth_force_columns();
    let truth_idx: Option<Vec<usize>> = truth_names.iter().map(|c| reader.position(c)).collect();
    let pass_idx: Vec<usize> = pass.iter().filter_map(|c| reader.position(c)).collect();
    if opts.need_truth && truth_idx.is_none() {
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
    if opts.schedule_requested && speed_pos.is_none() {
        bail!("{name}: --schedule needs a speed_mps column in the input");
    }
    let lag_samples = (opts.lag_s / dt).round() as usize;
    let shared = design(dt, speed_pos.is_some())?;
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

    writeln!(out, "{}", estimates_header(&pass))?;
    let mut acc = [R2Acc::default(); 8];
    let mut line_buf = String::with_capacity(512);
    let mut gaps = 0u64;
    let mut rows = 0u64;
    let mut prev_t = t0 - dt;
    let tol = (1e-6 * dt).max(1e-9);
    let mut sensors = [0.0; 14];
    let check = crate::input::SensorCheck::default();
    let settle_from = t0 + opts.settle_s;
    let emit = |t: f64,
                passv: &[f64],
                truth: Option<&[f64]>,
                e: &Estimate,
                acc: &mut [R2Acc; 8],
                line_buf: &mut String,
                out: &mut dyn Write| {
        emit_row(settle_from, t, passv, truth, e, acc, line_buf, out)
    };
    let mut handle = |line: u64,
                      vals: &[f64],
                      passv: &[f64],
                      truth: Option<&[f64]>,
                      out: &mut dyn Write|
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
        check.check(&format_args!("{name}: line {line}"), &sensors)?;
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
        handle(*line, vals, p, t.as_deref(), out)?;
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
        handle(line, &row, &passv, truth, out)?;
    }
    if let Some(sm) = smoother.as_mut() {
        let mut result = Ok(());
        sm.finish(|e| {
            if result.is_err() {
                return;
            }
            result = match waiting.pop_front() {
                Some(w) => emit(w.0, &w.1, w.2.as_deref(), &e, &mut acc, &mut line_buf, out),
                None => Err(crate::invalid!(
                    "smoother tail longer than the waiting rows (a bug)"
                )),
            };
        });
        result?;
    }
    Ok(EstimateSummary {
        rows,
        gaps,
        dt_s: dt,
        r2: truth_idx.is_some().then_some(acc),
    })
}

/// Options of [`classify_csv`].
#[derive(Debug, Clone)]
pub struct ClassifyOptions {
    /// The calibration.
    pub calibration: Arc<Calibration>,
    /// The vehicle (estimator, wheelset and sensor offsets, mode models).
    pub vehicle: Vehicle,
    /// Run the multiple-model tracker (sensor input only).
    pub imm: bool,
    /// Track-data mode: a measured alignment profile along the input's `distance_m`.
    pub track: Option<TrackProfile>,
    /// Track-data mode with the alignment from the input's `ws1..4_irregularity_m`.
    pub track_from_input: bool,
    /// Route geometry along `distance_m`: the quasi-static curving terms are removed from
    /// the sensors (sensor input only).
    pub geometry: Option<TrackGeometry>,
    /// Estimator options were given (refused for an estimates CSV).
    pub estimator_options_given: bool,
    /// Settling time for the summary's class shares \[s\].
    pub summary_settle_s: f64,
}

/// What [`classify_csv`] did.
#[derive(Debug, Clone)]
pub struct ClassifySummary {
    /// Rows classified.
    pub rows: u64,
    /// Settled samples per class (after `summary_settle_s`).
    pub counts: Vec<u64>,
    /// Sensor input (else an estimates CSV).
    pub sensor_mode: bool,
    /// Track-data mode.
    pub track_mode: bool,
    /// The methods the classifier used.
    pub methods_used: Vec<String>,
}

/// A row read before the sample interval is known: line, (time, speed), values,
/// distance, alignment.
type ClassifyRow = (u64, [f64; 2], Vec<f64>, f64, Option<[f64; 4]>);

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

/// Classifies every row of a sensor CSV (the estimator runs inside) or of an estimates
/// CSV (`ws1..4_torque_yaw_est_nm` with the wheelset accelerometers and gyros) and writes
/// the adhesion CSV to `out`. `reader` is opened with `time_s, speed_mps` wanted;
/// `distance_m` is copied when present and otherwise integrated from the speed. Truth
/// columns, if present, are never read. `design` builds the estimator for the input's
/// sample interval (and whether it is sensor input).
///
/// # Errors
/// Input refused by the policy (named by file, line and column); a write error.
pub fn classify_csv(
    mut reader: ColumnReader,
    out: &mut dyn Write,
    opts: &ClassifyOptions,
    design: impl FnOnce(f64, bool) -> Result<EstimatorDesign>,
) -> Result<ClassifySummary> {
    let cal = &opts.calibration;
    let sensor_names = sensor_column_names();
    let name = reader.name().to_string();
    reader.set_empty_as_nan(true);
    let has = |c: &str| reader.position(c).is_some();
    let sensor_mode = sensor_names.iter().all(|c| has(c));
    let torque_names = crate::schema::wheelset_columns("torque_yaw_est_nm");
    let gyro_names: Vec<String> = crate::schema::wheelset_columns("acc_lat_mps2")
        .into_iter()
        .chain(crate::schema::wheelset_columns("yaw_rate_radps"))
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
    if !sensor_mode && opts.estimator_options_given {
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
    let track_idx: Option<Vec<usize>> = if opts.track_from_input {
        let names = crate::schema::wheelset_columns("irregularity_m");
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
    let vehicle = &opts.vehicle;
    let track = match &opts.track {
        Some(profile) => {
            if dist_idx.is_none() {
                bail!("{name}: --track needs a distance_m column in the input");
            }
            Some(Track::new(profile.clone(), vehicle))
        }
        None => None,
    };
    let track_mode = track.is_some() || track_idx.is_some();
    let geometry = match &opts.geometry {
        Some(g) => {
            if !sensor_mode {
                bail!("{name}: --track-geometry needs sensor input (it corrects the sensors)");
            }
            if dist_idx.is_none() {
                bail!("{name}: --track-geometry needs a distance_m column in the input");
            }
            Some(g)
        }
        None => None,
    };
    let offsets = *vehicle.site_offsets_m();
    let behind = offsets.iter().copied().fold(0.0, f64::max);

    let mut row = [0.0; 2];
    let mut vals = vec![0.0; value_idx.len()];
    let mut trk = [0.0; 4];
    let mut d1 = [0.0];
    let mut first: Vec<ClassifyRow> = Vec::new();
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
    let gains = design(dt, sensor_mode)?;
    let modes = if sensor_mode && opts.imm {
        Some(mode_models(&cal.classes, vehicle, dt)?)
    } else {
        None
    };
    let mut pipe = Chain::classifying(gains.filter(), cal.clone(), dt, track_mode, modes)?;
    let classes = cal.classes.clone();
    let methods_used: Vec<String> = pipe
        .classifier()
        .context("a classifying chain")?
        .methods_used()
        .map(|m| m.name().to_string())
        .collect();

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
                      out: &mut dyn Write|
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
        if c.settled && t - t0 >= opts.summary_settle_s {
            counts[c.condition] += 1;
        }
        rows += 1;
        format_adhesion_row(&mut line_buf, t, distance, speed, &classes, c);
        line_buf.push('\n');
        out.write_all(line_buf.as_bytes())?;
        Ok(())
    };
    for (line, r, v, d, tr) in &first {
        handle(*line, r, v, *d, *tr, out)?;
    }
    while let Some(line) = reader.next_row(&mut row)? {
        let (d, tr) = read_extra(&reader, &mut vals, &mut d1, &mut trk)?;
        handle(line, &row, &vals, d, tr, out)?;
    }
    Ok(ClassifySummary {
        rows,
        counts,
        sensor_mode,
        track_mode,
        methods_used,
    })
}

/// Runs the simulation and writes the sensor CSV with truth columns
/// ([`crate::schema::simulate_header`]) to `out`, one row per sample, one reusable line
/// buffer; `names` are the scenario's condition names, `out_name` names `out` in a
/// write error.
///
/// # Errors
/// The simulation's; a write error (the run stops there).
pub fn simulate_csv(
    sim: &vehicle_dynamics::Simulation<'_>,
    names: &[String],
    out: &mut dyn Write,
    out_name: &str,
) -> Result<vehicle_dynamics::SimulationSummary> {
    simulate_csv_odometry(
        sim,
        names,
        out,
        out_name,
        &crate::scenarios::Odometry::EXACT,
    )
}

/// As [`simulate_csv`], with `time_s`, `distance_m` and `speed_mps` written as a train's
/// clock and odometer would give them ([`crate::scenarios::Odometry`]; the route demo of
/// `simulate --route-pass`). Everything else, the truth included, is unchanged.
///
/// # Errors
/// As [`simulate_csv`].
pub fn simulate_csv_odometry(
    sim: &vehicle_dynamics::Simulation<'_>,
    names: &[String],
    out: &mut dyn Write,
    out_name: &str,
    odo: &crate::scenarios::Odometry,
) -> Result<vehicle_dynamics::SimulationSummary> {
    let mut line = String::with_capacity(2048);
    out.write_all(crate::schema::simulate_header().join(",").as_bytes())?;
    out.write_all(b"\n")?;
    let mut io_err: Option<std::io::Error> = None;
    let exact = *odo == crate::scenarios::Odometry::EXACT;
    let summary = sim.run(|s| {
        if exact {
            crate::schema::format_simulate_row(s, names, &mut line);
        } else {
            let mut m = *s;
            m.time_s += odo.time_offset_s;
            m.distance_m = odo.offset_m + odo.scale * s.distance_m;
            m.speed_mps *= odo.scale;
            crate::schema::format_simulate_row(&m, names, &mut line);
        }
        match out.write_all(line.as_bytes()) {
            Ok(()) => std::ops::ControlFlow::Continue(()),
            Err(e) => {
                io_err = Some(e);
                std::ops::ControlFlow::Break(())
            }
        }
    })?;
    match io_err {
        Some(e) => Err(crate::Error::from(e).context(format!("cannot write {out_name}"))),
        None => Ok(summary),
    }
}

impl ClassifySummary {
    /// The one-line report of `classify` (no newline): rows, input and mode, the share of
    /// settled samples per class (`classes`, the calibration's), the methods used.
    pub fn report(&self, classes: &[String]) -> String {
        let total: u64 = self.counts.iter().sum();
        let mut s = format!(
            "classified {} samples ({} input, {} mode); settled samples by class:",
            self.rows,
            if self.sensor_mode {
                "sensor"
            } else {
                "estimates"
            },
            if self.track_mode {
                "track-data"
            } else {
                "standalone"
            }
        );
        for (c, n) in classes.iter().zip(&self.counts) {
            let _ = write!(s, " {c} {:.1} %", 100.0 * *n as f64 / total.max(1) as f64);
        }
        let _ = write!(s, "; methods used: {}", self.methods_used.join(", "));
        s
    }
}
