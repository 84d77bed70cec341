//! The estimator design a chain runs. The design itself — one force prior or a speed
//! schedule, filters and smoothers handed out from gains computed once — is the
//! estimator's planner (`estimator::EstimatorDesign`, re-exported here); this module adds
//! the bundled designs the built-in scenarios use and the data's sample rate rule.

use crate::error::{Result, ResultExt as _};
pub use estimator::{CreepForceFilter, CreepForceSmoother, EstimatorDesign, PriorChoice};
use estimator::{EstimatorTuning, SensorLayout};
use vehicle_dynamics::Vehicle;

/// The bundled design for the bundled vehicle at sample interval `dt_s`: the bundled speed
/// schedule, or the one prior of the bundled tuning with `fixed_prior`.
///
/// # Errors
/// A sample rate outside 10–2000 Hz; a design the estimator refuses.
pub fn bundled_design(fixed_prior: bool, dt_s: f64) -> Result<EstimatorDesign> {
    let prior = if fixed_prior {
        PriorChoice::Fixed
    } else {
        PriorChoice::Bundled
    };
    design(&Vehicle::mk3(), &bundled_tuning(dt_s)?, prior)
}

/// The design of `vehicle` with `tuning` and `prior`, for the default sensor layout.
///
/// # Errors
/// A design the estimator refuses (the error says which part).
pub fn design(
    vehicle: &Vehicle,
    tuning: &EstimatorTuning,
    prior: PriorChoice,
) -> Result<EstimatorDesign> {
    let what = if prior.is_scheduled() {
        "scheduled estimator gains"
    } else {
        "estimator gains"
    };
    EstimatorDesign::new(vehicle, tuning, &SensorLayout::default(), prior).context(what)
}

/// The bundled tuning with sample rate `1 / dt_s`.
///
/// # Errors
/// A sample rate outside 10–2000 Hz.
pub fn bundled_tuning(dt_s: f64) -> Result<EstimatorTuning> {
    let t = EstimatorTuning::bundled_default().context("bundled estimator tuning")?;
    with_sample_interval(t, dt_s)
}

/// `tuning` with the data's sample rate `1 / dt_s` (10–2000 Hz).
///
/// # Errors
/// A sample rate outside the accepted range.
pub fn with_sample_interval(mut tuning: EstimatorTuning, dt_s: f64) -> Result<EstimatorTuning> {
    let rate = 1.0 / dt_s;
    if !(10.0..=2000.0).contains(&rate) {
        crate::bail!(
            "sample rate {rate} Hz (time step {dt_s} s) is outside the accepted range [10, 2000] Hz"
        );
    }
    tuning.sample_rate_hz = rate;
    Ok(tuning)
}
