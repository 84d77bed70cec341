//! The figure spec: what a TOML file describes, validated once at load.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::{FigureError, Result};

/// Smallest accepted image side in pixels (below this no axis fits).
pub const MIN_SIDE_PX: u32 = 64;
/// Largest accepted image side in pixels (keeps the RGB buffer under 200 MB).
pub const MAX_SIDE_PX: u32 = 8192;

/// A whole figure: title, output, pixel size and the panels stacked top to bottom.
///
/// | key | type | default | meaning |
/// |---|---|---|---|
/// | `title` | string | none | figure title above all panels |
/// | `output` | path | required | output path without extension; `.svg` and `.png` are appended (a given `.svg`/`.png` extension is dropped) |
/// | `width_px`, `height_px` | integer | 1000, 700 | image size, 64..=8192 each |
/// | `share_x` | bool | false | all panels get the same x range (the union) and only the bottom one draws the x label |
/// | `relative_to` | `"spec"` or `"cwd"` | `"spec"` | what relative paths (`output`, `file`) are relative to |
/// | `[[panel]]` | table array | required | at least one |
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct FigureSpec {
    /// Figure title drawn above the panels.
    #[serde(default)]
    pub title: Option<String>,
    /// Output path without extension.
    pub output: PathBuf,
    /// Image width in pixels.
    #[serde(default = "default_width_px")]
    pub width_px: u32,
    /// Image height in pixels.
    #[serde(default = "default_height_px")]
    pub height_px: u32,
    /// Whether all panels share one x range.
    #[serde(default)]
    pub share_x: bool,
    /// What relative paths are resolved against.
    #[serde(default)]
    pub relative_to: PathBase,
    /// Panels, top to bottom.
    #[serde(rename = "panel", default)]
    pub panels: Vec<PanelSpec>,
}

fn default_width_px() -> u32 {
    1000
}
fn default_height_px() -> u32 {
    700
}

/// What relative paths in a spec are relative to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum PathBase {
    /// The folder that holds the spec file (the default: a spec renders the same from
    /// any working directory).
    #[default]
    Spec,
    /// The process's current working directory.
    Cwd,
}

/// One panel (a pair of axes).
///
/// | key | type | default | meaning |
/// |---|---|---|---|
/// | `title` | string | none | caption above the panel |
/// | `x_label`, `y_label` | string | none | the quantity on each axis (`"time"`); the unit goes in `x_unit`/`y_unit` |
/// | `x_unit`, `y_unit` | string | none | the unit, drawn as `label [unit]` after [`crate::units::format_unit`] (`N^2/Hz` → `N²/Hz`) |
/// | `x_axis`, `y_axis` | `"linear"` / `"log"` | `"linear"` | axis type; a log axis refuses non-positive data |
/// | `x_range`, `y_range` | `[min, max]` | from the data | axis ranges, after scaling (positive on a log axis) |
/// | `y_categories` | list of strings | none | names for the y ticks 0, 1, 2, ... of a numeric class coordinate |
/// | `legend` | see [`LegendPosition`] | `"upper-right"` | where the legend goes, or `"none"` |
/// | `[[panel.series]]` | table array | required | at least one |
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct PanelSpec {
    /// Caption above the panel.
    #[serde(default)]
    pub title: Option<String>,
    /// x-axis description.
    #[serde(default)]
    pub x_label: Option<String>,
    /// y-axis description.
    #[serde(default)]
    pub y_label: Option<String>,
    /// Unit of the x axis, drawn as `x_label [unit]`.
    #[serde(default)]
    pub x_unit: Option<String>,
    /// Unit of the y axis, drawn as `y_label [unit]`.
    #[serde(default)]
    pub y_unit: Option<String>,
    /// x axis type.
    #[serde(default)]
    pub x_axis: AxisKind,
    /// y axis type.
    #[serde(default)]
    pub y_axis: AxisKind,
    /// Names of the y ticks 0, 1, 2, ... (a class coordinate drawn with its class names).
    #[serde(default)]
    pub y_categories: Option<Vec<String>>,
    /// Fixed x range `[min, max]`; otherwise the data's extent.
    #[serde(default)]
    pub x_range: Option<[f64; 2]>,
    /// Fixed y range `[min, max]`; otherwise the data's extent plus 5 % each side.
    #[serde(default)]
    pub y_range: Option<[f64; 2]>,
    /// Legend placement.
    #[serde(default)]
    pub legend: LegendPosition,
    /// The series drawn in this panel.
    #[serde(default)]
    pub series: Vec<SeriesSpec>,
}

