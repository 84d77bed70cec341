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
