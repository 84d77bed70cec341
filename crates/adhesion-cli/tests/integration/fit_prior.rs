//! End-to-end checks of `adhesion-cli fit-prior`: the bundled priors are its output, CSV
//! training input, and bad input.
#![allow(clippy::unwrap_used)]

use std::path::Path;
use std::process::Command;

use estimator::{CoupledPrior, EstimatorTuning, SpeedSchedule};

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
}

fn fixture(name: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/estimator")
        .join(name);
    std::fs::read_to_string(p).unwrap()
}

fn simulate(dir: &Path, name: &str, extra: &[&str]) -> String {
    let p = dir.join(name);
    let mut args = vec![
        "simulate",
        "--duration",
        "12",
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
    p.to_str().unwrap().to_string()
}

/// The bundled schedule and the bundled tuning's prior are what `fit-prior` writes with
/// its defaults (`just fit-prior`): regenerate rather than edit.
#[test]
fn bundled_priors_are_reproduced() {
    let dir = tempfile::tempdir().unwrap();
    let s = dir.path().join("s.toml");
    let t = dir.path().join("t.toml");
    let out = cli()
        .args([
            "fit-prior",
            "-q",
            "--output",
            s.to_str().unwrap(),
            "--tuning-output",
            t.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Numbers compared to 1e-9 relative rather than as text: the simulation's libm
    // (sin, exp) may differ in the last bit between platforms.
    let got = SpeedSchedule::from_toml_str(&std::fs::read_to_string(&s).unwrap()).unwrap();
    let want = SpeedSchedule::from_toml_str(&fixture("speed_schedule.toml")).unwrap();
    // Both record the bundled Mk3, the vehicle they were fitted on.
    let mk3 = Some(vehicle_dynamics::Vehicle::mk3().id());
    assert_eq!((got.vehicle(), want.vehicle()), (mk3.clone(), mk3.clone()));
    assert_eq!(got.point.len(), want.point.len());
    for (g, w) in got.point.iter().zip(&want.point) {
        assert_eq!(g.speed_mps, w.speed_mps);
        close(
            &g.coupled.unwrap(),
            &w.coupled.unwrap(),
            "speed_schedule.toml",
        );
    }
    let got = EstimatorTuning::from_toml_str(&std::fs::read_to_string(&t).unwrap()).unwrap();
    let want = EstimatorTuning::from_toml_str(&fixture("default.toml")).unwrap();
    assert_eq!((got.vehicle(), want.vehicle()), (mk3.clone(), mk3));
    close(
        &got.force_model.coupled.unwrap(),
        &want.force_model.coupled.unwrap(),
        "default.toml",
    );
    assert_eq!(got.sensors, want.sensors);
    assert_eq!(got.sample_rate_hz, want.sample_rate_hz);
}

fn close(a: &CoupledPrior, b: &CoupledPrior, file: &str) {
    for (x, y) in [
        (a.drift(), b.drift()),
        (a.intensity_matrix(), b.intensity_matrix()),
    ] {
        let rel = (&x - &y).norm() / y.norm();
        assert!(
            rel < 1e-9,
            "fixtures/estimator/{file} differs from `fit-prior` output ({rel:e}): run `just fit-prior`"
        );
    }
}

#[test]
fn fits_csv_training_runs_grouped_by_speed() {
    let dir = tempfile::tempdir().unwrap();
    let a = simulate(dir.path(), "a.csv", &["--condition", "dry", "--seed", "5"]);
    let b = simulate(dir.path(), "b.csv", &["--condition", "wet", "--seed", "6"]);
    let c = simulate(
        dir.path(),
        "c.csv",
        &["--condition", "dry", "--speed", "45"],
    );
    let s = dir.path().join("s.toml");
    let t = dir.path().join("t.toml");
    let out = cli()
        .args(["fit-prior", "-i", &a, "-i", &b, "-i", &c, "-o"])
        .arg(&s)
        .arg("--tuning-output")
        .arg(&t)
        .args(["--tuning-speed", "40"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let sched = std::fs::read_to_string(&s).unwrap();
    // Two design points (30 and 45 m/s); the tuning takes the one nearest 40 m/s.
    assert_eq!(
        sched.lines().filter(|l| *l == "[[point]]").count(),
        2,
        "{sched}"
    );
    assert!(sched.contains("speed_mps = 30.0") && sched.contains("speed_mps = 45.0"));
    let tuning = std::fs::read_to_string(&t).unwrap();
    assert!(tuning.contains("# 45 m/s: lag 7 samples"), "{tuning}");
    // Both load where the estimator reads them.
    let est = cli()
        .args(["estimate", "-q", "-i", &c, "-o", "-", "--schedule"])
        .arg(&s)
        .output()
        .unwrap();
    assert!(
        est.status.success(),
        "{}",
        String::from_utf8_lossy(&est.stderr)
    );
    let est = cli()
        .args(["estimate", "-q", "-i", &a, "-o", "-", "--tuning"])
        .arg(&t)
        .output()
        .unwrap();
    assert!(
        est.status.success(),
        "{}",
        String::from_utf8_lossy(&est.stderr)
    );
}

#[test]
fn bad_training_input_is_named_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let good = simulate(dir.path(), "g.csv", &[]);
    let fit = |inputs: &[&str]| {
        let s = dir.path().join("out.toml");
        let mut cmd = cli();
        cmd.arg("fit-prior").arg("-o").arg(&s);
        for i in inputs {
            cmd.args(["-i", i]);
        }
        let out = cmd.output().unwrap();
        assert!(!out.status.success());
        assert!(!s.exists(), "nothing half-written");
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    // A missing truth column.
    let text = std::fs::read_to_string(&good).unwrap();
    let p = dir.path().join("no_truth.csv");
    std::fs::write(&p, text.replace("ws3_torque_yaw_true_nm", "ws3_other")).unwrap();
    let e = fit(&[p.to_str().unwrap()]);
    assert!(
        e.contains("ws3_torque_yaw_true_nm") && e.contains("no_truth.csv"),
        "{e}"
    );
    // A varying speed.
    let v = simulate(dir.path(), "v.csv", &["--speed-profile", "0:20,12:30"]);
    let e = fit(&[&v]);
    assert!(
        e.contains("v.csv: line") && e.contains("constant-speed"),
        "{e}"
    );
    // Two sample rates.
    let r = simulate(dir.path(), "r.csv", &["--sample-rate", "100"]);
    let e = fit(&[&good, &r]);
    assert!(e.contains("sample interval"), "{e}");
    // A non-finite truth value, with its line.
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "ws2_force_lat_true_n")
        .unwrap();
    let mut cells: Vec<String> = lines[1000].split(',').map(str::to_string).collect();
    cells[col] = "NaN".into();
    lines[1000] = cells.join(",");
    let p = dir.path().join("nan.csv");
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
    let e = fit(&[p.to_str().unwrap()]);
    assert!(
        e.contains("line 1001") && e.contains("ws2_force_lat_true_n"),
        "{e}"
    );
    // An absurd lag.
    let out = cli()
        .args(["fit-prior", "-i", &good, "--lag-distance", "0"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("lag-distance"));
}
