//! Adhesion models for a multiple-model bank / IMM: one linear Gaussian model of the
//! whole vehicle per adhesion condition, discretised exactly, with its steady-state
//! Kalman filter.
//!
//! # What is modelled
//!
//! For a creep slope factor `s` (× Kalker; `(k_A + k_S)/2` of a Polach condition, or an
//! effective slope measured on the truth simulator) and a speed `V`:
//!
//! * **Vehicle** (28 states, absolute coordinates `x = [q; q̇]`, straight track):
//!   `vehicle_dynamics::Vehicle::linearised(s, V)`, `ẋ = A x + B d`, `d` the track
//!   alignment at each wheelset. Only the creep coefficients depend on the condition;
//!   suspension, inertia and gravitational stiffness are common to every model.
//! * **Track alignment prior** (2 states per wheelset, 8 in all): the ERRI B176 lateral
//!   alignment spectrum `S(Ω) = A_e·Ω_c²/((Ω² + Ω_r²)(Ω² + Ω_c²))` is, in time at speed
//!   `V` (`ω = VΩ`), exactly the output spectrum of two first-order lags in cascade driven
//!   by white noise: `u̇ = −VΩ_r u + w`, `ḋ = −VΩ_c d + u`, `E[w(t)w(τ)] = q δ(t − τ)`,
//!   `q = π·A_e·Ω_c²·V³` (one-sided `S` in m²/(rad/m); stationary variance
//!   `q / (2ab(a + b))`, `a = VΩ_r`, `b = VΩ_c`, equals `∫₀^∞ S dΩ`). The four
//!   wheelsets get **independent** copies of this process: the real alignment reaches
//!   the trailing wheelsets delayed by `offset/V` (up to 0.6 s at 30 m/s, ~120 samples at
//!   200 Hz), which a finite Gauss–Markov model cannot represent without a long delay
//!   chain; the independent prior is a deliberate, documented relaxation (it gives the
//!   filters more freedom to explain the data than the real track has). The prior is the
//!   **same** for every condition.
//! * **Measurements**: the sensors of a [`SensorLayout`] (default all 14, in
//!   `vehicle_dynamics::sensor_column_names()` order). An accelerometer is the
//!   acceleration row of the augmented state derivative (so it sees the alignment
//!   states through `B`), a gyro is a yaw-rate state. White noise per sample
//!   `R_d = diag(σ²)` (the simulator's sensor model). Flange contact and Polach
//!   saturation are not in the model.
//!
//! * **Sensor biases** (one per used sensor, [`ModeDesign::sensor_bias`], default on):
//!   a random walk `ḃ = w_b` (the walk densities of [`crate::SensorBias`], the same as
//!   the force estimator's) added to the sensor's reading, so that a constant or slowly
//!   drifting sensor error (offset, bias instability, temperature drift, the common
//!   steady yaw rate `V/R` and cant-deficiency acceleration of a curve) is absorbed by
//!   every condition model alike instead of deciding which model explains the data best.
//!   The bias is the same quantity in every model (same state, same prior), so the IMM's
//!   mixing of means is consistent. Unlike the force estimator's deflection-coordinate
//!   model, the absolute-coordinate vehicle here has no pole at 0 (creep and
//!   gravitational stiffness tie it to the track), so every sensor, including every
//!   gyro, can have a bias state (see "Detectability").
//!
//! State order (36 + 2m): the vehicle's 28 states (`vehicle_dynamics::model`), then for
//! wheelsets 1–4 `(u_i, d_i)` at `28 + 2i`, `29 + 2i` ([`shaping_u`], [`shaping_d`]),
//! then the bias of the `j`-th used sensor at `36 + j` ([`bias_state`]; none when
//! [`ModeDesign::sensor_bias`] is disabled), then its bias rate at `36 + m + j` (an
//! integrated random walk, [`ModeDesign::bias_rate_walk`]; none when that is (0, 0)):
//! on curved track the sensors carry the quasi-static terms `V·κ` (gyros) and
//! `V²κ·cos φ − g·sin φ` (accelerometers), linear in time through a clothoid transition
//! and constant in the curve, which a bias with a rate follows without a lag error.
//!
//! # Discretisation and filter
//!
//! `Φ = e^{A_aug Ts}` and `Q_d = ∫₀^{Ts} e^{A τ} G q Gᵀ e^{Aᵀ τ} dτ` exactly (Van Loan,
//! [`crate::discrete_process_noise`]) at the sample interval `Ts = 1/f_s`; measurement
//! `z[k] = H ξ(t_k) + v[k]`. The steady-state (prior) covariance `P`, gain `L` and
//! innovation covariance `S = H P Hᵀ + R_d` come from the filter DARE
//! ([`crate::solve_filter_dare`]), which also checks that `Φ(I − LH)` is stable.
//!
//! # Detectability
//!
//! The linearised vehicle is asymptotically stable below its critical speed for every
//! condition of the schedule (checked: [`AdhesionModel::max_real_eigenvalue`]), and the
//! alignment states are stable by construction (poles `−VΩ_r`, `−VΩ_c`), so the
//! augmented model is stable and hence detectable; the absolute lateral position is then
//! tied to the track by gravitational stiffness and creep and needs no deflection
//! coordinates. The bias states add poles at 0, each observable: at `λ = 0` the PBH
//! null vector would need `A_v x = 0` for the (stable, so nonsingular) vehicle-plus-
//! alignment part, so `x = 0`, and then the bias `b ≠ 0` is seen directly (`C ξ = b`).
//! A model that is not stable is accepted when the DARE finds a stabilising filter
//! (which proves detectability); otherwise construction fails.

