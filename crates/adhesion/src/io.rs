//! The one part of the library that touches the file system (a project choice: the binary,
//! the examples and a future Python package all need the same readers, with the same
//! errors naming the file, the line and the column). Everything else in the crate takes
//! values, readers and writers.
//!
//! - [`ColumnReader`] / [`Columns`]: CSV input by column name, streaming or whole, with
//!   the line-length and line-ending guards of the file-format contract
//!   (`docs/file-formats.md`).
//! - [`Output`]: a file written atomically (temporary sibling, renamed when complete), or
//!   standard output; [`TableOutput`]: the same for the CSV text of `simulate`,
//!   `estimate` and `classify`, written as Parquet when the file name ends in `.parquet`.
//! - Parquet (cargo feature `parquet`, on by default): [`ColumnReader::open`] reads a
//!   `.parquet` file behind the same methods, and [`ParquetSink`] turns the CSV text into
//!   Parquet (`docs/file-formats.md`, "Parquet files").
//! - Loaders of the TOML artefacts (vehicle, estimator tuning, speed schedule,
//!   calibration, route) and of the files a scenario names ([`resolve_scenario`]).

mod output;
#[cfg(feature = "parquet")]
mod parquet;
mod reader;

pub use output::{Output, OutputTarget, TableOutput, remove_temporary_files};
#[cfg(feature = "parquet")]
pub use parquet::{ParquetSink, decoding_parquet};
pub use reader::{
    ColumnReader, Columns, MAX_LINE_BYTES, open_source, read_track_geometry, read_track_profile,
};

use crate::error::{Result, ResultExt as _};
use crate::vehicle::{Checked, MismatchPolicy, VehicleInUse};
use contact_model::AdhesionSet;
use estimator::{EstimatorTuning, SpeedSchedule};
use fusion::Calibration;
use std::path::Path;
use vehicle_dynamics::{Scenario, ScenarioFile, Vehicle, VehicleParams};

/// True when `path` names a Parquet file: the extension `.parquet`, in any case (the
/// format of an input and of a table output is chosen by the name; `-` is CSV).
pub fn is_parquet_path(path: &str) -> bool {
    Path::new(path)
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"))
}

/// The refusal of a `.parquet` path by a build without the `parquet` feature.
#[cfg(not(feature = "parquet"))]
pub(crate) fn no_parquet(path: &str) -> crate::Error {
    crate::invalid!(
        "{path}: this build has no Parquet support (built without the cargo feature `parquet`): rebuild with the default features, or use a .csv file"
    )
}

/// Writes `text` to `target` whole (a file atomically, or standard output).
///
/// # Errors
/// A write error naming the destination.
pub fn write_all(target: &OutputTarget, text: &str) -> Result<()> {
    use std::io::Write as _;
    let mut o = Output::open(target)?;
    o.write_all(text.as_bytes())?;
    o.commit()
}

/// Reads a text file; the error names it as `what` ("vehicle file", …).
///
/// # Errors
/// The file cannot be read.
pub fn read_text(path: &Path, what: &str) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("cannot read {what} {}", path.display()))
}

/// A vehicle TOML, or the bundled Mk3.
///
/// # Errors
/// The file cannot be read or is not a valid vehicle.
pub fn load_vehicle(path: Option<&Path>) -> Result<Vehicle> {
    Vehicle::new(load_vehicle_params(path)?).context("vehicle")
}

/// A vehicle TOML, or the bundled Mk3, as the vehicle in use (with its id and file, for
/// the checks of [`crate::vehicle`]).
///
/// # Errors
/// The file cannot be read or is not a valid vehicle.
pub fn load_vehicle_in_use(path: Option<&Path>) -> Result<VehicleInUse> {
    Ok(VehicleInUse::new(
        load_vehicle(path)?,
        path.map(Path::to_path_buf),
    ))
}

/// A vehicle TOML's parameters, or the bundled Mk3's.
///
/// # Errors
/// The file cannot be read or is not a valid vehicle.
pub fn load_vehicle_params(path: Option<&Path>) -> Result<VehicleParams> {
    match path {
        Some(p) => VehicleParams::from_toml_str(&read_text(p, "vehicle file")?)
            .with_context(|| format!("in vehicle file {}", p.display())),
        None => Ok(VehicleParams::mk3()),
    }
}

/// The preset adhesion conditions, with those of a conditions TOML merged in.
///
/// # Errors
/// The file cannot be read or is invalid.
pub fn load_adhesion_set(path: Option<&Path>) -> Result<AdhesionSet> {
    let mut set = AdhesionSet::presets();
    if let Some(p) = path {
        set.merge_toml(&read_text(p, "conditions file")?)
            .with_context(|| format!("in conditions file {}", p.display()))?;
    }
    Ok(set)
}

