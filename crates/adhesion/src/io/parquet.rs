//! Parquet input and output (cargo feature `parquet`, on by default), behind the CSV
//! interfaces: [`ParquetRows`] is the backend of [`super::ColumnReader`] for a `.parquet`
//! path, and [`ParquetSink`] is a [`Write`] that takes the CSV text the commands produce
//! (a header line, then rows) and writes it as Parquet. The CSV schema
//! ([`crate::schema`]) stays the one definition of the columns: same names, same units.
//!
//! Reading: the low-level column API of the `parquet` crate (no Arrow), `BATCH_ROWS` rows
//! at a time from each column, so memory stays bounded by a batch and a page whatever the
//! file's row groups; DOUBLE, FLOAT and INT32/INT64 integer columns are numbers (as f64),
//! BYTE_ARRAY strings are text, a null is an empty cell (a gap, NaN, where the caller reads
//! empty cells as gaps). Other types (timestamps, dates, decimals, booleans, lists) are
//! listed in the header but refused, with their type named, by whoever asks for them.
//! Uncompressed and Snappy files are read (pyarrow's and pandas' default is Snappy); other
//! codecs are refused at open, naming the column and the codec.
//!
//! Writing: every numeric column is an optional DOUBLE (PLAIN encoding: the values round-trip
//! bit for bit), every text column ([`crate::schema::is_text_column`]) an optional UTF-8
//! BYTE_ARRAY (dictionary encoded); an empty CSV cell becomes a null, `NaN` stays a NaN
//! value. Snappy compression. A row group holds about 2^20 values (`group_rows`): 8 MiB
//! of doubles whatever the width, so the writer's memory is bounded like the CSV writer's
//! (about 15 600 rows for the 67 columns of `simulate`, 65 536 rows for narrow files). The
//! footer is written by [`ParquetSink::finish`]; the destination is an [`super::Output`],
//! whose temporary file and rename make sure that no half-written Parquet file is left
//! under the target's name.

use crate::bail;
use crate::error::{Error, Result, ResultExt as _};
use parquet::basic::{Compression, ConvertedType, Encoding, LogicalType, Repetition, Type};
use parquet::column::reader::{ColumnReader as PqColumnReader, ColumnReaderImpl};
use parquet::data_type::{ByteArray, ByteArrayType, DataType, DoubleType, FloatType};
use parquet::data_type::{Int32Type, Int64Type};
use parquet::file::metadata::ParquetMetaData;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::{ColumnDescriptor, ColumnPath, Type as SchemaType};
use std::cell::{OnceCell, RefCell};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::fs::File;
use std::io::{self, Read, Seek, SeekFrom, Write};
use std::sync::Arc;

/// Rows decoded at a time from each column (the reader's memory: this many values per
/// column, plus one page per column being read).
pub(crate) const BATCH_ROWS: usize = 4096;

/// How a file column is read.
#[derive(Debug, Clone, PartialEq)]
enum Kind {
    F64,
    F32,
    I32 {
        unsigned: bool,
    },
    I64 {
        unsigned: bool,
    },
    Text,
    /// Not decoded; the description names the type for the refusal.
    Unsupported(String),
}

impl Kind {
    fn of(c: &ColumnDescriptor) -> Self {
        let physical = c.physical_type();
        let logical = c.logical_type_ref();
        let converted = c.converted_type();
        if c.max_rep_level() > 0 {
            return Self::Unsupported(format!("a repeated (list) {physical}"));
        }
        let described = || Self::Unsupported(describe_type(physical, logical, converted));
        match physical {
            Type::DOUBLE => Self::F64,
            Type::FLOAT => Self::F32,
            Type::INT32 | Type::INT64 => {
                let unsigned = match (logical, converted) {
                    (Some(LogicalType::Integer(t)), _) => !t.is_signed,
                    (Some(_), _) => return described(),
                    (
                        None,
                        ConvertedType::UINT_8
                        | ConvertedType::UINT_16
                        | ConvertedType::UINT_32
                        | ConvertedType::UINT_64,
                    ) => true,
                    (
                        None,
                        ConvertedType::NONE
                        | ConvertedType::INT_8
                        | ConvertedType::INT_16
                        | ConvertedType::INT_32
                        | ConvertedType::INT_64,
                    ) => false,
                    (None, _) => return described(),
                };
                if physical == Type::INT32 {
                    Self::I32 { unsigned }
                } else {
                    Self::I64 { unsigned }
                }
            }
            Type::BYTE_ARRAY => match (logical, converted) {
                (
                    None | Some(LogicalType::String | LogicalType::Enum | LogicalType::Json),
                    ConvertedType::NONE
                    | ConvertedType::UTF8
                    | ConvertedType::ENUM
                    | ConvertedType::JSON,
                ) => Self::Text,
                _ => described(),
            },
            _ => described(),
        }
    }

    fn numeric(&self) -> bool {
        matches!(
            self,
            Self::F64 | Self::F32 | Self::I32 { .. } | Self::I64 { .. }
        )
    }
}

/// A column type in words, for messages: `INT64 timestamp (NANOS)`, `BOOLEAN`, …
fn describe_type(
    physical: Type,
    logical: Option<&LogicalType>,
    converted: ConvertedType,
) -> String {
    let what = match logical {
        Some(LogicalType::Timestamp(t)) => format!(" timestamp ({})", unit_name(&t.unit)),
        Some(LogicalType::Date) => " date".to_string(),
        Some(LogicalType::Time(t)) => format!(" time of day ({})", unit_name(&t.unit)),
        Some(LogicalType::Decimal(d)) => format!(" decimal({}, {})", d.precision, d.scale),
        Some(LogicalType::Float16) => " float16".to_string(),
        Some(other) => format!(" {other:?}"),
        None if converted != ConvertedType::NONE => format!(" {converted}"),
        None if physical == Type::INT96 => " (a legacy timestamp)".to_string(),
        None => String::new(),
    };
    format!("{physical}{what}")
}

fn unit_name(u: &parquet::basic::TimeUnit) -> &'static str {
    match u {
        parquet::basic::TimeUnit::MILLIS => "ms",
        parquet::basic::TimeUnit::MICROS => "µs",
        parquet::basic::TimeUnit::NANOS => "ns",
    }
}

/// The type of a column in words (`DOUBLE`, `BYTE_ARRAY text`, `INT64 timestamp (…)`).
fn kind_words(kind: &Kind) -> String {
    match kind {
        Kind::F64 => "DOUBLE".into(),
        Kind::F32 => "FLOAT".into(),
        Kind::I32 { unsigned } => format!("INT32{}", if *unsigned { " unsigned" } else { "" }),
        Kind::I64 { unsigned } => format!("INT64{}", if *unsigned { " unsigned" } else { "" }),
        Kind::Text => "BYTE_ARRAY text".into(),
        Kind::Unsupported(d) => d.clone(),
    }
}

