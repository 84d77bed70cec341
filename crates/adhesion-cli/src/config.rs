//! Arguments → library configuration, shared by the commands (ripgrep's low-args →
//! high-args step): the files the flags name are loaded here, through `adhesion::io`, so
//! that every command reads them with the same errors. No command module imports
//! another; what two commands share lives here or in the library.

use crate::args::ClassifyOptions;
use adhesion::design::{EstimatorDesign, PriorChoice};
use adhesion::{Result, io};
use fusion::{Calibration, ModeModels};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The estimator design the flags choose: the vehicle (`--vehicle`, default the bundled
/// Mk3), the tuning (`--tuning`, default the bundled one; sample rate `1 / dt_s`) and the
/// force prior (`--fixed-prior` → the tuning's one prior, `--schedule [FILE]` → that
/// schedule or the bundled one, else [`PriorChoice::resolve`]); `have_speed` says whether
/// the data carry a speed signal.
pub fn estimator_design(
    vehicle: Option<&Path>,
    tuning: Option<&Path>,
    schedule: Option<&Option<PathBuf>>,
    fixed_prior: bool,
    have_speed: bool,
    dt_s: f64,
) -> Result<EstimatorDesign> {
    let v = io::load_vehicle(vehicle)?;
    let t = io::load_tuning(tuning, dt_s)?;
    let requested = match (fixed_prior, schedule) {
        (true, _) => Some(PriorChoice::Fixed),
        (false, Some(Some(p))) => Some(PriorChoice::Schedule(io::load_schedule(p)?)),
        (false, Some(None)) => Some(PriorChoice::Bundled),
        (false, None) => None,
    };
    let prior = PriorChoice::resolve(requested, tuning.is_some(), have_speed);
    adhesion::design::design(&v, &t, prior)
}

/// The calibration (`--calibration`, default the bundled one) and, unless `--no-imm`, the
/// mode tracker's models for its classes on `vehicle` at sample interval `dt_s`.
pub fn calibration_and_modes(
    opts: &ClassifyOptions,
    vehicle: &vehicle_dynamics::Vehicle,
    dt_s: f64,
) -> Result<(Arc<Calibration>, Option<Arc<ModeModels>>)> {
    let calibration = Arc::new(io::load_calibration(opts.calibration.as_deref())?);
    let modes = if opts.no_imm {
        None
    } else {
        Some(adhesion::chain::mode_models(
            &calibration.classes,
            vehicle,
            dt_s,
        )?)
    };
    Ok((calibration, modes))
}
