//! `adhesion-cli analyze`: the signal methods of `postproc` (PSD, wavelet, regressor,
//! traction, compare, PCA) on columns of any CSV file.
//!
//! Each method reads the named columns (and `time_s`, which must be uniform), refuses NaN
//! and infinity naming the line and column, checks windows against the record before any
//! work, runs the library method and writes a CSV atomically (`--output FILE`, or `-` for
//! standard output). A short summary goes to standard error (`--quiet` silences it).
//! Library errors that point at a sample are turned into the line and time of the input.
//! The output columns of each method are listed in its `--help` and in
//! `docs/cli-analyze.md`.

use crate::args::{float_above, float_in};
use adhesion::input::uniform_interval;
use adhesion::io::{ColumnReader, Columns};
use adhesion::io::{Output, OutputTarget};
use anyhow::{Context, Result, anyhow, bail};
use clap::{Args, Subcommand, ValueEnum};
use postproc::PostprocError;
use postproc::cwt::{
    CoefficientPart, CwtParams, CwtPlan, EdgeMode, KernelSampling, Normalisation, ScaleSet, Wavelet,
};
use postproc::lsq::SingularPolicy;
use postproc::moving::{MovingStats, VarianceNormalisation};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;

/// Arguments of `analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// The method to run.
    #[command(subcommand)]
    pub method: Method,
}

/// The methods of `analyze`.
#[derive(Debug, Subcommand)]
pub enum Method {
    /// Welch power spectral density of one or more columns.
    ///
    /// Output columns: frequency_hz [Hz], then <col>_psd [unit²/Hz] for each --column
    /// (one-sided density, Parseval: Σ psd·Δf ≈ variance; = scipy.signal.welch with
    /// scaling='density').
    #[command(allow_negative_numbers = true)]
    Psd(PsdArgs),

    /// Continuous wavelet transform of a column, one scale (or all), and its trailing
    /// moving variance (the paper's wavelet indicator).
    ///
    /// Output columns: time_s [s], then for each --column <col>_cwt_s<K> (coefficient,
    /// real part or modulus, in signal unit·√sample for L2 or signal unit for L1; divided
    /// by --irregularity-rms when given) and <col>_cwt_var_s<K> (its trailing variance, the
    /// square of that unit). K is the 1-based scale index; with --all-scales every scale is
    /// written. The scales and their pseudo-frequencies f = f_c/(s·Ts) are printed on
    /// standard error. The transform is over the whole record (centred, non-causal; each
    /// coefficient looks ahead and back by support·s samples).
    #[command(allow_negative_numbers = true)]
    Wavelet(WaveletArgs),

    /// Output-regressor identification: moving-window AR(n) fit of a column from its own
    /// lagged values, real part of the dominant continuous-time eigenvalue ln(z)/Ts, and its
    /// moving average.
    ///
    /// Output columns: time_s [s], then for each --column <col>_ar_eig_re_per_s [1/s] and
    /// <col>_ar_eig_re_avg_per_s [1/s] (and <col>_ar_theta<k> [-] with --coefficients).
    /// Windows are trailing; samples before the first complete window repeat its value.
    #[command(allow_negative_numbers = true)]
    Regressor(RegressorArgs),

    /// Traction-coefficient identification for one wheelset: F = θ1·ẏ + θ2·ψ gives f22 two
    /// ways, M = θ3·ψ̇ + θ4·(y − d) gives f11 two ways.
    ///
    /// Output columns: time_s [s], f22_a_n [N] (= −θ1·V/2), f22_b_n [N] (= θ2/2),
    /// f22_consistency [-] ((a − b)/mean(|a|, |b|)), f11_a_n [N] (= −θ3·V/(2·l²)), f11_b_n
    /// [N] (= −θ4·r0/(2·λ·l)), f11_consistency [-]. With --from-sensors (or --fit lateral)
    /// the f11 columns are left out: the yaw fit needs y − d, which the sensors do not give.
    /// Conicity λ, rolling radius r0 and contact semi-spacing l come from --vehicle (default
    /// the bundled BR Mk3); the speed V from the speed column (must be constant within 2 %)
    /// or --speed.
    #[command(allow_negative_numbers = true)]
    Traction(TractionArgs),

    /// Compare a column with a reference column: R², Sprague & Geers M, P, C and Russell's
    /// RM, RP, RC over the whole record, printed by name.
    ///
    /// With --window S, also writes the trailing moving metrics as CSV: time_s [s],
    /// r_squared_moving, sprague_geers_m_moving, sprague_geers_p_moving,
    /// sprague_geers_c_moving (all dimensionless). The whole-record figures are printed
    /// on standard output, or on standard error when the CSV goes to standard output.
    #[command(allow_negative_numbers = true)]
    Compare(CompareArgs),

    /// Principal component analysis of several columns.
    ///
    /// Output: one row per component: component (1-based), explained_variance (channel
    /// unit², dimensionless with --standardise), explained_variance_ratio [-], then
    /// <col>_loading [-] for each --column (unit loading vectors; sign: the largest entry is
    /// positive). --scores FILE writes time_s [s] and pc<k>_score (channel unit) per sample.
    #[command(allow_negative_numbers = true)]
    Pca(PcaArgs),
}

/// Input and output options shared by every method.
#[derive(Debug, Args)]
pub struct IoArgs {
    /// Input CSV file, or - for standard input: comma separated, a header row, one row
    /// per sample.
    #[arg(long, short)]
    pub input: String,
    /// Name of the time column [s]; its sample interval must be uniform.
    #[arg(long, default_value = "time_s")]
    pub time_column: String,
    /// Output CSV file, or - for standard output. A file is written atomically (nothing is
    /// left behind on an error).
    #[arg(long, short, default_value = "-")]
    pub output: String,
    /// Do not print the summary on standard error.
    #[arg(long, short)]
    pub quiet: bool,
}

/// What to do with a singular least-squares window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SingularChoice {
    /// Stop with an error naming the window (its first sample, line and time).
    Error,
    /// Keep the previous window's estimate.
    Hold,
}

impl SingularChoice {
    fn policy(self) -> SingularPolicy {
        match self {
            SingularChoice::Error => SingularPolicy::Error,
            SingularChoice::Hold => SingularPolicy::HoldPrevious,
        }
    }
}

/// Welch segment taper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Taper {
    /// Hann (periodic).
    Hann,
    /// Hamming (periodic).
    Hamming,
    /// No taper (boxcar).
    Rectangular,
}

/// Welch per-segment detrending.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DetrendChoice {
    /// Remove each segment's mean.
    Constant,
    /// None.
    None,
}

