//! What a simulation run is: vehicle, speed, adhesion along the track, irregularity,
//! sensors, duration, sample rate and seed. Read from TOML ([`ScenarioFile`]) or built in
//! code, and validated into a [`Scenario`].
//!
//! ```toml
//! duration_s = 60.0          # (0, 3600]
//! sample_rate_hz = 200.0     # [10, 2000]
//! seed = 1                   # every random choice (irregularity phases, sensor noise)
//! settle_s = 3.0             # [0, 60] run-in simulated before t = 0, not recorded
//!
//! [speed]                    # m/s, each in [2, 100]
//! constant_mps = 30.0        # or:
//! # profile = [[0.0, 20.0], [20.0, 40.0]]   # (time_s, speed_mps), linear between
//!
//! [adhesion]
//! default = "dry"
//! patches = [{ start_m = 300.0, end_m = 450.0, condition = "low" }]
//! # step_at_s = 15.0 ; step_to = "low"   (the paper's step: a patch from where the
//! #                                       leading wheelset is at 15 s to the end)
//!
//! [irregularity]
//! level = "low"              # ERRI B176 "low" or "high"
//! scale = 1.0                # [0, 10]: 0.5 / 1 / 2 = half / full / double
//! # seed = 7                 # default: the scenario seed
//!
//! [sensors]
//! preset = "ideal"           # ideal | mems | tactical (per-sensor error model)
//! accel_noise_mps2 = 0.02    # rms per sample, [0, 10]
//! gyro_noise_radps = 0.001   # rms per sample, [0, 1]
//! accel_bias_mps2 = 0.0      # [-10, 10]
//! gyro_bias_radps = 0.0      # [-1, 1]
//! # [sensors.accel], [sensors.gyro], [sensors.accel_each.<site>], [sensors.gyro_each.<site>]:
//! # see crate::sensors::SensorSpec
//!
//! [track]                    # default: straight level track
//! curves = [{ start_m = 200.0, transition_m = 80.0, length_m = 400.0, radius_m = 1000.0, cant_mm = 100.0 }]
//! # radius_m signed (+ left-hand), |R| >= 150; cant_mm in [0, 180] over 1500 mm;
//! # exit_transition_m (default transition_m). Or: file = "route.geometry.csv"
//! ```
//!
//! File references (`vehicle_file`, `adhesion.conditions_file`, `irregularity.file`,
//! `track.file`) are resolved by the caller (the CLI reads files; this crate does not).

use crate::error::{VehicleError, check_range};
use crate::irregularity::{IrregularityLevel, TrackProfile};
use crate::params::VehicleParams;
use crate::track::{CurveSpec, TrackGeometry};
use contact_model::AdhesionSet;
use serde::{Deserialize, Serialize};

pub use crate::sensors::SensorSpec;

/// Lowest accepted speed \[m/s\]: the creepage terms scale with 1/V and the filter model
/// with it; below this the plan-view creep model is not meaningful (and stiff).
pub const MIN_SPEED_MPS: f64 = 2.0;
/// Highest accepted speed \[m/s\] (360 km/h; the Mk3's own limit is 56 m/s).
pub const MAX_SPEED_MPS: f64 = 100.0;

/// A scenario as written in TOML.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Vehicle TOML path (resolved by the caller); default the bundled Mk3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_file: Option<String>,
    /// Recorded duration \[s\].
    #[serde(default = "default_duration")]
    pub duration_s: f64,
    /// Output sample rate \[Hz\].
    #[serde(default = "default_rate")]
    pub sample_rate_hz: f64,
    /// Seed of every random choice.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Run-in before t = 0 \[s\], simulated but not recorded.
    #[serde(default = "default_settle")]
    pub settle_s: f64,
    /// Speed.
    #[serde(default)]
    pub speed: SpeedFile,
    /// Adhesion along the track.
    #[serde(default)]
    pub adhesion: AdhesionFile,
    /// Irregularity.
    #[serde(default)]
    pub irregularity: IrregularityFile,
    /// Sensors.
    #[serde(default)]
    pub sensors: SensorSpec,
    /// Creep law at the contacts: `polach` (default) or `linear` (Kalker scaled by each
    /// condition's (k_A + k_S)/2, for checks).
    #[serde(default)]
    pub creep_law: CreepLawChoice,
    /// Track geometry (curves and cant); default straight level track.
    #[serde(default, skip_serializing_if = "TrackFile::is_straight")]
    pub track: TrackFile,
}

