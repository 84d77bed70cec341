//! The filter's design model: the vehicle without its wheel/rail terms, in deflection
//! coordinates, augmented with one lateral-force and one yaw-torque state per wheelset,
//! seen by the inertial sensors of the default layout.
//!
//! # Suspension part (25 states)
//!
//! `vehicle_dynamics::Vehicle::suspension_state_space` gives `ẋ = A_s x + B_f u` in
//! absolute coordinates `x = [q; q̇]` (28 states, `u = [F_1..F_4, M_1..M_4]`). Its
//! suspension forces depend only on the 12 element deflections `δ = T q` (primary
//! lateral and yaw of each wheelset, secondary lateral and yaw of each bogie, in the
//! order of `Vehicle::elements`). With `T_full = [T; e_{y_c}ᵀ; e_{ψ_c}ᵀ]` (invertible)
//! the similarity `S = diag(T_full, T_full)` gives the coordinates
//! `[δ; y_c; ψ_c; δ̇; ẏ_c; ψ̇_c]`. The body's absolute lateral position `y_c`, yaw `ψ_c`
//! and lateral velocity `ẏ_c` enter no other state's equation and no sensor (the
//! constructor checks that these columns are zero to rounding), so they are dropped
//! exactly: they are the unobservable rigid-body modes (absolute lateral position and
//! velocity, absolute heading) that make the absolute-coordinate model undetectable.
//! The body yaw rate `ψ̇_c` stays: the gyros see it. Kept states:
//! `z = [δ (12); δ̇ (12); ψ̇_c]`. No leak or pseudo-measurement is needed.
//!
//! # Force part (8 states)
//!
//! `f = [F_1..F_4 (N), M_1..M_4 (N·m)]`, each first-order Gauss–Markov
//! `ḟ = −f/τ + w`, `w` white with intensity `q_i = 2σ_i²/τ` ([`crate::tuning`]). A pure
//! random walk is not detectable (a constant load pattern balanced by constant
//! deflections gives no acceleration and no yaw rate); the Gauss–Markov pole at `−1/τ`
//! makes those directions stable.
//!
//! # Measurements
//!
//! The 14 sensors in `vehicle_dynamics::sensor_column_names()` order: accelerometers are
//! rows of the state derivative (`A_s` and `B_f` rows of the lateral accelerations), so
//! they depend on the force states directly; gyros are yaw-rate states. A
//! [`SensorLayout`] selects a subset.
//!
//! # Observability
//!
//! [`DesignModel::observability`] runs the PBH test `rank [λI − A; C] = n` on every
//! eigenvalue `λ` of `A`, in scaled units (states by their typical magnitudes, sensor
//! rows by their noise). [`DesignModel::check_observability`] fails with
//! [`EstimatorError::Undetectable`] when a mode with `Re λ ≥ 0` is unobservable, and with
//! [`EstimatorError::ForceUnobservable`] when a (stable) force-prior mode is, e.g. the
//! yaw torques without the wheelset gyros: the wheelset yaw is then seen only through
//! the bogie, which feels `M_1 + M_2` but not `M_1 − M_2`.

use nalgebra::DMatrix;
use num_complex::Complex64;
use vehicle_dynamics::Vehicle;
use vehicle_dynamics::model::{BODY_LAT, BODY_YAW, N_DOF, N_STATES, N_WHEELSETS};

use crate::error::EstimatorError;
use crate::tuning::{EstimatorTuning, ForceShape};

