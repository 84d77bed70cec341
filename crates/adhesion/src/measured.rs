//! Measured data in: one row source for every streaming command (`estimate`, `classify`)
//! that reads a file through a [`SensorMap`] (column names, units, signs, offsets; absent
//! sensors), puts the rows on the nominal time grid of the data (timestamp jitter
//! tolerated, dropped rows and short gaps filled with NaN samples that the estimator
//! predicts through, long gaps reported as restarts; [`crate::timing`]), checks every value
//! ([`crate::input`]) and watches each sensor for a fault (stuck, NaN stream, saturated;
//! [`crate::health`]): a faulted sensor is absent from then on and reported once.
//!
//! [`MeasuredInput::next_step`] yields [`Step`]s: a row (SI values in the toolkit's sensor
//! order, NaN for a gap or an absent sensor), a restart after a long gap, a sensor fault.
//! The consumer rebuilds its estimator for [`MeasuredInput::layout`] after a fault and
//! restarts it after a restart; nothing is allocated per row.

use crate::bail;
use crate::error::{Result, ResultExt as _};
use crate::health::{HealthParams, SensorFault, SensorHealth};
use crate::input::magnitude_limit;
use crate::io::ColumnReader;
use crate::resample::{ResampleParams, Resampler};
use crate::sensor_map::{BoundSensorMap, N_SENSORS, SENSOR_KEYS, SensorMap, SensorSet};
use crate::timing::{CheckedTimingPolicy, GridStep, TimeGrid, TimingReport, estimate_interval};
use estimator::SensorLayout;
use std::collections::VecDeque;

/// Rows read ahead to know the sample interval ([`estimate_interval`] takes the median
/// step of these): 64 rows are 0.32 s at 200 Hz, enough for a median robust to a dropped
/// row and to jitter, short enough to keep start-up latency negligible (project choice).
pub const INTERVAL_ROWS: usize = 64;

/// One row on the nominal time grid.
#[derive(Debug, Clone)]
pub struct MeasuredRow {
    /// The line of the file (for a filled row: the line of the next real row).
    pub line: u64,
    /// Nominal time \[s\].
    pub time_s: f64,
    /// The 14 sensors in SI, toolkit order; NaN for a gap, an absent or a faulted sensor.
    pub sensors: [f64; N_SENSORS],
    /// Speed \[m/s\] (NaN without a speed column).
    pub speed_mps: f64,
    /// Distance \[m\] (NaN without a distance column).
    pub distance_m: f64,
    /// The extra columns asked for, as in the file (NaN in a filled row).
    pub extra: Vec<f64>,
    /// A dropped row or short gap filled in (no measurement).
    pub filled: bool,
}

/// What [`MeasuredInput::next_step`] yields.
#[derive(Debug)]
pub enum Step<'a> {
    /// A row.
    Row(&'a MeasuredRow),
    /// A gap longer than the timing policy's fill limit ends before this line: the
    /// consumer restarts its filter (the next row follows).
    Restart {
        /// Line of the first row after the gap.
        line: u64,
        /// Time of that row \[s\].
        time_s: f64,
        /// Length of the gap \[s\].
        gap_s: f64,
    },
    /// Sensors found faulted at this line; they are absent from now on
    /// ([`MeasuredInput::layout`]). The row of this line follows.
    Fault {
        /// The faults (usually one; several sensors can fail on one sample).
        faults: &'a [SensorFault],
        /// The line.
        line: u64,
        /// The sensors still present (boxed: a fault is rare, a row is not).
        sensors: Box<SensorSet>,
    },
}

/// What the input did (for the command's report).
#[derive(Debug, Clone, Default)]
pub struct InputReport {
    /// The timing: rows, samples filled, restarts, largest jitter.
    pub timing: TimingReport,
    /// Faults found, in order (sensor key, column, line, description).
    pub faults: Vec<String>,
    /// Sensors absent from the start (not in the map, or not in the file).
    pub absent: Vec<&'static str>,
}

