//! Every class of bad input in docs/input-catalogue.md, handed to the binary: each must
//! end with a non-zero exit, a message naming the file (or stream), the line and the
//! field where there is one, no panic, and no output file left behind (an earlier file of
//! that name stays intact). Accepted oddities (a byte-order mark, NaN gaps) are checked to
//! work.
#![allow(clippy::unwrap_used)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
}

/// A private scratch folder of this test binary.
fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("bad_input-{}", std::process::id()))
        .join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A valid 1-s sensor CSV (200 rows, with truth columns), simulated once.
fn sensors() -> &'static str {
    static TEXT: OnceLock<String> = OnceLock::new();
    TEXT.get_or_init(|| {
        let p = scratch("fixture").join("ok.csv");
        let out = cli()
            .args(["simulate", "--duration", "1", "-q", "--output"])
            .arg(&p)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        std::fs::read_to_string(&p).unwrap()
    })
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The fixture with cell `col` of data row `row` (0-based) replaced.
fn with_cell(row: usize, col: usize, value: &str) -> String {
    let mut lines: Vec<String> = sensors().lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[row + 1].split(',').map(String::from).collect();
    cells[col] = value.to_string();
    lines[row + 1] = cells.join(",");
    lines.join("\n") + "\n"
}

/// Index of a column of the fixture.
fn col(name: &str) -> usize {
    sensors()
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == name)
        .unwrap()
}

/// Number of columns of the fixture.
fn width() -> usize {
    sensors().lines().next().unwrap().split(',').count()
}

/// Asserts a refusal: non-zero exit, every needle in the message, no panic text.
fn assert_refused(out: &Output, needles: &[&str]) {
    let err = stderr(out);
    assert!(
        !out.status.success(),
        "should fail (expected {needles:?}); stderr: {err}"
    );
    assert!(!err.contains("panicked"), "panic: {err}");
    for n in needles {
        assert!(err.contains(n), "expected '{n}' in: {err}");
    }
}

/// Writes `content` to a file, runs `estimate` on it with `--output` into a folder that
/// already holds an earlier estimates file, and checks the refusal and that the earlier
/// file is intact and no temporary file is left.
fn estimate_refuses(case: &str, content: &[u8], extra: &[&str], needles: &[&str]) {
    let d = scratch(case);
    let input = d.join("in.csv");
    std::fs::write(&input, content).unwrap();
    let target = d.join("est.csv");
    std::fs::write(&target, "earlier\n").unwrap();
    let out = cli()
        .args(["estimate", "--quiet", "--input"])
        .arg(&input)
        .arg("--output")
        .arg(&target)
        .args(extra)
        .output()
        .unwrap();
    let mut all = vec![input.to_str().unwrap()];
    all.extend_from_slice(needles);
    assert_refused(&out, &all);
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "earlier\n");
    let left: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
}

/// Runs `estimate` on `content` to standard output; returns (status ok, stdout, stderr).
fn estimate_stdout(content: &[u8]) -> (bool, Vec<u8>, String) {
    let d = scratch("stdout-run");
    let input = d.join(format!("in-{}.csv", content.len()));
    std::fs::write(&input, content).unwrap();
    let out = cli()
        .args(["estimate", "--input"])
        .arg(&input)
        .output()
        .unwrap();
    let err = stderr(&out);
    (out.status.success(), out.stdout, err)
}

#[test]
fn wrong_delimiter_is_named() {
    let semi = sensors().replace(',', ";");
    estimate_refuses(
        "semicolon",
        semi.as_bytes(),
        &[],
        &["semicolons", "must be comma separated"],
    );
    let tab = sensors().replace(',', "\t");
    estimate_refuses("tab", tab.as_bytes(), &[], &["tabs", "comma separated"]);
    // Decimal commas in a comma-separated file: the cell count is wrong, line named.
    let dec = with_cell(3, col("ws1_acc_lat_mps2"), "0,25");
    estimate_refuses(
        "decimal-comma",
        dec.as_bytes(),
        &[],
        &[&format!(
            "line 5 has {} cells, the header has {}",
            width() + 1,
            width()
        )],
    );
}

