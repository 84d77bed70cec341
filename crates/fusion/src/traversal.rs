//! Black-box traversal comparison (paper §5.2): two runs over the same section of track —
//! e.g. yesterday's and today's estimated forces — aligned by distance and compared by
//! moving R² and Sprague & Geers metrics. The comparison gives no adhesion number; it
//! locates where the runs differ ("regions of change").
//!
//! # Method
//! 1. **Alignment.** The other run's distances are shifted by `offset_m` (its distance
//!    origin relative to the reference's). Both runs are resampled by linear interpolation
//!    onto one uniform grid `x_i = x_0 + i·Δx` over the overlap of their distance ranges.
//!    `Δx` defaults to the coarser of the two runs' mean sample spacings (no run is
//!    sampled finer than it was measured). Runs may have different speeds and sample
//!    rates; the distance of each must increase strictly (cut standstills first).
//! 2. **Moving metrics.** Over a window of `w = round(window_m/Δx)` grid points, with the
//!    reference as "measured" `m` and the other run as "computed" `c`:
//!    `R² = 1 − Σ(m − c)²/Σ(m − m̄)²` and Sprague & Geers `M = √(I_cc/I_mm) − 1`,
//!    `P = arccos(I_mc/√(I_mm·I_cc))/π`, `C = √(M² + P²)` (`postproc::metrics`, O(1) per
//!    point). A **centred** window (default) at `x_i` covers `x_{i−⌊w/2⌋} … x_{i+w−1−⌊w/2⌋}`,
//!    so a change is reported where it is; a **trailing** window covers `x_{i−w+1} … x_i`
//!    (what an on-board system knows at `x_i`; lags by half a window). Points whose window
//!    would leave the grid repeat the nearest full window's value.
//! 3. **Regions of change.** At each grid point the largest `C` over the compared columns
//!    is taken; maximal runs of points with `C > threshold_c` at least `min_region_m` long
//!    (counting `Δx` per point) are the regions, each with its peak `C`, the distance of
//!    the peak and the column that reached it.
//!
//! # Assumptions
//! * The runs cover the same track and their distances agree up to `offset_m` (an
//!   odometer error that grows along the run is not corrected).
//! * Linear interpolation is adequate: signal wavelengths are long against the sample
//!   spacing (the force estimates vary over metres; spacing is 0.1–0.3 m at 20–60 m/s and
//!   200 Hz).
//! * R² is relative to the reference's variance in the window; a window where the
//!   reference is constant (or either run has zero energy) is an error naming it.
//!
//! # Units
//! Distances in m; the metrics are dimensionless.

use crate::FusionError;
use postproc::metrics::{SpragueGeers, moving_r_squared_into, moving_sprague_geers_into};
use serde::Serialize;

/// Window placement relative to the point it is reported at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub enum WindowAlignment {
    /// Centred on the point (locates changes where they are).
    #[default]
    Centred,
    /// Ending at the point (causal, what is known on board at that point).
    Trailing,
}

/// Parameters of a traversal comparison.
///
/// | name | unit | default | range | meaning |
/// |---|---|---|---|---|
/// | `window_m` | m | 50 | (0, 1e6], ≥ 3 grid points | moving window length |
/// | `step_m` | m | coarser run's mean spacing | (0, window_m/3] | grid spacing |
/// | `offset_m` | m | 0 | finite | added to the other run's distances |
/// | `alignment` | – | centred | centred, trailing | window placement |
/// | `threshold_c` | – | 0.6 | (0, 10] | S&G comprehensive error above which a point is changed (0.6: above the 0.37–0.47 seen between dry runs with different sensor noise, below the ≈ 2 of a low patch; `docs/compare.md`) |
/// | `min_region_m` | m | 10 | [0, 1e6] | shortest region reported |
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CompareParams {
    /// Moving window length, m.
    pub window_m: f64,
    /// Grid spacing, m; `None` for the coarser run's mean sample spacing.
    pub step_m: Option<f64>,
    /// Added to the other run's distances, m.
    pub offset_m: f64,
    /// Window placement.
    pub alignment: WindowAlignment,
    /// Threshold on Sprague & Geers `C`.
    pub threshold_c: f64,
    /// Shortest region of change reported, m.
    pub min_region_m: f64,
}

