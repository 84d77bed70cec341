//! Parquet input and output of `simulate`, `estimate` and `classify` (issue #15): the same
//! numbers as through CSV, bit for bit; a pandas-written file read like its CSV; bad
//! Parquet refused with the file named, no panic, no output left behind.
#![allow(clippy::unwrap_used)]

use adhesion::io::ColumnReader;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
}

fn run(args: &[&str]) -> Output {
    cli().args(args).output().unwrap()
}

fn ok(args: &[&str]) -> Vec<u8> {
    let o = run(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o.stdout
}

/// The error of a command that must fail: no panic, the message returned.
fn fail(args: &[&str]) -> String {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "{args:?} succeeded");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    err
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn reference(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tools/reference/parquet")
        .join(name)
}

/// One 8-s run simulated to a CSV and to a Parquet file (the same seeded run).
fn runs() -> &'static (tempfile::TempDir, PathBuf, PathBuf) {
    static RUNS: OnceLock<(tempfile::TempDir, PathBuf, PathBuf)> = OnceLock::new();
    RUNS.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("run.csv");
        let pq = dir.path().join("run.parquet");
        for p in [&csv, &pq] {
            ok(&["simulate", "--duration", "8", "-q", "--output", s(p)]);
        }
        (dir, csv, pq)
    })
}

/// Every cell of a table as text (a Parquet number as the CSV writer prints it), by
/// column name, and the row count.
fn cells(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = ColumnReader::open(s(path), &[]).unwrap();
    let headers = r.headers().to_vec();
    let mut rows = Vec::new();
    while r.next_row(&mut []).unwrap().is_some() {
        rows.push((0..headers.len()).map(|i| r.text(i).to_string()).collect());
    }
    (headers, rows)
}

#[test]
fn simulate_writes_the_same_table_as_parquet() {
    let (_, csv, pq) = runs();
    let (h1, r1) = cells(csv);
    let (h2, r2) = cells(pq);
    assert_eq!(h1, h2);
    assert_eq!(r1.len(), 1600);
    // Every cell's text, so every number bit for bit (shortest round-trip formatting) and
    // the condition names.
    assert_eq!(r1, r2);
    let bytes = std::fs::read(pq).unwrap();
    assert_eq!(&bytes[..4], b"PAR1");
    assert!(
        bytes.len() < std::fs::metadata(csv).unwrap().len() as usize / 2,
        "Snappy Parquet is smaller than the CSV"
    );
}

#[test]
fn estimate_and_classify_read_parquet_as_they_read_csv() {
    let (dir, csv, pq) = runs();
    // Estimates from the Parquet input: the same bytes as from the CSV.
    let est_csv = ok(&["estimate", "-q", "-i", s(csv)]);
    assert_eq!(est_csv, ok(&["estimate", "-q", "-i", s(pq)]));
    // With the smoother, to a Parquet output: the same numbers.
    let e1 = dir.path().join("e1.csv");
    let e2 = dir.path().join("e2.parquet");
    ok(&["estimate", "-q", "--lag", "0.2", "-i", s(csv), "-o", s(&e1)]);
    ok(&["estimate", "-q", "--lag", "0.2", "-i", s(pq), "-o", s(&e2)]);
    assert_eq!(cells(&e1), cells(&e2));
    // Classification of sensor input, and an estimates input in Parquet.
    let c1 = dir.path().join("c1.csv");
    let c2 = dir.path().join("c2.parquet");
    ok(&["classify", "-q", "-i", s(csv), "-o", s(&c1)]);
    ok(&["classify", "-q", "-i", s(pq), "-o", s(&c2)]);
    let (h, rows) = cells(&c2);
    assert_eq!((h.clone(), rows.clone()), cells(&c1));
    let cond = h.iter().position(|c| c == "condition").unwrap();
    assert!(rows.iter().all(|r| !r[cond].is_empty()));
    let keep = "ws1_acc_lat_mps2,ws2_acc_lat_mps2,ws3_acc_lat_mps2,ws4_acc_lat_mps2,ws1_yaw_rate_radps,ws2_yaw_rate_radps,ws3_yaw_rate_radps,ws4_yaw_rate_radps";
    let k1 = dir.path().join("k1.csv");
    let k2 = dir.path().join("k2.PARQUET");
    ok(&["estimate", "-q", "--keep", keep, "-i", s(csv), "-o", s(&k1)]);
    ok(&["estimate", "-q", "--keep", keep, "-i", s(pq), "-o", s(&k2)]);
    assert_eq!(
        ok(&["classify", "-q", "-i", s(&k1)]),
        ok(&["classify", "-q", "-i", s(&k2)])
    );
}

