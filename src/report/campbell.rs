//! The Campbell diagram (`campbell`): damped natural frequency [Hz] over pinion speed [r/min], the
//! mode points coloured by damping ratio ζ (the SVG's viridis, with a colour bar), shaped by mode
//! kind (circle lateral, triangle torsional, square axial) and filled by whirl (filled forward,
//! open backward, open with a dot mixed); excitation orders dashed; critical speeds ringed, their
//! hover saying "n r/min, f Hz, ζ".

use plotly::common::{
    ColorBar, ColorScale, ColorScaleElement, HoverInfo, Line, Marker, MarkerSymbol, Mode,
    Orientation, Title,
};
use plotly::layout::Legend;
use plotly::Scatter;

use super::figure::{self, base_layout, hover, plot_with, Figure, BLACK, GREY};
use crate::model::campbell::{Campbell, CriticalSpeed};
use crate::model::modal::{ModeKind, Whirl};
use crate::plot::campbell::{
    damping_colour, damping_scale_max, frequency_axis_top, is_critical, order_label,
};
use crate::units;

/// The marker of a kind and a whirl.
pub fn symbol(kind: ModeKind, whirl: Whirl) -> MarkerSymbol {
    use MarkerSymbol as S;
    match (kind, whirl) {
        (ModeKind::Lateral, Whirl::Forward) => S::Circle,
        (ModeKind::Lateral, Whirl::Backward) => S::CircleOpen,
        (ModeKind::Lateral, Whirl::Mixed) => S::CircleOpenDot,
        (ModeKind::Torsional, Whirl::Forward) => S::TriangleUp,
        (ModeKind::Torsional, Whirl::Backward) => S::TriangleUpOpen,
        (ModeKind::Torsional, Whirl::Mixed) => S::TriangleUpOpenDot,
        (ModeKind::Axial, Whirl::Forward) => S::Square,
        (ModeKind::Axial, Whirl::Backward) => S::SquareOpen,
        (ModeKind::Axial, Whirl::Mixed) => S::SquareOpenDot,
    }
}

/// The trace name of the points of a kind and whirl: "lateral, forward whirl".
pub fn points_name(kind: ModeKind, whirl: Whirl) -> String {
    format!("{kind}, {whirl} whirl")
}

/// The SVG's damping colour scale from 0 to `zmax` as a plotly colour scale (11 stops).
fn colour_scale(zmax: f64) -> ColorScale {
    ColorScale::Vector(
        (0..=10)
            .map(|i| {
                let t = i as f64 / 10.0;
                let c = damping_colour(t * zmax, zmax);
                ColorScaleElement(t, format!("rgb({},{},{})", c.0, c.1, c.2))
            })
            .collect(),
    )
}

/// The hover text of a critical speed: "5709 r/min, 95.15 Hz, ζ 0.031", then what it is.
pub fn critical_hover(cs: &CriticalSpeed) -> String {
    format!(
        "{:.0} r/min, {:.2} Hz, ζ {:.3}<br>order {}, mode {}, {}, {} whirl<br>{}",
        units::to_rpm(cs.speed),
        units::to_hz(cs.frequency),
        cs.damping_ratio,
        order_label(cs.order),
        cs.mode + 1,
        cs.kind.map_or("no mode".to_string(), |k| k.to_string()),
        cs.whirl,
        if is_critical(cs) {
            "critical speed: AF = 1/(2ζ) ≥ 2.5 (API 684)"
        } else {
            "heavily damped crossing: AF < 2.5, not critical (API 684)"
        }
    )
}

/// One point of a mode curve.
struct ModePoint {
    rpm: f64,
    hz: f64,
    zeta: f64,
    text: String,
}

