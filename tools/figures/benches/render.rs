//! Speed of the figure tool: CSV loading and drawing (SVG + PNG in memory).
//!
//! Run: `cargo bench -p adhesion-figures --bench render -- --warm-up-time 1 --measurement-time 2`

use std::hint::black_box;

use adhesion_figures::{FigureSpec, load_figure_data, render_to_memory};
use criterion::{Criterion, criterion_group, criterion_main};

/// A 100 s simulation at 100 Hz with four wheelsets in long format: 40 000 rows.
fn write_csv(dir: &std::path::Path) {
    let mut csv = String::from("time_s,force_lat_n,wheelset,adhesion\n");
    for ws in 1..=4 {
        for i in 0..10_000 {
            let t = f64::from(i) * 0.01;
            let f = 1.2e4 * (0.8 * t + f64::from(ws)).sin();
            let a = if t < 50.0 { "dry" } else { "low" };
            csv.push_str(&format!("{t:.2},{f:.3},{ws},{a}\n"));
        }
    }
    std::fs::write(dir.join("sim.csv"), csv).expect("write bench CSV");
}

const SPEC: &str = r#"
title = "Benchmark: 4 x 10 000 points"
output = "bench"
[[panel]]
x_label = "time [s]"
y_label = "force [kN]"
[[panel.series]]
file = "sim.csv"
x = "time_s"
y = "force_lat_n"
y_scale = 1e-3
group_by = "wheelset"
[[panel]]
x_label = "time [s]"
y_label = "condition"
[[panel.series]]
file = "sim.csv"
x = "time_s"
y = "adhesion"
categories = ["very-low", "low", "wet", "dry"]
style = "step"
where = { column = "wheelset", equals = 1 }
"#;

fn benches(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temp dir");
    write_csv(dir.path());
    let spec = FigureSpec::from_toml_str(SPEC).expect("bench spec");
    c.bench_function("load_40k_rows", |b| {
        b.iter(|| load_figure_data(black_box(&spec), dir.path()).expect("load"));
    });
    let data = load_figure_data(&spec, dir.path()).expect("load");
    c.bench_function("render_svg_png_50k_points_1000x700", |b| {
        b.iter(|| render_to_memory(black_box(&spec), black_box(&data)).expect("render"));
    });
}

criterion_group! {
    name = render;
    // 20 samples of ~40 ms fit the 2 s measurement window.
    config = Criterion::default().sample_size(20);
    targets = benches
}
criterion_main!(render);