use nalgebra::DMatrix;
use vehicle_dynamics::Vehicle;
use vehicle_dynamics::irregularity::{ERRI_OMEGA_C, ERRI_OMEGA_R, IrregularityLevel};
use vehicle_dynamics::model::{N_DOF, N_STATES, N_WHEELSETS};

use crate::design::{N_SENSORS, SensorLayout, is_gyro};
use crate::error::EstimatorError;
use crate::tuning::SensorBias;
use crate::{discrete_process_noise, solve_filter_dare};

/// Number of alignment-prior (shaping) states.
pub const N_SHAPING_STATES: usize = 2 * N_WHEELSETS;
/// Number of states of an adhesion model without bias states (vehicle + alignment); the
/// bias states follow ([`bias_state`]).
pub const N_MODE_STATES: usize = N_STATES + N_SHAPING_STATES;

/// Index of the bias state of the `j`-th used sensor (0-based, in layout order).
#[must_use]
pub const fn bias_state(j: usize) -> usize {
    N_MODE_STATES + j
}

/// Index of the first shaping state `u_i` of wheelset `i` (0-based).
#[must_use]
pub const fn shaping_u(i: usize) -> usize {
    N_STATES + 2 * i
}

/// Index of the alignment state `d_i` of wheelset `i` (0-based).
#[must_use]
pub const fn shaping_d(i: usize) -> usize {
    N_STATES + 2 * i + 1
}

/// Default accelerometer bias-rate walk of the mode models \[m/s²/s/√s\] (project
/// choice): for an integrated random walk seen through white noise of intensity `R`, the
/// steady-state tracking bandwidth is `ω = (ρ²/R)^¼`; with the design noise (0.02 m/s²
/// per sample at 200 Hz, `R = 2e-6 (m/s²)²·s`) ρ = 3.5e-3 gives ω ≈ 1.6 rad/s
/// (0.25 Hz): fast enough to follow the quasi-static curving terms through a transition
/// spiral of a few seconds, an order of magnitude below the kinematic band (2–5 Hz).
/// Measured (`sweep --routes straight,curved`, 4 conditions × 30, 50 m/s, seed 1, 60 s):
/// curved-route accuracy 49.7 % → 72.2 %, straight 96.6 % → 96.7 %.
pub const DEFAULT_ACCEL_BIAS_RATE_WALK_MPS3_PER_RTS: f64 = 3.5e-3;
/// Default gyro bias-rate walk of the mode models \[rad/s/s/√s\] (project choice, the
/// same 0.25 Hz bandwidth with the design gyro noise 1 mrad/s per sample:
/// `R = 5e-9 (rad/s)²·s`).
pub const DEFAULT_GYRO_BIAS_RATE_WALK_RADPS2_PER_RTS: f64 = 1.7e-4;

