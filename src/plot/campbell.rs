//! The Campbell diagram as SVG: damped natural frequency [Hz] over pinion speed [r/min], one line
//! per tracked mode, each point coloured by its damping ratio ζ (viridis, colour bar on the right,
//! the API 684 amplification-factor line AF = 1/(2ζ) = 2.5 marked on it), shaped by mode kind
//! (circle lateral, triangle torsional, square axial) and filled by whirl (filled forward, open
//! backward, open with a dot mixed); excitation-order lines dashed and labelled nX; critical speeds
//! ringed and labelled with their speed and ζ — what ROSS's Campbell plot shows, in a static file.

use plotters::prelude::*;

use super::axis;
use super::canvas::{self, font, font_in, font_left, px, stroke, upx};
use super::labels;
use crate::model::campbell::{Campbell, CriticalSpeed};
use crate::model::modal::{ModeKind, Whirl};
use crate::units;

/// Why the plot could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("plotting failed: {0}")]
pub struct PlotError(String);

/// Width of the strip right of the plot with the key and the colour bar [display px].
const SIDE_STRIP: u32 = 230;
/// Height of the key in that strip [display px].
const KEY_HEIGHT: u32 = 290;
/// The part of viridis used: its palest yellow is invisible on white.
const VIRIDIS_TOP: f64 = 0.88;
/// Damping ratio at which the API 684 amplification factor 1/(2ζ) is 2.5: below it a mode is
/// "critical" and needs a separation margin [-].
pub const API684_ZETA: f64 = 0.2;
const GREY: RGBColor = RGBColor(90, 90, 90);

/// The colour of damping ratio `zeta` on a scale from 0 to `zeta_max` [-].
pub fn damping_colour(zeta: f64, zeta_max: f64) -> RGBColor {
    let h = (zeta / zeta_max).clamp(0.0, 1.0) * VIRIDIS_TOP;
    ViridisRGB::get_color(h)
}

/// The top of the frequency axis: 5 % above the highest finite mode frequency (1 Hz for an empty
/// diagram) [Hz].
pub fn frequency_axis_top(c: &Campbell) -> f64 {
    let f = c
        .curves
        .iter()
        .flat_map(|m| m.frequency.iter())
        .filter(|f| f.is_finite())
        .fold(0.0f64, |a, &f| a.max(units::to_hz(f)))
        * 1.05;
    if f > 0.0 {
        f
    } else {
        1.0
    }
}

/// The top of the damping colour scale: the largest finite ζ of the diagram, rounded up to a tick
/// (at least 0.05) [-].
pub fn damping_scale_max(c: &Campbell) -> f64 {
    let zmax = c
        .curves
        .iter()
        .flat_map(|m| m.damping_ratio.iter().zip(&m.frequency))
        .filter(|(z, f)| z.is_finite() && f.is_finite())
        .fold(0.0f64, |a, (&z, _)| a.max(z));
    let step = 0.05;
    ((zmax / step).ceil() * step).clamp(step, 1.0)
}

/// A mode point's style: filled for forward whirl, open for backward and mixed (a mixed-whirl point
/// also gets a centre dot, drawn separately), in its damping colour.
fn point_style(whirl: Whirl, color: RGBColor) -> ShapeStyle {
    match whirl {
        Whirl::Forward => color.filled(),
        Whirl::Backward | Whirl::Mixed => color.stroke_width(upx(3) / 2),
    }
}

/// The label of a critical speed: "5709 r/min, ζ 0.031".
pub fn critical_label(cs: &CriticalSpeed) -> String {
    format!(
        "{:.0} r/min, ζ {:.3}",
        units::to_rpm(cs.speed),
        cs.damping_ratio
    )
}

/// The label of an excitation order: "1X", "46X", "0.5X".
pub fn order_label(order: f64) -> String {
    format!("{}X", axis::label(order, &[order]))
}

/// Renders the diagram to an SVG document (1000 × 700 display px).
pub fn campbell_svg(
    c: &Campbell,
    orders: &[f64],
    criticals: &[CriticalSpeed],
) -> Result<String, PlotError> {
    canvas::render(1000, 700, |root| draw(root, c, orders, criticals)).map_err(PlotError)
}

