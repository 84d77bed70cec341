//! Reading CSV input: named numeric columns, row by row (streaming) or all at once, with
//! errors that name the file, the line and the column. A `.parquet` path is read by the
//! Parquet backend (`super::parquet`) behind the same methods.
//!
//! Rules (the file-format contract in `docs/file-formats.md`): comma separated, one header
//! row, `time_s` first for time series; a UTF-8 byte-order mark is ignored; cells are
//! parsed as f64 (`nan`/`inf` are accepted by the parser and then refused or handled by the
//! caller's policy); a row with the wrong number of cells is an error naming its line; a
//! line longer than [`MAX_LINE_BYTES`] is refused (a binary file or a file without line
//! breaks would otherwise be buffered whole).

use crate::bail;
use crate::error::{Error, Result, ResultExt as _};
use std::fs::File;
use std::io::{self, BufReader, Read};

/// The longest line accepted, in bytes (1 MiB). The widest file of the toolkit (the
/// simulate CSV, 67 columns) has lines of about 1.5 kB.
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// A reader that fails with [`io::ErrorKind::InvalidData`] once a line exceeds
/// [`MAX_LINE_BYTES`], so that memory stays bounded whatever the input. One `memchr`-like
/// scan per chunk read; no allocation.
struct LineLimit<R> {
    inner: R,
    /// Bytes since the last line break.
    run: usize,
    /// 1-based number of the current line.
    line: u64,
    /// The previous chunk ended in a carriage return.
    cr_pending: bool,
}

impl<R> LineLimit<R> {
    fn lone_cr(&self) -> io::Error {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!(
                "near line {}: a carriage return without a line feed (old Mac line endings?); use LF or CRLF line ends",
                self.line
            ),
        )
    }
}

impl<R: Read> Read for LineLimit<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        let chunk = &buf[..n];
        // A carriage return not followed by a line feed (classic Mac line endings) would
        // be read as a line end that line numbers do not count: refused.
        if chunk.contains(&b'\r') {
            let lone = chunk
                .iter()
                .enumerate()
                .any(|(i, &b)| b == b'\r' && chunk.get(i + 1).is_some_and(|&c| c != b'\n'));
            if lone || (self.cr_pending && chunk.first() != Some(&b'\n')) {
                return Err(self.lone_cr());
            }
            self.cr_pending = chunk.last() == Some(&b'\r');
        } else if std::mem::take(&mut self.cr_pending) && n > 0 && chunk[0] != b'\n' {
            return Err(self.lone_cr());
        }
        // Counting is vectorised by the compiler; the last break is near the chunk's end.
        let breaks = chunk.iter().filter(|&&b| b == b'\n').count();
        // Lines inside one chunk are shorter than the chunk (the CSV reader's buffer, a few
        // KiB); the first segment continues the line of the previous chunk.
        if let Some(first) = chunk.iter().position(|&b| b == b'\n') {
            self.run += first;
        }
        match chunk.iter().rposition(|&b| b == b'\n') {
            Some(_) if self.run > MAX_LINE_BYTES => {}
            Some(i) => {
                self.run = n - i - 1;
                self.line += breaks as u64;
            }
            None => self.run += n,
        }
        if self.run > MAX_LINE_BYTES {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!(
                    "line {} is longer than {MAX_LINE_BYTES} bytes: not a CSV file of this toolkit (binary data, or no line breaks?)",
                    self.line
                ),
            ));
        }
        Ok(n)
    }
}

/// Where CSV comes from: a file, or standard input for `-`. Standard input that is a
/// terminal is refused (a command waiting silently for typed CSV looks hung).
///
/// # Errors
/// The file cannot be opened; `-` while standard input is a terminal.
pub fn open_source(path: &str) -> Result<(Box<dyn Read>, String)> {
    use std::io::IsTerminal as _;
    if path == "-" {
        refuse_terminal(io::stdin().is_terminal())?;
        Ok((Box::new(io::stdin().lock()), "standard input".to_string()))
    } else {
        let f = File::open(path).with_context(|| format!("cannot open {path}"))?;
        Ok((
            Box::new(BufReader::with_capacity(1 << 16, f)),
            path.to_string(),
        ))
    }
}

/// The refusal of [`open_source`] for a terminal on standard input.
fn refuse_terminal(is_terminal: bool) -> Result<()> {
    if is_terminal {
        bail!(
            "no --input given and standard input is a terminal: give --input FILE, or pipe a CSV into the command (… | adhesion-cli estimate)"
        );
    }
    Ok(())
}

