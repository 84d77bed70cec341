//! Scoring a classification against the truth: per-sample accuracy, confusion matrix,
//! detection delay after each change of adhesion, false alarms per km at constant
//! adhesion, and the same for the binary low-adhesion alarm.
//!
//! # Definitions (also in `docs/evaluate.md`)
//! * **Truth of a sample**: the condition common to all four wheelsets
//!   ([`Truth::Class`]). When the wheelsets disagree the vehicle is crossing a patch
//!   boundary and the sample is a **transition** sample ([`Truth::Transition`]): it is not
//!   scored for accuracy and is outside every constant-truth segment.
//! * **Settling**: samples earlier than `settle_s` after the first sample are not scored
//!   for accuracy nor for false alarms (filters and windows are warming up). They are still
//!   followed for changes and detections.
//! * **Sample interval**: each sample stands for the interval from its time to the next
//!   sample's (the last sample: the previous interval). A run of `n` samples at a uniform
//!   step `Δt` lasts `n·Δt`; a segment of `n` samples covers the distance travelled over
//!   those `n` intervals.
//! * **Change of truth**: a sample of class `b` after a constant-truth segment of class
//!   `a ≠ b` (possibly with transition samples between). The change happens at the first
//!   sample where *all four* wheelsets are on `b` (`time_s`, `distance_m`). The leading
//!   wheelset's entry (`leading_entry_time_s`) is when the `leading` class (wheelset 1)
//!   last became `b` before that — earlier by the time the vehicle needs to cross the
//!   boundary. A crossing that returns to the same class (a patch shorter than the
//!   vehicle, or dry → wet → dry under different wheelsets) is no change.
//! * **Detection**: the first run of the predicted class equal to `b`, starting no earlier
//!   than the leading wheelset's entry, that lasts at least `min_alarm_s`, confirmed
//!   before the next change of truth (confirmation during the transition out of the
//!   segment counts; the patch is still under some wheels). The **delay** is the time from
//!   the change to the start of that run (`delay_s`; negative when the classifier
//!   switched before the last wheelset entered), and from the leading wheelset's entry
//!   (`delay_from_leading_s` ≥ 0). The alarm itself is confirmed `min_alarm_s` after the
//!   start of the run. A change with no such run is **missed**.
//! * **False alarm**: during a constant-truth segment, after settling and — for a segment
//!   that began with a change — after that change's detection was confirmed, each maximal
//!   run of one wrong predicted class lasting at least `min_alarm_s` (a switch between two
//!   wrong classes starts a new run). A segment whose change was missed contributes
//!   neither alarms nor distance (its error is the miss). The rate is alarms per km of the
//!   distance travelled in those scored portions.
//! * **Low-adhesion alarm**: the same scoring on two classes, "not low" (every class with
//!   `low_classes[i] == false`, e.g. dry and wet) and "low" (e.g. low and very low), with
//!   truth, leading and predicted classes mapped. A dry → wet change is no change there,
//!   and transition samples are excluded there too. Its detection rate is the share of
//!   changes into "low" detected; its false alarms are those on "not low" segments.
//!
//! # Streaming
//! [`Evaluator::push`] takes one sample and does not allocate (except to record a change
//! or a false alarm, a few times per run); [`Evaluator::finish`] can be called at any time
//! and leaves the evaluator usable. Processing of a sample waits for the next one (its
//! interval is needed), so `finish` completes the last sample with the previous interval.
//!
//! # Units
//! Times in s, distances in m (rates per km), counts as integers.

use crate::FusionError;
use serde::Serialize;

/// The truth of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Truth {
    /// All wheelsets are on this class (an index into the evaluator's class names).
    Class(usize),
    /// The wheelsets disagree: the vehicle is crossing a boundary; not scored.
    Transition,
}

/// Parameters of an evaluation.
///
/// | name | unit | default | range | meaning |
/// |---|---|---|---|---|
/// | `settle_s` | s | 10 | [0, 1e6] | samples earlier than this after the first are not scored |
/// | `min_alarm_s` | s | 1 | [0, 1e6] | a class must hold this long to detect a change or to be a false alarm |
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EvaluateParams {
    /// Settling time excluded from accuracy and false alarms, s.
    pub settle_s: f64,
    /// Minimum duration of a held classification (detection, false alarm), s.
    pub min_alarm_s: f64,
}