/// The diagram as an interactive figure.
pub fn campbell_figure(c: &Campbell, orders: &[f64], criticals: &[CriticalSpeed]) -> Figure {
    let rpm: Vec<f64> = c.speeds.iter().map(|&s| units::to_rpm(s)).collect();
    let (x0, x1) = (
        rpm.first().copied().unwrap_or(0.0),
        rpm.last().copied().unwrap_or(1.0),
    );
    let fmax = frequency_axis_top(c);
    let zmax = damping_scale_max(c);
    let layout = base_layout("Campbell diagram: colour = damping ratio ζ")
        .x_axis(figure::linear_axis("pinion speed [r/min]"))
        .y_axis(figure::linear_axis("damped natural frequency [Hz]").range(vec![0.0, fmax]))
        .legend(
            Legend::new()
                .orientation(Orientation::Horizontal)
                .x(0.0)
                .y(-0.15),
        );
    let mut p = plot_with(layout);

    // Excitation orders f = order·n/60 [Hz], up to where they leave the frequency range: straight
    // lines, so their two ends are their only points (and hover there), leaving the crossings'
    // hover to the critical speeds.
    for &order in orders {
        let f = |n: f64| units::to_hz(order * units::rpm(n));
        let n_end = if f(x1) > fmax {
            x0 + (x1 - x0) * ((fmax - f(x0)) / (f(x1) - f(x0)))
        } else {
            x1
        };
        let n = vec![x0, n_end];
        let label = order_label(order);
        p.add_trace(
            figure::line(
                &format!("excitation {label}"),
                n.clone(),
                n.iter().map(|&v| f(v)).collect(),
                GREY,
                1.0,
                true,
            )
            .hover_template(hover(&["%{x:.0f} r/min", "%{y:.2f} Hz"])),
        );
    }

    // Mode curves: thin grey lines (one trace, NaN between modes), no hover of their own: their
    // vertices are the mode points, whose hover says everything.
    let (mut lx, mut ly) = (Vec::new(), Vec::new());
    let mut groups: Vec<((ModeKind, Whirl), Vec<ModePoint>)> = Vec::new();
    for (m, curve) in c.curves.iter().enumerate() {
        for (k, (&n, &w)) in rpm.iter().zip(&curve.frequency).enumerate() {
            if !w.is_finite() {
                continue;
            }
            let hz = units::to_hz(w);
            lx.push(n);
            ly.push(hz);
            let kind = curve.kind(k).unwrap_or(ModeKind::Lateral);
            let whirl = curve.whirl[k];
            let zeta = curve.damping_ratio[k];
            let s = curve.shares[k];
            let text = format!(
                "mode {}: {kind}, {whirl} whirl<br>{n:.0} r/min, {hz:.2} Hz<br>ζ {zeta:.4}<br>energy: lateral {:.2}, torsional {:.2}, axial {:.2}",
                m + 1,
                s.lateral,
                s.torsional,
                s.axial
            );
            let pt = ModePoint {
                rpm: n,
                hz,
                zeta,
                text,
            };
            match groups.iter_mut().find(|g| g.0 == (kind, whirl)) {
                Some(g) => g.1.push(pt),
                None => groups.push(((kind, whirl), vec![pt])),
            }
        }
        lx.push(f64::NAN);
        ly.push(f64::NAN);
    }
    p.add_trace(
        figure::line("mode curves", lx, ly, figure::BLACK, 0.8, false)
            .opacity(0.35)
            .hover_info(HoverInfo::Skip),
    );

    // Mode points by kind and whirl, coloured by ζ on one scale; the first carries the colour bar.
    groups.sort_by_key(|((k, w), _)| (*k as u8, *w as u8));
    for (i, ((kind, whirl), pts)) in groups.into_iter().enumerate() {
        let marker = Marker::new()
            .symbol(symbol(kind, whirl))
            .size(9)
            .color_array(pts.iter().map(|q| q.zeta).collect())
            .cmin(0.0)
            .cmax(zmax)
            .color_scale(colour_scale(zmax))
            .show_scale(i == 0)
            .color_bar(
                ColorBar::new()
                    .title(Title::from("damping ratio ζ [-]"))
                    .x(1.0),
            )
            // Open symbols are outlines in the marker colour; filled ones need none.
            .line(Line::new().width(if whirl == Whirl::Forward { 0.0 } else { 1.5 }));
        p.add_trace(
            Scatter::new(
                pts.iter().map(|q| q.rpm).collect(),
                pts.iter().map(|q| q.hz).collect(),
            )
            .name(points_name(kind, whirl))
            .mode(Mode::Markers)
            .marker(marker)
            .hover_text_array(pts.into_iter().map(|q| q.text).collect())
            .hover_template("%{hovertext}<extra></extra>"),
        );
    }

    // Critical speeds: ringed, hover "n r/min, f Hz, ζ".
    p.add_trace(
        Scatter::new(
            criticals.iter().map(|cs| units::to_rpm(cs.speed)).collect(),
            criticals
                .iter()
                .map(|cs| units::to_hz(cs.frequency))
                .collect(),
        )
        .name("critical speed")
        .mode(Mode::Markers)
        .marker(
            Marker::new()
                .symbol(MarkerSymbol::CircleOpen)
                .size(18)
                .color(figure::rgb(BLACK))
                .line(Line::new().width(2.0)),
        )
        .hover_text_array(criticals.iter().map(critical_hover).collect())
        .hover_template("%{hovertext}<extra>critical speed</extra>"),
    );
    Figure::new(
        "Campbell diagram (● lateral ▲ torsional ■ axial; filled forward, open backward, dotted mixed whirl)",
        p,
        640,
    )
}
