//! Per-sensor error model of the inertial sensors (issue #20).
//!
//! Each of the 14 sensors of the default layout (a lateral accelerometer and a yaw-rate
//! gyro at each of 7 *sites*: wheelsets 1–4, bogies 1–2, body) has its own errors. The
//! reading of sensor k at sample t_j is
//!
//! ```text
//! y = Q( (1 + s_k)·u + sin(m_k1)·c_1 + sin(m_k2)·c_2 + b_k(t_j) + σ_k·w_j )
//! b_k(t) = o_k + r_k(t) + g_k(t) + A_k·sin(2π t / P_k + φ_k)
//! ```
//!
//! | symbol | what | unit |
//! |---|---|---|
//! | u | true value (lateral acceleration, or yaw rate) | m/s², rad/s |
//! | s_k | scale-factor error | – |
//! | m_k1, m_k2 | misalignment of the sense axis towards the two cross axes | rad |
//! | c_1, c_2 | cross-axis inputs ([`CrossAxisMotion`]): accelerometer: longitudinal acceleration, vertical specific force; gyro: roll rate, pitch rate | m/s², rad/s |
//! | o_k | constant offset (the scenario's common bias + this sensor's own) | m/s², rad/s |
//! | r_k | bias random walk, r(0) = 0, increments K·√T_s·N(0,1) | m/s², rad/s |
//! | g_k | bias instability: first-order Gauss–Markov | m/s², rad/s |
//! | A_k, P_k, φ_k | temperature-like drift: amplitude, period, phase | m/s² or rad/s, s, rad |
//! | σ_k, w_j | white noise rms per sample, N(0,1) | m/s², rad/s |
//! | Q | quantisation to the LSB (round to nearest), none when LSB = 0 | |
//!
//! Only sin(m) multiplies the cross axis (the cos(m) ≈ 1 − m²/2 loss on the sense axis is
//! part of s_k), so a misalignment m towards the vertical with c_2 = g gives exactly
//! g·sin(m): a tilted accelerometer reads a constant lateral offset.
//!
//! ## Data-sheet quantities and their discrete form (sample interval T_s = 1/f_s)
//! * **Noise density** ND (one-sided amplitude spectral density, U/√Hz): rms per sample
//!   `ND·√(f_s/2)` (the noise in the band up to the Nyquist frequency; the convention of
//!   e.g. ST's LSM6DSO data sheet DS12140 Table 2 note 10, "noise RMS related to BW =
//!   ODR/2"). It adds in quadrature to the scenario's white noise:
//!   `σ = √((noise_scale·σ_scenario)² + ND²·f_s/2)` (σ = noise_scale·σ_scenario exactly
//!   when ND = 0). An angle random walk N (IEEE Std 952 coefficient, °/√h) is the
//!   two-sided density: ND = √2·N, N\[°/s/√Hz\] = N\[°/√h\]/60.
//! * **Random walk** density K (U/√s; rate random walk for a gyro, acceleration random
//!   walk for an accelerometer): `r_{j+1} = r_j + K·√T_s·w`, so Var r(t_j) = K²·t_j
//!   exactly (tested).
//! * **Bias instability** B (the data sheets' "in-run bias stability": the floor of the
//!   Allan deviation): simulated as a first-order Gauss–Markov process of stationary rms
//!   σ_g = B / 0.6174 and correlation time τ_c, exact discretisation
//!   `g_{j+1} = φ·g_j + σ_g·√(1 − φ²)·w`, φ = e^(−T_s/τ_c), g(0) ~ N(0, σ_g²). The Allan
//!   deviation of such a process, σ²_A(τ) = (σ_g τ_c/τ)²·(2τ/τ_c − 3 + 4e^(−τ/τ_c) −
//!   e^(−2τ/τ_c)), peaks at 0.6174·σ_g at τ = 1.89·τ_c (evaluated numerically from that
//!   closed form), so the simulated Allan floor equals B at 1.89·τ_c. A Gauss–Markov process
//!   is the usual finite-state stand-in for flicker noise (it can be carried as one state
//!   per sensor by a Kalman filter).
//! * **Temperature-like drift**: a smooth seeded sinusoid A·sin(2πt/P + φ) with a period of
//!   minutes. Project choice, and why: the temperature of an enclosure follows the heat
//!   flow through a thermal low-pass, so the drift it causes (data sheets' temperature
//!   coefficient of offset × a temperature swing) is smooth and bounded, with a known
//!   largest rate 2πA/P; a Gauss–Markov process would be rough at short time scales and
//!   would duplicate the bias-instability term. The amplitude is drawn per sensor in ±range
//!   and the phase uniformly in [0, 2π).
//!
//! ## Drawn and explicit values
//! Offsets, scale factors, misalignments and drift amplitudes/phases are drawn per sensor
//! uniformly in the preset's ± ranges from the scenario seed (own ChaCha8 stream, always
//! the same number of draws in the same order), then replaced by any explicit per-sensor
//! value of the scenario. The white noise keeps the stream it always had, so that the
//! `ideal` preset reproduces earlier runs bit for bit. Streams, all from the scenario
//! seed: white noise, drawn constants, bias processes, cross-axis vibration.
//!
//! ## Cross-axis inputs
//! [`CrossAxisMotion`] carries, per site, what the two cross axes see; the simulator fills
//! it from what it knows ([`CrossAxisVibration`]): longitudinal acceleration = dV/dt of the
//! speed profile (the same at every site); vertical specific force = g plus a seeded
//! vertical vibration; roll and pitch rates = seeded vibration; plus
//! [`CrossAxisMotion::track_roll_rate_radps`], the roll rate V·dφ/ds that the track's
//! cant changes impose, zero on level track (the correct value there).
//!
//! Vibration (project choice, not measured data; the search tool found no published
//! levels per site): band-pass Gaussian noise from a second-order resonator (AR(2)
//! with poles r·e^(±iθ), θ = 2π f_0 T_s, r = e^(−ζ·2π f_0 T_s), driven by differenced
//! white noise so that its spectrum vanishes at DC, as that of the acceleration or rate
//! of a bounded motion must), scaled to the rms below;
//! its centre frequency is capped at 0.4·f_s (a sensor's anti-alias filter passes only
//! the band below Nyquist; the rms is kept, conservatively).
//!
//! | site class | vertical rms \[m/s²\] | roll-rate rms \[rad/s\] | pitch-rate rms \[rad/s\] | f_0 \[Hz\] | ζ |
//! |---|---|---|---|---|---|
//! | wheelset (axle box) | 5.0 | 0.05 | 0.02 | 30 | 0.5 |
//! | bogie frame | 1.5 | 0.02 | 0.02 | 8 | 0.4 |
//! | body | 0.3 | 0.005 | 0.005 | 1.2 | 0.3 |

use crate::error::{VehicleError, check_range};
use crate::model::GRAVITY_MPS2;
use crate::simulate::SensorReadings;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::f64::consts::PI;

