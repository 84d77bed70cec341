//! Streaming adhesion indicators computed from the estimated creep forces and the sensors.
//!
//! # What is computed (per sample, causal, no allocation)
//! All band-limited quantities use one real Morlet wavelet scale whose pseudo-frequency
//! follows the speed, `f = V / L_band` (a fixed wavelength band of the track, default
//! `L_band` = 10 m: 2 Hz at 20 m/s, 5 Hz at 50 m/s, around the Mk3's kinematic
//! oscillation), so that the same part of the irregularity spectrum is looked at whatever
//! the speed. The kernels for a grid of design speeds are built once; each sample uses the
//! kernel of the nearest design speed.
//!
//! | indicator | definition | unit |
//! |---|---|---|
//! | `wavelet_var` | `log10 Σ_i var_W(W[M̂_i])`, the paper's wavelet variance of the estimated yaw torques (§4.1), summed over wheelsets | log10 (N·m)² |
//! | `excitation` | `log10 Σ_i var_W(W[ψ̇_i])`, the same for the wheelset yaw-rate gyros: how hard the track excites the vehicle | log10 (rad/s)² |
//! | `normalised` | `wavelet_var − excitation`: torque per unit measured yaw motion, a transfer ratio ∝ the creep coefficient in the linear regime, so the irregularity amplitude cancels | log10 (N·m·s/rad)² |
//! | `regressor` | real part of the dominant continuous eigenvalue of a moving AR(2) model of `Σ_i M̂_i` (the paper's output-regressor identification, §4.2), high-passed at 0.1 Hz first (offsets and drift are no mode), averaged | 1/s |
//! | `slip` | `log10 Σ_i var_W(W[ξ_i]) / Σ_i var_W(W[ψ_i])` with the lateral creepage measured by the wheelset's own sensors, `ξ_i = ẏ_i/V − ψ_i` (`ẏ`, `ψ`: band-limited integrals of the lateral accelerometer and the yaw gyro, postproc's `BandLimitedIntegrator`, 0.1 Hz): how far the wheelset departs from rolling without slip per unit yaw angle; it rises as adhesion falls, needs no force estimate and no track data | log10 (-) |
//! | `track_gain` | with track data only: `log10 Σ_i var_W(W[M̂_i]) / Σ_i var_W(W[d_i])`, the torque per unit alignment at the wheelsets (the paper's Fig. 6 scaling by a known irregularity) | log10 (N·m/m)² |
//!
//! `var_W` is the variance over a trailing window of `window_s` of the wavelet coefficient.
//! The coefficient of a centred kernel is delayed by its half-length `⌈B·s⌉` samples
//! (`B = support_half_width`, default 3: 1.2 s at 20 m/s, 0.5 s at 50 m/s) and the
//! trailing variance by about `window_s/2`: the indicator lags the track by their sum.
//!
//! # Assumptions
//! * Speed is a sensor column (m/s), positive; below the lowest design speed the lowest
//!   design speed's kernel is used.
//! * Non-finite inputs are not pushed (the sample is skipped by the caller's policy).

use num_complex::Complex64;
use postproc::ar::{ArIdentifier, ArParams};
use postproc::cwt::{CwtParams, ScaleSet, Wavelet, frequency_to_scale_samples, kernel};
use postproc::lsq::SingularPolicy;
use postproc::moving::{MovingStats, VarianceNormalisation};
use postproc::traction::{BandLimitedIntegrator, IntegratorParams, IntegratorStream};
use serde::{Deserialize, Serialize};

use crate::FusionError;

/// Number of wheelsets.
pub const N_WHEELSETS: usize = 4;

/// Parameters of the indicators (the `[indicators]` table of a calibration TOML).
///
/// | field | unit | default | range |
/// |---|---|---|---|
/// | `band_wavelength_m` | m | 10 | 1 ..= 100 |
/// | `window_s` | s | 2.5 | 0.5 ..= 30 |
/// | `support_half_width` | wavelet units | 3 | 2 ..= 8 |
/// | `design_speeds_mps` | m/s | 10, 15, …, 60 | ascending, each 1 ..= 100 |
/// | `ar_window_s` | s | 3 | 0.5 ..= 30 |
/// | `ar_average_s` | s | 1 | 0.1 ..= 30 |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IndicatorParams {
    /// Track wavelength the wavelet band is centred on \[m\].
    pub band_wavelength_m: f64,
    /// Trailing variance window \[s\].
    pub window_s: f64,
    /// Kernel truncation `B` in wavelet units.
    pub support_half_width: f64,
    /// Speeds at which kernels are built \[m/s\].
    pub design_speeds_mps: Vec<f64>,
    /// AR regression window \[s\].
    pub ar_window_s: f64,
    /// Averaging window of the AR eigenvalue \[s\].
    pub ar_average_s: f64,
}

