//! The sensor map: which column of a user's file holds each physical sensor the toolkit
//! knows, in which unit, with which sign and offset — so that a logger's or a multibody
//! code's export is read as it is, and a sensor the map leaves out is absent (the
//! estimator and the classifier then run on the layout that is present).
//!
//! Three stages, unchecked → checked → bound (linfa's `ParamGuard` shape):
//! [`SensorMapFile`] is the TOML as written (serde); [`SensorMapFile::check`] gives a
//! [`SensorMap`] whose units are parsed and whose signs, offsets and noise densities are
//! valid; [`SensorMap::bind`] resolves it against a file's header into a [`BoundSensorMap`]
//! (column positions, factors to SI) that converts one row at a time without allocating.
//! [`SensorMap::default`] is the toolkit's own layout (`time_s`, `speed_mps`, `distance_m`
//! when present, the 14 sensor columns of `simulate`, SI units, sign +1), so a file
//! written by the toolkit needs no map.
//!
//! The format (docs/file-formats.md "Sensor map"; example `fixtures/sensor-maps/`):
//!
//! ```toml
//! [time]
//! column = "t"          # required
//! unit = "ms"           # s (default), ms, us
//!
//! [speed]               # optional; classify needs it
//! column = "v"
//! unit = "km/h"         # m/s (default), km/h, mph
//!
//! [distance]            # optional; otherwise integrated from the speed
//! column = "odo"
//! unit = "km"           # m (default), km
//!
//! [sensors]             # sensors left out are absent
//! ws1_acc_lat = { column = "AY_WS1", unit = "g", sign = -1 }
//! ws1_yaw_rate = { column = "GZ_WS1", unit = "deg/s", offset = 0.12 }
//! ```
//!
//! A value in SI is `sign · factor(unit) · (raw − offset)`: `offset` is in the column's
//! own unit (a bias known from a standstill record or a data sheet), `sign = -1` for an
//! axis that points the other way (the toolkit's lateral axis points left, yaw rate is
//! positive anticlockwise seen from above; docs/file-formats.md).

use crate::bail;
use crate::error::Result;
use estimator::SensorLayout;
use serde::Deserialize;
use std::collections::BTreeMap;

/// Standard gravity \[m/s²\] (CGPM 1901; the conversion of `g` and `mg`).
pub const STANDARD_GRAVITY_MPS2: f64 = 9.806_65;

/// The number of physical sensors the toolkit knows.
pub const N_SENSORS: usize = 14;

/// The physical sensors, in the toolkit's sensor order
/// ([`vehicle_dynamics::sensor_column_names`]): the map's keys are these names, the
/// toolkit's column names are these with the unit suffix (`_mps2`, `_radps`).
pub const SENSOR_KEYS: [&str; N_SENSORS] = [
    "ws1_acc_lat",
    "ws2_acc_lat",
    "ws3_acc_lat",
    "ws4_acc_lat",
    "ws1_yaw_rate",
    "ws2_yaw_rate",
    "ws3_yaw_rate",
    "ws4_yaw_rate",
    "bogie1_acc_lat",
    "bogie2_acc_lat",
    "bogie1_yaw_rate",
    "bogie2_yaw_rate",
    "body_acc_lat",
    "body_yaw_rate",
];

/// What a column measures, which fixes the units it may be given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Time.
    Time,
    /// Speed along the track.
    Speed,
    /// Distance along the track.
    Distance,
    /// Lateral acceleration (accelerometer).
    Acceleration,
    /// Yaw rate (gyro).
    AngularRate,
}

