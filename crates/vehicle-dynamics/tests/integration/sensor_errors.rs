//! Checks of the per-sensor error model (crates/vehicle-dynamics/src/sensors.rs):
//! closed-form cases, a naive re-implementation of the earlier noise model as control,
//! determinism and bad input.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

use contact_model::AdhesionSet;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use vehicle_dynamics::scenario::ScenarioFile;
use vehicle_dynamics::sensors::{
    AccelClassFile, AccelSiteFile, CrossAxisMotion, CrossAxisVibration, GM_ALLAN_PEAK_RATIO,
    GyroClassFile, GyroSiteFile, N_SENSORS, N_SITES, SensorErrors, SensorModel, SensorPreset,
    SensorSpec, VIBRATION, accel_index, gyro_index, is_gyro,
};
use vehicle_dynamics::{
    GRAVITY_MPS2, Scenario, SensorReadings, Simulation, VehicleError, VehicleParams,
};

const RATE_HZ: f64 = 200.0;

fn readings(v: &[f64; N_SENSORS]) -> SensorReadings {
    SensorReadings {
        ws_acc_lat_mps2: [v[0], v[1], v[2], v[3]],
        ws_yaw_rate_radps: [v[4], v[5], v[6], v[7]],
        bogie_acc_lat_mps2: [v[8], v[9]],
        bogie_yaw_rate_radps: [v[10], v[11]],
        body_acc_lat_mps2: v[12],
        body_yaw_rate_radps: v[13],
    }
}

/// Deterministic test inputs in [-1, 1) (a 64-bit LCG, Knuth's MMIX constants).
fn inputs(state: &mut u64) -> [f64; N_SENSORS] {
    std::array::from_fn(|_| {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    })
}

fn quiet() -> SensorErrors {
    SensorErrors::white(0.0, 0.0, RATE_HZ)
}

fn level() -> CrossAxisMotion {
    CrossAxisMotion {
        vert_specific_force_mps2: [GRAVITY_MPS2; N_SITES],
        ..CrossAxisMotion::default()
    }
}

#[test]
fn offset_shifts_exactly_and_scale_factor_multiplies() {
    let mut e = quiet();
    for k in 0..N_SENSORS {
        if k % 2 == 0 {
            e.sensors[k].offset = 0.01 * (k as f64 + 1.0);
        } else {
            e.sensors[k].scale_factor_error = 0.002 * k as f64 - 0.01;
        }
    }
    let mut m = SensorModel::new(&e, 3);
    let mut state = 1;
    for j in 0..100 {
        let truth = inputs(&mut state);
        let mut r = readings(&truth);
        let bias = m.apply(j as f64 / RATE_HZ, &mut r, &level());
        let out = r.values();
        for k in 0..N_SENSORS {
            let s = &e.sensors[k];
            // Offsets: the reading is the truth plus the offset, to the rounding of one sum.
            let want = truth[k] * (1.0 + s.scale_factor_error) + s.offset;
            assert!((out[k] - want).abs() <= 1e-15, "{k}: {} vs {want}", out[k]);
        }
        for site in 0..N_SITES {
            assert_eq!(bias.accel_mps2[site], e.sensors[accel_index(site)].offset);
            assert_eq!(bias.gyro_radps[site], e.sensors[gyro_index(site)].offset);
        }
    }
}

#[test]
fn quantisation_error_is_at_most_half_an_lsb() {
    let mut e = quiet();
    for (k, s) in e.sensors.iter_mut().enumerate() {
        s.lsb = if is_gyro(k) { 1.5e-4 } else { 4.8e-3 };
    }
    let mut m = SensorModel::new(&e, 3);
    let mut state = 7;
    let mut largest = [0.0_f64; N_SENSORS];
    for j in 0..5000 {
        let truth = inputs(&mut state);
        let mut r = readings(&truth);
        m.apply(j as f64 / RATE_HZ, &mut r, &level());
        for (k, v) in r.values().iter().enumerate() {
            let lsb = e.sensors[k].lsb;
            // Rounding to the nearest step: |error| ≤ LSB/2 (plus the rounding of the
            // product q·LSB, < 1e-16 here).
            let err = (v - truth[k]).abs();
            assert!(err <= 0.5 * lsb + 1e-15, "{k}: {err} > {}", 0.5 * lsb);
            assert!(
                (v / lsb - (v / lsb).round()).abs() < 1e-9,
                "{k}: not on the grid"
            );
            largest[k] = largest[k].max(err / lsb);
        }
    }
    // 5000 uniform errors: the largest is within 1e-3 LSB of the bound (not a vacuous test).
    assert!(largest.iter().all(|&x| x > 0.499), "{largest:?}");
}

