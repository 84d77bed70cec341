//! `adhesion-cli run`: the in-memory pipeline on defaults.
#![allow(clippy::unwrap_used)]

use std::process::Command;

#[test]
fn run_on_defaults_scores_every_channel() {
    let dir = tempfile::tempdir().unwrap();
    let scores = dir.path().join("scores.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
        .args([
            "run",
            "--duration",
            "8",
            "-q",
            "--scores",
            scores.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    for ch in [
        "ws1_force_lat",
        "ws4_force_lat",
        "ws1_torque_yaw",
        "ws4_torque_yaw",
    ] {
        assert!(text.contains(ch), "{text}");
    }
    // Same numbers as simulate → estimate through files (same seed, same filter).
    let csv = std::fs::read_to_string(&scores).unwrap();
    assert_eq!(csv.lines().count(), 9);
    let r2: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert!(r2.iter().all(|v| v.is_finite() && *v <= 1.0));
    let sim = dir.path().join("s.csv");
    let ok = Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
        .args([
            "simulate",
            "--duration",
            "8",
            "-q",
            "--output",
            sim.to_str().unwrap(),
        ])
        .status()
        .unwrap();
    assert!(ok.success());
    let r2file = dir.path().join("r2.csv");
    let ok = Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
        .args([
            "estimate",
            "-q",
            "--input",
            sim.to_str().unwrap(),
            "--output",
            dir.path().join("e.csv").to_str().unwrap(),
            "--r2-output",
            r2file.to_str().unwrap(),
        ])
        .status()
        .unwrap();
    assert!(ok.success());
    let via_files: Vec<f64> = std::fs::read_to_string(&r2file)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    for (a, b) in r2.iter().zip(&via_files) {
        // The CSV round trip rounds nothing (shortest round-trip floats): identical up to
        // summation order in R², 1e-9.
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
}

#[test]
fn run_refuses_bad_scenarios() {
    let out = Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
        .args(["run", "--speed", "1"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("speed"));
}

/// The chain classifies and scores: a low patch on dry rail is detected, the summary CSV
/// has the evaluation's fields, and the report names every method.
#[test]
fn run_classifies_and_scores_a_low_patch() {
    let dir = tempfile::tempdir().unwrap();
    let summary = dir.path().join("class.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
        .args([
            "run",
            "--duration",
            "40",
            "--patch",
            "450:900:low",
            "-q",
            "--classification-scores",
            summary.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    for s in [
        "accuracy over 4 classes",
        "low-adhesion alarm",
        "imm",
        "slip",
        "fused",
    ] {
        assert!(text.contains(s), "{s}: {text}");
    }
    let csv = std::fs::read_to_string(&summary).unwrap();
    let get = |k: &str| -> f64 {
        csv.lines()
            .find_map(|l| l.strip_prefix(&format!("{k},")))
            .unwrap_or_else(|| panic!("{k} missing: {csv}"))
            .parse()
            .unwrap()
    };
    // Seeded run: the one entry into low adhesion (15 s) and the exit (30 s) are found and
    // most scored samples are right (the held-out study gives 93 %; 80 % leaves room for a
    // 30 s record with two transitions).
    assert_eq!(get("low_alarm_changes"), 1.0);
    assert_eq!(get("low_alarm_detected"), 1.0);
    assert!(get("accuracy") > 0.8, "{csv}");
    assert_eq!(get("low_alarm_false_alarms"), 0.0);
}

/// A scenario condition that the calibration does not know is refused with its name.
#[test]
fn run_refuses_a_condition_outside_the_calibration() {
    let dir = tempfile::tempdir().unwrap();
    let cond = dir.path().join("c.toml");
    std::fs::write(
        &cond,
        "[conditions.leaf-film]\nk_a = 0.08\nk_s = 0.02\nmu_0 = 0.07\nlimit_friction_ratio = 0.4\nfriction_decay_s_per_m = 0.2\n",
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
        .args([
            "run",
            "--duration",
            "5",
            "-q",
            "--conditions-file",
            cond.to_str().unwrap(),
            "--condition",
            "leaf-film",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("leaf-film") && err.contains("calibration"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

/// A run too short to reach the main job's patches says so, writes the per-sample
/// classification with --output, and prints no NaN and no empty confusion rows (#17).
#[test]
fn a_short_run_names_what_it_reaches_and_writes_its_classification() {
    let dir = tempfile::tempdir().unwrap();
    let rows = dir.path().join("adhesion.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
        .args([
            "run",
            "--duration",
            "12",
            "--output",
            rows.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("run: the built-in main job: 12 s (0.36 km)"),
        "{err}"
    );
    assert!(err.contains("adhesion dry ("), "{err}");
    assert!(
        err.contains("the scenario's wet, low, very-low lie beyond the 0.36 km"),
        "{err}"
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(!text.contains("NaN"), "{text}");
    assert!(!text.lines().any(|l| l.starts_with("wet ")), "{text}");
    assert!(text.contains("no change of truth in this run"), "{text}");
    let csv = std::fs::read_to_string(&rows).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("time_s,distance_m,speed_mps,condition,confidence"));
    assert!(header.ends_with(",truth_ws1"), "{header}");
    assert_eq!(lines.count(), 12 * 200, "one row per sample at 200 Hz");
}

/// Adhesion flags replace the main job's adhesion layout and keep the rest of it.
#[test]
fn adhesion_flags_replace_the_main_jobs_layout() {
    let out = Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
        .args(["run", "--condition", "wet", "--duration", "12", "--no-imm"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("run: the main job with the adhesion of the flags: 12 s (0.36 km) at 30-30 m/s, adhesion wet ("),
        "{err}"
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.lines().any(|l| l.starts_with("wet ")), "{text}");
    assert!(!text.lines().any(|l| l.starts_with("dry ")), "{text}");
}

/// `run --output -` is refused (the report is on standard output), before any work.
#[test]
fn run_output_to_standard_output_is_refused() {
    let out = Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
        .args(["run", "--output", "-"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("run --output: give a file"), "{err}");
}