impl Quantity {
    /// The accepted units with their factor to SI (the first is the SI unit).
    pub fn units(self) -> &'static [(&'static str, f64)] {
        const DEG: f64 = std::f64::consts::PI / 180.0;
        match self {
            Self::Time => &[("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("µs", 1e-6)],
            Self::Speed => &[("m/s", 1.0), ("km/h", 1.0 / 3.6), ("mph", 0.447_04)],
            Self::Distance => &[("m", 1.0), ("km", 1e3)],
            Self::Acceleration => &[
                ("m/s^2", 1.0),
                ("m/s²", 1.0),
                ("mm/s^2", 1e-3),
                ("mm/s²", 1e-3),
                ("g", STANDARD_GRAVITY_MPS2),
                ("mg", 1e-3 * STANDARD_GRAVITY_MPS2),
            ],
            Self::AngularRate => &[
                ("rad/s", 1.0),
                ("mrad/s", 1e-3),
                ("deg/s", DEG),
                ("°/s", DEG),
            ],
        }
    }

    /// The factor to SI of `unit`; `None` for a unit this quantity does not accept.
    pub fn factor(self, unit: &str) -> Option<f64> {
        self.units()
            .iter()
            .find(|(u, _)| *u == unit)
            .map(|(_, f)| *f)
    }

    /// The accepted units, for messages.
    pub fn unit_list(self) -> String {
        self.units()
            .iter()
            .map(|(u, _)| *u)
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn of_sensor(k: usize) -> Self {
        if estimator::design::is_gyro(k) {
            Self::AngularRate
        } else {
            Self::Acceleration
        }
    }
}

/// One column as written in the map file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColumnSpec {
    /// The column's name in the user's file.
    pub column: String,
    /// Its unit (default the SI unit of the quantity).
    #[serde(default)]
    pub unit: Option<String>,
    /// +1, or -1 for an axis that points the other way (default +1).
    #[serde(default)]
    pub sign: Option<f64>,
    /// Known offset (bias) in the column's unit, subtracted before conversion (default 0).
    #[serde(default)]
    pub offset: Option<f64>,
    /// White-noise density in the column's unit per √Hz (a data sheet's one-sided
    /// "noise density", e.g. µg/√Hz converted to g/√Hz): the estimator and the mode
    /// models then weigh this sensor by its own noise (default: the tuning's).
    #[serde(default)]
    pub noise_density: Option<f64>,
}

/// The sensor map as written (TOML), unchecked.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorMapFile {
    /// The time column (required).
    pub time: ColumnSpec,
    /// The speed column.
    #[serde(default)]
    pub speed: Option<ColumnSpec>,
    /// The distance column.
    #[serde(default)]
    pub distance: Option<ColumnSpec>,
    /// The sensors present, by [`SENSOR_KEYS`] name.
    #[serde(default)]
    pub sensors: BTreeMap<String, ColumnSpec>,
}

/// A checked column: name, factor to SI (with the sign), offset in the column's unit.
#[derive(Debug, Clone, PartialEq)]
pub struct MappedColumn {
    column: String,
    unit: String,
    factor: f64,
    offset: f64,
    /// Noise density in SI per √Hz.
    noise_density_si: Option<f64>,
}

impl MappedColumn {
    fn identity(column: &str, q: Quantity) -> Self {
        Self {
            column: column.to_string(),
            unit: q.units()[0].0.to_string(),
            factor: 1.0,
            offset: 0.0,
            noise_density_si: None,
        }
    }

    /// The column's name in the user's file.
    pub fn column(&self) -> &str {
        &self.column
    }
    /// Its unit as written.
    pub fn unit(&self) -> &str {
        &self.unit
    }
    /// The factor to SI, sign included.
    pub fn factor(&self) -> f64 {
        self.factor
    }
    /// The offset subtracted first, in the column's unit.
    pub fn offset(&self) -> f64 {
        self.offset
    }
    /// The white-noise density in SI per √Hz, when the map gives it.
    pub fn noise_density_si(&self) -> Option<f64> {
        self.noise_density_si
    }
    /// `raw` in SI.
    #[inline]
    pub fn to_si(&self, raw: f64) -> f64 {
        self.factor * (raw - self.offset)
    }
}

/// How a column that is not there is treated when binding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Need {
    /// Must be in the file.
    Required,
    /// Used when present (the default map's `distance_m`).
    IfPresent,
}

/// A checked sensor map (see the module docs). [`SensorMap::default`] is the toolkit's own
/// layout.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorMap {
    /// Where the map came from, for messages ("sensor map x.toml", "the default layout").
    source: String,
    time: MappedColumn,
    speed: Option<(MappedColumn, Need)>,
    distance: Option<(MappedColumn, Need)>,
    sensors: [Option<MappedColumn>; N_SENSORS],
    /// The default layout: its sensors are looked up by name and a file without them is
    /// not a sensor file (classify then reads it as an estimates CSV).
    default_layout: bool,
}

impl Default for SensorMap {
    fn default() -> Self {
        let names = vehicle_dynamics::sensor_column_names();
        Self {
            source: "the toolkit's column layout".to_string(),
            time: MappedColumn::identity("time_s", Quantity::Time),
            speed: Some((
                MappedColumn::identity("speed_mps", Quantity::Speed),
                Need::IfPresent,
            )),
            distance: Some((
                MappedColumn::identity("distance_m", Quantity::Distance),
                Need::IfPresent,
            )),
            sensors: std::array::from_fn(|k| {
                Some(MappedColumn::identity(&names[k], Quantity::of_sensor(k)))
            }),
            default_layout: true,
        }
    }
}