impl Default for EvaluateParams {
    fn default() -> Self {
        Self {
            settle_s: 10.0,
            min_alarm_s: 1.0,
        }
    }
}

impl EvaluateParams {
    /// Checks the ranges in the table above.
    pub fn check(&self) -> Result<(), FusionError> {
        for (name, value) in [
            ("settle_s", self.settle_s),
            ("min_alarm_s", self.min_alarm_s),
        ] {
            if !(value.is_finite() && (0.0..=1e6).contains(&value)) {
                return Err(FusionError::ParameterOutOfRange {
                    name,
                    value,
                    accepted: "a finite number of seconds in [0, 1e6]",
                });
            }
        }
        Ok(())
    }
}

/// Why a class must hold `min_alarm_s`: durations are sums of sample intervals computed
/// from differences of sample times, so a run of exactly `min_alarm_s / Δt` samples may
/// come out a few ulps short; 1e-6 of the interval absorbs that and nothing else (a run
/// one sample shorter falls short by a whole `Δt`).
const HOLD_TOLERANCE: f64 = 1e-6;

/// Settling comparison slack, s: sample times are written in decimal and read back, so
/// `t − t0` can miss `settle_s` by rounding (≪ 1 ns at any realistic time).
const SETTLE_TOLERANCE_S: f64 = 1e-9;

/// How a change of truth was detected.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Detection {
    /// Start of the held run of the new class, s.
    pub start_time_s: f64,
    /// Distance at the start of the held run, m.
    pub start_distance_m: f64,
    /// `start_time_s` − the change's time (all four wheelsets on the new class), s.
    pub delay_s: f64,
    /// `start_time_s` − the leading wheelset's entry, s (≥ 0).
    pub delay_from_leading_s: f64,
}

/// One change of truth and its detection.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Change {
    /// Time of the first sample with all four wheelsets on the new class, s.
    pub time_s: f64,
    /// Distance at that sample, m.
    pub distance_m: f64,
    /// Time at which the leading wheelset entered the new class, s.
    pub leading_entry_time_s: f64,
    /// Distance at that time, m.
    pub leading_entry_distance_m: f64,
    /// Class before the change.
    pub from: usize,
    /// Class after the change.
    pub to: usize,
    /// The detection, or `None` when the change was missed.
    pub detection: Option<Detection>,
}

/// One false alarm: a wrong class held at least `min_alarm_s` at constant truth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FalseAlarm {
    /// Start of the wrong run, s.
    pub start_time_s: f64,
    /// Distance at its start, m.
    pub start_distance_m: f64,
    /// How long it lasted (within the scored part of the segment), s.
    pub duration_s: f64,
    /// The true class.
    pub truth: usize,
    /// The wrong class predicted.
    pub predicted: usize,
}

/// Scores over one set of classes (the conditions, or the binary low-adhesion alarm).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scores {
    /// Class names (rows and columns of the confusion matrix).
    pub class_names: Vec<String>,
    /// Scored samples: `confusion[truth][predicted]`.
    pub confusion: Vec<Vec<u64>>,
    /// Changes of truth in order, with their detections.
    pub changes: Vec<Change>,
    /// False alarms in order.
    pub false_alarms: Vec<FalseAlarm>,
    /// Distance scored for false alarms, per true class, m.
    pub exposure_m: Vec<f64>,
    /// Time scored for false alarms, per true class, s.
    pub exposure_s: Vec<f64>,
}

impl Scores {
    /// Number of scored samples.
    pub fn scored_samples(&self) -> u64 {
        self.confusion.iter().flatten().sum()
    }

    /// Share of scored samples classified correctly (NaN with none).
    pub fn accuracy(&self) -> f64 {
        let total = self.scored_samples();
        let right: u64 = (0..self.confusion.len())
            .map(|i| self.confusion[i][i])
            .sum();
        ratio(right as f64, total as f64)
    }

    /// Recall of each true class: correct / scored samples of that class (NaN with none).
    pub fn recall(&self) -> Vec<f64> {
        self.confusion
            .iter()
            .enumerate()
            .map(|(i, row)| ratio(row[i] as f64, row.iter().sum::<u64>() as f64))
            .collect()
    }