/// Arguments of `analyze psd`.
#[derive(Debug, Args)]
pub struct PsdArgs {
    /// Input and output.
    #[command(flatten)]
    pub io: IoArgs,
    /// Column(s) to analyse, comma separated or repeated.
    #[arg(long, short, required = true, value_delimiter = ',')]
    pub column: Vec<String>,
    /// Welch segment length [s], (0, 1e6]; at least 4 samples and at most the record.
    /// The frequency resolution is 1/segment.
    #[arg(long, default_value = "10", value_parser = float_above(0.0, 1e6, "s"))]
    pub segment: f64,
    /// Overlap between segments as a fraction of the segment [-], [0, 0.99].
    #[arg(long, default_value = "0.5", value_parser = float_in(0.0, 0.99, "-"))]
    pub overlap: f64,
    /// Segment window (taper).
    #[arg(long, visible_alias = "window", value_enum, default_value = "hann")]
    pub taper: Taper,
    /// Per-segment detrending.
    #[arg(long, value_enum, default_value = "constant")]
    pub detrend: DetrendChoice,
}

/// Scale normalisation of the CWT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum NormChoice {
    /// 1/√s (PyWavelets).
    L2,
    /// 1/s (amplitude preserving: a complex Morlet gives A/2 for A·sin).
    L1,
}

/// Edge treatment of the CWT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EdgeChoice {
    /// Mirror the record about its ends.
    Symmetric,
    /// Zeros outside the record (PyWavelets).
    Zero,
}

/// Part of the coefficient that feeds the variance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PartChoice {
    /// Real part (the coefficient itself for the real Morlet).
    Real,
    /// Modulus |W| (the envelope, for the complex Morlet).
    Magnitude,
}

/// Arguments of `analyze wavelet`.
#[derive(Debug, Args)]
pub struct WaveletArgs {
    /// Input and output.
    #[command(flatten)]
    pub io: IoArgs,
    /// Column(s) to analyse, comma separated or repeated.
    #[arg(long, short, required = true, value_delimiter = ',')]
    pub column: Vec<String>,
    /// Mother wavelet: morlet (PyWavelets 'morl', f_c = 0.8125), cmor (complex Morlet with
    /// --bandwidth and --centre-frequency) or cmorB-C (e.g. cmor1.5-1.0).
    #[arg(long, default_value = "morlet", value_parser = parse_wavelet_name)]
    pub wavelet: WaveletName,
    /// Complex Morlet bandwidth B [-], (0, 100]; default 1.5 (with --wavelet cmor).
    #[arg(long, value_parser = float_above(0.0, 100.0, "-"))]
    pub bandwidth: Option<f64>,
    /// Complex Morlet centre frequency C [cycles per wavelet unit], (0, 100]; default 1.0
    /// (with --wavelet cmor).
    #[arg(long, value_parser = float_above(0.0, 100.0, "-"))]
    pub centre_frequency: Option<f64>,
    /// Number of scales [-], 1–200, geometric in pseudo-frequency from --max-frequency
    /// (scale 1) down to --min-frequency (last scale). Default set: the library's, 20 scales
    /// from 10 Hz to 0.2 Hz (the paper uses 20 scales and shows the 16th).
    #[arg(long, default_value = "20", value_parser = clap::value_parser!(u32).range(1..=200))]
    pub scales: u32,
    /// Lowest pseudo-frequency of the scale set [Hz], (0, 1e6].
    #[arg(long, default_value = "0.2", value_parser = float_above(0.0, 1e6, "Hz"))]
    pub min_frequency: f64,
    /// Highest pseudo-frequency of the scale set [Hz], (0, 1e6], at most Nyquist.
    #[arg(long, default_value = "10", value_parser = float_above(0.0, 1e6, "Hz"))]
    pub max_frequency: f64,
    /// Explicit scales in samples (comma separated, each ≥ 0.1), instead of the geometric
    /// set; scale K is the K-th value given.
    #[arg(long, value_delimiter = ',', value_parser = float_in(0.1, 1e9, "samples"))]
    pub scale_samples: Option<Vec<f64>>,
    /// Scale to write, 1-based (the paper's 16th scale is 0.456 Hz with the default set).
    #[arg(long, default_value = "16", value_parser = clap::value_parser!(u32).range(1..))]
    pub scale_index: u32,
    /// Write every scale instead of --scale-index.
    #[arg(long)]
    pub all_scales: bool,
    /// Trailing moving-variance window [s], (0, 1e6]; at least 2 samples and at most the
    /// record. Delay of the centred reading: (window − Ts)/2.
    #[arg(long, default_value = "3", value_parser = float_above(0.0, 1e6, "s"))]
    pub variance_window: f64,
    /// Divide the coefficient by this known irregularity rms [m], (0, 1], before the
    /// variance (the paper's Figure 6 variant); the variance is then in (unit/m)².
    #[arg(long, value_parser = float_above(0.0, 1.0, "m"))]
    pub irregularity_rms: Option<f64>,
    /// Which part of the coefficient is written and feeds the variance.
    #[arg(long, value_enum, default_value = "real")]
    pub part: PartChoice,
    /// Scale normalisation.
    #[arg(long, value_enum, default_value = "l2")]
    pub normalisation: NormChoice,
    /// Edge treatment.
    #[arg(long, value_enum, default_value = "symmetric")]
    pub edge: EdgeChoice,
    /// Kernel support half-width B [wavelet units], 1–64: the kernel covers |t| ≤ B
    /// (ignored with --kernel pywavelets, whose bound is 8).
    #[arg(long, default_value = "8", value_parser = float_in(1.0, 64.0, "-"))]
    pub support: f64,
    /// Kernel construction: point (the wavelet sampled at whole samples) or pywavelets
    /// (PyWavelets' integrated-and-differentiated kernel; with --edge zero this reproduces
    /// pywt.cwt to rounding).
    #[arg(long, value_enum, default_value = "point")]
    pub kernel: KernelChoice,
}

/// Kernel construction of the CWT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum KernelChoice {
    /// The wavelet sampled at integer sample offsets.
    Point,
    /// PyWavelets' kernel (centred half a sample early).
    Pywavelets,
}

/// A wavelet as named on the command line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WaveletName {
    /// Real Morlet.
    Morlet,
    /// Complex Morlet; `None` parts come from --bandwidth / --centre-frequency.
    Cmor(Option<(f64, f64)>),
}