/// Track geometry section: either curves in shorthand or a geometry table file (CSV with
/// `distance_m, curvature_1pm, cant_rad`, resolved by the caller), not both.
///
/// ```toml
/// [track]
/// curves = [{ start_m = 200.0, transition_m = 80.0, length_m = 400.0, radius_m = 1000.0, cant_mm = 100.0 }]
/// # file = "route.geometry.csv"
/// ```
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackFile {
    /// Curves (see [`CurveSpec`]), in order, not overlapping.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub curves: Vec<CurveSpec>,
    /// Geometry table CSV, resolved by the caller.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
}

impl TrackFile {
    /// True when nothing is given (straight level track).
    pub fn is_straight(&self) -> bool {
        self.curves.is_empty() && self.file.is_none()
    }
}

/// Which creep law the simulation uses at the contacts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CreepLawChoice {
    /// Polach's nonlinear law with each condition's parameters.
    #[default]
    Polach,
    /// Kalker's linear law scaled by each condition's (k_A + k_S)/2.
    Linear,
}

fn default_duration() -> f64 {
    60.0
}
fn default_rate() -> f64 {
    200.0
}
fn default_seed() -> u64 {
    1
}
fn default_settle() -> f64 {
    3.0
}

impl Default for ScenarioFile {
    fn default() -> Self {
        Self {
            vehicle_file: None,
            duration_s: default_duration(),
            sample_rate_hz: default_rate(),
            seed: default_seed(),
            settle_s: default_settle(),
            speed: SpeedFile::default(),
            adhesion: AdhesionFile::default(),
            irregularity: IrregularityFile::default(),
            sensors: SensorSpec::default(),
            creep_law: CreepLawChoice::default(),
            track: TrackFile::default(),
        }
    }
}

/// Speed section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedFile {
    /// Constant speed \[m/s\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub constant_mps: Option<f64>,
    /// (time_s, speed_mps) points, linear between, held after the last.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<Vec<[f64; 2]>>,
}

impl Default for SpeedFile {
    fn default() -> Self {
        Self {
            constant_mps: Some(30.0),
            profile: None,
        }
    }
}

/// One adhesion patch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Patch {
    /// Start distance \[m\] (from the leading wheelset's position at t = 0).
    pub start_m: f64,
    /// End distance \[m\].
    pub end_m: f64,
    /// Condition name.
    pub condition: String,
}

/// Adhesion section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdhesionFile {
    /// Condition everywhere outside patches.
    #[serde(default = "default_condition")]
    pub default: String,
    /// Patches; a later patch overrides an earlier one where they overlap.
    #[serde(default)]
    pub patches: Vec<Patch>,
    /// Step time \[s\] of the paper's step test.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_at_s: Option<f64>,
    /// Condition after the step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_to: Option<String>,
    /// Extra conditions TOML (resolved by the caller).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conditions_file: Option<String>,
}

fn default_condition() -> String {
    "dry".to_string()
}

impl Default for AdhesionFile {
    fn default() -> Self {
        Self {
            default: default_condition(),
            patches: Vec::new(),
            step_at_s: None,
            step_to: None,
            conditions_file: None,
        }
    }
}

/// Irregularity section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IrregularityFile {
    /// ERRI B176 level.
    #[serde(default = "default_level")]
    pub level: IrregularityLevel,
    /// Scale factor \[-\].
    #[serde(default = "default_scale")]
    pub scale: f64,
    /// Seed of the realisation (default: the scenario seed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Measured profile CSV (`distance_m`, `alignment_m`), resolved by the caller.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
}

fn default_level() -> IrregularityLevel {
    IrregularityLevel::Low
}
fn default_scale() -> f64 {
    1.0
}

impl Default for IrregularityFile {
    fn default() -> Self {
        Self {
            level: default_level(),
            scale: default_scale(),
            seed: None,
            file: None,
        }
    }
}

impl ScenarioFile {
    /// Parses a scenario TOML document (unknown keys rejected).
    pub fn from_toml_str(text: &str) -> Result<Self, VehicleError> {
        toml::from_str(text).map_err(|e| VehicleError::Toml {
            what: "scenario file",
            message: e.to_string(),
        })
    }
    /// As TOML text.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }
}

/// Speed over time.
#[derive(Debug, Clone, PartialEq)]
pub enum SpeedProfile {
    /// Constant speed \[m/s\].
    Constant(f64),
    /// Piecewise-linear (time_s, speed_mps), starting at t = 0, held after the last point;
    /// `cum_m` is the distance at each point.
    Linear {
        /// Points.
        points: Vec<(f64, f64)>,
        /// Distance travelled at each point \[m\].
        cum_m: Vec<f64>,
    },
}

