//! Odometry alignment of two passes over the same track by cross-correlating a
//! track-fixed signal both measured (by default the bogie's lateral acceleration, whose
//! low-frequency content follows the track's alignment irregularity and curvature).
//!
//! Model: a pass's odometer (distance integrated from speed) differs from the
//! reference's by an offset and a scale (wheel-diameter error, slip),
//!
//! ```text
//! d_reference = offset_m + scale · d_pass
//! ```
//!
//! Method (brute force, no local optimum to fall into): both signals are averaged onto a
//! uniform distance grid of `grid_m`, band-limited (a moving mean over `highpass_m`
//! removed, a moving mean over `lowpass_m` kept) and standardised; for every scale on a
//! grid of `1 ± max_scale_error` fine enough that the pass's far end moves by at most half
//! a grid step between neighbouring scales, the pass signal is resampled into the
//! reference frame and correlated with the reference at every lag within
//! `±max_offset_m`; the normalised correlation (over the overlap, at least
//! `min_overlap` of the shorter pass) is maximised, and the offset refined to a fraction
//! of a grid step by a parabola through the peak and its neighbours. The resolution is
//! therefore about `grid_m / 4` in offset and `grid_m / (2 L)` in scale for a pass of
//! length `L`; `docs/map.md` has the parameters.

use crate::bail;
use crate::error::Result;
use crate::io::ColumnReader;

/// Alignment parameters (distances in metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlignParams {
    /// Grid spacing \[m\], (0, 10].
    pub grid_m: f64,
    /// Largest offset searched \[m\], [0, 1e4].
    pub max_offset_m: f64,
    /// Largest relative scale error searched \[-\], [0, 0.1].
    pub max_scale_error: f64,
    /// Moving-mean length removed (high-pass) \[m\], > `lowpass_m`.
    pub highpass_m: f64,
    /// Moving-mean length kept (low-pass) \[m\], ≥ `grid_m`.
    pub lowpass_m: f64,
    /// Shortest overlap accepted, as a share of the shorter pass \[-\], (0, 1].
    pub min_overlap: f64,
    /// Smallest peak correlation accepted \[-\], [0, 1): below it the passes are taken
    /// for different track (another route, the other direction). Default 0.5: on the
    /// route demo, the same track at different speeds correlates at 0.93–0.997 and
    /// different tracks (other irregularity seeds, 1.5 km) at 0.16 at best; the largest
    /// chance correlation over the search grows for shorter passes (about 0.4 for 600 m).
    pub min_correlation: f64,
}

impl Default for AlignParams {
    fn default() -> Self {
        Self {
            grid_m: 0.5,
            max_offset_m: 60.0,
            max_scale_error: 0.02,
            highpass_m: 60.0,
            lowpass_m: 2.0,
            min_overlap: 0.5,
            min_correlation: 0.5,
        }
    }
}

impl AlignParams {
    /// Checks the ranges.
    ///
    /// # Errors
    /// A parameter outside its range, named with the range.
    pub fn validate(&self) -> Result<()> {
        let p = self;
        let ok = |v: f64, lo: f64, hi: f64| v.is_finite() && v >= lo && v <= hi;
        if !ok(p.grid_m, 1e-3, 10.0) {
            bail!("alignment grid {} m outside [0.001, 10] m", p.grid_m);
        }
        if !ok(p.max_offset_m, 0.0, 1e4) {
            bail!(
                "largest alignment offset {} m outside [0, 10000] m",
                p.max_offset_m
            );
        }
        if !ok(p.max_scale_error, 0.0, 0.1) {
            bail!(
                "largest odometry scale error {} outside [0, 0.1]",
                p.max_scale_error
            );
        }
        if !ok(p.lowpass_m, p.grid_m, 1e3) || !ok(p.highpass_m, p.lowpass_m * 2.0, 1e4) {
            bail!(
                "alignment band {}–{} m: need grid ({} m) ≤ low-pass, 2 × low-pass ≤ high-pass ≤ 10000 m",
                p.lowpass_m,
                p.highpass_m,
                p.grid_m
            );
        }
        if !(p.min_overlap > 0.0 && p.min_overlap <= 1.0) {
            bail!("smallest overlap {} outside (0, 1]", p.min_overlap);
        }
        if !(p.min_correlation >= 0.0 && p.min_correlation < 1.0) {
            bail!("smallest correlation {} outside [0, 1)", p.min_correlation);
        }
        Ok(())
    }
}

