//! Scores: R² of the estimates against the simulated truth, and the classification scores
//! (accuracy, confusion, detection delays, false alarms; `fusion::evaluate`) of the fused
//! output and of each method alone — as an [`Observer`] of [`crate::chain::run_scenario`]
//! ([`Scorer`]), or by joining an adhesion CSV with a truth CSV row by row
//! ([`evaluate_csv`]).

use crate::bail;
use crate::chain::{ChainOutput, Observer};
use crate::error::{Result, ResultExt as _};
use crate::io::ColumnReader;
use fusion::Calibration;
use fusion::calibration::Method;
use fusion::evaluate::{EvaluateParams, Evaluation, Evaluator, Truth};
use std::sync::Arc;
use vehicle_dynamics::{Sample, SimulationSummary};

/// Running R² of one channel.
#[derive(Debug, Clone, Copy, Default)]
pub struct R2Acc {
    n: f64,
    sum: f64,
    sum_sq: f64,
    sse: f64,
}

impl R2Acc {
    /// Adds one (truth, estimate) pair.
    pub fn push(&mut self, truth: f64, est: f64) {
        self.n += 1.0;
        self.sum += truth;
        self.sum_sq += truth * truth;
        self.sse += (truth - est) * (truth - est);
    }
    /// R² = 1 − SSE/SST (NaN with fewer than 2 samples or a constant truth).
    pub fn value(&self) -> f64 {
        let sst = self.sum_sq - self.sum * self.sum / self.n;
        if self.n < 2.0 || sst <= 0.0 {
            f64::NAN
        } else {
            1.0 - self.sse / sst
        }
    }
    /// Why [`R2Acc::value`] is NaN, for a report: `None` when it is defined.
    pub fn undefined_reason(&self) -> Option<&'static str> {
        if self.n < 2.0 {
            Some("fewer than 2 samples after the settling time")
        } else if self.sum_sq - self.sum * self.sum / self.n <= 0.0 {
            Some("the truth is constant (SST = 0)")
        } else {
            None
        }
    }
    /// Samples pushed.
    pub fn samples(&self) -> f64 {
        self.n
    }
    /// rms of the truth.
    pub fn rms_true(&self) -> f64 {
        (self.sum_sq / self.n).sqrt()
    }
    /// rms of the error (truth − estimate).
    pub fn rms_error(&self) -> f64 {
        (self.sse / self.n).sqrt()
    }
}

/// Default settling time excluded from the estimator's R² \[s\] (`run --score-settle`,
/// `estimate --settle`, the Python `run_chain`).
pub const DEFAULT_R2_SETTLE_S: f64 = 2.0;

/// What one scored run of the chain gives.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// R² accumulators per channel (F1..F4, M1..M4).
    pub r2: [R2Acc; 8],
    /// The simulation's statistics.
    pub summary: SimulationSummary,
    /// The fused classification's scores.
    pub fused: Evaluation,
    /// Each method's scores (the class nearest its coordinate), for the methods used.
    pub methods: Vec<(Method, Evaluation)>,
}

/// Maps a scenario's condition indices to calibration classes and scores every sample:
/// the estimates against the truth forces (after `r2_settle_s`), the fused class and each
/// method's class against the truth under the wheelsets.
pub struct Scorer {
    classes: Vec<String>,
    scenario_names: Vec<String>,
    /// Scenario condition index → calibration class index.
    map: Vec<Option<usize>>,
    r2_settle_s: f64,
    r2: [R2Acc; 8],
    fused: Evaluator,
    per_method: Vec<(usize, Method, Evaluator)>,
}

impl Scorer {
    /// A scorer for a scenario whose conditions are `scenario_names` (they must be
    /// calibration classes), for the methods `used` by the chain's classifier.
    ///
    /// # Errors
    /// Evaluation parameters out of range.
    pub fn new(
        calibration: &Arc<Calibration>,
        scenario_names: &[String],
        used: impl Iterator<Item = Method>,
        evaluate: EvaluateParams,
        r2_settle_s: f64,
    ) -> Result<Self> {
        let cal = calibration;
        let low: Vec<bool> = (0..cal.classes.len()).map(|k| cal.is_low(k)).collect();
        let new_eval = || Evaluator::new(cal.classes.clone(), low.clone(), evaluate);
        let mut per_method = Vec::new();
        for m in used {
            per_method.push((m.index(), m, new_eval()?));
        }
        Ok(Self {
            classes: cal.classes.clone(),
            scenario_names: scenario_names.to_vec(),
            map: scenario_names.iter().map(|n| cal.class_index(n)).collect(),
            r2_settle_s,
            r2: [R2Acc::default(); 8],
            fused: new_eval()?,
            per_method,
        })
    }

