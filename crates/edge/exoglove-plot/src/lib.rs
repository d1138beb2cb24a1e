//! # exoglove-plot
//!
//! Renders exoglove's figures to SVG and PNG with `plotters`.
//!
//! A [`Figure`] is one or more side-by-side [`Panel`]s of lines, scatter
//! points and shaded x-ranges. [`render_svg`] and [`render_png`] draw it;
//! [`design`] builds the figures of the design analysis (Figs 4-6 sweeps and
//! the Pareto front) and [`evaluate`] the box plots of a calibration Monte
//! Carlo.
//!
//! **Fonts.** PNG text is rasterised from DejaVu Sans, embedded in the binary
//! (`fonts/DejaVuSans.ttf`, Bitstream Vera licence in
//! `fonts/LICENSE-DejaVu.txt`) through plotters' `ab_glyph` feature, so PNGs
//! render the same on a machine with no system fonts. SVG text names the
//! `sans-serif` family and is drawn by the viewer.
//!
//! This is an edge crate: it is the only one that depends on plotters.

pub mod design;
pub mod evaluate;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor;
use std::sync::OnceLock;

/// The embedded font (DejaVu Sans 2.37).
pub const FONT_TTF: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Font family name the figures use; [`FONT_TTF`] is registered under it.
const FAMILY: &str = "sans-serif";

/// An error while drawing or encoding.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The embedded font could not be parsed (a corrupted build).
    #[error("the embedded font DejaVuSans.ttf could not be loaded")]
    Font,
    /// plotters failed while drawing.
    #[error("drawing {figure:?} failed: {message}")]
    Draw {
        /// Figure title.
        figure: String,
        /// plotters' message.
        message: String,
    },
    /// PNG encoding failed.
    #[error("encoding {figure:?} as PNG failed: {message}")]
    Encode {
        /// Figure title.
        figure: String,
        /// The encoder's message.
        message: String,
    },
    /// A figure has nothing to draw or a bad size.
    #[error("figure {figure:?}: {problem}")]
    Invalid {
        /// Figure title.
        figure: String,
        /// What is wrong.
        problem: &'static str,
    },
}

/// Registers [`FONT_TTF`] with plotters once per process.
fn register_font() -> Result<(), PlotError> {
    static OK: OnceLock<bool> = OnceLock::new();
    let ok = *OK.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT_TTF).is_ok()
    });
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

/// A colour from the figure palette (Paul Tol's "bright" scheme, which stays
/// distinguishable for colour-blind readers), by index, cycling.
pub fn palette(i: usize) -> RGBColor {
    const P: [RGBColor; 7] = [
        RGBColor(0x44, 0x77, 0xAA),
        RGBColor(0xEE, 0x66, 0x77),
        RGBColor(0x22, 0x88, 0x33),
        RGBColor(0xAA, 0x33, 0x77),
        RGBColor(0xCC, 0xBB, 0x44),
        RGBColor(0x66, 0xCC, 0xEE),
        RGBColor(0x55, 0x55, 0x55),
    ];
    P[i % P.len()]
}

/// A polyline, possibly with gaps (one `Vec` per connected segment).
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Legend label.
    pub label: String,
    /// Connected segments of `(x, y)` points.
    pub segments: Vec<Vec<(f64, f64)>>,
    /// Palette index.
    pub color: usize,
    /// Stroke width, px.
    pub width: u32,
}

/// Scatter points, optionally each with a short text tag.
#[derive(Debug, Clone, PartialEq)]
pub struct Scatter {
    /// Legend label.
    pub label: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Tags drawn next to the points (empty, or one per point).
    pub tags: Vec<String>,
    /// Palette index.
    pub color: usize,
    /// Marker radius, px.
    pub radius: u32,
}

/// A shaded vertical band over `from..to` on the x axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Legend label (bands with equal labels share one legend entry).
    pub label: String,
    /// Palette index of the tint.
    pub color: usize,
    /// Start, x units.
    pub from: f64,
    /// End, x units (equal to `from` draws a thin band).
    pub to: f64,
}

/// Where a panel's legend sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendAt {
    /// Top right (default).
    #[default]
    UpperRight,
    /// Top left.
    UpperLeft,
    /// Bottom right.
    LowerRight,
    /// Bottom left.
    LowerLeft,
}

