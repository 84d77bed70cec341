//! The CSV layouts of the toolkit, in one place: the sensor/truth CSV of `simulate`, the
//! estimates CSV, the adhesion CSV of `classify` (and the per-case files of `sweep`), and
//! the sweep summary. Column names carry their unit suffix (SI); class names come from the
//! calibration. Rows are formatted with Rust's shortest round-trip `Display` of `f64`
//! (what every earlier file of the toolkit used; `+ 0.0` writes −0 as 0), one reusable
//! line buffer per writer, nothing allocated per row. The sweep summary's layout is
//! [`crate::sweep::SummaryLayout`] (read back through the `csv` crate).

use fusion::calibration::Method;
use fusion::classifier::Classification;
use fusion::indicators::INDICATOR_COLUMNS;
use std::fmt::Write as _;
use vehicle_dynamics::{Sample, sensor_column_names};

/// Columns of the sensor CSV that the estimator reads (CSV order of
/// `vehicle_dynamics::SensorReadings::values`).
pub fn sensor_columns() -> Vec<String> {
    sensor_column_names()
        .iter()
        .map(|s| s.to_string())
        .collect()
}

/// `ws1..4_<stem>` (e.g. `wheelset_columns("torque_yaw_est_nm")`).
pub fn wheelset_columns(stem: &str) -> [String; 4] {
    std::array::from_fn(|i| format!("ws{}_{stem}", i + 1))
}

/// The 8 truth force columns (`ws1..4_force_lat_true_n`, `ws1..4_torque_yaw_true_nm`),
/// in `Estimate::channels` order.
pub fn truth_force_columns() -> Vec<String> {
    let mut c = wheelset_columns("force_lat_true_n").to_vec();
    c.extend(wheelset_columns("torque_yaw_true_nm"));
    c
}

/// The 8 estimate columns (`ws1..4_force_lat_est_n`, `ws1..4_torque_yaw_est_nm`), in
/// `Estimate::channels` order.
pub fn estimate_force_columns() -> Vec<String> {
    let mut c = wheelset_columns("force_lat_est_n").to_vec();
    c.extend(wheelset_columns("torque_yaw_est_nm"));
    c
}

/// The header of the simulate CSV (sensors and truth).
pub fn simulate_header() -> Vec<String> {
    let mut h = vec![
        "time_s".to_string(),
        "distance_m".into(),
        "speed_mps".into(),
    ];
    h.extend(sensor_column_names());
    h.extend(truth_force_columns());
    for (name, unit) in [
        ("creep_force_lat_true", "n"),
        ("flange_force_true", "n"),
        ("irregularity", "m"),
        ("lat_true", "m"),
        ("yaw_true", "rad"),
        ("lat_vel_true", "mps"),
        ("yaw_rate_true", "radps"),
    ] {
        h.extend(wheelset_columns(&format!("{name}_{unit}")));
    }
    h.extend(wheelset_columns("adhesion_true"));
    // Track geometry under each wheelset (appended last: the columns before are unchanged).
    for (name, unit) in [("curvature", "1pm"), ("cant", "rad")] {
        h.extend(wheelset_columns(&format!("{name}_{unit}")));
    }
    h
}

/// One cell of a simulate row: a number, or a condition name (`ws<i>_adhesion_true`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cell<'a> {
    /// A number (SI, the column's unit).
    Number(f64),
    /// A condition name.
    Name(&'a str),
}

/// Visits the cells of one sample in [`simulate_header`] order: what the CSV writer
/// ([`format_simulate_row`]) and the in-memory columns ([`crate::batch`]) share. Numbers
/// come as `v + 0.0` (negative zero as 0, as the CSV writes it).
pub fn simulate_cells<'n>(s: &Sample, names: &'n [String], mut visit: impl FnMut(Cell<'n>)) {
    let t = &s.truth;
    let mut cell = |c: Cell<'n>| {
        visit(match c {
            Cell::Number(v) => Cell::Number(v + 0.0),
            name => name,
        })
    };
    cell(Cell::Number(s.time_s));
    cell(Cell::Number(s.distance_m));
    cell(Cell::Number(s.speed_mps));
    for v in s.sensors.values() {
        cell(Cell::Number(v));
    }
    for arr in [
        &t.force_lat_n,
        &t.torque_yaw_nm,
        &t.creep_force_lat_n,
        &t.flange_force_n,
        &t.irregularity_m,
        &t.lat_m,
        &t.yaw_rad,
        &t.lat_vel_mps,
        &t.yaw_rate_radps,
    ] {
        for v in arr {
            cell(Cell::Number(*v));
        }
    }
    for idx in &t.adhesion {
        cell(Cell::Name(&names[*idx]));
    }
    for v in t.curvature_1pm.iter().chain(&t.cant_rad) {
        cell(Cell::Number(*v));
    }
}