/// Options of a measured input.
#[derive(Debug, Clone)]
pub struct MeasuredOptions {
    /// The sensor map.
    pub map: SensorMap,
    /// The timing policy.
    pub timing: CheckedTimingPolicy,
    /// Dead-sensor detection (None: off).
    pub health: Option<HealthParams>,
    /// Resample the input to this rate first (`--resample HZ`; [`crate::resample`]).
    pub resample: Option<ResampleParams>,
}

impl Default for MeasuredOptions {
    fn default() -> Self {
        Self {
            map: SensorMap::default(),
            timing: CheckedTimingPolicy::default(),
            health: Some(HealthParams::default()),
            resample: None,
        }
    }
}

/// A raw row read ahead: line, time \[s\], SI sensors, speed, distance, extras.
type RawRow = (u64, f64, [f64; N_SENSORS], f64, f64, Vec<f64>);

/// The row source (see the module docs).
pub struct MeasuredInput {
    reader: ColumnReader,
    name: String,
    /// How a row is named in messages (`line`, `row`).
    word: &'static str,
    bound: BoundSensorMap,
    sensor_cols: Vec<usize>,
    extra_cols: Vec<usize>,
    raw_sensors: Vec<f64>,
    limits: [(f64, &'static str); N_SENSORS],
    dt_s: f64,
    grid: Option<TimeGrid>,
    ahead: VecDeque<RawRow>,
    /// Resampling: the resampler, its output rows not yet taken, its channel buffer.
    resampler: Option<Resampler>,
    resampled: VecDeque<RawRow>,
    channels: Vec<f64>,
    /// Extra-value buffers of rows already used (recycled: no allocation per row).
    spare: Vec<Vec<f64>>,
    /// The real row held while filled rows before it are emitted, and how many remain.
    held: Option<RawRow>,
    held_step: Option<GridStep>,
    fill_left: u64,
    /// The row is filled in but a fault was yielded first.
    row_ready: bool,
    health: Option<SensorHealth>,
    faulted: [bool; N_SENSORS],
    /// Faults found on the current row, yielded before it.
    faults_now: Vec<SensorFault>,
    row: MeasuredRow,
    report: InputReport,
    last_speed: f64,
    last_distance: f64,
}

impl MeasuredInput {
    /// Binds `opts.map` to the reader's header, reads ahead [`INTERVAL_ROWS`] rows to
    /// find the sample interval, and is ready to yield rows. `extra` are further file
    /// columns to read as they are (pass-through, truth, estimates).
    ///
    /// # Errors
    /// A mapped column the file lacks; fewer than 2 rows; timing that cannot be gridded.
    pub fn new(mut reader: ColumnReader, opts: &MeasuredOptions, extra: &[usize]) -> Result<Self> {
        reader.set_empty_as_nan(true);
        let name = reader.name().to_string();
        let bound = opts.map.bind(reader.headers(), &name)?;
        let sensor_cols = bound.sensor_columns();
        let limits = std::array::from_fn(|k| {
            magnitude_limit(&vehicle_dynamics::sensor_column_names()[k])
                .unwrap_or((f64::INFINITY, ""))
        });
        let layout = bound.layout();
        let absent = crate::sensor_map::absent_sensor_names(&layout);
        let mut me = Self {
            raw_sensors: vec![0.0; sensor_cols.len()],
            sensor_cols,
            extra_cols: extra.to_vec(),
            limits,
            dt_s: f64::NAN,
            grid: None,
            ahead: VecDeque::with_capacity(INTERVAL_ROWS),
            resampler: None,
            resampled: VecDeque::new(),
            channels: vec![0.0; N_SENSORS + 2 + extra.len()],
            spare: Vec::new(),
            held: None,
            held_step: None,
            fill_left: 0,
            row_ready: false,
            health: None,
            faulted: std::array::from_fn(|k| !layout.is_enabled(k)),
            faults_now: Vec::new(),
            row: MeasuredRow {
                line: 0,
                time_s: f64::NAN,
                sensors: [f64::NAN; N_SENSORS],
                speed_mps: f64::NAN,
                distance_m: f64::NAN,
                extra: vec![f64::NAN; extra.len()],
                filled: false,
            },
            report: InputReport {
                absent,
                ..InputReport::default()
            },
            last_speed: f64::NAN,
            last_distance: f64::NAN,
            word: reader.row_word(),
            reader,
            name,
            bound,
        };
        while me.ahead.len() < INTERVAL_ROWS {
            match me.read_raw()? {
                Some(r) => me.ahead.push_back(r),
                None => break,
            }
        }
        if me.ahead.len() < 2 {
            bail!(
                "{}: needs at least 2 data rows to know the sample interval",
                me.name
            );
        }
        // The rows up to the first that does not increase: the grid then names that
        // row precisely (between slots, duplicate, out of order).
        let increasing = me
            .ahead
            .iter()
            .zip(me.ahead.iter().skip(1))
            .take_while(|(a, b)| b.1 > a.1)
            .count()
            + 1;
        let times: Vec<f64> = me
            .ahead
            .iter()
            .take(increasing.max(2))
            .map(|r| r.1)
            .collect();
        let lines: Vec<u64> = me.ahead.iter().map(|r| r.0).collect();
        let name = me.name.clone();
        let word = me.word;
        let (dt, first_t) = match &opts.resample {
            None => (
                nominal_interval(estimate_interval(&times, |k| {
                    format!("{name}: {word} {}", lines[k])
                })?),
                times[0],
            ),
            Some(p) => {
                // Any increasing times: the mean interval of the rows read ahead sizes
                // the resampler's fine grid; the resampler refuses a time that does not
                // increase, naming the line.
                let n = times.len();
                let mean = (times[n - 1] - times[0]) / (n - 1) as f64;
                if !(mean.is_finite() && mean > 0.0) {
                    bail!(
                        "{name}: lines {} … {}: the times do not increase",
                        lines[0],
                        lines[n - 1]
                    );
                }
                me.resampler = Some(
                    Resampler::new(p, me.channels.len(), mean)
                        .with_context(|| format!("{name}: --resample"))?,
                );
                (1.0 / p.output_rate_hz, times[0])
            }
        };
        let rate = 1.0 / dt;
        if !(10.0..=2000.0).contains(&rate) {
            bail!(
                "{}: lines {} … {}: sample rate {rate} Hz (median time step {dt} s) is outside the accepted range [10, 2000] Hz (is the time in ms? give its unit in a sensor map; or --resample to a rate in range)",
                me.name,
                lines[0],
                lines[lines.len() - 1]
            );
        }
        me.dt_s = dt;
        me.grid = Some(TimeGrid::new(opts.timing, dt, first_t)?);
        me.health = match &opts.health {
            Some(p) => Some(SensorHealth::new(p, N_SENSORS, dt)?),
            None => None,
        };
        Ok(me)
    }

    /// The nominal sample interval \[s\].
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The sensors present now (absent from the start or faulted since are left out),
    /// with the noise the map gives them.
    pub fn sensors(&self) -> SensorSet {
        (0..N_SENSORS)
            .filter(|&k| self.faulted[k])
            .fold(self.bound.sensor_set(self.dt_s), |s, k| s.without(k))
    }

    /// The sensors present now, as the estimator's layout.
    pub fn layout(&self) -> SensorLayout {
        self.sensors().layout()
    }

    /// Whether the file has a speed column (through the map).
    pub fn has_speed(&self) -> bool {
        self.bound.speed().is_some()
    }

    /// Whether the file has a distance column (through the map).
    pub fn has_distance(&self) -> bool {
        self.bound.distance().is_some()
    }

    /// Whether any sensor is mapped to a column of the file.
    pub fn has_sensors(&self) -> bool {
        self.bound.has_sensors()
    }

    /// The speed of the last row read \[m/s\] (NaN before the first or without speed).
    pub fn last_speed_mps(&self) -> f64 {
        self.last_speed
    }

    /// The bound map.
    pub fn bound(&self) -> &BoundSensorMap {
        &self.bound
    }

    /// How a row is named in messages: `line` (CSV) or `row` (Parquet).
    pub fn row_word(&self) -> &'static str {
        self.word
    }

    /// The input's name for messages.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// What the input did so far.
    pub fn report(&self) -> &InputReport {
        &self.report
    }

    /// Reads and converts the next file row.
    fn read_raw(&mut self) -> Result<Option<RawRow>> {
        let mut t = [0.0];
        let Some(line) = self.reader.next_row(&mut t[..0])? else {
            return Ok(None);
        };
        let (ti, tc) = self.bound.time();
        let raw_t = cell(&self.reader, ti)?;
        let time_s = tc.to_si(raw_t);
        if !time_s.is_finite() {
            bail!(
                "{}: {} {line}, column '{}': {raw_t} is not a finite time",
                self.name,
                self.word,
                tc.column()
            );
        }
        for (j, &c) in self.sensor_cols.iter().enumerate() {
            self.raw_sensors[j] = cell(&self.reader, c)?;
        }
        let mut sensors = [f64::NAN; N_SENSORS];
        self.bound.sensors_to_si(&self.raw_sensors, &mut sensors);
        for (k, v) in sensors.iter().enumerate() {
            if v.is_infinite() {
                bail!(
                    "{}: {} {line}, column '{}': infinite value (leave a cell empty for a gap)",
                    self.name,
                    self.word,
                    self.column_of(k)
                );
            }
            let (limit, cause) = self.limits[k];
            if v.abs() > limit {
                bail!(
                    "{}: {} {line}, column '{}' ({}): {v} {} is beyond ±{limit} ({cause}; a column in another unit needs a sensor map)",
                    self.name,
                    self.word,
                    self.column_of(k),
                    SENSOR_KEYS[k],
                    if estimator::design::is_gyro(k) {
                        "rad/s"
                    } else {
                        "m/s²"
                    }
                );
            }
        }
        let speed = match self.bound.speed() {
            Some((i, c)) => c.to_si(cell(&self.reader, i)?),
            None => f64::NAN,
        };
        let distance = match self.bound.distance() {
            Some((i, c)) => c.to_si(cell(&self.reader, i)?),
            None => f64::NAN,
        };
        let mut extra = self.spare.pop().unwrap_or_default();
        extra.resize(self.extra_cols.len(), 0.0);
        for (slot, &c) in extra.iter_mut().zip(&self.extra_cols) {
            *slot = cell(&self.reader, c)?;
        }
        Ok(Some((line, time_s, sensors, speed, distance, extra)))
    }

    /// The next row on the input's own time axis: from the file, or through the
    /// resampler.
    fn next_source_row(&mut self) -> Result<Option<RawRow>> {
        if self.resampler.is_none() {
            return match self.ahead.pop_front() {
                Some(r) => Ok(Some(r)),
                None => self.read_raw(),
            };
        }
        loop {
            if let Some(r) = self.resampled.pop_front() {
                return Ok(Some(r));
            }
            let next = match self.ahead.pop_front() {
                Some(r) => Some(r),
                None => self.read_raw()?,
            };
            let Some((line, t, sensors, speed, distance, extra)) = next else {
                return Ok(None);
            };
            let n = N_SENSORS;
            self.channels[..n].copy_from_slice(&sensors);
            self.channels[n] = speed;
            self.channels[n + 1] = distance;
            self.channels[n + 2..].copy_from_slice(&extra);
            self.spare.push(extra);
            let (name, word, spare, out) =
                (&self.name, self.word, &mut self.spare, &mut self.resampled);
            let rs = self.resampler.as_mut().context("resampling is on")?;
            rs.push(
                t,
                &self.channels,
                || format!("{name}: {word} {line}"),
                |t_out, v| {
                    let mut e = spare.pop().unwrap_or_default();
                    e.clear();
                    e.extend_from_slice(&v[n + 2..]);
                    let s: [f64; N_SENSORS] = std::array::from_fn(|k| v[k]);
                    out.push_back((line, t_out, s, v[n], v[n + 1], e));
                    Ok(())
                },
            )?;
        }
    }

    /// Makes `self.row` a filled sample at `time_s`: no sensor, the last speed held, the
    /// distance advanced by it.
    fn fill_row(&mut self, line: u64, time_s: f64) {
        self.row.line = line;
        self.row.time_s = time_s;
        self.row.sensors = [f64::NAN; N_SENSORS];
        self.row.speed_mps = self.last_speed;
        self.row.distance_m = self.last_distance + self.last_speed * self.dt_s;
        self.last_distance = self.row.distance_m;
        self.row.extra.iter_mut().for_each(|v| *v = f64::NAN);
        self.row.filled = true;
    }

    fn column_of(&self, k: usize) -> &str {
        self.bound
            .sensor(k)
            .map_or(SENSOR_KEYS[k], |(_, c)| c.column())
    }

    /// The next step: a row, a restart or a fault; `None` at the end.
    ///
    /// # Errors
    /// A row refused (named by file, line and column); timing that cannot be gridded.
    pub fn next_step(&mut self) -> Result<Option<Step<'_>>> {
        if std::mem::take(&mut self.row_ready) {
            return Ok(Some(Step::Row(&self.row)));
        }
        if self.fill_left > 0 {
            let step = self
                .held_step
                .context("a fill is pending with its grid step")?;
            let i = step.missing - self.fill_left;
            self.fill_left -= 1;
            let line = self.held.as_ref().map_or(0, |h| h.0);
            self.fill_row(line, step.fill_time_s(i));
            return Ok(Some(Step::Row(&self.row)));
        }
        let raw = match self.held.take() {
            Some(r) => {
                self.held_step = None;
                self.row.time_s = r.1;
                r
            }
            None => {
                let Some(r) = self.next_source_row()? else {
                    return Ok(None);
                };
                let (name, word) = (&self.name, self.word);
                let grid = self
                    .grid
                    .as_mut()
                    .context("the time grid is set in `new`")?;
                let step: GridStep = grid.push(r.1, || format!("{name}: {word} {}", r.0))?;
                if step.restart {
                    let line = r.0;
                    self.held = Some(r);
                    self.held_step = Some(step);
                    return Ok(Some(Step::Restart {
                        line,
                        time_s: step.time_s,
                        gap_s: step.gap_s,
                    }));
                }
                if step.missing > 0 {
                    self.fill_left = step.missing - 1;
                    let line = r.0;
                    self.held = Some(r);
                    self.held_step = Some(step);
                    self.fill_row(line, step.fill_time_s(0));
                    return Ok(Some(Step::Row(&self.row)));
                }
                // A row's own time stamp is kept (the output joins the input exactly);
                // filled samples are on the tracked clock.
                self.row.time_s = r.1;
                r
            }
        };
        let (line, _, mut sensors, speed, distance, extra) = raw;
        for (k, v) in sensors.iter_mut().enumerate() {
            if self.faulted[k] {
                *v = f64::NAN;
            }
        }
        self.faults_now.clear();
        if let Some(h) = self.health.as_mut() {
            let active = !(speed.is_finite() && speed.abs() < 1.0);
            let mut next = h.push(&sensors, active);
            while let Some(fault) = next {
                if !self.faulted[fault.channel] {
                    self.faulted[fault.channel] = true;
                    self.faults_now.push(fault);
                }
                next = h.pending_fault();
            }
        }
        for f in &self.faults_now {
            sensors[f.channel] = f64::NAN;
            let column = self
                .bound
                .sensor(f.channel)
                .map_or(SENSOR_KEYS[f.channel], |(_, c)| c.column());
            self.report.faults.push(format!(
                "{}: {} {line}: {} ({})",
                self.name,
                self.word,
                f.describe(column),
                SENSOR_KEYS[f.channel]
            ));
        }
        self.row.line = line;
        self.row.sensors = sensors;
        self.row.speed_mps = speed;
        self.row.distance_m = distance;
        self.row.extra.copy_from_slice(&extra);
        self.spare.push(extra);
        self.row.filled = false;
        self.last_speed = speed;
        self.last_distance = distance;
        if let Some(g) = &self.grid {
            self.report.timing = g.report();
        }
        // Faults are yielded before this row: the consumer rebuilds first.
        if !self.faults_now.is_empty() {
            self.row_ready = true;
            return Ok(Some(Step::Fault {
                faults: &self.faults_now,
                line,
                sensors: Box::new(self.sensors()),
            }));
        }
        Ok(Some(Step::Row(&self.row)))
    }
}

