//! Study behind the coupled force prior (docs/estimator.md, "Coupled prior"):
//! priors fitted per adhesion condition and pooled, cross-evaluated; the lag distance and
//! the run weighting of the pooled fit.
//!
//! Run: `just study-prior` (or `cargo run --release -p adhesion-studies --bin prior_study`);
//! `SPEED=20 TSEEDS=1 just study-prior` for the options below.
//!
//! Training: seeds 2–3, 60 s, 30 m/s (or `SPEED`), irregularity ×1. Test: seeds 1, 6, 7
//! (`TSEEDS`), 30 s, first 2 s discarded. Prints the minimum R² over the 8 channels of the
//! causal filter and of the 0.3 s smoother.
use std::sync::Arc;

use contact_model::AdhesionSet;
use estimator::{
    Estimate, Estimator, EstimatorGains, EstimatorTuning, FixedLagSmoother, PriorFitOptions,
    RunWeighting, SensorLayout, fit_coupled_prior, r_squared,
};
use vehicle_dynamics::{Scenario, ScenarioFile, Simulation, Vehicle, VehicleParams};

const SETTLE: usize = 400;
const CONDITIONS: [&str; 4] = ["dry", "wet", "low", "very-low"];

struct Run {
    rows: Vec<[f64; 14]>,
    truth: Vec<[f64; 8]>,
}

fn sim(cond: &str, seed: u64, speed: f64, dur: f64) -> Run {
    let mut f = ScenarioFile::default();
    f.adhesion.default = cond.to_string();
    f.duration_s = dur;
    f.seed = seed;
    f.speed.constant_mps = Some(speed);
    let sc = Scenario::from_file(&f, VehicleParams::mk3(), AdhesionSet::presets(), None)
        .expect("scenario");
    let (s, _) = Simulation::new(&sc)
        .expect("sim")
        .run_collect()
        .expect("run");
    Run {
        rows: s.iter().map(|x| x.sensors.values()).collect(),
        truth: s
            .iter()
            .map(|x| {
                let mut c = [0.0; 8];
                c[..4].copy_from_slice(&x.truth.force_lat_n);
                c[4..].copy_from_slice(&x.truth.torque_yaw_nm);
                c
            })
            .collect(),
    }
}

fn min_r2(run: &Run, est: &[Estimate]) -> f64 {
    (0..8)
        .map(|ch| {
            let t: Vec<f64> = run.truth[SETTLE..].iter().map(|r| r[ch]).collect();
            let e: Vec<f64> = est[SETTLE..].iter().map(|x| x.channels()[ch]).collect();
            r_squared(&t, &e)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Gains of the prior fitted at the first lag of `lags_m` that has a real logarithm
/// (and the lag used).
fn gains(
    vehicle: &Vehicle,
    train: &[&Run],
    lags_m: &[f64],
    speed: f64,
    w: RunWeighting,
) -> Option<(Arc<EstimatorGains>, f64)> {
    let data: Vec<&[[f64; 8]]> = train.iter().map(|r| &r.truth[SETTLE..]).collect();
    lags_m.iter().find_map(|&lag| {
        let opts = PriorFitOptions::from_distance(lag, speed).with_weighting(w);
        let fit = fit_coupled_prior(&data, 0.005, &opts).ok()?;
        let mut t = EstimatorTuning::default();
        t.force_model.coupled = Some(fit.prior);
        let g = EstimatorGains::new(vehicle, &t, &SensorLayout::all()).ok()?;
        Some((Arc::new(g), lag))
    })
}

/// "filter / smoother" minimum R² per test condition, per test seed.
fn evaluate(g: &Arc<EstimatorGains>, tests: &[(u64, Vec<Run>)]) -> String {
    tests
        .iter()
        .map(|(seed, runs)| {
            let cells: Vec<String> = runs
                .iter()
                .map(|r| {
                    let f = min_r2(r, &Estimator::new(g.clone()).estimate(&r.rows));
                    let s = min_r2(
                        r,
                        &FixedLagSmoother::new(g.clone(), 60)
                            .expect("smoother")
                            .smooth(&r.rows),
                    );
                    format!("{f:.2}/{s:.2}")
                })
                .collect();
            format!("seed {seed}: {}", cells.join(" "))
        })
        .collect::<Vec<_>>()
        .join(" | ")
}

fn main() {
    let speed: f64 = std::env::var("SPEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(30.0);
    let tseeds: Vec<u64> = std::env::var("TSEEDS")
        .unwrap_or("1,6,7".into())
        .split(',')
        .map(|s| s.parse().expect("seed"))
        .collect();
    let vehicle = Vehicle::mk3();
    let train: Vec<Vec<Run>> = CONDITIONS
        .iter()
        .map(|c| vec![sim(c, 2, speed, 62.0), sim(c, 3, speed, 62.0)])
        .collect();
    let tests: Vec<(u64, Vec<Run>)> = tseeds
        .iter()
        .map(|&s| {
            (
                s,
                CONDITIONS.iter().map(|c| sim(c, s, speed, 30.0)).collect(),
            )
        })
        .collect();
    println!(
        "min R² filter/smoother on {:?} at {speed} m/s, per test seed",
        CONDITIONS
    );
    for (ci, c) in CONDITIONS.iter().enumerate() {
        let refs: Vec<&Run> = train[ci].iter().collect();
        match gains(
            &vehicle,
            &refs,
            &[1.5, 1.2, 0.9, 0.6, 0.3],
            speed,
            RunWeighting::InverseRms,
        ) {
            Some((g, lag)) => println!(
                "prior fitted on {c:8} (lag {lag} m): {}",
                evaluate(&g, &tests)
            ),
            None => println!("prior fitted on {c:8}: no lag down to 0.3 m has a real logarithm"),
        }
    }
    let all: Vec<&Run> = train.iter().flatten().collect();
    for w in [RunWeighting::Equal, RunWeighting::InverseRms] {
        for lag_m in [0.9, 1.2, 1.5, 1.8, 2.4] {
            match gains(&vehicle, &all, &[lag_m], speed, w) {
                Some((g, _)) => println!("pooled, {w:?}, lag {lag_m} m: {}", evaluate(&g, &tests)),
                None => println!("pooled, {w:?}, lag {lag_m} m: no real logarithm"),
            }
        }
    }
    let per_channel = Arc::new(
        EstimatorGains::new(&vehicle, &EstimatorTuning::default(), &SensorLayout::all())
            .expect("gains"),
    );
    println!(
        "per-channel Gauss–Markov default: {}",
        evaluate(&per_channel, &tests)
    );
}
