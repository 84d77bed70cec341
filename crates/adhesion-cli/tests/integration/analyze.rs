//! End-to-end checks of `adhesion-cli analyze`: each method on a synthetic CSV whose answer
//! is known in closed form (or from a naive computation in the test), and each error case.
//! The CSVs are generated here into temporary folders.
#![allow(clippy::unwrap_used)]

use std::f64::consts::PI;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

const TS: f64 = 0.01; // 100 Hz throughout

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
}

fn run(args: &[&str]) -> Output {
    cli().arg("analyze").args(args).output().unwrap()
}

/// Runs and expects success; returns (header, columns) of the CSV on stdout, and stderr.
fn ok(args: &[&str]) -> (Table, String) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "analyze {args:?} failed: {err}");
    (Table::parse(&String::from_utf8(out.stdout).unwrap()), err)
}

/// Runs and expects a clean failure (non-zero, no panic, nothing on stdout); returns stderr.
fn fail(args: &[&str]) -> String {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "analyze {args:?} should fail");
    assert!(!err.contains("panicked"), "panic: {err}");
    assert!(out.stdout.is_empty(), "half output on stdout for {args:?}");
    err
}

struct Table {
    header: Vec<String>,
    cols: Vec<Vec<f64>>,
}

impl Table {
    fn parse(text: &str) -> Self {
        let mut lines = text.lines();
        let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        let mut cols = vec![Vec::new(); header.len()];
        for l in lines {
            for (c, v) in cols.iter_mut().zip(l.split(',')) {
                c.push(v.parse::<f64>().unwrap());
            }
        }
        Self { header, cols }
    }
    fn col(&self, name: &str) -> &[f64] {
        let i = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header));
        &self.cols[i]
    }
}

/// Writes a CSV with `time_s` first (k·Ts) and the given columns.
fn write_csv(dir: &Path, file: &str, names: &[&str], cols: &[Vec<f64>]) -> PathBuf {
    let n = cols[0].len();
    let mut s = String::from("time_s");
    for name in names {
        s.push(',');
        s.push_str(name);
    }
    s.push('\n');
    for k in 0..n {
        s.push_str(&format!("{}", k as f64 * TS));
        for c in cols {
            s.push_str(&format!(",{}", c[k]));
        }
        s.push('\n');
    }
    let p = dir.join(file);
    std::fs::write(&p, s).unwrap();
    p
}

fn times(n: usize) -> Vec<f64> {
    (0..n).map(|k| k as f64 * TS).collect()
}

