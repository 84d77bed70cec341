//! Timestamps of measured data: a logger's rows put on a uniform sample grid.
//!
//! Real loggers jitter (a row a few µs early or late), drop rows, stop for a while, and
//! their clocks run a little off the nominal rate. The estimator needs one sample per
//! nominal interval, with NaN where a sample is missing (it predicts through NaN).
//! [`TimeGrid`] does that row by row:
//!
//! * a row within `jitter_fraction` of a sample slot is that slot's sample (jitter);
//! * rows missing before it become NaN samples ([`GridStep::missing`]) when the hole is at
//!   most `max_fill_s` long; a longer hole is a **restart** ([`GridStep::restart`]): no
//!   samples are filled, the caller restarts its filter and reports the gap;
//! * a row between two slots (beyond the tolerance), a duplicate timestamp, a row earlier
//!   than the previous one or a non-finite time is refused, naming the row.
//!
//! # Parameters ([`TimingPolicy`])
//!
//! | name | unit | default | accepted | why the default |
//! |---|---|---|---|---|
//! | `jitter_fraction` | fraction of the interval | 0.05 | 0 < x ≤ 0.45 | a logger's timestamp jitter is µs against a 5 ms step (±5 µs at 200 Hz is 0.1 %); 5 % admits 50× that, yet a row 5 % off its slot is still unambiguous (slots are 100 % apart; the bound 0.45 keeps neighbouring tolerances from touching) |
//! | `max_fill_s` | s | 0.5 | 0 ≤ x ≤ 60 | the steady-state Kalman filter predicts open-loop through NaN samples and re-converges in about 0.5 s, so a hole up to its convergence time costs no more than the re-convergence a restart would cost; longer holes are better restarted and reported |
//!
//! A hole is the time without a row: `missing × interval` (one dropped row at 200 Hz is a
//! 5 ms hole). It is filled when `missing ≤ floor(max_fill_s / interval)`, so with the
//! defaults at 200 Hz up to 100 missing samples are filled and 101 restart.
//!
//! # The clock ([`TimeGrid`])
//! A grid fixed at `t0 + k·dt` would refuse a good file whose logger runs slightly off
//! its nominal rate: at +100 ppm the rows drift by 5 % of a step in 500 samples (2.5 s at
//! 200 Hz). The grid therefore tracks the logger's clock: the slot times are a straight
//! line `t = a + b·k` fitted by exponentially weighted least squares to the accepted rows
//! (memory [`CLOCK_MEMORY_S`]), started from the interval given (with the prior weight
//! [`PRIOR_WEIGHT_SLOTS2`]); a row is compared with the line's prediction, so a constant
//! rate offset is followed exactly and a slowly wandering one (temperature) with a lag of
//! a few seconds; jitter averages out. The interval given is the **nominal** one the
//! estimator runs at; the tracked one ([`TimeGrid::interval_s`]) differs from it by the
//! clock error only (the tracked interval is kept within [`MAX_CLOCK_ERROR`] of it).
//! Pass [`estimate_interval`]'s value: the fit trusts it as much as 23 rows, so a
//! nominal value more than ~0.2 % off the logger's clock can make the first rows refused.
//!
//! The tolerance is on the row's distance from the slot the fit predicts. The first row
//! alone fixes the phase, so the prediction is off by up to that row's own jitter: the
//! tolerance is widened to `jitter_fraction × (1 + 1/√w)` while the fit holds `w` rows'
//! weight (2× for the second row, 1.25× after 16 rows, 1.03× at steady state at 200 Hz;
//! never beyond [`JITTER_FRACTION_MAX`]).
//!
//! The sample time reported ([`GridStep::time_s`]) is the fitted line's time of the slot:
//! the logger's clock with the jitter removed, so output time stamps stay on the input's
//! time axis however long the file (not `t0 + k·dt`, which would be 0.36 s off after an
//! hour at 100 ppm). After a restart the line is re-anchored at the row (its time becomes
//! the slot time) and keeps the tracked interval.
//!
//! [`estimate_interval`] gives the nominal interval from the first rows (the median step,
//! so one dropped row or jitter does not bias it).
//!
//! Nothing is allocated per row; an error message is built only when a row is refused.

