//! Input checks a user of real data needs as much as the commands: uniform time,
//! plausible magnitudes (cheap unit checks, one comparison per cell) and a usable speed.
//! Every reader of the toolkit goes through these, so a file refused by one command is
//! refused by all, with the same message naming the file, the line and the column.
//!
//! Plausibility: an accelerometer beyond ±[`MAX_ACCEL_MPS2`] (≈ 100 g), a gyro beyond
//! ±[`MAX_GYRO_RADPS`] (≈ 2000 °/s, the widest common MEMS range) or a `speed_mps`
//! beyond ±[`MAX_SPEED_MPS`] (the toolkit's speed range; a km/h column trips it above
//! 100 km/h) is refused with the line, the column and the likely cause.

use crate::bail;
use crate::error::Result;

/// Largest accepted |accelerometer value| [m/s²] (≈ 100 g).
pub const MAX_ACCEL_MPS2: f64 = 1000.0;
/// Largest accepted |gyro value| [rad/s] (≈ 2000 °/s).
pub const MAX_GYRO_RADPS: f64 = 35.0;
/// Largest accepted |speed_mps| [m/s] (the range of `simulate --speed`).
pub const MAX_SPEED_MPS: f64 = 100.0;

/// The plausible magnitude limit of a sensor column and the likely cause of exceeding it
/// (see the module docs); `None` for a column without a limit.
pub fn magnitude_limit(column: &str) -> Option<(f64, &'static str)> {
    if column.ends_with("_mps2") {
        Some((
            MAX_ACCEL_MPS2,
            "m/s² expected: is the column in mm/s² or raw counts?",
        ))
    } else if column.ends_with("_radps") {
        Some((
            MAX_GYRO_RADPS,
            "rad/s expected: is the column in mrad/s, deg/s or raw counts?",
        ))
    } else {
        None
    }
}

/// Checks that `time` is finite, increasing and uniform within 1e-6 relative (or 1 µs),
/// and returns the sample interval. Errors name the line.
pub fn uniform_interval(name: &str, time: &[f64], lines: &[u64]) -> Result<f64> {
    uniform_interval_at(name, time, |k| format!("line {}", lines[k]))
}

/// [`uniform_interval`] with the place of sample `k` named by `at(k)` ("line 7", "row 5").
pub fn uniform_interval_at(name: &str, time: &[f64], at: impl Fn(usize) -> String) -> Result<f64> {
    if time.len() < 2 {
        bail!("{name}: needs at least 2 rows to know the sample interval");
    }
    let dt = time[1] - time[0];
    if !(dt.is_finite() && dt > 0.0) {
        bail!(
            "{name}: {}: time_s must increase (got {} after {})",
            at(1),
            time[1],
            time[0]
        );
    }
    let tol = (1e-6 * dt).max(1e-9);
    for k in 1..time.len() {
        let step = time[k] - time[k - 1];
        if !time[k].is_finite() || (step - dt).abs() > tol.max(1e-9 * time[k].abs()) {
            bail!(
                "{name}: {}: non-uniform time step {} s (the first step is {} s); the sample interval must be uniform",
                at(k),
                step,
                dt
            );
        }
    }
    Ok(dt)
}

/// The per-sample check of the 14 sensor values (in
/// [`vehicle_dynamics::sensor_column_names`] order), built once: an infinite value or one
/// beyond its plausible magnitude ([`magnitude_limit`]) is refused; NaN (a gap) passes.
#[derive(Debug, Clone)]
pub struct SensorCheck {
    names: Vec<String>,
    limits: [(f64, &'static str); 14],
}

impl Default for SensorCheck {
    fn default() -> Self {
        let names = vehicle_dynamics::sensor_column_names();
        let limits =
            std::array::from_fn(|k| magnitude_limit(&names[k]).unwrap_or((f64::INFINITY, "")));
        Self { names, limits }
    }
}

impl SensorCheck {
    /// Checks one sample; `at` names the place ("x.csv: line 7"), the error adds the
    /// column. Nothing allocated unless refused.
    ///
    /// # Errors
    /// The first value refused.
    pub fn check(&self, at: &dyn std::fmt::Display, sensors: &[f64; 14]) -> Result<()> {
        for (k, v) in sensors.iter().enumerate() {
            if v.is_infinite() {
                bail!("{at}, column '{}': infinite value", self.names[k]);
            }
            let (limit, cause) = self.limits[k];
            if v.abs() > limit {
                bail!(
                    "{at}, column '{}': {v} is beyond ±{limit} ({cause})",
                    self.names[k]
                );
            }
        }
        Ok(())
    }
}

/// Refuses a speed the indicators cannot use (1–100 m/s); `what` names the source and
/// line.
///
/// # Errors
/// The speed is not finite or outside 1 ..= 100 m/s.
pub fn check_speed(what: &str, speed_mps: f64) -> Result<()> {
    if !(speed_mps.is_finite() && (1.0..=100.0).contains(&speed_mps)) {
        bail!("{what}: speed_mps = {speed_mps} is outside 1 ..= 100 m/s (speed in km/h?)");
    }
    Ok(())
}
