//! Track geometry along the track: horizontal curvature κ(s) and cant φ(s).
//!
//! Both are piecewise linear in the distance s: constant-radius curves are constant κ,
//! clothoid transition spirals have κ (and the cant ramp φ) linear over the transition,
//! reverse curves are two curves of opposite sign back to back. Between the knots the
//! track heading θ(s) = ∫κ ds (piecewise quadratic) and the lateral position of the
//! centreline Y(s) = ∫θ ds (piecewise cubic, small angles) are integrated exactly; the
//! model uses them for the geometric terms of the suspension deflections (the track's
//! change of heading and its versine between two bodies of the vehicle).
//!
//! Sign conventions: κ > 0 curves to the left (y is to the left); φ > 0 raises the right
//! rail (the outer rail of a left-hand curve), so gravity then pulls towards +y.
//!
//! Two sources, one type ([`TrackGeometry`]):
//! * a geometry table (`distance_m, curvature_1pm, cant_rad`; the CLI reads the CSV file,
//!   this crate takes the columns: [`TrackGeometry::from_samples`]), held constant beyond
//!   its ends, and refused by the simulation unless it covers the whole run;
//! * the scenario shorthand ([`CurveSpec`], `[track] curves = [...]`,
//!   [`TrackGeometry::from_curves`]), straight level track outside the curves.
//!
//! | parameter | unit | range | provenance |
//! |---|---|---|---|
//! | radius | m | ≥ [`MIN_RADIUS_M`] = 150 (|κ| ≤ 1/150) | project choice: below ≈ 150 m a bogie coach is in hard flange contact and the plan-view linear-geometry model is not meaningful |
//! | cant | mm over [`CANT_BASE_M`] | ≤ [`MAX_CANT_MM`] = 180 | UK/European maximum applied cant (NR/L2/TRK/2049 Track Design Handbook: 180 mm) |
//! | cant angle | rad | \|φ\| ≤ asin(0.18/1.5) = 0.1203 | from the two above |
//!
//! Cant in millimetres is the height difference of the rails measured between the rail-head
//! centres, `S = 1500 mm` for standard gauge (NR/L2/TRK/2049 B.1.1; the origin of the
//! well-known equilibrium cant 11.82·V²/R with V in km/h): φ = asin(h/S).

use crate::error::VehicleError;
use serde::{Deserialize, Serialize};

/// Distance between rail-head centres over which cant is measured, standard gauge \[m\]
/// (NR/L2/TRK/2049 Track Design Handbook B.1.1: 1500 mm).
pub const CANT_BASE_M: f64 = 1.5;
/// Smallest accepted curve radius \[m\] (project choice, see the module table).
pub const MIN_RADIUS_M: f64 = 150.0;
/// Largest accepted cant \[mm\] (NR/L2/TRK/2049: 180 mm maximum applied cant).
pub const MAX_CANT_MM: f64 = 180.0;
/// Largest accepted geometry table \[rows\]: 10⁶ rows is 1000 km at 1 m spacing.
pub const MAX_GEOMETRY_POINTS: usize = 1_000_000;

/// Largest accepted |κ| \[1/m\].
pub const fn max_curvature_1pm() -> f64 {
    1.0 / MIN_RADIUS_M
}

/// Largest accepted |φ| \[rad\] = asin(0.180/1.5).
pub fn max_cant_rad() -> f64 {
    (MAX_CANT_MM * 1e-3 / CANT_BASE_M).asin()
}

/// Cant angle \[rad\] of a cant of `mm` millimetres over [`CANT_BASE_M`] (unchecked).
pub fn cant_rad_from_mm(mm: f64) -> f64 {
    (mm * 1e-3 / CANT_BASE_M).asin()
}

/// Cant \[mm\] over [`CANT_BASE_M`] of a cant angle \[rad\].
pub fn cant_mm_from_rad(rad: f64) -> f64 {
    rad.sin() * CANT_BASE_M * 1e3
}

/// Equilibrium (balance) cant angle \[rad\] for speed `v` \[m/s\] on curvature `kappa` \[1/m\]:
/// the angle at which the lateral specific force in the canted plane, V²κ·cos φ − g·sin φ,
/// vanishes: tan φ = V²κ/g.
pub fn balance_cant_rad(v_mps: f64, kappa_1pm: f64) -> f64 {
    (v_mps * v_mps * kappa_1pm / crate::model::GRAVITY_MPS2).atan()
}

