//! Plots of a calibration: the data against the calibrated and the prior band over speed, the
//! marginal posteriors against their priors, and the chains. Display units (r/min, µm).

use plotters::coord::combinators::IntoLogRange;
use plotters::prelude::*;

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
    pub name: String,
    pub draws: Vec<f64>,
    pub prior: (f64, f64),
    /// A true value to mark, if known (simulated plants).
    pub truth: Option<f64>,
}

/// One chain panel: a coordinate of several walkers over the kept steps.
#[derive(Debug, Clone)]
pub struct Trace {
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

fn svg<F>(w: u32, h: u32, draw: F) -> Result<String, String>
where
    F: FnOnce(DrawingArea<SVGBackend<'_>, plotters::coord::Shift>) -> Result<(), String>,
{
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        draw(root.clone())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(out)
}

impl PredictivePlot {
    /// The plot as SVG text.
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
        svg(w, h, |root| {
            let e = |e: DrawingAreaErrorKind<_>| e.to_string();
            let mut c = ChartBuilder::on(&root)
                .caption(&self.title, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(x0..x1, (y0 / 1.1..y1 * 1.1).log_scale())
                .map_err(e)?;
            c.configure_mesh()
                .x_desc("shaft speed [r/min]")
                .y_desc("amplitude [µm]")
                .y_labels(10)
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
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 16, y + 5)], color.mix(0.4).filled())
                });
            }
            c.draw_series(
                self.samples
                    .iter()
                    .map(|&(x, y)| Circle::new((x, y), 1, GREY.mix(0.5).filled())),
            )
            .map_err(e)?
            .label("measured samples")
            .legend(|(x, y)| Circle::new((x + 8, y), 3, GREY.filled()));
            c.draw_series(
                self.bin_means
                    .iter()
                    .map(|&(x, y)| Cross::new((x, y), 4, BLACK.stroke_width(2))),
            )
            .map_err(e)?
            .label("bin means")
            .legend(|(x, y)| Cross::new((x + 8, y), 4, BLACK.stroke_width(2)));
            c.configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(e)
        })
    }
}

/// Histograms of the marginal posteriors, one panel each, the prior range shaded behind.
pub fn marginals_svg(title: &str, m: &[Marginal], w: u32, h: u32) -> Result<String, String> {
    svg(w, h, |root| {
        let e = |e: DrawingAreaErrorKind<_>| e.to_string();
        let root = root.titled(title, ("sans-serif", 20)).map_err(e)?;
        let panels = root.split_evenly((m.len().div_ceil(3), 3.min(m.len())));
        for (p, area) in m.iter().zip(panels) {
            let (lo, hi) = span(p.draws.iter().copied().chain([p.prior.0, p.prior.1]));
            let bins = 40;
            let width = (hi - lo) / bins as f64;
            let mut counts = vec![0usize; bins];
            for &d in &p.draws {
                let k = (((d - lo) / width) as usize).min(bins - 1);
                counts[k] += 1;
            }
            let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
            let mut c = ChartBuilder::on(&area)
                .caption(&p.name, ("sans-serif", 15))
                .margin(8)
                .x_label_area_size(28)
                .y_label_area_size(36)
                .build_cartesian_2d(lo..hi, 0.0..top)
                .map_err(e)?;
            c.configure_mesh()
                .x_labels(5)
                .y_labels(3)
                .disable_y_mesh()
                .draw()
                .map_err(e)?;
            c.draw_series(std::iter::once(Rectangle::new(
                [(p.prior.0, 0.0), (p.prior.1, top)],
                ORANGE.mix(0.12).filled(),
            )))
            .map_err(e)?;
            c.draw_series(counts.iter().enumerate().map(|(k, &n)| {
                let x = lo + k as f64 * width;
                Rectangle::new([(x, 0.0), (x + width, n as f64)], BLUE.mix(0.7).filled())
            }))
            .map_err(e)?;
            if let Some(t) = p.truth {
                c.draw_series(std::iter::once(PathElement::new(
                    vec![(t, 0.0), (t, top)],
                    GREEN.stroke_width(2),
                )))
                .map_err(e)?;
            }
        }
        Ok(())
    })
}

/// Chains of every coordinate, one panel each.
pub fn traces_svg(title: &str, t: &[Trace], w: u32, h: u32) -> Result<String, String> {
    svg(w, h, |root| {
        let e = |e: DrawingAreaErrorKind<_>| e.to_string();
        let root = root.titled(title, ("sans-serif", 20)).map_err(e)?;
        let panels = root.split_evenly((t.len(), 1));
        for (p, area) in t.iter().zip(panels) {
            let steps = p.walkers.first().map_or(1, Vec::len).max(2);
            let (lo, hi) = span(p.walkers.iter().flatten().copied());
            let mut c = ChartBuilder::on(&area)
                .caption(&p.name, ("sans-serif", 13))
                .margin(6)
                .x_label_area_size(22)
                .y_label_area_size(60)
                .build_cartesian_2d(0.0..(steps - 1) as f64, lo..hi)
                .map_err(e)?;
            c.configure_mesh()
                .x_labels(6)
                .y_labels(3)
                .draw()
                .map_err(e)?;
            for (k, wk) in p.walkers.iter().enumerate() {
                let color = Palette99::pick(k).mix(0.6);
                c.draw_series(LineSeries::new(
                    wk.iter().enumerate().map(|(s, &v)| (s as f64, v)),
                    color.stroke_width(1),
                ))
                .map_err(e)?;
            }
        }
        Ok(())
    })
}
