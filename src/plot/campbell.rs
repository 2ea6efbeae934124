//! The Campbell diagram as SVG: frequency [Hz] over pinion speed [r/min], one line per tracked mode,
//! markers coloured by whirl (forward red, backward blue, mixed grey) and shaped by mode kind
//! (circle lateral, triangle torsional, square axial), excitation-order lines dashed grey, critical
//! speeds circled.

use plotters::prelude::*;

use crate::model::campbell::{Campbell, CriticalSpeed};
use crate::model::modal::{ModeKind, Whirl};
use crate::units;

/// Why the plot could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("plotting failed: {0}")]
pub struct PlotError(String);

fn err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError(e.to_string())
}

fn whirl_colour(w: Whirl) -> RGBColor {
    match w {
        Whirl::Forward => RGBColor(200, 30, 30),
        Whirl::Backward => RGBColor(30, 60, 200),
        Whirl::Mixed => RGBColor(130, 130, 130),
    }
}

/// Renders the diagram to an SVG document.
pub fn campbell_svg(
    c: &Campbell,
    orders: &[f64],
    criticals: &[CriticalSpeed],
) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let rpm: Vec<f64> = c.speeds.iter().map(|&s| units::to_rpm(s)).collect();
        let (x0, x1) = (
            rpm.first().copied().unwrap_or(0.0),
            rpm.last().copied().unwrap_or(1.0),
        );
        let fmax = c
            .curves
            .iter()
            .flat_map(|m| m.frequency.iter())
            .filter(|f| f.is_finite())
            .fold(0.0f64, |a, &f| a.max(units::to_hz(f)))
            * 1.05;
        let fmax = if fmax > 0.0 { fmax } else { 1.0 };
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Campbell diagram (red forward, blue backward, grey mixed whirl; ● lateral, ▲ torsional, ■ axial)",
                ("sans-serif", 18),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1.max(x0 + 1.0), 0.0..fmax)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("pinion speed [r/min]")
            .y_desc("damped natural frequency [Hz]")
            .draw()
            .map_err(err)?;
        for &order in orders {
            // f = order·n/60 [Hz] at n [r/min].
            let f = |n: f64| units::to_hz(order * units::rpm(n));
            let pts: Vec<(f64, f64)> = (0..=200)
                .map(|i| x0 + (x1 - x0) * i as f64 / 200.0)
                .map(|n| (n, f(n)))
                .filter(|p| p.1 <= fmax)
                .collect();
            chart
                .draw_series(DashedLineSeries::new(
                    pts,
                    6,
                    4,
                    RGBColor(90, 90, 90).stroke_width(1),
                ))
                .map_err(err)?
                .label(format!("order {order}"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(90, 90, 90)));
        }
        for curve in &c.curves {
            let pts: Vec<(f64, f64)> = rpm
                .iter()
                .zip(&curve.frequency)
                .filter(|(_, f)| f.is_finite())
                .map(|(&n, &f)| (n, units::to_hz(f)))
                .collect();
            chart
                .draw_series(LineSeries::new(pts, RGBColor(60, 60, 60).stroke_width(1)))
                .map_err(err)?;
            // Markers: colour by whirl, shape by kind (circle lateral, triangle torsional,
            // square axial).
            let points = |kind: ModeKind| {
                rpm.iter()
                    .zip(&curve.frequency)
                    .zip(&curve.whirl)
                    .enumerate()
                    .filter(move |(k, ((_, f), _))| {
                        f.is_finite() && curve.kind(*k).unwrap_or(ModeKind::Lateral) == kind
                    })
                    .map(|(_, ((&n, &f), &w))| ((n, units::to_hz(f)), whirl_colour(w)))
            };
            chart
                .draw_series(points(ModeKind::Lateral).map(|(p, c)| Circle::new(p, 3, c.filled())))
                .map_err(err)?;
            chart
                .draw_series(
                    points(ModeKind::Torsional).map(|(p, c)| TriangleMarker::new(p, 4, c.filled())),
                )
                .map_err(err)?;
            chart
                .draw_series(points(ModeKind::Axial).map(|(p, c)| {
                    EmptyElement::at(p) + Rectangle::new([(-3, -3), (3, 3)], c.filled())
                }))
                .map_err(err)?;
        }
        chart
            .draw_series(
                criticals
                    .iter()
                    .filter(|cs| units::to_hz(cs.frequency) <= fmax)
                    .map(|cs| {
                        Circle::new(
                            (units::to_rpm(cs.speed), units::to_hz(cs.frequency)),
                            7,
                            BLACK.stroke_width(2),
                        )
                    }),
            )
            .map_err(err)?;
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}
