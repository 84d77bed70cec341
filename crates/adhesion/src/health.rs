//! Dead-sensor detection on measured data: a channel that sticks, streams NaN or sits
//! clipped at its range is latched as faulted, so the estimator treats it as absent from
//! then on and the rest carries on.
//!
//! Per sample, per channel, O(1), nothing allocated after construction:
//!
//! * **Stuck**: the value stays within `stuck_range` of itself (`max − min` of the run)
//!   for `stuck_s` of *active* samples. Assumed: at speed, track excitation and noise make
//!   every working sensor change every few samples; a quantised MEMS output repeats for a
//!   few samples only (at a quantum of 1/8 of the noise rms, two equal neighbours are ~4 %
//!   likely, 200 in a row never). At standstill (`active = false`) a real sensor may be
//!   quiet, so the run is paused: inactive samples do not lengthen it, but one that moves
//!   still breaks it.
//! * **NaN stream**: NaN for `nan_s` without a break. Shorter NaN runs are ordinary gaps
//!   the filter predicts through. A sample where *every* channel is NaN (a row filled by
//!   [`crate::timing::TimeGrid`]) is a timing gap, not a sensor's: it neither lengthens
//!   nor breaks any run.
//! * **Saturated**: a sample "on the rail" equals exactly the channel's running maximum or
//!   minimum so far, which differ (a clipped signal returns to the same extreme again and
//!   again; ordinary peaks set new, different extremes and almost never revisit one). A
//!   leaky count of rail samples (memory `saturation_window_s`) reaching
//!   `saturation_fraction` of the window is the fault: a signal clipped continuously is
//!   caught after `−ln(1 − fraction) × window` (0.105 s with the defaults), one clipped on
//!   a fraction `p` of its samples when `p ≥ fraction`; an occasional clipped peak is not a
//!   dead sensor.
//!
//! A faulted channel stays faulted ([`SensorHealth::is_faulted`], [`SensorHealth::faulted`]);
//! each fault is reported once ([`SensorHealth::push`]).
//!
//! # Parameters ([`HealthParams`])
//!
//! | name | unit | default | accepted | why the default |
//! |---|---|---|---|---|
//! | `stuck_s` | s | 1.0 | ≥ 2 samples, ≤ 600 | a working sensor at speed never repeats for 1 s (see above); short enough to exclude a dead one before it biases the estimate much |
//! | `stuck_range` | channel unit | 0.0 | ≥ 0, finite | exact repeats only (the values are as logged); set it to one quantum for a part whose stuck output flickers by one LSB — one value for all channels, so only when their quanta are alike |
//! | `nan_s` | s | 1.0 | ≥ 2 samples, ≤ 600 | twice `TimingPolicy::max_fill_s` (0.5 s): longer than any gap the filter is meant to predict through |
//! | `saturation_window_s` | s | 1.0 | ≥ 10 samples, ≤ 600 | a few periods of the vehicle's lateral modes (≥ 1 Hz) |
//! | `saturation_fraction` | — | 0.1 | 0 < x ≤ 1 | a tenth of the samples on one extreme; noise with a quantum of 1/8 rms revisits its extreme a handful of times in 10 minutes |

use crate::bail;
use crate::error::Result;

/// The kind of a dead sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultKind {
    /// The value did not change for `stuck_s`.
    Stuck,
    /// NaN for `nan_s`.
    NanStream,
    /// Sitting on its own extreme (clipped at its range).
    Saturated,
}

impl std::fmt::Display for FaultKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Stuck => "stuck",
            Self::NanStream => "NaN stream",
            Self::Saturated => "saturated",
        })
    }
}

/// A fault detected on one channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorFault {
    /// The channel (index into the values pushed).
    pub channel: usize,
    /// What is wrong.
    pub kind: FaultKind,
    /// Sample at which it was detected (pushes counted from 0).
    pub sample: u64,
    /// That sample's time since the first sample, s (`sample × dt`).
    pub time_s: f64,
    /// The value it stuck or clipped at (NaN for a NaN stream).
    pub value: f64,
    /// How long the condition had lasted when detected, s (for saturation: the window).
    pub duration_s: f64,
}

impl SensorFault {
    /// A message-ready sentence naming the channel `name`.
    pub fn describe(&self, name: &str) -> String {
        let what = match self.kind {
            FaultKind::Stuck => format!("stuck at {} for {:.2} s", self.value, self.duration_s),
            FaultKind::NanStream => format!("NaN for {:.2} s", self.duration_s),
            FaultKind::Saturated => format!(
                "saturated: sitting on its extreme {} (clipped at its range?) in the last {:.2} s",
                self.value, self.duration_s
            ),
        };
        format!(
            "sensor '{name}' {what} (detected at sample {}, t = {:.3} s): excluded from then on",
            self.sample, self.time_s
        )
    }
}