/// Number of sensors of the default layout.
pub const N_SENSORS: usize = 14;
/// Number of estimated channels (4 lateral forces, 4 yaw torques).
pub const N_CHANNELS: usize = 8;
/// Number of suspension states of the design model.
pub const N_SUSPENSION_STATES: usize = 25;
/// Number of design-model states (suspension + forces).
pub const N_DESIGN_STATES: usize = N_SUSPENSION_STATES + N_CHANNELS;
/// Index of the body-yaw-rate state `ψ̇_c` (the rigid-rotation mode at λ = 0).
pub const BODY_YAW_RATE_STATE: usize = 24;
/// Index of the first force state (`F_1`); `M_1` is at `FORCE_STATE0 + 4`.
pub const FORCE_STATE0: usize = N_SUSPENSION_STATES;
/// PBH threshold: a mode whose scaled `σ_min([λI − A; C]) / ‖[A; C]‖_F` is below this
/// is called unobservable. Exactly unobservable modes give 0 to rounding (~1e-16); the
/// weakest observable mode of the Mk3 design model with all 14 sensors gives 1.1e-4
/// (see `docs/estimator.md`).
pub const PBH_THRESHOLD: f64 = 1e-10;

/// Names of the design-model states, in state order.
pub const STATE_NAMES: [&str; N_DESIGN_STATES] = [
    "primary lateral deflection ws1 [m]",
    "primary yaw deflection ws1 [rad]",
    "primary lateral deflection ws2 [m]",
    "primary yaw deflection ws2 [rad]",
    "primary lateral deflection ws3 [m]",
    "primary yaw deflection ws3 [rad]",
    "primary lateral deflection ws4 [m]",
    "primary yaw deflection ws4 [rad]",
    "secondary lateral deflection bogie1 [m]",
    "secondary yaw deflection bogie1 [rad]",
    "secondary lateral deflection bogie2 [m]",
    "secondary yaw deflection bogie2 [rad]",
    "primary lateral deflection rate ws1 [m/s]",
    "primary yaw deflection rate ws1 [rad/s]",
    "primary lateral deflection rate ws2 [m/s]",
    "primary yaw deflection rate ws2 [rad/s]",
    "primary lateral deflection rate ws3 [m/s]",
    "primary yaw deflection rate ws3 [rad/s]",
    "primary lateral deflection rate ws4 [m/s]",
    "primary yaw deflection rate ws4 [rad/s]",
    "secondary lateral deflection rate bogie1 [m/s]",
    "secondary yaw deflection rate bogie1 [rad/s]",
    "secondary lateral deflection rate bogie2 [m/s]",
    "secondary yaw deflection rate bogie2 [rad/s]",
    "body yaw rate [rad/s]",
    "lateral force ws1 [N]",
    "lateral force ws2 [N]",
    "lateral force ws3 [N]",
    "lateral force ws4 [N]",
    "yaw torque ws1 [N m]",
    "yaw torque ws2 [N m]",
    "yaw torque ws3 [N m]",
    "yaw torque ws4 [N m]",
];

/// Names of the hidden band-pass states (integral of each channel), appended after the
/// 33 states in channel order when a band-pass shape is used.
pub const HIDDEN_STATE_NAMES: [&str; N_CHANNELS] = [
    "band-pass integral of F1 [N s]",
    "band-pass integral of F2 [N s]",
    "band-pass integral of F3 [N s]",
    "band-pass integral of F4 [N s]",
    "band-pass integral of M1 [N m s]",
    "band-pass integral of M2 [N m s]",
    "band-pass integral of M3 [N m s]",
    "band-pass integral of M4 [N m s]",
];

/// Names of the sensor-bias states, by sensor index (the 14-sensor row order).
pub const BIAS_STATE_NAMES: [&str; N_SENSORS] = [
    "accelerometer bias ws1 [m/s^2]",
    "accelerometer bias ws2 [m/s^2]",
    "accelerometer bias ws3 [m/s^2]",
    "accelerometer bias ws4 [m/s^2]",
    "gyro bias ws1 [rad/s]",
    "gyro bias ws2 [rad/s]",
    "gyro bias ws3 [rad/s]",
    "gyro bias ws4 [rad/s]",
    "accelerometer bias bogie1 [m/s^2]",
    "accelerometer bias bogie2 [m/s^2]",
    "gyro bias bogie1 [rad/s]",
    "gyro bias bogie2 [rad/s]",
    "accelerometer bias body [m/s^2]",
    "gyro bias body [rad/s]",
];