/// Number of sensors of the default layout.
pub const N_SENSORS: usize = 14;
/// Number of sensor sites (each with a lateral accelerometer and a yaw-rate gyro).
pub const N_SITES: usize = 7;
/// Site names, in site order (wheelsets 1–4, bogies 1–2, body).
pub const SITE_NAMES: [&str; N_SITES] = ["ws1", "ws2", "ws3", "ws4", "bogie1", "bogie2", "body"];

/// Standard gravity used to convert data-sheet values in g, mg or µg \[m/s²\] (BIPM).
const STANDARD_G_MPS2: f64 = 9.80665;
/// Degree in radians.
const DEG: f64 = PI / 180.0;
/// Ratio of the Allan-deviation peak of a first-order Gauss–Markov process to its
/// stationary rms (from the closed form in the module documentation, evaluated
/// numerically: max over τ at τ = 1.8926·τ_c).
pub const GM_ALLAN_PEAK_RATIO: f64 = 0.6174;

/// Stream constants XOR-ed into the scenario seed (one stream per purpose).
const WHITE_STREAM: u64 = 0x5E45_0B5E_ED00_0001; // the stream white noise always used
const DRAW_STREAM: u64 = 0x5E45_0B5E_ED00_0002;
const PROCESS_STREAM: u64 = 0x5E45_0B5E_ED00_0003;
const VIBRATION_STREAM: u64 = 0x5E45_0B5E_ED00_0004;

/// Index (in `sensor_column_names` order) of the accelerometer at `site`.
pub const fn accel_index(site: usize) -> usize {
    match site {
        0..=3 => site,
        4 | 5 => site + 4,
        _ => 12,
    }
}

/// Index (in `sensor_column_names` order) of the gyro at `site`.
pub const fn gyro_index(site: usize) -> usize {
    match site {
        0..=3 => site + 4,
        4 | 5 => site + 6,
        _ => 13,
    }
}

/// Whether sensor `k` (in `sensor_column_names` order) is a gyro.
pub const fn is_gyro(k: usize) -> bool {
    matches!(k, 4..=7 | 10 | 11 | 13)
}

/// Site of sensor `k`.
pub const fn site_of(k: usize) -> usize {
    match k {
        0..=3 => k,
        4..=7 => k - 4,
        8 | 9 => k - 4,
        10 | 11 => k - 6,
        _ => 6,
    }
}

/// Site class: 0 wheelset (axle box), 1 bogie frame, 2 body.
pub const fn site_class(site: usize) -> usize {
    match site {
        0..=3 => 0,
        4 | 5 => 1,
        _ => 2,
    }
}

/// Order in which white noise is drawn: all accelerometers (sites in order), then all
/// gyros. Kept from the earlier model so that its noise stream is reproduced exactly.
const NOISE_ORDER: [usize; N_SENSORS] = [0, 1, 2, 3, 8, 9, 12, 4, 5, 6, 7, 10, 11, 13];

/// Sensor error presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SensorPreset {
    /// White noise only (the scenario's `accel_noise_mps2`, `gyro_noise_radps`) and the
    /// scenario's common bias: the model before issue #20.
    #[default]
    Ideal,
    /// A typical low-cost, uncalibrated MEMS IMU (ST LSM6DSx / TDK ICM-42688 / Bosch
    /// BMI2xx class); see [`SensorPreset::accel`] for the values and sources.
    Mems,
    /// A factory-calibrated tactical-grade MEMS IMU (Analog Devices ADIS16495 class).
    Tactical,
}

impl SensorPreset {
    /// Every preset, best sensors first.
    pub const ALL: [SensorPreset; 3] = [Self::Ideal, Self::Tactical, Self::Mems];

    /// The preset called `name` (`ideal`, `tactical`, `mems`).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// Name as written in TOML and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ideal => "ideal",
            Self::Mems => "mems",
            Self::Tactical => "tactical",
        }
    }

    /// Accelerometer errors of the preset \[m/s² units\].
    ///
    /// `mems` (sources; "retrieved" = value read through the project's search tool):
    /// * offset ±0.3 m/s² (±31 mg): issue #20's MEMS-like test level; data sheets of the
    ///   class give zero-g offsets of ±20 mg typ (LSM6DSO, ICM-42688-P; not retrieved) to
    ///   ±50 mg (MPU-6050 X/Y, as quoted by a public simulator found by the search tool).
    /// * scale factor ±2 %: issue #20's test level (sensitivity tolerances of the class
    ///   ±1–3 %; not retrieved).
    /// * misalignment ±0.02 rad: cross-axis sensitivity ±1–2 % of the class plus a
    ///   mounting error of ~0.5°; project choice (ST states that axis misalignment is not a
    ///   data-sheet value for its consumer IMUs: ST community answer on LSM6DSM, retrieved).
    /// * noise density 70 µg/√Hz (ICM-42688-P data sheet DS-000347 v1.7, features,
    ///   retrieved) → 6.9 mm/s² per sample at 200 Hz; noise scale 1.5 (issue #20's test
    ///   level; project choice: the installed level is above the chip's own).
    /// * random walk 2e-3 m/s²/√s, bias instability 1e-3 m/s² with τ_c = 100 s: project
    ///   choices (not given in consumer data sheets, see the ST answer above).
    /// * drift ±0.02 m/s² (≈ 0.2 mg/K × ±10 K), period 1200 s: project choice.
    /// * LSB 0.488 mg = 4.79e-3 m/s² (LSM6DSO at ±16 g: 8 × the 0.061 mg/LSB at ±2 g of
    ///   DS12140 Table 2 note 13, retrieved; ±16 g because axle boxes see tens of g).
    ///
    /// `tactical` (ADIS16495-1 data sheet Rev. C, features, retrieved: accelerometer
    /// in-run bias stability 3.2 µg, axis-to-package misalignment ±0.25° max):
    /// bias instability 3.2 µg = 3.14e-5 m/s² (τ_c = 100 s, project choice),
    /// misalignment ±4.4e-3 rad; offset ±0.01 m/s², scale factor ±0.1 %, random walk
    /// 1e-5 m/s²/√s, drift ±1e-3 m/s² over 1200 s: project choices for a factory-calibrated
    /// part (the data-sheet table was not retrieved); noise density 0 (not retrieved: the
    /// scenario's white noise alone); no quantisation (32-bit outputs).
    pub fn accel(self) -> ClassErrors {
        match self {
            Self::Ideal => ClassErrors::NONE,
            Self::Mems => ClassErrors {
                offset_range: 0.3,
                scale_factor_range: 0.02,
                misalignment_range_rad: 0.02,
                noise_density: 70e-6 * STANDARD_G_MPS2,
                noise_scale: 1.5,
                random_walk: 2e-3,
                bias_instability: 1e-3,
                bias_instability_time_s: 100.0,
                drift_range: 0.02,
                drift_period_s: 1200.0,
                lsb: 0.488e-3 * STANDARD_G_MPS2,
            },
            Self::Tactical => ClassErrors {
                offset_range: 0.01,
                scale_factor_range: 1e-3,
                misalignment_range_rad: 0.25 * DEG,
                noise_density: 0.0,
                noise_scale: 1.0,
                random_walk: 1e-5,
                bias_instability: 3.2e-6 * STANDARD_G_MPS2,
                bias_instability_time_s: 100.0,
                drift_range: 1e-3,
                drift_period_s: 1200.0,
                lsb: 0.0,
            },
        }
    }

    /// Gyro errors of the preset \[rad/s units\].
    ///
    /// `mems`:
    /// * offset ±1 °/s = ±17.5 mrad/s: between the ±0.5 °/s (BMI270; LSM6DSO32) and ±3 °/s
    ///   (BMI160) zero-rate offsets of the class (Bosch Sensortec community thread quoting
    ///   both data sheets, and a public LSM6DSO32 error budget; retrieved); above issue
    ///   #20's ±10 mrad/s test level.
    /// * scale factor ±2 %, misalignment ±0.02 rad: as for the accelerometer.
    /// * noise density 2.8 mdps/√Hz (ICM-42688-P DS-000347 v1.7, retrieved) → 0.49 mrad/s
    ///   per sample at 200 Hz; noise scale 1.5 (issue #20).
    /// * rate random walk 1e-4 rad/s/√s, bias instability 10 °/h = 4.8e-5 rad/s with
    ///   τ_c = 100 s: project choices.
    /// * drift ±2.6 mrad/s = 0.015 °/s/K (BMI270 offset temperature coefficient, as mapped
    ///   by ArduPilot's simulator documentation, retrieved) × ±10 K (project choice),
    ///   period 1200 s.
    /// * LSB 8.75 mdps = 1.53e-4 rad/s (LSM6DSO at ±250 dps: the 70 mdps/LSB at ±2000 dps
    ///   of DS12140 Table 2 note 16 / 8, retrieved).
    ///
    /// `tactical` (ADIS16495-1 Rev. C features, retrieved): in-run bias stability 0.8 °/h
    /// = 3.9e-6 rad/s (τ_c = 100 s, project choice), angle random walk 0.09 °/√h → noise
    /// density √2·0.09/60 °/s/√Hz = 3.7e-5 rad/s/√Hz (0.37 mrad/s per sample at 200 Hz),
    /// misalignment ±0.25° max; offset ±1e-4 rad/s, scale ±0.1 %, rate random walk 1e-6
    /// rad/s/√s, drift ±1e-5 rad/s over 1200 s: project choices; no quantisation.
    pub fn gyro(self) -> ClassErrors {
        match self {
            Self::Ideal => ClassErrors::NONE,
            Self::Mems => ClassErrors {
                offset_range: 1.0 * DEG,
                scale_factor_range: 0.02,
                misalignment_range_rad: 0.02,
                noise_density: 2.8e-3 * DEG,
                noise_scale: 1.5,
                random_walk: 1e-4,
                bias_instability: 10.0 * DEG / 3600.0,
                bias_instability_time_s: 100.0,
                drift_range: 0.015 * DEG * 10.0,
                drift_period_s: 1200.0,
                lsb: 8.75e-3 * DEG,
            },
            Self::Tactical => ClassErrors {
                offset_range: 1e-4,
                scale_factor_range: 1e-3,
                misalignment_range_rad: 0.25 * DEG,
                noise_density: std::f64::consts::SQRT_2 * 0.09 / 60.0 * DEG,
                noise_scale: 1.0,
                random_walk: 1e-6,
                bias_instability: 0.8 * DEG / 3600.0,
                bias_instability_time_s: 100.0,
                drift_range: 1e-5,
                drift_period_s: 1200.0,
                lsb: 0.0,
            },
        }
    }
}

