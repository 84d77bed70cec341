//! Hertz's elliptical contact between a wheel and a rail of the same elastic material.
//!
//! Axes: x along the track (rolling direction), y lateral, z normal. The contact ellipse
//! has semi-axis `a` along x and `b` along y.
//!
//! With relative curvature half-sums A = ½(1/R_wx + 1/R_rx) along x and
//! B = ½(1/R_wy + 1/R_ry) along y (radii positive for a convex surface; the rail is
//! straight along x) and the combined modulus 1/E* = 2(1 − ν²)/E, Johnson (Contact
//! Mechanics, 1985, §4.2 eq. 4.39) gives for the major semi-axis a_m (along the direction of
//! the *smaller* curvature A_m), the minor b_m = k'·a_m and the eccentricity e² = 1 − k'²:
//!
//! * B_m/A_m = [E(e)/(1 − e²) − K(e)] / [K(e) − E(e)]
//! * a_m³ = 3·Q·[K(e) − E(e)] / (2·π·E*·e²·A_m)
//!
//! Written with Carlson's symmetric integral R_D (DLMF 19.25.1) both become free of the
//! cancellation that plagues them near the circular case:
//!
//! * B_m/A_m = R_D(0, 1, k'²) / R_D(0, k'², 1)
//! * a_m³ = Q·R_D(0, k'², 1) / (2·π·E*·A_m)
//!
//! For k' = 1 this reduces to the circular contact a³ = 3·Q·R/(4·E*) with R = 1/(2A).
//!
//! The classical coefficients m, n (a = m·c, b = n·c with c = [3Q/(4E*(A+B))]^(1/3),
//! Timoshenko & Goodier) are available from [`hertz_coefficients`] for comparison with
//! textbook tables.

use crate::error::{ContactError, finite, in_range, positive};

/// The semi-axes of an elliptical contact patch, validated (both finite and > 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactEllipse {
    semi_axis_a_m: f64,
    semi_axis_b_m: f64,
}

impl ContactEllipse {
    /// A contact ellipse given directly by its semi-axes `a` (longitudinal) and `b`
    /// (lateral), in metres.
    pub fn new(semi_axis_a_m: f64, semi_axis_b_m: f64) -> Result<Self, ContactError> {
        Ok(Self {
            semi_axis_a_m: positive("semi_axis_a_m", semi_axis_a_m)?,
            semi_axis_b_m: positive("semi_axis_b_m", semi_axis_b_m)?,
        })
    }

    /// The Hertz contact ellipse for the given load, geometry and material.
    pub fn from_hertz(inputs: &HertzInputs) -> Result<Self, ContactError> {
        let h = inputs.solve()?;
        Ok(Self {
            semi_axis_a_m: h.semi_axis_a_m,
            semi_axis_b_m: h.semi_axis_b_m,
        })
    }

    /// Longitudinal semi-axis a \[m\].
    pub fn semi_axis_a_m(&self) -> f64 {
        self.semi_axis_a_m
    }

    /// Lateral semi-axis b \[m\].
    pub fn semi_axis_b_m(&self) -> f64 {
        self.semi_axis_b_m
    }

    /// The ratio a/b \[-\], the argument of Kalker's table.
    pub fn ratio_a_over_b(&self) -> f64 {
        self.semi_axis_a_m / self.semi_axis_b_m
    }

    /// Area π·a·b \[m²\].
    pub fn area_m2(&self) -> f64 {
        std::f64::consts::PI * self.semi_axis_a_m * self.semi_axis_b_m
    }
}

/// Inputs of a Hertz wheel/rail contact. Radii are positive for a convex surface.
///
/// | field | unit | range |
/// |---|---|---|
/// | `normal_load_n` | N | > 0 |
/// | `wheel_rolling_radius_m` | m | > 0 (0.457 m for a 914 mm wheel) |
/// | `wheel_transverse_radius_m` | m | `None` for a conical tread (straight profile); > 0 convex, < 0 concave (worn) |
/// | `rail_transverse_radius_m` | m | > 0 (rail head crown, e.g. 0.3 m) |
/// | `youngs_modulus_pa` | Pa | > 0 (steel 2.1e11) |
/// | `poisson_ratio` | - | (0, 0.5) |
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzInputs {
    /// Normal load Q on the contact \[N\].
    pub normal_load_n: f64,
    /// Wheel rolling radius, the curvature radius along x \[m\].
    pub wheel_rolling_radius_m: f64,
    /// Wheel tread transverse radius \[m\]; `None` for a straight (conical) tread.
    pub wheel_transverse_radius_m: Option<f64>,
    /// Rail head transverse (crown) radius \[m\].
    pub rail_transverse_radius_m: f64,
    /// Young's modulus E of both bodies \[Pa\].
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio ν of both bodies \[-\].
    pub poisson_ratio: f64,
}