    /// Changes into any class in `to` (all changes when `None`).
    fn changes_into<'a>(&'a self, to: Option<usize>) -> impl Iterator<Item = &'a Change> + 'a {
        self.changes
            .iter()
            .filter(move |c| to.is_none_or(|t| c.to == t))
    }

    /// (changes, detected) into class `to`, or all changes with `None`.
    pub fn detected(&self, to: Option<usize>) -> (usize, usize) {
        let all = self.changes_into(to).count();
        let hit = self
            .changes_into(to)
            .filter(|c| c.detection.is_some())
            .count();
        (all, hit)
    }

    /// Median of `delay_s` (or of `delay_from_leading_s` with `from_leading`) over the
    /// detected changes into `to` (all with `None`); NaN when none was detected.
    pub fn median_delay_s(&self, to: Option<usize>, from_leading: bool) -> f64 {
        let mut d: Vec<f64> = self
            .changes_into(to)
            .filter_map(|c| c.detection)
            .map(|d| {
                if from_leading {
                    d.delay_from_leading_s
                } else {
                    d.delay_s
                }
            })
            .collect();
        median(&mut d)
    }

    /// (false alarms, exposure km) on segments whose true class satisfies `on`.
    pub fn false_alarms_on(&self, on: impl Fn(usize) -> bool) -> (usize, f64) {
        let n = self.false_alarms.iter().filter(|f| on(f.truth)).count();
        let km = self
            .exposure_m
            .iter()
            .enumerate()
            .filter(|(i, _)| on(*i))
            .map(|(_, m)| m)
            .sum::<f64>()
            / 1000.0;
        (n, km)
    }

    /// False alarms per km on segments whose true class satisfies `on` (NaN with no
    /// scored distance).
    pub fn false_alarms_per_km(&self, on: impl Fn(usize) -> bool) -> f64 {
        let (n, km) = self.false_alarms_on(on);
        ratio(n as f64, km)
    }
}

/// The result of an evaluation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// The parameters used.
    pub params: EvaluateParams,
    /// Which classes count as low adhesion.
    pub low_classes: Vec<bool>,
    /// Samples pushed.
    pub samples: u64,
    /// Samples before the settling time.
    pub settling_samples: u64,
    /// Transition samples (after settling).
    pub transition_samples: u64,
    /// Scores over the classes.
    pub classes: Scores,
    /// Scores of the binary low-adhesion alarm: class 0 = not low, class 1 = low.
    pub low_alarm: Scores,
}

impl Evaluation {
    /// Flat summary for one CSV row: `(name, value)` pairs, names with units. The order and
    /// names are fixed for a given class list; see `docs/evaluate.md`.
    pub fn summary(&self) -> Vec<(String, f64)> {
        let c = &self.classes;
        let b = &self.low_alarm;
        let mut s: Vec<(String, f64)> = Vec::new();
        let mut put = |name: &str, v: f64| s.push((name.to_string(), v));
        put("settle_s", self.params.settle_s);
        put("min_alarm_s", self.params.min_alarm_s);
        put("samples", self.samples as f64);
        put("scored_samples", c.scored_samples() as f64);
        put("transition_samples", self.transition_samples as f64);
        put("accuracy", c.accuracy());
        let (changes, detected) = c.detected(None);
        put("changes", changes as f64);
        put("changes_detected", detected as f64);
        put("median_delay_s", c.median_delay_s(None, false));
        put("median_delay_from_leading_s", c.median_delay_s(None, true));
        let (fa, km) = c.false_alarms_on(|_| true);
        put("false_alarms", fa as f64);
        put("exposure_km", km);
        put("false_alarms_per_km", ratio(fa as f64, km));
        put("low_alarm_accuracy", b.accuracy());
        let (into_low, low_hit) = b.detected(Some(1));
        put("low_alarm_changes", into_low as f64);
        put("low_alarm_detected", low_hit as f64);
        put(
            "low_alarm_detection_rate",
            ratio(low_hit as f64, into_low as f64),
        );
        put("low_alarm_median_delay_s", b.median_delay_s(Some(1), false));
        put(
            "low_alarm_median_delay_from_leading_s",
            b.median_delay_s(Some(1), true),
        );
        let (lfa, lkm) = b.false_alarms_on(|i| i == 0);
        put("low_alarm_false_alarms", lfa as f64);
        put("low_alarm_exposure_km", lkm);
        put("low_alarm_false_alarms_per_km", ratio(lfa as f64, lkm));
        let (drop, dkm) = b.false_alarms_on(|i| i == 1);
        put("low_alarm_dropouts", drop as f64);
        put("low_alarm_dropouts_per_km", ratio(drop as f64, dkm));
        for (name, r) in c.class_names.iter().zip(c.recall()) {
            s.push((format!("recall_{name}"), r));
        }
        for (i, row) in c.confusion.iter().enumerate() {
            for (j, n) in row.iter().enumerate() {
                s.push((
                    format!("confusion_{}_as_{}", c.class_names[i], c.class_names[j]),
                    *n as f64,
                ));
            }
        }
        s
    }
}

fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 { a / b } else { f64::NAN }
}

/// Median of `v` (sorted in place; the mean of the two middle values for an even count);
/// NaN for an empty slice.
pub fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// A wrong run during a scored constant-truth portion.
#[derive(Debug, Clone, Copy)]
struct WrongRun {
    class: usize,
    start_time_s: f64,
    start_distance_m: f64,
    /// Index in `false_alarms` once counted.
    counted: Option<usize>,
}

/// The streaming state over one set of classes.
#[derive(Debug, Clone)]
struct Scorer {
    n: usize,
    min_alarm_s: f64,
    confusion: Vec<u64>,
    changes: Vec<Change>,
    false_alarms: Vec<FalseAlarm>,
    exposure_m: Vec<f64>,
    exposure_s: Vec<f64>,
    /// Class of the current (or, during a transition, the last) constant-truth segment.
    segment: Option<usize>,
    /// The current segment is scored for false alarms (initial segment, or change detected).
    exposed: bool,
    /// Change awaiting detection (index into `changes`).
    pending: Option<usize>,
    /// Leading class and since when (time, distance).
    lead: Option<(usize, f64, f64)>,
    /// Predicted class and since when (time, distance).
    pred: Option<(usize, f64, f64)>,
    wrong: Option<WrongRun>,
}

/// One sample as the scorer sees it.
#[derive(Debug, Clone, Copy)]
struct Step {
    time_s: f64,
    distance_m: f64,
    /// Its interval (to the next sample), s and m.
    dt_s: f64,
    dd_m: f64,
    truth: Truth,
    leading: usize,
    predicted: usize,
    settled: bool,
}

impl Scorer {
    fn new(n: usize, min_alarm_s: f64) -> Self {
        Self {
            n,
            min_alarm_s,
            confusion: vec![0; n * n],
            changes: Vec::with_capacity(64),
            false_alarms: Vec::with_capacity(64),
            exposure_m: vec![0.0; n],
            exposure_s: vec![0.0; n],
            segment: None,
            exposed: false,
            pending: None,
            lead: None,
            pred: None,
            wrong: None,
        }
    }

    fn holds(&self, start_s: f64, s: &Step) -> bool {
        s.time_s + s.dt_s - start_s >= self.min_alarm_s - HOLD_TOLERANCE * s.dt_s
    }

    fn process(&mut self, s: &Step) {
        if self.lead.is_none_or(|(c, _, _)| c != s.leading) {
            self.lead = Some((s.leading, s.time_s, s.distance_m));
        }
        if self.pred.is_none_or(|(c, _, _)| c != s.predicted) {
            self.pred = Some((s.predicted, s.time_s, s.distance_m));
        }
        match s.truth {
            Truth::Transition => self.wrong = None,
            Truth::Class(c) => {
                if self.segment != Some(c) {
                    if let Some(from) = self.segment {
                        let (lt, ld) = match self.lead {
                            Some((l, t, d)) if l == c => (t, d),
                            _ => (s.time_s, s.distance_m),
                        };
                        self.changes.push(Change {
                            time_s: s.time_s,
                            distance_m: s.distance_m,
                            leading_entry_time_s: lt,
                            leading_entry_distance_m: ld,
                            from,
                            to: c,
                            detection: None,
                        });
                        self.pending = Some(self.changes.len() - 1);
                        self.exposed = false;
                    } else {
                        self.exposed = true;
                    }
                    self.segment = Some(c);
                    self.wrong = None;
                }
                if s.settled {
                    self.confusion[c * self.n + s.predicted] += 1;
                    if self.exposed {
                        self.expose(c, s);
                    } else {
                        self.wrong = None;
                    }
                }
            }
        }
        self.detect(s);
    }

