//! Creep laws: tangential contact force as a function of creepage.
//!
//! ## Sign convention
//!
//! Creepage ξ is the rigid slip velocity of the *wheel* relative to the *rail* at the
//! contact, divided by the vehicle speed V: ξ_x = (v_wheel,x − v_rail,x)/V along the track,
//! ξ_y likewise laterally (dimensionless). The force returned is the tangential force the
//! rail exerts **on the wheel**, which opposes the creepage: in the linear range
//! F_x = −f11·ξ_x, F_y = −f22·ξ_y. Every law here is odd in the creepage,
//! F(−ξ) = −F(ξ), and gives exactly zero force (never NaN) at zero creepage.
//!
//! Spin creepage is neglected throughout (as in the paper and in Polach's simplified
//! method used here).

use crate::error::{ContactError, finite, in_range, positive};
use crate::hertz::ContactEllipse;
use crate::kalker::KalkerCoefficients;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// One wheel/rail contact, validated and with its derived constants precomputed so that a
/// creep-law evaluation costs only a handful of flops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    normal_load_n: f64,
    ellipse: ContactEllipse,
    shear_modulus_pa: f64,
    kalker: KalkerCoefficients,
    f11_n: f64,
    f22_n: f64,
    /// π·G·a·b/(4·Q): multiplies c·s/μ to give Polach's ε.
    eps_scale: f64,
}

impl Contact {
    /// A contact with Kalker coefficients taken from the table for the ellipse's a/b and
    /// Poisson's ratio `poisson_ratio`.
    pub fn new(
        normal_load_n: f64,
        ellipse: ContactEllipse,
        shear_modulus_pa: f64,
        poisson_ratio: f64,
    ) -> Result<Self, ContactError> {
        in_range("poisson_ratio", poisson_ratio, 0.0, 0.5, true, "(0, 0.5)")?;
        let kalker = KalkerCoefficients::for_ellipse(&ellipse, poisson_ratio)?;
        Self::with_coefficients(normal_load_n, ellipse, shear_modulus_pa, kalker)
    }

    /// A contact with given Kalker coefficients (e.g. c11 = c22 for checks).
    pub fn with_coefficients(
        normal_load_n: f64,
        ellipse: ContactEllipse,
        shear_modulus_pa: f64,
        kalker: KalkerCoefficients,
    ) -> Result<Self, ContactError> {
        let q = positive("normal_load_n", normal_load_n)?;
        let g = positive("shear_modulus_pa", shear_modulus_pa)?;
        positive("c11", kalker.c11)?;
        positive("c22", kalker.c22)?;
        finite("c23", kalker.c23)?;
        let ab = ellipse.semi_axis_a_m() * ellipse.semi_axis_b_m();
        Ok(Self {
            normal_load_n: q,
            ellipse,
            shear_modulus_pa: g,
            kalker,
            f11_n: g * ab * kalker.c11,
            f22_n: g * ab * kalker.c22,
            eps_scale: PI * g * ab / (4.0 * q),
        })
    }

    /// Normal load Q \[N\].
    pub fn normal_load_n(&self) -> f64 {
        self.normal_load_n
    }
    /// The contact ellipse.
    pub fn ellipse(&self) -> &ContactEllipse {
        &self.ellipse
    }
    /// Shear modulus G \[Pa\].
    pub fn shear_modulus_pa(&self) -> f64 {
        self.shear_modulus_pa
    }
    /// Kalker's coefficients of this contact.
    pub fn kalker(&self) -> &KalkerCoefficients {
        &self.kalker
    }
    /// Longitudinal creep coefficient f11 = G·a·b·c11 \[N\].
    pub fn f11_n(&self) -> f64 {
        self.f11_n
    }
    /// Lateral creep coefficient f22 = G·a·b·c22 \[N\].
    pub fn f22_n(&self) -> f64 {
        self.f22_n
    }
    /// Lateral/spin coefficient f23 = G·(ab)^(3/2)·c23 \[N·m\].
    pub fn f23_nm(&self) -> f64 {
        let ab = self.ellipse.semi_axis_a_m() * self.ellipse.semi_axis_b_m();
        self.shear_modulus_pa * ab.powf(1.5) * self.kalker.c23
    }
}

/// Longitudinal and lateral creepage \[-\] (see the module's sign convention).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Creepage {
    /// ξ_x, along the track \[-\].
    pub longitudinal: f64,
    /// ξ_y, lateral \[-\].
    pub lateral: f64,
}

impl Creepage {
    /// Creepage of magnitude `magnitude` at `angle_rad` from the longitudinal axis.
    pub fn from_polar(magnitude: f64, angle_rad: f64) -> Self {
        Self {
            longitudinal: magnitude * angle_rad.cos(),
            lateral: magnitude * angle_rad.sin(),
        }
    }
    /// Magnitude √(ξ_x² + ξ_y²) \[-\].
    pub fn magnitude(&self) -> f64 {
        self.longitudinal.hypot(self.lateral)
    }
}

