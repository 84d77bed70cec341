//! Every failure names what is wrong: file, line, column, the bad value, and what exists.
#![allow(clippy::unwrap_used)]

use adhesion_figures::{FigureError, FigureSpec, load_figure_data, render_figure};

fn load_err(csv: Option<&str>, series_extra: &str) -> (FigureError, String) {
    let dir = tempfile::tempdir().unwrap();
    if let Some(csv) = csv {
        std::fs::write(dir.path().join("data.csv"), csv).unwrap();
    }
    let text = format!(
        "output = \"o\"\n[[panel]]\n[[panel.series]]\nfile = \"data.csv\"\nx = \"t_s\"\ny = \"f_n\"\n{series_extra}\n"
    );
    let spec = FigureSpec::from_toml_str(&text).unwrap();
    let e = load_figure_data(&spec, dir.path()).expect_err("load should fail");
    let msg = e.to_string();
    (e, msg)
}

#[test]
fn missing_file_names_the_path() {
    let (e, msg) = load_err(None, "");
    assert!(matches!(e, FigureError::OpenCsv { .. }));
    assert!(msg.contains("data.csv"), "{msg}");
}

#[test]
fn missing_column_lists_the_columns_that_exist() {
    let (e, msg) = load_err(Some("t_s,g_n,h_n\n0,1,2\n"), "");
    match e {
        FigureError::MissingColumn {
            column, available, ..
        } => {
            assert_eq!(column, "f_n");
            assert_eq!(available, ["t_s", "g_n", "h_n"]);
        }
        other => panic!("wrong error {other:?}"),
    }
    assert!(
        msg.contains("no column `f_n`") && msg.contains("t_s, g_n, h_n"),
        "{msg}"
    );
}

#[test]
fn missing_filter_and_group_columns_are_named() {
    let (_, msg) = load_err(
        Some("t_s,f_n\n0,1\n"),
        "where = { column = \"cond\", equals = \"dry\" }",
    );
    assert!(msg.contains("no column `cond`"), "{msg}");
    let (_, msg) = load_err(Some("t_s,f_n\n0,1\n"), "group_by = \"speed\"");
    assert!(msg.contains("no column `speed`"), "{msg}");
}

#[test]
fn non_numeric_cell_names_file_line_and_column() {
    let (e, msg) = load_err(Some("t_s,f_n\n0,1\n1,2\n2,abc\n"), "");
    match e {
        FigureError::NonNumeric {
            line,
            column,
            value,
            ..
        } => {
            // Header is line 1, so the fourth line holds the bad cell.
            assert_eq!((line, column.as_str(), value.as_str()), (4, "f_n", "abc"));
        }
        other => panic!("wrong error {other:?}"),
    }
    assert!(
        msg.contains("data.csv, line 4, column `f_n`: `abc` is not a number"),
        "{msg}"
    );
}

#[test]
fn unknown_category_names_the_value_and_the_categories() {
    let (e, msg) = load_err(
        Some("t_s,f_n\n0,dry\n1,icy\n"),
        "categories = [\"low\", \"dry\"]",
    );
    assert!(matches!(e, FigureError::UnknownCategory { line: 3, .. }));
    assert!(
        msg.contains("`icy`") && msg.contains("\"low\", \"dry\""),
        "{msg}"
    );
}

#[test]
fn empty_selection_says_which_series_and_filter() {
    let (e, msg) = load_err(
        Some("t_s,f_n,cond\n0,1,dry\n"),
        "where = { column = \"cond\", equals = \"wet\" }\nlabel = \"wet rail\"",
    );
    assert!(matches!(e, FigureError::EmptySelection { .. }));
    assert!(
        msg.contains("panel 1, series 1 (wet rail)") && msg.contains("`cond` = \"wet\""),
        "{msg}"
    );
    // A header-only file selects nothing either.
    let (e, _) = load_err(Some("t_s,f_n\n"), "");
    assert!(matches!(e, FigureError::EmptySelection { .. }));
    // Nor does a column of gaps; the group is named.
    let (_, msg) = load_err(Some("t_s,f_n,c\n0,,a\n1,2,b\n"), "group_by = \"c\"");
    assert!(msg.contains("group `a`"), "{msg}");
}

#[test]
fn ragged_csv_reports_the_line() {
    let (e, msg) = load_err(Some("t_s,f_n\n0,1\n1\n"), "");
    assert!(matches!(e, FigureError::Csv { .. }));
    assert!(msg.contains("data.csv") && msg.contains("line: 3"), "{msg}");
}

#[test]
fn data_without_a_finite_span_is_rejected() {
    let (e, msg) = load_err(Some("t_s,f_n\n0,-1e308\n1,1e308\n"), "");
    assert!(matches!(e, FigureError::BadRange { .. }), "{msg}");
    assert!(msg.contains("panel 1, y range of the data"), "{msg}");
}

#[test]
fn unwritable_output_is_named() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("data.csv"), "t_s,f_n\n0,1\n1,2\n").unwrap();
    // A regular file where the output folder should be.
    std::fs::write(dir.path().join("blocker"), "").unwrap();
    let text = "output = \"o\"\n[[panel]]\n[[panel.series]]\nfile = \"data.csv\"\nx = \"t_s\"\ny = \"f_n\"\n";
    let spec = FigureSpec::from_toml_str(text).unwrap();
    let e = render_figure(&spec, dir.path(), &dir.path().join("blocker/sub/fig")).unwrap_err();
    assert!(matches!(e, FigureError::CreateDir { .. }), "{e}");
    assert!(e.to_string().contains("blocker"), "{e}");
}