#[test]
fn random_walk_variance_grows_as_k_squared_t() {
    // Var r(t) = K² t. 400 seeds × 14 independent sensors = 5600 realisations: the sample
    // variance has a relative standard deviation √(2/5600) = 1.9 %; accept 4σ ≈ 8 %.
    let k_density = 0.02;
    let mut e = quiet();
    for s in &mut e.sensors {
        s.random_walk = k_density;
    }
    let checks = [20usize, 200, 400];
    let mut sum2 = [0.0; 3];
    let mut n = 0usize;
    for seed in 0..400 {
        let mut m = SensorModel::new(&e, seed);
        let mut r = SensorReadings::default();
        for j in 0..=400 {
            let b = m.apply(j as f64 / RATE_HZ, &mut r, &level());
            if let Some(c) = checks.iter().position(|&x| x == j) {
                for v in b.accel_mps2.iter().chain(&b.gyro_radps) {
                    sum2[c] += v * v;
                }
            }
        }
        n += N_SENSORS;
    }
    for (c, &j) in checks.iter().enumerate() {
        let var = sum2[c] / n as f64;
        let want = k_density * k_density * j as f64 / RATE_HZ;
        assert!(
            (var / want - 1.0).abs() < 0.08,
            "sample {j}: {var} vs K²t = {want}"
        );
    }
}

#[test]
fn bias_instability_is_stationary_with_the_documented_rms() {
    // Gauss–Markov of rms B/0.6174. 200 seeds × 14 sensors: relative standard deviation of
    // the variance √(2/2800) = 2.7 %; accept 4σ ≈ 11 % at the start and after 5 τ_c.
    let b = 1e-3;
    let mut e = quiet();
    for s in &mut e.sensors {
        s.bias_instability = b;
        s.bias_instability_time_s = 0.5;
    }
    let want = (b / GM_ALLAN_PEAK_RATIO).powi(2);
    let mut sum2 = [0.0; 2];
    for seed in 0..200 {
        let mut m = SensorModel::new(&e, seed);
        let mut r = SensorReadings::default();
        for j in 0..=500 {
            let bias = m.apply(j as f64 / RATE_HZ, &mut r, &level());
            let slot = match j {
                0 => 0,
                500 => 1,
                _ => continue,
            };
            for v in bias.accel_mps2.iter().chain(&bias.gyro_radps) {
                sum2[slot] += v * v;
            }
        }
    }
    for s in sum2 {
        let var = s / (200 * N_SENSORS) as f64;
        assert!((var / want - 1.0).abs() < 0.11, "{var} vs {want}");
    }
}

#[test]
fn allan_peak_ratio_matches_the_closed_form() {
    // Allan variance of a unit Gauss–Markov process with τ_c = 1 (module documentation);
    // its maximum over a fine grid of τ.
    let mut best = (0.0, 0.0);
    for i in 1..200_000 {
        let t = i as f64 * 1e-4;
        let a = (2.0 * t - 3.0 + 4.0 * (-t).exp() - (-2.0 * t).exp()) / (t * t);
        if a > best.1 {
            best = (t, a);
        }
    }
    assert!(
        (best.1.sqrt() - GM_ALLAN_PEAK_RATIO).abs() < 1e-4,
        "{best:?}"
    );
    assert!((best.0 - 1.89).abs() < 0.01);
}