/// Tangential force on the wheel \[N\].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CreepForce {
    /// F_x along the track \[N\].
    pub longitudinal_n: f64,
    /// F_y lateral \[N\].
    pub lateral_n: f64,
}

impl CreepForce {
    /// Magnitude \[N\].
    pub fn magnitude_n(&self) -> f64 {
        self.longitudinal_n.hypot(self.lateral_n)
    }
}

/// A creep law: the tangential force on the wheel for a creepage at a given speed.
///
/// Implementations are pure functions of their inputs (deterministic, `Send + Sync`) and do
/// not allocate. Non-finite creepage or speed is not checked here (this is the hot path of
/// the vehicle model); the caller validates its inputs once.
pub trait CreepLaw: Send + Sync + std::fmt::Debug {
    /// Force on the wheel for `creepage` at vehicle speed `speed_mps` \[m/s\].
    fn force(&self, contact: &Contact, creepage: Creepage, speed_mps: f64) -> CreepForce;

    /// Ratio of this law's small-creepage slope to Kalker's (1 for the full linear law,
    /// (k_A + k_S)/2 for Polach). Multiplies f11 and f22 to linearise the law.
    fn initial_slope_factor(&self) -> f64;

    /// Forces at the two wheels of a wheelset, whose creepages are (−ξ_x, ξ_y) on the left
    /// and (ξ_x, ξ_y) on the right (same contact). Returns (left, right). Laws whose force
    /// magnitude depends only on |ξ| (Polach) override this to evaluate it once.
    #[inline]
    fn force_pair(
        &self,
        contact: &Contact,
        creepage_right: Creepage,
        speed_mps: f64,
    ) -> (CreepForce, CreepForce) {
        let left = Creepage {
            longitudinal: -creepage_right.longitudinal,
            lateral: creepage_right.lateral,
        };
        (
            self.force(contact, left, speed_mps),
            self.force(contact, creepage_right, speed_mps),
        )
    }
}

/// Kalker's linear law F_x = −s·f11·ξ_x, F_y = −s·f22·ξ_y, with a slope factor s
/// (1 for Kalker's theory; use [`PolachParams::initial_slope_factor`] to get the
/// linearisation of a Polach condition).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearKalker {
    slope_factor: f64,
}

impl LinearKalker {
    /// Kalker's full linear theory.
    pub fn full() -> Self {
        Self { slope_factor: 1.0 }
    }
    /// The linear law with slope `slope_factor` × Kalker (> 0, ≤ 10).
    pub fn scaled(slope_factor: f64) -> Result<Self, ContactError> {
        in_range("slope_factor", slope_factor, 0.0, 10.0, false, "(0, 10]")?;
        positive("slope_factor", slope_factor)?;
        Ok(Self { slope_factor })
    }
}

impl CreepLaw for LinearKalker {
    #[inline]
    fn force(&self, contact: &Contact, creepage: Creepage, _speed_mps: f64) -> CreepForce {
        CreepForce {
            longitudinal_n: -self.slope_factor * contact.f11_n * creepage.longitudinal,
            lateral_n: -self.slope_factor * contact.f22_n * creepage.lateral,
        }
    }
    fn initial_slope_factor(&self) -> f64 {
        self.slope_factor
    }
}

/// The five parameters of Polach's creep-force model (O. Polach, "Creep forces in
/// simulations of traction vehicles running on adhesion limit", Wear 258 (2005) 992–1000).
///
/// | field (TOML key) | symbol | unit | range |
/// |---|---|---|---|
/// | `k_a` | k_A, reduction in the area of adhesion | - | (0, 1] |
/// | `k_s` | k_S, reduction in the area of slip | - | (0, k_A] |
/// | `mu_0` | μ0, maximum friction coefficient | - | (0, 2] |
/// | `limit_friction_ratio` | A = μ∞/μ0 | - | [0, 1] |
/// | `friction_decay_s_per_m` | B, exponential friction decrease | s/m | [0, 100] |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolachParams {
    /// k_A \[-\].
    pub k_a: f64,
    /// k_S \[-\].
    pub k_s: f64,
    /// μ0 \[-\].
    pub mu_0: f64,
    /// A = μ∞/μ0 \[-\].
    pub limit_friction_ratio: f64,
    /// B \[s/m\].
    pub friction_decay_s_per_m: f64,
}

impl PolachParams {
    /// Validates every parameter against its range (see the table above).
    pub fn check(&self) -> Result<(), ContactError> {
        in_range("k_a", self.k_a, 0.0, 1.0, false, "(0, 1]")?;
        positive("k_a", self.k_a)?;
        in_range("k_s", self.k_s, 0.0, 1.0, false, "(0, 1]")?;
        positive("k_s", self.k_s)?;
        if self.k_s > self.k_a {
            // Polach (2005): k_S ≤ k_A ≤ 1. With k_S > k_A the force would overshoot μ·Q.
            return Err(ContactError::OutOfRange {
                field: "k_s",
                value: self.k_s,
                range: "(0, k_a] (Polach: k_S <= k_A <= 1)",
            });
        }
        in_range("mu_0", self.mu_0, 0.0, 2.0, false, "(0, 2]")?;
        positive("mu_0", self.mu_0)?;
        in_range(
            "limit_friction_ratio",
            self.limit_friction_ratio,
            0.0,
            1.0,
            false,
            "[0, 1]",
        )?;
        in_range(
            "friction_decay_s_per_m",
            self.friction_decay_s_per_m,
            0.0,
            100.0,
            false,
            "[0, 100]",
        )?;
        Ok(())
    }

