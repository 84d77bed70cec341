//! `adhesion-cli evaluate`: score an adhesion CSV (the output of `classify`) against the
//! truth of a sensor CSV (the output of `simulate`), row by row.
//!
//! Rows are joined in order and must have equal `time_s` (within 1e-9 s, or 1e-12
//! relative for large times: both files are written with round-trip decimals, so any real
//! difference is a different run or a dropped row); the first row that differs, or a file
//! that ends before the other, is refused naming both lines. Condition names are checked
//! against `--classes`; an unknown name is refused naming the file, line and the accepted
//! names. The truth of a row is the condition common to `ws1..4_adhesion_true`, or a
//! transition when they differ (definitions in `fusion::evaluate` and
//! `docs/evaluate.md`). Distances are the truth file's `distance_m`.
//!
//! Outputs: a readable report (standard output, or standard error when a CSV goes to
//! standard output); `--output` the summary as `metric,value` rows; `--confusion` the
//! confusion matrix; `--changes` the table of changes with their delays. Each is written
//! atomically.

use crate::args::float_in;
use crate::output::{Output, OutputTarget};
use crate::table::ColumnReader;
use anyhow::{Context, Result, bail};
use clap::Args;
use fusion::evaluate::{EvaluateParams, Evaluation, Evaluator, Scores, Truth};
use std::fmt::Write as _;
use std::io::Write as _;

/// Arguments of `evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// Adhesion CSV (time_s, condition, ...: the output of `classify`), or - for stdin.
    #[arg(long, short, default_value = "-")]
    pub input: String,
    /// Sensor CSV with the truth columns ws1..4_adhesion_true and distance_m (the output
    /// of `simulate`), with the same rows as --input.
    #[arg(long)]
    pub truth: String,
    /// Settling time from the first row, excluded from accuracy and false alarms [s],
    /// 0–1e6.
    #[arg(long, default_value = "10", value_parser = float_in(0.0, 1e6, "s"))]
    pub settle: f64,
    /// How long a class must hold to detect a change or to count as a false alarm [s],
    /// 0–1e6.
    #[arg(long, default_value = "1", value_parser = float_in(0.0, 1e6, "s"))]
    pub min_alarm: f64,
    /// The condition names, comma separated (the classes of the classifier and of the
    /// truth; order of the confusion matrix).
    #[arg(long, value_delimiter = ',', default_value = "dry,wet,low,very-low")]
    pub classes: Vec<String>,
    /// Which of --classes raise the low-adhesion alarm, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "low,very-low")]
    pub low_classes: Vec<String>,
    /// Summary CSV (metric,value rows), or - for standard output. Written atomically.
    #[arg(long, short)]
    pub output: Option<String>,
    /// Confusion matrix CSV (truth_condition, predicted_<class>...: sample counts), or -.
    #[arg(long)]
    pub confusion: Option<String>,
    /// Changes CSV (one row per change of truth, conditions and low alarm), or -.
    #[arg(long)]
    pub changes: Option<String>,
    /// Do not print the report.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Condition names accepted, for messages.
fn accepted(names: &[String]) -> String {
    names.join(", ")
}

fn class_of(names: &[String], text: &str) -> Option<usize> {
    names.iter().position(|n| n == text)
}

/// True when two sample times are the same sample.
fn same_time(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9_f64.max(1e-12 * a.abs())
}

