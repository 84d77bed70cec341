//! Evaluation against truth on hand-built sequences, with closed-form answers, and a
//! naive re-implementation as control on random sequences.

use fusion::FusionError;
use fusion::evaluate::{EvaluateParams, Evaluation, Evaluator, Truth};
use proptest::prelude::*;

/// 100 Hz, 30 m/s: 0.3 m per sample.
const DT: f64 = 0.01;
const DD: f64 = 0.3;
/// Times are k·DT computed in f64; delays are differences of such times, exact to a few
/// ulps of the largest time (< 100 s here), so 1e-9 s is far above rounding and far below
/// one sample (1e-2 s).
const TIME_TOL: f64 = 1e-9;

const DRY: usize = 0;
const WET: usize = 1;
const LOW: usize = 2;
const VLOW: usize = 3;

fn names() -> Vec<String> {
    ["dry", "wet", "low", "very-low"].map(String::from).to_vec()
}

fn low_flags() -> Vec<bool> {
    vec![false, false, true, true]
}

/// One sample of a hand-built sequence.
#[derive(Clone, Copy)]
struct S {
    truth: Truth,
    leading: usize,
    predicted: usize,
}

fn evaluate(seq: &[S], params: EvaluateParams) -> Evaluation {
    let mut ev = Evaluator::new(names(), low_flags(), params).expect("valid evaluator");
    for (k, s) in seq.iter().enumerate() {
        ev.push(
            k as f64 * DT,
            k as f64 * DD,
            s.truth,
            s.leading,
            s.predicted,
        )
        .expect("valid sample");
    }
    ev.finish()
}

/// Segments (class, samples) with `trans` transition samples between them; the leading
/// wheelset is on the new class from the first transition sample. The predicted class is
/// the truth's (during transitions: the old class, as if the classifier waited for the
/// last wheelset).
fn sequence(segments: &[(usize, usize)], trans: usize) -> Vec<S> {
    let mut v = Vec::new();
    for (i, &(c, n)) in segments.iter().enumerate() {
        if i > 0 {
            let prev = segments[i - 1].0;
            for _ in 0..trans {
                v.push(S {
                    truth: Truth::Transition,
                    leading: c,
                    predicted: prev,
                });
            }
        }
        for _ in 0..n {
            v.push(S {
                truth: Truth::Class(c),
                leading: c,
                predicted: c,
            });
        }
    }
    v
}

fn params(settle_s: f64, min_alarm_s: f64) -> EvaluateParams {
    EvaluateParams {
        settle_s,
        min_alarm_s,
    }
}

#[test]
fn perfect_classifier_scores_one_with_zero_delay() {
    let trans = 20; // 0.2 s crossing
    let seq = sequence(&[(DRY, 1500), (LOW, 800), (WET, 600), (DRY, 700)], trans);
    let e = evaluate(&seq, params(2.0, 1.0));
    assert_eq!(e.classes.accuracy(), 1.0);
    assert_eq!(e.low_alarm.accuracy(), 1.0);
    assert!(e.classes.false_alarms.is_empty());
    assert!(e.low_alarm.false_alarms.is_empty());
    assert_eq!(e.classes.changes.len(), 3);
    for ch in &e.classes.changes {
        let d = ch.detection.expect("every change detected");
        assert!(d.delay_s.abs() < TIME_TOL, "delay {}", d.delay_s);
        // Measured from the leading wheelset's entry the delay is the crossing time.
        assert!((d.delay_from_leading_s - trans as f64 * DT).abs() < TIME_TOL);
        assert!((ch.time_s - ch.leading_entry_time_s - trans as f64 * DT).abs() < TIME_TOL);
    }
    // Binary view: dry → low is a change into low, low → wet a change out, wet → dry none.
    assert_eq!(e.low_alarm.changes.len(), 2);
    assert_eq!(e.low_alarm.detected(Some(1)), (1, 1));
    assert!(e.classes.median_delay_s(None, false).abs() < TIME_TOL);
    // Every class sample after settling is scored; the 3 crossings are not.
    let class_samples = 1500 + 800 + 600 + 700 - 200;
    assert_eq!(e.classes.scored_samples(), class_samples as u64);
    assert_eq!(e.transition_samples, 3 * trans as u64);
    assert_eq!(e.settling_samples, 200);
}

#[test]
fn classifier_following_the_leading_wheelset_has_zero_delay_from_leading() {
    let trans = 30;
    let mut seq = sequence(&[(DRY, 500), (LOW, 500)], trans);
    for s in seq.iter_mut() {
        s.predicted = s.leading;
    }
    let e = evaluate(&seq, params(0.0, 0.5));
    let d = e.classes.changes[0].detection.expect("detected");
    assert!(d.delay_from_leading_s.abs() < TIME_TOL);
    // Negative: it switched before the last wheelset entered.
    assert!((d.delay_s + trans as f64 * DT).abs() < TIME_TOL);
    assert_eq!(e.classes.accuracy(), 1.0);
}

