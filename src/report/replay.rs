//! The replay and demo figures (`replay`, `demo`): the measured amplitude against the predicted
//! band over time and over speed, the alarm threshold, the measured points coloured by alarm state,
//! the raise and clear times and the fault time, as the two panels of the SVG.

use plotly::common::{DashType, Line, Marker, Mode};
use plotly::{Plot, Scatter};

use super::figure::{self, band, base_layout, finite_span, hover, plot_with, vertical_lines};
use super::figure::{Figure, BLACK, BLUE, GREEN, ORANGE, RED};
use crate::plot::replay::{PlotPoint, ReplayPlot};

/// The hover text of one measurement: time, speed, measurement, band and threshold.
fn point_text(p: &PlotPoint) -> String {
    format!(
        "t {:.2} s, {:.0} r/min<br>measured {:.4} µm<br>band {:.4}–{:.4} µm<br>threshold {:.4} µm<br>surrogate {}",
        p.time, p.speed, p.measured, p.lower, p.upper, p.threshold, p.surrogate_id
    )
}

/// Adds the measured points over `x` to `plot`: blue while the alarm is off, red while it is
/// asserted.
fn add_measured(plot: &mut Plot, r: &ReplayPlot, x: impl Fn(&PlotPoint) -> f64) {
    for (asserted, color, name) in [(false, BLUE, "measured"), (true, RED, "measured, alarm on")] {
        let pts: Vec<&PlotPoint> = r
            .points
            .iter()
            .filter(|p| p.asserted == asserted && p.measured.is_finite() && x(p).is_finite())
            .collect();
        plot.add_trace(
            Scatter::new(
                pts.iter().map(|p| x(p)).collect(),
                pts.iter().map(|p| p.measured).collect(),
            )
            .name(name)
            .mode(Mode::Markers)
            .marker(Marker::new().color(figure::rgb(color)).size(4))
            .hover_text_array(pts.iter().map(|p| point_text(p)).collect())
            .hover_template("%{hovertext}<extra>%{fullData.name}</extra>"),
        );
    }
}

/// The amplitude range of every finite value, a little padded [µm].
fn amplitude_span(r: &ReplayPlot) -> (f64, f64) {
    let (lo, hi) = finite_span(
        r.points
            .iter()
            .flat_map(|p| [p.measured, p.lower, p.upper, p.threshold]),
    );
    let pad = 0.05 * (hi - lo).max(0.05 * hi.abs()).max(1e-9);
    ((lo - pad).max(0.0), hi + pad)
}

/// The top panel: against time [s].
pub fn time_figure(r: &ReplayPlot) -> Figure {
    let layout = base_layout(&format!("{} — against time", r.title))
        .x_axis(figure::linear_axis("time [s]"))
        .y_axis(figure::linear_axis("amplitude [µm]"));
    let mut p = plot_with(layout);
    let banded: Vec<&PlotPoint> = r
        .points
        .iter()
        .filter(|p| p.lower.is_finite() && p.upper.is_finite() && p.time.is_finite())
        .collect();
    let t: Vec<f64> = banded.iter().map(|p| p.time).collect();
    let lo: Vec<f64> = banded.iter().map(|p| p.lower).collect();
    let up: Vec<f64> = banded.iter().map(|p| p.upper).collect();
    p.add_trace(band(
        "predicted band",
        &t,
        &lo,
        &up,
        BLUE,
        0.2,
        false,
        ("s", "µm"),
    ));
    p.add_trace(threshold(&banded, |p| p.time, "%{x:.2f} s"));
    add_measured(&mut p, r, |p| p.time);
    let span = amplitude_span(r);
    let events = [
        ("alarm raised", &r.raised, RED, DashType::Solid),
        ("alarm cleared", &r.cleared, GREEN, DashType::Solid),
    ];
    for (name, times, color, dash) in events {
        let (x, y) = vertical_lines(times, span);
        p.add_trace(
            Scatter::new(x, y)
                .name(name)
                .mode(Mode::Lines)
                .line(Line::new().color(figure::rgb(color)).width(2.0).dash(dash))
                .hover_template(hover(&["at %{x:.2f} s"])),
        );
    }
    if let Some(f) = r.fault {
        let (x, y) = vertical_lines(&[f], span);
        p.add_trace(
            Scatter::new(x, y)
                .name("fault injected")
                .mode(Mode::Lines)
                .line(
                    Line::new()
                        .color(figure::rgb(BLACK))
                        .width(1.5)
                        .dash(DashType::Dash),
                )
                .hover_template(hover(&["at %{x:.2f} s"])),
        );
    }
    Figure::new("Measured amplitude and predicted band over time", p, 480)
}

/// The bottom panel: against speed [r/min], the band of the last surrogate only (a band over speed
/// is one surrogate's).
pub fn speed_figure(r: &ReplayPlot) -> Figure {
    let layout = base_layout(&format!("{} — against speed", r.title))
        .x_axis(figure::linear_axis("shaft speed [r/min]"))
        .y_axis(figure::linear_axis("amplitude [µm]"));
    let mut p = plot_with(layout);
    let banded = r
        .points
        .iter()
        .filter(|p| p.lower.is_finite() && p.upper.is_finite() && p.speed.is_finite());
    let last = banded.clone().next_back().map_or(0, |p| p.surrogate_id);
    let mut by_speed: Vec<&PlotPoint> = banded.filter(|p| p.surrogate_id == last).collect();
    by_speed.sort_by(|a, b| a.speed.total_cmp(&b.speed));
    let s: Vec<f64> = by_speed.iter().map(|p| p.speed).collect();
    let lo: Vec<f64> = by_speed.iter().map(|p| p.lower).collect();
    let up: Vec<f64> = by_speed.iter().map(|p| p.upper).collect();
    p.add_trace(band(
        &format!("predicted band (surrogate {last})"),
        &s,
        &lo,
        &up,
        BLUE,
        0.2,
        false,
        ("r/min", "µm"),
    ));
    p.add_trace(threshold(&by_speed, |p| p.speed, "%{x:.0f} r/min"));
    add_measured(&mut p, r, |p| p.speed);
    Figure::new("Measured amplitude and predicted band over speed", p, 480)
}

/// The alarm threshold over `x` of the banded points.
fn threshold(
    pts: &[&PlotPoint],
    x: impl Fn(&PlotPoint) -> f64,
    x_hover: &str,
) -> Box<Scatter<f64, f64>> {
    let pts: Vec<&&PlotPoint> = pts.iter().filter(|p| p.threshold.is_finite()).collect();
    figure::line(
        "alarm threshold",
        pts.iter().map(|p| x(p)).collect(),
        pts.iter().map(|p| p.threshold).collect(),
        ORANGE,
        1.5,
        false,
    )
    .hover_template(hover(&[x_hover, "%{y:.4g} µm"]))
}

/// Both panels of the SVG, time first.
pub fn replay_figures(r: &ReplayPlot) -> Vec<Figure> {
    vec![time_figure(r), speed_figure(r)]
}
