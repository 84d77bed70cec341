//! Measured data in (issue #15): a logger's file — other column names and units, a
//! flipped axis, timestamp jitter, dropped rows, a sensor that dies — read through a
//! sensor map gives the classification of the clean file; absent sensors; resampling of
//! non-uniform data; the refusals of the new inputs.
//!
//! The "recorded run" is the main job (160 s, every class, seed 1), simulated once per
//! test process; the logger file is written from it here (seeded), so the test needs no
//! other tool.
#![allow(clippy::unwrap_used)]

use adhesion::sensor_map::SENSOR_KEYS as ALL_KEYS;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
}

fn run(args: &[&str]) -> Output {
    cli().args(args).output().unwrap()
}

fn ok(args: &[&str]) -> String {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stderr).to_string()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

/// The main job's sensor CSV, simulated once.
fn recorded() -> &'static Path {
    static SIM: OnceLock<PathBuf> = OnceLock::new();
    SIM.get_or_init(|| {
        let p = Path::new(env!("CARGO_TARGET_TMPDIR")).join("measured_main_job.csv");
        let scenario = repo("fixtures/scenarios/main-job.toml");
        ok(&[
            "simulate",
            "--scenario",
            s(&scenario),
            "-q",
            "--output",
            s(&p),
        ]);
        p
    })
}

/// The recorded run's classification through the toolkit's own layout, once.
fn clean_adhesion() -> &'static Path {
    static OUT: OnceLock<PathBuf> = OnceLock::new();
    OUT.get_or_init(|| {
        let p = Path::new(env!("CARGO_TARGET_TMPDIR")).join("measured_main_job.adhesion.csv");
        ok(&[
            "classify",
            "--input",
            s(recorded()),
            "-q",
            "--output",
            s(&p),
        ]);
        p
    })
}

/// A CSV as header and rows of cells.
fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap()
}

/// splitmix64: a seeded uniform in [0, 1) (no dependency for a test's randomness).
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The logger's columns: (toolkit column, logger column, factor, sign).
const G: f64 = 9.806_65;
fn logger_columns() -> Vec<(String, String, f64)> {
    let deg = 180.0 / std::f64::consts::PI;
    let mut v = Vec::new();
    for i in 1..=4 {
        let sign = if i == 2 { -1.0 } else { 1.0 };
        v.push((format!("ws{i}_acc_lat_mps2"), format!("AY_WS{i}"), sign / G));
    }
    for i in 1..=4 {
        v.push((format!("ws{i}_yaw_rate_radps"), format!("GZ_WS{i}"), deg));
    }
    for (site, name) in [("bogie1", "B1"), ("bogie2", "B2"), ("body", "BODY")] {
        v.push((
            format!("{site}_acc_lat_mps2"),
            format!("AY_{name}"),
            1.0 / G,
        ));
    }
    for (site, name) in [("bogie1", "B1"), ("bogie2", "B2"), ("body", "BODY")] {
        v.push((format!("{site}_yaw_rate_radps"), format!("GZ_{name}"), deg));
    }
    v
}