/// SplitMix64 with Box–Muller: a seeded standard normal stream, no dependency.
struct Normal(u64);
impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn next(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

// ---------------------------------------------------------------------------------------
// psd
// ---------------------------------------------------------------------------------------

#[test]
fn psd_of_sinusoids_peaks_at_their_frequencies_with_closed_form_level() {
    let dir = tempfile::tempdir().unwrap();
    let t = times(6000);
    // 2.5 Hz and 7.5 Hz sit exactly on bins of a 4 s segment (0.25 Hz resolution), and a
    // 4 s segment holds whole periods of both, so the constant detrend removes the offset
    // exactly and there is no leakage beyond the Hann main lobe.
    let x: Vec<f64> = t.iter().map(|t| 0.5 + (2.0 * PI * 2.5 * t).sin()).collect();
    let y: Vec<f64> = t.iter().map(|t| 2.0 * (2.0 * PI * 7.5 * t).cos()).collect();
    let csv = write_csv(dir.path(), "s.csv", &["x_n", "y_m"], &[x, y]);
    let (out, err) = ok(&[
        "psd",
        "--input",
        csv.to_str().unwrap(),
        "--column",
        "x_n,y_m",
        "--segment",
        "4",
    ]);
    assert_eq!(out.header, ["frequency_hz", "x_n_psd", "y_m_psd"]);
    let f = out.col("frequency_hz");
    assert_eq!(f.len(), 201); // 400-sample segment: 0 ..= 200 bins
    let df = f[1] - f[0];
    for (col, f0, amp) in [("x_n_psd", 2.5, 1.0), ("y_m_psd", 7.5, 2.0)] {
        let p = out.col(col);
        let k = (0..p.len()).max_by(|&i, &j| p[i].total_cmp(&p[j])).unwrap();
        assert_eq!(f[k], f0, "{col} peak");
        // Hann, bin-centred sinusoid of amplitude A, segment L, rate fs:
        // P = 2·(A/2·L/2)²/(fs·3L/8) = A²·L/(3·fs). Exact up to rounding.
        let expected = amp * amp * 400.0 / (3.0 * 100.0);
        assert!(rel(p[k], expected) < 1e-9, "{col}: {} vs {expected}", p[k]);
        // Parseval: Σ P·Δf = A²/2 (the window's squared spectrum does not reach 2·f0).
        let power: f64 = p.iter().sum::<f64>() * df;
        assert!(rel(power, amp * amp / 2.0) < 1e-9, "{col}: {power}");
    }
    assert!(err.contains("29 segments"), "{err}");
    // The summary's peak carries the column's unit squared per hertz (#17).
    assert!(
        err.contains("x_n: peak ") && err.contains(" N²/Hz at 2.5 Hz"),
        "{err}"
    );
    assert!(err.contains(" m²/Hz at 7.5 Hz"), "{err}");
    assert!(!err.contains("unit²"), "{err}");
}

#[test]
fn psd_reads_standard_input() {
    let t = times(1000);
    let mut text = String::from("time_s,v\n");
    for t in &t {
        text.push_str(&format!("{t},{}\n", (2.0 * PI * 5.0 * t).sin()));
    }
    let mut child = cli()
        .args([
            "analyze",
            "psd",
            "-i",
            "-",
            "-c",
            "v",
            "--segment",
            "2",
            "--quiet",
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(text.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stderr.is_empty(), "--quiet prints nothing");
    let table = Table::parse(&String::from_utf8(out.stdout).unwrap());
    let p = table.col("v_psd");
    let k = (0..p.len()).max_by(|&i, &j| p[i].total_cmp(&p[j])).unwrap();
    assert_eq!(table.col("frequency_hz")[k], 5.0);
}

// ---------------------------------------------------------------------------------------
// wavelet
// ---------------------------------------------------------------------------------------

/// A 0.5 Hz sinusoid whose amplitude steps from 1 to 0.5 at t = 40 s, 80 s at 100 Hz.
fn step_sine(dir: &Path) -> PathBuf {
    let x: Vec<f64> = times(8000)
        .iter()
        .map(|&t| {
            let a = if t < 40.0 { 1.0 } else { 0.5 };
            a * (2.0 * PI * 0.5 * t).sin()
        })
        .collect();
    write_csv(dir, "step.csv", &["f_n"], &[x])
}

/// Values of `x` for time in [lo, hi].
fn between(time: &[f64], x: &[f64], lo: f64, hi: f64) -> Vec<f64> {
    time.iter()
        .zip(x)
        .filter(|(t, _)| (lo..=hi).contains(*t))
        .map(|(_, v)| *v)
        .collect()
}

#[test]
fn wavelet_variance_quarters_when_the_amplitude_halves() {
    let dir = tempfile::tempdir().unwrap();
    let csv = step_sine(dir.path());
    // Scale set 4, 2, 1, 0.5, 0.25 Hz: scale 4 sits at the sinusoid's 0.5 Hz
    // (s = 0.8125/(0.5·0.01) = 162.5 samples; kernel reach 8·s = 13 s).
    let base = [
        "wavelet",
        "-i",
        csv.to_str().unwrap(),
        "-c",
        "f_n",
        "--scales",
        "5",
        "--min-frequency",
        "0.25",
        "--max-frequency",
        "4",
        "--scale-index",
        "4",
        "--variance-window",
        "2",
    ];
    let (out, err) = ok(&base);
    assert_eq!(out.header, ["time_s", "f_n_cwt_s4", "f_n_cwt_var_s4"]);
    // Pseudo-frequencies are printed, the chosen one marked.
    assert!(err.contains("pseudo-frequency 0.500000 Hz *"), "{err}");
    assert!(err.contains("pseudo-frequency 4.000000 Hz"), "{err}");
    let time = out.col("time_s");
    let var = out.col("f_n_cwt_var_s4");
    // Away from the record ends and the step by the kernel reach (13 s) plus the 2 s
    // window, the coefficient is an exact sinusoid of period 200 samples, and the 2 s
    // window holds exactly one period: the variance is constant there.
    let before = between(time, var, 16.0, 26.0);
    let after = between(time, var, 56.0, 66.0);
    for v in before.iter().chain(&after) {
        let m = if *v > mean(&after) * 2.0 {
            mean(&before)
        } else {
            mean(&after)
        };
        // Constant to rounding; 1e-9 allows for the FFT's ~1e-15 relative noise summed
        // over a window.
        assert!(rel(*v, m) < 1e-9, "{v} vs {m}");
    }
    // Amplitude × 1/2 → variance × 1/4 (exact: the Gaussian tail cut at 8 is e^-32).
    let ratio = mean(&after) / mean(&before);
    assert!((ratio - 0.25).abs() < 1e-9, "{ratio}");

    // The paper's Figure 6 variant: dividing by an irregularity rms of 2 m divides the
    // coefficient by 2 and the variance by 4, sample by sample.
    let mut scaled = base.to_vec();
    scaled.extend(["--irregularity-rms", "0.5"]);
    let (s, _) = ok(&scaled);
    for (a, b) in s.col("f_n_cwt_var_s4").iter().zip(var) {
        // Dividing by 0.5 is exact in binary, so only the variance's own rounding differs:
        // 1e-12 relative.
        assert!((a - 4.0 * b).abs() <= 1e-12 * b.abs().max(1e-300) + 1e-300);
    }

    // --all-scales writes every scale; scale 4 is the same as the single-scale run, and
    // it has the largest variance (the mapping f = f_c/(s·Ts) puts the sinusoid there).
    let mut all = base.to_vec();
    all.push("--all-scales");
    let (a, _) = ok(&all);
    assert_eq!(a.header.len(), 1 + 2 * 5);
    for (x, y) in a.col("f_n_cwt_s4").iter().zip(out.col("f_n_cwt_s4")) {
        // The same FFT products on both paths; 1e-12 of the unit amplitude allows for
        // a different FFT planning order.
        assert!((x - y).abs() <= 1e-12 * y.abs().max(1.0));
    }
    let level = |k: usize| {
        mean(&between(
            time,
            a.col(&format!("f_n_cwt_var_s{k}")),
            16.0,
            26.0,
        ))
    };
    let best = (1..=5)
        .max_by(|&i, &j| level(i).total_cmp(&level(j)))
        .unwrap();
    assert_eq!(best, 4);
}

#[test]
fn complex_morlet_l1_modulus_is_half_the_amplitude() {
    let dir = tempfile::tempdir().unwrap();
    let x: Vec<f64> = times(8000)
        .iter()
        .map(|t| 3.0 * (2.0 * PI * 0.5 * t).sin())
        .collect();
    let csv = write_csv(dir.path(), "c.csv", &["f_n"], &[x]);
    // cmor1.5-1.0 has f_c = C = 1, so 0.5 Hz is s = 200 samples (explicit scale set).
    let (out, _) = ok(&[
        "wavelet",
        "-i",
        csv.to_str().unwrap(),
        "-c",
        "f_n",
        "--wavelet",
        "cmor",
        "--bandwidth",
        "1.5",
        "--centre-frequency",
        "1.0",
        "--scale-samples",
        "100,200",
        "--scale-index",
        "2",
        "--normalisation",
        "l1",
        "--part",
        "magnitude",
        "--quiet",
    ]);
    let m = between(out.col("time_s"), out.col("f_n_cwt_s2"), 20.0, 60.0);
    for v in m {
        // |W| = A/2·|ψ̂(2πC)| = A/2: the sampled Gaussian sum equals its integral to far
        // below 1e-9 at 200 samples per wavelet unit, and the negative-frequency image is
        // e^-59.
        assert!((v - 1.5).abs() < 1e-9, "{v}");
    }
}

// ---------------------------------------------------------------------------------------
// regressor
// ---------------------------------------------------------------------------------------

#[test]
fn regressor_of_a_geometric_sequence_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let a: f64 = 0.998;
    let x: Vec<f64> = (0..1500).map(|k| a.powi(k)).collect();
    let csv = write_csv(dir.path(), "g.csv", &["f_n"], &[x]);
    let (out, _) = ok(&["regressor", "-i", csv.to_str().unwrap(), "-c", "f_n"]);
    assert_eq!(
        out.header,
        ["time_s", "f_n_ar_eig_re_per_s", "f_n_ar_eig_re_avg_per_s"]
    );
    let lambda = a.ln() / TS; // −0.2002 1/s
    for col in ["f_n_ar_eig_re_per_s", "f_n_ar_eig_re_avg_per_s"] {
        for v in out.col(col) {
            // y_t = a·y_{t−1} exactly, so every window gives θ = a up to rounding in the
            // running normal equations (~1e-14 relative over this 20:1 range of values).
            assert!(rel(*v, lambda) < 1e-9, "{col}: {v} vs {lambda}");
        }
    }
}

#[test]
fn regressor_matches_a_naive_least_squares_on_an_ar1_process() {
    let dir = tempfile::tempdir().unwrap();
    let (a, n, w) = (0.9, 6000usize, 500usize);
    let mut rng = Normal(7);
    let mut x = vec![0.0; n];
    for k in 1..n {
        x[k] = a * x[k - 1] + rng.next();
    }
    let csv = write_csv(dir.path(), "ar.csv", &["f_n"], &[x.clone()]);
    let (out, err) = ok(&[
        "regressor",
        "-i",
        csv.to_str().unwrap(),
        "-c",
        "f_n",
        "--order",
        "1",
        "--window",
        "5",
        "--average",
        "2",
        "--coefficients",
    ]);
    assert!(err.contains("0 singular windows held"), "{err}");
    // Naive control: θ of the last window, targets n−w .. n−1.
    let (mut sxy, mut sxx) = (0.0, 0.0); // naive sums over the window
    for t in n - w..n {
        sxy += x[t] * x[t - 1];
        sxx += x[t - 1] * x[t - 1];
    }
    let theta = sxy / sxx;
    let last = |c: &str| *out.col(c).last().unwrap();
    // Same estimator, different summation order: 1e-9 covers the rounding of the running
    // sums.
    assert!(rel(last("f_n_ar_theta1"), theta) < 1e-9);
    assert!(rel(last("f_n_ar_eig_re_per_s"), theta.ln() / TS) < 1e-9);
    // Closed form: θ within 4 asymptotic standard errors √((1 − a²)/W) of the true a.
    assert!((theta - a).abs() < 4.0 * ((1.0 - a * a) / w as f64).sqrt());
    // The average column is the trailing 2 s (200-sample) mean of the eigenvalue column.
    let re = out.col("f_n_ar_eig_re_per_s");
    let avg = mean(&re[n - 200..]);
    assert!(rel(last("f_n_ar_eig_re_avg_per_s"), avg) < 1e-9);
}

// ---------------------------------------------------------------------------------------
// traction
// ---------------------------------------------------------------------------------------

struct Motion {
    y: Vec<f64>,
    ydot: Vec<f64>,
    yddot: Vec<f64>,
    psi: Vec<f64>,
    psidot: Vec<f64>,
    d: Vec<f64>,
}

/// Wheelset motion as sums of sinusoids (different frequencies, so the regressors are
/// independent), with exact derivatives.
fn motion(n: usize) -> Motion {
    let comp = |t: f64, parts: &[(f64, f64, f64)], deriv: u32| -> f64 {
        parts
            .iter()
            .map(|&(amp, f, ph)| {
                let w = 2.0 * PI * f;
                let arg = w * t + ph;
                amp * w.powi(deriv as i32)
                    * match deriv % 4 {
                        0 => arg.sin(),
                        1 => arg.cos(),
                        2 => -arg.sin(),
                        _ => -arg.cos(),
                    }
            })
            .sum()
    };
    let yp = [(3e-3, 0.9, 0.0), (1.5e-3, 2.3, 0.4)];
    let pp = [(1e-3, 1.1, 0.3), (0.5e-3, 2.9, 0.0)];
    let dp = [(2e-3, 0.6, 1.0), (1e-3, 1.7, 0.0)];
    let t = times(n);
    Motion {
        y: t.iter().map(|&t| comp(t, &yp, 0)).collect(),
        ydot: t.iter().map(|&t| comp(t, &yp, 1)).collect(),
        yddot: t.iter().map(|&t| comp(t, &yp, 2)).collect(),
        psi: t.iter().map(|&t| comp(t, &pp, 0)).collect(),
        psidot: t.iter().map(|&t| comp(t, &pp, 1)).collect(),
        d: t.iter().map(|&t| comp(t, &dp, 0)).collect(),
    }
}

const F22: f64 = 8.0e6;
const F11: f64 = 9.0e6;
const V: f64 = 30.0;

/// Linear-law forces (domain note §4 without gravitational stiffness) with the Mk3
/// geometry, written with the simulate column names.
fn traction_csv(dir: &Path, n: usize) -> (PathBuf, Motion) {
    let g = vehicle_dynamics::VehicleParams::mk3().geometry;
    let (lam, r0, l) = (g.conicity, g.rolling_radius_m, g.contact_semi_spacing_m);
    let m = motion(n);
    let f: Vec<f64> = (0..n)
        .map(|k| -2.0 * F22 * (m.ydot[k] / V - m.psi[k]))
        .collect();
    let tq: Vec<f64> = (0..n)
        .map(|k| -2.0 * F11 * l * (l * m.psidot[k] / V + lam * (m.y[k] - m.d[k]) / r0))
        .collect();
    let csv = write_csv(
        dir,
        "tr.csv",
        &[
            "speed_mps",
            "ws1_force_lat_est_n",
            "ws1_torque_yaw_est_nm",
            "ws1_lat_vel_true_mps",
            "ws1_yaw_true_rad",
            "ws1_yaw_rate_true_radps",
            "ws1_lat_true_m",
            "ws1_irregularity_m",
            "ws1_acc_lat_mps2",
            "ws1_yaw_rate_radps",
        ],
        &[
            vec![V; n],
            f,
            tq,
            m.ydot.clone(),
            m.psi.clone(),
            m.psidot.clone(),
            m.y.clone(),
            m.d.clone(),
            m.yddot.clone(),
            m.psidot.clone(),
        ],
    );
    (csv, m)
}

#[test]
fn traction_recovers_f22_and_f11_from_linear_law_data() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, _) = traction_csv(dir.path(), 2000);
    let (out, err) = ok(&["traction", "-i", csv.to_str().unwrap()]);
    assert_eq!(
        out.header,
        [
            "time_s",
            "f22_a_n",
            "f22_b_n",
            "f22_consistency",
            "f11_a_n",
            "f11_b_n",
            "f11_consistency"
        ]
    );
    assert!(err.contains("V = 30 m/s"), "{err}");
    for (col, truth) in [
        ("f22_a_n", F22),
        ("f22_b_n", F22),
        ("f11_a_n", F11),
        ("f11_b_n", F11),
    ] {
        for v in out.col(col) {
            // Exact data: the fit is exact up to the conditioning of 5 s normal equations
            // and the 17-digit CSV round trip.
            assert!(rel(*v, truth) < 1e-6, "{col}: {v}");
        }
    }
    for col in ["f22_consistency", "f11_consistency"] {
        assert!(out.col(col).iter().all(|c| c.abs() < 1e-6));
    }

    // A vehicle file with twice the conicity halves f11 = −θ4·r0/(2λl) only, and the
    // consistency figure shows the disagreement: (a − b)/mean = (1 − ½)/¾ = 2/3.
    let toml = vehicle_dynamics::params::MK3_TOML.replace("conicity = 0.15", "conicity = 0.30");
    assert_ne!(toml, vehicle_dynamics::params::MK3_TOML);
    let vfile = dir.path().join("v.toml");
    std::fs::write(&vfile, toml).unwrap();
    let (out2, _) = ok(&[
        "traction",
        "-i",
        csv.to_str().unwrap(),
        "--vehicle",
        vfile.to_str().unwrap(),
        "--quiet",
    ]);
    let b = *out2.col("f11_b_n").last().unwrap();
    assert!(rel(b, F11 / 2.0) < 1e-6, "{b}");
    let c = *out2.col("f11_consistency").last().unwrap();
    assert!((c - 2.0 / 3.0).abs() < 1e-6, "{c}");
}

