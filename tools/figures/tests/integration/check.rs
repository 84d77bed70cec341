//! The layout check (`figures check`), log axes and unit-aware labels, on closed-form cases.
#![allow(clippy::unwrap_used)]

use std::path::Path;
use std::process::Command;

use adhesion_figures::{
    FigureError, FigureSpec, Finding, check_figure, layout_text, load_figure_data, plan_axes,
    render_to_memory,
};

/// A temp folder holding `data.csv` and a spec with the given text (paths relative to it).
fn setup(csv: &str, spec: &str) -> (tempfile::TempDir, FigureSpec) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("data.csv"), csv).unwrap();
    std::fs::write(dir.path().join("fig.toml"), spec).unwrap();
    let spec = FigureSpec::from_toml_str(spec).unwrap();
    (dir, spec)
}

fn findings(csv: &str, spec: &str) -> Vec<Finding> {
    let (dir, spec) = setup(csv, spec);
    let data = load_figure_data(&spec, dir.path()).unwrap();
    check_figure(&spec, &data).unwrap()
}

const CSV: &str = "t_s,f_n\n0,1\n1,10\n2,100\n3,1000\n";

const GOOD: &str = r#"
title = "ok"
output = "o"
width_px = 600
height_px = 400
[[panel]]
x_label = "time"
x_unit = "s"
y_label = "force"
y_unit = "N"
[[panel.series]]
file = "data.csv"
x = "t_s"
y = "f_n"
"#;

#[test]
fn a_good_spec_passes() {
    assert_eq!(findings(CSV, GOOD), vec![]);
}

#[test]
fn a_title_wider_than_the_canvas_is_reported() {
    let long = "A title far too long for a figure that is only six hundred pixels wide, surely";
    let spec = GOOD.replace("title = \"ok\"", &format!("title = \"{long}\""));
    let f = findings(CSV, &spec);
    assert_eq!(f.len(), 1, "{f:?}");
    match &f[0] {
        Finding::TextOutsideCanvas {
            text,
            width_px: 600,
            ..
        } => {
            assert_eq!(text.text, long);
            // Centred: it sticks out on both sides by the same amount (±1 px rounding).
            assert!(text.x0 < 0 && text.x1 > 600, "{text:?}");
            assert!((text.x0 + text.x1 - 600).abs() <= 1, "{text:?}");
        }
        other => panic!("wrong finding {other:?}"),
    }
    assert!(f[0].to_string().contains("outside the 600 x 400 px canvas"));
}

#[test]
fn a_title_that_fits_is_laid_out_centred_inside() {
    let (dir, spec) = setup(CSV, GOOD);
    let data = load_figure_data(&spec, dir.path()).unwrap();
    let boxes = layout_text(&spec, &data).unwrap();
    let title = boxes.iter().find(|b| b.text == "ok").unwrap();
    assert!(title.x0 > 0 && title.x1 < 600 && title.y0 >= 0);
    assert!((title.x0 + title.x1 - 600).abs() <= 1, "{title:?}");
    // The labels as drawn carry the unit.
    assert!(boxes.iter().any(|b| b.text == "time [s]"));
    assert!(boxes.iter().any(|b| b.text == "force [N]"));
}

#[test]
fn missing_axis_labels_and_units_are_reported() {
    let spec = GOOD
        .replace("x_label = \"time\"\nx_unit = \"s\"\n", "")
        .replace("y_unit = \"N\"\n", "");
    let f = findings(CSV, &spec);
    assert_eq!(
        f,
        vec![
            Finding::MissingAxisLabel {
                panel: 1,
                axis: "x"
            },
            Finding::MissingUnit {
                panel: 1,
                axis: "y",
                label: "force".into()
            },
        ]
    );
    // A bracketed unit in the label counts; so does a categorical axis without one.
    let spec = GOOD.replace(
        "y_label = \"force\"\ny_unit = \"N\"",
        "y_label = \"force [N]\"",
    );
    assert_eq!(findings(CSV, &spec), vec![]);
    let spec = GOOD.replace(
        "y_label = \"force\"\ny_unit = \"N\"",
        "y_label = \"class\"\ny_categories = [\"a\", \"b\"]",
    );
    assert_eq!(findings(CSV, &spec), vec![]);
}

#[test]
fn with_share_x_only_the_bottom_panel_needs_an_x_label() {
    let panel = "[[panel]]\ny_label = \"force\"\ny_unit = \"N\"\n[[panel.series]]\nfile = \"data.csv\"\nx = \"t_s\"\ny = \"f_n\"\n";
    let spec = format!(
        "output = \"o\"\nshare_x = true\n{panel}{}",
        panel.replace(
            "[[panel]]\n",
            "[[panel]]\nx_label = \"time\"\nx_unit = \"s\"\n"
        )
    );
    assert_eq!(findings(CSV, &spec), vec![]);
    let spec = format!("output = \"o\"\nshare_x = true\n{panel}{panel}");
    assert_eq!(
        findings(CSV, &spec),
        vec![Finding::MissingAxisLabel {
            panel: 2,
            axis: "x"
        }]
    );
}