#[test]
fn misalignment_couples_the_cross_axes() {
    let theta = 0.01;
    let mut e = quiet();
    // Body accelerometer tilted towards the vertical: g·sin θ, a constant offset.
    e.sensors[12].misalignment_rad = [0.0, theta];
    // Wheelset 1 accelerometer tilted towards the longitudinal axis.
    e.sensors[0].misalignment_rad = [0.02, 0.0];
    // Bogie 2 gyro: roll and pitch.
    e.sensors[11].misalignment_rad = [0.03, -0.01];
    let mut m = SensorModel::new(&e, 1);
    let mut motion = level();
    motion.long_acc_mps2 = 0.5;
    motion.roll_rate_radps[5] = 0.1;
    motion.track_roll_rate_radps[5] = 0.05;
    motion.pitch_rate_radps[5] = 0.2;
    let mut r = SensorReadings::default();
    m.apply(0.0, &mut r, &motion);
    assert_eq!(r.body_acc_lat_mps2, GRAVITY_MPS2 * theta.sin());
    assert_eq!(r.ws_acc_lat_mps2[0], 0.5 * 0.02_f64.sin());
    let want = 0.03_f64.sin() * 0.15 + (-0.01_f64).sin() * 0.2;
    assert!((r.bogie_yaw_rate_radps[1] - want).abs() < 1e-17);
    // Sensors without misalignment see nothing of it.
    assert_eq!(r.ws_acc_lat_mps2[1], 0.0);
    assert_eq!(r.bogie_yaw_rate_radps[0], 0.0);
}

#[test]
fn drift_is_the_documented_sinusoid() {
    let mut e = quiet();
    e.sensors[5].drift_amplitude = 0.003;
    e.sensors[5].drift_period_s = 60.0;
    e.sensors[5].drift_phase_rad = 0.3;
    let mut m = SensorModel::new(&e, 1);
    for j in 0..2000 {
        let t = j as f64 * 0.37;
        let mut r = SensorReadings::default();
        m.apply(t, &mut r, &level());
        let want = 0.003 * (2.0 * std::f64::consts::PI * t / 60.0 + 0.3).sin();
        assert!((r.ws_yaw_rate_radps[1] - want).abs() < 1e-18);
    }
}

#[test]
fn white_noise_of_a_density_adds_in_quadrature() {
    let spec = SensorSpec {
        accel: Some(AccelClassFile {
            noise_density_mps2_rthz: Some(1e-3),
            noise_scale: Some(2.0),
            ..AccelClassFile::default()
        }),
        ..SensorSpec::default()
    };
    let e = SensorErrors::resolve(&spec, 1, 400.0).unwrap();
    // σ = √((2·0.02)² + (1e-3·√200)²).
    let want = (0.04_f64.powi(2) + 1e-6 * 200.0).sqrt();
    assert!((e.sensors[0].noise_rms - want).abs() < 1e-15);
    // Gyros keep the scenario's noise exactly.
    assert_eq!(e.sensors[4].noise_rms, 1e-3);
}

/// The earlier model (before the per-sensor errors), written out as a control: one common
/// bias per class plus seeded Box–Muller noise, accelerometers first.
fn legacy(seed: u64, spec: &SensorSpec, rows: &mut [[f64; N_SENSORS]]) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5E45_0B5E_ED00_0001);
    let mut spare: Option<f64> = None;
    let mut normal = || {
        if let Some(z) = spare.take() {
            return z;
        }
        let mut unit = || (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        let u1 = 1.0 - unit();
        let u2 = unit();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * std::f64::consts::PI * u2).sin_cos();
        spare = Some(r * s);
        r * c
    };
    for row in rows {
        for k in [0, 1, 2, 3, 8, 9, 12] {
            row[k] += spec.accel_bias_mps2 + spec.accel_noise_mps2 * normal();
        }
        for k in [4, 5, 6, 7, 10, 11, 13] {
            row[k] += spec.gyro_bias_radps + spec.gyro_noise_radps * normal();
        }
    }
}

fn scenario(f: &ScenarioFile) -> Scenario {
    Scenario::from_file(f, VehicleParams::mk3(), AdhesionSet::presets(), None).unwrap()
}