/// One chart.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Caption above the chart.
    pub title: String,
    /// x axis label, with unit.
    pub x_label: String,
    /// y axis label, with unit.
    pub y_label: String,
    /// Fixed x range; otherwise fitted to the data.
    pub x_range: Option<(f64, f64)>,
    /// Start the y axis at 0 when all data are positive.
    pub y_from_zero: bool,
    /// Clip the y axis here (data above it leave the chart).
    pub y_max: Option<f64>,
    /// Lines.
    pub lines: Vec<Line>,
    /// Scatter sets.
    pub scatters: Vec<Scatter>,
    /// Shaded bands (drawn under the data).
    pub bands: Vec<Band>,
    /// Legend position.
    pub legend: LegendAt,
}

/// A figure: a title and panels side by side.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title across the top.
    pub title: String,
    /// Panels, left to right.
    pub panels: Vec<Panel>,
    /// Size in pixels (SVG user units).
    pub size: (u32, u32),
    /// Optional line of small text at the bottom.
    pub note: Option<String>,
}

/// Renders `fig` as an SVG document.
pub fn render_svg(fig: &Figure) -> Result<String, PlotError> {
    register_font()?;
    check(fig)?;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, fig.size).into_drawing_area();
        draw(&root, fig, 1).map_err(|message| PlotError::Draw {
            figure: fig.title.clone(),
            message,
        })?;
        root.present().map_err(|e| PlotError::Draw {
            figure: fig.title.clone(),
            message: e.to_string(),
        })?;
    }
    Ok(out)
}

/// Supersampling factor of PNGs: drawn at this multiple of the size, then
/// averaged down, which anti-aliases lines and text (plotters' bitmap
/// backend draws without anti-aliasing).
const SUPERSAMPLE: u32 = 2;

/// Renders `fig` as a PNG image (8-bit RGB, `fig.size` pixels).
pub fn render_png(fig: &Figure) -> Result<Vec<u8>, PlotError> {
    register_font()?;
    check(fig)?;
    let (w, h) = fig.size;
    let s = SUPERSAMPLE;
    let (bw, bh) = (w * s, h * s);
    let mut big = vec![0u8; bw as usize * bh as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut big, (bw, bh)).into_drawing_area();
        draw(&root, fig, s).map_err(|message| PlotError::Draw {
            figure: fig.title.clone(),
            message,
        })?;
        root.present().map_err(|e| PlotError::Draw {
            figure: fig.title.clone(),
            message: e.to_string(),
        })?;
    }
    let rgb = downsample(&big, bw as usize, w as usize, h as usize, s as usize);
    let encode_err = |e: png::EncodingError| PlotError::Encode {
        figure: fig.title.clone(),
        message: e.to_string(),
    };
    let mut png_bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png_bytes, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(encode_err)?;
        writer.write_image_data(&rgb).map_err(encode_err)?;
        writer.finish().map_err(encode_err)?;
    }
    Ok(png_bytes)
}

/// Box-filters an RGB image `s` times larger down to `w x h`.
fn downsample(big: &[u8], big_w: usize, w: usize, h: usize, s: usize) -> Vec<u8> {
    let mut out = vec![0u8; w * h * 3];
    let n = u32::try_from(s * s).unwrap_or(u32::MAX);
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let mut sum = 0u32;
                for dy in 0..s {
                    for dx in 0..s {
                        sum += u32::from(big[((y * s + dy) * big_w + x * s + dx) * 3 + c]);
                    }
                }
                // Rounded mean of bytes is a byte.
                out[(y * w + x) * 3 + c] = u8::try_from((sum + n / 2) / n).unwrap_or(u8::MAX);
            }
        }
    }
    out
}

fn check(fig: &Figure) -> Result<(), PlotError> {
    let invalid = |problem| PlotError::Invalid {
        figure: fig.title.clone(),
        problem,
    };
    if fig.panels.is_empty() {
        return Err(invalid("no panels"));
    }
    if fig.size.0 < 200 || fig.size.1 < 150 || fig.size.0 > 4000 || fig.size.1 > 4000 {
        return Err(invalid("size must be 200x150 to 4000x4000 px"));
    }
    for p in &fig.panels {
        let finite = p
            .lines
            .iter()
            .flat_map(|l| l.segments.iter().flatten())
            .chain(p.scatters.iter().flat_map(|s| s.points.iter()))
            .all(|(x, y)| x.is_finite() && y.is_finite());
        let bands = p
            .bands
            .iter()
            .all(|b| b.from.is_finite() && b.to.is_finite());
        if !(finite && bands && p.y_max.is_none_or(f64::is_finite)) {
            return Err(invalid("a data point is not finite"));
        }
    }
    Ok(())
}

