//! Speed-scheduled estimator: gains precomputed for a grid of design speeds, chosen per
//! sample by the speed the caller passes.
//!
//! # What is modelled
//!
//! The force prior (Gauss–Markov correlation time, force and torque rms per wheelset) is
//! a function of speed: the track irregularity is a spatial process, so the bandwidth of
//! the forces it excites grows with `V`, and their level changes with speed. A
//! [`SpeedSchedule`] lists design points (speed → prior); [`ScheduledGains`] computes one
//! [`EstimatorGains`] per point (same sensors, same sensor noise and sample rate, same
//! design model structure); [`ScheduledEstimator::update_at_speed`] runs the filter
//! of the design point nearest to the current speed.
//!
//! # Assumptions
//!
//! * Every design point has the same state vector (the force shapes of the base tuning),
//!   and the filter state is kept in physical units, so switching between design points
//!   keeps the state: no reset, no transient beyond the change of gain.
//! * The speed is known (tachometer / GNSS); the schedule never uses the adhesion
//!   condition, truth or the creep law. One schedule serves every adhesion condition.
//!
//! # Conventions
//!
//! Speeds in m/s, forces in N, torques in N·m, times in s. A non-finite or negative speed
//! keeps the current design point.
//!
//! ## References
//!
//! * W. J. Rugh, J. S. Shamma, "Research on gain scheduling", Automatica 36 (2000)
//!   1401–1425.
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use vehicle_dynamics::{Fingerprint, Vehicle, VehicleId};

use crate::design::{N_SENSORS, SensorLayout};
use crate::error::EstimatorError;
use crate::filter::{Estimate, Estimator, EstimatorGains, FixedLagSmoother};
use crate::prior::CoupledPrior;
use crate::tuning::EstimatorTuning;

/// The bundled speed schedule (`fixtures/estimator/speed_schedule.toml`).
pub const DEFAULT_SCHEDULE_TOML: &str =
    include_str!("../../../fixtures/estimator/speed_schedule.toml");

/// One design point: the force prior used around `speed_mps`, either per-channel
/// Gauss–Markov (`correlation_time_s`, `force_rms_n`, `torque_rms_nm`, all three) or a
/// coupled prior (`[point.coupled]`, [`crate::prior::CoupledPrior`]) — exactly one kind.
///
/// | Name | Unit | Range |
/// |---|---|---|
/// | `speed_mps` | m/s | [2, 100] |
/// | `correlation_time_s` | s | [1e-3, 10] |
/// | `force_rms_n` | N, wheelsets 1–4 | (0, 1e6] |
/// | `torque_rms_nm` | N·m, wheelsets 1–4 | (0, 1e7] |
/// | `coupled` | see [`crate::prior::CoupledPrior`] | stable drift, PSD intensity |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct SchedulePoint {
    /// Design speed \[m/s\].
    pub speed_mps: f64,
    /// Gauss–Markov correlation time of forces and torques \[s\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub correlation_time_s: Option<f64>,
    /// Stationary rms of the lateral-force prior, wheelsets 1–4 \[N\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_rms_n: Option<[f64; 4]>,
    /// Stationary rms of the yaw-torque prior, wheelsets 1–4 \[N·m\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_rms_nm: Option<[f64; 4]>,
    /// Coupled prior of this design point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coupled: Option<CoupledPrior>,
}

impl SchedulePoint {
    /// A per-channel Gauss–Markov design point from its fields.
    #[must_use]
    pub fn new(
        speed_mps: f64,
        correlation_time_s: f64,
        force_rms_n: [f64; 4],
        torque_rms_nm: [f64; 4],
    ) -> Self {
        Self {
            speed_mps,
            correlation_time_s: Some(correlation_time_s),
            force_rms_n: Some(force_rms_n),
            torque_rms_nm: Some(torque_rms_nm),
            coupled: None,
        }
    }

    /// A design point with a coupled prior.
    #[must_use]
    pub fn coupled(speed_mps: f64, prior: CoupledPrior) -> Self {
        Self {
            speed_mps,
            correlation_time_s: None,
            force_rms_n: None,
            torque_rms_nm: None,
            coupled: Some(prior),
        }
    }
}