#[test]
fn ideal_preset_is_bit_identical_to_the_earlier_model() {
    let mut f = ScenarioFile {
        duration_s: 2.0,
        seed: 11,
        ..ScenarioFile::default()
    };
    f.sensors.accel_bias_mps2 = 0.05;
    f.sensors.gyro_bias_radps = -2e-3;
    f.sensors.accel_noise_mps2 = 0.03;
    let (noisy, _) = Simulation::new(&scenario(&f))
        .unwrap()
        .run_collect()
        .unwrap();
    let mut q = f.clone();
    q.sensors.accel_noise_mps2 = 0.0;
    q.sensors.gyro_noise_radps = 0.0;
    q.sensors.accel_bias_mps2 = 0.0;
    q.sensors.gyro_bias_radps = 0.0;
    let (clean, _) = Simulation::new(&scenario(&q))
        .unwrap()
        .run_collect()
        .unwrap();
    let mut rows: Vec<[f64; N_SENSORS]> = clean.iter().map(|s| s.sensors.values()).collect();
    legacy(f.seed, &f.sensors, &mut rows);
    for (j, (s, want)) in noisy.iter().zip(&rows).enumerate() {
        let got = s.sensors.values();
        for k in 0..N_SENSORS {
            assert_eq!(got[k].to_bits(), want[k].to_bits(), "sample {j} sensor {k}");
        }
    }
}

#[test]
fn drawn_errors_are_seeded_per_sensor_and_within_the_preset_ranges() {
    let spec = SensorSpec {
        preset: SensorPreset::Mems,
        ..SensorSpec::default()
    };
    let a = SensorErrors::resolve(&spec, 5, RATE_HZ).unwrap();
    assert_eq!(a, SensorErrors::resolve(&spec, 5, RATE_HZ).unwrap());
    let b = SensorErrors::resolve(&spec, 6, RATE_HZ).unwrap();
    assert_ne!(a.sensors[0].offset, b.sensors[0].offset);
    let (acc, gyro) = (SensorPreset::Mems.accel(), SensorPreset::Mems.gyro());
    for (k, e) in a.sensors.iter().enumerate() {
        let c = if is_gyro(k) { gyro } else { acc };
        assert!(e.offset.abs() <= c.offset_range);
        assert!(e.scale_factor_error.abs() <= c.scale_factor_range);
        assert!(
            e.misalignment_rad
                .iter()
                .all(|m| m.abs() <= c.misalignment_range_rad)
        );
        assert!(e.drift_amplitude.abs() <= c.drift_range);
        // Noise: the scenario's ×1.5 in quadrature with the data-sheet density.
        assert!(e.noise_rms > 1.5 * if is_gyro(k) { 1e-3 } else { 0.02 });
    }
    // Every sensor its own offset.
    for i in 0..N_SENSORS {
        for j in 0..i {
            assert_ne!(a.sensors[i].offset, a.sensors[j].offset);
        }
    }
    // The MEMS preset is at least as hard as issue #20's MEMS-like test level.
    assert!(acc.offset_range >= 0.3 && gyro.offset_range >= 0.01);
    assert!(acc.scale_factor_range >= 0.02 && acc.noise_scale >= 1.5);
    assert!(acc.random_walk > 0.0 && gyro.random_walk > 0.0);
}

#[test]
fn explicit_per_sensor_values_replace_the_drawn_ones() {
    let mut spec = SensorSpec {
        preset: SensorPreset::Mems,
        accel_bias_mps2: 0.1,
        ..SensorSpec::default()
    };
    let drawn = SensorErrors::resolve(&spec, 5, RATE_HZ).unwrap();
    spec.accel_each.insert(
        "bogie2".into(),
        AccelSiteFile {
            offset_mps2: Some(-0.2),
            misalignment_vert_rad: Some(0.01),
            ..AccelSiteFile::default()
        },
    );
    spec.gyro_each.insert(
        "body".into(),
        GyroSiteFile {
            scale_factor_error: Some(0.05),
            ..GyroSiteFile::default()
        },
    );
    let e = SensorErrors::resolve(&spec, 5, RATE_HZ).unwrap();
    assert_eq!(e.sensors[9].offset, 0.1 - 0.2);
    assert_eq!(
        e.sensors[9].misalignment_rad,
        [drawn.sensors[9].misalignment_rad[0], 0.01]
    );
    assert_eq!(e.sensors[13].scale_factor_error, 0.05);
    assert_eq!(e.sensors[13].offset, drawn.sensors[13].offset);
    // The other sensors keep their draws.
    for k in [0, 4, 8, 12] {
        assert_eq!(e.sensors[k], drawn.sensors[k]);
    }
    // And the section survives a TOML round trip (the CLI's sidecar).
    let mut f = ScenarioFile {
        sensors: spec,
        ..ScenarioFile::default()
    };
    f.sensors.gyro = Some(GyroClassFile {
        lsb_radps: Some(1e-4),
        ..GyroClassFile::default()
    });
    let back = ScenarioFile::from_toml_str(&f.to_toml_string()).unwrap();
    assert_eq!(back, f);
}