/// What the logger file gets wrong.
struct Faults {
    /// Timestamp jitter, uniform in ± this fraction of the interval.
    jitter: f64,
    /// Probability of a dropped row.
    drop: f64,
    /// A sensor (toolkit column) stuck at its value from this time on.
    stuck: Option<(&'static str, f64)>,
}

/// Writes the recorded run as the logger would: time in ms, speed in km/h, distance in
/// km, accelerations in g (wheelset 2's axis flipped), yaw rates in deg/s, with the
/// faults; returns the path.
fn write_logger(dir: &Path, name: &str, f: &Faults, seed: u64) -> PathBuf {
    let (h, rows) = read_csv(recorded());
    let cols = logger_columns();
    let idx: Vec<usize> = cols.iter().map(|(c, _, _)| col(&h, c)).collect();
    let (it, iv, id) = (
        col(&h, "time_s"),
        col(&h, "speed_mps"),
        col(&h, "distance_m"),
    );
    let stuck = f
        .stuck
        .map(|(c, t)| (cols.iter().position(|x| x.0 == c).unwrap(), t));
    let dt = 0.005;
    let mut rng = Rng(seed);
    let mut out = String::from("t_ms,v_kmh,odo_km,status");
    for (_, l, _) in &cols {
        out.push(',');
        out.push_str(l);
    }
    out.push('\n');
    let mut held = f64::NAN;
    for (k, r) in rows.iter().enumerate() {
        let u = rng.uniform();
        let jitter = (2.0 * rng.uniform() - 1.0) * f.jitter * dt;
        if k > 2 && u < f.drop {
            continue;
        }
        let t: f64 = r[it].parse().unwrap();
        let v: f64 = r[iv].parse().unwrap();
        let d: f64 = r[id].parse().unwrap();
        out.push_str(&format!(
            "{:.4},{},{},OK",
            (t + jitter) * 1e3,
            v * 3.6,
            d / 1e3
        ));
        for (j, ((_, _, factor), &i)) in cols.iter().zip(&idx).enumerate() {
            let mut x: f64 = r[i].parse::<f64>().unwrap() * factor;
            if let Some((js, ts)) = stuck
                && js == j
                && t >= ts
            {
                if held.is_nan() {
                    held = x;
                }
                x = held;
            }
            out.push_str(&format!(",{x}"));
        }
        out.push('\n');
    }
    let p = dir.join(name);
    std::fs::write(&p, out).unwrap();
    p
}

/// Share of the adhesion CSV's rows after 10 s whose condition is the truth of the
/// leading wheelset at the nearest sample of the recorded run.
fn accuracy(adhesion: &Path) -> f64 {
    let (th, trows) = read_csv(recorded());
    let truth = col(&th, "ws1_adhesion_true");
    let (ah, arows) = read_csv(adhesion);
    let (at, ac) = (col(&ah, "time_s"), col(&ah, "condition"));
    let (mut n, mut right) = (0u64, 0u64);
    for r in &arows {
        let t: f64 = r[at].parse().unwrap();
        if t < 10.0 {
            continue;
        }
        let k = (t / 0.005).round() as usize;
        n += 1;
        right += u64::from(trows[k][truth] == r[ac]);
    }
    assert!(n > 20_000, "{n} rows scored");
    right as f64 / n as f64
}

#[test]
fn a_logger_file_classifies_like_the_clean_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let clean = clean_adhesion();
    let logger = write_logger(
        d,
        "logger.csv",
        &Faults {
            jitter: 0.03,
            drop: 0.01,
            stuck: Some(("bogie1_yaw_rate_radps", 60.0)),
        },
        15,
    );
    let out = d.join("logger.adhesion.csv");
    let map = repo("fixtures/sensor-maps/logger.toml");
    let err = ok(&[
        "classify",
        "--input",
        s(&logger),
        "--sensor-map",
        s(&map),
        "--output",
        s(&out),
    ]);
    // The dead sensor is found and named (its own column), within the stuck test's
    // window (1 s) after it stuck at 60 s; the filled rows are reported.
    assert!(
        err.contains("warning:") && err.contains("sensor 'GZ_B1' stuck at"),
        "{err}"
    );
    assert!(err.contains("missing samples filled with NaN"), "{err}");
    let (a_clean, a_logger) = (accuracy(clean), accuracy(&out));
    eprintln!("accuracy clean {a_clean:.4}, logger {a_logger:.4}");
    assert!(
        (a_clean - a_logger).abs() <= 0.01,
        "clean {a_clean:.4} vs logger {a_logger:.4}: more than 1 point apart"
    );
    // Every sample of the run is there (dropped rows filled): 160 s at 200 Hz.
    let (_, rows) = read_csv(&out);
    assert_eq!(rows.len(), 32_000);
}

