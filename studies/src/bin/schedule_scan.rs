//! The scan behind `fixtures/estimator/speed_schedule.toml`: per design speed, every
//! Gauss–Markov prior of a grid, on seeded 30 s training runs (every adhesion condition
//! × irregularity ×0.5/×1/×2, default noise), the causal filter's minimum R² over the 8
//! channels of each run.
//!
//! Run: `SEED=2 SPEEDS=20,25,30,40,50 just study-schedule-scan`
//! (or `SEED=2 SPEEDS=20,25,30,40,50 cargo run --release -p adhesion-studies --bin schedule_scan`).
//!
//! Grids by `TAUS`, `LEADS`, `TRAILS`, `TORQUES`, `TQRATIOS` (leading/trailing torque
//! prior ratio) (comma lists; defaults: the scan in docs/estimator.md); `SMOOTHER=1` adds
//! `SROW ... ratio r2...` lines for the 0.3 s smoother. Seed 2 is for training: `r2_table` evaluates on seed 1. Prints the
//! truth rms per run and one `ROW speed tau lead trail torque r2...` line per prior to
//! stderr (12 minimum R², runs in the order dry, wet, low, very low × ×0.5, ×1, ×2), the
//! best priors by worst run and by margin to the targets at ×1 to stdout.
use std::sync::Arc;

use contact_model::AdhesionSet;
use estimator::{Estimator, EstimatorGains, EstimatorTuning, SensorLayout, r_squared};
use vehicle_dynamics::{Scenario, ScenarioFile, Simulation, Vehicle, VehicleParams};

const SETTLE: usize = 400;
type Case = (String, f64, Vec<[f64; 14]>, Vec<[f64; 8]>);