fn check_column(
    source: &str,
    field: &str,
    spec: &ColumnSpec,
    q: Quantity,
    with_offset: bool,
) -> Result<MappedColumn> {
    if spec.column.trim().is_empty() {
        bail!("{source}: {field}.column is empty (the name of the column in the data file)");
    }
    let unit = spec
        .unit
        .clone()
        .unwrap_or_else(|| q.units()[0].0.to_string());
    let Some(factor) = q.factor(&unit) else {
        bail!(
            "{source}: {field}.unit = \"{unit}\" is not a unit of this quantity (accepted: {})",
            q.unit_list()
        );
    };
    let sign = spec.sign.unwrap_or(1.0);
    if sign != 1.0 && sign != -1.0 {
        bail!("{source}: {field}.sign = {sign}: must be 1 or -1");
    }
    let offset = spec.offset.unwrap_or(0.0);
    if !offset.is_finite() {
        bail!("{source}: {field}.offset = {offset}: must be a finite number");
    }
    if offset != 0.0 && !with_offset {
        bail!("{source}: {field}.offset is accepted for sensors only");
    }
    if sign == -1.0 && !with_offset && q != Quantity::Speed {
        bail!("{source}: {field}.sign is accepted for sensors and the speed only");
    }
    let noise_density_si = match spec.noise_density {
        None => None,
        Some(_) if !with_offset => {
            bail!("{source}: {field}.noise_density is accepted for sensors only")
        }
        Some(n) if n.is_finite() && n > 0.0 => Some(n * factor),
        Some(n) => bail!(
            "{source}: {field}.noise_density = {n}: must be a positive number (the column's unit per √Hz)"
        ),
    };
    Ok(MappedColumn {
        column: spec.column.trim().to_string(),
        unit,
        factor: sign * factor,
        offset,
        noise_density_si,
    })
}

impl SensorMapFile {
    /// Parses the TOML text of a map; `source` names it in messages.
    ///
    /// # Errors
    /// TOML that does not parse or has fields the map does not know.
    pub fn parse(text: &str, source: &str) -> Result<Self> {
        toml::from_str(text).map_err(|e| crate::Error::from(e).context(source.to_string()))
    }

    /// Checks the map: every sensor key known, every unit accepted for its quantity,
    /// signs ±1, offsets finite, no two entries on one column, at least one sensor.
    ///
    /// # Errors
    /// The first entry refused, named with the accepted values.
    pub fn check(&self, source: &str) -> Result<SensorMap> {
        let time = check_column(source, "time", &self.time, Quantity::Time, false)?;
        let speed = match &self.speed {
            Some(s) => Some((
                check_column(source, "speed", s, Quantity::Speed, false)?,
                Need::Required,
            )),
            None => None,
        };
        let distance = match &self.distance {
            Some(s) => Some((
                check_column(source, "distance", s, Quantity::Distance, false)?,
                Need::Required,
            )),
            None => None,
        };
        let mut sensors: [Option<MappedColumn>; N_SENSORS] = Default::default();
        for (key, spec) in &self.sensors {
            let Some(k) = SENSOR_KEYS.iter().position(|s| s == key) else {
                bail!(
                    "{source}: sensors.{key}: unknown sensor (the sensors the toolkit knows: {})",
                    SENSOR_KEYS.join(", ")
                );
            };
            let field = format!("sensors.{key}");
            sensors[k] = Some(check_column(
                source,
                &field,
                spec,
                Quantity::of_sensor(k),
                true,
            )?);
        }
        if sensors.iter().all(Option::is_none) {
            bail!(
                "{source}: [sensors] maps no sensor (the sensors the toolkit knows: {})",
                SENSOR_KEYS.join(", ")
            );
        }
        let map = SensorMap {
            source: source.to_string(),
            time,
            speed,
            distance,
            sensors,
            default_layout: false,
        };
        let mut seen: Vec<(&str, String)> = Vec::new();
        for (what, c) in map.entries() {
            if let Some((other, _)) = seen.iter().find(|(_, col)| *col == c.column) {
                bail!(
                    "{source}: {what} and {other} both read column '{}'",
                    c.column
                );
            }
            seen.push((what, c.column.clone()));
        }
        Ok(map)
    }
}