/// Linear or logarithmic axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum AxisKind {
    /// Linear axis.
    #[default]
    Linear,
    /// Base-10 logarithmic axis: ticks at decades, data must be positive.
    Log,
}

impl PanelSpec {
    /// The x label as drawn: `quantity [unit]`, or the quantity alone without a unit.
    pub fn x_label_text(&self) -> Option<String> {
        self.x_label
            .as_deref()
            .map(|q| crate::units::axis_label(q, self.x_unit.as_deref()))
    }

    /// The y label as drawn: `quantity [unit]`, or the quantity alone without a unit.
    pub fn y_label_text(&self) -> Option<String> {
        self.y_label
            .as_deref()
            .map(|q| crate::units::axis_label(q, self.y_unit.as_deref()))
    }
}

/// Where a panel's legend is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum LegendPosition {
    /// Top right corner inside the axes.
    #[default]
    UpperRight,
    /// Top left corner inside the axes.
    UpperLeft,
    /// Bottom right corner inside the axes.
    LowerRight,
    /// Bottom left corner inside the axes.
    LowerLeft,
    /// Top edge, centred.
    UpperCenter,
    /// Bottom edge, centred (between columns of points, as in the sweep demo).
    LowerCenter,
    /// No legend.
    None,
}

/// One series: two columns of one CSV file, optionally filtered or split into groups.
///
/// | key | type | default | meaning |
/// |---|---|---|---|
/// | `file` | path | required | CSV file with a header row |
/// | `x`, `y` | string | required | column names |
/// | `label` | string | the `y` column name | legend entry; with `group_by` it becomes `label (value)` |
/// | `where` | `{ column, equals }` | none | keep only rows whose `column` equals `equals` (text compared after trimming, numbers compared as numbers) |
/// | `group_by` | string | none | one series per distinct value of this column, in order of first appearance |
/// | `x_scale`, `y_scale` | float | 1.0 | multiply the values (e.g. `1e-3` for N → kN) |
/// | `categories` | list of strings | none | the `y` column holds these names; they map to 0, 1, 2, ... and label the y ticks |
/// | `style` | `"line"`, `"step"`, `"points"` | `"line"` | how the points are joined |
/// | `color` | `"#rrggbb"` | next palette colour | fixed colour (shared by all groups) |
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct SeriesSpec {
    /// CSV file.
    pub file: PathBuf,
    /// x column.
    pub x: String,
    /// y column.
    pub y: String,
    /// Legend entry.
    #[serde(default)]
    pub label: Option<String>,
    /// Row filter.
    #[serde(rename = "where", default)]
    pub filter: Option<RowFilter>,
    /// Column whose distinct values each make one series.
    #[serde(default)]
    pub group_by: Option<String>,
    /// Factor applied to x.
    #[serde(default = "one")]
    pub x_scale: f64,
    /// Factor applied to y.
    #[serde(default = "one")]
    pub y_scale: f64,
    /// Names held by the y column, mapped to 0, 1, 2, ...
    #[serde(default)]
    pub categories: Option<Vec<String>>,
    /// How points are joined.
    #[serde(default)]
    pub style: SeriesStyle,
    /// Fixed colour `#rrggbb`.
    #[serde(default)]
    pub color: Option<String>,
}

fn one() -> f64 {
    1.0
}

/// How a series' points are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum SeriesStyle {
    /// Straight lines between consecutive points.
    #[default]
    Line,
    /// A staircase: each value holds until the next x ("step after"), as for a
    /// condition label sampled in time.
    Step,
    /// Unconnected markers.
    Points,
}

/// Keep only the rows where `column` equals `equals`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct RowFilter {
    /// Column to test.
    pub column: String,
    /// Value to match.
    pub equals: FilterValue,
}

/// The value a [`RowFilter`] matches.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
#[non_exhaustive]
pub enum FilterValue {
    /// Matches a cell equal to this number (cells that do not parse never match).
    Number(f64),
    /// Matches a cell whose trimmed text is exactly this.
    Text(String),
}

impl FilterValue {
    /// Whether the (trimmed) cell text matches.
    pub fn matches(&self, cell: &str) -> bool {
        match self {
            FilterValue::Text(t) => cell.trim() == t,
            FilterValue::Number(v) => cell.trim().parse::<f64>().is_ok_and(|c| c == *v),
        }
    }
}

impl std::fmt::Display for FilterValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FilterValue::Number(v) => write!(f, "{v}"),
            FilterValue::Text(t) => write!(f, "\"{t}\""),
        }
    }
}

