//! R² acceptance on simulated data: seeded 20 s runs at 30 m/s, full-scale irregularity,
//! default sensor noise, first 2 s discarded (settling). Seed 1: the bundled priors are
//! fitted on seeds 2–3 (`adhesion-cli fit-prior`), so these runs are held out.
//!
//! The issue's targets (every channel): ≥ 0.70 dry and wet, ≥ 0.50 low, ≥ 0.35 very low.
//!
//! * "filter" / "smoother" / "smoother 50 ms": the bundled tuning (coupled prior fitted
//!   at 30 m/s; the bundled schedule's 30 m/s point is the same prior, checked below),
//!   causal Kalman–Bucy filter and the fixed-lag smoother at 0.3 s and at 50 ms. Both
//!   smoothers reach every target (`issue_targets_smoother`); the causal filter every
//!   one but the leading wheelsets' lateral force in wet (`KNOWN_SHORTFALLS`).
//! * "per-channel filter" / "per-channel smoother": the earlier independent Gauss–Markov
//!   prior (`EstimatorTuning::default()`), kept as a comparison and held to its measured
//!   values where it misses.
//!
//! * "filter, bias states" / "smoother, bias states": the bundled tuning as shipped,
//!   with the sensor-bias random-walk states of issue #20 (`[sensor_bias]`, on by
//!   default). Every other row uses the same tuning with `sensor_bias.enabled = false`
//!   — the estimator for calibrated (ideal) sensors these targets were set for. On these
//!   ideal-sensor runs the bias states cost R² (they take part of the low-frequency
//!   force content as bias, and the 2–20 s scoring window lies inside their
//!   initial-convergence period of ≈ 15 s); their shortfalls are listed with the rest.
//!
//! Shortfalls carry the measured value and a regression floor (measured − 0.05: margin for
//! rounding-level changes in the gains, not for the physics).
#![allow(clippy::unwrap_used)]

use std::sync::Arc;

use contact_model::AdhesionSet;
use estimator::{
    Estimate, Estimator, EstimatorGains, EstimatorTuning, FixedLagSmoother, ScheduledEstimator,
    ScheduledGains, SensorLayout, SpeedSchedule, r_squared,
};
use vehicle_dynamics::{Sample, Scenario, ScenarioFile, Simulation, Vehicle, VehicleParams};

const SETTLE: usize = 400; // 2 s at 200 Hz
const CONDITIONS: [(&str, f64); 4] = [
    ("dry", 0.70),
    ("wet", 0.70),
    ("low", 0.50),
    ("very-low", 0.35),
];

/// (condition, estimator, channel 0..8, regression floor): channels that miss the
/// issue's target (measured values in the comments).
const KNOWN_SHORTFALLS: &[(&str, &str, usize, f64)] = &[
    ("wet", "filter", 0, 0.55), // measured 0.608
    ("wet", "filter", 2, 0.63), // measured 0.688
    // The per-channel Gauss–Markov prior, for comparison:
    ("dry", "per-channel filter", 0, 0.32),   // measured 0.376
    ("dry", "per-channel filter", 2, 0.32),   // measured 0.370
    ("wet", "per-channel filter", 0, 0.31),   // measured 0.365
    ("wet", "per-channel filter", 2, 0.19),   // measured 0.249
    ("wet", "per-channel smoother", 0, 0.55), // measured 0.600
    ("wet", "per-channel smoother", 2, 0.61), // measured 0.667
    ("very-low", "per-channel filter", 4, 0.19), // measured 0.246 (M1)
    // The shipped tuning with sensor-bias states, on ideal sensors (issue #20):
    ("wet", "filter, bias states", 0, 0.56), // measured 0.617 (0.608 without bias states)
    ("wet", "filter, bias states", 2, 0.56), // measured 0.616 (0.688 without)
];

fn run(cond: &str) -> Vec<Sample> {
    let mut f = ScenarioFile::default();
    f.adhesion.default = cond.to_string();
    f.duration_s = 20.0;
    f.seed = 1;
    assert_eq!(f.speed.constant_mps, Some(30.0), "the runs are at 30 m/s");
    let sc = Scenario::from_file(&f, VehicleParams::mk3(), AdhesionSet::presets(), None).unwrap();
    Simulation::new(&sc).unwrap().run_collect().unwrap().0
}

