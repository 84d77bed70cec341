//! `adhesion-cli map`: many passes' adhesion CSVs (from `classify`) fused into a route
//! map — per-bin posterior probabilities of each condition, passes, latest evidence,
//! aging — and the low-adhesion stretches on it; each pass aligned to the reference by
//! cross-correlating a track-fixed signal of its sensor CSV.
//!
//! Model, parameters and file formats: `adhesion::map`, `adhesion::align`, `docs/map.md`.

use crate::args::{float_above, float_in};
use adhesion::align::{AlignParams, AlignSignal, Alignment, Track, align};
use adhesion::io::{ColumnReader, OutputTarget};
use adhesion::map::{Datum, MapParams, PassEvidence, fuse, to_route};
use anyhow::{Context as _, Result, bail};
use clap::{Args, ValueEnum};
use std::fmt::Write as _;
use std::path::PathBuf;

/// The route frame's datum, for the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DatumChoice {
    /// The mean of all passes' odometers (their errors averaged).
    Consensus,
    /// The reference pass's odometer.
    Reference,
}

/// Arguments of `map`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct MapArgs {
    /// Adhesion CSVs of the passes (from `classify`), repeatable or comma separated. Their
    /// time_s must be on one clock (e.g. Unix time), as `simulate --route-pass` writes it.
    #[arg(long, short, required = true, value_delimiter = ',')]
    pub input: Vec<String>,
    /// The passes' sensor CSVs (from `simulate`, or the recorded data `classify` read),
    /// in the order of --input, for the alignment signal. Without them the passes'
    /// distance_m is used as it is (no alignment).
    #[arg(long, value_delimiter = ',')]
    pub sensors: Vec<String>,
    /// Track-fixed signal the passes are aligned on (a column of the sensor CSVs).
    #[arg(long, default_value = "bogie1_acc_lat_mps2")]
    pub align_column: String,
    /// The reference pass (1-based position in --input).
    #[arg(long, default_value = "1", value_parser = clap::value_parser!(u32).range(1..))]
    pub reference: u32,
    /// Route distance datum.
    #[arg(long, value_enum, default_value = "consensus")]
    pub datum: DatumChoice,
    /// Largest odometry offset searched [m], 0–10000.
    #[arg(long, default_value = "60", value_parser = float_in(0.0, 1e4, "m"))]
    pub max_offset_m: f64,
    /// Largest odometry scale error searched [-], 0–0.1.
    #[arg(long, default_value = "0.02", value_parser = float_in(0.0, 0.1, "-"))]
    pub max_scale_error: f64,
    /// Smallest alignment correlation accepted [-], 0–0.99: below it a pass is refused as
    /// not over the reference's track.
    #[arg(long, default_value = "0.5", value_parser = float_in(0.0, 0.99, "-"))]
    pub min_correlation: f64,
    /// Bin length [m], 1–1000.
    #[arg(long, default_value = "10", value_parser = float_in(1.0, 1000.0, "m"))]
    pub bin_m: f64,
    /// Half-life of evidence [s], 60–2.6e6 (default 3 h).
    #[arg(long, default_value = "10800", value_parser = float_in(60.0, 2.6e6, "s"))]
    pub half_life_s: f64,
    /// Prior probabilities CLASS=P, comma separated, one per class, summing to 1; default
    /// dry=0.85,wet=0.09,low=0.045,very-low=0.015 (uniform for other class sets).
    #[arg(long, value_delimiter = ',')]
    pub prior: Vec<String>,
    /// Independent looks per pass and bin β [-], (0, 10].
    #[arg(long, default_value = "1", value_parser = float_above(0.0, 10.0, "-"))]
    pub looks_per_pass: f64,
    /// Reliability floor ε mixed into each sample's distribution [-], (0, 1].
    #[arg(long, default_value = "0.05", value_parser = float_above(0.0, 1.0, "-"))]
    pub floor: f64,
    /// Weight of the IMM probabilities (where present) in a sample's distribution [-], 0–1
    /// (the default was chosen on the demo's seed-2 track; docs/map.md).
    #[arg(long, default_value = "0.9", value_parser = float_in(0.0, 1.0, "-"))]
    pub imm_weight: f64,
    /// Classifier latency [s], 0–60: evidence is placed where the train was this long
    /// before the sample (default chosen on the demo's seed-2 track; docs/map.md).
    #[arg(long, default_value = "0.3", value_parser = float_in(0.0, 60.0, "s"))]
    pub latency_s: f64,
    /// Classes counted as low adhesion, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "low,very-low")]
    pub low_classes: Vec<String>,
    /// Low-adhesion probability from which a bin belongs to a stretch [-], (0, 1); the
    /// default: low adhesion more probable than not.
    #[arg(long, default_value = "0.5", value_parser = float_above(0.0, 0.999_999, "-"))]
    pub threshold: f64,
    /// Shortest stretch reported [m], 0–1e5.
    #[arg(long, default_value = "20", value_parser = float_in(0.0, 1e5, "m"))]
    pub min_stretch_m: f64,
    /// Time the map is for [s] (the passes' clock); default the latest evidence.
    #[arg(long, value_parser = float_in(-1e12, 1e12, "s"))]
    pub now: Option<f64>,
    /// Flag stretches that were not in the map as it was at TIME [s] as new.
    #[arg(long, value_parser = float_in(-1e12, 1e12, "s"))]
    pub since: Option<f64>,
    /// Route TOML (name and polyline of distance_m → lat_deg, lon_deg): with it the map is
    /// also written as GeoJSON.
    #[arg(long)]
    pub route: Option<PathBuf>,
    /// GeoJSON output (needs --route); default MAP.geojson beside --output.
    #[arg(long, requires = "route")]
    pub geojson: Option<PathBuf>,
    /// Stretches CSV; default MAP.stretches.csv beside --output.
    #[arg(long)]
    pub stretches: Option<PathBuf>,
    /// Alignment CSV (pass, offset_m, scale, correlation, route_offset_m, route_scale);
    /// default MAP.alignment.csv beside --output.
    #[arg(long)]
    pub alignment_output: Option<PathBuf>,
    /// Each pass's own map as one long CSV (pass, name, start_m, end_m, p_<class>…,
    /// p_low_adhesion, condition), e.g. for the route-map figure.
    #[arg(long)]
    pub per_pass_output: Option<PathBuf>,
    /// Per-bin map CSV, or - for standard output (the report then goes to standard
    /// error). Files are written atomically, and only when every input was read.
    #[arg(long, short)]
    pub output: String,
    /// Do not print the report.
    #[arg(long, short)]
    pub quiet: bool,
}