/// The reference gyro of a sensor set (indices into the 14-sensor row): the gyro
/// without a bias state, whose offset the body yaw rate `ψ̇_c` absorbs. The body gyro
/// when present, otherwise the highest-index gyro (a bogie gyro, then a wheelset gyro);
/// `None` without gyros.
#[must_use]
pub fn reference_gyro(sensors: &[usize]) -> Option<usize> {
    sensors.iter().copied().filter(|&k| is_gyro(k)).max()
}

/// The sensors that get a bias state by default: every sensor of `sensors` except the
/// [`reference_gyro`] (module docs, "Sensor bias states").
#[must_use]
pub fn default_bias_sensors(sensors: &[usize]) -> Vec<usize> {
    let r = reference_gyro(sensors);
    sensors.iter().copied().filter(|&k| Some(k) != r).collect()
}

/// Element names expected from `Vehicle::elements`, in order.
const ELEMENT_ORDER: [&str; 12] = [
    "primary lateral",
    "primary yaw",
    "primary lateral",
    "primary yaw",
    "primary lateral",
    "primary yaw",
    "primary lateral",
    "primary yaw",
    "secondary lateral",
    "secondary yaw",
    "secondary lateral",
    "secondary yaw",
];

/// Index of wheelset `i`'s lateral accelerometer (0-based) in the 14-sensor row.
#[must_use]
pub const fn sensor_ws_acc(i: usize) -> usize {
    i
}
/// Index of wheelset `i`'s yaw-rate gyro.
#[must_use]
pub const fn sensor_ws_gyro(i: usize) -> usize {
    4 + i
}
/// Index of bogie `j`'s lateral accelerometer.
#[must_use]
pub const fn sensor_bogie_acc(j: usize) -> usize {
    8 + j
}
/// Index of bogie `j`'s yaw-rate gyro.
#[must_use]
pub const fn sensor_bogie_gyro(j: usize) -> usize {
    10 + j
}
/// Index of the body lateral accelerometer.
pub const SENSOR_BODY_ACC: usize = 12;
/// Index of the body yaw-rate gyro.
pub const SENSOR_BODY_GYRO: usize = 13;

/// Whether sensor `k` (0..14) is a gyro.
#[must_use]
pub const fn is_gyro(k: usize) -> bool {
    matches!(k, 4..=7 | 10 | 11 | 13)
}

/// Which of the 14 default sensors the filter uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SensorLayout {
    enabled: [bool; N_SENSORS],
}

impl Default for SensorLayout {
    fn default() -> Self {
        Self::all()
    }
}

impl SensorLayout {
    /// All 14 sensors.
    #[must_use]
    pub const fn all() -> Self {
        Self {
            enabled: [true; N_SENSORS],
        }
    }
    /// From a mask in sensor-column order.
    #[must_use]
    pub const fn from_mask(enabled: [bool; N_SENSORS]) -> Self {
        Self { enabled }
    }
    /// The same layout with sensor `k` removed (indices ≥ 14 are ignored).
    #[must_use]
    pub fn without(mut self, k: usize) -> Self {
        if k < N_SENSORS {
            self.enabled[k] = false;
        }
        self
    }
    /// The same layout without the four wheelset gyros.
    #[must_use]
    pub fn without_wheelset_gyros(self) -> Self {
        (0..N_WHEELSETS).fold(self, |l, i| l.without(sensor_ws_gyro(i)))
    }
    /// Only the wheelset accelerometers and gyros.
    #[must_use]
    pub fn wheelsets_only() -> Self {
        let mut enabled = [false; N_SENSORS];
        for e in enabled.iter_mut().take(8) {
            *e = true;
        }
        Self { enabled }
    }
    /// Whether sensor `k` is used.
    #[must_use]
    pub fn is_enabled(&self, k: usize) -> bool {
        k < N_SENSORS && self.enabled[k]
    }
    /// The mask.
    #[must_use]
    pub fn mask(&self) -> [bool; N_SENSORS] {
        self.enabled
    }
    /// Indices of the enabled sensors, ascending.
    #[must_use]
    pub fn indices(&self) -> Vec<usize> {
        (0..N_SENSORS).filter(|&k| self.enabled[k]).collect()
    }
}

