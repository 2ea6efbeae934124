//! The replay and demo plot: measured amplitude against the predicted band, over time (top panel)
//! and over speed (bottom panel), with the alarm threshold, alarm raise/clear markers and the
//! fault time if known. Rendering is pure: it returns the SVG text.

use plotters::prelude::*;

use crate::telemetry::replay::Evaluation;
use crate::units;

/// Points and markers to plot, in display units.
#[derive(Debug, Clone, Default)]
pub struct ReplayPlot {
    pub title: String,
    /// Per measurement: time [s], speed [r/min], measured, lower, upper, threshold [µm], asserted.
    pub points: Vec<PlotPoint>,
    /// Times the alarm was raised [s].
    pub raised: Vec<f64>,
    /// Times the alarm cleared [s].
    pub cleared: Vec<f64>,
    /// When a fault was injected, if known [s].
    pub fault: Option<f64>,
}

/// One measurement with the band it was judged against (display units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotPoint {
    /// [s]
    pub time: f64,
    /// [r/min]
    pub speed: f64,
    /// [µm]
    pub measured: f64,
    /// [µm]
    pub lower: f64,
    /// [µm]
    pub upper: f64,
    /// [µm]
    pub threshold: f64,
    pub asserted: bool,
    /// The surrogate that made the band (the bottom panel draws the last one's band only: a band
    /// over speed is one surrogate's).
    pub surrogate_id: u64,
}

const BLUE: RGBColor = RGBColor(31, 119, 180);
const RED: RGBColor = RGBColor(214, 39, 40);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const ORANGE: RGBColor = RGBColor(255, 127, 14);

impl ReplayPlot {
    /// From the evaluations of a replay (SI) and the alarm times [s].
    pub fn from_evaluations(
        title: &str,
        evals: &[Evaluation],
        raised: &[f64],
        cleared: &[f64],
    ) -> Self {
        ReplayPlot {
            title: title.into(),
            points: evals
                .iter()
                .map(|e| PlotPoint {
                    time: e.time,
                    speed: units::to_rpm(e.speed),
                    measured: units::to_um(e.measured),
                    lower: units::to_um(e.lower),
                    upper: units::to_um(e.upper),
                    threshold: units::to_um(e.threshold),
                    asserted: e.asserted,
                    surrogate_id: e.surrogate_id,
                })
                .collect(),
            raised: raised.to_vec(),
            cleared: cleared.to_vec(),
            fault: None,
        }
    }

    /// Renders both panels as SVG text, `width` × `height` pixels.
    pub fn to_svg(&self, width: u32, height: u32) -> Result<String, String> {
        let mut svg = String::new();
        self.draw(SVGBackend::with_string(&mut svg, (width, height)))
            .map_err(|e| format!("plot `{}`: {e}", self.title))?;
        Ok(svg)
    }

    fn banded(&self) -> impl Iterator<Item = &PlotPoint> {
        self.points
            .iter()
            .filter(|p| p.lower.is_finite() && p.upper.is_finite() && p.speed.is_finite())
    }

