//! Traction (linear creep) coefficient identification over a moving window.
//!
//! # Model (the paper's eqs. 10–11; domain note §4)
//! For one wheelset on straight track with linear creep,
//! `F = −2·f22·(ẏ/V − ψ) − K_gy·(y − d)` and `M = −2·f11·l·(l·ψ̇/V + λ·(y − d)/r0)`.
//! The identification model drops the gravitational term and fits, by least squares over a
//! trailing window (the paper: 5 s),
//!
//! ```text
//! F = θ1·ẏ + θ2·ψ          M = θ3·ψ̇ + θ4·(y − d)
//! ```
//!
//! so that `f22 = −θ1·V/2 = θ2/2` and `f11 = −θ3·V/(2·l²) = −θ4·r0/(2·λ·l)`. Each
//! coefficient thus has two estimates; their **consistency** is reported as the signed
//! relative difference `(a − b)/((|a| + |b|)/2)` (0 when both are 0; 0.1 means the two
//! differ by 10 % of their mean size).
//!
//! # Sign conventions
//! As in the domain note: `F` and `M` are the forces the rails exert on the wheelset (the
//! combined creep + gravitational quantities the estimator outputs), `y` lateral
//! displacement, `ψ` yaw angle, `d` alignment irregularity, all in the same frame.
//!
//! # Kinematics from the wheelset's own sensors
//! [`BandLimitedIntegrator`] turns a lateral accelerometer (m/s²) into `ẏ` and a yaw gyro
//! (rad/s) into `ψ` with `H(s) = s/(s² + √2·ω_c·s + ω_c²)`: an integrator `1/s` times a
//! second-order Butterworth high-pass at the corner `f_c = ω_c/2π` (default 0.1 Hz), so
//! sensor bias and drift do not accumulate. Discretised by the bilinear transform. Above
//! the corner its phase leads the true integral by about `√2·f_c/f` rad (0.07 rad at 2 Hz)
//! and its gain is within `(f_c/f)²`; its start-up transient decays with time constant
//! `1/(ω_c/√2)` ≈ 2.3 s. Passing `F` through the same high-pass
//! ([`BandLimitedIntegrator::high_pass_only`]) makes the regression consistent again,
//! because every signal then sees the same linear filter.

use crate::error::{
    PostprocError, Result, check_finite, check_len, check_sample_interval, window_samples,
};
use crate::iir::Biquad;
use crate::lsq::{MovingLeastSquares, SingularPolicy};

/// Parameters of the traction-coefficient identification.
///
/// | field | unit | default | range |
/// |---|---|---|---|
/// | `window_s` | s | 5.0 | ≥ 2 samples |
/// | `speed_mps` | m/s | — (required) | finite, > 0 |
/// | `conicity` | — | — (required) | finite, > 0 |
/// | `rolling_radius_m` | m | — (required) | finite, > 0 |
/// | `contact_semi_spacing_m` | m | — (required) | finite, > 0 |
/// | `singular` | — | `Error` | — |
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TractionParams {
    /// Regression window, s.
    pub window_s: f64,
    /// Vehicle speed `V`, m/s.
    pub speed_mps: f64,
    /// Equivalent conicity `λ`.
    pub conicity: f64,
    /// Rolling radius `r0`, m.
    pub rolling_radius_m: f64,
    /// Contact semi-spacing `l`, m.
    pub contact_semi_spacing_m: f64,
    /// Singular-window policy.
    pub singular: SingularPolicy,
}

impl TractionParams {
    /// Parameters with the paper's 5 s window for the given vehicle values.
    pub fn new(
        speed_mps: f64,
        conicity: f64,
        rolling_radius_m: f64,
        contact_semi_spacing_m: f64,
    ) -> Self {
        Self {
            window_s: 5.0,
            speed_mps,
            conicity,
            rolling_radius_m,
            contact_semi_spacing_m,
            singular: SingularPolicy::Error,
        }
    }