impl SpeedProfile {
    /// Validated constant speed.
    pub fn constant(v: f64) -> Result<Self, VehicleError> {
        check_range("speed.constant_mps", v, MIN_SPEED_MPS, MAX_SPEED_MPS, false)?;
        Ok(Self::Constant(v))
    }

    /// Validated profile: times start at 0 and increase strictly; speeds within range.
    pub fn linear(points: &[[f64; 2]]) -> Result<Self, VehicleError> {
        if points.is_empty() {
            return Err(VehicleError::SpeedProfile("profile has no points".into()));
        }
        if points[0][0] != 0.0 {
            return Err(VehicleError::SpeedProfile(format!(
                "first point must be at time 0 s, got {} s",
                points[0][0]
            )));
        }
        let mut pts = Vec::with_capacity(points.len());
        let mut cum = Vec::with_capacity(points.len());
        for (k, p) in points.iter().enumerate() {
            let [t, v] = *p;
            check_range(
                &format!("speed.profile[{k}] speed_mps"),
                v,
                MIN_SPEED_MPS,
                MAX_SPEED_MPS,
                false,
            )?;
            if !t.is_finite() || (k > 0 && t <= points[k - 1][0]) {
                return Err(VehicleError::SpeedProfile(format!(
                    "times must increase strictly: point {k} at {t} s"
                )));
            }
            let c = if k == 0 {
                0.0
            } else {
                let (t0, v0) = (points[k - 1][0], points[k - 1][1]);
                cum[k - 1] + 0.5 * (v0 + v) * (t - t0)
            };
            pts.push((t, v));
            cum.push(c);
        }
        Ok(Self::Linear {
            points: pts,
            cum_m: cum,
        })
    }

    /// Speed at time `t` \[s\] (t < 0: the initial speed).
    #[inline]
    pub fn speed(&self, t: f64) -> f64 {
        match self {
            Self::Constant(v) => *v,
            Self::Linear { points, .. } => {
                let k = segment(points, t);
                match k {
                    None => points[0].1,
                    Some(k) if k + 1 >= points.len() => points[k].1,
                    Some(k) => {
                        let ((t0, v0), (t1, v1)) = (points[k], points[k + 1]);
                        v0 + (v1 - v0) * (t - t0) / (t1 - t0)
                    }
                }
            }
        }
    }

    /// Distance travelled since t = 0 \[m\] (negative before 0, at the initial speed).
    #[inline]
    pub fn distance(&self, t: f64) -> f64 {
        match self {
            Self::Constant(v) => v * t,
            Self::Linear { points, cum_m } => match segment(points, t) {
                None => points[0].1 * t,
                Some(k) => {
                    let (t0, v0) = points[k];
                    let v = self.speed(t);
                    cum_m[k] + 0.5 * (v0 + v) * (t - t0)
                }
            },
        }
    }

    /// Longitudinal acceleration dV/dt at time `t` \[m/s²\] (the slope of the segment that
    /// starts at or before `t`; zero before the first and after the last point).
    #[inline]
    pub fn acceleration(&self, t: f64) -> f64 {
        match self {
            Self::Constant(_) => 0.0,
            Self::Linear { points, .. } => match segment(points, t) {
                Some(k) if k + 1 < points.len() => {
                    let ((t0, v0), (t1, v1)) = (points[k], points[k + 1]);
                    (v1 - v0) / (t1 - t0)
                }
                _ => 0.0,
            },
        }
    }

    /// Smallest and largest speed \[m/s\].
    pub fn range(&self) -> (f64, f64) {
        match self {
            Self::Constant(v) => (*v, *v),
            Self::Linear { points, .. } => {
                points.iter().fold((f64::INFINITY, 0.0), |(lo, hi), p| {
                    (lo.min(p.1), hi.max(p.1))
                })
            }
        }
    }
}

/// Index of the profile segment containing `t` (None before the first point).
#[inline]
fn segment(points: &[(f64, f64)], t: f64) -> Option<usize> {
    if t < points[0].0 {
        return None;
    }
    // Profiles have few points: a linear scan from the end is cheapest.
    Some(
        (0..points.len())
            .rev()
            .find(|&k| points[k].0 <= t)
            .unwrap_or(0),
    )
}

/// Where the irregularity comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum IrregularitySource {
    /// ERRI B176 synthesis.
    Synthetic {
        /// Level.
        level: IrregularityLevel,
        /// Seed of the phases.
        seed: u64,
    },
    /// A measured profile.
    Measured(TrackProfile),
}