/// The recorded run with only the columns `keep` (by toolkit name) and every row for
/// which `row(k)` is true.
fn subset(dir: &Path, name: &str, keep: &[String], row: impl Fn(usize) -> bool) -> PathBuf {
    let (h, rows) = read_csv(recorded());
    let idx: Vec<usize> = keep.iter().map(|c| col(&h, c)).collect();
    let mut out = keep.join(",");
    out.push('\n');
    for (k, r) in rows.iter().enumerate() {
        if !row(k) {
            continue;
        }
        let cells: Vec<&str> = idx.iter().map(|&i| r[i].as_str()).collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    let p = dir.join(name);
    std::fs::write(&p, out).unwrap();
    p
}

fn toolkit_columns() -> Vec<String> {
    let mut c: Vec<String> = ["time_s", "distance_m", "speed_mps"]
        .map(String::from)
        .into();
    for (t, _, _) in logger_columns() {
        c.push(t);
    }
    c
}

/// A map of the toolkit's own column names for the sensors `keys`.
fn identity_map(keys: &[&str]) -> String {
    let mut m = String::from(
        "[time]\ncolumn = \"time_s\"\n[speed]\ncolumn = \"speed_mps\"\n[distance]\ncolumn = \"distance_m\"\n[sensors]\n",
    );
    for k in keys {
        let unit = if k.ends_with("acc_lat") {
            "mps2"
        } else {
            "radps"
        };
        m.push_str(&format!("{k} = {{ column = \"{k}_{unit}\" }}\n"));
    }
    m
}

/// A map of the toolkit's own column names for the sensors `keep` accepts.
fn identity_map_where(keep: impl Fn(&str) -> bool) -> String {
    identity_map(
        &ALL_KEYS
            .iter()
            .copied()
            .filter(|k| keep(k))
            .collect::<Vec<_>>(),
    )
}

/// `classify` of the recorded run through `map` into `out`: (success, stderr).
fn classify_mapped(map: &Path, out: &Path) -> (bool, String) {
    let o = run(&[
        "classify",
        "--input",
        s(recorded()),
        "--sensor-map",
        s(map),
        "--output",
        s(out),
    ]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!err.contains("panicked"), "{err}");
    (o.status.success(), err)
}

#[test]
fn absent_sensors_run_on_the_layout_present_and_say_so() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let map = d.join("no-body.toml");
    std::fs::write(&map, identity_map(&ALL_KEYS[..12])).unwrap();
    let out = d.join("no-body.adhesion.csv");
    let (done, err) = classify_mapped(&map, &out);
    assert!(done, "{err}");
    assert!(
        err.contains(
            "sensors absent (not in the input or the sensor map): body_acc_lat, body_yaw_rate"
        ),
        "{err}"
    );
    let clean = clean_adhesion();
    let (a, b) = (accuracy(clean), accuracy(&out));
    eprintln!("accuracy full {a:.4}, without body sensors {b:.4}");
    // The bar of the logger acceptance (1 point): measured 0.03 point apart.
    assert!((a - b).abs() <= 0.01, "{a} vs {b}");

    // One wheelset gyro absent: the indicator sums run over the other three.
    std::fs::write(&map, identity_map_where(|k| k != "ws3_yaw_rate")).unwrap();
    let (done, err) = classify_mapped(&map, &out);
    assert!(done, "{err}");
    assert!(
        err.contains("sensors absent (not in the input or the sensor map): ws3_yaw_rate"),
        "{err}"
    );

    // Accelerometers only: the estimator's observability check refuses, naming what is
    // missing; no output is written.
    std::fs::write(&map, identity_map_where(|k| k.ends_with("acc_lat"))).unwrap();
    let gone = d.join("accs.adhesion.csv");
    let (done, err) = classify_mapped(&map, &gone);
    assert!(!done, "{err}");
    assert!(
        err.contains("the creep forces cannot be estimated without ws1_yaw_rate")
            && err.contains("not detectable"),
        "{err}"
    );
    assert!(!gone.exists());

    // No wheelset gyro: the estimator can still run (estimate), the classification
    // cannot (measured 54 % on the held-out grid): refused with the reason.
    std::fs::write(
        &map,
        identity_map_where(|k| !(k.starts_with("ws") && k.ends_with("yaw_rate"))),
    )
    .unwrap();
    let (done, err) = classify_mapped(&map, &gone);
    assert!(
        !done && err.contains("no wheelset yaw-rate gyro is present"),
        "{err}"
    );
    assert!(!gone.exists());
}