/// A speed schedule: design points in strictly increasing speed (at least one), and the
/// vehicle it was made for (`vehicle_name` and `vehicle_fingerprint`, both or neither).
/// A schedule with a coupled point (learned from a vehicle's forces by `fit-prior`) is
/// vehicle-specific and the toolkit refuses it for another vehicle, or when it records
/// none; one of per-channel points only may record none (hand-set numbers).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct SpeedSchedule {
    /// Name of the vehicle the schedule was made for (with `vehicle_fingerprint`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_name: Option<String>,
    /// Fingerprint of that vehicle's parameters (16 hexadecimal digits).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_fingerprint: Option<Fingerprint>,
    /// The design points, strictly increasing in `speed_mps`.
    pub point: Vec<SchedulePoint>,
}

impl SpeedSchedule {
    /// A schedule from its points (checked).
    ///
    /// # Errors
    ///
    /// [`EstimatorError::InvalidTuning`] as [`SpeedSchedule::check`].
    pub fn new(points: Vec<SchedulePoint>) -> Result<Self, EstimatorError> {
        let s = Self {
            vehicle_name: None,
            vehicle_fingerprint: None,
            point: points,
        };
        s.check()?;
        Ok(s)
    }

    /// The vehicle the schedule was made for, when it records one.
    #[must_use]
    pub fn vehicle(&self) -> Option<VehicleId> {
        crate::tuning::vehicle_record(self.vehicle_name.as_ref(), self.vehicle_fingerprint)
    }

    /// This schedule recording `vehicle` as the one it was made for.
    #[must_use]
    pub fn with_vehicle(mut self, vehicle: &VehicleId) -> Self {
        self.vehicle_name = Some(vehicle.name().to_string());
        self.vehicle_fingerprint = Some(vehicle.fingerprint());
        self
    }

    /// True when the schedule belongs to one vehicle: a point's prior is coupled
    /// (learned from a vehicle's forces), or it records a vehicle.
    #[must_use]
    pub fn is_vehicle_specific(&self) -> bool {
        self.point.iter().any(|p| p.coupled.is_some()) || self.vehicle().is_some()
    }

    /// Parses and validates a schedule TOML document (`[[point]]` tables; unknown keys
    /// rejected).
    ///
    /// # Errors
    ///
    /// [`EstimatorError::TuningToml`] for syntax, unknown keys or wrong types;
    /// [`EstimatorError::InvalidTuning`] for a value outside its range or speeds out of
    /// order.
    pub fn from_toml_str(text: &str) -> Result<Self, EstimatorError> {
        let s: Self = toml::from_str(text).map_err(|e| EstimatorError::TuningToml {
            message: e.to_string(),
        })?;
        s.check()?;
        Ok(s)
    }

    /// The bundled schedule, parsed.
    ///
    /// # Errors
    ///
    /// Only if the bundled file were invalid (a test checks that it is not).
    pub fn bundled_default() -> Result<Self, EstimatorError> {
        Self::from_toml_str(DEFAULT_SCHEDULE_TOML)
    }

    /// Validates every point (ranges of the table on [`SchedulePoint`]) and the order.
    ///
    /// # Errors
    ///
    /// [`EstimatorError::InvalidTuning`] naming the field, the value and the range.
    pub fn check(&self) -> Result<(), EstimatorError> {
        crate::tuning::check_vehicle_record(self.vehicle_name.as_ref(), self.vehicle_fingerprint)?;
        if self.point.is_empty() {
            return Err(EstimatorError::InvalidTuning {
                field: "point",
                value: 0.0,
                expected: "at least one design point",
            });
        }
        let mut last = f64::NEG_INFINITY;
        for k in 0..self.point.len() {
            let p = &self.point[k];
            let gm = [
                p.correlation_time_s.is_some(),
                p.force_rms_n.is_some(),
                p.torque_rms_nm.is_some(),
            ];
            let complete_gm = gm.iter().all(|&b| b);
            let any_gm = gm.iter().any(|&b| b);
            if p.coupled.is_some() == any_gm || (any_gm && !complete_gm) {
                return Err(EstimatorError::InvalidTuning {
                    field: "point",
                    value: p.speed_mps,
                    expected: "per point either correlation_time_s, force_rms_n and torque_rms_nm, or a [point.coupled] table",
                });
            }
            let t = self.tuning_at(&EstimatorTuning::default(), k);
            t.check().map_err(|e| match e {
                EstimatorError::InvalidTuning {
                    field,
                    value,
                    expected,
                } => EstimatorError::InvalidTuning {
                    field: field.strip_prefix("force_model.").unwrap_or(field),
                    value,
                    expected,
                },
                other => other,
            })?;
            if p.speed_mps <= last {
                return Err(EstimatorError::InvalidTuning {
                    field: "point.speed_mps",
                    value: p.speed_mps,
                    expected: "strictly increasing design speeds",
                });
            }
            last = p.speed_mps;
        }
        Ok(())
    }

