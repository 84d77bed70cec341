//! End-to-end checks of `adhesion-cli compare` on simulated and estimated runs.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Simulates 60 s (seed 3 unless `extra` sets one; the same track for every speed), then
/// estimates.
fn estimated(dir: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let sensors = dir.join(format!("{name}.csv"));
    let est = dir.join(format!("{name}_est.csv"));
    let mut args = vec![
        "simulate",
        "--duration",
        "60",
        "-q",
        "-o",
        sensors.to_str().unwrap(),
    ];
    if !extra.contains(&"--seed") {
        args.extend(["--seed", "3"]);
    }
    args.extend_from_slice(extra);
    ok(&cli().args(&args).output().unwrap());
    ok(&cli()
        .args([
            "estimate",
            "-q",
            "-i",
            sensors.to_str().unwrap(),
            "-o",
            est.to_str().unwrap(),
        ])
        .output()
        .unwrap());
    est
}

fn compare(reference: &Path, input: &Path, extra: &[&str]) -> Output {
    cli()
        .args([
            "compare",
            "-r",
            reference.to_str().unwrap(),
            "-i",
            input.to_str().unwrap(),
        ])
        .args(extra)
        .output()
        .unwrap()
}

/// Regions (start_m, end_m) from the report.
fn regions(out: &Output) -> Vec<(f64, f64)> {
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    let mut lines = text
        .lines()
        .skip_while(|l| !l.starts_with("regions of change"));
    let head = lines.next().unwrap();
    let n: usize = head.rsplit(' ').next().unwrap().parse().unwrap();
    let r: Vec<(f64, f64)> = lines
        .take(n)
        .map(|l| {
            let range = l.trim().split(' ').next().unwrap();
            let (a, b) = range.split_once('–').unwrap();
            (a.parse().unwrap(), b.parse().unwrap())
        })
        .collect();
    assert_eq!(r.len(), n);
    r
}

const TORQUES: &str =
    "ws1_torque_yaw_est_nm,ws2_torque_yaw_est_nm,ws3_torque_yaw_est_nm,ws4_torque_yaw_est_nm";

/// Mk3 wheelset 1 to 4 spacing (2.6 + 16 m, fixtures/vehicles/mk3.toml): a patch stays
/// under some wheelset until the last one has left it.
const VEHICLE_M: f64 = 18.6;

#[test]
fn identical_runs_agree_and_a_low_patch_is_located() {
    let dir = tempfile::tempdir().unwrap();
    let dry = estimated(dir.path(), "dry", &[]);
    let csv = dir.path().join("same.csv");
    let out = compare(&dry, &dry, &["-o", csv.to_str().unwrap()]);
    ok(&out);
    assert!(regions(&out).is_empty());
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(header[0], "distance_m");
    assert_eq!(
        header.len(),
        1 + 8 * 4 + 1,
        "8 estimate columns × 4 metrics + max"
    );
    assert_eq!(header[1], "ws1_force_lat_est_n_r2");
    assert_eq!(*header.last().unwrap(), "sg_c_max");
    for line in text.lines().skip(1).step_by(97) {
        let v: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        for k in 0..8 {
            assert_eq!(v[1 + 4 * k], 1.0, "R² of identical runs");
            // C = arccos(1 − ε)/π ≤ 5e-9 from rounding.
            assert!(v[4 + 4 * k] < 1e-7);
        }
    }

    // Same track, sensor noise and speed, with a low patch from 800 to 1000 m.
    let patch = estimated(dir.path(), "patch", &["--patch", "800:1000:low"]);
    let out = compare(&dry, &patch, &[]);
    ok(&out);
    let r = regions(&out);
    assert_eq!(r.len(), 1, "{}", String::from_utf8_lossy(&out.stdout));
    let (a, b) = r[0];
    // Within a window (50 m) of the patch, extended by the vehicle's length at its exit.
    assert!((800.0 - 50.0..1000.0).contains(&a), "{a}");
    assert!(b > 800.0 && b <= 1000.0 + VEHICLE_M + 50.0, "{b}");
}

