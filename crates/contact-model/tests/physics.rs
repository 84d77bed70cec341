//! Physics checks of the contact model: closed forms, a naive control and independent
//! reference values (`tools/reference/contact/`, made by `make_reference.py` with numpy and
//! scipy; versions in the files' first line).
#![allow(clippy::unwrap_used)]

use contact_model::hertz::{carlson_rd, hertz_coefficients};
use contact_model::*;
use proptest::prelude::*;

const HERTZ_REF: &str = include_str!("../../../tools/reference/contact/hertz.csv");
const POLACH_REF: &str = include_str!("../../../tools/reference/contact/polach.csv");

/// Rows of a reference CSV, comment lines (`#`) and the header skipped.
fn rows(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(|s| s.to_string()).collect())
        .collect()
}

fn reference_contact() -> Contact {
    // The contact used by make_reference.py for polach.csv.
    Contact::with_coefficients(
        80e3,
        ContactEllipse::new(6.0e-3, 4.5e-3).unwrap(),
        8.2e10,
        KalkerCoefficients {
            c11: 4.30,
            c22: 3.75,
            c23: 1.5,
        },
    )
    .unwrap()
}

fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

// ---------------------------------------------------------------- Hertz

#[test]
fn carlson_rd_closed_forms() {
    // R_D(0, 1, 1) = 3π/4 and R_D(x, x, x) = x^(-3/2) (DLMF 19.20.18, 19.20.1).
    assert!(rel_err(carlson_rd(0.0, 1.0, 1.0), 0.75 * std::f64::consts::PI) < 1e-14);
    assert!(rel_err(carlson_rd(4.0, 4.0, 4.0), 0.125) < 1e-14);
    // DLMF 19.20.19 / Carlson (1995) test value: R_D(0, 2, 1) = 1.7972103521033884.
    assert!(rel_err(carlson_rd(0.0, 2.0, 1.0), 1.797_210_352_103_388_4) < 1e-14);
}

#[test]
fn hertz_circular_contact_closed_form() {
    // Equal curvatures (wheel R = rail crown R, conical tread): sphere-on-plane-like
    // circular contact, a = b = (3QR/(4E*))^(1/3) with 1/R = 2A = 1/R_w.
    let inp = HertzInputs {
        normal_load_n: 80e3,
        wheel_rolling_radius_m: 0.3,
        wheel_transverse_radius_m: None,
        rail_transverse_radius_m: 0.3,
        youngs_modulus_pa: 2.1e11,
        poisson_ratio: 0.28,
    };
    let h = inp.solve().unwrap();
    let e_star: f64 = 2.1e11 / (2.0 * (1.0 - 0.28 * 0.28));
    let a = (3.0 * 80e3 * 0.3 / (4.0 * e_star)).cbrt();
    // Bisection stops at 1e-15 in ln k': the semi-axes are then good to ~1e-14.
    assert!(rel_err(h.semi_axis_a_m, a) < 1e-12);
    assert!(rel_err(h.semi_axis_b_m, a) < 1e-12);
    // p0 = 3Q/(2πa²)
    assert!(
        rel_err(
            h.max_pressure_pa,
            3.0 * 80e3 / (2.0 * std::f64::consts::PI * a * a)
        ) < 1e-11
    );
}

#[test]
fn hertz_timoshenko_table() {
    // Timoshenko & Goodier, Theory of Elasticity (1970), §140 table of m, n against θ,
    // cos θ = (B − A)/(A + B). The table is printed to 3–4 significant figures, so it is
    // matched to its last printed digit (≤ 0.1 % on n = 0.493, 0.02 % on m = 2.731):
    // tolerance 1.5e-3 relative. The 70° row is left out: the transcription we had
    // (n = 0.802) disagrees with this code *and* with scipy's elliptic integrals (0.7999,
    // tools/reference/contact) by 0.26 %, so we could not confirm it.
    let table = [
        (30.0, 2.731, 0.493),
        (40.0, 2.136, 0.567),
        (50.0, 1.754, 0.641),
        (60.0, 1.486, 0.717),
        (80.0, 1.128, 0.893),
        (90.0, 1.0, 1.0),
    ];
    for (deg, m, n) in table {
        let (mc, nc) = hertz_coefficients(f64::to_radians(deg)).unwrap();
        assert!(rel_err(mc, m) < 1.5e-3, "θ={deg}: m {mc} vs {m}");
        assert!(rel_err(nc, n) < 1.5e-3, "θ={deg}: n {nc} vs {n}");
    }
}

