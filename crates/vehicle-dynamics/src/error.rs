//! Typed errors of the vehicle model, its inputs and the simulation.

use contact_model::ContactError;
use thiserror::Error;

/// Everything that can go wrong when building or running a vehicle simulation.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum VehicleError {
    /// A parameter outside its accepted range (or not finite).
    #[error("{field} = {value} is outside the accepted range {range}")]
    OutOfRange {
        /// Parameter name, with its unit suffix (and its TOML table).
        field: String,
        /// The value given.
        value: f64,
        /// The accepted range.
        range: String,
    },
    /// The contact model refused its inputs.
    #[error("wheel/rail contact")]
    Contact(#[from] ContactError),
    /// A scenario field names an adhesion condition the set does not have (or it is
    /// invalid); `field` is the scenario key, e.g. `adhesion.patches[1].condition`.
    #[error("{field}")]
    Condition {
        /// The scenario key that gave the name.
        field: String,
        /// The contact model's refusal (names the condition and the known ones).
        #[source]
        source: ContactError,
    },
    /// A TOML document could not be parsed (unknown or missing key, wrong type).
    #[error("{what}: {message}")]
    Toml {
        /// Which document (vehicle, scenario).
        what: &'static str,
        /// The parser's message (names the line and key).
        message: String,
    },
    /// An adhesion patch ends before it starts.
    #[error(
        "adhesion patch {index} ends at {end_m} m before it starts at {start_m} m (need start < end)"
    )]
    PatchOrder {
        /// 1-based patch number.
        index: usize,
        /// Start \[m\].
        start_m: f64,
        /// End \[m\].
        end_m: f64,
    },
    /// A speed profile that is not usable.
    #[error("speed profile: {0}")]
    SpeedProfile(String),
    /// A measured irregularity profile that is not usable.
    #[error("irregularity profile: {0}")]
    Irregularity(String),
    /// A measured irregularity profile does not cover the distance the run needs.
    #[error(
        "irregularity profile covers {have_from_m} m to {have_to_m} m, but the run needs {need_from_m} m to {need_to_m} m (all wheelsets over the whole run); distance_m is in metres (a column in km looks 1000 times too short)"
    )]
    IrregularityTooShort {
        /// Profile start \[m\].
        have_from_m: f64,
        /// Profile end \[m\].
        have_to_m: f64,
        /// Needed start \[m\].
        need_from_m: f64,
        /// Needed end \[m\].
        need_to_m: f64,
    },
    /// A per-sensor table names a site that does not exist.
    #[error("{table}: unknown sensor site '{name}' (use ws1, ws2, ws3, ws4, bogie1, bogie2, body)")]
    UnknownSensorSite {
        /// The table, e.g. `sensors.accel_each.ws9`.
        table: String,
        /// The name given.
        name: String,
    },
    /// A vehicle fingerprint that is not 16 hexadecimal digits
    /// ([`crate::identity::Fingerprint`]).
    #[error(
        "'{text}' is not a vehicle fingerprint (16 hexadecimal digits, as the toolkit writes it)"
    )]
    Fingerprint {
        /// The text given.
        text: String,
    },
    /// Track geometry (curvature and cant) that is not usable.
    #[error("track geometry: {0}")]
    TrackGeometry(String),
    /// The simulation state became non-finite (should not happen with valid inputs).
    #[error("simulation diverged at t = {time_s} s (state not finite)")]
    Diverged {
        /// Time \[s\].
        time_s: f64,
    },
}

/// Checks `lo <= value <= hi` (or `lo < value` when `open_low`) and finiteness.
pub(crate) fn check_range(
    field: &str,
    value: f64,
    lo: f64,
    hi: f64,
    open_low: bool,
) -> Result<f64, VehicleError> {
    let ok = value.is_finite() && value <= hi && if open_low { value > lo } else { value >= lo };
    if ok {
        Ok(value)
    } else {
        Err(VehicleError::OutOfRange {
            field: field.to_string(),
            value,
            range: format!("{}{lo}, {hi}]", if open_low { "(" } else { "[" }),
        })
    }
}