/// One mode of the PBH test.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ModeObservability {
    /// Eigenvalue of `A` \[1/s\].
    pub eigenvalue: Complex64,
    /// Scaled `σ_min([λI − A; C]) / ‖[A; C]‖_F`.
    pub pbh_ratio: f64,
    /// Index of the state with the largest scaled component of the least-observable
    /// direction.
    pub dominant_state: usize,
}

/// The design model, continuous time, with its noise model.
///
/// `ẋ = A x + G w`, `y = C x + v`, `E[w wᵀ] = Q δ`, `E[v vᵀ] = R_c δ` (continuous), or
/// per sample `R_d = diag(σ²)`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct DesignModel {
    /// State matrix `A` (n × n, n = 33 plus one hidden state per band-pass channel),
    /// states as in [`STATE_NAMES`] then [`HIDDEN_STATE_NAMES`] of `hidden_channels`.
    pub a: DMatrix<f64>,
    /// Process-noise input `G` (n × 8): identity on the force states.
    pub g: DMatrix<f64>,
    /// Process-noise intensity `Q` (8 × 8, diagonal) \[N²/s, N²·m²/s\].
    pub q: DMatrix<f64>,
    /// Measurement matrix `C` (m × n), rows of the enabled sensors.
    pub c: DMatrix<f64>,
    /// Continuous measurement-noise intensity `R_c = diag(σ²/f_s)` (m × m).
    pub r_continuous: DMatrix<f64>,
    /// Per-sample measurement-noise covariance `R_d = diag(σ²)` (m × m).
    pub r_discrete: DMatrix<f64>,
    /// Indices (into the 14-sensor row) of the rows of `C`.
    pub sensors: Vec<usize>,
    /// Typical magnitude of each state, in its unit (used for scaling).
    pub typical_magnitude: Vec<f64>,
    /// Channel of each hidden band-pass state (states 33, 34, … in order).
    pub hidden_channels: Vec<usize>,
    /// Sample interval \[s\].
    pub sample_interval_s: f64,
    /// Sensor (index into the 14-sensor row) of each bias state, in state order.
    pub bias_sensors: Vec<usize>,
    /// Index of the first bias state (after the force and hidden states).
    pub bias_state0: usize,
}

impl DesignModel {
    /// Builds the design model of `vehicle` for `tuning` and the sensors of `layout`.
    ///
    /// # Errors
    ///
    /// [`EstimatorError::InvalidTuning`] for a bad tuning, [`EstimatorError::NoSensors`],
    /// [`EstimatorError::DesignModel`] if the vehicle's suspension does not have the
    /// expected element layout or the reduction is not exact.
    pub fn new(
        vehicle: &Vehicle,
        tuning: &EstimatorTuning,
        layout: &SensorLayout,
    ) -> Result<Self, EstimatorError> {
        let bias = if tuning.sensor_bias.enabled {
            default_bias_sensors(&layout.indices())
        } else {
            Vec::new()
        };
        Self::with_bias_sensors(vehicle, tuning, layout, &bias)
    }