#[test]
fn hertz_matches_scipy_reference() {
    for r in rows(HERTZ_REF) {
        let f = |i: usize| r[i].parse::<f64>().unwrap();
        let inp = HertzInputs {
            normal_load_n: f(0),
            wheel_rolling_radius_m: f(1),
            wheel_transverse_radius_m: if r[2].is_empty() { None } else { Some(f(2)) },
            rail_transverse_radius_m: f(3),
            youngs_modulus_pa: f(4),
            poisson_ratio: f(5),
        };
        let h = inp.solve().unwrap();
        // Both sides solve their root to ~1e-15 and take a cube root: agree to 1e-10.
        assert!(
            rel_err(h.semi_axis_a_m, f(6)) < 1e-10,
            "a: {} vs {}",
            h.semi_axis_a_m,
            f(6)
        );
        assert!(
            rel_err(h.semi_axis_b_m, f(7)) < 1e-10,
            "b: {} vs {}",
            h.semi_axis_b_m,
            f(7)
        );
    }
}

#[test]
fn hertz_rejects_impossible_inputs() {
    let good = HertzInputs {
        normal_load_n: 80e3,
        wheel_rolling_radius_m: 0.457,
        wheel_transverse_radius_m: None,
        rail_transverse_radius_m: 0.3,
        youngs_modulus_pa: 2.1e11,
        poisson_ratio: 0.28,
    };
    assert!(good.solve().is_ok());
    let bad = [
        HertzInputs {
            normal_load_n: -1.0,
            ..good
        },
        HertzInputs {
            normal_load_n: f64::NAN,
            ..good
        },
        HertzInputs {
            poisson_ratio: 0.5,
            ..good
        },
        HertzInputs {
            youngs_modulus_pa: 0.0,
            ..good
        },
        // A concave tread tighter than the rail crown: the gap is not convex.
        HertzInputs {
            wheel_transverse_radius_m: Some(-0.2),
            ..good
        },
    ];
    for b in bad {
        let e = b.solve().unwrap_err();
        assert!(!e.to_string().is_empty());
    }
    let e = HertzInputs {
        normal_load_n: -5.0,
        ..good
    }
    .solve()
    .unwrap_err();
    assert_eq!(
        e,
        ContactError::NotPositive {
            field: "normal_load_n",
            value: -5.0
        }
    );
    assert!(ContactEllipse::new(0.0, 1e-3).is_err());
}

// ---------------------------------------------------------------- Kalker

#[test]
fn kalker_typical_wheel_rail_values() {
    // domain note §3: typical f11 ≈ f22 ≈ 10 MN for G ≈ 82 GPa, ν ≈ 0.28 and an 80 kN
    // wheel on a 0.3 m crown; check the order of magnitude and c11 > c22 for ν > 0.
    let h = HertzInputs {
        normal_load_n: 80e3,
        wheel_rolling_radius_m: 0.457,
        wheel_transverse_radius_m: None,
        rail_transverse_radius_m: 0.3,
        youngs_modulus_pa: 2.1e11,
        poisson_ratio: 0.28,
    };
    let e = ContactEllipse::from_hertz(&h).unwrap();
    let c = Contact::new(80e3, e, 8.2e10, 0.28).unwrap();
    assert!(c.f11_n() > 5e6 && c.f11_n() < 2e7, "f11 = {}", c.f11_n());
    assert!(c.f22_n() > 5e6 && c.f22_n() < 2e7, "f22 = {}", c.f22_n());
    assert!(c.kalker().c11 > c.kalker().c22);
}

#[test]
fn kalker_nu_interpolation_is_smooth_between_columns() {
    // 1/c is nearly linear in ν; the quadratic through the columns must stay between the
    // end columns for every ratio, and be monotone in ν for c11.
    for ratio in [0.1, 0.45, 1.0, 1.7, 6.0] {
        let mut prev = 0.0;
        for k in 0..=50 {
            let nu = 0.01 * k as f64;
            let c = KalkerCoefficients::new(ratio, nu).unwrap();
            assert!(
                c.c11 >= prev,
                "c11 not increasing in ν at a/b={ratio}, ν={nu}"
            );
            prev = c.c11;
        }
    }
}

// ---------------------------------------------------------------- creep laws