#[test]
fn dry_runs_with_different_sensor_noise_show_no_change() {
    // Yesterday and today on the same track (irregularity seed 3) with other sensor noise
    // (seed 5): the default threshold (0.6) is above the noise (largest C 0.38 here).
    let dir = tempfile::tempdir().unwrap();
    let yesterday = estimated(dir.path(), "y", &[]);
    let today = estimated(
        dir.path(),
        "t",
        &["--seed", "5", "--irregularity-seed", "3"],
    );
    let out = compare(&yesterday, &today, &[]);
    ok(&out);
    assert!(
        regions(&out).is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let patch = estimated(
        dir.path(),
        "tp",
        &[
            "--seed",
            "5",
            "--irregularity-seed",
            "3",
            "--patch",
            "800:1000:low",
        ],
    );
    let out = compare(&yesterday, &patch, &[]);
    ok(&out);
    let r = regions(&out);
    assert_eq!(r.len(), 1, "{}", String::from_utf8_lossy(&out.stdout));
    assert!((800.0 - 50.0..1000.0).contains(&r[0].0));
    assert!(r[0].1 > 800.0 && r[0].1 <= 1000.0 + VEHICLE_M + 50.0);
}

#[test]
fn runs_at_different_speeds_align_by_distance() {
    let dir = tempfile::tempdir().unwrap();
    let dry30 = estimated(dir.path(), "dry30", &[]);
    let dry20 = estimated(dir.path(), "dry20", &["--speed", "20"]);
    let patch20 = estimated(
        dir.path(),
        "patch20",
        &["--speed", "20", "--patch", "800:1000:low"],
    );
    // distance_m starts at the position at t = 0, after the 3 s run-in: 90 m into the
    // track at 30 m/s, 60 m at 20 m/s. The offset puts the 20 m/s run back in place.
    let csv = dir.path().join("c.csv");
    let args = [
        "--offset-m",
        "-30",
        "--column",
        TORQUES,
        "--threshold-c",
        "0.4",
        "-o",
        csv.to_str().unwrap(),
    ];
    let out = compare(&dry30, &dry20, &args);
    ok(&out);
    assert!(
        regions(&out).is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    // Yaw torques are the same function of place at both speeds: the moving R² has a
    // median of about 0.9 (measured 0.93 / 0.89 for ws1 / ws3).
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut r2: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    r2.sort_by(f64::total_cmp);
    assert!(r2[r2.len() / 2] > 0.85, "median R² {}", r2[r2.len() / 2]);
    // Without the offset the runs are 30 m apart and nothing matches.
    let out = compare(
        &dry30,
        &dry20,
        &["--column", TORQUES, "--threshold-c", "0.4"],
    );
    ok(&out);
    assert!(!regions(&out).is_empty());

    let out = compare(&dry30, &patch20, &args);
    ok(&out);
    let r = regions(&out);
    assert_eq!(r.len(), 1, "{}", String::from_utf8_lossy(&out.stdout));
    let (a, b) = r[0];
    assert!((800.0 - 50.0..1000.0).contains(&a), "{a}");
    assert!(b > 800.0 && b <= 1000.0 + VEHICLE_M + 50.0, "{b}");
}

#[test]
fn bad_input_is_refused_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let rows = |from: f64, n: usize| -> String {
        let mut s = String::from("time_s,distance_m,ws1_torque_yaw_est_nm\n");
        for k in 0..n {
            let d = from + k as f64 * 0.5;
            s.push_str(&format!("{},{d},{}\n", k as f64 * 0.01, (d / 7.0).sin()));
        }
        s
    };
    let good = write("good.csv", &rows(0.0, 400));
    let mut bad_text = rows(0.0, 400);
    bad_text = bad_text.replacen("\n0.5,25,", "\n0.5,24,", 1); // row 51: distance 24 after 24.5
    let bad = write("bad.csv", &bad_text);
    let far = write("far.csv", &rows(1000.0, 400));
    let out_csv = dir.path().join("out.csv");
    let o = out_csv.to_str().unwrap();
    let cases: Vec<(PathBuf, Vec<&str>, &str)> = vec![
        (
            bad,
            vec![],
            "line 52: distance_m = 24 after 24.5; distance must increase strictly",
        ),
        (far, vec![], "the runs do not overlap enough"),
        (
            good.clone(),
            vec!["--column", "ws9_torque_yaw_est_nm"],
            "missing column 'ws9_torque_yaw_est_nm'",
        ),
        (
            good.clone(),
            vec!["--window-m", "1"],
            "at least 3 grid points",
        ),
    ];
    for (input, extra, expected) in cases {
        let mut args = extra.clone();
        args.extend(["-o", o]);
        let out = compare(&good, &input, &args);
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(expected), "{err}");
        assert!(!out_csv.exists(), "no output on error");
    }
    // No estimate columns and no --column.
    let plain = write("plain.csv", "distance_m,x\n0,1\n1,2\n");
    let out = compare(&plain, &plain, &[]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("name the columns with --column"));
}

/// The odometers of two runs are aligned on the track-fixed signal both carry (offset and
/// scale, reported), so a column that follows the track agrees; `--offset-m` overrides.
#[test]
fn aligns_the_odometers_on_the_track_signal() {
    use std::fmt::Write as _;
    let dir = tempfile::tempdir().unwrap();
    let track =
        |d: f64| (d * 0.71).sin() + 0.6 * (d * 0.23 + 1.0).sin() + 0.4 * (d * 1.13 + 2.0).sin();
    let write = |name: &str, o: f64, c: f64| {
        let mut s = String::from("time_s,distance_m,bogie1_acc_lat_mps2,x\n");
        for i in 0..2400 {
            let d = 0.5 * f64::from(i);
            let _ = writeln!(
                s,
                "{},{},{},{}",
                d / 25.0,
                o + c * d,
                track(d),
                track(d + 3.0)
            );
        }
        let p = dir.path().join(name);
        std::fs::write(&p, s).unwrap();
        p
    };
    let a = write("a.csv", 0.0, 1.0);
    let b = write("b.csv", 17.0, 1.006);
    let out = compare(&a, &b, &["--column", "x"]);
    ok(&out);
    let text = String::from_utf8(out.stdout).unwrap();
    let first = text.lines().next().unwrap();
    // d_a = (d_b - 17) / 1.006: offset -16.90 m, scale 0.99404, within the search's
    // resolution (a scale step of 2e-4 over 1.2 km moves the offset at 0 by 0.25 m).
    assert!(
        first.starts_with("aligned on bogie1_acc_lat_mps2: offset "),
        "{text}"
    );
    let num = |key: &str| -> f64 {
        let rest = &first[first.find(key).unwrap() + key.len()..];
        rest.split([' ', ',']).next().unwrap().parse().unwrap()
    };
    assert!((num("offset ") + 16.899).abs() < 0.3, "{first}");
    assert!((num("scale ") - 0.994036).abs() < 3e-4, "{first}");
    assert!(regions(&compare(&a, &b, &["--column", "x"])).is_empty());
    let manual = compare(&a, &b, &["--column", "x", "--offset-m", "-17"]);
    ok(&manual);
    let m = String::from_utf8(manual.stdout.clone()).unwrap();
    assert!(m.starts_with("manual offset -17 m (--offset-m)"), "{m}");
    // Without the scale the runs slide 7 m apart over 1.2 km: changes are reported.
    assert!(!regions(&manual).is_empty(), "{m}");
}
