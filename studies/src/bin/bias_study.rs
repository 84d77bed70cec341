//! Sensor-bias states: force R² with and without them, on ideal sensors and with
//! injected MEMS-like errors; bias convergence; pass band; convergence period.
//!
//! Run: `just study-bias` (or `cargo run --release -p adhesion-studies --bin bias_study`).
//!
//! Each case: seeded 40 s run (seed 1; the bundled priors are fitted on seeds 2–3),
//! R² over 10–40 s (after the initial-convergence period). Estimator: the bundled
//! speed schedule (`ScheduledGains`, bundled tuning), with `[sensor_bias]` at its
//! defaults ("bias") or disabled ("no bias"). Injected errors (per sensor, ChaCha8 seeded
//! per run, one stream for this purpose): constant offset uniform in ±0.3 m/s²
//! (accelerometers) / ±10 mrad/s (gyros), scale factor 1 + U(±0.02), and a bias random
//! walk of density 2e-3 m/s²/√s / 1e-4 rad/s/√s (twice the design values), added to the
//! simulated readings after `Simulation::run_collect`.
use std::sync::Arc;

use contact_model::AdhesionSet;
use estimator::design::is_gyro;
use estimator::{
    EstimatorTuning, ScheduledEstimator, ScheduledGains, SensorBias, SensorLayout, SpeedSchedule,
    r_squared,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vehicle_dynamics::{Sample, Scenario, ScenarioFile, Simulation, Vehicle, VehicleParams};

const FS: f64 = 200.0;
const FROM: usize = 2000; // 10 s

fn r2(samples: &[Sample], est: &[[f64; 8]]) -> [f64; 8] {
    std::array::from_fn(|ch| {
        let t: Vec<f64> = samples[FROM..]
            .iter()
            .map(|s| {
                if ch < 4 {
                    s.truth.force_lat_n[ch]
                } else {
                    s.truth.torque_yaw_nm[ch - 4]
                }
            })
            .collect();
        let e: Vec<f64> = est[FROM..].iter().map(|x| x[ch]).collect();
        r_squared(&t, &e)
    })
}

/// Offsets, scale factors and walk added to `rows`; returns the offsets.
fn inject(rows: &mut [[f64; 14]], seed: u64) -> [f64; 14] {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xB1A5);
    let offset: [f64; 14] = std::array::from_fn(|k| {
        let a = if is_gyro(k) { 0.01 } else { 0.3 };
        rng.random_range(-a..a)
    });
    let scale: [f64; 14] = std::array::from_fn(|_| 1.0 + rng.random_range(-0.02..0.02));
    let mut walk = [0.0; 14];
    let dt = 1.0 / FS;
    for row in rows.iter_mut() {
        for k in 0..14 {
            let rho: f64 = if is_gyro(k) { 1e-4 } else { 2e-3 };
            // Gaussian increment by Box–Muller.
            let (u1, u2): (f64, f64) = (rng.random_range(1e-300..1.0), rng.random());
            let g = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
            walk[k] += rho * dt.sqrt() * g;
            row[k] = scale[k] * row[k] + offset[k] + walk[k];
        }
    }
    offset
}

fn stats(r: &[f64; 8]) -> (f64, f64) {
    (
        r.iter().copied().fold(f64::INFINITY, f64::min),
        r.iter().sum::<f64>() / 8.0,
    )
}

