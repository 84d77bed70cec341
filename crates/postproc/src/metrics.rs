//! Comparison metrics between a measured (reference) signal `m` and a computed (estimated)
//! signal `c`.
//!
//! # Formulas
//! * **Coefficient of determination** (domain note §5):
//!   `R² = 1 − Σ(m − c)²/Σ(m − m̄)²`. Undefined (error) when `m` is constant.
//! * **Sprague & Geers** (Sprague & Geers 2004; domain note §6), with time means
//!   `I_mm = ⟨m²⟩`, `I_cc = ⟨c²⟩`, `I_mc = ⟨m·c⟩`:
//!   magnitude `M = √(I_cc/I_mm) − 1`, phase `P = arccos(I_mc/√(I_mm·I_cc))/π` (argument
//!   clamped into [−1, 1]), comprehensive `C = √(M² + P²)`.
//! * **Russell** (Russell 1997, as written in Schwer 2007): with `A = Σc²`, `B = Σm²`,
//!   relative magnitude `m_r = (A − B)/√(A·B)`, magnitude error
//!   `RM = sign(m_r)·log10(1 + |m_r|)`, phase error `RP = arccos(Σ m·c/√(A·B))/π`,
//!   comprehensive `RC = √((π/4)·(RM² + RP²))`.
//!
//! The energy metrics are undefined (error) if either signal has zero energy.
//!
//! # References
//! * M. A. Sprague, T. L. Geers, "A spectral-element method for modelling cavitation in
//!   transient fluid–structure interaction", IJNME 60(15), 2004 (the error measures).
//! * D. M. Russell, "Error measures for comparing transient data: Part I", 68th Shock and
//!   Vibration Symposium, 1997.
//! * L. E. Schwer, "Validation metrics for response histories: perspectives and case
//!   studies", Engineering with Computers 23, 2007.

use crate::error::{
    PostprocError, Result, check_finite, check_len, check_sample_interval, window_samples,
};
use crate::moving::{MovingStats, VarianceNormalisation};

fn check_pair(measured: &[f64], computed: &[f64]) -> Result<()> {
    check_len("computed", measured.len(), computed.len())?;
    if measured.len() < 2 {
        return Err(PostprocError::SignalTooShort {
            what: "measured",
            len: measured.len(),
            min: 2,
        });
    }
    check_finite("measured", measured)?;
    check_finite("computed", computed)
}

/// Whole-record coefficient of determination.
pub fn r_squared(measured: &[f64], computed: &[f64]) -> Result<f64> {
    check_pair(measured, computed)?;
    let n = measured.len() as f64;
    let mean = measured.iter().sum::<f64>() / n;
    let ss_tot: f64 = measured.iter().map(|m| (m - mean) * (m - mean)).sum();
    let ss_res: f64 = measured
        .iter()
        .zip(computed)
        .map(|(m, c)| (m - c) * (m - c))
        .sum();
    if ss_tot.is_nan() || ss_tot <= 0.0 {
        return Err(PostprocError::Degenerate {
            what: "measured",
            quantity: "variance",
            start_sample: 0,
        });
    }
    Ok(1.0 - ss_res / ss_tot)
}