/// Full result of a Hertz calculation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzSolution {
    /// Longitudinal semi-axis a \[m\].
    pub semi_axis_a_m: f64,
    /// Lateral semi-axis b \[m\].
    pub semi_axis_b_m: f64,
    /// Maximum contact pressure p0 = 3Q/(2πab) \[Pa\].
    pub max_pressure_pa: f64,
    /// Relative curvature half-sum along x, A \[1/m\].
    pub curvature_a_per_m: f64,
    /// Relative curvature half-sum along y, B \[1/m\].
    pub curvature_b_per_m: f64,
}

impl HertzInputs {
    /// Validates the inputs and solves the Hertz problem.
    pub fn solve(&self) -> Result<HertzSolution, ContactError> {
        let q = positive("normal_load_n", self.normal_load_n)?;
        let rw = positive("wheel_rolling_radius_m", self.wheel_rolling_radius_m)?;
        let rr = positive("rail_transverse_radius_m", self.rail_transverse_radius_m)?;
        let e = positive("youngs_modulus_pa", self.youngs_modulus_pa)?;
        let nu = in_range(
            "poisson_ratio",
            self.poisson_ratio,
            0.0,
            0.5,
            true,
            "(0, 0.5)",
        )?;
        let wheel_y_curv = match self.wheel_transverse_radius_m {
            None => 0.0,
            Some(r) => {
                finite("wheel_transverse_radius_m", r)?;
                if r == 0.0 {
                    return Err(ContactError::OutOfRange {
                        field: "wheel_transverse_radius_m",
                        value: r,
                        range: "non-zero (negative for a concave tread; omit for a conical one)",
                    });
                }
                1.0 / r
            }
        };
        let curv_a = 0.5 * (1.0 / rw);
        let curv_b = 0.5 * (wheel_y_curv + 1.0 / rr);
        let e_star = e / (2.0 * (1.0 - nu * nu));
        let (a, b) = hertz_semi_axes(q, curv_a, curv_b, e_star)?;
        Ok(HertzSolution {
            semi_axis_a_m: a,
            semi_axis_b_m: b,
            max_pressure_pa: 3.0 * q / (2.0 * std::f64::consts::PI * a * b),
            curvature_a_per_m: curv_a,
            curvature_b_per_m: curv_b,
        })
    }
}

/// Hertz semi-axes (a along the direction of curvature `curv_a`, b along `curv_b`) for
/// load `q` \[N\], relative curvature half-sums \[1/m\] and combined modulus `e_star` \[Pa\].
pub fn hertz_semi_axes(
    q: f64,
    curv_a: f64,
    curv_b: f64,
    e_star: f64,
) -> Result<(f64, f64), ContactError> {
    positive("normal_load_n", q)?;
    positive("combined_modulus_pa", e_star)?;
    for (direction, v) in [("longitudinal", curv_a), ("lateral", curv_b)] {
        finite("relative_curvature_per_m", v)?;
        if v <= 0.0 {
            return Err(ContactError::NonConvexContact {
                direction,
                value_per_m: v,
            });
        }
    }
    // Major axis lies along the smaller curvature.
    let (a_small, a_large) = if curv_a <= curv_b {
        (curv_a, curv_b)
    } else {
        (curv_b, curv_a)
    };
    let k_prime = minor_to_major_ratio(a_large / a_small);
    let rd = carlson_rd(0.0, k_prime * k_prime, 1.0);
    let major = (q * rd / (2.0 * std::f64::consts::PI * e_star * a_small)).cbrt();
    let minor = major * k_prime;
    Ok(if curv_a <= curv_b {
        (major, minor)
    } else {
        (minor, major)
    })
}

