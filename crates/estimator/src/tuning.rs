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
//!
//! [sensor_bias]                      # random-walk offset per sensor (section optional)
//! enabled = true
//! accel_walk_mps2_per_rts = 1e-3     # [1e-7, 1] m/s²/√s
//! gyro_walk_radps_per_rts = 5e-5     # [1e-9, 0.1] rad/s/√s
//! accel_common_walk_mps2_per_rts = 1.5e-2  # [0, 1] m/s²/√s, common to all accelerometers
//! accel_initial_mps2 = 0.3           # (0, 100] m/s², 1σ
//! gyro_initial_radps = 0.01          # (0, 10] rad/s, 1σ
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
use vehicle_dynamics::{Fingerprint, VehicleId};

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
/// | `per_sensor` | rms per sample in each sensor's unit, 14 values in sensor order | none (the two above) | as the two above |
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
    /// Each sensor's own white noise, rms per sample (m/s² or rad/s), in the 14-sensor
    /// order, replacing the two values above (e.g. from data sheets through a sensor
    /// map); `None`: every accelerometer has `accel_noise_mps2`, every gyro
    /// `gyro_noise_radps`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub per_sensor: Option<[f64; crate::design::N_SENSORS]>,
}

impl SensorNoise {
    /// The white-noise rms per sample of sensor `k` (0..14) \[m/s² or rad/s\].
    #[must_use]
    pub fn rms(&self, k: usize) -> f64 {
        match &self.per_sensor {
            Some(p) if k < p.len() => p[k],
            _ if crate::design::is_gyro(k) => self.gyro_noise_radps,
            _ => self.accel_noise_mps2,
        }
    }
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

/// Default accelerometer bias random-walk density \[m/s²/√s\] (project choice; see
/// [`SensorBias`] and `docs/estimator.md`, "Sensor bias states").
pub const DEFAULT_ACCEL_WALK_MPS2_PER_RTS: f64 = 1e-3;
/// Default gyro bias random-walk density \[rad/s/√s\] (project choice, as above).
pub const DEFAULT_GYRO_WALK_RADPS_PER_RTS: f64 = 5e-5;
/// Default common-mode accelerometer bias walk density \[m/s²/√s\] (project choice):
/// fifteen times the per-sensor density, so that the common accelerometer offset (the
/// direction the force prior's DC content makes weakly observable) converges with a
/// time constant of a few seconds (measured: slowest closed-loop pole −0.02 1/s
/// without it, `docs/estimator.md`).
pub const DEFAULT_ACCEL_COMMON_WALK_MPS2_PER_RTS: f64 = 1.5e-2;
/// Default initial accelerometer offset uncertainty \[m/s²\] (1σ): the uncalibrated
/// MEMS offset level of issue #20 (±0.3 m/s², i.e. ≈ ±30 mg).
pub const DEFAULT_ACCEL_INITIAL_MPS2: f64 = 0.3;
/// Default initial gyro offset uncertainty \[rad/s\] (1σ): issue #20's MEMS level
/// (±10 mrad/s ≈ ±0.6 °/s).
pub const DEFAULT_GYRO_INITIAL_RADPS: f64 = 0.01;

/// Sensor-bias section (`[sensor_bias]`): a random-walk offset `ḃ = w_b` per present
/// sensor in the design model, `E[w_b(t)w_b(s)] = ρ² δ(t − s)` with `ρ` the walk
/// density below (so the offset's standard deviation grows as `ρ√t`). One gyro, the
/// *reference gyro* (the body gyro when present, otherwise the highest-index gyro of the
/// layout), has no bias state: a bias common to every gyro is indistinguishable from
/// the body yaw rate `ψ̇_c` (both at λ = 0), so the reference gyro's offset appears in
/// `ψ̇_c` and the other gyro biases are estimated relative to it (`docs/estimator.md`).
///
/// | Name | Unit | Default | Range |
/// |---|---|---|---|
/// | `enabled` | – | true | true / false |
/// | `accel_walk_mps2_per_rts` | m/s²/√s | 1e-3 | [1e-7, 1] |
/// | `gyro_walk_radps_per_rts` | rad/s/√s | 5e-5 | [1e-9, 0.1] |
/// | `accel_common_walk_mps2_per_rts` | m/s²/√s | 1.5e-2 | [0, 1] |
/// | `accel_initial_mps2` | m/s² (1σ) | 0.3 | (0, 100] |
/// | `gyro_initial_radps` | rad/s (1σ) | 0.01 | (0, 10] |
///
/// The walk densities set the pass band: sensor content below about
/// `f_b ≈ √(ρ²/R_c)/(2π)` (`R_c = σ²/f_s` the white-noise intensity) is attributed to the
/// bias, above it to the vehicle and the forces. Defaults (project choice): the bias
/// loops' −3 dB frequency about 0.1 Hz for the accelerometers and 0.25 Hz for the gyros
/// (measured from the design model, `docs/estimator.md`), an order of magnitude below
/// the kinematic frequency at the lowest scheduled speed (≈ 2 Hz at 20 m/s), so the
/// force R² on ideal sensors drops by at most a few hundredths while offsets and slow
/// drift (bias walk, temperature, cant deficiency in curves, the steady yaw rate V/R)
/// are removed. The initial uncertainties do not change the (steady-state) gains: they
/// set the state scaling and [`crate::EstimatorGains::convergence_period_s`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct SensorBias {
    /// Whether the design model has bias states.
    #[serde(default = "d_true")]
    pub enabled: bool,
    /// Accelerometer bias random-walk density ρ_a \[m/s²/√s\].
    #[serde(default = "d_acc_walk")]
    pub accel_walk_mps2_per_rts: f64,
    /// Gyro bias random-walk density ρ_g \[rad/s/√s\].
    #[serde(default = "d_gyro_walk")]
    pub gyro_walk_radps_per_rts: f64,
    /// Common-mode accelerometer walk density ρ_c \[m/s²/√s\]: the accelerometer
    /// biases' walks are correlated, `E[w_i w_j] = ρ_a² δ_ij + ρ_c²` (a walk common to
    /// every accelerometer — a cant-deficiency or tilt change looks like one — on top of
    /// the independent ones).
    #[serde(default = "d_acc_common_walk")]
    pub accel_common_walk_mps2_per_rts: f64,
    /// Initial accelerometer offset uncertainty (1σ) \[m/s²\].
    #[serde(default = "d_acc_init")]
    pub accel_initial_mps2: f64,
    /// Initial gyro offset uncertainty (1σ) \[rad/s\].
    #[serde(default = "d_gyro_init")]
    pub gyro_initial_radps: f64,
}