/// Adhesion along the track, resolved against a condition set.
#[derive(Debug, Clone, PartialEq)]
pub struct AdhesionLayout {
    /// Condition names used, index 0 the default.
    pub names: Vec<String>,
    /// Patches (start_m, end_m, index into `names`); later ones win.
    pub patches: Vec<(f64, f64, usize)>,
}

impl AdhesionLayout {
    /// Index of the condition at distance `x_m`.
    #[inline]
    pub fn condition_at(&self, x_m: f64) -> usize {
        for &(a, b, idx) in self.patches.iter().rev() {
            if x_m >= a && x_m < b {
                return idx;
            }
        }
        0
    }

    /// Indices of the conditions met somewhere on `[from_m, to_m)`, ascending (exact: the
    /// condition is constant between the patches' ends, so one look inside each piece).
    pub fn conditions_between(&self, from_m: f64, to_m: f64) -> Vec<usize> {
        let mut cuts: Vec<f64> = std::iter::once(from_m)
            .chain(self.patches.iter().flat_map(|&(a, b, _)| [a, b]))
            .filter(|x| *x >= from_m && *x < to_m)
            .collect();
        cuts.sort_by(f64::total_cmp);
        cuts.push(to_m);
        let mut met: Vec<usize> = cuts
            .windows(2)
            .filter(|w| w[1] > w[0])
            .map(|w| self.condition_at(w[0]))
            .collect();
        met.sort_unstable();
        met.dedup();
        met
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod layout_tests {
    use super::AdhesionLayout;

    fn layout() -> AdhesionLayout {
        AdhesionLayout {
            names: ["dry", "wet", "low"].map(String::from).to_vec(),
            // wet 100–200 m, low 150–160 m on top of it (later wins)
            patches: vec![(100.0, 200.0, 1), (150.0, 160.0, 2)],
        }
    }

    #[test]
    fn conditions_between_is_exact_at_the_patch_ends() {
        let l = layout();
        assert_eq!(l.conditions_between(0.0, 100.0), vec![0]);
        assert_eq!(l.conditions_between(0.0, 100.5), vec![0, 1]);
        assert_eq!(l.conditions_between(100.0, 150.0), vec![1]);
        assert_eq!(l.conditions_between(155.0, 158.0), vec![2]);
        assert_eq!(l.conditions_between(0.0, 1000.0), vec![0, 1, 2]);
        assert_eq!(l.conditions_between(200.0, 1000.0), vec![0]);
        // a control: a dense scan gives the same sets
        for (a, b) in [(0.0, 100.5), (120.0, 155.0), (158.0, 230.0)] {
            let mut scan: Vec<usize> = (0..=10_000)
                .map(|k| a + (b - a) * f64::from(k) / 10_001.0)
                .map(|x| l.condition_at(x))
                .collect();
            scan.sort_unstable();
            scan.dedup();
            assert_eq!(l.conditions_between(a, b), scan, "[{a}, {b})");
        }
    }
}

/// A validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Vehicle parameters.
    pub vehicle: VehicleParams,
    /// Conditions known to the run (presets and user ones).
    pub conditions: AdhesionSet,
    /// Recorded duration \[s\].
    pub duration_s: f64,
    /// Sample rate \[Hz\].
    pub sample_rate_hz: f64,
    /// Run-in \[s\].
    pub settle_s: f64,
    /// Seed.
    pub seed: u64,
    /// Speed.
    pub speed: SpeedProfile,
    /// Adhesion along the track.
    pub adhesion: AdhesionLayout,
    /// Irregularity source.
    pub irregularity: IrregularitySource,
    /// Irregularity scale factor.
    pub irregularity_scale: f64,
    /// Sensors.
    pub sensors: SensorSpec,
    /// Creep law.
    pub creep_law: CreepLawChoice,
    /// Track geometry (straight level track when empty).
    pub track: TrackGeometry,
}

impl Scenario {
    /// Validates a scenario file. `vehicle`, `conditions` and `measured` are what the
    /// caller loaded from the files the scenario names (or the defaults).
    pub fn from_file(
        file: &ScenarioFile,
        vehicle: VehicleParams,
        conditions: AdhesionSet,
        measured: Option<TrackProfile>,
    ) -> Result<Self, VehicleError> {
        Self::from_file_with_track(file, vehicle, conditions, measured, None)
    }