#[test]
fn lag_of_k_samples_gives_delay_k_dt() {
    for k in [1usize, 7, 150] {
        let truth_seq = sequence(&[(DRY, 600), (VLOW, 400), (WET, 500), (LOW, 300)], 0);
        let mut seq = truth_seq.clone();
        for i in 0..seq.len() {
            seq[i].predicted = truth_seq[i.saturating_sub(k)].leading;
        }
        let e = evaluate(&seq, params(0.0, 1.0));
        assert_eq!(e.classes.changes.len(), 3);
        for ch in &e.classes.changes {
            let d = ch.detection.expect("detected");
            assert!(
                (d.delay_s - k as f64 * DT).abs() < TIME_TOL,
                "k {k}: {}",
                d.delay_s
            );
            assert!((d.delay_from_leading_s - k as f64 * DT).abs() < TIME_TOL);
        }
        assert!((e.classes.median_delay_s(None, false) - k as f64 * DT).abs() < TIME_TOL);
        // k wrong samples after each of the 3 changes.
        let n = seq.len() as f64;
        assert!((e.classes.accuracy() - (n - 3.0 * k as f64) / n).abs() < 1e-12);
        // The lag is not a false alarm: exposure starts once the change is confirmed.
        assert!(e.classes.false_alarms.is_empty());
    }
}

#[test]
fn a_spurious_run_of_min_alarm_is_one_false_alarm_over_the_segment() {
    // A dry run of 5000 samples = 1.5 km; min_alarm 0.5 s = 50 samples.
    let n = 5000;
    let km = n as f64 * DD / 1000.0;
    for (len, expected) in [(50usize, 1usize), (49, 0), (51, 1), (400, 1)] {
        let mut seq = sequence(&[(DRY, n)], 0);
        for s in &mut seq[2000..2000 + len] {
            s.predicted = LOW;
        }
        let e = evaluate(&seq, params(0.0, 0.5));
        assert_eq!(e.classes.false_alarms.len(), expected, "run of {len}");
        assert_eq!(e.low_alarm.false_alarms.len(), expected, "run of {len}");
        // Exposure: every sample of the segment counts its 0.3 m interval (the last one
        // with the previous interval). 1e-9 km: sum of 5000 increments, rounding ≪ that.
        let (fa, exposure_km) = e.classes.false_alarms_on(|_| true);
        assert_eq!(fa, expected);
        assert!((exposure_km - km).abs() < 1e-9, "{exposure_km}");
        assert!((e.classes.false_alarms_per_km(|_| true) - expected as f64 / km).abs() < 1e-9);
        let s = e.summary();
        let get = |name: &str| {
            s.iter()
                .find(|(n, _)| n == name)
                .map(|(_, v)| *v)
                .expect("summary field")
        };
        assert!((get("low_alarm_false_alarms_per_km") - expected as f64 / km).abs() < 1e-9);
        if expected == 1 {
            let f = e.classes.false_alarms[0];
            assert!((f.start_time_s - 20.0).abs() < TIME_TOL);
            assert!((f.duration_s - len as f64 * DT).abs() < TIME_TOL);
            assert_eq!((f.truth, f.predicted), (DRY, LOW));
        }
    }
}

#[test]
fn switching_between_wrong_classes_starts_a_new_run() {
    // 40 samples wet then 40 samples low on dry, min alarm 50 samples: two short runs.
    let mut seq = sequence(&[(DRY, 1000)], 0);
    for s in &mut seq[300..340] {
        s.predicted = WET;
    }
    for s in &mut seq[340..380] {
        s.predicted = LOW;
    }
    let e = evaluate(&seq, params(0.0, 0.5));
    assert!(e.classes.false_alarms.is_empty());
    // In the binary view only the 40 low samples are an alarm, also too short.
    assert!(e.low_alarm.false_alarms.is_empty());
    assert!((e.low_alarm.accuracy() - 960.0 / 1000.0).abs() < 1e-12);
    assert!((e.classes.accuracy() - 920.0 / 1000.0).abs() < 1e-12);
}

