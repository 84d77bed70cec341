//! Drawing: one generic routine for both backends, then atomic writes.

use std::ffi::OsString;
use std::io::Write;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, LightPoints};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::data::{FigureData, PanelData, SeriesData, load_figure_data};
use crate::error::{FigureError, Result};
use crate::spec::{AxisKind, FigureSpec, LegendPosition, PanelSpec, SeriesStyle};
use crate::ticks::{AxisFormat, format_log_tick, log_labels_plain, log_ticks};

/// The bundled font (DejaVu Sans 2.37, Bitstream Vera licence, see `assets/`).
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Family name the font is registered under; SVG viewers use their own sans-serif.
const FAMILY: &str = "sans-serif";

/// Registers the bundled font with plotters once per process.
pub(crate) fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok { Ok(()) } else { Err(FigureError::Font) }
}

/// A rendered figure, held in memory until written.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct RenderedFigure {
    /// The SVG document.
    pub svg: String,
    /// The PNG file bytes (8-bit RGB).
    pub png: Vec<u8>,
    /// Image width in pixels.
    pub width_px: u32,
    /// Image height in pixels.
    pub height_px: u32,
}

/// The two files written for one figure.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub struct OutputPaths {
    /// The `.svg` file.
    pub svg: PathBuf,
    /// The `.png` file.
    pub png: PathBuf,
}

/// Font sizes in pixels, scaled with the image width so that a 2000 px figure does not
/// have tiny text.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sizes {
    title: f64,
    caption: f64,
    desc: f64,
    tick: f64,
    legend: f64,
    line_px: u32,
    marker_px: i32,
}

impl Sizes {
    fn for_width(width_px: u32) -> Self {
        // Below 0.8 the tick labels (13 px at 1000 px) become hard to read.
        let s = (f64::from(width_px) / 1000.0).clamp(0.8, 3.0);
        Sizes {
            title: 24.0 * s,
            caption: 18.0 * s,
            desc: 16.0 * s,
            tick: 13.0 * s,
            legend: 14.0 * s,
            line_px: (2.0 * s).round().max(1.0) as u32,
            marker_px: (3.0 * s).round().max(2.0) as i32,
        }
    }
}

/// Draws the figure into an SVG string and a PNG byte buffer.
pub fn render_to_memory(spec: &FigureSpec, data: &FigureData) -> Result<RenderedFigure> {
    ensure_font()?;
    spec.validate()?;
    let (w, h) = (spec.width_px, spec.height_px);

    let mut svg = String::new();
    guarded("svg", || {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        draw_figure(&root, spec, data)
    })?;

    // Sides are at most MAX_SIDE_PX, so this cannot overflow.
    let mut rgb = vec![0_u8; w as usize * h as usize * 3];
    guarded("png", || {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw_figure(&root, spec, data)
    })?;
    let mut png_bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut png_bytes, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&rgb)?;
        writer.finish()?;
    }
    Ok(RenderedFigure {
        svg,
        png: png_bytes,
        width_px: w,
        height_px: h,
    })
}

/// Runs a drawing closure, turning both its error and any panic inside plotters into a
/// [`FigureError`].
pub(crate) fn guarded(
    format: &'static str,
    f: impl FnOnce() -> Result<(), DrawError>,
) -> Result<()> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => Ok(()),
        Ok(Err(DrawError(message))) => Err(FigureError::Draw { format, message }),
        Err(panic) => {
            let message = panic
                .downcast_ref::<&str>()
                .map(|s| (*s).to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            Err(FigureError::DrawPanicked { format, message })
        }
    }
}

/// plotters' error, as text (its type depends on the backend).
pub(crate) struct DrawError(pub(crate) String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        DrawError(e.to_string())
    }
}

/// One axis as drawn: its range in plot coordinates (log10 of the value on a log
/// axis), the labelled and the light tick positions, and the label of each labelled tick.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct AxisPlan {
    /// Lower end, plot coordinates.
    pub lo: f64,
    /// Upper end, plot coordinates.
    pub hi: f64,
    /// Linear or log.
    pub kind: AxisKind,
    /// Labelled ticks (with a grid line), plot coordinates.
    pub bold: Vec<f64>,
    /// Light grid lines, plot coordinates.
    pub light: Vec<f64>,
    /// The label of each entry of `bold`.
    pub labels: Vec<String>,
}

impl AxisPlan {
    /// A data value in plot coordinates (log10 on a log axis; NaN for a value ≤ 0 there).
    pub fn to_plot(&self, value: f64) -> f64 {
        match self.kind {
            AxisKind::Log if value > 0.0 => value.log10(),
            AxisKind::Log => f64::NAN,
            _ => value,
        }
    }