impl Default for SensorBias {
    fn default() -> Self {
        Self {
            enabled: true,
            accel_walk_mps2_per_rts: d_acc_walk(),
            gyro_walk_radps_per_rts: d_gyro_walk(),
            accel_common_walk_mps2_per_rts: d_acc_common_walk(),
            accel_initial_mps2: d_acc_init(),
            gyro_initial_radps: d_gyro_init(),
        }
    }
}

impl SensorBias {
    /// No bias states (the estimator before issue #20).
    #[must_use]
    pub fn disabled() -> Self {
        Self {
            enabled: false,
            ..Self::default()
        }
    }

    /// Validates the ranges of the table above; `section` prefixes the field names.
    ///
    /// # Errors
    ///
    /// [`EstimatorError::InvalidTuning`] naming the field, the value and the range.
    pub fn check(&self) -> Result<(), EstimatorError> {
        range(
            "sensor_bias.accel_walk_mps2_per_rts",
            self.accel_walk_mps2_per_rts,
            1e-7,
            1.0,
            false,
            "[1e-7, 1] m/s²/√s",
        )?;
        range(
            "sensor_bias.gyro_walk_radps_per_rts",
            self.gyro_walk_radps_per_rts,
            1e-9,
            0.1,
            false,
            "[1e-9, 0.1] rad/s/√s",
        )?;
        range(
            "sensor_bias.accel_common_walk_mps2_per_rts",
            self.accel_common_walk_mps2_per_rts,
            0.0,
            1.0,
            false,
            "[0, 1] m/s²/√s",
        )?;
        range(
            "sensor_bias.accel_initial_mps2",
            self.accel_initial_mps2,
            0.0,
            100.0,
            true,
            "(0, 100] m/s²",
        )?;
        range(
            "sensor_bias.gyro_initial_radps",
            self.gyro_initial_radps,
            0.0,
            10.0,
            true,
            "(0, 10] rad/s",
        )
    }

    /// Walk intensity `E[w_k w_l]` of the biases of sensors `k` and `l` (units²/s):
    /// `ρ_g² δ_kl` for gyros, `ρ_a² δ_kl + ρ_c²` between accelerometers, 0 across.
    #[must_use]
    pub fn walk_intensity(&self, k: usize, l: usize) -> f64 {
        use crate::design::is_gyro;
        match (is_gyro(k), is_gyro(l)) {
            (true, true) if k == l => self.gyro_walk_radps_per_rts.powi(2),
            (false, false) => {
                let own = if k == l {
                    self.accel_walk_mps2_per_rts.powi(2)
                } else {
                    0.0
                };
                own + self.accel_common_walk_mps2_per_rts.powi(2)
            }
            _ => 0.0,
        }
    }

    /// Initial uncertainty (1σ) of sensor `k`'s offset.
    #[must_use]
    pub fn initial(&self, k: usize) -> f64 {
        if crate::design::is_gyro(k) {
            self.gyro_initial_radps
        } else {
            self.accel_initial_mps2
        }
    }
}

