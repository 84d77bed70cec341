//! Kalker's linear creep coefficients c11, c22, c23.
//!
//! Source: J.J. Kalker, "On the rolling contact of two elastic bodies in the presence of dry
//! friction", PhD thesis, Delft 1967, as tabulated in K.L. Johnson, *Contact Mechanics*
//! (1985), Table E.3 (reproduced in `docs/domain.md` §3). The table gives the
//! coefficients at ν = 0, 0.25, 0.5 for a/b = 0.1 … 1 and b/a = 1 … 0.1.
//!
//! Interpolation:
//! * in the semi-axis ratio, within each branch (a ≤ b on g = a/b, a > b on g = b/a), by
//!   monotone piecewise-cubic Hermite interpolation (Fritsch–Carlson), which passes through
//!   every table point and does not overshoot between them;
//! * in Poisson's ratio, by the quadratic through the three columns on 1/c, because the
//!   coefficients behave like 1/(1 − ν) (Kalker) and 1/c is then nearly linear in ν.
//!
//! Outside 0.1 ≤ a/b ≤ 10 the model refuses ([`ContactError::OutsideKalkerTable`]) rather
//! than extrapolate: Kalker's slender-ellipse asymptotes are not implemented.
//!
//! The creep coefficients of a contact are f11 = G·a·b·c11 (longitudinal),
//! f22 = G·a·b·c22 (lateral) and f23 = G·(ab)^(3/2)·c23 (lateral/spin).

use crate::error::{ContactError, in_range};
use crate::hertz::ContactEllipse;

/// Table rows: (g, [c11 at ν=0, 0.25, 0.5], [c22 …], [c23 …]).
type Row = (f64, [f64; 3], [f64; 3], [f64; 3]);

/// Branch a ≤ b, g = a/b (Johnson Table E.3). The 3.14 entries are table values, not π.
#[allow(clippy::approx_constant)]
const TABLE_A_OVER_B: [Row; 10] = [
    (
        0.1,
        [2.51, 3.31, 4.85],
        [2.51, 2.52, 2.53],
        [0.334, 0.473, 0.731],
    ),
    (
        0.2,
        [2.59, 3.37, 4.81],
        [2.59, 2.63, 2.66],
        [0.483, 0.603, 0.809],
    ),
    (
        0.3,
        [2.68, 3.44, 4.80],
        [2.68, 2.75, 2.81],
        [0.607, 0.715, 0.889],
    ),
    (
        0.4,
        [2.78, 3.53, 4.82],
        [2.78, 2.88, 2.98],
        [0.720, 0.823, 0.977],
    ),
    (
        0.5,
        [2.88, 3.62, 4.83],
        [2.88, 3.01, 3.14],
        [0.827, 0.929, 1.07],
    ),
    (
        0.6,
        [2.98, 3.72, 4.91],
        [2.98, 3.14, 3.31],
        [0.930, 1.03, 1.18],
    ),
    (
        0.7,
        [3.09, 3.81, 4.97],
        [3.09, 3.28, 3.48],
        [1.03, 1.14, 1.29],
    ),
    (
        0.8,
        [3.19, 3.91, 5.05],
        [3.19, 3.41, 3.65],
        [1.13, 1.25, 1.40],
    ),
    (
        0.9,
        [3.29, 4.01, 5.12],
        [3.29, 3.54, 3.82],
        [1.23, 1.36, 1.51],
    ),
    (
        1.0,
        [3.40, 4.12, 5.20],
        [3.40, 3.67, 3.98],
        [1.33, 1.47, 1.63],
    ),
];

