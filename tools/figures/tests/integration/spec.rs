//! Spec parsing and validation: valid specs load, unknown keys and missing fields are
//! named, and every out-of-range value is rejected before any file is read.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use adhesion_figures::{
    FigureError, FigureSpec, FilterValue, LegendPosition, PathBase, QuickSpec, SeriesStyle,
};

const MINIMAL: &str = r#"
output = "out/fig"
[[panel]]
[[panel.series]]
file = "a.csv"
x = "time_s"
y = "speed_mps"
"#;

fn parse_err(text: &str) -> String {
    FigureSpec::from_toml_str(text)
        .expect_err("spec should be rejected")
        .to_string()
}

#[test]
fn minimal_spec_gets_documented_defaults() {
    let spec = FigureSpec::from_toml_str(MINIMAL).unwrap();
    assert_eq!(spec.output, PathBuf::from("out/fig"));
    assert_eq!((spec.width_px, spec.height_px), (1000, 700));
    assert!(!spec.share_x);
    assert_eq!(spec.relative_to, PathBase::Spec);
    let panel = &spec.panels[0];
    assert_eq!(panel.legend, LegendPosition::UpperRight);
    let s = &panel.series[0];
    assert_eq!((s.x_scale, s.y_scale), (1.0, 1.0));
    assert_eq!(s.style, SeriesStyle::Line);
    assert!(s.filter.is_none() && s.group_by.is_none() && s.categories.is_none());
}

#[test]
fn full_spec_parses_every_key() {
    let text = r##"
title = "Creep curves at 30 m/s"
output = "docs/figures/creep-curves"
width_px = 800
height_px = 600
share_x = true
relative_to = "cwd"
[[panel]]
title = "(a)"
x_label = "creepage [-]"
y_label = "F/Q [-]"
x_range = [0.0, 0.02]
y_range = [0, 1]
legend = "lower-left"
[[panel.series]]
file = "out/creep.csv"
x = "creepage"
y = "force_coefficient"
label = "dry"
where = { column = "condition", equals = "dry" }
x_scale = 2.0
y_scale = 1e-3
style = "points"
color = "#ff0000"
[[panel.series]]
file = "out/creep.csv"
x = "creepage"
y = "label"
categories = ["very-low", "low", "wet", "dry"]
group_by = "speed_mps"
where = { column = "speed_mps", equals = 30 }
style = "step"
"##;
    let spec = FigureSpec::from_toml_str(text).unwrap();
    assert_eq!(spec.title.as_deref(), Some("Creep curves at 30 m/s"));
    assert!(spec.share_x);
    assert_eq!(spec.relative_to, PathBase::Cwd);
    let p = &spec.panels[0];
    assert_eq!(p.x_range, Some([0.0, 0.02]));
    // TOML integers are accepted where floats are expected.
    assert_eq!(p.y_range, Some([0.0, 1.0]));
    assert_eq!(p.legend, LegendPosition::LowerLeft);
    let a = &p.series[0];
    let f = a.filter.as_ref().unwrap();
    assert_eq!(f.column, "condition");
    assert_eq!(f.equals, FilterValue::Text("dry".into()));
    assert_eq!((a.x_scale, a.y_scale), (2.0, 1e-3));
    assert_eq!(a.style, SeriesStyle::Points);
    let b = &p.series[1];
    assert_eq!(b.filter.as_ref().unwrap().equals, FilterValue::Number(30.0));
    assert_eq!(b.categories.as_ref().unwrap().len(), 4);
    assert_eq!(b.style, SeriesStyle::Step);
}

#[test]
fn the_sample_spec_loads() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/sample.toml");
    let spec = FigureSpec::load(&path).unwrap();
    assert_eq!(spec.panels.len(), 3);
    assert_eq!(spec.base_dir(Some(&path)), path.parent().unwrap());
}

#[test]
fn filter_values_match_text_and_numbers() {
    assert!(FilterValue::Text("dry".into()).matches(" dry "));
    assert!(!FilterValue::Text("dry".into()).matches("wet"));
    assert!(FilterValue::Number(30.0).matches("30.0"));
    assert!(FilterValue::Number(30.0).matches("3e1"));
    assert!(!FilterValue::Number(30.0).matches("thirty"));
}

#[test]
fn unknown_keys_are_rejected_and_named_at_every_level() {
    let top = parse_err(&format!("colour = 1\n{MINIMAL}"));
    assert!(top.contains("unknown field `colour`"), "{top}");
    assert!(top.contains("line 1"), "{top}");
    let panel = parse_err(&MINIMAL.replace("[[panel]]", "[[panel]]\nxlabel = \"t\""));
    assert!(panel.contains("unknown field `xlabel`"), "{panel}");
    let series = parse_err(&format!("{MINIMAL}colour = \"#000000\"\n"));
    assert!(series.contains("unknown field `colour`"), "{series}");
    let filter = parse_err(&format!(
        "{MINIMAL}where = {{ column = \"c\", is = \"x\" }}\n"
    ));
    assert!(filter.contains("unknown field `is`"), "{filter}");
}