/// Design parameters shared by every adhesion model.
///
/// | Name | Unit | Default | Range |
/// |---|---|---|---|
/// | `sample_rate_hz` | Hz | 200 | [10, 2000] |
/// | `accel_noise_mps2` | m/s² rms per sample | 0.02 | (0, 10] |
/// | `gyro_noise_radps` | rad/s rms per sample | 0.001 | (0, 1] |
/// | `irregularity_constant_m_rad` | m·rad (ERRI `A`) | 2.119e-7 (ERRI low) | (0, 1e-4] |
/// | `per_sensor_noise` | rms per sample, 14 values in sensor order | none (the two above) | as the two above |
/// | `sensors` | – | all 14 | ≥ 1 sensor |
/// | `sensor_bias` | – | [`SensorBias::default`] (on) | see [`SensorBias`] |
/// | `bias_rate_walk` | (m/s²/s/√s, rad/s/s/√s) | (3.5e-3, 1.7e-4) | [0, 1], [0, 0.1]; (0, 0) = off |
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeDesign {
    /// Sample rate of the sensor stream \[Hz\].
    pub sample_rate_hz: f64,
    /// Accelerometer white noise, rms per sample \[m/s²\].
    pub accel_noise_mps2: f64,
    /// Gyro white noise, rms per sample \[rad/s\].
    pub gyro_noise_radps: f64,
    /// Each sensor's own white noise, rms per sample (m/s² or rad/s, the 14-sensor
    /// order), replacing the two above; `None`: those.
    pub per_sensor_noise: Option<[f64; N_SENSORS]>,
    /// ERRI B176 spectrum constant of the alignment prior \[m·rad\] (a scale factor `k`
    /// on the alignment multiplies it by `k²`).
    pub irregularity_constant_m_rad: f64,
    /// Sensors used.
    pub sensors: SensorLayout,
    /// Bias states (one random walk per used sensor when enabled; module docs).
    pub sensor_bias: SensorBias,
    /// Bias-rate walk densities `(accelerometers [m/s²/s/√s], gyros [rad/s/s/√s])`:
    /// when positive (and `sensor_bias` enabled), every bias state gets a rate state,
    /// `ḃ = r + w_b`, `ṙ = w_r` (an integrated random walk), so that a bias that changes
    /// linearly in time — the quasi-static curving terms `V·κ` and `V²κ − gφ` in a
    /// transition spiral — is followed without a lag error. `(0, 0)` = off.
    pub bias_rate_walk: (f64, f64),
}

impl Default for ModeDesign {
    fn default() -> Self {
        Self {
            sample_rate_hz: 200.0,
            accel_noise_mps2: 0.02,
            gyro_noise_radps: 1e-3,
            per_sensor_noise: None,
            irregularity_constant_m_rad: IrregularityLevel::Low.constant_m_rad(),
            sensors: SensorLayout::all(),
            sensor_bias: SensorBias::default(),
            bias_rate_walk: (
                DEFAULT_ACCEL_BIAS_RATE_WALK_MPS3_PER_RTS,
                DEFAULT_GYRO_BIAS_RATE_WALK_RADPS2_PER_RTS,
            ),
        }
    }
}

fn check_range(
    name: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    expected: &'static str,
) -> Result<(), EstimatorError> {
    if value.is_finite() && value > lo && value <= hi {
        Ok(())
    } else {
        Err(EstimatorError::InvalidOption {
            name,
            value,
            expected,
        })
    }
}

impl ModeDesign {
    /// The white-noise rms per sample of sensor `k` \[m/s² or rad/s\].
    #[must_use]
    pub fn noise_rms(&self, k: usize) -> f64 {
        match &self.per_sensor_noise {
            Some(p) if k < p.len() => p[k],
            _ if is_gyro(k) => self.gyro_noise_radps,
            _ => self.accel_noise_mps2,
        }
    }