#[test]
fn transition_samples_are_not_scored() {
    // During crossings the classifier says something absurd: no effect on any score.
    let mut seq = sequence(&[(DRY, 800), (LOW, 800), (DRY, 800)], 100);
    for s in seq.iter_mut() {
        if s.truth == Truth::Transition {
            s.predicted = WET;
        }
    }
    let e = evaluate(&seq, params(0.0, 0.2));
    assert_eq!(e.classes.accuracy(), 1.0);
    assert_eq!(e.classes.scored_samples(), 2400);
    assert_eq!(e.transition_samples, 200);
    assert!(e.classes.false_alarms.is_empty());
    // Exposure covers class samples only, and after a change only once it is confirmed
    // (20 samples of hold): 800 + 2 × 780 intervals of 0.3 m.
    let (_, km) = e.classes.false_alarms_on(|_| true);
    assert!((km - 2360.0 * DD / 1000.0).abs() < 1e-9, "{km}");
    // The wet run inside the crossing does not detect anything: after the crossing the
    // classifier is right from the change on.
    for ch in &e.classes.changes {
        assert!(ch.detection.expect("detected").delay_s.abs() < TIME_TOL);
    }
}

#[test]
fn settling_samples_are_not_scored() {
    let mut seq = sequence(&[(DRY, 1000)], 0);
    for s in &mut seq[..300] {
        s.predicted = VLOW; // 3 s of nonsense while the filters warm up
    }
    let e = evaluate(&seq, params(3.0, 0.5));
    assert_eq!(e.settling_samples, 300);
    assert_eq!(e.classes.scored_samples(), 700);
    assert_eq!(e.classes.accuracy(), 1.0);
    assert!(e.classes.false_alarms.is_empty());
    // One sample shorter settling: the wrong sample at t = 2.99 s is scored, but one
    // sample is no false alarm.
    let e = evaluate(&seq, params(2.99, 0.5));
    assert_eq!(e.classes.scored_samples(), 701);
    assert_eq!(e.classes.confusion[DRY][VLOW], 1);
    assert!(e.classes.false_alarms.is_empty());
    // Settled at 1 s: 2 s of very-low remain, one false alarm starting at the settling time.
    let e = evaluate(&seq, params(1.0, 0.5));
    assert_eq!(e.classes.false_alarms.len(), 1);
    assert!((e.classes.false_alarms[0].start_time_s - 1.0).abs() < TIME_TOL);
    assert!((e.classes.false_alarms[0].duration_s - 2.0).abs() < TIME_TOL);
}

#[test]
fn low_alarm_maps_low_and_very_low_against_dry_and_wet() {
    // Truth dry → wet → low → very-low → dry; the classifier swaps dry/wet and low/very-low.
    let truth = sequence(
        &[(DRY, 500), (WET, 500), (LOW, 500), (VLOW, 500), (DRY, 500)],
        10,
    );
    let swap = |c: usize| match c {
        DRY => WET,
        WET => DRY,
        LOW => VLOW,
        _ => LOW,
    };
    let seq: Vec<S> = truth
        .iter()
        .map(|s| S {
            predicted: swap(s.predicted),
            ..*s
        })
        .collect();
    let e = evaluate(&seq, params(0.0, 0.5));
    assert_eq!(e.classes.accuracy(), 0.0);
    assert_eq!(e.low_alarm.accuracy(), 1.0);
    // Binary changes: not-low → low (at the wet → low crossing) and low → not-low.
    let ch = &e.low_alarm.changes;
    assert_eq!(ch.len(), 2);
    assert_eq!((ch[0].from, ch[0].to, ch[1].from, ch[1].to), (0, 1, 1, 0));
    assert!((ch[0].time_s - (1000.0 + 20.0) * DT).abs() < TIME_TOL);
    assert_eq!(e.low_alarm.detected(Some(1)), (1, 1));
    assert!(e.low_alarm.false_alarms.is_empty());
    // Four-class: every change missed (never the right class) and no exposure after a
    // miss, so the only false alarm is the first segment's.
    assert_eq!(e.classes.detected(None), (4, 0));
    assert_eq!(e.classes.false_alarms.len(), 1);
    let (_, km) = e.classes.false_alarms_on(|_| true);
    assert!((km - 500.0 * DD / 1000.0).abs() < 1e-9);
    assert!(e.classes.median_delay_s(None, false).is_nan());
    assert_eq!(e.classes.confusion[LOW][VLOW], 500);
    assert_eq!(e.low_alarm.confusion[1][1], 1000);
}