#[test]
fn bad_sensor_maps_are_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("x.adhesion.csv");
    let try_map = |text: &str| {
        let map = d.join("m.toml");
        std::fs::write(&map, text).unwrap();
        let (done, err) = classify_mapped(&map, &out);
        assert!(!done, "{err}");
        assert!(!out.exists(), "output written after: {err}");
        err
    };
    let base = identity_map(&ALL_KEYS);
    let e = try_map(&base.replace("body_yaw_rate =", "body_roll_rate ="));
    assert!(
        e.contains("sensors.body_roll_rate: unknown sensor") && e.contains("ws1_acc_lat,"),
        "{e}"
    );
    let e = try_map(&base.replace(
        "ws1_acc_lat = { column = \"ws1_acc_lat_mps2\" }",
        "ws1_acc_lat = { column = \"ws1_acc_lat_mps2\", unit = \"furlong/s^2\" }",
    ));
    assert!(
        e.contains("sensors.ws1_acc_lat.unit = \"furlong/s^2\"") && e.contains("accepted: m/s^2"),
        "{e}"
    );
    let e = try_map(&base.replace("\"ws2_yaw_rate_radps\"", "\"GZ2\""));
    assert!(
        e.contains("maps ws2_yaw_rate to column 'GZ2', which the file does not have")
            && e.contains("columns present: time_s"),
        "{e}"
    );
    // A missing map file is named.
    let (done, e) = classify_mapped(&d.join("none.toml"), &out);
    assert!(!done, "{e}");
    assert!(e.contains("none.toml"), "{e}");
}

#[test]
fn a_long_gap_restarts_the_filter_and_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 2 s without rows at 50 s (longer than --max-fill 0.5 s).
    let p = subset(d, "gap.csv", &toolkit_columns(), |k| {
        !(10_000..10_400).contains(&k)
    });
    let out = d.join("gap.adhesion.csv");
    let err = ok(&["classify", "--input", s(&p), "--output", s(&out)]);
    assert!(
        err.contains("0 missing samples filled with NaN, 1 filter restart(s) after long gaps"),
        "{err}"
    );
    let (_, rows) = read_csv(&out);
    assert_eq!(rows.len(), 32_000 - 400);
    // With --max-fill 3 the same gap is filled instead.
    let err = ok(&[
        "classify",
        "--input",
        s(&p),
        "--max-fill",
        "3",
        "--output",
        s(&out),
    ]);
    assert!(
        err.contains("400 missing samples filled with NaN, 0 filter restart(s)"),
        "{err}"
    );
}

#[test]
fn non_uniform_data_are_resampled() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Every third row missing: steps of 5 and 10 ms, 133 Hz on average.
    let p = subset(d, "uneven.csv", &toolkit_columns(), |k| k % 3 != 2);
    let out = d.join("uneven.adhesion.csv");
    let err = ok(&[
        "classify",
        "--input",
        s(&p),
        "--resample",
        "200",
        "--output",
        s(&out),
    ]);
    assert!(!err.contains("filled"), "{err}");
    let clean = clean_adhesion();
    let (a, b) = (accuracy(clean), accuracy(&out));
    eprintln!("accuracy 200 Hz {a:.4}, every third row missing and resampled {b:.4}");
    // The same 1-point bar: measured 0.03 point apart (linear interpolation of a 5 ms
    // hole loses little below the 20 Hz the chain uses).
    assert!((a - b).abs() <= 0.01, "{a} vs {b}");
}