    /// Validates the parameters on their own.
    pub fn check(&self) -> Result<()> {
        for (name, v, expected) in [
            ("window_s", self.window_s, "a finite window length > 0 s"),
            ("speed_mps", self.speed_mps, "finite and > 0 m/s"),
            ("conicity", self.conicity, "finite and > 0"),
            (
                "rolling_radius_m",
                self.rolling_radius_m,
                "finite and > 0 m",
            ),
            (
                "contact_semi_spacing_m",
                self.contact_semi_spacing_m,
                "finite and > 0 m",
            ),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(PostprocError::ParameterOutOfRange {
                    parameter: name,
                    value: v,
                    expected,
                });
            }
        }
        Ok(())
    }
}

/// Inputs of the lateral fit `F = θ1·ẏ + θ2·ψ`, all the same length.
#[derive(Debug, Clone, Copy)]
pub struct LateralInputs<'a> {
    /// Lateral force `F`, N.
    pub lateral_force_n: &'a [f64],
    /// Lateral velocity `ẏ`, m/s.
    pub lateral_velocity_mps: &'a [f64],
    /// Yaw angle `ψ`, rad.
    pub yaw_angle_rad: &'a [f64],
}

/// Inputs of the yaw fit `M = θ3·ψ̇ + θ4·(y − d)`, all the same length.
#[derive(Debug, Clone, Copy)]
pub struct YawInputs<'a> {
    /// Yaw torque `M`, N·m.
    pub yaw_torque_nm: &'a [f64],
    /// Yaw rate `ψ̇`, rad/s.
    pub yaw_rate_radps: &'a [f64],
    /// Lateral displacement `y`, m.
    pub lateral_displacement_m: &'a [f64],
    /// Alignment irregularity `d` at the wheelset, m.
    pub irregularity_m: &'a [f64],
}

/// Output of the lateral fit, one value per sample (caller-allocated with
/// [`LateralSeries::zeros`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LateralSeries {
    /// `θ1`, N·s/m.
    pub theta1: Vec<f64>,
    /// `θ2`, N/rad.
    pub theta2: Vec<f64>,
    /// `f22 = −θ1·V/2`, N.
    pub f22_from_velocity_n: Vec<f64>,
    /// `f22 = θ2/2`, N.
    pub f22_from_yaw_n: Vec<f64>,
    /// Relative difference of the two `f22` estimates.
    pub f22_consistency: Vec<f64>,
}

impl LateralSeries {
    /// Buffers for `n` samples.
    pub fn zeros(n: usize) -> Self {
        Self {
            theta1: vec![0.0; n],
            theta2: vec![0.0; n],
            f22_from_velocity_n: vec![0.0; n],
            f22_from_yaw_n: vec![0.0; n],
            f22_consistency: vec![0.0; n],
        }
    }

    fn len(&self) -> usize {
        self.theta1.len()
    }
}

/// Output of the yaw fit, one value per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct YawSeries {
    /// `θ3`, N·m·s/rad.
    pub theta3: Vec<f64>,
    /// `θ4`, N·m/m.
    pub theta4: Vec<f64>,
    /// `f11 = −θ3·V/(2·l²)`, N.
    pub f11_from_yaw_rate_n: Vec<f64>,
    /// `f11 = −θ4·r0/(2·λ·l)`, N.
    pub f11_from_displacement_n: Vec<f64>,
    /// Relative difference of the two `f11` estimates.
    pub f11_consistency: Vec<f64>,
}

impl YawSeries {
    /// Buffers for `n` samples.
    pub fn zeros(n: usize) -> Self {
        Self {
            theta3: vec![0.0; n],
            theta4: vec![0.0; n],
            f11_from_yaw_rate_n: vec![0.0; n],
            f11_from_displacement_n: vec![0.0; n],
            f11_consistency: vec![0.0; n],
        }
    }

    fn len(&self) -> usize {
        self.theta3.len()
    }
}