#[test]
fn polach_matches_independent_reference() {
    let contact = reference_contact();
    let mut n = 0;
    for r in rows(POLACH_REF) {
        let law = Preset::from_name(&r[0]).unwrap().condition().law();
        let f = |i: usize| r[i].parse::<f64>().unwrap();
        let cr = Creepage {
            longitudinal: f(1),
            lateral: f(2),
        };
        let force = law.force(&contact, cr, f(3));
        // Same formula in another notation (C = 3/8·G/a·c): only rounding differs, a few
        // ulps through exp/atan; 1e-12 relative plus 1e-9 N for components that are zero.
        for (got, want) in [(force.longitudinal_n, f(4)), (force.lateral_n, f(5))] {
            assert!(
                (got - want).abs() <= 1e-12 * want.abs() + 1e-9,
                "{r:?}: {got} vs {want}"
            );
        }
        n += 1;
    }
    assert_eq!(n, 480, "all reference rows read");
}

#[test]
fn polach_small_creep_slope_is_reduced_kalker() {
    let contact = reference_contact();
    for (preset, factor) in [(Preset::Dry, 0.70), (Preset::Wet, 0.20)] {
        let law = preset.condition().law();
        assert!((law.initial_slope_factor() - factor).abs() < 1e-15);
        let s = 1e-8;
        // Pure lateral and pure longitudinal creepage: slope (k_A + k_S)/2 · f22 (f11).
        // At s = 1e-8, ε ≈ 1e-6 and the relative deviation from linear is O(ε²) ≈ 1e-12.
        let fy = law.force(
            &contact,
            Creepage {
                longitudinal: 0.0,
                lateral: s,
            },
            30.0,
        );
        assert!(rel_err(-fy.lateral_n / s, factor * contact.f22_n()) < 1e-9);
        let fx = law.force(
            &contact,
            Creepage {
                longitudinal: s,
                lateral: 0.0,
            },
            30.0,
        );
        assert!(rel_err(-fx.longitudinal_n / s, factor * contact.f11_n()) < 1e-9);
    }
}

#[test]
fn polach_large_creep_limit_is_mu0_times_a() {
    let contact = reference_contact();
    for p in Preset::ALL {
        let law = p.condition().law();
        let params = p.params();
        // s = 1e3 at 30 m/s: w = 3e4 m/s so e^(−B·w) = 0, and ε ~ 1e6 so the bracket is
        // π/2 − O(1/(k_S·ε)) ≈ π/2·(1 − 1e-5): tolerance 1e-4.
        let f = law.force(&contact, Creepage::from_polar(1e3, 0.3), 30.0);
        let limit = params.mu_0 * params.limit_friction_ratio;
        assert!(
            rel_err(f.magnitude_n() / contact.normal_load_n(), limit) < 1e-4,
            "{p:?}"
        );
    }
}

#[test]
fn polach_combined_creep_split() {
    let contact = reference_contact();
    let law = Preset::Wet.condition().law();
    for angle in [0.2_f64, 0.8, 1.3, 2.0, -2.7] {
        for s in [1e-4, 2e-3, 3e-2] {
            let cr = Creepage::from_polar(s, angle);
            let f = law.force(&contact, cr, 30.0);
            // Force collinear with and opposed to the creepage: F_x/F_y = ξ_x/ξ_y.
            let cross = f.longitudinal_n * cr.lateral - f.lateral_n * cr.longitudinal;
            assert!(cross.abs() <= 1e-12 * f.magnitude_n() * s);
            assert!(f.longitudinal_n * cr.longitudinal + f.lateral_n * cr.lateral < 0.0);
            // Magnitude uses the combined coefficient c = √((c11 cosα)² + (c22 sinα)²):
            // compare against pure-longitudinal creepage on a contact with c11 = c22 = c.
            let k = contact.kalker();
            let c = (k.c11 * angle.cos()).hypot(k.c22 * angle.sin());
            let iso = Contact::with_coefficients(
                contact.normal_load_n(),
                *contact.ellipse(),
                contact.shear_modulus_pa(),
                KalkerCoefficients {
                    c11: c,
                    c22: c,
                    c23: k.c23,
                },
            )
            .unwrap();
            let g = law.force(
                &iso,
                Creepage {
                    longitudinal: s,
                    lateral: 0.0,
                },
                30.0,
            );
            assert!(rel_err(f.magnitude_n(), g.magnitude_n()) < 1e-13);
        }
    }
}

