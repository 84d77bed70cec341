//! R² of the estimator against the simulation's truth over conditions × speeds ×
//! irregularity scales × sensor-noise levels; prints a Markdown table.
//!
//! Run: `just study-r2-table` (or `cargo run --release -p adhesion-studies --bin r2_table`).
//!
//! Each case: seeded 30 s run (seed 1; the bundled priors are fitted on seeds 2–3), first
//! 2 s discarded (filter settling); the sensor noise of the tuning is set to the simulated
//! noise (the sensor model is known). "per-channel": the independent Gauss–Markov prior
//! (`EstimatorTuning::default()`, one prior for every speed), the earlier default.
//! "coupled": the bundled estimator — the speed schedule of coupled priors
//! (`ScheduledEstimator::update_at_speed` with the run's speed; at 30 m/s the bundled
//! tuning's prior). "filter" is the causal Kalman–Bucy filter (exact ZOH), "smoother" the
//! fixed-lag smoother with a 0.3 s lag (60 samples) on the same gains (for the schedule,
//! `ScheduledGains::gains_for_speed`).
use std::sync::Arc;

use contact_model::AdhesionSet;
use estimator::{
    Estimate, Estimator, EstimatorGains, EstimatorTuning, FixedLagSmoother, ScheduledEstimator,
    ScheduledGains, SensorLayout, SpeedSchedule, r_squared,
};
use vehicle_dynamics::{Sample, Scenario, ScenarioFile, Simulation, Vehicle, VehicleParams};

const SETTLE: usize = 400;

fn r2_all(samples: &[Sample], est: &[Estimate]) -> [f64; 8] {
    std::array::from_fn(|ch| {
        let t: Vec<f64> = samples[SETTLE..]
            .iter()
            .map(|s| {
                if ch < 4 {
                    s.truth.force_lat_n[ch]
                } else {
                    s.truth.torque_yaw_nm[ch - 4]
                }
            })
            .collect();
        let e: Vec<f64> = est[SETTLE..].iter().map(|x| x.channels()[ch]).collect();
        r_squared(&t, &e)
    })
}

fn fmt(r: &[f64; 8]) -> String {
    let min = r.iter().copied().fold(f64::INFINITY, f64::min);
    let (k, _) = r.iter().enumerate().fold(
        (0, f64::INFINITY),
        |a, (i, &v)| if v < a.1 { (i, v) } else { a },
    );
    let name = if k < 4 {
        format!("F{}", k + 1)
    } else {
        format!("M{}", k - 3)
    };
    let mean = r.iter().sum::<f64>() / 8.0;
    format!("{min:.2} ({name}) | {mean:.2}")
}

fn main() {
    let vehicle = Vehicle::mk3();
    println!(
        "| condition | speed m/s | irregularity | noise | per-channel filter min R² (channel) | mean | per-channel smoother min R² (channel) | mean | **coupled filter** min R² (channel) | mean | **coupled smoother** min R² (channel) | mean |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let schedule = SpeedSchedule::bundled_default().expect("bundled schedule");
    for noise in [1.0, 0.3, 0.1] {
        let mut tuning = EstimatorTuning::default();
        tuning.sensors.accel_noise_mps2 *= noise;
        tuning.sensors.gyro_noise_radps *= noise;
        let gains =
            Arc::new(EstimatorGains::new(&vehicle, &tuning, &SensorLayout::all()).expect("gains"));
        let mut bundled = EstimatorTuning::bundled_default().expect("bundled tuning");
        bundled.sensors = tuning.sensors;
        let sched = Arc::new(
            ScheduledGains::new(&vehicle, &bundled, &SensorLayout::all(), &schedule)
                .expect("scheduled gains"),
        );
        for cond in ["dry", "wet", "low", "very-low"] {
            for speed in [20.0, 30.0, 50.0] {
                for scale in [0.5, 1.0, 2.0] {
                    let mut f = ScenarioFile::default();
                    f.adhesion.default = cond.to_string();
                    f.duration_s = 30.0;
                    f.speed.constant_mps = Some(speed);
                    f.irregularity.scale = scale;
                    f.sensors.accel_noise_mps2 *= noise;
                    f.sensors.gyro_noise_radps *= noise;
                    let sc =
                        Scenario::from_file(&f, VehicleParams::mk3(), AdhesionSet::presets(), None)
                            .expect("scenario");
                    let Ok((samples, _)) = Simulation::new(&sc).expect("sim").run_collect() else {
                        println!(
                            "| {cond} | {speed} | {scale} | ×{noise} | diverged | | | | | | | |"
                        );
                        continue;
                    };
                    let rows: Vec<[f64; 14]> = samples.iter().map(|s| s.sensors.values()).collect();
                    let filt = Estimator::new(gains.clone()).estimate(&rows);
                    let smooth = FixedLagSmoother::new(gains.clone(), 60)
                        .expect("smoother")
                        .smooth(&rows);
                    let sfilt = ScheduledEstimator::new(sched.clone())
                        .estimate_at_constant_speed(&rows, speed);
                    let ssmooth = FixedLagSmoother::new(sched.gains_for_speed(speed).clone(), 60)
                        .expect("smoother")
                        .smooth(&rows);
                    println!(
                        "| {cond} | {speed:.0} | {scale} | ×{noise} | {} | {} | {} | {} |",
                        fmt(&r2_all(&samples, &filt)),
                        fmt(&r2_all(&samples, &smooth)),
                        fmt(&r2_all(&samples, &sfilt)),
                        fmt(&r2_all(&samples, &ssmooth))
                    );
                }
            }
        }
    }
}