/// Branch a > b, g = b/a (Johnson Table E.3).
const TABLE_B_OVER_A: [Row; 10] = [
    (
        0.1,
        [10.7, 11.7, 12.9],
        [10.7, 12.8, 16.0],
        [12.2, 14.6, 18.0],
    ),
    (
        0.2,
        [6.96, 7.78, 8.82],
        [6.96, 8.14, 9.79],
        [5.72, 6.63, 7.89],
    ),
    (
        0.3,
        [5.57, 6.34, 7.34],
        [5.57, 6.40, 7.51],
        [3.79, 4.32, 5.01],
    ),
    (
        0.4,
        [4.84, 5.57, 6.57],
        [4.84, 5.48, 6.31],
        [2.88, 3.24, 3.70],
    ),
    (
        0.5,
        [4.37, 5.10, 6.11],
        [4.37, 4.90, 5.56],
        [2.35, 2.62, 2.96],
    ),
    (
        0.6,
        [4.06, 4.78, 5.80],
        [4.06, 4.50, 5.04],
        [2.01, 2.23, 2.50],
    ),
    (
        0.7,
        [3.82, 4.54, 5.58],
        [3.82, 4.21, 4.67],
        [1.76, 1.95, 2.18],
    ),
    (
        0.8,
        [3.65, 4.36, 5.42],
        [3.65, 3.99, 4.39],
        [1.58, 1.75, 1.94],
    ),
    (
        0.9,
        [3.51, 4.22, 5.30],
        [3.51, 3.81, 4.16],
        [1.44, 1.59, 1.77],
    ),
    (
        1.0,
        [3.40, 4.12, 5.20],
        [3.40, 3.67, 3.98],
        [1.33, 1.47, 1.63],
    ),
];

/// The Poisson's ratios of the table columns.
const NU_NODES: [f64; 3] = [0.0, 0.25, 0.5];

/// Kalker's dimensionless linear creep coefficients for one contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalkerCoefficients {
    /// Longitudinal coefficient c11 \[-\].
    pub c11: f64,
    /// Lateral coefficient c22 \[-\].
    pub c22: f64,
    /// Lateral/spin coefficient c23 \[-\].
    pub c23: f64,
}

impl KalkerCoefficients {
    /// The coefficients for semi-axis ratio `a_over_b` (0.1 … 10) and Poisson's ratio
    /// `poisson_ratio` (0 … 0.5; the table's end columns are included).
    pub fn new(a_over_b: f64, poisson_ratio: f64) -> Result<Self, ContactError> {
        let nu = in_range("poisson_ratio", poisson_ratio, 0.0, 0.5, false, "[0, 0.5]")?;
        if !a_over_b.is_finite() || !(0.1 - 1e-12..=10.0 + 1e-9).contains(&a_over_b) {
            return Err(ContactError::OutsideKalkerTable { ratio: a_over_b });
        }
        let (table, g) = if a_over_b <= 1.0 {
            (&TABLE_A_OVER_B, a_over_b.max(0.1))
        } else {
            (&TABLE_B_OVER_A, (1.0 / a_over_b).max(0.1))
        };
        let coef = |pick: fn(&Row) -> [f64; 3]| -> f64 {
            let mut at_nu = [0.0; 3];
            for (j, slot) in at_nu.iter_mut().enumerate() {
                *slot = pchip(table, |r| pick(r)[j], g);
            }
            interpolate_in_nu(at_nu, nu)
        };
        Ok(Self {
            c11: coef(|r| r.1),
            c22: coef(|r| r.2),
            c23: coef(|r| r.3),
        })
    }

    /// The coefficients of a contact ellipse.
    pub fn for_ellipse(ellipse: &ContactEllipse, poisson_ratio: f64) -> Result<Self, ContactError> {
        Self::new(ellipse.ratio_a_over_b(), poisson_ratio)
    }
}

/// Quadratic interpolation on 1/c through the three table columns.
fn interpolate_in_nu(c: [f64; 3], nu: f64) -> f64 {
    // Exact at the nodes (the usual Lagrange form would give 1/(1/c) with rounding).
    for (k, &node) in NU_NODES.iter().enumerate() {
        if nu == node {
            return c[k];
        }
    }
    let [x0, x1, x2] = NU_NODES;
    let inv = [1.0 / c[0], 1.0 / c[1], 1.0 / c[2]];
    let l0 = (nu - x1) * (nu - x2) / ((x0 - x1) * (x0 - x2));
    let l1 = (nu - x0) * (nu - x2) / ((x1 - x0) * (x1 - x2));
    let l2 = (nu - x0) * (nu - x1) / ((x2 - x0) * (x2 - x1));
    1.0 / (l0 * inv[0] + l1 * inv[1] + l2 * inv[2])
}