/// Signed relative difference `(a − b)/((|a| + |b|)/2)`, 0 when both are 0.
pub fn consistency(a: f64, b: f64) -> f64 {
    let m = 0.5 * (a.abs() + b.abs());
    if m > 0.0 { (a - b) / m } else { 0.0 }
}

/// Moving-window traction-coefficient identifier for one wheelset.
#[derive(Debug, Clone)]
pub struct TractionIdentifier {
    params: TractionParams,
    ts: f64,
    lsq: MovingLeastSquares,
}

impl TractionIdentifier {
    /// Builds the identifier for a sample interval.
    pub fn new(params: &TractionParams, sample_interval_s: f64) -> Result<Self> {
        params.check()?;
        let ts = check_sample_interval(sample_interval_s)?;
        let w = window_samples("window_s", params.window_s, ts, 2)?;
        Ok(Self {
            params: *params,
            ts,
            lsq: MovingLeastSquares::new(2, w)?,
        })
    }

    /// Window in samples.
    pub fn window_samples(&self) -> usize {
        self.lsq.window()
    }

    /// Runs a two-regressor moving fit, writing θ into `a`, `b`; back-fills the warm-up
    /// with the first solvable window and applies the singular policy. Returns the first
    /// valid sample.
    fn run(
        &mut self,
        what: &'static str,
        target: &[f64],
        r1: &[f64],
        r2: &[f64],
        a: &mut [f64],
        b: &mut [f64],
    ) -> Result<usize> {
        self.lsq.reset();
        let mut first: Option<usize> = None;
        let mut last: Option<(f64, f64)> = None;
        let w = self.lsq.window();
        for t in 0..target.len() {
            self.lsq.push(&[r1[t], r2[t]], target[t]);
            if !self.lsq.is_full() {
                continue;
            }
            let est = match self.lsq.solve() {
                Some(th) => Some((th[0], th[1])),
                None => match self.params.singular {
                    SingularPolicy::HoldPrevious => last,
                    _ => {
                        let start = t + 1 - w;
                        return Err(PostprocError::SingularWindow {
                            what,
                            start_sample: start,
                            start_time_s: start as f64 * self.ts,
                        });
                    }
                },
            };
            if let Some((p, q)) = est {
                first.get_or_insert(t);
                last = Some((p, q));
                a[t] = p;
                b[t] = q;
            }
        }
        let Some(f) = first else {
            if target.len() < w {
                return Err(PostprocError::SignalTooShort {
                    what,
                    len: target.len(),
                    min: w,
                });
            }
            return Err(PostprocError::SingularWindow {
                what,
                start_sample: 0,
                start_time_s: 0.0,
            });
        };
        let (p, q) = (a[f], b[f]);
        a[..f].iter_mut().for_each(|v| *v = p);
        b[..f].iter_mut().for_each(|v| *v = q);
        Ok(f)
    }

    /// Lateral fit over the whole record; returns the first sample with a full window
    /// (earlier samples are back-filled with it).
    pub fn lateral_into(
        &mut self,
        inputs: &LateralInputs<'_>,
        out: &mut LateralSeries,
    ) -> Result<usize> {
        let n = inputs.lateral_force_n.len();
        check_len("lateral_velocity_mps", n, inputs.lateral_velocity_mps.len())?;
        check_len("yaw_angle_rad", n, inputs.yaw_angle_rad.len())?;
        check_len("lateral series", n, out.len())?;
        check_finite("lateral_force_n", inputs.lateral_force_n)?;
        check_finite("lateral_velocity_mps", inputs.lateral_velocity_mps)?;
        check_finite("yaw_angle_rad", inputs.yaw_angle_rad)?;
        let first = self.run(
            "lateral fit F = θ1·ẏ + θ2·ψ",
            inputs.lateral_force_n,
            inputs.lateral_velocity_mps,
            inputs.yaw_angle_rad,
            &mut out.theta1,
            &mut out.theta2,
        )?;
        let v = self.params.speed_mps;
        for t in 0..n {
            let a = -out.theta1[t] * v / 2.0;
            let b = out.theta2[t] / 2.0;
            out.f22_from_velocity_n[t] = a;
            out.f22_from_yaw_n[t] = b;
            out.f22_consistency[t] = consistency(a, b);
        }
        Ok(first)
    }