/// A streaming reader of selected numeric columns: of a CSV file or stream, or of a
/// Parquet file (a `.parquet` path, cargo feature `parquet`) behind the same methods.
pub struct ColumnReader {
    backend: Backend,
    name: String,
    headers: Vec<String>,
    indices: Vec<usize>,
    empty_as_nan: bool,
}

/// Where the rows come from.
enum Backend {
    Csv {
        reader: csv::Reader<Box<dyn Read>>,
        record: csv::StringRecord,
    },
    /// A null is an empty cell; rows are numbered from 1 (the first data row).
    #[cfg(feature = "parquet")]
    Parquet(Box<super::parquet::ParquetRows>),
}

/// A row's place in its source for messages: `line N` of a CSV, `row N` of a Parquet file
/// ([`ColumnReader::place`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Place {
    word: &'static str,
    number: u64,
}

impl std::fmt::Display for Place {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}", self.word, self.number)
    }
}

impl ColumnReader {
    /// Reads an empty cell as NaN (a gap the caller's policy handles) instead of refusing it.
    pub fn set_empty_as_nan(&mut self, yes: bool) {
        self.empty_as_nan = yes;
    }

    /// Index (into the file's columns) of a column, if present.
    pub fn position(&self, name: &str) -> Option<usize> {
        self.headers.iter().position(|h| h == name)
    }

    /// Opens `path` (or `-`) and resolves `wanted` column names; a missing column is an
    /// error listing the columns that exist.
    ///
    /// A path ending in `.parquet` (any case) is read as Parquet (`docs/file-formats.md`):
    /// the same column names; a wanted column that is not numeric is refused here, naming
    /// its type; the numbers [`ColumnReader::next_row`] returns are data rows counted from
    /// 1 (messages say "row N"). Standard input is always CSV.
    pub fn open(path: &str, wanted: &[&str]) -> Result<Self> {
        if path != "-" && super::is_parquet_path(path) {
            return Self::open_parquet(path, wanted);
        }
        let (src, name) = open_source(path)?;
        Self::from_reader(src, name, wanted)
    }

    #[cfg(feature = "parquet")]
    fn open_parquet(path: &str, wanted: &[&str]) -> Result<Self> {
        let rows = super::parquet::ParquetRows::open(path)?;
        let name = path.to_string();
        let headers = rows.headers().to_vec();
        let indices = resolve(&name, &headers, wanted)?;
        for &i in &indices {
            rows.check_numeric(i)?;
        }
        Ok(Self {
            backend: Backend::Parquet(Box::new(rows)),
            name,
            headers,
            indices,
            empty_as_nan: false,
        })
    }

    #[cfg(not(feature = "parquet"))]
    fn open_parquet(path: &str, _wanted: &[&str]) -> Result<Self> {
        Err(super::no_parquet(path))
    }

    /// The place of row `number` (as returned by [`ColumnReader::next_row`]) for a
    /// message: `line N` of a CSV, `row N` of a Parquet file.
    pub fn place(&self, number: u64) -> Place {
        Place {
            word: self.row_word(),
            number,
        }
    }

