//! `adhesion-cli analyze`: the signal methods of `postproc` (PSD, wavelet, regressor,
//! traction, compare, PCA) on columns of any CSV file.
//!
//! Each method turns its arguments into an `adhesion::analysis` configuration, reads the
//! named columns into an `analysis::Table` (finite values, `time_s` uniform), runs the
//! library method (which checks windows against the record before any work and names the
//! line and time of a sample an error points at) and writes the CSV it returns atomically
//! (`--output FILE`, or `-` for standard output). A short summary goes to standard error
//! (`--quiet` silences it).
//! The output columns of each method are listed in its `--help` and in
//! `docs/cli-analyze.md`.

use crate::args::{float_above, float_in};
use adhesion::analysis::{self, ColumnsOut, Table};
use adhesion::io::{ColumnReader, Output, OutputTarget};
use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use postproc::cwt::{
    CoefficientPart, CwtParams, EdgeMode, KernelSampling, Normalisation, ScaleSet,
};
use postproc::lsq::SingularPolicy;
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
    #[arg(long, default_value = "morlet", value_parser = analysis::parse_wavelet_name)]
    pub wavelet: analysis::WaveletName,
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
    /// bundled BR Mk3 (fixtures/vehicles/mk3.toml).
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

/// Reads the columns `wanted` of `input` (a file, or - for standard input).
fn read(input: &str, wanted: &[&str]) -> Result<Table> {
    Ok(Table::read(ColumnReader::open(input, wanted)?, wanted)?)
}

/// Writes `cols` as CSV to `target`, atomically.
fn write(target: &OutputTarget, cols: &ColumnsOut) -> Result<()> {
    let mut out = Output::open(target)?;
    cols.write_csv(&mut out)?;
    Ok(out.commit()?)
}

/// Writes `cols` to `--output`, then the summary to standard error unless `--quiet`.
fn write_and_summarise(io: &IoArgs, cols: &ColumnsOut, summary: &str) -> Result<()> {
    write(&OutputTarget::parse(&io.output), cols)?;
    if !io.quiet {
        eprint!("{summary}");
    }
    Ok(())
}

fn print_stdout(text: &str) -> Result<()> {
    let mut out = Output::open(&OutputTarget::Stdout)?;
    out.write_all(text.as_bytes())
        .context("cannot write standard output")?;
    Ok(out.commit()?)
}

fn run_psd(a: &PsdArgs) -> Result<()> {
    use postproc::psd::{Detrend, WelchParams, WindowKind};
    let cfg = analysis::PsdConfig {
        time_column: a.io.time_column.clone(),
        columns: a.column.clone(),
        welch: WelchParams {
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
        },
    };
    let out = analysis::psd(&read(&a.io.input, &cfg.columns_to_read())?, &cfg)?;
    write_and_summarise(&a.io, &out.columns, &out.summary())
}

fn run_wavelet(a: &WaveletArgs) -> Result<()> {
    let wavelet = a.wavelet.resolve(a.bandwidth, a.centre_frequency)?;
    let scales = match &a.scale_samples {
        Some(s) => ScaleSet::Samples(s.clone()),
        None if a.min_frequency > a.max_frequency => bail!(
            "--min-frequency {} Hz is above --max-frequency {} Hz",
            a.min_frequency,
            a.max_frequency
        ),
        None => ScaleSet::Geometric {
            count: a.scales as usize,
            min_frequency_hz: a.min_frequency,
            max_frequency_hz: a.max_frequency,
        },
    };
    let cfg = analysis::WaveletConfig {
        time_column: a.io.time_column.clone(),
        columns: a.column.clone(),
        cwt: CwtParams {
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
        },
        scales: if a.all_scales {
            analysis::ScaleChoice::All
        } else {
            analysis::ScaleChoice::One(a.scale_index as usize)
        },
        variance_window_s: a.variance_window,
        irregularity_rms: a.irregularity_rms,
        part: match a.part {
            PartChoice::Real => CoefficientPart::Real,
            PartChoice::Magnitude => CoefficientPart::Magnitude,
        },
    };
    let out = analysis::wavelet(&read(&a.io.input, &cfg.columns_to_read())?, &cfg)?;
    write_and_summarise(&a.io, &out.columns, &out.summary())
}

fn run_regressor(a: &RegressorArgs) -> Result<()> {
    let cfg = analysis::RegressorConfig {
        time_column: a.io.time_column.clone(),
        columns: a.column.clone(),
        params: postproc::ar::ArParams {
            order: a.order as usize,
            window_s: a.window,
            average_s: a.average,
            singular: a.singular.policy(),
        },
        coefficients: a.coefficients,
    };
    let out = analysis::regressor(&read(&a.io.input, &cfg.columns_to_read())?, &cfg)?;
    if !a.io.quiet {
        eprint!("{}", out.summary());
    }
    write(&OutputTarget::parse(&a.io.output), &out.columns)
}