/// Runs the command.
pub fn run(args: &EvaluateArgs) -> Result<()> {
    if args.input == "-" && args.truth == "-" {
        bail!("--input and --truth cannot both be standard input");
    }
    let stdout_csvs = [&args.output, &args.confusion, &args.changes]
        .iter()
        .filter(|o| o.as_deref() == Some("-"))
        .count();
    if stdout_csvs > 1 {
        bail!("only one of --output, --confusion, --changes can be - (standard output)");
    }
    let names = args.classes.clone();
    let mut low = vec![false; names.len()];
    for l in &args.low_classes {
        match class_of(&names, l) {
            Some(i) => low[i] = true,
            None => bail!(
                "--low-classes: '{l}' is not one of --classes ({})",
                accepted(&names)
            ),
        }
    }
    let params = EvaluateParams {
        settle_s: args.settle,
        min_alarm_s: args.min_alarm,
    };
    let mut ev = Evaluator::new(names.clone(), low, params).context("evaluation")?;

    let mut adh = ColumnReader::open(&args.input, &["time_s"])?;
    let adh_name = adh.name().to_string();
    let Some(cond_col) = adh.position("condition") else {
        bail!(
            "{adh_name}: missing column 'condition' (columns present: {}); --input is the adhesion CSV of `classify`",
            adh.headers().join(", ")
        );
    };
    let mut truth = ColumnReader::open(&args.truth, &["time_s", "distance_m"])?;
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
        if !same_time(arow[0], time_s) {
            bail!(
                "{adh_name}: line {aline} has time_s = {} but {truth_name}: line {tline} has time_s = {time_s}; rows are joined by equal time",
                arow[0]
            );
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
    let e = ev.finish();

    for (target, text) in [
        (&args.output, args.output.as_ref().map(|_| summary_csv(&e))),
        (
            &args.confusion,
            args.confusion.as_ref().map(|_| confusion_csv(&e.classes)),
        ),
        (
            &args.changes,
            args.changes.as_ref().map(|_| changes_csv(&e)),
        ),
    ] {
        if let (Some(t), Some(text)) = (target, text) {
            let mut out = Output::open(&OutputTarget::parse(t))?;
            out.write_all(text.as_bytes())?;
            out.commit()?;
        }
    }
    if !args.quiet {
        let text = report(&e);
        if stdout_csvs > 0 {
            eprint!("{text}");
        } else {
            let mut out = Output::open(&OutputTarget::Stdout)?;
            out.write_all(text.as_bytes())?;
            out.commit()?;
        }
    }
    Ok(())
}

/// A number for CSV: shortest round-trip decimal, negative zero as 0, NaN as `NaN`.
fn num(v: f64) -> String {
    format!("{}", v + 0.0)
}

/// The summary as `metric,value` rows.
pub fn summary_csv(e: &Evaluation) -> String {
    let mut s = String::from("metric,value\n");
    for (name, v) in e.summary() {
        let _ = writeln!(s, "{name},{}", num(v));
    }
    s
}

/// The confusion matrix as CSV: one row per true class, one column per predicted class.
pub fn confusion_csv(sc: &Scores) -> String {
    let mut s = String::from("truth_condition");
    for n in &sc.class_names {
        let _ = write!(s, ",predicted_{n}");
    }
    s.push('\n');
    for (n, row) in sc.class_names.iter().zip(&sc.confusion) {
        s.push_str(n);
        for c in row {
            let _ = write!(s, ",{c}");
        }
        s.push('\n');
    }
    s
}

/// The changes of truth (conditions, then the low-adhesion alarm) as CSV.
pub fn changes_csv(e: &Evaluation) -> String {
    let mut s = String::from(
        "scale,from,to,time_s,distance_m,leading_entry_time_s,leading_entry_distance_m,detected,detection_time_s,delay_s,delay_from_leading_s\n",
    );
    for (scale, sc) in [("condition", &e.classes), ("low_alarm", &e.low_alarm)] {
        for c in &sc.changes {
            let (det, dt, d, dl) = match c.detection {
                Some(d) => (
                    1,
                    num(d.start_time_s),
                    num(d.delay_s),
                    num(d.delay_from_leading_s),
                ),
                None => (0, String::new(), String::new(), String::new()),
            };
            let _ = writeln!(
                s,
                "{scale},{},{},{},{},{},{},{det},{dt},{d},{dl}",
                sc.class_names[c.from],
                sc.class_names[c.to],
                num(c.time_s),
                num(c.distance_m),
                num(c.leading_entry_time_s),
                num(c.leading_entry_distance_m),
            );
        }
    }
    s
}

fn fmt_opt(v: f64, digits: usize) -> String {
    if v.is_nan() {
        "n/a".to_string()
    } else {
        format!("{v:.digits$}")
    }
}

/// The readable report.
pub fn report(e: &Evaluation) -> String {
    let mut s = String::new();
    let c = &e.classes;
    let p = e.params;
    let _ = writeln!(
        s,
        "samples: {} ({} settling in the first {} s, {} transition, {} scored); a class must hold {} s",
        e.samples,
        e.settling_samples,
        p.settle_s,
        e.transition_samples,
        c.scored_samples(),
        p.min_alarm_s
    );
    let _ = writeln!(
        s,
        "accuracy over {} classes: {}",
        c.class_names.len(),
        fmt_opt(c.accuracy(), 4)
    );
    write_confusion(&mut s, c);
    let (n, hit) = c.detected(None);
    let _ = writeln!(
        s,
        "\nchanges of truth (all four wheelsets on the new condition; delay from that and from wheelset 1's entry):"
    );
    write_changes(&mut s, c);
    let _ = writeln!(
        s,
        "detected {hit} of {n}; median delay {} s (from wheelset 1's entry {} s)",
        fmt_opt(c.median_delay_s(None, false), 3),
        fmt_opt(c.median_delay_s(None, true), 3)
    );
    let (fa, km) = c.false_alarms_on(|_| true);
    let _ = writeln!(
        s,
        "false alarms at constant adhesion: {fa} over {km:.3} km scored = {} per km",
        fmt_opt(c.false_alarms_per_km(|_| true), 3)
    );
    for f in &c.false_alarms {
        let _ = writeln!(
            s,
            "  at {:.2} s ({:.1} m): {} as {} for {:.2} s",
            f.start_time_s,
            f.start_distance_m,
            c.class_names[f.truth],
            c.class_names[f.predicted],
            f.duration_s
        );
    }

    let b = &e.low_alarm;
    let lows: Vec<&str> = c
        .class_names
        .iter()
        .zip(&e.low_classes)
        .filter(|(_, l)| **l)
        .map(|(n, _)| n.as_str())
        .collect();
    let highs: Vec<&str> = c
        .class_names
        .iter()
        .zip(&e.low_classes)
        .filter(|(_, l)| !**l)
        .map(|(n, _)| n.as_str())
        .collect();
    let _ = writeln!(
        s,
        "\nlow-adhesion alarm ({} against {}):",
        lows.join(", "),
        highs.join(", ")
    );
    let _ = writeln!(s, "accuracy: {}", fmt_opt(b.accuracy(), 4));
    write_confusion(&mut s, b);
    let (n, hit) = b.detected(Some(1));
    let _ = writeln!(
        s,
        "entries into low adhesion: detected {hit} of {n} (rate {}); median delay {} s (from wheelset 1's entry {} s)",
        fmt_opt(
            if n > 0 {
                hit as f64 / n as f64
            } else {
                f64::NAN
            },
            3
        ),
        fmt_opt(b.median_delay_s(Some(1), false), 3),
        fmt_opt(b.median_delay_s(Some(1), true), 3)
    );
    let (fa, km) = b.false_alarms_on(|i| i == 0);
    let _ = writeln!(
        s,
        "false low-adhesion alarms on {}: {fa} over {km:.3} km scored = {} per km",
        highs.join("/"),
        fmt_opt(b.false_alarms_per_km(|i| i == 0), 3)
    );
    let (dr, dkm) = b.false_alarms_on(|i| i == 1);
    let _ = writeln!(
        s,
        "alarm dropouts on {}: {dr} over {dkm:.3} km scored",
        lows.join("/")
    );
    s
}

fn write_confusion(s: &mut String, sc: &Scores) {
    let width = sc
        .class_names
        .iter()
        .map(String::len)
        .max()
        .unwrap_or(0)
        .max(9);
    let _ = write!(s, "{:<width$}", "truth \\ as");
    for n in &sc.class_names {
        let _ = write!(s, " {n:>width$}");
    }
    let _ = writeln!(s, " {:>width$}", "recall");
    for ((n, row), r) in sc.class_names.iter().zip(&sc.confusion).zip(sc.recall()) {
        let _ = write!(s, "{n:<width$}");
        for v in row {
            let _ = write!(s, " {v:>width$}");
        }
        let _ = writeln!(s, " {:>width$}", fmt_opt(r, 4));
    }
}

fn write_changes(s: &mut String, sc: &Scores) {
    if sc.changes.is_empty() {
        let _ = writeln!(s, "  (none)");
        return;
    }
    let _ = writeln!(
        s,
        "  {:>9} {:>10} {:>10} {:>10} {:>9} {:>13}",
        "time_s", "distance_m", "from", "to", "delay_s", "from_ws1_s"
    );
    for c in &sc.changes {
        let (d, dl) = match c.detection {
            Some(d) => (
                format!("{:.3}", d.delay_s),
                format!("{:.3}", d.delay_from_leading_s),
            ),
            None => ("missed".to_string(), "missed".to_string()),
        };
        let _ = writeln!(
            s,
            "  {:>9.2} {:>10.1} {:>10} {:>10} {:>9} {:>13}",
            c.time_s, c.distance_m, sc.class_names[c.from], sc.class_names[c.to], d, dl
        );
    }
}
