//! Mamdani inference: closed-form cases, error policy, and scikit-fuzzy reference values.

#![allow(clippy::unwrap_used)]

use approx::assert_abs_diff_eq;
use fusion::{
    Antecedent, FusionError, FuzzySystem, LinguisticVariable, MembershipFunction as Mf, Rule,
    Universe,
};

mod reference {
    include!("../../../../tools/reference/fusion/skfuzzy_reference.rs");
}

fn unit(points: usize) -> Universe {
    Universe {
        min: 0.0,
        max: 1.0,
        points,
    }
}

/// The system of `tools/reference/fusion/skfuzzy_reference.py`, term for term.
fn reference_system() -> FuzzySystem {
    let wavelet = LinguisticVariable::new(
        "wavelet",
        unit(101),
        &[
            (
                "low",
                Mf::LeftShoulder {
                    full_until: 0.2,
                    zero_from: 0.4,
                },
            ),
            (
                "medium",
                Mf::Triangular {
                    a: 0.2,
                    b: 0.5,
                    c: 0.8,
                },
            ),
            (
                "high",
                Mf::RightShoulder {
                    zero_until: 0.6,
                    full_from: 0.8,
                },
            ),
        ],
    );
    let eigen = LinguisticVariable::new(
        "eigen",
        Universe {
            min: 0.0,
            max: 10.0,
            points: 101,
        },
        &[
            (
                "small",
                Mf::Gaussian {
                    mean: 0.0,
                    sigma: 1.5,
                },
            ),
            (
                "mid",
                Mf::Gaussian {
                    mean: 5.0,
                    sigma: 1.5,
                },
            ),
            (
                "large",
                Mf::Gaussian {
                    mean: 10.0,
                    sigma: 1.5,
                },
            ),
        ],
    );
    let adhesion = LinguisticVariable::new(
        "adhesion",
        unit(201),
        &[
            (
                "very_low",
                Mf::Trapezoidal {
                    a: 0.0,
                    b: 0.0,
                    c: 0.1,
                    d: 0.25,
                },
            ),
            (
                "low",
                Mf::Triangular {
                    a: 0.1,
                    b: 0.3,
                    c: 0.5,
                },
            ),
            (
                "wet",
                Mf::Triangular {
                    a: 0.4,
                    b: 0.6,
                    c: 0.8,
                },
            ),
            (
                "dry",
                Mf::Trapezoidal {
                    a: 0.7,
                    b: 0.85,
                    c: 1.0,
                    d: 1.0,
                },
            ),
        ],
    );
    let rules = [
        Rule::all(&[("wavelet", "low"), ("eigen", "small")], "adhesion", "dry"),
        Rule::all(
            &[("wavelet", "medium"), ("eigen", "mid")],
            "adhesion",
            "wet",
        ),
        Rule::new(
            Antecedent::Or(vec![
                Antecedent::is("wavelet", "high"),
                Antecedent::is("eigen", "large"),
            ]),
            "adhesion",
            "very_low",
        ),
        Rule::new(
            Antecedent::And(vec![
                Antecedent::is("wavelet", "medium"),
                Antecedent::Not(Box::new(Antecedent::is("eigen", "small"))),
            ]),
            "adhesion",
            "low",
        ),
        Rule::all(&[("wavelet", "low"), ("eigen", "mid")], "adhesion", "wet"),
        Rule::all(&[("wavelet", "high"), ("eigen", "mid")], "adhesion", "low"),
    ];
    FuzzySystem::new(vec![wavelet, eigen], adhesion, &rules).expect("valid reference system")
}

#[test]
fn matches_scikit_fuzzy() {
    let sys = reference_system();
    let mut out = sys.new_output();
    for &(w, e, centroid, strengths) in reference::SKFUZZY_CASES {
        sys.infer_into(&[w, e], &mut out).expect("finite inputs");
        // Same formulas (min/max, analytic memberships, trapezoid-segment centroid over the
        // same 201-point grid) evaluated in another order: only rounding differs, a few
        // ulps of values O(1); 1e-12 leaves room for summation order over 200 segments.
        let c = out.crisp.expect("some rule fires at every reference point");
        assert_abs_diff_eq!(c, centroid, epsilon = 1e-12);
        for (got, want) in out.term_strengths.iter().zip(strengths) {
            assert_abs_diff_eq!(*got, want, epsilon = 1e-12);
        }
    }
}