#[test]
fn byte_order_mark_is_ignored() {
    let plain = estimate_stdout(sensors().as_bytes());
    let bom = estimate_stdout(format!("\u{feff}{}", sensors()).as_bytes());
    assert!(plain.0 && bom.0, "{} / {}", plain.2, bom.2);
    assert_eq!(plain.1, bom.1, "a BOM must not change the result");
    assert_eq!(
        String::from_utf8_lossy(&plain.1).lines().count(),
        sensors().lines().count()
    );
}

#[test]
fn empty_file_and_blank_file() {
    estimate_refuses("empty", b"", &[], &["empty file"]);
    estimate_refuses("blank", b"\n\n", &[], &["empty file"]);
}

#[test]
fn header_only() {
    let header = format!("{}\n", sensors().lines().next().unwrap());
    estimate_refuses(
        "header-only",
        header.as_bytes(),
        &[],
        &["at least 2 data rows"],
    );
    // One data row: still no sample interval.
    let one: String = sensors()
        .lines()
        .take(2)
        .map(|l| format!("{l}\n"))
        .collect();
    estimate_refuses("one-row", one.as_bytes(), &[], &["at least 2 data rows"]);
}

#[test]
fn duplicate_and_missing_columns() {
    let dup = sensors().replacen("ws2_acc_lat_mps2", "ws1_acc_lat_mps2", 1);
    estimate_refuses(
        "duplicate",
        dup.as_bytes(),
        &[],
        &["column 'ws1_acc_lat_mps2' appears twice"],
    );
    let missing = sensors().replacen("ws3_yaw_rate_radps", "ws3_yaw_rate", 1);
    estimate_refuses(
        "missing",
        missing.as_bytes(),
        &[],
        &["missing column 'ws3_yaw_rate_radps'", "columns present"],
    );
    // A --keep column that does not exist.
    estimate_refuses(
        "keep-missing",
        sensors().as_bytes(),
        &["--keep", "no_such_m"],
        &["--keep column 'no_such_m'"],
    );
}

#[test]
fn non_numeric_cells() {
    let c = col("ws3_acc_lat_mps2");
    let text = with_cell(19, c, "abc");
    estimate_refuses(
        "non-numeric",
        text.as_bytes(),
        &[],
        &["line 21, column 'ws3_acc_lat_mps2': 'abc' is not a number"],
    );
    // A non-numeric pass-through column (speed_mps) and time column are named too.
    let text = with_cell(7, col("speed_mps"), "fast");
    estimate_refuses(
        "non-numeric-speed",
        text.as_bytes(),
        &[],
        &["line 9, column 'speed_mps'"],
    );
    let text = with_cell(7, col("time_s"), "t");
    estimate_refuses(
        "non-numeric-time",
        text.as_bytes(),
        &[],
        &["line 9, column 'time_s'"],
    );
}

#[test]
fn nan_is_a_gap_and_infinity_is_refused() {
    let c = col("bogie1_yaw_rate_radps");
    // NaN and an empty cell: gaps, the run succeeds and counts them.
    let mut lines: Vec<String> = with_cell(40, c, "NaN").lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[60].split(',').map(String::from).collect();
    cells[c] = String::new();
    lines[60] = cells.join(",");
    let (ok, stdout, err) = estimate_stdout((lines.join("\n") + "\n").as_bytes());
    assert!(ok, "{err}");
    assert!(err.contains("2 rows with gaps"), "{err}");
    let text = String::from_utf8(stdout).unwrap();
    assert!(
        !text.to_lowercase().contains("nan") && !text.contains("inf"),
        "estimates must stay finite across gaps"
    );
    for (case, v) in [("inf", "inf"), ("minus-inf", "-inf"), ("overflow", "1e400")] {
        estimate_refuses(
            case,
            with_cell(30, c, v).as_bytes(),
            &[],
            &["line 32, column 'bogie1_yaw_rate_radps': infinite value"],
        );
    }
    estimate_refuses(
        "nan-time",
        with_cell(30, col("time_s"), "nan").as_bytes(),
        &[],
        &["line 32, column 'time_s': NaN is not a finite time"],
    );
    estimate_refuses(
        "nan-time-first",
        with_cell(0, col("time_s"), "nan").as_bytes(),
        &[],
        &["line 2, column 'time_s'"],
    );
}