fn ranges(p: &Panel) -> ((f64, f64), (f64, f64)) {
    let pts: Vec<(f64, f64)> = p
        .lines
        .iter()
        .flat_map(|l| l.segments.iter().flatten().copied())
        .chain(p.scatters.iter().flat_map(|s| s.points.iter().copied()))
        .collect();
    let span = |vals: &mut dyn Iterator<Item = f64>| {
        vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
    };
    let (mut x0, mut x1) = span(&mut pts.iter().map(|p| p.0));
    let (mut y0, mut y1) = span(&mut pts.iter().map(|p| p.1));
    if !x0.is_finite() {
        (x0, x1) = (0.0, 1.0);
    }
    if !y0.is_finite() {
        (y0, y1) = (0.0, 1.0);
    }
    if let Some(m) = p.y_max {
        y1 = y1.min(m);
        y0 = y0.min(y1);
    }
    let pad = |lo: f64, hi: f64| {
        let w = if hi > lo { hi - lo } else { lo.abs().max(1.0) };
        (lo - 0.06 * w, hi + 0.06 * w)
    };
    let x = match p.x_range {
        Some(r) => r,
        None => pad(x0, x1),
    };
    let (mut ylo, yhi) = pad(y0, y1);
    if p.y_from_zero && y0 >= 0.0 {
        ylo = 0.0;
    }
    (x, (ylo, yhi))
}

/// Tick text: integers without decimals, others with the shortest of up to
/// four decimals that represents them.
fn tick(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 * v.abs().max(1.0) {
        return format!("{}", v.round());
    }
    for d in 1..=4 {
        let s = format!("{v:.d$}");
        if let Ok(back) = s.parse::<f64>()
            && (back - v).abs() < 1e-9 * v.abs().max(1e-3)
        {
            return s;
        }
    }
    format!("{v:.4}")
}

type DrawResult = Result<(), String>;

fn px(v: u32) -> i32 {
    i32::try_from(v).unwrap_or(i32::MAX)
}

/// Draws `fig` on `root`, whose size is `fig.size` times `s`.
fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure, s: u32) -> DrawResult {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let sf = f64::from(s);
    root.fill(&WHITE).map_err(e)?;
    let (w, h) = fig.size;
    let title_h = (h / 11).clamp(36, 60) * s;
    let note_h = if fig.note.is_some() { 26 * s } else { 0 };
    let (title_area, rest) = root.split_vertically(title_h);
    let (body, note_area) = rest.split_vertically(h * s - title_h - note_h);
    let title_font = (FAMILY, f64::from(title_h) * 0.5).into_font().color(&BLACK);
    title_area
        .draw_text(
            &fig.title,
            &title_font.pos(text_anchor::Pos::new(
                text_anchor::HPos::Center,
                text_anchor::VPos::Center,
            )),
            (px(w * s / 2), px(title_h / 2)),
        )
        .map_err(e)?;
    if let Some(note) = &fig.note {
        note_area
            .draw_text(
                note,
                &(FAMILY, 14.0 * sf)
                    .into_font()
                    .color(&RGBColor(0x44, 0x44, 0x44)),
                (px(12 * s), px(4 * s)),
            )
            .map_err(e)?;
    }
    let n = fig.panels.len();
    let areas = body.split_evenly((1, n));
    for (area, panel) in areas.iter().zip(&fig.panels) {
        draw_panel(area, panel, s)?;
    }
    Ok(())
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel, s: u32) -> DrawResult {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let sf = f64::from(s);
    let ((x0, x1), (y0, y1)) = ranges(p);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FAMILY, 20.0 * sf))
        .margin(12 * s)
        .x_label_area_size(50 * s)
        .y_label_area_size(70 * s)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .axis_desc_style((FAMILY, 17.0 * sf))
        .label_style((FAMILY, 14.0 * sf))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .light_line_style(RGBColor(0xEE, 0xEE, 0xEE))
        .bold_line_style(RGBColor(0xD0, 0xD0, 0xD0))
        .set_all_tick_mark_size(4 * s)
        .draw()
        .map_err(e)?;

    // Bands first, under the data; one legend entry per distinct label.
    let min_w = (x1 - x0) * 0.006;
    let mut labelled: Vec<&str> = Vec::new();
    let (lw, lh) = (px(20 * s), px(6 * s));
    for b in &p.bands {
        let fill = palette(b.color).mix(0.16);
        let (mut lo, mut hi) = (b.from.min(b.to), b.from.max(b.to));
        if hi - lo < min_w {
            let mid = 0.5 * (lo + hi);
            lo = mid - 0.5 * min_w;
            hi = mid + 0.5 * min_w;
        }
        let lo = lo.max(x0);
        let hi = hi.min(x1);
        let series = chart
            .draw_series(std::iter::once(Rectangle::new(
                [(lo, y0), (hi, y1)],
                fill.filled(),
            )))
            .map_err(e)?;
        if !labelled.contains(&b.label.as_str()) {
            labelled.push(&b.label);
            series.label(b.label.clone()).legend(move |(x, y)| {
                Rectangle::new([(x, y - lh), (x + lw, y + lh)], fill.filled())
            });
        }
    }
    for l in &p.lines {
        let color = palette(l.color);
        let lw_px = l.width.max(1) * s;
        let style = color.stroke_width(lw_px);
        let mut first = true;
        for seg in &l.segments {
            // Clip to the y range so that a curve running off the top (k near
            // a singularity) leaves the chart instead of drawing over the title.
            let clipped = clip_segment(seg, y0, y1);
            for part in clipped {
                let series = chart.draw_series(LineSeries::new(part, style)).map_err(e)?;
                if first {
                    first = false;
                    series.label(l.label.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + lw, y)], color.stroke_width(lw_px))
                    });
                }
            }
        }
    }
    for sc in &p.scatters {
        let color = palette(sc.color);
        let r = sc.radius * s;
        let series = chart
            .draw_series(
                sc.points
                    .iter()
                    .filter(|pt| pt.1 <= y1)
                    .map(move |&pt| Circle::new(pt, r, color.mix(0.85).filled())),
            )
            .map_err(e)?;
        let lr = r.max(4 * s);
        series
            .label(sc.label.clone())
            .legend(move |(x, y)| Circle::new((x + lw / 2, y), lr, color.filled()));
        if !sc.tags.is_empty() {
            let font = (FAMILY, 13.0 * sf).into_font().color(&BLACK);
            let off = (px(r + 2 * s), -px(14 * s));
            chart
                .draw_series(sc.points.iter().zip(&sc.tags).map(|(&pt, tag)| {
                    EmptyElement::at(pt) + Text::new(tag.clone(), off, font.clone())
                }))
                .map_err(e)?;
        }
    }
    chart
        .configure_series_labels()
        .label_font((FAMILY, 15.0 * sf))
        .legend_area_size(px(28 * s))
        .margin(px(10 * s))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(0x99, 0x99, 0x99))
        .position(match p.legend {
            LegendAt::UpperRight => SeriesLabelPosition::UpperRight,
            LegendAt::UpperLeft => SeriesLabelPosition::UpperLeft,
            LegendAt::LowerRight => SeriesLabelPosition::LowerRight,
            LegendAt::LowerLeft => SeriesLabelPosition::LowerLeft,
        })
        .draw()
        .map_err(e)?;
    Ok(())
}

