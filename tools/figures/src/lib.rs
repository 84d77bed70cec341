//! # adhesion-figures: the paper's figures from CSV files
//!
//! **What it does.** Reads a figure spec (TOML, see [`FigureSpec`]) and the CSV files it
//! names, and draws panels of x–y traces stacked top to bottom, writing the same figure
//! as SVG and PNG. It draws what the CLI's CSV files hold (creep curves, estimated
//! forces, wavelet variance, eigenvalues, adhesion labels as step traces); it computes
//! nothing physical itself.
//!
//! **Assumptions.** CSV files have one header row, comma separated; cells are trimmed.
//! Numeric cells parse as `f64`; an empty cell, `NaN` or `inf` is a gap in the trace, any
//! other non-number is an error naming file, line and column. Values are drawn in the
//! units of the file times `x_scale`/`y_scale`; the unit belongs in the axis label
//! (the project's columns carry unit suffixes such as `_n`, `_mps`).
//!
//! **Conventions.**
//! - Relative paths in a spec resolve against the spec file's folder (or the working
//!   directory with `relative_to = "cwd"`); `--output-dir` replaces the output's folder.
//! - Series get colours from [`PALETTE`] in order, per panel; `group_by` makes one series
//!   per distinct value in order of first appearance.
//! - `style = "step"` holds each value until the next sample (step after).
//! - Text uses the bundled DejaVu Sans through plotters' `ab_glyph` feature, so no system
//!   font library is needed; the SVG names the generic `sans-serif` family.
//! - Outputs are written atomically (temporary file, then rename).
//!
//! - Axes are linear or base-10 log ([`AxisKind`]); a log axis refuses non-positive data
//!   with the file, line, panel and series. Labels are `quantity [unit]`, the unit
//!   typeset by [`format_unit`] (`N^2/Hz` → `N²/Hz`).
//! - [`check_figure`] lays the figure out with the same routine and font metrics and
//!   reports text outside the canvas and axes without label or unit (`figures check`).
//!
//! **Not covered.** Secondary y axes, error bars, dashed lines, decimation of very long
//! series (an SVG of 10⁶ points is large but correct).
//!
//! ## Example
//! ```
//! use adhesion_figures::FigureSpec;
//! let spec = FigureSpec::from_toml_str(r#"
//!     output = "creep"
//!     [[panel]]
//!     x_label = "creepage [-]"
//!     [[panel.series]]
//!     file = "creep.csv"
//!     x = "creepage"
//!     y = "force_coefficient"
//!     group_by = "condition"
//! "#)?;
//! assert_eq!(spec.width_px, 1000);
//! // Then: load_figure_data(&spec, base_dir) and render_to_memory(&spec, &data),
//! // or render_spec_file(path, output_dir) for all of it.
//! # Ok::<(), adhesion_figures::FigureError>(())
//! ```
//!
//! ## Layout
//! [`spec`] (the TOML schema and its validation) → [`data`] (CSV reading, filtering,
//! grouping, ranges) → [`render`] (axis plans, drawing into memory, atomic writes);
//! [`ticks`] and [`units`] format tick and axis labels; [`check`] is the layout check.
//! `main.rs` is the thin `figures` binary.
//!
//! ## References
//! - plotters 0.3.7 documentation, <https://docs.rs/plotters/0.3.7>.
//! - DejaVu fonts 2.37, <https://dejavu-fonts.github.io/> (Bitstream Vera licence, see
//!   `assets/LICENSE-DejaVu.txt`).
//! - The seed paper, `reference/seed-paper.txt`, for the figures this tool reproduces.

pub mod check;
pub mod data;
pub mod error;
pub mod render;
pub mod spec;
pub mod ticks;
pub mod units;

pub use check::{Finding, TextBox, check_figure, check_labels, check_spec_file, layout_text};
pub use data::{CsvTable, FigureData, PALETTE, PanelData, SeriesData, load_figure_data};
pub use error::{FigureError, Result};
pub use render::{
    AxisPlan, OutputPaths, RenderedFigure, plan_axes, plan_axis, render_figure, render_spec_file,
    render_to_memory,
};
pub use spec::{
    AxisKind, FigureSpec, FilterValue, LegendPosition, PanelSpec, PathBase, QuickSpec, RowFilter,
    SeriesSpec, SeriesStyle,
};
pub use ticks::{AxisFormat, LogTicks, format_log_tick, log_ticks};
pub use units::{axis_label, format_unit};
