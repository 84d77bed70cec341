//! The layout check behind `figures check`: draws the figure into a backend that only
//! records where each text goes (the same drawing routine and the same font metrics as
//! the SVG and PNG), then reports text outside the canvas and axes without a label or
//! unit.
//!
//! A text box is plotters' layout box of the string in the bundled DejaVu Sans (advance
//! widths and kerning; height = font size / 1.24), placed with the text's anchor and
//! rotation exactly as plotters' raster backends place the glyphs. A box that leaves
//! `[0, width] × [0, height]` by even one pixel is reported (a clipped title, a tick label
//! cut at the edge).
//!
//! Label rules: every panel's y axis needs a label; the x axis needs one on every panel,
//! or on the bottom panel only with `share_x` (the others do not draw theirs). A label
//! of a numeric axis also needs a unit (`x_unit`/`y_unit`, or a bracketed `[unit]` in
//! the label; `-` for a dimensionless quantity); a categorical axis does not.

use std::cell::RefCell;
use std::fmt;
use std::path::Path;
use std::rc::Rc;

use plotters::prelude::*;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

use crate::data::{FigureData, load_figure_data};
use crate::error::Result;
use crate::render::{draw_figure, ensure_font, guarded};
use crate::spec::{FigureSpec, PanelSpec};

/// Where one text was drawn: its layout box in pixels (`x0 ≤ x < x1`, `y0 ≤ y < y1`).
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub struct TextBox {
    /// The text.
    pub text: String,
    /// Left edge.
    pub x0: i32,
    /// Top edge.
    pub y0: i32,
    /// Right edge (exclusive).
    pub x1: i32,
    /// Bottom edge (exclusive).
    pub y1: i32,
}

/// One problem found by [`check_figure`].
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Finding {
    /// A text leaves the canvas (clipped in the SVG and PNG).
    TextOutsideCanvas {
        /// Where the text was laid out.
        text: TextBox,
        /// Canvas width.
        width_px: u32,
        /// Canvas height.
        height_px: u32,
    },
    /// An axis that is drawn has no label.
    MissingAxisLabel {
        /// 1-based panel.
        panel: usize,
        /// `x` or `y`.
        axis: &'static str,
    },
    /// A numeric axis's label has no unit.
    MissingUnit {
        /// 1-based panel.
        panel: usize,
        /// `x` or `y`.
        axis: &'static str,
        /// The label as given.
        label: String,
    },
}

impl fmt::Display for Finding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Finding::TextOutsideCanvas {
                text,
                width_px,
                height_px,
            } => write!(
                f,
                "text `{}` spans x {}..{}, y {}..{} px, outside the {width_px} x {height_px} px canvas \
                 (shorten it, or widen the figure)",
                text.text, text.x0, text.x1, text.y0, text.y1
            ),
            Finding::MissingAxisLabel { panel, axis } => write!(
                f,
                "panel {panel}: the {axis} axis has no label (set {axis}_label and {axis}_unit)"
            ),
            Finding::MissingUnit { panel, axis, label } => write!(
                f,
                "panel {panel}: the {axis} label `{label}` has no unit (set {axis}_unit; \"-\" if dimensionless)"
            ),
        }
    }
}

/// Every text the figure draws, with its box, in drawing order.
pub fn layout_text(spec: &FigureSpec, data: &FigureData) -> Result<Vec<TextBox>> {
    ensure_font()?;
    spec.validate()?;
    let boxes = Rc::new(RefCell::new(Vec::new()));
    let recorder = TextRecorder {
        size: (spec.width_px, spec.height_px),
        boxes: Rc::clone(&boxes),
    };
    guarded("layout", || {
        let root = recorder.into_drawing_area();
        draw_figure(&root, spec, data)
    })?;
    Ok(boxes.take())
}

/// The label problems of a spec (no data needed).
pub fn check_labels(spec: &FigureSpec) -> Vec<Finding> {
    let mut out = Vec::new();
    let last = spec.panels.len().saturating_sub(1);
    for (i, panel) in spec.panels.iter().enumerate() {
        let pn = i + 1;
        let categorical = is_categorical(panel);
        let x_drawn = !spec.share_x || i == last;
        if x_drawn {
            check_axis(&mut out, pn, "x", &panel.x_label, &panel.x_unit, false);
        }
        check_axis(
            &mut out,
            pn,
            "y",
            &panel.y_label,
            &panel.y_unit,
            categorical,
        );
    }
    out
}