    /// A scored constant-truth sample of class `c`: distance, time and false alarms.
    fn expose(&mut self, c: usize, s: &Step) {
        self.exposure_m[c] += s.dd_m.abs();
        self.exposure_s[c] += s.dt_s;
        if s.predicted == c {
            self.wrong = None;
            return;
        }
        let run = match self.wrong {
            Some(w) if w.class == s.predicted => w,
            _ => WrongRun {
                class: s.predicted,
                start_time_s: s.time_s,
                start_distance_m: s.distance_m,
                counted: None,
            },
        };
        let mut run = run;
        let duration = s.time_s + s.dt_s - run.start_time_s;
        match run.counted {
            Some(i) => self.false_alarms[i].duration_s = duration,
            None if self.holds(run.start_time_s, s) => {
                self.false_alarms.push(FalseAlarm {
                    start_time_s: run.start_time_s,
                    start_distance_m: run.start_distance_m,
                    duration_s: duration,
                    truth: c,
                    predicted: s.predicted,
                });
                run.counted = Some(self.false_alarms.len() - 1);
            }
            None => {}
        }
        self.wrong = Some(run);
    }

    /// Confirms the pending change's detection when the new class has held long enough.
    fn detect(&mut self, s: &Step) {
        let Some(i) = self.pending else { return };
        let ch = self.changes[i];
        let Some((p, pt, pd)) = self.pred else { return };
        if p != ch.to {
            return;
        }
        let (start_t, start_d) = if pt >= ch.leading_entry_time_s {
            (pt, pd)
        } else {
            (ch.leading_entry_time_s, ch.leading_entry_distance_m)
        };
        if self.holds(start_t, s) {
            self.changes[i].detection = Some(Detection {
                start_time_s: start_t,
                start_distance_m: start_d,
                delay_s: start_t - ch.time_s,
                delay_from_leading_s: start_t - ch.leading_entry_time_s,
            });
            self.pending = None;
            self.exposed = true;
        }
    }

    fn scores(&self, class_names: Vec<String>) -> Scores {
        Scores {
            class_names,
            confusion: self.confusion.chunks(self.n).map(<[u64]>::to_vec).collect(),
            changes: self.changes.clone(),
            false_alarms: self.false_alarms.clone(),
            exposure_m: self.exposure_m.clone(),
            exposure_s: self.exposure_s.clone(),
        }
    }
}

/// A sample waiting for the next one (its interval).
#[derive(Debug, Clone, Copy)]
struct Held {
    time_s: f64,
    distance_m: f64,
    truth: Truth,
    leading: usize,
    predicted: usize,
}

/// Streaming evaluation of a classification against the truth (see the module docs for
/// the definitions).
///
/// ```
/// use fusion::evaluate::{EvaluateParams, Evaluator, Truth};
/// let names = vec!["dry".to_string(), "low".to_string()];
/// let params = EvaluateParams { settle_s: 0.0, min_alarm_s: 0.05 };
/// let mut ev = Evaluator::new(names, vec![false, true], params)?;
/// for k in 0..100 {
///     let truth = if k < 50 { 0 } else { 1 };
///     let predicted = if k < 53 { 0 } else { 1 }; // 3 samples late
///     ev.push(k as f64 * 0.01, k as f64 * 0.3, Truth::Class(truth), truth, predicted)?;
/// }
/// let e = ev.finish();
/// let d = e.classes.changes[0].detection.expect("detected");
/// assert!((d.delay_s - 0.03).abs() < 1e-12);
/// assert!((e.classes.accuracy() - 0.97).abs() < 1e-12);
/// # Ok::<(), fusion::FusionError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Evaluator {
    class_names: Vec<String>,
    low_classes: Vec<bool>,
    params: EvaluateParams,
    classes: Scorer,
    low_alarm: Scorer,
    held: Option<Held>,
    first_time_s: f64,
    last_dt_s: f64,
    last_dd_m: f64,
    samples: u64,
    settling_samples: u64,
    transition_samples: u64,
}