#[test]
fn polach_equals_scaled_linear_kalker_when_c11_equals_c22() {
    let base = reference_contact();
    let k = base.kalker();
    let iso = Contact::with_coefficients(
        base.normal_load_n(),
        *base.ellipse(),
        base.shear_modulus_pa(),
        KalkerCoefficients {
            c11: k.c22,
            c22: k.c22,
            c23: k.c23,
        },
    )
    .unwrap();
    for p in Preset::ALL {
        let law = p.condition().law();
        let lin = LinearKalker::scaled(law.initial_slope_factor()).unwrap();
        for angle in [0.0_f64, 0.7, 1.9, -0.4] {
            let cr = Creepage::from_polar(1e-8, angle);
            let (a, b) = (law.force(&iso, cr, 30.0), lin.force(&iso, cr, 30.0));
            // Deviation O(ε²) with ε ≈ 1e-6 (1e-5 for very low, whose μ is small).
            let tol = 1e-8 * b.magnitude_n();
            assert!(
                (a.longitudinal_n - b.longitudinal_n).abs() <= tol,
                "{p:?} {angle}"
            );
            assert!((a.lateral_n - b.lateral_n).abs() <= tol, "{p:?} {angle}");
        }
    }
}

#[test]
fn zero_creepage_gives_zero_force() {
    let contact = reference_contact();
    for p in Preset::ALL {
        let f = p
            .condition()
            .law()
            .force(&contact, Creepage::default(), 30.0);
        assert_eq!(f, CreepForce::default());
        let f = p
            .condition()
            .law()
            .force(&contact, Creepage::default(), 0.0);
        assert!(f.longitudinal_n == 0.0 && f.lateral_n == 0.0);
    }
    let f = LinearKalker::full().force(&contact, Creepage::default(), 30.0);
    assert_eq!(f.magnitude_n(), 0.0);
}

#[test]
fn friction_law_closed_form() {
    let p = Preset::Dry.params();
    assert_eq!(p.friction(0.0), p.mu_0);
    let w = 2.0;
    let expect = 0.55 * (0.6 * (-0.6_f64 * 2.0).exp() + 0.4);
    assert!(rel_err(p.friction(w), expect) < 1e-15);
}

#[test]
fn naive_control_polach_by_definition() {
    // Control: Polach written directly from the domain note's formulas, term by term.
    let contact = reference_contact();
    let (q, a, b, g) = (80e3, 6.0e-3, 4.5e-3, 8.2e10);
    let (c11, c22) = (4.30, 3.75);
    for p in Preset::ALL {
        let pp = p.params();
        let law = p.condition().law();
        for (sx, sy, v) in [
            (1e-3_f64, 0.0_f64, 30.0),
            (2e-3, -1e-3, 10.0),
            (-5e-2, 3e-2, 55.0),
        ] {
            let s: f64 = (sx * sx + sy * sy).sqrt();
            let c = ((c11 * sx / s).powi(2) + (c22 * sy / s).powi(2)).sqrt();
            let mu = pp.mu_0
                * ((1.0 - pp.limit_friction_ratio) * (-pp.friction_decay_s_per_m * s * v).exp()
                    + pp.limit_friction_ratio);
            let eps = g * std::f64::consts::PI * a * b * c * s / (4.0 * q * mu);
            let fm = 2.0 * q * mu / std::f64::consts::PI
                * (pp.k_a * eps / (1.0 + (pp.k_a * eps).powi(2)) + (pp.k_s * eps).atan());
            let f = law.force(
                &contact,
                Creepage {
                    longitudinal: sx,
                    lateral: sy,
                },
                v,
            );
            assert!(rel_err(f.magnitude_n(), fm) < 1e-13);
            assert!(rel_err(f.longitudinal_n, -fm * sx / s) < 1e-13);
        }
    }
}

