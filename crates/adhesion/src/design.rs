//! The estimator design a chain runs. The design itself — one force prior or a speed
//! schedule, filters and smoothers handed out from gains computed once — is the
//! estimator's planner (`estimator::EstimatorDesign`, re-exported here); this module adds
//! the bundled designs the built-in scenarios use and the data's sample rate rule.

use crate::error::{Result, ResultExt as _};
use crate::vehicle::{Checked, MismatchPolicy};
pub use estimator::{CreepForceFilter, CreepForceSmoother, EstimatorDesign, PriorChoice};
use estimator::{EstimatorTuning, SensorLayout};
use vehicle_dynamics::Vehicle;

/// The bundled design for the bundled vehicle at sample interval `dt_s`: the bundled speed
/// schedule, or the one prior of the bundled tuning with `fixed_prior`, on the bundled Mk3
/// they were fitted for (so no vehicle check is needed; for any other vehicle use
/// [`EstimatorOptions::design`], which checks).
///
/// # Errors
/// A sample rate outside 10–2000 Hz; a design the estimator refuses.
pub fn bundled_design(fixed_prior: bool, dt_s: f64) -> Result<EstimatorDesign> {
    bundled_design_for(fixed_prior, dt_s, &SensorLayout::all())
}

/// As [`bundled_design`] for the sensors of `layout` ([`design_for`]).
///
/// # Errors
/// As [`bundled_design`]; an unobservable layout.
pub fn bundled_design_for(
    fixed_prior: bool,
    dt_s: f64,
    layout: &SensorLayout,
) -> Result<EstimatorDesign> {
    let prior = if fixed_prior {
        PriorChoice::Fixed
    } else {
        PriorChoice::Bundled
    };
    design_for(&Vehicle::mk3(), &bundled_tuning(dt_s)?, prior, layout)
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
    design_for(vehicle, tuning, prior, &SensorLayout::default())
}

/// As [`design`] for the sensors of `layout`. A layout with which the forces cannot be
/// estimated (the observability check of the estimator's design model) is refused with
/// the sensors that are missing and the estimator's reason.
///
/// # Errors
/// As [`design`]; an unobservable layout.
pub fn design_for(
    vehicle: &Vehicle,
    tuning: &EstimatorTuning,
    prior: PriorChoice,
    layout: &SensorLayout,
) -> Result<EstimatorDesign> {
    let what = if prior.is_scheduled() {
        "scheduled estimator gains"
    } else {
        "estimator gains"
    };
    EstimatorDesign::new(vehicle, tuning, layout, prior).map_err(|e| {
        let unobservable = matches!(
            e,
            estimator::EstimatorError::Undetectable { .. }
                | estimator::EstimatorError::ForceUnobservable { .. }
        );
        if unobservable && *layout != SensorLayout::all() {
            crate::Error::from(e).context(format!(
                "{what}: the creep forces cannot be estimated without {}",
                crate::sensor_map::absent_sensor_names(layout).join(", ")
            ))
        } else {
            crate::Error::from(e).context(what)
        }
    })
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

/// The estimator options every front end shares (`--vehicle`, `--tuning`, `--schedule
/// [FILE]`, `--fixed-prior`, `--allow-vehicle-mismatch`; the Python `Estimator`'s keyword
/// arguments).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EstimatorOptions {
    /// Vehicle TOML (default the bundled Mk3).
    pub vehicle: Option<std::path::PathBuf>,
    /// Estimator tuning TOML (default the bundled one).
    pub tuning: Option<std::path::PathBuf>,
    /// A speed schedule was asked for: `Some(None)` the bundled one, `Some(Some(p))` that
    /// TOML.
    pub schedule: Option<Option<std::path::PathBuf>>,
    /// The tuning's one force prior at every speed.
    pub fixed_prior: bool,
    /// A schedule or tuning made for another vehicle: refused, or used
    /// ([`crate::vehicle`]).
    pub mismatch: MismatchPolicy,
}

