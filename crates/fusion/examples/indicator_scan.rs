//! Scratch scan: separability of candidate indicators across conditions × speeds × irregularity.
use std::sync::Arc;

use contact_model::AdhesionSet;
use estimator::{Estimator, EstimatorGains, EstimatorTuning, SensorLayout};
use postproc::cwt::{CwtParams, CwtPlan, ScaleSet, Wavelet, frequency_to_scale_samples};
use vehicle_dynamics::{Scenario, ScenarioFile, Simulation, Vehicle, VehicleParams};

fn wvar(x: &[f64], f_hz: f64, dt: f64, w: usize, start: usize) -> Vec<f64> {
    let s = frequency_to_scale_samples(&Wavelet::Morlet, f_hz, dt);
    let params = CwtParams {
        scales: ScaleSet::Samples(vec![s]),
        support_half_width: 4.0,
        ..Default::default()
    };
    let mut plan = CwtPlan::new(&params, dt, x.len()).expect("plan");
    let mut out = vec![num_complex::Complex64::new(0.0, 0.0); x.len()];
    plan.scale_into(x, 0, &mut out).expect("cwt");
    out[start..]
        .chunks_exact(w)
        .map(|c| c.iter().map(|z| z.re * z.re).sum::<f64>() / w as f64)
        .collect()
}

fn coefs(x: &[f64], f_hz: f64, dt: f64) -> Vec<f64> {
    let s = frequency_to_scale_samples(&Wavelet::Morlet, f_hz, dt);
    let params = CwtParams {
        scales: ScaleSet::Samples(vec![s]),
        support_half_width: 4.0,
        ..Default::default()
    };
    let mut plan = CwtPlan::new(&params, dt, x.len()).expect("plan");
    let mut out = vec![num_complex::Complex64::new(0.0, 0.0); x.len()];
    plan.scale_into(x, 0, &mut out).expect("cwt");
    out.iter().map(|z| z.re).collect()
}

fn main() {
    let vehicle = Vehicle::mk3();
    let tuning = EstimatorTuning::bundled_default().expect("tuning");
    let gains =
        Arc::new(EstimatorGains::new(&vehicle, &tuning, &SensorLayout::default()).expect("gains"));
    let dt = 1.0 / tuning.sample_rate_hz;
    let wl: f64 = std::env::args()
        .nth(1)
        .map(|a| a.parse().expect("L"))
        .unwrap_or(10.0);
    println!("band wavelength {wl} m");
    for speed in [20.0, 30.0, 50.0] {
        for cond in ["dry", "wet", "low", "very-low"] {
            for scale in [0.5, 1.0, 2.0] {
                let mut f = ScenarioFile::default();
                f.adhesion.default = cond.to_string();
                f.duration_s = 40.0;
                f.speed.constant_mps = Some(speed);
                f.irregularity.scale = scale;
                f.seed = 7;
                let sc =
                    Scenario::from_file(&f, VehicleParams::mk3(), AdhesionSet::presets(), None)
                        .expect("sc");
                let sim = Simulation::new(&sc).expect("sim");
                let (samples, _) = sim.run_collect().expect("run");
                let mut est = Estimator::new(gains.clone());
                let mut m = vec![vec![]; 4];
                let mut fl = vec![vec![]; 4];
                let mut g = vec![vec![]; 4];
                let mut a = vec![vec![]; 4];
                let mut mt = vec![vec![]; 4];
                for s in &samples {
                    let v = s.sensors.values();
                    let e = est.update(&v);
                    for i in 0..4 {
                        m[i].push(e.torque_yaw_nm[i]);
                        fl[i].push(e.force_lat_n[i]);
                        a[i].push(v[i]);
                        g[i].push(v[4 + i]);
                        mt[i].push(s.truth.torque_yaw_nm[i]);
                    }
                }
                let fb = speed / wl;
                let w = 600;
                let start = 1000;
                let sum = |xs: &Vec<Vec<f64>>| {
                    let per: Vec<Vec<f64>> = xs.iter().map(|x| wvar(x, fb, dt, w, start)).collect();
                    (0..per[0].len())
                        .map(|k| per.iter().map(|p| p[k]).sum::<f64>())
                        .collect::<Vec<f64>>()
                };
                let (vm, vf, vg, va, vmt) = (sum(&m), sum(&fl), sum(&g), sum(&a), sum(&mt));
                let med = |v: Vec<f64>| {
                    let mut v = v;
                    v.sort_by(|a, b| a.total_cmp(b));
                    (v[v.len() / 10], v[v.len() / 2], v[v.len() * 9 / 10])
                };
                let lg = |a: &[f64], b: &[f64]| {
                    a.iter()
                        .zip(b)
                        .map(|(x, y)| (x / y).log10())
                        .collect::<Vec<f64>>()
                };
                let raw: Vec<f64> = vm.iter().map(|x| x.log10()).collect();
                let b = med(lg(&vm, &vg));
                let c = med(lg(&vf, &va));
                let d = med(lg(&vm, &vf));
                let r = med(raw);
                let t = med(vmt.iter().map(|x| x.log10()).collect());
                // coherent regression of band-limited torque on band-limited gyro, per wheelset, summed
                let mut beta = vec![];
                let mut rho = vec![];
                for k in 0..((samples.len() - start) / w) {
                    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
                    for i in 0..4 {
                        let cm = coefs(&m[i], fb, dt);
                        let cg = coefs(&g[i], fb, dt);
                        for n in start + k * w..start + (k + 1) * w {
                            sxy += cm[n] * cg[n];
                            sxx += cg[n] * cg[n];
                            syy += cm[n] * cm[n];
                        }
                    }
                    beta.push((-sxy / sxx).max(1e-3).log10());
                    rho.push(-sxy / (sxx * syy).sqrt());
                }
                let be = med(beta);
                let rh = med(rho);
                println!(
                    "{speed:>3} {cond:>9} x{scale:<4} beta {:6.2} [{:5.2},{:5.2}] rho {:5.2}",
                    be.1, be.0, be.2, rh.1
                );
                println!(
                    "{speed:>3} {cond:>9} x{scale:<4} raw {:6.2} [{:5.2},{:5.2}]  M/gyro {:6.2} [{:5.2},{:5.2}]  F/acc {:6.2} [{:5.2},{:5.2}]  M/F {:6.2}  truthM {:6.2}",
                    r.1, r.0, r.2, b.1, b.0, b.2, c.1, c.0, c.2, d.1, t.1
                );
            }
        }
    }
}
