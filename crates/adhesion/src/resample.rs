//! `--resample HZ`: rows at any increasing times (a logger at another rate, or a
//! non-uniform one) put on the uniform grid `t0 + k/HZ`, row by row.
//!
//! # Method
//! 1. Linear interpolation of the input onto a fine uniform grid at `L × HZ`, with
//!    `L = ⌈input rate / HZ⌉` (at least the input's rate, so the interpolation loses
//!    nothing the input had; `L = 1` when the filter is off).
//! 2. The anti-alias low-pass on the fine grid: a 4th-order Butterworth
//!    ([`postproc::iir::butterworth_low_pass`], two biquads), cut-off
//!    `fc = cutoff_fraction × min(HZ, input rate)`.
//! 3. Every `L`-th fine sample is an output row.
//!
//! With the default `cutoff_fraction` 0.25 (`fc` = half the output Nyquist frequency):
//!
//! | quantity | value (fine rate ≫ fc; the bilinear transform only improves the stop band) |
//! |---|---|
//! | pass band | maximally flat, no ripple; magnitude² `1/(1 + (tan(πf/f_fine)/tan(πfc/f_fine))⁸)`: droop 0.0001 % at 0.2·fc, 0.2 % at 0.5·fc, 7.5 % at 0.8·fc, −3 dB at fc |
//! | attenuation at the output Nyquist `HZ/2` (= 2·fc) | ≥ 24 dB |
//! | attenuation at `HZ` (what aliases onto DC) | ≥ 48 dB |
//! | group delay at low frequency | `2.613/(2π·fc)` (8.3 ms at `HZ` = 200), compensated |
//!
//! Project choice: `fc` at 0.25 rather than 0.4 of the output rate, because a 4th order at
//! 0.4 attenuates the output Nyquist by only 8 dB; the vehicle's content the estimator
//! uses (below 20 Hz) is untouched at output rates ≥ 200 Hz (droop < 0.04 %); at 100 Hz,
//! 20 Hz is at 0.8·fc and drops 7.5 % — raise `cutoff_fraction` or the rate if that matters.
//!
//! **Delay compensation.** The filter is causal; its delay at low frequency is the DC
//! group delay `τ0` ([`Resampler::delay_s`]). The fine grid is placed `τ0` late
//! (`t0 + τ0 + j/f_fine`) and its samples are stamped `τ0` earlier, on `t0 + k/HZ`: a slow
//! signal comes out at its true time, and a ramp exactly (once settled). Above DC the
//! Butterworth's phase is not linear, so a sine at `f` is off its time by a little more
//! (`arg H(f)/(2πf) + τ0`: under 0.3 ms at `f = fc/5`, tested); what matters for a detector comparing
//! sensors is that **every channel, the speed included, passes the same filter** — pass
//! them all through one `Resampler`. The output ends `τ0` before the last input row.
//!
//! **Start and NaN.** Each channel's filter starts settled on its first value (no
//! start-up step). A fine sample interpolated from a NaN input (or lying in a hole
//! longer than `max_gap_s`, which is not interpolated) is NaN and the channel's output is
//! NaN; the channel's filter restarts, settled, at its next finite value. Other channels
//! are unaffected.
//!
//! # Parameters ([`ResampleParams`])
//!
//! | name | unit | default | accepted | why the default |
//! |---|---|---|---|---|
//! | `output_rate_hz` | Hz | — (required: `--resample HZ`) | 0 < x ≤ 100 000 | — |
//! | `anti_alias` | — | true | — | off only for plain linear interpolation (data already band-limited) |
//! | `cutoff_fraction` | fraction of `min(HZ, input rate)` | 0.25 | 0 < x ≤ 0.45 | see above |
//! | `max_gap_s` | s | 0.5 | 0 < x ≤ 60 | as `TimingPolicy::max_fill_s`: a hole the filter could predict through may be bridged; a longer one is not invented |
//!
//! Nothing is allocated per row after construction.

use crate::bail;
use crate::error::Result;
use postproc::iir::{Biquad, butterworth_low_pass};

/// Order of the anti-alias Butterworth (project choice: 4 gives ≥ 24 dB at the output
/// Nyquist with the cut-off at half of it, with a group delay of a few ms).
pub const ANTI_ALIAS_ORDER: usize = 4;