/// The typed reader of one column chunk, with its value buffer (non-null values only).
enum Decoder {
    F64(ColumnReaderImpl<DoubleType>, Vec<f64>),
    F32(ColumnReaderImpl<FloatType>, Vec<f32>),
    I32(ColumnReaderImpl<Int32Type>, Vec<i32>),
    I64(ColumnReaderImpl<Int64Type>, Vec<i64>),
    Text(ColumnReaderImpl<ByteArrayType>, Vec<ByteArray>),
}

/// Reads up to `n` records of a flat column: the non-null values into `values` (cleared
/// first) and, for an optional column, the definition levels into `def`.
fn read_batch<T: DataType>(
    r: &mut ColumnReaderImpl<T>,
    n: usize,
    def: &mut Vec<i16>,
    values: &mut Vec<T::T>,
) -> parquet::errors::Result<usize> {
    def.clear();
    values.clear();
    let (records, _, _) = r.read_records(n, Some(def), None, values)?;
    Ok(records)
}

/// One file column: how it is read and the current batch.
struct Column {
    kind: Kind,
    max_def: i16,
    decoder: Option<Decoder>,
    def: Vec<i16>,
    /// Per row of the batch: the value (NaN for a null) of a numeric column.
    numbers: Vec<f64>,
    /// Per row of the batch: the index into the text values, or `usize::MAX` for a null.
    text_at: Vec<usize>,
    /// Per row of the batch: present (not null).
    present: Vec<bool>,
}

/// The Parquet backend of [`super::ColumnReader`]: rows of a file, one batch of
/// [`BATCH_ROWS`] decoded at a time.
pub(crate) struct ParquetRows {
    name: String,
    file: SerializedFileReader<File>,
    headers: Vec<String>,
    columns: Vec<Column>,
    /// The next row group to open.
    next_group: usize,
    /// Rows of the open row group not yet decoded.
    group_left: usize,
    /// Rows in the current batch, and the current row's index in it (`batch_pos - 1`).
    batch_len: usize,
    batch_pos: usize,
    /// 1-based number of the current data row.
    row: u64,
    /// A batch failed to decode.
    failed: bool,
    /// The text of numeric cells of the current row, formatted when first asked for.
    text_cache: Vec<OnceCell<String>>,
    /// Strings of earlier rows, reused by the cache.
    spare: RefCell<Vec<String>>,
}

impl std::fmt::Debug for ParquetRows {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParquetRows")
            .field("name", &self.name)
            .field("row", &self.row)
            .finish_non_exhaustive()
    }
}

const MAGIC: &[u8; 4] = b"PAR1";

thread_local! {
    /// Set while this thread runs the `parquet` crate's decoder under [`guarded`].
    static DECODING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// True while this thread is inside the Parquet decoder, whose panics on damaged data the
/// reader catches and turns into errors naming the file: a binary's panic hook can stay
/// quiet then (`adhesion-cli` does), the error says what happened.
pub fn decoding_parquet() -> bool {
    DECODING.with(std::cell::Cell::get)
}

/// Runs `f` (a call into the `parquet` crate's decoder, which asserts on some damaged
/// data instead of returning an error), turning a panic into an error: `what` says what
/// was being read.
fn guarded<T>(what: impl FnOnce() -> String, f: impl FnOnce() -> Result<T>) -> Result<T> {
    let was = DECODING.with(|d| d.replace(true));
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    DECODING.with(|d| d.set(was));
    match outcome {
        Ok(r) => r,
        Err(payload) => {
            let detail = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            bail!(
                "{}: damaged data, the Parquet decoder failed ({detail}); the file is corrupt",
                what()
            )
        }
    }
}

/// Checks the magic bytes at both ends, so that a file that is not Parquet, or one cut off
/// (still being written, or truncated), gets a message that says so.
fn check_magic(f: &mut File, name: &str) -> Result<()> {
    let meta = f
        .metadata()
        .with_context(|| format!("cannot read {name}"))?;
    if meta.is_dir() {
        bail!(
            "{name}: a folder, not a Parquet file (a partitioned dataset?): give one of its .parquet files"
        );
    }
    let len = meta.len();
    if len < 12 {
        bail!(
            "{name}: {len} bytes, too short to be a Parquet file (empty, or cut off while being written?)"
        );
    }
    let mut head = [0u8; 4];
    let mut tail = [0u8; 4];
    f.read_exact(&mut head)
        .and_then(|()| f.seek(SeekFrom::End(-4)))
        .and_then(|_| f.read_exact(&mut tail))
        .and_then(|()| f.seek(SeekFrom::Start(0)).map(|_| ()))
        .with_context(|| format!("cannot read {name}"))?;
    if &head != MAGIC {
        let text = head.iter().all(|b| b.is_ascii_graphic() || *b == b' ');
        bail!(
            "{name}: not a Parquet file (it does not start with PAR1){}",
            if text {
                "; it looks like text — a CSV file must not be named .parquet"
            } else {
                ""
            }
        );
    }
    if &tail == b"PARE" {
        bail!("{name}: an encrypted Parquet file, which this toolkit does not read");
    }
    if &tail != MAGIC {
        bail!(
            "{name}: the Parquet footer is missing (the file does not end with PAR1): cut off, or still being written"
        );
    }
    Ok(())
}

/// Refuses, at open, a decoded column compressed with a codec this build cannot read.
fn check_codecs(
    meta: &ParquetMetaData,
    columns: &[Column],
    headers: &[String],
    name: &str,
) -> Result<()> {
    for rg in meta.row_groups() {
        for (j, c) in rg.columns().iter().enumerate() {
            let decoded = columns.get(j).is_some_and(|c| c.decoder_wanted());
            match c.compression() {
                Compression::UNCOMPRESSED | Compression::SNAPPY => {}
                other if decoded => bail!(
                    "{name}: column '{}' is compressed with {}, which this build does not read (it reads uncompressed and Snappy Parquet, the pyarrow and pandas default: write with compression='snappy')",
                    headers[j],
                    codec_name(other)
                ),
                _ => {}
            }
        }
    }
    Ok(())
}

fn codec_name(c: Compression) -> &'static str {
    match c {
        Compression::UNCOMPRESSED => "no compression",
        Compression::SNAPPY => "Snappy",
        Compression::GZIP(_) => "gzip",
        Compression::LZO => "LZO",
        Compression::BROTLI(_) => "Brotli",
        Compression::LZ4 | Compression::LZ4_RAW => "LZ4",
        Compression::ZSTD(_) => "Zstandard",
    }
}

impl Column {
    fn decoder_wanted(&self) -> bool {
        self.kind.numeric() || self.kind == Kind::Text
    }
}