/// The errors of one class of sensors (all accelerometers, or all gyros) as a preset
/// gives them. Unit U: m/s² for accelerometers, rad/s for gyros.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassErrors {
    /// Offsets are drawn uniformly in ±this \[U\].
    pub offset_range: f64,
    /// Scale-factor errors are drawn uniformly in ±this \[-\].
    pub scale_factor_range: f64,
    /// Each of the two misalignment angles is drawn uniformly in ±this \[rad\].
    pub misalignment_range_rad: f64,
    /// Noise density, one-sided \[U/√Hz\]; adds ND·√(f_s/2) in quadrature.
    pub noise_density: f64,
    /// Factor on the scenario's white noise \[-\].
    pub noise_scale: f64,
    /// Random-walk density K \[U/√s\].
    pub random_walk: f64,
    /// Bias instability B (Allan-deviation floor) \[U\].
    pub bias_instability: f64,
    /// Correlation time τ_c of the bias-instability Gauss–Markov process \[s\].
    pub bias_instability_time_s: f64,
    /// Drift amplitudes are drawn uniformly in ±this \[U\].
    pub drift_range: f64,
    /// Drift period \[s\].
    pub drift_period_s: f64,
    /// Quantisation step \[U\]; 0 = none.
    pub lsb: f64,
}

impl ClassErrors {
    /// No error beyond the scenario's white noise.
    pub const NONE: Self = Self {
        offset_range: 0.0,
        scale_factor_range: 0.0,
        misalignment_range_rad: 0.0,
        noise_density: 0.0,
        noise_scale: 1.0,
        random_walk: 0.0,
        bias_instability: 0.0,
        bias_instability_time_s: 100.0,
        drift_range: 0.0,
        drift_period_s: 1200.0,
        lsb: 0.0,
    };
}

/// Cross-axis vibration of one site class (see the module table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SiteVibration {
    /// Vertical acceleration rms \[m/s²\].
    pub vert_rms_mps2: f64,
    /// Roll-rate rms \[rad/s\].
    pub roll_rate_rms_radps: f64,
    /// Pitch-rate rms \[rad/s\].
    pub pitch_rate_rms_radps: f64,
    /// Centre frequency of the band \[Hz\].
    pub centre_hz: f64,
    /// Damping ratio of the band's resonator \[-\].
    pub damping: f64,
}

/// The vibration environment per site class (wheelset, bogie, body): project choice,
/// see the module documentation.
pub const VIBRATION: [SiteVibration; 3] = [
    SiteVibration {
        vert_rms_mps2: 5.0,
        roll_rate_rms_radps: 0.05,
        pitch_rate_rms_radps: 0.02,
        centre_hz: 30.0,
        damping: 0.5,
    },
    SiteVibration {
        vert_rms_mps2: 1.5,
        roll_rate_rms_radps: 0.02,
        pitch_rate_rms_radps: 0.02,
        centre_hz: 8.0,
        damping: 0.4,
    },
    SiteVibration {
        vert_rms_mps2: 0.3,
        roll_rate_rms_radps: 0.005,
        pitch_rate_rms_radps: 0.005,
        centre_hz: 1.2,
        damping: 0.3,
    },
];

