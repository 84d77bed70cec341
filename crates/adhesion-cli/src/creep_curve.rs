//! `adhesion-cli creep-curve`: creep curves of adhesion conditions as CSV
//! (`adhesion::creep`).

use crate::args::CreepCurveArgs;
use adhesion::creep::{CreepCurvePlan, CreepCurves, EllipseSpec};
use adhesion::io::{Output, OutputTarget};
use anyhow::Result;
use contact_model::HertzInputs;

/// Runs the command.
pub fn run(args: &CreepCurveArgs) -> Result<()> {
    let set = adhesion::io::load_adhesion_set(args.conditions_file.as_deref())?;
    let plan = CreepCurvePlan {
        conditions: args.conditions.clone(),
        with_kalker: args.with_kalker,
        speed_mps: args.speed,
        normal_load_n: args.normal_load,
        ellipse: match args.semi_axes {
            Some((a, b)) => EllipseSpec::SemiAxes(a, b),
            None => EllipseSpec::Hertz(HertzInputs {
                normal_load_n: args.normal_load,
                wheel_rolling_radius_m: args.wheel_radius,
                wheel_transverse_radius_m: args
                    .wheel_profile_radius
                    .or_else(adhesion::creep::defaults::wheel_profile_radius_m),
                rail_transverse_radius_m: args.rail_profile_radius,
                youngs_modulus_pa: args.youngs_modulus,
                poisson_ratio: args.poisson,
            }),
        },
        shear_modulus_pa: args.shear_modulus,
        poisson: args.poisson,
        creepage_max: args.creepage_max,
        points: args.points as usize,
        direction: args.direction.unit(),
    };
    let curves = CreepCurves::new(&set, plan)?;
    let mut out = Output::open(&OutputTarget::parse(&args.output))?;
    curves.write_csv(&mut out)?;
    Ok(out.commit()?)
}
