//! Speed schedule: TOML, selection of the design point, a naive control (the scheduled
//! filter against plain `Estimator`s switched by hand), state kept across switches.
#![allow(clippy::unwrap_used)]

use std::sync::Arc;

use estimator::{
    Estimate, Estimator, EstimatorError, EstimatorGains, EstimatorTuning, N_SENSORS, SchedulePoint,
    ScheduledEstimator, ScheduledGains, SensorLayout, SpeedSchedule,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vehicle_dynamics::Vehicle;

/// Seeded sensor rows of plausible size (0.1 m/s², 0.01 rad/s).
fn random_rows(seed: u64, n: usize) -> Vec<[f64; N_SENSORS]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            std::array::from_fn(|k| {
                let s = if estimator::design::is_gyro(k) {
                    0.01
                } else {
                    0.1
                };
                s * rng.random_range(-1.0..1.0)
            })
        })
        .collect()
}

fn sched_gains() -> Arc<ScheduledGains> {
    Arc::new(
        ScheduledGains::new(
            &Vehicle::mk3(),
            &EstimatorTuning::default(),
            &SensorLayout::all(),
            &SpeedSchedule::bundled_default().unwrap(),
        )
        .unwrap(),
    )
}

#[test]
fn bundled_schedule_parses_and_round_trips() {
    let s = SpeedSchedule::bundled_default().unwrap();
    assert!(s.point.len() >= 2);
    let text = toml::to_string(&s).unwrap();
    assert_eq!(SpeedSchedule::from_toml_str(&text).unwrap(), s);
}