/// `MAP.csv` → `MAP.<ext>` beside it.
fn beside(output: &str, ext: &str) -> Option<PathBuf> {
    if output == "-" {
        return None;
    }
    let p = PathBuf::from(output);
    let stem = p.file_stem()?.to_string_lossy().into_owned();
    Some(p.with_file_name(format!("{stem}.{ext}")))
}

/// Runs the command.
pub fn run(args: &MapArgs) -> Result<()> {
    if !args.sensors.is_empty() && args.sensors.len() != args.input.len() {
        bail!(
            "{} --sensors for {} --input files: give one sensor CSV per adhesion CSV, in the same order",
            args.sensors.len(),
            args.input.len()
        );
    }
    let reference = args.reference as usize - 1;
    if reference >= args.input.len() {
        bail!(
            "--reference {}: there are {} passes",
            args.reference,
            args.input.len()
        );
    }
    let passes = args
        .input
        .iter()
        .map(|p| PassEvidence::read(ColumnReader::open(p, &[])?))
        .collect::<adhesion::Result<Vec<_>>>()?;
    let align_params = AlignParams {
        max_offset_m: args.max_offset_m,
        max_scale_error: args.max_scale_error,
        min_correlation: args.min_correlation,
        ..AlignParams::default()
    };
    let alignments: Vec<Alignment> = if args.sensors.is_empty() {
        vec![Alignment::IDENTITY; passes.len()]
    } else {
        let tracks = args
            .sensors
            .iter()
            .zip(&passes)
            .map(|(s, p)| {
                let sig = AlignSignal::read(ColumnReader::open(s, &[])?, &args.align_column)?;
                sig.check_same_pass(p)?;
                Track::new(&sig.distance_m, &sig.values, &align_params)
                    .map_err(|e| e.context(format!("aligning {s}")))
            })
            .collect::<adhesion::Result<Vec<_>>>()?;
        tracks
            .iter()
            .enumerate()
            .map(|(k, t)| {
                if k == reference {
                    Ok(Alignment::IDENTITY)
                } else {
                    align(&tracks[reference], t, &align_params).with_context(|| {
                        format!(
                            "aligning {} to the reference {}",
                            args.sensors[k], args.sensors[reference]
                        )
                    })
                }
            })
            .collect::<Result<Vec<_>>>()?
    };
    let datum = match args.datum {
        DatumChoice::Consensus => Datum::Consensus,
        DatumChoice::Reference => Datum::Reference,
    };
    let route_frame = to_route(&alignments, datum);
    let classes = passes[0].classes.clone();
    let mut params = MapParams::for_classes(&classes);
    params.bin_m = args.bin_m;
    params.half_life_s = args.half_life_s;
    params.looks_per_pass = args.looks_per_pass;
    params.floor = args.floor;
    params.imm_weight = args.imm_weight;
    params.latency_s = args.latency_s;
    params.low_classes.clone_from(&args.low_classes);
    params.threshold = args.threshold;
    params.min_stretch_m = args.min_stretch_m;
    params.now_s = args.now;
    params.since_s = args.since;
    if !args.prior.is_empty() {
        params.prior = parse_prior(&args.prior, &classes)?;
    }
    let map = fuse(&passes, &route_frame, &params)?;
    let per_pass = match &args.per_pass_output {
        Some(_) => Some(adhesion::map::per_pass_csv(&passes, &route_frame, &params)?),
        None => None,
    };
    let route = args
        .route
        .as_deref()
        .map(adhesion::io::load_route)
        .transpose()?;
    let geojson = match (&args.route, &route) {
        (Some(path), Some(r)) => Some(
            map.geojson(r)
                .with_context(|| format!("with route file {}", path.display()))?,
        ),
        _ => None,
    };
    let mut align_csv =
        String::from("pass,offset_m,scale,correlation,route_offset_m,route_scale\n");
    let mut report = String::new();
    let _ = writeln!(
        report,
        "{} passes; alignment on {} ({}), datum {:?}:",
        passes.len(),
        args.align_column,
        if args.sensors.is_empty() {
            "not aligned: no --sensors"
        } else {
            "cross-correlation"
        },
        args.datum
    );
    for ((p, a), r) in passes.iter().zip(&alignments).zip(&route_frame) {
        let _ = writeln!(
            align_csv,
            "{},{},{},{},{},{}",
            p.name, a.offset_m, a.scale, a.correlation, r.offset_m, r.scale
        );
        let _ = writeln!(
            report,
            "  {}: offset {:+.2} m, scale {:.5}, correlation {:.3}",
            p.name, a.offset_m, a.scale, a.correlation
        );
    }
    report.push_str(&map.report());
    // Every input has been read and the map computed: write the outputs.
    let out = OutputTarget::parse(&args.output);
    adhesion::io::write_all(&out, &map.bins_csv())?;
    if let Some(p) = args
        .stretches
        .clone()
        .or_else(|| beside(&args.output, "stretches.csv"))
    {
        adhesion::io::write_all(&OutputTarget::File(p), &map.stretches_csv())?;
    }
    if let Some(p) = args
        .alignment_output
        .clone()
        .or_else(|| beside(&args.output, "alignment.csv"))
    {
        adhesion::io::write_all(&OutputTarget::File(p), &align_csv)?;
    }
    if let (Some(p), Some(text)) = (&args.per_pass_output, &per_pass) {
        adhesion::io::write_all(&OutputTarget::File(p.clone()), text)?;
    }
    if let Some(g) = geojson
        && let Some(p) = args
            .geojson
            .clone()
            .or_else(|| beside(&args.output, "geojson"))
    {
        adhesion::io::write_all(&OutputTarget::File(p), &g)?;
    }
    if !args.quiet {
        if out == OutputTarget::Stdout {
            eprint!("{report}");
        } else {
            adhesion::io::write_all(&OutputTarget::Stdout, &report)?;
        }
    }
    Ok(())
}

/// `CLASS=P` pairs → one probability per class.
fn parse_prior(pairs: &[String], classes: &[String]) -> Result<Vec<f64>> {
    let mut prior = vec![f64::NAN; classes.len()];
    for pair in pairs {
        let Some((name, p)) = pair.split_once('=') else {
            bail!("--prior '{pair}': give CLASS=P, e.g. dry=0.85");
        };
        let Some(i) = classes.iter().position(|c| c == name.trim()) else {
            bail!(
                "--prior '{pair}': '{name}' is not one of the classes {}",
                classes.join(", ")
            );
        };
        prior[i] = p
            .trim()
            .parse()
            .with_context(|| format!("--prior '{pair}': '{p}' is not a number"))?;
    }
    if let Some(i) = prior.iter().position(|p| p.is_nan()) {
        bail!("--prior: no probability for class '{}'", classes[i]);
    }
    Ok(prior)
}