/// One pass's alignment to the reference: `d_reference = offset_m + scale · d_pass`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Alignment {
    /// Offset \[m\].
    pub offset_m: f64,
    /// Scale \[-\].
    pub scale: f64,
    /// Peak normalised correlation \[-\].
    pub correlation: f64,
}

impl Alignment {
    /// No change (the reference itself).
    pub const IDENTITY: Self = Self {
        offset_m: 0.0,
        scale: 1.0,
        correlation: 1.0,
    };

    /// A pass distance in the reference frame.
    pub fn apply(&self, d_pass_m: f64) -> f64 {
        self.offset_m + self.scale * d_pass_m
    }
}

/// A signal along distance, prepared for correlation: standardised values on a uniform
/// grid starting at `start_m`.
#[derive(Debug, Clone)]
pub struct Track {
    start_m: f64,
    step_m: f64,
    values: Vec<f64>,
}

impl Track {
    /// Averages `signal` onto the grid over `distance_m` (increasing, checked by the
    /// caller), band-limits and standardises it.
    ///
    /// # Errors
    /// Fewer than 8 grid points, or a constant signal.
    pub fn new(distance_m: &[f64], signal: &[f64], p: &AlignParams) -> Result<Self> {
        let (Some(&d0), Some(&d1)) = (distance_m.first(), distance_m.last()) else {
            bail!("no samples to align");
        };
        let n = ((d1 - d0) / p.grid_m).floor() as usize + 1;
        if n < 8 {
            bail!(
                "a pass of {:.1} m is too short to align on a {} m grid",
                d1 - d0,
                p.grid_m
            );
        }
        let mut sum = vec![0.0; n];
        let mut count = vec![0u32; n];
        for (&d, &v) in distance_m.iter().zip(signal) {
            let i = (((d - d0) / p.grid_m).round() as usize).min(n - 1);
            sum[i] += v;
            count[i] += 1;
        }
        // Empty cells (sparse samples): linear fill between filled neighbours.
        let mut raw: Vec<f64> = sum
            .iter()
            .zip(&count)
            .map(|(s, &c)| if c > 0 { s / f64::from(c) } else { f64::NAN })
            .collect();
        fill_gaps(&mut raw);
        let lo = moving_mean(&raw, (p.lowpass_m / p.grid_m).round().max(1.0) as usize);
        let hi = moving_mean(&raw, (p.highpass_m / p.grid_m).round().max(1.0) as usize);
        let mut values: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| a - b).collect();
        let mean = values.iter().sum::<f64>() / n as f64;
        let sd = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        if !(sd.is_finite() && sd > 0.0) {
            bail!("the alignment signal is constant: nothing to correlate");
        }
        for v in &mut values {
            *v = (*v - mean) / sd;
        }
        Ok(Self {
            start_m: d0,
            step_m: p.grid_m,
            values,
        })
    }

    /// The length covered \[m\].
    pub fn length_m(&self) -> f64 {
        self.step_m * (self.values.len() - 1) as f64
    }

    /// Linear interpolation at distance `d` (NaN outside).
    fn at(&self, d: f64) -> f64 {
        let x = (d - self.start_m) / self.step_m;
        if x < 0.0 || x > (self.values.len() - 1) as f64 {
            return f64::NAN;
        }
        let i = (x.floor() as usize).min(self.values.len() - 2);
        let f = x - i as f64;
        self.values[i] * (1.0 - f) + self.values[i + 1] * f
    }
}

