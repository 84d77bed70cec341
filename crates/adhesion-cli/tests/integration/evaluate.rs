//! End-to-end checks of `adhesion-cli evaluate` on simulated truth.
#![allow(clippy::unwrap_used)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
}

/// 20 s at 30 m/s and 200 Hz (600 m), a low patch from 200 to 350 m.
fn simulate(dir: &Path) -> PathBuf {
    let p = dir.join("sensors.csv");
    let out = cli()
        .args([
            "simulate",
            "--duration",
            "20",
            "--patch",
            "200:350:low",
            "-q",
            "--output",
            p.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    p
}

/// (time_s text, ws1 condition, ws4 condition) of every row of the sensor CSV.
fn truth_rows(sensors: &Path) -> Vec<(String, String, String)> {
    let text = std::fs::read_to_string(sensors).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (t, w1, w4) = (
        col("time_s"),
        col("ws1_adhesion_true"),
        col("ws4_adhesion_true"),
    );
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (c[t].to_string(), c[w1].to_string(), c[w4].to_string())
        })
        .collect()
}

/// An adhesion CSV whose condition is the last wheelset's (exactly right on every scored
/// sample) delayed by `lag` rows.
fn adhesion_csv(rows: &[(String, String, String)], lag: usize) -> String {
    let mut s = String::from("time_s,distance_m,speed_mps,condition,confidence,indicator_x\n");
    for (k, (t, _, _)) in rows.iter().enumerate() {
        let cond = &rows[k.saturating_sub(lag)].2;
        s.push_str(&format!("{t},0,30,{cond},0.9,1.5\n"));
    }
    s
}

fn evaluate(args: &[&str], stdin: Option<String>) -> Output {
    let mut child = cli()
        .arg("evaluate")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut pipe = child.stdin.take().unwrap();
    let feeder = std::thread::spawn(move || {
        if let Some(text) = stdin {
            // The child may stop reading on an error: ignore a broken pipe.
            let _ = pipe.write_all(text.as_bytes());
        }
    });
    let out = child.wait_with_output().unwrap();
    feeder.join().unwrap();
    out
}

