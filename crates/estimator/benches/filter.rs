#![allow(missing_docs)]
//! Estimator throughput (samples/s on one core) and gain computation time.
//!
//! `CARGO_TARGET_DIR=/work/target-estimator cargo bench -p estimator --bench filter -- --warm-up-time 1 --measurement-time 2`

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use estimator::{
    Estimator, EstimatorGains, EstimatorTuning, FixedLagSmoother, ScheduledEstimator,
    ScheduledGains, ScheduledSmoother, SensorLayout, SpeedSchedule,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vehicle_dynamics::Vehicle;

fn rows(n: usize) -> Vec<[f64; 14]> {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    (0..n)
        .map(|_| std::array::from_fn(|_| 0.05 * rng.random_range(-1.0..1.0)))
        .collect()
}

fn bench(c: &mut Criterion) {
    let vehicle = Vehicle::mk3();
    // The bundled tuning (coupled force prior) and the bundled schedule.
    let tuning = EstimatorTuning::bundled_default().expect("bundled tuning");
    let layout = SensorLayout::all();
    let mut g = c.benchmark_group("gains");
    g.sample_size(10);
    g.bench_function("design_care_dare", |b| {
        b.iter(|| EstimatorGains::new(black_box(&vehicle), &tuning, &layout).expect("gains"))
    });
    g.bench_function("design_care_dare_per_channel_prior", |b| {
        let t = EstimatorTuning::default();
        b.iter(|| EstimatorGains::new(black_box(&vehicle), &t, &layout).expect("gains"))
    });
    g.bench_function("scheduled_5_points", |b| {
        let schedule = SpeedSchedule::bundled_default().expect("schedule");
        b.iter(|| {
            ScheduledGains::new(black_box(&vehicle), &tuning, &layout, &schedule).expect("gains")
        })
    });
    g.finish();

    let gains = Arc::new(EstimatorGains::new(&vehicle, &tuning, &layout).expect("gains"));
    let data = rows(10_000);
    let mut g = c.benchmark_group("throughput");
    g.throughput(Throughput::Elements(data.len() as u64));
    g.bench_function("filter_update", |b| {
        let mut est = Estimator::new(gains.clone());
        b.iter(|| {
            let mut acc = 0.0;
            for r in &data {
                acc += est.update(black_box(r)).force_lat_n[0];
            }
            acc
        })
    });
    let schedule = SpeedSchedule::bundled_default().expect("schedule");
    let sched = Arc::new(
        ScheduledGains::new(&vehicle, &tuning, &layout, &schedule).expect("scheduled gains"),
    );
    g.bench_function("scheduled_update_sweep", |b| {
        // Speed sweeping 20 → 50 m/s over the 10 000 samples: 4 switches per pass.
        let speeds: Vec<f64> = (0..data.len())
            .map(|i| 20.0 + 30.0 * i as f64 / data.len() as f64)
            .collect();
        let mut est = ScheduledEstimator::new(sched.clone());
        b.iter(|| {
            let mut acc = 0.0;
            for (r, &v) in data.iter().zip(&speeds) {
                acc += est.update_at_speed(black_box(r), v).force_lat_n[0];
            }
            acc
        })
    });
    g.bench_function("scheduled_smoother_lag10_sweep", |b| {
        // Every design point's smoother runs; speed 20 → 50 m/s as above.
        let speeds: Vec<f64> = (0..data.len())
            .map(|i| 20.0 + 30.0 * i as f64 / data.len() as f64)
            .collect();
        let mut sm = ScheduledSmoother::new(sched.clone(), 10).expect("smoother");
        b.iter(|| {
            let mut acc = 0.0;
            for (r, &v) in data.iter().zip(&speeds) {
                if let Some(e) = sm.push_at_speed(black_box(r), v) {
                    acc += e.force_lat_n[0];
                }
            }
            acc
        })
    });
    // 50 ms at 200 Hz (the live smoother that meets every R² target) and 0.3 s.
    for lag in [10, 60] {
        g.bench_function(format!("smoother_push_lag{lag}"), |b| {
            let mut sm = FixedLagSmoother::new(gains.clone(), lag).expect("smoother");
            b.iter(|| {
                let mut acc = 0.0;
                for r in &data {
                    if let Some(e) = sm.push(black_box(r)) {
                        acc += e.force_lat_n[0];
                    }
                }
                acc
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
