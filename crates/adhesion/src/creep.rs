//! Creep curves of adhesion conditions: force against creepage on one contact, from 0 to
//! the largest creepage in one direction, per condition (and optionally the linear Kalker
//! law), as rows ([`CreepCurves::rows`]) or CSV ([`CreepCurves::write_csv`], streamed).
//!
//! CSV columns: `condition`, `creepage` (magnitude), `creepage_longitudinal`,
//! `creepage_lateral` \[-\], `force_coefficient` (force / normal load \[-\]), `force_n`,
//! `force_longitudinal_n`, `force_lateral_n` \[N\], `speed_mps` \[m/s\], `normal_load_n`
//! \[N\]; numbers in the shortest round-trip form (negative zero as 0).

use crate::error::{Result, ResultExt as _};
use contact_model::{
    AdhesionSet, Contact, ContactEllipse, CreepLaw, Creepage, HertzInputs, LinearKalker,
};
use std::io::Write;

/// The contact ellipse of the curves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EllipseSpec {
    /// Given semi-axes (a along the track, b lateral) \[m\].
    SemiAxes(f64, f64),
    /// From Hertz theory.
    Hertz(HertzInputs),
}

/// What to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct CreepCurvePlan {
    /// Adhesion conditions (names of the set the curves are built from).
    pub conditions: Vec<String>,
    /// Also the linear Kalker law (full slope), as condition `kalker-linear`.
    pub with_kalker: bool,
    /// Vehicle speed \[m/s\] (the slip velocity of the friction law is creepage × speed).
    pub speed_mps: f64,
    /// Normal load on the contact \[N\].
    pub normal_load_n: f64,
    /// The contact ellipse.
    pub ellipse: EllipseSpec,
    /// Shear modulus \[Pa\].
    pub shear_modulus_pa: f64,
    /// Poisson's ratio \[-\].
    pub poisson: f64,
    /// Largest creepage magnitude \[-\].
    pub creepage_max: f64,
    /// Creepage points per condition, from 0 to `creepage_max` (at least 2).
    pub points: usize,
    /// Unit vector (longitudinal, lateral) of the creepage direction.
    pub direction: (f64, f64),
}

/// The defaults of a creep-curve plan (the `creep-curve` flags' and the Python
/// `creep_curve`'s): a wheel of the bundled Mk3 (`fixtures/vehicles/mk3.toml`: its
/// rolling radius, tread, rail crown, steel and static wheel load, read from the vehicle
/// file so that its values live in one place), 0–2 % longitudinal creepage in 201 points
/// at 30 m/s.
pub mod defaults {
    use vehicle_dynamics::VehicleParams;

    /// Conditions drawn.
    pub const CONDITIONS: [&str; 4] = ["dry", "wet", "low", "very-low"];
    /// Vehicle speed \[m/s\].
    pub const SPEED_MPS: f64 = 30.0;
    /// Largest creepage \[-\].
    pub const CREEPAGE_MAX: f64 = 0.02;
    /// Points per curve.
    pub const POINTS: u32 = 201;

    /// Normal load \[N\]: the bundled Mk3's static wheel load (its weight over eight
    /// wheels, [`VehicleParams::wheel_load_n`]).
    #[must_use]
    pub fn normal_load_n() -> f64 {
        VehicleParams::mk3().wheel_load_n()
    }
    /// Wheel rolling radius \[m\] (`geometry.rolling_radius_m`).
    #[must_use]
    pub fn wheel_radius_m() -> f64 {
        VehicleParams::mk3().geometry.rolling_radius_m
    }
    /// Wheel tread transverse radius \[m\] (`contact.wheel_profile_radius_m`; `None`: a
    /// conical tread).
    #[must_use]
    pub fn wheel_profile_radius_m() -> Option<f64> {
        VehicleParams::mk3().contact.wheel_profile_radius_m
    }
    /// Rail head crown radius \[m\] (`contact.rail_profile_radius_m`).
    #[must_use]
    pub fn rail_profile_radius_m() -> f64 {
        VehicleParams::mk3().contact.rail_profile_radius_m
    }
    /// Young's modulus \[Pa\] (`contact.youngs_modulus_pa`).
    #[must_use]
    pub fn youngs_modulus_pa() -> f64 {
        VehicleParams::mk3().contact.youngs_modulus_pa
    }
    /// Shear modulus \[Pa\] (`contact.shear_modulus_pa`).
    #[must_use]
    pub fn shear_modulus_pa() -> f64 {
        VehicleParams::mk3().contact.shear_modulus_pa
    }
    /// Poisson's ratio \[-\] (`contact.poisson_ratio`).
    #[must_use]
    pub fn poisson() -> f64 {
        VehicleParams::mk3().contact.poisson_ratio
    }
}