impl Evaluator {
    /// An evaluator over `class_names` (indices are what [`Evaluator::push`] takes), with
    /// `low_classes[i]` telling whether class `i` is low adhesion for the binary alarm.
    ///
    /// Errors: empty or duplicate names, `low_classes` of another length, parameters out
    /// of range ([`EvaluateParams::check`]).
    pub fn new(
        class_names: Vec<String>,
        low_classes: Vec<bool>,
        params: EvaluateParams,
    ) -> Result<Self, FusionError> {
        params.check()?;
        if class_names.is_empty() {
            return Err(FusionError::InvalidClasses {
                reason: "no classes given".to_string(),
            });
        }
        if low_classes.len() != class_names.len() {
            return Err(FusionError::InvalidClasses {
                reason: format!(
                    "{} low-adhesion flags for {} classes; give one per class",
                    low_classes.len(),
                    class_names.len()
                ),
            });
        }
        for (i, n) in class_names.iter().enumerate() {
            if class_names[..i].contains(n) {
                return Err(FusionError::InvalidClasses {
                    reason: format!("class `{n}` appears twice"),
                });
            }
        }
        let n = class_names.len();
        Ok(Self {
            class_names,
            low_classes,
            params,
            classes: Scorer::new(n, params.min_alarm_s),
            low_alarm: Scorer::new(2, params.min_alarm_s),
            held: None,
            first_time_s: f64::NAN,
            last_dt_s: 0.0,
            last_dd_m: 0.0,
            samples: 0,
            settling_samples: 0,
            transition_samples: 0,
        })
    }

    /// The class names.
    pub fn class_names(&self) -> &[String] {
        &self.class_names
    }

    /// Adds one sample: its time (strictly increasing), distance, truth, the leading
    /// wheelset's class (wheelset 1; equal to the truth's class outside transitions) and
    /// the predicted class. Does not allocate (except to record a change or false alarm).
    ///
    /// Errors (the sample is then ignored): a class index out of range, a time not
    /// finite or not after the previous one, a distance not finite.
    pub fn push(
        &mut self,
        time_s: f64,
        distance_m: f64,
        truth: Truth,
        leading: usize,
        predicted: usize,
    ) -> Result<(), FusionError> {
        let n = self.class_names.len();
        let sample = self.samples;
        let check = |what: &'static str, class: usize| {
            if class < n {
                Ok(())
            } else {
                Err(FusionError::ClassOutOfRange {
                    what,
                    sample,
                    class,
                    classes: n,
                })
            }
        };
        if let Truth::Class(c) = truth {
            check("truth", c)?;
        }
        check("leading", leading)?;
        check("predicted", predicted)?;
        let previous = self.held.map_or(f64::NEG_INFINITY, |h| h.time_s);
        if !(time_s.is_finite() && time_s > previous) {
            return Err(FusionError::NotIncreasing {
                what: "time_s",
                sample,
                value: time_s,
                previous,
            });
        }
        if !distance_m.is_finite() {
            return Err(FusionError::NonFiniteInput {
                what: "distance_m",
                index: sample as usize,
                value: distance_m,
            });
        }
        if let Some(h) = self.held {
            self.last_dt_s = time_s - h.time_s;
            self.last_dd_m = distance_m - h.distance_m;
            self.process(h);
        } else {
            self.first_time_s = time_s;
        }
        self.held = Some(Held {
            time_s,
            distance_m,
            truth,
            leading,
            predicted,
        });
        self.samples += 1;
        Ok(())
    }

    fn process(&mut self, h: Held) {
        let settled = h.time_s - self.first_time_s >= self.params.settle_s - SETTLE_TOLERANCE_S;
        if !settled {
            self.settling_samples += 1;
        } else if h.truth == Truth::Transition {
            self.transition_samples += 1;
        }
        let step = Step {
            time_s: h.time_s,
            distance_m: h.distance_m,
            dt_s: self.last_dt_s,
            dd_m: self.last_dd_m,
            truth: h.truth,
            leading: h.leading,
            predicted: h.predicted,
            settled,
        };
        self.classes.process(&step);
        let low = |c: usize| usize::from(self.low_classes[c]);
        let binary = Step {
            truth: match h.truth {
                Truth::Class(c) => Truth::Class(low(c)),
                Truth::Transition => Truth::Transition,
            },
            leading: low(h.leading),
            predicted: low(h.predicted),
            ..step
        };
        self.low_alarm.process(&binary);
    }

    /// The scores so far, the last sample completed with the previous sample interval.
    /// The evaluator is not changed and more samples can follow.
    pub fn finish(&self) -> Evaluation {
        let mut done = self.clone();
        if let Some(h) = done.held.take() {
            done.process(h);
        }
        let low_names = vec!["not-low".to_string(), "low".to_string()];
        Evaluation {
            params: self.params,
            low_classes: self.low_classes.clone(),
            samples: done.samples,
            settling_samples: done.settling_samples,
            transition_samples: done.transition_samples,
            classes: done.classes.scores(self.class_names.clone()),
            low_alarm: done.low_alarm.scores(low_names),
        }
    }
}