impl FigureSpec {
    /// Parses and validates a spec from TOML text. Unknown keys are rejected.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        Self::parse_with_origin(text, Path::new("<string>"))
    }

    /// Reads, parses and validates a spec file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| FigureError::ReadSpec {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse_with_origin(&text, path)
    }

    fn parse_with_origin(text: &str, origin: &Path) -> Result<Self> {
        let spec: FigureSpec = toml::from_str(text).map_err(|e| FigureError::ParseSpec {
            path: origin.to_path_buf(),
            source: Box::new(e),
        })?;
        spec.validate()?;
        Ok(spec)
    }

    /// A one-panel spec for a quick look at columns of one file (what `figures quick` draws).
    pub fn quick(q: &QuickSpec) -> Self {
        let series =
            q.y.iter()
                .map(|y| SeriesSpec {
                    file: q.input.clone(),
                    x: q.x.clone(),
                    y: y.clone(),
                    label: (q.group_by.is_some() && q.y.len() > 1).then(|| y.clone()),
                    filter: None,
                    group_by: q.group_by.clone(),
                    x_scale: 1.0,
                    y_scale: 1.0,
                    categories: None,
                    style: q.style,
                    color: None,
                })
                .collect();
        FigureSpec {
            title: q.title.clone(),
            output: q.output.clone(),
            width_px: q.width_px,
            height_px: q.height_px,
            share_x: false,
            relative_to: PathBase::Cwd,
            panels: vec![PanelSpec {
                title: None,
                x_label: Some(q.x.clone()),
                y_label: Some(q.y.join(", ")),
                x_unit: None,
                y_unit: None,
                x_axis: AxisKind::Linear,
                y_axis: AxisKind::Linear,
                y_categories: None,
                x_range: None,
                y_range: None,
                legend: LegendPosition::UpperRight,
                series,
            }],
        }
    }

    /// Checks everything that can be checked without reading the CSV files.
    pub fn validate(&self) -> Result<()> {
        let sides = MIN_SIDE_PX..=MAX_SIDE_PX;
        if !sides.contains(&self.width_px) || !sides.contains(&self.height_px) {
            return Err(FigureError::ImageSize {
                width_px: self.width_px,
                height_px: self.height_px,
                min_px: MIN_SIDE_PX,
                max_px: MAX_SIDE_PX,
            });
        }
        if self.output.file_name().is_none() {
            return Err(FigureError::BadOutput {
                path: self.output.clone(),
            });
        }
        if self.panels.is_empty() {
            return Err(FigureError::NoPanels);
        }
        for (p, panel) in self.panels.iter().enumerate() {
            let pn = p + 1;
            if panel.series.is_empty() {
                return Err(FigureError::EmptyPanel { panel: pn });
            }
            for (name, range, kind) in [
                ("x_range", panel.x_range, panel.x_axis),
                ("y_range", panel.y_range, panel.y_axis),
            ] {
                if let Some([min, max]) = range {
                    check_range(&format!("panel {pn}, {name}"), min, max)?;
                    if kind == AxisKind::Log && min <= 0.0 {
                        return Err(FigureError::BadRange {
                            location: format!(
                                "panel {pn}, {name} (log axis: both ends must be > 0)"
                            ),
                            min,
                            max,
                        });
                    }
                }
            }
            for (axis, label, unit) in [
                ("x", &panel.x_label, &panel.x_unit),
                ("y", &panel.y_label, &panel.y_unit),
            ] {
                if let Some(u) = unit {
                    let location = format!("panel {pn}, {axis}_unit");
                    if label.is_none() {
                        return Err(FigureError::BadLabel {
                            location,
                            reason: format!("`{u}` is given without {axis}_label (the quantity)"),
                        });
                    }
                    if u.trim().is_empty() {
                        return Err(FigureError::BadLabel {
                            location,
                            reason: "the unit is empty; use \"-\" for a dimensionless quantity"
                                .into(),
                        });
                    }
                    if label.as_deref().is_some_and(|l| l.contains('[')) {
                        return Err(FigureError::BadLabel {
                            location: format!("panel {pn}, {axis}_label"),
                            reason: format!(
                                "the label already has a bracketed unit and {axis}_unit is given; put the unit only in {axis}_unit"
                            ),
                        });
                    }
                }
            }
            if let Some(cats) = &panel.y_categories {
                let distinct = cats.iter().enumerate().all(|(i, c)| !cats[..i].contains(c));
                if cats.is_empty() || !distinct {
                    return Err(FigureError::BadCategories {
                        location: format!("panel {pn}, y_categories"),
                        categories: cats.clone(),
                    });
                }
            }
            let categorical =
                panel.y_categories.is_some() || panel.series.iter().any(|s| s.categories.is_some());
            if categorical && panel.y_axis == AxisKind::Log {
                return Err(FigureError::LogWithCategories { panel: pn });
            }
            for (s, series) in panel.series.iter().enumerate() {
                let location = format!("panel {pn}, series {}", s + 1);
                for value in [series.x_scale, series.y_scale] {
                    if !value.is_finite() || value == 0.0 {
                        return Err(FigureError::BadScale {
                            location: location.clone(),
                            value,
                        });
                    }
                }
                if let Some(cats) = &series.categories {
                    let distinct = cats.iter().enumerate().all(|(i, c)| !cats[..i].contains(c));
                    if cats.is_empty() || !distinct {
                        return Err(FigureError::BadCategories {
                            location,
                            categories: cats.clone(),
                        });
                    }
                    if series.y_scale != 1.0 {
                        return Err(FigureError::ScaleWithCategories { location });
                    }
                }
                if let Some(c) = &series.color {
                    parse_hex_color(c).ok_or_else(|| FigureError::BadColor {
                        location: location.clone(),
                        value: c.clone(),
                    })?;
                }
            }
        }
        Ok(())
    }

    /// The folder that relative paths of this spec resolve against, given where the
    /// spec file is (`None` for a spec that did not come from a file).
    pub fn base_dir(&self, spec_path: Option<&Path>) -> PathBuf {
        match (self.relative_to, spec_path) {
            (PathBase::Spec, Some(p)) => p
                .parent()
                .filter(|d| !d.as_os_str().is_empty())
                .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
            _ => PathBuf::from("."),
        }
    }

    /// The output path without extension: `output_dir/<file name of output>` when an
    /// output folder is given, otherwise `output` resolved against `base_dir`. A trailing
    /// `.svg` or `.png` in `output` is dropped.
    pub fn output_stem(&self, base_dir: &Path, output_dir: Option<&Path>) -> PathBuf {
        let mut out = self.output.clone();
        if matches!(
            out.extension().and_then(|e| e.to_str()),
            Some("svg" | "png" | "SVG" | "PNG")
        ) {
            out.set_extension("");
        }
        match (output_dir, out.file_name()) {
            (Some(dir), Some(name)) => dir.join(name),
            _ => resolve(base_dir, &out),
        }
    }
}

