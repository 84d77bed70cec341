//! CSV loading: grouping, filters, scales, categories, gaps and ranges, checked against
//! hand-computed values, a naive in-test grouping, and the Python reference table.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use adhesion_figures::{FigureData, FigureError, FigureSpec, load_figure_data};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples")
}

/// Writes `csv` as `data.csv` and `spec` as `fig.toml` into a fresh temp dir, loads.
fn load(csv: &str, spec: &str) -> (tempfile::TempDir, Result<FigureData, FigureError>) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("data.csv"), csv).unwrap();
    let spec = FigureSpec::from_toml_str(spec).unwrap();
    let data = load_figure_data(&spec, dir.path());
    (dir, data)
}

fn spec_with(series_extra: &str) -> String {
    format!(
        "output = \"o\"\n[[panel]]\n[[panel.series]]\nfile = \"data.csv\"\nx = \"t_s\"\ny = \"f_n\"\n{series_extra}\n"
    )
}

const LONG: &str = "t_s,f_n,cond\n0,1,wet\n1,2,dry\n2,3,wet\n3,4,low\n4,5,dry\n";

#[test]
fn group_by_follows_first_appearance_and_matches_a_naive_grouping() {
    let (_d, data) = load(LONG, &spec_with("group_by = \"cond\""));
    let series = &data.unwrap().panels[0].series;
    let labels: Vec<&str> = series.iter().map(|s| s.label.as_str()).collect();
    assert_eq!(labels, ["wet", "dry", "low"]);
    // Naive control: scan the rows once per group value.
    for s in series {
        let expected: Vec<(f64, f64)> = LONG
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect::<Vec<_>>())
            .filter(|c| c[2] == s.label)
            .map(|c| (c[0].parse().unwrap(), c[1].parse().unwrap()))
            .collect();
        assert_eq!(s.points, expected, "group {}", s.label);
    }
    // Distinct palette colours per group.
    assert_ne!(series[0].color, series[1].color);
    assert_ne!(series[1].color, series[2].color);
}

#[test]
fn label_prefixes_group_names() {
    let (_d, data) = load(LONG, &spec_with("group_by = \"cond\"\nlabel = \"F\""));
    assert_eq!(data.unwrap().panels[0].series[0].label, "F (wet)");
}

#[test]
fn where_filter_and_scales_apply() {
    let (_d, data) = load(
        LONG,
        &spec_with(
            "where = { column = \"cond\", equals = \"dry\" }\nx_scale = 10.0\ny_scale = 1e-3",
        ),
    );
    let p = &data.unwrap().panels[0];
    assert_eq!(p.series.len(), 1);
    assert_eq!(p.series[0].label, "f_n");
    // 2 * 1e-3 and 5 * 1e-3 are not exact in binary; compare to 1 ulp-ish.
    let pts = &p.series[0].points;
    assert_eq!(pts.len(), 2);
    assert_eq!(pts[0].0, 10.0);
    assert!((pts[0].1 - 0.002).abs() < 1e-15 && (pts[1].1 - 0.005).abs() < 1e-15);
    // x from the data without padding; y padded by 5 % of the span each side.
    assert_eq!(p.x_range, (10.0, 40.0));
    let span = 0.003;
    assert!((p.y_range.0 - (0.002 - 0.05 * span)).abs() < 1e-15);
    assert!((p.y_range.1 - (0.005 + 0.05 * span)).abs() < 1e-15);
}

#[test]
fn numeric_filter_compares_numbers() {
    let csv = "t_s,f_n,v_mps\n0,1,30\n1,2,30.0\n2,3,40\n";
    let (_d, data) = load(
        csv,
        &spec_with("where = { column = \"v_mps\", equals = 30 }"),
    );
    assert_eq!(data.unwrap().panels[0].series[0].points.len(), 2);
}

#[test]
fn categories_map_to_indices_and_set_the_range() {
    let csv = "t_s,f_n\n0,dry\n1,dry\n2,low\n3,\n4,wet\n";
    let (_d, data) = load(
        csv,
        &spec_with("categories = [\"very-low\", \"low\", \"wet\", \"dry\"]\nstyle = \"step\""),
    );
    let p = &data.unwrap().panels[0];
    let ys: Vec<f64> = p.series[0].points.iter().map(|p| p.1).collect();
    assert_eq!(ys[..3], [3.0, 3.0, 1.0]);
    assert!(ys[3].is_nan(), "an empty cell is a gap");
    assert_eq!(ys[4], 2.0);
    assert_eq!(p.y_range, (-0.5, 3.5));
    assert_eq!(p.y_categories.as_ref().unwrap()[3], "dry");
}