/// The resolved errors of one sensor (unit U: m/s² or rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorError {
    /// Constant offset o \[U\].
    pub offset: f64,
    /// Scale-factor error s \[-\]: the sense axis reads (1 + s)·u.
    pub scale_factor_error: f64,
    /// Misalignment towards the two cross axes \[rad\]: accelerometer [longitudinal,
    /// vertical], gyro [roll, pitch].
    pub misalignment_rad: [f64; 2],
    /// White noise, rms per sample \[U\].
    pub noise_rms: f64,
    /// Random-walk density K \[U/√s\].
    pub random_walk: f64,
    /// Bias instability B \[U\] (Gauss–Markov rms B/[`GM_ALLAN_PEAK_RATIO`]).
    pub bias_instability: f64,
    /// Its correlation time τ_c \[s\].
    pub bias_instability_time_s: f64,
    /// Drift amplitude A \[U\].
    pub drift_amplitude: f64,
    /// Drift period P \[s\].
    pub drift_period_s: f64,
    /// Drift phase φ \[rad\].
    pub drift_phase_rad: f64,
    /// Quantisation step \[U\]; 0 = none.
    pub lsb: f64,
}

impl SensorError {
    /// White noise `noise_rms` only.
    pub fn white(noise_rms: f64) -> Self {
        Self {
            offset: 0.0,
            scale_factor_error: 0.0,
            misalignment_rad: [0.0; 2],
            noise_rms,
            random_walk: 0.0,
            bias_instability: 0.0,
            bias_instability_time_s: 100.0,
            drift_amplitude: 0.0,
            drift_period_s: 1200.0,
            drift_phase_rad: 0.0,
            lsb: 0.0,
        }
    }
}

/// The errors of all 14 sensors (in `sensor_column_names` order) and the vibration
/// environment: what a run applies, available as truth from
/// `Simulation::sensor_errors`.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorErrors {
    /// Per sensor.
    pub sensors: [SensorError; N_SENSORS],
    /// Cross-axis vibration per site class (wheelset, bogie, body), already scaled by the
    /// scenario's `vibration_scale`.
    pub vibration: [SiteVibration; 3],
    /// Sample rate \[Hz\].
    pub sample_rate_hz: f64,
}

impl SensorErrors {
    /// White noise only, `accel_noise` on the accelerometers and `gyro_noise` on the gyros.
    pub fn white(accel_noise_mps2: f64, gyro_noise_radps: f64, sample_rate_hz: f64) -> Self {
        Self {
            sensors: std::array::from_fn(|k| {
                SensorError::white(if is_gyro(k) {
                    gyro_noise_radps
                } else {
                    accel_noise_mps2
                })
            }),
            vibration: VIBRATION,
            sample_rate_hz,
        }
    }

    /// Resolves a (checked) sensor section: the preset, its overrides, the draws from
    /// `seed` and the explicit per-sensor values.
    pub fn resolve(
        spec: &SensorSpec,
        seed: u64,
        sample_rate_hz: f64,
    ) -> Result<Self, VehicleError> {
        spec.check()?;
        let accel = spec
            .accel
            .as_ref()
            .map_or(spec.preset.accel(), |a| a.over(spec.preset.accel()));
        let gyro = spec
            .gyro
            .as_ref()
            .map_or(spec.preset.gyro(), |g| g.over(spec.preset.gyro()));
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ DRAW_STREAM);
        let nyquist_hz = 0.5 * sample_rate_hz;
        let mut sensors = [SensorError::white(0.0); N_SENSORS];
        for (k, e) in sensors.iter_mut().enumerate() {
            let (c, base_noise, common) = if is_gyro(k) {
                (&gyro, spec.gyro_noise_radps, spec.gyro_bias_radps)
            } else {
                (&accel, spec.accel_noise_mps2, spec.accel_bias_mps2)
            };
            // Always six draws per sensor, in this order, whatever is used.
            let mut u = [0.0; 6];
            for x in &mut u {
                *x = unit_f64(&mut rng);
            }
            let sym = |range: f64, x: f64| range * (2.0 * x - 1.0);
            let scaled = c.noise_scale * base_noise;
            *e = SensorError {
                offset: if c.offset_range > 0.0 {
                    common + sym(c.offset_range, u[0])
                } else {
                    common
                },
                scale_factor_error: sym(c.scale_factor_range, u[1]),
                misalignment_rad: [
                    sym(c.misalignment_range_rad, u[2]),
                    sym(c.misalignment_range_rad, u[3]),
                ],
                noise_rms: if c.noise_density > 0.0 {
                    scaled.hypot(c.noise_density * nyquist_hz.sqrt())
                } else {
                    scaled
                },
                random_walk: c.random_walk,
                bias_instability: c.bias_instability,
                bias_instability_time_s: c.bias_instability_time_s,
                drift_amplitude: sym(c.drift_range, u[4]),
                drift_period_s: c.drift_period_s,
                drift_phase_rad: 2.0 * PI * u[5],
                lsb: c.lsb,
            };
        }
        for (name, a) in &spec.accel_each {
            let e = &mut sensors[accel_index(site_index(name).unwrap_or(0))];
            set(
                &mut e.offset,
                a.offset_mps2.map(|o| spec.accel_bias_mps2 + o),
            );
            set(&mut e.scale_factor_error, a.scale_factor_error);
            set(&mut e.misalignment_rad[0], a.misalignment_long_rad);
            set(&mut e.misalignment_rad[1], a.misalignment_vert_rad);
            set(&mut e.drift_amplitude, a.drift_amplitude_mps2);
            set(&mut e.drift_phase_rad, a.drift_phase_rad);
        }
        for (name, g) in &spec.gyro_each {
            let e = &mut sensors[gyro_index(site_index(name).unwrap_or(0))];
            set(
                &mut e.offset,
                g.offset_radps.map(|o| spec.gyro_bias_radps + o),
            );
            set(&mut e.scale_factor_error, g.scale_factor_error);
            set(&mut e.misalignment_rad[0], g.misalignment_roll_rad);
            set(&mut e.misalignment_rad[1], g.misalignment_pitch_rad);
            set(&mut e.drift_amplitude, g.drift_amplitude_radps);
            set(&mut e.drift_phase_rad, g.drift_phase_rad);
        }
        let vibration = VIBRATION.map(|v| SiteVibration {
            vert_rms_mps2: v.vert_rms_mps2 * spec.vibration_scale,
            roll_rate_rms_radps: v.roll_rate_rms_radps * spec.vibration_scale,
            pitch_rate_rms_radps: v.pitch_rate_rms_radps * spec.vibration_scale,
            ..v
        });
        Ok(Self {
            sensors,
            vibration,
            sample_rate_hz,
        })
    }

    /// Whether any sensor has a misalignment (the cross-axis inputs matter).
    pub fn any_misalignment(&self) -> bool {
        self.sensors
            .iter()
            .any(|e| e.misalignment_rad != [0.0, 0.0])
    }
}

fn set(slot: &mut f64, v: Option<f64>) {
    if let Some(v) = v {
        *slot = v;
    }
}

/// Site index of a site name (`ws1` … `ws4`, `bogie1`, `bogie2`, `body`).
pub fn site_index(name: &str) -> Option<usize> {
    SITE_NAMES.iter().position(|n| *n == name)
}

/// A uniform random number in [0, 1) from the top 53 bits.
fn unit_f64(rng: &mut ChaCha8Rng) -> f64 {
    crate::irregularity::unit_f64(rng)
}