    /// How a row is named in messages: `line` (CSV) or `row` (Parquet).
    pub fn row_word(&self) -> &'static str {
        match self.backend {
            Backend::Csv { .. } => "line",
            #[cfg(feature = "parquet")]
            Backend::Parquet(_) => "row",
        }
    }

    /// As [`ColumnReader::open`], from any reader.
    pub fn from_reader(src: Box<dyn Read>, name: String, wanted: &[&str]) -> Result<Self> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            // Row lengths are checked in `next_row` (so that a blank CRLF line, read as one
            // empty cell, is skipped like a blank LF line).
            .flexible(true)
            .trim(csv::Trim::All)
            // Only LF ends a row: with the default (CR, LF or CRLF) the reader reports
            // every row after a CRLF one line early. The CR of CRLF is trimmed with the
            // cell; a lone CR is refused by LineLimit.
            .terminator(csv::Terminator::Any(b'\n'))
            .from_reader(Box::new(LineLimit {
                inner: src,
                run: 0,
                line: 1,
                cr_pending: false,
            }) as Box<dyn Read>);
        let headers: Vec<String> = reader
            .headers()
            .map_err(|e| csv_error(&name, e))
            .with_context(|| format!("{name}: cannot read the header row"))?
            .iter()
            .enumerate()
            .map(|(i, h)| {
                if i == 0 {
                    h.trim_start_matches('\u{feff}').to_string()
                } else {
                    h.to_string()
                }
            })
            .collect();
        if headers.is_empty() || (headers.len() == 1 && headers[0].is_empty()) {
            bail!("{name}: empty file (no header row)");
        }
        if headers.len() == 1 {
            for (d, what) in [
                (';', "semicolon"),
                ('\t', "tab"),
                ('|', "'|'"),
                (' ', "space"),
            ] {
                if headers[0].contains(d) {
                    bail!(
                        "{name}: the header has one column containing {what}s — the file must be comma separated"
                    );
                }
            }
        }
        for (i, h) in headers.iter().enumerate() {
            if headers[..i].contains(h) {
                bail!("{name}: column '{h}' appears twice in the header");
            }
        }
        let indices = resolve(&name, &headers, wanted)?;
        Ok(Self {
            backend: Backend::Csv {
                reader,
                record: csv::StringRecord::new(),
            },
            name,
            headers,
            indices,
            empty_as_nan: false,
        })
    }

    /// All column names of the file.
    pub fn headers(&self) -> &[String] {
        &self.headers
    }

    /// The source's name for messages.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Reads the next row into `out` (one value per wanted column). Returns the 1-based
    /// line number of the row, or `None` at the end. Does not allocate per row.
    pub fn next_row(&mut self, out: &mut [f64]) -> Result<Option<u64>> {
        let (reader, record) = match &mut self.backend {
            Backend::Csv { reader, record } => (reader, record),
            #[cfg(feature = "parquet")]
            Backend::Parquet(rows) => {
                let Some(row) = rows.advance()? else {
                    return Ok(None);
                };
                for (slot, &i) in out.iter_mut().zip(&self.indices) {
                    *slot = match rows.number(i)? {
                        Some(v) => v,
                        None if self.empty_as_nan => f64::NAN,
                        None => bail!(
                            "{}: row {row}, column '{}': a null (an empty cell) is not a number",
                            self.name,
                            self.headers[i]
                        ),
                    };
                }
                return Ok(Some(row));
            }
        };
        let line = loop {
            let more = reader
                .read_record(record)
                .map_err(|e| csv_error(&self.name, e))?;
            if !more {
                return Ok(None);
            }
            let line = record.position().map_or(0, |p| p.line());
            let len = record.len();
            if len == self.headers.len() {
                break line;
            }
            if len == 1 && record[0].is_empty() {
                continue; // a blank line (CRLF: its CR was trimmed)
            }
            bail!(
                "{}: line {line} has {len} cells, the header has {} (a truncated or malformed row)",
                self.name,
                self.headers.len()
            );
        };
        for (slot, &i) in out.iter_mut().zip(&self.indices) {
            let cell = &record[i];
            if self.empty_as_nan && cell.is_empty() {
                *slot = f64::NAN;
                continue;
            }
            *slot = cell.parse::<f64>().map_err(|_| {
                crate::invalid!(
                    "{}: line {line}, column '{}': '{cell}' is not a number",
                    self.name,
                    self.headers[i]
                )
            })?;
        }
        Ok(Some(line))
    }

    /// Parses the current row's cells at file-column indices `idx` into `out` (e.g. optional
    /// columns found with [`ColumnReader::position`]); errors name the line and column.
    /// An empty cell (a null in Parquet) is refused, whatever `set_empty_as_nan` says.
    pub fn numbers_at(&self, idx: &[usize], out: &mut [f64]) -> Result<()> {
        let record = match &self.backend {
            Backend::Csv { record, .. } => record,
            #[cfg(feature = "parquet")]
            Backend::Parquet(rows) => {
                for (slot, &i) in out.iter_mut().zip(idx) {
                    *slot = match rows.number(i)? {
                        Some(v) => v,
                        None => bail!(
                            "{}: row {}, column '{}': a null (an empty cell) is not a number",
                            self.name,
                            rows.row(),
                            self.headers.get(i).map_or("?", String::as_str)
                        ),
                    };
                }
                return Ok(());
            }
        };
        let line = record.position().map_or(0, |p| p.line());
        for (slot, &i) in out.iter_mut().zip(idx) {
            let t = record.get(i).unwrap_or("");
            *slot = t.parse().map_err(|_| {
                crate::invalid!(
                    "{}: line {line}, column '{}': '{t}' is not a number",
                    self.name,
                    self.headers[i]
                )
            })?;
        }
        Ok(())
    }

    /// The raw text of a column in the current row (e.g. a condition label). For Parquet:
    /// a text value, a number as the CSV writer prints it, `""` for a null.
    pub fn text(&self, column: usize) -> &str {
        match &self.backend {
            Backend::Csv { record, .. } => record.get(column).unwrap_or(""),
            #[cfg(feature = "parquet")]
            Backend::Parquet(rows) => rows.text(column),
        }
    }
}