#[test]
fn change_not_held_long_enough_before_the_next_change_is_missed() {
    // A 0.4 s low patch; the classifier says low for its last 0.3 s and 0.05 s into the
    // following dry: the run lasts 0.35 s < 0.5 s, so it is missed; the dry change after
    // it is detected 0.05 s late.
    let mut seq = sequence(&[(DRY, 500), (LOW, 40), (DRY, 500)], 0);
    for s in &mut seq[500..510] {
        s.predicted = DRY;
    }
    for s in &mut seq[540..545] {
        s.predicted = LOW;
    }
    let e = evaluate(&seq, params(0.0, 0.5));
    assert_eq!(e.classes.changes.len(), 2);
    assert!(e.classes.changes[0].detection.is_none());
    let d = e.classes.changes[1].detection.expect("dry detected");
    assert!((d.delay_s - 0.05).abs() < TIME_TOL);
    // With a 0.3 s hold the low change is detected 0.1 s late.
    let e = evaluate(&seq, params(0.0, 0.3));
    let d = e.classes.changes[0].detection.expect("low detected");
    assert!((d.delay_s - 0.1).abs() < TIME_TOL);
}

#[test]
fn a_run_cut_by_the_end_of_the_record_is_not_a_detection() {
    let mut seq = sequence(&[(DRY, 500), (LOW, 60)], 0);
    for s in &mut seq[500..520] {
        s.predicted = DRY;
    }
    // Low held for the last 40 samples = 0.4 s < 0.5 s.
    let e = evaluate(&seq, params(0.0, 0.5));
    assert!(e.classes.changes[0].detection.is_none());
    // Exactly 0.4 s of hold is enough for min_alarm 0.4 s (the last sample counts its
    // interval, taken from the previous one).
    let e = evaluate(&seq, params(0.0, 0.4));
    assert!(e.classes.changes[0].detection.is_some());
}

#[test]
fn finish_can_be_called_mid_stream() {
    let seq = sequence(&[(DRY, 300), (LOW, 300)], 5);
    let mut ev = Evaluator::new(names(), low_flags(), params(0.0, 0.1)).expect("valid");
    for (k, s) in seq.iter().enumerate() {
        ev.push(
            k as f64 * DT,
            k as f64 * DD,
            s.truth,
            s.leading,
            s.predicted,
        )
        .expect("valid");
        if k == 299 {
            let e = ev.finish();
            assert_eq!(e.classes.scored_samples(), 300);
            assert!(e.classes.changes.is_empty());
        }
    }
    let e = ev.finish();
    assert_eq!(e.classes.scored_samples(), 600);
    assert_eq!(e.classes.changes.len(), 1);
    assert_eq!(e, ev.finish(), "finish does not change the evaluator");
}

#[test]
fn bad_input_is_refused() {
    let p = params(0.0, 1.0);
    assert!(matches!(
        Evaluator::new(vec![], vec![], p),
        Err(FusionError::InvalidClasses { .. })
    ));
    assert!(matches!(
        Evaluator::new(names(), vec![false], p),
        Err(FusionError::InvalidClasses { .. })
    ));
    let dup = vec!["dry".to_string(), "dry".to_string()];
    assert!(matches!(
        Evaluator::new(dup, vec![false, false], p),
        Err(FusionError::InvalidClasses { .. })
    ));
    for bad in [
        params(-1.0, 1.0),
        params(f64::NAN, 1.0),
        params(0.0, f64::INFINITY),
    ] {
        assert!(matches!(
            Evaluator::new(names(), low_flags(), bad),
            Err(FusionError::ParameterOutOfRange { .. })
        ));
    }
    let mut ev = Evaluator::new(names(), low_flags(), p).expect("valid");
    ev.push(0.0, 0.0, Truth::Class(DRY), DRY, DRY)
        .expect("valid");
    assert_eq!(
        ev.push(0.01, 0.3, Truth::Class(4), DRY, DRY),
        Err(FusionError::ClassOutOfRange {
            what: "truth",
            sample: 1,
            class: 4,
            classes: 4
        })
    );
    assert!(matches!(
        ev.push(0.01, 0.3, Truth::Class(DRY), DRY, 9),
        Err(FusionError::ClassOutOfRange {
            what: "predicted",
            ..
        })
    ));
    assert!(matches!(
        ev.push(0.0, 0.3, Truth::Class(DRY), DRY, DRY),
        Err(FusionError::NotIncreasing { sample: 1, .. })
    ));
    assert!(matches!(
        ev.push(f64::NAN, 0.3, Truth::Class(DRY), DRY, DRY),
        Err(FusionError::NotIncreasing { .. })
    ));
    assert!(matches!(
        ev.push(0.01, f64::INFINITY, Truth::Class(DRY), DRY, DRY),
        Err(FusionError::NonFiniteInput { .. })
    ));
    // The refused samples left no trace.
    ev.push(0.01, 0.3, Truth::Class(DRY), DRY, DRY)
        .expect("valid");
    assert_eq!(ev.finish().samples, 2);
}