#[test]
fn traction_from_sensors_gives_f22_and_reports_f11_unavailable() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, _) = traction_csv(dir.path(), 4000);
    let (out, err) = ok(&["traction", "-i", csv.to_str().unwrap(), "--from-sensors"]);
    assert_eq!(
        out.header,
        ["time_s", "f22_a_n", "f22_b_n", "f22_consistency"]
    );
    assert!(err.contains("f11: unavailable"), "{err}");
    for col in ["f22_a_n", "f22_b_n"] {
        let late = between(out.col("time_s"), out.col(col), 15.0, 40.0);
        for v in late {
            // ẏ, ψ from the accelerometer and gyro by band-limited integration, F through
            // the same high-pass: the fit is consistent again, up to the bilinear
            // integrator's frequency warping (≈ (ωTs/2)²/3 = 0.3 % at 2.9 Hz) and the
            // start-up transient (time constant 2.3 s, < 0.2 % after 15 s); 2 % margin.
            assert!(rel(v, F22) < 0.02, "{col}: {v}");
        }
    }
    // The yaw fit cannot be asked for in this mode.
    let e = fail(&[
        "traction",
        "-i",
        csv.to_str().unwrap(),
        "--from-sensors",
        "--fit",
        "yaw",
    ]);
    assert!(e.contains("y − d"), "{e}");
}