fn metric(csv: &str, name: &str) -> f64 {
    csv.lines()
        .find_map(|l| l.strip_prefix(&format!("{name},")))
        .unwrap_or_else(|| panic!("no metric {name} in {csv}"))
        .parse()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn right_classification_scores_one_and_lag_gives_the_delay() {
    let dir = tempfile::tempdir().unwrap();
    let sensors = simulate(dir.path());
    let rows = truth_rows(&sensors);
    let t = sensors.to_str().unwrap();
    let summary = dir.path().join("summary.csv");
    let changes = dir.path().join("changes.csv");
    let confusion = dir.path().join("confusion.csv");
    let out = evaluate(
        &[
            "--truth",
            t,
            "--settle",
            "2",
            "--output",
            summary.to_str().unwrap(),
            "--changes",
            changes.to_str().unwrap(),
            "--confusion",
            confusion.to_str().unwrap(),
        ],
        Some(adhesion_csv(&rows, 0)),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let s = std::fs::read_to_string(&summary).unwrap();
    assert!(s.starts_with("metric,value\n"));
    assert_eq!(metric(&s, "accuracy"), 1.0);
    assert_eq!(metric(&s, "changes"), 2.0);
    assert_eq!(metric(&s, "changes_detected"), 2.0);
    assert_eq!(metric(&s, "median_delay_s"), 0.0);
    assert_eq!(metric(&s, "false_alarms"), 0.0);
    assert_eq!(metric(&s, "low_alarm_detection_rate"), 1.0);
    // Measured from wheelset 1 the delay is the time the vehicle takes to put its last
    // wheelset on the patch: the Mk3's wheelset 1-4 spacing (2.6 + 16 m, bundled
    // fixtures/vehicles/mk3.toml) at 30 m/s is 0.62 s, i.e. 124 samples at 200 Hz, exact
    // to one sample (the patch edge falls between samples).
    let from_leading = metric(&s, "median_delay_from_leading_s");
    assert!(
        (from_leading - 0.62).abs() <= 0.005 + 1e-9,
        "{from_leading}"
    );
    let report = String::from_utf8(out.stdout).unwrap();
    assert!(
        report.contains("accuracy over 4 classes: 1.0000"),
        "{report}"
    );
    assert!(report.contains("very-low"));
    let c = std::fs::read_to_string(&confusion).unwrap();
    assert!(c.starts_with(
        "truth_condition,predicted_dry,predicted_wet,predicted_low,predicted_very-low\n"
    ));
    let ch = std::fs::read_to_string(&changes).unwrap();
    assert_eq!(ch.lines().count(), 1 + 2 + 2, "{ch}");
    assert!(ch.lines().nth(1).unwrap().starts_with("condition,dry,low,"));

    // 37 rows late (0.185 s): every change detected 0.185 s late, min alarm 1 s.
    let out = evaluate(
        &["--truth", t, "--settle", "2", "--output", "-", "-q"],
        Some(adhesion_csv(&rows, 37)),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let s = String::from_utf8(out.stdout).unwrap();
    // 1e-9 s: delays are differences of decimal times read back, rounding ≪ 1 ns.
    assert!((metric(&s, "median_delay_s") - 0.185).abs() < 1e-9);
    assert!((metric(&s, "low_alarm_median_delay_s") - 0.185).abs() < 1e-9);
    let scored = metric(&s, "scored_samples");
    assert!((metric(&s, "accuracy") - (scored - 74.0) / scored).abs() < 1e-12);
}

#[test]
fn refuses_mismatched_rows_and_unknown_names_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let sensors = simulate(dir.path());
    let rows = truth_rows(&sensors);
    let t = sensors.to_str().unwrap();
    let summary = dir.path().join("summary.csv");
    let good = adhesion_csv(&rows, 0);
    let bad = |f: &dyn Fn(&str) -> String| -> String {
        good.lines()
            .enumerate()
            .map(|(i, l)| if i == 100 { f(l) } else { l.to_string() })
            .collect::<Vec<_>>()
            .join("\n")
            + "\n"
    };
    let cases: Vec<(String, &str)> = vec![
        // Line 101 of the file is data row 100.
        (
            bad(&|l: &str| l.replacen(&rows[99].0, "123.456", 1)),
            "line 101 has time_s = 123.456",
        ),
        (
            bad(&|l: &str| l.replace(",dry,", ",damp,")),
            "line 101, column 'condition': unknown condition 'damp'; accepted: dry, wet, low, very-low",
        ),
        (
            good.lines().take(50).collect::<Vec<_>>().join("\n") + "\n",
            "ends after 49 data rows",
        ),
        (
            "time_s,cond\n0,dry\n".to_string(),
            "missing column 'condition'",
        ),
    ];
    for (input, expected) in cases {
        let out = evaluate(
            &["--truth", t, "--output", summary.to_str().unwrap()],
            Some(input),
        );
        assert!(!out.status.success());
        assert!(stderr(&out).contains(expected), "{}", stderr(&out));
        assert!(!summary.exists(), "no output on error");
    }
    // A truth condition outside --classes.
    let out = evaluate(&["--truth", t, "--classes", "dry,wet"], Some(good.clone()));
    assert!(!out.status.success());
    assert!(stderr(&out).contains("--low-classes: 'low' is not one of --classes (dry, wet)"));
    let out = evaluate(
        &[
            "--truth",
            t,
            "--classes",
            "dry,wet,damp",
            "--low-classes",
            "damp",
        ],
        Some(good.replace(",low,", ",dry,")),
    );
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains(
            "column 'ws1_adhesion_true': unknown condition 'low'; accepted: dry, wet, damp"
        ),
        "{}",
        stderr(&out)
    );
    let out = evaluate(&["--truth", "-"], None);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("cannot both be standard input"));
}

#[test]
fn custom_classes_from_a_calibration_are_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let sensors = simulate(dir.path());
    let rows = truth_rows(&sensors);
    let out = evaluate(
        &[
            "--truth",
            sensors.to_str().unwrap(),
            "--classes",
            "low,dry",
            "--low-classes",
            "low",
            "--output",
            "-",
            "-q",
        ],
        Some(adhesion_csv(&rows, 0)),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let s = String::from_utf8(out.stdout).unwrap();
    assert_eq!(metric(&s, "accuracy"), 1.0);
    assert!(s.contains("confusion_low_as_dry,0\n"));
}