/// Largest fine-grid factor `L` (project choice: bounds the work per input row; 10 000
/// covers e.g. 1 MHz input to 100 Hz output).
pub const MAX_FINE_FACTOR: usize = 10_000;

/// What `--resample` does (see the module docs for the parameter table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResampleParams {
    /// Output rate, Hz.
    pub output_rate_hz: f64,
    /// Low-pass before sampling the output grid (off: plain linear interpolation).
    pub anti_alias: bool,
    /// Cut-off as a fraction of the lower of the output and input rates.
    pub cutoff_fraction: f64,
    /// Longest time between input rows bridged by interpolation, s; a longer hole gives
    /// NaN rows.
    pub max_gap_s: f64,
}

impl ResampleParams {
    /// The defaults for an output rate.
    pub fn new(output_rate_hz: f64) -> Self {
        Self {
            output_rate_hz,
            anti_alias: true,
            cutoff_fraction: 0.25,
            max_gap_s: 0.5,
        }
    }

    /// Checks the values against their accepted ranges.
    ///
    /// # Errors
    /// A value outside its range; the message names it and the range.
    pub fn check(&self) -> Result<()> {
        let r = self.output_rate_hz;
        if !(r.is_finite() && r > 0.0 && r <= 1e5) {
            bail!("resample rate {r} Hz: accepted 0 < HZ ≤ 100000");
        }
        let c = self.cutoff_fraction;
        if !(c.is_finite() && c > 0.0 && c <= 0.45) {
            bail!("resample cutoff_fraction = {c}: accepted 0 < cutoff_fraction ≤ 0.45");
        }
        let g = self.max_gap_s;
        if !(g.is_finite() && g > 0.0 && g <= 60.0) {
            bail!("resample max_gap_s = {g} s: accepted 0 < max_gap_s ≤ 60 s");
        }
        Ok(())
    }
}

/// The streaming resampler (see the module docs).
#[derive(Debug, Clone)]
pub struct Resampler {
    params: ResampleParams,
    n: usize,
    fine_factor: u64,
    fine_dt_s: f64,
    cutoff_hz: f64,
    delay_s: f64,
    sections: Vec<Biquad>,
    /// Per channel, per section.
    states: Vec<[f64; 2]>,
    live: Vec<bool>,
    t0: f64,
    started: bool,
    prev_t: f64,
    prev: Vec<f64>,
    next_fine: u64,
    out: Vec<f64>,
}

impl Resampler {
    /// A resampler for `n_channels` channels whose input rows are about
    /// `input_interval_s` apart (their mean or median interval, e.g.
    /// [`crate::timing::estimate_interval`]; it sets the fine grid and caps the cut-off).
    /// The first row pushed sets `t0`.
    ///
    /// # Errors
    /// Parameters outside their ranges, `n_channels` 0, an invalid interval.
    pub fn new(params: &ResampleParams, n_channels: usize, input_interval_s: f64) -> Result<Self> {
        params.check()?;
        if n_channels == 0 {
            bail!("resample: needs at least one channel");
        }
        if !(input_interval_s.is_finite() && input_interval_s > 0.0) {
            bail!("resample: input interval {input_interval_s} s must be finite and > 0");
        }
        let f_out = params.output_rate_hz;
        let f_in = 1.0 / input_interval_s;
        let (fine_factor, sections) = if params.anti_alias {
            let l = (f_in / f_out).ceil().max(1.0);
            if l > MAX_FINE_FACTOR as f64 {
                bail!(
                    "resample: input at {f_in} Hz to {f_out} Hz is a factor {l} (accepted ≤ {MAX_FINE_FACTOR}); resample in two steps"
                );
            }
            let l = l as u64;
            let fc = params.cutoff_fraction * f_out.min(f_in);
            let fine_dt = 1.0 / (l as f64 * f_out);
            (l, butterworth_low_pass(ANTI_ALIAS_ORDER, fc, fine_dt)?)
        } else {
            (1, Vec::new())
        };
        let fine_dt_s = 1.0 / (fine_factor as f64 * f_out);
        let delay_s = sections
            .iter()
            .map(Biquad::dc_group_delay_samples)
            .sum::<f64>()
            * fine_dt_s;
        Ok(Self {
            params: *params,
            n: n_channels,
            fine_factor,
            fine_dt_s,
            cutoff_hz: if params.anti_alias {
                params.cutoff_fraction * f_out.min(f_in)
            } else {
                f64::INFINITY
            },
            delay_s,
            states: vec![[0.0; 2]; n_channels * sections.len()],
            sections,
            live: vec![false; n_channels],
            t0: 0.0,
            started: false,
            prev_t: 0.0,
            prev: vec![f64::NAN; n_channels],
            next_fine: 0,
            out: vec![f64::NAN; n_channels],
        })
    }