/// Seeded standard normal numbers (Box–Muller on ChaCha8, the second value kept).
#[derive(Debug, Clone)]
struct Gauss {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl Gauss {
    fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            spare: None,
        }
    }

    fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = 1.0 - unit_f64(&mut self.rng); // (0, 1]
        let u2 = unit_f64(&mut self.rng);
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * PI * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// What the cross axes of each site see at one sample (site order: wheelsets 1–4,
/// bogies 1–2, body).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CrossAxisMotion {
    /// Longitudinal acceleration dV/dt \[m/s²\] (the same at every site).
    pub long_acc_mps2: f64,
    /// Vertical specific force \[m/s²\]: +g at rest (an upward axis reads +1 g) plus the
    /// vertical vibration acceleration.
    pub vert_specific_force_mps2: [f64; N_SITES],
    /// Roll rate from vibration \[rad/s\].
    pub roll_rate_radps: [f64; N_SITES],
    /// Pitch rate \[rad/s\].
    pub pitch_rate_radps: [f64; N_SITES],
    /// Roll rate imposed by the track's cant changes, V·dφ/ds at each site \[rad/s\]; zero
    /// on level track. The simulator fills it from the track geometry at each site
    /// (`Sample::track.cant_rate_radps`); it adds to `roll_rate_radps` on the gyros' roll
    /// cross axis.
    pub track_roll_rate_radps: [f64; N_SITES],
}

/// One band-pass Gaussian process: AR(2) with poles r·e^(±iθ) driven by the first
/// difference of white noise (a zero at DC), scaled to its stationary rms.
///
/// The zero at DC is physics: these are accelerations and angular rates of bounded
/// motions (an axle box's vertical displacement, a bogie's roll angle), whose spectra
/// vanish at zero frequency. A plain AR(2) resonator has a flat spectrum below its centre
/// frequency: with ζ = 0.5 at 30 Hz it put an axle box's 5 m/s² of vertical vibration,
/// through a 1 % misalignment, into the 1–6 Hz band of the lateral dynamics at ≈ 20× the
/// design noise density (measured before this change: IMM accuracy on wet at 30 m/s
/// 100 % → 44 % with the `mems` preset, 96 % without its vibration).
#[derive(Debug, Clone, Copy)]
struct Ar2 {
    a1: f64,
    a2: f64,
    c: f64,
    x1: f64,
    x2: f64,
    w1: f64,
}

impl Ar2 {
    /// Resonator at `f0` \[Hz\] with damping `zeta`, stationary rms `rms`, step `dt`.
    fn new(rms: f64, f0: f64, zeta: f64, dt: f64) -> Self {
        let w = 2.0 * PI * f0 * dt;
        let r = (-zeta * w).exp();
        let a1 = 2.0 * r * w.cos();
        let a2 = -r * r;
        // Stationary variance γ₀ and lag-1 autocovariance γ₁ = a1 γ₀/(1 − a2) of
        // u = a1 u₋₁ + a2 u₋₂ + e, Var e = 1; the process is x = u − u₋₁ (the same
        // recursion driven by e − e₋₁), Var x = 2(γ₀ − γ₁).
        let gamma0 = (1.0 - a2) / ((1.0 + a2) * ((1.0 - a2).powi(2) - a1 * a1));
        let var = 2.0 * gamma0 * (1.0 - a1 / (1.0 - a2));
        Self {
            a1,
            a2,
            c: rms / var.sqrt(),
            x1: 0.0,
            x2: 0.0,
            w1: 0.0,
        }
    }

    #[inline]
    fn next(&mut self, w: f64) -> f64 {
        let x = self.a1 * self.x1 + self.a2 * self.x2 + self.c * (w - self.w1);
        self.w1 = w;
        self.x2 = self.x1;
        self.x1 = x;
        x
    }
}

/// Seeded cross-axis vibration per site: vertical, roll-rate and pitch-rate processes.
#[derive(Debug, Clone)]
pub struct CrossAxisVibration {
    rng: Gauss,
    processes: [[Ar2; 3]; N_SITES],
}

impl CrossAxisVibration {
    /// Vibration of `errors.vibration` at `errors.sample_rate_hz`, seeded from the scenario
    /// seed (own stream). Starts from rest and is run in for 10 decay times of the slowest
    /// band before the first sample.
    pub fn new(errors: &SensorErrors, seed: u64) -> Self {
        let dt = 1.0 / errors.sample_rate_hz;
        let cap_hz = 0.4 * errors.sample_rate_hz;
        let processes = std::array::from_fn(|s| {
            let v = errors.vibration[site_class(s)];
            let f0 = v.centre_hz.min(cap_hz);
            [
                Ar2::new(v.vert_rms_mps2, f0, v.damping, dt),
                Ar2::new(v.roll_rate_rms_radps, f0, v.damping, dt),
                Ar2::new(v.pitch_rate_rms_radps, f0, v.damping, dt),
            ]
        });
        let mut me = Self {
            rng: Gauss::new(seed ^ VIBRATION_STREAM),
            processes,
        };
        let slowest = errors
            .vibration
            .iter()
            .map(|v| v.damping * 2.0 * PI * v.centre_hz.min(cap_hz))
            .fold(f64::INFINITY, f64::min);
        let warm = (10.0 / (slowest * dt)).ceil().min(1e6) as usize;
        for _ in 0..warm {
            me.advance();
        }
        me
    }

    fn advance(&mut self) -> [[f64; 3]; N_SITES] {
        let mut out = [[0.0; 3]; N_SITES];
        for (s, p) in self.processes.iter_mut().enumerate() {
            for (j, ar) in p.iter_mut().enumerate() {
                out[s][j] = ar.next(self.rng.normal());
            }
        }
        out
    }

    /// The next sample's cross-axis motion with longitudinal acceleration `long_acc_mps2`
    /// (track roll rate zero: the caller adds it).
    pub fn next(&mut self, long_acc_mps2: f64) -> CrossAxisMotion {
        let v = self.advance();
        CrossAxisMotion {
            long_acc_mps2,
            vert_specific_force_mps2: std::array::from_fn(|s| GRAVITY_MPS2 + v[s][0]),
            roll_rate_radps: std::array::from_fn(|s| v[s][1]),
            pitch_rate_radps: std::array::from_fn(|s| v[s][2]),
            track_roll_rate_radps: [0.0; N_SITES],
        }
    }
}

/// The slowly varying additive error of every sensor at one sample (offset + random walk
/// + bias instability + drift), for scoring bias estimates.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorBias {
    /// Accelerometers, site order \[m/s²\].
    pub accel_mps2: [f64; N_SITES],
    /// Gyros, site order \[rad/s\].
    pub gyro_radps: [f64; N_SITES],
}

/// Applies the error model sample by sample (allocation-free).
#[derive(Debug, Clone)]
pub struct SensorModel {
    errors: SensorErrors,
    white: Gauss,
    process: Gauss,
    any_process: bool,
    walk: [f64; N_SENSORS],
    walk_step: [f64; N_SENSORS],
    gm: [f64; N_SENSORS],
    gm_phi: [f64; N_SENSORS],
    gm_drive: [f64; N_SENSORS],
    sin_mis: [[f64; 2]; N_SENSORS],
}