/// Trailing moving-window R², O(1) per sample.
///
/// `SS_tot` comes from a [`MovingStats`] (sliding Welford) and `SS_res` from a running sum,
/// both recomputed exactly once per window length. Samples before the first full window are
/// back-filled with the first full window's value. A window whose measured signal is
/// constant is an error naming the window's first sample.
pub fn moving_r_squared_into(
    measured: &[f64],
    computed: &[f64],
    window_s: f64,
    sample_interval_s: f64,
    out: &mut [f64],
) -> Result<()> {
    check_pair(measured, computed)?;
    check_len("moving R² output", measured.len(), out.len())?;
    let ts = check_sample_interval(sample_interval_s)?;
    let w = window_samples("window_s", window_s, ts, 2)?;
    if measured.len() < w {
        return Err(PostprocError::SignalTooShort {
            what: "measured",
            len: measured.len(),
            min: w,
        });
    }
    let mut stats = MovingStats::with_window_samples(w, VarianceNormalisation::Population);
    let mut res = crate::moving::MovingMean::with_window_samples(w);
    // Adjacent pairs that differ inside the window, counted exactly: a sliding variance of a
    // constant stretch keeps a rounding residue, so constancy is decided by this count.
    let differs = |k: usize| usize::from(k >= 1 && measured[k] != measured[k - 1]);
    let mut changes = 0usize;
    for t in 0..measured.len() {
        let s = stats.push(measured[t]);
        let e = measured[t] - computed[t];
        let mean_sq = res.push(e * e);
        changes += differs(t);
        if t + 1 > w {
            changes -= differs(t + 1 - w);
        }
        if t + 1 >= w {
            let start = t + 1 - w;
            if changes == 0 {
                return Err(PostprocError::Degenerate {
                    what: "measured",
                    quantity: "variance",
                    start_sample: start,
                });
            }
            let mut variance = s.variance;
            if variance.is_nan() || variance <= 0.0 {
                // Varies, but by less than the running sums' rounding: exact two-pass value.
                let win = &measured[start..=t];
                let mean = win.iter().sum::<f64>() / w as f64;
                variance = win.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / w as f64;
            }
            // Both are per-sample means over the same W samples, so their ratio is SS_res/SS_tot.
            out[t] = 1.0 - mean_sq / variance;
        }
    }
    let first = out[w - 1];
    out[..w - 1].iter_mut().for_each(|v| *v = first);
    Ok(())
}

/// Allocating convenience for [`moving_r_squared_into`].
pub fn moving_r_squared(
    measured: &[f64],
    computed: &[f64],
    window_s: f64,
    sample_interval_s: f64,
) -> Result<Vec<f64>> {
    let mut out = vec![0.0; measured.len()];
    moving_r_squared_into(measured, computed, window_s, sample_interval_s, &mut out)?;
    Ok(out)
}

/// Sprague & Geers magnitude, phase and comprehensive errors.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpragueGeers {
    /// `M = √(I_cc/I_mm) − 1` (+0.2 for a computed signal 20 % too large).
    pub magnitude: f64,
    /// `P = arccos(I_mc/√(I_mm·I_cc))/π` in [0, 1] (0.5 for a quarter-period shift).
    pub phase: f64,
    /// `C = √(M² + P²)`.
    pub comprehensive: f64,
}

/// Russell's magnitude, phase and comprehensive errors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RussellError {
    /// `RM = sign(m_r)·log10(1 + |m_r|)`.
    pub magnitude: f64,
    /// `RP = arccos(Σm·c/√(A·B))/π`.
    pub phase: f64,
    /// `RC = √((π/4)·(RM² + RP²))`.
    pub comprehensive: f64,
}

fn energies(measured: &[f64], computed: &[f64]) -> Result<(f64, f64, f64)> {
    check_pair(measured, computed)?;
    let (mut mm, mut cc, mut mc) = (0.0, 0.0, 0.0);
    for (m, c) in measured.iter().zip(computed) {
        mm += m * m;
        cc += c * c;
        mc += m * c;
    }
    let n = measured.len() as f64;
    for (what, v) in [("measured", mm), ("computed", cc)] {
        if v.is_nan() || v <= 0.0 {
            return Err(PostprocError::Degenerate {
                what,
                quantity: "energy",
                start_sample: 0,
            });
        }
    }
    Ok((mm / n, cc / n, mc / n))
}

/// Sprague & Geers metrics of `computed` against `measured`.
pub fn sprague_geers(measured: &[f64], computed: &[f64]) -> Result<SpragueGeers> {
    let (imm, icc, imc) = energies(measured, computed)?;
    let magnitude = (icc / imm).sqrt() - 1.0;
    let phase = (imc / (imm * icc).sqrt()).clamp(-1.0, 1.0).acos() / std::f64::consts::PI;
    Ok(SpragueGeers {
        magnitude,
        phase,
        comprehensive: magnitude.hypot(phase),
    })
}

