//! Rendering: the sample spec produces a well-formed SVG naming every series and a PNG
//! of the requested size that actually shows the traces; outputs are written atomically.
#![allow(clippy::unwrap_used)]

use std::collections::HashSet;
use std::path::Path;

use adhesion_figures::{FigureSpec, PALETTE, load_figure_data, render_spec_file, render_to_memory};

/// Minimal well-formedness check: every `<tag>` is closed in order, no stray `<`.
fn assert_well_formed_xml(text: &str) {
    let mut stack: Vec<String> = Vec::new();
    let mut rest = text;
    while let Some(start) = rest.find('<') {
        let after = &rest[start + 1..];
        let end = after.find('>').expect("unterminated tag");
        let tag = &after[..end];
        rest = &after[end + 1..];
        if tag.starts_with('?') || tag.starts_with('!') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(
                stack.pop().as_deref(),
                Some(name.trim()),
                "mismatched </{name}>"
            );
        } else if !tag.ends_with('/') {
            let name = tag.split_whitespace().next().unwrap_or("");
            stack.push(name.to_string());
        }
    }
    assert!(stack.is_empty(), "unclosed tags: {stack:?}");
}

fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<[u8; 3]>) {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let pixels = buf[..info.buffer_size()]
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width, info.height, pixels)
}

/// Reads width and height straight from the IHDR chunk, as a second, decoder-free check.
fn ihdr_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    (be(16), be(20))
}

#[test]
fn sample_spec_renders_svg_and_png_into_a_temp_dir() {
    let spec_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/sample.toml");
    let dir = tempfile::tempdir().unwrap();
    // A folder that does not exist yet: it must be created.
    let out_dir = dir.path().join("nested/figs");
    let out = render_spec_file(&spec_path, Some(&out_dir)).unwrap();
    assert_eq!(out.svg, out_dir.join("sample.svg"));
    assert_eq!(out.png, out_dir.join("sample.png"));

    let svg = std::fs::read_to_string(&out.svg).unwrap();
    assert!(svg.trim_start().starts_with("<svg"));
    assert!(svg.trim_end().ends_with("</svg>"));
    assert_well_formed_xml(&svg);
    for label in [
        "dry",
        "wet",
        "low",
        "wheelset 1",
        "Sample: creep curves",
        "(c) adhesion condition",
        "very-low",
    ] {
        assert!(svg.contains(label), "SVG lacks `{label}`");
    }

    let png_bytes = std::fs::read(&out.png).unwrap();
    assert_eq!(ihdr_size(&png_bytes), (900, 900));
    let (w, h, pixels) = decode_png(&png_bytes);
    assert_eq!((w, h), (900, 900));
    let colours: HashSet<[u8; 3]> = pixels.iter().copied().collect();
    assert!(colours.len() > 1, "blank image");
    // The three grouped creep curves use the first three palette colours; each must be
    // on the canvas exactly (lines are drawn without blending at full opacity).
    for (r, g, b) in &PALETTE[..3] {
        assert!(
            colours.contains(&[*r, *g, *b]),
            "colour {r},{g},{b} not drawn"
        );
    }
    // Nothing but the two outputs is left in the folder (no temporary files).
    let mut names: Vec<String> = std::fs::read_dir(&out_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["sample.png", "sample.svg"]);
}

#[test]
fn rendering_again_replaces_the_files() {
    let spec_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/sample.toml");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("sample.svg"), "old").unwrap();
    let out = render_spec_file(&spec_path, Some(dir.path())).unwrap();
    assert_ne!(std::fs::read_to_string(out.svg).unwrap(), "old");
}

#[test]
fn requested_size_is_honoured_for_small_and_odd_sizes() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("d.csv"), "t_s,f_n\n0,1e4\n1,-2e4\n2,3e4\n").unwrap();
    for (w, h) in [(64, 64), (333, 211)] {
        let text = format!(
            "output = \"o\"\nwidth_px = {w}\nheight_px = {h}\n[[panel]]\n[[panel.series]]\nfile = \"d.csv\"\nx = \"t_s\"\ny = \"f_n\"\nstyle = \"points\"\n"
        );
        let spec = FigureSpec::from_toml_str(&text).unwrap();
        let data = load_figure_data(&spec, dir.path()).unwrap();
        let fig = render_to_memory(&spec, &data).unwrap();
        assert_eq!(ihdr_size(&fig.png), (w, h));
        assert!(fig.svg.contains(&format!("width=\"{w}\"")));
    }
}