#[test]
fn simulation_reports_the_errors_it_applies() {
    let mut f = ScenarioFile {
        duration_s: 1.0,
        seed: 3,
        ..ScenarioFile::default()
    };
    f.sensors.accel_noise_mps2 = 0.0;
    f.sensors.gyro_noise_radps = 0.0;
    let (clean, _) = Simulation::new(&scenario(&f))
        .unwrap()
        .run_collect()
        .unwrap();
    f.sensors.accel = Some(AccelClassFile {
        offset_range_mps2: Some(0.3),
        ..AccelClassFile::default()
    });
    f.sensors.gyro = Some(GyroClassFile {
        offset_range_radps: Some(0.01),
        ..GyroClassFile::default()
    });
    let sc = scenario(&f);
    let sim = Simulation::new(&sc).unwrap();
    let errors = sim.sensor_errors().clone();
    assert_eq!(
        errors,
        SensorErrors::resolve(&sc.sensors, sc.seed, sc.sample_rate_hz).unwrap()
    );
    let (offset, _) = sim.run_collect().unwrap();
    for (a, b) in offset.iter().zip(&clean) {
        let (x, y) = (a.sensors.values(), b.sensors.values());
        for k in 0..N_SENSORS {
            assert!((x[k] - y[k] - errors.sensors[k].offset).abs() < 1e-12);
        }
        for s in 0..N_SITES {
            assert_eq!(
                a.truth.sensor_bias.accel_mps2[s],
                errors.sensors[accel_index(s)].offset
            );
            assert_eq!(
                a.truth.sensor_bias.gyro_radps[s],
                errors.sensors[gyro_index(s)].offset
            );
        }
    }
}

#[test]
fn mems_run_is_deterministic_and_differs_from_ideal() {
    let mut f = ScenarioFile {
        duration_s: 1.0,
        ..ScenarioFile::default()
    };
    let (ideal, _) = Simulation::new(&scenario(&f))
        .unwrap()
        .run_collect()
        .unwrap();
    f.sensors.preset = SensorPreset::Mems;
    let sc = scenario(&f);
    let (a, _) = Simulation::new(&sc).unwrap().run_collect().unwrap();
    let (b, _) = Simulation::new(&sc).unwrap().run_collect().unwrap();
    assert_eq!(a, b);
    assert_ne!(a[10].sensors, ideal[10].sensors);
    // Truth is untouched by the sensor model.
    assert_eq!(a[10].truth.force_lat_n, ideal[10].truth.force_lat_n);
}

#[test]
fn vibration_has_the_documented_rms() {
    // 300 s at 200 Hz. The slowest band (body, ζ·f0 = 0.36 Hz) decorrelates in ~0.44 s:
    // ≳ 600 independent values, variance relative standard deviation ≲ 6 %, rms ≲ 3 %;
    // accept 12 %.
    let e = SensorErrors::white(0.0, 0.0, RATE_HZ);
    let mut v = CrossAxisVibration::new(&e, 9);
    let n = 60_000;
    let mut sum2 = [[0.0; 3]; N_SITES];
    for _ in 0..n {
        let m = v.next(0.0);
        for s in 0..N_SITES {
            sum2[s][0] += (m.vert_specific_force_mps2[s] - GRAVITY_MPS2).powi(2);
            sum2[s][1] += m.roll_rate_radps[s].powi(2);
            sum2[s][2] += m.pitch_rate_radps[s].powi(2);
            assert_eq!(m.track_roll_rate_radps[s], 0.0);
        }
    }
    for s in 0..N_SITES {
        let c = VIBRATION[if s < 4 {
            0
        } else if s < 6 {
            1
        } else {
            2
        }];
        let want = [
            c.vert_rms_mps2,
            c.roll_rate_rms_radps,
            c.pitch_rate_rms_radps,
        ];
        for j in 0..3 {
            let rms = (sum2[s][j] / n as f64).sqrt();
            assert!(
                (rms / want[j] - 1.0).abs() < 0.12,
                "site {s} axis {j}: {rms}"
            );
        }
    }
}