impl SensorMap {
    /// The toolkit's layout without sensors: time, speed and distance only (an estimates
    /// CSV read for its timing).
    pub fn timing_only() -> Self {
        Self {
            sensors: Default::default(),
            ..Self::default()
        }
    }

    /// Parses and checks a map's TOML text; `source` names it in messages.
    ///
    /// # Errors
    /// As [`SensorMapFile::parse`] and [`SensorMapFile::check`].
    pub fn from_toml(text: &str, source: &str) -> Result<Self> {
        SensorMapFile::parse(text, source)?.check(source)
    }

    /// Where the map came from.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Whether this is the toolkit's own layout ([`SensorMap::default`]).
    pub fn is_default_layout(&self) -> bool {
        self.default_layout
    }

    /// The time column.
    pub fn time(&self) -> &MappedColumn {
        &self.time
    }

    /// Sensor `k`'s column ([`SENSOR_KEYS`] order); `None` when absent.
    pub fn sensor(&self, k: usize) -> Option<&MappedColumn> {
        self.sensors.get(k).and_then(Option::as_ref)
    }

    /// Every entry with its name (time, speed, distance, sensors).
    fn entries(&self) -> impl Iterator<Item = (&'static str, &MappedColumn)> {
        std::iter::once(("time", &self.time))
            .chain(self.speed.iter().map(|(c, _)| ("speed", c)))
            .chain(self.distance.iter().map(|(c, _)| ("distance", c)))
            .chain(
                self.sensors
                    .iter()
                    .enumerate()
                    .filter_map(|(k, c)| c.as_ref().map(|c| (SENSOR_KEYS[k], c))),
            )
    }

    /// Resolves the map against a file's header (`name` names the file). A mapped column
    /// missing from the file is refused with the columns the file has. In the default
    /// layout `speed_mps` and `distance_m` are optional and the 14 sensor columns must be
    /// all there or none (a file without sensors, e.g. an estimates CSV); a sensor is
    /// left out only by a map that leaves it out.
    ///
    /// # Errors
    /// A mapped column that the file does not have.
    pub fn bind(&self, headers: &[String], name: &str) -> Result<BoundSensorMap> {
        let pos = |c: &str| headers.iter().position(|h| h == c);
        let missing = |what: &str, c: &MappedColumn| -> crate::Error {
            crate::invalid!(
                "{name}: {} maps {what} to column '{}', which the file does not have (columns present: {})",
                self.source,
                c.column,
                headers.join(", ")
            )
        };
        let time = match pos(&self.time.column) {
            Some(i) => (i, self.time.clone()),
            None if self.default_layout => bail!(
                "{name}: missing column 'time_s' (columns present: {}; a file with other column names or units needs a sensor map, --sensor-map)",
                headers.join(", ")
            ),
            None => return Err(missing("time", &self.time)),
        };
        let optional = |what: &str, e: &Option<(MappedColumn, Need)>| -> Result<_> {
            match e {
                None => Ok(None),
                Some((c, need)) => match (pos(&c.column), need) {
                    (Some(i), _) => Ok(Some((i, c.clone()))),
                    (None, Need::IfPresent) => Ok(None),
                    (None, Need::Required) => Err(missing(what, c)),
                },
            }
        };
        let speed = optional("speed", &self.speed)?;
        let distance = optional("distance", &self.distance)?;
        let mut sensors: [Option<(usize, MappedColumn)>; N_SENSORS] = Default::default();
        // The default layout: all 14 sensor columns, or none (an estimates CSV).
        let any = self
            .sensors
            .iter()
            .flatten()
            .any(|c| pos(&c.column).is_some());
        for (k, slot) in sensors.iter_mut().enumerate() {
            if let Some(c) = &self.sensors[k] {
                match pos(&c.column) {
                    Some(i) => *slot = Some((i, c.clone())),
                    None if self.default_layout && !any => {}
                    None if self.default_layout => bail!(
                        "{name}: missing column '{}' (columns present: {}; to run without that sensor, give a sensor map that leaves it out, --sensor-map)",
                        c.column,
                        headers.join(", ")
                    ),
                    None => return Err(missing(SENSOR_KEYS[k], c)),
                }
            }
        }
        Ok(BoundSensorMap {
            time,
            speed,
            distance,
            sensors,
            default_layout: self.default_layout,
        })
    }
}