    /// Validates the ranges of the table above.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidOption`] naming the field, or [`EstimatorError::NoSensors`].
    pub fn check(&self) -> Result<(), EstimatorError> {
        if !(self.sample_rate_hz.is_finite() && (10.0..=2000.0).contains(&self.sample_rate_hz)) {
            return Err(EstimatorError::InvalidOption {
                name: "sample_rate_hz",
                value: self.sample_rate_hz,
                expected: "[10, 2000] Hz",
            });
        }
        check_range(
            "accel_noise_mps2",
            self.accel_noise_mps2,
            0.0,
            10.0,
            "(0, 10] m/s² rms per sample",
        )?;
        check_range(
            "gyro_noise_radps",
            self.gyro_noise_radps,
            0.0,
            1.0,
            "(0, 1] rad/s rms per sample",
        )?;
        check_range(
            "irregularity_constant_m_rad",
            self.irregularity_constant_m_rad,
            0.0,
            1e-4,
            "(0, 1e-4] m·rad (ERRI low 2.119e-7, high 6.125e-7)",
        )?;
        if let Some(p) = &self.per_sensor_noise {
            for (k, &v) in p.iter().enumerate() {
                if is_gyro(k) {
                    check_range(
                        "per_sensor_noise (a gyro)",
                        v,
                        0.0,
                        1.0,
                        "(0, 1] rad/s rms per sample",
                    )?;
                } else {
                    check_range(
                        "per_sensor_noise (an accelerometer)",
                        v,
                        0.0,
                        10.0,
                        "(0, 10] m/s² rms per sample",
                    )?;
                }
            }
        }
        if self.sensors.indices().is_empty() {
            return Err(EstimatorError::NoSensors);
        }
        let (ra, rg) = self.bias_rate_walk;
        if !(ra.is_finite() && (0.0..=1.0).contains(&ra)) {
            return Err(EstimatorError::InvalidOption {
                name: "bias_rate_walk (accelerometers)",
                value: ra,
                expected: "[0, 1] m/s²/s/√s",
            });
        }
        if !(rg.is_finite() && (0.0..=0.1).contains(&rg)) {
            return Err(EstimatorError::InvalidOption {
                name: "bias_rate_walk (gyros)",
                value: rg,
                expected: "[0, 0.1] rad/s/s/√s",
            });
        }
        self.sensor_bias.check()
    }

    /// Sample interval \[s\].
    #[must_use]
    pub fn sample_interval_s(&self) -> f64 {
        1.0 / self.sample_rate_hz
    }
}

/// Poles `(a, b) = (VΩ_r, VΩ_c)` \[1/s\] and white-noise intensity `q = π·A_e·Ω_c²·V³`
/// \[m²/s³\] of the alignment prior at speed `speed_mps`.
#[must_use]
pub fn alignment_prior(irregularity_constant_m_rad: f64, speed_mps: f64) -> (f64, f64, f64) {
    let v = speed_mps;
    (
        v * ERRI_OMEGA_R,
        v * ERRI_OMEGA_C,
        std::f64::consts::PI
            * irregularity_constant_m_rad
            * ERRI_OMEGA_C
            * ERRI_OMEGA_C
            * v.powi(3),
    )
}

/// Stationary standard deviation of the alignment prior \[m\] (`√(q/(2ab(a+b)))`,
/// independent of speed).
#[must_use]
pub fn alignment_prior_rms_m(irregularity_constant_m_rad: f64) -> f64 {
    let (a, b, q) = alignment_prior(irregularity_constant_m_rad, 1.0);
    (q / (2.0 * a * b * (a + b))).sqrt()
}

/// The continuous-time adhesion model `ξ̇ = A ξ + G w`, `z = C ξ + v`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ContinuousAdhesionModel {
    /// State matrix (n × n, n = 36 + number of bias states).
    pub a: DMatrix<f64>,
    /// Noise input (n × (4 + biases)): the `u_i` states, then the bias states.
    pub g: DMatrix<f64>,
    /// White-noise intensity (block diagonal): 4 alignment inputs \[m²/s³\], then the bias
    /// walks `ρ²` (units²/s).
    pub q: DMatrix<f64>,
    /// Measurement matrix (m × n), rows of the enabled sensors.
    pub c: DMatrix<f64>,
    /// Per-sample measurement-noise covariance `diag(σ²)` (m × m).
    pub r: DMatrix<f64>,
    /// Indices (into the 14-sensor row) of the rows of `c`.
    pub sensors: Vec<usize>,
    /// Typical magnitude of each state in its unit (for the DARE's scaling).
    pub typical_magnitude: Vec<f64>,
}