/// Timoshenko's Hertz coefficients (m, n) for cos θ = |B − A|/(A + B), θ in radians
/// (0 < θ ≤ π/2): a_major = m·c, b_minor = n·c with c = [3Q/(4E*(A + B))]^(1/3).
pub fn hertz_coefficients(theta_rad: f64) -> Result<(f64, f64), ContactError> {
    in_range(
        "theta_rad",
        theta_rad,
        1e-6,
        std::f64::consts::FRAC_PI_2,
        false,
        "[1e-6, π/2]",
    )?;
    let cos_t = theta_rad.cos();
    // Take A + B = 2 and E* = 3/4, Q = 1 so that c = (1/2)^(1/3)·... keep it general:
    let (a_small, a_large) = (1.0 - cos_t, 1.0 + cos_t);
    let (q, e_star) = (1.0, 1.0);
    let k_prime = minor_to_major_ratio(a_large / a_small);
    let rd = carlson_rd(0.0, k_prime * k_prime, 1.0);
    let major = (q * rd / (2.0 * std::f64::consts::PI * e_star * a_small)).cbrt();
    let c = (3.0 * q / (4.0 * e_star * (a_small + a_large))).cbrt();
    Ok((major / c, major * k_prime / c))
}

/// Solves R_D(0, 1, k'²) / R_D(0, k'², 1) = `ratio` (≥ 1) for k' in (0, 1] by bisection on
/// ln k' (the left side decreases monotonically from +∞ to 1).
fn minor_to_major_ratio(ratio: f64) -> f64 {
    if ratio <= 1.0 + 1e-15 {
        return 1.0;
    }
    let f = |kp: f64| {
        let k2 = kp * kp;
        carlson_rd(0.0, 1.0, k2) / carlson_rd(0.0, k2, 1.0) - ratio
    };
    let (mut lo, mut hi) = (-40.0_f64, 0.0_f64); // ln k' from e^-40 to 1
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid.exp()) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-15 {
            break;
        }
    }
    (0.5 * (lo + hi)).exp()
}

/// Carlson's symmetric elliptic integral of the second kind
/// R_D(x, y, z) = (3/2)∫₀^∞ dt / [(t+x)^½ (t+y)^½ (t+z)^(3/2)], x, y ≥ 0 (at most one
/// zero), z > 0. Duplication algorithm (Carlson 1995, Numer. Algorithms 10, 13–26), with
/// the fifth-order series; relative error below 1e-15 at the tolerance used.
pub fn carlson_rd(mut x: f64, mut y: f64, mut z: f64) -> f64 {
    const ERRTOL: f64 = 0.0015;
    const C1: f64 = 3.0 / 14.0;
    const C2: f64 = 1.0 / 6.0;
    const C3: f64 = 9.0 / 22.0;
    const C4: f64 = 3.0 / 26.0;
    const C5: f64 = 0.25 * C3;
    const C6: f64 = 1.5 * C4;
    let mut sum = 0.0;
    let mut fac = 1.0;
    let (mut delx, mut dely, mut delz, mut ave);
    loop {
        let (sx, sy, sz) = (x.sqrt(), y.sqrt(), z.sqrt());
        let alamb = sx * (sy + sz) + sy * sz;
        sum += fac / (sz * (z + alamb));
        fac *= 0.25;
        x = 0.25 * (x + alamb);
        y = 0.25 * (y + alamb);
        z = 0.25 * (z + alamb);
        ave = 0.2 * (x + y + 3.0 * z);
        delx = (ave - x) / ave;
        dely = (ave - y) / ave;
        delz = (ave - z) / ave;
        if delx.abs().max(dely.abs()).max(delz.abs()) <= ERRTOL {
            break;
        }
    }
    let ea = delx * dely;
    let eb = delz * delz;
    let ec = ea - eb;
    let ed = ea - 6.0 * eb;
    let ee = ed + ec + ec;
    3.0 * sum
        + fac
            * (1.0
                + ed * (-C1 + C5 * ed - C6 * delz * ee)
                + delz * (C2 * ee + delz * (-C3 * ec + delz * C4 * ea)))
            / (ave * ave.sqrt())
}