/// Aligns `pass` to `reference`.
///
/// # Errors
/// Invalid parameters; passes that do not overlap by `min_overlap`; a best correlation
/// below `min_correlation` (the passes are not over the same track).
pub fn align(reference: &Track, pass: &Track, p: &AlignParams) -> Result<Alignment> {
    p.validate()?;
    let g = p.grid_m;
    let len = pass.length_m();
    // Scale step: the pass's far end moves by half a grid step at most.
    let ds = if len > 0.0 { 0.5 * g / len } else { 1.0 };
    let n_scales = (p.max_scale_error / ds).ceil() as i64;
    let n_lags = (p.max_offset_m / g).round() as i64;
    let nr = reference.values.len();
    let min_pts = (p.min_overlap * nr.min(pass.values.len()) as f64).max(8.0) as usize;
    let mut best = (f64::NEG_INFINITY, 0.0, 1.0); // (corr, offset, scale)
    let mut best_row: Vec<f64> = Vec::new();
    let mut row = Vec::with_capacity((2 * n_lags + 1) as usize);
    let mut u = Vec::new();
    for si in -n_scales..=n_scales {
        let scale = 1.0 + si as f64 * ds;
        // Offsets are searched around the one that lines the passes' starts up.
        let base = ((reference.start_m - scale * pass.start_m) / g).round() * g;
        // Reference grid point k is at d_ref = r0 + k g; with offset = base + lag g the
        // pass is read at d_pass = (r0 + (k - lag) g - base) / scale = u[k - lag + n_lags]:
        // one resampling per scale serves every lag.
        u.clear();
        u.extend(
            (0..nr as i64 + 2 * n_lags)
                .map(|m| pass.at((reference.start_m + (m - n_lags) as f64 * g - base) / scale)),
        );
        row.clear();
        for lag in -n_lags..=n_lags {
            let from = (n_lags - lag) as usize;
            row.push(correlation(&reference.values, &u[from..from + nr], min_pts));
        }
        for (j, &c) in row.iter().enumerate() {
            if c > best.0 {
                best = (c, base + (j as i64 - n_lags) as f64 * g, scale);
                best_row.clone_from(&row);
            }
        }
    }
    if !best.0.is_finite() {
        bail!(
            "the passes overlap by less than {:.0} % within ±{} m: not the same stretch of track?",
            100.0 * p.min_overlap,
            p.max_offset_m
        );
    }
    let (corr, mut offset, scale) = best;
    // Parabolic refinement of the offset through the peak's neighbours.
    let base = (reference.start_m - scale * pass.start_m) / g;
    let j = ((offset / g - base.round()).round() as i64 + n_lags) as usize;
    if j > 0 && j + 1 < best_row.len() {
        let (a, b, c) = (best_row[j - 1], best_row[j], best_row[j + 1]);
        let den = a - 2.0 * b + c;
        if a.is_finite() && c.is_finite() && den < 0.0 {
            offset += g * (0.5 * (a - c) / den).clamp(-0.5, 0.5);
        }
    }
    if corr < p.min_correlation {
        bail!(
            "best correlation {corr:.3} is below {}: the passes do not look like the same track (another route, the other direction, or a search range too small)",
            p.min_correlation
        );
    }
    Ok(Alignment {
        offset_m: offset,
        scale,
        correlation: corr,
    })
}

/// Normalised correlation over the points where both are finite (at least `min_pts`).
fn correlation(a: &[f64], b: &[f64], min_pts: usize) -> f64 {
    let (mut n, mut sab, mut saa, mut sbb) = (0usize, 0.0, 0.0, 0.0);
    for (&x, &y) in a.iter().zip(b) {
        if y.is_finite() {
            n += 1;
            sab += x * y;
            saa += x * x;
            sbb += y * y;
        }
    }
    if n < min_pts || saa <= 0.0 || sbb <= 0.0 {
        return f64::NEG_INFINITY;
    }
    sab / (saa * sbb).sqrt()
}

/// Centred moving mean over `w` points (shorter at the ends).
fn moving_mean(x: &[f64], w: usize) -> Vec<f64> {
    let n = x.len();
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0);
    for v in x {
        prefix.push(prefix.last().copied().unwrap_or(0.0) + v);
    }
    let h = w / 2;
    (0..n)
        .map(|i| {
            let lo = i.saturating_sub(h);
            let hi = (i + w - h).min(n);
            (prefix[hi] - prefix[lo]) / (hi - lo) as f64
        })
        .collect()
}