/// The track at one distance.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrackPoint {
    /// Curvature κ \[1/m\] (+ left).
    pub curvature_1pm: f64,
    /// dκ/ds \[1/m²\].
    pub curvature_slope_1pm2: f64,
    /// Cant φ \[rad\] (+ right rail high).
    pub cant_rad: f64,
    /// dφ/ds \[rad/m\].
    pub cant_slope_radpm: f64,
    /// Track heading θ = ∫κ ds from the first knot \[rad\] (only differences are used).
    pub heading_rad: f64,
    /// Lateral position of the centreline Y = ∫θ ds from the first knot \[m\] (small
    /// angles; only differences are used).
    pub lateral_m: f64,
}

/// One curve of the scenario shorthand: an entry transition (clothoid: κ and cant linear
/// in distance), a constant-radius body, an exit transition.
///
/// | key | unit | range | meaning |
/// |---|---|---|---|
/// | `start_m` | m | [-1e7, 1e7] | start of the entry transition (leading-wheelset distance) |
/// | `transition_m` | m | (0, 2000] | length of the entry (and, by default, the exit) transition |
/// | `exit_transition_m` | m | (0, 2000], default `transition_m` | length of the exit transition |
/// | `length_m` | m | [0, 1e5] | length of the constant-radius part |
/// | `radius_m` | m | \|R\| ≥ 150, signed: + left-hand, − right-hand | radius |
/// | `cant_mm` | mm | [0, 180], default 0 | cant (superelevation of the outer rail over 1500 mm), applied towards the inside of the curve |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurveSpec {
    /// Start of the entry transition \[m\].
    pub start_m: f64,
    /// Entry transition length \[m\].
    pub transition_m: f64,
    /// Exit transition length \[m\] (default: `transition_m`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exit_transition_m: Option<f64>,
    /// Length of the constant-radius part \[m\].
    pub length_m: f64,
    /// Radius \[m\], + left-hand, − right-hand.
    pub radius_m: f64,
    /// Cant \[mm\] over 1500 mm.
    #[serde(default)]
    pub cant_mm: f64,
}

impl CurveSpec {
    /// Where the exit transition ends \[m\].
    pub fn end_m(&self) -> f64 {
        self.start_m
            + self.transition_m
            + self.length_m
            + self.exit_transition_m.unwrap_or(self.transition_m)
    }
}

/// Validated track geometry: curvature and cant, piecewise linear between knots.
/// The empty geometry is straight level track.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrackGeometry {
    s_m: Vec<f64>,
    kappa: Vec<f64>,
    phi: Vec<f64>,
    theta: Vec<f64>,
    y_m: Vec<f64>,
    /// True for a measured table (the run must stay inside it).
    bounded: bool,
}

fn geometry_err(msg: String) -> VehicleError {
    VehicleError::TrackGeometry(msg)
}

impl TrackGeometry {
    /// Straight level track.
    pub fn straight() -> Self {
        Self::default()
    }

    /// True when the track is straight and level everywhere.
    pub fn is_straight(&self) -> bool {
        self.kappa.iter().all(|k| *k == 0.0) && self.phi.iter().all(|p| *p == 0.0)
    }