impl Default for IndicatorParams {
    fn default() -> Self {
        Self {
            band_wavelength_m: 10.0,
            window_s: 2.5,
            support_half_width: 3.0,
            design_speeds_mps: (2..=12).map(|k| 5.0 * k as f64).collect(),
            ar_window_s: 3.0,
            ar_average_s: 1.0,
        }
    }
}

fn range_check(name: &'static str, v: f64, lo: f64, hi: f64) -> Result<(), FusionError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(FusionError::InvalidParameter {
            name,
            value: v,
            expected: format!("{lo} ..= {hi}"),
        })
    }
}

impl IndicatorParams {
    /// Checks every field against its range.
    ///
    /// # Errors
    /// [`FusionError::InvalidParameter`] naming the field.
    pub fn check(&self) -> Result<(), FusionError> {
        range_check("band_wavelength_m", self.band_wavelength_m, 1.0, 100.0)?;
        range_check("window_s", self.window_s, 0.5, 30.0)?;
        range_check("support_half_width", self.support_half_width, 2.0, 8.0)?;
        range_check("ar_window_s", self.ar_window_s, 0.5, 30.0)?;
        range_check("ar_average_s", self.ar_average_s, 0.1, 30.0)?;
        if self.design_speeds_mps.is_empty() {
            return Err(FusionError::InvalidParameter {
                name: "design_speeds_mps",
                value: f64::NAN,
                expected: "at least one speed".into(),
            });
        }
        let mut prev = 0.0;
        for &v in &self.design_speeds_mps {
            range_check("design_speeds_mps", v, 1.0, 100.0)?;
            if v <= prev {
                return Err(FusionError::InvalidParameter {
                    name: "design_speeds_mps",
                    value: v,
                    expected: "strictly ascending".into(),
                });
            }
            prev = v;
        }
        Ok(())
    }
}

/// One sample's indicators (see the module table). Values are NaN until their windows
/// hold data.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Indicators {
    /// `log10` summed wavelet variance of the estimated yaw torques.
    pub wavelet_var: f64,
    /// `log10` summed wavelet variance of the wheelset yaw-rate gyros.
    pub excitation: f64,
    /// `wavelet_var − excitation`.
    pub normalised: f64,
    /// AR(2) dominant eigenvalue real part \[1/s\].
    pub regressor: f64,
    /// `log10` torque per unit alignment (NaN without track data).
    pub track_gain: f64,
    /// `log10` lateral creepage per unit yaw angle.
    pub slip: f64,
}

/// Names of the indicator CSV columns, in [`Indicators::values`] order.
pub const INDICATOR_COLUMNS: [&str; 6] = [
    "wavelet_var_log10",
    "excitation_log10",
    "normalised_log10",
    "regressor_real_per_s",
    "track_gain_log10",
    "slip_log10",
];

impl Indicators {
    /// The values in [`INDICATOR_COLUMNS`] order.
    pub fn values(&self) -> [f64; 6] {
        [
            self.wavelet_var,
            self.excitation,
            self.normalised,
            self.regressor,
            self.track_gain,
            self.slip,
        ]
    }
}

/// Real kernels for one design speed.
#[derive(Debug, Clone)]
struct SpeedKernel {
    taps: Vec<f64>,
}

/// A ring of the last `len` samples of several channels.
#[derive(Debug, Clone)]
struct History {
    len: usize,
    head: usize,
    data: Vec<f64>, // channel-major: channel c at data[c*len ..]
}

impl History {
    fn new(channels: usize, len: usize) -> Self {
        Self {
            len,
            head: 0,
            data: vec![0.0; channels * len],
        }
    }

    fn push(&mut self, values: &[f64]) {
        for (c, v) in values.iter().enumerate() {
            self.data[c * self.len + self.head] = *v;
        }
        self.head = (self.head + 1) % self.len;
    }

    /// Correlation of channel `c`'s newest `taps.len()` samples with `taps` (oldest first).
    fn correlate(&self, c: usize, taps: &[f64]) -> f64 {
        let ch = &self.data[c * self.len..(c + 1) * self.len];
        let k = taps.len();
        // Oldest of the newest k samples.
        let start = (self.head + self.len - k) % self.len;
        let first = (self.len - start).min(k);
        let (a, b) = taps.split_at(first);
        let s1: f64 = a
            .iter()
            .zip(&ch[start..start + first])
            .map(|(t, x)| t * x)
            .sum();
        let s2: f64 = b.iter().zip(&ch[..k - first]).map(|(t, x)| t * x).sum();
        s1 + s2
    }
}