    /// The low-frequency delay compensated (the output's latency behind the input), s.
    pub fn delay_s(&self) -> f64 {
        self.delay_s
    }

    /// The anti-alias cut-off, Hz (infinite with `anti_alias` off).
    pub fn cutoff_hz(&self) -> f64 {
        self.cutoff_hz
    }

    /// The fine grid's interval, s.
    pub fn fine_interval_s(&self) -> f64 {
        self.fine_dt_s
    }

    /// The parameters.
    pub fn params(&self) -> &ResampleParams {
        &self.params
    }

    /// Pushes one input row (time `t_s`, one value per channel; NaN allowed) and calls
    /// `emit(time_s, values)` for every output row it completes, in order. `at()` names
    /// the row in a refusal (called only then).
    ///
    /// # Errors
    /// A wrong number of values, a non-finite time, a time not after the previous row's
    /// (duplicate or out of order); whatever `emit` returns.
    pub fn push(
        &mut self,
        t_s: f64,
        values: &[f64],
        at: impl FnOnce() -> String,
        mut emit: impl FnMut(f64, &[f64]) -> Result<()>,
    ) -> Result<()> {
        if values.len() != self.n {
            bail!(
                "{}: {} values for a resampler of {} channels",
                at(),
                values.len(),
                self.n
            );
        }
        if !t_s.is_finite() {
            bail!("{}: time_s = {t_s} is not a finite number", at());
        }
        if !self.started {
            self.started = true;
            self.t0 = t_s;
            self.prev_t = t_s;
            self.prev.copy_from_slice(values);
        } else if t_s == self.prev_t {
            bail!(
                "{}: time_s = {t_s} repeats the previous row's time (duplicate timestamp); times must increase",
                at()
            );
        } else if t_s < self.prev_t {
            bail!(
                "{}: time_s = {t_s} is before the previous row's {} (out of order); times must increase",
                at(),
                self.prev_t
            );
        }
        let span = t_s - self.prev_t;
        let bridged = span <= self.params.max_gap_s;
        let n_sec = self.sections.len();
        loop {
            let tau = self.t0 + self.delay_s + self.next_fine as f64 * self.fine_dt_s;
            if tau > t_s {
                break;
            }
            let w = if span > 0.0 {
                (tau - self.prev_t) / span
            } else {
                1.0
            };
            let emit_now = self.next_fine.is_multiple_of(self.fine_factor);
            for (c, (&a, &b)) in self.prev.iter().zip(values).enumerate() {
                let x = if bridged { a + w * (b - a) } else { f64::NAN };
                let y = if x.is_nan() {
                    self.live[c] = false;
                    f64::NAN
                } else {
                    let st = &mut self.states[c * n_sec..(c + 1) * n_sec];
                    if !self.live[c] {
                        self.live[c] = true;
                        for (s, b) in st.iter_mut().zip(&self.sections) {
                            *s = b.settled_state(x);
                        }
                    }
                    let mut y = x;
                    for (s, b) in st.iter_mut().zip(&self.sections) {
                        y = b.step(s, y);
                    }
                    y
                };
                if emit_now {
                    self.out[c] = y;
                }
            }
            if emit_now {
                let k = self.next_fine / self.fine_factor;
                emit(self.t0 + k as f64 / self.params.output_rate_hz, &self.out)?;
            }
            self.next_fine += 1;
        }
        self.prev_t = t_s;
        self.prev.copy_from_slice(values);
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use rand_chacha::rand_core::{Rng as _, SeedableRng as _};
    use std::f64::consts::{PI, TAU};

    fn collect(r: &mut Resampler, rows: &[(f64, Vec<f64>)]) -> Vec<(f64, Vec<f64>)> {
        let mut out = Vec::new();
        for (t, v) in rows {
            r.push(*t, v, String::new, |t, y| {
                out.push((t, y.to_vec()));
                Ok(())
            })
            .unwrap();
        }
        out
    }

    fn sine_rows(f_hz: f64, fs: f64, secs: f64) -> Vec<(f64, Vec<f64>)> {
        (0..(secs * fs) as usize)
            .map(|k| {
                let t = 0.25 + k as f64 / fs;
                (t, vec![(TAU * f_hz * t).sin()])
            })
            .collect()
    }

    #[test]
    fn a_sine_below_cutoff_passes_with_the_closed_form_gain_and_delay() {
        let p = ResampleParams::new(200.0);
        let mut r = Resampler::new(&p, 1, 1e-3).unwrap();
        assert_eq!(r.cutoff_hz(), 50.0);
        assert!((r.fine_interval_s() - 1e-3).abs() < 1e-15);
        // The documented low-frequency delay: 2.613/(2π fc) = 8.3 ms.
        assert!(
            (r.delay_s() - 2.6131 / (TAU * 50.0)).abs() < 2e-4,
            "{}",
            r.delay_s()
        );
        let f = 10.0;
        let out = collect(&mut r, &sine_rows(f, 1000.0, 3.0));
        let ts = 1e-3;
        let lp = butterworth_low_pass(4, 50.0, ts).unwrap();
        let h = lp
            .iter()
            .map(|s| s.response(f, ts))
            .reduce(|a, b| a * b)
            .unwrap();
        let ratio = (PI * f * ts).tan() / (PI * 50.0 * ts).tan();
        let gain = 1.0 / (1.0 + ratio.powi(8)).sqrt();
        assert!((h.norm() - gain).abs() < 1e-12);
        let phase = h.arg() + TAU * f * r.delay_s();
        // The residual time offset of a sine at fc/5 after compensation: under 0.3 ms.
        assert!((phase / (TAU * f)).abs() < 3e-4, "{}", phase / (TAU * f));
        for (t, y) in out.iter().filter(|(t, _)| *t > 0.75) {
            let expected = gain * (TAU * f * t + phase).sin();
            // Linear interpolation onto the offset fine grid: (2πf/fs)²/8 ≈ 5e-4.
            assert!(
                (y[0] - expected).abs() < 1.5e-3,
                "t {t}: {} {expected}",
                y[0]
            );
        }
        // Rows on the grid t0 + k/HZ.
        assert!(
            out.iter()
                .enumerate()
                .all(|(k, (t, _))| (t - (0.25 + k as f64 / 200.0)).abs() < 1e-12)
        );
    }

    #[test]
    fn a_tone_above_the_output_nyquist_is_attenuated() {
        let p = ResampleParams::new(200.0);
        let r = Resampler::new(&p, 1, 1e-3).unwrap();
        for f in [100.0, 150.0, 200.0] {
            let out = collect(&mut r.clone(), &sine_rows(f, 1000.0, 3.0));
            let peak = out
                .iter()
                .filter(|(t, _)| *t > 1.0)
                .map(|(_, y)| y[0].abs())
                .fold(0.0, f64::max);
            let db = 20.0 * peak.log10();
            let documented = if f < 200.0 { -24.0 } else { -48.0 };
            assert!(db < documented, "{f} Hz: {db} dB");
        }
    }

    #[test]
    fn without_the_filter_it_is_linear_interpolation() {
        let mut p = ResampleParams::new(150.0);
        p.anti_alias = false;
        let mut r = Resampler::new(&p, 2, 1.0 / 200.0).unwrap();
        assert_eq!(r.delay_s(), 0.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let rows: Vec<(f64, Vec<f64>)> = (0..400)
            .map(|k| {
                let a = (rng.next_u64() % 1000) as f64 / 100.0;
                (1.0 + k as f64 / 200.0, vec![a, -2.0 * a])
            })
            .collect();
        let out = collect(&mut r, &rows);
        assert_eq!(out.len(), 300); // 1 + k/150 ≤ 2.995
        for (t, y) in &out {
            let i = rows.partition_point(|(x, _)| x <= t) - 1;
            let (ta, va) = &rows[i];
            let lerp = |c: usize| match rows.get(i + 1) {
                Some((tb, vb)) => va[c] + (t - ta) / (tb - ta) * (vb[c] - va[c]),
                None => va[c],
            };
            // Exact up to the rounding of times near 2 s over 5 ms steps.
            assert!((y[0] - lerp(0)).abs() < 1e-10 && (y[1] - lerp(1)).abs() < 1e-10);
        }
        // Same rate, aligned: the input itself.
        p.output_rate_hz = 200.0;
        let out = collect(&mut Resampler::new(&p, 2, 1.0 / 200.0).unwrap(), &rows);
        assert_eq!(out.len(), rows.len());
        assert!(
            out.iter()
                .zip(&rows)
                .all(|(o, i)| (o.1[0] - i.1[0]).abs() < 1e-12)
        );
    }

    #[test]
    fn a_ramp_sampled_non_uniformly_comes_out_exact() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let mut t = 0.0;
        let mut rows = Vec::new();
        while t < 4.0 {
            rows.push((t, vec![3.0 + 2.0 * t, 7.0]));
            t += 0.0005 + (rng.next_u64() % 1000) as f64 * 1e-6; // 0.5–1.5 ms
        }
        let p = ResampleParams::new(100.0);
        let mut r = Resampler::new(&p, 2, 1e-3).unwrap();
        let out = collect(&mut r, &rows);
        assert!(out.len() > 390);
        for (t, y) in out.iter().filter(|(t, _)| *t > 0.5) {
            assert!((y[0] - (3.0 + 2.0 * t)).abs() < 1e-9, "{t}: {}", y[0]);
            assert!((y[1] - 7.0).abs() < 1e-12);
        }
    }

    #[test]
    fn nan_inputs_blank_their_channel_only_and_the_filter_restarts() {
        let p = ResampleParams::new(200.0);
        let mut r = Resampler::new(&p, 2, 1e-3).unwrap();
        let rows: Vec<(f64, Vec<f64>)> = (0..3000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let b = if (1000..1100).contains(&k) {
                    f64::NAN
                } else {
                    5.0
                };
                (t, vec![1.0, b])
            })
            .collect();
        let out = collect(&mut r, &rows);
        for (t, y) in &out {
            assert!((y[0] - 1.0).abs() < 1e-12);
            // NaN over the fine samples that touch a NaN row (shifted by the delay).
            let touches = *t + r.delay_s() > 0.999 && *t + r.delay_s() < 1.1;
            assert_eq!(y[1].is_nan(), touches, "{t}");
            if !touches {
                assert!((y[1] - 5.0).abs() < 1e-12);
            }
        }
        // A hole longer than max_gap_s is not bridged.
        let mut r = Resampler::new(&p, 1, 1e-3).unwrap();
        let out = collect(
            &mut r,
            &[(0.0, vec![1.0]), (0.001, vec![1.0]), (1.0, vec![1.0])],
        );
        assert!(!out.is_empty() && out.iter().all(|(_, y)| y[0].is_nan()));
    }

    #[test]
    fn bad_rows_and_parameters_are_refused() {
        let p = ResampleParams::new(200.0);
        let mut r = Resampler::new(&p, 1, 1e-3).unwrap();
        let line = || "x.csv: line 4".to_string();
        r.push(0.0, &[1.0], line, |_, _| Ok(())).unwrap();
        let e = r
            .push(0.0, &[1.0], line, |_, _| Ok(()))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 4") && e.contains("duplicate"), "{e}");
        let e = r
            .push(-1.0, &[1.0], line, |_, _| Ok(()))
            .unwrap_err()
            .to_string();
        assert!(e.contains("out of order"), "{e}");
        assert!(r.push(1.0, &[1.0, 2.0], line, |_, _| Ok(())).is_err());
        for bad in [0.0, f64::NAN, 2e5] {
            assert!(Resampler::new(&ResampleParams::new(bad), 1, 1e-3).is_err());
        }
        let mut q = ResampleParams::new(200.0);
        q.cutoff_fraction = 0.5;
        assert!(q.check().unwrap_err().to_string().contains("accepted"));
    }
}