#[test]
fn summary_has_fixed_names_and_matches_the_scores() {
    let seq = sequence(&[(DRY, 700), (LOW, 700)], 10);
    let e = evaluate(&seq, params(1.0, 0.5));
    let s = e.summary();
    let names: Vec<&str> = s.iter().map(|(n, _)| n.as_str()).collect();
    for required in [
        "accuracy",
        "median_delay_s",
        "median_delay_from_leading_s",
        "false_alarms_per_km",
        "low_alarm_accuracy",
        "low_alarm_detection_rate",
        "low_alarm_median_delay_s",
        "low_alarm_false_alarms_per_km",
        "recall_very-low",
        "confusion_low_as_dry",
    ] {
        assert!(names.contains(&required), "missing {required}");
    }
    let get = |n: &str| s.iter().find(|(k, _)| k == n).map(|(_, v)| *v);
    assert_eq!(get("accuracy"), Some(1.0));
    assert_eq!(get("low_alarm_detection_rate"), Some(1.0));
    assert_eq!(get("confusion_dry_as_dry"), Some(600.0));
    assert_eq!(get("scored_samples"), Some(1300.0));
}

// ---------------------------------------------------------------------------------------
// Naive control on random sequences
// ---------------------------------------------------------------------------------------

/// Random sequences built from runs so that segments, crossings and wrong runs of many
/// lengths occur (uniform per-sample noise would almost never hold a class).
fn runs(max_runs: usize) -> impl Strategy<Value = Vec<(u8, u8, usize)>> {
    // (truth: 0-3 class or 4 transition, predicted class, run length)
    prop::collection::vec((0u8..5, 0u8..4, 1usize..120), 1..max_runs)
}

fn expand(r: &[(u8, u8, usize)]) -> Vec<S> {
    let mut v = Vec::new();
    let mut leading = 0;
    for &(t, p, n) in r {
        let truth = if t == 4 {
            Truth::Transition
        } else {
            leading = t as usize;
            Truth::Class(t as usize)
        };
        for _ in 0..n {
            v.push(S {
                truth,
                leading,
                predicted: p as usize,
            });
        }
    }
    v
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Accuracy and the confusion matrix against a direct count.
    #[test]
    fn accuracy_and_confusion_match_a_direct_count(r in runs(40), settle_samples in 0usize..400) {
        let seq = expand(&r);
        let settle_s = settle_samples as f64 * DT;
        let e = evaluate(&seq, params(settle_s, 0.3));
        let mut confusion = vec![vec![0u64; 4]; 4];
        let mut low = vec![vec![0u64; 2]; 2];
        for (k, s) in seq.iter().enumerate() {
            if k < settle_samples {
                continue;
            }
            if let Truth::Class(c) = s.truth {
                confusion[c][s.predicted] += 1;
                low[usize::from(c >= LOW)][usize::from(s.predicted >= LOW)] += 1;
            }
        }
        prop_assert_eq!(&e.classes.confusion, &confusion);
        prop_assert_eq!(&e.low_alarm.confusion, &low);
        let total: u64 = confusion.iter().flatten().sum();
        let right: u64 = (0..4).map(|i| confusion[i][i]).sum();
        if total > 0 {
            prop_assert!((e.classes.accuracy() - right as f64 / total as f64).abs() < 1e-12);
        } else {
            prop_assert!(e.classes.accuracy().is_nan());
        }
        prop_assert_eq!(e.settling_samples as usize, settle_samples.min(seq.len()));
    }

    /// False alarms on one constant-truth record against run-length counting.
    #[test]
    fn false_alarms_match_run_length_counting(
        preds in prop::collection::vec((0u8..4, 1usize..80), 1..60),
        truth in 0usize..4,
        hold in 1usize..60,
    ) {
        let mut seq = Vec::new();
        for &(p, n) in &preds {
            for _ in 0..n {
                seq.push(S { truth: Truth::Class(truth), leading: truth, predicted: p as usize });
            }
        }
        // One sample has no interval (zero duration): not a run of any length.
        prop_assume!(seq.len() >= 2);
        let e = evaluate(&seq, params(0.0, hold as f64 * DT));
        // Runs of equal consecutive predictions (adjacent equal runs merge).
        let mut expected = 0;
        let mut k = 0;
        while k < seq.len() {
            let p = seq[k].predicted;
            let mut j = k;
            while j < seq.len() && seq[j].predicted == p {
                j += 1;
            }
            if p != truth && j - k >= hold {
                expected += 1;
            }
            k = j;
        }
        prop_assert_eq!(e.classes.false_alarms.len(), expected);
    }
}
