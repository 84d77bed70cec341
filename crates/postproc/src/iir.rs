//! Second-order IIR sections (biquads, transposed direct form II) and the Butterworth
//! low-pass as a cascade of them: the one implementation of a recursive filter in the
//! toolkit (the band-limited integrator of [`crate::traction`] and the anti-alias filter of
//! the measured-data resampler both run on [`Biquad`]).
//!
//! # Butterworth low-pass ([`butterworth_low_pass`])
//! The analogue prototype of order `n` (even) is the product of the sections
//! `ωc² / (s² + 2·sin(π(2k+1)/(2n))·ωc·s + ωc²)`, `k = 0 … n/2 − 1`, discretised by the
//! bilinear transform with the cut-off pre-warped (`ωc = (2/Ts)·tan(π·fc·Ts)`), so the
//! digital magnitude response is exactly
//!
//! ```text
//! |H(f)|² = 1 / (1 + (tan(π f Ts) / tan(π fc Ts))^(2n))
//! ```
//!
//! maximally flat (no pass-band ripple), −3.01 dB at `fc`, a zero of order `n` at the
//! Nyquist frequency, DC gain exactly 1. The low-frequency group delay is
//! [`Biquad::dc_group_delay_samples`] summed over the sections (close to the analogue
//! `Σ 2·sin(π(2k+1)/(2n)) / ωc`, i.e. `2.613/ωc` for `n = 4`).

use crate::error::{PostprocError, Result, check_sample_interval};
use num_complex::Complex64;

/// One second-order section `H(z) = (b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`.
///
/// The state of a running filter is kept by the caller (`[f64; 2]`, transposed direct
/// form II), so one design serves any number of channels without allocating.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    /// Numerator `[b0, b1, b2]`.
    pub b: [f64; 3],
    /// Denominator `[a1, a2]` (`a0` = 1).
    pub a: [f64; 2],
}

impl Biquad {
    /// One step: pushes `x[n]` through the section with state `state`, returns `y[n]`.
    #[inline]
    pub fn step(&self, state: &mut [f64; 2], x: f64) -> f64 {
        let y = self.b[0] * x + state[0];
        state[0] = self.b[1] * x - self.a[0] * y + state[1];
        state[1] = self.b[2] * x - self.a[1] * y;
        y
    }

    /// The gain at DC, `B(1)/A(1)`.
    pub fn dc_gain(&self) -> f64 {
        (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1])
    }

    /// The state the section holds after an infinitely long constant input `x` (so a
    /// filter started in it has no start-up transient for a signal starting at `x`).
    pub fn settled_state(&self, x: f64) -> [f64; 2] {
        let y = self.dc_gain() * x;
        [y - self.b[0] * x, self.b[2] * x - self.a[1] * y]
    }

    /// The complex frequency response at `f_hz` for the sample interval
    /// `sample_interval_s`.
    pub fn response(&self, f_hz: f64, sample_interval_s: f64) -> Complex64 {
        let z1 = Complex64::from_polar(1.0, -std::f64::consts::TAU * f_hz * sample_interval_s);
        let z2 = z1 * z1;
        (self.b[0] + self.b[1] * z1 + self.b[2] * z2) / (1.0 + self.a[0] * z1 + self.a[1] * z2)
    }

    /// The group delay at DC in samples, `Σ n·bₙ/Σ bₙ − Σ n·aₙ/Σ aₙ` (exact): a ramp
    /// through a section with DC gain 1 comes out delayed by exactly this, once settled.
    pub fn dc_group_delay_samples(&self) -> f64 {
        let b_sum = self.b[0] + self.b[1] + self.b[2];
        let a_sum = 1.0 + self.a[0] + self.a[1];
        (self.b[1] + 2.0 * self.b[2]) / b_sum - (self.a[0] + 2.0 * self.a[1]) / a_sum
    }
}

