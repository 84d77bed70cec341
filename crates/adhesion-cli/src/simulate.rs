//! `adhesion-cli simulate`: run the truth model and write the sensor CSV with truth columns
//! (`adhesion::schema::simulate_header`) plus a reproducibility sidecar; with
//! `--route-pass K`, pass K of the route-map demo (`adhesion::scenarios::route_pass`).

use crate::args::float_in;
use crate::scenario_args::{SimulateArgs, resolve, resolve_over};
use adhesion::io::{OutputTarget, TableOutput};
use adhesion::scenarios::{Odometry, RouteDemo, route_pass, route_track_csv};
use anyhow::Result;
use clap::Args;
use vehicle_dynamics::Simulation;

/// Arguments of `simulate`: the scenario flags and the route demo's.
#[derive(Debug, Args)]
pub struct SimulateCommand {
    /// The scenario.
    #[command(flatten)]
    pub scenario: SimulateArgs,
    /// Simulate pass K (0-based) of the route-map demo: the same track and patches on
    /// every pass (one more patch on the last 4), the pass's own speed profile, sensor
    /// noise seed, odometry error (±1 % scale, ±30 m offset) and start time (K × 1800 s);
    /// the flags above override its values.
    #[arg(long)]
    pub route_pass: Option<u32>,
    /// Number of passes of the route demo.
    #[arg(long, default_value = "12", requires = "route_pass", value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub route_passes: u32,
    /// Route length every demo pass covers [m], 200–20000.
    #[arg(long, default_value = "1500", requires = "route_pass", value_parser = float_in(200.0, 20_000.0, "m"))]
    pub route_length_m: f64,
    /// Seed of the demo's track and of the passes' draws.
    #[arg(long, default_value = "1", requires = "route_pass")]
    pub route_seed: u64,
}

/// Runs the command.
pub fn run(cmd: &SimulateCommand) -> Result<()> {
    let args = &cmd.scenario;
    let (resolved, odometry) = match cmd.route_pass {
        Some(k) => {
            let demo = RouteDemo {
                passes: cmd.route_passes,
                length_m: cmd.route_length_m,
                seed: cmd.route_seed,
                ..RouteDemo::default()
            };
            let mut pass = route_pass(k, &demo)?;
            // The one track of every pass, written beside the output (and named by its
            // scenario sidecar).
            let OutputTarget::File(path) =
                OutputTarget::parse(args.output.as_deref().unwrap_or("-"))
            else {
                anyhow::bail!(
                    "--route-pass writes its track beside the output: give --output FILE"
                );
            };
            let track = path.with_file_name(format!(
                "{}.irregularity.csv",
                path.file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default()
            ));
            adhesion::io::write_all(&OutputTarget::File(track.clone()), &route_track_csv(&demo))?;
            pass.file.irregularity.file = Some(track.display().to_string());
            let mut resolved = resolve_over(args, pass.file)?;
            // The sidecar names it relative to its own folder.
            resolved.file.irregularity.file =
                track.file_name().map(|n| n.to_string_lossy().into_owned());
            (resolved, pass.odometry)
        }
        None => (resolve(args)?, Odometry::EXACT),
    };
    let sc = &resolved.scenario;
    let sim = Simulation::new(sc).map_err(|e| {
        // A measured profile too short for the run: name its file.
        let origin = match (
            &e,
            &resolved.file.irregularity.file,
            &resolved.file.track.file,
        ) {
            (vehicle_dynamics::VehicleError::IrregularityTooShort { .. }, Some(f), _) => {
                format!("in irregularity file {f}")
            }
            (vehicle_dynamics::VehicleError::TrackGeometry(_), _, Some(f)) => {
                format!("in track geometry file {f}")
            }
            _ => "simulation".to_string(),
        };
        anyhow::Error::new(e).context(origin)
    })?;
    let output = args.output.as_deref().unwrap_or("-");
    let target = OutputTarget::parse(output);
    let mut out = TableOutput::open(&target)?;
    let started = std::time::Instant::now();
    let summary = adhesion::stream::simulate_csv_odometry(
        &sim,
        &sc.adhesion.names,
        &mut out,
        output,
        &odometry,
    )?;
    let elapsed = started.elapsed().as_secs_f64();
    // Sidecars belong next to a regular file, not to a device such as /dev/null.
    if let OutputTarget::File(path) = &target
        && !matches!(std::fs::metadata(path), Ok(m) if !m.is_file())
    {
        adhesion::io::write_sidecars(path, &resolved)?;
        if let Some(k) = cmd.route_pass {
            let name = path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let text = format!(
                "# Route-map demo pass {k} of {}, written by adhesion-cli {} simulate --route-pass {k}.\n# The physics repeats with --scenario {name}.scenario.toml; time_s, distance_m and speed_mps\n# of {name} are the train's clock and odometer: distance_m = odometer_offset_m + odometer_scale * true distance.\npass = {k}\nodometer_offset_m = {}\nodometer_scale = {}\nstart_time_s = {}\n",
                cmd.route_passes,
                env!("CARGO_PKG_VERSION"),
                odometry.offset_m,
                odometry.scale,
                odometry.time_offset_s
            );
            adhesion::io::write_all(
                &OutputTarget::File(path.with_file_name(format!("{name}.route-pass.toml"))),
                &text,
            )?;
        }
    }
    out.commit()?;
    if !args.quiet {
        eprint!(
            "{}",
            adhesion::report::simulation_summary(&summary, sc.duration_s, elapsed)
        );
    }
    Ok(())
}