    /// The label drawn at plot coordinate `v` (empty where no labelled tick is).
    pub fn label_at(&self, v: f64) -> String {
        let tol = 1e-9 * (self.hi - self.lo).abs().max(1e-300);
        self.bold
            .iter()
            .position(|b| (b - v).abs() <= tol)
            .and_then(|i| self.labels.get(i).cloned())
            .unwrap_or_default()
    }
}

/// The ticks and labels of one axis over `range` (data units): plotters' own choice of
/// `n_ticks` nice values on a linear axis, [`log_ticks`] on a log axis, one tick per
/// name on a categorical axis.
pub fn plan_axis(
    range: (f64, f64),
    kind: AxisKind,
    categories: Option<&[String]>,
    n_ticks: usize,
) -> AxisPlan {
    let (lo, hi) = range;
    if let Some(names) = categories {
        let (bold, labels): (Vec<f64>, Vec<String>) = names
            .iter()
            .enumerate()
            .map(|(i, n)| (i as f64, n.clone()))
            .filter(|(v, _)| *v >= lo && *v <= hi)
            .unzip();
        return AxisPlan {
            lo,
            hi,
            kind: AxisKind::Linear,
            bold,
            light: Vec::new(),
            labels,
        };
    }
    match kind {
        AxisKind::Log => {
            let t = log_ticks(lo, hi);
            let plain = log_labels_plain(&t.major);
            AxisPlan {
                lo: lo.log10(),
                hi: hi.log10(),
                kind,
                labels: t.major.iter().map(|&v| format_log_tick(v, plain)).collect(),
                bold: t.major.iter().map(|v| v.log10()).collect(),
                light: t.minor.iter().map(|v| v.log10()).collect(),
            }
        }
        _ => {
            let coord = RangedCoordf64::from(lo..hi);
            let bold = coord.key_points(n_ticks);
            let light = coord.key_points(LightPoints::new(n_ticks, n_ticks * LIGHT_PER_BOLD));
            let fmt = AxisFormat::new(lo, hi);
            AxisPlan {
                lo,
                hi,
                kind,
                labels: bold.iter().map(|&v| fmt.format(v)).collect(),
                bold,
                light,
            }
        }
    }
}

/// Light grid lines per labelled tick on a linear axis.
const LIGHT_PER_BOLD: usize = 4;

/// The x and y axis plans of every panel, for a figure of the spec's size (what
/// [`render_to_memory`] draws; exposed for tests and the layout check).
pub fn plan_axes(spec: &FigureSpec, data: &FigureData) -> Vec<(AxisPlan, AxisPlan)> {
    let sizes = Sizes::for_width(spec.width_px);
    let title_px = if spec.title.is_some() {
        // plotters' `titled` takes the text height plus 5 px (see DrawingArea::titled).
        (sizes.title / 1.24) as u32 + 5
    } else {
        0
    };
    let n = data.panels.len().max(1) as u32;
    let panel_h = spec.height_px.saturating_sub(title_px) / n;
    data.panels
        .iter()
        .map(|p| {
            let x_ticks = (spec.width_px as usize / 110).clamp(3, 12);
            let y_ticks = (panel_h as usize / 55).clamp(3, 10);
            (
                plan_axis(p.x_range, p.x_axis, None, x_ticks),
                plan_axis(p.y_range, p.y_axis, p.y_categories.as_deref(), y_ticks),
            )
        })
        .collect()
}

pub(crate) fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    spec: &FigureSpec,
    data: &FigureData,
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let sizes = Sizes::for_width(spec.width_px);
    root.fill(&WHITE)?;
    let area = match &spec.title {
        Some(t) => root.titled(t, (FAMILY, sizes.title))?,
        None => root.clone(),
    };
    let areas = area.split_evenly((data.panels.len().max(1), 1));
    let last = data.panels.len().saturating_sub(1);
    let plans = plan_axes(spec, data);
    // One y label width for all panels, so stacked plot areas line up: the widest tick
    // label as the font measures it, plus the rotated y description.
    let tick_font = TextStyle::from((FAMILY, sizes.tick).into_font());
    let mut widest = 0_u32;
    for (_, y) in &plans {
        for l in &y.labels {
            widest = widest.max(root.estimate_text_size(l, &tick_font)?.0);
        }
    }
    let any_y_label = spec.panels.iter().any(|p| p.y_label.is_some());
    let y_area_px =
        (f64::from(widest) + 12.0 + if any_y_label { sizes.desc * 1.6 } else { 0.0 }) as u32;
    for (i, (((panel_area, panel_spec), panel), (x_plan, y_plan))) in areas
        .iter()
        .zip(&spec.panels)
        .zip(&data.panels)
        .zip(&plans)
        .enumerate()
    {
        let show_x_label = !spec.share_x || i == last;
        let layout = PanelLayout {
            x_label: panel_spec.x_label_text().filter(|_| show_x_label),
            y_label: panel_spec.y_label_text(),
            y_area_px,
            x_plan,
            y_plan,
        };
        draw_panel(panel_area, panel_spec, &layout, panel, &sizes)?;
    }
    root.present()?;
    Ok(())
}