#[test]
fn non_monotonic_time() {
    // The second row before the first: the interval cannot be negative.
    estimate_refuses(
        "backwards-start",
        with_cell(1, 0, "-1").as_bytes(),
        &[],
        &["line 3: time_s = -1 is before the previous row's 0 (out of order)"],
    );
    // A repeated time stamp later on.
    let t = sensors()
        .lines()
        .nth(50)
        .unwrap()
        .split(',')
        .next()
        .unwrap();
    estimate_refuses(
        "repeated",
        with_cell(50, 0, t).as_bytes(),
        &[],
        &[
            "line 52: time_s = ",
            "repeats the previous row's time (duplicate timestamp)",
        ],
    );
}

#[test]
fn non_uniform_time() {
    // 1 ms of jitter at 200 Hz.
    let t: f64 = sensors()
        .lines()
        .nth(101)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    estimate_refuses(
        "jitter",
        with_cell(100, 0, &format!("{}", t + 1e-3)).as_bytes(),
        &[],
        &[
            "line 102: time_s = ",
            "falls between sample slots",
            "the jitter tolerance of 5 % of the 0.005 s interval",
        ],
    );
    // A sample rate outside the estimator's range (1 kHz is fine, 5 kHz is not).
    let fast: String = sensors()
        .lines()
        .enumerate()
        .map(|(k, l)| {
            if k == 0 {
                format!("{l}\n")
            } else {
                let rest = l.split_once(',').unwrap().1;
                format!("{},{rest}\n", (k - 1) as f64 * 2e-4)
            }
        })
        .collect();
    estimate_refuses(
        "rate",
        fast.as_bytes(),
        &[],
        &["sample rate 5000 Hz", "[10, 2000] Hz"],
    );
}

#[test]
fn absurd_magnitudes_name_the_likely_unit() {
    // An accelerometer in mm/s².
    estimate_refuses(
        "mm-per-s2",
        with_cell(10, col("ws2_acc_lat_mps2"), "2500").as_bytes(),
        &[],
        &["line 12, column 'ws2_acc_lat_mps2'", "mm/s²"],
    );
    // A gyro in deg/s.
    estimate_refuses(
        "deg-per-s",
        with_cell(10, col("body_yaw_rate_radps"), "57.3").as_bytes(),
        &[],
        &["line 12, column 'body_yaw_rate_radps'", "deg/s"],
    );
    // Speed in km/h.
    estimate_refuses(
        "kmh",
        with_cell(10, col("speed_mps"), "108").as_bytes(),
        &[],
        &["line 12, column 'speed_mps'", "km/h"],
    );
}

#[test]
fn truncated_last_line() {
    let text = sensors();
    let cut = &text[..text.len() - 400];
    let lines = cut.lines().count();
    estimate_refuses(
        "truncated",
        cut.as_bytes(),
        &[],
        &[
            &format!("line {lines} has"),
            &format!("the header has {}", width()),
            "truncated",
        ],
    );
}

#[test]
fn huge_lines_and_binary_files() {
    // 2 MiB without a line break: refused before it is buffered whole.
    let blob = vec![b'7'; 2 << 20];
    estimate_refuses(
        "no-breaks",
        &blob,
        &[],
        &["line 1 is longer than 1048576 bytes"],
    );
    // A long line after a valid start (a corrupted logger file).
    let mut text = sensors().as_bytes()[..sensors().len() / 2].to_vec();
    text.extend(std::iter::repeat_n(b'1', 3 << 20));
    estimate_refuses("long-line", &text, &[], &["is longer than 1048576 bytes"]);
    // Binary data (invalid UTF-8) in the header and in a row.
    let mut bin = vec![0xff, 0xfe, 0x00, 0x89, b'P', b'N', b'G', b'\n'];
    bin.extend_from_slice(&[0xc3, 0x28, b',', b'1', b'\n']);
    estimate_refuses("binary", &bin, &[], &["header row"]);
    let mut row_bin = sensors().as_bytes()[..2000].to_vec();
    row_bin.truncate(row_bin.iter().rposition(|&b| b == b'\n').unwrap() + 1);
    row_bin.extend_from_slice(&[0xc3, 0x28, b'\n']);
    estimate_refuses("binary-row", &row_bin, &[], &["line"]);
}