    /// From a geometry table: distances strictly increasing, every value finite, |κ| ≤
    /// 1/[`MIN_RADIUS_M`], |φ| ≤ [`max_cant_rad`]; at least 2 rows. Held constant beyond
    /// its ends (the simulation refuses a run that leaves it: [`TrackGeometry::check_covers`]).
    pub fn from_samples(
        distance_m: &[f64],
        curvature_1pm: &[f64],
        cant_rad: &[f64],
    ) -> Result<Self, VehicleError> {
        let n = distance_m.len();
        if curvature_1pm.len() != n || cant_rad.len() != n {
            return Err(geometry_err(format!(
                "columns of different lengths: distance_m {n}, curvature_1pm {}, cant_rad {}",
                curvature_1pm.len(),
                cant_rad.len()
            )));
        }
        if n < 2 {
            return Err(geometry_err(format!("needs at least 2 rows, got {n}")));
        }
        if n > MAX_GEOMETRY_POINTS {
            return Err(geometry_err(format!(
                "{n} rows: more than {MAX_GEOMETRY_POINTS}"
            )));
        }
        let (kmax, pmax) = (max_curvature_1pm(), max_cant_rad());
        for i in 0..n {
            let (s, k, p) = (distance_m[i], curvature_1pm[i], cant_rad[i]);
            if !(s.is_finite() && k.is_finite() && p.is_finite()) {
                return Err(geometry_err(format!(
                    "data row {}: distance_m = {s}, curvature_1pm = {k}, cant_rad = {p}: every value must be finite",
                    i + 1
                )));
            }
            if i > 0 && s <= distance_m[i - 1] {
                return Err(geometry_err(format!(
                    "distance must increase strictly: data row {} has {s} m after {} m",
                    i + 1,
                    distance_m[i - 1]
                )));
            }
            if k.abs() > kmax {
                return Err(geometry_err(format!(
                    "data row {}: curvature_1pm = {k} is a radius of {:.1} m, below the accepted minimum {MIN_RADIUS_M} m (|curvature_1pm| <= {kmax:.6}; is the column a radius, or in 1/km?)",
                    i + 1,
                    1.0 / k.abs()
                )));
            }
            if p.abs() > pmax {
                return Err(geometry_err(format!(
                    "data row {}: cant_rad = {p} is {:.0} mm, beyond the accepted {MAX_CANT_MM} mm (|cant_rad| <= {pmax:.4}; is the column in mm or degrees?)",
                    i + 1,
                    cant_mm_from_rad(p.abs().min(std::f64::consts::FRAC_PI_2))
                )));
            }
        }
        Ok(Self::from_knots(
            distance_m.to_vec(),
            curvature_1pm.to_vec(),
            cant_rad.to_vec(),
            true,
        ))
    }

    /// From the scenario shorthand: curves in order of `start_m`, none overlapping the
    /// previous one (a curve may start exactly where the previous ends: a reverse curve);
    /// straight level track elsewhere. Field names in errors are `track.curves[k].<key>`.
    pub fn from_curves(curves: &[CurveSpec]) -> Result<Self, VehicleError> {
        use crate::error::check_range;
        let (mut s, mut k, mut p) = (Vec::new(), Vec::new(), Vec::new());
        let mut prev_end = f64::NEG_INFINITY;
        for (i, c) in curves.iter().enumerate() {
            let f = |key: &str| format!("track.curves[{i}].{key}");
            check_range(&f("start_m"), c.start_m, -1e7, 1e7, false)?;
            check_range(&f("transition_m"), c.transition_m, 0.0, 2000.0, true)?;
            if let Some(t) = c.exit_transition_m {
                check_range(&f("exit_transition_m"), t, 0.0, 2000.0, true)?;
            }
            check_range(&f("length_m"), c.length_m, 0.0, 1e5, false)?;
            if !(c.radius_m.is_finite() && c.radius_m.abs() >= MIN_RADIUS_M) {
                return Err(VehicleError::OutOfRange {
                    field: f("radius_m"),
                    value: c.radius_m,
                    range: format!(
                        "|radius_m| >= {MIN_RADIUS_M} (+ left-hand, - right-hand curve)"
                    ),
                });
            }
            check_range(&f("cant_mm"), c.cant_mm, 0.0, MAX_CANT_MM, false)?;
            if c.start_m < prev_end {
                return Err(geometry_err(format!(
                    "track.curves[{i}] starts at {} m, before curve {} ends at {prev_end} m (curves must be in order and must not overlap)",
                    c.start_m,
                    i - 1
                )));
            }
            let kappa = 1.0 / c.radius_m;
            let phi = cant_rad_from_mm(c.cant_mm) * kappa.signum();
            let t1 = c.start_m + c.transition_m;
            let t2 = t1 + c.length_m;
            let end = c.end_m();
            if s.last() != Some(&c.start_m) {
                s.push(c.start_m);
                k.push(0.0);
                p.push(0.0);
            }
            s.push(t1);
            k.push(kappa);
            p.push(phi);
            if c.length_m > 0.0 {
                s.push(t2);
                k.push(kappa);
                p.push(phi);
            }
            s.push(end);
            k.push(0.0);
            p.push(0.0);
            prev_end = end;
        }
        Ok(Self::from_knots(s, k, p, false))
    }