#[test]
fn missing_fields_are_named() {
    let no_output = parse_err(&MINIMAL.replace("output = \"out/fig\"", ""));
    assert!(no_output.contains("missing field `output`"), "{no_output}");
    let no_y = parse_err(&MINIMAL.replace("y = \"speed_mps\"", ""));
    assert!(no_y.contains("missing field `y`"), "{no_y}");
}

#[test]
fn bad_enum_values_list_the_choices() {
    let e = parse_err(&format!("{MINIMAL}style = \"dots\"\n"));
    assert!(
        e.contains("dots") && e.contains("line") && e.contains("step"),
        "{e}"
    );
}

#[test]
fn invalid_values_are_rejected_with_their_location() {
    let cases: Vec<(String, &str)> = vec![
        (format!("width_px = 10\n{MINIMAL}"), "image size 10 x 700"),
        (
            format!("height_px = 100000\n{MINIMAL}"),
            "outside the accepted range",
        ),
        (
            MINIMAL.replace("[[panel]]", "[[panel]]\nx_range = [1.0, 0.0]"),
            "panel 1, x_range",
        ),
        (
            MINIMAL.replace("[[panel]]", "[[panel]]\ny_range = [0.0, nan]"),
            "panel 1, y_range",
        ),
        (
            format!("{MINIMAL}y_scale = 0.0\n"),
            "panel 1, series 1: scale 0",
        ),
        (format!("{MINIMAL}x_scale = inf\n"), "scale inf"),
        (
            format!("{MINIMAL}categories = []\n"),
            "categories must be non-empty",
        ),
        (
            format!("{MINIMAL}categories = [\"a\", \"a\"]\n"),
            "distinct",
        ),
        (
            format!("{MINIMAL}categories = [\"a\"]\ny_scale = 2.0\n"),
            "y_scale cannot be used",
        ),
        (format!("{MINIMAL}color = \"red\"\n"), "colour `red`"),
        (MINIMAL.replace("out/fig", ""), "has no file name"),
        ("output = \"x\"\n".to_string(), "no [[panel]]"),
        (
            "output = \"x\"\n[[panel]]\n".to_string(),
            "panel 1 has no [[panel.series]]",
        ),
    ];
    for (text, expected) in cases {
        let e = parse_err(&text);
        assert!(
            e.contains(expected),
            "expected `{expected}` in `{e}` for\n{text}"
        );
    }
}

#[test]
fn unreadable_spec_file_is_named() {
    let e = FigureSpec::load(Path::new("/no/such/spec.toml")).unwrap_err();
    assert!(matches!(e, FigureError::ReadSpec { .. }));
    assert!(e.to_string().contains("/no/such/spec.toml"));
}

#[test]
fn output_stem_rules() {
    let mut spec = FigureSpec::from_toml_str(MINIMAL).unwrap();
    let base = Path::new("/specs");
    assert_eq!(
        spec.output_stem(base, None),
        PathBuf::from("/specs/out/fig")
    );
    assert_eq!(
        spec.output_stem(base, Some(Path::new("/tmp/o"))),
        PathBuf::from("/tmp/o/fig")
    );
    spec.output = PathBuf::from("/abs/fig.svg");
    assert_eq!(spec.output_stem(base, None), PathBuf::from("/abs/fig"));
    spec.output = PathBuf::from("fig.v2");
    assert_eq!(spec.output_stem(base, None), PathBuf::from("/specs/fig.v2"));
}

#[test]
fn quick_spec_makes_one_panel_with_a_series_per_column() {
    let mut q = QuickSpec::new(
        "data.csv".into(),
        "time_s".into(),
        vec!["a_n".into(), "b_n".into()],
        "out/q".into(),
    );
    q.group_by = Some("condition".into());
    let spec = FigureSpec::quick(&q);
    spec.validate().unwrap();
    assert_eq!(spec.relative_to, PathBase::Cwd);
    assert_eq!(spec.panels.len(), 1);
    let p = &spec.panels[0];
    assert_eq!(p.series.len(), 2);
    assert_eq!(p.y_label.as_deref(), Some("a_n, b_n"));
    assert_eq!(p.series[1].label.as_deref(), Some("b_n"));
    assert_eq!(p.series[1].group_by.as_deref(), Some("condition"));
}