fn r2(samples: &[Sample], est: &[Estimate]) -> [f64; 8] {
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

/// Per condition: (condition, target, [(estimator, R² of the 8 channels)]).
type R2Row = (&'static str, f64, Vec<(&'static str, [f64; 8])>);

fn all_r2() -> Vec<R2Row> {
    let vehicle = Vehicle::mk3();
    let shipped = EstimatorTuning::bundled_default().unwrap();
    assert!(
        shipped.sensor_bias.enabled,
        "the shipped tuning has bias states"
    );
    let mut bundled = shipped.clone();
    bundled.sensor_bias.enabled = false;
    let with_bias =
        Arc::new(EstimatorGains::new(&vehicle, &shipped, &SensorLayout::all()).unwrap());
    let gains = Arc::new(EstimatorGains::new(&vehicle, &bundled, &SensorLayout::all()).unwrap());
    let mut per_channel_tuning = EstimatorTuning::default();
    per_channel_tuning.sensor_bias.enabled = false;
    let per_channel =
        Arc::new(EstimatorGains::new(&vehicle, &per_channel_tuning, &SensorLayout::all()).unwrap());
    let sched = Arc::new(
        ScheduledGains::new(
            &vehicle,
            &bundled,
            &SensorLayout::all(),
            &SpeedSchedule::bundled_default().unwrap(),
        )
        .unwrap(),
    );
    CONDITIONS
        .iter()
        .map(|&(cond, target)| {
            let samples = run(cond);
            let rows: Vec<[f64; 14]> = samples.iter().map(|s| s.sensors.values()).collect();
            let filt = Estimator::new(gains.clone()).estimate(&rows);
            // The scenario's speed is 30 m/s (checked in `run`): the schedule's 30 m/s
            // point is the bundled tuning's prior, so the scheduled filter is the same.
            let sfilt =
                ScheduledEstimator::new(sched.clone()).estimate_at_constant_speed(&rows, 30.0);
            assert_eq!(filt, sfilt, "schedule at 30 m/s = bundled tuning");
            let smooth = FixedLagSmoother::new(gains.clone(), 60)
                .unwrap()
                .smooth(&rows);
            let short = FixedLagSmoother::new(gains.clone(), 10)
                .unwrap()
                .smooth(&rows);
            let pfilt = Estimator::new(per_channel.clone()).estimate(&rows);
            let psmooth = FixedLagSmoother::new(per_channel.clone(), 60)
                .unwrap()
                .smooth(&rows);
            let bfilt = Estimator::new(with_bias.clone()).estimate(&rows);
            let bsmooth = FixedLagSmoother::new(with_bias.clone(), 60)
                .unwrap()
                .smooth(&rows);
            (
                cond,
                target,
                vec![
                    ("filter", r2(&samples, &filt)),
                    ("smoother", r2(&samples, &smooth)),
                    ("smoother 50 ms", r2(&samples, &short)),
                    ("per-channel filter", r2(&samples, &pfilt)),
                    ("per-channel smoother", r2(&samples, &psmooth)),
                    ("filter, bias states", r2(&samples, &bfilt)),
                    ("smoother, bias states", r2(&samples, &bsmooth)),
                ],
            )
        })
        .collect()
}

#[test]
fn r2_acceptance_with_known_shortfalls() {
    let mut failures = Vec::new();
    for (cond, target, rows) in all_r2() {
        for (kind, vals) in rows {
            eprintln!("{cond:>9} {kind:>20}: {vals:.3?}");
            for (ch, &v) in vals.iter().enumerate() {
                let floor = KNOWN_SHORTFALLS
                    .iter()
                    .find(|s| s.0 == cond && s.1 == kind && s.2 == ch)
                    .map_or(target, |s| s.3);
                if v < floor {
                    failures.push(format!("{cond} {kind} channel {ch}: R² {v:.3} < {floor}"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The issue's targets on every channel, with the bundled prior and the fixed-lag
/// smoother at 0.3 s and at 50 ms (10 samples: a live estimate 50 ms late).
#[test]
fn issue_targets_smoother() {
    for (cond, target, rows) in all_r2() {
        for kind in ["smoother", "smoother 50 ms"] {
            let smooth = rows.iter().find(|r| r.0 == kind).unwrap().1;
            for (ch, &v) in smooth.iter().enumerate() {
                assert!(v >= target, "{cond} {kind} channel {ch}: {v:.3} < {target}");
            }
        }
    }
}
