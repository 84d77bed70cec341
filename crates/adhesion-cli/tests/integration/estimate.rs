//! End-to-end checks of `adhesion-cli estimate`.
#![allow(clippy::unwrap_used)]

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
}

fn simulate(dir: &Path, name: &str, extra: &[&str]) -> std::path::PathBuf {
    let p = dir.join(name);
    let mut args = vec![
        "simulate",
        "--duration",
        "8",
        "-q",
        "--output",
        p.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let out = cli().args(&args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    p
}

fn estimate(input: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["estimate", "--input", input.to_str().unwrap(), "--quiet"];
    args.extend_from_slice(extra);
    cli().args(&args).output().unwrap()
}

#[test]
fn estimates_every_row_and_scores_against_truth() {
    let dir = tempfile::tempdir().unwrap();
    let input = simulate(dir.path(), "dry.csv", &[]);
    let r2 = dir.path().join("r2.csv");
    let out = estimate(&input, &["--r2-output", r2.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(header[..3], ["time_s", "distance_m", "speed_mps"]);
    for i in 1..=4 {
        assert!(header.contains(&format!("ws{i}_force_lat_est_n").as_str()));
        assert!(header.contains(&format!("ws{i}_torque_yaw_est_nm").as_str()));
    }
    assert_eq!(text.lines().count(), 1 + 1600);
    let r2_text = std::fs::read_to_string(&r2).unwrap();
    let values: Vec<f64> = r2_text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert_eq!(values.len(), 8);
    // The yaw torques of every wheelset are well estimated on dry rail (docs/estimator.md
    // has the full table; this is a coarse floor that any working filter clears).
    for v in &values[4..] {
        assert!(*v > 0.5, "{r2_text}");
    }
}

#[test]
fn truth_columns_are_never_used_to_estimate() {
    // Overwrite every truth column with garbage: the estimates must not change by a bit.
    let dir = tempfile::tempdir().unwrap();
    let input = simulate(dir.path(), "a.csv", &[]);
    let text = std::fs::read_to_string(&input).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let cols: Vec<&str> = header.split(',').collect();
    let mut scrambled = format!("{header}\n");
    for (k, l) in lines.enumerate() {
        let cells: Vec<String> = l
            .split(',')
            .zip(&cols)
            .map(|(c, h)| {
                if h.contains("_true") || h.contains("irregularity") {
                    if h.ends_with("adhesion_true") {
                        "very-low".to_string()
                    } else {
                        format!("{}", (k as f64 * 0.37).sin() * 1e4)
                    }
                } else {
                    c.to_string()
                }
            })
            .collect();
        scrambled.push_str(&cells.join(","));
        scrambled.push('\n');
    }
    let other = dir.path().join("b.csv");
    std::fs::write(&other, scrambled).unwrap();
    let (a, b) = (estimate(&input, &[]), estimate(&other, &[]));
    assert!(a.status.success() && b.status.success());
    assert_eq!(a.stdout, b.stdout);
}

#[test]
fn streams_from_stdin_and_handles_gaps() {
    let dir = tempfile::tempdir().unwrap();
    let input = simulate(dir.path(), "s.csv", &["--condition", "wet"]);
    let text = std::fs::read_to_string(&input).unwrap();
    // Blank the first wheelset's accelerometer on rows 300-309 (a gap).
    let mut gapped = String::new();
    for (k, l) in text.lines().enumerate() {
        if (300..310).contains(&k) {
            let mut cells: Vec<&str> = l.split(',').collect();
            cells[3] = "";
            gapped.push_str(&cells.join(","));
        } else {
            gapped.push_str(l);
        }
        gapped.push('\n');
    }
    let mut child = cli()
        .args(["estimate"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Feed stdin from a thread: the child streams its output while reading, so writing
    // everything first would deadlock on a full stdout pipe.
    let mut stdin = child.stdin.take().unwrap();
    let feeder = std::thread::spawn(move || stdin.write_all(gapped.as_bytes()));
    let out = child.wait_with_output().unwrap();
    feeder.join().unwrap().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("10 rows with gaps"), "{err}");
    let est = String::from_utf8(out.stdout).unwrap();
    assert_eq!(est.lines().count(), text.lines().count());
    assert!(
        est.lines()
            .skip(1)
            .all(|l| l.split(',').all(|c| c.parse::<f64>().unwrap().is_finite()))
    );
}

#[test]
fn bad_input_is_refused_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let input = simulate(d, "ok.csv", &[]);
    let text = std::fs::read_to_string(&input).unwrap();
    let target = d.join("est.csv");
    let check = |content: &str, needle: &str, extra: &[&str]| {
        let p = d.join("in.csv");
        std::fs::write(&p, content).unwrap();
        let mut args = vec![
            "estimate",
            "--input",
            p.to_str().unwrap(),
            "--output",
            target.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let out = cli().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "should fail: {needle}");
        assert!(err.contains(needle), "expected '{needle}' in: {err}");
        assert!(!err.contains("panicked"));
        assert!(!target.exists(), "half-written output for {needle}");
    };
    // Missing sensor column: named.
    let no_gyro = text.replace("ws3_yaw_rate_radps", "ws3_yaw_rate");
    check(&no_gyro, "missing column 'ws3_yaw_rate_radps'", &[]);
    // A row moved onto the next row's time: it takes that slot (the slot it left is a
    // dropped row, filled), and the next row then repeats its time: named.
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[500].split(',').map(String::from).collect();
    cells[0] = "2.5".into();
    lines[500] = cells.join(",");
    check(
        &(lines.join("\n") + "\n"),
        "line 502: time_s = 2.5 repeats the previous row's time (duplicate timestamp)",
        &[],
    );
    // A non-numeric cell: line and column named.
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[20].split(',').map(String::from).collect();
    cells[5] = "abc".into();
    lines[20] = cells.join(",");
    check(
        &(lines.join("\n") + "\n"),
        "line 21, column 'ws3_acc_lat_mps2'",
        &[],
    );
    // Header only, empty file.
    check(
        &format!("{}\n", text.lines().next().unwrap()),
        "at least 2 data rows",
        &[],
    );
    check("", "empty file", &[]);
    // R² asked for without truth columns.
    let sensors_only: String = text
        .lines()
        .map(|l| l.split(',').take(17).collect::<Vec<_>>().join(","))
        .collect::<Vec<_>>()
        .join("\n");
    check(
        &sensors_only,
        "needs the truth columns",
        &["--r2-output", d.join("r2.csv").to_str().unwrap()],
    );
}

#[test]
fn offline_smoother_mode_improves_the_leading_wheelsets() {
    // The fixed-lag smoother (--lag 0.3) must give the same number of rows and a better
    // R² on the hard channel (ws1 lateral force on dry rail) than the causal filter.
    let dir = tempfile::tempdir().unwrap();
    let input = simulate(dir.path(), "d.csv", &[]);
    let r2 = |extra: &[&str]| -> (f64, usize) {
        let p = dir.path().join("r2.csv");
        let mut args = vec!["--r2-output", p.to_str().unwrap()];
        args.extend_from_slice(extra);
        let out = estimate(&input, &args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let rows = String::from_utf8(out.stdout).unwrap().lines().count();
        let text = std::fs::read_to_string(&p).unwrap();
        (
            text.lines()
                .nth(1)
                .unwrap()
                .split(',')
                .nth(1)
                .unwrap()
                .parse()
                .unwrap(),
            rows,
        )
    };
    let (causal, n1) = r2(&[]);
    let (smoothed, n2) = r2(&["--lag", "0.3"]);
    assert_eq!(n1, n2);
    // The 50 ms smoother (streaming, rows written 10 samples late): every row, between.
    let (short, n3) = r2(&["--lag", "0.05"]);
    assert_eq!(n1, n3);
    assert!(
        short > causal && short < smoothed,
        "{causal} {short} {smoothed}"
    );
    assert!(
        smoothed > causal + 0.1,
        "smoothed {smoothed} vs causal {causal}"
    );
}

#[test]
fn speed_scheduled_gains_run_and_need_the_speed_column() {
    let dir = tempfile::tempdir().unwrap();
    let input = simulate(dir.path(), "v.csv", &["--speed", "45"]);
    let out = estimate(&input, &["--schedule"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // With speed_mps in the input the bundled schedule is the default.
    let default = estimate(&input, &[]);
    assert_eq!(out.stdout, default.stdout);
    // The one prior of the tuning: same rows, different numbers at 45 m/s; an explicit
    // --tuning alone is a fixed prior too.
    let fixed = estimate(&input, &["--fixed-prior"]);
    assert!(fixed.status.success());
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).lines().count(),
        String::from_utf8_lossy(&fixed.stdout).lines().count()
    );
    assert_ne!(out.stdout, fixed.stdout);
    let bundled = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/estimator/default.toml"
    );
    let tuned = estimate(&input, &["--tuning", bundled]);
    assert_eq!(tuned.stdout, fixed.stdout);
    let both = estimate(&input, &["--schedule", "--fixed-prior"]);
    assert!(!both.status.success());
    // Without speed_mps the schedule cannot be used; the default falls back to the
    // tuning's one prior.
    let text = std::fs::read_to_string(&input).unwrap();
    let no_speed = text.replace("speed_mps", "velocity");
    let p = dir.path().join("ns.csv");
    std::fs::write(&p, no_speed).unwrap();
    // The scheduled smoother follows the speed: on a 20 → 45 m/s ramp it scores above the
    // causal scheduled filter.
    let ramp = simulate(dir.path(), "ramp.csv", &["--speed-profile", "0:20,8:45"]);
    let r2_min = |extra: &[&str]| -> f64 {
        let p = dir.path().join("r2ramp.csv");
        let mut a = vec!["--r2-output", p.to_str().unwrap()];
        a.extend_from_slice(extra);
        let out = estimate(&ramp, &a);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        std::fs::read_to_string(&p)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().parse::<f64>().unwrap())
            .fold(f64::INFINITY, f64::min)
    };
    let (causal, smooth) = (r2_min(&[]), r2_min(&["--lag", "0.05"]));
    assert!(
        smooth > causal,
        "ramp: smoother {smooth} vs filter {causal}"
    );
    let bad = estimate(&p, &["--schedule"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("speed_mps"));
    let fallback = estimate(&p, &[]);
    assert!(fallback.status.success());
    assert_eq!(
        String::from_utf8_lossy(&fallback.stdout)
            .lines()
            .nth(5)
            .map(|l| l.split(',').skip(2).collect::<Vec<_>>().join(",")),
        String::from_utf8_lossy(&fixed.stdout)
            .lines()
            .nth(5)
            .map(|l| l.split(',').skip(3).collect::<Vec<_>>().join(","))
    );
}