// ---------------------------------------------------------------------------------------
// compare
// ---------------------------------------------------------------------------------------

fn figures(text: &str) -> std::collections::HashMap<String, String> {
    text.lines()
        .filter_map(|l| l.split_once(" = "))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

#[test]
fn compare_gives_sprague_geers_and_russell_closed_forms() {
    let dir = tempfile::tempdir().unwrap();
    // 10 s of whole periods of 1 Hz and 3 Hz: the reference has zero mean to rounding.
    let m: Vec<f64> = times(1000)
        .iter()
        .map(|t| (2.0 * PI * t).sin() + 0.3 * (2.0 * PI * 3.0 * t).sin())
        .collect();
    let scaled = |k: f64| m.iter().map(|v| k * v).collect::<Vec<_>>();
    let csv = write_csv(
        dir.path(),
        "c.csv",
        &["ref_n", "up_n", "down_n", "inv_n"],
        &[m.clone(), scaled(1.2), scaled(0.8), scaled(-1.0)],
    );
    let get = |col: &str| {
        let out = run(&[
            "compare",
            "-i",
            csv.to_str().unwrap(),
            "-r",
            "ref_n",
            "-c",
            col,
        ]);
        assert!(out.status.success());
        let f = figures(&String::from_utf8(out.stdout).unwrap());
        move |k: &str| f[k].parse::<f64>().unwrap()
    };
    // Tolerances: M and RM are square roots / logs of exact ratios (1e-12); P is an
    // arccos at ±1, where a rounding error ε in the argument becomes √(2ε)/π ≈ 5e-9.
    let up = get("up_n");
    assert!((up("sprague_geers_m") - 0.2).abs() < 1e-12);
    assert!(up("sprague_geers_p").abs() < 1e-7);
    assert!((up("sprague_geers_c") - 0.2).abs() < 1e-7);
    assert!((up("r_squared") - 0.96).abs() < 1e-9); // 1 − 0.2²·Σm²/Σ(m − m̄)²
    let rm = (1.0f64 + (1.44 - 1.0) / 1.2).log10();
    assert!((up("russell_rm") - rm).abs() < 1e-12);
    assert!(up("russell_rp").abs() < 1e-7);
    assert!((up("russell_rc") - (PI / 4.0 * rm * rm).sqrt()).abs() < 1e-7);
    let down = get("down_n");
    assert!((down("sprague_geers_m") + 0.2).abs() < 1e-12);
    let inv = get("inv_n");
    assert!((inv("sprague_geers_p") - 1.0).abs() < 1e-7);
    assert!(inv("sprague_geers_m").abs() < 1e-12);

    // Moving metrics: each 1 s window holds whole periods, so every window shows the
    // whole-record values; the figures then go to standard error.
    let (out, err) = ok(&[
        "compare",
        "-i",
        csv.to_str().unwrap(),
        "-r",
        "ref_n",
        "-c",
        "up_n",
        "--window",
        "1",
    ]);
    assert_eq!(
        out.header,
        [
            "time_s",
            "r_squared_moving",
            "sprague_geers_m_moving",
            "sprague_geers_p_moving",
            "sprague_geers_c_moving"
        ]
    );
    assert_eq!(out.cols[0].len(), 1000);
    assert!(
        out.col("r_squared_moving")
            .iter()
            .all(|v| (v - 0.96).abs() < 1e-9)
    );
    assert!(
        out.col("sprague_geers_m_moving")
            .iter()
            .all(|v| (v - 0.2).abs() < 1e-12)
    );
    assert!((figures(&err)["sprague_geers_m"].parse::<f64>().unwrap() - 0.2).abs() < 1e-12);
}

// ---------------------------------------------------------------------------------------
// pca
// ---------------------------------------------------------------------------------------

#[test]
fn pca_of_a_rank_one_record() {
    let dir = tempfile::tempdir().unwrap();
    let mut rng = Normal(3);
    let s: Vec<f64> = (0..500).map(|_| 1.0 + rng.next()).collect();
    let b: Vec<f64> = s.iter().map(|v| 2.0 * v).collect();
    let c: Vec<f64> = s.iter().map(|v| -3.0 * v + 5.0).collect();
    let csv = write_csv(
        dir.path(),
        "p.csv",
        &["a_n", "b_n", "c_n"],
        &[s.clone(), b, c],
    );
    let scores = dir.path().join("scores.csv");
    let (out, err) = ok(&[
        "pca",
        "-i",
        csv.to_str().unwrap(),
        "-c",
        "a_n,b_n,c_n",
        "--scores",
        scores.to_str().unwrap(),
    ]);
    assert!(err.contains("explained variance ratio"), "{err}");
    assert_eq!(
        out.header,
        [
            "component",
            "explained_variance",
            "explained_variance_ratio",
            "a_n_loading",
            "b_n_loading",
            "c_n_loading"
        ]
    );
    // Tolerances: a 3×3 symmetric eigen-decomposition is accurate to ~1e-15 of the
    // largest eigenvalue; 1e-12 leaves room for the covariance sums.
    let evr = out.col("explained_variance_ratio");
    assert!((evr[0] - 1.0).abs() < 1e-12 && evr[1].abs() < 1e-12 && evr[2].abs() < 1e-12);
    // Loading ∝ (1, 2, −3)/√14, signed so that the largest entry (−3) is positive.
    let r14 = 14f64.sqrt();
    for (col, v) in [
        ("a_n_loading", -1.0),
        ("b_n_loading", -2.0),
        ("c_n_loading", 3.0),
    ] {
        assert!((out.col(col)[0] - v / r14).abs() < 1e-12, "{col}");
    }
    let sm = mean(&s);
    let var_s = s.iter().map(|v| (v - sm) * (v - sm)).sum::<f64>() / (s.len() - 1) as f64;
    assert!(rel(out.col("explained_variance")[0], 14.0 * var_s) < 1e-12);
    // Scores: pc1 = X_c·v1 = −√14·(s − s̄); the other two are 0 (rank one). Scores are
    // O(5); 1e-9 absolute is ~1e-10 relative, well above the eigenvector rounding (1e-15).
    let sc = Table::parse(&std::fs::read_to_string(&scores).unwrap());
    assert_eq!(sc.header, ["time_s", "pc1_score", "pc2_score", "pc3_score"]);
    for (k, v) in s.iter().enumerate() {
        assert!((sc.col("pc1_score")[k] + r14 * (v - sm)).abs() < 1e-9);
        assert!(sc.col("pc2_score")[k].abs() < 1e-9);
        assert!(sc.col("pc3_score")[k].abs() < 1e-9);
    }
}

// ---------------------------------------------------------------------------------------
// errors
// ---------------------------------------------------------------------------------------

#[test]
fn missing_column_lists_the_columns_and_leaves_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let csv = write_csv(dir.path(), "m.csv", &["x_n"], &[vec![1.0, 2.0, 3.0]]);
    let target = dir.path().join("out.csv");
    std::fs::write(&target, "earlier file\n").unwrap();
    for method in ["psd", "wavelet", "regressor", "pca"] {
        let e = fail(&[
            method,
            "-i",
            csv.to_str().unwrap(),
            "-c",
            "nope_n",
            "-o",
            target.to_str().unwrap(),
        ]);
        assert!(e.contains("missing column 'nope_n'"), "{method}: {e}");
        assert!(e.contains("columns present: time_s, x_n"), "{method}: {e}");
    }
    let e = fail(&["traction", "-i", csv.to_str().unwrap()]);
    assert!(e.contains("missing column 'speed_mps'"), "{e}");
    let e = fail(&[
        "compare",
        "-i",
        csv.to_str().unwrap(),
        "-r",
        "x_n",
        "-c",
        "y_n",
    ]);
    assert!(e.contains("missing column 'y_n'"), "{e}");
    // The earlier file is intact and no temporary file is left behind.
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "earlier file\n");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[test]
fn window_longer_than_the_record_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let x: Vec<f64> = (0..1000).map(|k| (k as f64 * 0.1).sin()).collect();
    let csv = write_csv(dir.path(), "w.csv", &["x_n"], &[x]);
    let p = csv.to_str().unwrap();
    for (args, flag) in [
        (
            vec!["regressor", "-i", p, "-c", "x_n", "--window", "100"],
            "--window 100 s",
        ),
        (
            vec!["psd", "-i", p, "-c", "x_n", "--segment", "20"],
            "--segment 20 s",
        ),
        (
            vec!["wavelet", "-i", p, "-c", "x_n", "--variance-window", "11"],
            "--variance-window 11 s",
        ),
        (
            vec![
                "compare", "-i", p, "-r", "x_n", "-c", "x_n", "--window", "10.5",
            ],
            "--window 10.5 s",
        ),
    ] {
        let e = fail(&args);
        assert!(
            e.contains(flag) && e.contains("longer than the record (1000 samples"),
            "{e}"
        );
    }
}