impl ParquetRows {
    /// Opens `path` and reads its metadata; the column names are the leaf paths
    /// (`a.b` for a field `b` of a struct `a`).
    pub(crate) fn open(path: &str) -> Result<Self> {
        let name = path.to_string();
        let mut f = File::open(path).with_context(|| format!("cannot open {path}"))?;
        check_magic(&mut f, &name)?;
        let file = guarded(
            || name.clone(),
            || {
                SerializedFileReader::new(f).with_context(|| {
                    format!("{name}: cannot read the Parquet metadata (a corrupt file?)")
                })
            },
        )?;
        let schema = file.metadata().file_metadata().schema_descr();
        let headers: Vec<String> = schema.columns().iter().map(|c| c.path().string()).collect();
        let columns: Vec<Column> = schema
            .columns()
            .iter()
            .map(|c| Column {
                kind: Kind::of(c),
                max_def: c.max_def_level(),
                decoder: None,
                def: Vec::new(),
                numbers: Vec::new(),
                text_at: Vec::new(),
                present: Vec::new(),
            })
            .collect();
        check_codecs(file.metadata(), &columns, &headers, &name)?;
        let text_cache = (0..columns.len()).map(|_| OnceCell::new()).collect();
        Ok(Self {
            name,
            file,
            headers,
            columns,
            next_group: 0,
            group_left: 0,
            batch_len: 0,
            batch_pos: 0,
            row: 0,
            failed: false,
            text_cache,
            spare: RefCell::new(Vec::new()),
        })
    }

    /// The column names (leaf paths).
    pub(crate) fn headers(&self) -> &[String] {
        &self.headers
    }

    /// Refuses a column that cannot be read as numbers (text, or a type not decoded).
    pub(crate) fn check_numeric(&self, i: usize) -> Result<()> {
        match self.columns.get(i) {
            Some(c) if c.kind.numeric() => Ok(()),
            Some(c) => Err(self.not_numbers(i, &c.kind)),
            None => bail!("{}: no column {i}", self.name),
        }
    }

    fn not_numbers(&self, i: usize, kind: &Kind) -> Error {
        let hint = match kind {
            Kind::Unsupported(d) if d.contains("timestamp") || d.contains("INT96") => {
                " (store seconds as numbers, e.g. time_s = (t - t0).dt.total_seconds() in pandas)"
            }
            _ => "",
        };
        crate::invalid!(
            "{}: column '{}' is a Parquet {} column, not numbers{hint}",
            self.name,
            self.headers[i],
            kind_words(kind)
        )
    }

    /// Opens the next row group's column readers; false when there is none.
    fn open_group(&mut self) -> Result<bool> {
        let meta = self.file.metadata();
        if self.next_group >= meta.num_row_groups() {
            return Ok(false);
        }
        let g = self.next_group;
        let rows = meta.row_group(g).num_rows();
        let name = &self.name;
        let group = self
            .file
            .get_row_group(g)
            .with_context(|| format!("{name}: cannot read row group {g}"))?;
        for (j, c) in self.columns.iter_mut().enumerate() {
            c.decoder = None;
            if !c.decoder_wanted() {
                continue;
            }
            let r = group.get_column_reader(j).with_context(|| {
                format!(
                    "{name}: cannot read column '{}' of row group {g}",
                    self.headers[j]
                )
            })?;
            c.decoder = match (r, &c.kind) {
                (PqColumnReader::DoubleColumnReader(r), Kind::F64) => {
                    Some(Decoder::F64(r, Vec::with_capacity(BATCH_ROWS)))
                }
                (PqColumnReader::FloatColumnReader(r), Kind::F32) => {
                    Some(Decoder::F32(r, Vec::with_capacity(BATCH_ROWS)))
                }
                (PqColumnReader::Int32ColumnReader(r), Kind::I32 { .. }) => {
                    Some(Decoder::I32(r, Vec::with_capacity(BATCH_ROWS)))
                }
                (PqColumnReader::Int64ColumnReader(r), Kind::I64 { .. }) => {
                    Some(Decoder::I64(r, Vec::with_capacity(BATCH_ROWS)))
                }
                (PqColumnReader::ByteArrayColumnReader(r), Kind::Text) => {
                    Some(Decoder::Text(r, Vec::with_capacity(BATCH_ROWS)))
                }
                _ => bail!(
                    "{name}: column '{}': the column reader does not match its type (a corrupt file?)",
                    self.headers[j]
                ),
            };
        }
        self.next_group += 1;
        self.group_left = usize::try_from(rows).unwrap_or(0);
        Ok(true)
    }

    /// Decodes the next batch of every decoded column; false at the end of the file. After
    /// a failure the reader stays failed (its decoders' state is unknown).
    fn next_batch(&mut self) -> Result<bool> {
        if self.failed {
            bail!("{}: an earlier row did not read", self.name);
        }
        let (name, first) = (self.name.clone(), self.row + 1);
        let r = guarded(
            || format!("{name}: from row {first}"),
            || self.decode_batch(),
        );
        self.failed = r.is_err();
        r
    }