impl std::fmt::Display for SensorFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(&format!("channel {}", self.channel)))
    }
}

/// Parameters of the dead-sensor tests (see the module docs for the table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HealthParams {
    /// Active time without change that makes a channel stuck, s.
    pub stuck_s: f64,
    /// Largest `max − min` of a stuck run, in the channel's unit.
    pub stuck_range: f64,
    /// NaN time that makes a NaN stream, s.
    pub nan_s: f64,
    /// Memory of the rail-sample count, s.
    pub saturation_window_s: f64,
    /// Fraction of the window on the rail that makes a channel saturated.
    pub saturation_fraction: f64,
}

impl Default for HealthParams {
    fn default() -> Self {
        Self {
            stuck_s: 1.0,
            stuck_range: 0.0,
            nan_s: 1.0,
            saturation_window_s: 1.0,
            saturation_fraction: 0.1,
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Channel {
    run_min: f64,
    run_max: f64,
    run_len: u64,
    nan_len: u64,
    max: f64,
    min: f64,
    rail: f64,
    fault: Option<SensorFault>,
    reported: bool,
}

impl Channel {
    const NEW: Self = Self {
        run_min: f64::NAN,
        run_max: f64::NAN,
        run_len: 0,
        nan_len: 0,
        max: f64::NAN,
        min: f64::NAN,
        rail: 0.0,
        fault: None,
        reported: false,
    };
}

/// Dead-sensor detection for `n` channels (see the module docs).
#[derive(Debug, Clone)]
pub struct SensorHealth {
    params: HealthParams,
    dt_s: f64,
    stuck_samples: u64,
    nan_samples: u64,
    rail_lambda: f64,
    rail_threshold: f64,
    channels: Vec<Channel>,
    sample: u64,
}

impl SensorHealth {
    /// Detection for `n_channels` channels sampled every `dt_s`.
    ///
    /// # Errors
    /// A parameter outside its range (named, with the range), `n_channels` 0 or
    /// `dt_s` not finite and > 0.
    pub fn new(params: &HealthParams, n_channels: usize, dt_s: f64) -> Result<Self> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            bail!("sensor health: sample interval {dt_s} s must be finite and > 0");
        }
        if n_channels == 0 {
            bail!("sensor health: needs at least one channel");
        }
        let samples = |name: &str, v: f64, min: u64| -> Result<u64> {
            if !(v.is_finite() && v <= 600.0 && (v / dt_s).round() >= min as f64) {
                bail!(
                    "sensor health {name} = {v} s: accepted {} s (≥ {min} samples at {dt_s} s) ≤ {name} ≤ 600 s",
                    min as f64 * dt_s
                );
            }
            Ok((v / dt_s).round() as u64)
        };
        let stuck_samples = samples("stuck_s", params.stuck_s, 2)?;
        let nan_samples = samples("nan_s", params.nan_s, 2)?;
        let window = samples("saturation_window_s", params.saturation_window_s, 10)?;
        if !(params.stuck_range.is_finite() && params.stuck_range >= 0.0) {
            bail!(
                "sensor health stuck_range = {}: accepted finite ≥ 0",
                params.stuck_range
            );
        }
        let f = params.saturation_fraction;
        if !(f.is_finite() && f > 0.0 && f <= 1.0) {
            bail!("sensor health saturation_fraction = {f}: accepted 0 < saturation_fraction ≤ 1");
        }
        let rail_lambda = 1.0 - 1.0 / window as f64;
        Ok(Self {
            params: *params,
            dt_s,
            stuck_samples,
            nan_samples,
            rail_lambda,
            // The leaky count of a stream always on the rail tends to the window length.
            rail_threshold: f * window as f64,
            channels: vec![Channel::NEW; n_channels],
            sample: 0,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &HealthParams {
        &self.params
    }

    /// Whether channel `k` is faulted (latched); false for an index out of range.
    pub fn is_faulted(&self, k: usize) -> bool {
        self.channels.get(k).is_some_and(|c| c.fault.is_some())
    }

    /// The faulted channels, one flag per channel (an iterator, nothing allocated).
    pub fn faulted(&self) -> impl Iterator<Item = bool> + '_ {
        self.channels.iter().map(|c| c.fault.is_some())
    }

    /// The fault of channel `k`, if any.
    pub fn fault(&self, k: usize) -> Option<&SensorFault> {
        self.channels.get(k).and_then(|c| c.fault.as_ref())
    }

    /// A fault detected but not yet returned (several channels faulting on one sample:
    /// [`SensorHealth::push`] returns one, this the others; call it until `None`).
    pub fn pending_fault(&mut self) -> Option<SensorFault> {
        let c = self
            .channels
            .iter_mut()
            .find(|c| c.fault.is_some() && !c.reported)?;
        c.reported = true;
        c.fault
    }

    /// Pushes one sample (one value per channel, NaN for missing; `active` false e.g. at
    /// standstill pauses the stuck test) and returns a newly detected fault, once. Values
    /// beyond the number of channels are ignored, missing ones count as NaN.
    pub fn push(&mut self, values: &[f64], active: bool) -> Option<SensorFault> {
        let sample = self.sample;
        self.sample += 1;
        let n = self.channels.len();
        if (0..n).all(|k| values.get(k).is_none_or(|v| v.is_nan())) {
            return self.pending_fault();
        }
        let time_s = sample as f64 * self.dt_s;
        for (k, c) in self.channels.iter_mut().enumerate() {
            if c.fault.is_some() {
                continue;
            }
            let v = values.get(k).copied().unwrap_or(f64::NAN);
            let fault = |kind, value, duration_s| SensorFault {
                channel: k,
                kind,
                sample,
                time_s,
                value,
                duration_s,
            };
            if v.is_nan() {
                c.nan_len += 1;
                c.rail *= self.rail_lambda;
                if c.nan_len >= self.nan_samples {
                    c.fault = Some(fault(
                        FaultKind::NanStream,
                        f64::NAN,
                        c.nan_len as f64 * self.dt_s,
                    ));
                }
                continue;
            }
            c.nan_len = 0;
            // Saturation: on the running extreme, which is not degenerate.
            let on_rail = c.max > c.min && (v == c.max || v == c.min);
            c.rail = c.rail * self.rail_lambda + f64::from(u8::from(on_rail));
            // f64::max/min ignore the NaN of a channel's start.
            c.max = c.max.max(v);
            c.min = c.min.min(v);
            if on_rail && c.rail >= self.rail_threshold {
                c.fault = Some(fault(
                    FaultKind::Saturated,
                    v,
                    self.params.saturation_window_s,
                ));
                continue;
            }
            // Stuck: the run's range.
            let lo = c.run_min.min(v);
            let hi = c.run_max.max(v);
            if c.run_len == 0 || hi - lo > self.params.stuck_range {
                c.run_min = v;
                c.run_max = v;
                c.run_len = u64::from(active);
            } else {
                c.run_min = lo;
                c.run_max = hi;
                c.run_len += u64::from(active);
            }
            if c.run_len >= self.stuck_samples {
                c.fault = Some(fault(FaultKind::Stuck, v, c.run_len as f64 * self.dt_s));
            }
        }
        self.pending_fault()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use rand_chacha::rand_core::{Rng as _, SeedableRng as _};
    use std::f64::consts::TAU;

    const DT: f64 = 0.005;

    /// Seeded Gaussian noise (Box–Muller).
    fn gauss(rng: &mut rand_chacha::ChaCha8Rng) -> f64 {
        let u = ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let v = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        (-2.0 * u.ln()).sqrt() * (TAU * v).cos()
    }

    /// 14 channels of noise + sines; channel 3 quantised at 1/8 of the noise rms.
    fn signals(seed: u64) -> impl FnMut(u64) -> [f64; 14] {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        move |n| {
            let t = n as f64 * DT;
            std::array::from_fn(|k| {
                let s = 2.0 * (TAU * (0.5 + 0.3 * k as f64) * t).sin() + gauss(&mut rng);
                if k == 3 { (s * 8.0).round() / 8.0 } else { s }
            })
        }
    }

    fn health(n: usize) -> SensorHealth {
        SensorHealth::new(&HealthParams::default(), n, DT).unwrap()
    }

    #[test]
    fn ten_minutes_of_noisy_signals_raise_nothing() {
        let mut h = health(14);
        let mut s = signals(11);
        for n in 0..120_000u64 {
            // A station stop in the middle: inactive.
            let active = !(50_000..56_000).contains(&n);
            assert_eq!(h.push(&s(n), active), None, "sample {n}");
        }
        assert!(h.faulted().all(|f| !f));
    }

    #[test]
    fn a_stuck_channel_is_caught_after_stuck_s_of_active_samples() {
        let mut h = health(14);
        let mut s = signals(12);
        let mut faults = Vec::new();
        for n in 0..2000u64 {
            let mut v = s(n);
            if n >= 600 {
                v[5] = 0.125;
            }
            // Paused for 100 samples: not counted.
            let active = !(700..800).contains(&n);
            faults.extend(h.push(&v, active));
        }
        assert_eq!(faults.len(), 1);
        let f = faults[0];
        assert_eq!((f.channel, f.kind), (5, FaultKind::Stuck));
        // 200 active samples from sample 600, 100 of them paused: sample 600 + 299.
        assert_eq!(f.sample, 899);
        assert!((f.duration_s - 1.0).abs() < 1e-12);
        assert!(h.is_faulted(5) && !h.is_faulted(4));
        assert!(f.describe("ws2_yaw_rate_radps").contains("stuck at 0.125"));
    }

    #[test]
    fn a_nan_stream_is_caught_and_a_short_gap_is_not() {
        let mut h = health(14);
        let mut s = signals(13);
        let mut faults = Vec::new();
        for n in 0..3000u64 {
            let mut v = s(n);
            if (100..199).contains(&n) {
                v[2] = f64::NAN; // 99 samples < 1 s: a gap
            }
            if (1000..1300).contains(&n) {
                v = [f64::NAN; 14]; // a filled row stretch: timing, not sensors
            }
            if n >= 2000 {
                v[7] = f64::NAN;
            }
            faults.extend(h.push(&v, true));
        }
        assert_eq!(faults.len(), 1);
        assert_eq!(
            (faults[0].channel, faults[0].kind),
            (7, FaultKind::NanStream)
        );
        assert_eq!(faults[0].sample, 2199);
    }

    #[test]
    fn a_clipped_channel_is_saturated_and_latched() {
        let mut h = health(14);
        let mut s = signals(14);
        let mut faults = Vec::new();
        for n in 0..4000u64 {
            let mut v = s(n);
            // The part clips at ±1.5; the signal reaches ±1.1 before sample 2000 (noise
            // touches the rail now and then), ±3.5 after (a rougher track).
            let gain = if n < 2000 { 0.3 } else { 1.0 };
            v[9] = (gain * v[9]).clamp(-1.5, 1.5);
            faults.extend(h.push(&v, true));
        }
        assert_eq!(faults.len(), 1, "{faults:?}");
        let f = faults[0];
        assert_eq!((f.channel, f.kind), (9, FaultKind::Saturated));
        assert!(f.value.abs() == 1.5);
        assert!(f.sample >= 2000 && f.sample < 2400, "{}", f.sample);
        // Latched: a recovered signal stays faulted and is not reported again.
        for n in 4000..5000u64 {
            assert_eq!(h.push(&s(n), true), None);
        }
        assert!(h.is_faulted(9));
        // Pinned at the rail: caught at the ⌈ln(0.9)/ln(1 − 1/200)⌉ = 22nd sample on it.
        let mut h = health(1);
        let mut s = signals(15);
        let first = (0..1000u64)
            .find_map(|n| h.push(&[if n < 500 { s(n)[0] } else { 9.0 }], true))
            .unwrap();
        assert_eq!(first.kind, FaultKind::Saturated);
        // Sample 500 sets the new maximum, 501.. are on it.
        assert_eq!(first.sample, 500 + 22);
    }

    #[test]
    fn simultaneous_faults_are_all_reported_and_parameters_checked() {
        let mut h = health(3);
        let mut got = Vec::new();
        for _ in 0..300 {
            got.extend(h.push(&[1.0, 2.0, f64::NAN], true));
            while let Some(f) = h.pending_fault() {
                got.push(f);
            }
        }
        let mut kinds: Vec<_> = got.iter().map(|f| (f.channel, f.kind)).collect();
        kinds.sort_by_key(|k| k.0);
        assert_eq!(
            kinds,
            [
                (0, FaultKind::Stuck),
                (1, FaultKind::Stuck),
                (2, FaultKind::NanStream)
            ]
        );
        let bad = HealthParams {
            stuck_s: 0.001,
            ..HealthParams::default()
        };
        let e = SensorHealth::new(&bad, 14, DT).unwrap_err().to_string();
        assert!(e.contains("stuck_s") && e.contains("accepted"), "{e}");
        let bad = HealthParams {
            saturation_fraction: 0.0,
            ..HealthParams::default()
        };
        assert!(SensorHealth::new(&bad, 14, DT).is_err());
    }
}