#[test]
fn missing_files_are_named() {
    let d = scratch("missing-files");
    let target = d.join("est.csv");
    let out = cli()
        .args(["estimate", "--input", "/no/such/sensors.csv", "--output"])
        .arg(&target)
        .output()
        .unwrap();
    assert_refused(&out, &["cannot open /no/such/sensors.csv"]);
    assert!(!target.exists());
    let input = d.join("in.csv");
    std::fs::write(&input, sensors()).unwrap();
    for (flag, what) in [
        ("--vehicle", "vehicle file"),
        ("--tuning", "tuning file"),
        ("--schedule", "schedule file"),
    ] {
        let out = cli()
            .args(["estimate", "--input"])
            .arg(&input)
            .args(["--output"])
            .arg(&target)
            .args([flag, "/no/such.toml"])
            .output()
            .unwrap();
        assert_refused(&out, &[&format!("cannot read {what} /no/such.toml")]);
        assert!(!target.exists());
    }
}

#[test]
fn stdin_garbage_is_named_as_standard_input() {
    let mut child = cli()
        .args(["estimate", "--input", "-", "--output", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let feeder = std::thread::spawn(move || {
        let _ = stdin.write_all(b"hello,world\n1,2\n");
    });
    let out = child.wait_with_output().unwrap();
    feeder.join().unwrap();
    assert_refused(&out, &["standard input: missing column 'time_s'"]);
    assert!(
        out.stdout.is_empty(),
        "no header written before the refusal"
    );
}

/// The bundled Mk3 vehicle file with `edit` applied to its lines.
fn mk3_with(edit: impl Fn(&str) -> Option<String>) -> String {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/vehicles/mk3.toml"),
    )
    .unwrap();
    text.lines()
        .map(|l| edit(l).unwrap_or_else(|| l.to_string()) + "\n")
        .collect()
}

/// Runs `args` + `flag FILE` with FILE holding `toml`, an output target in the folder, and
/// checks the refusal names the file and the needles.
fn toml_refused(case: &str, cmd: &[&str], flag: &str, toml: &str, needles: &[&str]) {
    let d = scratch(case);
    let f = d.join("in.toml");
    std::fs::write(&f, toml).unwrap();
    let input = d.join("sensors.csv");
    std::fs::write(&input, sensors()).unwrap();
    let target = d.join("out.csv");
    let args: Vec<String> = cmd
        .iter()
        .map(|a| {
            if *a == "SENSORS" {
                input.display().to_string()
            } else {
                a.to_string()
            }
        })
        .collect();
    let out = cli()
        .args(&args)
        .arg(flag)
        .arg(&f)
        .arg("--output")
        .arg(&target)
        .output()
        .unwrap();
    let mut all = vec![f.to_str().unwrap()];
    all.extend_from_slice(needles);
    assert_refused(&out, &all);
    assert!(!target.exists(), "output written for {case}");
}

const SIM: &[&str] = &["simulate", "--duration", "0.2", "-q"];
const EST: &[&str] = &["estimate", "-q", "--input", "SENSORS"];

#[test]
fn unknown_keys_are_rejected_and_named() {
    let v = mk3_with(|l| (l == "[mass]").then(|| "[mass]\nbody_mass_kg = 1.0".to_string()));
    toml_refused(
        "uk-vehicle",
        SIM,
        "--vehicle",
        &v,
        &["body_mass_kg", "line 28"],
    );
    toml_refused(
        "uk-scenario",
        &["simulate", "-q"],
        "--scenario",
        "durration_s = 2.0\n",
        &["durration_s"],
    );
    toml_refused(
        "uk-tuning",
        EST,
        "--tuning",
        "[sensors]\naccel_noise = 0.02\n",
        &["accel_noise"],
    );
    toml_refused(
        "uk-conditions",
        SIM,
        "--conditions-file",
        "[conditions.damp]\nk_a = 0.6\nk_s = 0.2\nmu_0 = 0.4\nlimit_friction_ratio = 0.4\nfriction_decay_s_per_m = 0.4\nmu_inf = 0.1\n",
        &["mu_inf"],
    );
    toml_refused(
        "uk-schedule",
        EST,
        "--schedule",
        "[[point]]\nspeed_mps = 30.0\ncorrelation_time_s = 0.05\nforce_rms_n = [300.0, 1200.0, 300.0, 1200.0]\ntorque_rms_nm = [1000.0, 1000.0, 1000.0, 1000.0]\ngain = 2.0\n",
        &["gain"],
    );
}

#[test]
fn out_of_range_parameters_name_the_range() {
    // Vehicle: a wheel radius in mm.
    let v = mk3_with(|l| {
        l.starts_with("rolling_radius_m")
            .then(|| "rolling_radius_m = 457.0".to_string())
    });
    toml_refused(
        "range-vehicle",
        SIM,
        "--vehicle",
        &v,
        &["geometry.rolling_radius_m = 457", "accepted range"],
    );
    toml_refused(
        "range-scenario",
        &["simulate", "-q"],
        "--scenario",
        "duration_s = 1e6\n[speed]\nconstant_mps = 30.0\n",
        &["duration_s", "accepted range"],
    );
    toml_refused(
        "range-scenario-speed",
        &["simulate", "-q"],
        "--scenario",
        "duration_s = 1.0\n[speed]\nconstant_mps = 108.0\n",
        &["speed.constant_mps = 108", "accepted range"],
    );
    toml_refused(
        "range-tuning",
        EST,
        "--tuning",
        "[force_model]\ncorrelation_time_s = 50.0\n",
        &["correlation_time_s"],
    );
    toml_refused(
        "range-conditions",
        SIM,
        "--conditions-file",
        "[conditions.damp]\nk_a = 0.6\nk_s = 0.2\nmu_0 = 40.0\nlimit_friction_ratio = 0.4\nfriction_decay_s_per_m = 0.4\n",
        &["mu_0"],
    );
    toml_refused(
        "range-schedule",
        EST,
        "--schedule",
        "[[point]]\nspeed_mps = 300.0\ncorrelation_time_s = 0.05\nforce_rms_n = [300.0, 1200.0, 300.0, 1200.0]\ntorque_rms_nm = [1000.0, 1000.0, 1000.0, 1000.0]\n",
        &["speed_mps"],
    );
    toml_refused(
        "toml-syntax",
        SIM,
        "--vehicle",
        "[geometry\nrolling_radius_m = 0.45\n",
        &["line 1"],
    );
    // Command-line values: clap names the flag and the accepted range.
    for (args, needles) in [
        (
            &["estimate", "--lag", "20"][..],
            &["--lag", "20", "0", "10"][..],
        ),
        (&["estimate", "--settle=-1"], &["--settle", "[0, 600]"]),
        (&["simulate", "--speed", "500"], &["--speed", "500", "100"]),
        (&["simulate", "--sample-rate", "nan"], &["--sample-rate"]),
        (&["simulate", "--duration", "0"], &["--duration"]),
        (
            &["simulate", "--patch", "10:5:wet", "-q"],
            &["adhesion patch 1 ends at 5 m"],
        ),
        (&["simulate", "--condition", "icy", "-q"], &["icy"]),
        (&["estimate", "--no-such-flag"], &["--no-such-flag"]),
    ] {
        let out = cli().args(args).stdin(Stdio::null()).output().unwrap();
        assert_refused(&out, needles);
    }
}

/// Writes an irregularity CSV and runs a short simulation on it.
fn irregularity_refused(case: &str, csv: &str, needles: &[&str]) {
    let d = scratch(case);
    let f = d.join("track.csv");
    std::fs::write(&f, csv).unwrap();
    let target = d.join("out.csv");
    let out = cli()
        .args(SIM)
        .arg("--irregularity-file")
        .arg(&f)
        .arg("--output")
        .arg(&target)
        .output()
        .unwrap();
    let mut all = vec![f.to_str().unwrap()];
    all.extend_from_slice(needles);
    assert_refused(&out, &all);
    assert!(!target.exists());
}

fn track(n: usize, dx: f64, scale_y: f64) -> String {
    let mut s = String::from("distance_m,alignment_m\n");
    for k in 0..n {
        let x = k as f64 * dx - 200.0;
        s.push_str(&format!("{x},{}\n", scale_y * 1e-3 * (0.05 * x).sin()));
    }
    s
}

#[test]
fn measured_irregularity_bad_input() {
    irregularity_refused("irr-empty", "", &["empty file"]);
    irregularity_refused("irr-header", "distance_m,alignment_m\n", &["no data rows"]);
    irregularity_refused("irr-few", &track(3, 0.25, 1.0), &["at least 4 points"]);
    irregularity_refused(
        "irr-mm",
        &track(4000, 0.25, 1000.0),
        &["exceeds 0.1 m", "not mm"],
    );
    irregularity_refused(
        "irr-km",
        "distance_m,alignment_m\n-0.2,0\n0.0,0.001\n0.2,0\n0.4,0.001\n0.6,0\n",
        &["a column in km"],
    );
    irregularity_refused(
        "irr-span",
        "distance_m,alignment_m\n0,0\n0.001,0\n0.002,0\n1e9,0\n",
        &["more than 20000000 grid points"],
    );
    let back = track(4000, 0.25, 1.0).replacen("\n-199.75,", "\n-300,", 1);
    irregularity_refused("irr-backwards", &back, &["must increase strictly"]);
    irregularity_refused(
        "irr-nan",
        &track(4000, 0.25, 1.0).replacen("\n-199.75,", "\nnan,", 1),
        &["not finite"],
    );
    irregularity_refused(
        "irr-column",
        &track(4000, 0.25, 1.0).replacen("alignment_m", "alignment_mm", 1),
        &["missing column 'alignment_m'"],
    );
}

/// A folder no one may write to. Root ignores permission bits, so as root a sysfs folder
/// stands in (writes there fail with "permission denied" for root too).
fn unwritable_folder() -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let d = scratch("read-only");
    std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o555)).unwrap();
    let probe = d.join("probe");
    if std::fs::write(&probe, "x").is_ok() {
        let _ = std::fs::remove_file(&probe);
        PathBuf::from("/sys")
    } else {
        d
    }
}