    fn decode_batch(&mut self) -> Result<bool> {
        while self.group_left == 0 {
            if !self.open_group()? {
                return Ok(false);
            }
        }
        let n = self.group_left.min(BATCH_ROWS);
        let first_row = self.row + 1;
        for (j, c) in self.columns.iter_mut().enumerate() {
            let Some(dec) = c.decoder.as_mut() else {
                continue;
            };
            let err = |e: parquet::errors::ParquetError| {
                Error::from(e).context(format!(
                    "{}: column '{}', rows {first_row}…{}: cannot decode (a corrupt file?)",
                    self.name,
                    self.headers[j],
                    first_row + n as u64 - 1
                ))
            };
            let got = match dec {
                Decoder::F64(r, v) => read_batch(r, n, &mut c.def, v).map_err(err)?,
                Decoder::F32(r, v) => read_batch(r, n, &mut c.def, v).map_err(err)?,
                Decoder::I32(r, v) => read_batch(r, n, &mut c.def, v).map_err(err)?,
                Decoder::I64(r, v) => read_batch(r, n, &mut c.def, v).map_err(err)?,
                Decoder::Text(r, v) => read_batch(r, n, &mut c.def, v).map_err(err)?,
            };
            if got != n {
                bail!(
                    "{}: column '{}' has {got} values where its row group has {n} more rows (a corrupt file?)",
                    self.name,
                    self.headers[j]
                );
            }
            // Spread the non-null values over the rows.
            c.present.clear();
            if c.max_def > 0 {
                if c.def.len() != n {
                    bail!(
                        "{}: column '{}': {} definition levels for {n} rows (a corrupt file?)",
                        self.name,
                        self.headers[j],
                        c.def.len()
                    );
                }
                let max = c.max_def;
                c.present.extend(c.def.iter().map(|&d| d == max));
            } else {
                c.present.resize(n, true);
            }
            let count = c.present.iter().filter(|p| **p).count();
            let values = match dec {
                Decoder::F64(_, v) => v.len(),
                Decoder::F32(_, v) => v.len(),
                Decoder::I32(_, v) => v.len(),
                Decoder::I64(_, v) => v.len(),
                Decoder::Text(_, v) => v.len(),
            };
            if count != values {
                bail!(
                    "{}: column '{}': {values} values for {count} non-null rows (a corrupt file?)",
                    self.name,
                    self.headers[j]
                );
            }
            c.numbers.clear();
            c.text_at.clear();
            let mut k = 0usize;
            macro_rules! spread {
                ($v:expr, $conv:expr) => {{
                    for &p in &c.present {
                        c.numbers.push(if p {
                            let x = $conv($v[k]);
                            k += 1;
                            x
                        } else {
                            f64::NAN
                        });
                    }
                }};
            }
            match dec {
                Decoder::F64(_, v) => spread!(v, |x: f64| x),
                Decoder::F32(_, v) => spread!(v, f64::from),
                Decoder::I32(_, v) => {
                    if matches!(c.kind, Kind::I32 { unsigned: true }) {
                        spread!(v, |x: i32| f64::from(x as u32))
                    } else {
                        spread!(v, f64::from)
                    }
                }
                Decoder::I64(_, v) => {
                    if matches!(c.kind, Kind::I64 { unsigned: true }) {
                        spread!(v, |x: i64| x as u64 as f64)
                    } else {
                        spread!(v, |x: i64| x as f64)
                    }
                }
                Decoder::Text(_, v) => {
                    for (row, &p) in c.present.iter().enumerate() {
                        if p {
                            if v[k].as_utf8().is_err() {
                                bail!(
                                    "{}: row {}, column '{}': not UTF-8 text",
                                    self.name,
                                    first_row + row as u64,
                                    self.headers[j]
                                );
                            }
                            c.text_at.push(k);
                            k += 1;
                        } else {
                            c.text_at.push(usize::MAX);
                        }
                    }
                }
            }
        }
        self.group_left -= n;
        self.batch_len = n;
        self.batch_pos = 0;
        Ok(true)
    }

    /// Moves to the next row; its 1-based number, or `None` at the end.
    pub(crate) fn advance(&mut self) -> Result<Option<u64>> {
        for cell in &mut self.text_cache {
            if let Some(s) = cell.take() {
                self.spare.get_mut().push(s);
            }
        }
        if self.batch_pos >= self.batch_len && !self.next_batch()? {
            return Ok(None);
        }
        self.batch_pos += 1;
        self.row += 1;
        Ok(Some(self.row))
    }

    /// 1-based number of the current row (0 before the first).
    pub(crate) fn row(&self) -> u64 {
        self.row
    }

    fn at(&self) -> usize {
        self.batch_pos.saturating_sub(1)
    }

    /// The current row's value of column `i`: `Ok(None)` for a null.
    pub(crate) fn number(&self, i: usize) -> Result<Option<f64>> {
        let Some(c) = self.columns.get(i) else {
            bail!("{}: no column {i}", self.name);
        };
        if !c.kind.numeric() {
            return Err(self.not_numbers(i, &c.kind));
        }
        let k = self.at();
        Ok(match c.present.get(k) {
            Some(true) => c.numbers.get(k).copied(),
            _ => None,
        })
    }

    /// The current row's cell of column `i` as text: a text value, a number as the CSV
    /// writer would print it (shortest round trip), `""` for a null; for a column of a type
    /// that is not decoded, its type in angle brackets (never empty, so that a caller that
    /// takes an empty cell for a gap then asks for the number and gets the refusal).
    pub(crate) fn text(&self, i: usize) -> &str {
        let Some(c) = self.columns.get(i) else {
            return "";
        };
        let k = self.at();
        match &c.kind {
            Kind::Text => match (&c.decoder, c.text_at.get(k)) {
                (Some(Decoder::Text(_, v)), Some(&at)) if at != usize::MAX => {
                    v.get(at).and_then(|b| b.as_utf8().ok()).unwrap_or("")
                }
                _ => "",
            },
            Kind::Unsupported(_) => "<not decoded>",
            _ => match (c.present.get(k), c.numbers.get(k)) {
                (Some(true), Some(&v)) => self.text_cache[i].get_or_init(|| {
                    let mut s = self.spare.borrow_mut().pop().unwrap_or_default();
                    s.clear();
                    let _ = write!(s, "{v}");
                    s
                }),
                _ => "",
            },
        }
    }
}

/// The rows of a [`ParquetSink`] per row group: about 2^20 values (8 MiB of doubles).
fn group_rows(columns: usize) -> usize {
    ((1usize << 20) / columns.max(1)).clamp(1024, 1 << 16)
}

/// A column being written.
enum OutColumn {
    Number {
        values: Vec<f64>,
        def: Vec<i16>,
    },
    Text {
        /// The distinct strings seen (a condition name column has a handful).
        dictionary: HashMap<String, ByteArray>,
        values: Vec<ByteArray>,
        def: Vec<i16>,
    },
}

/// A [`Write`] that takes the toolkit's CSV text (a header line, then one line per row,
/// cells separated by commas, as [`crate::schema`] writes them) and writes Parquet to
/// `inner`; [`ParquetSink::finish`] writes the last row group and the footer. Nothing is
/// allocated per row once the first row group is buffered (text cells are looked up in a
/// per-column dictionary of distinct values).
pub struct ParquetSink<W: Write + Send> {
    describe: String,
    inner: Option<W>,
    writer: Option<SerializedFileWriter<W>>,
    names: Vec<String>,
    columns: Vec<OutColumn>,
    /// The end of the text received so far that is not a whole line yet.
    partial: Vec<u8>,
    /// Lines received (the header is line 1).
    line: u64,
    buffered: usize,
    group_rows: usize,
    /// A write failed: the file is abandoned (its `Output` removes the temporary file).
    failed: bool,
}

impl<W: Write + Send> ParquetSink<W> {
    /// A sink writing Parquet to `inner`; `describe` names the destination in errors.
    pub fn new(inner: W, describe: impl Into<String>) -> Self {
        Self {
            describe: describe.into(),
            inner: Some(inner),
            writer: None,
            names: Vec::new(),
            columns: Vec::new(),
            partial: Vec::new(),
            line: 0,
            buffered: 0,
            group_rows: 0,
            failed: false,
        }
    }

