//! Plots of a calibration: the data against the calibrated and the prior band over speed, the
//! marginal posteriors against their priors, and the chains. Display units (r/min, µm).

use plotters::prelude::*;

use super::axis;
use super::canvas::{self, font, px, stroke};

/// A band over speed in display units.
#[derive(Debug, Clone, Default)]
pub struct SpeedBand {
    pub label: String,
    /// [r/min]
    pub speed: Vec<f64>,
    /// [µm]
    pub lower: Vec<f64>,
    /// [µm]
    pub upper: Vec<f64>,
}

/// Data against bands.
#[derive(Debug, Clone, Default)]
pub struct PredictivePlot {
    pub title: String,
    /// Prior band, then calibrated band (drawn in that order).
    pub bands: Vec<SpeedBand>,
    /// Measured samples (speed [r/min], amplitude [µm]).
    pub samples: Vec<(f64, f64)>,
    /// Bin means of the data (speed [r/min], amplitude [µm]).
    pub bin_means: Vec<(f64, f64)>,
}

/// One marginal: posterior draws and the prior range.
#[derive(Debug, Clone)]
pub struct Marginal {
    /// The panel's abscissa: the unknown's name with its unit.
    pub name: String,
    pub draws: Vec<f64>,
    pub prior: (f64, f64),
    /// A true value to mark, if known (simulated plants).
    pub truth: Option<f64>,
}

/// One chain panel: a coordinate of several walkers over the kept steps.
#[derive(Debug, Clone)]
pub struct Trace {
    /// The panel's ordinate: the coordinate's name with its unit.
    pub name: String,
    pub walkers: Vec<Vec<f64>>,
}

const BLUE: RGBColor = RGBColor(31, 119, 180);
const ORANGE: RGBColor = RGBColor(255, 127, 14);
const GREY: RGBColor = RGBColor(90, 90, 90);
const GREEN: RGBColor = RGBColor(44, 160, 44);

fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo.is_finite() && hi > lo {
        (lo, hi)
    } else if lo.is_finite() {
        (lo - 0.5 * lo.abs().max(1e-9), hi + 0.5 * hi.abs().max(1e-9))
    } else {
        (0.0, 1.0)
    }
}

fn e<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

impl PredictivePlot {
    /// The plot as SVG text, `w` × `h` display pixels.
    pub fn to_svg(&self, w: u32, h: u32) -> Result<String, String> {
        let (x0, x1) = span(
            self.samples
                .iter()
                .map(|p| p.0)
                .chain(self.bands.iter().flat_map(|b| b.speed.iter().copied())),
        );
        let (y0, y1) = span(
            self.samples
                .iter()
                .map(|p| p.1)
                .chain(
                    self.bands
                        .iter()
                        .flat_map(|b| b.lower.iter().chain(&b.upper).copied()),
                )
                .filter(|v| *v > 0.0),
        );
        let (y0, y1) = (y0.max(1e-12) / 1.1, y1 * 1.1);
        canvas::render(w, h, |root| {
            let mut c = ChartBuilder::on(root)
                .caption(&self.title, font(20))
                .margin(px(12))
                .x_label_area_size(px(44))
                .y_label_area_size(px(70))
                .build_cartesian_2d(axis::linear(x0, x1, 6), axis::log(y0, y1))
                .map_err(e)?;
            let mut mesh = c.configure_mesh();
            canvas::style_mesh(&mut mesh);
            mesh.x_desc("shaft speed [r/min]")
                .y_desc("amplitude [µm]")
                .draw()
                .map_err(e)?;
            for (i, b) in self.bands.iter().enumerate() {
                let color = if i + 1 == self.bands.len() {
                    BLUE
                } else {
                    ORANGE
                };
                let outline: Vec<(f64, f64)> = b
                    .speed
                    .iter()
                    .zip(&b.upper)
                    .map(|(&x, &y)| (x, y))
                    .chain(b.speed.iter().zip(&b.lower).rev().map(|(&x, &y)| (x, y)))
                    .collect();
                c.draw_series(std::iter::once(Polygon::new(
                    outline,
                    color.mix(0.22).filled(),
                )))
                .map_err(e)?
                .label(b.label.as_str())
                .legend(move |p| canvas::legend_box(p, color.mix(0.4).filled()));
            }
            c.draw_series(
                self.samples
                    .iter()
                    .map(|&(x, y)| Circle::new((x, y), px(1), GREY.mix(0.5).filled())),
            )
            .map_err(e)?
            .label("measured samples")
            .legend(|p| canvas::legend_dot(p, GREY.filled()));
            c.draw_series(
                self.bin_means
                    .iter()
                    .map(|&(x, y)| Cross::new((x, y), px(4), stroke(BLACK, 2))),
            )
            .map_err(e)?
            .label("bin means")
            .legend(|(x, y)| Cross::new((x + px(8), y), px(4), stroke(BLACK, 2)));
            let mut legend = c.configure_series_labels();
            canvas::style_legend(&mut legend, SeriesLabelPosition::UpperLeft);
            legend.draw().map_err(e)
        })
    }
}