#[test]
fn close_to_scikit_fuzzy_control_api() {
    let sys = reference_system();
    for (&(w, e, _, _), &want) in reference::SKFUZZY_CASES
        .iter()
        .zip(reference::SKFUZZY_CTRL_CENTROIDS)
    {
        let c = sys.infer(&[w, e]).expect("finite").crisp.expect("fires");
        // The control API adds each term's cut crossings to the output grid; we integrate
        // the clipped set's interpolant on the plain grid. The difference is the O(h²)
        // interpolation error of the clipped set, h = 0.005: h² = 2.5e-5 (observed ≤ 2e-5);
        // 1e-4 = 4h² bounds it with margin while still catching any semantic difference
        // (a wrong operator moves the centroid by 1e-2 or more).
        assert_abs_diff_eq!(c, want, epsilon = 1e-4);
    }
}

#[test]
fn single_rule_symmetric_triangle_centroid_is_peak() {
    let input = LinguisticVariable::new(
        "x",
        unit(11),
        &[(
            "on",
            Mf::Triangular {
                a: 0.0,
                b: 1.0,
                c: 2.0,
            },
        )],
    );
    let output = LinguisticVariable::new(
        "y",
        unit(201),
        &[(
            "mid",
            Mf::Triangular {
                a: 0.2,
                b: 0.5,
                c: 0.8,
            },
        )],
    );
    let sys = FuzzySystem::new(
        vec![input],
        output,
        &[Rule::all(&[("x", "on")], "y", "mid")],
    )
    .expect("valid");
    for x in [0.1, 0.37, 0.5, 0.999, 1.0] {
        let out = sys.infer(&[x]).expect("finite");
        // The clipped triangle is symmetric about 0.5 on a grid symmetric about 0.5, so the
        // centroid is 0.5 exactly up to rounding of the grid points (~1e-16 each).
        assert_abs_diff_eq!(out.crisp.expect("fires"), 0.5, epsilon = 1e-13);
        // Firing strength = μ_on(x) = x on [0, 1]; exact arithmetic.
        assert_abs_diff_eq!(out.term_strengths[0], x, epsilon = 1e-15);
        assert_eq!(out.strongest_term().map(|(i, _)| i), Some(0));
    }
}

#[test]
fn full_firing_trapezoid_centroid_closed_form() {
    // Left-shoulder trapezoid (0,0,0.2,0.4) fully fired: area 0.2 + 0.1 = 0.3, moment
    // 0.02 + ∫_{0.2}^{0.4} x (0.4−x)/0.2 dx = 0.02 + 0.02/0.75 = 0.0466…, centroid 7/45.
    // Breakpoints lie on the 201-point grid, so the piecewise-linear centroid is exact.
    let input = LinguisticVariable::new(
        "x",
        unit(3),
        &[(
            "any",
            Mf::RightShoulder {
                zero_until: -1.0,
                full_from: 0.0,
            },
        )],
    );
    let output = LinguisticVariable::new(
        "y",
        unit(201),
        &[(
            "t",
            Mf::Trapezoidal {
                a: 0.0,
                b: 0.0,
                c: 0.2,
                d: 0.4,
            },
        )],
    );
    let sys = FuzzySystem::new(vec![input], output, &[Rule::all(&[("x", "any")], "y", "t")])
        .expect("valid");
    let out = sys.infer(&[0.5]).expect("finite");
    // Rounding only (grid points are not exact binary fractions).
    assert_abs_diff_eq!(out.crisp.expect("fires"), 7.0 / 45.0, epsilon = 1e-13);
}

#[test]
fn no_rule_fired_gives_none() {
    let sys = reference_system();
    // wavelet = 0.5 is medium only; rule 2/4 need eigen mid / not small. Use a system where
    // nothing can fire instead: a single rule on a term that is zero at the input.
    let input = LinguisticVariable::new(
        "x",
        unit(3),
        &[(
            "high",
            Mf::RightShoulder {
                zero_until: 0.5,
                full_from: 0.9,
            },
        )],
    );
    let output = sys.output().clone();
    let sys = FuzzySystem::new(
        vec![input],
        output,
        &[Rule::all(&[("x", "high")], "adhesion", "dry")],
    )
    .expect("valid");
    let out = sys.infer(&[0.1]).expect("finite");
    assert_eq!(out.crisp, None);
    assert!(out.term_strengths.iter().all(|&s| s == 0.0));
    assert_eq!(out.strongest_term(), None);
}