    /// `tuning` with the force prior of design point `k` (shapes, wavelength, damping and
    /// the sensor part of `tuning` kept; the band-pass design speed set to the point's).
    fn tuning_at(&self, tuning: &EstimatorTuning, k: usize) -> EstimatorTuning {
        let p = &self.point[k];
        let mut t = tuning.clone();
        let fm = &mut t.force_model;
        fm.design_speed_mps = p.speed_mps;
        fm.coupled = p.coupled;
        if let Some(v) = p.correlation_time_s {
            fm.correlation_time_s = v;
        }
        if let Some(v) = p.force_rms_n {
            fm.force_rms_n = v;
        }
        if let Some(v) = p.torque_rms_nm {
            fm.torque_rms_nm = v;
        }
        t
    }
}

/// Gains for every design point of a schedule, computed once; shared by any number of
/// [`ScheduledEstimator`]s.
#[derive(Debug, Clone)]
pub struct ScheduledGains {
    speeds_mps: Vec<f64>,
    gains: Vec<Arc<EstimatorGains>>,
}

impl ScheduledGains {
    /// Computes the gains of every design point (`EstimatorGains::new` with the base
    /// `tuning`'s sample rate, sensor noise and force shapes and the point's prior).
    ///
    /// # Errors
    ///
    /// Any error of [`SpeedSchedule::check`] or [`EstimatorGains::new`].
    pub fn new(
        vehicle: &Vehicle,
        tuning: &EstimatorTuning,
        layout: &SensorLayout,
        schedule: &SpeedSchedule,
    ) -> Result<Self, EstimatorError> {
        schedule.check()?;
        let gains = (0..schedule.point.len())
            .map(|k| {
                EstimatorGains::new(vehicle, &schedule.tuning_at(tuning, k), layout).map(Arc::new)
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            speeds_mps: schedule.point.iter().map(|p| p.speed_mps).collect(),
            gains,
        })
    }

    /// The design speeds \[m/s\], increasing.
    #[must_use]
    pub fn design_speeds_mps(&self) -> &[f64] {
        &self.speeds_mps
    }

    /// Index of the design point nearest to `speed_mps` (`None` for a non-finite or
    /// negative speed).
    #[must_use]
    pub fn index_for_speed(&self, speed_mps: f64) -> Option<usize> {
        if !speed_mps.is_finite() || speed_mps < 0.0 {
            return None;
        }
        let mut best = 0;
        for (k, &s) in self.speeds_mps.iter().enumerate() {
            if (s - speed_mps).abs() < (self.speeds_mps[best] - speed_mps).abs() {
                best = k;
            }
        }
        Some(best)
    }

    /// The gains of the design point nearest to `speed_mps` (the first point for a
    /// non-finite or negative speed). Use them for a [`crate::FixedLagSmoother`] on a
    /// constant-speed record.
    #[must_use]
    pub fn gains_for_speed(&self, speed_mps: f64) -> &Arc<EstimatorGains> {
        &self.gains[self.index_for_speed(speed_mps).unwrap_or(0)]
    }

    /// The gains of every design point, in the order of [`Self::design_speeds_mps`].
    #[must_use]
    pub fn gains(&self) -> &[Arc<EstimatorGains>] {
        &self.gains
    }
}