/// Histograms of the marginal posteriors, one panel each, the prior range shaded behind; the first
/// panel carries the legend.
pub fn marginals_svg(title: &str, m: &[Marginal], w: u32, h: u32) -> Result<String, String> {
    canvas::render(w, h, |root| {
        let root = canvas::titled(root, title, 20)?;
        let panels = root.split_evenly((m.len().div_ceil(3), 3.min(m.len())));
        for (i, (p, area)) in m.iter().zip(panels).enumerate() {
            let (lo, hi) = span(p.draws.iter().copied().chain([p.prior.0, p.prior.1]));
            let bins = 40;
            let width = (hi - lo) / bins as f64;
            let mut counts = vec![0usize; bins];
            for &d in &p.draws {
                let k = (((d - lo) / width) as usize).min(bins - 1);
                counts[k] += 1;
            }
            let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.25;
            let mut c = ChartBuilder::on(&area)
                .margin(px(8))
                .x_label_area_size(px(40))
                .y_label_area_size(px(56))
                .build_cartesian_2d(axis::linear(lo, hi, 4), axis::linear(0.0, top, 4))
                .map_err(e)?;
            let mut mesh = c.configure_mesh();
            canvas::style_mesh(&mut mesh);
            mesh.x_desc(p.name.as_str())
                .y_desc("draws [-]")
                .disable_y_mesh()
                .draw()
                .map_err(e)?;
            c.draw_series(std::iter::once(Rectangle::new(
                [(p.prior.0, 0.0), (p.prior.1, top)],
                ORANGE.mix(0.12).filled(),
            )))
            .map_err(e)?
            .label("prior range")
            .legend(|q| canvas::legend_box(q, ORANGE.mix(0.3).filled()));
            c.draw_series(counts.iter().enumerate().map(|(k, &n)| {
                let x = lo + k as f64 * width;
                Rectangle::new([(x, 0.0), (x + width, n as f64)], BLUE.mix(0.7).filled())
            }))
            .map_err(e)?
            .label("posterior draws")
            .legend(|q| canvas::legend_box(q, BLUE.mix(0.7).filled()));
            if let Some(t) = p.truth {
                c.draw_series(std::iter::once(PathElement::new(
                    vec![(t, 0.0), (t, top)],
                    stroke(GREEN, 2),
                )))
                .map_err(e)?
                .label("true value")
                .legend(|q| canvas::legend_line(q, stroke(GREEN, 2)));
            }
            if i == 0 {
                let mut legend = c.configure_series_labels();
                canvas::style_legend(&mut legend, SeriesLabelPosition::UpperRight);
                legend.draw().map_err(e)?;
            }
        }
        Ok(())
    })
}

/// Chains of every coordinate, one panel each; the first panel's legend says what a line is.
pub fn traces_svg(title: &str, t: &[Trace], w: u32, h: u32) -> Result<String, String> {
    canvas::render(w, h, |root| {
        let root = canvas::titled(root, title, 20)?;
        let panels = root.split_evenly((t.len(), 1));
        for (i, (p, area)) in t.iter().zip(panels).enumerate() {
            let steps = p.walkers.first().map_or(1, Vec::len).max(2);
            let (lo, hi) = span(p.walkers.iter().flatten().copied());
            let pad = 0.05 * (hi - lo);
            let (lo, hi) = (lo - pad, hi + pad);
            let last = (steps - 1) as f64;
            let mut c = ChartBuilder::on(&area)
                .margin(px(6))
                .x_label_area_size(px(34))
                .y_label_area_size(px(64))
                .build_cartesian_2d(axis::linear(0.0, last, 6), axis::linear(lo, hi, 4))
                .map_err(e)?;
            let mut mesh = c.configure_mesh();
            canvas::style_mesh(&mut mesh);
            mesh.x_desc("step after burn-in [-]")
                .y_desc(p.name.as_str())
                .draw()
                .map_err(e)?;
            for (k, wk) in p.walkers.iter().enumerate() {
                let color = Palette99::pick(k).mix(0.6);
                let series = c
                    .draw_series(LineSeries::new(
                        wk.iter().enumerate().map(|(s, &v)| (s as f64, v)),
                        stroke(color, 1),
                    ))
                    .map_err(e)?;
                if k == 0 {
                    series
                        .label(format!("one walker per colour ({})", p.walkers.len()))
                        .legend(move |q| canvas::legend_line(q, stroke(color, 2)));
                }
            }
            if i == 0 {
                let mut legend = c.configure_series_labels();
                canvas::style_legend(&mut legend, SeriesLabelPosition::UpperRight);
                legend.draw().map_err(e)?;
            }
        }
        Ok(())
    })
}