    fn from_knots(s: Vec<f64>, kappa: Vec<f64>, phi: Vec<f64>, bounded: bool) -> Self {
        let n = s.len();
        let mut theta = Vec::with_capacity(n);
        let mut y = Vec::with_capacity(n);
        for i in 0..n {
            if i == 0 {
                theta.push(0.0);
                y.push(0.0);
            } else {
                let u = s[i] - s[i - 1];
                let k0 = kappa[i - 1];
                let g = (kappa[i] - k0) / u;
                let th0 = theta[i - 1];
                theta.push(th0 + k0 * u + 0.5 * g * u * u);
                y.push(y[i - 1] + th0 * u + 0.5 * k0 * u * u + g * u * u * u / 6.0);
            }
        }
        Self {
            s_m: s,
            kappa,
            phi,
            theta,
            y_m: y,
            bounded,
        }
    }

    /// Knot distances \[m\].
    pub fn distances_m(&self) -> &[f64] {
        &self.s_m
    }
    /// Curvature at the knots \[1/m\].
    pub fn curvatures_1pm(&self) -> &[f64] {
        &self.kappa
    }
    /// Cant at the knots \[rad\].
    pub fn cants_rad(&self) -> &[f64] {
        &self.phi
    }
    /// True for a measured table (held constant beyond its ends, and the run must stay
    /// inside it).
    pub fn is_bounded(&self) -> bool {
        self.bounded
    }

    /// Checks that a measured table covers `from_m`..`to_m` (the shorthand always does).
    pub fn check_covers(&self, from_m: f64, to_m: f64) -> Result<(), VehicleError> {
        if !self.bounded || self.s_m.is_empty() {
            return Ok(());
        }
        let (a, b) = (self.s_m[0], self.s_m[self.s_m.len() - 1]);
        if from_m < a - 1e-9 || to_m > b + 1e-9 {
            return Err(geometry_err(format!(
                "the geometry table covers {a} m to {b} m, but the run needs {from_m} m to {to_m} m (all vehicle positions over the whole run incl. the run-in); distance_m is in metres"
            )));
        }
        Ok(())
    }