impl SensorModel {
    /// The model of `errors`, its random streams seeded from the scenario `seed`.
    pub fn new(errors: &SensorErrors, seed: u64) -> Self {
        let dt = 1.0 / errors.sample_rate_hz;
        let mut process = Gauss::new(seed ^ PROCESS_STREAM);
        let mut gm = [0.0; N_SENSORS];
        let mut gm_phi = [0.0; N_SENSORS];
        let mut gm_drive = [0.0; N_SENSORS];
        let mut walk_step = [0.0; N_SENSORS];
        for (k, e) in errors.sensors.iter().enumerate() {
            let sigma = e.bias_instability / GM_ALLAN_PEAK_RATIO;
            let phi = (-dt / e.bias_instability_time_s).exp();
            gm_phi[k] = phi;
            gm_drive[k] = sigma * (1.0 - phi * phi).sqrt();
            gm[k] = sigma * process.normal();
            walk_step[k] = e.random_walk * dt.sqrt();
        }
        let any_process = errors
            .sensors
            .iter()
            .any(|e| e.random_walk != 0.0 || e.bias_instability != 0.0);
        Self {
            sin_mis: errors
                .sensors
                .map(|e| [e.misalignment_rad[0].sin(), e.misalignment_rad[1].sin()]),
            errors: errors.clone(),
            white: Gauss::new(seed ^ WHITE_STREAM),
            process,
            any_process,
            walk: [0.0; N_SENSORS],
            walk_step,
            gm,
            gm_phi,
            gm_drive,
        }
    }

    /// The errors applied.
    pub fn errors(&self) -> &SensorErrors {
        &self.errors
    }

    /// Turns the true values in `readings` at time `time_s` into sensor readings, given the
    /// cross-axis motion; returns the slowly varying additive error of each sensor. Then
    /// advances the bias processes by one sample.
    pub fn apply(
        &mut self,
        time_s: f64,
        readings: &mut SensorReadings,
        motion: &CrossAxisMotion,
    ) -> SensorBias {
        let mut bias = SensorBias::default();
        for &k in &NOISE_ORDER {
            let e = &self.errors.sensors[k];
            let site = site_of(k);
            let gyro = is_gyro(k);
            let v = slot(readings, k);
            if e.scale_factor_error != 0.0 {
                *v += e.scale_factor_error * *v;
            }
            let m = self.sin_mis[k];
            if m != [0.0, 0.0] {
                let (c1, c2) = if gyro {
                    (
                        motion.roll_rate_radps[site] + motion.track_roll_rate_radps[site],
                        motion.pitch_rate_radps[site],
                    )
                } else {
                    (motion.long_acc_mps2, motion.vert_specific_force_mps2[site])
                };
                *v += m[0] * c1 + m[1] * c2;
            }
            let mut slow = e.offset;
            if self.any_process {
                slow += self.walk[k] + self.gm[k];
            }
            if e.drift_amplitude != 0.0 {
                slow += e.drift_amplitude
                    * (2.0 * PI * time_s / e.drift_period_s + e.drift_phase_rad).sin();
            }
            *v += slow + e.noise_rms * self.white.normal();
            if e.lsb > 0.0 {
                *v = (*v / e.lsb).round() * e.lsb;
            }
            if gyro {
                bias.gyro_radps[site] = slow;
            } else {
                bias.accel_mps2[site] = slow;
            }
        }
        if self.any_process {
            for k in 0..N_SENSORS {
                self.walk[k] += self.walk_step[k] * self.process.normal();
                self.gm[k] = self.gm_phi[k] * self.gm[k] + self.gm_drive[k] * self.process.normal();
            }
        }
        bias
    }
}

/// The reading of sensor `k` (in `sensor_column_names` order).
fn slot(r: &mut SensorReadings, k: usize) -> &mut f64 {
    match k {
        0..=3 => &mut r.ws_acc_lat_mps2[k],
        4..=7 => &mut r.ws_yaw_rate_radps[k - 4],
        8 | 9 => &mut r.bogie_acc_lat_mps2[k - 8],
        10 | 11 => &mut r.bogie_yaw_rate_radps[k - 10],
        12 => &mut r.body_acc_lat_mps2,
        _ => &mut r.body_yaw_rate_radps,
    }
}

// ---------------------------------------------------------------------------------------
// Scenario TOML: the `[sensors]` section.

/// The `\[sensors\]` section of a scenario. Every key is optional; the defaults are the
/// model before issue #20 (white noise 0.02 m/s² and 1e-3 rad/s rms per sample, typical
/// of modest-cost MEMS sensors at 200 Hz, no other error).
///
/// | key | unit | default | range |
/// |---|---|---|---|
/// | `preset` | – | `ideal` | `ideal`, `mems`, `tactical` |
/// | `accel_noise_mps2` | m/s² rms per sample | 0.02 | [0, 10] |
/// | `gyro_noise_radps` | rad/s rms per sample | 0.001 | [0, 1] |
/// | `accel_bias_mps2` | m/s², common to all accelerometers | 0 | [−10, 10] |
/// | `gyro_bias_radps` | rad/s, common to all gyros | 0 | [−1, 1] |
/// | `vibration_scale` | – (factor on the cross-axis vibration table) | 1 | [0, 10] |
/// | `\[sensors.accel\]` | overrides of the preset's accelerometer values, [`AccelClassFile`] | | |
/// | `\[sensors.gyro\]` | overrides of the preset's gyro values, [`GyroClassFile`] | | |
/// | `\[sensors.accel_each.<site>\]` | explicit values of one accelerometer, [`AccelSiteFile`] | | site: ws1–ws4, bogie1, bogie2, body |
/// | `\[sensors.gyro_each.<site>\]` | explicit values of one gyro, [`GyroSiteFile`] | | |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Error preset.
    #[serde(default, skip_serializing_if = "is_ideal")]
    pub preset: SensorPreset,
    /// Accelerometer noise, rms per sample \[m/s²\], [0, 10] (times the preset's
    /// `noise_scale`, in quadrature with its noise density).
    #[serde(default = "default_acc_noise")]
    pub accel_noise_mps2: f64,
    /// Gyro noise, rms per sample \[rad/s\], [0, 1].
    #[serde(default = "default_gyro_noise")]
    pub gyro_noise_radps: f64,
    /// Constant accelerometer bias common to all accelerometers \[m/s²\], [-10, 10].
    #[serde(default)]
    pub accel_bias_mps2: f64,
    /// Constant gyro bias common to all gyros \[rad/s\], [-1, 1].
    #[serde(default)]
    pub gyro_bias_radps: f64,
    /// Factor on the cross-axis vibration \[-\], [0, 10].
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub vibration_scale: f64,
    /// Overrides of the preset's accelerometer values.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accel: Option<AccelClassFile>,
    /// Overrides of the preset's gyro values.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gyro: Option<GyroClassFile>,
    /// Explicit values per accelerometer, by site name.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub accel_each: BTreeMap<String, AccelSiteFile>,
    /// Explicit values per gyro, by site name.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub gyro_each: BTreeMap<String, GyroSiteFile>,
}