#[test]
fn too_few_samples_for_the_order_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let x: Vec<f64> = (0..12).map(|k| (k as f64).sin()).collect();
    let csv = write_csv(dir.path(), "o.csv", &["x_n"], &[x]);
    let p = csv.to_str().unwrap();
    // 5 equations cannot fit 8 coefficients.
    let e = fail(&[
        "regressor",
        "-i",
        p,
        "-c",
        "x_n",
        "--order",
        "8",
        "--window",
        "0.05",
    ]);
    assert!(e.contains("AR(8)") && e.contains("at least 9"), "{e}");
    // 11 equations of order 2 need 13 samples; the record has 12.
    let e = fail(&[
        "regressor",
        "-i",
        p,
        "-c",
        "x_n",
        "--order",
        "2",
        "--window",
        "0.11",
    ]);
    assert!(
        e.contains("too few samples for the order") && e.contains("at least 13"),
        "{e}"
    );
}

#[test]
fn singular_regression_names_the_window() {
    let dir = tempfile::tempdir().unwrap();
    // Nonzero for 10 s, then zero: an AR window whose lagged values are all zero.
    let x: Vec<f64> = (0..2000)
        .map(|k| {
            if k < 1000 {
                (k as f64 * 0.37).sin()
            } else {
                0.0
            }
        })
        .collect();
    let csv = write_csv(dir.path(), "z.csv", &["x_n"], &[x]);
    let p = csv.to_str().unwrap();
    let e = fail(&["regressor", "-i", p, "-c", "x_n"]);
    assert!(e.contains("singular regression"), "{e}");
    // The first all-zero window of lagged values: equations 1001 ..= 1500 (lags 1000 ..).
    assert!(
        e.contains("sample 1001 (line 1003, time_s = 10.01 s)"),
        "{e}"
    );
    // --singular hold keeps the previous estimate and succeeds.
    let (out, err) = ok(&["regressor", "-i", p, "-c", "x_n", "--singular", "hold"]);
    assert!(out.col("x_n_ar_eig_re_per_s").iter().all(|v| v.is_finite()));
    assert!(err.contains("singular windows held"), "{err}");

    // Traction: a yaw angle that stays zero from 10 s on makes the lateral fit singular.
    let (csv2, _) = traction_csv(dir.path(), 2000);
    let text = std::fs::read_to_string(&csv2).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let idx = lines[0]
        .split(',')
        .position(|h| h == "ws1_yaw_true_rad")
        .unwrap();
    for l in lines.iter_mut().skip(1001) {
        let mut cells: Vec<&str> = l.split(',').collect();
        cells[idx] = "0";
        *l = cells.join(",");
    }
    let csv3 = dir.path().join("tz.csv");
    std::fs::write(&csv3, lines.join("\n") + "\n").unwrap();
    let e = fail(&["traction", "-i", csv3.to_str().unwrap()]);
    assert!(
        e.contains("lateral fit") && e.contains("singular regression"),
        "{e}"
    );
    assert!(
        e.contains("window starting at sample") && e.contains("time_s ="),
        "{e}"
    );
}