fn main() {
    let vehicle = Vehicle::mk3();
    let schedule = SpeedSchedule::bundled_default().expect("schedule");
    let with = EstimatorTuning::bundled_default().expect("tuning");
    let mut without = with.clone();
    without.sensor_bias = SensorBias::disabled();
    let build = |t: &EstimatorTuning| {
        Arc::new(ScheduledGains::new(&vehicle, t, &SensorLayout::all(), &schedule).expect("gains"))
    };
    let (g_with, g_without) = (build(&with), build(&without));

    let g30 = g_with.gains_for_speed(30.0);
    println!("## Pass band (30 m/s design point)\n");
    println!("| sensor | bias corner Hz |\n|---|---|");
    for &k in g30.bias_sensors() {
        println!(
            "| {} | {:.3} |",
            vehicle_dynamics::sensor_column_names()[k],
            g30.bias_corner_hz(k).unwrap_or(f64::NAN)
        );
    }
    for (v, g) in g_with.design_speeds_mps().iter().zip(g_with.gains()) {
        println!(
            "design {v} m/s: convergence period {:.1} s, acc ws1 corner {:.3} Hz, gyro ws1 corner {:.3} Hz",
            g.convergence_period_s().expect("period"),
            g.bias_corner_hz(0).unwrap_or(f64::NAN),
            g.bias_corner_hz(4).unwrap_or(f64::NAN)
        );
    }

    println!(
        "\n| condition | speed | ideal, no bias: min R² | mean | ideal, bias: min | mean | errors, no bias: min | mean | errors, bias: min | mean |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let mut per_channel = Vec::new();
    for cond in ["dry", "wet", "low", "very-low"] {
        for speed in [20.0, 30.0, 50.0] {
            let mut f = ScenarioFile::default();
            f.adhesion.default = cond.to_string();
            f.duration_s = 40.0;
            f.speed.constant_mps = Some(speed);
            let sc = Scenario::from_file(&f, VehicleParams::mk3(), AdhesionSet::presets(), None)
                .expect("scenario");
            let Ok((samples, _)) = Simulation::new(&sc).expect("sim").run_collect() else {
                println!("| {cond} | {speed} | diverged |");
                continue;
            };
            let ideal: Vec<[f64; 14]> = samples.iter().map(|s| s.sensors.values()).collect();
            let mut bad = ideal.clone();
            let offsets = inject(&mut bad, 1 + speed as u64 * 7);
            let run = |g: &Arc<ScheduledGains>, rows: &[[f64; 14]]| -> Vec<[f64; 8]> {
                ScheduledEstimator::new(g.clone())
                    .estimate_at_constant_speed(rows, speed)
                    .iter()
                    .map(|e| e.channels())
                    .collect()
            };
            let cases = [
                r2(&samples, &run(&g_without, &ideal)),
                r2(&samples, &run(&g_with, &ideal)),
                r2(&samples, &run(&g_without, &bad)),
                r2(&samples, &run(&g_with, &bad)),
            ];
            let mut line = format!("| {cond} | {speed:.0} |");
            for c in &cases {
                let (mn, me) = stats(c);
                line += &format!(" {mn:.2} | {me:.2} |");
            }
            println!("{line}");
            if speed == 30.0 {
                per_channel.push((cond, cases));
            }
            if cond == "dry" && speed == 30.0 {
                // Convergence of the bias estimates to the injected offsets (no scale or
                // walk here: offsets only), zero start vs standstill start.
                let mut off_only = ideal.clone();
                for r in &mut off_only {
                    for k in 0..14 {
                        r[k] += offsets[k];
                    }
                }
                let reference = 13;
                let conv = |est: &mut ScheduledEstimator| -> f64 {
                    let mut last_bad = 0usize;
                    for (i, r) in off_only.iter().enumerate() {
                        est.update_at_speed(r, speed);
                        let b = est.filter().bias_estimates();
                        let ok = (0..13).all(|k| {
                            let want = if is_gyro(k) {
                                offsets[k] - offsets[reference]
                            } else {
                                offsets[k]
                            };
                            let tol = if is_gyro(k) { 1e-3 } else { 0.02 };
                            (b[k] - want).abs() < tol
                        });
                        if !ok {
                            last_bad = i + 1;
                        }
                    }
                    if last_bad < off_only.len() {
                        last_bad as f64 / FS
                    } else {
                        f64::NAN
                    }
                };
                let mut at_rest = ScheduledEstimator::new(g_with.clone());
                // A 2 s standstill: the offsets plus white noise of the sensor model.
                let mut rng = ChaCha8Rng::seed_from_u64(99);
                let rest: Vec<[f64; 14]> = (0..400)
                    .map(|_| {
                        std::array::from_fn(|k| {
                            let s = if is_gyro(k) { 1e-3 } else { 0.02 };
                            let (u1, u2): (f64, f64) =
                                (rng.random_range(1e-300..1.0), rng.random());
                            offsets[k]
                                + s * (-2.0 * u1.ln()).sqrt()
                                    * (2.0 * std::f64::consts::PI * u2).cos()
                        })
                    })
                    .collect();
                let mean =
                    estimator::standstill_mean(&rest, &[0.0; 400], 0.5, 100).expect("standstill");
                at_rest.initialise_at_rest(&mean).expect("init");
                let mut est = ScheduledEstimator::new(g_with.clone());
                println!(
                    "\nconvergence (offsets only; all bias errors below 0.02 m/s² / 1 mrad/s from then on): from zero {:.1} s, from a 2 s standstill {:.1} s",
                    conv(&mut est),
                    conv(&mut at_rest)
                );
                let b = est.filter().bias_estimates();
                println!("final bias estimates vs injected (gyros relative to the body gyro):");
                for k in 0..13 {
                    let want = if is_gyro(k) {
                        offsets[k] - offsets[reference]
                    } else {
                        offsets[k]
                    };
                    println!("  {k:2}: {:+.4} vs {want:+.4}", b[k]);
                }
                println!();
            }
        }
    }
    println!("\n## Per channel at 30 m/s (R² over 10–40 s)\n");
    println!("| condition | case | F1 | F2 | F3 | F4 | M1 | M2 | M3 | M4 |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let names = [
        "ideal, no bias",
        "ideal, bias",
        "errors, no bias",
        "errors, bias",
    ];
    for (cond, cases) in per_channel {
        for (name, c) in names.iter().zip(cases) {
            let cells: Vec<String> = c.iter().map(|v| format!("{v:.2}")).collect();
            println!("| {cond} | {name} | {} |", cells.join(" | "));
        }
    }
}