fn run_traction(a: &TractionArgs) -> Result<()> {
    use analysis::{LateralFit, SpeedSource, YawFit};
    let i = a.wheelset;
    let fit = match (a.fit, a.from_sensors) {
        (Some(FitChoice::Yaw | FitChoice::Both), true) => bail!(
            "--from-sensors gives ẏ and ψ only; the yaw fit (f11) needs y − d, which the sensors do not give: use --fit lateral (the default in this mode)"
        ),
        (Some(f), _) => f,
        (None, true) => FitChoice::Lateral,
        (None, false) => FitChoice::Both,
    };
    let pick = |given: &Option<String>, default: String| given.clone().unwrap_or(default);
    let truth = if a.truth_forces { "true" } else { "est" };
    let force = pick(&a.force, format!("ws{i}_force_lat_{truth}_n"));
    let lateral = match fit {
        FitChoice::Yaw => None,
        _ if a.from_sensors => Some(LateralFit::Sensors {
            force,
            lateral_acceleration: pick(&a.acc_lat, format!("ws{i}_acc_lat_mps2")),
            yaw_rate: pick(&a.gyro, format!("ws{i}_yaw_rate_radps")),
            corner_hz: a.corner,
        }),
        _ => Some(LateralFit::Kinematic {
            force,
            lateral_velocity: pick(&a.lat_vel, format!("ws{i}_lat_vel_true_mps")),
            yaw_angle: pick(&a.yaw, format!("ws{i}_yaw_true_rad")),
        }),
    };
    let yaw = (fit != FitChoice::Lateral).then(|| YawFit {
        torque: pick(&a.torque, format!("ws{i}_torque_yaw_{truth}_nm")),
        yaw_rate: pick(&a.yaw_rate, format!("ws{i}_yaw_rate_true_radps")),
        lateral_displacement: pick(&a.lat, format!("ws{i}_lat_true_m")),
        irregularity: pick(&a.irregularity, format!("ws{i}_irregularity_m")),
    });
    let vehicle = adhesion::io::load_vehicle_params(a.vehicle.as_deref())?;
    let g = &vehicle.geometry;
    let cfg = analysis::TractionConfig {
        time_column: a.io.time_column.clone(),
        speed: match a.speed {
            Some(v) => SpeedSource::Constant(v),
            None => SpeedSource::Column(a.speed_column.clone()),
        },
        lateral,
        yaw,
        conicity: g.conicity,
        rolling_radius_m: g.rolling_radius_m,
        contact_semi_spacing_m: g.contact_semi_spacing_m,
        window_s: a.window,
        singular: a.singular.policy(),
    };
    let out = analysis::traction(&read(&a.io.input, &cfg.columns_to_read())?, &cfg)?;
    write(&OutputTarget::parse(&a.io.output), &out.columns)?;
    if !a.io.quiet {
        eprintln!(
            "traction: wheelset {i}, V = {} m/s, λ = {}, r0 = {} m, l = {} m ({}), window {} s{}",
            out.speed_mps,
            g.conicity,
            g.rolling_radius_m,
            g.contact_semi_spacing_m,
            vehicle.name,
            out.window_s,
            if a.from_sensors {
                format!(", ẏ and ψ from the sensors (corner {} Hz)", a.corner)
            } else {
                String::new()
            }
        );
        eprint!("{}", out.summary());
    }
    Ok(())
}

fn run_compare(a: &CompareArgs) -> Result<()> {
    let target = OutputTarget::parse(&a.io.output);
    if a.window.is_none() && target != OutputTarget::Stdout {
        bail!(
            "--output {} is only written with --window (the moving metrics); the whole-record figures go to standard output",
            a.io.output
        );
    }
    let cfg = analysis::CompareConfig {
        time_column: a.io.time_column.clone(),
        reference: a.reference.clone(),
        column: a.column.clone(),
        window_s: a.window,
    };
    let out = analysis::compare(&read(&a.io.input, &cfg.columns_to_read())?, &cfg)?;
    if let Some(moving) = &out.moving {
        write(&target, moving)?;
        if target == OutputTarget::Stdout {
            eprint!("{}", out.report());
            return Ok(());
        }
    }
    print_stdout(&out.report())
}

fn run_pca(a: &PcaArgs) -> Result<()> {
    use postproc::pca::PcaScaling;
    let target = OutputTarget::parse(&a.io.output);
    let scores_target = a.scores.as_deref().map(OutputTarget::parse);
    if target == OutputTarget::Stdout && scores_target == Some(OutputTarget::Stdout) {
        bail!("--output and --scores cannot both be standard output (-)");
    }
    let cfg = analysis::PcaConfig {
        time_column: a.io.time_column.clone(),
        columns: a.column.clone(),
        scaling: if a.standardise {
            PcaScaling::Standardised
        } else {
            PcaScaling::Centred
        },
        scores: a.scores.is_some(),
    };
    let out = analysis::pca(&read(&a.io.input, &cfg.columns_to_read())?, &cfg)?;
    write(&target, &out.components)?;
    if let (Some(st), Some(scores)) = (scores_target, &out.scores) {
        write(&st, scores)?;
    }
    if !a.io.quiet {
        eprint!("{}", out.summary());
    }
    Ok(())
}
