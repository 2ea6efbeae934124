//! Amplitude against speed (`response`, `uq`): the SVG's bands as filled areas and its curves, on a
//! logarithmic amplitude axis.

use super::figure::{self, band, base_layout, hover, line, plot_with, unit_of, Figure};
use crate::plot::amplitude::{AmplitudeChart, PALETTE};

/// The chart as an interactive figure: one filled polygon per band (colours as in the SVG), one
/// line per curve (dashed where the SVG's is), log amplitude axis.
pub fn amplitude_figure(c: &AmplitudeChart) -> Figure {
    let units = (unit_of(&c.x_label), unit_of(&c.y_label));
    let layout = base_layout(&c.title)
        .x_axis(figure::linear_axis(&c.x_label))
        .y_axis(figure::log_axis(&c.y_label));
    let mut p = plot_with(layout);
    for (i, b) in c.bands.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        p.add_trace(band(
            &b.label, &b.x, &b.lower, &b.upper, color, 0.25, true, units,
        ));
    }
    let tpl = hover(&[
        &format!("%{{x:.5g}} {}", units.0),
        &format!("%{{y:.4g}} {}", units.1),
    ]);
    for (i, curve) in c.curves.iter().enumerate() {
        let color = PALETTE[(i + c.bands.len()) % PALETTE.len()];
        // Points a log axis cannot show become gaps.
        let y: Vec<f64> = curve
            .y
            .iter()
            .map(|&v| if v > 0.0 { v } else { f64::NAN })
            .collect();
        p.add_trace(
            line(&curve.label, curve.x.clone(), y, color, 2.0, curve.dashed)
                .hover_template(tpl.clone()),
        );
    }
    Figure::new(&c.title, p, 520)
}