fn check_axis(
    out: &mut Vec<Finding>,
    panel: usize,
    axis: &'static str,
    label: &Option<String>,
    unit: &Option<String>,
    categorical: bool,
) {
    match label.as_deref().map(str::trim) {
        None | Some("") => out.push(Finding::MissingAxisLabel { panel, axis }),
        Some(l) => {
            let bracketed = l.contains('[') && l.ends_with(']');
            if unit.is_none() && !bracketed && !categorical {
                out.push(Finding::MissingUnit {
                    panel,
                    axis,
                    label: l.to_string(),
                });
            }
        }
    }
}

/// All findings for a loaded figure: the label rules and every text box against the
/// canvas.
pub fn check_figure(spec: &FigureSpec, data: &FigureData) -> Result<Vec<Finding>> {
    let mut out = check_labels(spec);
    let (w, h) = (spec.width_px as i32, spec.height_px as i32);
    for text in layout_text(spec, data)? {
        if text.x0 < 0 || text.y0 < 0 || text.x1 > w || text.y1 > h {
            out.push(Finding::TextOutsideCanvas {
                text,
                width_px: spec.width_px,
                height_px: spec.height_px,
            });
        }
    }
    Ok(out)
}

/// Loads a spec file and its data and checks it (see [`check_figure`]).
pub fn check_spec_file(spec_path: &Path) -> Result<Vec<Finding>> {
    let spec = FigureSpec::load(spec_path)?;
    let base = spec.base_dir(Some(spec_path));
    let data = load_figure_data(&spec, &base)?;
    check_figure(&spec, &data)
}

/// Whether a panel's y axis is categorical (series `categories` or panel `y_categories`).
pub fn is_categorical(panel: &PanelSpec) -> bool {
    panel.y_categories.is_some() || panel.series.iter().any(|s| s.categories.is_some())
}

/// A backend that draws nothing and records the box of every text.
struct TextRecorder {
    size: (u32, u32),
    boxes: Rc<RefCell<Vec<TextBox>>>,
}

impl DrawingBackend for TextRecorder {
    type ErrorType = std::convert::Infallible;

    fn get_size(&self) -> (u32, u32) {
        self.size
    }

    fn ensure_prepared(&mut self) -> std::result::Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn present(&mut self) -> std::result::Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn draw_pixel(
        &mut self,
        _point: BackendCoord,
        _color: BackendColor,
    ) -> std::result::Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        _from: BackendCoord,
        _to: BackendCoord,
        _style: &S,
    ) -> std::result::Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        _upper_left: BackendCoord,
        _bottom_right: BackendCoord,
        _style: &S,
        _fill: bool,
    ) -> std::result::Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        _path: I,
        _style: &S,
    ) -> std::result::Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        _center: BackendCoord,
        _radius: u32,
        _style: &S,
        _fill: bool,
    ) -> std::result::Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        _vert: I,
        _style: &S,
    ) -> std::result::Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    /// The placement of plotters-backend 0.3.7's default `draw_text` (used by the
    /// bitmap backend): layout box shifted by the anchor, then rotated about `pos`.
    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> std::result::Result<(), DrawingErrorKind<Self::ErrorType>> {
        if style.color().alpha == 0.0 || text.trim().is_empty() {
            return Ok(());
        }
        let ((min_x, min_y), (max_x, max_y)) = style
            .layout_box(text)
            .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let (width, height) = (max_x - min_x, max_y - min_y);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let trans = style.transform();
        let corners = [(0, 0), (width, 0), (0, height), (width, height)]
            .map(|(x, y)| trans.transform(x + dx, y + dy));
        let xs = corners.map(|c| c.0);
        let ys = corners.map(|c| c.1);
        let min = |v: [i32; 4]| v.into_iter().min().unwrap_or(0);
        let max = |v: [i32; 4]| v.into_iter().max().unwrap_or(0);
        self.boxes.borrow_mut().push(TextBox {
            text: text.to_string(),
            x0: pos.0 + min(xs),
            y0: pos.1 + min(ys),
            x1: pos.0 + max(xs),
            y1: pos.1 + max(ys),
        });
        Ok(())
    }
}
