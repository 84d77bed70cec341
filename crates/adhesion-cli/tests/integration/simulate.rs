//! End-to-end checks of `adhesion-cli simulate`.
#![allow(clippy::unwrap_used)]

use std::path::Path;
use std::process::Command;

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
}

fn run_ok(args: &[&str]) -> std::process::Output {
    let out = cli().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn writes_documented_columns_and_a_sidecar_that_repeats_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    let csv_s = csv.to_str().unwrap();
    run_ok(&[
        "simulate",
        "--duration",
        "2",
        "--condition",
        "wet",
        "--patch",
        "20:40:low",
        "--seed",
        "7",
        "-q",
        "--output",
        csv_s,
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(header[0], "time_s");
    for col in [
        "distance_m",
        "speed_mps",
        "ws1_acc_lat_mps2",
        "ws4_yaw_rate_radps",
        "bogie2_acc_lat_mps2",
        "body_yaw_rate_radps",
        "ws3_force_lat_true_n",
        "ws2_torque_yaw_true_nm",
        "ws1_adhesion_true",
        "ws4_irregularity_m",
    ] {
        assert!(header.contains(&col), "missing {col}");
    }
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 400);
    assert!(rows.iter().all(|r| r.split(',').count() == header.len()));
    // The patch from 20 m reaches wheelset 1 at 20/30 s: its label turns 'low'.
    let ia = header
        .iter()
        .position(|h| *h == "ws1_adhesion_true")
        .unwrap();
    let labels: Vec<&str> = rows.iter().map(|r| r.split(',').nth(ia).unwrap()).collect();
    assert_eq!(labels[0], "wet");
    assert_eq!(labels[140], "low"); // t = 0.7 s, x = 21 m
    // Sidecar repeats the run bit for bit.
    let side = dir.path().join("run.csv.scenario.toml");
    assert!(side.exists() && dir.path().join("run.csv.vehicle.toml").exists());
    let again = dir.path().join("again.csv");
    run_ok(&[
        "simulate",
        "--scenario",
        side.to_str().unwrap(),
        "-q",
        "--output",
        again.to_str().unwrap(),
    ]);
    assert_eq!(std::fs::read(&csv).unwrap(), std::fs::read(&again).unwrap());
}

#[test]
fn stdout_output_and_irregularity_file() {
    let dir = tempfile::tempdir().unwrap();
    let irr = dir.path().join("track.csv");
    let mut t = String::from("distance_m,alignment_m\n");
    for k in 0..4000 {
        let x = -60.0 + 0.1 * k as f64;
        t.push_str(&format!("{x},{}\n", 1e-3 * (0.7 * x).sin()));
    }
    std::fs::write(&irr, t).unwrap();
    let out = run_ok(&[
        "simulate",
        "--duration",
        "1",
        "--irregularity-file",
        irr.to_str().unwrap(),
        "--settle",
        "0.5",
        "-q",
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().count(), 201);
    // A run longer than the profile is refused with what is covered and needed.
    let out = cli()
        .args([
            "simulate",
            "--duration",
            "30",
            "--irregularity-file",
            irr.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("covers"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn assert_refused(args: &[&str], needle: &str, dir: &Path) {
    let target = dir.join("out.csv");
    let mut all = vec![
        "simulate",
        "--duration",
        "1",
        "--output",
        target.to_str().unwrap(),
    ];
    all.extend_from_slice(args);
    let out = cli().args(&all).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} should fail");
    assert!(
        err.contains(needle),
        "{args:?}: message should contain '{needle}': {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(!target.exists(), "{args:?} left an output file");
    assert_eq!(
        std::fs::read_dir(dir)
            .unwrap()
            .filter(|e| e
                .as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .contains("out.csv"))
            .count(),
        0
    );
}

#[test]
fn bad_scenarios_fail_clearly_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let bad_vehicle = d.join("bad.toml");
    std::fs::write(
        &bad_vehicle,
        vehicle_dynamics::params::MK3_TOML.replace("body_kg = 26000.0", "body_kg = -26000.0"),
    )
    .unwrap();
    assert_refused(
        &["--vehicle", bad_vehicle.to_str().unwrap()],
        "mass.body_kg",
        d,
    );
    assert_refused(&["--speed", "0"], "speed", d);
    assert_refused(&["--speed", "400"], "speed", d);
    assert_refused(
        &["--patch", "50:10:low"],
        "ends at 10 m before it starts at 50 m",
        d,
    );
    assert_refused(&["--patch", "5:10"], "START_M:END_M:NAME", d);
    assert_refused(&["--condition", "icy"], "icy", d);
    assert_refused(&["--patch", "1:2:slippery"], "slippery", d);
    assert_refused(
        &["--irregularity-file", "/no/such/track.csv"],
        "/no/such/track.csv",
        d,
    );
    assert_refused(
        &["--vehicle", "/no/such/vehicle.toml"],
        "/no/such/vehicle.toml",
        d,
    );
    assert_refused(&["--step-at", "5"], "step-to", d);
    assert_refused(&["--speed-profile", "1:20,3:30"], "time 0", d);
    let scen = d.join("s.toml");
    std::fs::write(&scen, "duration_s = 1\nspeeed = 3\n").unwrap();
    assert_refused(&["--scenario", scen.to_str().unwrap()], "speeed", d);
}

#[test]
fn sensor_preset_flag_and_its_sidecar() {
    let dir = tempfile::tempdir().unwrap();
    let ideal = dir.path().join("ideal.csv");
    let mems = dir.path().join("mems.csv");
    let base = [
        "simulate",
        "--duration",
        "1",
        "--seed",
        "4",
        "-q",
        "--output",
    ];
    let mut a = base.to_vec();
    a.push(ideal.to_str().unwrap());
    run_ok(&a);
    let mut b = base.to_vec();
    b.extend([mems.to_str().unwrap(), "--sensor-preset", "mems"]);
    run_ok(&b);
    let (ti, tm) = (
        std::fs::read_to_string(&ideal).unwrap(),
        std::fs::read_to_string(&mems).unwrap(),
    );
    // Same columns and truth; other sensor values.
    assert_eq!(ti.lines().next(), tm.lines().next());
    assert_ne!(ti, tm);
    let truth_col = ti
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == "ws1_force_lat_true_n")
        .unwrap();
    let cell = |t: &str, c: usize| {
        t.lines()
            .nth(50)
            .unwrap()
            .split(',')
            .nth(c)
            .unwrap()
            .to_string()
    };
    assert_eq!(cell(&ti, truth_col), cell(&tm, truth_col));
    assert_ne!(cell(&ti, 3), cell(&tm, 3));
    // The sidecar names the preset and repeats the run, drawn errors included.
    let side = dir.path().join("mems.csv.scenario.toml");
    let text = std::fs::read_to_string(&side).unwrap();
    assert!(text.contains("preset = \"mems\""), "{text}");
    let again = dir.path().join("again.csv");
    run_ok(&[
        "simulate",
        "--scenario",
        side.to_str().unwrap(),
        "-q",
        "--output",
        again.to_str().unwrap(),
    ]);
    assert_eq!(
        std::fs::read(&mems).unwrap(),
        std::fs::read(&again).unwrap()
    );
    // An unknown preset is refused, naming the accepted ones.
    let out = cli()
        .args([
            "simulate",
            "--sensor-preset",
            "cheap",
            "-q",
            "--output",
            "-",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("use ideal, mems or tactical"), "{err}");
}

/// An unknown condition names the flag that gave it, once (no cause printed twice), and the
/// known names; from a scenario file, the key (#17). No output file is left behind.
#[test]
fn an_unknown_condition_names_its_flag_once() {
    let dir = tempfile::tempdir().unwrap();
    let out_csv = dir.path().join("s.csv");
    let o = out_csv.to_str().unwrap();
    for (args, want) in [
        (
            vec!["--condition", "icy"],
            "error: --condition: unknown adhesion condition 'icy' (known: dry, wet, low, very-low); add a condition with --conditions-file\n",
        ),
        (
            vec!["--patch", "10:20:wet", "--patch", "30:40:icy"],
            "error: --patch 30:40:icy (patch 2): unknown adhesion condition 'icy'",
        ),
        (
            vec!["--step-at", "2", "--step-to", "icy"],
            "error: --step-to: unknown adhesion condition 'icy'",
        ),
    ] {
        let out = cli()
            .args(["simulate", "-q", "--duration", "5", "--output", o])
            .args(&args)
            .output()
            .unwrap();
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.starts_with(want), "{args:?}: {err}");
        assert_eq!(
            err.matches("unknown adhesion condition").count(),
            1,
            "{err}"
        );
        assert!(!out_csv.exists());
    }
    let sc = dir.path().join("sc.toml");
    std::fs::write(
        &sc,
        "duration_s = 5.0\n[speed]\nconstant_mps = 30.0\n[adhesion]\ndefault = \"icy\"\n",
    )
    .unwrap();
    let out = cli()
        .args([
            "simulate",
            "-q",
            "--scenario",
            sc.to_str().unwrap(),
            "--output",
            o,
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("caused by: adhesion.default\n"), "{err}");
    assert_eq!(
        err.matches("unknown adhesion condition 'icy'").count(),
        1,
        "{err}"
    );
    assert!(!dir.path().join("s.csv").exists());
}