    /// The scores, with the simulation's statistics.
    pub fn finish(self, summary: SimulationSummary) -> Outcome {
        Outcome {
            r2: self.r2,
            summary,
            fused: self.fused.finish(),
            methods: self
                .per_method
                .into_iter()
                .map(|(_, m, ev)| (m, ev.finish()))
                .collect(),
        }
    }
}

/// The calibration class of the condition under the leading wheelset, and the truth of
/// the sample (that class, or a transition when the wheelsets are on different ones).
///
/// # Errors
/// A condition of the scenario that is not a calibration class.
pub fn sample_truth(
    map: &[Option<usize>],
    scenario_names: &[String],
    classes: &[String],
    s: &Sample,
) -> Result<(usize, Truth)> {
    let idx: [Option<usize>; 4] = std::array::from_fn(|i| map[s.truth.adhesion[i]]);
    let Some(leading) = idx[0] else {
        bail!(
            "condition '{}' of the scenario is not a calibration class ({})",
            scenario_names[s.truth.adhesion[0]],
            classes.join(", ")
        );
    };
    let truth = if idx.iter().all(|k| *k == Some(leading)) {
        Truth::Class(leading)
    } else {
        Truth::Transition
    };
    Ok((leading, truth))
}

impl Observer for Scorer {
    fn observe(&mut self, s: &Sample, out: &ChainOutput<'_>) -> Result<()> {
        if s.time_s >= self.r2_settle_s {
            let est = out.estimate.channels();
            for (k, a) in self.r2.iter_mut().enumerate() {
                let t = if k < 4 {
                    s.truth.force_lat_n[k]
                } else {
                    s.truth.torque_yaw_nm[k - 4]
                };
                a.push(t, est[k]);
            }
        }
        let (leading, truth) = sample_truth(&self.map, &self.scenario_names, &self.classes, s)?;
        let Some(c) = out.classification else {
            bail!("the scorer needs a classifying chain (this one has no calibration)");
        };
        self.fused
            .push(s.time_s, s.distance_m, truth, leading, c.condition)?;
        let top = self.classes.len() - 1;
        for (i, _, ev) in self.per_method.iter_mut() {
            let k = c.method_class(*i).unwrap_or(0).min(top);
            ev.push(s.time_s, s.distance_m, truth, leading, k)?;
        }
        Ok(())
    }
}

/// Condition names accepted, for messages.
fn accepted(names: &[String]) -> String {
    names.join(", ")
}

fn class_of(names: &[String], text: &str) -> Option<usize> {
    names.iter().position(|n| n == text)
}

/// An evaluator for the classes `names` (best adhesion first) with `low_classes` raising
/// the low-adhesion alarm.
///
/// # Errors
/// A low class that is not one of `names` (the message lists them); parameters out of
/// range.
pub fn evaluator(
    names: &[String],
    low_classes: &[String],
    params: EvaluateParams,
) -> Result<Evaluator> {
    let mut low = vec![false; names.len()];
    for l in low_classes {
        match class_of(names, l) {
            Some(i) => low[i] = true,
            None => bail!(
                "--low-classes: '{l}' is not one of --classes ({})",
                accepted(names)
            ),
        }
    }
    Evaluator::new(names.to_vec(), low, params).context("evaluation")
}

/// True when two sample times are the same sample.
/// Rows of the adhesion and truth files join when their times differ by at most this
/// fraction of the truth's sample interval: `classify` keeps a measured row's own time
/// stamp, which jitters about its sample slot (accepted up to `--jitter`, at most 0.45).
pub const JOIN_TOLERANCE: f64 = 0.45;

fn same_time(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol.max(1e-9).max(1e-12 * a.abs())
}

