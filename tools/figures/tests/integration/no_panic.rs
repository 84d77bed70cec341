//! No input makes the tool panic: random cells (extreme, tiny, equal, non-numeric,
//! empty) either render or give an error, and never reach plotters' panic guard.
#![allow(clippy::unwrap_used)]

use adhesion_figures::{FigureError, FigureSpec, load_figure_data, render_to_memory};
use proptest::prelude::*;

fn cell() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| v.to_string()),
        (-1e6_f64..1e6).prop_map(|v| v.to_string()),
        Just(String::new()),
        Just("nan".to_string()),
        Just("-inf".to_string()),
        Just("1e-310".to_string()),
        Just("1.7976931348623157e308".to_string()),
        Just("1.0000000000000002".to_string()),
        Just("1".to_string()),
    ]
}

proptest! {
    // 48 cases of tiny images keep this around a second in debug builds; the seed is
    // fixed so every run draws the same cases (non-numeric cells are tested elsewhere).
    #![proptest_config(ProptestConfig {
        cases: 48,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20_260_913),
        ..ProptestConfig::default()
    })]
    #[test]
    fn random_cells_never_panic(
        rows in prop::collection::vec((cell(), cell()), 0..12),
        style in prop_oneof![Just("line"), Just("step"), Just("points")],
        w in 64_u32..160,
        h in 64_u32..160,
    ) {
        let dir = tempfile::tempdir().unwrap();
        let mut csv = String::from("x,y\n");
        for (x, y) in &rows {
            csv.push_str(&format!("{x},{y}\n"));
        }
        std::fs::write(dir.path().join("d.csv"), csv).unwrap();
        let text = format!(
            "output = \"o\"\nwidth_px = {w}\nheight_px = {h}\ntitle = \"t\"\n[[panel]]\nx_label = \"x\"\ny_label = \"y\"\n[[panel.series]]\nfile = \"d.csv\"\nx = \"x\"\ny = \"y\"\nstyle = \"{style}\"\n"
        );
        let spec = FigureSpec::from_toml_str(&text).unwrap();
        // Loading may refuse the data (no finite point, no finite span); rendering what
        // loads may not panic.
        if let Ok(data) = load_figure_data(&spec, dir.path()) {
            let result = render_to_memory(&spec, &data);
            prop_assert!(
                !matches!(result, Err(FigureError::DrawPanicked { .. })),
                "plotters panicked: {result:?}"
            );
        }
    }
}