    /// As [`Scenario::from_file`], with the geometry table the scenario's `track.file`
    /// names, loaded by the caller ([`TrackGeometry::from_samples`]). A `track.file`
    /// without `geometry`, or both `track.curves` and a table, are refused.
    pub fn from_file_with_track(
        file: &ScenarioFile,
        vehicle: VehicleParams,
        conditions: AdhesionSet,
        measured: Option<TrackProfile>,
        geometry: Option<TrackGeometry>,
    ) -> Result<Self, VehicleError> {
        vehicle.check()?;
        let track = match (geometry, &file.track.file, file.track.curves.is_empty()) {
            (Some(_), _, false) => {
                return Err(VehicleError::TrackGeometry(
                    "give either track.curves or a geometry file (track.file), not both".into(),
                ));
            }
            (Some(g), _, true) => g,
            (None, Some(f), _) => {
                return Err(VehicleError::TrackGeometry(format!(
                    "track.file = '{f}' was not loaded (the caller reads the file and passes it to Scenario::from_file_with_track)"
                )));
            }
            (None, None, _) => TrackGeometry::from_curves(&file.track.curves)?,
        };
        check_range("duration_s", file.duration_s, 0.0, 3600.0, true)?;
        check_range("sample_rate_hz", file.sample_rate_hz, 10.0, 2000.0, false)?;
        check_range("settle_s", file.settle_s, 0.0, 60.0, false)?;
        let speed = match (&file.speed.constant_mps, &file.speed.profile) {
            (Some(_), Some(_)) => {
                return Err(VehicleError::SpeedProfile(
                    "give either speed.constant_mps or speed.profile, not both".into(),
                ));
            }
            (Some(v), None) => SpeedProfile::constant(*v)?,
            (None, Some(p)) => SpeedProfile::linear(p)?,
            (None, None) => {
                return Err(VehicleError::SpeedProfile(
                    "no speed: give speed.constant_mps or speed.profile".into(),
                ));
            }
        };
        let a = &file.adhesion;
        // A name that is not in the set: the error names the scenario field that gave it.
        let lookup = |name: &str, field: &dyn Fn() -> String| {
            conditions
                .get(name)
                .map(|c| c.name().to_string())
                .map_err(|source| VehicleError::Condition {
                    field: field(),
                    source,
                })
        };
        let mut names: Vec<String> = vec![lookup(&a.default, &|| "adhesion.default".into())?];
        let mut index_of =
            |name: &str, field: &dyn Fn() -> String| -> Result<usize, VehicleError> {
                let n = lookup(name, field)?;
                Ok(match names.iter().position(|x| *x == n) {
                    Some(i) => i,
                    None => {
                        names.push(n);
                        names.len() - 1
                    }
                })
            };
        let mut patches = Vec::new();
        for (k, p) in a.patches.iter().enumerate() {
            check_range(
                &format!("adhesion.patches[{k}].start_m"),
                p.start_m,
                -1e7,
                1e7,
                false,
            )?;
            check_range(
                &format!("adhesion.patches[{k}].end_m"),
                p.end_m,
                -1e7,
                1e7,
                false,
            )?;
            if p.end_m <= p.start_m {
                return Err(VehicleError::PatchOrder {
                    index: k + 1,
                    start_m: p.start_m,
                    end_m: p.end_m,
                });
            }
            patches.push((
                p.start_m,
                p.end_m,
                index_of(&p.condition, &|| format!("adhesion.patches[{k}].condition"))?,
            ));
        }
        match (a.step_at_s, &a.step_to) {
            (Some(t), Some(to)) => {
                check_range("adhesion.step_at_s", t, 0.0, file.duration_s, false)?;
                patches.push((
                    speed.distance(t),
                    f64::INFINITY,
                    index_of(to, &|| "adhesion.step_to".into())?,
                ));
            }
            (None, None) => {}
            _ => {
                return Err(VehicleError::SpeedProfile(
                    "adhesion step needs both step_at_s and step_to".into(),
                ));
            }
        }
        let irr = &file.irregularity;
        check_range("irregularity.scale", irr.scale, 0.0, 10.0, false)?;
        let irregularity = match measured {
            Some(p) => IrregularitySource::Measured(p),
            None => IrregularitySource::Synthetic {
                level: irr.level,
                seed: irr.seed.unwrap_or(file.seed),
            },
        };
        file.sensors.check()?;
        Ok(Self {
            vehicle,
            conditions,
            duration_s: file.duration_s,
            sample_rate_hz: file.sample_rate_hz,
            settle_s: file.settle_s,
            seed: file.seed,
            speed,
            adhesion: AdhesionLayout { names, patches },
            irregularity,
            irregularity_scale: irr.scale,
            sensors: file.sensors.clone(),
            creep_law: file.creep_law,
            track,
        })
    }

    /// Number of recorded samples.
    pub fn sample_count(&self) -> usize {
        (self.duration_s * self.sample_rate_hz).round() as usize
    }
}