use crate::bail;
use crate::error::Result;

/// How many steps [`estimate_interval`] looks at (project choice: over 64 steps a line
/// fit's error under ±3 % jitter is about 0.01 % of the step, well inside what the clock
/// tracking of [`TimeGrid`] absorbs, while a reader need buffer only 65 rows).
pub const INTERVAL_ESTIMATE_STEPS: usize = 64;

/// The memory of the clock fit, s (project choice: a logger's crystal wanders with
/// temperature over minutes, so 10 s follows it while averaging 2000 rows' jitter at
/// 200 Hz).
pub const CLOCK_MEMORY_S: f64 = 10.0;

/// The weight of the given interval in the clock fit, in slot² (project choice: as much
/// as an unweighted fit over 23 rows (`23³/12`); [`estimate_interval`]'s value is
/// accurate to ~0.01 %, better than a fit over the first few rows, so the first rows'
/// jitter does not swing the slope; after ~100 rows the data dominate, so a clock error
/// is followed within a second of data).
pub const PRIOR_WEIGHT_SLOTS2: f64 = 1000.0;

/// Rows of fit weight after which [`TimingReport::max_jitter_fraction`] is recorded
/// (project choice: before, a row's distance from the predicted slot is dominated by the
/// fit's own error — the first row alone fixes the phase).
pub const JITTER_REPORT_AFTER_ROWS: f64 = 100.0;

/// Largest relative difference between the tracked and the nominal interval (project
/// choice: crystals are within ±100 ppm, cheap RC clocks within ±1 %; a file 2 % off its
/// estimated interval is not a jittered version of it).
pub const MAX_CLOCK_ERROR: f64 = 0.02;

/// What a reader tolerates in the timestamps of measured data (see the module docs for
/// the parameter table); [`TimingPolicy::check`] makes a [`CheckedTimingPolicy`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimingPolicy {
    /// Largest distance of a row from its sample slot, as a fraction of the interval.
    pub jitter_fraction: f64,
    /// Longest hole filled with NaN samples, s; longer holes restart the filter.
    pub max_fill_s: f64,
}

impl Default for TimingPolicy {
    /// `jitter_fraction` 0.05, `max_fill_s` 0.5 (reasons in the module docs).
    fn default() -> Self {
        Self {
            jitter_fraction: 0.05,
            max_fill_s: 0.5,
        }
    }
}

/// Accepted range of [`TimingPolicy::jitter_fraction`]: `(0, JITTER_FRACTION_MAX]`.
pub const JITTER_FRACTION_MAX: f64 = 0.45;
/// Accepted range of [`TimingPolicy::max_fill_s`]: `[0, MAX_FILL_S_MAX]` (project choice:
/// predicting open-loop for more than a minute is not estimating).
pub const MAX_FILL_S_MAX: f64 = 60.0;

impl TimingPolicy {
    /// Checks the values against their accepted ranges.
    ///
    /// # Errors
    /// A value outside its range; the message names it and the range.
    pub fn check(self) -> Result<CheckedTimingPolicy> {
        let j = self.jitter_fraction;
        if !(j.is_finite() && j > 0.0 && j <= JITTER_FRACTION_MAX) {
            bail!(
                "timing jitter_fraction = {j}: accepted 0 < jitter_fraction ≤ {JITTER_FRACTION_MAX} (a fraction of the sample interval)"
            );
        }
        let f = self.max_fill_s;
        if !(f.is_finite() && (0.0..=MAX_FILL_S_MAX).contains(&f)) {
            bail!("timing max_fill_s = {f} s: accepted 0 ≤ max_fill_s ≤ {MAX_FILL_S_MAX} s");
        }
        Ok(CheckedTimingPolicy(self))
    }
}

