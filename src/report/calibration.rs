//! The figures of a calibration (`calibrate`): data against the prior and calibrated bands over
//! speed, the marginal posteriors against their prior ranges, and the chains.

use plotly::common::{Line, Marker, MarkerSymbol, Mode};
use plotly::layout::{Axis, GridPattern, Layout, LayoutGrid};
use plotly::{Bar, Scatter};
use plotters::style::{Color as _, Palette, Palette99, RGBColor};

use super::figure::{self, band, base_layout, finite_span, hover, plot_with, unit_of, Figure};
use super::figure::{BLACK, BLUE, GREEN, GREY, ORANGE};
use crate::plot::calibration::{Marginal, PredictivePlot, Trace};

/// Bins of a marginal's histogram (as in the SVG).
pub const HISTOGRAM_BINS: usize = 40;

/// Panels a figure of several subplots can hold (plotly.rs names axes up to `xaxis8`).
pub const MAX_PANELS: usize = 8;

/// The data against the bands: prior band orange, calibrated (last) blue, samples grey, bin means
/// black crosses; log amplitude axis.
pub fn predictive_figure(p: &PredictivePlot) -> Figure {
    let layout = base_layout(&p.title)
        .x_axis(figure::linear_axis("shaft speed [r/min]"))
        .y_axis(figure::log_axis("amplitude [µm]"));
    let mut plot = plot_with(layout);
    for (i, b) in p.bands.iter().enumerate() {
        let color = if i + 1 == p.bands.len() { BLUE } else { ORANGE };
        plot.add_trace(band(
            &b.label,
            &b.speed,
            &b.lower,
            &b.upper,
            color,
            0.22,
            true,
            ("r/min", "µm"),
        ));
    }
    let tpl = hover(&["%{x:.0f} r/min", "%{y:.4g} µm"]);
    plot.add_trace(
        Scatter::new(
            p.samples.iter().map(|s| s.0).collect(),
            p.samples.iter().map(|s| s.1).collect(),
        )
        .name("measured samples")
        .mode(Mode::Markers)
        .marker(Marker::new().color(figure::rgba(GREY, 0.5)).size(3))
        .hover_template(tpl.clone()),
    );
    plot.add_trace(
        Scatter::new(
            p.bin_means.iter().map(|s| s.0).collect(),
            p.bin_means.iter().map(|s| s.1).collect(),
        )
        .name("bin means")
        .mode(Mode::Markers)
        .marker(
            Marker::new()
                .symbol(MarkerSymbol::X)
                .color(figure::rgb(BLACK))
                .size(9),
        )
        .hover_template(tpl),
    );
    Figure::new(&p.title, plot, 560)
}

/// The `k`-th (1-based) axis pair of a grid: `x`, `y` for the first, `x2`, `y2`, … after.
fn axis_ids(k: usize) -> (String, String) {
    if k == 1 {
        ("x".into(), "y".into())
    } else {
        (format!("x{k}"), format!("y{k}"))
    }
}

/// `layout` with the axes of panel `k` (1-based, at most [`MAX_PANELS`]) set.
fn with_axes(layout: Layout, k: usize, x: Axis, y: Axis) -> Layout {
    match k {
        1 => layout.x_axis(x).y_axis(y),
        2 => layout.x_axis2(x).y_axis2(y),
        3 => layout.x_axis3(x).y_axis3(y),
        4 => layout.x_axis4(x).y_axis4(y),
        5 => layout.x_axis5(x).y_axis5(y),
        6 => layout.x_axis6(x).y_axis6(y),
        7 => layout.x_axis7(x).y_axis7(y),
        8 => layout.x_axis8(x).y_axis8(y),
        _ => layout,
    }
}

/// The histogram of `draws` over `[lo, hi]`: bin centres and counts.
pub fn histogram(draws: &[f64], (lo, hi): (f64, f64), bins: usize) -> (Vec<f64>, Vec<f64>) {
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0.0; bins];
    for &d in draws.iter().filter(|d| d.is_finite()) {
        let k = (((d - lo) / width).max(0.0) as usize).min(bins - 1);
        counts[k] += 1.0;
    }
    let centres = (0..bins).map(|k| lo + (k as f64 + 0.5) * width).collect();
    (centres, counts)
}

/// The range a marginal's panel shows: its draws and its prior range.
fn marginal_range(m: &Marginal) -> (f64, f64) {
    let (lo, hi) = finite_span(m.draws.iter().copied().chain([m.prior.0, m.prior.1]));
    if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5 * lo.abs().max(1e-9), hi + 0.5 * hi.abs().max(1e-9))
    }
}