#[test]
fn log_axis_ticks_sit_at_decades() {
    // y from 1 to 1000 (padding 5 % of 3 decades each side): labelled ticks at 1, 10, 100,
    // 1000, i.e. plot coordinates 0, 1, 2, 3, with minor ticks at 2..9 x 10^k.
    let spec = GOOD.replace("y_unit = \"N\"", "y_unit = \"N\"\ny_axis = \"log\"");
    let (dir, spec) = setup(CSV, &spec);
    let data = load_figure_data(&spec, dir.path()).unwrap();
    let (lo, hi) = data.panels[0].y_range;
    assert!((lo.log10() + 0.15).abs() < 1e-12 && (hi.log10() - 3.15).abs() < 1e-12);
    let plans = plan_axes(&spec, &data);
    let y = &plans[0].1;
    assert_eq!(y.bold, vec![0.0, 1.0, 2.0, 3.0]);
    assert_eq!(y.labels, vec!["1", "10", "100", "1000"]);
    // The range is 10^-0.15 = 0.708 .. 10^3.15 = 1413: minor ticks 0.8, 0.9, then 2..9 x
    // 1, 10, 100 (2000 is outside).
    assert_eq!(y.light.len(), 2 + 3 * 8);
    assert!(y.light.iter().all(|v| v.fract().abs() > 1e-9));
    // The x axis stays linear.
    assert_eq!(plans[0].0.bold.first(), Some(&0.0));
    // And it draws.
    render_to_memory(&spec, &data).unwrap();
}

#[test]
fn large_values_on_a_log_axis_are_labelled_as_powers() {
    let csv = "t_s,f_n\n0,1e5\n1,1e9\n";
    let spec = GOOD.replace(
        "y_unit = \"N\"",
        "y_unit = \"N^2 sample\"\ny_axis = \"log\"\ny_range = [1e5, 1e9]",
    );
    let (dir, spec) = setup(csv, &spec);
    let data = load_figure_data(&spec, dir.path()).unwrap();
    let y = &plan_axes(&spec, &data)[0].1;
    assert_eq!(y.labels, vec!["10⁵", "10⁶", "10⁷", "10⁸", "10⁹"]);
    let svg = render_to_memory(&spec, &data).unwrap().svg;
    assert!(
        svg.contains("force [N²·sample]"),
        "the SVG has the formatted unit"
    );
    assert!(svg.contains("10⁷"));
}