#[test]
fn vibration_has_no_content_at_dc() {
    // The vibration is the acceleration / rate of a bounded motion: its sum over a window
    // telescopes (x = u − u₋₁), so 1-s block means are tiny against the rms. Measured
    // with the same recursions (a Python re-implementation, 120 blocks of 200 samples):
    // 8.6 % of the rms for the earlier resonator with a flat low-frequency spectrum,
    // 0.71 % for the band-pass process (its block-mean rms has a ≈ 7 % sampling spread
    // over 120 blocks). Bound: 1 %.
    let e = SensorErrors::white(0.0, 0.0, RATE_HZ);
    let mut v = CrossAxisVibration::new(&e, 4);
    let block = RATE_HZ as usize;
    let blocks = 120;
    let (mut sum_sq_means, mut sum_sq) = (0.0, 0.0);
    for _ in 0..blocks {
        let mut sum = 0.0;
        for _ in 0..block {
            let x = v.next(0.0).vert_specific_force_mps2[0] - GRAVITY_MPS2;
            sum += x;
            sum_sq += x * x;
        }
        sum_sq_means += (sum / block as f64).powi(2);
    }
    let rms = (sum_sq / (blocks * block) as f64).sqrt();
    let block_rms = (sum_sq_means / blocks as f64).sqrt();
    assert!(
        block_rms < 0.01 * rms,
        "block means {block_rms} vs rms {rms}"
    );
}

fn parse_err(sensors: &str) -> VehicleError {
    let f = ScenarioFile::from_toml_str(&format!("duration_s = 1.0\n{sensors}"));
    match f {
        Err(e) => e,
        Ok(f) => {
            Scenario::from_file(&f, VehicleParams::mk3(), AdhesionSet::presets(), None).unwrap_err()
        }
    }
}

#[test]
fn bad_sensor_input_is_refused_naming_the_field() {
    let e = parse_err("[sensors]\npreset = \"cheap\"\n").to_string();
    assert!(e.contains("cheap") && e.contains("mems"), "{e}");
    let e = parse_err("[sensors.accel]\noffset_range = 0.1\n").to_string();
    assert!(e.contains("offset_range"), "{e}");
    let e = parse_err("[sensors.gyro]\noffset_range_radps = 2.0\n");
    assert!(
        matches!(&e, VehicleError::OutOfRange { field, .. } if field == "sensors.gyro.offset_range_radps"),
        "{e}"
    );
    assert!(e.to_string().contains("[0, 1]"), "{e}");
    let e = parse_err("[sensors.accel_each.ws9]\noffset_mps2 = 0.1\n").to_string();
    assert!(e.contains("ws9") && e.contains("bogie1"), "{e}");
    let e = parse_err("[sensors.gyro_each.ws2]\nmisalignment_roll_rad = 0.5\n").to_string();
    assert!(
        e.contains("sensors.gyro_each.ws2.misalignment_roll_rad"),
        "{e}"
    );
    let e = parse_err("[sensors]\nvibration_scale = -1.0\n").to_string();
    assert!(e.contains("sensors.vibration_scale"), "{e}");
    let e = parse_err("[sensors.accel]\nbias_instability_time_s = 0.0\n").to_string();
    assert!(e.contains("sensors.accel.bias_instability_time_s"), "{e}");
    let e = parse_err("[sensors.accel_each.body]\noffset_radps = 0.1\n").to_string();
    assert!(e.contains("offset_radps"), "{e}");
}