#[test]
fn unwritable_outputs_are_named() {
    let d = scratch("outputs");
    let input = d.join("in.csv");
    std::fs::write(&input, sensors()).unwrap();
    let ro = unwritable_folder();
    let target = ro.join("est.csv");
    // Every command that writes a file, into a folder it may not write.
    let runs: Vec<Vec<String>> = vec![
        vec![
            "estimate".into(),
            "-q".into(),
            "--input".into(),
            input.display().to_string(),
            "--output".into(),
        ],
        vec![
            "simulate".into(),
            "--duration".into(),
            "0.2".into(),
            "-q".into(),
            "--output".into(),
        ],
        vec!["creep-curve".into(), "--output".into()],
        vec![
            "analyze".into(),
            "psd".into(),
            "--input".into(),
            input.display().to_string(),
            "--column".into(),
            "ws1_acc_lat_mps2".into(),
            "--segment".into(),
            "0.5".into(),
            "--output".into(),
        ],
    ];
    for args in &runs {
        let out = cli().args(args).arg(&target).output().unwrap();
        assert_refused(&out, &[&format!("cannot write {}", target.display())]);
        assert!(!target.exists());
    }
    // Sidecar and --r2-output files too.
    let r2 = ro.join("r2.csv");
    let est = d.join("est.csv");
    let out = cli()
        .args(["estimate", "-q", "--input"])
        .arg(&input)
        .arg("--output")
        .arg(&est)
        .arg("--r2-output")
        .arg(&r2)
        .output()
        .unwrap();
    assert_refused(&out, &[&format!("cannot write {}", r2.display())]);
    // A folder that does not exist, and a target that is a folder.
    let out = cli()
        .args(["creep-curve", "--output"])
        .arg(d.join("no/such/dir/c.csv"))
        .output()
        .unwrap();
    assert_refused(&out, &["does not exist"]);
    let out = cli()
        .args(["creep-curve", "--output"])
        .arg(&d)
        .output()
        .unwrap();
    assert_refused(&out, &[&format!("cannot write {}", d.display()), "folder"]);
}