/// Trailing moving-window Sprague & Geers metrics, O(1) per sample.
///
/// The three time means `I_mm`, `I_cc`, `I_mc` of each window of `round(window_s /
/// sample_interval_s)` samples come from running sums ([`crate::moving::MovingMean`],
/// recomputed exactly once per window length), so each value equals [`sprague_geers`] on
/// that window's slice up to rounding. Samples before the first full window are
/// back-filled with the first full window's value (as [`moving_r_squared_into`]). A window
/// where either signal has zero energy is an error naming the window's first sample.
pub fn moving_sprague_geers_into(
    measured: &[f64],
    computed: &[f64],
    window_s: f64,
    sample_interval_s: f64,
    out: &mut [SpragueGeers],
) -> Result<()> {
    check_pair(measured, computed)?;
    check_len("moving Sprague & Geers output", measured.len(), out.len())?;
    let ts = check_sample_interval(sample_interval_s)?;
    let w = window_samples("window_s", window_s, ts, 1)?;
    if measured.len() < w {
        return Err(PostprocError::SignalTooShort {
            what: "measured",
            len: measured.len(),
            min: w,
        });
    }
    let mut imm = crate::moving::MovingMean::with_window_samples(w);
    let mut icc = crate::moving::MovingMean::with_window_samples(w);
    let mut imc = crate::moving::MovingMean::with_window_samples(w);
    // Non-zero samples per window, counted exactly: a running sum of squares that should be
    // zero can keep a rounding residue, so zero energy is decided by this count.
    let (mut nonzero_m, mut nonzero_c) = (0usize, 0usize);
    for t in 0..measured.len() {
        let (m, c) = (measured[t], computed[t]);
        nonzero_m += usize::from(m != 0.0);
        nonzero_c += usize::from(c != 0.0);
        if t >= w {
            nonzero_m -= usize::from(measured[t - w] != 0.0);
            nonzero_c -= usize::from(computed[t - w] != 0.0);
        }
        let mut mm = imm.push(m * m);
        let mut cc = icc.push(c * c);
        let mc = imc.push(m * c);
        if t + 1 >= w {
            let s = t + 1 - w;
            for (what, n) in [("measured", nonzero_m), ("computed", nonzero_c)] {
                if n == 0 {
                    return Err(PostprocError::Degenerate {
                        what,
                        quantity: "energy",
                        start_sample: s,
                    });
                }
            }
            // Energy tiny against the rounding residue of the running sum: exact means.
            if mm <= 0.0 || cc <= 0.0 {
                let n = w as f64;
                mm = measured[s..=t].iter().map(|v| v * v).sum::<f64>() / n;
                cc = computed[s..=t].iter().map(|v| v * v).sum::<f64>() / n;
            }
            let magnitude = (cc / mm).sqrt() - 1.0;
            let phase = (mc / (mm * cc).sqrt()).clamp(-1.0, 1.0).acos() / std::f64::consts::PI;
            out[t] = SpragueGeers {
                magnitude,
                phase,
                comprehensive: magnitude.hypot(phase),
            };
        }
    }
    let first = out[w - 1];
    out[..w - 1].iter_mut().for_each(|v| *v = first);
    Ok(())
}

/// Russell's error measures of `computed` against `measured`.
pub fn russell(measured: &[f64], computed: &[f64]) -> Result<RussellError> {
    // Time means instead of sums: the ratios are unchanged.
    let (b, a, mc) = energies(measured, computed)?;
    let mr = (a - b) / (a * b).sqrt();
    let magnitude = mr.signum() * (1.0 + mr.abs()).log10();
    let magnitude = if mr == 0.0 { 0.0 } else { magnitude };
    let phase = (mc / (a * b).sqrt()).clamp(-1.0, 1.0).acos() / std::f64::consts::PI;
    let comprehensive =
        (std::f64::consts::FRAC_PI_4 * (magnitude * magnitude + phase * phase)).sqrt();
    Ok(RussellError {
        magnitude,
        phase,
        comprehensive,
    })
}
