//! The one error type of the figure tool.

use std::path::PathBuf;

/// Everything that can go wrong between a figure spec and the files on disk.
///
/// Every variant names the file (and, where there is one, the line and column) and the
/// bad value, so the message alone tells a user what to fix.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FigureError {
    /// The spec file could not be read.
    #[error("cannot read figure spec {path}: {source}")]
    ReadSpec {
        /// The spec file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The spec is not valid TOML or does not match the schema (unknown key, missing
    /// field, wrong type). The TOML error names the key and its line and column.
    #[error("invalid figure spec {path}: {source}")]
    ParseSpec {
        /// The spec file (`<string>` when parsed from text).
        path: PathBuf,
        /// The parser's error, with line, column and key.
        source: Box<toml::de::Error>,
    },
    /// The spec has no `[[panel]]`.
    #[error("the figure spec has no [[panel]]; at least one is needed")]
    NoPanels,
    /// A panel has no `[[panel.series]]`.
    #[error("panel {panel} has no [[panel.series]]; at least one is needed")]
    EmptyPanel {
        /// 1-based panel number.
        panel: usize,
    },
    /// The image size is outside what the tool accepts.
    #[error(
        "image size {width_px} x {height_px} px is outside the accepted range {min_px}..={max_px} px per side"
    )]
    ImageSize {
        /// Requested width.
        width_px: u32,
        /// Requested height.
        height_px: u32,
        /// Smallest accepted side.
        min_px: u32,
        /// Largest accepted side.
        max_px: u32,
    },
    /// An axis range is not finite or not increasing.
    #[error("{location}: range [{min}, {max}] must be finite with min < max")]
    BadRange {
        /// Where in the spec (`panel 1, x_range`).
        location: String,
        /// Given lower end.
        min: f64,
        /// Given upper end.
        max: f64,
    },
    /// A scale factor is zero or not finite.
    #[error("{location}: scale {value} must be finite and non-zero")]
    BadScale {
        /// Where in the spec.
        location: String,
        /// The given factor.
        value: f64,
    },
    /// `categories` given together with a `y_scale` other than 1.
    #[error("{location}: y_scale cannot be used with categories (categories map to 0, 1, 2, ...)")]
    ScaleWithCategories {
        /// Where in the spec.
        location: String,
    },
    /// `categories` is empty or repeats a name.
    #[error("{location}: categories must be non-empty and distinct, got {categories:?}")]
    BadCategories {
        /// Where in the spec.
        location: String,
        /// The given list.
        categories: Vec<String>,
    },
    /// An axis label or unit is inconsistent (unit without quantity, unit given twice).
    #[error("{location}: {reason}")]
    BadLabel {
        /// Where in the spec (`panel 2, y_unit`).
        location: String,
        /// What is wrong and what to do.
        reason: String,
    },
    /// A categorical y axis (series `categories` or panel `y_categories`) with `y_axis = "log"`.
    #[error(
        "panel {panel}: a categorical y axis cannot be logarithmic (remove y_axis = \"log\" or the categories)"
    )]
    LogWithCategories {
        /// 1-based panel number.
        panel: usize,
    },
    /// A value that would be drawn on a log axis is zero or negative.
    #[error(
        "{path}, line {line}: {location}: {axis} = {value} is not positive and cannot be drawn on the \
         panel's log {axis} axis; narrow x_range to where the data are positive, or use a linear axis"
    )]
    NonPositiveOnLog {
        /// The CSV file.
        path: PathBuf,
        /// 1-based line in the file.
        line: u64,
        /// Which series (`panel 1, series 2 (dry)`).
        location: String,
        /// `x` or `y`.
        axis: &'static str,
        /// The value after scaling.
        value: f64,
    },
    /// A colour is not `#rrggbb`.
    #[error("{location}: colour `{value}` is not of the form \"#rrggbb\"")]
    BadColor {
        /// Where in the spec.
        location: String,
        /// The given text.
        value: String,
    },
    /// The output path has no file name (`""`, `"/"`, `".."`).
    #[error("output path `{path}` has no file name")]
    BadOutput {
        /// The given output.
        path: PathBuf,
    },
    /// A CSV file could not be opened.
    #[error("cannot open CSV file {path}: {source}")]
    OpenCsv {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A CSV file is malformed (ragged rows, bad UTF-8, ...); the CSV error gives the line.
    #[error("malformed CSV file {path}: {source}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// The reader's error with its position.
        source: csv::Error,
    },
    /// A column named in the spec is not in the CSV header.
    #[error("{path}: no column `{column}`; the columns are: {}", available.join(", "))]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The requested column.
        column: String,
        /// The columns that the header has.
        available: Vec<String>,
    },
    /// A cell that must be a number is not.
    #[error("{path}, line {line}, column `{column}`: `{value}` is not a number")]
    NonNumeric {
        /// The file.
        path: PathBuf,
        /// 1-based line in the file (the header is line 1).
        line: u64,
        /// The column.
        column: String,
        /// The cell text.
        value: String,
    },
    /// A cell of a categorical column is not one of the listed categories.
    #[error(
        "{path}, line {line}, column `{column}`: `{value}` is not one of the categories {categories:?}"
    )]
    UnknownCategory {
        /// The file.
        path: PathBuf,
        /// 1-based line in the file.
        line: u64,
        /// The column.
        column: String,
        /// The cell text.
        value: String,
        /// The accepted categories.
        categories: Vec<String>,
    },
    /// A series selects no finite point (no rows match the filter, or every cell is empty or NaN).
    #[error("{path}: {location} selects no finite (x, y) point{filter}")]
    EmptySelection {
        /// The file.
        path: PathBuf,
        /// Which series (`panel 1, series 2 (dry)`).
        location: String,
        /// The row filter in words, or empty.
        filter: String,
    },
    /// The bundled font could not be loaded (a broken build).
    #[error("the bundled font could not be registered with plotters")]
    Font,
    /// plotters reported an error while drawing.
    #[error("drawing the {format} figure failed: {message}")]
    Draw {
        /// `svg` or `png`.
        format: &'static str,
        /// plotters' message.
        message: String,
    },
    /// plotters panicked while drawing (a bug in this tool or in plotters); turned into an
    /// error so that no input makes the tool crash.
    #[error("drawing the {format} figure failed inside plotters: {message}")]
    DrawPanicked {
        /// `svg` or `png`.
        format: &'static str,
        /// The panic message.
        message: String,
    },
    /// PNG encoding failed.
    #[error("encoding the PNG failed: {0}")]
    PngEncode(#[from] png::EncodingError),
    /// A folder for the outputs could not be created.
    #[error("cannot create folder {path}: {source}")]
    CreateDir {
        /// The folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// An output file could not be written.
    #[error("cannot write {path}: {source}")]
    WriteOutput {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// Result alias of the crate.
pub type Result<T, E = FigureError> = std::result::Result<T, E>;
