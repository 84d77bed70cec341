//! End-to-end checks of `adhesion-cli map` on small hand-made passes: the outputs, the
//! alignment through the sensor files, and bad input (a clear error naming the file, line
//! and field, a non-zero exit, no output file).
#![allow(clippy::unwrap_used)]

use std::fmt::Write as _;
use std::path::Path;
use std::process::{Command, Output};

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
}

const HEADER: &str =
    "time_s,distance_m,speed_mps,condition,confidence,imm_p_dry,imm_p_wet,imm_p_low,imm_p_very-low";

/// A pass every 0.5 m over 600 m at 25 m/s from `t0`, odometer `o + c d`: low (with
/// IMM) over 200–300 m true distance, dry elsewhere.
fn adhesion_csv(t0: f64, o: f64, c: f64) -> String {
    let mut s = format!("{HEADER}\n");
    for i in 0..1200 {
        let d = 0.5 * f64::from(i);
        let low = (200.0..300.0).contains(&d);
        let (cond, imm) = if low {
            ("low", "0,0,1,0")
        } else {
            ("dry", "1,0,0,0")
        };
        let _ = writeln!(s, "{},{},25,{cond},0.9,{imm}", t0 + d / 25.0, o + c * d);
    }
    s
}

/// The matching sensor CSV: a track-fixed signal (sum of sines of 5–50 m wavelength).
fn sensor_csv(t0: f64, o: f64, c: f64) -> String {
    let mut s = String::from("time_s,distance_m,bogie1_acc_lat_mps2\n");
    for i in 0..1200 {
        let d = 0.5 * f64::from(i);
        let v = (d * 0.71).sin()
            + 0.6 * (d * 0.23 + 1.0).sin()
            + 0.4 * (d * 1.13 + 2.0).sin()
            + 0.3 * (d * 0.13).sin();
        let _ = writeln!(s, "{},{},{v}", t0 + d / 25.0, o + c * d);
    }
    s
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

fn run(args: &[&str]) -> Output {
    cli().arg("map").args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn maps_three_aligned_passes_and_writes_every_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let odo = [(0.0, 1.0), (12.5, 1.008), (-7.0, 0.993)];
    let (mut ins, mut sens) = (Vec::new(), Vec::new());
    for (k, (o, c)) in odo.iter().enumerate() {
        let t0 = 1800.0 * k as f64;
        ins.push(write(
            d,
            &format!("p{k}.adhesion.csv"),
            &adhesion_csv(t0, *o, *c),
        ));
        sens.push(write(d, &format!("p{k}.csv"), &sensor_csv(t0, *o, *c)));
    }
    let out = d.join("map.csv");
    let route = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/routes/demo.toml"
    );
    let o = run(&[
        "--input",
        &ins.join(","),
        "--sensors",
        &sens.join(","),
        "--datum",
        "reference",
        "--route",
        route,
        "--output",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report = String::from_utf8(o.stdout).unwrap();
    assert!(report.contains("low-adhesion stretches"), "{report}");
    // Alignment to pass 0: d_ref = (d_k - o_k) / c_k.
    let al = std::fs::read_to_string(d.join("map.alignment.csv")).unwrap();
    for (k, line) in al.lines().skip(1).enumerate() {
        let v: Vec<&str> = line.split(',').collect();
        let (a, s): (f64, f64) = (v[1].parse().unwrap(), v[2].parse().unwrap());
        let (ok, ck) = odo[k];
        assert!((s - 1.0 / ck).abs() < 5e-4, "pass {k}: scale {s}");
        assert!((a + ok / ck).abs() < 0.5, "pass {k}: offset {a}");
    }
    let st = std::fs::read_to_string(d.join("map.stretches.csv")).unwrap();
    let rows: Vec<&str> = st.lines().skip(1).collect();
    assert_eq!(rows.len(), 1, "{st}");
    let v: Vec<&str> = rows[0].split(',').collect();
    let (a, b): (f64, f64) = (v[0].parse().unwrap(), v[1].parse().unwrap());
    // 0.3 s latency at 25 m/s puts evidence 7.5 m back: bins of 10 m.
    assert!(
        (a - 190.0).abs() <= 10.0 && (b - 290.0).abs() <= 10.0,
        "{st}"
    );
    assert_eq!(v[3], "low");
    let map = std::fs::read_to_string(&out).unwrap();
    assert!(map.starts_with(
        "start_m,end_m,p_dry,p_wet,p_low,p_very-low,p_low_adhesion,condition,passes,last_seen_s\n"
    ));
    let geo = std::fs::read_to_string(d.join("map.geojson")).unwrap();
    assert!(geo.starts_with("{\"type\":\"FeatureCollection\""));
}

/// Every bad input: an error naming the file (and line and field), exit 1, no output.
#[test]
fn bad_input_is_refused_without_output() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = write(d, "good.csv", &adhesion_csv(0.0, 0.0, 1.0));
    let sensors = write(d, "good-sensors.csv", &sensor_csv(0.0, 0.0, 1.0));
    let late_sensors = write(d, "late-sensors.csv", &sensor_csv(3600.0, 0.0, 1.0));
    let mut nan = adhesion_csv(0.0, 0.0, 1.0);
    nan = nan.replacen("\n0.04,1,", "\n0.04,nan,", 1);
    let mut back = adhesion_csv(0.0, 0.0, 1.0);
    back = back.replacen("\n0.04,1,", "\n0.04,-3,", 1);
    let cases: Vec<(String, Vec<String>, &str)> = vec![
        (
            write(d, "nocol.csv", "time_s,distance_m,condition\n0,0,dry\n"),
            vec![],
            "nocol.csv: no imm_p_<class> columns",
        ),
        (
            write(
                d,
                "noconf.csv",
                "time_s,distance_m,condition,imm_p_dry\n0,0,dry,1\n",
            ),
            vec![],
            "noconf.csv: missing column 'confidence'",
        ),
        (
            write(d, "nan.csv", &nan),
            vec![],
            "nan.csv: line 4, column 'distance_m': NaN",
        ),
        (
            write(d, "back.csv", &back),
            vec![],
            "back.csv: line 4, column 'distance_m': -3 after 0.5",
        ),
        (write(d, "empty.csv", ""), vec![], "empty.csv: empty file"),
        (
            write(d, "header.csv", &format!("{HEADER}\n")),
            vec![],
            "header.csv: no data rows",
        ),
        (
            good.clone(),
            vec!["--sensors".into(), format!("{sensors},{sensors}")],
            "2 --sensors for 1 --input",
        ),
        (
            good.clone(),
            vec!["--sensors".into(), late_sensors],
            "are not the same pass",
        ),
        (
            good.clone(),
            vec![
                "--route".into(),
                write(
                    d,
                    "short.toml",
                    "name = \"s\"\n[[point]]\ndistance_m = 0.0\nlat_deg = 52.0\nlon_deg = -1.5\n[[point]]\ndistance_m = 100.0\nlat_deg = 52.001\nlon_deg = -1.5\n",
                ),
            ],
            "not this route's map",
        ),
        (
            good.clone(),
            vec!["--prior".into(), "dry=0.5,wet=0.5".into()],
            "no probability for class 'low'",
        ),
    ];
    for (input, extra, want) in cases {
        let out = d.join("out.csv");
        let mut args = vec![
            "--input".to_string(),
            input.clone(),
            "--output".into(),
            out.to_str().unwrap().into(),
        ];
        args.extend(extra);
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = run(&a);
        assert_eq!(o.status.code(), Some(1), "{input}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(want),
            "{input}: {:?} lacks {want:?}",
            stderr(&o)
        );
        for f in [
            "out.csv",
            "out.stretches.csv",
            "out.alignment.csv",
            "out.geojson",
        ] {
            assert!(!d.join(f).exists(), "{input}: {f} written");
        }
    }
    // Passes that do not correlate (another track) are refused, naming both files.
    let other = write(
        d,
        "other-sensors.csv",
        &sensor_csv(0.0, 0.0, 1.0)
            .lines()
            .enumerate()
            .map(|(i, l)| {
                if i == 0 {
                    l.to_string()
                } else {
                    let v: Vec<&str> = l.split(',').collect();
                    let x = (i as f64 * 0.377).sin() * (i as f64 * 0.0123).cos();
                    format!("{},{},{x}", v[0], v[1])
                }
            })
            .collect::<Vec<_>>()
            .join("\n"),
    );
    let out = d.join("out.csv");
    let o = run(&[
        "--input",
        &format!("{good},{good}"),
        "--sensors",
        &format!("{sensors},{other}"),
        "--output",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("do not look like the same track"),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("other-sensors.csv"), "{}", stderr(&o));
    assert!(!out.exists());
}
