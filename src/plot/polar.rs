//! The polar plot of a tracked order with a keyphasor (`replay`'s `polar_<channel>.svg`): every
//! block's vector, carried along the model's shape to the vector test's reference speed, in the
//! plane of its in-phase and quadrature parts, with the acceptance region of one measurement
//! there (an annular sector: the amplitude band × the phase band) and the baseline. A healthy
//! machine's vectors sit in the region; a moved unbalance leaves it sideways, a bearing change
//! mostly radially. Zoomed on the region and the vectors (equal scales on both axes), since at
//! order-tracking noise the region is a small fraction of the vector's length. Rendering is pure:
//! it returns the SVG text.

use plotters::prelude::*;

use super::axis;
use super::canvas::{self, px, stroke};
use crate::sample::Quantity;
use crate::units;

/// The plot's data, in SI.
#[derive(Debug, Clone)]
pub struct PolarPlot {
    pub title: String,
    /// What the amplitudes are of (sets the display unit).
    pub quantity: Quantity,
    /// (time [s], amplitude [m | m/s | m/s²], phase [rad]) of every compensated block.
    pub points: Vec<(f64, f64, f64)>,
    /// The acceptance region: (amplitude low, high, phase centre, phase half-width) [SI, rad].
    pub region: [f64; 4],
    /// When the vector test raised alerts [s]: blocks from the first on are drawn red.
    pub alerts: Vec<f64>,
}

const GREY: RGBColor = RGBColor(120, 120, 120);
const RED: RGBColor = RGBColor(214, 39, 40);
const BLUE: RGBColor = RGBColor(31, 119, 180);

impl PolarPlot {
    /// The SVG text, 640 × 640 display pixels.
    pub fn svg(&self) -> Result<String, String> {
        canvas::render(640, 640, |root| {
            self.draw(root)
                .map_err(|e| format!("plot `{}`: {e}", self.title))
        })
    }

    /// The acceptance region's outline in display units: the outer arc, then the inner arc back.
    pub fn sector(&self) -> Vec<(f64, f64)> {
        let (f, _) = self.quantity.display();
        let [lo, hi, centre, half] = self.region;
        let arc = |r: f64, rev: bool| {
            let n = 48;
            (0..=n).map(move |k| {
                let k = if rev { n - k } else { k };
                let p = centre - half + 2.0 * half * k as f64 / n as f64;
                (f * r * p.cos(), f * r * p.sin())
            })
        };
        arc(hi, false).chain(arc(lo, true)).collect()
    }

    /// (time [s], in phase, quadrature) of every block in display units.
    pub fn points_xy(&self) -> Vec<(f64, f64, f64)> {
        let (f, _) = self.quantity.display();
        self.points
            .iter()
            .map(|&(t, a, p)| (t, f * a * p.cos(), f * a * p.sin()))
            .collect()
    }

    /// The time of the first vector alert (+∞ without any) [s].
    pub fn first_alert(&self) -> f64 {
        self.alerts.iter().copied().fold(f64::INFINITY, f64::min)
    }

    fn draw(&self, root: &canvas::Area<'_>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<_>| e.to_string();
        let (f, unit) = self.quantity.display();
        let xy = |a: f64, p: f64| (f * a * p.cos(), f * a * p.sin());
        let [lo, hi, centre, half] = self.region;
        let sector = self.sector();
        let pts = self.points_xy();
        // A square window around everything, with a margin.
        let all = sector
            .iter()
            .copied()
            .chain(pts.iter().map(|&(_, x, y)| (x, y)));
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for (x, y) in all {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        let side = (x1 - x0).max(y1 - y0).max(1e-12) * 1.15;
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let root = canvas::titled(root, &self.title, 18)?;
        let mut c = ChartBuilder::on(&root)
            .margin(px(10))
            .margin_right(px(24))
            .x_label_area_size(px(40))
            .y_label_area_size(px(70))
            .build_cartesian_2d(
                axis::linear(cx - 0.5 * side, cx + 0.5 * side, 4),
                axis::linear(cy - 0.5 * side, cy + 0.5 * side, 4),
            )
            .map_err(e)?;
        let mut m = c.configure_mesh();
        canvas::style_mesh(&mut m);
        m.x_desc(format!("in phase, A·cos φ [{unit}]"))
            .y_desc(format!("quadrature, A·sin φ [{unit}]"))
            .draw()
            .map_err(e)?;
        c.draw_series(std::iter::once(Polygon::new(
            sector.clone(),
            BLUE.mix(0.15).filled(),
        )))
        .map_err(e)?
        .label(format!(
            "acceptance region: {:.4}–{:.4} {unit}, {:.2}° ± {:.2}°",
            f * lo,
            f * hi,
            units::to_deg(centre),
            units::to_deg(half)
        ))
        .legend(|p| canvas::legend_box(p, BLUE.mix(0.15).filled()));
        let mut outline = sector;
        outline.push(outline[0]);
        c.draw_series(std::iter::once(PathElement::new(outline, stroke(BLUE, 1))))
            .map_err(e)?;
        let first_alert = self.first_alert();
        let (before, after): (Vec<_>, Vec<_>) = pts.iter().partition(|&&(t, _, _)| t < first_alert);
        c.draw_series(
            before
                .iter()
                .map(|&&(_, x, y)| Circle::new((x, y), px(2), GREY.mix(0.7).filled())),
        )
        .map_err(e)?
        .label("blocks, at the reference speed")
        .legend(|p| canvas::legend_dot(p, GREY.filled()));
        if !after.is_empty() {
            c.draw_series(
                after
                    .iter()
                    .map(|&&(_, x, y)| Circle::new((x, y), px(2), RED.mix(0.8).filled())),
            )
            .map_err(e)?
            .label("blocks from the first vector alert")
            .legend(|p| canvas::legend_dot(p, RED.filled()));
        }
        let mid = xy((lo * hi).sqrt(), centre);
        c.draw_series(std::iter::once(Cross::new(mid, px(6), stroke(BLACK, 2))))
            .map_err(e)?
            .label("baseline")
            .legend(|p| canvas::legend_line(p, stroke(BLACK, 2)));
        let mut legend = c.configure_series_labels();
        canvas::style_legend(&mut legend, SeriesLabelPosition::UpperLeft);
        legend.draw().map_err(e)?;
        Ok(())
    }
}