impl Default for CompareParams {
    fn default() -> Self {
        Self {
            window_m: 50.0,
            step_m: None,
            offset_m: 0.0,
            alignment: WindowAlignment::Centred,
            threshold_c: 0.6,
            min_region_m: 10.0,
        }
    }
}

impl CompareParams {
    /// Checks the ranges in the table above (the grid-point counts are checked once the
    /// grid is known).
    pub fn check(&self) -> Result<(), FusionError> {
        let bad = |name, value, accepted| {
            Err(FusionError::ParameterOutOfRange {
                name,
                value,
                accepted,
            })
        };
        if !(self.window_m.is_finite() && self.window_m > 0.0 && self.window_m <= 1e6) {
            return bad("window_m", self.window_m, "a finite length in (0, 1e6] m");
        }
        if let Some(s) = self.step_m
            && !(s.is_finite() && s > 0.0 && s <= self.window_m / 3.0)
        {
            return bad(
                "step_m",
                s,
                "a finite spacing > 0 m and at most window_m / 3 (3 points per window)",
            );
        }
        if !self.offset_m.is_finite() {
            return bad("offset_m", self.offset_m, "a finite distance in m");
        }
        if !(self.threshold_c.is_finite() && self.threshold_c > 0.0 && self.threshold_c <= 10.0) {
            return bad("threshold_c", self.threshold_c, "a number in (0, 10]");
        }
        if !(self.min_region_m.is_finite() && (0.0..=1e6).contains(&self.min_region_m)) {
            return bad("min_region_m", self.min_region_m, "a length in [0, 1e6] m");
        }
        Ok(())
    }
}

/// One run: its distance (strictly increasing) and the compared columns, sample by sample.
#[derive(Debug, Clone, Copy)]
pub struct Run<'a> {
    /// Distance of each sample, m.
    pub distance_m: &'a [f64],
    /// The compared signals, each as long as `distance_m`, in the same order for both runs.
    pub columns: &'a [&'a [f64]],
}

/// Both runs resampled onto one uniform distance grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AlignedRuns {
    /// Grid distances (reference run's frame), m.
    pub distance_m: Vec<f64>,
    /// Grid spacing, m.
    pub step_m: f64,
    /// Reference columns on the grid.
    pub reference: Vec<Vec<f64>>,
    /// Other run's columns on the grid.
    pub other: Vec<Vec<f64>>,
}

/// Moving metrics of one column on the grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ColumnMetrics {
    /// Moving R² (reference as measured).
    pub r_squared: Vec<f64>,
    /// Sprague & Geers magnitude error `M`.
    pub sg_m: Vec<f64>,
    /// Sprague & Geers phase error `P`.
    pub sg_p: Vec<f64>,
    /// Sprague & Geers comprehensive error `C`.
    pub sg_c: Vec<f64>,
}

/// A region where the runs differ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Region {
    /// First grid distance of the region, m.
    pub start_m: f64,
    /// Last grid distance of the region, m.
    pub end_m: f64,
    /// Largest `C` in the region.
    pub peak_c: f64,
    /// Distance of the peak, m.
    pub peak_m: f64,
    /// Column (index into the compared columns) that reached the peak.
    pub peak_column: usize,
}

/// The result of a traversal comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TraversalComparison {
    /// The aligned runs.
    pub aligned: AlignedRuns,
    /// Window length in grid points.
    pub window_points: usize,
    /// Moving metrics per column.
    pub columns: Vec<ColumnMetrics>,
    /// Regions of change, in distance order.
    pub regions: Vec<Region>,
}

