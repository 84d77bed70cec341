//! The estimator planner: one [`EstimatorDesign`] — vehicle, tuning, sensor layout and a
//! [`PriorChoice`] — computed once, handing out any number of per-stream filters
//! ([`CreepForceFilter`]) and smoothers ([`CreepForceSmoother`]) that share its gains.
//!
//! The shape of RustFFT's `FftPlanner`: the expensive part (design model, CARE, exact
//! discretisation, DARE — for the one prior of the tuning, or for every design speed of a
//! [`SpeedSchedule`]) runs once in [`EstimatorDesign::new`]; [`EstimatorDesign::filter`]
//! and [`EstimatorDesign::smoother`] are cheap and every one of them takes the speed with
//! each sample, so a caller never matches on "one prior or a schedule" itself.
//!
//! # The prior rule
//!
//! [`PriorChoice::resolve`] is the one rule every command of the toolkit shares:
//!
//! | explicit request | custom tuning | speed known | prior |
//! |---|---|---|---|
//! | [`PriorChoice::Fixed`] (`--fixed-prior`) | any | any | the tuning's one prior |
//! | [`PriorChoice::Bundled`] (`--schedule`) | any | any | the bundled schedule |
//! | [`PriorChoice::Schedule`] (`--schedule FILE`) | any | any | that schedule |
//! | none | yes | any | the tuning's one prior (a custom tuning is not overridden) |
//! | none | no | no | the (bundled) tuning's one prior |
//! | none | no | yes | the bundled schedule |
//!
//! A fixed-prior request wins over a schedule request (the command line refuses both at
//! once anyway).
//!
//! # Files
//!
//! The library never touches the file system: a schedule file is read and parsed by the
//! caller ([`SpeedSchedule::from_toml_str`]) and passed as [`PriorChoice::Schedule`]; the
//! bundled schedule is compiled in ([`SpeedSchedule::bundled_default`]). The same holds
//! for the tuning ([`EstimatorTuning::from_toml_str`], [`EstimatorTuning::bundled_default`])
//! and the vehicle.
//!
//! # Assumptions
//!
//! * The tuning's `sample_rate_hz` is the rate of the stream the filters will see (set it
//!   from the data before building the design).
//! * Neither the tuning nor the schedule records the vehicle it was made for; the design
//!   is made for the vehicle passed to [`EstimatorDesign::new`] and holds only its gains.
//! * A fixed design ignores the speed given with each sample; a scheduled one runs the
//!   design point nearest to it, and a non-finite or negative speed keeps the current
//!   point (as [`ScheduledEstimator::update_at_speed`]).
//!
//! # Conventions
//!
//! Speeds in m/s, lags in samples, sensors in `vehicle_dynamics::sensor_column_names()`
//! order (14), estimates as [`Estimate`].
//!
//! # Example
//!
//! ```
//! use estimator::{EstimatorDesign, EstimatorTuning, PriorChoice, SensorLayout};
//!
//! let mut tuning = EstimatorTuning::bundled_default()?;
//! tuning.sample_rate_hz = 200.0; // the stream's rate
//! // No explicit request, bundled tuning, no speed column: the tuning's one prior.
//! let prior = PriorChoice::resolve(None, false, false);
//! assert_eq!(prior, PriorChoice::Fixed);
//! let design = EstimatorDesign::new(
//!     &vehicle_dynamics::Vehicle::mk3(),
//!     &tuning,
//!     &SensorLayout::default(),
//!     prior,
//! )?;
//! assert!(!design.is_scheduled());
//! let mut filter = design.filter(); // one per stream; the design can be cloned cheaply
//! let e = filter.update(&[0.0; 14], 30.0); // at rest: zero forces
//! assert_eq!(e.force_lat_n, [0.0; 4]);
//! let mut smoother = design.smoother(10)?; // 50 ms at 200 Hz
//! assert!(smoother.push(&[0.0; 14], 30.0).is_none()); // estimates come 10 samples late
//! let mut tail = Vec::new();
//! smoother.finish(|e| tail.push(e)); // end of the stream: the pending one
//! assert_eq!(tail.len(), 1);
//! # Ok::<(), estimator::EstimatorError>(())
//! ```

use std::sync::Arc;

use vehicle_dynamics::Vehicle;

