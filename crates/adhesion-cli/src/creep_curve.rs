//! `adhesion-cli creep-curve`: creep curves of adhesion conditions as CSV.

use crate::args::CreepCurveArgs;
use adhesion::io::{Output, OutputTarget};
use anyhow::{Context, Result};
use contact_model::{
    AdhesionSet, Contact, ContactEllipse, CreepLaw, Creepage, HertzInputs, LinearKalker,
};

/// Runs the command.
pub fn run(args: &CreepCurveArgs) -> Result<()> {
    let mut set = AdhesionSet::presets();
    if let Some(path) = &args.conditions_file {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read conditions file {}", path.display()))?;
        set.merge_toml(&text)
            .with_context(|| format!("in conditions file {}", path.display()))?;
    }
    let mut laws: Vec<(String, Box<dyn CreepLaw>)> = Vec::new();
    for name in &args.conditions {
        let c = set.get(name.trim()).context("--condition")?;
        laws.push((c.name().to_string(), Box::new(c.law())));
    }
    if args.with_kalker {
        laws.push(("kalker-linear".to_string(), Box::new(LinearKalker::full())));
    }

    let ellipse = match args.semi_axes {
        Some((a, b)) => ContactEllipse::new(a, b)?,
        None => ContactEllipse::from_hertz(&HertzInputs {
            normal_load_n: args.normal_load,
            wheel_rolling_radius_m: args.wheel_radius,
            wheel_transverse_radius_m: args.wheel_profile_radius,
            rail_transverse_radius_m: args.rail_profile_radius,
            youngs_modulus_pa: args.youngs_modulus,
            poisson_ratio: args.poisson,
        })
        .context(
            "Hertz contact from --wheel-radius/--wheel-profile-radius/--rail-profile-radius",
        )?,
    };
    let contact = Contact::new(args.normal_load, ellipse, args.shear_modulus, args.poisson)
        .context("contact from --semi-axes / Hertz inputs, --shear-modulus and --poisson")?;

    let mut out = Output::open(&OutputTarget::parse(&args.output))?;
    {
        let mut w = csv::Writer::from_writer(&mut out);
        w.write_record([
            "condition",
            "creepage",
            "creepage_longitudinal",
            "creepage_lateral",
            "force_coefficient",
            "force_n",
            "force_longitudinal_n",
            "force_lateral_n",
            "speed_mps",
            "normal_load_n",
        ])?;
        let (ux, uy) = args.direction.unit();
        let n = args.points as usize;
        let q = contact.normal_load_n();
        for (name, law) in &laws {
            for i in 0..n {
                let s = args.creepage_max * i as f64 / (n - 1) as f64;
                let cr = Creepage {
                    longitudinal: s * ux,
                    lateral: s * uy,
                };
                let f = law.force(&contact, cr, args.speed);
                w.write_record([
                    name.clone(),
                    fmt(s),
                    fmt(cr.longitudinal),
                    fmt(cr.lateral),
                    fmt(f.magnitude_n() / q),
                    fmt(f.magnitude_n()),
                    fmt(f.longitudinal_n),
                    fmt(f.lateral_n),
                    fmt(args.speed),
                    fmt(q),
                ])?;
            }
        }
        w.flush()?;
    }
    Ok(out.commit()?)
}

/// Shortest round-trip representation of a float (negative zero written as 0).
fn fmt(v: f64) -> String {
    format!("{}", v + 0.0)
}