    fn draw<DB: DrawingBackend>(
        &self,
        backend: DB,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let root = backend.into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, ("sans-serif", 20))?;
        let (top, bottom) = root.split_vertically(root.dim_in_pixel().1 / 2);
        let finite = || {
            self.points
                .iter()
                .flat_map(|p| [p.measured, p.lower, p.upper, p.threshold])
                .filter(|v| v.is_finite())
        };
        let top_value = finite().fold(0.0f64, f64::max).max(1e-6);
        let bottom_value = finite().fold(top_value, f64::min);
        let pad = 0.08 * (top_value - bottom_value).max(0.05 * top_value);
        let (y_min, y_max) = ((bottom_value - pad).max(0.0), top_value + pad);
        let span = |v: &mut dyn Iterator<Item = f64>| {
            let (a, b) = v
                .filter(|x| x.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(x), b.max(x))
                });
            if a < b {
                (a, b)
            } else if a.is_finite() {
                (a - 1.0, a + 1.0)
            } else {
                (0.0, 1.0)
            }
        };
        let (t0, t1) = span(&mut self.points.iter().map(|p| p.time));
        let (s0, s1) = span(&mut self.points.iter().map(|p| p.speed));

        // Top: against time.
        let mut c = ChartBuilder::on(&top)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, y_min..y_max)?;
        c.configure_mesh()
            .x_desc("time [s]")
            .y_desc("amplitude [µm]")
            .draw()?;
        let banded: Vec<&PlotPoint> = self.banded().collect();
        let outline: Vec<(f64, f64)> = banded
            .iter()
            .map(|p| (p.time, p.upper))
            .chain(banded.iter().rev().map(|p| (p.time, p.lower)))
            .collect();
        c.draw_series(std::iter::once(Polygon::new(
            outline,
            BLUE.mix(0.2).filled(),
        )))?
        .label("predicted band")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], BLUE.mix(0.3).filled()));
        c.draw_series(LineSeries::new(
            banded
                .iter()
                .filter(|p| p.threshold.is_finite())
                .map(|p| (p.time, p.threshold)),
            ORANGE.stroke_width(1),
        ))?
        .label("alarm threshold")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], ORANGE.stroke_width(2)));
        self.measured_series(&mut c, |p| p.time)?;
        let vline = |x: f64, color: RGBColor| {
            PathElement::new(vec![(x, y_min), (x, y_max)], color.stroke_width(2))
        };
        c.draw_series(self.raised.iter().map(|&t| vline(t, RED)))?
            .label("alarm raised")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], RED.stroke_width(2)));
        c.draw_series(self.cleared.iter().map(|&t| vline(t, GREEN)))?
            .label("alarm cleared")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], GREEN.stroke_width(2)));
        if let Some(f) = self.fault {
            c.draw_series(DashedLineSeries::new(
                vec![(f, y_min), (f, y_max)],
                5,
                4,
                BLACK.stroke_width(1),
            ))?
            .label("fault injected")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.stroke_width(1)));
        }
        c.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;

        // Bottom: against speed; the band as a function of speed.
        let mut c = ChartBuilder::on(&bottom)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(s0..s1, y_min..y_max)?;
        c.configure_mesh()
            .x_desc("shaft speed [r/min]")
            .y_desc("amplitude [µm]")
            .draw()?;
        let last = banded.last().map_or(0, |p| p.surrogate_id);
        let mut by_speed: Vec<&PlotPoint> = banded
            .iter()
            .copied()
            .filter(|p| p.surrogate_id == last)
            .collect();
        by_speed.sort_by(|a, b| a.speed.total_cmp(&b.speed));
        let outline: Vec<(f64, f64)> = by_speed
            .iter()
            .map(|p| (p.speed, p.upper))
            .chain(by_speed.iter().rev().map(|p| (p.speed, p.lower)))
            .collect();
        c.draw_series(std::iter::once(Polygon::new(
            outline,
            BLUE.mix(0.2).filled(),
        )))?;
        c.draw_series(LineSeries::new(
            by_speed
                .iter()
                .filter(|p| p.threshold.is_finite())
                .map(|p| (p.speed, p.threshold)),
            ORANGE.stroke_width(1),
        ))?;
        self.measured_series(&mut c, |p| p.speed)?;
        root.present()
    }

    /// Measured points: blue while the alarm is off, red while it is asserted.
    fn measured_series<DB: DrawingBackend>(
        &self,
        c: &mut ChartContext<
            '_,
            DB,
            Cartesian2d<
                plotters::coord::types::RangedCoordf64,
                plotters::coord::types::RangedCoordf64,
            >,
        >,
        x: impl Fn(&PlotPoint) -> f64,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        for (asserted, color, label) in
            [(false, BLUE, "measured"), (true, RED, "measured, alarm on")]
        {
            c.draw_series(
                self.points
                    .iter()
                    .filter(|p| {
                        p.asserted == asserted && p.measured.is_finite() && x(p).is_finite()
                    })
                    .map(|p| Circle::new((x(p), p.measured), 2, color.filled())),
            )?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 8, y), 3, color.filled()));
        }
        Ok(())
    }
}
