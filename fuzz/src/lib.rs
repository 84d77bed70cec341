//! Fuzz harnesses: plain `fn(&[u8])` functions, called by the libFuzzer targets in
//! `fuzz_targets/` (cargo-fuzz) and usable by any other driver (AFL++, a replay loop).
//! Each must return normally for every input: a panic (including an assertion of an
//! invariant below) or an abort is a finding. See docs/fuzzing.md.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::Cursor;
use std::sync::{Arc, OnceLock};

/// The CLI's CSV reader, compiled in from its source (adhesion-cli is a binary crate).
#[allow(dead_code, missing_docs)]
#[path = "../../crates/adhesion-cli/src/table.rs"]
pub mod table;

use contact_model::AdhesionSet;
use estimator::{
    EstimatorGains, EstimatorTuning, FixedLagSmoother, N_SENSORS, ScheduledEstimator,
    ScheduledGains, SensorLayout, SpeedSchedule,
};
use vehicle_dynamics::{Scenario, ScenarioFile, TrackProfile, Vehicle, VehicleParams};

fn reader(data: &[u8], wanted: &[&str]) -> anyhow::Result<table::ColumnReader> {
    table::ColumnReader::from_reader(
        Box::new(Cursor::new(data.to_vec())),
        "fuzz input".to_string(),
        wanted,
    )
}

/// The sensor/estimate table reader: header resolution, row parsing (streaming, with and
/// without empty-as-NaN), optional columns and the uniform-interval check.
pub fn csv_table(data: &[u8]) {
    let Some((&flags, data)) = data.split_first() else {
        return;
    };
    let Ok(mut r) = reader(data, &["time_s", "x_m"]) else {
        return;
    };
    r.set_empty_as_nan(flags & 1 == 1);
    let extra: Vec<usize> = ["y_mps", "label"]
        .iter()
        .filter_map(|c| r.position(c))
        .collect();
    let mut row = [0.0; 2];
    let mut more = vec![0.0; extra.len()];
    let (mut time, mut lines) = (Vec::new(), Vec::new());
    let mut last_line = 0;
    while let Ok(Some(line)) = r.next_row(&mut row) {
        assert!(
            line > last_line,
            "line numbers must increase (got {line} after {last_line})"
        );
        last_line = line;
        let _ = r.numbers_at(&extra, &mut more);
        let _ = r.text(extra.first().copied().unwrap_or(usize::MAX));
        time.push(row[0]);
        lines.push(line);
    }
    if let Ok(dt) = table::uniform_interval("fuzz input", &time, &lines) {
        assert!(dt.is_finite() && dt > 0.0);
    }
}

/// The measured irregularity CSV: read as `simulate --irregularity-file` does, then
/// resampled; the profile, where accepted, is finite everywhere.
pub fn irregularity_csv(data: &[u8]) {
    let Ok(mut r) = reader(data, &["distance_m", "alignment_m"]) else {
        return;
    };
    let mut row = [0.0; 2];
    let (mut x, mut y) = (Vec::new(), Vec::new());
    while let Ok(Some(_)) = r.next_row(&mut row) {
        x.push(row[0]);
        y.push(row[1]);
    }
    let Ok(p) = TrackProfile::from_samples(&x, &y) else {
        return;
    };
    let (a, b) = (p.start_m(), p.end_m());
    assert!(a.is_finite() && b.is_finite() && b >= a);
    // Catmull–Rom weights (−1, 9, 9, −1)/16 at mid-interval: |value| ≤ 1.25·max|sample|.
    let bound = 1.25 * y.iter().fold(0.0f64, |m, v| m.max(v.abs())) + 1e-12;
    for k in 0..=16 {
        let s = a - 1.0 + (b - a + 2.0) * f64::from(k) / 16.0;
        let v = p.at(s);
        assert!(
            v.is_finite() && v.abs() <= bound,
            "at({s}) = {v}, bound {bound}"
        );
    }
    let _ = p.check_covers(a, b);
}

/// Every TOML loader on the same text: vehicle, scenario (parsed and validated against
/// the bundled vehicle), estimator tuning, speed schedule, adhesion conditions. An
/// accepted scenario or vehicle survives its own sidecar round trip (what `simulate`
/// writes must be readable again).
pub fn toml_loaders(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(v) = VehicleParams::from_toml_str(text) {
        let again = VehicleParams::from_toml_str(&v.to_toml_string())
            .expect("a vehicle's own TOML must load");
        assert_eq!(again, v);
        let _ = Vehicle::new(v);
    }
    if let Ok(f) = ScenarioFile::from_toml_str(text)
        && Scenario::from_file(&f, VehicleParams::mk3(), AdhesionSet::presets(), None).is_ok()
    {
        let again = ScenarioFile::from_toml_str(&f.to_toml_string())
            .expect("a scenario's own TOML must load");
        assert_eq!(again, f);
    }
    let _ = EstimatorTuning::from_toml_str(text);
    let _ = SpeedSchedule::from_toml_str(text);
    let mut set = AdhesionSet::presets();
    let before = set.names().len();
    if set.merge_toml(text).is_err() {
        assert_eq!(
            set.names().len(),
            before,
            "a refused file must not half-merge"
        );
    }
}

struct Filters {
    plain: Arc<EstimatorGains>,
    scheduled: Arc<ScheduledGains>,
}