/// Monotone piecewise-cubic Hermite interpolation (Fritsch & Carlson 1980, with the
/// three-point end slopes of Moler's `pchip`) of one column of a table branch at `g`.
fn pchip(table: &[Row; 10], y_of: impl Fn(&Row) -> f64, g: f64) -> f64 {
    let n = table.len();
    let x = |i: usize| table[i].0;
    let y = |i: usize| y_of(&table[i]);
    // Exact at table points.
    if let Some(i) = (0..n).find(|&i| x(i) == g) {
        return y(i);
    }
    let i = (0..n - 1)
        .find(|&i| g >= x(i) && g <= x(i + 1))
        .unwrap_or(n - 2);
    let h = |k: usize| x(k + 1) - x(k);
    let delta = |k: usize| (y(k + 1) - y(k)) / h(k);
    let slope = |k: usize| -> f64 {
        if k == 0 || k == n - 1 {
            // One-sided three-point estimate, limited to keep monotonicity.
            let (k0, k1) = if k == 0 { (0, 1) } else { (n - 2, n - 3) };
            let (h0, h1) = (h(k0), h(k1));
            let (d0, d1) = (delta(k0), delta(k1));
            let mut d = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
            if d.signum() != d0.signum() {
                d = 0.0;
            } else if d0.signum() != d1.signum() && d.abs() > 3.0 * d0.abs() {
                d = 3.0 * d0;
            }
            d
        } else {
            let (d0, d1) = (delta(k - 1), delta(k));
            if d0 * d1 <= 0.0 {
                0.0
            } else {
                let (h0, h1) = (h(k - 1), h(k));
                let w1 = 2.0 * h1 + h0;
                let w2 = h1 + 2.0 * h0;
                (w1 + w2) / (w1 / d0 + w2 / d1)
            }
        }
    };
    let (m0, m1) = (slope(i), slope(i + 1));
    let hi = h(i);
    let t = (g - x(i)) / hi;
    let (t2, t3) = (t * t, t * t * t);
    let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
    let h10 = t3 - 2.0 * t2 + t;
    let h01 = -2.0 * t3 + 3.0 * t2;
    let h11 = t3 - t2;
    h00 * y(i) + h10 * hi * m0 + h01 * y(i + 1) + h11 * hi * m1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every table point is reproduced exactly (no interpolation rounding at the nodes).
    #[test]
    fn table_points_exact() {
        for (table, invert) in [(&TABLE_A_OVER_B, false), (&TABLE_B_OVER_A, true)] {
            for row in table.iter() {
                let ratio = if invert { 1.0 / row.0 } else { row.0 };
                for (j, &nu) in NU_NODES.iter().enumerate() {
                    let k = KalkerCoefficients::new(ratio, nu).expect("inside table");
                    // 1/(1/g) may differ from g by one ulp, which moves the pchip
                    // evaluation off the node by ~1e-16; the value moves by < 1e-13.
                    let tol = 1e-12 * row.1[j].abs();
                    assert!((k.c11 - row.1[j]).abs() <= tol, "c11 {ratio} {nu}");
                    assert!((k.c22 - row.2[j]).abs() <= tol, "c22 {ratio} {nu}");
                    assert!((k.c23 - row.3[j]).abs() <= tol, "c23 {ratio} {nu}");
                }
            }
        }
    }

    /// Between table points the interpolant stays between the neighbouring values
    /// (the columns are monotone in g, and pchip preserves monotonicity).
    #[test]
    fn interpolation_is_bounded_by_neighbours() {
        for table in [&TABLE_A_OVER_B, &TABLE_B_OVER_A] {
            for w in table.windows(2) {
                for frac in [0.1, 0.37, 0.5, 0.83] {
                    let g = w[0].0 + frac * (w[1].0 - w[0].0);
                    let v = pchip(table, |r| r.1[1], g);
                    let (lo, hi) = (w[0].1[1].min(w[1].1[1]), w[0].1[1].max(w[1].1[1]));
                    assert!(
                        v >= lo - 1e-12 && v <= hi + 1e-12,
                        "g {g}: {v} not in [{lo},{hi}]"
                    );
                }
            }
        }
    }

    #[test]
    fn outside_table_is_refused() {
        assert!(matches!(
            KalkerCoefficients::new(0.05, 0.25),
            Err(ContactError::OutsideKalkerTable { .. })
        ));
        assert!(matches!(
            KalkerCoefficients::new(12.0, 0.25),
            Err(ContactError::OutsideKalkerTable { .. })
        ));
        assert!(KalkerCoefficients::new(f64::NAN, 0.25).is_err());
        assert!(KalkerCoefficients::new(1.0, 0.6).is_err());
    }
}
