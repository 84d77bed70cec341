//! CSV loading: from a spec to the numbers each panel draws.

use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};

use crate::error::{FigureError, Result};
use crate::spec::{
    AxisKind, FigureSpec, PanelSpec, SeriesSpec, SeriesStyle, parse_hex_color, resolve,
};

/// A CSV file held in memory: header, rows and the line each row starts on.
#[derive(Debug, Clone)]
pub struct CsvTable {
    path: PathBuf,
    headers: Vec<String>,
    rows: Vec<csv::StringRecord>,
    lines: Vec<u64>,
}

impl CsvTable {
    /// Reads a CSV file with a header row (cells are trimmed).
    pub fn read(path: &Path) -> Result<Self> {
        let file = std::fs::File::open(path).map_err(|source| FigureError::OpenCsv {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_reader(path, std::io::BufReader::new(file))
    }

    /// Reads CSV text from any reader; `path` is only used in messages.
    pub fn from_reader<R: Read>(path: &Path, reader: R) -> Result<Self> {
        let csv_err = |source| FigureError::Csv {
            path: path.to_path_buf(),
            source,
        };
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_reader(reader);
        let headers = rdr
            .headers()
            .map_err(csv_err)?
            .iter()
            .map(str::to_string)
            .collect();
        let mut rows = Vec::new();
        let mut lines = Vec::new();
        for record in rdr.records() {
            let record = record.map_err(csv_err)?;
            lines.push(record.position().map_or(0, csv::Position::line));
            rows.push(record);
        }
        Ok(CsvTable {
            path: path.to_path_buf(),
            headers,
            rows,
            lines,
        })
    }

    /// The header names.
    pub fn headers(&self) -> &[String] {
        &self.headers
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there are no data rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Index of a column, or an error listing the columns that exist.
    pub fn column(&self, name: &str) -> Result<usize> {
        self.headers
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| FigureError::MissingColumn {
                path: self.path.clone(),
                column: name.to_string(),
                available: self.headers.clone(),
            })
    }

    /// Parses one cell as a number. An empty cell, `NaN` and `inf` become NaN (a gap in
    /// the trace); anything else that does not parse is an error naming line and column.
    fn number(&self, row: usize, col: usize) -> Result<f64> {
        let cell = self.rows[row].get(col).unwrap_or("");
        if cell.is_empty() {
            return Ok(f64::NAN);
        }
        match cell.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Ok(f64::NAN),
            Err(_) => Err(FigureError::NonNumeric {
                path: self.path.clone(),
                line: self.lines[row],
                column: self.headers[col].clone(),
                value: cell.to_string(),
            }),
        }
    }

    fn category(&self, row: usize, col: usize, categories: &[String]) -> Result<f64> {
        let cell = self.rows[row].get(col).unwrap_or("");
        if cell.is_empty() {
            return Ok(f64::NAN);
        }
        match categories.iter().position(|c| c == cell) {
            // Category indices are small integers, exactly representable.
            Some(i) => Ok(i as f64),
            None => Err(FigureError::UnknownCategory {
                path: self.path.clone(),
                line: self.lines[row],
                column: self.headers[col].clone(),
                value: cell.to_string(),
                categories: categories.to_vec(),
            }),
        }
    }
}

/// One drawn trace, in plot units (after scaling).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct SeriesData {
    /// Legend entry.
    pub label: String,
    /// Points in file order; a NaN coordinate marks a gap.
    pub points: Vec<(f64, f64)>,
    /// The CSV line of each point (for messages).
    pub lines: Vec<u64>,
    /// How the points are joined.
    pub style: SeriesStyle,
    /// RGB colour.
    pub color: (u8, u8, u8),
    /// 0-based index of the `[[panel.series]]` that made this trace.
    pub origin: usize,
}

/// What one panel draws.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PanelData {
    /// The traces.
    pub series: Vec<SeriesData>,
    /// x axis range `(min, max)`, min < max.
    pub x_range: (f64, f64),
    /// y axis range `(min, max)`, min < max.
    pub y_range: (f64, f64),
    /// Names for the y ticks 0, 1, 2, ... when a series is categorical (or the panel
    /// gives `y_categories`).
    pub y_categories: Option<Vec<String>>,
    /// x axis type.
    pub x_axis: AxisKind,
    /// y axis type.
    pub y_axis: AxisKind,
}

/// What a whole figure draws.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct FigureData {
    /// One entry per spec panel, same order.
    pub panels: Vec<PanelData>,
}