/// Replaces NaN runs by linear interpolation (held at the ends).
fn fill_gaps(x: &mut [f64]) {
    let known: Vec<usize> = (0..x.len()).filter(|&i| x[i].is_finite()).collect();
    let (Some(&first), Some(&last)) = (known.first(), known.last()) else {
        return;
    };
    let (v0, v1) = (x[first], x[last]);
    x[..first].fill(v0);
    x[last..].fill(v1);
    for w in known.windows(2) {
        let (l, r) = (w[0], w[1]);
        let (a, b) = (x[l], x[r]);
        for (j, v) in x[l + 1..r].iter_mut().enumerate() {
            let f = (j + 1) as f64 / (r - l) as f64;
            *v = a * (1.0 - f) + b * f;
        }
    }
}

/// A pass's track-fixed signal for alignment, read from its sensor (or estimates) CSV.
#[derive(Debug, Clone)]
pub struct AlignSignal {
    /// The source's name.
    pub name: String,
    /// First and last `time_s` \[s\].
    pub time_span_s: (f64, f64),
    /// `distance_m` \[m\].
    pub distance_m: Vec<f64>,
    /// The signal column.
    pub values: Vec<f64>,
}

impl AlignSignal {
    /// Reads `time_s`, `distance_m` and `column`.
    ///
    /// # Errors
    /// A missing column, a value that is not finite, time that does not increase or
    /// distance that decreases (file, line and column named), fewer than 2 rows.
    pub fn read(mut reader: ColumnReader, column: &str) -> Result<Self> {
        let name = reader.name().to_string();
        let wanted = ["time_s", "distance_m", column];
        let mut idx = Vec::new();
        for w in wanted {
            match reader.position(w) {
                Some(i) => idx.push(i),
                None => bail!(
                    "{name}: missing column '{w}' (columns present: {}){}",
                    reader.headers().join(", "),
                    if w == column {
                        "; choose the alignment signal with --align-column"
                    } else {
                        ""
                    }
                ),
            }
        }
        let mut row = [0.0; 3];
        let (mut t, mut d, mut v) = (Vec::new(), Vec::new(), Vec::new());
        while let Some(line) = reader.next_row(&mut [])? {
            reader.numbers_at(&idx, &mut row)?;
            for (j, x) in row.iter().enumerate() {
                if !x.is_finite() {
                    bail!(
                        "{name}: line {line}, column '{}': {x} is not a finite number",
                        wanted[j]
                    );
                }
            }
            if let (Some(&t0), Some(&d0)) = (t.last(), d.last()) {
                if row[0] <= t0 {
                    bail!(
                        "{name}: line {line}, column 'time_s': {} after {t0}; time must increase",
                        row[0]
                    );
                }
                if row[1] < d0 {
                    bail!(
                        "{name}: line {line}, column 'distance_m': {} after {d0}; distance must not decrease",
                        row[1]
                    );
                }
            }
            t.push(row[0]);
            d.push(row[1]);
            v.push(row[2]);
        }
        if t.len() < 2 {
            bail!("{name}: needs at least 2 data rows");
        }
        Ok(Self {
            name,
            time_span_s: (t[0], t[t.len() - 1]),
            distance_m: d,
            values: v,
        })
    }

    /// Checks that this signal and `evidence` are the same pass (same time span within
    /// one sample interval of the evidence).
    ///
    /// # Errors
    /// The spans differ, both files named.
    pub fn check_same_pass(&self, evidence: &crate::map::PassEvidence) -> Result<()> {
        let t = &evidence.time_s;
        let dt = if t.len() > 1 {
            (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64
        } else {
            0.0
        };
        let tol = dt.max(1e-9) + 1e-9 * t[0].abs();
        let (a, b) = self.time_span_s;
        if (a - t[0]).abs() > tol || (b - t[t.len() - 1]).abs() > tol {
            bail!(
                "{} (time_s {a}–{b} s) and {} (time_s {}–{} s) are not the same pass: give the sensor files in the order of the adhesion files",
                self.name,
                evidence.name,
                t[0],
                t[t.len() - 1]
            );
        }
        Ok(())
    }
}

/// Aligns two passes' signals: `d_reference = offset_m + scale · d_other`.
///
/// # Errors
/// As [`Track::new`] (the file named) and [`align`].
pub fn align_signals(
    reference: &AlignSignal,
    other: &AlignSignal,
    p: &AlignParams,
) -> Result<Alignment> {
    let track = |s: &AlignSignal| {
        Track::new(&s.distance_m, &s.values, p)
            .map_err(|e| e.context(format!("aligning {}", s.name)))
    };
    align(&track(reference)?, &track(other)?, p)
        .map_err(|e| e.context(format!("aligning {} to {}", other.name, reference.name)))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use rand_chacha::rand_core::{Rng as _, SeedableRng as _};

    fn uniform(rng: &mut rand_chacha::ChaCha8Rng, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }

    /// A seeded band-limited random "track": a sum of sines with wavelengths 4–60 m.
    fn track(seed: u64) -> impl Fn(f64) -> f64 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let waves: Vec<(f64, f64, f64)> = (0..40)
            .map(|_| {
                let lambda = uniform(&mut rng, 4.0, 60.0);
                (
                    std::f64::consts::TAU / lambda,
                    uniform(&mut rng, 0.0, std::f64::consts::TAU),
                    uniform(&mut rng, 0.2, 1.0),
                )
            })
            .collect();
        move |d| waves.iter().map(|(k, ph, a)| a * (k * d + ph).sin()).sum()
    }

