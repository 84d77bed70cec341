//! Simulation speed: a 60 s run at 30 m/s on the default (ERRI low, full scale) track,
//! one core. Goal ≥ 1000× real time, i.e. < 60 ms per run. Also the irregularity
//! synthesis alone and one right-hand-side evaluation.
use contact_model::AdhesionSet;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::ops::ControlFlow;
use vehicle_dynamics::irregularity::{IrregularityLevel, TrackProfile};
use vehicle_dynamics::scenario::ScenarioFile;
use vehicle_dynamics::{Scenario, Simulation, VehicleParams};

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulate");
    group.sample_size(10);
    for cond in ["dry", "very-low"] {
        let mut f = ScenarioFile::default();
        f.adhesion.default = cond.to_string();
        let sc = Scenario::from_file(&f, VehicleParams::mk3(), AdhesionSet::presets(), None)
            .expect("valid scenario");
        group.bench_function(format!("run_60s_30mps_{cond}"), |b| {
            b.iter(|| {
                let sim = Simulation::new(&sc).expect("valid");
                let mut acc = 0.0;
                let summary = sim
                    .run(|s| {
                        acc += s.truth.force_lat_n[0];
                        ControlFlow::Continue(())
                    })
                    .expect("runs");
                black_box((acc, summary.samples))
            })
        });
    }
    group.bench_function("synthesize_erri_2e17_points", |b| {
        b.iter(|| {
            black_box(TrackProfile::synthesize(
                IrregularityLevel::Low,
                1,
                -100.0,
                2000.0,
            ))
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