/// A [`TimingPolicy`] whose values are within their ranges (only
/// [`TimingPolicy::check`] makes one; the default is the default policy).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CheckedTimingPolicy(TimingPolicy);

impl CheckedTimingPolicy {
    /// The checked values.
    pub fn policy(&self) -> TimingPolicy {
        self.0
    }
}

/// The nominal sample interval of `times` (s), from the first
/// [`INTERVAL_ESTIMATE_STEPS`] steps: their median gives each row its slot (a dropped
/// row is a step of 2 medians), and the least-squares slope of time on slot is the
/// interval, so neither a dropped row nor jitter biases it (±3 % jitter: an error of
/// about 0.01 %). Only those first rows are looked at; [`TimeGrid`] checks the rest as
/// they stream. `at(k)` names row `k` in messages ("x.csv: line 9").
///
/// # Errors
/// Fewer than 2 rows; a non-finite time, or one not after the previous row (named).
pub fn estimate_interval(times: &[f64], at: impl Fn(usize) -> String) -> Result<f64> {
    if times.len() < 2 {
        bail!("time_s: needs at least 2 rows to know the sample interval");
    }
    let n = times.len().min(INTERVAL_ESTIMATE_STEPS + 1);
    let mut steps = [0.0; INTERVAL_ESTIMATE_STEPS];
    for k in 0..n {
        if !times[k].is_finite() {
            bail!("{}: time_s = {} is not a finite number", at(k), times[k]);
        }
        if k > 0 {
            let step = times[k] - times[k - 1];
            if step == 0.0 {
                bail!(
                    "{}: time_s = {} repeats the previous row's time (duplicate timestamp); times must increase",
                    at(k),
                    times[k]
                );
            }
            if step < 0.0 {
                bail!(
                    "{}: time_s = {} is before the previous row's {} (out of order); times must increase",
                    at(k),
                    times[k],
                    times[k - 1]
                );
            }
            steps[k - 1] = step;
        }
    }
    let mut sorted = steps;
    let sorted = &mut sorted[..n - 1];
    sorted.sort_by(f64::total_cmp);
    let m = sorted.len();
    let median = if m % 2 == 1 {
        sorted[m / 2]
    } else {
        0.5 * (sorted[m / 2 - 1] + sorted[m / 2])
    };
    // Slots by rounding each step to whole medians (a dropped row is a step of 2), then
    // the least-squares slope of time on slot: ~100× more accurate than the median alone
    // under jitter (the median's error is the jitter over √64, the slope's over 64^1.5).
    let mut k = 0.0;
    let (mut sk, mut st, mut skk, mut skt) = (0.0, 0.0, 0.0, 0.0);
    for j in 0..n {
        if j > 0 {
            k += (steps[j - 1] / median).round().max(1.0);
        }
        let t = times[j] - times[0];
        sk += k;
        st += t;
        skk += k * k;
        skt += k * t;
    }
    let nf = n as f64;
    let den = skk - sk * sk / nf;
    let slope = (skt - sk * st / nf) / den;
    Ok(if n > 2 && slope.is_finite() && slope > 0.0 {
        slope
    } else {
        median
    })
}

/// What [`TimeGrid::push`] made of one row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridStep {
    /// NaN samples to emit before this row's sample (rows missing before it; 0 on a
    /// restart). Missing sample `i` (0-based) is at [`GridStep::fill_time_s`]`(i)`.
    pub missing: u64,
    /// Index of this row's sample in the output stream (rows and filled samples counted
    /// from 0; after a restart it continues by one, not by the hole).
    pub index: u64,
    /// The sample's time on the tracked clock, s (see the module docs).
    pub time_s: f64,
    /// The tracked interval, s (the logger's clock; within [`MAX_CLOCK_ERROR`] of the
    /// nominal one).
    pub interval_s: f64,
    /// The row's signed distance from its slot, as a fraction of the interval (0 on a
    /// restart and for the first row).
    pub jitter_fraction: f64,
    /// Time from the previous row to this one, s (one interval when none is missing;
    /// 0 for the first row).
    pub gap_s: f64,
    /// The hole before this row was longer than `max_fill_s`: nothing was filled, the
    /// caller restarts its filter at this row and reports the gap ([`GridStep::gap_s`]).
    pub restart: bool,
}