    /// The track at distance `s_m`. Allocation-free; O(log n).
    #[inline]
    pub fn at(&self, s_m: f64) -> TrackPoint {
        let n = self.s_m.len();
        if n == 0 {
            return TrackPoint::default();
        }
        // Segment i covers [s_i, s_{i+1}); before the first knot / after the last the
        // values are held (slopes 0).
        let j = self.s_m.partition_point(|&x| x <= s_m);
        let (i, slope_k, slope_p) = if j == 0 {
            (0, 0.0, 0.0)
        } else if j >= n {
            (n - 1, 0.0, 0.0)
        } else {
            let i = j - 1;
            let du = self.s_m[i + 1] - self.s_m[i];
            (
                i,
                (self.kappa[i + 1] - self.kappa[i]) / du,
                (self.phi[i + 1] - self.phi[i]) / du,
            )
        };
        let u = s_m - self.s_m[i];
        let k0 = self.kappa[i];
        let th0 = self.theta[i];
        TrackPoint {
            curvature_1pm: k0 + slope_k * u,
            curvature_slope_1pm2: slope_k,
            cant_rad: self.phi[i] + slope_p * u,
            cant_slope_radpm: slope_p,
            heading_rad: th0 + k0 * u + 0.5 * slope_k * u * u,
            lateral_m: self.y_m[i] + th0 * u + 0.5 * k0 * u * u + slope_k * u * u * u / 6.0,
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn curve() -> CurveSpec {
        CurveSpec {
            start_m: 100.0,
            transition_m: 50.0,
            exit_transition_m: None,
            length_m: 200.0,
            radius_m: 1000.0,
            cant_mm: 100.0,
        }
    }

    #[test]
    fn shorthand_knots_and_values() {
        let g = TrackGeometry::from_curves(&[curve()]).unwrap();
        assert_eq!(g.distances_m(), &[100.0, 150.0, 350.0, 400.0]);
        let mid = g.at(125.0);
        assert!((mid.curvature_1pm - 0.5e-3).abs() < 1e-15);
        assert!((mid.curvature_slope_1pm2 - 1e-3 / 50.0).abs() < 1e-15);
        assert!((g.at(200.0).cant_rad - (0.1f64 / 1.5).asin()).abs() < 1e-15);
        assert_eq!(g.at(0.0), TrackPoint::default());
        assert_eq!(g.at(500.0).curvature_1pm, 0.0);
        // Heading after the curve: 1/R × (body + one transition) = 0.25 rad.
        assert!((g.at(500.0).heading_rad - 0.25).abs() < 1e-12);
    }

    /// θ and Y are the exact integrals of κ: compare with a fine trapezoid quadrature.
    #[test]
    fn heading_and_offset_are_integrals_of_curvature() {
        let mut c2 = curve();
        c2.start_m = 400.0;
        c2.radius_m = -600.0;
        c2.exit_transition_m = Some(30.0);
        let g = TrackGeometry::from_curves(&[curve(), c2]).unwrap();
        let (mut th, mut y, ds) = (0.0, 0.0, 1e-3);
        let mut s = 100.0;
        while s < 900.0 {
            let (a, b) = (g.at(s), g.at(s + ds));
            let th_next = th + 0.5 * (a.curvature_1pm + b.curvature_1pm) * ds;
            y += 0.5 * (th + th_next) * ds;
            th = th_next;
            s += ds;
        }
        let end = g.at(s);
        // Trapezoid error O(ds²) on κ ≤ 1/600: far below 1e-9 rad, 1e-6 m.
        assert!(
            (end.heading_rad - th).abs() < 1e-9,
            "{} {th}",
            end.heading_rad
        );
        assert!((end.lateral_m - y).abs() < 1e-6, "{} {y}", end.lateral_m);
    }

    #[test]
    fn bad_geometry_is_refused_naming_the_row() {
        let e = TrackGeometry::from_samples(&[0.0, 1.0, 1.0], &[0.0; 3], &[0.0; 3]).unwrap_err();
        assert!(e.to_string().contains("data row 3"), "{e}");
        let e = TrackGeometry::from_samples(&[0.0, f64::NAN], &[0.0; 2], &[0.0; 2]).unwrap_err();
        assert!(e.to_string().contains("finite"), "{e}");
        let e = TrackGeometry::from_samples(&[0.0, 1.0], &[0.0, 0.01], &[0.0; 2]).unwrap_err();
        assert!(e.to_string().contains("100.0 m"), "{e}");
        let e = TrackGeometry::from_samples(&[0.0, 1.0], &[0.0; 2], &[0.0, 150.0]).unwrap_err();
        assert!(e.to_string().contains("cant_rad"), "{e}");
        let mut c = curve();
        c.radius_m = 100.0;
        let e = TrackGeometry::from_curves(&[c]).unwrap_err();
        assert!(e.to_string().contains("track.curves[0].radius_m"), "{e}");
        let mut c = curve();
        c.cant_mm = 200.0;
        let e = TrackGeometry::from_curves(&[c]).unwrap_err();
        assert!(e.to_string().contains("track.curves[0].cant_mm"), "{e}");
        let e = TrackGeometry::from_curves(&[curve(), curve()]).unwrap_err();
        assert!(e.to_string().contains("overlap"), "{e}");
        let mut c = curve();
        c.transition_m = 0.0;
        assert!(TrackGeometry::from_curves(&[c]).is_err());
    }

    #[test]
    fn equilibrium_cant_matches_the_11_82_rule() {
        // 11.82·V²/R mm with V in km/h: 120 km/h on R = 1000 m needs 170.2 mm. The rule is
        // the small-angle form h = S·V²/(g·R); the exact tan φ = V²κ/g, h = S·sin φ is
        // lower by ≈ x²/2 = 0.6 % (x = V²κ/g = 0.113), and 11.82 vs 1500/(3.6²·9.81) =
        // 11.80 is 0.2 %: 1 % tolerance.
        let v = 120.0 / 3.6;
        let mm = cant_mm_from_rad(balance_cant_rad(v, 1e-3));
        let rule = 11.82 * 120.0 * 120.0 / 1000.0;
        assert!((mm / rule - 1.0).abs() < 0.01, "{mm} vs {rule}");
    }
}

/// Limits of [`random_route`] (issue #20's held-out study of curved routes; the rates are
/// project choices in the range of EN 13803 (design of track alignment), whose
/// recommended limits for the rate of change of cant are of the order of 50 mm/s and of
/// cant deficiency of the order of 55 mm/s (the standard was not retrieved here; the
/// values below are the project's, kept below both)).
///
/// | parameter | unit | value |
/// |---|---|---|
/// | radius | m | log-uniform in [600, 5000], and ≥ the radius at which equilibrium cant reaches 300 mm (so cant ≤ 150 mm and deficiency ≤ 150 mm can both hold) |
/// | cant deficiency | mm | uniform in [0, min(150, equilibrium cant)] |
/// | cant | mm | equilibrium cant − deficiency, ≤ 150 |
/// | rate of change of cant and of deficiency in the transitions | mm/s | ≤ 35 |
/// | transition length | m | ≥ 30 |
/// | constant-radius length | m | uniform in [150, 600] |
/// | straight between curves | m | uniform in [150, 500] (the first curve starts 150–300 m in) |
/// | hand | – | left or right with equal probability |
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RouteLimits {
    /// Smallest radius \[m\].
    pub min_radius_m: f64,
    /// Largest radius \[m\].
    pub max_radius_m: f64,
    /// Largest cant \[mm\].
    pub max_cant_mm: f64,
    /// Largest cant deficiency \[mm\].
    pub max_deficiency_mm: f64,
    /// Largest rate of change of cant and of cant deficiency \[mm/s\].
    pub max_rate_mm_per_s: f64,
}

impl Default for RouteLimits {
    fn default() -> Self {
        Self {
            min_radius_m: 600.0,
            max_radius_m: 5000.0,
            max_cant_mm: 150.0,
            max_deficiency_mm: 150.0,
            max_rate_mm_per_s: 35.0,
        }
    }
}

/// Equilibrium (balance) cant \[mm\] at speed `v_mps` on radius `radius_m`: the cant for
/// which the resultant of gravity and the centripetal acceleration is normal to the
/// track plane, `h = S·V²/(g·R)` (small angles; = 11.82·V²/R with V in km/h).
#[must_use]
pub fn equilibrium_cant_mm(v_mps: f64, radius_m: f64) -> f64 {
    CANT_BASE_M * 1000.0 * v_mps * v_mps / (crate::model::GRAVITY_MPS2 * radius_m.abs())
}

/// A random curved route of at least `length_m` metres for a train at `v_mps`, seeded
/// (its own stream of `seed`): curves, transitions, reverse curves and straights within
/// `limits` (see [`RouteLimits`]). Deterministic in `(seed, v_mps, length_m, limits)`.
#[must_use]
pub fn random_route(seed: u64, v_mps: f64, length_m: f64, limits: &RouteLimits) -> Vec<CurveSpec> {
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::SeedableRng;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7EAC_C0DE_5EED_0020);
    let mut u = |lo: f64, hi: f64| lo + (hi - lo) * crate::irregularity::unit_f64(&mut rng);
    // Radius at which the equilibrium cant is max cant + max deficiency.
    let r_floor = equilibrium_cant_mm(v_mps, 1.0) / (limits.max_cant_mm + limits.max_deficiency_mm);
    let r_lo = limits.min_radius_m.max(r_floor).min(limits.max_radius_m);
    let mut curves = Vec::new();
    let mut s = u(150.0, 300.0);
    while s < length_m {
        let radius = (u(r_lo.ln(), limits.max_radius_m.ln())).exp();
        let eq = equilibrium_cant_mm(v_mps, radius);
        let deficiency = u(0.0, limits.max_deficiency_mm.min(eq));
        let cant = (eq - deficiency).clamp(0.0, limits.max_cant_mm);
        let deficiency = eq - cant;
        // Transition: the cant and the deficiency change at ≤ the rate limit.
        let ramp = cant.max(deficiency.max(0.0));
        let transition = (v_mps * ramp / limits.max_rate_mm_per_s).max(30.0);
        let hand = if u(0.0, 1.0) < 0.5 { 1.0 } else { -1.0 };
        let length = u(150.0, 600.0);
        let c = CurveSpec {
            start_m: s,
            transition_m: transition,
            exit_transition_m: None,
            length_m: length,
            radius_m: hand * radius,
            cant_mm: cant,
        };
        s = c.end_m() + u(150.0, 500.0);
        curves.push(c);
    }
    curves
}
