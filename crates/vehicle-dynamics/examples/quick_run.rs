//! A 60 s run at 30 m/s for each condition: timing and force statistics.
//! Run: `cargo run --release -p vehicle-dynamics --example quick_run`
use contact_model::AdhesionSet;
use vehicle_dynamics::scenario::ScenarioFile;
use vehicle_dynamics::{Scenario, Simulation, VehicleParams};

fn main() {
    for cond in ["dry", "wet", "low", "very-low"] {
        let mut f = ScenarioFile::default();
        f.adhesion.default = cond.to_string();
        if let Some(v) = std::env::args().nth(1) {
            f.speed.constant_mps = Some(v.parse().expect("speed"));
        }
        let sc = Scenario::from_file(&f, VehicleParams::mk3(), AdhesionSet::presets(), None)
            .expect("scenario");
        let sim = Simulation::new(&sc).expect("sim");
        let t0 = std::time::Instant::now();
        let (samples, summary) = sim.run_collect().expect("run");
        let el = t0.elapsed().as_secs_f64();
        let rms = |f: &dyn Fn(&vehicle_dynamics::Sample) -> f64| {
            (samples.iter().map(|s| f(s).powi(2)).sum::<f64>() / samples.len() as f64).sqrt()
        };
        println!(
            "{cond:>9}: {:.1}x real time, h = {:.2} ms, F1 rms {:.0} N, M1 rms {:.0} Nm, F3 rms {:.0} N, y1 rms {:.2} mm, acc1 rms {:.3}, max|y-d| {:.2?} mm, flange samples {:?}",
            sc.duration_s / el,
            summary.step_s * 1e3,
            rms(&|s| s.truth.force_lat_n[0]),
            rms(&|s| s.truth.torque_yaw_nm[0]),
            rms(&|s| s.truth.force_lat_n[2]),
            rms(&|s| s.truth.lat_m[0]) * 1e3,
            rms(&|s| s.sensors.ws_acc_lat_mps2[0]),
            summary
                .max_lateral_relative_m
                .map(|v| (v * 1e4).round() / 10.0),
            summary.flange_samples
        );
    }
}