    /// As [`DesignModel::new`] with bias states on exactly the sensors `bias_sensors`
    /// (indices into the 14-sensor row, each in the layout, no repeats; the walk
    /// intensities of `tuning.sensor_bias`, whatever its `enabled`). For analysis: e.g.
    /// a bias on every gyro makes the model undetectable ([`DesignModel::check_observability`]).
    ///
    /// # Errors
    ///
    /// As [`DesignModel::new`]; [`EstimatorError::InvalidOption`] for a bias sensor that
    /// is not in the layout or repeated.
    pub fn with_bias_sensors(
        vehicle: &Vehicle,
        tuning: &EstimatorTuning,
        layout: &SensorLayout,
        bias_sensors: &[usize],
    ) -> Result<Self, EstimatorError> {
        tuning.check()?;
        let sensors = layout.indices();
        if sensors.is_empty() {
            return Err(EstimatorError::NoSensors);
        }
        for (i, &k) in bias_sensors.iter().enumerate() {
            if !sensors.contains(&k) || bias_sensors[..i].contains(&k) {
                return Err(EstimatorError::InvalidOption {
                    name: "bias_sensors",
                    value: k as f64,
                    expected: "distinct indices of sensors in the layout",
                });
            }
        }
        let nb = bias_sensors.len();
        let elements = vehicle.elements();
        if elements.len() != ELEMENT_ORDER.len()
            || elements
                .iter()
                .zip(ELEMENT_ORDER.iter())
                .any(|(e, n)| e.name != *n)
        {
            return Err(EstimatorError::DesignModel {
                what: "the vehicle's suspension elements are not the 12 of the plan-view layout",
                coupling: f64::NAN,
            });
        }
        // T_full: deflections, then the body's lateral and yaw coordinates.
        let mut t_full = DMatrix::<f64>::zeros(N_DOF, N_DOF);
        for (e, el) in elements.iter().enumerate() {
            for k in 0..3 {
                t_full[(e, el.idx[k])] += el.coef[k];
            }
        }
        t_full[(12, BODY_LAT)] = 1.0;
        t_full[(13, BODY_YAW)] = 1.0;
        let t_inv = t_full
            .clone()
            .try_inverse()
            .ok_or(EstimatorError::DesignModel {
                what: "deflections plus body coordinates are not independent",
                coupling: f64::NAN,
            })?;
        let mut s = DMatrix::<f64>::zeros(N_STATES, N_STATES);
        let mut s_inv = DMatrix::<f64>::zeros(N_STATES, N_STATES);
        s.view_mut((0, 0), (N_DOF, N_DOF)).copy_from(&t_full);
        s.view_mut((N_DOF, N_DOF), (N_DOF, N_DOF))
            .copy_from(&t_full);
        s_inv.view_mut((0, 0), (N_DOF, N_DOF)).copy_from(&t_inv);
        s_inv
            .view_mut((N_DOF, N_DOF), (N_DOF, N_DOF))
            .copy_from(&t_inv);
        let (a_s, b_f) = vehicle.suspension_state_space();
        let a_t = &s * &a_s * &s_inv;
        let b_t = &s * &b_f;

        // Sensors in absolute coordinates: accelerations are rows 14 + k of the
        // derivative, gyros are yaw-rate states.
        let abs_rows: [usize; N_SENSORS] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13];
        let m = sensors.len();
        let mut c_abs = DMatrix::<f64>::zeros(m, N_STATES);
        let mut d_abs = DMatrix::<f64>::zeros(m, N_CHANNELS);
        for (row, &k) in sensors.iter().enumerate() {
            let coord = sensor_coordinate(abs_rows[k]);
            if is_gyro(k) {
                c_abs[(row, N_DOF + coord)] = 1.0;
            } else {
                c_abs.row_mut(row).copy_from(&a_s.row(N_DOF + coord));
                d_abs.row_mut(row).copy_from(&b_f.row(N_DOF + coord));
            }
        }
        let c_t = &c_abs * &s_inv;

        // Exactness of the reduction: dropped states (y_c, ψ_c, ẏ_c) feed nothing kept.
        let drop = [12usize, 13, N_DOF + 12];
        let keep: Vec<usize> = (0..N_STATES).filter(|i| !drop.contains(i)).collect();
        let a_scale = a_t.amax().max(f64::MIN_POSITIVE);
        let mut coupling = 0.0_f64;
        for &r in &keep {
            for &d in &drop {
                coupling = coupling.max(a_t[(r, d)].abs() / a_scale);
            }
        }
        for r in 0..m {
            let row_scale = c_t.row(r).amax().max(f64::MIN_POSITIVE);
            for &d in &drop {
                coupling = coupling.max(c_t[(r, d)].abs() / row_scale);
            }
        }
        // Rounding in S·A_s·S⁻¹ with entries up to ~1e4 and O(1) transforms: 1e-12
        // relative is far above it and far below any physical coupling.
        if coupling > 1e-12 {
            return Err(EstimatorError::DesignModel {
                what: "the dropped rigid-body states are coupled to the kept ones",
                coupling,
            });
        }

