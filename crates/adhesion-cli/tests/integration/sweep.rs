//! `adhesion-cli sweep` / `merge`: determinism, resume, shards, failures.
#![allow(clippy::unwrap_used)]

use std::path::Path;
use std::process::Command;

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
}

const GRID: &[&str] = &[
    "--conditions",
    "dry,low",
    "--irregularity-scales",
    "0.5,1",
    "--speeds",
    "25,40",
    "--seeds",
    "1..2",
    "--duration",
    "3",
    "--quiet",
];

fn sweep(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["sweep", "--output", out.to_str().unwrap()];
    args.extend_from_slice(GRID);
    args.extend_from_slice(extra);
    cli().args(&args).output().unwrap()
}

/// The summary without the run-time column (the only machine-dependent one).
fn without_time(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let mut c: Vec<&str> = l.split(',').collect();
            c.pop();
            c.join(",")
        })
        .collect()
}

#[test]
fn same_results_for_one_and_two_threads_in_stable_order() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    assert!(sweep(&a, &["--jobs", "1"]).status.success());
    assert!(sweep(&b, &["--jobs", "2"]).status.success());
    let (ra, rb) = (without_time(&a), without_time(&b));
    assert_eq!(ra.len(), 1 + 16);
    assert_eq!(ra, rb);
    // Case order: condition, scale, speed, seed (seed fastest).
    assert!(ra[1].starts_with("0,dry,0.5,25,1,"));
    assert!(ra[2].starts_with("1,dry,0.5,25,2,"));
    assert!(ra[16].starts_with("15,low,1,40,2,"));
}

#[test]
fn resume_after_an_interruption_gives_the_same_csv() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.csv");
    assert!(sweep(&full, &[]).status.success());
    // An interrupted run: the header, 5 complete rows and half of the 6th.
    let text = std::fs::read_to_string(&full).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let cut = format!(
        "{}\n{}\n{}",
        lines[0],
        lines[1..6].join("\n"),
        &lines[6][..lines[6].len() / 2]
    );
    let part = dir.path().join("part.csv");
    std::fs::write(&part, cut).unwrap();
    let out = sweep(&part, &["--resume", "--jobs", "2"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(without_time(&part), without_time(&full));
    // The kept rows were not re-run: their run times are the interrupted run's.
    assert_eq!(
        std::fs::read_to_string(&part).unwrap().lines().nth(3),
        text.lines().nth(3)
    );
    // A different grid is refused on resume.
    let other = sweep(&part, &["--resume", "--seeds", "3..4"]);
    assert!(!other.status.success());
}

#[test]
fn shards_merged_equal_the_full_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.csv");
    assert!(sweep(&full, &[]).status.success());
    let mut shards = Vec::new();
    for k in 1..=3 {
        let p = dir.path().join(format!("s{k}.csv"));
        assert!(sweep(&p, &["--shard", &format!("{k}/3")]).status.success());
        shards.push(p);
    }
    let merged = dir.path().join("merged.csv");
    let mut args = vec!["merge", "--output", merged.to_str().unwrap()];
    args.extend(shards.iter().map(|p| p.to_str().unwrap()));
    assert!(cli().args(&args).status().unwrap().success());
    assert_eq!(without_time(&merged), without_time(&full));
    // Merging a shard twice is refused.
    let bad = cli()
        .args([
            "merge",
            "--output",
            "-",
            shards[0].to_str().unwrap(),
            shards[0].to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!bad.status.success());
}

#[test]
fn a_failing_case_is_reported_and_does_not_stop_the_others() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("f.csv");
    // 1 m/s is below the simulator's minimum speed: those 8 cases fail, the rest run.
    let out = cli()
        .args([
            "sweep",
            "--output",
            out_path.to_str().unwrap(),
            "--conditions",
            "dry,low",
            "--irregularity-scales",
            "1",
            "--speeds",
            "1,30",
            "--seeds",
            "1..2",
            "--duration",
            "2",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&out_path).unwrap();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 8);
    assert_eq!(rows.iter().filter(|r| r.contains(",error: ")).count(), 4);
    assert!(
        rows.iter().filter(|r| r.contains(",ok,")).all(|r| r
            .split(',')
            .nth(7)
            .unwrap()
            .parse::<f64>()
            .is_ok())
    );
    assert!(text.contains("speed.constant_mps = 1"));
}

/// Random patch layouts run the whole chain: six changes of condition per case, the
/// classification columns filled, and `summarize` turns the file into the acceptance
/// tables (and refuses a file that is not a sweep summary).
#[test]
fn patch_layouts_are_scored_and_summarized() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.csv");
    let o = cli()
        .args([
            "sweep",
            "--output",
            out.to_str().unwrap(),
            "--conditions",
            "patches",
            "--irregularity-scales",
            "1",
            "--speeds",
            "30",
            "--seeds",
            "1..2",
            "--duration",
            "45",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2);
    for r in &rows {
        assert_eq!(r[col("status")], "ok");
        assert_eq!(r[col("changes")], "6");
        assert_eq!(r[col("low_alarm_changes")], "2");
        let acc: f64 = r[col("accuracy")].parse().unwrap();
        assert!((0.0..=1.0).contains(&acc));
    }
    // Different seeds, different layouts.
    assert_ne!(rows[0][col("n_wet_as_wet")], rows[1][col("n_wet_as_wet")]);
    let md = cli()
        .args(["summarize", "--input", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        md.status.success(),
        "{}",
        String::from_utf8_lossy(&md.stderr)
    );
    let md = String::from_utf8(md.stdout).unwrap();
    assert!(md.contains("Fused accuracy over the four classes"), "{md}");
    assert!(
        md.contains("| very-low |") && md.contains("low-adhesion alarm"),
        "{md}"
    );
    let not = dir.path().join("x.csv");
    std::fs::write(&not, "time_s,a\n0,1\n").unwrap();
    let bad = cli()
        .args(["summarize", "--input", not.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("not a sweep summary") && err.contains("status"),
        "{err}"
    );
}

/// `--case-outputs DIR` writes one per-sample classification file per case, with the
/// adhesion-CSV header plus the truth under the leading wheelset, one row per sample.
#[test]
fn case_outputs_are_written_per_case() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.csv");
    let cases = dir.path().join("cases");
    let o = cli()
        .args([
            "sweep",
            "--output",
            out.to_str().unwrap(),
            "--case-outputs",
            cases.to_str().unwrap(),
            "--conditions",
            "dry,low",
            "--irregularity-scales",
            "1",
            "--speeds",
            "30",
            "--seeds",
            "1",
            "--duration",
            "4",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (k, cond) in ["dry", "low"].iter().enumerate() {
        let text = std::fs::read_to_string(cases.join(format!("case-{k:05}.csv"))).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap();
        assert!(header.starts_with("time_s,distance_m,speed_mps,condition,confidence"));
        assert!(header.ends_with(",truth_ws1"), "{header}");
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), 800, "4 s at 200 Hz");
        assert!(rows.iter().all(|r| r.ends_with(&format!(",{cond}"))));
    }
    assert_eq!(std::fs::read_dir(&cases).unwrap().count(), 2);
}