fn parse_wavelet_name(s: &str) -> Result<WaveletName, String> {
    let bad = || format!("'{s}': use morlet, cmor, or cmorB-C with B, C > 0 (e.g. cmor1.5-1.0)");
    match s {
        "morlet" | "morl" => Ok(WaveletName::Morlet),
        "cmor" => Ok(WaveletName::Cmor(None)),
        _ => {
            let rest = s.strip_prefix("cmor").ok_or_else(bad)?;
            let (b, c) = rest.split_once('-').ok_or_else(bad)?;
            let b: f64 = b.parse().map_err(|_| bad())?;
            let c: f64 = c.parse().map_err(|_| bad())?;
            if !(b.is_finite() && b > 0.0 && c.is_finite() && c > 0.0) {
                return Err(bad());
            }
            Ok(WaveletName::Cmor(Some((b, c))))
        }
    }
}

/// Arguments of `analyze regressor`.
#[derive(Debug, Args)]
pub struct RegressorArgs {
    /// Input and output.
    #[command(flatten)]
    pub io: IoArgs,
    /// Column(s) to analyse, comma separated or repeated.
    #[arg(long, short, required = true, value_delimiter = ',')]
    pub column: Vec<String>,
    /// AR model order n [-], 1–8 (the paper: 1).
    #[arg(long, default_value = "1", value_parser = clap::value_parser!(u32).range(1..=8))]
    pub order: u32,
    /// Regression window [s], (0, 1e6]: the number of equations × Ts; at least n + 1
    /// equations, and the record needs window + n samples.
    #[arg(long, default_value = "5", value_parser = float_above(0.0, 1e6, "s"))]
    pub window: f64,
    /// Moving average of the eigenvalue's real part [s], (0, 1e6]; at least 1 sample.
    #[arg(long, default_value = "2", value_parser = float_above(0.0, 1e6, "s"))]
    pub average: f64,
    /// Singular windows (e.g. a stretch of zeros): stop with an error, or hold the previous
    /// estimate.
    #[arg(long, value_enum, default_value = "error")]
    pub singular: SingularChoice,
    /// Also write the coefficients θ1 … θn as <col>_ar_theta<k> [-].
    #[arg(long)]
    pub coefficients: bool,
}

/// Which traction fits to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FitChoice {
    /// Lateral fit only (f22).
    Lateral,
    /// Yaw fit only (f11).
    Yaw,
    /// Both.
    Both,
}

/// Arguments of `analyze traction`.
#[derive(Debug, Args)]
pub struct TractionArgs {
    /// Input and output.
    #[command(flatten)]
    pub io: IoArgs,
    /// Wheelset 1–4 (from the front): sets the default column names ws<i>_….
    #[arg(long, default_value = "1", value_parser = clap::value_parser!(u8).range(1..=4))]
    pub wheelset: u8,
    /// Lateral force F column [N]. Default ws<i>_force_lat_est_n (ws<i>_force_lat_true_n
    /// with --truth-forces).
    #[arg(long)]
    pub force: Option<String>,
    /// Yaw torque M column [N·m]. Default ws<i>_torque_yaw_est_nm
    /// (ws<i>_torque_yaw_true_nm with --truth-forces).
    #[arg(long)]
    pub torque: Option<String>,
    /// Use the simulate truth forces ws<i>_force_lat_true_n / ws<i>_torque_yaw_true_nm as
    /// the defaults of --force / --torque.
    #[arg(long)]
    pub truth_forces: bool,
    /// Lateral velocity ẏ column [m/s]. Default ws<i>_lat_vel_true_mps.
    #[arg(long)]
    pub lat_vel: Option<String>,
    /// Yaw angle ψ column [rad]. Default ws<i>_yaw_true_rad.
    #[arg(long)]
    pub yaw: Option<String>,
    /// Yaw rate ψ̇ column [rad/s]. Default ws<i>_yaw_rate_true_radps.
    #[arg(long)]
    pub yaw_rate: Option<String>,
    /// Lateral displacement y column [m]. Default ws<i>_lat_true_m.
    #[arg(long)]
    pub lat: Option<String>,
    /// Alignment irregularity d at the wheelset column [m]. Default ws<i>_irregularity_m.
    #[arg(long)]
    pub irregularity: Option<String>,
    /// Standalone mode: make ẏ and ψ by band-limited integration of the wheelset's own
    /// accelerometer and gyro (the force goes through the matching high-pass); only the
    /// lateral fit (f22) is possible.
    #[arg(long)]
    pub from_sensors: bool,
    /// Lateral accelerometer column for --from-sensors [m/s²]. Default ws<i>_acc_lat_mps2.
    #[arg(long)]
    pub acc_lat: Option<String>,
    /// Yaw gyro column for --from-sensors [rad/s]. Default ws<i>_yaw_rate_radps.
    #[arg(long)]
    pub gyro: Option<String>,
    /// High-pass corner of the band-limited integration [Hz], (0, 100]; below a tenth of
    /// Nyquist.
    #[arg(long, default_value = "0.1", value_parser = float_above(0.0, 100.0, "Hz"))]
    pub corner: f64,
    /// Fits to run. Default both (lateral with --from-sensors).
    #[arg(long, value_enum)]
    pub fit: Option<FitChoice>,
    /// Vehicle TOML for conicity, rolling radius and contact semi-spacing; default the
    /// bundled BR Mk3 (λ 0.15, r0 0.457 m, l 0.75 m).
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Name of the speed column [m/s].
    #[arg(long, default_value = "speed_mps")]
    pub speed_column: String,
    /// Constant speed V [m/s], (0, 200], instead of the speed column.
    #[arg(long, value_parser = float_above(0.0, 200.0, "m/s"))]
    pub speed: Option<f64>,
    /// Regression window [s], (0, 1e6]; at least 2 samples and at most the record.
    #[arg(long, default_value = "5", value_parser = float_above(0.0, 1e6, "s"))]
    pub window: f64,
    /// Singular windows: stop with an error, or hold the previous estimate.
    #[arg(long, value_enum, default_value = "error")]
    pub singular: SingularChoice,
}

/// Arguments of `analyze compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Input and output (the CSV is written only with --window).
    #[command(flatten)]
    pub io: IoArgs,
    /// Reference ("measured", e.g. the truth) column.
    #[arg(long, short)]
    pub reference: String,
    /// Compared ("computed", e.g. the estimate) column.
    #[arg(long, short)]
    pub column: String,
    /// Trailing window of the moving metrics [s], (0, 1e6]; at least 2 samples and at most
    /// the record. Without it only the whole-record figures are printed.
    #[arg(long, value_parser = float_above(0.0, 1e6, "s"))]
    pub window: Option<f64>,
}

/// Arguments of `analyze pca`.
#[derive(Debug, Args)]
pub struct PcaArgs {
    /// Input and output.
    #[command(flatten)]
    pub io: IoArgs,
    /// Columns (channels), comma separated or repeated.
    #[arg(long, short, required = true, value_delimiter = ',')]
    pub column: Vec<String>,
    /// Divide each centred channel by its standard deviation (correlation PCA) instead of
    /// centring only (covariance PCA).
    #[arg(long)]
    pub standardise: bool,
    /// Also write the scores (time_s, pc1_score … pcp_score) to this CSV file, or - for
    /// standard output when --output is a file. Written atomically.
    #[arg(long)]
    pub scores: Option<String>,
}