/// Histograms of the marginal posteriors ([`HISTOGRAM_BINS`] bins over draws and prior range),
/// one panel each (three to a row, at most [`MAX_PANELS`]), the prior range shaded behind and the
/// true value marked when known. Legend entries belong to the first panel and toggle every panel.
pub fn marginals_figure(title: &str, marginals: &[Marginal]) -> Figure {
    let m = &marginals[..marginals.len().min(MAX_PANELS)];
    let cols = m.len().clamp(1, 3);
    let rows = m.len().div_ceil(cols).max(1);
    let mut layout = base_layout(title).grid(
        LayoutGrid::new()
            .rows(rows)
            .columns(cols)
            .pattern(GridPattern::Independent),
    );
    let mut plot = plot_with(Layout::new());
    for (i, p) in m.iter().enumerate() {
        let k = i + 1;
        let (xa, ya) = axis_ids(k);
        layout = with_axes(
            layout,
            k,
            figure::linear_axis(&p.name),
            figure::linear_axis("draws [-]"),
        );
        let (lo, hi) = marginal_range(p);
        let (x, counts) = histogram(&p.draws, (lo, hi), HISTOGRAM_BINS);
        let top = counts.iter().copied().fold(1.0, f64::max) * 1.15;
        let first = i == 0;
        let unit = unit_of(&p.name);
        plot.add_trace(
            Scatter::new(
                vec![p.prior.0, p.prior.1, p.prior.1, p.prior.0, p.prior.0],
                vec![0.0, 0.0, top, top, 0.0],
            )
            .name("prior range")
            .legend_group("prior range")
            .show_legend(first)
            .mode(Mode::Lines)
            .fill(plotly::common::Fill::ToSelf)
            .fill_color(figure::rgba(ORANGE, 0.15))
            .line(Line::new().color(figure::rgba(ORANGE, 0.6)).width(1.0))
            .x_axis(&xa)
            .y_axis(&ya)
            .hover_template(hover(&[&format!(
                "prior {:.4} – {:.4} {unit}",
                p.prior.0, p.prior.1
            )])),
        );
        plot.add_trace(
            Bar::new(x, counts)
                .name("posterior draws")
                .legend_group("posterior draws")
                .show_legend(first)
                .width((hi - lo) / HISTOGRAM_BINS as f64)
                .marker(Marker::new().color(figure::rgba(BLUE, 0.75)))
                .x_axis(&xa)
                .y_axis(&ya)
                .hover_template(hover(&[&format!("%{{x:.4g}} {unit}"), "%{y} draws"])),
        );
        if let Some(t) = p.truth {
            plot.add_trace(
                Scatter::new(vec![t, t], vec![0.0, top])
                    .name("true value")
                    .legend_group("true value")
                    .show_legend(first)
                    .mode(Mode::Lines)
                    .line(Line::new().color(figure::rgb(GREEN)).width(2.0))
                    .x_axis(&xa)
                    .y_axis(&ya)
                    .hover_template(hover(&[&format!("true %{{x:.4g}} {unit}")])),
            );
        }
    }
    plot.set_layout(layout.bar_gap(0.0));
    Figure::new(title, plot, 300 * rows as u32 + 80)
}

/// Walker `w`'s colour, as in the SVG (plotters' 99-colour palette).
fn walker_colour(w: usize) -> RGBColor {
    let c = Palette99::pick(w).to_rgba();
    RGBColor(c.0, c.1, c.2)
}

/// The chains, one panel per coordinate (stacked, at most [`MAX_PANELS`]), one colour per walker
/// across panels; a walker's legend entry toggles it in every panel.
pub fn traces_figure(title: &str, traces: &[Trace]) -> Figure {
    let t = &traces[..traces.len().min(MAX_PANELS)];
    let rows = t.len().max(1);
    let mut layout = base_layout(title).grid(
        LayoutGrid::new()
            .rows(rows)
            .columns(1)
            .pattern(GridPattern::Independent),
    );
    let mut plot = plot_with(Layout::new());
    for (i, p) in t.iter().enumerate() {
        let k = i + 1;
        let (xa, ya) = axis_ids(k);
        layout = with_axes(
            layout,
            k,
            figure::linear_axis("step after burn-in [-]"),
            figure::linear_axis(&p.name),
        );
        let y_hover = format!("%{{y:.4g}} {}", unit_of(&p.name));
        for (w, walker) in p.walkers.iter().enumerate() {
            let name = format!("walker {}", w + 1);
            plot.add_trace(
                figure::line(
                    &name,
                    (0..walker.len()).map(|s| s as f64).collect(),
                    walker.clone(),
                    walker_colour(w),
                    1.0,
                    false,
                )
                .legend_group(&name)
                .show_legend(i == 0)
                .opacity(0.75)
                .x_axis(&xa)
                .y_axis(&ya)
                .hover_template(hover(&["step %{x}", &y_hover])),
            );
        }
    }
    plot.set_layout(layout);
    Figure::new(title, plot, 190 * rows as u32 + 80)
}
