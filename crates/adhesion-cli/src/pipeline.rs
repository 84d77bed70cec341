//! The per-sample chain shared by `classify`, `run`, `sweep` and `calibrate`: sensors →
//! estimator → indicators (→ IMM) → fuzzy classifier. Nothing here reads files except the
//! optional calibration / track profile named by the options.

use crate::estimate::Filter;
use anyhow::{Context, Result, bail};
use clap::Args;
use estimator::Estimate;
use fusion::{Calibration, Classification, Classifier, ModeModels, ModeTracker, ModeTrackerConfig};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use vehicle_dynamics::{TrackProfile, Vehicle};

/// Options of the classification chain (flattened into `classify`, `run`, `sweep`).
#[derive(Debug, Args, Clone, Default)]
pub struct ClassifyOptions {
    /// Calibration TOML (thresholds, membership functions, rule weights) from
    /// `adhesion-cli calibrate`; default the bundled Mk3 calibration
    /// (fixtures/calibration/mk3.toml).
    #[arg(long)]
    pub calibration: Option<PathBuf>,
    /// Leave the multiple-model tracker (IMM and bank, one linearised vehicle model per
    /// condition) out of the fusion: indicators only (cheaper; see docs/classify.md).
    #[arg(long)]
    pub no_imm: bool,
}

/// The mode tracker's models for the classes (the four presets, by name)
/// at sample interval `dt`.
pub fn mode_models(classes: &[String], vehicle: &Vehicle, dt: f64) -> Result<Arc<ModeModels>> {
    let mut conditions = Vec::new();
    for c in classes {
        let p = contact_model::Preset::from_name(c).with_context(|| {
            format!(
                "the multiple-model tracker knows the preset conditions (dry, wet, low, very-low), not '{c}'; use --no-imm with a custom calibration"
            )
        })?;
        conditions.push((c.clone(), p.params().initial_slope_factor()));
    }
    let mut config = ModeTrackerConfig::with_slopes(conditions);
    config.design.sample_rate_hz = 1.0 / dt;
    Ok(Arc::new(
        ModeModels::new(vehicle, &config).context("multiple-model tracker")?,
    ))
}

/// Loads the calibration named by the options, or the bundled one.
pub fn load_calibration(opts: &ClassifyOptions) -> Result<Arc<Calibration>> {
    Ok(Arc::new(match &opts.calibration {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read calibration file {}", p.display()))?;
            Calibration::from_toml_str(&text)
                .with_context(|| format!("in calibration file {}", p.display()))?
        }
        None => Calibration::bundled_mk3().context("bundled calibration")?,
    }))
}

/// Measured track geometry (alignment) looked up at each wheelset.
#[derive(Debug, Clone)]
pub struct Track {
    profile: TrackProfile,
    offsets_m: [f64; 4],
}

impl Track {
    /// Reads a track profile CSV (`distance_m`, `alignment_m`, uniform spacing) for the
    /// vehicle's wheelset offsets.
    pub fn load(path: &Path, vehicle: &Vehicle) -> Result<Self> {
        let p = path.display().to_string();
        let cols = crate::table::Columns::read(&p, &["distance_m", "alignment_m"])?;
        let profile = TrackProfile::from_samples(cols.get("distance_m"), cols.get("alignment_m"))
            .with_context(|| format!("track profile {p}"))?;
        Ok(Self::new(profile, vehicle))
    }

    /// A profile for the vehicle's wheelset offsets.
    pub fn new(profile: TrackProfile, vehicle: &Vehicle) -> Self {
        Self {
            profile,
            offsets_m: *vehicle.wheelset_offsets_m(),
        }
    }

    /// Alignment at each wheelset when the leading one is at `distance_m`; `None` off the
    /// profile.
    pub fn at(&self, distance_m: f64) -> Option<[f64; 4]> {
        let (a, b) = (self.profile.start_m(), self.profile.end_m());
        let xs: [f64; 4] = std::array::from_fn(|i| distance_m - self.offsets_m[i]);
        if xs.iter().all(|x| (a..=b).contains(x)) {
            Some(std::array::from_fn(|i| self.profile.at(xs[i])))
        } else {
            None
        }
    }
}

/// Estimator + classifier for one vehicle, one sample at a time.
pub struct Pipeline {
    filter: Filter,
    classifier: Classifier,
    modes: Option<ModeTracker>,
    gyro_hold: [f64; 4],
    acc_hold: [f64; 4],
}

impl Pipeline {
    /// Builds the chain at sample interval `dt`.
    pub fn new(
        filter: Filter,
        cal: Arc<Calibration>,
        dt: f64,
        track: bool,
        modes: Option<Arc<ModeModels>>,
    ) -> Result<Self> {
        let classifier = Classifier::new(cal, dt, track, modes.is_some()).context("classifier")?;
        Ok(Self {
            filter,
            classifier,
            modes: modes.map(ModeTracker::from_models),
            gyro_hold: [0.0; 4],
            acc_hold: [0.0; 4],
        })
    }

    /// The classifier (its calibration, methods used).
    pub fn classifier(&self) -> &Classifier {
        &self.classifier
    }

    /// One sample: the 14 sensors (NaN = gap), speed, and the alignment at the wheelsets
    /// in track-data mode. A NaN gyro holds its last finite value for the indicators.
    pub fn step(
        &mut self,
        sensors: &[f64; 14],
        speed_mps: f64,
        alignment_m: Option<&[f64; 4]>,
    ) -> (Estimate, &Classification) {
        let e = self.filter.update(sensors, speed_mps);
        hold(&mut self.acc_hold, &sensors[0..4]);
        hold(&mut self.gyro_hold, &sensors[4..8]);
        let modes = self.modes.as_mut().map(|m| m.update(sensors, speed_mps));
        let c = self.classifier.push(
            &e.torque_yaw_nm,
            &self.acc_hold,
            &self.gyro_hold,
            speed_mps,
            alignment_m,
            modes,
        );
        (e, c)
    }

    /// One sample from estimates already made (estimates-CSV input).
    pub fn step_estimates(
        &mut self,
        torque_nm: &[f64; 4],
        acc_mps2: &[f64; 4],
        gyro_radps: &[f64; 4],
        speed_mps: f64,
        alignment_m: Option<&[f64; 4]>,
    ) -> &Classification {
        hold(&mut self.acc_hold, acc_mps2);
        hold(&mut self.gyro_hold, gyro_radps);
        self.classifier.push(
            torque_nm,
            &self.acc_hold,
            &self.gyro_hold,
            speed_mps,
            alignment_m,
            None,
        )
    }
}

/// Sample-and-hold of the last finite value of each channel.
fn hold(held: &mut [f64; 4], new: &[f64]) {
    for (h, v) in held.iter_mut().zip(new) {
        if v.is_finite() {
            *h = *v;
        }
    }
}

/// Refuses a speed the indicators cannot use.
pub fn check_speed(what: &str, speed_mps: f64) -> Result<()> {
    if !(speed_mps.is_finite() && (1.0..=100.0).contains(&speed_mps)) {
        bail!("{what}: speed_mps = {speed_mps} is outside 1 ..= 100 m/s (speed in km/h?)");
    }
    Ok(())
}