    /// Yaw fit over the whole record; returns the first sample with a full window.
    pub fn yaw_into(&mut self, inputs: &YawInputs<'_>, out: &mut YawSeries) -> Result<usize> {
        let n = inputs.yaw_torque_nm.len();
        check_len("yaw_rate_radps", n, inputs.yaw_rate_radps.len())?;
        check_len(
            "lateral_displacement_m",
            n,
            inputs.lateral_displacement_m.len(),
        )?;
        check_len("irregularity_m", n, inputs.irregularity_m.len())?;
        check_len("yaw series", n, out.len())?;
        check_finite("yaw_torque_nm", inputs.yaw_torque_nm)?;
        check_finite("yaw_rate_radps", inputs.yaw_rate_radps)?;
        check_finite("lateral_displacement_m", inputs.lateral_displacement_m)?;
        check_finite("irregularity_m", inputs.irregularity_m)?;
        // (y − d) is formed in the consistency buffer (no allocation); that buffer is
        // overwritten with the consistency figure afterwards.
        let mut rel = std::mem::take(&mut out.f11_consistency);
        for ((r, y), d) in rel
            .iter_mut()
            .zip(inputs.lateral_displacement_m)
            .zip(inputs.irregularity_m)
        {
            *r = y - d;
        }
        let res = self.run(
            "yaw fit M = θ3·ψ̇ + θ4·(y − d)",
            inputs.yaw_torque_nm,
            inputs.yaw_rate_radps,
            &rel,
            &mut out.theta3,
            &mut out.theta4,
        );
        out.f11_consistency = rel;
        let first = res?;
        let (v, l, r0, lam) = (
            self.params.speed_mps,
            self.params.contact_semi_spacing_m,
            self.params.rolling_radius_m,
            self.params.conicity,
        );
        for t in 0..n {
            let a = -out.theta3[t] * v / (2.0 * l * l);
            let b = -out.theta4[t] * r0 / (2.0 * lam * l);
            out.f11_from_yaw_rate_n[t] = a;
            out.f11_from_displacement_n[t] = b;
            out.f11_consistency[t] = consistency(a, b);
        }
        Ok(first)
    }
}

/// Parameters of the band-limited integrator.
///
/// | field | unit | default | range |
/// |---|---|---|---|
/// | `corner_hz` | Hz | 0.1 | > 0, < Nyquist/10 |
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorParams {
    /// High-pass corner `f_c`, Hz.
    pub corner_hz: f64,
}

impl Default for IntegratorParams {
    fn default() -> Self {
        Self { corner_hz: 0.1 }
    }
}

/// Runs `biquad` from a zero state over `x` into `y`.
fn run(biquad: &Biquad, x: &[f64], y: &mut [f64]) {
    let mut state = [0.0; 2];
    for (xi, yi) in x.iter().zip(y.iter_mut()) {
        *yi = biquad.step(&mut state, *xi);
    }
}

/// The streaming form of the band-limited integrator or of its matching high-pass
/// (transposed direct form II state; [`BandLimitedIntegrator::integrator_stream`],
/// [`BandLimitedIntegrator::high_pass_stream`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorStream {
    biquad: Biquad,
    state: [f64; 2],
}

impl IntegratorStream {
    /// Pushes `x[n]`, returns the filtered `y[n]` (the integral, or the high-passed value).
    pub fn push(&mut self, x: f64) -> f64 {
        self.biquad.step(&mut self.state, x)
    }
}