/// Runs the command.
pub fn run(args: &AnalyzeArgs) -> Result<()> {
    match &args.method {
        Method::Psd(a) => run_psd(a),
        Method::Wavelet(a) => run_wavelet(a),
        Method::Regressor(a) => run_regressor(a),
        Method::Traction(a) => run_traction(a),
        Method::Compare(a) => run_compare(a),
        Method::Pca(a) => run_pca(a),
    }
}

// ---------------------------------------------------------------------------------------
// Reading, checking and writing
// ---------------------------------------------------------------------------------------

/// Columns read from the input, all finite, with the source's name for messages.
struct Table {
    source: String,
    cols: Columns,
}

impl Table {
    /// Reads `wanted` (duplicates allowed) and refuses NaN/infinity, naming the line, the
    /// column and the cell's text.
    fn read(input: &str, wanted: &[&str]) -> Result<Self> {
        let mut reader = ColumnReader::open(input, wanted)?;
        let source = reader.name().to_string();
        // File column of each wanted name (all present: `open` checked), for the raw text.
        let file_index: Vec<usize> = wanted
            .iter()
            .map(|w| reader.headers().iter().position(|h| h == w).unwrap_or(0))
            .collect();
        let mut data = vec![Vec::new(); wanted.len()];
        let mut lines = Vec::new();
        let mut row = vec![0.0; wanted.len()];
        while let Some(line) = reader.next_row(&mut row)? {
            for (j, v) in row.iter().enumerate() {
                if !v.is_finite() {
                    bail!(
                        "{source}: line {line}, column '{}': '{}' is not a finite number; analyze needs finite values (fill or cut the gap first)",
                        wanted[j],
                        reader.text(file_index[j])
                    );
                }
                data[j].push(*v);
            }
            lines.push(line);
        }
        if lines.is_empty() {
            bail!("{source}: no data rows after the header");
        }
        Ok(Self {
            source,
            cols: Columns {
                names: wanted.iter().map(|w| w.to_string()).collect(),
                data,
                lines,
            },
        })
    }

    fn len(&self) -> usize {
        self.cols.lines.len()
    }

    fn col(&self, i: usize) -> &[f64] {
        &self.cols.data[i]
    }

    /// The uniform sample interval of column `i` (the time column), s.
    fn interval(&self, i: usize) -> Result<f64> {
        Ok(uniform_interval(
            &self.source,
            &self.cols.data[i],
            &self.cols.lines,
        )?)
    }

    /// "line L, time_s = T s" of sample `k`, for messages.
    fn locate(&self, k: usize, time: Option<&[f64]>) -> String {
        let line = self
            .cols
            .lines
            .get(k)
            .map_or_else(|| "?".to_string(), |l| l.to_string());
        match time.and_then(|t| t.get(k)) {
            Some(t) => format!("line {line}, time_s = {t} s"),
            None => format!("line {line}"),
        }
    }
}

/// A window in seconds as whole samples (rounded, as the library rounds), checked against
/// the record length and a minimum.
fn window_samples(
    flag: &str,
    value_s: f64,
    ts: f64,
    record: usize,
    min: usize,
    why_min: &str,
) -> Result<usize> {
    let samples_f = (value_s / ts).round();
    let samples = if samples_f >= 1e12 {
        usize::MAX
    } else {
        samples_f as usize
    };
    if samples > record {
        bail!(
            "{flag} {value_s} s is {samples_f} samples at Ts = {ts} s, longer than the record ({record} samples, {} s)",
            record as f64 * ts
        );
    }
    if samples < min {
        bail!(
            "{flag} {value_s} s is {samples} samples at Ts = {ts} s; {why_min} needs at least {min}"
        );
    }
    Ok(samples)
}

/// Turns a library error into a message in terms of the input (line and time of a sample).
fn explain(e: PostprocError, table: &Table, time: Option<&[f64]>, what: &str) -> anyhow::Error {
    match e {
        PostprocError::SingularWindow {
            what: regression,
            start_sample,
            ..
        } => anyhow!(
            "{what}: singular regression ({regression}) in the window starting at sample {start_sample} ({}): the regressors are zero or linearly dependent there; use --singular hold to keep the previous window's estimate",
            table.locate(start_sample, time)
        ),
        PostprocError::Degenerate {
            what: signal,
            quantity,
            start_sample,
        } => anyhow!(
            "{what}: {signal} has zero {quantity} in the window starting at sample {start_sample} ({}); the metric is undefined there",
            table.locate(start_sample, time)
        ),
        PostprocError::NonFiniteInput {
            what: signal,
            index,
        } => anyhow!(
            "{what}: {signal} is not finite at sample {index} ({})",
            table.locate(index, time)
        ),
        other => anyhow::Error::new(other).context(what.to_string()),
    }
}

/// Writes equal-length columns as CSV to `target`, atomically.
fn write_columns(target: &OutputTarget, header: &[String], cols: &[&[f64]]) -> Result<()> {
    let rows = cols.first().map_or(0, |c| c.len());
    let mut out = Output::open(target)?;
    {
        let mut w = csv::Writer::from_writer(&mut out);
        w.write_record(header)?;
        let mut buf = String::new();
        for r in 0..rows {
            for c in cols {
                format_value(c[r], &mut buf);
                w.write_field(&buf)?;
            }
            w.write_record(None::<&[u8]>)?;
        }
        w.flush()?;
    }
    Ok(out.commit()?)
}

/// Writes `v` into `buf` (cleared first) as the shortest text that reads back as the same
/// f64: plain decimals for magnitudes in [1e-5, 1e15) and zero, exponent notation
/// otherwise (so 1e-20 is not written as 20 zeros). Negative zero is written as 0.
fn format_value(v: f64, buf: &mut String) {
    buf.clear();
    let v = v + 0.0;
    let a = v.abs();
    if a == 0.0 || (1e-5..1e15).contains(&a) {
        let _ = write!(buf, "{v}");
    } else {
        let _ = write!(buf, "{v:e}");
    }
}