use crate::design::{N_SENSORS, SensorLayout};
use crate::error::EstimatorError;
use crate::filter::{Estimate, Estimator, EstimatorGains, FixedLagSmoother};
use crate::schedule::{ScheduledEstimator, ScheduledGains, ScheduledSmoother, SpeedSchedule};
use crate::tuning::EstimatorTuning;

/// Which force prior a design uses (module docs: the rule [`PriorChoice::resolve`]).
#[derive(Debug, Clone, PartialEq)]
pub enum PriorChoice {
    /// The one force prior of the tuning, at every speed.
    Fixed,
    /// The bundled speed schedule ([`SpeedSchedule::bundled_default`]) on top of the
    /// tuning's sensor part.
    Bundled,
    /// A speed schedule the caller has read and parsed (the library reads no files).
    Schedule(SpeedSchedule),
}

impl PriorChoice {
    /// The prior rule every command shares (table in the module docs): an explicit
    /// request (`requested`: `--fixed-prior` → [`PriorChoice::Fixed`], `--schedule` →
    /// [`PriorChoice::Bundled`], `--schedule FILE` → [`PriorChoice::Schedule`]) is kept;
    /// without one, a custom tuning (`custom_tuning`: the caller's own tuning rather than
    /// the bundled one) or an unknown speed (`have_speed` false) gives
    /// [`PriorChoice::Fixed`], and otherwise [`PriorChoice::Bundled`].
    ///
    /// A caller with both a fixed-prior flag and a schedule request passes
    /// [`PriorChoice::Fixed`]: the fixed prior wins.
    #[must_use]
    pub fn resolve(requested: Option<Self>, custom_tuning: bool, have_speed: bool) -> Self {
        match requested {
            Some(p) => p,
            None if custom_tuning || !have_speed => Self::Fixed,
            None => Self::Bundled,
        }
    }

    /// True for the two schedule choices.
    #[must_use]
    pub fn is_scheduled(&self) -> bool {
        !matches!(self, Self::Fixed)
    }
}

/// An estimator design: the gains of one prior or of every design speed of a schedule,
/// computed once. Cheap to clone (one `Arc`); `Send + Sync`. Hands out filters and
/// smoothers that share the gains.
#[derive(Debug, Clone)]
pub struct EstimatorDesign {
    inner: Arc<DesignInner>,
}

#[derive(Debug)]
struct DesignInner {
    tuning: EstimatorTuning,
    gains: DesignGains,
}

#[derive(Debug)]
enum DesignGains {
    Fixed(Arc<EstimatorGains>),
    Scheduled {
        schedule: SpeedSchedule,
        gains: Arc<ScheduledGains>,
    },
}

impl EstimatorDesign {
    /// Computes the design of `vehicle` with `tuning` (its sample rate, sensor noise, force
    /// shapes and, for [`PriorChoice::Fixed`], its force prior) and the sensors of
    /// `layout`: [`EstimatorGains::new`] for a fixed prior, [`ScheduledGains::new`] for a
    /// schedule (one set of gains per design point).
    ///
    /// # Errors
    ///
    /// Any error of [`EstimatorGains::new`] or [`ScheduledGains::new`] (tuning, schedule,
    /// design model, observability, CARE, discretisation, DARE).
    pub fn new(
        vehicle: &Vehicle,
        tuning: &EstimatorTuning,
        layout: &SensorLayout,
        prior: PriorChoice,
    ) -> Result<Self, EstimatorError> {
        let scheduled = |schedule: SpeedSchedule| -> Result<DesignGains, EstimatorError> {
            let gains = Arc::new(ScheduledGains::new(vehicle, tuning, layout, &schedule)?);
            Ok(DesignGains::Scheduled { schedule, gains })
        };
        let gains = match prior {
            PriorChoice::Fixed => {
                DesignGains::Fixed(Arc::new(EstimatorGains::new(vehicle, tuning, layout)?))
            }
            PriorChoice::Bundled => scheduled(SpeedSchedule::bundled_default()?)?,
            PriorChoice::Schedule(s) => scheduled(s)?,
        };
        Ok(Self {
            inner: Arc::new(DesignInner {
                tuning: tuning.clone(),
                gains,
            }),
        })
    }