/// The pandas-written reference file (tools/reference/parquet) and a CSV of the same
/// cells (a null as an empty cell) give the same estimates: nulls are gaps, as empty cells.
#[test]
fn a_pandas_file_is_estimated_as_its_csv() {
    let dir = tempfile::tempdir().unwrap();
    let pandas = reference("pandas_sensors.parquet");
    let (headers, rows) = cells(&pandas);
    let numeric: Vec<usize> = (0..headers.len())
        .filter(|&i| !matches!(headers[i].as_str(), "condition" | "when"))
        .collect();
    let mut text = numeric
        .iter()
        .map(|&i| headers[i].as_str())
        .collect::<Vec<_>>()
        .join(",");
    text.push('\n');
    for r in &rows {
        let line: Vec<&str> = numeric.iter().map(|&i| r[i].as_str()).collect();
        text.push_str(&line.join(","));
        text.push('\n');
    }
    let csv = dir.path().join("pandas.csv");
    std::fs::write(&csv, text).unwrap();
    let from_parquet = run(&["estimate", "-i", s(&pandas)]);
    assert!(from_parquet.status.success());
    assert_eq!(from_parquet.stdout, ok(&["estimate", "-q", "-i", s(&csv)]));
    // The summary counts the reference's six gaps (ws2_yaw_rate_radps nulls).
    let summary = String::from_utf8_lossy(&from_parquet.stderr);
    assert!(
        summary.contains("estimated 300 samples at 200 Hz; 6 rows with gaps"),
        "{summary}"
    );
}

#[test]
fn bad_parquet_is_refused_with_the_file_named_and_nothing_written() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read(reference("pyarrow_sensors.parquet")).unwrap();
    let out = dir.path().join("out.parquet");
    let cut = dir.path().join("cut.parquet");
    std::fs::write(&cut, &good[..good.len() - 100]).unwrap();
    let e = fail(&["estimate", "-i", s(&cut), "-o", s(&out)]);
    assert!(
        e.contains("cut.parquet: the Parquet footer is missing (the file does not end with PAR1): cut off, or still being written"),
        "{e}"
    );
    // A damaged data page (the parquet crate asserts there): an error, no panic message.
    let damaged = dir.path().join("damaged.parquet");
    let mut bad = good.clone();
    bad[31592] ^= 0x5a;
    std::fs::write(&damaged, bad).unwrap();
    let e = fail(&["classify", "-i", s(&damaged), "-o", s(&out)]);
    assert!(
        e.contains("damaged.parquet: from row") && e.contains("the file is corrupt"),
        "{e}"
    );
    // A text column where numbers are wanted.
    let e = fail(&[
        "estimate",
        "-i",
        s(&reference("pandas_sensors.parquet")),
        "--keep",
        "condition",
    ]);
    assert!(
        e.contains("column 'condition' is a Parquet BYTE_ARRAY text column, not numbers"),
        "{e}"
    );
    let e = fail(&["classify", "-i", s(&reference("zstd.parquet"))]);
    assert!(e.contains("compressed with Zstandard"), "{e}");
    assert!(!out.exists());
    // Only the inputs are left: no temporary output file.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

/// A command that fails half-way leaves no Parquet file (and an earlier one intact): the
/// footer is written only on success, before the atomic rename.
#[test]
fn a_failed_run_leaves_no_half_written_parquet() {
    let (_, csv, _) = runs();
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(csv).unwrap();
    // Row 1200 jumps to 999 s (a long gap: the filter restarts there) and the next row
    // goes back in time: refused half-way, at that row.
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[1200].split(',').map(String::from).collect();
    cells[0] = "999".into();
    lines[1200] = cells.join(",");
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, lines.join("\n") + "\n").unwrap();
    let out = dir.path().join("est.parquet");
    std::fs::write(&out, b"earlier").unwrap();
    let e = fail(&["estimate", "-i", s(&bad), "-o", s(&out)]);
    assert!(
        e.contains("line 1202: time_s = 6 is before the previous row's 999 (out of order)"),
        "{e}"
    );
    assert_eq!(std::fs::read(&out).unwrap(), b"earlier");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}