fn is_ideal(p: &SensorPreset) -> bool {
    *p == SensorPreset::Ideal
}
fn one() -> f64 {
    1.0
}
fn is_one(v: &f64) -> bool {
    *v == 1.0
}
fn default_acc_noise() -> f64 {
    0.02
}
fn default_gyro_noise() -> f64 {
    1e-3
}

impl Default for SensorSpec {
    fn default() -> Self {
        Self {
            preset: SensorPreset::Ideal,
            accel_noise_mps2: default_acc_noise(),
            gyro_noise_radps: default_gyro_noise(),
            accel_bias_mps2: 0.0,
            gyro_bias_radps: 0.0,
            vibration_scale: 1.0,
            accel: None,
            gyro: None,
            accel_each: BTreeMap::new(),
            gyro_each: BTreeMap::new(),
        }
    }
}

fn opt(field: &str, v: Option<f64>, lo: f64, hi: f64, open_low: bool) -> Result<(), VehicleError> {
    if let Some(v) = v {
        check_range(field, v, lo, hi, open_low)?;
    }
    Ok(())
}

/// Overrides of the preset's accelerometer values (`\[sensors.accel\]`); absent keys keep
/// the preset's value. See [`ClassErrors`] for the meaning.
///
/// | key | unit | range |
/// |---|---|---|
/// | `offset_range_mps2` | m/s² | [0, 10] |
/// | `scale_factor_range` | – | [0, 0.5] |
/// | `misalignment_range_rad` | rad | [0, 0.2] |
/// | `noise_density_mps2_rthz` | m/s²/√Hz | [0, 1] |
/// | `noise_scale` | – | [0, 10] |
/// | `random_walk_mps2_rts` | m/s²/√s | [0, 1] |
/// | `bias_instability_mps2` | m/s² | [0, 1] |
/// | `bias_instability_time_s` | s | [0.01, 1e5] |
/// | `drift_range_mps2` | m/s² | [0, 10] |
/// | `drift_period_s` | s | [1, 1e6] |
/// | `lsb_mps2` | m/s² | [0, 1] |
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct AccelClassFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset_range_mps2: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale_factor_range: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub misalignment_range_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_density_mps2_rthz: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_scale: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random_walk_mps2_rts: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_instability_mps2: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_instability_time_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drift_range_mps2: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drift_period_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lsb_mps2: Option<f64>,
}

impl AccelClassFile {
    fn check(&self) -> Result<(), VehicleError> {
        let p = "sensors.accel.";
        opt(
            &format!("{p}offset_range_mps2"),
            self.offset_range_mps2,
            0.0,
            10.0,
            false,
        )?;
        opt(
            &format!("{p}scale_factor_range"),
            self.scale_factor_range,
            0.0,
            0.5,
            false,
        )?;
        opt(
            &format!("{p}misalignment_range_rad"),
            self.misalignment_range_rad,
            0.0,
            0.2,
            false,
        )?;
        opt(
            &format!("{p}noise_density_mps2_rthz"),
            self.noise_density_mps2_rthz,
            0.0,
            1.0,
            false,
        )?;
        opt(
            &format!("{p}noise_scale"),
            self.noise_scale,
            0.0,
            10.0,
            false,
        )?;
        opt(
            &format!("{p}random_walk_mps2_rts"),
            self.random_walk_mps2_rts,
            0.0,
            1.0,
            false,
        )?;
        opt(
            &format!("{p}bias_instability_mps2"),
            self.bias_instability_mps2,
            0.0,
            1.0,
            false,
        )?;
        opt(
            &format!("{p}bias_instability_time_s"),
            self.bias_instability_time_s,
            0.01,
            1e5,
            false,
        )?;
        opt(
            &format!("{p}drift_range_mps2"),
            self.drift_range_mps2,
            0.0,
            10.0,
            false,
        )?;
        opt(
            &format!("{p}drift_period_s"),
            self.drift_period_s,
            1.0,
            1e6,
            false,
        )?;
        opt(&format!("{p}lsb_mps2"), self.lsb_mps2, 0.0, 1.0, false)
    }

    fn over(&self, c: ClassErrors) -> ClassErrors {
        ClassErrors {
            offset_range: self.offset_range_mps2.unwrap_or(c.offset_range),
            scale_factor_range: self.scale_factor_range.unwrap_or(c.scale_factor_range),
            misalignment_range_rad: self
                .misalignment_range_rad
                .unwrap_or(c.misalignment_range_rad),
            noise_density: self.noise_density_mps2_rthz.unwrap_or(c.noise_density),
            noise_scale: self.noise_scale.unwrap_or(c.noise_scale),
            random_walk: self.random_walk_mps2_rts.unwrap_or(c.random_walk),
            bias_instability: self.bias_instability_mps2.unwrap_or(c.bias_instability),
            bias_instability_time_s: self
                .bias_instability_time_s
                .unwrap_or(c.bias_instability_time_s),
            drift_range: self.drift_range_mps2.unwrap_or(c.drift_range),
            drift_period_s: self.drift_period_s.unwrap_or(c.drift_period_s),
            lsb: self.lsb_mps2.unwrap_or(c.lsb),
        }
    }
}

/// Overrides of the preset's gyro values (`\[sensors.gyro\]`), as [`AccelClassFile`] in
/// rad/s.
///
/// | key | unit | range |
/// |---|---|---|
/// | `offset_range_radps` | rad/s | [0, 1] |
/// | `scale_factor_range` | – | [0, 0.5] |
/// | `misalignment_range_rad` | rad | [0, 0.2] |
/// | `noise_density_radps_rthz` | rad/s/√Hz | [0, 0.1] |
/// | `noise_scale` | – | [0, 10] |
/// | `random_walk_radps_rts` | rad/s/√s | [0, 0.1] |
/// | `bias_instability_radps` | rad/s | [0, 0.1] |
/// | `bias_instability_time_s` | s | [0.01, 1e5] |
/// | `drift_range_radps` | rad/s | [0, 1] |
/// | `drift_period_s` | s | [1, 1e6] |
/// | `lsb_radps` | rad/s | [0, 0.1] |
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct GyroClassFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset_range_radps: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale_factor_range: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub misalignment_range_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_density_radps_rthz: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_scale: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random_walk_radps_rts: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_instability_radps: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_instability_time_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drift_range_radps: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drift_period_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lsb_radps: Option<f64>,
}

impl GyroClassFile {
    fn check(&self) -> Result<(), VehicleError> {
        let p = "sensors.gyro.";
        opt(
            &format!("{p}offset_range_radps"),
            self.offset_range_radps,
            0.0,
            1.0,
            false,
        )?;
        opt(
            &format!("{p}scale_factor_range"),
            self.scale_factor_range,
            0.0,
            0.5,
            false,
        )?;
        opt(
            &format!("{p}misalignment_range_rad"),
            self.misalignment_range_rad,
            0.0,
            0.2,
            false,
        )?;
        opt(
            &format!("{p}noise_density_radps_rthz"),
            self.noise_density_radps_rthz,
            0.0,
            0.1,
            false,
        )?;
        opt(
            &format!("{p}noise_scale"),
            self.noise_scale,
            0.0,
            10.0,
            false,
        )?;
        opt(
            &format!("{p}random_walk_radps_rts"),
            self.random_walk_radps_rts,
            0.0,
            0.1,
            false,
        )?;
        opt(
            &format!("{p}bias_instability_radps"),
            self.bias_instability_radps,
            0.0,
            0.1,
            false,
        )?;
        opt(
            &format!("{p}bias_instability_time_s"),
            self.bias_instability_time_s,
            0.01,
            1e5,
            false,
        )?;
        opt(
            &format!("{p}drift_range_radps"),
            self.drift_range_radps,
            0.0,
            1.0,
            false,
        )?;
        opt(
            &format!("{p}drift_period_s"),
            self.drift_period_s,
            1.0,
            1e6,
            false,
        )?;
        opt(&format!("{p}lsb_radps"), self.lsb_radps, 0.0, 0.1, false)
    }