/// A sensor map bound to one file's columns (see [`SensorMap::bind`]).
#[derive(Debug, Clone)]
pub struct BoundSensorMap {
    time: (usize, MappedColumn),
    speed: Option<(usize, MappedColumn)>,
    distance: Option<(usize, MappedColumn)>,
    sensors: [Option<(usize, MappedColumn)>; N_SENSORS],
    default_layout: bool,
}

impl BoundSensorMap {
    /// The file column and mapping of the time.
    pub fn time(&self) -> (usize, &MappedColumn) {
        (self.time.0, &self.time.1)
    }
    /// The file column and mapping of the speed, when present.
    pub fn speed(&self) -> Option<(usize, &MappedColumn)> {
        self.speed.as_ref().map(|(i, c)| (*i, c))
    }
    /// The file column and mapping of the distance, when present.
    pub fn distance(&self) -> Option<(usize, &MappedColumn)> {
        self.distance.as_ref().map(|(i, c)| (*i, c))
    }
    /// The file column and mapping of sensor `k`, when present.
    pub fn sensor(&self, k: usize) -> Option<(usize, &MappedColumn)> {
        self.sensors
            .get(k)
            .and_then(|s| s.as_ref().map(|(i, c)| (*i, c)))
    }
    /// Whether any sensor is present (in the default layout, a file without sensor
    /// columns is an estimates CSV).
    pub fn has_sensors(&self) -> bool {
        self.sensors.iter().any(Option::is_some)
    }
    /// Whether the map is the toolkit's own layout.
    pub fn is_default_layout(&self) -> bool {
        self.default_layout
    }
    /// The sensors present, as the estimator's layout.
    pub fn layout(&self) -> SensorLayout {
        SensorLayout::from_mask(std::array::from_fn(|k| self.sensors[k].is_some()))
    }

    /// The sensors present with their noise at sample interval `dt_s`: a one-sided white
    /// noise density `n` [unit/√Hz] sampled at `f_s` (band-limited to the Nyquist
    /// frequency `f_s/2`) has the rms per sample `n·√(f_s/2)` — the tuning's unit.
    pub fn sensor_set(&self, dt_s: f64) -> SensorSet {
        let nyquist_hz = 0.5 / dt_s;
        SensorSet {
            layout: self.layout(),
            noise_rms: std::array::from_fn(|k| {
                self.sensors[k]
                    .as_ref()
                    .and_then(|(_, c)| c.noise_density_si)
                    .map(|n| n * nyquist_hz.sqrt())
            }),
        }
    }
    /// The file columns of the present sensors, in sensor order (for reading a row).
    pub fn sensor_columns(&self) -> Vec<usize> {
        self.sensors.iter().flatten().map(|(i, _)| *i).collect()
    }
    /// Converts the present sensors' raw values (`raw`, in [`Self::sensor_columns`]
    /// order) to SI in sensor order; absent sensors are NaN. No allocation.
    pub fn sensors_to_si(&self, raw: &[f64], out: &mut [f64; N_SENSORS]) {
        let mut j = 0;
        for (slot, s) in out.iter_mut().zip(&self.sensors) {
            *slot = match s {
                Some((_, c)) => {
                    let v = c.to_si(raw[j]);
                    j += 1;
                    v
                }
                None => f64::NAN,
            };
        }
    }
    /// The present sensors' file column names in sensor order, absent ones `None`.
    pub fn column_names(&self) -> [Option<&str>; N_SENSORS] {
        std::array::from_fn(|k| self.sensors[k].as_ref().map(|(_, c)| c.column.as_str()))
    }
}

/// The sensors a chain reads: which are present and, for those whose noise density a
/// sensor map gives, their white-noise rms per sample at the data's rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorSet {
    layout: SensorLayout,
    noise_rms: [Option<f64>; N_SENSORS],
}

impl SensorSet {
    /// Every sensor, with the tuning's noise.
    pub fn all() -> Self {
        Self::from_layout(SensorLayout::all())
    }

    /// The sensors of `layout`, with the tuning's noise.
    pub fn from_layout(layout: SensorLayout) -> Self {
        Self {
            layout,
            noise_rms: [None; N_SENSORS],
        }
    }

    /// The sensors present.
    pub fn layout(&self) -> SensorLayout {
        self.layout
    }

    /// The same set without sensor `k` (found faulted).
    #[must_use]
    pub fn without(mut self, k: usize) -> Self {
        self.layout = self.layout.without(k);
        if k < N_SENSORS {
            self.noise_rms[k] = None;
        }
        self
    }