/// The bundled schedule and tuning record the bundled Mk3 (they were fitted on it) and
/// keep the record through a TOML round trip; a record is both keys or neither; a
/// per-channel prior without a record is not vehicle-specific, a coupled one is.
#[test]
fn schedules_and_tunings_record_their_vehicle() {
    let mk3 = Vehicle::mk3().id();
    let s = SpeedSchedule::bundled_default().unwrap();
    assert_eq!(s.vehicle(), Some(mk3.clone()));
    let t = EstimatorTuning::bundled_default().unwrap();
    assert_eq!(t.vehicle(), Some(mk3.clone()));
    let again = EstimatorTuning::from_toml_str(&t.to_toml_string()).unwrap();
    assert_eq!(again.vehicle(), Some(mk3.clone()));
    assert!(s.is_vehicle_specific() && t.is_vehicle_specific());

    let plain = EstimatorTuning::default();
    assert_eq!(plain.vehicle(), None);
    assert!(!plain.is_vehicle_specific());
    assert!(plain.clone().with_vehicle(&mk3).is_vehicle_specific());
    let mut coupled = plain.clone();
    coupled.force_model.coupled = t.force_model.coupled;
    assert!(coupled.is_vehicle_specific());

    let p = SchedulePoint::new(30.0, 0.05, [300.0; 4], [1000.0; 4]);
    let hand = SpeedSchedule::new(vec![p]).unwrap();
    assert!(!hand.is_vehicle_specific());
    let bound = hand.clone().with_vehicle(&mk3);
    assert_eq!(bound.vehicle(), Some(mk3.clone()));
    let text = toml::to_string(&bound).unwrap();
    assert!(
        text.contains(&format!("vehicle_fingerprint = \"{}\"", mk3.fingerprint())),
        "{text}"
    );
    assert_eq!(SpeedSchedule::from_toml_str(&text).unwrap(), bound);

    let point = "[[point]]\nspeed_mps = 30.0\ncorrelation_time_s = 0.05\nforce_rms_n = [1.0, 1.0, 1.0, 1.0]\ntorque_rms_nm = [1.0, 1.0, 1.0, 1.0]\n";
    for (head, needle) in [
        ("vehicle_name = \"x\"\n", "vehicle_fingerprint is missing"),
        (
            "vehicle_fingerprint = \"0123456789abcdef\"\n",
            "vehicle_name is missing",
        ),
        (
            "vehicle_name = \"x\"\nvehicle_fingerprint = \"0123\"\n",
            "16 hexadecimal digits",
        ),
    ] {
        let e = SpeedSchedule::from_toml_str(&format!("{head}{point}"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{e}");
        let e = EstimatorTuning::from_toml_str(head)
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{e}");
    }
}

#[test]
fn schedule_rejects_bad_input() {
    let p = |v: f64, tau: f64| SchedulePoint::new(v, tau, [300.0; 4], [1000.0; 4]);
    // Out of order.
    let e = SpeedSchedule::new(vec![p(30.0, 0.05), p(20.0, 0.05)]).unwrap_err();
    assert!(matches!(
        e,
        EstimatorError::InvalidTuning { field: "point.speed_mps", value, .. } if value == 20.0
    ));
    // Correlation time out of range, named without the `force_model.` prefix.
    let e = SpeedSchedule::new(vec![p(30.0, 20.0)]).unwrap_err();
    assert!(matches!(
        e,
        EstimatorError::InvalidTuning { field: "correlation_time_s", value, .. } if value == 20.0
    ));
    assert!(SpeedSchedule::new(vec![]).is_err());
    // Unknown key.
    let e = SpeedSchedule::from_toml_str(
        "[[point]]\nspeed_mps = 30.0\ncorrelation_time_s = 0.05\nforce_rms_n = [1.0, 1.0, 1.0, 1.0]\ntorque_rms_nm = [1.0, 1.0, 1.0, 1.0]\nbogus = 1\n",
    )
    .unwrap_err();
    assert!(matches!(e, EstimatorError::TuningToml { .. }));
}

#[test]
fn nearest_design_point() {
    let g = sched_gains();
    let v = g.design_speeds_mps().to_vec();
    for (k, &s) in v.iter().enumerate() {
        assert_eq!(g.index_for_speed(s), Some(k));
        // Just below the midpoint to the next point: still this one.
        if k + 1 < v.len() {
            let mid = 0.5 * (s + v[k + 1]);
            assert_eq!(g.index_for_speed(mid - 1e-9), Some(k));
            assert_eq!(g.index_for_speed(mid + 1e-9), Some(k + 1));
        }
    }
    assert_eq!(g.index_for_speed(0.0), Some(0));
    assert_eq!(g.index_for_speed(1e3), Some(v.len() - 1));
    assert_eq!(g.index_for_speed(f64::NAN), None);
    assert_eq!(g.index_for_speed(-1.0), None);
}

/// Naive control: plain filters on each design point's gains, the state handed over by
/// hand at each switch, give the scheduled filter's output exactly (same arithmetic).
#[test]
fn scheduled_matches_hand_switched_filters() {
    let g = sched_gains();
    let v = g.design_speeds_mps().to_vec();
    let rows = random_rows(7, 600);
    // A speed profile that visits every design point and back, plus NaN speeds.
    let speeds: Vec<f64> = (0..rows.len())
        .map(|i| {
            if i % 97 == 5 {
                f64::NAN
            } else {
                let x = i as f64 / rows.len() as f64;
                v[0] + (v[v.len() - 1] - v[0]) * (std::f64::consts::PI * 2.0 * x).sin().abs()
            }
        })
        .collect();
    let mut sched = ScheduledEstimator::new(g.clone());
    let mut out = vec![Estimate::default(); rows.len()];
    sched
        .estimate_at_speed_into(&rows, &speeds, &mut out)
        .unwrap();

    // Naive: one independent filter state vector propagated with whichever gains apply.
    let mut active = 0;
    let mut state = vec![0.0; g.gains()[0].n_states()];
    let mut switches = 0;
    for (i, (row, &s)) in rows.iter().zip(&speeds).enumerate() {
        if s.is_finite() {
            let k = (0..v.len())
                .min_by(|&a, &b| (v[a] - s).abs().total_cmp(&(v[b] - s).abs()))
                .unwrap();
            if k != active {
                switches += 1;
                active = k;
            }
        }
        let mut f = Estimator::new(g.gains()[active].clone());
        f.set_state(&state).unwrap();
        let e = f.update(row);
        state.copy_from_slice(f.state());
        assert_eq!(e, out[i], "row {i}");
    }
    assert!(switches >= 2 * (v.len() - 1), "profile visits every point");
}

#[test]
fn constant_speed_equals_plain_filter() {
    let g = sched_gains();
    let rows = random_rows(3, 300);
    for &s in g.design_speeds_mps() {
        let a = ScheduledEstimator::new(g.clone()).estimate_at_constant_speed(&rows, s);
        let b = Estimator::new(g.gains_for_speed(s).clone()).estimate(&rows);
        assert_eq!(a, b);
    }
    // The 30 m/s point differs from the unscheduled default only in its prior.
    let plain = EstimatorGains::new(
        &Vehicle::mk3(),
        &EstimatorTuning::default(),
        &SensorLayout::all(),
    )
    .unwrap();
    assert_eq!(plain.n_states(), g.gains_for_speed(30.0).n_states());
}

#[test]
fn batch_length_and_reset() {
    let g = sched_gains();
    let rows = random_rows(1, 10);
    let mut s = ScheduledEstimator::new(g);
    let mut out = vec![Estimate::default(); 10];
    assert!(matches!(
        s.estimate_at_speed_into(&rows, &[30.0; 9], &mut out),
        Err(EstimatorError::BatchLength { .. })
    ));
    let a = s.estimate_at_constant_speed(&rows, 40.0);
    assert_eq!(s.active_design_speed_mps(), 40.0);
    s.reset();
    let b = s.estimate_at_constant_speed(&rows, 40.0);
    assert_eq!(a, b);
}

#[test]
fn send_sync() {
    fn check<T: Send + Sync>() {}
    check::<ScheduledGains>();
    check::<ScheduledEstimator>();
    check::<SpeedSchedule>();
}

/// The scheduled smoother against plain `FixedLagSmoother`s (naive control): at a constant
/// speed it is the smoother of that design point; across a speed change each sample's
/// estimate is the smoother of the point chosen at that sample, bit for bit; streaming
/// (`push_at_speed` + `finish`) equals the batch.
#[test]
fn scheduled_smoother_matches_plain_smoothers() {
    let g = sched_gains();
    let lag = 12;
    let rows = random_rows(21, 300);
    let plain = |v: f64| {
        estimator::FixedLagSmoother::new(g.gains_for_speed(v).clone(), lag)
            .unwrap()
            .smooth(&rows)
    };
    let mut out = vec![Estimate::default(); rows.len()];
    let mut s = estimator::ScheduledSmoother::new(g.clone(), lag).unwrap();
    s.smooth_at_speed_into(&rows, &[30.0; 300], &mut out)
        .unwrap();
    assert_eq!(out, plain(30.0));
    // 20 m/s for 150 samples, then 50 m/s (and a NaN speed keeping 50 m/s).
    let mut speeds: Vec<f64> = (0..300)
        .map(|i| if i < 150 { 20.0 } else { 50.0 })
        .collect();
    speeds[200] = f64::NAN;
    let (p20, p50) = (plain(20.0), plain(50.0));
    let mut s = estimator::ScheduledSmoother::new(g.clone(), lag).unwrap();
    let mut stream = Vec::new();
    for (r, &v) in rows.iter().zip(&speeds) {
        if let Some(e) = s.push_at_speed(r, v) {
            stream.push(e);
        }
    }
    assert_eq!(stream.len(), rows.len() - lag);
    assert_eq!(s.pending(), lag);
    s.finish(|e| stream.push(e));
    assert_eq!(s.pending(), 0);
    for (i, e) in stream.iter().enumerate() {
        let want = if i < 150 { &p20[i] } else { &p50[i] };
        assert_eq!(e, want, "sample {i}");
    }
    assert_ne!(p20[100], p50[100], "the two design points differ");
    let mut batch = vec![Estimate::default(); rows.len()];
    estimator::ScheduledSmoother::new(g.clone(), lag)
        .unwrap()
        .smooth_at_speed_into(&rows, &speeds, &mut batch)
        .unwrap();
    assert_eq!(batch, stream);
    // Lengths must match; lag 0 refused.
    let mut short = vec![Estimate::default(); 3];
    assert!(
        estimator::ScheduledSmoother::new(g.clone(), lag)
            .unwrap()
            .smooth_at_speed_into(&rows, &speeds, &mut short)
            .is_err()
    );
    assert!(estimator::ScheduledSmoother::new(g, 0).is_err());
}