    fn over(&self, c: ClassErrors) -> ClassErrors {
        ClassErrors {
            offset_range: self.offset_range_radps.unwrap_or(c.offset_range),
            scale_factor_range: self.scale_factor_range.unwrap_or(c.scale_factor_range),
            misalignment_range_rad: self
                .misalignment_range_rad
                .unwrap_or(c.misalignment_range_rad),
            noise_density: self.noise_density_radps_rthz.unwrap_or(c.noise_density),
            noise_scale: self.noise_scale.unwrap_or(c.noise_scale),
            random_walk: self.random_walk_radps_rts.unwrap_or(c.random_walk),
            bias_instability: self.bias_instability_radps.unwrap_or(c.bias_instability),
            bias_instability_time_s: self
                .bias_instability_time_s
                .unwrap_or(c.bias_instability_time_s),
            drift_range: self.drift_range_radps.unwrap_or(c.drift_range),
            drift_period_s: self.drift_period_s.unwrap_or(c.drift_period_s),
            lsb: self.lsb_radps.unwrap_or(c.lsb),
        }
    }
}

/// Explicit values of one accelerometer (`\[sensors.accel_each.<site>\]`), replacing the
/// drawn ones.
///
/// | key | unit | range |
/// |---|---|---|
/// | `offset_mps2` | m/s² (added to `accel_bias_mps2`) | [−10, 10] |
/// | `scale_factor_error` | – | [−0.5, 0.5] |
/// | `misalignment_long_rad` | rad (towards the longitudinal axis) | [−0.2, 0.2] |
/// | `misalignment_vert_rad` | rad (towards the vertical) | [−0.2, 0.2] |
/// | `drift_amplitude_mps2` | m/s² | [−10, 10] |
/// | `drift_phase_rad` | rad | [−2π, 2π] |
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct AccelSiteFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset_mps2: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale_factor_error: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub misalignment_long_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub misalignment_vert_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drift_amplitude_mps2: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drift_phase_rad: Option<f64>,
}

/// Explicit values of one gyro (`\[sensors.gyro_each.<site>\]`).
///
/// | key | unit | range |
/// |---|---|---|
/// | `offset_radps` | rad/s (added to `gyro_bias_radps`) | [−1, 1] |
/// | `scale_factor_error` | – | [−0.5, 0.5] |
/// | `misalignment_roll_rad` | rad (towards the roll axis) | [−0.2, 0.2] |
/// | `misalignment_pitch_rad` | rad (towards the pitch axis) | [−0.2, 0.2] |
/// | `drift_amplitude_radps` | rad/s | [−1, 1] |
/// | `drift_phase_rad` | rad | [−2π, 2π] |
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct GyroSiteFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset_radps: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale_factor_error: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub misalignment_roll_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub misalignment_pitch_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drift_amplitude_radps: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drift_phase_rad: Option<f64>,
}

impl SensorSpec {
    /// Validates the ranges and the site names (the error names the field and the range).
    pub fn check(&self) -> Result<(), VehicleError> {
        check_range(
            "sensors.accel_noise_mps2",
            self.accel_noise_mps2,
            0.0,
            10.0,
            false,
        )?;
        check_range(
            "sensors.gyro_noise_radps",
            self.gyro_noise_radps,
            0.0,
            1.0,
            false,
        )?;
        check_range(
            "sensors.accel_bias_mps2",
            self.accel_bias_mps2,
            -10.0,
            10.0,
            false,
        )?;
        check_range(
            "sensors.gyro_bias_radps",
            self.gyro_bias_radps,
            -1.0,
            1.0,
            false,
        )?;
        check_range(
            "sensors.vibration_scale",
            self.vibration_scale,
            0.0,
            10.0,
            false,
        )?;
        if let Some(a) = &self.accel {
            a.check()?;
        }
        if let Some(g) = &self.gyro {
            g.check()?;
        }
        let tau = 2.0 * PI;
        for (name, a) in &self.accel_each {
            let p = format!("sensors.accel_each.{name}.");
            site(&p, name)?;
            opt(
                &format!("{p}offset_mps2"),
                a.offset_mps2,
                -10.0,
                10.0,
                false,
            )?;
            opt(
                &format!("{p}scale_factor_error"),
                a.scale_factor_error,
                -0.5,
                0.5,
                false,
            )?;
            opt(
                &format!("{p}misalignment_long_rad"),
                a.misalignment_long_rad,
                -0.2,
                0.2,
                false,
            )?;
            opt(
                &format!("{p}misalignment_vert_rad"),
                a.misalignment_vert_rad,
                -0.2,
                0.2,
                false,
            )?;
            opt(
                &format!("{p}drift_amplitude_mps2"),
                a.drift_amplitude_mps2,
                -10.0,
                10.0,
                false,
            )?;
            opt(
                &format!("{p}drift_phase_rad"),
                a.drift_phase_rad,
                -tau,
                tau,
                false,
            )?;
        }
        for (name, g) in &self.gyro_each {
            let p = format!("sensors.gyro_each.{name}.");
            site(&p, name)?;
            opt(
                &format!("{p}offset_radps"),
                g.offset_radps,
                -1.0,
                1.0,
                false,
            )?;
            opt(
                &format!("{p}scale_factor_error"),
                g.scale_factor_error,
                -0.5,
                0.5,
                false,
            )?;
            opt(
                &format!("{p}misalignment_roll_rad"),
                g.misalignment_roll_rad,
                -0.2,
                0.2,
                false,
            )?;
            opt(
                &format!("{p}misalignment_pitch_rad"),
                g.misalignment_pitch_rad,
                -0.2,
                0.2,
                false,
            )?;
            opt(
                &format!("{p}drift_amplitude_radps"),
                g.drift_amplitude_radps,
                -1.0,
                1.0,
                false,
            )?;
            opt(
                &format!("{p}drift_phase_rad"),
                g.drift_phase_rad,
                -tau,
                tau,
                false,
            )?;
        }
        Ok(())
    }
}

fn site(prefix: &str, name: &str) -> Result<(), VehicleError> {
    match site_index(name) {
        Some(_) => Ok(()),
        None => Err(VehicleError::UnknownSensorSite {
            table: prefix.trim_end_matches(['.']).to_string(),
            name: name.to_string(),
        }),
    }
}