fn draw(
    root: &canvas::Area<'_>,
    c: &Campbell,
    orders: &[f64],
    criticals: &[CriticalSpeed],
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    let root = canvas::titled(root, "Campbell diagram, coloured by damping ratio", 18)?;
    let (w, _) = root.dim_in_pixel();
    let (main, side) = root.split_horizontally(w - upx(SIDE_STRIP));
    let (key, bar) = side.split_vertically(upx(KEY_HEIGHT));
    let rpm: Vec<f64> = c.speeds.iter().map(|&s| units::to_rpm(s)).collect();
    let (x0, x1) = (
        rpm.first().copied().unwrap_or(0.0),
        rpm.last().copied().unwrap_or(1.0),
    );
    let x1 = x1.max(x0 + 1.0);
    let fmax = frequency_axis_top(c);
    let zmax = damping_scale_max(c);
    let mut chart = ChartBuilder::on(&main)
        .margin(px(15))
        .x_label_area_size(px(46))
        .y_label_area_size(px(64))
        .build_cartesian_2d(axis::linear(x0, x1, 6), axis::linear(0.0, fmax, 6))
        .map_err(e)?;
    let mut mesh = chart.configure_mesh();
    canvas::style_mesh(&mut mesh);
    mesh.x_desc("pinion speed [r/min]")
        .y_desc("damped natural frequency [Hz]")
        .draw()
        .map_err(e)?;

    // Excitation orders: f = order·n/60 [Hz] at n [r/min], labelled where they leave the plot.
    for &order in orders {
        let f = |n: f64| units::to_hz(order * units::rpm(n));
        let n_end = if f(x1) > fmax {
            x0 + (x1 - x0) * ((fmax - f(x0)) / (f(x1) - f(x0)))
        } else {
            x1
        };
        let pts: Vec<(f64, f64)> = (0..=400)
            .map(|i| x0 + (n_end - x0) * i as f64 / 400.0)
            .map(|n| (n, f(n)))
            .collect();
        chart
            .draw_series(DashedLineSeries::new(pts, px(6), px(4), stroke(GREY, 1)))
            .map_err(e)?;
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((n_end, f(n_end)))
                    + Text::new(order_label(order), (-px(26), px(4)), font_in(12, &GREY)),
            ))
            .map_err(e)?;
    }

    // Mode curves: a thin line, then a marker per speed.
    for curve in &c.curves {
        let pts: Vec<(f64, f64)> = rpm
            .iter()
            .zip(&curve.frequency)
            .filter(|(_, f)| f.is_finite())
            .map(|(&n, &f)| (n, units::to_hz(f)))
            .collect();
        chart
            .draw_series(LineSeries::new(pts, stroke(RGBColor(170, 170, 170), 1)))
            .map_err(e)?;
        // (speed [r/min], frequency [Hz]) and style of each point of one kind.
        let points = |kind: ModeKind| {
            rpm.iter()
                .zip(&curve.frequency)
                .zip(curve.whirl.iter().zip(&curve.damping_ratio))
                .enumerate()
                .filter(move |(k, ((_, f), _))| {
                    f.is_finite() && curve.kind(*k).unwrap_or(ModeKind::Lateral) == kind
                })
                .map(move |(_, ((&n, &f), (&whirl, &z)))| {
                    (
                        (n, units::to_hz(f)),
                        point_style(whirl, damping_colour(z, zmax)),
                    )
                })
        };
        chart
            .draw_series(points(ModeKind::Lateral).map(|(p, s)| Circle::new(p, px(4), s)))
            .map_err(e)?;
        chart
            .draw_series(points(ModeKind::Torsional).map(|(p, s)| TriangleMarker::new(p, px(5), s)))
            .map_err(e)?;
        chart
            .draw_series(points(ModeKind::Axial).map(|(p, s)| {
                EmptyElement::at(p) + Rectangle::new([(-px(4), -px(4)), (px(4), px(4))], s)
            }))
            .map_err(e)?;
        chart
            .draw_series(
                rpm.iter()
                    .zip(&curve.frequency)
                    .zip(curve.whirl.iter().zip(&curve.damping_ratio))
                    .filter(|((_, f), (w, _))| f.is_finite() && **w == Whirl::Mixed)
                    .map(|((&n, &f), (_, &z))| {
                        Circle::new(
                            (n, units::to_hz(f)),
                            px(1),
                            damping_colour(z, zmax).filled(),
                        )
                    }),
            )
            .map_err(e)?;
    }

    // Crossings: critical speeds (ζ ≤ 0.2) ringed black and labelled, lightest damping first so
    // that its label gets the best place; heavily damped crossings ringed grey, unlabelled.
    let inside: Vec<&CriticalSpeed> = criticals
        .iter()
        .filter(|cs| units::to_hz(cs.frequency) <= fmax)
        .collect();
    let at = |cs: &CriticalSpeed| (units::to_rpm(cs.speed), units::to_hz(cs.frequency));
    chart
        .draw_series(
            inside
                .iter()
                .filter(|cs| !is_critical(cs))
                .map(|cs| Circle::new(at(cs), px(7), stroke(GREY.mix(0.7), 1))),
        )
        .map_err(e)?;
    let mut labelled: Vec<&CriticalSpeed> = inside
        .iter()
        .copied()
        .filter(|cs| is_critical(cs))
        .collect();
    labelled.sort_by(|a, b| a.damping_ratio.total_cmp(&b.damping_ratio));
    let texts: Vec<String> = labelled.iter().map(|cs| critical_label(cs)).collect();
    let anchors: Vec<(i32, i32)> = labelled
        .iter()
        .map(|cs| chart.backend_coord(&at(cs)))
        .collect();
    // Width of 11 px sans-serif: about 0.58 em per character [display px].
    let sizes: Vec<(i32, i32)> = texts
        .iter()
        .map(|t| {
            (
                px((t.chars().count() as f64 * 0.58 * 11.0).ceil() as i32),
                px(13),
            )
        })
        .collect();
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let bounds = (xr.start, yr.start, xr.end - xr.start, yr.end - yr.start);
    let offsets = labels::place(&anchors, &sizes, px(6), px(8), bounds);
    chart
        .draw_series(labelled.iter().zip(texts).zip(offsets).map(|((cs, t), o)| {
            EmptyElement::at(at(cs))
                + Circle::new((0, 0), px(8), stroke(BLACK, 2))
                + Text::new(t, o, font(11))
        }))
        .map_err(e)?;

    draw_key(&key, orders)?;
    colour_bar(&bar, zmax)
}