impl ContinuousAdhesionModel {
    /// Builds the continuous model for creep slope factor `slope_factor` (> 0, × Kalker)
    /// at `speed_mps` (in [2, 100] m/s).
    ///
    /// # Errors
    /// [`EstimatorError::InvalidOption`] for a bad slope, speed or design parameter.
    pub fn new(
        vehicle: &Vehicle,
        slope_factor: f64,
        speed_mps: f64,
        design: &ModeDesign,
    ) -> Result<Self, EstimatorError> {
        design.check()?;
        check_range("slope_factor", slope_factor, 0.0, 10.0, "(0, 10] × Kalker")?;
        if !(speed_mps.is_finite() && (2.0..=100.0).contains(&speed_mps)) {
            return Err(EstimatorError::InvalidOption {
                name: "speed_mps",
                value: speed_mps,
                expected: "[2, 100] m/s",
            });
        }
        let sensors = design.sensors.indices();
        let m = sensors.len();
        let nb = if design.sensor_bias.enabled { m } else { 0 };
        let (rate_acc, rate_gyro) = design.bias_rate_walk;
        let nr = if nb > 0 && (rate_acc > 0.0 || rate_gyro > 0.0) {
            nb
        } else {
            0
        };
        let n = N_MODE_STATES + nb + nr;
        let (av, bv) = vehicle.linearised(slope_factor, speed_mps);
        let mut a = DMatrix::zeros(n, n);
        a.view_mut((0, 0), (N_STATES, N_STATES)).copy_from(&av);
        let (pa, pb, q_w) = alignment_prior(design.irregularity_constant_m_rad, speed_mps);
        let mut g = DMatrix::zeros(n, N_WHEELSETS + nb + nr);
        for i in 0..N_WHEELSETS {
            for r in 0..N_STATES {
                a[(r, shaping_d(i))] = bv[(r, i)];
            }
            a[(shaping_u(i), shaping_u(i))] = -pa;
            a[(shaping_d(i), shaping_d(i))] = -pb;
            a[(shaping_d(i), shaping_u(i))] = 1.0;
            g[(shaping_u(i), i)] = 1.0;
        }
        let mut q = DMatrix::zeros(N_WHEELSETS + nb + nr, N_WHEELSETS + nb + nr);
        for i in 0..N_WHEELSETS {
            q[(i, i)] = q_w;
        }
        for j in 0..nb {
            g[(bias_state(j), N_WHEELSETS + j)] = 1.0;
            for l in 0..nb {
                q[(N_WHEELSETS + j, N_WHEELSETS + l)] =
                    design.sensor_bias.walk_intensity(sensors[j], sensors[l]);
            }
        }
        for j in 0..nr {
            let rate = N_MODE_STATES + nb + j;
            a[(bias_state(j), rate)] = 1.0;
            g[(rate, N_WHEELSETS + nb + j)] = 1.0;
            let rho = if is_gyro(sensors[j]) {
                rate_gyro
            } else {
                rate_acc
            };
            q[(N_WHEELSETS + nb + j, N_WHEELSETS + nb + j)] = rho * rho;
        }
        let mut c = DMatrix::zeros(m, n);
        let mut r = DMatrix::zeros(m, m);
        for (row, &k) in sensors.iter().enumerate() {
            // Sensor k measures coordinate k (the 14 sensors and the 14 coordinates share
            // their order): a gyro its rate state, an accelerometer its acceleration row.
            if is_gyro(k) {
                c[(row, N_DOF + k)] = 1.0;
            } else {
                c.row_mut(row).copy_from(&a.row(N_DOF + k));
            }
            r[(row, row)] = design.noise_rms(k).powi(2);
            if nb > 0 {
                c[(row, bias_state(row))] = 1.0;
            }
        }
        debug_assert!(sensors.iter().all(|&k| k < N_SENSORS));
        // Typical magnitudes: positions ~ alignment rms, yaw ~ rms × Ω_c, rates × VΩ_c.
        let sd = alignment_prior_rms_m(design.irregularity_constant_m_rad);
        let w = speed_mps * ERRI_OMEGA_C;
        let mut typical = vec![0.0; n];
        for k in 0..N_DOF {
            let pos = if matches!(k, 4..=7 | 10 | 11 | 13) {
                sd * ERRI_OMEGA_C
            } else {
                sd
            };
            typical[k] = pos;
            typical[N_DOF + k] = pos * w;
        }
        for i in 0..N_WHEELSETS {
            typical[shaping_d(i)] = sd;
            typical[shaping_u(i)] = sd * pb;
        }
        for j in 0..nb {
            typical[bias_state(j)] = design.sensor_bias.initial(sensors[j]);
        }
        for j in 0..nr {
            // A bias rate that moves the bias by its typical size in 10 s (scaling only).
            typical[N_MODE_STATES + nb + j] = design.sensor_bias.initial(sensors[j]) / 10.0;
        }
        Ok(Self {
            a,
            g,
            q,
            c,
            r,
            sensors,
            typical_magnitude: typical,
        })
    }
}