impl GridStep {
    /// The time of missing sample `i` (0 ≤ i < `missing`), s.
    pub fn fill_time_s(&self, i: u64) -> f64 {
        self.time_s - (self.missing - i) as f64 * self.interval_s
    }
}

/// Counters of a [`TimeGrid`] for a command's report.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TimingReport {
    /// Rows accepted.
    pub rows: u64,
    /// NaN samples filled in holes.
    pub filled: u64,
    /// Holes longer than `max_fill_s` (filter restarts).
    pub restarts: u64,
    /// Largest |distance of a row from its slot| seen, as a fraction of the interval,
    /// once the clock fit holds [`JITTER_REPORT_AFTER_ROWS`] rows; it includes the fit's
    /// own error (±3 % jitter at 200 Hz reads 3.8 %: the fit is ~1 % off in the first
    /// seconds, 0.1 % after a minute).
    pub max_jitter_fraction: f64,
    /// Longest time between two rows seen, s.
    pub longest_gap_s: f64,
}

impl std::fmt::Display for TimingReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} rows, {} missing samples filled with NaN, {} filter restart(s) after long gaps, largest jitter {:.1} % of the interval, longest gap {} s",
            self.rows,
            self.filled,
            self.restarts,
            100.0 * self.max_jitter_fraction,
            Sig(self.longest_gap_s)
        )
    }
}

/// A time in a message, to 9 significant digits (a fitted slot time's last bits are
/// noise: 0.4999999999999999 reads 0.5).
struct Sig(f64);

impl std::fmt::Display for Sig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        if v == 0.0 || !v.is_finite() {
            return write!(f, "{v}");
        }
        let digits = (8 - v.abs().log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        f.write_str(&s)
    }
}

/// The streaming regridder (see the module docs): push each row's time in order.
///
/// Internals: the clock fit is kept in a frame whose origin is the last accepted row
/// (slot 0, time 0), as weighted means and co-moments updated in place (Welford), so it
/// stays exact over hours of data.
#[derive(Debug, Clone)]
pub struct TimeGrid {
    jitter_fraction: f64,
    max_fill_slots: u64,
    nominal_s: f64,
    /// Forgetting factor per slot.
    lambda: f64,
    /// Time of the last accepted row.
    last_t: f64,
    /// Sample time reported for the last row (monotonicity guard).
    last_time_s: f64,
    /// Output index of the last row.
    last_index: u64,
    /// The interval the slope is pulled towards (the nominal one, then the tracked one
    /// at a restart).
    prior_s: f64,
    w: f64,
    mean_k: f64,
    mean_t: f64,
    c_kk: f64,
    c_kt: f64,
    started: bool,
    report: TimingReport,
}

impl TimeGrid {
    /// A grid for rows nominally `interval_s` apart whose first row is at `first_t_s`
    /// (that row is then pushed like every other).
    ///
    /// # Errors
    /// `interval_s` not finite and > 0, or `first_t_s` not finite.
    pub fn new(policy: CheckedTimingPolicy, interval_s: f64, first_t_s: f64) -> Result<Self> {
        if !(interval_s.is_finite() && interval_s > 0.0) {
            bail!("sample interval {interval_s} s: must be finite and > 0");
        }
        if !first_t_s.is_finite() {
            bail!("first time_s = {first_t_s}: must be a finite number");
        }
        let p = policy.policy();
        let max_fill_slots = (p.max_fill_s / interval_s + 1e-9).floor().min(1e15) as u64;
        let memory_slots = (CLOCK_MEMORY_S / interval_s).max(16.0);
        Ok(Self {
            jitter_fraction: p.jitter_fraction,
            max_fill_slots,
            nominal_s: interval_s,
            lambda: 1.0 - 1.0 / memory_slots,
            last_t: first_t_s,
            last_time_s: first_t_s,
            last_index: 0,
            prior_s: interval_s,
            w: 0.0,
            mean_k: 0.0,
            mean_t: 0.0,
            c_kk: 0.0,
            c_kt: 0.0,
            started: false,
            report: TimingReport::default(),
        })
    }