    fn bad(&self, message: impl std::fmt::Display) -> io::Error {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("cannot write {}: {message}", self.describe),
        )
    }

    /// A Parquet error as an `io::Error`: an I/O error of the destination as it is (it
    /// already names it), anything else with the destination in front.
    fn parquet_io(&self, e: parquet::errors::ParquetError) -> io::Error {
        match e {
            parquet::errors::ParquetError::External(b) => match b.downcast::<io::Error>() {
                Ok(io) => *io,
                Err(other) => io::Error::other(
                    Error::from(parquet::errors::ParquetError::External(other))
                        .context(format!("cannot write {}", self.describe)),
                ),
            },
            e => {
                io::Error::other(Error::from(e).context(format!("cannot write {}", self.describe)))
            }
        }
    }

    fn header(&mut self, line: &str) -> io::Result<()> {
        let names: Vec<String> = line.split(',').map(|s| s.trim().to_string()).collect();
        for (i, n) in names.iter().enumerate() {
            if n.is_empty() {
                return Err(self.bad(format_args!("column {} of the header has no name", i + 1)));
            }
            if names[..i].contains(n) {
                return Err(self.bad(format_args!("column '{n}' appears twice in the header")));
            }
        }
        let mut fields = Vec::with_capacity(names.len());
        let mut props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_dictionary_enabled(false)
            .set_encoding(Encoding::PLAIN)
            .set_created_by(format!("adhesion {}", env!("CARGO_PKG_VERSION")));
        let mut columns = Vec::with_capacity(names.len());
        for n in &names {
            let text = crate::schema::is_text_column(n);
            let field = if text {
                props = props.set_column_dictionary_enabled(ColumnPath::from(n.as_str()), true);
                columns.push(OutColumn::Text {
                    dictionary: HashMap::new(),
                    values: Vec::new(),
                    def: Vec::new(),
                });
                SchemaType::primitive_type_builder(n, Type::BYTE_ARRAY)
                    .with_logical_type(Some(LogicalType::String))
            } else {
                columns.push(OutColumn::Number {
                    values: Vec::new(),
                    def: Vec::new(),
                });
                SchemaType::primitive_type_builder(n, Type::DOUBLE)
            };
            let field = field
                .with_repetition(Repetition::OPTIONAL)
                .build()
                .map_err(|e| self.parquet_io(e))?;
            fields.push(Arc::new(field));
        }
        let schema = SchemaType::group_type_builder("schema")
            .with_fields(fields)
            .build()
            .map_err(|e| self.parquet_io(e))?;
        let inner = self
            .inner
            .take()
            .ok_or_else(|| self.bad("the header came twice"))?;
        let writer = SerializedFileWriter::new(inner, Arc::new(schema), Arc::new(props.build()))
            .map_err(|e| self.parquet_io(e))?;
        self.group_rows = group_rows(names.len());
        for c in &mut columns {
            match c {
                OutColumn::Number { values, def } => {
                    values.reserve(self.group_rows);
                    def.reserve(self.group_rows);
                }
                OutColumn::Text { values, def, .. } => {
                    values.reserve(self.group_rows);
                    def.reserve(self.group_rows);
                }
            }
        }
        self.writer = Some(writer);
        self.names = names;
        self.columns = columns;
        Ok(())
    }

    fn row(&mut self, line: &str) -> io::Result<()> {
        let total = line.bytes().filter(|&b| b == b',').count() + 1;
        if total != self.names.len() {
            let (n, expected) = (self.line, self.names.len());
            return Err(self.bad(format_args!(
                "line {n} has {total} cells, the header has {expected}"
            )));
        }
        let mut refused = None;
        for (j, (cell, col)) in line.split(',').zip(self.columns.iter_mut()).enumerate() {
            let cell = cell.trim();
            let def = match col {
                OutColumn::Number { values, def } => {
                    if !cell.is_empty() {
                        match cell.parse::<f64>() {
                            Ok(v) => values.push(v),
                            Err(_) => {
                                refused = Some((j, cell.to_string()));
                                break;
                            }
                        }
                    }
                    def
                }
                OutColumn::Text {
                    dictionary,
                    values,
                    def,
                } => {
                    if !cell.is_empty() {
                        let v = match dictionary.get(cell) {
                            Some(v) => v.clone(),
                            None => {
                                let v = ByteArray::from(cell);
                                dictionary.insert(cell.to_string(), v.clone());
                                v
                            }
                        };
                        values.push(v);
                    }
                    def
                }
            };
            def.push(i16::from(!cell.is_empty()));
        }
        if let Some((j, cell)) = refused {
            let (n, column) = (self.line, self.names[j].clone());
            return Err(self.bad(format_args!(
                "line {n}, column '{column}': '{cell}' is not a number (the column is written as DOUBLE)"
            )));
        }
        self.buffered += 1;
        if self.buffered >= self.group_rows {
            self.flush_group()?;
        }
        Ok(())
    }

    /// Writes the buffered rows as one row group.
    fn flush_group(&mut self) -> io::Result<()> {
        if self.buffered == 0 {
            return Ok(());
        }
        let Some(writer) = self.writer.as_mut() else {
            return Err(self.bad("rows before the header"));
        };
        let result = (|| -> parquet::errors::Result<()> {
            let mut group = writer.next_row_group()?;
            for col in &mut self.columns {
                let Some(mut w) = group.next_column()? else {
                    return Err(parquet::errors::ParquetError::General(
                        "fewer columns in the schema than in the header".into(),
                    ));
                };
                match col {
                    OutColumn::Number { values, def } => {
                        w.typed::<DoubleType>()
                            .write_batch(values, Some(def), None)?;
                        values.clear();
                        def.clear();
                    }
                    OutColumn::Text { values, def, .. } => {
                        w.typed::<ByteArrayType>()
                            .write_batch(values, Some(def), None)?;
                        values.clear();
                        def.clear();
                    }
                }
                w.close()?;
            }
            group.close()?;
            Ok(())
        })();
        result.map_err(|e| self.parquet_io(e))?;
        self.buffered = 0;
        Ok(())
    }

    /// Takes the complete lines out of `partial`.
    fn take_lines(&mut self) -> io::Result<()> {
        let mut start = 0usize;
        let buf = std::mem::take(&mut self.partial);
        let mut result = Ok(());
        while let Some(nl) = buf[start..].iter().position(|&b| b == b'\n') {
            let end = start + nl;
            let raw = &buf[start..end];
            let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
            start = end + 1;
            result = self.one_line(raw);
            if result.is_err() {
                break;
            }
        }
        self.partial = buf;
        self.partial.drain(..start);
        result
    }

    fn one_line(&mut self, raw: &[u8]) -> io::Result<()> {
        self.line += 1;
        let Ok(text) = std::str::from_utf8(raw) else {
            let n = self.line;
            return Err(self.bad(format_args!("line {n} is not UTF-8 text")));
        };
        if self.writer.is_none() {
            self.header(text)
        } else if text.is_empty() {
            Ok(())
        } else {
            self.row(text)
        }
    }

    /// Writes the last row group and the footer and returns the destination (to commit).
    ///
    /// # Errors
    /// No header was written; a row that does not fit the header; a write error.
    pub fn finish(mut self) -> Result<W> {
        if self.failed {
            bail!("cannot write {}: an earlier write failed", self.describe);
        }
        if !self.partial.is_empty() {
            let rest = std::mem::take(&mut self.partial);
            self.one_line(&rest)?;
        }
        if self.writer.is_none() {
            bail!(
                "cannot write {}: no header line was written (nothing to write as Parquet)",
                self.describe
            );
        }
        self.flush_group()?;
        let describe = self.describe.clone();
        let writer = self
            .writer
            .take()
            .with_context(|| format!("cannot write {describe}: no Parquet writer"))?;
        writer
            .into_inner()
            .with_context(|| format!("cannot write {describe} (the Parquet footer)"))
    }
}