/// The Butterworth low-pass of even `order` (2 ..= 8) at `cutoff_hz` for the sample
/// interval `sample_interval_s`, as `order/2` biquads to run in cascade (see the module
/// docs for the response). The cut-off must lie strictly between 0 and the Nyquist
/// frequency.
///
/// # Errors
/// An invalid sample interval, an odd order or one outside 2 ..= 8, a cut-off outside
/// (0, Nyquist).
pub fn butterworth_low_pass(
    order: usize,
    cutoff_hz: f64,
    sample_interval_s: f64,
) -> Result<Vec<Biquad>> {
    let ts = check_sample_interval(sample_interval_s)?;
    if !(order.is_multiple_of(2) && (2..=8).contains(&order)) {
        return Err(PostprocError::ParameterOutOfRange {
            parameter: "order",
            value: order as f64,
            expected: "an even order in 2 ..= 8",
        });
    }
    if !(cutoff_hz.is_finite() && cutoff_hz > 0.0 && cutoff_hz < 0.5 / ts) {
        return Err(PostprocError::ParameterOutOfRange {
            parameter: "cutoff_hz",
            value: cutoff_hz,
            expected: "> 0 Hz and below the Nyquist frequency",
        });
    }
    // Pre-warped cut-off in units of 2/Ts: s = (1 − z⁻¹)/(1 + z⁻¹) after scaling by Ts/2.
    let w = (std::f64::consts::PI * cutoff_hz * ts).tan();
    let n = order as f64;
    Ok((0..order / 2)
        .map(|k| {
            let c = 2.0 * (std::f64::consts::PI * (2.0 * k as f64 + 1.0) / (2.0 * n)).sin();
            // (s² + c w s + w²) with s = (1 − z⁻¹)/(1 + z⁻¹), times (1 + z⁻¹)².
            let a0 = 1.0 + c * w + w * w;
            let g = w * w / a0;
            Biquad {
                b: [g, 2.0 * g, g],
                a: [2.0 * (w * w - 1.0) / a0, (1.0 - c * w + w * w) / a0],
            }
        })
        .collect())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn butterworth_matches_its_closed_form_magnitude() {
        let ts = 1e-3;
        let fc = 50.0;
        for order in [2, 4, 6] {
            let lp = butterworth_low_pass(order, fc, ts).unwrap();
            for f in [0.0, 5.0, 30.0, 50.0, 120.0, 400.0] {
                let h: Complex64 = lp.iter().map(|s| s.response(f, ts)).product();
                let r =
                    (std::f64::consts::PI * f * ts).tan() / (std::f64::consts::PI * fc * ts).tan();
                let expected = 1.0 / (1.0 + r.powi(2 * order as i32)).sqrt();
                assert!((h.norm() - expected).abs() < 1e-12, "order {order}, {f} Hz");
            }
            let dc: f64 = lp.iter().map(Biquad::dc_gain).product();
            assert!((dc - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn settled_state_and_dc_group_delay() {
        let ts = 1e-3;
        let lp = butterworth_low_pass(4, 50.0, ts).unwrap();
        // A constant from a settled state stays constant.
        for s in &lp {
            let mut st = s.settled_state(2.5);
            for _ in 0..10 {
                assert!((s.step(&mut st, 2.5) - 2.5).abs() < 1e-12);
            }
        }
        // A ramp comes out delayed by the DC group delay (analogue value 2.613/ωc).
        let delay: f64 = lp.iter().map(Biquad::dc_group_delay_samples).sum();
        let analogue = 2.6131259 / (std::f64::consts::TAU * 50.0) / ts;
        assert!(
            (delay - analogue).abs() < 0.02 * analogue,
            "{delay} {analogue}"
        );
        let mut states: Vec<[f64; 2]> = lp.iter().map(|s| s.settled_state(0.0)).collect();
        let mut y = 0.0;
        for n in 0..2000 {
            y = n as f64;
            for (s, st) in lp.iter().zip(states.iter_mut()) {
                y = s.step(st, y);
            }
        }
        assert!((1999.0 - y - delay).abs() < 1e-6, "{y} {delay}");
    }

    #[test]
    fn bad_designs_are_refused() {
        assert!(butterworth_low_pass(3, 10.0, 1e-3).is_err());
        assert!(butterworth_low_pass(4, 500.0, 1e-3).is_err());
        assert!(butterworth_low_pass(4, 0.0, 1e-3).is_err());
        assert!(butterworth_low_pass(4, 10.0, 0.0).is_err());
    }
}