/// The file-column index of each wanted name; a missing one is refused, listing the
/// columns present.
fn resolve(name: &str, headers: &[String], wanted: &[&str]) -> Result<Vec<usize>> {
    let mut indices = Vec::with_capacity(wanted.len());
    for w in wanted {
        match headers.iter().position(|h| h == w) {
            Some(i) => indices.push(i),
            None => bail!(
                "{name}: missing column '{w}' (columns present: {})",
                headers.join(", ")
            ),
        }
    }
    Ok(indices)
}

/// A CSV error as a message naming the source and the line (an I/O error keeps its kind,
/// so that a broken pipe is still recognised).
fn csv_error(name: &str, e: csv::Error) -> Error {
    let line = e.position().map(csv::Position::line);
    match (e.kind(), line) {
        (
            csv::ErrorKind::UnequalLengths {
                expected_len, len, ..
            },
            Some(line),
        ) => crate::invalid!(
            "{name}: line {line} has {len} cells, the header has {expected_len} (a truncated or malformed row)"
        ),
        (csv::ErrorKind::Io(_), _) => match e.into_kind() {
            csv::ErrorKind::Io(io) => Error::from(io).context(format!("{name}: cannot read")),
            _ => crate::invalid!("{name}: cannot read"),
        },
        (_, Some(line)) => crate::invalid!("{name}: line {line}: {e}"),
        (_, None) => crate::invalid!("{name}: {e}"),
    }
}

/// Whole columns read into memory.
#[derive(Debug, Clone)]
pub struct Columns {
    /// The column names asked for.
    pub names: Vec<String>,
    /// One vector per name.
    pub data: Vec<Vec<f64>>,
    /// The line number of each row.
    pub lines: Vec<u64>,
}

impl Columns {
    /// Reads `wanted` columns of `path` entirely.
    pub fn read(path: &str, wanted: &[&str]) -> Result<Self> {
        let mut r = ColumnReader::open(path, wanted)?;
        let mut data = vec![Vec::new(); wanted.len()];
        let mut lines = Vec::new();
        let mut row = vec![0.0; wanted.len()];
        while let Some(line) = r.next_row(&mut row)? {
            for (col, v) in data.iter_mut().zip(&row) {
                col.push(*v);
            }
            lines.push(line);
        }
        if lines.is_empty() {
            bail!("{}: no data rows after the header", r.name());
        }
        Ok(Self {
            names: wanted.iter().map(|s| s.to_string()).collect(),
            data,
            lines,
        })
    }

    /// The column of that name.
    pub fn get(&self, name: &str) -> &[f64] {
        let i = self.names.iter().position(|n| n == name).unwrap_or(0);
        &self.data[i]
    }
}

/// Reads a track profile CSV (`distance_m`, `alignment_m`, uniform spacing); an invalid
/// profile's error is put after `context` and the path ("in irregularity file x.csv").
pub fn read_track_profile(path: &str, context: &str) -> Result<vehicle_dynamics::TrackProfile> {
    let cols = Columns::read(path, &["distance_m", "alignment_m"])?;
    vehicle_dynamics::TrackProfile::from_samples(cols.get("distance_m"), cols.get("alignment_m"))
        .with_context(|| format!("{context} {path}"))
}

/// Reads a track geometry CSV (`distance_m, curvature_1pm, cant_rad`; docs/file-formats.md)
/// into a checked [`vehicle_dynamics::TrackGeometry`]; errors name the file.
pub fn read_track_geometry(path: &str) -> Result<vehicle_dynamics::TrackGeometry> {
    let cols = Columns::read(path, &["distance_m", "curvature_1pm", "cant_rad"])?;
    vehicle_dynamics::TrackGeometry::from_samples(
        cols.get("distance_m"),
        cols.get("curvature_1pm"),
        cols.get("cant_rad"),
    )
    .with_context(|| format!("in track geometry file {path}"))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod terminal_tests {
    /// A terminal on standard input is refused with a message saying what to do; a pipe
    /// or a file is read (the command line's "waits silently", issue #17).
    #[test]
    fn a_terminal_on_standard_input_is_refused() {
        let e = super::refuse_terminal(true).unwrap_err().to_string();
        assert!(
            e.contains("no --input given and standard input is a terminal: give --input FILE"),
            "{e}"
        );
        assert!(super::refuse_terminal(false).is_ok());
    }
}