/// Layout decided for the whole figure before a panel is drawn.
struct PanelLayout<'a> {
    /// The panel's x label as drawn, or `None` where a shared x axis hides it.
    x_label: Option<String>,
    /// The panel's y label as drawn.
    y_label: Option<String>,
    /// Width of the y tick and label area, the same for all panels.
    y_area_px: u32,
    /// x ticks.
    x_plan: &'a AxisPlan,
    /// y ticks.
    y_plan: &'a AxisPlan,
}

/// Draws one panel.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel_spec: &PanelSpec,
    layout: &PanelLayout<'_>,
    panel: &PanelData,
    sizes: &Sizes,
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let title = panel_spec.title.as_deref();
    let legend = panel_spec.legend;
    let (xp, yp) = (layout.x_plan, layout.y_plan);
    let x_tick_text = |v: &f64| xp.label_at(*v);
    let y_tick_text = |v: &f64| yp.label_at(*v);

    let x_area = (sizes.tick * 1.6
        + 8.0
        + if layout.x_label.is_some() {
            sizes.desc * 1.6
        } else {
            0.0
        }) as u32;

    let mut builder = ChartBuilder::on(area);
    builder
        .margin(8)
        .margin_right(16)
        .x_label_area_size(x_area)
        .y_label_area_size(layout.y_area_px);
    if let Some(t) = title {
        builder.caption(t, (FAMILY, sizes.caption));
    }
    let mut chart = builder.build_cartesian_2d(PlanCoord::new(xp), PlanCoord::new(yp))?;

    let mut mesh = chart.configure_mesh();
    mesh.x_labels(xp.bold.len().max(1))
        .y_labels(yp.bold.len().max(1))
        .x_label_formatter(&x_tick_text)
        .y_label_formatter(&y_tick_text)
        .label_style((FAMILY, sizes.tick))
        .axis_desc_style((FAMILY, sizes.desc))
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(242, 242, 242))
        .max_light_lines(LIGHT_PER_BOLD);
    if let Some(l) = &layout.x_label {
        mesh.x_desc(l);
    }
    if let Some(l) = &layout.y_label {
        mesh.y_desc(l);
    }
    mesh.draw()?;

    for series in &panel.series {
        draw_series(&mut chart, series, xp, yp, sizes)?;
    }

    let position = match legend {
        LegendPosition::UpperRight => Some(SeriesLabelPosition::UpperRight),
        LegendPosition::UpperLeft => Some(SeriesLabelPosition::UpperLeft),
        LegendPosition::LowerRight => Some(SeriesLabelPosition::LowerRight),
        LegendPosition::LowerLeft => Some(SeriesLabelPosition::LowerLeft),
        LegendPosition::UpperCenter => Some(SeriesLabelPosition::UpperMiddle),
        LegendPosition::LowerCenter => Some(SeriesLabelPosition::LowerMiddle),
        _ => None,
    };
    if let Some(position) = position {
        chart
            .configure_series_labels()
            .position(position)
            .label_font((FAMILY, sizes.legend))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .margin(10)
            .draw()?;
    }
    Ok(())
}

/// A linear coordinate with the ticks of an [`AxisPlan`] (plotters' `WithKeyPoints` does
/// not provide the value formatter its mesh needs for `f64`).
struct PlanCoord {
    inner: RangedCoordf64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl PlanCoord {
    fn new(plan: &AxisPlan) -> Self {
        PlanCoord {
            inner: RangedCoordf64::from(plan.lo..plan.hi),
            bold: plan.bold.clone(),
            light: plan.light.clone(),
        }
    }
}

impl Ranged for PlanCoord {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<PlanCoord, PlanCoord>>;

fn draw_series<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    series: &SeriesData,
    xp: &AxisPlan,
    yp: &AxisPlan,
    sizes: &Sizes,
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let (r, g, b) = series.color;
    let colour = RGBColor(r, g, b);
    let line_style = colour.stroke_width(sizes.line_px);
    let marker = sizes.marker_px;
    // plotters does not clip lines to the plotting area: keep only the points inside the
    // x range (an explicit `x_range` narrower than the data would otherwise draw over the
    // axes). Points go to plot coordinates first (log10 on a log axis).
    let (x_lo, x_hi) = (xp.lo.min(xp.hi), xp.lo.max(xp.hi));
    let inside: Vec<(f64, f64)> = series
        .points
        .iter()
        .map(|&(x, y)| {
            let (x, y) = (xp.to_plot(x), yp.to_plot(y));
            if x >= x_lo && x <= x_hi {
                (x, y)
            } else {
                (x, f64::NAN)
            }
        })
        .collect();
    let segments = finite_segments(&inside);
    for (k, segment) in segments.iter().enumerate() {
        let annotation = match series.style {
            SeriesStyle::Points => chart.draw_series(
                segment
                    .iter()
                    .map(|p| Circle::new(*p, marker, colour.filled())),
            )?,
            SeriesStyle::Step => {
                chart.draw_series(LineSeries::new(step_after(segment), line_style))?
            }
            _ => chart.draw_series(LineSeries::new(segment.iter().copied(), line_style))?,
        };
        // One legend entry per series, on its first segment.
        if k == 0 {
            let anno = annotation.label(series.label.clone());
            match series.style {
                SeriesStyle::Points => {
                    anno.legend(move |(x, y)| Circle::new((x + 10, y), marker, colour.filled()));
                }
                _ => {
                    anno.legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], line_style)
                    });
                }
            }
        }
    }
    Ok(())
}