    /// The tracked interval, s.
    pub fn interval_s(&self) -> f64 {
        let b =
            (self.c_kt + PRIOR_WEIGHT_SLOTS2 * self.prior_s) / (self.c_kk + PRIOR_WEIGHT_SLOTS2);
        b.clamp(
            self.nominal_s * (1.0 - MAX_CLOCK_ERROR),
            self.nominal_s * (1.0 + MAX_CLOCK_ERROR),
        )
    }

    /// The nominal interval given at construction, s.
    pub fn nominal_interval_s(&self) -> f64 {
        self.nominal_s
    }

    /// The counters so far.
    pub fn report(&self) -> TimingReport {
        self.report
    }

    /// The fitted time of the slot `k` slots after the last row, relative to that row's
    /// time.
    fn fitted(&self, k: f64, b: f64) -> f64 {
        if self.w > 0.0 {
            self.mean_t + b * (k - self.mean_k)
        } else {
            b * k
        }
    }

    /// Starts the clock fit afresh at a row (the first one, or after a restart).
    fn anchor(&mut self, t: f64) {
        self.last_t = t;
        self.w = 1.0;
        self.mean_k = 0.0;
        self.mean_t = 0.0;
        self.c_kk = 0.0;
        self.c_kt = 0.0;
    }

    /// Places the next row, at time `t` (s); `at()` names it in a refusal ("x.csv:
    /// line 9"; called only then).
    ///
    /// # Errors
    /// A non-finite time; a time equal to the previous row's (duplicate) or before it (out
    /// of order); a row within the tolerance of the previous row's slot (two rows for
    /// one sample); a row between two slots beyond the tolerance. The grid is unchanged
    /// by a refused row.
    pub fn push(&mut self, t: f64, at: impl FnOnce() -> String) -> Result<GridStep> {
        if !t.is_finite() {
            bail!("{}: time_s = {t} is not a finite number", at());
        }
        if !self.started {
            if t != self.last_t {
                bail!(
                    "{}: time_s = {t} is not the first time the grid was built with ({} s)",
                    at(),
                    self.last_t
                );
            }
            self.started = true;
            self.anchor(t);
            self.report.rows = 1;
            return Ok(GridStep {
                missing: 0,
                index: 0,
                time_s: t,
                interval_s: self.interval_s(),
                jitter_fraction: 0.0,
                gap_s: 0.0,
                restart: false,
            });
        }
        let u = t - self.last_t;
        if u == 0.0 {
            bail!(
                "{}: time_s = {t} repeats the previous row's time (duplicate timestamp); times must increase",
                at()
            );
        }
        if u < 0.0 {
            bail!(
                "{}: time_s = {t} is before the previous row's {} (out of order); times must increase",
                at(),
                self.last_t
            );
        }
        let b = self.interval_s();
        let base = self.fitted(0.0, b);
        let pos = (u - base) / b;
        let m = pos.round();
        let missing = m - 1.0;
        self.report.longest_gap_s = self.report.longest_gap_s.max(u);
        if missing > self.max_fill_slots as f64 {
            // A long hole: re-anchor at this row, keep the tracked interval.
            self.prior_s = b;
            self.anchor(t);
            self.last_time_s = t;
            self.last_index += 1;
            self.report.rows += 1;
            self.report.restarts += 1;
            return Ok(GridStep {
                missing: 0,
                index: self.last_index,
                time_s: t,
                interval_s: b,
                jitter_fraction: 0.0,
                gap_s: u,
                restart: true,
            });
        }
        let frac = pos - m;
        // The slot predicted from w rows is off by about their mean jitter: up to the
        // tolerance itself from one row, falling as 1/√w (module docs).
        let tol =
            (self.jitter_fraction * (1.0 + 1.0 / self.w.max(1.0).sqrt())).min(JITTER_FRACTION_MAX);
        if frac.abs() > tol {
            let lo = (pos.floor()).max(1.0);
            let prev_slot = self.last_t + base;
            bail!(
                "{}: time_s = {t} falls between sample slots: the slots near it are at {} s and {} s (± {} s: the jitter tolerance of {} % of the {} s interval{}); a logger's jitter should be well inside that (--jitter sets the tolerance)",
                at(),
                Sig(prev_slot + lo * b),
                Sig(prev_slot + (lo + 1.0) * b),
                Sig(tol * b),
                100.0 * self.jitter_fraction,
                Sig(b),
                if tol > self.jitter_fraction {
                    ", widened while the clock fit has few rows"
                } else {
                    ""
                }
            );
        }
        if m < 1.0 {
            bail!(
                "{}: time_s = {t} is only {u} s after the previous row ({} s), within the tolerance of its sample slot: two rows for one sample (duplicate); the interval is {b} s",
                at(),
                self.last_t
            );
        }
        // Shift the frame to this row's slot and time, forget, add the row (Welford).
        let decay = self.lambda.powf(m);
        self.mean_k -= m;
        self.mean_t -= u;
        self.w *= decay;
        self.c_kk *= decay;
        self.c_kt *= decay;
        let w_new = self.w + 1.0;
        let dk = -self.mean_k;
        let dt = -self.mean_t;
        self.c_kk += self.w * dk * dk / w_new;
        self.c_kt += self.w * dk * dt / w_new;
        self.mean_k += dk / w_new;
        self.mean_t += dt / w_new;
        self.w = w_new;
        self.last_t = t;
        let b_new = self.interval_s();
        let time_s = (t + self.fitted(0.0, b_new)).max(self.last_time_s + m * 0.5 * b_new);
        self.last_time_s = time_s;
        let missing = missing as u64;
        self.last_index += missing + 1;
        self.report.rows += 1;
        self.report.filled += missing;
        if self.w >= JITTER_REPORT_AFTER_ROWS {
            self.report.max_jitter_fraction = self.report.max_jitter_fraction.max(frac.abs());
        }
        Ok(GridStep {
            missing,
            index: self.last_index,
            time_s,
            interval_s: b_new,
            jitter_fraction: frac,
            gap_s: u,
            restart: false,
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use rand_chacha::rand_core::{Rng as _, SeedableRng as _};

    fn uniform(rng: &mut rand_chacha::ChaCha8Rng, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }

    fn at(k: usize) -> String {
        format!("x.csv: line {}", k + 2)
    }

    /// Runs a grid over `times` with the interval estimated from them; the steps.
    fn run(policy: TimingPolicy, times: &[f64]) -> Result<Vec<GridStep>> {
        let dt = estimate_interval(times, at)?;
        let mut g = TimeGrid::new(policy.check()?, dt, times[0])?;
        times
            .iter()
            .enumerate()
            .map(|(k, &t)| g.push(t, || at(k)))
            .collect()
    }

    #[test]
    fn policy_ranges() {
        assert!(TimingPolicy::default().check().is_ok());
        for (j, f) in [
            (0.0, 0.5),
            (0.5, 0.5),
            (f64::NAN, 0.5),
            (0.05, -1.0),
            (0.05, 61.0),
        ] {
            let e = TimingPolicy {
                jitter_fraction: j,
                max_fill_s: f,
            }
            .check()
            .unwrap_err()
            .to_string();
            assert!(e.contains("accepted"), "{e}");
        }
    }

    #[test]
    fn interval_estimate_is_robust_and_names_bad_rows() {
        let mut t: Vec<f64> = (0..100).map(|k| 0.005 * k as f64).collect();
        t.remove(10); // one dropped row
        assert!((estimate_interval(&t, at).unwrap() - 0.005).abs() < 1e-12);
        assert_eq!(estimate_interval(&t[..2], at).unwrap(), t[1] - t[0]);
        assert!(estimate_interval(&t[..1], at).is_err());
        let mut d = t.clone();
        d[5] = d[4];
        let e = estimate_interval(&d, at).unwrap_err().to_string();
        assert!(e.contains("line 7") && e.contains("duplicate"), "{e}");
        d[5] = d[4] - 0.001;
        let e = estimate_interval(&d, at).unwrap_err().to_string();
        assert!(e.contains("line 7") && e.contains("out of order"), "{e}");
        d[5] = f64::NAN;
        assert!(
            estimate_interval(&d, at)
                .unwrap_err()
                .to_string()
                .contains("line 7")
        );
    }

    #[test]
    fn uniform_times_map_one_to_one() {
        let t: Vec<f64> = (0..2000).map(|k| 12.0 + 0.005 * k as f64).collect();
        let steps = run(TimingPolicy::default(), &t).unwrap();
        for (k, s) in steps.iter().enumerate() {
            assert_eq!(s.missing, 0);
            assert_eq!(s.index, k as u64);
            assert!(!s.restart);
            assert!((s.time_s - t[k]).abs() < 1e-9);
        }
    }

    #[test]
    fn three_percent_jitter_is_accepted_and_measured() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
        let t: Vec<f64> = (0..20_000)
            .map(|k| 0.005 * (k as f64 + uniform(&mut rng, -0.03, 0.03)))
            .collect();
        let steps = run(TimingPolicy::default(), &t).unwrap();
        assert!(steps.iter().enumerate().all(|(k, s)| s.index == k as u64));
        let last = steps.last().unwrap();
        // The reported time is the slot's: jitter removed.
        assert!(
            (last.time_s - 0.005 * 19_999.0).abs() < 1e-5,
            "{}",
            last.time_s
        );
        let dt = estimate_interval(&t, at).unwrap();
        let mut g = TimeGrid::new(TimingPolicy::default().check().unwrap(), dt, t[0]).unwrap();
        for (k, &x) in t.iter().enumerate() {
            g.push(x, || at(k)).unwrap();
        }
        let r = g.report();
        assert_eq!((r.rows, r.filled, r.restarts), (20_000, 0, 0));
        assert!(
            (0.028..0.04).contains(&r.max_jitter_fraction),
            "{}",
            r.max_jitter_fraction
        );
    }

    #[test]
    fn one_percent_dropped_rows_are_filled_exactly() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let n = 50_000;
        let mut t = Vec::new();
        let mut dropped = 0u64;
        for k in 0..n {
            if k > 0 && k < n - 1 && uniform(&mut rng, 0.0, 1.0) < 0.01 {
                dropped += 1;
                continue;
            }
            t.push(0.005 * (k as f64 + uniform(&mut rng, -0.03, 0.03)));
        }
        assert!(dropped > 400, "{dropped}");
        let steps = run(TimingPolicy::default(), &t).unwrap();
        let filled: u64 = steps.iter().map(|s| s.missing).sum();
        assert_eq!(filled, dropped);
        assert_eq!(steps.last().unwrap().index, n as u64 - 1);
        // A fill's time is on the slot.
        let s = steps.iter().find(|s| s.missing > 0).unwrap();
        assert!((s.fill_time_s(0) - (s.time_s - s.interval_s * s.missing as f64)).abs() < 1e-12);
    }

    #[test]
    fn a_hole_up_to_max_fill_is_filled_and_a_longer_one_restarts() {
        let dt = 0.005;
        let policy = TimingPolicy::default().check().unwrap();
        for (missing, restart) in [(100u64, false), (101, true)] {
            let mut g = TimeGrid::new(policy, dt, 0.0).unwrap();
            for k in 0..50 {
                g.push(dt * k as f64, String::new).unwrap();
            }
            let t = dt * (49 + missing + 1) as f64;
            let s = g.push(t, String::new).unwrap();
            assert_eq!(s.restart, restart, "{missing}");
            assert_eq!(s.missing, if restart { 0 } else { missing });
            assert!((s.gap_s - dt * (missing + 1) as f64).abs() < 1e-12);
            assert!((s.time_s - t).abs() < 1e-9);
            // The grid carries on from the row after the hole.
            let s = g.push(t + dt, String::new).unwrap();
            assert_eq!((s.missing, s.restart), (0, false));
            assert_eq!(g.report().restarts, u64::from(restart));
        }
    }

    #[test]
    fn duplicates_backwards_and_between_slots_are_refused_with_the_place() {
        let policy = TimingPolicy::default().check().unwrap();
        let mut g = TimeGrid::new(policy, 0.005, 0.0).unwrap();
        for k in 0..3 {
            g.push(0.005 * k as f64, || at(k)).unwrap();
        }
        let e = g.push(0.010, || at(3)).unwrap_err().to_string();
        assert!(e.contains("line 5") && e.contains("duplicate"), "{e}");
        let e = g.push(0.008, || at(3)).unwrap_err().to_string();
        assert!(e.contains("line 5") && e.contains("out of order"), "{e}");
        let e = g.push(0.0125, || at(3)).unwrap_err().to_string();
        assert!(
            e.contains("line 5") && e.contains("between sample slots") && e.contains("5 %"),
            "{e}"
        );
        assert!(e.contains("0.015"), "{e}");
        let e = g.push(0.0101, || at(3)).unwrap_err().to_string();
        assert!(e.contains("two rows for one sample"), "{e}");
        let e = g.push(f64::NAN, || at(3)).unwrap_err().to_string();
        assert!(e.contains("not a finite"), "{e}");
        // Refused rows leave the grid unchanged.
        assert_eq!(g.push(0.015, || at(3)).unwrap().index, 3);
    }

    #[test]
    fn a_clock_100_ppm_fast_over_an_hour_is_followed() {
        let true_dt = 0.005 * (1.0 - 1e-4); // 200.02 Hz
        let n = 720_000usize;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let policy = TimingPolicy::default().check().unwrap();
        let mut g = TimeGrid::new(policy, 0.005, 0.0).unwrap();
        let mut last = None;
        for k in 0..n {
            let t = true_dt * (k as f64 + uniform(&mut rng, -0.03, 0.03) * f64::from(k > 0));
            last = Some(g.push(t, || at(k)).unwrap());
        }
        let r = g.report();
        assert_eq!((r.rows, r.filled, r.restarts), (n as u64, 0, 0));
        assert!(r.max_jitter_fraction < 0.04, "{}", r.max_jitter_fraction);
        assert!(
            (g.interval_s() / true_dt - 1.0).abs() < 2e-6,
            "{}",
            g.interval_s()
        );
        let last = last.unwrap();
        assert!((last.time_s - true_dt * (n - 1) as f64).abs() < 1e-4);
    }

    /// The naive control: every row assigned to its nearest slot of the true clock over
    /// the whole vector at once, against the streaming grid.
    #[test]
    fn streaming_slots_match_a_brute_force_assignment() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(99);
        let true_dt = 0.001 * (1.0 + 3e-5);
        let mut t = Vec::new();
        let mut skip = 0u64;
        for k in 0..30_000u64 {
            let r = uniform(&mut rng, 0.0, 1.0);
            // 2 % single drops, 0.1 % holes of 2–20 rows.
            if k > 0 && r > 0.999 {
                skip = 2 + (rng.next_u64() % 19);
            }
            if skip > 0 {
                skip -= 1;
                continue;
            }
            if k > 0 && r < 0.02 {
                continue;
            }
            t.push(true_dt * (k as f64 + uniform(&mut rng, -0.04, 0.04)));
        }
        let brute: Vec<u64> = t.iter().map(|x| (x / true_dt).round() as u64).collect();
        let steps = run(TimingPolicy::default(), &t).unwrap();
        let streamed: Vec<u64> = steps.iter().map(|s| s.index).collect();
        assert_eq!(streamed, brute);
        assert!(steps.iter().all(|s| !s.restart));
    }
}