// ---------------------------------------------------------------- properties

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    /// Every law is odd in the creepage and bounded by μ0·Q.
    #[test]
    fn laws_are_odd_and_bounded(
        sx in -0.5f64..0.5, sy in -0.5f64..0.5, v in 0.0f64..80.0, which in 0usize..4,
        ka in 0.01f64..1.0, ks_frac in 0.01f64..1.0,
    ) {
        let contact = reference_contact();
        let mut params = Preset::ALL[which].params();
        params.k_a = ka;
        params.k_s = ka * ks_frac;
        let law = Polach::new(params).unwrap();
        let cr = Creepage { longitudinal: sx, lateral: sy };
        let neg = Creepage { longitudinal: -sx, lateral: -sy };
        let (f, g) = (law.force(&contact, cr, v), law.force(&contact, neg, v));
        prop_assert_eq!(f.longitudinal_n, -g.longitudinal_n);
        prop_assert_eq!(f.lateral_n, -g.lateral_n);
        prop_assert!(f.magnitude_n().is_finite());
        // 1e-12 relative slack for rounding in the bracket near saturation.
        prop_assert!(f.magnitude_n() <= params.mu_0 * contact.normal_load_n() * (1.0 + 1e-12));
        let lin = LinearKalker::full();
        let (a, b) = (lin.force(&contact, cr, v), lin.force(&contact, neg, v));
        prop_assert_eq!(a.longitudinal_n, -b.longitudinal_n);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    /// Extends `laws_are_odd_and_bounded` to the whole parameter space and to creepages
    /// from 1e-9 to 10 in any direction, on contacts of any load: the Polach force is odd,
    /// opposes the creepage (F·ξ ≤ 0: creep forces only dissipate), and is bounded by the
    /// friction at the actual slip velocity, |F| ≤ μ(s·V)·Q ≤ μ0·Q (not only by μ0·Q:
    /// with falling friction the bound tightens). Proof of the bound: with
    /// k_S ≤ k_A, x/(1 + x²) + arctan(k_S/k_A·x) ≤ x/(1 + x²) + arctan x, which increases
    /// to π/2. The linear Kalker law is odd and opposes the creepage but is unbounded.
    #[test]
    fn laws_are_odd_opposing_and_bounded_by_the_slip_friction(
        log_s in -9.0f64..1.0, angle in 0.0f64..std::f64::consts::TAU, v in 0.0f64..100.0,
        ka in 0.01f64..1.0, ks_frac in 0.01f64..1.0, mu0 in 0.01f64..2.0,
        a_ratio in 0.0f64..1.0, decay in 0.0f64..100.0, load in 1e3f64..2e5,
    ) {
        let base = reference_contact();
        let contact = Contact::with_coefficients(
            load,
            ContactEllipse::new(6.0e-3, 4.5e-3).unwrap(),
            8.2e10,
            *base.kalker(),
        )
        .unwrap();
        let params = PolachParams {
            k_a: ka,
            k_s: ka * ks_frac,
            mu_0: mu0,
            limit_friction_ratio: a_ratio,
            friction_decay_s_per_m: decay,
        };
        let law = Polach::new(params).unwrap();
        let s = 10f64.powf(log_s);
        let cr = Creepage::from_polar(s, angle);
        let neg = Creepage { longitudinal: -cr.longitudinal, lateral: -cr.lateral };
        let (f, g) = (law.force(&contact, cr, v), law.force(&contact, neg, v));
        prop_assert_eq!(f.longitudinal_n, -g.longitudinal_n);
        prop_assert_eq!(f.lateral_n, -g.lateral_n);
        prop_assert!(f.magnitude_n().is_finite());
        let work = f.longitudinal_n * cr.longitudinal + f.lateral_n * cr.lateral;
        prop_assert!(work <= 0.0, "creep force does work {work} on the creepage");
        let mu = params.friction(s * v);
        // 1e-12 relative slack for rounding in the bracket near saturation.
        prop_assert!(f.magnitude_n() <= mu * load * (1.0 + 1e-12),
            "|F| = {} > μ(w)·Q = {}", f.magnitude_n(), mu * load);
        prop_assert!(mu <= mu0 * (1.0 + 1e-15));
        let lin = LinearKalker::full();
        let (a, b) = (lin.force(&contact, cr, v), lin.force(&contact, neg, v));
        prop_assert_eq!(a.longitudinal_n, -b.longitudinal_n);
        prop_assert_eq!(a.lateral_n, -b.lateral_n);
        prop_assert!(a.longitudinal_n * cr.longitudinal + a.lateral_n * cr.lateral <= 0.0);
    }
}

// ---------------------------------------------------------------- adhesion sets