/// The interval the estimator runs at: the measured one, or exactly `1 / N` s when the
/// measured rate is within 1e-6 of a whole number `N` of Hz (loggers run at nominal whole
/// rates; the time grid follows the logger's actual clock either way). Project choice:
/// the same gains for every file of one logger, and the same as a simulated run's.
pub fn nominal_interval(dt_s: f64) -> f64 {
    let rate = 1.0 / dt_s;
    let whole = rate.round();
    if whole >= 1.0 && (rate - whole).abs() <= 1e-6 * rate {
        1.0 / whole
    } else {
        dt_s
    }
}

/// The number in column `i` of the reader's current row; an empty cell is a gap (NaN).
fn cell(r: &ColumnReader, i: usize) -> Result<f64> {
    if r.text(i).is_empty() {
        return Ok(f64::NAN);
    }
    let mut v = [0.0];
    r.numbers_at(&[i], &mut v)?;
    Ok(v[0])
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// A sensor CSV in the toolkit's layout: `n` rows at 200 Hz of a seeded noisy
    /// signal, rows in `drop` left out, times shifted by `shift(k)`, sensor 3 NaN from
    /// row `nan_from`.
    fn csv(n: usize, drop: &[usize], shift: impl Fn(usize) -> f64, nan_from: usize) -> String {
        let mut s = String::from("time_s,speed_mps");
        for c in vehicle_dynamics::sensor_column_names() {
            s.push(',');
            s.push_str(&c);
        }
        s.push('\n');
        let mut x: u64 = 7;
        for k in 0..n {
            if drop.contains(&k) {
                continue;
            }
            s.push_str(&format!("{},30", k as f64 * 0.005 + shift(k)));
            for j in 0..N_SENSORS {
                x = x
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                let v = ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.01;
                if j == 3 && k >= nan_from {
                    s.push(',');
                } else {
                    s.push_str(&format!(",{v}"));
                }
            }
            s.push('\n');
        }
        s
    }

    fn input(text: String) -> MeasuredInput {
        let r = ColumnReader::from_reader(
            Box::new(std::io::Cursor::new(text.into_bytes())),
            "mem.csv".into(),
            &[],
        )
        .unwrap();
        MeasuredInput::new(r, &MeasuredOptions::default(), &[]).unwrap()
    }

    /// Counts (rows, filled rows, restarts, faults) and the times of the rows.
    fn drain(m: &mut MeasuredInput) -> (usize, usize, usize, Vec<(u64, SensorLayout)>, Vec<f64>) {
        let (mut rows, mut filled, mut restarts) = (0, 0, 0);
        let mut faults = Vec::new();
        let mut times = Vec::new();
        while let Some(step) = m.next_step().unwrap() {
            match step {
                Step::Row(r) => {
                    rows += 1;
                    if r.filled {
                        filled += 1;
                        assert!(r.sensors.iter().all(|v| v.is_nan()));
                        assert_eq!(r.speed_mps, 30.0);
                    }
                    times.push(r.time_s);
                }
                Step::Restart { .. } => restarts += 1,
                Step::Fault { line, sensors, .. } => faults.push((line, sensors.layout())),
            }
        }
        (rows, filled, restarts, faults, times)
    }

    #[test]
    fn clean_rows_pass_unchanged_with_their_own_times() {
        let mut m = input(csv(500, &[], |_| 0.0, usize::MAX));
        assert_eq!(m.dt_s(), 0.005);
        let (rows, filled, restarts, faults, times) = drain(&mut m);
        assert_eq!((rows, filled, restarts, faults.len()), (500, 0, 0, 0));
        for (k, t) in times.iter().enumerate() {
            assert_eq!(*t, k as f64 * 0.005);
        }
    }

    #[test]
    fn dropped_rows_are_filled_at_their_slots_and_jitter_is_kept() {
        // Three single drops and a run of 5; ±2 % jitter on every row but the first.
        let drop = [10, 50, 51, 200, 300, 301, 302, 303, 304];
        let jitter = |k: usize| {
            if k == 0 {
                0.0
            } else {
                0.0001 * if k.is_multiple_of(2) { 1.0 } else { -1.0 }
            }
        };
        let mut m = input(csv(1000, &drop, jitter, usize::MAX));
        let (rows, filled, restarts, _, times) = drain(&mut m);
        assert_eq!((rows, filled, restarts), (1000, drop.len(), 0));
        // Filled samples lie on the grid (within the clock fit's error), real rows keep
        // their own (jittered) times.
        for (k, t) in times.iter().enumerate() {
            let (want, tol) = if drop.contains(&k) {
                (k as f64 * 0.005, 1e-4)
            } else {
                (k as f64 * 0.005 + jitter(k), 1e-12)
            };
            assert!((t - want).abs() <= tol, "{k}: {t}");
        }
        assert_eq!(m.report().timing.filled, drop.len() as u64);
    }

    #[test]
    fn a_long_gap_restarts_and_a_nan_stream_faults_its_sensor() {
        // 1 s without rows (longer than max_fill 0.5 s) at row 400.
        let gap: Vec<usize> = (400..600).collect();
        let mut m = input(csv(1200, &gap, |_| 0.0, 800));
        let (rows, filled, restarts, faults, _) = drain(&mut m);
        assert_eq!((rows, filled, restarts), (1000, 0, 1));
        // Sensor 3 NaN from row 800 (line 602: 200 rows dropped, one header line):
        // faulted at its 200th NaN (the NaN-stream window, 1 s), the layout without it.
        assert_eq!(faults.len(), 1, "{faults:?}");
        let (line, layout) = faults[0];
        assert_eq!(line, 801);
        assert!(!layout.is_enabled(3) && layout.is_enabled(2));
        assert_eq!(m.report().faults.len(), 1);
        assert!(
            m.report().faults[0].contains("ws4_acc_lat"),
            "{:?}",
            m.report().faults
        );
    }

    #[test]
    fn resampling_puts_non_uniform_rows_on_the_grid() {
        // Rows every 4 or 6 ms (mean 5 ms), resampled to 200 Hz.
        let mut t = 0.0;
        let times: Vec<f64> = (0..800)
            .map(|k| {
                let v = t;
                t += if k % 2 == 0 { 0.004 } else { 0.006 };
                v
            })
            .collect();
        let text = csv(800, &[], |k| times[k] - k as f64 * 0.005, usize::MAX);
        let r = ColumnReader::from_reader(
            Box::new(std::io::Cursor::new(text.into_bytes())),
            "mem.csv".into(),
            &[],
        )
        .unwrap();
        let opts = MeasuredOptions {
            resample: Some(ResampleParams::new(200.0)),
            ..MeasuredOptions::default()
        };
        let mut m = MeasuredInput::new(r, &opts, &[]).unwrap();
        assert_eq!(m.dt_s(), 0.005);
        let (rows, filled, restarts, faults, out) = drain(&mut m);
        assert_eq!((filled, restarts, faults.len()), (0, 0, 0));
        // The span 3.996 s at 200 Hz, less the filter delay at the end.
        assert!((790..=800).contains(&rows), "{rows}");
        for (k, t) in out.iter().enumerate() {
            assert!((t - k as f64 * 0.005).abs() < 1e-9, "{k}: {t}");
        }
    }
}