/// Streaming indicator computation (one per vehicle).
#[derive(Debug, Clone)]
pub struct IndicatorBank {
    params: IndicatorParams,
    kernels: Vec<SpeedKernel>,
    history: History,
    stats: Vec<MovingStats>, // 4 torque, 4 gyro, 4 track, 4 creepage, 4 yaw angle
    integrators: Vec<IntegratorStream>, // 4 acc → ẏ, 4 gyro → ψ
    /// High-pass of the AR input (the same 0.1 Hz corner as the integrators).
    ar_high_pass: IntegratorStream,
    ar: ArIdentifier,
    regressor: f64,
    out: Indicators,
    coef: [f64; N_CHANNELS],
    row: [f64; N_CHANNELS],
    /// Each channel's weight in its group's sum (see [`IndicatorBank::set_present`]).
    weight: [f64; N_CHANNELS],
}

/// Channels of the history: torque, gyro, alignment, creepage, yaw angle (4 each).
const N_CHANNELS: usize = 5 * N_WHEELSETS;

impl IndicatorBank {
    /// Builds the kernels for every design speed at sample interval `dt_s`.
    ///
    /// # Errors
    /// Parameters out of range, a band above the Nyquist frequency at a design speed.
    pub fn new(params: &IndicatorParams, dt_s: f64) -> Result<Self, FusionError> {
        params.check()?;
        range_check("sample interval [s]", dt_s, 1e-5, 0.1)?;
        let cwt = CwtParams {
            support_half_width: params.support_half_width,
            scales: ScaleSet::Samples(vec![1.0]),
            ..CwtParams::default()
        };
        let mut kernels = Vec::with_capacity(params.design_speeds_mps.len());
        for &v in &params.design_speeds_mps {
            let f = v / params.band_wavelength_m;
            if f > 0.25 / dt_s {
                return Err(FusionError::InvalidParameter {
                    name: "band_wavelength_m",
                    value: params.band_wavelength_m,
                    expected: format!(
                        "a band below half the Nyquist frequency ({} Hz) at {v} m/s",
                        0.25 / dt_s
                    ),
                });
            }
            let s = frequency_to_scale_samples(&Wavelet::Morlet, f, dt_s);
            let k = kernel(&cwt, s);
            kernels.push(SpeedKernel {
                taps: k.taps.iter().map(|z: &Complex64| z.re).collect(),
            });
        }
        let len = kernels.iter().map(|k| k.taps.len()).max().unwrap_or(1);
        let w = ((params.window_s / dt_s).round() as usize).max(2);
        let stats = (0..N_CHANNELS)
            .map(|_| MovingStats::with_window_samples(w, VarianceNormalisation::Population))
            .collect();
        let ar = ArIdentifier::new(
            &ArParams {
                order: 2,
                window_s: params.ar_window_s,
                average_s: params.ar_average_s,
                singular: SingularPolicy::HoldPrevious,
            },
            dt_s,
        )
        .map_err(|e| FusionError::InvalidParameter {
            name: "ar_window_s",
            value: params.ar_window_s,
            expected: e.to_string(),
        })?;
        let integrator =
            BandLimitedIntegrator::new(&IntegratorParams::default(), dt_s).map_err(|e| {
                FusionError::InvalidParameter {
                    name: "sample interval [s]",
                    value: dt_s,
                    expected: e.to_string(),
                }
            })?;
        Ok(Self {
            params: params.clone(),
            kernels,
            history: History::new(N_CHANNELS, len),
            stats,
            integrators: vec![integrator.integrator_stream(); 2 * N_WHEELSETS],
            ar_high_pass: integrator.high_pass_stream(),
            ar,
            regressor: f64::NAN,
            out: Indicators {
                wavelet_var: f64::NAN,
                excitation: f64::NAN,
                normalised: f64::NAN,
                regressor: f64::NAN,
                track_gain: f64::NAN,
                slip: f64::NAN,
            },
            coef: [0.0; N_CHANNELS],
            row: [0.0; N_CHANNELS],
            weight: [1.0; N_CHANNELS],
        })
    }

    /// Which wheelset sensors are present (default all): a sum over the wheelsets then
    /// runs over those present and is scaled by `4 / n` (the mean times four), so that
    /// an indicator keeps the scale the calibration was made with. `excitation` (and so
    /// `normalised`) uses the wheelsets with a gyro; `slip` the wheelsets with both an
    /// accelerometer and a gyro, in both of its sums (a ratio, so unscaled). The torque
    /// and track channels are unaffected (the torques are estimated for every wheelset).
    /// A group with no wheelset left gives NaN (the classifier leaves such a method
    /// out: [`IndicatorBank::usable`]).
    pub fn set_present(&mut self, acc: [bool; N_WHEELSETS], gyro: [bool; N_WHEELSETS]) {
        let n_gyro = gyro.iter().filter(|g| **g).count();
        let both: [bool; N_WHEELSETS] = std::array::from_fn(|i| acc[i] && gyro[i]);
        let n_both = both.iter().filter(|g| **g).count();
        let scaled = |on: bool, n: usize| {
            if on && n > 0 {
                N_WHEELSETS as f64 / n as f64
            } else {
                0.0
            }
        };
        for i in 0..N_WHEELSETS {
            self.weight[N_WHEELSETS + i] = scaled(gyro[i], n_gyro);
            self.weight[3 * N_WHEELSETS + i] = scaled(both[i], n_both);
            self.weight[4 * N_WHEELSETS + i] = scaled(both[i], n_both);
        }
    }