#[test]
fn non_positive_values_on_a_log_axis_are_refused_by_line_and_series() {
    let csv = "t_s,f_n\n0,1\n1,0\n2,5\n";
    let spec = GOOD.replace("y_unit = \"N\"", "y_unit = \"N\"\ny_axis = \"log\"");
    let (dir, spec_ok) = setup(csv, &spec);
    let e = load_figure_data(&spec_ok, dir.path()).unwrap_err();
    match &e {
        FigureError::NonPositiveOnLog {
            line, axis, value, ..
        } => {
            assert_eq!((*line, *axis, *value), (3, "y", 0.0));
        }
        other => panic!("wrong error {other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("data.csv, line 3") && msg.contains("panel 1, series 1 (f_n)"),
        "{msg}"
    );
    // Outside an explicit x range the value is not drawn, so it is not refused.
    let spec = spec.replace("x_unit = \"s\"", "x_unit = \"s\"\nx_range = [1.5, 2.0]");
    let (dir, spec) = setup(csv, &spec);
    load_figure_data(&spec, dir.path()).unwrap();
}

#[test]
fn the_cli_names_the_spec_file_of_a_refused_log_value() {
    let csv = "t_s,f_n\n0,1\n1,-2\n";
    let spec = GOOD.replace("y_unit = \"N\"", "y_unit = \"N\"\ny_axis = \"log\"");
    let (dir, _) = setup(csv, &spec);
    let path = dir.path().join("fig.toml");
    let o = Command::new(env!("CARGO_BIN_EXE_figures"))
        .args(["render", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("fig.toml")
            && err.contains("panel 1, series 1")
            && err.contains("-2 is not positive"),
        "{err}"
    );
}

#[test]
fn log_ranges_and_labels_are_validated() {
    let bad = GOOD.replace(
        "y_unit = \"N\"",
        "y_unit = \"N\"\ny_axis = \"log\"\ny_range = [0, 10]",
    );
    let e = FigureSpec::from_toml_str(&bad).unwrap_err().to_string();
    assert!(e.contains("panel 1, y_range (log axis"), "{e}");
    let bad = GOOD.replace("y_label = \"force\"", "y_label = \"force [N]\"");
    let e = FigureSpec::from_toml_str(&bad).unwrap_err().to_string();
    assert!(
        e.contains("panel 1, y_label") && e.contains("y_unit"),
        "{e}"
    );
    let bad = GOOD.replace("y_label = \"force\"\n", "");
    let e = FigureSpec::from_toml_str(&bad).unwrap_err().to_string();
    assert!(
        e.contains("panel 1, y_unit") && e.contains("without y_label"),
        "{e}"
    );
    let bad = GOOD.replace(
        "y_unit = \"N\"",
        "y_unit = \"N\"\ny_axis = \"log\"\ny_categories = [\"a\"]",
    );
    let e = FigureSpec::from_toml_str(&bad).unwrap_err().to_string();
    assert!(e.contains("cannot be logarithmic"), "{e}");
}

#[test]
fn panel_categories_label_a_numeric_class_coordinate() {
    let csv = "t_s,c\n0,0\n1,1.5\n2,3\n";
    let spec = GOOD.replace(
        "y_label = \"force\"\ny_unit = \"N\"",
        "y_label = \"class\"\ny_categories = [\"dry\", \"wet\", \"low\", \"very-low\"]",
    );
    let spec = spec.replace("y = \"f_n\"", "y = \"c\"");
    let (dir, spec) = setup(csv, &spec);
    let data = load_figure_data(&spec, dir.path()).unwrap();
    // Data -0.15 .. 3.15 after 5 % padding, widened to half a class beyond the ends.
    assert_eq!(data.panels[0].y_range, (-0.5, 3.5));
    let y = &plan_axes(&spec, &data)[0].1;
    assert_eq!(y.bold, vec![0.0, 1.0, 2.0, 3.0]);
    assert_eq!(y.labels, vec!["dry", "wet", "low", "very-low"]);
}

#[test]
fn points_get_a_margin_inside_the_frame() {
    let spec = GOOD.replace("y = \"f_n\"", "y = \"f_n\"\nstyle = \"points\"");
    let (dir, spec) = setup(CSV, &spec);
    let data = load_figure_data(&spec, dir.path()).unwrap();
    assert_eq!(data.panels[0].x_range, (-0.15000000000000002, 3.15));
    // Lines keep the exact data extent.
    let (dir, spec) = setup(CSV, GOOD);
    let data = load_figure_data(&spec, dir.path()).unwrap();
    assert_eq!(data.panels[0].x_range, (0.0, 3.0));
}

#[test]
fn cli_check_exits_1_on_findings_and_0_on_a_good_spec() {
    let (dir, _) = setup(CSV, GOOD);
    let good = dir.path().join("fig.toml");
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        GOOD.replace("x_label = \"time\"\nx_unit = \"s\"\n", ""),
    )
    .unwrap();
    let run = |p: &Path| {
        Command::new(env!("CARGO_BIN_EXE_figures"))
            .args(["check", p.to_str().unwrap()])
            .output()
            .unwrap()
    };
    let o = run(&good);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("ok "));
    let o = run(&bad);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.toml: panel 1: the x axis has no label")
            && err.contains("1 of 1 figure specs failed"),
        "{err}"
    );
    // Nothing is written by a check.
    assert!(!dir.path().join("o.svg").exists() && !dir.path().join("o.png").exists());
}

#[test]
fn a_log_x_axis_puts_its_ticks_at_decades_and_refuses_zero() {
    let csv = "t_s,f_n\n1,1\n10,2\n100,3\n1000,4\n";
    let spec = GOOD.replace("x_unit = \"s\"", "x_unit = \"s\"\nx_axis = \"log\"");
    let (dir, spec_log) = setup(csv, &spec);
    let data = load_figure_data(&spec_log, dir.path()).unwrap();
    // Lines: no x padding, so the range is exactly 1 .. 1000.
    assert_eq!(data.panels[0].x_range, (1.0, 1000.0));
    let x = &plan_axes(&spec_log, &data)[0].0;
    assert_eq!((x.lo, x.hi), (0.0, 3.0));
    assert_eq!(x.bold, vec![0.0, 1.0, 2.0, 3.0]);
    assert_eq!(x.light.len(), 3 * 8);
    assert!(check_figure(&spec_log, &data).unwrap().is_empty());
    let (dir, spec_log) = setup("t_s,f_n\n0,1\n10,2\n", &spec);
    let e = load_figure_data(&spec_log, dir.path())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 2") && e.contains("x = 0 is not positive"),
        "{e}"
    );
}
