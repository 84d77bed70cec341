//! Estimator tuning: sensor noise, force prior, sample rate (TOML, validated on load).
//!
//! ```toml
//! # fixtures/estimator/default.toml (all keys optional; unknown keys are rejected)
//! sample_rate_hz = 200.0            # [10, 2000] Hz
//!
//! [sensors]                          # white noise, rms per sample at sample_rate_hz
//! accel_noise_mps2 = 0.02            # (0, 10] m/s²
//! gyro_noise_radps = 0.001           # (0, 1] rad/s
//!
//! [force_model]                      # first-order Gauss–Markov per wheelset channel
//! correlation_time_s = 0.05          # [1e-3, 10] s, forces and torques
//! force_rms_n = [300.0, 1200.0, 300.0, 1200.0]      # (0, 1e6] N, wheelsets 1–4
//! torque_rms_nm = [1000.0, 1000.0, 1000.0, 1000.0]  # (0, 1e7] N·m, wheelsets 1–4
//! ```
//!
//! # Meaning
//!
//! * Sensor noise: the sensor model (`vehicle_dynamics::SensorSpec`) adds white noise of
//!   rms σ to every sample. As a continuous-time white noise sampled at `f_s` this has
//!   intensity `R_c = σ²/f_s` (units² · s), which is what the CARE uses; the discrete
//!   filter uses the per-sample covariance `R_d = σ²` directly.
//! * Force model: each of the eight wheelset channels (lateral force `F_i`, yaw torque
//!   `M_i`) is `ḟ = −f/τ + w`, `E[w(t)w(s)] = q δ(t − s)` with `q = 2σ_f²/τ`, so that the
//!   stationary rms of the prior is `σ_f` (the `*_rms_*` values) and its correlation time
//!   is `τ`. These are the "process noise per force state": `q_i = 2σ_i²/τ`
//!   (N²/s or N²·m²/s). A pure random walk (`τ → ∞`) is not accepted: it makes static
//!   load patterns undetectable (see `docs/estimator.md`).
//!
//! Defaults: sensor noise as the default sensor model (modest-cost MEMS at 200 Hz);
//! force rms of the order of the simulated forces at 30 m/s over the four conditions
//! (leading wheelsets of each bogie ≈ 200–450 N, trailing ≈ 270–1500 N lateral,
//! 400–2000 N·m yaw), per wheelset because the trailing wheelsets carry 3–5 times the
//! lateral force of the leading ones in dry and wet; τ = 0.05 s. One
//! condition-independent compromise, chosen on seeded 30 s runs at 30 m/s (see
//! `docs/estimator.md`).

use serde::{Deserialize, Serialize};

use crate::error::EstimatorError;
use crate::prior::CoupledPrior;

/// Default sample rate \[Hz\].
pub const DEFAULT_SAMPLE_RATE_HZ: f64 = 200.0;
/// Default accelerometer noise, rms per sample \[m/s²\] (the sensor model's default).
pub const DEFAULT_ACCEL_NOISE_MPS2: f64 = 0.02;
/// Default gyro noise, rms per sample \[rad/s\] (the sensor model's default).
pub const DEFAULT_GYRO_NOISE_RADPS: f64 = 1e-3;
/// Default force correlation time \[s\].
pub const DEFAULT_CORRELATION_TIME_S: f64 = 0.05;
/// Default lateral-force prior rms per wheelset \[N\].
pub const DEFAULT_FORCE_RMS_N: [f64; 4] = [300.0, 1200.0, 300.0, 1200.0];
/// Default yaw-torque prior rms per wheelset \[N·m\].
pub const DEFAULT_TORQUE_RMS_NM: [f64; 4] = [1000.0; 4];

/// Default band-pass centre wavelength \[m\] (about Klingel's kinematic wavelength of
/// the Mk3 wheelset, 2π√(r₀l/λ) ≈ 9.5 m).
pub const DEFAULT_CENTRE_WAVELENGTH_M: f64 = 10.0;
/// Default band-pass damping ratio \[-\].
pub const DEFAULT_DAMPING_RATIO: f64 = 0.7;
/// Default design speed of the band-pass shape \[m/s\].
pub const DEFAULT_DESIGN_SPEED_MPS: f64 = 30.0;

/// The bundled default tuning file (`fixtures/estimator/default.toml`).
pub const DEFAULT_TUNING_TOML: &str = include_str!("../../../fixtures/estimator/default.toml");

/// Sensor noise section.
///
/// | Name | Unit | Default | Range |
/// |---|---|---|---|
/// | `accel_noise_mps2` | m/s² rms per sample | 0.02 | (0, 10] |
/// | `gyro_noise_radps` | rad/s rms per sample | 0.001 | (0, 1] |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct SensorNoise {
    /// Accelerometer white noise, rms per sample \[m/s²\].
    #[serde(default = "d_acc")]
    pub accel_noise_mps2: f64,
    /// Gyro white noise, rms per sample \[rad/s\].
    #[serde(default = "d_gyro")]
    pub gyro_noise_radps: f64,
}