/// Writes one sample as a simulate-CSV line into `line` (cleared first).
pub fn format_simulate_row(s: &Sample, names: &[String], line: &mut String) {
    line.clear();
    simulate_cells(s, names, |c| {
        match c {
            Cell::Number(v) => {
                let _ = write!(line, "{v}");
            }
            Cell::Name(n) => line.push_str(n),
        }
        line.push(',');
    });
    line.pop();
    line.push('\n');
}

/// The estimates CSV header.
pub fn estimates_header(pass: &[&str]) -> String {
    let mut h = vec!["time_s".to_string()];
    h.extend(pass.iter().map(|s| s.to_string()));
    h.extend(estimate_force_columns());
    h.join(",")
}

/// Channel names of the 8 estimates, in `Estimate::channels` order.
pub fn channel_names() -> [String; 8] {
    std::array::from_fn(|k| {
        if k < 4 {
            format!("ws{}_force_lat", k + 1)
        } else {
            format!("ws{}_torque_yaw", k - 3)
        }
    })
}

/// The adhesion CSV header for the methods of `Method::ALL` and the classes' IMM mode
/// probabilities (`imm_p_<class>`).
pub fn adhesion_header(classes: &[String]) -> String {
    let mut h = vec![
        "time_s".to_string(),
        "distance_m".into(),
        "speed_mps".into(),
        "condition".into(),
        "confidence".into(),
        "crisp_class".into(),
    ];
    h.extend(INDICATOR_COLUMNS.iter().map(|s| s.to_string()));
    h.extend(Method::ALL.iter().map(|m| format!("{}_coord", m.name())));
    h.extend(classes.iter().map(|c| format!("imm_p_{c}")));
    h.join(",")
}

/// Visits the cells of one adhesion row in [`adhesion_header`] order: what the CSV
/// writer ([`format_adhesion_row`]) and the in-memory columns ([`crate::batch`]) share.
/// Time, distance and speed come as `v + 0.0` (negative zero as 0).
pub fn adhesion_cells<'n>(
    t: f64,
    distance_m: f64,
    speed_mps: f64,
    classes: &'n [String],
    c: &Classification,
    mut cell: impl FnMut(Cell<'n>),
) {
    cell(Cell::Number(t + 0.0));
    cell(Cell::Number(distance_m + 0.0));
    cell(Cell::Number(speed_mps + 0.0));
    cell(Cell::Name(&classes[c.condition]));
    cell(Cell::Number(c.confidence));
    cell(Cell::Number(c.crisp));
    for v in c.indicators.values() {
        cell(Cell::Number(v));
    }
    for v in c.coordinates {
        cell(Cell::Number(v));
    }
    for v in &c.mode_probabilities {
        cell(Cell::Number(*v));
    }
}

/// Formats one adhesion CSV row (without the newline) into `line`.
pub fn format_adhesion_row(
    line: &mut String,
    t: f64,
    distance_m: f64,
    speed_mps: f64,
    classes: &[String],
    c: &Classification,
) {
    line.clear();
    adhesion_cells(t, distance_m, speed_mps, classes, c, |cell| {
        match cell {
            Cell::Number(v) => {
                let _ = write!(line, "{v}");
            }
            Cell::Name(n) => line.push_str(n),
        }
        line.push(',');
    });
    line.pop();
}

/// True for the columns of the toolkit's tables that hold text, not numbers: the
/// condition names (`ws<i>_adhesion_true` of the sensor CSV, `condition` of the adhesion
/// CSV, `truth_ws1` of a sweep case file). Every other column is numeric (a Parquet
/// output writes these as UTF-8 strings and the rest as doubles).
pub fn is_text_column(name: &str) -> bool {
    name == "condition"
        || name == "truth_ws1"
        || (name.len() == "ws1_adhesion_true".len()
            && name.starts_with("ws")
            && name.ends_with("_adhesion_true")
            && name.as_bytes()[2].is_ascii_digit())
}