/// `path` if absolute, otherwise `base.join(path)`.
pub fn resolve(base: &Path, path: &Path) -> PathBuf {
    if path.is_absolute() {
        path.to_path_buf()
    } else {
        base.join(path)
    }
}

fn check_range(location: &str, min: f64, max: f64) -> Result<()> {
    if min.is_finite() && max.is_finite() && min < max && (max - min).is_finite() {
        Ok(())
    } else {
        Err(FigureError::BadRange {
            location: location.to_string(),
            min,
            max,
        })
    }
}

/// Parses `#rrggbb` into its three bytes.
pub fn parse_hex_color(text: &str) -> Option<(u8, u8, u8)> {
    let hex = text.strip_prefix('#')?;
    if hex.len() != 6 || !hex.is_ascii() {
        return None;
    }
    let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).ok();
    Some((byte(0)?, byte(2)?, byte(4)?))
}

/// What `figures quick` draws: several y columns of one file against one x column.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct QuickSpec {
    /// The CSV file (relative to the working directory).
    pub input: PathBuf,
    /// x column.
    pub x: String,
    /// y columns, one series each (times the groups).
    pub y: Vec<String>,
    /// Optional grouping column.
    pub group_by: Option<String>,
    /// Output path without extension.
    pub output: PathBuf,
    /// Figure title.
    pub title: Option<String>,
    /// Image width in pixels.
    pub width_px: u32,
    /// Image height in pixels.
    pub height_px: u32,
    /// How points are joined.
    pub style: SeriesStyle,
}

impl QuickSpec {
    /// A quick spec with the default size (1000 x 700 px), no title, no grouping, lines.
    pub fn new(input: PathBuf, x: String, y: Vec<String>, output: PathBuf) -> Self {
        QuickSpec {
            input,
            x,
            y,
            group_by: None,
            output,
            title: None,
            width_px: default_width_px(),
            height_px: default_height_px(),
            style: SeriesStyle::Line,
        }
    }
}