impl Default for CreepCurvePlan {
    /// The [`defaults`]: a Hertz ellipse, longitudinal creepage, without the Kalker line.
    fn default() -> Self {
        use defaults as d;
        Self {
            conditions: d::CONDITIONS.iter().map(|c| c.to_string()).collect(),
            with_kalker: false,
            speed_mps: d::SPEED_MPS,
            normal_load_n: d::normal_load_n(),
            ellipse: EllipseSpec::Hertz(HertzInputs {
                normal_load_n: d::normal_load_n(),
                wheel_rolling_radius_m: d::wheel_radius_m(),
                wheel_transverse_radius_m: d::wheel_profile_radius_m(),
                rail_transverse_radius_m: d::rail_profile_radius_m(),
                youngs_modulus_pa: d::youngs_modulus_pa(),
                poisson_ratio: d::poisson(),
            }),
            shear_modulus_pa: d::shear_modulus_pa(),
            poisson: d::poisson(),
            creepage_max: d::CREEPAGE_MAX,
            points: d::POINTS as usize,
            direction: (1.0, 0.0),
        }
    }
}

/// The laws and the contact of a [`CreepCurvePlan`], ready to evaluate.
#[derive(Debug)]
pub struct CreepCurves {
    laws: Vec<(String, Box<dyn CreepLaw>)>,
    contact: Contact,
    plan: CreepCurvePlan,
}

/// One point of a curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CreepPoint<'a> {
    /// The condition (or `kalker-linear`).
    pub condition: &'a str,
    /// Creepage magnitude \[-\].
    pub creepage: f64,
    /// The creepage.
    pub creepage_vector: Creepage,
    /// Force magnitude / normal load \[-\].
    pub force_coefficient: f64,
    /// Force magnitude \[N\].
    pub force_n: f64,
    /// Longitudinal force \[N\].
    pub force_longitudinal_n: f64,
    /// Lateral force \[N\].
    pub force_lateral_n: f64,
}

/// The CSV header (see the module docs).
pub const CSV_HEADER: [&str; 10] = [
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
];

/// Shortest round-trip representation of a float (negative zero written as 0).
fn fmt(v: f64) -> String {
    format!("{}", v + 0.0)
}

impl CreepCurves {
    /// Looks the conditions up in `set` and builds the contact.
    ///
    /// # Errors
    /// An unknown condition; an invalid ellipse or contact (the flags named).
    pub fn new(set: &AdhesionSet, plan: CreepCurvePlan) -> Result<Self> {
        let mut laws: Vec<(String, Box<dyn CreepLaw>)> = Vec::new();
        for name in &plan.conditions {
            let c = set.get(name.trim()).context("--condition")?;
            laws.push((c.name().to_string(), Box::new(c.law())));
        }
        if plan.with_kalker {
            laws.push(("kalker-linear".to_string(), Box::new(LinearKalker::full())));
        }
        let ellipse = match plan.ellipse {
            EllipseSpec::SemiAxes(a, b) => ContactEllipse::new(a, b)?,
            EllipseSpec::Hertz(h) => ContactEllipse::from_hertz(&h).context(
                "Hertz contact from --wheel-radius/--wheel-profile-radius/--rail-profile-radius",
            )?,
        };
        let contact = Contact::new(
            plan.normal_load_n,
            ellipse,
            plan.shear_modulus_pa,
            plan.poisson,
        )
        .context("contact from --semi-axes / Hertz inputs, --shear-modulus and --poisson")?;
        Ok(Self {
            laws,
            contact,
            plan,
        })
    }

    /// The normal load of the contact \[N\].
    pub fn normal_load_n(&self) -> f64 {
        self.contact.normal_load_n()
    }

    /// The points, condition by condition, each from creepage 0 to the largest (lazily:
    /// nothing is stored).
    pub fn rows(&self) -> impl Iterator<Item = CreepPoint<'_>> + '_ {
        let p = &self.plan;
        let n = p.points.max(2);
        let (ux, uy) = p.direction;
        let q = self.contact.normal_load_n();
        self.laws.iter().flat_map(move |(name, law)| {
            (0..n).map(move |i| {
                let s = p.creepage_max * i as f64 / (n - 1) as f64;
                let cr = Creepage {
                    longitudinal: s * ux,
                    lateral: s * uy,
                };
                let f = law.force(&self.contact, cr, p.speed_mps);
                CreepPoint {
                    condition: name,
                    creepage: s,
                    creepage_vector: cr,
                    force_coefficient: f.magnitude_n() / q,
                    force_n: f.magnitude_n(),
                    force_longitudinal_n: f.longitudinal_n,
                    force_lateral_n: f.lateral_n,
                }
            })
        })
    }