    /// A fresh causal filter on these gains, at rest (zero state; a scheduled one on its
    /// first design point until a speed is given). No gain computation.
    #[must_use]
    pub fn filter(&self) -> CreepForceFilter {
        CreepForceFilter {
            kind: match &self.inner.gains {
                DesignGains::Fixed(g) => FilterKind::Fixed(Estimator::new(g.clone())),
                DesignGains::Scheduled { gains, .. } => {
                    FilterKind::Scheduled(ScheduledEstimator::new(gains.clone()))
                }
            },
        }
    }

    /// A fresh fixed-lag smoother with a lag of `lag_samples` (≥ 1; for a lag of 0 use
    /// [`EstimatorDesign::filter`]): a [`FixedLagSmoother`] for a fixed prior, a
    /// [`ScheduledSmoother`] (every design point's smoother, each sample's estimate from
    /// the point of its own speed) for a schedule.
    ///
    /// # Errors
    ///
    /// As [`FixedLagSmoother::new`]: [`EstimatorError::InvalidOption`] for a lag of 0 or
    /// above 10 000 samples.
    pub fn smoother(&self, lag_samples: usize) -> Result<CreepForceSmoother, EstimatorError> {
        Ok(CreepForceSmoother {
            kind: match &self.inner.gains {
                DesignGains::Fixed(g) => {
                    SmootherKind::Fixed(FixedLagSmoother::new(g.clone(), lag_samples)?)
                }
                DesignGains::Scheduled { gains, .. } => {
                    SmootherKind::Scheduled(ScheduledSmoother::new(gains.clone(), lag_samples)?)
                }
            },
        })
    }

    /// True when the gains are scheduled by speed ([`PriorChoice::Bundled`] or
    /// [`PriorChoice::Schedule`]).
    #[must_use]
    pub fn is_scheduled(&self) -> bool {
        matches!(self.inner.gains, DesignGains::Scheduled { .. })
    }

    /// The sample rate the design was made for \[Hz\] (the tuning's).
    #[must_use]
    pub fn sample_rate_hz(&self) -> f64 {
        self.inner.tuning.sample_rate_hz
    }

    /// The sample interval the design was made for \[s\].
    #[must_use]
    pub fn sample_interval_s(&self) -> f64 {
        self.inner.tuning.sample_interval_s()
    }

    /// The tuning the design was built from (for a fixed design, its force prior is the
    /// one in use; for a scheduled one, the design points replace it).
    #[must_use]
    pub fn tuning(&self) -> &EstimatorTuning {
        &self.inner.tuning
    }

    /// The speed schedule of a scheduled design (the bundled one, parsed, for
    /// [`PriorChoice::Bundled`]); `None` for a fixed prior.
    #[must_use]
    pub fn schedule(&self) -> Option<&SpeedSchedule> {
        match &self.inner.gains {
            DesignGains::Fixed(_) => None,
            DesignGains::Scheduled { schedule, .. } => Some(schedule),
        }
    }

    /// The design speeds \[m/s\] of a scheduled design, increasing; `None` for a fixed
    /// prior.
    #[must_use]
    pub fn design_speeds_mps(&self) -> Option<&[f64]> {
        self.scheduled_gains().map(|g| g.design_speeds_mps())
    }

    /// The gains of a fixed design; `None` for a scheduled one.
    #[must_use]
    pub fn fixed_gains(&self) -> Option<&Arc<EstimatorGains>> {
        match &self.inner.gains {
            DesignGains::Fixed(g) => Some(g),
            DesignGains::Scheduled { .. } => None,
        }
    }

    /// The gains of every design point of a scheduled design; `None` for a fixed one.
    #[must_use]
    pub fn scheduled_gains(&self) -> Option<&Arc<ScheduledGains>> {
        match &self.inner.gains {
            DesignGains::Fixed(_) => None,
            DesignGains::Scheduled { gains, .. } => Some(gains),
        }
    }

    /// The gains in use at `speed_mps` \[m/s\]: the one set of a fixed design whatever the
    /// speed, or the design point nearest to it ([`ScheduledGains::gains_for_speed`]:
    /// the first point for a non-finite or negative speed) — e.g. for
    /// [`EstimatorGains::convergence_period_s`] or the design model.
    #[must_use]
    pub fn gains_for_speed(&self, speed_mps: f64) -> &Arc<EstimatorGains> {
        match &self.inner.gains {
            DesignGains::Fixed(g) => g,
            DesignGains::Scheduled { gains, .. } => gains.gains_for_speed(speed_mps),
        }
    }
}