        let fm = &tuning.force_model;
        let shape_of = |ch: usize| {
            if ch < N_WHEELSETS {
                fm.lateral_shape
            } else {
                fm.yaw_shape
            }
        };
        let hidden: Vec<usize> = (0..N_CHANNELS)
            .filter(|&ch| shape_of(ch) == ForceShape::BandPass)
            .collect();
        let bias_state0 = N_DESIGN_STATES + hidden.len();
        let n = bias_state0 + nb;
        let tau = fm.correlation_time_s;
        let omega0 = 2.0 * std::f64::consts::PI * fm.design_speed_mps / fm.centre_wavelength_m;
        let zeta = fm.damping_ratio;
        let mut a = DMatrix::<f64>::zeros(n, n);
        for (i, &r) in keep.iter().enumerate() {
            for (j, &cidx) in keep.iter().enumerate() {
                a[(i, j)] = a_t[(r, cidx)];
            }
            for ch in 0..N_CHANNELS {
                a[(i, FORCE_STATE0 + ch)] = b_t[(r, ch)];
            }
        }
        let rms: [f64; N_CHANNELS] = std::array::from_fn(|ch| {
            if ch < N_WHEELSETS {
                fm.force_rms_n[ch]
            } else {
                fm.torque_rms_nm[ch - N_WHEELSETS]
            }
        });
        let mut g = DMatrix::<f64>::zeros(n, N_CHANNELS + nb);
        let mut q = DMatrix::<f64>::zeros(N_CHANNELS + nb, N_CHANNELS + nb);
        // Bias states: ḃ = w_b, intensity ρ² (random walk), seen additively by their sensor.
        for (i, &k) in bias_sensors.iter().enumerate() {
            g[(bias_state0 + i, N_CHANNELS + i)] = 1.0;
            for (j, &l) in bias_sensors.iter().enumerate() {
                q[(N_CHANNELS + i, N_CHANNELS + j)] = tuning.sensor_bias.walk_intensity(k, l);
            }
        }
        let mut hidden_state = Vec::with_capacity(hidden.len());
        // A coupled prior replaces the per-channel one (its stationary rms sets the state
        // scale); the per-channel loop below then has nothing to do.
        let rms = match &fm.coupled {
            Some(c) => {
                for i in 0..N_CHANNELS {
                    g[(FORCE_STATE0 + i, i)] = 1.0;
                    for j in 0..N_CHANNELS {
                        a[(FORCE_STATE0 + i, FORCE_STATE0 + j)] = c.drift_1ps[i][j];
                        q[(i, j)] = c.intensity[i][j];
                    }
                }
                c.stationary_rms()?
            }
            None => rms,
        };
        for ch in (0..N_CHANNELS).filter(|_| fm.coupled.is_none()) {
            let f = FORCE_STATE0 + ch;
            g[(f, ch)] = 1.0;
            match shape_of(ch) {
                ForceShape::BandPass => {
                    let h = N_DESIGN_STATES + hidden_state.len();
                    hidden_state.push(ch);
                    // x_h' = f, f' = −ω₀² x_h − 2ζω₀ f + w.
                    a[(h, f)] = 1.0;
                    a[(f, h)] = -omega0 * omega0;
                    a[(f, f)] = -2.0 * zeta * omega0;
                    q[(ch, ch)] = 4.0 * zeta * omega0 * rms[ch] * rms[ch];
                }
                _ => {
                    a[(f, f)] = -1.0 / tau;
                    q[(ch, ch)] = 2.0 * rms[ch] * rms[ch] / tau;
                }
            }
        }
        let mut c = DMatrix::<f64>::zeros(m, n);
        for r in 0..m {
            for (j, &cidx) in keep.iter().enumerate() {
                c[(r, j)] = c_t[(r, cidx)];
            }
            for ch in 0..N_CHANNELS {
                c[(r, FORCE_STATE0 + ch)] = d_abs[(r, ch)];
            }
        }
        for (i, k) in bias_sensors.iter().enumerate() {
            if let Some(r) = sensors.iter().position(|s| s == k) {
                c[(r, bias_state0 + i)] = 1.0;
            }
        }
        let fs = tuning.sample_rate_hz;
        let mut r_continuous = DMatrix::<f64>::zeros(m, m);
        let mut r_discrete = DMatrix::<f64>::zeros(m, m);
        for (row, &k) in sensors.iter().enumerate() {
            let sigma = tuning.sensors.rms(k);
            r_discrete[(row, row)] = sigma * sigma;
            r_continuous[(row, row)] = sigma * sigma / fs;
        }
        let mut typical_magnitude = vec![0.0; n];
        for (i, t) in typical_magnitude.iter_mut().enumerate() {
            *t = match i {
                0..=7 => 1e-4,
                8..=11 => 1e-3,
                12..=23 => 1e-2,
                24 => 1e-3,
                FORCE_STATE0..N_DESIGN_STATES => rms[i - FORCE_STATE0],
                _ if i >= bias_state0 => tuning.sensor_bias.initial(bias_sensors[i - bias_state0]),
                _ => rms[hidden_state[i - N_DESIGN_STATES]] / omega0,
            };
        }
        Ok(Self {
            a,
            g,
            q,
            c,
            r_continuous,
            r_discrete,
            sensors,
            typical_magnitude,
            hidden_channels: hidden_state,
            sample_interval_s: 1.0 / fs,
            bias_sensors: bias_sensors.to_vec(),
            bias_state0,
        })
    }

    /// Number of states.
    #[must_use]
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }

    /// Name of state `i` (with its unit).
    #[must_use]
    pub fn state_name(&self, i: usize) -> &'static str {
        if i < N_DESIGN_STATES {
            STATE_NAMES[i]
        } else if i >= self.bias_state0 {
            self.bias_sensors
                .get(i - self.bias_state0)
                .map_or("?", |&k| BIAS_STATE_NAMES[k])
        } else {
            self.hidden_channels
                .get(i - N_DESIGN_STATES)
                .map_or("?", |&ch| HIDDEN_STATE_NAMES[ch])
        }
    }

    /// Number of sensors used.
    #[must_use]
    pub fn n_sensors(&self) -> usize {
        self.c.nrows()
    }

    /// PBH test on every eigenvalue of `A` (scaled units), sorted by ascending ratio.
    /// Empty when the eigenvalues cannot be computed (a non-finite scaled model, or the
    /// bounded QR iteration did not converge); a mode whose SVD does not converge reports
    /// ratio 0 (treated as unobservable).
    #[must_use]
    pub fn observability(&self) -> Vec<ModeObservability> {
        let n = self.n_states();
        let m = self.n_sensors();
        let d = &self.typical_magnitude;
        let a_s = DMatrix::from_fn(n, n, |i, j| self.a[(i, j)] * d[j] / d[i]);
        let c_s = DMatrix::from_fn(m, n, |i, j| {
            self.c[(i, j)] * d[j] / self.r_discrete[(i, i)].sqrt()
        });
        let norm = (a_s.norm_squared() + c_s.norm_squared()).sqrt();
        // Bounded QR (nalgebra's own is unbounded); an unconverged or non-finite model
        // yields no modes, and `check_observability` refuses it.
        let Ok(eig) = crate::validate::complex_eigenvalues(&a_s, "A (design, scaled)") else {
            return Vec::new();
        };
        if !c_s.iter().all(|v| v.is_finite()) {
            return Vec::new();
        }
        let mut out: Vec<ModeObservability> = eig
            .iter()
            .map(|&lambda| {
                let mut pbh = DMatrix::<Complex64>::zeros(n + m, n);
                for i in 0..n {
                    for j in 0..n {
                        pbh[(i, j)] = Complex64::new(-a_s[(i, j)], 0.0);
                    }
                    pbh[(i, i)] += lambda;
                }
                for i in 0..m {
                    for j in 0..n {
                        pbh[(n + i, j)] = Complex64::new(c_s[(i, j)], 0.0);
                    }
                }
                // Bounded like the QR above; a non-converged SVD reports ratio 0.
                let Some(svd) = nalgebra::SVD::try_new(
                    pbh,
                    false,
                    true,
                    f64::EPSILON,
                    crate::validate::eigen_sweeps(n),
                ) else {
                    return ModeObservability {
                        eigenvalue: lambda,
                        pbh_ratio: 0.0,
                        dominant_state: 0,
                    };
                };
                let (kmin, smin) = svd.singular_values.iter().copied().enumerate().fold(
                    (0, f64::INFINITY),
                    |acc, (k, s)| {
                        if s < acc.1 { (k, s) } else { acc }
                    },
                );
                let dominant_state = svd
                    .v_t
                    .as_ref()
                    .map(|vt| {
                        let row = vt.row(kmin);
                        (0..n)
                            .max_by(|&x, &y| row[x].norm().total_cmp(&row[y].norm()))
                            .unwrap_or(0)
                    })
                    .unwrap_or(0);
                ModeObservability {
                    eigenvalue: lambda,
                    pbh_ratio: smin / norm,
                    dominant_state,
                }
            })
            .collect();
        out.sort_by(|x, y| x.pbh_ratio.total_cmp(&y.pbh_ratio));
        out
    }

    /// Fails when the model is not detectable, or a force channel is unobservable.
    ///
    /// # Errors
    ///
    /// [`EstimatorError::Undetectable`] or [`EstimatorError::ForceUnobservable`];
    /// [`EstimatorError::EigenNotConverged`] when the eigenvalues of `A` cannot be
    /// computed.
    pub fn check_observability(&self) -> Result<(), EstimatorError> {
        let modes = self.observability();
        if modes.len() != self.n_states() {
            return Err(EstimatorError::EigenNotConverged {
                matrix: "A (design, scaled)",
                sweeps: crate::validate::eigen_sweeps(self.n_states()),
            });
        }
        for mode in modes {
            if mode.pbh_ratio >= PBH_THRESHOLD {
                break;
            }
            // Marginal modes (the body-yaw-rate integrator) sit at 0 to rounding.
            if mode.eigenvalue.re > -1e-6 {
                return Err(EstimatorError::Undetectable {
                    eigenvalue_re: mode.eigenvalue.re,
                    eigenvalue_im: mode.eigenvalue.im,
                    pbh_ratio: mode.pbh_ratio,
                    threshold: PBH_THRESHOLD,
                    state: self.state_name(mode.dominant_state),
                    sensors: self.n_sensors(),
                });
            }
            if mode.dominant_state >= FORCE_STATE0 {
                return Err(EstimatorError::ForceUnobservable {
                    state: self.state_name(mode.dominant_state),
                    eigenvalue_re: mode.eigenvalue.re,
                    pbh_ratio: mode.pbh_ratio,
                    threshold: PBH_THRESHOLD,
                });
            }
        }
        Ok(())
    }
}

/// Absolute coordinate (0..14) measured by sensor `k` (0..14).
const fn sensor_coordinate(k: usize) -> usize {
    use vehicle_dynamics::model::{bogie_lat, bogie_yaw, ws_lat, ws_yaw};
    match k {
        0..=3 => ws_lat(k),
        4..=7 => ws_yaw(k - 4),
        8 | 9 => bogie_lat(k - 8),
        10 | 11 => bogie_yaw(k - 10),
        12 => BODY_LAT,
        _ => BODY_YAW,
    }
}