    /// Writes the CSV (see the module docs) to `out`, row by row.
    ///
    /// # Errors
    /// A write error.
    pub fn write_csv(&self, out: impl Write) -> Result<()> {
        let mut w = csv::Writer::from_writer(out);
        w.write_record(CSV_HEADER)?;
        let (speed, q) = (fmt(self.plan.speed_mps), fmt(self.normal_load_n()));
        for r in self.rows() {
            w.write_record([
                r.condition,
                &fmt(r.creepage),
                &fmt(r.creepage_vector.longitudinal),
                &fmt(r.creepage_vector.lateral),
                &fmt(r.force_coefficient),
                &fmt(r.force_n),
                &fmt(r.force_longitudinal_n),
                &fmt(r.force_lateral_n),
                &speed,
                &q,
            ])?;
        }
        w.flush()?;
        Ok(())
    }
}

/// Direction of the creepage for a creep curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Direction {
    /// Along the track.
    Longitudinal,
    /// Across the track.
    Lateral,
    /// At an angle from the longitudinal axis, in degrees.
    AngleDeg(f64),
}

impl Direction {
    /// Unit vector (longitudinal, lateral) of the direction; exact for the named axes.
    pub fn unit(self) -> (f64, f64) {
        match self {
            Direction::Longitudinal => (1.0, 0.0),
            Direction::Lateral => (0.0, 1.0),
            Direction::AngleDeg(d) => (d.to_radians().cos(), d.to_radians().sin()),
        }
    }
}

/// A direction by name (`longitudinal`/`long`/`x`, `lateral`/`lat`/`y`) or as an angle
/// in degrees from the longitudinal axis (−360 to 360).
///
/// # Errors
/// Anything else.
pub fn parse_direction(s: &str) -> Result<Direction, String> {
    match s {
        "longitudinal" | "long" | "x" => Ok(Direction::Longitudinal),
        "lateral" | "lat" | "y" => Ok(Direction::Lateral),
        other => match other.parse::<f64>() {
            Ok(d) if d.is_finite() && (-360.0..=360.0).contains(&d) => Ok(Direction::AngleDeg(d)),
            _ => Err(format!(
                "'{other}' is not a direction: use 'longitudinal', 'lateral' or an angle in degrees from the longitudinal axis (-360 to 360)"
            )),
        },
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn plan() -> CreepCurvePlan {
        CreepCurvePlan {
            conditions: vec!["dry".into(), " low".into()],
            with_kalker: true,
            speed_mps: 30.0,
            normal_load_n: 80_000.0,
            ellipse: EllipseSpec::SemiAxes(6e-3, 4.5e-3),
            shear_modulus_pa: 8.2e10,
            poisson: 0.28,
            creepage_max: 0.02,
            points: 11,
            direction: (1.0, 0.0),
        }
    }

    /// Three curves of 11 points; zero force at zero creepage; the dry curve above the
    /// low one; the CSV has the header and one line per point.
    #[test]
    fn curves_start_at_zero_and_dry_is_above_low() {
        let c = CreepCurves::new(&AdhesionSet::presets(), plan()).unwrap();
        let rows: Vec<CreepPoint<'_>> = c.rows().collect();
        assert_eq!(rows.len(), 33);
        assert_eq!(rows[11].condition, "low");
        assert_eq!(rows[32].condition, "kalker-linear");
        assert!(rows.iter().step_by(11).all(|r| r.force_n == 0.0));
        assert_eq!(rows[10].creepage, 0.02);
        for i in 1..11 {
            assert!(rows[i].force_coefficient > rows[11 + i].force_coefficient);
        }
        let mut csv = Vec::new();
        c.write_csv(&mut csv).unwrap();
        let csv = String::from_utf8(csv).unwrap();
        assert_eq!(csv.lines().count(), 34);
        assert!(csv.starts_with(&format!(
            "{}\ndry,0,0,0,0,0,0,0,30,80000\n",
            CSV_HEADER.join(",")
        )));
    }

    #[test]
    fn an_unknown_condition_is_named() {
        let mut p = plan();
        p.conditions.push("ice".into());
        let e = CreepCurves::new(&AdhesionSet::presets(), p).unwrap_err();
        let chain: Vec<String> = e.chain().map(|c| c.to_string()).collect();
        assert_eq!(chain[0], "--condition");
        assert!(chain[1].contains("'ice'"), "{chain:?}");
    }
}