/// The per-sample causal filter of an [`EstimatorDesign`]: one static design or gains
/// switched by speed, behind one `update`. Cheap to create; `Send + Sync`; no allocation
/// per sample.
#[derive(Debug, Clone)]
pub struct CreepForceFilter {
    kind: FilterKind,
}

#[derive(Debug, Clone)]
enum FilterKind {
    Fixed(Estimator),
    Scheduled(ScheduledEstimator),
}

impl CreepForceFilter {
    /// Processes one sample (14 sensors in CSV column order) at speed `speed_mps` \[m/s\]
    /// and returns its estimate: [`Estimator::update`] for a fixed design (the speed is
    /// ignored, NaN allowed), [`ScheduledEstimator::update_at_speed`] for a scheduled one.
    /// No allocation.
    pub fn update(&mut self, sensors: &[f64; N_SENSORS], speed_mps: f64) -> Estimate {
        match &mut self.kind {
            FilterKind::Fixed(e) => e.update(sensors),
            FilterKind::Scheduled(e) => e.update_at_speed(sensors, speed_mps),
        }
    }

    /// True for a filter of a scheduled design.
    #[must_use]
    pub fn is_scheduled(&self) -> bool {
        matches!(self.kind, FilterKind::Scheduled(_))
    }

    /// The design speed in use \[m/s\]; `None` for a fixed design.
    #[must_use]
    pub fn active_design_speed_mps(&self) -> Option<f64> {
        match &self.kind {
            FilterKind::Fixed(_) => None,
            FilterKind::Scheduled(e) => Some(e.active_design_speed_mps()),
        }
    }

    /// The running static-gain filter (for a scheduled design, that of the current design
    /// point): state, gains, bias estimates, sample counters.
    #[must_use]
    pub fn estimator(&self) -> &Estimator {
        match &self.kind {
            FilterKind::Fixed(e) => e,
            FilterKind::Scheduled(e) => e.filter(),
        }
    }

    /// Samples whose measurement update was skipped (a NaN/inf enabled sensor).
    #[must_use]
    pub fn skipped_updates(&self) -> u64 {
        self.estimator().skipped_updates()
    }

    /// Back to the zero state (and zero counters), keeping the design point.
    pub fn reset(&mut self) {
        match &mut self.kind {
            FilterKind::Fixed(e) => e.reset(),
            FilterKind::Scheduled(e) => e.reset(),
        }
    }

    /// [`Estimator::initialise_at_rest`] on the running filter (a scheduled design's
    /// points share their states, so the state carries over).
    ///
    /// # Errors
    ///
    /// As [`Estimator::initialise_at_rest`].
    pub fn initialise_at_rest(&mut self, mean: &[f64; N_SENSORS]) -> Result<(), EstimatorError> {
        match &mut self.kind {
            FilterKind::Fixed(e) => e.initialise_at_rest(mean),
            FilterKind::Scheduled(e) => e.initialise_at_rest(mean),
        }
    }
}

/// The fixed-lag smoother of an [`EstimatorDesign`]: a [`FixedLagSmoother`] or a
/// [`ScheduledSmoother`] behind one `push` / `finish`. No allocation per sample.
#[derive(Debug, Clone)]
pub struct CreepForceSmoother {
    kind: SmootherKind,
}

#[derive(Debug, Clone)]
enum SmootherKind {
    Fixed(FixedLagSmoother),
    Scheduled(ScheduledSmoother),
}

impl CreepForceSmoother {
    /// Processes one sample at speed `speed_mps` \[m/s\] (ignored by a fixed design);
    /// returns the smoothed estimate of the sample [`CreepForceSmoother::lag`] samples
    /// earlier once that many have been seen (`None` before). No allocation.
    pub fn push(&mut self, sensors: &[f64; N_SENSORS], speed_mps: f64) -> Option<Estimate> {
        match &mut self.kind {
            SmootherKind::Fixed(s) => s.push(sensors),
            SmootherKind::Scheduled(s) => s.push_at_speed(sensors, speed_mps),
        }
    }

