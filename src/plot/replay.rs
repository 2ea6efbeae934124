//! The replay and demo plot: measured amplitude against the predicted band, over time (top panel)
//! and over speed (bottom panel), with the alarm threshold, alarm raise/clear markers and the
//! fault time if known. Rendering is pure: it returns the SVG text.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::axis;
use super::canvas::{self, px, stroke};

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

    /// Renders both panels as SVG text, `width` × `height` display pixels.
    pub fn to_svg(&self, width: u32, height: u32) -> Result<String, String> {
        canvas::render(width, height, |root| {
            self.draw(root)
                .map_err(|e| format!("plot `{}`: {e}", self.title))
        })
    }

    fn banded(&self) -> impl Iterator<Item = &PlotPoint> {
        self.points
            .iter()
            .filter(|p| p.lower.is_finite() && p.upper.is_finite() && p.speed.is_finite())
    }

    /// The amplitude axis both panels share [µm].
    fn amplitude_span(&self) -> (f64, f64) {
        let finite = || {
            self.points
                .iter()
                .flat_map(|p| [p.measured, p.lower, p.upper, p.threshold])
                .filter(|v| v.is_finite())
        };
        let top_value = finite().fold(0.0f64, f64::max).max(1e-6);
        let bottom_value = finite().fold(top_value, f64::min);
        let pad = 0.08 * (top_value - bottom_value).max(0.05 * top_value);
        ((bottom_value - pad).max(0.0), top_value + pad)
    }

    fn draw(&self, root: &canvas::Area<'_>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<_>| e.to_string();
        let root = canvas::titled(root, &self.title, 20)?;
        let (top, bottom) = root.split_vertically(root.dim_in_pixel().1 / 2);
        let (y_min, y_max) = self.amplitude_span();
        let (t0, t1) = span(self.points.iter().map(|p| p.time));
        let (s0, s1) = span(self.points.iter().map(|p| p.speed));
        let banded: Vec<&PlotPoint> = self.banded().collect();

        // Top: against time.
        let mut c = panel(&top, (t0, t1), (y_min, y_max), "time [s]")?;
        let outline: Vec<(f64, f64)> = banded
            .iter()
            .map(|p| (p.time, p.upper))
            .chain(banded.iter().rev().map(|p| (p.time, p.lower)))
            .collect();
        c.draw_series(std::iter::once(Polygon::new(
            outline,
            BLUE.mix(0.2).filled(),
        )))
        .map_err(e)?
        .label("predicted band")
        .legend(|p| canvas::legend_box(p, BLUE.mix(0.3).filled()));
        c.draw_series(LineSeries::new(
            banded
                .iter()
                .filter(|p| p.threshold.is_finite())
                .map(|p| (p.time, p.threshold)),
            stroke(ORANGE, 1),
        ))
        .map_err(e)?
        .label("alarm threshold")
        .legend(|p| canvas::legend_line(p, stroke(ORANGE, 2)));
        self.measured_series(&mut c, |p| p.time)?;
        band_edges(&mut c, &banded, |p| p.time)?;
        let vline = |x: f64, color: RGBColor| {
            PathElement::new(vec![(x, y_min), (x, y_max)], stroke(color, 2))
        };
        c.draw_series(self.raised.iter().map(|&t| vline(t, RED)))
            .map_err(e)?
            .label("alarm raised")
            .legend(|p| canvas::legend_line(p, stroke(RED, 2)));
        c.draw_series(self.cleared.iter().map(|&t| vline(t, GREEN)))
            .map_err(e)?
            .label("alarm cleared")
            .legend(|p| canvas::legend_line(p, stroke(GREEN, 2)));
        if let Some(f) = self.fault {
            c.draw_series(DashedLineSeries::new(
                vec![(f, y_min), (f, y_max)],
                px(5),
                px(4),
                stroke(BLACK, 1),
            ))
            .map_err(e)?
            .label("fault injected")
            .legend(|p| canvas::legend_line(p, stroke(BLACK, 1)));
        }
        let mut legend = c.configure_series_labels();
        canvas::style_legend(&mut legend, SeriesLabelPosition::UpperLeft);
        legend.draw().map_err(e)?;

        // Bottom: against speed; the band as a function of speed (the last surrogate's).
        let mut c = panel(&bottom, (s0, s1), (y_min, y_max), "shaft speed [r/min]")?;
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
        )))
        .map_err(e)?
        .label(format!("predicted band (surrogate {last})"))
        .legend(|p| canvas::legend_box(p, BLUE.mix(0.3).filled()));
        c.draw_series(LineSeries::new(
            by_speed
                .iter()
                .filter(|p| p.threshold.is_finite())
                .map(|p| (p.speed, p.threshold)),
            stroke(ORANGE, 1),
        ))
        .map_err(e)?
        .label("alarm threshold")
        .legend(|p| canvas::legend_line(p, stroke(ORANGE, 2)));
        self.measured_series(&mut c, |p| p.speed)?;
        band_edges(&mut c, &by_speed, |p| p.speed)?;
        let mut legend = c.configure_series_labels();
        canvas::style_legend(&mut legend, SeriesLabelPosition::UpperLeft);
        legend.draw().map_err(e)
    }

    /// Measured points: blue while the alarm is off, red while it is asserted.
    fn measured_series(
        &self,
        c: &mut Panel<'_, '_>,
        x: impl Fn(&PlotPoint) -> f64,
    ) -> Result<(), String> {
        for (asserted, color, label) in
            [(false, BLUE, "measured"), (true, RED, "measured, alarm on")]
        {
            c.draw_series(
                self.points
                    .iter()
                    .filter(|p| {
                        p.asserted == asserted && p.measured.is_finite() && x(p).is_finite()
                    })
                    .map(|p| Circle::new((x(p), p.measured), px(3) / 2, color.mix(0.7).filled())),
            )
            .map_err(|e| e.to_string())?
            .label(label)
            .legend(move |p| canvas::legend_dot(p, color.filled()));
        }
        Ok(())
    }
}

/// The band's edges as lines over the measured points, so that a narrow (calibrated) band stays
/// visible under dense data.
fn band_edges(
    c: &mut Panel<'_, '_>,
    points: &[&PlotPoint],
    x: impl Fn(&PlotPoint) -> f64,
) -> Result<(), String> {
    for edge in [|p: &PlotPoint| p.lower, |p: &PlotPoint| p.upper] {
        c.draw_series(LineSeries::new(
            points.iter().map(|p| (x(p), edge(p))),
            stroke(BLUE, 1),
        ))
        .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// A panel's chart: linear axes with their own ticks.
type Panel<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<axis::Ticked<RangedCoordf64>, axis::Ticked<RangedCoordf64>>,
>;

/// One panel over `x` with the amplitude axis `y` [µm].
fn panel<'a, 'b>(
    area: &'a canvas::Area<'b>,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    x_desc: &str,
) -> Result<Panel<'a, 'b>, String> {
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    let mut c = ChartBuilder::on(area)
        .margin(px(10))
        .margin_right(px(24))
        .x_label_area_size(px(38))
        .y_label_area_size(px(60))
        .build_cartesian_2d(axis::linear(x0, x1, 6), axis::linear(y0, y1, 5))
        .map_err(e)?;
    let mut mesh = c.configure_mesh();
    canvas::style_mesh(&mut mesh);
    mesh.x_desc(x_desc)
        .y_desc("amplitude [µm]")
        .draw()
        .map_err(e)?;
    Ok(c)
}

/// The finite range of `v`, widened when it is a single value.
fn span(v: impl Iterator<Item = f64>) -> (f64, f64) {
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
}
