//! The polar plot of a tracked order's vector as an interactive chart (`replay` of a raw recording,
//! `report.html`): each tested block carried to the reference speed along the model's shape, the
//! acceptance region of one measurement there, the blocks from the first vector alert in red — the
//! same geometry as the SVG (`plot::polar`), with every block's time and vector on hover.

use plotly::common::{Fill, Line, Marker, MarkerSymbol, Mode};
use plotly::Scatter;

use super::figure::{self, base_layout, hover, plot_with, Figure, BLACK, BLUE, GREY, RED};
use crate::plot::polar::PolarPlot;
use crate::units;

/// The chart of `p`.
pub fn polar_figure(p: &PolarPlot) -> Figure {
    let (f, unit) = p.quantity.display();
    let layout = base_layout(&p.title)
        .x_axis(figure::linear_axis(&format!("in phase, A·cos φ [{unit}]")))
        .y_axis(figure::linear_axis(&format!("quadrature, A·sin φ [{unit}]")).scale_anchor("x"));
    let mut plot = plot_with(layout);
    let [lo, hi, centre, half] = p.region;
    let mut sector = p.sector();
    sector.push(sector[0]);
    let (x, y): (Vec<f64>, Vec<f64>) = sector.into_iter().unzip();
    plot.add_trace(
        Scatter::new(x, y)
            .name(format!(
                "acceptance region: {:.4}–{:.4} {unit}, {:.2}° ± {:.2}°",
                f * lo,
                f * hi,
                units::to_deg(centre),
                units::to_deg(half)
            ))
            .mode(Mode::Lines)
            .fill(Fill::ToSelf)
            .fill_color(figure::rgba(BLUE, 0.15))
            .line(Line::new().color(figure::rgb(BLUE)).width(1.0))
            .hover_info(plotly::common::HoverInfo::Name),
    );
    let first = p.first_alert();
    let pts = p.points_xy();
    for (after, color, name) in [
        (false, GREY, "blocks, at the reference speed"),
        (true, RED, "blocks from the first vector alert"),
    ] {
        let sel: Vec<&(f64, f64, f64)> = pts.iter().filter(|q| (q.0 >= first) == after).collect();
        if sel.is_empty() {
            continue;
        }
        let text: Vec<String> = sel
            .iter()
            .map(|&&(t, x, y)| {
                format!(
                    "t {t:.2} s<br>A {:.4} {unit}, φ {:.2}°",
                    x.hypot(y),
                    y.atan2(x).to_degrees()
                )
            })
            .collect();
        plot.add_trace(
            Scatter::new(
                sel.iter().map(|q| q.1).collect(),
                sel.iter().map(|q| q.2).collect(),
            )
            .name(name)
            .mode(Mode::Markers)
            .marker(Marker::new().color(figure::rgba(color, 0.75)).size(4))
            .text_array(text)
            .hover_template(hover(&["%{text}"])),
        );
    }
    let r = (lo * hi).sqrt();
    plot.add_trace(
        Scatter::new(vec![f * r * centre.cos()], vec![f * r * centre.sin()])
            .name("the baseline")
            .mode(Mode::Markers)
            .marker(
                Marker::new()
                    .color(figure::rgb(BLACK))
                    .symbol(MarkerSymbol::X)
                    .size(10),
            )
            .hover_template(hover(&["%{x:.4f}, %{y:.4f}"])),
    );
    Figure::new(
        "The vector at the reference speed: its acceptance region and the blocks",
        plot,
        560,
    )
}