/// Complete estimator tuning. Build with `EstimatorTuning::default()`, from TOML with
/// [`EstimatorTuning::from_toml_str`], and check with [`EstimatorTuning::check`].
///
/// | Name | Unit | Default | Range |
/// |---|---|---|---|
/// | `sample_rate_hz` | Hz | 200 | [10, 2000] |
/// | `sensors` | – | see [`SensorNoise`] | |
/// | `force_model` | – | see [`ForceModel`] | |
/// | `sensor_bias` | – | see [`SensorBias`] | |
/// | `vehicle_name`, `vehicle_fingerprint` | – | none | both or neither: the vehicle the force prior was made for |
///
/// A tuning with a coupled prior (`[force_model.coupled]`, learned from a vehicle's
/// forces by `fit-prior`) is vehicle-specific: it records the vehicle it was fitted for
/// ([`EstimatorTuning::vehicle`]) and the toolkit refuses it for another vehicle. A
/// tuning with only the per-channel prior may record none (hand-set numbers, used with
/// any vehicle).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct EstimatorTuning {
    /// Sample rate of the sensor stream \[Hz\].
    #[serde(default = "d_rate")]
    pub sample_rate_hz: f64,
    /// Name of the vehicle the force prior was made for (with `vehicle_fingerprint`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_name: Option<String>,
    /// Fingerprint of that vehicle's parameters (16 hexadecimal digits).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_fingerprint: Option<Fingerprint>,
    /// Sensor noise.
    #[serde(default)]
    pub sensors: SensorNoise,
    /// Force prior.
    #[serde(default)]
    pub force_model: ForceModel,
    /// Sensor-bias states (absent section: the defaults, enabled).
    #[serde(default)]
    pub sensor_bias: SensorBias,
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
fn d_true() -> bool {
    true
}
fn d_acc_walk() -> f64 {
    DEFAULT_ACCEL_WALK_MPS2_PER_RTS
}
fn d_gyro_walk() -> f64 {
    DEFAULT_GYRO_WALK_RADPS_PER_RTS
}
fn d_acc_common_walk() -> f64 {
    DEFAULT_ACCEL_COMMON_WALK_MPS2_PER_RTS
}
fn d_acc_init() -> f64 {
    DEFAULT_ACCEL_INITIAL_MPS2
}
fn d_gyro_init() -> f64 {
    DEFAULT_GYRO_INITIAL_RADPS
}

impl Default for SensorNoise {
    fn default() -> Self {
        Self {
            accel_noise_mps2: d_acc(),
            gyro_noise_radps: d_gyro(),
            per_sensor: None,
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
            vehicle_name: None,
            vehicle_fingerprint: None,
            sensors: SensorNoise::default(),
            force_model: ForceModel::default(),
            sensor_bias: SensorBias::default(),
        }
    }
}

/// The vehicle of a `vehicle_name` / `vehicle_fingerprint` pair (`None` unless both).
pub(crate) fn vehicle_record(
    name: Option<&String>,
    fingerprint: Option<Fingerprint>,
) -> Option<VehicleId> {
    Some(VehicleId::new(name?.clone(), fingerprint?))
}

/// `vehicle_name` and `vehicle_fingerprint` come together.
pub(crate) fn check_vehicle_record(
    name: Option<&String>,
    fingerprint: Option<Fingerprint>,
) -> Result<(), EstimatorError> {
    match (name, fingerprint) {
        (Some(_), None) => Err(EstimatorError::IncompleteVehicleRecord {
            missing: "vehicle_fingerprint",
        }),
        (None, Some(_)) => Err(EstimatorError::IncompleteVehicleRecord {
            missing: "vehicle_name",
        }),
        _ => Ok(()),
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

    /// The vehicle the force prior was made for, when the tuning records one.
    #[must_use]
    pub fn vehicle(&self) -> Option<VehicleId> {
        vehicle_record(self.vehicle_name.as_ref(), self.vehicle_fingerprint)
    }

    /// This tuning recording `vehicle` as the one its prior was made for.
    #[must_use]
    pub fn with_vehicle(mut self, vehicle: &VehicleId) -> Self {
        self.vehicle_name = Some(vehicle.name().to_string());
        self.vehicle_fingerprint = Some(vehicle.fingerprint());
        self
    }

    /// True when the tuning belongs to one vehicle: its prior is coupled (learned from a
    /// vehicle's forces), or it records a vehicle.
    #[must_use]
    pub fn is_vehicle_specific(&self) -> bool {
        self.force_model.coupled.is_some() || self.vehicle().is_some()
    }

    /// Validates every field against the ranges in the tables above.
    ///
    /// # Errors
    ///
    /// [`EstimatorError::InvalidTuning`] naming the field, the value and the range.
    pub fn check(&self) -> Result<(), EstimatorError> {
        check_vehicle_record(self.vehicle_name.as_ref(), self.vehicle_fingerprint)?;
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
        if let Some(p) = &self.sensors.per_sensor {
            for (k, &v) in p.iter().enumerate() {
                if crate::design::is_gyro(k) {
                    range(
                        "sensors.per_sensor (a gyro)",
                        v,
                        0.0,
                        1.0,
                        true,
                        "(0, 1] rad/s",
                    )?;
                } else {
                    range(
                        "sensors.per_sensor (an accelerometer)",
                        v,
                        0.0,
                        10.0,
                        true,
                        "(0, 10] m/s²",
                    )?;
                }
            }
        }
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
        self.sensor_bias.check()
    }

    /// Sample interval `1/f_s` \[s\].
    #[must_use]
    pub fn sample_interval_s(&self) -> f64 {
        1.0 / self.sample_rate_hz
    }
}