    /// Each sensor's own white-noise rms per sample, where given.
    pub fn noise_rms(&self) -> &[Option<f64>; N_SENSORS] {
        &self.noise_rms
    }

    /// The 14 per-sensor noise values for an estimator tuning or a mode design: the
    /// given ones, the others `accel_mps2` / `gyro_radps`; `None` when no sensor has its
    /// own (the tuning then stays as it is).
    pub fn per_sensor_noise(&self, accel_mps2: f64, gyro_radps: f64) -> Option<[f64; N_SENSORS]> {
        if self.noise_rms.iter().all(Option::is_none) {
            return None;
        }
        Some(std::array::from_fn(|k| {
            self.noise_rms[k].unwrap_or(if estimator::design::is_gyro(k) {
                gyro_radps
            } else {
                accel_mps2
            })
        }))
    }
}

/// A sensor layout with its name, for studies (`sweep --sensor-layouts`): the layouts of
/// docs/classify.md's table by name, or any subset as `without:KEY+KEY` ([`SENSOR_KEYS`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NamedLayout {
    name: String,
    layout: SensorLayout,
}

impl NamedLayout {
    /// The named layouts: `full`; `no-body` (no body accelerometer and gyro); `no-bogie`
    /// (no bogie sensors); `no-bogie-gyros`; `wheelsets-only`; `no-ws1-gyro` (the
    /// leading wheelset's gyro failed); `no-wheelset-gyros`.
    pub const NAMES: [&'static str; 7] = [
        "full",
        "no-body",
        "no-bogie",
        "no-bogie-gyros",
        "wheelsets-only",
        "no-ws1-gyro",
        "no-wheelset-gyros",
    ];

    /// Every sensor.
    pub fn full() -> Self {
        Self {
            name: "full".into(),
            layout: SensorLayout::all(),
        }
    }

    /// Parses a name of [`NamedLayout::NAMES`] or `without:KEY+KEY…`.
    ///
    /// # Errors
    /// An unknown name or sensor key (the accepted ones listed).
    pub fn parse(s: &str) -> Result<Self> {
        let s = s.trim();
        let all = SensorLayout::all();
        let without = |keys: &[usize]| keys.iter().fold(all, |l, &k| l.without(k));
        let layout = match s {
            "full" => all,
            "no-body" => without(&[12, 13]),
            "no-bogie" => without(&[8, 9, 10, 11]),
            "no-bogie-gyros" => without(&[10, 11]),
            "wheelsets-only" => SensorLayout::wheelsets_only(),
            "no-ws1-gyro" => without(&[4]),
            "no-wheelset-gyros" => all.without_wheelset_gyros(),
            _ => match s.strip_prefix("without:") {
                Some(list) => {
                    let mut l = all;
                    for key in list.split('+') {
                        let Some(k) = SENSOR_KEYS.iter().position(|x| *x == key.trim()) else {
                            bail!(
                                "sensor layout '{s}': unknown sensor '{key}' (the sensors: {})",
                                SENSOR_KEYS.join(", ")
                            );
                        };
                        l = l.without(k);
                    }
                    l
                }
                None => bail!(
                    "unknown sensor layout '{s}' (accepted: {}, or without:KEY+KEY with the sensors {})",
                    Self::NAMES.join(", "),
                    SENSOR_KEYS.join(", ")
                ),
            },
        };
        Ok(Self {
            name: s.to_string(),
            layout,
        })
    }

    /// The name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The layout.
    pub fn layout(&self) -> SensorLayout {
        self.layout
    }
}