/// Scores an adhesion CSV (`adh`, opened with `time_s` wanted: the output of `classify`)
/// against the truth of a sensor CSV (`truth`, opened with `time_s, distance_m`: the
/// output of `simulate`), joined row by row on time (within [`JOIN_TOLERANCE`] of the
/// sample interval). `names` are the classes.
///
/// # Errors
/// Rows that do not join, an unknown condition name, a missing column (each named with
/// file and line).
pub fn evaluate_csv(
    mut adh: ColumnReader,
    mut truth: ColumnReader,
    names: &[String],
    mut ev: Evaluator,
) -> Result<Evaluation> {
    let names = names.to_vec();
    let adh_name = adh.name().to_string();
    let Some(cond_col) = adh.position("condition") else {
        bail!(
            "{adh_name}: missing column 'condition' (columns present: {}); --input is the adhesion CSV of `classify`",
            adh.headers().join(", ")
        );
    };
    let truth_name = truth.name().to_string();
    let ws_names: Vec<String> = (1..=4).map(|i| format!("ws{i}_adhesion_true")).collect();
    let mut ws_cols = [0usize; 4];
    for (slot, n) in ws_cols.iter_mut().zip(&ws_names) {
        *slot = truth.position(n).with_context(|| {
            format!(
                "{truth_name}: missing truth column '{n}' (columns present: {}); --truth is the sensor CSV of `simulate`",
                truth.headers().join(", ")
            )
        })?;
    }

    let mut arow = [0.0];
    let mut trow = [0.0; 2];
    let mut rows = 0u64;
    let mut first: Option<(f64, f64, u64, u64)> = None;
    let mut tol = 0.0;
    loop {
        let a = adh.next_row(&mut arow)?;
        let t = truth.next_row(&mut trow)?;
        let (aline, tline) = match (a, t) {
            (None, None) => break,
            (Some(l), None) => bail!(
                "{truth_name} ends after {rows} data rows but {adh_name} continues at line {l}; the files must have the same rows"
            ),
            (None, Some(l)) => bail!(
                "{adh_name} ends after {rows} data rows but {truth_name} continues at line {l}; the files must have the same rows"
            ),
            (Some(a), Some(t)) => (a, t),
        };
        let (time_s, distance_m) = (trow[0], trow[1]);
        // The tolerance needs the truth's interval: the first row is checked with the
        // second.
        match first {
            None => first = Some((arow[0], time_s, aline, tline)),
            Some((a0, t0, l0, m0)) => {
                if rows == 1 {
                    tol = JOIN_TOLERANCE * (time_s - t0).abs();
                    if !same_time(a0, t0, tol) {
                        bail!(
                            "{adh_name}: line {l0} has time_s = {a0} but {truth_name}: line {m0} has time_s = {t0}; rows are joined by time (within {JOIN_TOLERANCE} of the sample interval)"
                        );
                    }
                }
                if !same_time(arow[0], time_s, tol) {
                    bail!(
                        "{adh_name}: line {aline} has time_s = {} but {truth_name}: line {tline} has time_s = {time_s}; rows are joined by time (within {JOIN_TOLERANCE} of the sample interval)",
                        arow[0]
                    );
                }
            }
        }
        let text = adh.text(cond_col);
        let Some(predicted) = class_of(&names, text) else {
            bail!(
                "{adh_name}: line {aline}, column 'condition': unknown condition '{text}'; accepted: {} (set with --classes)",
                accepted(&names)
            );
        };
        let mut ws = [0usize; 4];
        for (k, (slot, &col)) in ws.iter_mut().zip(&ws_cols).enumerate() {
            let text = truth.text(col);
            *slot = class_of(&names, text).with_context(|| {
                format!(
                    "{truth_name}: line {tline}, column '{}': unknown condition '{text}'; accepted: {} (set with --classes)",
                    ws_names[k],
                    accepted(&names)
                )
            })?;
        }
        let truth_class = if ws.iter().all(|&c| c == ws[0]) {
            Truth::Class(ws[0])
        } else {
            Truth::Transition
        };
        ev.push(time_s, distance_m, truth_class, ws[0], predicted)
            .with_context(|| format!("{truth_name}: line {tline}"))?;
        rows += 1;
    }
    if rows == 0 {
        bail!("{adh_name}: no data rows after the header");
    }
    Ok(ev.finish())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// The streaming R² is the whole-record R² of `postproc::metrics::r_squared` (the
    /// project's reference implementation, two-pass with the mean) on the same data, to
    /// rounding: the one-pass form loses at most a few ulps of SST for data of this size
    /// and spread, hence 1e-12.
    #[test]
    fn streaming_r2_is_the_whole_record_r2() {
        let truth: Vec<f64> = (0..5000)
            .map(|k| (0.013 * k as f64).sin() * 3.0e4 + 100.0)
            .collect();
        let est: Vec<f64> = truth
            .iter()
            .enumerate()
            .map(|(k, t)| 0.9 * t + 500.0 * (0.7 * k as f64).cos())
            .collect();
        let mut acc = R2Acc::default();
        for (t, e) in truth.iter().zip(&est) {
            acc.push(*t, *e);
        }
        let reference = postproc::metrics::r_squared(&truth, &est).unwrap();
        assert!(
            (acc.value() - reference).abs() < 1e-12,
            "{} vs {reference}",
            acc.value()
        );
        assert_eq!(acc.samples(), 5000.0);
        // Closed form: a perfect estimate gives 1, a constant truth gives NaN.
        let mut perfect = R2Acc::default();
        let mut flat = R2Acc::default();
        for t in &truth {
            perfect.push(*t, *t);
            flat.push(1.0, *t);
        }
        assert_eq!(perfect.value(), 1.0);
        assert!(flat.value().is_nan());
    }
}