impl EstimatorOptions {
    /// The design these options choose for data at sample interval `dt_s`, with or
    /// without a speed signal (`have_speed`): the vehicle and the tuning (sample rate
    /// `1 / dt_s`) loaded through [`crate::io`], the force prior by
    /// [`PriorChoice::resolve`] (`fixed_prior` → the tuning's one prior, a schedule → that
    /// schedule, else the bundled schedule when the data have a speed and no tuning is
    /// given). The artefact that gives the prior — the schedule, or the tuning for a
    /// fixed prior — is checked against the vehicle ([`crate::vehicle`]).
    ///
    /// # Errors
    /// A file that cannot be read or is invalid; a sample rate outside 10–2000 Hz; a
    /// design the estimator refuses; a prior made for another vehicle (unless
    /// [`EstimatorOptions::mismatch`] allows it).
    pub fn design(&self, have_speed: bool, dt_s: f64) -> Result<Checked<EstimatorDesign>> {
        self.design_for(have_speed, dt_s, &crate::sensor_map::SensorSet::all())
    }

    /// As [`EstimatorOptions::design`] for the sensors of `sensors` ([`design_for`]),
    /// each sensor with its own noise where `sensors` gives it (the tuning's otherwise).
    ///
    /// # Errors
    /// As [`EstimatorOptions::design`]; an unobservable layout.
    pub fn design_for(
        &self,
        have_speed: bool,
        dt_s: f64,
        sensors: &crate::sensor_map::SensorSet,
    ) -> Result<Checked<EstimatorDesign>> {
        let v = crate::io::load_vehicle_in_use(self.vehicle.as_deref())?;
        let mut t = crate::io::load_tuning(self.tuning.as_deref(), dt_s)?;
        if let Some(p) =
            sensors.per_sensor_noise(t.sensors.accel_noise_mps2, t.sensors.gyro_noise_radps)
        {
            t.sensors.per_sensor = Some(p);
        }
        let layout = &sensors.layout();
        let requested = match (self.fixed_prior, &self.schedule) {
            (true, _) => Some(PriorChoice::Fixed),
            (false, Some(Some(p))) => Some(PriorChoice::Schedule(crate::io::load_schedule(p)?)),
            (false, Some(None)) => Some(PriorChoice::Bundled),
            (false, None) => None,
        };
        let prior = PriorChoice::resolve(requested, self.tuning.is_some(), have_speed);
        let mismatch = match &prior {
            PriorChoice::Fixed => {
                let origin = match &self.tuning {
                    Some(p) => format!("tuning file {}", p.display()),
                    None => "the bundled estimator tuning (fixtures/estimator/default.toml)".into(),
                };
                v.check_tuning(&t, &origin, self.mismatch)?
            }
            PriorChoice::Bundled => v.check_schedule(
                &estimator::SpeedSchedule::bundled_default().context("bundled speed schedule")?,
                "the bundled speed schedule (fixtures/estimator/speed_schedule.toml)",
                self.mismatch,
            )?,
            PriorChoice::Schedule(s) => {
                let origin = match &self.schedule {
                    Some(Some(p)) => format!("schedule file {}", p.display()),
                    _ => "the speed schedule".into(),
                };
                v.check_schedule(s, &origin, self.mismatch)?
            }
        };
        Ok(Checked::new(
            design_for(v.vehicle(), &t, prior, layout)?,
            mismatch,
        ))
    }