impl<W: Write + Send> Write for ParquetSink<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.failed {
            return Err(self.bad("an earlier write failed"));
        }
        self.partial.extend_from_slice(buf);
        if buf.contains(&b'\n') {
            self.take_lines().inspect_err(|_| self.failed = true)?;
        }
        Ok(buf.len())
    }

    /// Nothing to flush before [`ParquetSink::finish`]: a row group is written when full.
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    //! The reader against files written by pyarrow and pandas
    //! (tools/reference/parquet/make_reference.py: the values are recomputed here bit for
    //! bit), the writer against the reader, and the bad inputs of docs/input-catalogue.md.
    use super::*;
    use crate::io::{ColumnReader, OutputTarget, TableOutput};
    use std::path::Path;

    const N: usize = 300;

    fn reference(name: &str) -> String {
        format!(
            "{}/../../tools/reference/parquet/{name}",
            env!("CARGO_MANIFEST_DIR")
        )
    }

    /// Sensor j at row k, as make_reference.py computes it.
    fn sensor(names: &[String], k: usize, j: usize) -> f64 {
        let scale = if names[j].ends_with("_acc_lat_mps2") {
            0.01
        } else {
            0.001
        };
        (((k * (7 + 2 * j) + 13 * j) % 61) as f64 - 30.0) * scale
    }

    /// The reference's gap: ws2_yaw_rate_radps is null where k % 50 == 7.
    fn is_gap(name: &str, k: usize) -> bool {
        name == "ws2_yaw_rate_radps" && k % 50 == 7
    }

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// time, distance, speed and the 14 sensors of row k, NaN for the gap.
    fn expected_base(names: &[String], k: usize) -> Vec<f64> {
        let mut v = vec![k as f64 * 0.005, k as f64 * 0.15, 30.0];
        for (j, n) in names.iter().enumerate() {
            v.push(if is_gap(n, k) {
                f64::NAN
            } else {
                sensor(names, k, j)
            });
        }
        v
    }

    fn base_columns() -> (Vec<String>, Vec<String>) {
        let sensors = vehicle_dynamics::sensor_column_names();
        let mut wanted: Vec<String> = ["time_s", "distance_m", "speed_mps"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        wanted.extend(sensors.iter().cloned());
        (sensors, wanted)
    }

    #[test]
    fn pyarrow_file_values_are_read_exactly() {
        let (sensors, mut wanted) = base_columns();
        wanted.extend(["temp_f32", "count_i32", "count_u32", "big_i64", "maybe"].map(String::from));
        let w: Vec<&str> = wanted.iter().map(String::as_str).collect();
        // Snappy, dictionary pages, 3 row groups; and uncompressed, plain, data page v2.
        for file in ["pyarrow_sensors.parquet", "pyarrow_v2_plain.parquet"] {
            let path = reference(file);
            let mut r = ColumnReader::open(&path, &w).unwrap();
            r.set_empty_as_nan(true);
            assert_eq!(r.headers().len(), 25, "{file}");
            assert_eq!(r.headers()[17], "condition");
            let cond = r.position("condition").unwrap();
            let mut row = vec![0.0; w.len()];
            let mut k = 0usize;
            while let Some(n) = r.next_row(&mut row).unwrap() {
                assert_eq!(n, k as u64 + 1, "{file}: rows are numbered from 1");
                let mut exp = expected_base(&sensors, k);
                exp.extend([
                    k as f64 * 0.25,
                    k as f64 - 100.0,
                    4_000_000_000.0 + k as f64,
                    k as f64 - 2f64.powi(40),
                    if k.is_multiple_of(3) {
                        f64::NAN
                    } else {
                        k as f64 * 0.5
                    },
                ]);
                for (c, (a, b)) in row.iter().zip(&exp).enumerate() {
                    assert!(same(*a, *b), "{file}: row {k}, {}: {a} vs {b}", w[c]);
                }
                assert_eq!(r.text(cond), if k < 150 { "dry" } else { "wet" });
                let gap = r.position("ws2_yaw_rate_radps").unwrap();
                if is_gap("ws2_yaw_rate_radps", k) {
                    assert_eq!(r.text(gap), "", "a null is an empty cell");
                } else {
                    // A number's text is the CSV writer's (shortest round trip).
                    assert_eq!(r.text(gap), format!("{}", row[3 + 5]));
                }
                k += 1;
            }
            assert_eq!(k, N, "{file}");
            assert_eq!(r.place(7).to_string(), "row 7");
            let csv = ColumnReader::from_reader(
                Box::new(io::Cursor::new("time_s\n0\n")),
                "t.csv".into(),
                &[],
            )
            .unwrap();
            assert_eq!(csv.place(2).to_string(), "line 2");
        }
    }

    #[test]
    fn pandas_file_values_are_read_exactly() {
        let (sensors, mut wanted) = base_columns();
        wanted.extend(["maybe_int", "sample"].map(String::from));
        let w: Vec<&str> = wanted.iter().map(String::as_str).collect();
        let mut r = ColumnReader::open(&reference("pandas_sensors.parquet"), &w).unwrap();
        r.set_empty_as_nan(true);
        // pandas stores a named index as a column, after the data columns.
        assert_eq!(r.headers().last().unwrap(), "sample");
        let cond = r.position("condition").unwrap();
        let mut row = vec![0.0; w.len()];
        let mut k = 0usize;
        while let Some(n) = r.next_row(&mut row).unwrap() {
            assert_eq!(n, k as u64 + 1);
            let mut exp = expected_base(&sensors, k);
            // pandas' NaN in a float column is written as a null, pd.NA in Int64 too.
            exp.push(if k.is_multiple_of(4) {
                f64::NAN
            } else {
                k as f64
            });
            exp.push(k as f64 + 1000.0);
            for (c, (a, b)) in row.iter().zip(&exp).enumerate() {
                assert!(same(*a, *b), "row {k}, {}: {a} vs {b}", w[c]);
            }
            assert_eq!(r.text(cond), if k < 150 { "dry" } else { "wet" });
            k += 1;
        }
        assert_eq!(k, N);
    }

    fn open_err(path: &str, wanted: &[&str]) -> String {
        match ColumnReader::open(path, wanted) {
            Ok(_) => panic!("{path} opened"),
            Err(e) => e
                .chain()
                .map(|l| l.to_string())
                .collect::<Vec<_>>()
                .join(": "),
        }
    }

    #[test]
    fn columns_that_are_not_numbers_are_refused_naming_the_type() {
        let p = reference("pyarrow_sensors.parquet");
        let e = open_err(&p, &["time_s", "stamp"]);
        assert!(
            e.contains("pyarrow_sensors.parquet: column 'stamp' is a Parquet INT64 timestamp (µs) column, not numbers (store seconds as numbers"),
            "{e}"
        );
        let e = open_err(&p, &["flag"]);
        assert!(
            e.contains("column 'flag' is a Parquet BOOLEAN column, not numbers"),
            "{e}"
        );
        let e = open_err(&p, &["condition"]);
        assert!(
            e.contains("column 'condition' is a Parquet BYTE_ARRAY text column"),
            "{e}"
        );
        let e = open_err(&reference("pandas_sensors.parquet"), &["when"]);
        assert!(
            e.contains("column 'when' is a Parquet INT64 timestamp"),
            "{e}"
        );
        // Asked for by position (an optional column of a command): the same refusal, and
        // its text is never empty (an empty cell would pass for a gap).
        let mut r = ColumnReader::open(&p, &["time_s"]).unwrap();
        let mut row = [0.0];
        r.next_row(&mut row).unwrap();
        let stamp = r.position("stamp").unwrap();
        let mut out = [0.0];
        let e = r.numbers_at(&[stamp], &mut out).unwrap_err().to_string();
        assert!(
            e.contains("column 'stamp' is a Parquet INT64 timestamp"),
            "{e}"
        );
        assert!(!r.text(stamp).is_empty());
        let e = r
            .numbers_at(&[r.position("condition").unwrap()], &mut out)
            .unwrap_err()
            .to_string();
        assert!(e.contains("BYTE_ARRAY text column, not numbers"), "{e}");
    }

    #[test]
    fn a_null_is_an_empty_cell() {
        let p = reference("pyarrow_sensors.parquet");
        // Without the gap policy, a null is refused with the row and the column.
        let mut r = ColumnReader::open(&p, &["time_s", "ws2_yaw_rate_radps"]).unwrap();
        let mut row = [0.0; 2];
        for _ in 0..7 {
            r.next_row(&mut row).unwrap();
        }
        let e = r.next_row(&mut row).unwrap_err().to_string();
        assert_eq!(
            e,
            format!(
                "{p}: row 8, column 'ws2_yaw_rate_radps': a null (an empty cell) is not a number"
            )
        );
        // numbers_at refuses it too (as an empty CSV cell); its text is empty.
        let mut r = ColumnReader::open(&p, &["time_s"]).unwrap();
        let mut t = [0.0];
        for _ in 0..8 {
            r.next_row(&mut t).unwrap();
        }
        let gap = r.position("ws2_yaw_rate_radps").unwrap();
        let e = r.numbers_at(&[gap], &mut t).unwrap_err().to_string();
        assert!(
            e.contains("row 8, column 'ws2_yaw_rate_radps': a null"),
            "{e}"
        );
        assert_eq!(r.text(gap), "");
    }

    #[test]
    fn a_codec_this_build_lacks_is_refused_naming_it() {
        let e = open_err(&reference("zstd.parquet"), &["time_s"]);
        assert!(
            e.contains("zstd.parquet: column 'time_s' is compressed with Zstandard, which this build does not read (it reads uncompressed and Snappy Parquet"),
            "{e}"
        );
    }

    fn write(dir: &Path, name: &str, bytes: &[u8]) -> String {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p.display().to_string()
    }

    #[test]
    fn files_that_are_not_whole_parquet_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let good = std::fs::read(reference("pyarrow_sensors.parquet")).unwrap();
        let csv = write(
            dir.path(),
            "a.parquet",
            b"time_s,speed_mps\n0,30\n0.005,30\n",
        );
        let e = open_err(&csv, &["time_s"]);
        assert!(
            e.contains("a.parquet: not a Parquet file (it does not start with PAR1); it looks like text — a CSV file must not be named .parquet"),
            "{e}"
        );
        let cut = write(dir.path(), "cut.parquet", &good[..good.len() / 2]);
        let e = open_err(&cut, &["time_s"]);
        assert!(
            e.contains("cut.parquet: the Parquet footer is missing (the file does not end with PAR1): cut off, or still being written"),
            "{e}"
        );
        let empty = write(dir.path(), "empty.PARQUET", b"");
        let e = open_err(&empty, &["time_s"]);
        assert!(
            e.contains("empty.PARQUET: 0 bytes, too short to be a Parquet file"),
            "{e}"
        );
        // Both magics, garbage between: the metadata does not parse.
        let mut junk = b"PAR1".to_vec();
        junk.extend([7u8; 64]);
        junk.extend(b"PAR1");
        let junk = write(dir.path(), "junk.parquet", &junk);
        let e = open_err(&junk, &["time_s"]);
        assert!(
            e.contains("junk.parquet: cannot read the Parquet metadata (a corrupt file?)"),
            "{e}"
        );
        let e = open_err(&reference("pyarrow_sensors.parquet"), &["time_s", "nope"]);
        assert!(
            e.contains("pyarrow_sensors.parquet: missing column 'nope' (columns present: time_s, distance_m, speed_mps, ws1_acc_lat_mps2"),
            "{e}"
        );
        let folder = dir.path().join("set.parquet");
        std::fs::create_dir(&folder).unwrap();
        let e = open_err(&folder.display().to_string(), &[]);
        assert!(
            e.contains("set.parquet: a folder, not a Parquet file (a partitioned dataset?)"),
            "{e}"
        );
        let e = open_err(
            &dir.path().join("absent.parquet").display().to_string(),
            &[],
        );
        assert!(e.contains("cannot open"), "{e}");
    }

    /// Reads every cell of every row (numbers and text) and returns the first error.
    fn read_everything(path: &str) -> Result<usize> {
        let mut r = ColumnReader::open(path, &[])?;
        let all: Vec<usize> = (0..r.headers().len()).collect();
        let mut rows = 0;
        while r.next_row(&mut [])?.is_some() {
            for &i in &all {
                let _ = r.text(i);
                let mut v = [0.0];
                let _ = r.numbers_at(&[i], &mut v);
            }
            rows += 1;
        }
        Ok(rows)
    }

    /// Damaged bytes anywhere in a file give an error or wrong numbers, never a panic.
    #[test]
    fn damaged_files_give_errors_not_panics() {
        let dir = tempfile::tempdir().unwrap();
        let good = std::fs::read(reference("pyarrow_sensors.parquet")).unwrap();
        assert_eq!(
            read_everything(&reference("pyarrow_sensors.parquet")).unwrap(),
            N
        );
        let mut errors = 0;
        for (n, at) in (4..good.len() - 4).step_by(53).enumerate() {
            let mut bad = good.clone();
            bad[at] ^= 0x5a;
            let p = write(dir.path(), &format!("d{n}.parquet"), &bad);
            let outcome = std::panic::catch_unwind(|| read_everything(&p).is_err());
            match outcome {
                Ok(err) => errors += usize::from(err),
                Err(_) => panic!("a damaged byte at {at} made the reader panic"),
            }
        }
        assert!(errors > 0);
    }

    /// A table with every kind of cell, CSV text as the commands write it.
    fn sample_table(rows: usize, extra: usize) -> String {
        let mut s = String::from("time_s,condition,a_m");
        for j in 0..extra {
            let _ = write!(s, ",x{j}_n");
        }
        s.push('\n');
        let specials = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            5e-324,
            f64::MAX,
            -1.0 / 3.0,
        ];
        for k in 0..rows {
            let t = k as f64 * 0.005;
            let cond = ["dry", "wet", "", "very-low"][k % 4];
            let a = if k % 11 == 3 {
                String::new()
            } else {
                format!("{}", specials[k % specials.len()] * (k as f64 + 1.0))
            };
            let _ = write!(s, "{t},{cond},{a}");
            for j in 0..extra {
                let _ = write!(s, ",{}", (k * 31 + j) as f64 / 7.0);
            }
            s.push('\n');
        }
        s
    }

    #[test]
    fn the_writer_round_trips_the_csv_text_bit_for_bit() {
        let dir = tempfile::tempdir().unwrap();
        let extra = 41; // 44 columns: row groups of 23 831 rows, so 3 groups
        let rows = 60_000;
        let text = sample_table(rows, extra);
        let path = dir.path().join("t.parquet");
        let mut out = TableOutput::open(&OutputTarget::File(path.clone())).unwrap();
        assert!(out.is_parquet());
        // In uneven pieces, lines split across writes.
        for chunk in text.as_bytes().chunks(997) {
            out.write_all(chunk).unwrap();
        }
        out.commit().unwrap();
        let p = path.display().to_string();
        let groups = SerializedFileReader::new(File::open(&path).unwrap())
            .unwrap()
            .metadata()
            .num_row_groups();
        assert_eq!(groups, rows.div_ceil(group_rows(3 + extra)));
        assert!(groups >= 3);

        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let mut r = ColumnReader::open(&p, &[]).unwrap();
        assert_eq!(r.headers(), header.as_slice());
        let numeric: Vec<usize> = (0..header.len()).filter(|&i| i != 1).collect();
        let mut v = vec![0.0; 1];
        for (k, line) in lines.enumerate() {
            assert_eq!(r.next_row(&mut []).unwrap(), Some(k as u64 + 1));
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!(r.text(1), cells[1], "row {k}: text, or empty for a null");
            for &i in &numeric {
                if cells[i].is_empty() {
                    assert_eq!(r.text(i), "", "row {k}");
                    assert!(r.numbers_at(&[i], &mut v).is_err());
                } else {
                    r.numbers_at(&[i], &mut v).unwrap();
                    let want: f64 = cells[i].parse().unwrap();
                    assert!(same(v[0], want), "row {k} col {i}: {} vs {want}", v[0]);
                    // The text of a number is the CSV cell the command wrote.
                    assert_eq!(r.text(i), cells[i], "row {k} col {i}");
                }
            }
        }
        assert_eq!(r.next_row(&mut []).unwrap(), None);
    }

    #[test]
    fn the_writer_refuses_text_that_is_not_the_header_s_table() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.parquet");
        let mut out = TableOutput::open(&OutputTarget::File(path.clone())).unwrap();
        out.write_all(b"time_s,a_m\n0,1\n").unwrap();
        let e = out.write_all(b"0.1,2,3\n").unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidData);
        assert!(
            e.to_string()
                .ends_with("bad.parquet: line 3 has 3 cells, the header has 2"),
            "{e}"
        );
        // Once refused, the output stays refused and is never committed.
        assert!(out.write_all(b"0.2,4\n").is_err());
        assert!(out.commit().is_err());
        assert!(!path.exists());
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "no temporary left"
        );

        let mut out = TableOutput::open(&OutputTarget::File(path.clone())).unwrap();
        let e = out
            .write_all(b"time_s,a_m\n0,dry\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(
                "line 2, column 'a_m': 'dry' is not a number (the column is written as DOUBLE)"
            ),
            "{e}"
        );
        drop(out);
        let out = TableOutput::open(&OutputTarget::File(path.clone())).unwrap();
        let e = out.commit().unwrap_err().to_string();
        assert!(e.contains("no header line was written"), "{e}");
        assert!(!path.exists());
    }

    /// The Parquet file appears whole or not at all: until commit only the temporary
    /// file exists, an earlier file of the name stays, and a dropped output leaves nothing.
    #[test]
    fn a_parquet_output_is_atomic() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.parquet");
        std::fs::write(&path, b"earlier").unwrap();
        let text = sample_table(40_000, 30);
        let mut out = TableOutput::open(&OutputTarget::File(path.clone())).unwrap();
        out.write_all(text.as_bytes()).unwrap();
        // Row groups were written to the temporary file, not to the target.
        assert_eq!(std::fs::read(&path).unwrap(), b"earlier");
        drop(out);
        assert_eq!(std::fs::read(&path).unwrap(), b"earlier");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        let mut out = TableOutput::open(&OutputTarget::File(path.clone())).unwrap();
        out.write_all(text.as_bytes()).unwrap();
        out.commit().unwrap();
        assert_eq!(
            read_everything(&path.display().to_string()).unwrap(),
            40_000
        );
        // A header and no rows is a valid, empty table.
        let empty = dir.path().join("e.parquet");
        let mut out = TableOutput::open(&OutputTarget::File(empty.clone())).unwrap();
        out.write_all(b"time_s,condition\n").unwrap();
        out.commit().unwrap();
        let mut r = ColumnReader::open(&empty.display().to_string(), &["time_s"]).unwrap();
        assert_eq!(r.headers(), ["time_s", "condition"]);
        assert_eq!(r.next_row(&mut [0.0]).unwrap(), None);
    }
}
