//! Memory on a multi-hour stream: feeds `adhesion-cli estimate --input - --output -`
//! with HOURS (default 4) of 200 Hz sensor rows on its standard input, discards its
//! output, and reports the child's peak resident memory (VmHWM from /proc/<pid>/status)
//! after 10 min of stream and at the end. Flat memory means the two agree.
//!
//! ```text
//! cargo build --release -p adhesion-cli --example long_stream
//! target/release/examples/long_stream [HOURS] [PATH/TO/adhesion-cli]
//! ```
//!
//! The rows are deterministic sinusoids (no randomness needed: only memory is measured).
#![allow(clippy::print_stdout)]

use std::io::{BufWriter, Read, Write};
use std::process::{Command, Stdio};

fn vm_hwm_kib(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let hours: f64 = args.next().map_or(Ok(4.0), |s| s.parse())?;
    let bin = match args.next() {
        Some(p) => std::path::PathBuf::from(p),
        // target/<profile>/examples/long_stream -> target/<profile>/adhesion-cli
        None => std::env::current_exe()?
            .parent()
            .and_then(|p| p.parent())
            .ok_or("no parent folder")?
            .join("adhesion-cli"),
    };
    let rate = 200.0;
    let rows = (hours * 3600.0 * rate) as u64;
    let ten_min = (600.0 * rate) as u64;
    let mut child = Command::new(&bin)
        .args(["estimate", "-q", "--input", "-", "--output", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot start {}: {e}", bin.display()))?;
    let pid = child.id();
    let mut out = child.stdout.take().ok_or("no stdout")?;
    let drain = std::thread::spawn(move || {
        let mut buf = vec![0u8; 1 << 16];
        let mut n = 0u64;
        while let Ok(k) = out.read(&mut buf) {
            if k == 0 {
                break;
            }
            n += k as u64;
        }
        n
    });
    let started = std::time::Instant::now();
    let mut w = BufWriter::with_capacity(1 << 16, child.stdin.take().ok_or("no stdin")?);
    let names = vehicle_dynamics::sensor_column_names();
    write!(w, "time_s,distance_m,speed_mps")?;
    for n in &names {
        write!(w, ",{n}")?;
    }
    writeln!(w)?;
    let mut at_ten = None;
    let mut line = String::with_capacity(512);
    for k in 0..rows {
        use std::fmt::Write as _;
        let t = k as f64 / rate;
        line.clear();
        write!(line, "{t},{},30", 30.0 * t)?;
        for j in 0..names.len() {
            let v = 0.2 * (t * (1.0 + j as f64)).sin();
            write!(line, ",{v:.5}")?;
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
        if k == ten_min {
            w.flush()?;
            // Let the child catch up with what was written.
            std::thread::sleep(std::time::Duration::from_millis(300));
            at_ten = vm_hwm_kib(pid);
        }
    }
    w.flush()?;
    std::thread::sleep(std::time::Duration::from_millis(300));
    let at_end = vm_hwm_kib(pid);
    drop(w);
    let bytes = drain.join().map_err(|_| "drain thread")?;
    let status = child.wait()?;
    println!(
        "{rows} rows ({hours} h at 200 Hz) in {:.1} s, {bytes} bytes out, exit {status}",
        started.elapsed().as_secs_f64()
    );
    println!(
        "peak RSS (VmHWM) of estimate: after 10 min of stream {} KiB, after {hours} h {} KiB",
        at_ten.map_or("?".into(), |v| v.to_string()),
        at_end.map_or("?".into(), |v| v.to_string())
    );
    Ok(())
}