#[test]
fn nan_and_non_uniform_time_name_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.csv");
    std::fs::write(&path, "time_s,x_n\n0,1\n0.01,2\n0.02,nan\n0.03,4\n").unwrap();
    let e = fail(&[
        "psd",
        "-i",
        path.to_str().unwrap(),
        "-c",
        "x_n",
        "--segment",
        "0.04",
    ]);
    assert!(
        e.contains("line 4, column 'x_n': 'nan' is not a finite number"),
        "{e}"
    );
    std::fs::write(&path, "time_s,x_n\n0,1\n0.01,2\n0.02,3\n0.04,4\n0.05,5\n").unwrap();
    for m in ["psd", "wavelet", "regressor"] {
        let e = fail(&[m, "-i", path.to_str().unwrap(), "-c", "x_n"]);
        assert!(
            e.contains("line 5") && e.contains("non-uniform"),
            "{m}: {e}"
        );
    }
    let e = fail(&["traction", "-i", path.to_str().unwrap(), "--speed", "30"]);
    assert!(e.contains("missing column"), "{e}");
}

#[test]
fn bad_values_are_refused_by_the_parser() {
    let e = fail(&["regressor", "-i", "x.csv", "-c", "x", "--order", "9"]);
    assert!(e.contains("--order"), "{e}");
    let e = fail(&["wavelet", "-i", "x.csv", "-c", "x", "--wavelet", "haar"]);
    assert!(e.contains("cmorB-C"), "{e}");
    let e = fail(&[
        "compare", "-i", "x.csv", "-r", "a", "-c", "b", "-o", "out.csv",
    ]);
    assert!(e.contains("only written with --window"), "{e}");
    let e = fail(&["psd", "-i", "x.csv", "-c", "x", "--overlap", "1"]);
    assert!(e.contains("[0, 0.99]"), "{e}");
}

