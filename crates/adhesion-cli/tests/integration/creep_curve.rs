//! End-to-end checks of `adhesion-cli creep-curve`.
#![allow(clippy::unwrap_used)]

use std::process::Command;

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
}

fn parse(stdout: &[u8]) -> (Vec<String>, Vec<Vec<String>>) {
    let text = String::from_utf8(stdout.to_vec()).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

#[test]
fn default_curves_have_documented_columns_and_physics() {
    let out = cli()
        .args([
            "creep-curve",
            "--points",
            "101",
            "--semi-axes",
            "6e-3,4.5e-3",
            "--normal-load",
            "80000",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (header, rows) = parse(&out.stdout);
    for col in [
        "condition",
        "creepage",
        "force_coefficient",
        "force_n",
        "force_longitudinal_n",
        "force_lateral_n",
        "speed_mps",
    ] {
        assert!(header.iter().any(|h| h == col), "missing {col}");
    }
    assert_eq!(rows.len(), 4 * 101);
    let idx = |c: &str| header.iter().position(|h| h == c).unwrap();
    let (ic, is, ifc) = (idx("condition"), idx("creepage"), idx("force_coefficient"));
    // Peak force coefficient by condition is ordered dry > wet > low > very-low, and stays
    // below μ0 of each (Polach's force never exceeds μ·Q).
    let mut peaks = Vec::new();
    for (name, mu0) in [
        ("dry", 0.55),
        ("wet", 0.30),
        ("low", 0.10),
        ("very-low", 0.05),
    ] {
        let peak = rows
            .iter()
            .filter(|r| r[ic] == name)
            .map(|r| r[ifc].parse::<f64>().unwrap())
            .fold(0.0, f64::max);
        assert!(peak > 0.0 && peak < mu0, "{name}: {peak}");
        peaks.push(peak);
    }
    assert!(peaks.windows(2).all(|w| w[0] > w[1]));
    // Zero creepage gives zero force.
    assert!(rows.iter().filter(|r| r[is] == "0").all(|r| r[ifc] == "0"));
}

#[test]
fn lateral_direction_and_kalker() {
    let out = cli()
        .args([
            "creep-curve",
            "--condition",
            "wet",
            "--with-kalker",
            "--direction",
            "lateral",
            "--points",
            "3",
            "--creepage-max",
            "1e-6",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let (h, rows) = parse(&out.stdout);
    let i = h.iter().position(|c| c == "force_lateral_n").unwrap();
    let j = h.iter().position(|c| c == "force_longitudinal_n").unwrap();
    // Wet at tiny creepage: 0.2 × Kalker's lateral force (within O(ε²) ≈ 1e-10).
    let wet: f64 = rows[2][i].parse().unwrap();
    let kal: f64 = rows[5][i].parse().unwrap();
    assert!((wet / kal - 0.2).abs() < 1e-6, "{wet} {kal}");
    assert_eq!(rows[2][j], "0");
}

#[test]
fn user_conditions_file() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/adhesion/conditions-example.toml"
    );
    let out = cli()
        .args([
            "creep-curve",
            "--condition",
            "leaf-film,dry",
            "--conditions-file",
            path,
            "--points",
            "2",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (_, rows) = parse(&out.stdout);
    assert_eq!(rows[0][0], "leaf-film");
}

#[test]
fn bad_arguments_fail_clearly_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("curves.csv");
    std::fs::write(&target, "earlier file\n").unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["--condition", "icy"], "icy"),
        (&["--speed", "-3"], "speed"),
        (&["--speed", "nan"], "speed"),
        (&["--normal-load", "0"], "normal-load"),
        (&["--poisson", "0.7"], "poisson"),
        (&["--semi-axes", "1e-3"], "A,B"),
        (&["--points", "1"], "points"),
        (&["--direction", "sideways"], "direction"),
        (&["--wheel-profile-radius", "-0.1"], "convex"),
        (&["--semi-axes", "1e-3,2e-2"], "a/b"),
        (
            &["--conditions-file", "/nonexistent/x.toml"],
            "/nonexistent/x.toml",
        ),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["creep-curve", "--output", target.to_str().unwrap()];
        args.extend_from_slice(extra);
        let out = cli().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{extra:?} should fail");
        assert!(
            err.contains(needle),
            "{extra:?}: message should name {needle}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        // The earlier file is intact and no temporary file is left behind.
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "earlier file\n");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}

#[test]
fn writes_file_atomically() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("c.csv");
    let out = cli()
        .args([
            "creep-curve",
            "--points",
            "4",
            "--output",
            target.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(out.stdout.is_empty());
    let text = std::fs::read_to_string(&target).unwrap();
    assert_eq!(text.lines().count(), 1 + 16);
    let out = cli()
        .args([
            "creep-curve",
            "--output",
            dir.path().join("no/such/dir.csv").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("does not exist"));
}