/// Force prior section (first-order Gauss–Markov per channel).
///
/// | Name | Unit | Default | Range |
/// |---|---|---|---|
/// | `correlation_time_s` | s | 0.05 | [1e-3, 10] |
/// | `force_rms_n` | N, per wheelset 1–4 | 300, 1200, 300, 1200 | (0, 1e6] |
/// | `torque_rms_nm` | N·m, per wheelset 1–4 | 1000 each | (0, 1e7] |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct ForceModel {
    /// Correlation time τ of every force and torque state \[s\].
    #[serde(default = "d_tau")]
    pub correlation_time_s: f64,
    /// Stationary rms of the lateral-force prior, wheelsets 1–4 \[N\].
    #[serde(default = "d_force")]
    pub force_rms_n: [f64; 4],
    /// Stationary rms of the yaw-torque prior, wheelsets 1–4 \[N·m\].
    #[serde(default = "d_torque")]
    pub torque_rms_nm: [f64; 4],
    /// Spectral shape of the lateral-force prior.
    #[serde(default)]
    pub lateral_shape: ForceShape,
    /// Spectral shape of the yaw-torque prior.
    #[serde(default)]
    pub yaw_shape: ForceShape,
    /// Band-pass shape: wavelength of the centre frequency, `f₀ = V/λ₀` \[m\].
    #[serde(default = "d_wavelength")]
    pub centre_wavelength_m: f64,
    /// Band-pass shape: damping ratio ζ of the resonance \[-\].
    #[serde(default = "d_zeta")]
    pub damping_ratio: f64,
    /// Band-pass shape: the speed the gains are designed for \[m/s\].
    #[serde(default = "d_speed")]
    pub design_speed_mps: f64,
    /// Coupled prior (`[force_model.coupled]`): when given, it replaces the per-channel
    /// prior above (τ, rms and shapes are then unused; the shapes must be
    /// `gauss-markov`). See [`crate::prior`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coupled: Option<CoupledPrior>,
}

/// Spectral shape of a force prior.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum ForceShape {
    /// First-order Gauss–Markov `ḟ = −f/τ + w`, `q = 2σ²/τ`: flat below `1/(2πτ)`.
    #[default]
    GaussMarkov,
    /// Second-order band-pass around `ω₀ = 2πV/λ₀`: `f = s/(s² + 2ζω₀s + ω₀²)·w`,
    /// `q = 4ζω₀σ²` (one hidden state per channel, the integral of the force). Its
    /// spectrum rises as ω² below ω₀ and falls as ω⁻² above: the forces of a wheelset
    /// on irregular track peak near the kinematic frequency `V/L_K`. Use it on one group
    /// (lateral or yaw) at most: with no DC content in any force, the body-yaw-rate
    /// integrator gets no process noise and the CARE has no stabilising solution
    /// ([`crate::EstimatorError::HamiltonianSingular`]). Measured: it does not beat the
    /// Gauss–Markov default over the four conditions (`docs/estimator.md`).
    BandPass,
}

/// Complete estimator tuning. Build with `EstimatorTuning::default()`, from TOML with
/// [`EstimatorTuning::from_toml_str`], and check with [`EstimatorTuning::check`].
///
/// | Name | Unit | Default | Range |
/// |---|---|---|---|
/// | `sample_rate_hz` | Hz | 200 | [10, 2000] |
/// | `sensors` | – | see [`SensorNoise`] | |
/// | `force_model` | – | see [`ForceModel`] | |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct EstimatorTuning {
    /// Sample rate of the sensor stream \[Hz\].
    #[serde(default = "d_rate")]
    pub sample_rate_hz: f64,
    /// Sensor noise.
    #[serde(default)]
    pub sensors: SensorNoise,
    /// Force prior.
    #[serde(default)]
    pub force_model: ForceModel,
}

fn d_acc() -> f64 {
    DEFAULT_ACCEL_NOISE_MPS2
}
fn d_gyro() -> f64 {
    DEFAULT_GYRO_NOISE_RADPS
}
fn d_tau() -> f64 {
    DEFAULT_CORRELATION_TIME_S
}
fn d_force() -> [f64; 4] {
    DEFAULT_FORCE_RMS_N
}
fn d_torque() -> [f64; 4] {
    DEFAULT_TORQUE_RMS_NM
}
fn d_wavelength() -> f64 {
    DEFAULT_CENTRE_WAVELENGTH_M
}
fn d_zeta() -> f64 {
    DEFAULT_DAMPING_RATIO
}
fn d_speed() -> f64 {
    DEFAULT_DESIGN_SPEED_MPS
}
fn d_rate() -> f64 {
    DEFAULT_SAMPLE_RATE_HZ
}

