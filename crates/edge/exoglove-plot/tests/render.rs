//! Rendering: SVG is XML, PNG decodes, and text is really drawn from the
//! embedded font (no system fonts are consulted).

use exoglove_design::{Preset, ThetaGrid, sweep_all};
use exoglove_plot::{Figure, Line, Panel, PlotError, design, render_png, render_svg};

fn decode(png_bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::io::Cursor::new(png_bytes));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn one_line(title: &str) -> Figure {
    Figure {
        title: title.to_owned(),
        panels: vec![Panel {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            lines: vec![Line {
                label: "a".to_owned(),
                segments: vec![vec![(0.0, 0.0), (1.0, 1.0)]],
                color: 0,
                width: 2,
            }],
            ..Panel::default()
        }],
        size: (400, 300),
        note: None,
    }
}

/// Dark pixels in the title strip (top 30 px) of a decoded RGB image.
fn dark_title_pixels(w: u32, rgb: &[u8]) -> usize {
    rgb.chunks(3)
        .take(w as usize * 30)
        .filter(|p| p[0] < 100 && p[1] < 100 && p[2] < 100)
        .count()
}

#[test]
fn png_text_comes_from_the_embedded_font() {
    let (w, h, with) = decode(&render_png(&one_line("Fig 4: effect of l1")).unwrap());
    assert_eq!((w, h), (400, 300));
    let (_, _, without) = decode(&render_png(&one_line("")).unwrap());
    let n = dark_title_pixels(w, &with);
    assert!(n > 100, "title drew only {n} dark pixels");
    assert_eq!(dark_title_pixels(w, &without), 0);
}

#[test]
fn the_preset_figures_render_to_xml_svg_and_decodable_png() {
    for p in Preset::ALL {
        let curves = sweep_all(&p.members(), &ThetaGrid::paper()).unwrap();
        let fig = design::sweep_figure(p.title(), &curves);
        let svg = render_svg(&fig).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        let polylines = doc
            .descendants()
            .filter(|n| n.has_tag_name("polyline"))
            .count();
        // Three curves in each of two panels, plus legend samples.
        assert!(polylines >= 6, "{polylines}");
        let (w, h, rgb) = decode(&render_png(&fig).unwrap());
        assert_eq!((w, h), fig.size);
        // Not a blank page: many non-white pixels.
        let ink = rgb.chunks(3).filter(|p| p.iter().any(|&c| c < 200)).count();
        assert!(ink > 20_000, "{}: {ink}", p.id());
    }
}

#[test]
fn bad_figures_are_errors_not_panics() {
    let mut f = one_line("x");
    f.panels.clear();
    assert!(matches!(render_png(&f), Err(PlotError::Invalid { .. })));
    let mut f = one_line("x");
    f.panels[0].lines[0].segments[0][1].1 = f64::NAN;
    assert!(matches!(render_svg(&f), Err(PlotError::Invalid { .. })));
    let mut f = one_line("x");
    f.size = (10, 10);
    assert!(matches!(render_svg(&f), Err(PlotError::Invalid { .. })));
}