    /// Ends a stream: hands `sink` the [`CreepForceSmoother::pending`] estimates, oldest
    /// first, each smoothed with the future that exists ([`FixedLagSmoother::finish`],
    /// [`ScheduledSmoother::finish`]); the filter states are kept.
    pub fn finish(&mut self, sink: impl FnMut(Estimate)) {
        match &mut self.kind {
            SmootherKind::Fixed(s) => s.finish(sink),
            SmootherKind::Scheduled(s) => s.finish(sink),
        }
    }

    /// The lag \[samples\].
    #[must_use]
    pub fn lag(&self) -> usize {
        match &self.kind {
            SmootherKind::Fixed(s) => s.lag(),
            SmootherKind::Scheduled(s) => s.lag(),
        }
    }

    /// Samples pushed whose estimate has not been returned yet (at most the lag).
    #[must_use]
    pub fn pending(&self) -> usize {
        match &self.kind {
            SmootherKind::Fixed(s) => s.pending(),
            SmootherKind::Scheduled(s) => s.pending(),
        }
    }

    /// True for a smoother of a scheduled design.
    #[must_use]
    pub fn is_scheduled(&self) -> bool {
        matches!(self.kind, SmootherKind::Scheduled(_))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::sync::OnceLock;

    fn tuning() -> EstimatorTuning {
        EstimatorTuning::bundled_default().unwrap()
    }

    /// The designs under test and independently built reference gains, computed once
    /// for all tests (the scheduled ones hold one set of gains per design point).
    fn fixed_design() -> &'static EstimatorDesign {
        static D: OnceLock<EstimatorDesign> = OnceLock::new();
        D.get_or_init(|| {
            EstimatorDesign::new(
                &Vehicle::mk3(),
                &tuning(),
                &SensorLayout::default(),
                PriorChoice::Fixed,
            )
            .unwrap()
        })
    }