/// The names of the sensors a mask leaves out, for messages.
pub fn absent_sensor_names(layout: &SensorLayout) -> Vec<&'static str> {
    (0..N_SENSORS)
        .filter(|&k| !layout.is_enabled(k))
        .map(|k| SENSOR_KEYS[k])
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn headers(names: &[&str]) -> Vec<String> {
        names.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn sensor_keys_are_the_toolkit_columns_without_their_unit_suffix() {
        let names = vehicle_dynamics::sensor_column_names();
        for (k, key) in SENSOR_KEYS.iter().enumerate() {
            let stem = names[k]
                .strip_suffix("_mps2")
                .or_else(|| names[k].strip_suffix("_radps"))
                .unwrap();
            assert_eq!(stem, *key);
            assert_eq!(
                Quantity::of_sensor(k) == Quantity::AngularRate,
                names[k].ends_with("_radps")
            );
        }
    }

    #[test]
    fn named_layouts_leave_out_what_they_say() {
        for n in NamedLayout::NAMES {
            NamedLayout::parse(n).unwrap();
        }
        let l = NamedLayout::parse("no-ws1-gyro").unwrap().layout();
        assert_eq!(absent_sensor_names(&l), ["ws1_yaw_rate"]);
        let l = NamedLayout::parse("no-body").unwrap().layout();
        assert_eq!(absent_sensor_names(&l), ["body_acc_lat", "body_yaw_rate"]);
        let l = NamedLayout::parse("without:ws2_acc_lat+bogie2_yaw_rate")
            .unwrap()
            .layout();
        assert_eq!(absent_sensor_names(&l), ["ws2_acc_lat", "bogie2_yaw_rate"]);
        assert_eq!(
            NamedLayout::parse("wheelsets-only").unwrap().layout(),
            SensorLayout::wheelsets_only()
        );
        let e = NamedLayout::parse("no-wheels").unwrap_err().to_string();
        assert!(e.contains("accepted: full, no-body"), "{e}");
        let e = NamedLayout::parse("without:ws9_acc_lat")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown sensor 'ws9_acc_lat'"), "{e}");
    }

    #[test]
    fn units_convert_by_their_definitions() {
        // Closed forms: 1 g = 9.80665 m/s² (exact by definition), 1 km/h = 1/3.6 m/s,
        // 1 mph = 0.44704 m/s (exact, 1 in = 25.4 mm), 180 deg/s = π rad/s.
        let a = Quantity::Acceleration;
        assert_eq!(a.factor("g"), Some(9.80665));
        assert_eq!(a.factor("mm/s^2"), Some(1e-3));
        assert!((Quantity::Speed.factor("km/h").unwrap() * 3.6 - 1.0).abs() < 1e-15);
        assert_eq!(Quantity::Speed.factor("mph"), Some(0.44704));
        let d = Quantity::AngularRate.factor("deg/s").unwrap();
        assert!((180.0 * d - std::f64::consts::PI).abs() < 1e-15);
        assert_eq!(Quantity::Time.factor("ms"), Some(1e-3));
        assert_eq!(Quantity::Acceleration.factor("deg/s"), None);
    }

    const MAP: &str = r#"
[time]
column = "t"
unit = "ms"
[speed]
column = "v"
unit = "km/h"
[sensors]
ws1_acc_lat = { column = "a1", unit = "g", sign = -1 }
ws1_yaw_rate = { column = "g1", unit = "deg/s", offset = 0.5, noise_density = 0.01 }
"#;

    #[test]
    fn a_map_converts_sign_unit_and_offset_and_leaves_the_rest_absent() {
        let m = SensorMap::from_toml(MAP, "m.toml").unwrap();
        let b = m
            .bind(&headers(&["t", "x", "a1", "g1", "v"]), "d.csv")
            .unwrap();
        assert_eq!(b.time().0, 0);
        assert_eq!(b.speed().unwrap().0, 4);
        assert!(b.distance().is_none());
        assert_eq!(b.sensor_columns(), vec![2, 3]);
        let layout = b.layout();
        assert!(layout.is_enabled(0) && layout.is_enabled(4));
        assert_eq!(absent_sensor_names(&layout).len(), 12);
        let mut out = [0.0; N_SENSORS];
        b.sensors_to_si(&[0.1, 2.5], &mut out);
        assert!((out[0] + 0.980665).abs() < 1e-15);
        assert!((out[4] - 2.0_f64.to_radians()).abs() < 1e-15);
        assert!(out[1].is_nan() && out[13].is_nan());
        assert!((b.time().1.to_si(1500.0) - 1.5).abs() < 1e-15);
        // 0.01 deg/s/√Hz at 200 Hz: 0.01·√100 = 0.1 deg/s rms per sample, in rad/s.
        let set = b.sensor_set(0.005);
        assert!((set.noise_rms()[4].unwrap() - 0.1_f64.to_radians()).abs() < 1e-15);
        assert!(set.noise_rms()[0].is_none());
        let p = set.per_sensor_noise(0.02, 1e-3).unwrap();
        assert_eq!((p[0], p[5]), (0.02, 1e-3));
        assert!(SensorSet::all().per_sensor_noise(0.02, 1e-3).is_none());
        assert!(set.without(4).per_sensor_noise(0.02, 1e-3).is_none());
        assert!((b.speed().unwrap().1.to_si(36.0) - 10.0).abs() < 1e-12);
    }

    #[test]
    fn the_default_map_is_the_toolkit_layout_and_tolerates_absent_columns() {
        let m = SensorMap::default();
        let mut cols = vec!["time_s".to_string(), "speed_mps".to_string()];
        cols.extend(vehicle_dynamics::sensor_column_names());
        let b = m.bind(&cols, "x.csv").unwrap();
        assert_eq!(b.layout(), SensorLayout::all());
        assert!(b.distance().is_none());
        let mut out = [0.0; N_SENSORS];
        let raw: Vec<f64> = (0..14).map(f64::from).collect();
        b.sensors_to_si(&raw, &mut out);
        assert_eq!(out.to_vec(), raw);
        // An estimates CSV has no sensor columns: bound, with no sensors.
        let b = m
            .bind(&headers(&["time_s", "ws1_torque_yaw_est_nm"]), "e.csv")
            .unwrap();
        assert!(!b.has_sensors());
        // Some but not all of the 14: refused, naming the first missing and the map.
        let e = m.bind(&cols[..15], "x.csv").unwrap_err().to_string();
        assert!(
            e.contains("missing column 'body_yaw_rate_radps'") && e.contains("--sensor-map"),
            "{e}"
        );
        let b = SensorMap::timing_only().bind(&cols, "x.csv").unwrap();
        assert!(!b.has_sensors() && b.speed().is_some());
        let e = m.bind(&headers(&["t"]), "e.csv").unwrap_err().to_string();
        assert!(e.contains("missing column 'time_s'") && e.contains("--sensor-map"));
    }

    #[test]
    fn bad_maps_are_refused_with_the_field_and_the_accepted_values() {
        let bad = |text: &str| SensorMap::from_toml(text, "m.toml").unwrap_err();
        let chain = |e: crate::Error| e.chain().map(|c| c.to_string()).collect::<Vec<_>>();
        let e = bad("[time]\ncolumn = \"t\"\n[sensors]\nws5_acc_lat = { column = \"a\" }\n");
        assert!(
            e.to_string()
                .contains("sensors.ws5_acc_lat: unknown sensor")
        );
        assert!(e.to_string().contains("ws1_acc_lat, ws2_acc_lat"));
        let e = bad(
            "[time]\ncolumn = \"t\"\n[sensors]\nws1_acc_lat = { column = \"a\", unit = \"deg/s\" }\n",
        );
        assert!(
            e.to_string()
                .contains("sensors.ws1_acc_lat.unit = \"deg/s\"")
        );
        assert!(e.to_string().contains("accepted: m/s^2"));
        let e =
            bad("[time]\ncolumn = \"t\"\n[sensors]\nws1_acc_lat = { column = \"a\", sign = 2 }\n");
        assert!(e.to_string().contains("must be 1 or -1"));
        let e = bad(
            "[time]\ncolumn = \"t\"\nunit = \"h\"\n[sensors]\nws1_acc_lat = { column = \"a\" }\n",
        );
        assert!(e.to_string().contains("time.unit = \"h\""));
        let e = bad(
            "[time]\ncolumn = \"t\"\n[sensors]\nws1_acc_lat = { column = \"a\", noise_density = -1 }\n",
        );
        assert!(
            e.to_string()
                .contains("noise_density = -1: must be a positive number")
        );
        let e = bad("[time]\ncolumn = \"t\"\n[sensors]\n");
        assert!(e.to_string().contains("maps no sensor"));
        let e = bad("[time]\ncolumn = \"t\"\n[sensors]\nws1_acc_lat = { column = \"t\" }\n");
        assert!(e.to_string().contains("both read column 't'"));
        let e =
            bad("[time]\ncolumn = \"t\"\n[sensors]\nws1_acc_lat = { column = \"a\", scale = 2 }\n");
        let c = chain(e);
        assert_eq!(c[0], "m.toml");
        assert!(c[1].contains("unknown field `scale`"), "{c:?}");
        let e = bad(
            "[time]\ncolumn = \"t\"\noffset = 1.0\n[sensors]\nws1_acc_lat = { column = \"a\" }\n",
        );
        assert!(
            e.to_string()
                .contains("time.offset is accepted for sensors only")
        );
        // A mapped column the file lacks: named, with the file's columns.
        let m = SensorMap::from_toml(MAP, "m.toml").unwrap();
        let e = m
            .bind(&headers(&["t", "a1", "v"]), "d.csv")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("d.csv: m.toml maps ws1_yaw_rate to column 'g1'")
                && e.contains("columns present: t, a1, v"),
            "{e}"
        );
    }
}
