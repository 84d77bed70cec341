//! Simulate → analyze on the truth model: the traction-coefficient identification recovers
//! the lateral creep coefficient the simulation used (issue 5 acceptance).
#![allow(clippy::unwrap_used)]

use std::process::Command;

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
}

/// Median of f22_a over the rows after `from_s`.
fn median_f22(csv: &str, from_s: f64) -> f64 {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (it, ia) = (0, header.iter().position(|h| *h == "f22_a_n").unwrap());
    let mut v: Vec<f64> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|c| c[it].parse::<f64>().unwrap() >= from_s)
        .map(|c| c[ia].parse::<f64>().unwrap())
        .collect();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn identified_f22(law: &str) -> f64 {
    let dir = tempfile::tempdir().unwrap();
    let sim = dir.path().join("s.csv");
    let out = cli()
        .args([
            "simulate",
            "--duration",
            "15",
            "--condition",
            "dry",
            "--creep-law",
            law,
            "-q",
            "--output",
            sim.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = cli()
        .args([
            "analyze",
            "traction",
            "--input",
            sim.to_str().unwrap(),
            "--truth-forces",
            "--window",
            "5",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    median_f22(&String::from_utf8(out.stdout).unwrap(), 6.0)
}

#[test]
fn traction_identification_recovers_f22() {
    let kalker_f22 = vehicle_dynamics::Vehicle::mk3()
        .wheel_rail()
        .contact
        .f22_n();
    let slope = contact_model::Preset::Dry.params().initial_slope_factor(); // 0.70
    let expected = slope * kalker_f22;
    // Linear law (Kalker × 0.70): the fit model is the law itself apart from the
    // gravitational stiffness term, which the fit F = θ1·ẏ + θ2·ψ does not include; the
    // issue asks for 10 %.
    let linear = identified_f22("linear");
    assert!(
        (linear / expected - 1.0).abs() < 0.10,
        "linear: {linear} vs {expected}"
    );
    // Polach, dry: about (k_A + k_S)/2 of Kalker. Polach's force is collinear with the
    // combined creepage (c11 ≠ c22) and slightly nonlinear at these creepages: 15 %.
    let polach = identified_f22("polach");
    assert!(
        (polach / expected - 1.0).abs() < 0.15,
        "polach: {polach} vs {expected} (Kalker {kalker_f22})"
    );
}