fn filters() -> &'static Filters {
    static F: OnceLock<Filters> = OnceLock::new();
    F.get_or_init(|| {
        let vehicle = Vehicle::new(VehicleParams::mk3()).expect("bundled vehicle");
        let tuning = EstimatorTuning::bundled_default().expect("bundled tuning");
        let layout = SensorLayout::default();
        let plain =
            Arc::new(EstimatorGains::new(&vehicle, &tuning, &layout).expect("bundled gains"));
        let schedule = SpeedSchedule::bundled_default().expect("bundled schedule");
        let scheduled = Arc::new(
            ScheduledGains::new(&vehicle, &tuning, &layout, &schedule).expect("schedule gains"),
        );
        Filters { plain, scheduled }
    })
}

/// One value from the byte stream: specials (NaN, ±inf, ±f64::MAX, ±1e300, subnormal)
/// are as likely as ordinary magnitudes; 0xff takes the next 8 bytes as raw f64.
fn value(bytes: &mut std::slice::Iter<'_, u8>) -> Option<f64> {
    let b = *bytes.next()?;
    Some(match b {
        0xff => {
            let mut raw = [0u8; 8];
            for r in &mut raw {
                *r = *bytes.next()?;
            }
            f64::from_le_bytes(raw)
        }
        0..=7 => [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            -f64::MAX,
            1e300,
            -1e300,
            f64::MIN_POSITIVE / 4.0,
        ][usize::from(b)],
        _ => f64::from(b as i8) * 0.05,
    })
}

/// The streaming estimators fed arbitrary rows (14 sensors, then a speed for the
/// scheduled one): no panic, and the state and every estimate stay finite (the NaN
/// policy of `estimator::filter`). The stream ends with 1 s of zero rows: the filter must
/// still be finite after that.
pub fn estimator_stream(data: &[u8]) {
    let f = filters();
    let mut plain = estimator::Estimator::new(f.plain.clone());
    let mut sched = ScheduledEstimator::new(f.scheduled.clone());
    let mut smoother = FixedLagSmoother::new(f.plain.clone(), 20).expect("lag 20 is valid");
    let mut bytes = data.iter();
    let mut rows = 0;
    let check = |e: &estimator::Estimate, what: &str| {
        assert!(
            e.channels().iter().all(|v| v.is_finite()),
            "{what}: non-finite estimate {e:?}"
        );
    };
    let mut run = |s: &[f64; N_SENSORS], speed: f64| {
        check(&plain.update(s), "filter");
        assert!(plain.state().iter().all(|v| v.is_finite()), "filter state");
        check(&sched.update_at_speed(s, speed), "scheduled");
        assert!(sched.filter().state().iter().all(|v| v.is_finite()));
        if let Some(e) = smoother.push(s) {
            check(&e, "smoother");
        }
    };
    'rows: while rows < 2000 {
        let mut s = [0.0; N_SENSORS];
        for v in &mut s {
            match value(&mut bytes) {
                Some(x) => *v = x,
                None => break 'rows,
            }
        }
        let speed = value(&mut bytes).unwrap_or(30.0) * 100.0;
        run(&s, speed);
        rows += 1;
    }
    for _ in 0..200 {
        run(&[0.0; N_SENSORS], 30.0);
    }
}

/// The bundled calibration's classifier with the IMM + bank, as `classify` runs it after
/// the estimator, fed arbitrary sensor rows (NaN, ±inf, huge, subnormal values; the speed
/// mapped into the accepted 1–100 m/s): no panic, the condition is always one of the
/// calibration's classes, the confidence finite in [0, 1]; after 3 s of zero rows the
/// classifier still answers within its classes.
pub fn classifier_stream(data: &[u8]) {
    static MODELS: OnceLock<(Arc<fusion::Calibration>, Arc<fusion::ModeModels>)> = OnceLock::new();
    let (cal, models) = MODELS.get_or_init(|| {
        (
            Arc::new(fusion::Calibration::bundled_mk3().expect("bundled calibration")),
            Arc::new(
                fusion::ModeModels::new(&Vehicle::mk3(), &fusion::ModeTrackerConfig::presets())
                    .expect("mode models"),
            ),
        )
    });
    let f = filters();
    let mut est = estimator::Estimator::new(f.plain.clone());
    let mut tracker = fusion::ModeTracker::from_models(models.clone());
    let mut cls = fusion::Classifier::new(cal.clone(), 0.005, false, true).expect("classifier");
    let k = cal.classes.len();
    let (mut acc, mut gyro) = ([0.0; 4], [0.0; 4]);
    let mut run = |s: &[f64; N_SENSORS], speed: f64| {
        let e = est.update(s);
        for i in 0..4 {
            if s[i].is_finite() {
                acc[i] = s[i];
            }
            if s[4 + i].is_finite() {
                gyro[i] = s[4 + i];
            }
        }
        let modes = tracker.update(s, speed);
        let c = cls.push(&e.torque_yaw_nm, &acc, &gyro, speed, None, Some(modes));
        assert!(c.condition < k, "condition {} outside {k} classes", c.condition);
        assert!(
            c.confidence.is_finite() && (0.0..=1.0).contains(&c.confidence),
            "confidence {}",
            c.confidence
        );
    };
    let mut bytes = data.iter();
    let mut rows = 0;
    'rows: while rows < 2000 {
        let mut s = [0.0; N_SENSORS];
        for v in &mut s {
            match value(&mut bytes) {
                Some(x) => *v = x,
                None => break 'rows,
            }
        }
        let speed = value(&mut bytes).unwrap_or(30.0);
        let speed = if speed.is_finite() { 1.0 + (speed.abs() % 99.0) } else { 30.0 };
        run(&s, speed);
        rows += 1;
    }
    for _ in 0..600 {
        run(&[0.0; N_SENSORS], 30.0);
    }
}