/// An estimator tuning TOML, or the bundled default; its sample rate becomes `1 / dt_s`.
///
/// # Errors
/// The file cannot be read or is invalid; a sample rate outside 10–2000 Hz.
pub fn load_tuning(path: Option<&Path>, dt_s: f64) -> Result<EstimatorTuning> {
    let tuning = match path {
        Some(p) => EstimatorTuning::from_toml_str(&read_text(p, "tuning file")?)
            .with_context(|| format!("in tuning file {}", p.display()))?,
        None => EstimatorTuning::bundled_default().context("bundled estimator tuning")?,
    };
    crate::design::with_sample_interval(tuning, dt_s)
}

/// A speed schedule TOML.
///
/// # Errors
/// The file cannot be read or is invalid.
pub fn load_schedule(path: &Path) -> Result<SpeedSchedule> {
    SpeedSchedule::from_toml_str(&read_text(path, "schedule file")?)
        .with_context(|| format!("in schedule file {}", path.display()))
}

/// Where a calibration comes from, in messages.
fn calibration_origin(path: Option<&Path>) -> String {
    match path {
        Some(p) => format!("calibration file {}", p.display()),
        None => "the bundled calibration (fixtures/calibration/mk3.toml)".to_string(),
    }
}

/// A calibration TOML, or the bundled Mk3 calibration, for `vehicle`: refused when it was
/// made for another vehicle, unless `policy` allows it ([`crate::vehicle`]).
///
/// # Errors
/// The file cannot be read or is invalid; a [`crate::vehicle::VehicleMismatch`].
pub fn load_calibration_for(
    path: Option<&Path>,
    vehicle: &VehicleInUse,
    policy: MismatchPolicy,
) -> Result<Checked<Calibration>> {
    let cal = load_calibration(path)?;
    let mismatch = vehicle.check_calibration(&cal, &calibration_origin(path), policy)?;
    Ok(Checked::new(cal, mismatch))
}

/// A calibration TOML, or the bundled Mk3 calibration, not checked against a vehicle
/// (its classes, or use with the vehicle it records; [`load_calibration_for`] checks).
///
/// # Errors
/// The file cannot be read or is invalid.
pub fn load_calibration(path: Option<&Path>) -> Result<Calibration> {
    match path {
        Some(p) => Calibration::from_toml_str(&read_text(p, "calibration file")?)
            .with_context(|| format!("in calibration file {}", p.display())),
        None => Calibration::bundled_mk3().context("bundled calibration"),
    }
}

/// A sensor map TOML ([`crate::sensor_map`]), or the toolkit's own column layout.
///
/// # Errors
/// The file cannot be read or is invalid (named, with the field and the accepted values).
pub fn load_sensor_map(path: Option<&Path>) -> Result<crate::sensor_map::SensorMap> {
    match path {
        Some(p) => {
            let source = format!("sensor map {}", p.display());
            crate::sensor_map::SensorMap::from_toml(&read_text(p, "sensor map")?, &source)
        }
        None => Ok(crate::sensor_map::SensorMap::default()),
    }
}

/// A route TOML (`docs/file-formats.md`: `name` and `[[point]]`s of `distance_m`,
/// `lat_deg`, `lon_deg`).
///
/// # Errors
/// The file cannot be read or is invalid (named).
pub fn load_route(path: &Path) -> Result<crate::map::Route> {
    crate::map::Route::from_toml_str(&read_text(path, "route file")?)
        .with_context(|| format!("in route file {}", path.display()))
}

/// A scenario with everything it refers to loaded.
#[derive(Debug, Clone)]
pub struct ResolvedScenario {
    /// The merged scenario file (what a sidecar records).
    pub file: ScenarioFile,
    /// The validated scenario.
    pub scenario: Scenario,
    /// Vehicle TOML text actually used.
    pub vehicle_toml: String,
    /// Extra conditions TOML text, if any.
    pub conditions_toml: Option<String>,
}

/// Loads the files a (path-resolved) scenario file names — vehicle, extra conditions,
/// measured irregularity, track geometry — and validates the scenario.
///
/// # Errors
/// A file that cannot be read or is invalid (named); an invalid scenario.
pub fn resolve_scenario(file: ScenarioFile) -> Result<ResolvedScenario> {
    let vehicle_toml = match &file.vehicle_file {
        Some(p) => read_text(Path::new(p), "vehicle file")?,
        None => vehicle_dynamics::params::MK3_TOML.to_string(),
    };
    let vehicle = VehicleParams::from_toml_str(&vehicle_toml).with_context(|| {
        format!(
            "in vehicle file {}",
            file.vehicle_file.as_deref().unwrap_or("(bundled mk3.toml)")
        )
    })?;
    resolve_with_vehicle(file, vehicle, vehicle_toml)
}