/// Band-limited integrator `s/(s² + √2·ω_c·s + ω_c²)` and its matching high-pass
/// `s²/(s² + √2·ω_c·s + ω_c²)`, bilinear transform, zero initial state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandLimitedIntegrator {
    integrate: Biquad,
    high_pass: Biquad,
    corner_hz: f64,
}

impl BandLimitedIntegrator {
    /// Designs the filters for a sample interval.
    pub fn new(params: &IntegratorParams, sample_interval_s: f64) -> Result<Self> {
        let ts = check_sample_interval(sample_interval_s)?;
        let nyq = 0.5 / ts;
        if !(params.corner_hz.is_finite()
            && params.corner_hz > 0.0
            && params.corner_hz < nyq / 10.0)
        {
            return Err(PostprocError::ParameterOutOfRange {
                parameter: "corner_hz",
                value: params.corner_hz,
                expected: "> 0 Hz and below a tenth of the Nyquist frequency",
            });
        }
        let wc = 2.0 * std::f64::consts::PI * params.corner_hz;
        let k = 2.0 / ts;
        let r2 = std::f64::consts::SQRT_2;
        // Denominator (s² + √2 ωc s + ωc²) with s = k(1 − z⁻¹)/(1 + z⁻¹), times (1 + z⁻¹)².
        let a0 = k * k + r2 * wc * k + wc * wc;
        let a1 = 2.0 * (wc * wc - k * k);
        let a2 = k * k - r2 * wc * k + wc * wc;
        let a = [a1 / a0, a2 / a0];
        // s·(1 + z⁻¹)² → k(1 − z⁻²); s²·(1 + z⁻¹)² → k²(1 − z⁻¹)².
        let integrate = Biquad {
            b: [k / a0, 0.0, -k / a0],
            a,
        };
        let high_pass = Biquad {
            b: [k * k / a0, -2.0 * k * k / a0, k * k / a0],
            a,
        };
        Ok(Self {
            integrate,
            high_pass,
            corner_hz: params.corner_hz,
        })
    }

    /// The corner frequency, Hz.
    pub fn corner_hz(&self) -> f64 {
        self.corner_hz
    }

    /// A sample-by-sample band-limited integrator (zero initial state) with the same
    /// response as [`BandLimitedIntegrator::integrate_into`].
    pub fn integrator_stream(&self) -> IntegratorStream {
        IntegratorStream {
            biquad: self.integrate,
            state: [0.0; 2],
        }
    }

    /// A sample-by-sample high-pass (zero initial state) with the same response as
    /// [`BandLimitedIntegrator::high_pass_only`]: removes offsets and slow drift (two
    /// zeros at DC, so a ramp decays too) below the corner.
    pub fn high_pass_stream(&self) -> IntegratorStream {
        IntegratorStream {
            biquad: self.high_pass,
            state: [0.0; 2],
        }
    }

    /// Band-limited integral of `x` (e.g. m/s² → m/s, rad/s → rad).
    pub fn integrate_into(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        check_len("integrator output", x.len(), out.len())?;
        check_finite("integrator input", x)?;
        run(&self.integrate, x, out);
        Ok(())
    }

    /// The same high-pass without the integrator, for the force so the fit stays consistent.
    pub fn high_pass_only(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        check_len("high-pass output", x.len(), out.len())?;
        check_finite("high-pass input", x)?;
        run(&self.high_pass, x, out);
        Ok(())
    }

    /// `ẏ` (m/s) from the lateral accelerometer and `ψ` (rad) from the yaw gyro.
    pub fn kinematics_into(
        &self,
        acc_lat_mps2: &[f64],
        yaw_rate_radps: &[f64],
        lateral_velocity_mps: &mut [f64],
        yaw_angle_rad: &mut [f64],
    ) -> Result<()> {
        check_len("yaw_rate_radps", acc_lat_mps2.len(), yaw_rate_radps.len())?;
        self.integrate_into(acc_lat_mps2, lateral_velocity_mps)?;
        self.integrate_into(yaw_rate_radps, yaw_angle_rad)
    }
}