#[test]
fn help_lists_every_option_with_unit_and_default() {
    for (method, needles) in [
        (
            "psd",
            &[
                "--segment",
                "[s]",
                "[default: 10]",
                "--overlap",
                "--taper",
                "frequency_hz",
                "unit²/Hz",
            ][..],
        ),
        (
            "wavelet",
            &[
                "--wavelet",
                "--scale-index",
                "[default: 16]",
                "--variance-window",
                "[default: 3]",
                "--irregularity-rms",
                "[m]",
                "--all-scales",
                "_cwt_var_s<K>",
            ][..],
        ),
        (
            "regressor",
            &[
                "--order",
                "[default: 1]",
                "--window",
                "[default: 5]",
                "--average",
                "[default: 2]",
                "[1/s]",
            ][..],
        ),
        (
            "traction",
            &[
                "--vehicle",
                "--from-sensors",
                "--speed",
                "[m/s]",
                "f22_a_n",
                "f11_b_n",
                "--window",
            ][..],
        ),
        (
            "compare",
            &[
                "--reference",
                "--column",
                "--window",
                "sprague_geers_m_moving",
            ][..],
        ),
        (
            "pca",
            &[
                "--column",
                "--standardise",
                "--scores",
                "explained_variance_ratio",
            ][..],
        ),
    ] {
        let out = cli().args(["analyze", method, "--help"]).output().unwrap();
        assert!(out.status.success());
        let text = String::from_utf8(out.stdout).unwrap();
        for n in needles {
            assert!(text.contains(n), "{method} --help lacks {n}:\n{text}");
        }
        assert!(
            text.contains("--input") && text.contains("--output") && text.contains("[default: -]")
        );
    }
}