/// A crossing that is a critical speed in the sense of API 684: amplification factor 1/(2ζ) of
/// at least 2.5.
pub fn is_critical(cs: &CriticalSpeed) -> bool {
    cs.damping_ratio <= API684_ZETA
}

/// The key: order lines, crossings, mode kinds and whirl directions, each with its glyph.
fn draw_key(area: &canvas::Area<'_>, orders: &[f64]) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    let mut k = ChartBuilder::on(area)
        .margin_top(px(15))
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)
        .map_err(e)?;
    let none = || std::iter::empty::<Circle<(f64, f64), i32>>();
    for &order in orders {
        k.draw_series(none())
            .map_err(e)?
            .label(format!("excitation {} (order {order})", order_label(order)))
            .legend(|p| canvas::legend_line(p, stroke(GREY, 1)));
    }
    k.draw_series(none())
        .map_err(e)?
        .label("critical speed (r/min, ζ)")
        .legend(|(x, y)| Circle::new((x + px(8), y), px(6), stroke(BLACK, 2)));
    k.draw_series(none())
        .map_err(e)?
        .label("crossing, ζ > 0.2 (AF < 2.5)")
        .legend(|(x, y)| Circle::new((x + px(8), y), px(6), stroke(GREY.mix(0.7), 1)));
    let open = || GREY.stroke_width(upx(3) / 2);
    k.draw_series(none())
        .map_err(e)?
        .label("lateral mode")
        .legend(|(x, y)| Circle::new((x + px(8), y), px(4), GREY.filled()));
    k.draw_series(none())
        .map_err(e)?
        .label("torsional mode")
        .legend(|(x, y)| TriangleMarker::new((x + px(8), y), px(5), GREY.filled()));
    k.draw_series(none())
        .map_err(e)?
        .label("axial mode")
        .legend(|(x, y)| {
            Rectangle::new(
                [(x + px(4), y - px(4)), (x + px(12), y + px(4))],
                GREY.filled(),
            )
        });
    k.draw_series(none())
        .map_err(e)?
        .label("forward whirl")
        .legend(|(x, y)| Circle::new((x + px(8), y), px(4), GREY.filled()));
    k.draw_series(none())
        .map_err(e)?
        .label("backward whirl")
        .legend(move |(x, y)| Circle::new((x + px(8), y), px(4), open()));
    k.draw_series(none())
        .map_err(e)?
        .label("mixed whirl")
        .legend(move |(x, y)| {
            EmptyElement::at((x + px(8), y))
                + Circle::new((0, 0), px(4), open())
                + Circle::new((0, 0), px(1), GREY.filled())
        });
    let mut legend = k.configure_series_labels();
    canvas::style_legend(&mut legend, SeriesLabelPosition::UpperLeft);
    legend.draw().map_err(e)
}

/// The damping colour bar: ζ from 0 to `zmax`, ticks, and the API 684 line.
fn colour_bar(area: &canvas::Area<'_>, zmax: f64) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    let mut c = ChartBuilder::on(area)
        .margin_top(px(20))
        .margin_bottom(px(61))
        .margin_left(px(20))
        .margin_right(px(130))
        .y_label_area_size(px(62))
        .build_cartesian_2d(0.0..1.0, axis::linear(0.0, zmax, 4))
        .map_err(e)?;
    let mut mesh = c.configure_mesh();
    canvas::style_mesh(&mut mesh);
    mesh.disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .y_desc("damping ratio ζ [-]")
        .draw()
        .map_err(e)?;
    // Each step reaches half a step into the next, so that no seam shows between them.
    let n = 100;
    c.draw_series((0..n).map(|i| {
        let (a, b) = (
            zmax * i as f64 / n as f64,
            zmax * (i as f64 + 1.5) / n as f64,
        );
        let mid = zmax * (i as f64 + 0.5) / n as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b.min(zmax))],
            damping_colour(mid, zmax).filled(),
        )
    }))
    .map_err(e)?;
    if API684_ZETA < zmax {
        c.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, API684_ZETA), (1.0, API684_ZETA)],
            stroke(WHITE, 2),
        )))
        .map_err(e)?;
        c.draw_series(std::iter::once(
            EmptyElement::at((1.0, API684_ZETA))
                + Text::new("AF 2.5", (px(6), 0), font_left(11))
                + Text::new("(API 684)", (px(6), px(13)), font_left(10)),
        ))
        .map_err(e)?;
    }
    Ok(())
}