/// Colour-blind-aware "Tableau 10" palette, used in order for series without a colour.
pub const PALETTE: [(u8, u8, u8); 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

/// Reads every CSV file the spec names (each file once) and builds the panels' traces
/// and axis ranges. Relative file paths resolve against `base_dir`.
pub fn load_figure_data(spec: &FigureSpec, base_dir: &Path) -> Result<FigureData> {
    let mut tables: HashMap<PathBuf, CsvTable> = HashMap::new();
    let mut panels = Vec::with_capacity(spec.panels.len());
    for (p, panel) in spec.panels.iter().enumerate() {
        panels.push(load_panel(p + 1, panel, base_dir, &mut tables)?);
    }
    if spec.share_x && panels.len() > 1 {
        let lo = panels
            .iter()
            .map(|p| p.x_range.0)
            .fold(f64::INFINITY, f64::min);
        let hi = panels
            .iter()
            .map(|p| p.x_range.1)
            .fold(f64::NEG_INFINITY, f64::max);
        for p in &mut panels {
            p.x_range = (lo, hi);
        }
    }
    Ok(FigureData { panels })
}

fn load_panel(
    pn: usize,
    panel: &PanelSpec,
    base_dir: &Path,
    tables: &mut HashMap<PathBuf, CsvTable>,
) -> Result<PanelData> {
    let mut series = Vec::new();
    let mut y_categories = panel.y_categories.clone();
    for (s, spec) in panel.series.iter().enumerate() {
        let path = resolve(base_dir, &spec.file);
        if !tables.contains_key(&path) {
            let table = CsvTable::read(&path)?;
            tables.insert(path.clone(), table);
        }
        let Some(table) = tables.get(&path) else {
            continue; // inserted just above
        };
        let location = format!(
            "panel {pn}, series {} ({})",
            s + 1,
            spec.label.as_deref().unwrap_or(&spec.y)
        );
        let first_colour = series.len();
        for (k, mut trace) in series_from_table(table, spec, &location)?
            .into_iter()
            .enumerate()
        {
            trace.origin = s;
            trace.color = spec
                .color
                .as_deref()
                .and_then(parse_hex_color)
                .unwrap_or(PALETTE[(first_colour + k) % PALETTE.len()]);
            series.push(trace);
        }
        if y_categories.is_none() {
            y_categories.clone_from(&spec.categories);
        }
    }
    // A log axis draws positive values only: refuse the others (the points that would be
    // drawn: inside an explicit x range, or all of them).
    let drawn_x = |x: f64| panel.x_range.is_none_or(|[a, b]| x >= a && x <= b);
    for trace in &series {
        let location = || format!("panel {pn}, series {} ({})", trace.origin + 1, trace.label);
        for (i, &(x, y)) in trace.points.iter().enumerate() {
            let bad = if panel.x_axis == AxisKind::Log && x.is_finite() && x <= 0.0 {
                Some(("x", x))
            } else if panel.y_axis == AxisKind::Log && y.is_finite() && y <= 0.0 && drawn_x(x) {
                Some(("y", y))
            } else {
                None
            };
            if let Some((axis, value)) = bad {
                return Err(FigureError::NonPositiveOnLog {
                    path: panel
                        .series
                        .get(trace.origin)
                        .map_or_else(PathBuf::new, |s| resolve(base_dir, &s.file)),
                    line: trace.lines.get(i).copied().unwrap_or(0),
                    location: location(),
                    axis,
                    value,
                });
            }
        }
    }
    // Markers at the ends of an automatic x range would sit on the frame: a panel with a
    // `points` series gets 5 % of margin each side; lines in time span the data exactly.
    let x_pad = if panel.series.iter().any(|s| s.style == SeriesStyle::Points) {
        0.05
    } else {
        0.0
    };
    let x_range = match panel.x_range {
        Some([a, b]) => (a, b),
        None => axis_extent(
            series.iter().flat_map(|s| s.points.iter().map(|p| p.0)),
            x_pad,
            panel.x_axis,
        ),
    };
    // The automatic y range covers the points inside the x range only (an explicit
    // x_range narrower than the data must not let hidden points stretch the y axis); if
    // none is inside, all points count.
    let inside = |p: &&(f64, f64)| p.0 >= x_range.0 && p.0 <= x_range.1;
    let any_inside = series.iter().any(|s| s.points.iter().any(|p| inside(&p)));
    let ys = || {
        series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(move |p| !any_inside || inside(p))
            .map(|p| p.1)
    };
    let y_range = match (panel.y_range, &y_categories) {
        (Some([a, b]), _) => (a, b),
        (None, Some(cats)) => {
            // Categories sit at 0..n-1; half a step of margin keeps the end ones visible.
            let data = padded_extent(ys(), 0.05);
            (data.0.min(-0.5), data.1.max(cats.len() as f64 - 0.5))
        }
        (None, None) => axis_extent(ys(), 0.05, panel.y_axis),
    };
    // Data such as [-1e308, 1e308] has no finite span; reject it rather than draw garbage.
    for (axis, (lo, hi)) in [("x", x_range), ("y", y_range)] {
        if !((hi - lo).is_finite() && lo < hi) {
            return Err(FigureError::BadRange {
                location: format!("panel {pn}, {axis} range of the data"),
                min: lo,
                max: hi,
            });
        }
    }
    Ok(PanelData {
        series,
        x_range,
        y_range,
        y_categories,
        x_axis: panel.x_axis,
        y_axis: panel.y_axis,
    })
}

/// One group of a series while reading: its key, points and the CSV line of each point.
type Group = (String, Vec<(f64, f64)>, Vec<u64>);

/// The traces one series spec makes: one, or one per group.
pub fn series_from_table(
    table: &CsvTable,
    spec: &SeriesSpec,
    location: &str,
) -> Result<Vec<SeriesData>> {
    let xi = table.column(&spec.x)?;
    let yi = table.column(&spec.y)?;
    let fi = spec
        .filter
        .as_ref()
        .map(|f| table.column(&f.column))
        .transpose()?;
    let gi = spec
        .group_by
        .as_deref()
        .map(|g| table.column(g))
        .transpose()?;
    // (group value, points, lines) in order of first appearance.
    let mut groups: Vec<Group> = Vec::new();
    for row in 0..table.rows.len() {
        if let (Some(f), Some(col)) = (&spec.filter, fi)
            && !f.equals.matches(table.rows[row].get(col).unwrap_or(""))
        {
            continue;
        }
        let x = table.number(row, xi)? * spec.x_scale;
        let y = match &spec.categories {
            Some(c) => table.category(row, yi, c)?,
            None => table.number(row, yi)? * spec.y_scale,
        };
        let key = gi.map_or("", |g| table.rows[row].get(g).unwrap_or(""));
        let slot = match groups.iter().position(|(k, _, _)| k == key) {
            Some(i) => i,
            None => {
                groups.push((key.to_string(), Vec::new(), Vec::new()));
                groups.len() - 1
            }
        };
        groups[slot].1.push((x, y));
        groups[slot].2.push(table.lines[row]);
    }
    let filter = spec
        .filter
        .as_ref()
        .map(|f| format!(" where `{}` = {}", f.column, f.equals))
        .unwrap_or_default();
    if groups.is_empty() {
        return Err(FigureError::EmptySelection {
            path: table.path.clone(),
            location: location.to_string(),
            filter,
        });
    }
    let base = spec.label.clone().unwrap_or_else(|| spec.y.clone());
    let mut out = Vec::with_capacity(groups.len());
    for (key, points, lines) in groups {
        if !points.iter().any(|(x, y)| x.is_finite() && y.is_finite()) {
            let group = if gi.is_some() {
                format!(" (group `{key}`)")
            } else {
                String::new()
            };
            return Err(FigureError::EmptySelection {
                path: table.path.clone(),
                location: format!("{location}{group}"),
                filter,
            });
        }
        let label = match (gi.is_some(), &spec.label) {
            (false, _) => base.clone(),
            (true, None) => key,
            (true, Some(l)) => format!("{l} ({key})"),
        };
        out.push(SeriesData {
            label,
            points,
            lines,
            style: spec.style,
            color: PALETTE[0],
            origin: 0,
        });
    }
    Ok(out)
}

/// The automatic range of an axis: the extent padded by `pad` of its span on a linear axis (a
/// single value gets ±0.5, or ±5 % of its size); on a log axis the
/// same in log10 space (padding as a fraction of the decades spanned; a single value gets
/// half a decade each side). Non-positive values are ignored (they were refused earlier).
pub fn axis_extent(values: impl Iterator<Item = f64>, pad: f64, kind: AxisKind) -> (f64, f64) {
    match kind {
        AxisKind::Log => {
            let logs: Vec<f64> = values.filter(|v| *v > 0.0).map(f64::log10).collect();
            if logs.iter().all(|v| !v.is_finite()) {
                return (1.0, 10.0);
            }
            let (lo, hi) = padded_extent(logs.iter().copied(), pad);
            let (lo, hi) = if hi - lo < 1e-9 {
                (lo - 0.5, hi + 0.5)
            } else {
                (lo, hi)
            };
            (10f64.powf(lo), 10f64.powf(hi))
        }
        _ => padded_extent(values, pad),
    }
}

/// Finite extent of the values, widened by `pad` of the span on each side; a single
/// value gets a span of 1 (or 10 % of its size when that is larger).
fn padded_extent(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    // A span below 1e-12 of the magnitude cannot be told apart by the tick labels.
    // lo and hi are finite here, so span is never NaN.
    if span <= 1e-12 * lo.abs().max(hi.abs()) {
        let half = 0.5_f64.max(0.05 * lo.abs());
        return (lo - half, hi + half);
    }
    if !span.is_finite() {
        return (lo, hi);
    }
    (lo - pad * span, hi + pad * span)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extent_pads_and_handles_degenerate() {
        assert_eq!(padded_extent([0.0, 10.0].into_iter(), 0.0), (0.0, 10.0));
        assert_eq!(padded_extent([0.0, 10.0].into_iter(), 0.1), (-1.0, 11.0));
        assert_eq!(padded_extent([2.0, 2.0].into_iter(), 0.05), (1.5, 2.5));
        assert_eq!(padded_extent([f64::NAN].into_iter(), 0.05), (0.0, 1.0));
        assert_eq!(padded_extent(std::iter::empty(), 0.05), (0.0, 1.0));
    }
}