    /// Samples of a pass: every 0.15 m of true distance over `len`, measured distance
    /// `o + c d`, signal `f(d)` plus seeded white noise.
    fn pass(
        f: &dyn Fn(f64) -> f64,
        o: f64,
        c: f64,
        len: f64,
        noise: f64,
        seed: u64,
    ) -> (Vec<f64>, Vec<f64>) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let n = (len / 0.15) as usize;
        (0..n)
            .map(|i| {
                let d = 0.15 * i as f64;
                (o + c * d, f(d) + noise * uniform(&mut rng, -1.7, 1.7))
            })
            .unzip()
    }

    /// A known offset and scale are recovered within the method's resolution: a quarter
    /// grid step (0.125 m) in offset plus what the scale step moves over the pass, and
    /// half the scale step (0.5 × 0.5 m / 1500 m = 1.7e-4) in scale; we allow 0.3 m and
    /// 2e-4 (noise of the same rms as the signal on each sample).
    #[test]
    fn recovers_a_known_offset_and_scale() {
        let f = track(7);
        let p = AlignParams::default();
        let (rd, rs) = pass(&f, 0.0, 1.0, 1500.0, 1.0, 1);
        let reference = Track::new(&rd, &rs, &p).unwrap();
        for (k, (o, c)) in [(23.7, 1.0085), (-28.2, 0.9912), (4.1, 1.0)]
            .into_iter()
            .enumerate()
        {
            let (pd, ps) = pass(&f, o, c, 1500.0, 1.0, 10 + k as u64);
            let other = Track::new(&pd, &ps, &p).unwrap();
            let a = align(&reference, &other, &p).unwrap();
            // d_ref = d_true = (d_pass - o) / c.
            let (want_s, want_o) = (1.0 / c, -o / c);
            assert!((a.scale - want_s).abs() < 2e-4, "{a:?} want scale {want_s}");
            // Offsets compared where the passes are (mid-pass), where the scale's
            // resolution matters least.
            let mid = 750.0;
            let err = a.apply(o + c * mid) - mid;
            assert!(err.abs() < 0.3, "{a:?}: {err} m at mid-pass");
            assert!(
                (a.offset_m - want_o).abs() < 0.5,
                "{a:?} want offset {want_o}"
            );
            assert!(a.correlation > 0.5, "{a:?}");
        }
    }

    /// Different tracks are refused by the correlation floor.
    #[test]
    fn refuses_a_different_track() {
        let p = AlignParams::default();
        let (rd, rs) = pass(&track(7), 0.0, 1.0, 1000.0, 0.2, 1);
        let (od, os) = pass(&track(8), 0.0, 1.0, 1000.0, 0.2, 2);
        let e = align(
            &Track::new(&rd, &rs, &p).unwrap(),
            &Track::new(&od, &os, &p).unwrap(),
            &p,
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("do not look like the same track"),
            "{e}"
        );
    }

    #[test]
    fn fills_gaps_and_means() {
        let mut x = [f64::NAN, 1.0, f64::NAN, 3.0, f64::NAN];
        fill_gaps(&mut x);
        assert_eq!(x, [1.0, 1.0, 2.0, 3.0, 3.0]);
        assert_eq!(moving_mean(&[1.0, 2.0, 3.0], 3), [1.5, 2.0, 2.5]);
    }
}