#[test]
fn disk_full_is_reported_with_the_destination() {
    let d = scratch("disk-full");
    let input = d.join("in.csv");
    std::fs::write(&input, sensors()).unwrap();
    // --output /dev/full: written in place (never renamed over the device), ENOSPC named.
    let out = cli()
        .args(["estimate", "-q", "--input"])
        .arg(&input)
        .args(["--output", "/dev/full"])
        .output()
        .unwrap();
    assert_refused(&out, &["cannot write /dev/full", "No space left"]);
    let meta = std::fs::metadata("/dev/full").unwrap();
    assert!(!meta.is_file(), "/dev/full must still be a device");
    // Standard output on /dev/full.
    for args in [
        vec!["estimate", "-q", "--input", input.to_str().unwrap()],
        vec!["simulate", "--duration", "0.2", "-q"],
        vec!["creep-curve"],
        vec![
            "analyze",
            "psd",
            "--input",
            input.to_str().unwrap(),
            "--column",
            "ws1_acc_lat_mps2",
            "--segment",
            "0.5",
        ],
    ] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = cli().args(&args).stdout(full).output().unwrap();
        assert_refused(&out, &["cannot write standard output", "No space left"]);
    }
}

#[test]
fn writing_to_dev_null_keeps_the_device() {
    let d = scratch("dev-null");
    let input = d.join("in.csv");
    std::fs::write(&input, sensors()).unwrap();
    let out = cli()
        .args(["estimate", "-q", "--input"])
        .arg(&input)
        .args(["--output", "/dev/null"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
    // simulate writes no sidecars next to a device.
    let out = cli()
        .args([
            "simulate",
            "--duration",
            "0.2",
            "-q",
            "--output",
            "/dev/null",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
    assert!(!Path::new("/dev/null.scenario.toml").exists());
    assert!(!Path::new("/dev/null.vehicle.toml").exists());
    let left: Vec<_> = std::fs::read_dir("/dev")
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(".null.tmp-"))
        .collect();
    assert!(left.is_empty());
}

/// Fuzzing found (csv_table, crash-839904d3): a lone carriage return ended a row without
/// advancing the line count, so messages named the wrong line. Now refused.
#[test]
fn regression_lone_carriage_returns_are_refused() {
    let cr = sensors().replace('\n', "\r");
    estimate_refuses(
        "cr-only",
        cr.as_bytes(),
        &[],
        &["carriage return without a line feed"],
    );
    // CRLF stays accepted and gives the same estimates.
    let plain = estimate_stdout(sensors().as_bytes());
    let crlf = estimate_stdout(sensors().replace('\n', "\r\n").as_bytes());
    assert!(crlf.0, "{}", crlf.2);
    assert_eq!(plain.1, crlf.1);
    // Blank lines (LF or CRLF) are skipped alike.
    let blank_lf = estimate_stdout((sensors().to_string() + "\n\n").as_bytes());
    let blank_crlf = estimate_stdout((sensors().replace('\n', "\r\n") + "\r\n\r\n").as_bytes());
    assert!(
        blank_lf.0 && blank_crlf.0,
        "{} / {}",
        blank_lf.2,
        blank_crlf.2
    );
    assert_eq!(blank_lf.1, plain.1);
    assert_eq!(blank_crlf.1, plain.1);
}

#[test]
fn a_symbolic_link_target_is_followed_and_kept() {
    let d = scratch("symlink");
    let input = d.join("in.csv");
    std::fs::write(&input, sensors()).unwrap();
    let real = d.join("real.csv");
    std::fs::write(&real, "earlier\n").unwrap();
    let link = d.join("link.csv");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let out = cli()
        .args(["estimate", "-q", "--input"])
        .arg(&input)
        .arg("--output")
        .arg(&link)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    let text = std::fs::read_to_string(&real).unwrap();
    assert_eq!(text.lines().count(), sensors().lines().count());
}

/// Fuzzing found (csv_table, crash-9f05e90e): with CRLF line ends every row after the
/// header was reported one line early. The line named must be the line in the file.
#[test]
fn regression_crlf_line_numbers_are_exact() {
    let text = with_cell(19, col("ws3_acc_lat_mps2"), "abc").replace('\n', "\r\n");
    estimate_refuses(
        "crlf-line",
        text.as_bytes(),
        &[],
        &["line 21, column 'ws3_acc_lat_mps2': 'abc' is not a number"],
    );
}

/// CPU time (user + system, clock ticks) of a process, from /proc/<pid>/stat.
fn cpu_ticks(pid: u32) -> u64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    let rest = &stat[stat.rfind(')').unwrap() + 2..];
    let f: Vec<&str> = rest.split(' ').collect();
    // Fields 14 and 15 of stat (utime, stime) are 12 and 13 after the command name.
    f[11].parse::<u64>().unwrap() + f[12].parse::<u64>().unwrap()
}

#[test]
fn stalled_stdin_does_not_busy_loop() {
    let mut child = cli()
        .args(["estimate", "-q", "--input", "-", "--output", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let text = sensors().to_string();
    let (head, tail) = text.split_at(text.match_indices('\n').nth(20).unwrap().0 + 1);
    let (head, tail) = (head.to_string(), tail.to_string());
    let pid = child.id();
    let feeder = std::thread::spawn(move || {
        stdin.write_all(head.as_bytes()).unwrap();
        stdin.flush().unwrap();
        // Let the process start up (building the gains takes ≈ 0.5 s of CPU, more on a
        // loaded machine) and block on the pipe: wait until its CPU time has not moved
        // for 300 ms (at most 20 s), then measure a 1-s stall.
        let mut before = cpu_ticks(pid);
        for _ in 0..67 {
            std::thread::sleep(std::time::Duration::from_millis(300));
            let now = cpu_ticks(pid);
            if now == before {
                break;
            }
            before = now;
        }
        std::thread::sleep(std::time::Duration::from_secs(1));
        let stalled = cpu_ticks(pid) - before;
        stdin.write_all(tail.as_bytes()).unwrap();
        stalled
    });
    let out = child.wait_with_output().unwrap();
    let stalled = feeder.join().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).lines().count(),
        sensors().lines().count()
    );
    // 100 ticks per second: a busy loop would use ~100; a blocked read uses 0. Two ticks
    // allow for a stray wake-up on a loaded machine.
    assert!(stalled <= 2, "{stalled} ticks of CPU during a 1-s stall");
}

/// A reader that goes away (`| head -1`): the command ends quietly with success.
fn quiet_on_broken_pipe(args: &[&str], input: Option<&Path>) {
    let mut cmd = cli();
    cmd.args(args);
    if let Some(p) = input {
        cmd.arg("--input").arg(p);
    }
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let mut first = [0u8; 16];
    std::io::Read::read_exact(&mut stdout, &mut first).unwrap();
    drop(stdout);
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert!(out.status.success(), "{args:?}: {err}");
    assert!(err.is_empty(), "{args:?}: not quiet: {err}");
}

#[test]
fn broken_pipe_on_stdout_ends_quietly() {
    let d = scratch("broken-pipe");
    let input = d.join("in.csv");
    // A long enough input that the output overflows the pipe buffer.
    let long = cli()
        .args(["simulate", "--duration", "20", "-q", "--output"])
        .arg(&input)
        .output()
        .unwrap();
    assert!(long.status.success(), "{}", stderr(&long));
    quiet_on_broken_pipe(&["simulate", "--duration", "20", "-q"], None);
    quiet_on_broken_pipe(&["estimate", "-q"], Some(&input));
    quiet_on_broken_pipe(
        &[
            "analyze",
            "psd",
            "--column",
            "ws1_acc_lat_mps2",
            "--segment",
            "0.5",
            "-q",
        ],
        Some(&input),
    );
    quiet_on_broken_pipe(&["creep-curve", "--points", "100000"], None);
}

/// A negative value for a range-checked flag names the flag and the range (not clap's
/// "unexpected argument").
#[test]
fn negative_settle_names_the_flag_and_range() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
        .args(["estimate", "--settle", "-1", "--input", "/dev/null"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--settle") && err.contains("[0, 600]"),
        "{err}"
    );
}

/// A sweep whose summary cannot be written says which file.
#[test]
fn sweep_write_error_names_the_path() {
    if !std::path::Path::new("/dev/full").exists() {
        return;
    }
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
        .args([
            "sweep",
            "--conditions",
            "dry",
            "--speeds",
            "30",
            "--seeds",
            "1",
            "--irregularity-scales",
            "1",
            "--duration",
            "3",
            "--quiet",
            "--output",
            "/dev/full",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("/dev/full") && !err.contains("panicked"),
        "{err}"
    );
}