#[test]
fn presets_have_documented_values() {
    let dry = Preset::Dry.params();
    assert_eq!((dry.k_a, dry.k_s, dry.mu_0), (1.0, 0.4, 0.55));
    let set = AdhesionSet::presets();
    assert_eq!(set.names(), vec!["dry", "wet", "low", "very-low"]);
    assert!(
        set.get("very-low")
            .unwrap()
            .source()
            .contains("project assumption")
    );
    let e = set.get("icy").unwrap_err().to_string();
    assert!(e.contains("icy") && e.contains("very-low"), "{e}");
}

#[test]
fn user_sets_from_toml() {
    let mut set = AdhesionSet::presets();
    set.merge_toml(
        r#"
        [conditions.leaf-film]
        k_a = 0.08
        k_s = 0.02
        mu_0 = 0.07
        limit_friction_ratio = 0.4
        friction_decay_s_per_m = 0.2
        source = "test"
        "#,
    )
    .unwrap();
    assert_eq!(set.get("leaf-film").unwrap().params().mu_0, 0.07);

    // Unknown key: rejected, key named.
    let e = AdhesionSet::presets()
        .merge_toml("[conditions.x]\nk_a=1\nk_s=0.1\nmu_0=0.3\nlimit_friction_ratio=0.4\nfriction_decay_s_per_m=0.2\nmu_zero=1\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("mu_zero"), "{e}");
    // Out of range: condition and field named, range given (the condition in the error,
    // the field and range in its source: the chain a caller prints).
    let e = AdhesionSet::presets()
        .merge_toml("[conditions.x]\nk_a=1\nk_s=0.1\nmu_0=0.3\nlimit_friction_ratio=1.5\nfriction_decay_s_per_m=0.2\n")
        .unwrap_err();
    let e = std::iter::successors(Some(&e as &dyn std::error::Error), |e| e.source())
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(": ");
    assert!(
        e.contains("'x'") && e.contains("limit_friction_ratio") && e.contains("[0, 1]"),
        "{e}"
    );
    // μ0 ≤ 0 and NaN.
    assert!(AdhesionSet::presets()
        .merge_toml("[conditions.x]\nk_a=1\nk_s=0.1\nmu_0=0\nlimit_friction_ratio=0.4\nfriction_decay_s_per_m=0.2\n")
        .is_err());
    assert!(AdhesionSet::presets()
        .merge_toml("[conditions.x]\nk_a=nan\nk_s=0.1\nmu_0=0.3\nlimit_friction_ratio=0.4\nfriction_decay_s_per_m=0.2\n")
        .is_err());
    // Missing key named.
    let e = AdhesionSet::presets()
        .merge_toml("[conditions.x]\nk_a=1\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("k_s") || e.contains("missing"), "{e}");
    // Bad name.
    assert!(AdhesionSet::presets()
        .merge_toml("[conditions.Bad_Name]\nk_a=1\nk_s=0.1\nmu_0=0.3\nlimit_friction_ratio=0.4\nfriction_decay_s_per_m=0.2\n")
        .is_err());
    // k_S > k_A refused.
    assert!(AdhesionSet::presets()
        .merge_toml("[conditions.x]\nk_a=0.1\nk_s=0.5\nmu_0=0.3\nlimit_friction_ratio=0.4\nfriction_decay_s_per_m=0.2\n")
        .is_err());
}

#[test]
fn bundled_example_file_loads() {
    let text = include_str!("../../../fixtures/adhesion/conditions-example.toml");
    let mut set = AdhesionSet::presets();
    set.merge_toml(text).unwrap();
    assert!(set.names().len() > 4);
}

proptest! {
    /// The one-magnitude `force_pair` of Polach equals two `force` calls.
    #[test]
    fn polach_force_pair_equals_two_calls(
        sx in -0.2f64..0.2, sy in -0.2f64..0.2, v in 0.0f64..80.0, which in 0usize..4,
    ) {
        let contact = reference_contact();
        let law = Preset::ALL[which].condition().law();
        let right = Creepage { longitudinal: sx, lateral: sy };
        let left = Creepage { longitudinal: -sx, lateral: sy };
        let (l, r) = law.force_pair(&contact, right, v);
        let (l2, r2) = (law.force(&contact, left, v), law.force(&contact, right, v));
        // Same operations in another order: a few ulps.
        for (a, b) in [(l.longitudinal_n, l2.longitudinal_n), (l.lateral_n, l2.lateral_n), (r.longitudinal_n, r2.longitudinal_n), (r.lateral_n, r2.lateral_n)] {
            prop_assert!((a - b).abs() <= 1e-12 * b.abs().max(1e-9));
        }
    }
}
