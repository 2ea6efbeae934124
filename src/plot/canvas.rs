//! The drawing surface every chart shares: a supersampled SVG canvas and the theme (fonts, line
//! widths, tick marks, legend box) scaled to it.
//!
//! `plotters` maps data to integer backend pixels, so a curve drawn on a 900 × 560 canvas is a
//! staircase of 1-px steps. Every chart here is drawn on a canvas [`SCALE`] times larger in each
//! direction and the SVG's `width`/`height` are set back to the display size (its `viewBox` keeps
//! the large one): coordinates are then resolved to 1/[`SCALE`] of a display pixel, below what a
//! screen shows even zoomed 4×. Everything with a size — fonts, strokes, markers, margins, dashes,
//! legend glyphs — goes through [`px`] so the picture looks the same as a plain 1× drawing.

use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Backend pixels per display pixel.
pub const SCALE: u32 = 10;

/// A display length [px] in backend pixels.
pub const fn px(v: i32) -> i32 {
    v * SCALE as i32
}

/// A display length [px] in backend pixels, unsigned.
pub const fn upx(v: u32) -> u32 {
    v * SCALE
}

/// The sans-serif font at `size` display pixels.
pub fn font(size: u32) -> TextStyle<'static> {
    ("sans-serif", f64::from(upx(size))).into_font().into()
}

/// `font(size)` in `color`.
pub fn font_in(size: u32, color: &'static RGBColor) -> TextStyle<'static> {
    font(size).color(color)
}

/// `font(size)` anchored at its left edge, vertically centred.
pub fn font_left(size: u32) -> TextStyle<'static> {
    font(size).pos(Pos::new(HPos::Left, VPos::Center))
}

/// `area` with `title` above it (20 px, a little below the top edge).
pub fn titled<'a>(area: &Area<'a>, title: &str, size: u32) -> Result<Area<'a>, String> {
    area.margin(px(6), 0, 0, 0)
        .titled(title, font(size))
        .map_err(|e| e.to_string())
}

/// A stroke `width` display pixels wide.
pub fn stroke<C: Color>(color: C, width: u32) -> ShapeStyle {
    color.stroke_width(upx(width))
}

/// The drawing area a chart draws on; errors as text.
pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Renders a `width` × `height` display-pixel chart: `draw` gets a white, supersampled area.
pub fn render<F>(width: u32, height: u32, draw: F) -> Result<String, String>
where
    F: FnOnce(&Area<'_>) -> Result<(), String>,
{
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (upx(width), upx(height))).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        draw(&root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(display_size(&svg, width, height))
}

/// Sets the root element's `width`/`height` to the display size; the `viewBox` keeps the
/// supersampled canvas.
fn display_size(svg: &str, width: u32, height: u32) -> String {
    let big = format!(r#"width="{}" height="{}""#, upx(width), upx(height));
    svg.replacen(&big, &format!(r#"width="{width}" height="{height}""#), 1)
}

/// The mesh of a chart in the house style: grey grid, black axes, scaled ticks and fonts.
pub fn style_mesh<X, Y, DB>(m: &mut plotters::chart::MeshStyle<'_, '_, X, Y, DB>)
where
    X: Ranged + ValueFormatter<X::ValueType>,
    Y: Ranged + ValueFormatter<Y::ValueType>,
    DB: DrawingBackend,
{
    m.label_style(font(12))
        .axis_desc_style(font(13))
        .bold_line_style(stroke(BLACK.mix(0.15), 1))
        .light_line_style(stroke(BLACK.mix(0.05), 1))
        .axis_style(stroke(BLACK, 1))
        .set_all_tick_mark_size(px(5))
        .x_label_offset(0)
        .y_label_offset(0);
}

/// The legend box in the house style, at `pos`.
pub fn style_legend<'a, 'b, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    l: &mut plotters::chart::SeriesLabelStyle<'a, 'b, DB, CT>,
    pos: SeriesLabelPosition,
) {
    l.background_style(WHITE.mix(0.85))
        .border_style(stroke(BLACK, 1))
        .label_font(font(12))
        .margin(px(10))
        .legend_area_size(px(24))
        .position(pos);
}

/// A legend glyph: a short line at the legend's anchor `(x, y)` [backend px].
pub fn legend_line((x, y): (i32, i32), style: ShapeStyle) -> PathElement<(i32, i32)> {
    PathElement::new(vec![(x, y), (x + px(16), y)], style)
}

/// A legend glyph: a filled box at the legend's anchor.
pub fn legend_box((x, y): (i32, i32), style: ShapeStyle) -> Rectangle<(i32, i32)> {
    Rectangle::new([(x, y - px(5)), (x + px(16), y + px(5))], style)
}

/// A legend glyph: a dot at the legend's anchor.
pub fn legend_dot((x, y): (i32, i32), style: ShapeStyle) -> Circle<(i32, i32), i32> {
    Circle::new((x + px(8), y), px(3), style)
}
