//! Amplitude against speed on a logarithmic amplitude axis, as in the paper's Figs. 8–16: curves and
//! shaded bands. Rendering is pure: it returns the SVG text; the CLI writes it.

use plotters::coord::combinators::IntoLogRange;
use plotters::prelude::*;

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
    /// Vertical markers (abscissa, label), e.g. critical speeds or alarms.
    pub markers: Vec<(f64, String)>,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
];

/// A tick label: plain decimals with three significant digits between 0.01 and 10⁴, scientific
/// notation outside.
fn tick_label(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || !(1e-2..1e4).contains(&a) {
        return format!("{v:.2e}");
    }
    let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
    format!("{v:.decimals$}")
}

impl AmplitudeChart {
    /// Renders the chart as SVG text, `width` × `height` pixels.
    pub fn to_svg(&self, width: u32, height: u32) -> Result<String, String> {
        let mut svg = String::new();
        self.draw(SVGBackend::with_string(&mut svg, (width, height)))
            .map_err(|e| format!("plot `{}`: {e}", self.title))?;
        Ok(svg)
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
        } else {
            (x0 - 1.0, x0 + 1.0)
        };
        let (y0, y1) = if y0.is_finite() && y0 < y1 {
            (y0, y1)
        } else {
            (1e-3, 1.0)
        };
        // A little headroom on the log axis.
        ((x0, x1), (y0 / 1.3, y1 * 1.3))
    }

    fn draw<DB: DrawingBackend>(
        &self,
        backend: DB,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let root = backend.into_drawing_area();
        root.fill(&WHITE)?;
        let ((x0, x1), (y0, y1)) = self.extent();
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())?;
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .y_labels(12)
            .y_label_formatter(&|v| tick_label(*v))
            .draw()?;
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
                )))?
                .label(band.label.as_str())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 16, y + 5)], color.mix(0.4).filled())
                });
        }
        for (i, curve) in self.curves.iter().enumerate() {
            let color = PALETTE[(i + self.bands.len()) % PALETTE.len()];
            let points: Vec<(f64, f64)> = curve
                .x
                .iter()
                .copied()
                .zip(curve.y.iter().copied())
                .collect();
            let style = color.stroke_width(2);
            let series = if curve.dashed {
                chart.draw_series(DashedLineSeries::new(points, 6, 4, style))?
            } else {
                chart.draw_series(LineSeries::new(points, style))?
            };
            series.label(curve.label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
            });
        }
        for (x, label) in &self.markers {
            let grey = RGBColor(120, 120, 120);
            chart.draw_series(DashedLineSeries::new(
                vec![(*x, y0), (*x, y1)],
                3,
                3,
                grey.stroke_width(1),
            ))?;
            chart.draw_series(std::iter::once(Text::new(
                label.clone(),
                (*x, y1 / 1.2),
                ("sans-serif", 12).into_font().color(&grey),
            )))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
        root.present()
    }
}