    fn bundled_design() -> &'static EstimatorDesign {
        static D: OnceLock<EstimatorDesign> = OnceLock::new();
        D.get_or_init(|| {
            EstimatorDesign::new(
                &Vehicle::mk3(),
                &tuning(),
                &SensorLayout::default(),
                PriorChoice::Bundled,
            )
            .unwrap()
        })
    }

    fn reference_gains() -> &'static Arc<EstimatorGains> {
        static G: OnceLock<Arc<EstimatorGains>> = OnceLock::new();
        G.get_or_init(|| {
            Arc::new(
                EstimatorGains::new(&Vehicle::mk3(), &tuning(), &SensorLayout::default()).unwrap(),
            )
        })
    }

    fn reference_scheduled_gains() -> &'static Arc<ScheduledGains> {
        static G: OnceLock<Arc<ScheduledGains>> = OnceLock::new();
        G.get_or_init(|| {
            Arc::new(
                ScheduledGains::new(
                    &Vehicle::mk3(),
                    &tuning(),
                    &SensorLayout::default(),
                    &SpeedSchedule::bundled_default().unwrap(),
                )
                .unwrap(),
            )
        })
    }

    /// Seeded sensor rows of plausible size (0.1 m/s², 0.01 rad/s), one with a gap.
    fn rows(seed: u64, n: usize) -> Vec<[f64; N_SENSORS]> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut r: Vec<[f64; N_SENSORS]> = (0..n)
            .map(|_| {
                std::array::from_fn(|k| {
                    let s = if crate::design::is_gyro(k) { 0.01 } else { 0.1 };
                    s * rng.random_range(-1.0..1.0)
                })
            })
            .collect();
        r[n / 3][2] = f64::NAN;
        r
    }

    /// A speed profile crossing several design points (20 → 50 → 25 m/s), with a
    /// non-finite speed in the middle (keeps the current point).
    fn speeds(n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| match i * 4 / n {
                0 => 29.0,
                1 => 48.0,
                2 if i % 7 == 0 => f64::NAN,
                2 => 21.0,
                _ => 36.0,
            })
            .collect()
    }

    fn bits(e: &Estimate) -> [u64; 8] {
        e.channels().map(f64::to_bits)
    }

    fn assert_identical(got: &[Estimate], want: &[Estimate]) {
        assert_eq!(got.len(), want.len());
        for (k, (g, w)) in got.iter().zip(want).enumerate() {
            assert_eq!(bits(g), bits(w), "sample {k}: {g:?} vs {w:?}");
        }
    }

    #[test]
    fn fixed_filter_matches_estimator() {
        let d = fixed_design();
        assert!(!d.is_scheduled());
        assert!(d.schedule().is_none() && d.scheduled_gains().is_none());
        assert_eq!(d.sample_rate_hz(), 200.0);
        assert_eq!(d.sample_interval_s(), 1.0 / 200.0);
        let (rows, speeds) = (rows(11, 200), speeds(200));
        let mut f = d.filter();
        assert!(!f.is_scheduled() && f.active_design_speed_mps().is_none());
        let got: Vec<Estimate> = rows
            .iter()
            .zip(&speeds)
            .map(|(r, &v)| f.update(r, v))
            .collect();
        let mut reference = Estimator::new(reference_gains().clone());
        let want: Vec<Estimate> = rows.iter().map(|r| reference.update(r)).collect();
        assert_identical(&got, &want);
        assert_eq!(f.skipped_updates(), 1);
        assert_eq!(f.estimator().state(), reference.state());
        f.reset();
        assert_eq!(f.skipped_updates(), 0);
    }

    #[test]
    fn bundled_filter_matches_scheduled_estimator() {
        let d = bundled_design();
        assert!(d.is_scheduled());
        assert_eq!(
            d.schedule(),
            Some(&SpeedSchedule::bundled_default().unwrap())
        );
        assert_eq!(
            d.design_speeds_mps().unwrap(),
            reference_scheduled_gains().design_speeds_mps()
        );
        let (rows, speeds) = (rows(12, 200), speeds(200));
        let mut f = d.filter();
        assert!(f.is_scheduled());
        let mut reference = ScheduledEstimator::new(reference_scheduled_gains().clone());
        let mut used = Vec::new();
        for (r, &v) in rows.iter().zip(&speeds) {
            let got = f.update(r, v);
            let want = reference.update_at_speed(r, v);
            assert_eq!(bits(&got), bits(&want), "speed {v}");
            used.push(f.active_design_speed_mps().unwrap());
        }
        used.dedup();
        assert_eq!(
            used,
            [30.0, 50.0, 20.0, 40.0],
            "the profile switches design points"
        );
        assert!(std::ptr::eq(
            d.gains_for_speed(48.0).as_ref(),
            d.scheduled_gains().unwrap().gains()[4].as_ref()
        ));
    }

    #[test]
    fn smoothers_match_plain_and_scheduled_smoothers() {
        let lag = 6;
        let (rows, speeds) = (rows(13, 120), speeds(120));
        let run = |s: &mut CreepForceSmoother| {
            let mut out: Vec<Estimate> = rows
                .iter()
                .zip(&speeds)
                .filter_map(|(r, &v)| s.push(r, v))
                .collect();
            assert_eq!(s.pending(), lag);
            s.finish(|e| out.push(e));
            assert_eq!(s.pending(), 0);
            out
        };

        let mut s = fixed_design().smoother(lag).unwrap();
        assert!(!s.is_scheduled());
        assert_eq!(s.lag(), lag);
        let mut reference = FixedLagSmoother::new(reference_gains().clone(), lag).unwrap();
        let mut want: Vec<Estimate> = rows.iter().filter_map(|r| reference.push(r)).collect();
        reference.finish(|e| want.push(e));
        let got = run(&mut s);
        assert_eq!(got.len(), rows.len());
        assert_identical(&got, &want);

        let mut s = bundled_design().smoother(lag).unwrap();
        assert!(s.is_scheduled());
        assert_eq!(s.lag(), lag);
        let mut reference =
            ScheduledSmoother::new(reference_scheduled_gains().clone(), lag).unwrap();
        let mut want: Vec<Estimate> = rows
            .iter()
            .zip(&speeds)
            .filter_map(|(r, &v)| reference.push_at_speed(r, v))
            .collect();
        reference.finish(|e| want.push(e));
        let got = run(&mut s);
        assert_eq!(got.len(), rows.len());
        assert_identical(&got, &want);
    }

    /// The command line's rule as it stood (`schedule_choice` of adhesion-cli, the schedule
    /// file standing for its path): `None` = a fixed prior, `Some(None)` = the bundled
    /// schedule, `Some(Some(s))` = schedule `s`.
    fn cli_rule(
        custom_tuning: bool,
        schedule: Option<Option<SpeedSchedule>>,
        fixed: bool,
        have_speed: bool,
    ) -> Option<Option<SpeedSchedule>> {
        if fixed {
            return None;
        }
        if let Some(s) = schedule {
            return Some(s);
        }
        if custom_tuning || !have_speed {
            return None;
        }
        Some(None)
    }

    #[test]
    fn prior_rule_table() {
        use PriorChoice::{Bundled, Fixed, Schedule};
        let mut custom = SpeedSchedule::bundled_default().unwrap();
        custom.point.truncate(2);
        // The rows of the module docs' table.
        for (tuning, speed) in [(false, false), (false, true), (true, false), (true, true)] {
            assert_eq!(PriorChoice::resolve(Some(Fixed), tuning, speed), Fixed);
            assert_eq!(PriorChoice::resolve(Some(Bundled), tuning, speed), Bundled);
            assert_eq!(
                PriorChoice::resolve(Some(Schedule(custom.clone())), tuning, speed),
                Schedule(custom.clone())
            );
        }
        assert_eq!(PriorChoice::resolve(None, true, true), Fixed);
        assert_eq!(PriorChoice::resolve(None, true, false), Fixed);
        assert_eq!(PriorChoice::resolve(None, false, false), Fixed);
        assert_eq!(PriorChoice::resolve(None, false, true), Bundled);
        assert!(!Fixed.is_scheduled() && Bundled.is_scheduled());
        assert!(Schedule(custom.clone()).is_scheduled());

        // Every combination of the command-line flags, mapped as documented (fixed first),
        // gives what the old rule gave.
        for fixed in [false, true] {
            for schedule in [None, Some(None), Some(Some(custom.clone()))] {
                for custom_tuning in [false, true] {
                    for have_speed in [false, true] {
                        let requested = if fixed {
                            Some(Fixed)
                        } else {
                            schedule.clone().map(|s| s.map_or(Bundled, Schedule))
                        };
                        let new = PriorChoice::resolve(requested, custom_tuning, have_speed);
                        let old = match cli_rule(custom_tuning, schedule.clone(), fixed, have_speed)
                        {
                            None => Fixed,
                            Some(None) => Bundled,
                            Some(Some(s)) => Schedule(s),
                        };
                        assert_eq!(
                            new,
                            old,
                            "fixed {fixed}, schedule {:?}, custom tuning {custom_tuning}, speed {have_speed}",
                            schedule.as_ref().map(Option::is_some)
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn invalid_lag_schedule_and_tuning_are_refused() {
        for lag in [0, 10_001] {
            for d in [fixed_design(), bundled_design()] {
                assert!(matches!(
                    d.smoother(lag),
                    Err(EstimatorError::InvalidOption {
                        name: "lag_samples",
                        ..
                    })
                ));
            }
        }
        let vehicle = Vehicle::mk3();
        let layout = SensorLayout::default();
        let mut empty = SpeedSchedule::bundled_default().unwrap();
        empty.point.clear();
        let e = EstimatorDesign::new(&vehicle, &tuning(), &layout, PriorChoice::Schedule(empty))
            .unwrap_err();
        assert!(matches!(
            e,
            EstimatorError::InvalidTuning { field: "point", .. }
        ));
        let mut bad = tuning();
        bad.sample_rate_hz = 1.0;
        for prior in [PriorChoice::Fixed, PriorChoice::Bundled] {
            let e = EstimatorDesign::new(&vehicle, &bad, &layout, prior).unwrap_err();
            assert!(matches!(e, EstimatorError::InvalidTuning { .. }), "{e:?}");
        }
    }

    #[test]
    fn shared_and_send_sync() {
        fn check<T: Send + Sync + Clone>() {}
        check::<EstimatorDesign>();
        check::<CreepForceFilter>();
        check::<CreepForceSmoother>();
        let d = fixed_design();
        let c = d.clone();
        assert!(Arc::ptr_eq(&c.inner, &d.inner));
        assert!(Arc::ptr_eq(
            c.fixed_gains().unwrap(),
            d.gains_for_speed(f64::NAN)
        ));
    }
}