/// Checks one run and returns its mean sample spacing.
fn check_run(what: &'static str, run: &Run<'_>, columns: usize) -> Result<f64, FusionError> {
    let d = run.distance_m;
    if run.columns.len() != columns {
        return Err(FusionError::DimensionMismatch {
            what,
            expected: format!("{columns} columns"),
            actual: format!("{} columns", run.columns.len()),
        });
    }
    if d.len() < 2 {
        return Err(FusionError::DimensionMismatch {
            what,
            expected: "at least 2 samples".to_string(),
            actual: format!("{} samples", d.len()),
        });
    }
    let dist_what = if what == "reference" {
        "reference distance_m"
    } else {
        "other distance_m"
    };
    for k in 0..d.len() {
        let previous = if k == 0 { f64::NEG_INFINITY } else { d[k - 1] };
        if !(d[k].is_finite() && d[k] > previous) {
            return Err(FusionError::NotIncreasing {
                what: dist_what,
                sample: k as u64,
                value: d[k],
                previous,
            });
        }
    }
    for col in run.columns {
        if col.len() != d.len() {
            return Err(FusionError::DimensionMismatch {
                what,
                expected: format!("columns of {} samples (as distance_m)", d.len()),
                actual: format!("a column of {} samples", col.len()),
            });
        }
        if let Some(k) = col.iter().position(|v| !v.is_finite()) {
            return Err(FusionError::NonFiniteInput {
                what,
                index: k,
                value: col[k],
            });
        }
    }
    Ok((d[d.len() - 1] - d[0]) / (d.len() - 1) as f64)
}

/// Linear interpolation of `(x, y)` (x strictly increasing) at increasing points `at`,
/// written into `out`; every point must lie within `[x_0, x_last]`.
fn interpolate_into(x: &[f64], y: &[f64], offset: f64, at: &[f64], out: &mut [f64]) {
    let mut j = 0;
    let last = x.len() - 2;
    for (o, &a) in out.iter_mut().zip(at) {
        while j < last && x[j + 1] + offset < a {
            j += 1;
        }
        let (x0, x1) = (x[j] + offset, x[j + 1] + offset);
        let u = ((a - x0) / (x1 - x0)).clamp(0.0, 1.0);
        *o = y[j] + u * (y[j + 1] - y[j]);
    }
}

/// Resamples both runs onto a common uniform grid over their overlap (see the module
/// docs). `min_overlap_m` is the overlap needed (e.g. one window).
pub fn align(
    reference: &Run<'_>,
    other: &Run<'_>,
    step_m: Option<f64>,
    offset_m: f64,
    min_overlap_m: f64,
) -> Result<AlignedRuns, FusionError> {
    let n_cols = reference.columns.len();
    if n_cols == 0 {
        return Err(FusionError::DimensionMismatch {
            what: "reference",
            expected: "at least 1 column".to_string(),
            actual: "0 columns".to_string(),
        });
    }
    let spacing_ref = check_run("reference", reference, n_cols)?;
    let spacing_other = check_run("other", other, n_cols)?;
    let (rd, od) = (reference.distance_m, other.distance_m);
    let start = rd[0].max(od[0] + offset_m);
    let end = rd[rd.len() - 1].min(od[od.len() - 1] + offset_m);
    let step = step_m.unwrap_or(spacing_ref.max(spacing_other));
    if !(end - start >= min_overlap_m && end - start >= 2.0 * step) {
        return Err(FusionError::NoOverlap {
            reference_start_m: rd[0],
            reference_end_m: rd[rd.len() - 1],
            other_start_m: od[0] + offset_m,
            other_end_m: od[od.len() - 1] + offset_m,
            needed_m: min_overlap_m.max(2.0 * step),
        });
    }
    // 1e-9 of a step: the last grid point may fall on `end` up to rounding.
    let n = ((end - start) / step + 1e-9).floor() as usize + 1;
    let distance_m: Vec<f64> = (0..n).map(|i| (start + i as f64 * step).min(end)).collect();
    let resample = |run: &Run<'_>, offset: f64| -> Vec<Vec<f64>> {
        run.columns
            .iter()
            .map(|col| {
                let mut v = vec![0.0; n];
                interpolate_into(run.distance_m, col, offset, &distance_m, &mut v);
                v
            })
            .collect()
    };
    Ok(AlignedRuns {
        reference: resample(reference, 0.0),
        other: resample(other, offset_m),
        distance_m,
        step_m: step,
    })
}

