//! Arguments → library configuration, shared by the commands (ripgrep's low-args →
//! high-args step): the files the flags name are loaded here, through `adhesion::io`, so
//! that every command reads them with the same errors. No command module imports
//! another; what two commands share lives here or in the library.

use crate::args::ClassifyOptions;
use adhesion::design::{EstimatorDesign, EstimatorOptions};
use adhesion::{Result, io};
use fusion::{Calibration, ModeModels};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The estimator design the flags choose (`adhesion::design::EstimatorOptions::design`):
/// the vehicle (`--vehicle`), the tuning (`--tuning`; sample rate `1 / dt_s`) and the
/// force prior (`--fixed-prior`, `--schedule [FILE]`, else [`PriorChoice::resolve`]);
/// `have_speed` says whether the data carry a speed signal.
///
/// [`PriorChoice::resolve`]: adhesion::design::PriorChoice::resolve
pub fn estimator_design(
    vehicle: Option<&Path>,
    tuning: Option<&Path>,
    schedule: Option<&Option<PathBuf>>,
    fixed_prior: bool,
    have_speed: bool,
    dt_s: f64,
    sensors: &adhesion::sensor_map::SensorSet,
) -> Result<EstimatorDesign> {
    EstimatorOptions {
        vehicle: vehicle.map(Path::to_path_buf),
        tuning: tuning.map(Path::to_path_buf),
        schedule: schedule.cloned(),
        fixed_prior,
    }
    .design_for(have_speed, dt_s, sensors)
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
