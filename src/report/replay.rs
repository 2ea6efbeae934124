//! The replay and demo figures (`replay`, `demo`): the measured amplitude against the predicted
//! band over time and over speed, the alarm threshold, the measured points coloured by alarm state,
//! the raise and clear times and the fault time, as the two panels of the SVG.

use plotly::common::{DashType, Line, Marker, Mode};
use plotly::{Plot, Scatter};

use super::figure::{self, band, base_layout, finite_span, hover, plot_with, vertical_lines};
use super::figure::{Figure, BLACK, BLUE, GREEN, ORANGE, RED};
use crate::plot::replay::{PlotPoint, ReplayPlot};
use crate::plot::residual::ResidualPlot;
use plotters::style::RGBColor;

const GREY: RGBColor = RGBColor(120, 120, 120);
const PURPLE: RGBColor = RGBColor(148, 103, 189);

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

/// The early warning's figure: the standardized residuals, S⁺ and −S⁻ against ±h, the alerts.
pub fn residual_figure(r: &ResidualPlot) -> Figure {
    let layout = base_layout(&format!("{} — early warning", r.title))
        .x_axis(figure::linear_axis("time [s]"))
        .y_axis(figure::linear_axis(
            "residual [noise σ], CUSUM statistic [-]",
        ));
    let mut p = plot_with(layout);
    let t: Vec<f64> = r.points.iter().map(|q| q.time).collect();
    p.add_trace(
        Scatter::new(t.clone(), r.points.iter().map(|q| q.residual).collect())
            .name("standardized residual")
            .mode(Mode::Markers)
            .marker(Marker::new().color(figure::rgba(GREY, 0.6)).size(3))
            .hover_template(hover(&["%{x:.2f} s", "%{y:.2f} σ"])),
    );
    let series = [
        ("S⁺ (up)", RED, 1.0, false, 0),
        ("−S⁻ (down)", GREEN, -1.0, false, 1),
        ("threshold h", ORANGE, 1.0, true, 2),
        ("threshold −h", ORANGE, -1.0, true, 2),
    ];
    for (name, color, sign, dashed, k) in series {
        let y = r
            .points
            .iter()
            .map(|q| sign * [q.up, q.down, q.threshold][k])
            .collect();
        p.add_trace(
            figure::line(name, t.clone(), y, color, 1.5, dashed)
                .hover_template(hover(&["%{x:.2f} s", "%{y:.2f}"])),
        );
    }
    let span = r
        .points
        .iter()
        .flat_map(|q| [q.residual, q.up, -q.down, q.threshold, -q.threshold])
        .fold((-1.0f64, 1.0f64), |(a, b), v| (a.min(v), b.max(v)));
    let raised: Vec<f64> = r.alerts.iter().map(|a| a.0).collect();
    let onsets: Vec<f64> = r.alerts.iter().map(|a| a.1).collect();
    for (name, times, dash) in [
        ("alert raised", &raised, DashType::Solid),
        ("its estimated onset", &onsets, DashType::Dot),
    ] {
        let (x, y) = vertical_lines(times, span);
        p.add_trace(
            Scatter::new(x, y)
                .name(name)
                .mode(Mode::Lines)
                .line(Line::new().color(figure::rgb(PURPLE)).width(2.0).dash(dash))
                .hover_template(hover(&["at %{x:.2f} s"])),
        );
    }
    Figure::new(
        "Early warning: residuals and the two-sided CUSUM against its threshold",
        p,
        420,
    )
}