/// The per-sample speed-scheduled filter. Cheap to create from shared gains.
#[derive(Debug, Clone)]
pub struct ScheduledEstimator {
    gains: Arc<ScheduledGains>,
    active: usize,
    filter: Estimator,
}

impl ScheduledEstimator {
    /// A filter at rest (zero state), on the first design point until a speed is given.
    #[must_use]
    pub fn new(gains: Arc<ScheduledGains>) -> Self {
        let filter = Estimator::new(gains.gains[0].clone());
        Self {
            gains,
            active: 0,
            filter,
        }
    }

    /// Processes one sample (14 sensors in CSV column order) at the current speed
    /// `speed_mps` \[m/s\]: switches to the nearest design point (keeping the state), then
    /// runs that filter's update. A non-finite or negative speed keeps the current design
    /// point. No allocation.
    pub fn update_at_speed(&mut self, sensors: &[f64; N_SENSORS], speed_mps: f64) -> Estimate {
        if let Some(k) = self.gains.index_for_speed(speed_mps)
            && k != self.active
        {
            self.filter.switch_gains(self.gains.gains[k].clone());
            self.active = k;
        }
        self.filter.update(sensors)
    }

    /// Batch API: one estimate per row at the speed of the same index, written into `out`.
    /// No allocation. Continues from the current state.
    ///
    /// # Errors
    ///
    /// [`EstimatorError::BatchLength`] if the lengths of `rows`, `speeds_mps` and `out`
    /// differ.
    pub fn estimate_at_speed_into(
        &mut self,
        rows: &[[f64; N_SENSORS]],
        speeds_mps: &[f64],
        out: &mut [Estimate],
    ) -> Result<(), EstimatorError> {
        if rows.len() != out.len() || speeds_mps.len() != rows.len() {
            return Err(EstimatorError::BatchLength {
                input_rows: rows.len(),
                output_rows: if rows.len() == out.len() {
                    speeds_mps.len()
                } else {
                    out.len()
                },
            });
        }
        for ((row, &v), o) in rows.iter().zip(speeds_mps).zip(out.iter_mut()) {
            *o = self.update_at_speed(row, v);
        }
        Ok(())
    }

    /// Batch API at one constant speed, allocating the output.
    pub fn estimate_at_constant_speed(
        &mut self,
        rows: &[[f64; N_SENSORS]],
        speed_mps: f64,
    ) -> Vec<Estimate> {
        rows.iter()
            .map(|r| self.update_at_speed(r, speed_mps))
            .collect()
    }

    /// The design speed in use \[m/s\].
    #[must_use]
    pub fn active_design_speed_mps(&self) -> f64 {
        self.gains.speeds_mps[self.active]
    }

    /// Back to the zero state (and zero counters), keeping the design point.
    pub fn reset(&mut self) {
        self.filter.reset();
    }

    /// Samples whose measurement update was skipped (a NaN/inf enabled sensor).
    #[must_use]
    pub fn skipped_updates(&self) -> u64 {
        self.filter.skipped_updates()
    }

    /// The inner filter (current design point).
    #[must_use]
    pub fn filter(&self) -> &Estimator {
        &self.filter
    }

    /// [`Estimator::initialise_at_rest`] on the inner filter (every design point has the
    /// same states, so the state carries over to whichever runs next).
    ///
    /// # Errors
    ///
    /// As [`Estimator::initialise_at_rest`].
    pub fn initialise_at_rest(&mut self, mean: &[f64; N_SENSORS]) -> Result<(), EstimatorError> {
        self.filter.initialise_at_rest(mean)
    }
}

/// Fixed-lag smoother on a speed schedule: one [`FixedLagSmoother`] per design point, every
/// one fed every sample (each the exact smoother of its own prior); the estimate of a
/// sample is that of the design point nearest to the speed given with that sample. So a
/// speed change needs no hand-over (each smoother's history is its own), at the cost of
/// running every design point (≈ points × one smoother per sample). No allocation per
/// sample.
#[derive(Debug, Clone)]
pub struct ScheduledSmoother {
    gains: Arc<ScheduledGains>,
    smoothers: Vec<FixedLagSmoother>,
    /// Design point of each sample still waiting, oldest first (ring of `lag + 1`).
    active: Vec<usize>,
    head: usize,
    waiting: usize,
    current: usize,
    /// `finish` scratch: one tail per design point.
    tails: Vec<Vec<Estimate>>,
}