/// Splits points at non-finite coordinates into runs of finite points.
pub fn finite_segments(points: &[(f64, f64)]) -> Vec<&[(f64, f64)]> {
    points
        .split(|(x, y)| !(x.is_finite() && y.is_finite()))
        .filter(|s| !s.is_empty())
        .collect()
}

/// The staircase through the points, each value held until the next x:
/// (x0, y0), (x1, y0), (x1, y1), (x2, y1), ..., (xn, yn).
pub fn step_after(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(points.len() * 2);
    for pair in points.windows(2) {
        out.push(pair[0]);
        out.push((pair[1].0, pair[0].1));
    }
    if let Some(last) = points.last() {
        out.push(*last);
    }
    out
}

impl RenderedFigure {
    /// Writes `<stem>.svg` and `<stem>.png` atomically (temporary file in the same
    /// folder, then rename), creating missing parent folders.
    pub fn write(&self, stem: &Path) -> Result<OutputPaths> {
        let svg = with_suffix(stem, ".svg");
        let png = with_suffix(stem, ".png");
        write_atomically(&svg, self.svg.as_bytes())?;
        write_atomically(&png, &self.png)?;
        Ok(OutputPaths { svg, png })
    }
}

fn with_suffix(stem: &Path, suffix: &str) -> PathBuf {
    let mut s: OsString = stem.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

/// Writes a file via a temporary file in the same folder and a rename, so a reader never
/// sees half a file.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|source| FigureError::CreateDir {
        path: dir.to_path_buf(),
        source,
    })?;
    let io_err = |source| FigureError::WriteOutput {
        path: path.to_path_buf(),
        source,
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".figures-").suffix(".tmp");
    // tempfile makes private (0600) files; a figure is meant to be read by everyone.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o644));
    }
    let mut tmp = builder.tempfile_in(dir).map_err(io_err)?;
    tmp.write_all(bytes).map_err(io_err)?;
    tmp.as_file().sync_all().map_err(io_err)?;
    tmp.persist(path).map_err(|e| io_err(e.error))?;
    Ok(())
}

/// Renders an in-memory spec: loads its CSV files (relative to `base_dir`), draws, and
/// writes `<output_stem>.svg` and `.png`.
pub fn render_figure(
    spec: &FigureSpec,
    base_dir: &Path,
    output_stem: &Path,
) -> Result<OutputPaths> {
    let data = load_figure_data(spec, base_dir)?;
    render_to_memory(spec, &data)?.write(output_stem)
}

/// Renders a spec file. Relative paths follow the spec's `relative_to`; with
/// `output_dir` the files go there under the output's file name.
pub fn render_spec_file(spec_path: &Path, output_dir: Option<&Path>) -> Result<OutputPaths> {
    let spec = FigureSpec::load(spec_path)?;
    let base = spec.base_dir(Some(spec_path));
    let stem = spec.output_stem(&base, output_dir);
    render_figure(&spec, &base, &stem)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_after_holds_values() {
        let pts = [(0.0, 1.0), (1.0, 2.0), (3.0, 0.0)];
        assert_eq!(
            step_after(&pts),
            vec![(0.0, 1.0), (1.0, 1.0), (1.0, 2.0), (3.0, 2.0), (3.0, 0.0)]
        );
        assert_eq!(step_after(&[(1.0, 1.0)]), vec![(1.0, 1.0)]);
        assert!(step_after(&[]).is_empty());
    }

    #[test]
    fn segments_split_at_gaps() {
        let pts = [
            (0.0, 1.0),
            (1.0, f64::NAN),
            (2.0, 2.0),
            (3.0, 3.0),
            (f64::NAN, 0.0),
        ];
        let segs = finite_segments(&pts);
        assert_eq!(segs, vec![&pts[0..1], &pts[2..4]]);
    }
}