impl Default for SensorNoise {
    fn default() -> Self {
        Self {
            accel_noise_mps2: d_acc(),
            gyro_noise_radps: d_gyro(),
        }
    }
}

impl Default for ForceModel {
    fn default() -> Self {
        Self {
            correlation_time_s: d_tau(),
            force_rms_n: d_force(),
            torque_rms_nm: d_torque(),
            lateral_shape: ForceShape::default(),
            yaw_shape: ForceShape::default(),
            centre_wavelength_m: d_wavelength(),
            damping_ratio: d_zeta(),
            design_speed_mps: d_speed(),
            coupled: None,
        }
    }
}

impl Default for EstimatorTuning {
    fn default() -> Self {
        Self {
            sample_rate_hz: d_rate(),
            sensors: SensorNoise::default(),
            force_model: ForceModel::default(),
        }
    }
}

fn range(
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    lo_open: bool,
    expected: &'static str,
) -> Result<(), EstimatorError> {
    let lo_ok = if lo_open { value > lo } else { value >= lo };
    if value.is_finite() && lo_ok && value <= hi {
        Ok(())
    } else {
        Err(EstimatorError::InvalidTuning {
            field,
            value,
            expected,
        })
    }
}

impl EstimatorTuning {
    /// Parses and validates a tuning TOML document (unknown keys rejected).
    ///
    /// # Errors
    ///
    /// [`EstimatorError::TuningToml`] for syntax, unknown keys or wrong types;
    /// [`EstimatorError::InvalidTuning`] for a value outside its range.
    pub fn from_toml_str(text: &str) -> Result<Self, EstimatorError> {
        let t: Self = toml::from_str(text).map_err(|e| EstimatorError::TuningToml {
            message: e.to_string(),
        })?;
        t.check()?;
        Ok(t)
    }

    /// The bundled default file, parsed (equal to `EstimatorTuning::default()`).
    ///
    /// # Errors
    ///
    /// Only if the bundled file were invalid (a test checks that it is not).
    pub fn bundled_default() -> Result<Self, EstimatorError> {
        Self::from_toml_str(DEFAULT_TUNING_TOML)
    }

    /// As TOML text.
    #[must_use]
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// Validates every field against the ranges in the tables above.
    ///
    /// # Errors
    ///
    /// [`EstimatorError::InvalidTuning`] naming the field, the value and the range.
    pub fn check(&self) -> Result<(), EstimatorError> {
        range(
            "sample_rate_hz",
            self.sample_rate_hz,
            10.0,
            2000.0,
            false,
            "[10, 2000] Hz",
        )?;
        range(
            "sensors.accel_noise_mps2",
            self.sensors.accel_noise_mps2,
            0.0,
            10.0,
            true,
            "(0, 10] m/s²",
        )?;
        range(
            "sensors.gyro_noise_radps",
            self.sensors.gyro_noise_radps,
            0.0,
            1.0,
            true,
            "(0, 1] rad/s",
        )?;
        let fm = &self.force_model;
        range(
            "force_model.correlation_time_s",
            fm.correlation_time_s,
            1e-3,
            10.0,
            false,
            "[1e-3, 10] s",
        )?;
        range(
            "force_model.centre_wavelength_m",
            fm.centre_wavelength_m,
            0.1,
            1000.0,
            false,
            "[0.1, 1000] m",
        )?;
        range(
            "force_model.damping_ratio",
            fm.damping_ratio,
            0.05,
            5.0,
            false,
            "[0.05, 5]",
        )?;
        range(
            "force_model.design_speed_mps",
            fm.design_speed_mps,
            2.0,
            100.0,
            false,
            "[2, 100] m/s",
        )?;
        for &v in &fm.force_rms_n {
            range("force_model.force_rms_n", v, 0.0, 1e6, true, "(0, 1e6] N")?;
        }
        for &v in &fm.torque_rms_nm {
            range(
                "force_model.torque_rms_nm",
                v,
                0.0,
                1e7,
                true,
                "(0, 1e7] N·m",
            )?;
        }
        if let Some(c) = &fm.coupled {
            if fm.lateral_shape != ForceShape::GaussMarkov
                || fm.yaw_shape != ForceShape::GaussMarkov
            {
                return Err(EstimatorError::InvalidTuning {
                    field: "force_model.coupled",
                    value: f64::NAN,
                    expected: "lateral_shape and yaw_shape = gauss-markov with a coupled prior",
                });
            }
            c.check()?;
        }
        Ok(())
    }

    /// Sample interval `1/f_s` \[s\].
    #[must_use]
    pub fn sample_interval_s(&self) -> f64 {
        1.0 / self.sample_rate_hz
    }
}
