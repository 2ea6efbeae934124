//! The early warning's chart (`replay`'s `residual.svg` and a figure of its `report.html`): the
//! standardized residual of every measurement against where it should fall (top), and the two
//! CUSUM statistics S⁺ and −S⁻ against their threshold ±h (bottom), with the times alerts were
//! raised and their estimated onsets. Rendering is pure: it returns the SVG text.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::axis;
use super::canvas::{self, px, stroke};

use crate::telemetry::replay::{Detection, Evaluation};

/// One evaluated measurement (dimensionless values).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResidualPoint {
    /// [s]
    pub time: f64,
    /// Standardized residual [-].
    pub residual: f64,
    /// S⁺ [-].
    pub up: f64,
    /// S⁻ [-].
    pub down: f64,
    /// h [-].
    pub threshold: f64,
}

/// The chart's data.
#[derive(Debug, Clone, Default)]
pub struct ResidualPlot {
    pub title: String,
    /// The measurements the detector evaluated (finite statistics only), in time order.
    pub points: Vec<ResidualPoint>,
    /// Alerts: (raised, estimated onset) [s].
    pub alerts: Vec<(f64, f64)>,
    /// When a fault was injected, if known [s].
    pub fault: Option<f64>,
}

type Panel<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<axis::Ticked<RangedCoordf64>, axis::Ticked<RangedCoordf64>>,
>;

const GREY: RGBColor = RGBColor(120, 120, 120);
const RED: RGBColor = RGBColor(214, 39, 40);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const ORANGE: RGBColor = RGBColor(255, 127, 14);
const PURPLE: RGBColor = RGBColor(148, 103, 189);

impl ResidualPlot {
    /// From a replay's evaluations and early warnings.
    pub fn from_replay(title: &str, evals: &[Evaluation], detections: &[Detection]) -> Self {
        ResidualPlot {
            title: title.into(),
            points: evals
                .iter()
                .filter(|e| e.statistic.iter().all(|v| v.is_finite()) && e.residual.is_finite())
                .map(|e| ResidualPoint {
                    time: e.time,
                    residual: e.residual,
                    up: e.statistic[0],
                    down: e.statistic[1],
                    threshold: e.statistic[2],
                })
                .collect(),
            alerts: detections.iter().map(|d| (d.time, d.onset)).collect(),
            fault: None,
        }
    }

    /// The largest statistic or threshold, for the lower panel's axis [-].
    fn statistic_top(&self) -> f64 {
        self.points
            .iter()
            .flat_map(|p| [p.up, p.down, p.threshold])
            .fold(1.0, f64::max)
            * 1.08
    }

    /// Both panels as SVG text, `width` × `height` display pixels.
    pub fn to_svg(&self, width: u32, height: u32) -> Result<String, String> {
        canvas::render(width, height, |root| {
            self.draw(root)
                .map_err(|e| format!("plot `{}`: {e}", self.title))
        })
    }