impl ScheduledSmoother {
    /// A smoother with a lag of `lag_samples`, at rest, on the first design point until a
    /// speed is given.
    ///
    /// # Errors
    ///
    /// As [`FixedLagSmoother::new`].
    pub fn new(gains: Arc<ScheduledGains>, lag_samples: usize) -> Result<Self, EstimatorError> {
        let smoothers = gains
            .gains
            .iter()
            .map(|g| FixedLagSmoother::new(g.clone(), lag_samples))
            .collect::<Result<Vec<_>, _>>()?;
        let points = smoothers.len();
        Ok(Self {
            gains,
            smoothers,
            active: vec![0; lag_samples + 1],
            head: 0,
            waiting: 0,
            current: 0,
            tails: vec![Vec::with_capacity(lag_samples); points],
        })
    }

    /// The lag \[samples\].
    #[must_use]
    pub fn lag(&self) -> usize {
        self.active.len() - 1
    }

    /// Processes one sample at speed `speed_mps` (a non-finite or negative speed keeps the
    /// current design point); returns the smoothed estimate of the sample `lag` samples
    /// earlier, from the design point chosen at that sample, once that many have been
    /// seen.
    pub fn push_at_speed(
        &mut self,
        sensors: &[f64; N_SENSORS],
        speed_mps: f64,
    ) -> Option<Estimate> {
        if let Some(k) = self.gains.index_for_speed(speed_mps) {
            self.current = k;
        }
        let len = self.active.len();
        self.active[(self.head + self.waiting) % len] = self.current;
        self.waiting += 1;
        let mut chosen = None;
        let oldest = self.active[self.head];
        for (k, s) in self.smoothers.iter_mut().enumerate() {
            let e = s.push(sensors);
            if k == oldest {
                chosen = e;
            }
        }
        if chosen.is_some() {
            self.head = (self.head + 1) % len;
            self.waiting -= 1;
        }
        chosen
    }

    /// Samples pushed whose estimate has not been returned yet (at most `lag`).
    #[must_use]
    pub fn pending(&self) -> usize {
        self.waiting
    }

    /// Ends a stream: hands `sink` the [`ScheduledSmoother::pending`] estimates, oldest
    /// first (as [`FixedLagSmoother::finish`]); the filter states are kept.
    pub fn finish(&mut self, mut sink: impl FnMut(Estimate)) {
        for (s, tail) in self.smoothers.iter_mut().zip(self.tails.iter_mut()) {
            tail.clear();
            s.finish(|e| tail.push(e));
        }
        let len = self.active.len();
        for i in 0..self.waiting {
            let k = self.active[(self.head + i) % len];
            if let Some(e) = self.tails[k].get(i) {
                sink(*e);
            }
        }
        self.head = 0;
        self.waiting = 0;
    }

    /// Batch API: smoothed estimates aligned with `rows`, each at the speed of the same
    /// index. Continues from the current state.
    ///
    /// # Errors
    ///
    /// [`EstimatorError::BatchLength`] if the lengths differ.
    pub fn smooth_at_speed_into(
        &mut self,
        rows: &[[f64; N_SENSORS]],
        speeds_mps: &[f64],
        out: &mut [Estimate],
    ) -> Result<(), EstimatorError> {
        if rows.len() != out.len() || speeds_mps.len() != rows.len() {
            return Err(EstimatorError::BatchLength {
                input_rows: rows.len(),
                output_rows: if rows.len() == out.len() {
                    speeds_mps.len()
                } else {
                    out.len()
                },
            });
        }
        let mut written = 0;
        for (row, &v) in rows.iter().zip(speeds_mps) {
            if let Some(e) = self.push_at_speed(row, v) {
                out[written] = e;
                written += 1;
            }
        }
        self.finish(|e| {
            out[written] = e;
            written += 1;
        });
        Ok(())
    }
}