    /// (k_A + k_S)/2: the ratio of Polach's initial creep slope to Kalker's.
    pub fn initial_slope_factor(&self) -> f64 {
        0.5 * (self.k_a + self.k_s)
    }

    /// Friction coefficient μ = μ0·[(1 − A)·e^(−B·w) + A] at slip velocity `w` \[m/s\].
    #[inline]
    pub fn friction(&self, slip_velocity_mps: f64) -> f64 {
        let a = self.limit_friction_ratio;
        self.mu_0 * ((1.0 - a) * (-self.friction_decay_s_per_m * slip_velocity_mps).exp() + a)
    }
}

/// Polach's creep law (spin neglected) with slip-velocity-dependent friction.
///
/// With s = |ξ|, c = √((c11·ξ_x/s)² + (c22·ξ_y/s)²), w = s·V, μ from
/// [`PolachParams::friction`] and ε = π·G·a·b·c·s/(4·Q·μ):
///
/// F = (2·Q·μ/π)·[k_A·ε/(1 + (k_A·ε)²) + arctan(k_S·ε)],  F_x = −F·ξ_x/s,  F_y = −F·ξ_y/s.
///
/// Small creepage: F → ((k_A + k_S)/2)·G·a·b·c·s. Large creepage: F/Q → μ0·A.
/// The force is collinear with the creepage, so with c11 ≠ c22 its small-creepage limit
/// differs from the linear Kalker law except along the axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Polach {
    params: PolachParams,
}

impl Polach {
    /// A Polach law with validated parameters.
    pub fn new(params: PolachParams) -> Result<Self, ContactError> {
        params.check()?;
        Ok(Self { params })
    }
    /// For parameters that have already passed [`PolachParams::check`].
    pub(crate) fn new_prevalidated(params: PolachParams) -> Self {
        debug_assert!(params.check().is_ok());
        Self { params }
    }
    /// The parameters.
    pub fn params(&self) -> &PolachParams {
        &self.params
    }

    /// Force magnitude F \[N\] for creepage magnitude `s` with combined coefficient `c`.
    #[inline]
    fn magnitude(&self, contact: &Contact, c_times_s: f64, s: f64, speed_mps: f64) -> f64 {
        let p = &self.params;
        let mu = p.friction(s * speed_mps.abs());
        let eps = contact.eps_scale * c_times_s / mu;
        let ka_eps = p.k_a * eps;
        (2.0 * contact.normal_load_n * mu / PI)
            * (ka_eps / (1.0 + ka_eps * ka_eps) + (p.k_s * eps).atan())
    }
}

impl Polach {
    /// F/s for creepage (ξ_x, ξ_y): the common factor of both components.
    #[inline]
    fn force_over_creepage(&self, contact: &Contact, sx: f64, sy: f64, speed_mps: f64) -> f64 {
        // Plain square roots rather than `hypot`: creepages are far from overflow and
        // `hypot`'s scaling costs more than the rest of the law.
        let s = (sx * sx + sy * sy).sqrt();
        if s == 0.0 {
            return 0.0;
        }
        // c·s = √((c11·ξx)² + (c22·ξy)²), no division needed.
        let (cx, cy) = (contact.kalker.c11 * sx, contact.kalker.c22 * sy);
        let c_times_s = (cx * cx + cy * cy).sqrt();
        self.magnitude(contact, c_times_s, s, speed_mps) / s
    }
}

impl CreepLaw for Polach {
    #[inline]
    fn force_pair(
        &self,
        contact: &Contact,
        creepage_right: Creepage,
        speed_mps: f64,
    ) -> (CreepForce, CreepForce) {
        // |(−ξ_x, ξ_y)| = |(ξ_x, ξ_y)| and c·s is even in ξ_x: one magnitude serves both.
        let (sx, sy) = (creepage_right.longitudinal, creepage_right.lateral);
        let k = self.force_over_creepage(contact, sx, sy, speed_mps);
        (
            CreepForce {
                longitudinal_n: k * sx,
                lateral_n: -k * sy,
            },
            CreepForce {
                longitudinal_n: -k * sx,
                lateral_n: -k * sy,
            },
        )
    }

    #[inline]
    fn force(&self, contact: &Contact, creepage: Creepage, speed_mps: f64) -> CreepForce {
        let (sx, sy) = (creepage.longitudinal, creepage.lateral);
        let k = self.force_over_creepage(contact, sx, sy, speed_mps);
        CreepForce {
            longitudinal_n: -k * sx,
            lateral_n: -k * sy,
        }
    }
    fn initial_slope_factor(&self) -> f64 {
        self.params.initial_slope_factor()
    }
}