/// Aligns two runs, computes the moving metrics of each column and finds the regions of
/// change (see the module docs).
pub fn compare_runs(
    reference: &Run<'_>,
    other: &Run<'_>,
    params: &CompareParams,
) -> Result<TraversalComparison, FusionError> {
    params.check()?;
    let aligned = align(
        reference,
        other,
        params.step_m,
        params.offset_m,
        params.window_m,
    )?;
    let step = aligned.step_m;
    let w = (params.window_m / step).round() as usize;
    if w < 3 {
        return Err(FusionError::ParameterOutOfRange {
            name: "window_m",
            value: params.window_m,
            accepted: "a window of at least 3 grid points (window_m ≥ 2.5·step_m)",
        });
    }
    let n = aligned.distance_m.len();
    // Whole points as the window length handed to postproc, which rounds it back to w.
    let window = w as f64 * step;
    let mut columns = Vec::with_capacity(aligned.reference.len());
    let mut r2 = vec![0.0; n];
    let mut sg = vec![SpragueGeers::default(); n];
    for (k, (m, c)) in aligned.reference.iter().zip(&aligned.other).enumerate() {
        let locate = |e: postproc::PostprocError| {
            let start = match e {
                postproc::PostprocError::Degenerate { start_sample, .. } => start_sample,
                _ => 0,
            };
            FusionError::Metric {
                column: k,
                grid_index: start,
                distance_m: aligned.distance_m[start.min(n - 1)],
                source: e,
            }
        };
        moving_r_squared_into(m, c, window, step, &mut r2).map_err(locate)?;
        moving_sprague_geers_into(m, c, window, step, &mut sg).map_err(locate)?;
        // Trailing value at t covers [t − w + 1, t]; centred at i is trailing at i + w − 1 − ⌊w/2⌋.
        let shift = match params.alignment {
            WindowAlignment::Trailing => 0,
            WindowAlignment::Centred => w - 1 - w / 2,
        };
        let at = |i: usize| (i + shift).min(n - 1);
        columns.push(ColumnMetrics {
            r_squared: (0..n).map(|i| r2[at(i)]).collect(),
            sg_m: (0..n).map(|i| sg[at(i)].magnitude).collect(),
            sg_p: (0..n).map(|i| sg[at(i)].phase).collect(),
            sg_c: (0..n).map(|i| sg[at(i)].comprehensive).collect(),
        });
    }
    let c_cols: Vec<&[f64]> = columns.iter().map(|c| c.sg_c.as_slice()).collect();
    let regions = regions_of_change(
        &aligned.distance_m,
        step,
        &c_cols,
        params.threshold_c,
        params.min_region_m,
    );
    Ok(TraversalComparison {
        aligned,
        window_points: w,
        columns,
        regions,
    })
}

/// Maximal runs of grid points where the largest `C` over `c_columns` exceeds `threshold`,
/// at least `min_length_m` long (each point counts `step_m`).
pub fn regions_of_change(
    distance_m: &[f64],
    step_m: f64,
    c_columns: &[&[f64]],
    threshold: f64,
    min_length_m: f64,
) -> Vec<Region> {
    let mut regions = Vec::new();
    let mut current: Option<(usize, Region)> = None;
    let n = distance_m.len();
    for i in 0..=n {
        let peak = (i < n)
            .then(|| {
                c_columns
                    .iter()
                    .enumerate()
                    .map(|(k, c)| (k, c[i]))
                    .max_by(|a, b| a.1.total_cmp(&b.1))
            })
            .flatten()
            .filter(|(_, c)| *c > threshold);
        match (peak, current.as_mut()) {
            (Some((k, c)), None) => {
                current = Some((
                    i,
                    Region {
                        start_m: distance_m[i],
                        end_m: distance_m[i],
                        peak_c: c,
                        peak_m: distance_m[i],
                        peak_column: k,
                    },
                ));
            }
            (Some((k, c)), Some((_, r))) => {
                r.end_m = distance_m[i];
                if c > r.peak_c {
                    r.peak_c = c;
                    r.peak_m = distance_m[i];
                    r.peak_column = k;
                }
            }
            (None, Some(_)) => {
                if let Some((first, r)) = current.take()
                    && (i - first) as f64 * step_m >= min_length_m - 1e-9 * step_m
                {
                    regions.push(r);
                }
            }
            (None, None) => {}
        }
    }
    regions
}
