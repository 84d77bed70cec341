//! `adhesion-cli simulate`: run the truth model and write the sensor CSV with truth columns
//! (`adhesion::schema::simulate_header`) plus a reproducibility sidecar.

use crate::scenario_args::{SimulateArgs, resolve};
use adhesion::io::{Output, OutputTarget, ResolvedScenario};
use adhesion::schema::{format_simulate_row, simulate_header};
use anyhow::{Context, Result};
use std::io::Write as _;
use std::ops::ControlFlow;
use std::path::Path;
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
    let target = OutputTarget::parse(&args.output);
    let mut out = Output::open(&target)?;
    let mut line = String::with_capacity(2048);
    out.write_all(simulate_header().join(",").as_bytes())?;
    out.write_all(b"\n")?;
    let mut io_err: Option<std::io::Error> = None;
    let names = &sc.adhesion.names;
    let started = std::time::Instant::now();
    let summary = sim.run(|s| {
        format_simulate_row(s, names, &mut line);
        match out.write_all(line.as_bytes()) {
            Ok(()) => ControlFlow::Continue(()),
            Err(e) => {
                io_err = Some(e);
                ControlFlow::Break(())
            }
        }
    })?;
    if let Some(e) = io_err {
        return Err(e).context(format!("cannot write {}", args.output));
    }
    let elapsed = started.elapsed().as_secs_f64();
    // Sidecars belong next to a regular file, not to a device such as /dev/null.
    if let OutputTarget::File(path) = &target
        && !matches!(std::fs::metadata(path), Ok(m) if !m.is_file())
    {
        write_sidecars(path, &resolved)?;
    }
    out.commit()?;
    if !args.quiet {
        eprintln!(
            "simulated {} s ({} samples) in {:.2} s ({:.0}x real time incl. writing); RK4 step {:.3} ms",
            sc.duration_s,
            summary.samples,
            elapsed,
            sc.duration_s / elapsed.max(1e-9),
            summary.step_s * 1e3
        );
        for (i, first) in summary.first_flange_contact.iter().enumerate() {
            if let Some((t, x)) = first {
                eprintln!(
                    "flange contact: wheelset {} in {} samples, first at t = {t:.3} s, distance {x:.1} m",
                    i + 1,
                    summary.flange_samples[i]
                );
            }
        }
    }
    Ok(())
}

/// Writes FILE.scenario.toml (and copies of the vehicle and conditions files) so that
/// `simulate --scenario FILE.scenario.toml` repeats the run exactly.
fn write_sidecars(path: &Path, r: &ResolvedScenario) -> Result<()> {
    let stem = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut file = r.file.clone();
    let vehicle_name = format!("{stem}.vehicle.toml");
    file.vehicle_file = Some(vehicle_name.clone());
    write_text(&path.with_file_name(&vehicle_name), &r.vehicle_toml)?;
    if let Some(c) = &r.conditions_toml {
        let name = format!("{stem}.conditions.toml");
        file.adhesion.conditions_file = Some(name.clone());
        write_text(&path.with_file_name(&name), c)?;
    }
    let text = format!(
        "# Scenario of {stem}, written by adhesion-cli {} simulate.\n# Repeat with: adhesion-cli simulate --scenario {stem}.scenario.toml --output {stem}\n{}",
        env!("CARGO_PKG_VERSION"),
        file.to_toml_string()
    );
    write_text(&path.with_file_name(format!("{stem}.scenario.toml")), &text)
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    let mut o = Output::open(&OutputTarget::File(path.to_path_buf()))?;
    o.write_all(text.as_bytes())?;
    Ok(o.commit()?)
}