// ---------------------------------------------------------------------------------------
// independent references (tools/reference/cli-analyze/make_reference.py)
// ---------------------------------------------------------------------------------------

fn reference(file: &str) -> Table {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tools/reference/cli-analyze")
        .join(file);
    Table::parse(&std::fs::read_to_string(&p).unwrap())
}

fn assert_close(got: &Table, want: &Table, tol_of_peak: f64, what: &str) {
    assert_eq!(got.header, want.header, "{what}");
    for (name, w) in want.header.iter().zip(&want.cols) {
        let g = got.col(name);
        assert_eq!(g.len(), w.len(), "{what} {name}");
        let peak = w.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (k, (a, b)) in g.iter().zip(w).enumerate() {
            assert!(
                (a - b).abs() <= tol_of_peak * peak,
                "{what} {name}[{k}]: {a} vs {b}"
            );
        }
    }
}

#[test]
fn matches_scipy_pywt_sklearn_references() {
    // Values from scipy 1.17.1, PyWavelets 1.8.0, scikit-learn 1.9.1 (versions.txt).
    let input =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tools/reference/cli-analyze/input.csv");
    let input = input.to_str().unwrap();
    // Welch: same segment (256), overlap (128), Hann, constant detrend; both sides are
    // double-precision FFT sums, 1e-10 of the peak covers their different orderings.
    let (psd, _) = ok(&[
        "psd",
        "-i",
        input,
        "-c",
        "x_n",
        "--segment",
        "2.56",
        "--overlap",
        "0.5",
    ]);
    assert_close(&psd, &reference("welch.csv"), 1e-10, "welch");
    // pywt.cwt('morl', method 'conv', zero padding) is what --kernel pywavelets --edge zero
    // reproduces; direct convolution against FFT: 1e-10 of the peak.
    let (cwt, _) = ok(&[
        "wavelet",
        "-i",
        input,
        "-c",
        "x_n",
        "--scale-samples",
        "4,10.5,25",
        "--kernel",
        "pywavelets",
        "--edge",
        "zero",
        "--all-scales",
        "--quiet",
    ]);
    let want = reference("cwt.csv");
    let mut got = Table {
        header: Vec::new(),
        cols: Vec::new(),
    };
    for name in &want.header {
        got.header.push(name.clone());
        got.cols.push(cwt.col(name).to_vec());
    }
    assert_close(&got, &want, 1e-10, "cwt");
    // sklearn PCA (centred): a 3×3 eigenproblem against an SVD; 1e-9 of the largest value.
    let (pca, _) = ok(&["pca", "-i", input, "-c", "x_n,y_n,z_n", "--quiet"]);
    assert_close(&pca, &reference("pca.csv"), 1e-9, "pca");
}