fn main() {
    let seed: u64 = std::env::var("SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2);
    let speeds: Vec<f64> = std::env::var("SPEEDS")
        .unwrap_or("20,30,50".into())
        .split(',')
        .map(|s| s.parse().expect("speed"))
        .collect();
    let grid = |name: &str, default: &str| -> Vec<f64> {
        std::env::var(name)
            .unwrap_or(default.into())
            .split(',')
            .map(|s| s.parse().expect("number"))
            .collect()
    };
    let taus = grid("TAUS", "0.02,0.03,0.05,0.08,0.12,0.2");
    let leads = grid("LEADS", "50,100,200,300,450");
    let trails = grid("TRAILS", "400,800,1200,1800");
    let torques = grid("TORQUES", "300,500,700,1000,1500,2000");
    // Leading-wheelset torque prior as a fraction of the trailing one's.
    let tq_ratios = grid("TQRATIOS", "1");
    let with_smoother = std::env::var("SMOOTHER").is_ok();
    let vehicle = Vehicle::mk3();
    for &speed in &speeds {
        let t0 = std::time::Instant::now();
        let mut cases: Vec<Case> = Vec::new();
        for cond in ["dry", "wet", "low", "very-low"] {
            for scale in [0.5, 1.0, 2.0] {
                let mut f = ScenarioFile::default();
                f.adhesion.default = cond.to_string();
                f.duration_s = 30.0;
                f.seed = seed;
                f.speed.constant_mps = Some(speed);
                f.irregularity.scale = scale;
                let sc =
                    Scenario::from_file(&f, VehicleParams::mk3(), AdhesionSet::presets(), None)
                        .expect("scenario");
                let (s, _) = Simulation::new(&sc)
                    .expect("sim")
                    .run_collect()
                    .expect("run");
                let rows = s.iter().map(|x| x.sensors.values()).collect();
                let tr = s
                    .iter()
                    .map(|x| {
                        let mut c = [0.0; 8];
                        c[..4].copy_from_slice(&x.truth.force_lat_n);
                        c[4..].copy_from_slice(&x.truth.torque_yaw_nm);
                        c
                    })
                    .collect();
                cases.push((cond.to_string(), scale, rows, tr));
            }
        }
        // truth rms
        for c in &cases {
            let rms: Vec<f64> = (0..8)
                .map(|ch| {
                    let v: Vec<f64> = c.3[SETTLE..].iter().map(|r| r[ch]).collect();
                    let m = v.iter().sum::<f64>() / v.len() as f64;
                    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
                })
                .collect();
            eprintln!("V{speed} {} x{} rms {:.0?}", c.0, c.1, rms);
        }
        eprintln!("sim {:?}", t0.elapsed());
        let mut results = Vec::new();
        for &tau in &taus {
            for &lead in &leads {
                for &trail in &trails {
                    for &m in &torques {
                        for &tq in &tq_ratios {
                            let mut t = EstimatorTuning::default();
                            t.force_model.correlation_time_s = tau;
                            t.force_model.force_rms_n = [lead, trail, lead, trail];
                            t.force_model.torque_rms_nm = [m * tq, m, m * tq, m];
                            let Ok(g) = EstimatorGains::new(&vehicle, &t, &SensorLayout::all())
                            else {
                                continue;
                            };
                            let g = Arc::new(g);
                            let mut worst = f64::INFINITY; // over all
                            let mut worst1 = f64::INFINITY; // margin to target at scale 1
                            let mut per = Vec::new();
                            let mut per_s = Vec::new();
                            for c in &cases {
                                let est = Estimator::new(g.clone()).estimate(&c.2);
                                let mut mn = f64::INFINITY;
                                for ch in 0..8 {
                                    let tr: Vec<f64> =
                                        c.3[SETTLE..].iter().map(|r| r[ch]).collect();
                                    let e: Vec<f64> =
                                        est[SETTLE..].iter().map(|x| x.channels()[ch]).collect();
                                    mn = mn.min(r_squared(&tr, &e));
                                }
                                worst = worst.min(mn);
                                if c.1 == 1.0 {
                                    let tg = match c.0.as_str() {
                                        "dry" | "wet" => 0.7,
                                        "low" => 0.5,
                                        _ => 0.35,
                                    };
                                    worst1 = worst1.min(mn - tg);
                                }
                                per.push(mn);
                                if with_smoother {
                                    let sm = estimator::FixedLagSmoother::new(g.clone(), 60)
                                        .expect("smoother")
                                        .smooth(&c.2);
                                    let mut ms = f64::INFINITY;
                                    for ch in 0..8 {
                                        let tr: Vec<f64> =
                                            c.3[SETTLE..].iter().map(|r| r[ch]).collect();
                                        let e: Vec<f64> =
                                            sm[SETTLE..].iter().map(|x| x.channels()[ch]).collect();
                                        ms = ms.min(r_squared(&tr, &e));
                                    }
                                    per_s.push(ms);
                                }
                            }
                            eprintln!(
                                "ROW {speed} {tau} {lead} {trail} {m} {}",
                                per.iter()
                                    .map(|v| format!("{v:.4}"))
                                    .collect::<Vec<_>>()
                                    .join(" ")
                            );
                            if with_smoother {
                                eprintln!(
                                    "SROW {speed} {tau} {lead} {trail} {m} {tq} {}",
                                    per_s
                                        .iter()
                                        .map(|v| format!("{v:.4}"))
                                        .collect::<Vec<_>>()
                                        .join(" ")
                                );
                            }
                            results.push((worst, worst1, tau, lead, trail, m, per));
                        }
                    }
                }
            }
        }
        results.sort_by(|a, b| b.0.total_cmp(&a.0));
        println!("== speed {speed}: best by worst over all cases");
        for r in results.iter().take(8) {
            println!(
                "worst {:.3} margin1 {:.3} tau {} lead {} trail {} m {} per {:.2?}",
                r.0, r.1, r.2, r.3, r.4, r.5, r.6
            );
        }
        results.sort_by(|a, b| b.1.total_cmp(&a.1));
        println!("== speed {speed}: best by margin at scale 1");
        for r in results.iter().take(8) {
            println!(
                "worst {:.3} margin1 {:.3} tau {} lead {} trail {} m {} per {:.2?}",
                r.0, r.1, r.2, r.3, r.4, r.5, r.6
            );
        }
        eprintln!("speed done {:?}", t0.elapsed());
    }
}
