//! Amplitude against speed on a logarithmic amplitude axis, as in the paper's Figs. 8–16: curves and
//! shaded bands. Rendering is pure: it returns the SVG text; the CLI writes it.

use plotters::prelude::*;

use super::axis;
use super::canvas::{self, font, px, stroke};

/// One curve.
#[derive(Debug, Clone)]
pub struct Curve {
    /// Legend label.
    pub label: String,
    /// Abscissae (display units, e.g. r/min).
    pub x: Vec<f64>,
    /// Ordinates (display units, e.g. µm), > 0 for the log axis.
    pub y: Vec<f64>,
    /// Dashed instead of solid.
    pub dashed: bool,
}

/// A shaded band between two curves.
#[derive(Debug, Clone)]
pub struct Band {
    /// Legend label.
    pub label: String,
    /// Abscissae (display units).
    pub x: Vec<f64>,
    /// Lower edge (display units, > 0).
    pub lower: Vec<f64>,
    /// Upper edge (display units, > 0).
    pub upper: Vec<f64>,
}

/// A chart of amplitude against speed.
#[derive(Debug, Clone, Default)]
pub struct AmplitudeChart {
    /// Title above the plot.
    pub title: String,
    /// Label of the abscissa, with its unit.
    pub x_label: String,
    /// Label of the ordinate, with its unit.
    pub y_label: String,
    /// Bands, drawn first.
    pub bands: Vec<Band>,
    /// Curves, drawn over the bands.
    pub curves: Vec<Curve>,
}

/// The chart colours (matplotlib's "tab10", first six).
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
];

impl AmplitudeChart {
    /// Renders the chart as SVG text, `width` × `height` display pixels.
    pub fn to_svg(&self, width: u32, height: u32) -> Result<String, String> {
        canvas::render(width, height, |root| {
            self.draw(root)
                .map_err(|e| format!("plot `{}`: {e}", self.title))
        })
    }

    fn extent(&self) -> ((f64, f64), (f64, f64)) {
        let xs = self
            .curves
            .iter()
            .flat_map(|c| c.x.iter())
            .chain(self.bands.iter().flat_map(|b| b.x.iter()));
        let ys = self
            .curves
            .iter()
            .flat_map(|c| c.y.iter())
            .chain(
                self.bands
                    .iter()
                    .flat_map(|b| b.lower.iter().chain(&b.upper)),
            )
            .filter(|v| **v > 0.0 && v.is_finite());
        let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
        let (y0, y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
        let (x0, x1) = if x0 < x1 {
            (x0, x1)
        } else if x0.is_finite() {
            (x0 - 1.0, x0 + 1.0)
        } else {
            (0.0, 1.0)
        };
        let (y0, y1) = if y0.is_finite() && y0 < y1 {
            (y0, y1)
        } else if y0.is_finite() {
            (y0 / 2.0, y0 * 2.0)
        } else {
            (1e-3, 1.0)
        };
        // Headroom on the log axis: 3 % of the range each side, at least a factor 1.02.
        let pad = (y1 / y0).powf(0.03).max(1.02);
        ((x0, x1), (y0 / pad, y1 * pad))
    }

    fn draw(&self, root: &canvas::Area<'_>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<_>| e.to_string();
        let ((x0, x1), (y0, y1)) = self.extent();
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, font(20))
            .margin(px(12))
            .margin_right(px(24))
            .x_label_area_size(px(44))
            .y_label_area_size(px(70))
            .build_cartesian_2d(axis::linear(x0, x1, 6), axis::log(y0, y1))
            .map_err(e)?;
        let mut mesh = chart.configure_mesh();
        canvas::style_mesh(&mut mesh);
        mesh.x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .draw()
            .map_err(e)?;
        for (i, band) in self.bands.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let outline: Vec<(f64, f64)> = band
                .x
                .iter()
                .zip(&band.upper)
                .map(|(&x, &y)| (x, y))
                .chain(band.x.iter().zip(&band.lower).rev().map(|(&x, &y)| (x, y)))
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    outline,
                    color.mix(0.25).filled(),
                )))
                .map_err(e)?
                .label(band.label.as_str())
                .legend(move |p| canvas::legend_box(p, color.mix(0.4).filled()));
        }
        for (i, curve) in self.curves.iter().enumerate() {
            let color = PALETTE[(i + self.bands.len()) % PALETTE.len()];
            let points: Vec<(f64, f64)> = curve
                .x
                .iter()
                .copied()
                .zip(curve.y.iter().copied())
                .filter(|(x, y)| x.is_finite() && *y > 0.0 && y.is_finite())
                .collect();
            let style = stroke(color, 2);
            let series = if curve.dashed {
                chart
                    .draw_series(DashedLineSeries::new(points, px(6), px(4), style))
                    .map_err(e)?
            } else {
                chart
                    .draw_series(LineSeries::new(points, style))
                    .map_err(e)?
            };
            series
                .label(curve.label.as_str())
                .legend(move |p| canvas::legend_line(p, style));
        }
        let mut legend = chart.configure_series_labels();
        canvas::style_legend(&mut legend, SeriesLabelPosition::UpperLeft);
        legend.draw().map_err(e)
    }
}
