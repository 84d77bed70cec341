//! # contact-model
//!
//! The wheel/rail contact for the adhesion toolkit: Hertz's contact ellipse, Kalker's
//! linear creep coefficients, and the creep laws that turn creepage into tangential force
//! (Kalker's linear law and Polach's 2005 method with slip-velocity-dependent friction),
//! with the four adhesion conditions of the study as named parameter sets.
//!
//! ## What is modelled
//! * [`hertz`]: elliptical Hertz contact of two bodies of the same steel, from the normal
//!   load, the principal curvatures and E, ν (or semi-axes given directly).
//! * [`kalker`]: c11, c22, c23 for 0.1 ≤ a/b ≤ 10 and 0 ≤ ν ≤ 0.5, interpolated in Kalker's
//!   table; f11 = G·a·b·c11, f22 = G·a·b·c22.
//! * [`creep`]: the [`CreepLaw`] trait with [`LinearKalker`] and [`Polach`].
//! * [`adhesion`]: presets `dry`, `wet` (Polach 2005), `low`, `very-low` (project
//!   assumption) and user sets from TOML.
//!
//! ## Assumptions and conventions
//! * SI units throughout: N, m, Pa, m/s; creepage is dimensionless.
//! * Spin creepage is neglected (plan-view vehicle model; Polach's simplified method).
//! * Force on the **wheel**, opposing the creepage (see [`creep`] for the sign convention);
//!   all laws are odd in the creepage and give zero force at zero creepage.
//! * Wheel and rail have the same elastic constants.
//!
//! ## Not covered
//! Spin, non-elliptical (non-Hertzian) contact, conformal contact, Kalker's asymptotes for
//! very slender ellipses (a/b outside 0.1…10 is refused), temperature effects on friction.
//!
//! ## References
//! * O. Polach, "Creep forces in simulations of traction vehicles running on adhesion
//!   limit", Wear 258 (2005) 992–1000.
//! * J.J. Kalker, "On the rolling contact of two elastic bodies in the presence of dry
//!   friction", PhD thesis, TH Delft, 1967.
//! * K.L. Johnson, *Contact Mechanics*, Cambridge University Press, 1985 (§4.2, Table E.3).
//! * S.P. Timoshenko, J.N. Goodier, *Theory of Elasticity*, 3rd ed., 1970, §140 (Hertz m, n).
//! * B.C. Carlson, "Numerical computation of real or complex elliptic integrals",
//!   Numerical Algorithms 10 (1995) 13–26.

pub mod adhesion;
pub mod creep;
pub mod error;
pub mod hertz;
pub mod kalker;

pub use adhesion::{AdhesionCondition, AdhesionSet, Preset};
pub use creep::{Contact, CreepForce, CreepLaw, Creepage, LinearKalker, Polach, PolachParams};
pub use error::ContactError;
pub use hertz::{ContactEllipse, HertzInputs, HertzSolution};
pub use kalker::KalkerCoefficients;