/// Header of a per-case output of `sweep`: the adhesion CSV plus the condition under the
/// leading wheelset (`truth_ws1`).
pub fn case_output_header(classes: &[String]) -> String {
    format!("{},truth_ws1", adhesion_header(classes))
}
/// The unit a column name's suffix stands for (the house convention: SI, unit suffix in
/// every name), as printed in reports: `ws1_acc_lat_mps2` → `m/s²`; `None` for a name
/// without a known suffix.
pub fn unit_of(column: &str) -> Option<&'static str> {
    // Longest suffixes first, so `_mps2` is not read as `_s` nor `_radps` as `_s`.
    const UNITS: [(&str, &str); 12] = [
        ("_per_s", "1/s"),
        ("_radps", "rad/s"),
        ("_1pm", "1/m"),
        ("_mps2", "m/s²"),
        ("_mps", "m/s"),
        ("_rad", "rad"),
        ("_nm", "N·m"),
        ("_hz", "Hz"),
        ("_kg", "kg"),
        ("_n", "N"),
        ("_m", "m"),
        ("_s", "s"),
    ];
    UNITS
        .iter()
        .find(|(suffix, _)| column.ends_with(suffix))
        .map(|(_, unit)| *unit)
}

/// The unit of a one-sided power spectral density of `column`: `(m/s²)²/Hz`, `N²/Hz`; for
/// a column without a unit suffix, `(unit of column)²/Hz` spelled out.
pub fn psd_unit_of(column: &str) -> String {
    match unit_of(column) {
        Some(u) if u.chars().all(char::is_alphabetic) => format!("{u}²/Hz"),
        Some(u) => format!("({u})²/Hz"),
        None => format!("({column}'s unit)²/Hz"),
    }
}

#[cfg(test)]
mod tests {
    use super::{psd_unit_of, unit_of};

    /// The text columns are exactly the cells the writers write as names (a Parquet output
    /// types its columns by `is_text_column`).
    #[test]
    fn text_columns_are_the_name_cells() {
        let sample = vehicle_dynamics::Sample::default();
        let names = ["dry".to_string()];
        let header = super::simulate_header();
        let mut k = 0;
        super::simulate_cells(&sample, &names, |c| {
            let text = matches!(c, super::Cell::Name(_));
            assert_eq!(super::is_text_column(&header[k]), text, "{}", header[k]);
            k += 1;
        });
        assert_eq!(k, header.len());
        let classes = ["dry".to_string(), "wet".to_string()];
        let case = super::case_output_header(&classes);
        let text: Vec<&str> = case
            .split(',')
            .filter(|c| super::is_text_column(c))
            .collect();
        assert_eq!(text, ["condition", "truth_ws1"]);
        assert!(
            super::estimates_header(&["distance_m", "speed_mps"])
                .split(',')
                .all(|c| !super::is_text_column(c))
        );
        assert!(!super::is_text_column("wsX_adhesion_true"));
    }

    #[test]
    fn units_from_column_suffixes() {
        for (column, unit) in [
            ("ws1_acc_lat_mps2", Some("m/s²")),
            ("speed_mps", Some("m/s")),
            ("ws1_yaw_rate_radps", Some("rad/s")),
            ("ws1_force_lat_est_n", Some("N")),
            ("ws1_torque_yaw_true_nm", Some("N·m")),
            ("ws1_lat_true_m", Some("m")),
            ("time_s", Some("s")),
            ("regressor_real_per_s", Some("1/s")),
            ("curvature_1pm", Some("1/m")),
            ("wavelet_var_log10", None),
            ("condition", None),
        ] {
            assert_eq!(unit_of(column), unit, "{column}");
        }
        assert_eq!(psd_unit_of("ws1_force_lat_est_n"), "N²/Hz");
        assert_eq!(psd_unit_of("ws1_acc_lat_mps2"), "(m/s²)²/Hz");
        assert_eq!(psd_unit_of("ws1_torque_yaw_est_nm"), "(N·m)²/Hz");
        assert_eq!(psd_unit_of("x"), "(x's unit)²/Hz");
    }
}