#[test]
fn empty_nan_and_inf_cells_are_gaps() {
    let csv = "t_s,f_n\n0,1\n1,\n2,NaN\n3,inf\n4,5\n";
    let (_d, data) = load(csv, &spec_with(""));
    let p = &data.unwrap().panels[0];
    let finite = p.series[0]
        .points
        .iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .count();
    assert_eq!(finite, 2);
    assert_eq!(p.series[0].points.len(), 5);
    assert_eq!(p.x_range, (0.0, 4.0));
}

#[test]
fn explicit_ranges_win_and_share_x_takes_the_union() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.csv"), "t_s,f_n\n0,1\n10,2\n").unwrap();
    std::fs::write(dir.path().join("b.csv"), "t_s,f_n\n-5,1\n3,2\n").unwrap();
    let text = r#"
output = "o"
share_x = true
[[panel]]
y_range = [0.0, 4.0]
[[panel.series]]
file = "a.csv"
x = "t_s"
y = "f_n"
[[panel]]
[[panel.series]]
file = "b.csv"
x = "t_s"
y = "f_n"
"#;
    let spec = FigureSpec::from_toml_str(text).unwrap();
    let data = load_figure_data(&spec, dir.path()).unwrap();
    assert_eq!(data.panels[0].y_range, (0.0, 4.0));
    assert_eq!(data.panels[0].x_range, (-5.0, 10.0));
    assert_eq!(data.panels[1].x_range, (-5.0, 10.0));
}

/// Third level: the Python script in tools/reference/figures/ read the same CSV files
/// with Python's csv module; its counts, extents and sums must match ours.
#[test]
fn reference_values_match_python() {
    let spec_path = examples().join("sample.toml");
    let spec = FigureSpec::load(&spec_path).unwrap();
    let data = load_figure_data(&spec, &spec.base_dir(Some(&spec_path))).unwrap();
    let ours: Vec<_> = data.panels.iter().flat_map(|p| p.series.iter()).collect();

    let table =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../reference/figures/sample_series.csv");
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_path(&table)
        .unwrap();
    let rows: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), ours.len());
    for (row, s) in rows.iter().zip(ours) {
        assert_eq!(&row[0], s.label);
        let n: usize = row[1].parse().unwrap();
        assert_eq!(n, s.points.len(), "{}", s.label);
        let num = |i: usize| -> f64 { row[i].parse().unwrap() };
        let xs = s.points.iter().map(|p| p.0);
        let ys = s.points.iter().map(|p| p.1);
        let (x_min, x_max) = (
            xs.clone().fold(f64::INFINITY, f64::min),
            xs.clone().fold(f64::NEG_INFINITY, f64::max),
        );
        let (y_min, y_max) = (
            ys.clone().fold(f64::INFINITY, f64::min),
            ys.clone().fold(f64::NEG_INFINITY, f64::max),
        );
        // Extents are single parsed (and at most once scaled) values: identical bits.
        assert_eq!(
            (x_min, x_max, y_min, y_max),
            (num(2), num(3), num(4), num(5)),
            "{}",
            s.label
        );
        // Sums: Python uses exact fsum, we add naively; 301 terms of size <= 1.2e4 lose
        // at most ~301 * 1e4 * 2.2e-16 = 7e-10, so 1e-9 absolute.
        assert!((xs.sum::<f64>() - num(6)).abs() < 1e-9, "{}", s.label);
        assert!((ys.sum::<f64>() - num(7)).abs() < 1e-9, "{}", s.label);
    }
}

#[test]
fn automatic_y_range_ignores_points_outside_an_explicit_x_range() {
    // y = 100 at t = 4 lies outside x_range [0, 2]: the y axis must fit 1..3 only
    // (extent 1..3 padded by 5 % of the span 2 on each side).
    let spec = "output = \"o\"\n[[panel]]\nx_range = [0.0, 2.0]\n[[panel.series]]\nfile = \"data.csv\"\nx = \"t_s\"\ny = \"f_n\"\n";
    let (_d, data) = load("t_s,f_n\n0,1\n1,2\n2,3\n4,100\n", spec);
    let p = &data.unwrap().panels[0];
    assert!(
        (p.y_range.0 - 0.9).abs() < 1e-12 && (p.y_range.1 - 3.1).abs() < 1e-12,
        "{:?}",
        p.y_range
    );
}