/// As [`resolve_scenario`] on `vehicle` (parsed once by the caller: the runs of a sweep,
/// a training set) instead of the file's `vehicle_file`, which must be unset.
///
/// # Errors
/// As [`resolve_scenario`]; a scenario naming a vehicle file of its own.
pub fn resolve_scenario_on(
    file: ScenarioFile,
    vehicle: &VehicleParams,
) -> Result<ResolvedScenario> {
    if let Some(p) = &file.vehicle_file {
        crate::bail!(
            "the scenario names the vehicle file {p}, but runs on a vehicle given (a bug)"
        );
    }
    resolve_with_vehicle(file, vehicle.clone(), vehicle.to_toml_string())
}

fn resolve_with_vehicle(
    file: ScenarioFile,
    vehicle: VehicleParams,
    vehicle_toml: String,
) -> Result<ResolvedScenario> {
    let mut conditions = AdhesionSet::presets();
    let conditions_toml = match &file.adhesion.conditions_file {
        Some(p) => {
            let t = read_text(Path::new(p), "conditions file")?;
            conditions
                .merge_toml(&t)
                .with_context(|| format!("in conditions file {p}"))?;
            Some(t)
        }
        None => None,
    };
    let measured = match &file.irregularity.file {
        Some(p) => Some(read_track_profile(p, "in irregularity file")?),
        None => None,
    };
    let geometry = match &file.track.file {
        Some(p) => Some(read_track_geometry(p)?),
        None => None,
    };
    let scenario = Scenario::from_file_with_track(&file, vehicle, conditions, measured, geometry)
        .context("scenario")?;
    Ok(ResolvedScenario {
        file,
        scenario,
        vehicle_toml,
        conditions_toml,
    })
}

/// Opens a sweep summary file for writing rows after `header`: a new file (header
/// written and flushed), or with `resume` an interrupted one, whose complete rows are
/// checked against `expected` ([`crate::sweep::completed_rows`]), a truncated last line
/// dropped (atomically: a failure leaves the file as it was) and the file opened for
/// appending. Returns the file and the number of rows already done.
///
/// # Errors
/// The file cannot be read, rewritten or written; its rows are not this sweep's.
pub fn open_summary(
    path: &Path,
    resume: bool,
    header: &str,
    expected: &[crate::sweep::Case],
) -> Result<(std::fs::File, usize)> {
    use std::io::Write as _;
    let name = path.display().to_string();
    let done = if resume && path.exists() {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("--resume: cannot read {name}"))?;
        let (n, complete) = crate::sweep::completed_rows(&name, &text, header, expected)?;
        if complete != text.len() {
            let rewrite = || -> Result<()> {
                let mut o = Output::open(&OutputTarget::File(path.to_path_buf()))?;
                o.write_all(&text.as_bytes()[..complete])?;
                o.commit()
            };
            rewrite().with_context(|| format!("--resume: cannot rewrite {name}"))?;
        }
        n
    } else {
        0
    };
    let file = if done > 0 {
        std::fs::OpenOptions::new().append(true).open(path)
    } else {
        std::fs::File::create(path)
    }
    .with_context(|| format!("cannot write {name}"))?;
    if done == 0 {
        let mut f = &file;
        writeln!(f, "{header}")
            .and_then(|()| f.flush())
            .with_context(|| format!("cannot write {name}"))?;
    }
    Ok((file, done))
}

/// Writes FILE.scenario.toml (and copies of the vehicle and conditions files) so that
/// `simulate --scenario FILE.scenario.toml` repeats the run exactly.
///
/// # Errors
/// A file that cannot be written (named).
pub fn write_sidecars(path: &Path, r: &ResolvedScenario) -> Result<()> {
    let stem = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut file = r.file.clone();
    let vehicle_name = format!("{stem}.vehicle.toml");
    file.vehicle_file = Some(vehicle_name.clone());
    write_text(&path.with_file_name(&vehicle_name), &r.vehicle_toml)?;
    if let Some(c) = &r.conditions_toml {
        let name = format!("{stem}.conditions.toml");
        file.adhesion.conditions_file = Some(name.clone());
        write_text(&path.with_file_name(&name), c)?;
    }
    let text = format!(
        "# Scenario of {stem}, written by adhesion-cli {} simulate.\n# Repeat with: adhesion-cli simulate --scenario {stem}.scenario.toml --output {stem}\n{}",
        env!("CARGO_PKG_VERSION"),
        file.to_toml_string()
    );
    write_text(&path.with_file_name(format!("{stem}.scenario.toml")), &text)
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    use std::io::Write as _;
    let mut o = Output::open(&OutputTarget::File(path.to_path_buf()))?;
    o.write_all(text.as_bytes())?;
    o.commit()
}