    fn draw(&self, root: &canvas::Area<'_>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<_>| e.to_string();
        let root = canvas::titled(root, &self.title, 20)?;
        let (top, bottom) = root.split_vertically(root.dim_in_pixel().1 / 2);
        let (t0, t1) = match (self.points.first(), self.points.last()) {
            (Some(a), Some(b)) if b.time > a.time => (a.time, b.time),
            (Some(a), _) => (a.time - 1.0, a.time + 1.0),
            _ => (0.0, 1.0),
        };
        let r_max = self
            .points
            .iter()
            .map(|p| p.residual.abs())
            .fold(4.0, f64::max)
            .min(60.0)
            * 1.05;
        let s_max = self.statistic_top();
        let x = axis::linear(t0, t1, 6);

        let mut c = ChartBuilder::on(&top)
            .margin(px(10))
            .margin_right(px(24))
            .x_label_area_size(px(38))
            .y_label_area_size(px(60))
            .build_cartesian_2d(x.clone(), axis::linear(-r_max, r_max, 5))
            .map_err(e)?;
        let mut m = c.configure_mesh();
        canvas::style_mesh(&mut m);
        m.x_desc("time [s]")
            .y_desc("residual [noise σ]")
            .draw()
            .map_err(e)?;
        c.draw_series(
            self.points
                .iter()
                .map(|p| Circle::new((p.time, p.residual), px(3) / 2, GREY.mix(0.7).filled())),
        )
        .map_err(e)?
        .label("standardized residual")
        .legend(|p| canvas::legend_dot(p, GREY.filled()));
        self.markers(&mut c, (-r_max, r_max))?;
        let mut legend = c.configure_series_labels();
        canvas::style_legend(&mut legend, SeriesLabelPosition::UpperLeft);
        legend.draw().map_err(e)?;

        let mut c = ChartBuilder::on(&bottom)
            .margin(px(10))
            .margin_right(px(24))
            .x_label_area_size(px(38))
            .y_label_area_size(px(60))
            .build_cartesian_2d(x, axis::linear(-s_max, s_max, 5))
            .map_err(e)?;
        let mut m = c.configure_mesh();
        canvas::style_mesh(&mut m);
        m.x_desc("time [s]")
            .y_desc("CUSUM statistic [-]")
            .draw()
            .map_err(e)?;
        c.draw_series(LineSeries::new(
            self.points.iter().map(|p| (p.time, p.up)),
            stroke(RED, 2),
        ))
        .map_err(e)?
        .label("S⁺ (up)")
        .legend(|p| canvas::legend_line(p, stroke(RED, 2)));
        c.draw_series(LineSeries::new(
            self.points.iter().map(|p| (p.time, -p.down)),
            stroke(GREEN, 2),
        ))
        .map_err(e)?
        .label("−S⁻ (down)")
        .legend(|p| canvas::legend_line(p, stroke(GREEN, 2)));
        for sign in [1.0, -1.0] {
            c.draw_series(LineSeries::new(
                self.points.iter().map(|p| (p.time, sign * p.threshold)),
                stroke(ORANGE, 1),
            ))
            .map_err(e)?;
        }
        c.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(e)?
            .label("threshold ±h")
            .legend(|p| canvas::legend_line(p, stroke(ORANGE, 2)));
        self.markers(&mut c, (-s_max, s_max))?;
        let mut legend = c.configure_series_labels();
        canvas::style_legend(&mut legend, SeriesLabelPosition::UpperLeft);
        legend.draw().map_err(e)?;
        Ok(())
    }

    /// The alerts (solid), their onsets (thin) and the fault (dashed grey) as vertical lines.
    fn markers(&self, c: &mut Panel<'_, '_>, (y0, y1): (f64, f64)) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<_>| e.to_string();
        let vline = |x: f64, color: RGBColor, w: u32| {
            PathElement::new(vec![(x, y0), (x, y1)], stroke(color, w))
        };
        if !self.alerts.is_empty() {
            c.draw_series(self.alerts.iter().map(|a| vline(a.0, PURPLE, 2)))
                .map_err(e)?
                .label("alert raised")
                .legend(|p| canvas::legend_line(p, stroke(PURPLE, 2)));
            c.draw_series(self.alerts.iter().map(|a| vline(a.1, PURPLE, 1)))
                .map_err(e)?
                .label("its estimated onset")
                .legend(|p| canvas::legend_line(p, stroke(PURPLE, 1)));
        }
        if let Some(f) = self.fault {
            c.draw_series(DashedLineSeries::new(
                vec![(f, y0), (f, y1)],
                px(6) as u32,
                px(4) as u32,
                stroke(BLACK.mix(0.6), 1),
            ))
            .map_err(e)?
            .label("fault injected")
            .legend(|p| canvas::legend_line(p, stroke(BLACK.mix(0.6), 1)));
        }
        Ok(())
    }
}
