//! `adhesion-cli simulate`: run the truth model and write the sensor CSV with truth columns
//! (`adhesion::schema::simulate_header`) plus a reproducibility sidecar.

use crate::scenario_args::{SimulateArgs, resolve};
use adhesion::io::{Output, OutputTarget};
use anyhow::Result;
use vehicle_dynamics::Simulation;

/// Runs the command.
pub fn run(args: &SimulateArgs) -> Result<()> {
    let resolved = resolve(args)?;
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
    let mut out = Output::open(&target)?;
    let started = std::time::Instant::now();
    let summary = adhesion::stream::simulate_csv(&sim, &sc.adhesion.names, &mut out, output)?;
    let elapsed = started.elapsed().as_secs_f64();
    // Sidecars belong next to a regular file, not to a device such as /dev/null.
    if let OutputTarget::File(path) = &target
        && !matches!(std::fs::metadata(path), Ok(m) if !m.is_file())
    {
        adhesion::io::write_sidecars(path, &resolved)?;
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