    /// The estimator these options choose, for a provenance line: `default estimator
    /// tuning` with the bundled tuning and no schedule given, else the tuning and the
    /// prior named.
    #[must_use]
    pub fn describe(&self) -> String {
        let tuning = match &self.tuning {
            Some(p) => format!("estimator tuning {}", p.display()),
            None => "default estimator tuning".into(),
        };
        match (&self.schedule, self.fixed_prior) {
            (None, false) => tuning,
            (_, true) => format!("{tuning}, its one prior"),
            (Some(None), false) => format!("{tuning}, bundled speed schedule"),
            (Some(Some(p)), false) => format!("{tuning}, speed schedule {}", p.display()),
        }
    }
}
#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// Without any gyro the body's yaw (a free integrator) is invisible: the estimator's
    /// PBH check refuses, and the message names the sensors missing before the reason.
    #[test]
    fn an_unobservable_layout_is_refused_naming_the_missing_sensors() {
        let v = Vehicle::mk3();
        let t = bundled_tuning(0.005).unwrap();
        let accs = SensorLayout::from_mask(std::array::from_fn(|k| !estimator::design::is_gyro(k)));
        let e = design_for(&v, &t, PriorChoice::Fixed, &accs).unwrap_err();
        let chain: Vec<String> = e.chain().map(|c| c.to_string()).collect();
        assert!(
            chain[0].contains("cannot be estimated without ws1_yaw_rate, ws2_yaw_rate")
                && chain[0].contains("body_yaw_rate"),
            "{chain:?}"
        );
        assert!(chain[1].contains("not detectable"), "{chain:?}");
        // Every named layout of the layout study can be designed.
        for n in crate::sensor_map::NamedLayout::NAMES {
            let l = crate::sensor_map::NamedLayout::parse(n).unwrap().layout();
            design_for(&v, &t, PriorChoice::Fixed, &l).unwrap();
        }
    }

    /// A sensor's own noise reaches the filter: the tuning's own value given per sensor
    /// is the control (bit-identical estimates), ten times it changes them.
    #[test]
    fn a_sensors_own_noise_weighs_it() {
        use crate::sensor_map::{SensorMap, SensorSet};
        let text = |nd: f64| {
            let mut m = String::from(
                "[time]\ncolumn = \"time_s\"\n[speed]\ncolumn = \"speed_mps\"\n[sensors]\n",
            );
            for (k, key) in crate::sensor_map::SENSOR_KEYS.iter().enumerate() {
                let col = &vehicle_dynamics::sensor_column_names()[k];
                if k == 4 {
                    m.push_str(&format!(
                        "{key} = {{ column = \"{col}\", noise_density = {nd} }}\n"
                    ));
                } else {
                    m.push_str(&format!("{key} = {{ column = \"{col}\" }}\n"));
                }
            }
            m
        };
        let mut headers = vec!["time_s".to_string(), "speed_mps".to_string()];
        headers.extend(vehicle_dynamics::sensor_column_names());
        // The tuning's gyro noise 1e-3 rad/s rms per sample at 200 Hz is a density of
        // 1e-3/√100 = 1e-4 rad/s/√Hz.
        let set = |nd: f64| -> SensorSet {
            SensorMap::from_toml(&text(nd), "m.toml")
                .unwrap()
                .bind(&headers, "x.csv")
                .unwrap()
                .sensor_set(0.005)
        };
        let run = |s: &SensorSet| -> Vec<f64> {
            let d = EstimatorOptions::default()
                .design_for(true, 0.005, s)
                .unwrap()
                .into_value();
            let mut f = d.filter();
            let mut out = Vec::new();
            for k in 0..400 {
                let x: [f64; 14] = std::array::from_fn(|j| ((k * 7 + j * 13) % 17) as f64 * 1e-3);
                out.extend(f.update(&x, 30.0).channels());
            }
            out
        };
        let plain = run(&SensorSet::all());
        let own = set(1e-4);
        assert!((own.noise_rms()[4].unwrap() - 1e-3).abs() < 1e-18);
        let same = run(&own);
        let max = plain
            .iter()
            .zip(&same)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let scale = plain.iter().map(|a| a.abs()).fold(0.0, f64::max);
        // The same R up to the last bit of 1e-4·√100: estimates equal to rounding.
        assert!(max <= 1e-9 * scale, "{max} vs {scale}");
        let noisy = run(&set(1e-3));
        let diff = plain
            .iter()
            .zip(&noisy)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(diff > 1e-3 * scale, "{diff} vs {scale}");
    }
}