/// Splits a polyline into the pieces inside `lo..=hi` in y, interpolating
/// the points where it crosses a limit.
fn clip_segment(seg: &[(f64, f64)], lo: f64, hi: f64) -> Vec<Vec<(f64, f64)>> {
    let inside = |y: f64| y >= lo && y <= hi;
    let cross = |a: (f64, f64), b: (f64, f64), y: f64| {
        let t = (y - a.1) / (b.1 - a.1);
        (a.0 + t * (b.0 - a.0), y)
    };
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for (i, &p) in seg.iter().enumerate() {
        if i > 0 {
            let q = seg[i - 1];
            match (inside(q.1), inside(p.1)) {
                (true, false) => {
                    cur.push(cross(q, p, if p.1 > hi { hi } else { lo }));
                    out.push(std::mem::take(&mut cur));
                }
                (false, true) => cur.push(cross(q, p, if q.1 > hi { hi } else { lo })),
                _ => {}
            }
        }
        if inside(p.1) {
            cur.push(p);
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_drop_needless_decimals() {
        assert_eq!(tick(10.0), "10");
        assert_eq!(tick(0.5), "0.5");
        assert_eq!(tick(0.25), "0.25");
        assert_eq!(tick(-3.0), "-3");
    }

    #[test]
    fn clipping_interpolates_the_exit_point() {
        let parts = clip_segment(&[(0.0, 0.0), (1.0, 2.0), (2.0, 0.0)], 0.0, 1.0);
        assert_eq!(parts.len(), 2);
        assert_eq!(parts[0], vec![(0.0, 0.0), (0.5, 1.0)]);
        assert_eq!(parts[1], vec![(1.5, 1.0), (2.0, 0.0)]);
    }

    #[test]
    fn downsampling_averages_blocks() {
        let big = [0, 0, 0, 255, 255, 255, 255, 255, 255, 0, 0, 0];
        assert_eq!(downsample(&big, 2, 1, 1, 2), vec![128, 128, 128]);
    }
}