    /// Whether `excitation` (a wheelset gyro) and `slip` (a wheelset with both an
    /// accelerometer and a gyro) can be computed with the sensors present.
    pub fn usable(&self) -> (bool, bool) {
        let any = |g: usize| (0..N_WHEELSETS).any(|i| self.weight[g * N_WHEELSETS + i] > 0.0);
        (any(1), any(3))
    }

    /// The parameters.
    pub fn params(&self) -> &IndicatorParams {
        &self.params
    }

    /// Index of the design speed nearest to `speed_mps`.
    fn kernel_index(&self, speed_mps: f64) -> usize {
        let mut best = 0;
        let mut d = f64::INFINITY;
        for (i, &v) in self.params.design_speeds_mps.iter().enumerate() {
            let e = (v - speed_mps).abs();
            if e < d {
                d = e;
                best = i;
            }
        }
        best
    }

    /// Pushes one sample: estimated yaw torques `torque_nm`, wheelset lateral
    /// accelerometers `acc_lat_mps2` and gyros `yaw_rate_radps`, speed, and the alignment
    /// at each wheelset when track data exist. All inputs must be finite.
    pub fn push(
        &mut self,
        torque_nm: &[f64; N_WHEELSETS],
        acc_lat_mps2: &[f64; N_WHEELSETS],
        yaw_rate_radps: &[f64; N_WHEELSETS],
        speed_mps: f64,
        alignment_m: Option<&[f64; N_WHEELSETS]>,
    ) -> &Indicators {
        self.row[..4].copy_from_slice(torque_nm);
        self.row[4..8].copy_from_slice(yaw_rate_radps);
        match alignment_m {
            Some(d) => self.row[8..12].copy_from_slice(d),
            None => self.row[8..12].iter_mut().for_each(|v| *v = 0.0),
        }
        let v = speed_mps.max(1.0);
        for i in 0..N_WHEELSETS {
            let ydot = self.integrators[i].push(acc_lat_mps2[i]);
            let psi = self.integrators[N_WHEELSETS + i].push(yaw_rate_radps[i]);
            self.row[12 + i] = ydot / v - psi;
            self.row[16 + i] = psi;
        }
        self.history.push(&self.row);
        let k = self.kernel_index(speed_mps);
        let taps = &self.kernels[k].taps;
        let mut var = [0.0; 5];
        for c in 0..N_CHANNELS {
            if alignment_m.is_none() && (8..12).contains(&c) {
                continue;
            }
            self.coef[c] = self.history.correlate(c, taps);
            let v = self.stats[c].push(self.coef[c]).variance;
            if self.weight[c] > 0.0 {
                var[c / 4] += self.weight[c] * v;
            }
        }
        // The AR model describes the torque's dynamics about its mean: an offset (a
        // sensor bias seen through the estimator, a steady curving torque) or a slow
        // drift is no mode of it and pulls the identified pole towards z = 1, so the
        // sum is high-passed first (measured on the held-out study of `just accept`:
        // ±10 mrad/s gyro and ±0.3 m/s² accelerometer offsets per sensor took this
        // indicator from 43.4 % to 29.0 % without, 43.3 % with the high-pass; ideal
        // sensors 43.4 % either way; the 0.1 Hz corner is 20× below the lowest band,
        // 2 Hz at 20 m/s).
        let total = self.ar_high_pass.push(torque_nm.iter().sum());
        if let Ok(Some(step)) = self.ar.push(total) {
            self.regressor = step.averaged_real_part_per_s;
        }
        let lg = |v: f64| if v > 0.0 { v.log10() } else { f64::NAN };
        self.out.wavelet_var = lg(var[0]);
        self.out.excitation = lg(var[1]);
        self.out.normalised = self.out.wavelet_var - self.out.excitation;
        self.out.regressor = self.regressor;
        self.out.track_gain = if alignment_m.is_some() {
            self.out.wavelet_var - lg(var[2])
        } else {
            f64::NAN
        };
        self.out.slip = lg(var[3]) - lg(var[4]);
        &self.out
    }

    /// The latest indicators.
    pub fn current(&self) -> &Indicators {
        &self.out
    }
}