#[test]
fn nan_input_is_rejected_and_buffer_unchanged() {
    let sys = reference_system();
    let mut out = sys.infer(&[0.1, 1.0]).expect("finite");
    let before = out.clone();
    let err = sys.infer_into(&[0.1, f64::NAN], &mut out).unwrap_err();
    assert!(matches!(err, FusionError::NonFiniteInput { index: 1, .. }));
    assert_eq!(out, before);
    assert!(matches!(
        sys.infer_into(&[0.1], &mut out),
        Err(FusionError::DimensionMismatch { .. })
    ));
}

#[test]
fn construction_errors_are_typed() {
    let good = || reference_system();
    let _ = good();
    let out = good().output().clone();
    let inp = good().inputs().to_vec();
    // Unknown variable in an antecedent.
    let err = FuzzySystem::new(
        inp.clone(),
        out.clone(),
        &[Rule::all(&[("speed", "low")], "adhesion", "dry")],
    )
    .unwrap_err();
    assert!(matches!(err, FusionError::UnknownVariable { rule: 0, .. }));
    // Unknown input term.
    let err = FuzzySystem::new(
        inp.clone(),
        out.clone(),
        &[Rule::all(&[("wavelet", "huge")], "adhesion", "dry")],
    )
    .unwrap_err();
    assert!(matches!(err, FusionError::UnknownTerm { .. }));
    // Unknown output term and variable.
    let err = FuzzySystem::new(
        inp.clone(),
        out.clone(),
        &[Rule::all(&[("wavelet", "low")], "adhesion", "icy")],
    )
    .unwrap_err();
    assert!(matches!(err, FusionError::UnknownTerm { .. }));
    let err = FuzzySystem::new(
        inp.clone(),
        out.clone(),
        &[Rule::all(&[("wavelet", "low")], "grip", "dry")],
    )
    .unwrap_err();
    assert!(matches!(err, FusionError::UnknownVariable { .. }));
    // Empty universe.
    let mut bad_out = out.clone();
    bad_out.universe.max = bad_out.universe.min;
    let err = FuzzySystem::new(
        inp.clone(),
        bad_out,
        &[Rule::all(&[("wavelet", "low")], "adhesion", "dry")],
    )
    .unwrap_err();
    assert!(matches!(err, FusionError::InvalidUniverse { .. }));
    // No rules; empty AND.
    assert!(matches!(
        FuzzySystem::new(inp.clone(), out.clone(), &[]),
        Err(FusionError::InvalidRuleBase { .. })
    ));
    assert!(matches!(
        FuzzySystem::new(
            inp.clone(),
            out.clone(),
            &[Rule::new(Antecedent::And(vec![]), "adhesion", "dry")]
        ),
        Err(FusionError::InvalidRuleBase { .. })
    ));
    // Bad membership parameters.
    assert!(matches!(
        Mf::Triangular {
            a: 0.5,
            b: 0.2,
            c: 0.8
        }
        .check("t"),
        Err(FusionError::InvalidMembership { .. })
    ));
    assert!(matches!(
        Mf::Gaussian {
            mean: 0.0,
            sigma: 0.0
        }
        .check("g"),
        Err(FusionError::InvalidMembership { .. })
    ));
}

#[test]
fn rule_base_round_trips_through_toml() {
    // Calibrated systems will be stored as TOML: the configuration types must survive it.
    #[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
    struct Config {
        inputs: Vec<LinguisticVariable>,
        output: LinguisticVariable,
        rules: Vec<Rule>,
    }
    let sys = reference_system();
    let rules = vec![
        Rule::all(&[("wavelet", "low"), ("eigen", "small")], "adhesion", "dry"),
        Rule::new(
            Antecedent::Or(vec![
                Antecedent::is("wavelet", "high"),
                Antecedent::Not(Box::new(Antecedent::is("eigen", "large"))),
            ]),
            "adhesion",
            "very_low",
        ),
    ];
    let config = Config {
        inputs: sys.inputs().to_vec(),
        output: sys.output().clone(),
        rules,
    };
    let text = toml::to_string(&config).expect("serialisable");
    let back: Config = toml::from_str(&text).expect("parses back");
    assert_eq!(back, config);
    let rebuilt = FuzzySystem::new(back.inputs, back.output, &back.rules).expect("valid");
    assert!(rebuilt.infer(&[0.1, 1.0]).expect("finite").crisp.is_some());
}
