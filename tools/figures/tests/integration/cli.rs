//! The `figures` binary: exit codes, messages on stderr, and both subcommands.
#![allow(clippy::unwrap_used)]

use std::path::Path;
use std::process::{Command, Output};

fn figures(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_figures"))
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn render_writes_both_files_and_lists_them() {
    let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/sample.toml");
    let dir = tempfile::tempdir().unwrap();
    let o = figures(&[
        "render",
        spec.to_str().unwrap(),
        "--output-dir",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("sample.svg") && stdout.contains("sample.png"));
    assert!(dir.path().join("sample.svg").is_file() && dir.path().join("sample.png").is_file());
}

#[test]
fn quick_plots_several_columns_with_groups() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("d.csv");
    std::fs::write(
        &csv,
        "t_s,a_n,b_n,cond\n0,1,2,dry\n1,2,3,dry\n2,3,1,wet\n3,1,0,wet\n",
    )
    .unwrap();
    let out = dir.path().join("q/quick");
    let o = figures(&[
        "quick",
        "--input",
        csv.to_str().unwrap(),
        "--x",
        "t_s",
        "--y",
        "a_n,b_n",
        "--group-by",
        "cond",
        "--output",
        out.to_str().unwrap(),
        "--title",
        "Quick look",
        "--width-px",
        "400",
        "--height-px",
        "300",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(dir.path().join("q/quick.svg")).unwrap();
    for label in ["Quick look", "a_n (dry)", "b_n (wet)"] {
        assert!(svg.contains(label), "SVG lacks `{label}`");
    }
}

#[test]
fn errors_exit_non_zero_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("d.csv");
    std::fs::write(&csv, "t_s,a_n\n0,1\n1,x\n").unwrap();
    let out = dir.path().join("o");
    let o = figures(&[
        "quick",
        "--input",
        csv.to_str().unwrap(),
        "--x",
        "t_s",
        "--y",
        "a_n",
        "--output",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("line 3, column `a_n`: `x` is not a number"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("o.svg").exists(), "no output on error");

    let o = figures(&[
        "quick",
        "--input",
        csv.to_str().unwrap(),
        "--x",
        "t_s",
        "--y",
        "b_n",
        "--output",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("no column `b_n`; the columns are: t_s, a_n"),
        "{}",
        stderr(&o)
    );

    let spec = dir.path().join("bad.toml");
    std::fs::write(&spec, "output = \"o\"\nwidht_px = 3\n").unwrap();
    let o = figures(&["render", spec.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("bad.toml") && e.contains("unknown field `widht_px`") && e.contains("line 2"),
        "{e}"
    );
    // The cause is printed once, not repeated by the error chain.
    assert_eq!(e.matches("unknown field").count(), 1, "{e}");

    let o = figures(&["render"]);
    assert_eq!(o.status.code(), Some(2), "usage error");
}