/// Median of a slice (copy; for summaries only).
fn median(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

// ---------------------------------------------------------------------------------------
// psd
// ---------------------------------------------------------------------------------------

fn run_psd(a: &PsdArgs) -> Result<()> {
    use postproc::psd::{Detrend, WelchParams, WelchPlan, WindowKind};
    let mut wanted: Vec<&str> = vec![a.io.time_column.as_str()];
    wanted.extend(a.column.iter().map(String::as_str));
    let table = Table::read(&a.io.input, &wanted)?;
    let ts = table.interval(0)?;
    let n = table.len();
    window_samples("--segment", a.segment, ts, n, 4, "a Welch segment")?;
    let params = WelchParams {
        segment_s: a.segment,
        overlap_fraction: a.overlap,
        window: match a.taper {
            Taper::Hann => WindowKind::Hann,
            Taper::Hamming => WindowKind::Hamming,
            Taper::Rectangular => WindowKind::Rectangular,
        },
        detrend: match a.detrend {
            DetrendChoice::Constant => Detrend::Constant,
            DetrendChoice::None => Detrend::None,
        },
    };
    let mut plan = WelchPlan::new(&params, ts).context("psd")?;
    let freqs = plan.frequencies_hz();
    let mut psds = Vec::with_capacity(a.column.len());
    for (k, name) in a.column.iter().enumerate() {
        let mut p = vec![0.0; plan.n_bins()];
        plan.psd_into(table.col(k + 1), &mut p)
            .map_err(|e| explain(e, &table, Some(table.col(0)), &format!("psd of {name}")))?;
        psds.push(p);
    }
    let mut header = vec!["frequency_hz".to_string()];
    header.extend(a.column.iter().map(|c| format!("{c}_psd")));
    let mut cols: Vec<&[f64]> = vec![&freqs];
    cols.extend(psds.iter().map(Vec::as_slice));
    write_columns(&OutputTarget::parse(&a.io.output), &header, &cols)?;
    if !a.io.quiet {
        eprintln!(
            "psd: {} segments of {} samples ({} s), overlap {} samples, resolution {} Hz",
            plan.n_segments(n),
            plan.segment_samples(),
            plan.segment_samples() as f64 * ts,
            plan.overlap_samples(),
            1.0 / (plan.segment_samples() as f64 * ts)
        );
        for (name, p) in a.column.iter().zip(&psds) {
            let k = (1..p.len())
                .max_by(|&i, &j| p[i].total_cmp(&p[j]))
                .unwrap_or(0);
            eprintln!(
                "  {name}: peak {} unit²/Hz at {} Hz (DC excluded)",
                p[k], freqs[k]
            );
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// wavelet
// ---------------------------------------------------------------------------------------

fn run_wavelet(a: &WaveletArgs) -> Result<()> {
    let wavelet = match a.wavelet {
        WaveletName::Morlet => {
            if a.bandwidth.is_some() || a.centre_frequency.is_some() {
                bail!("--bandwidth and --centre-frequency apply to --wavelet cmor only");
            }
            Wavelet::Morlet
        }
        WaveletName::Cmor(Some((b, c))) => {
            if a.bandwidth.is_some() || a.centre_frequency.is_some() {
                bail!(
                    "--wavelet cmorB-C already sets B and C; use --wavelet cmor with --bandwidth and --centre-frequency, or one of them"
                );
            }
            Wavelet::ComplexMorlet {
                bandwidth: b,
                centre_frequency: c,
            }
        }
        WaveletName::Cmor(None) => Wavelet::ComplexMorlet {
            bandwidth: a.bandwidth.unwrap_or(1.5),
            centre_frequency: a.centre_frequency.unwrap_or(1.0),
        },
    };
    let scales = match &a.scale_samples {
        Some(s) => ScaleSet::Samples(s.clone()),
        None => {
            if a.min_frequency > a.max_frequency {
                bail!(
                    "--min-frequency {} Hz is above --max-frequency {} Hz",
                    a.min_frequency,
                    a.max_frequency
                );
            }
            ScaleSet::Geometric {
                count: a.scales as usize,
                min_frequency_hz: a.min_frequency,
                max_frequency_hz: a.max_frequency,
            }
        }
    };
    let params = CwtParams {
        wavelet,
        scales,
        normalisation: match a.normalisation {
            NormChoice::L2 => Normalisation::L2,
            NormChoice::L1 => Normalisation::L1,
        },
        edge: match a.edge {
            EdgeChoice::Symmetric => EdgeMode::Symmetric,
            EdgeChoice::Zero => EdgeMode::Zero,
        },
        support_half_width: a.support,
        sampling: match a.kernel {
            KernelChoice::Point => KernelSampling::Point,
            KernelChoice::Pywavelets => KernelSampling::PyWavelets,
        },
    };
    let part = match a.part {
        PartChoice::Real => CoefficientPart::Real,
        PartChoice::Magnitude => CoefficientPart::Magnitude,
    };

    let mut wanted: Vec<&str> = vec![a.io.time_column.as_str()];
    wanted.extend(a.column.iter().map(String::as_str));
    let table = Table::read(&a.io.input, &wanted)?;
    let ts = table.interval(0)?;
    let n = table.len();
    let time = table.col(0);
    let var_w = window_samples(
        "--variance-window",
        a.variance_window,
        ts,
        n,
        2,
        "a moving variance",
    )?;
    let mut plan = CwtPlan::new(&params, ts, n).map_err(|e| match e {
        PostprocError::ParameterOutOfRange {
            parameter: "max_frequency_hz",
            value,
            ..
        } => anyhow!(
            "--max-frequency {value} Hz is above the Nyquist frequency {} Hz of this record (Ts = {ts} s)",
            0.5 / ts
        ),
        other => anyhow::Error::new(other).context("wavelet"),
    })?;
    let count = plan.n_scales();
    let k_sel = a.scale_index as usize;
    if !a.all_scales && k_sel > count {
        bail!(
            "--scale-index {k_sel} is out of range: the scale set has {count} scales (1 to {count})"
        );
    }
    let chosen: Vec<usize> = if a.all_scales {
        (0..count).collect()
    } else {
        vec![k_sel - 1]
    };
    let inv_rms = a.irregularity_rms.map_or(1.0, |r| 1.0 / r);
    let mut stats = MovingStats::with_window_samples(var_w, VarianceNormalisation::Population);

    let mut header = vec![a.io.time_column.clone()];
    let mut outputs: Vec<Vec<f64>> = Vec::new();
    let mut coef = vec![Default::default(); n];
    for (ci, name) in a.column.iter().enumerate() {
        let x = table.col(ci + 1);
        let all = if a.all_scales {
            Some(
                plan.transform(x)
                    .map_err(|e| explain(e, &table, Some(time), &format!("wavelet of {name}")))?,
            )
        } else {
            plan.scale_into(x, k_sel - 1, &mut coef)
                .map_err(|e| explain(e, &table, Some(time), &format!("wavelet of {name}")))?;
            None
        };
        for &k in &chosen {
            let w: &[_] = match &all {
                Some(all) => &all[k * n..(k + 1) * n],
                None => &coef,
            };
            let mut c_out = vec![0.0; n];
            let mut v_out = vec![0.0; n];
            stats.reset();
            for ((c, co), vo) in w.iter().zip(c_out.iter_mut()).zip(v_out.iter_mut()) {
                let v = match part {
                    CoefficientPart::Magnitude => c.norm(),
                    _ => c.re,
                } * inv_rms;
                *co = v;
                *vo = stats.push(v).variance;
            }
            header.push(format!("{name}_cwt_s{}", k + 1));
            header.push(format!("{name}_cwt_var_s{}", k + 1));
            outputs.push(c_out);
            outputs.push(v_out);
        }
    }
    let mut cols: Vec<&[f64]> = vec![time];
    cols.extend(outputs.iter().map(Vec::as_slice));
    write_columns(&OutputTarget::parse(&a.io.output), &header, &cols)?;
    if !a.io.quiet {
        let freqs = plan.frequencies_hz();
        eprintln!(
            "wavelet: {count} scales, variance window {var_w} samples ({} s){}",
            var_w as f64 * ts,
            a.irregularity_rms
                .map_or_else(String::new, |r| format!(", coefficients divided by {r} m"))
        );
        for (k, (s, f)) in plan.scales_samples().iter().zip(&freqs).enumerate() {
            let mark = if chosen.contains(&k) { " *" } else { "" };
            eprintln!(
                "  scale {:>3}: {s:.4} samples, pseudo-frequency {f:.6} Hz{mark}",
                k + 1
            );
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// regressor
// ---------------------------------------------------------------------------------------

fn run_regressor(a: &RegressorArgs) -> Result<()> {
    use postproc::ar::{ArIdentifier, ArParams};
    let mut wanted: Vec<&str> = vec![a.io.time_column.as_str()];
    wanted.extend(a.column.iter().map(String::as_str));
    let table = Table::read(&a.io.input, &wanted)?;
    let ts = table.interval(0)?;
    let n = table.len();
    let time = table.col(0);
    let order = a.order as usize;
    let w = window_samples(
        "--window",
        a.window,
        ts,
        n,
        order + 1,
        &format!("an AR({order}) fit (order + 1 equations)"),
    )?;
    if n < w + order {
        bail!(
            "too few samples for the order: the record has {n} samples; an AR({order}) fit over a {w}-sample window needs at least {} (window + order); shorten --window or lower --order",
            w + order
        );
    }
    window_samples("--average", a.average, ts, n, 1, "a moving average")?;
    let params = ArParams {
        order,
        window_s: a.window,
        average_s: a.average,
        singular: a.singular.policy(),
    };
    let mut id = ArIdentifier::new(&params, ts).context("regressor")?;
    let mut header = vec![a.io.time_column.clone()];
    let mut outputs: Vec<Vec<f64>> = Vec::new();
    for (ci, name) in a.column.iter().enumerate() {
        let mut re = vec![0.0; n];
        let mut avg = vec![0.0; n];
        let mut theta = if a.coefficients {
            Some(vec![0.0; n * order])
        } else {
            None
        };
        let summary = id
            .process_into(table.col(ci + 1), &mut re, &mut avg, theta.as_deref_mut())
            .map_err(|e| explain(e, &table, Some(time), &format!("regressor on {name}")))?;
        header.push(format!("{name}_ar_eig_re_per_s"));
        header.push(format!("{name}_ar_eig_re_avg_per_s"));
        if !a.io.quiet {
            eprintln!(
                "regressor {name}: AR({order}), {w} equations per window, first complete window ends at sample {} ({}), {} singular windows held; median Re λ {} 1/s",
                summary.first_valid_sample,
                table.locate(summary.first_valid_sample, Some(time)),
                summary.singular_windows,
                median(&re[summary.first_valid_sample..])
            );
        }
        outputs.push(re);
        outputs.push(avg);
        if let Some(th) = theta {
            for k in 0..order {
                header.push(format!("{name}_ar_theta{}", k + 1));
                outputs.push(th.iter().skip(k).step_by(order).copied().collect());
            }
        }
    }
    let mut cols: Vec<&[f64]> = vec![time];
    cols.extend(outputs.iter().map(Vec::as_slice));
    write_columns(&OutputTarget::parse(&a.io.output), &header, &cols)
}

// ---------------------------------------------------------------------------------------
// traction
// ---------------------------------------------------------------------------------------

fn run_traction(a: &TractionArgs) -> Result<()> {
    use postproc::traction::{
        BandLimitedIntegrator, IntegratorParams, LateralInputs, LateralSeries, TractionIdentifier,
        TractionParams, YawInputs, YawSeries,
    };
    let i = a.wheelset;
    let fit = match (a.fit, a.from_sensors) {
        (Some(FitChoice::Yaw | FitChoice::Both), true) => bail!(
            "--from-sensors gives ẏ and ψ only; the yaw fit (f11) needs y − d, which the sensors do not give: use --fit lateral (the default in this mode)"
        ),
        (Some(f), _) => f,
        (None, true) => FitChoice::Lateral,
        (None, false) => FitChoice::Both,
    };
    let lateral = matches!(fit, FitChoice::Lateral | FitChoice::Both);
    let yaw = matches!(fit, FitChoice::Yaw | FitChoice::Both);
    let pick = |given: &Option<String>, default: String| given.clone().unwrap_or(default);
    let (f_default, m_default) = if a.truth_forces {
        (
            format!("ws{i}_force_lat_true_n"),
            format!("ws{i}_torque_yaw_true_nm"),
        )
    } else {
        (
            format!("ws{i}_force_lat_est_n"),
            format!("ws{i}_torque_yaw_est_nm"),
        )
    };

    // Column list: time, [speed], then the fit's own columns.
    let mut names: Vec<String> = vec![a.io.time_column.clone()];
    let speed_idx = if a.speed.is_none() {
        names.push(a.speed_column.clone());
        Some(names.len() - 1)
    } else {
        None
    };
    let add = |names: &mut Vec<String>, s: String| {
        names.push(s);
        names.len() - 1
    };
    let lat_cols = if lateral {
        let f = add(&mut names, pick(&a.force, f_default));
        if a.from_sensors {
            let acc = add(&mut names, pick(&a.acc_lat, format!("ws{i}_acc_lat_mps2")));
            let gyro = add(&mut names, pick(&a.gyro, format!("ws{i}_yaw_rate_radps")));
            Some((f, acc, gyro))
        } else {
            let v = add(
                &mut names,
                pick(&a.lat_vel, format!("ws{i}_lat_vel_true_mps")),
            );
            let p = add(&mut names, pick(&a.yaw, format!("ws{i}_yaw_true_rad")));
            Some((f, v, p))
        }
    } else {
        None
    };
    let yaw_cols = if yaw {
        let m = add(&mut names, pick(&a.torque, m_default));
        let r = add(
            &mut names,
            pick(&a.yaw_rate, format!("ws{i}_yaw_rate_true_radps")),
        );
        let y = add(&mut names, pick(&a.lat, format!("ws{i}_lat_true_m")));
        let d = add(
            &mut names,
            pick(&a.irregularity, format!("ws{i}_irregularity_m")),
        );
        Some((m, r, y, d))
    } else {
        None
    };

    let vehicle = match &a.vehicle {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read vehicle file {}", p.display()))?;
            vehicle_dynamics::VehicleParams::from_toml_str(&text)
                .with_context(|| format!("in vehicle file {}", p.display()))?
        }
        None => vehicle_dynamics::VehicleParams::mk3(),
    };
    let g = vehicle.geometry;

    let wanted: Vec<&str> = names.iter().map(String::as_str).collect();
    let table = Table::read(&a.io.input, &wanted)?;
    let ts = table.interval(0)?;
    let n = table.len();
    let time = table.col(0);
    window_samples("--window", a.window, ts, n, 2, "a two-parameter fit")?;

    let speed = match (a.speed, speed_idx) {
        (Some(v), _) => v,
        (None, Some(k)) => {
            let v = table.col(k);
            let mean = v.iter().sum::<f64>() / n as f64;
            let (lo, hi) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                    (l.min(x), h.max(x))
                });
            if mean.is_nan() || mean <= 0.0 {
                bail!(
                    "{}: column '{}' has mean {mean} m/s; the traction fit needs a positive speed (or give --speed)",
                    table.source,
                    a.speed_column
                );
            }
            if (hi - mean).abs().max((mean - lo).abs()) > 0.02 * mean {
                bail!(
                    "{}: column '{}' runs from {lo} to {hi} m/s, more than 2 % about its mean {mean} m/s; the traction fit assumes a constant speed: cut the record or give --speed",
                    table.source,
                    a.speed_column
                );
            }
            mean
        }
        (None, None) => bail!("no speed: give --speed or a speed column"),
    };
    let params = TractionParams {
        window_s: a.window,
        singular: a.singular.policy(),
        ..TractionParams::new(
            speed,
            g.conicity,
            g.rolling_radius_m,
            g.contact_semi_spacing_m,
        )
    };
    let mut id = TractionIdentifier::new(&params, ts).context("traction")?;

    let mut header = vec![a.io.time_column.clone()];
    let mut outputs: Vec<Vec<f64>> = Vec::new();
    let mut summary = Vec::new();
    if let Some((f, c1, c2)) = lat_cols {
        let mut out = LateralSeries::zeros(n);
        let first = if a.from_sensors {
            let integ = BandLimitedIntegrator::new(
                &IntegratorParams {
                    corner_hz: a.corner,
                },
                ts,
            )
            .map_err(|e| match e {
                PostprocError::ParameterOutOfRange { value, .. } => anyhow!(
                    "--corner {value} Hz must be below a tenth of the Nyquist frequency ({} Hz at Ts = {ts} s)",
                    0.05 / ts
                ),
                other => anyhow::Error::new(other),
            })?;
            let (mut ydot, mut psi, mut f_hp) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            integ
                .kinematics_into(table.col(c1), table.col(c2), &mut ydot, &mut psi)
                .context("band-limited integration")?;
            integ
                .high_pass_only(table.col(f), &mut f_hp)
                .context("high-pass of the force")?;
            id.lateral_into(
                &LateralInputs {
                    lateral_force_n: &f_hp,
                    lateral_velocity_mps: &ydot,
                    yaw_angle_rad: &psi,
                },
                &mut out,
            )
        } else {
            id.lateral_into(
                &LateralInputs {
                    lateral_force_n: table.col(f),
                    lateral_velocity_mps: table.col(c1),
                    yaw_angle_rad: table.col(c2),
                },
                &mut out,
            )
        }
        .map_err(|e| explain(e, &table, Some(time), "traction, lateral fit"))?;
        summary.push(format!(
            "f22: median {} N (−θ1·V/2), {} N (θ2/2), consistency {}",
            median(&out.f22_from_velocity_n[first..]),
            median(&out.f22_from_yaw_n[first..]),
            median(&out.f22_consistency[first..])
        ));
        header.extend(["f22_a_n", "f22_b_n", "f22_consistency"].map(String::from));
        outputs.push(out.f22_from_velocity_n);
        outputs.push(out.f22_from_yaw_n);
        outputs.push(out.f22_consistency);
    }
    if let Some((m, r, y, d)) = yaw_cols {
        let mut out = YawSeries::zeros(n);
        let first = id
            .yaw_into(
                &YawInputs {
                    yaw_torque_nm: table.col(m),
                    yaw_rate_radps: table.col(r),
                    lateral_displacement_m: table.col(y),
                    irregularity_m: table.col(d),
                },
                &mut out,
            )
            .map_err(|e| explain(e, &table, Some(time), "traction, yaw fit"))?;
        summary.push(format!(
            "f11: median {} N (−θ3·V/(2l²)), {} N (−θ4·r0/(2λl)), consistency {}",
            median(&out.f11_from_yaw_rate_n[first..]),
            median(&out.f11_from_displacement_n[first..]),
            median(&out.f11_consistency[first..])
        ));
        header.extend(["f11_a_n", "f11_b_n", "f11_consistency"].map(String::from));
        outputs.push(out.f11_from_yaw_rate_n);
        outputs.push(out.f11_from_displacement_n);
        outputs.push(out.f11_consistency);
    } else {
        summary.push(
            "f11: unavailable (the yaw fit needs y − d; not run with --from-sensors or --fit lateral)"
                .to_string(),
        );
    }
    let mut cols: Vec<&[f64]> = vec![time];
    cols.extend(outputs.iter().map(Vec::as_slice));
    write_columns(&OutputTarget::parse(&a.io.output), &header, &cols)?;
    if !a.io.quiet {
        eprintln!(
            "traction: wheelset {i}, V = {speed} m/s, λ = {}, r0 = {} m, l = {} m ({}), window {} s{}",
            g.conicity,
            g.rolling_radius_m,
            g.contact_semi_spacing_m,
            vehicle.name,
            id.window_samples() as f64 * ts,
            if a.from_sensors {
                format!(", ẏ and ψ from the sensors (corner {} Hz)", a.corner)
            } else {
                String::new()
            }
        );
        for s in summary {
            eprintln!("  {s}");
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// compare
// ---------------------------------------------------------------------------------------

fn run_compare(a: &CompareArgs) -> Result<()> {
    use postproc::metrics::{moving_r_squared_into, r_squared, russell, sprague_geers};
    let target = OutputTarget::parse(&a.io.output);
    if a.window.is_none() && target != OutputTarget::Stdout {
        bail!(
            "--output {} is only written with --window (the moving metrics); the whole-record figures go to standard output",
            a.io.output
        );
    }
    let mut wanted = vec![a.reference.as_str(), a.column.as_str()];
    if a.window.is_some() {
        wanted.push(a.io.time_column.as_str());
    }
    let table = Table::read(&a.io.input, &wanted)?;
    let (m, c) = (table.col(0), table.col(1));
    let time = a.window.map(|_| table.col(2));
    let what = format!("compare {} against {}", a.column, a.reference);
    let r2 = r_squared(m, c).map_err(|e| explain(e, &table, time, &what))?;
    let sg = sprague_geers(m, c).map_err(|e| explain(e, &table, time, &what))?;
    let ru = russell(m, c).map_err(|e| explain(e, &table, time, &what))?;
    let mut text = String::new();
    let _ = writeln!(text, "reference = {}", a.reference);
    let _ = writeln!(text, "column = {}", a.column);
    let _ = writeln!(text, "samples = {}", table.len());
    for (name, v) in [
        ("r_squared", r2),
        ("sprague_geers_m", sg.magnitude),
        ("sprague_geers_p", sg.phase),
        ("sprague_geers_c", sg.comprehensive),
        ("russell_rm", ru.magnitude),
        ("russell_rp", ru.phase),
        ("russell_rc", ru.comprehensive),
    ] {
        let _ = writeln!(text, "{name} = {}", v + 0.0);
    }

    if let (Some(window_s), Some(time)) = (a.window, time) {
        let ts = table.interval(2)?;
        let n = table.len();
        window_samples("--window", window_s, ts, n, 2, "a moving metric")?;
        let mut r2m = vec![0.0; n];
        moving_r_squared_into(m, c, window_s, ts, &mut r2m)
            .map_err(|e| explain(e, &table, Some(time), &what))?;
        let mut sgm = vec![postproc::metrics::SpragueGeers::default(); n];
        postproc::metrics::moving_sprague_geers_into(m, c, window_s, ts, &mut sgm)
            .map_err(|e| explain(e, &table, Some(time), &what))?;
        let mm: Vec<f64> = sgm.iter().map(|g| g.magnitude).collect();
        let pm: Vec<f64> = sgm.iter().map(|g| g.phase).collect();
        let cm: Vec<f64> = sgm.iter().map(|g| g.comprehensive).collect();
        let header = [
            a.io.time_column.as_str(),
            "r_squared_moving",
            "sprague_geers_m_moving",
            "sprague_geers_p_moving",
            "sprague_geers_c_moving",
        ]
        .map(String::from);
        write_columns(&target, &header, &[time, &r2m, &mm, &pm, &cm])?;
        if target == OutputTarget::Stdout {
            eprint!("{text}");
        } else {
            print_stdout(&text)?;
        }
    } else {
        print_stdout(&text)?;
    }
    Ok(())
}

fn print_stdout(text: &str) -> Result<()> {
    let mut out = Output::open(&OutputTarget::Stdout)?;
    out.write_all(text.as_bytes())
        .context("cannot write standard output")?;
    Ok(out.commit()?)
}

// ---------------------------------------------------------------------------------------
// pca
// ---------------------------------------------------------------------------------------

fn run_pca(a: &PcaArgs) -> Result<()> {
    use postproc::pca::{PcaModel, PcaParams, PcaScaling};
    let target = OutputTarget::parse(&a.io.output);
    let scores_target = a.scores.as_deref().map(OutputTarget::parse);
    if target == OutputTarget::Stdout && scores_target == Some(OutputTarget::Stdout) {
        bail!("--output and --scores cannot both be standard output (-)");
    }
    let mut wanted: Vec<&str> = a.column.iter().map(String::as_str).collect();
    if a.scores.is_some() {
        wanted.push(a.io.time_column.as_str());
    }
    let table = Table::read(&a.io.input, &wanted)?;
    let (n, p) = (table.len(), a.column.len());
    let mut flat = Vec::with_capacity(n * p);
    for r in 0..n {
        for j in 0..p {
            flat.push(table.col(j)[r]);
        }
    }
    let record = ndarray::Array2::from_shape_vec((n, p), flat).context("pca record shape")?;
    let params = PcaParams {
        scaling: if a.standardise {
            PcaScaling::Standardised
        } else {
            PcaScaling::Centred
        },
    };
    let model = PcaModel::fit(record.view(), &params).map_err(|e| match e {
        PostprocError::Degenerate { start_sample, .. } => anyhow!(
            "pca: column '{}' is constant and cannot be standardised (drop it or leave out --standardise)",
            a.column.get(start_sample).map_or("?", String::as_str)
        ),
        other => explain(other, &table, None, "pca"),
    })?;
    let component: Vec<f64> = (1..=p).map(|k| k as f64).collect();
    let ev = model.explained_variance.to_vec();
    let evr = model.explained_variance_ratio.to_vec();
    let loadings: Vec<Vec<f64>> = (0..p)
        .map(|i| (0..p).map(|k| model.loadings[(i, k)]).collect())
        .collect();
    let mut header = [
        "component",
        "explained_variance",
        "explained_variance_ratio",
    ]
    .map(String::from)
    .to_vec();
    header.extend(a.column.iter().map(|c| format!("{c}_loading")));
    let mut cols: Vec<&[f64]> = vec![&component, &ev, &evr];
    cols.extend(loadings.iter().map(Vec::as_slice));

    // Prepare the scores before writing anything, so an error leaves no output.
    let scores = if scores_target.is_some() {
        let s = model.scores(record.view()).context("pca scores")?;
        Some((0..p).map(|k| s.column(k).to_vec()).collect::<Vec<_>>())
    } else {
        None
    };
    write_columns(&target, &header, &cols)?;
    if let (Some(st), Some(scores)) = (scores_target, scores) {
        let mut h = vec![a.io.time_column.clone()];
        h.extend((1..=p).map(|k| format!("pc{k}_score")));
        let mut c: Vec<&[f64]> = vec![table.col(p)];
        c.extend(scores.iter().map(Vec::as_slice));
        write_columns(&st, &h, &c)?;
    }
    if !a.io.quiet {
        eprintln!(
            "pca: {n} samples × {p} channels ({}); explained variance ratio: {}",
            if a.standardise {
                "standardised"
            } else {
                "centred"
            },
            evr.iter()
                .map(|v| format!("{v:.6}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(())
}
