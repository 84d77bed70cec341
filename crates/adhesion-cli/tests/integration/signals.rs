//! An interrupt (Ctrl-C: SIGINT, or SIGTERM) while a command writes a file: the temporary
//! file is removed, an earlier file of that name stays as it was, and the exit status is
//! 128 + the signal number (docs/input-catalogue.md, "Output files"). The signal is sent
//! with the system's `kill` command while `simulate` is writing a one-hour run.
#![allow(clippy::unwrap_used)]

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The temporary siblings (`.<name>.tmp-<pid>`) in `dir`.
fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect()
}

fn interrupted_while_writing(signal: &str, number: i32) {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("long.csv");
    std::fs::write(&target, "the earlier file\n").unwrap();
    // One hour at 200 Hz: far longer than the wait below, even in an optimised build.
    let mut child = Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
        .args(["simulate", "--duration", "3600", "-q", "--output"])
        .arg(&target)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the run is writing (its temporary file exists), then interrupt it.
    let started = Instant::now();
    while temporaries(dir.path()).is_empty() {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "no temporary file appeared"
        );
        assert!(child.try_wait().unwrap().is_none(), "simulate ended early");
        std::thread::sleep(Duration::from_millis(20));
    }
    // Let it write for a moment, so that the interrupt falls in the middle of the rows.
    std::thread::sleep(Duration::from_millis(200));
    let kill = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(128 + number), "{stderr}");
    assert!(
        stderr.contains("interrupted") && stderr.contains("1 unfinished output file(s) removed"),
        "{stderr}"
    );
    assert_eq!(temporaries(dir.path()), Vec::<String>::new());
    assert_eq!(
        std::fs::read_to_string(&target).unwrap(),
        "the earlier file\n"
    );
    // No sidecar of the interrupted run either (they are written after the data).
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["long.csv"], "{names:?}");
}

#[test]
fn ctrl_c_removes_the_temporary_file_and_keeps_the_earlier_one() {
    interrupted_while_writing("INT", 2);
}

#[test]
fn sigterm_removes_the_temporary_file_and_keeps_the_earlier_one() {
    interrupted_while_writing("TERM", 15);
}