/// One adhesion model, discretised, with its steady-state Kalman filter.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct AdhesionModel {
    /// Creep slope factor (× Kalker).
    pub slope_factor: f64,
    /// Design speed \[m/s\].
    pub speed_mps: f64,
    /// The continuous model.
    pub continuous: ContinuousAdhesionModel,
    /// `Φ = e^{A Ts}` (n × n).
    pub phi: DMatrix<f64>,
    /// Measurement matrix `H` (= `C`, m × n).
    pub h: DMatrix<f64>,
    /// Discrete process noise `Q_d` (n × n).
    pub qd: DMatrix<f64>,
    /// Measurement noise `R_d` (m × m).
    pub r: DMatrix<f64>,
    /// Steady-state prior covariance `P` (n × n).
    pub p_prior: DMatrix<f64>,
    /// Steady-state posterior covariance `P⁺` (n × n).
    pub p_posterior: DMatrix<f64>,
    /// Measurement-update gain `L = P Hᵀ S⁻¹` (n × m).
    pub gain: DMatrix<f64>,
    /// Innovation covariance `S = H P Hᵀ + R_d` (m × m).
    pub innovation_covariance: DMatrix<f64>,
    /// Largest real part of the eigenvalues of the continuous `A` without the bias
    /// states (vehicle and alignment prior; the bias walks sit at exactly 0) \[1/s\].
    pub max_real_eigenvalue: f64,
    /// Spectral radius of the filter's error dynamics `Φ(I − LH)` (< 1).
    pub spectral_radius: f64,
}

impl AdhesionModel {
    /// Builds and discretises the model and solves its filter DARE.
    ///
    /// # Errors
    /// As [`ContinuousAdhesionModel::new`]; discretisation or DARE failures
    /// ([`EstimatorError::DareNotConverged`], [`EstimatorError::DiscreteFilterUnstable`]:
    /// the model is not detectable with these sensors).
    pub fn new(
        vehicle: &Vehicle,
        slope_factor: f64,
        speed_mps: f64,
        design: &ModeDesign,
    ) -> Result<Self, EstimatorError> {
        let cont = ContinuousAdhesionModel::new(vehicle, slope_factor, speed_mps, design)?;
        let ts = design.sample_interval_s();
        let noise = discrete_process_noise(&cont.a, &cont.g, &cont.q, ts)?;
        let dare = solve_filter_dare(
            &noise.phi,
            &cont.c,
            &noise.qd,
            &cont.r,
            &cont.typical_magnitude,
        )?;
        let s = &cont.c * &dare.p_prior * cont.c.transpose() + &cont.r;
        let s = (&s + s.transpose()) * 0.5;
        // The bias random walks (zero rows and columns of A) add poles at exactly 0;
        // the stability margin is that of the vehicle and alignment block.
        let max_real_eigenvalue = crate::validate::complex_eigenvalues(
            &cont
                .a
                .view((0, 0), (N_MODE_STATES, N_MODE_STATES))
                .into_owned(),
            "A (adhesion model)",
        )?
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max);
        Ok(Self {
            slope_factor,
            speed_mps,
            h: cont.c.clone(),
            r: cont.r.clone(),
            continuous: cont,
            phi: noise.phi,
            qd: noise.qd,
            p_prior: dare.p_prior,
            p_posterior: dare.p_posterior,
            gain: dare.gain,
            innovation_covariance: s,
            max_real_eigenvalue,
            spectral_radius: dare.spectral_radius,
        })
    }

    /// Indices (into the 14-sensor row) of the measurements.
    #[must_use]
    pub fn sensors(&self) -> &[usize] {
        &self.continuous.sensors
    }
}
