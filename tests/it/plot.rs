//! The SVGs read as a user reads them: smooth curves at any zoom, at least four labelled ticks on
//! every axis whatever its range, a unit on every axis, a legend entry for every mark, and a
//! Campbell diagram whose colours are the damping ratios. Each check parses the SVG itself (its
//! `viewBox` against its display size, its polylines, its texts), so it would have failed on the
//! 1-px staircases and single log-axis label of the plain `plotters` output.

use std::collections::BTreeMap;

use gearbox_monitor::model::campbell::{Campbell, CriticalSpeed, ModeCurve};
use gearbox_monitor::model::modal::{EnergyShares, Whirl};
use gearbox_monitor::plot::amplitude::{AmplitudeChart, Band, Curve};
use gearbox_monitor::plot::calibration::{
    marginals_svg, traces_svg, Marginal, PredictivePlot, SpeedBand, Trace,
};
use gearbox_monitor::plot::campbell::{
    campbell_svg, critical_label, damping_colour, damping_scale_max, frequency_axis_top,
    is_critical,
};
use gearbox_monitor::plot::replay::{PlotPoint, ReplayPlot};
use gearbox_monitor::units;

/// What a test needs of an SVG, in display pixels.
struct Svg {
    /// Backend pixels per display pixel (viewBox width / width).
    scale: f64,
    /// Display size [px].
    size: (f64, f64),
    /// Every polyline's points [display px].
    polylines: Vec<Vec<(f64, f64)>>,
    /// Every text: position [display px], anchor, content.
    texts: Vec<(f64, f64, String, String)>,
    /// Every fill and stroke colour used, lower-case `#rrggbb`.
    colours: Vec<String>,
}

fn parse(svg: &str) -> Svg {
    let doc = roxmltree::Document::parse(svg).expect("well-formed SVG");
    let root = doc.root_element();
    let num = |n: roxmltree::Node, a: &str| n.attribute(a).and_then(|v| v.parse::<f64>().ok());
    let (w, h) = (num(root, "width").unwrap(), num(root, "height").unwrap());
    let vb: Vec<f64> = root
        .attribute("viewBox")
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let scale = vb[2] / w;
    assert!((vb[3] / h - scale).abs() < 1e-9, "viewBox aspect");
    let mut out = Svg {
        scale,
        size: (w, h),
        polylines: Vec::new(),
        texts: Vec::new(),
        colours: Vec::new(),
    };
    for n in doc.descendants().filter(|n| n.is_element()) {
        for a in ["fill", "stroke"] {
            if let Some(c) = n.attribute(a) {
                out.colours.push(c.to_ascii_lowercase());
            }
        }
        match n.tag_name().name() {
            "polyline" => out.polylines.push(
                n.attribute("points")
                    .unwrap_or("")
                    .split_whitespace()
                    .filter_map(|p| p.split_once(','))
                    .map(|(x, y)| {
                        (
                            x.parse::<f64>().unwrap() / scale,
                            y.parse::<f64>().unwrap() / scale,
                        )
                    })
                    .collect(),
            ),
            "text" => out.texts.push((
                num(n, "x").unwrap_or(0.0) / scale,
                num(n, "y").unwrap_or(0.0) / scale,
                n.attribute("text-anchor").unwrap_or("start").to_string(),
                n.text().unwrap_or("").trim().to_string(),
            )),
            _ => {}
        }
    }
    out
}

impl Svg {
    /// Numeric texts grouped into axes: right-anchored ones sharing an x are a y axis's tick
    /// labels; centred ones sharing a y, an x axis's. Each axis: its values, in drawing order.
    fn axes(&self) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let mut xs: BTreeMap<i64, Vec<f64>> = BTreeMap::new();
        let mut ys: BTreeMap<i64, Vec<f64>> = BTreeMap::new();
        for (x, y, anchor, t) in &self.texts {
            let Ok(v) = t.parse::<f64>() else { continue };
            match anchor.as_str() {
                "end" => ys.entry(x.round() as i64).or_default().push(v),
                "middle" => xs.entry(y.round() as i64).or_default().push(v),
                _ => {}
            }
        }
        (xs.into_values().collect(), ys.into_values().collect())
    }

    fn has_text(&self, s: &str) -> bool {
        self.texts.iter().any(|t| t.3 == s)
    }

    /// Texts with a unit in brackets (axis titles).
    fn unit_titles(&self) -> usize {
        self.texts
            .iter()
            .filter(|t| t.3.contains('[') && t.3.ends_with(']'))
            .count()
    }
}

/// Largest distance [display px] of a polyline's points from the straight line through its ends.
fn straightness(p: &[(f64, f64)]) -> f64 {
    let (a, b) = (p[0], p[p.len() - 1]);
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len = dx.hypot(dy);
    p.iter()
        .map(|q| ((q.0 - a.0) * dy - (q.1 - a.1) * dx).abs() / len)
        .fold(0.0, f64::max)
}

/// The response of Fig. 8's narrow range, as a curve that is straight on the log axis:
/// 1.11 → 1.32 µm over 5600 → 6100 r/min.
fn narrow_chart(lo: f64, hi: f64) -> AmplitudeChart {
    let x: Vec<f64> = (0..=500).map(|i| 5600.0 + i as f64).collect();
    let y: Vec<f64> = x
        .iter()
        .map(|n| lo * (hi / lo).powf((n - 5600.0) / 500.0))
        .collect();
    AmplitudeChart {
        title: "forced response".into(),
        x_label: "pinion speed [r/min]".into(),
        y_label: "amplitude [µm]".into(),
        bands: vec![Band {
            label: "PCE interval bounds".into(),
            x: x.clone(),
            lower: y.iter().map(|v| v * 0.9).collect(),
            upper: y.iter().map(|v| v * 1.1).collect(),
        }],
        curves: vec![Curve {
            label: "node 11 x".into(),
            x,
            y,
            dashed: false,
        }],
    }
}

#[test]
fn curves_are_smooth_at_any_zoom() {
    let svg = parse(&narrow_chart(1.11, 1.32).to_svg(900, 560).unwrap());
    let curve = svg
        .polylines
        .iter()
        .max_by_key(|p| p.len())
        .expect("the curve's polyline");
    assert!(curve.len() > 400, "{} points", curve.len());
    // Straight on the log axis: integer display pixels would put points up to 0.5 px off.
    let off = straightness(curve);
    assert!(
        off < 0.1,
        "curve is {off:.3} px off its straight line (a staircase)"
    );
    // And it rises, sub-pixel step by sub-pixel step: no flat runs.
    let flat = curve.windows(2).filter(|w| w[0].1 == w[1].1).count();
    assert!(
        flat * 20 < curve.len(),
        "{flat} flat steps of {}",
        curve.len()
    );
    assert!(
        svg.scale >= 8.0,
        "coordinates resolved to 1/{} px",
        svg.scale
    );
}

#[test]
fn log_axes_get_four_labelled_ticks_over_any_range() {
    for (lo, hi) in [
        (1.11, 1.32),
        (1.0, 1.05),
        (0.5, 6.0),
        (2.0, 30.0),
        (0.01, 100.0),
        (1e-4, 10.0),
    ] {
        let svg = parse(&narrow_chart(lo, hi).to_svg(900, 560).unwrap());
        let (x_axes, y_axes) = svg.axes();
        assert_eq!(y_axes.len(), 1, "{lo}–{hi}: one y axis, got {y_axes:?}");
        assert!(y_axes[0].len() >= 4, "{lo}–{hi}: y ticks {:?}", y_axes[0]);
        // The labels are distinct and inside the plotted range (with its headroom).
        let mut v = y_axes[0].clone();
        v.dedup();
        assert_eq!(
            v.len(),
            y_axes[0].len(),
            "{lo}–{hi}: repeated labels {:?}",
            y_axes[0]
        );
        assert!(
            v.iter().all(|t| *t > lo * 0.8 && *t < hi * 1.25),
            "{lo}–{hi}: {v:?}"
        );
        assert!(
            x_axes.iter().any(|a| a.len() >= 4),
            "{lo}–{hi}: x ticks {x_axes:?}"
        );
        assert_eq!(svg.unit_titles(), 2, "{lo}–{hi}: axis titles with units");
        for label in ["PCE interval bounds", "node 11 x"] {
            assert!(svg.has_text(label), "legend lacks {label}");
        }
    }
}

fn replay_plot() -> ReplayPlot {
    let points = (0..400)
        .map(|i| {
            let t = i as f64 * 0.1;
            let upper = 1.3 + 0.002 * t;
            PlotPoint {
                time: t,
                speed: 5600.0 + 12.5 * t,
                measured: if t > 30.0 { 1.5 } else { 1.2 },
                lower: 1.1 + 0.002 * t,
                upper,
                threshold: upper * 1.02,
                asserted: t > 31.0,
                surrogate_id: 1,
            }
        })
        .collect();
    ReplayPlot {
        title: "Replay".into(),
        points,
        raised: vec![31.0],
        cleared: vec![],
        fault: Some(30.0),
    }
}

#[test]
fn replay_panels_have_ticks_units_and_legends() {
    let svg = parse(&replay_plot().to_svg(1000, 800).unwrap());
    let (x_axes, y_axes) = svg.axes();
    // Two panels: two x axes (time, speed) in different rows; the y axes share a column.
    let x_axes: Vec<_> = x_axes.into_iter().filter(|a| a.len() >= 4).collect();
    assert_eq!(x_axes.len(), 2, "{x_axes:?}");
    assert!(
        y_axes.iter().map(Vec::len).sum::<usize>() >= 8,
        "{y_axes:?}"
    );
    assert_eq!(svg.unit_titles(), 4);
    for label in [
        "predicted band",
        "alarm threshold",
        "measured",
        "measured, alarm on",
        "alarm raised",
        "fault injected",
        "predicted band (surrogate 1)",
    ] {
        assert!(svg.has_text(label), "legend lacks {label}");
    }
}

#[test]
fn calibration_plots_label_every_axis() {
    let band = |label: &str, f: f64| SpeedBand {
        label: label.into(),
        speed: (0..50).map(|i| 5600.0 + 10.0 * i as f64).collect(),
        lower: (0..50).map(|i| f * (1.1 + 0.004 * i as f64)).collect(),
        upper: (0..50).map(|i| f * (1.3 + 0.004 * i as f64)).collect(),
    };
    let p = PredictivePlot {
        title: "Calibration".into(),
        bands: vec![band("prior band", 1.0), band("calibrated band", 1.05)],
        samples: (0..200)
            .map(|i| (5600.0 + 2.4 * i as f64, 1.25 + 0.001 * i as f64))
            .collect(),
        bin_means: vec![(5700.0, 1.3), (5900.0, 1.4)],
    };
    let svg = parse(&p.to_svg(1000, 640).unwrap());
    let (x_axes, y_axes) = svg.axes();
    assert!(y_axes.len() == 1 && y_axes[0].len() >= 4, "{y_axes:?}");
    assert!(x_axes.iter().any(|a| a.len() >= 4), "{x_axes:?}");
    assert_eq!(svg.unit_titles(), 2);
    for label in [
        "prior band",
        "calibrated band",
        "measured samples",
        "bin means",
    ] {
        assert!(svg.has_text(label), "legend lacks {label}");
    }

    // One panel of each multi-panel plot: four ticks per axis, a unit on each, a legend.
    let m = Marginal {
        name: "mesh stiffness factor [-]".into(),
        draws: (0..2000)
            .map(|i| 0.95 + 0.0001 * (i % 500) as f64)
            .collect(),
        prior: (0.9, 1.1),
        truth: Some(0.97),
    };
    let svg = parse(&marginals_svg("Posterior", &[m], 500, 400).unwrap());
    let (x_axes, y_axes) = svg.axes();
    assert!(y_axes.len() == 1 && y_axes[0].len() >= 4, "{y_axes:?}");
    assert!(x_axes.iter().any(|a| a.len() >= 4), "{x_axes:?}");
    assert_eq!(svg.unit_titles(), 2);
    for label in ["prior range", "posterior draws", "true value"] {
        assert!(svg.has_text(label), "legend lacks {label}");
    }
    let t = Trace {
        name: "ln noise σ [-]".into(),
        walkers: (0..8)
            .map(|k| {
                (0..300)
                    .map(|s| -3.0 + 0.01 * k as f64 + 0.0001 * s as f64)
                    .collect()
            })
            .collect(),
    };
    let svg = parse(&traces_svg("Chains", &[t], 800, 300).unwrap());
    let (x_axes, y_axes) = svg.axes();
    assert!(y_axes.len() == 1 && y_axes[0].len() >= 4, "{y_axes:?}");
    assert!(x_axes.iter().any(|a| a.len() >= 4), "{x_axes:?}");
    assert_eq!(svg.unit_titles(), 2);
    assert!(svg.has_text("one walker per colour (8)"));
}

/// A two-mode diagram: a lightly damped forward lateral mode and a heavily damped backward one,
/// crossing the 1X line at known speeds.
fn two_modes() -> (Campbell, Vec<CriticalSpeed>) {
    let speeds: Vec<f64> = (0..=40)
        .map(|i| units::rpm(500.0 + 350.0 * i as f64))
        .collect();
    let n = speeds.len();
    let lateral = EnergyShares {
        lateral: 1.0,
        torsional: 0.0,
        axial: 0.0,
    };
    let torsional = EnergyShares {
        lateral: 0.0,
        torsional: 1.0,
        axial: 0.0,
    };
    let light = ModeCurve {
        frequency: vec![units::hz(100.0); n],
        damping_ratio: vec![0.03; n],
        whirl: vec![Whirl::Forward; n],
        shares: vec![lateral; n],
    };
    let heavy = ModeCurve {
        frequency: vec![units::hz(180.0); n],
        damping_ratio: vec![0.7; n],
        whirl: vec![Whirl::Mixed; n],
        shares: vec![torsional; n],
    };
    let c = Campbell {
        speeds,
        curves: vec![light, heavy],
    };
    let criticals = c.critical_speeds(&[1.0]);
    (c, criticals)
}

fn hex(c: plotters::style::RGBColor) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

#[test]
fn campbell_colours_points_by_damping_and_labels_critical_speeds() {
    let (c, criticals) = two_modes();
    assert_eq!(criticals.len(), 2, "{criticals:?}");
    let svg = parse(&campbell_svg(&c, &[1.0], &criticals).unwrap());
    let zmax = damping_scale_max(&c);
    assert!((zmax - 0.7).abs() < 1e-12, "{zmax}");
    // Each mode's points carry its damping colour; the two differ clearly.
    let (light, heavy) = (damping_colour(0.03, zmax), damping_colour(0.7, zmax));
    for col in [light, heavy] {
        let n = svg.colours.iter().filter(|c| **c == hex(col)).count();
        assert!(n >= c.speeds.len(), "{} used {n} times", hex(col));
    }
    let dist = (f64::from(light.0) - f64::from(heavy.0)).abs()
        + (f64::from(light.1) - f64::from(heavy.1)).abs()
        + (f64::from(light.2) - f64::from(heavy.2)).abs();
    assert!(dist > 200.0, "ζ 0.03 and 0.7 look alike ({dist})");
    // Critical speeds: 100 Hz on 1X is 6000 r/min, 180 Hz is 10800 r/min.
    // Only the lightly damped one is a critical speed (API 684: AF = 1/(2ζ) ≥ 2.5) and labelled.
    for (cs, rpm) in criticals.iter().zip([6000.0, 10800.0]) {
        assert!((units::to_rpm(cs.speed) - rpm).abs() < 1.0, "{cs:?}");
        let label = critical_label(cs);
        assert!(label.contains(&format!("{rpm:.0} r/min")), "{label}");
    }
    assert!(svg.has_text("6000 r/min, ζ 0.030"));
    assert!(!svg.has_text("10800 r/min, ζ 0.700"));
    // Axes: x, y and the colour bar's ζ axis, each with four ticks and a unit.
    let (x_axes, y_axes) = svg.axes();
    assert!(x_axes.iter().any(|a| a.len() >= 4), "{x_axes:?}");
    assert_eq!(
        y_axes.iter().filter(|a| a.len() >= 4).count(),
        2,
        "{y_axes:?}"
    );
    assert_eq!(svg.unit_titles(), 3);
    for label in [
        "lateral mode",
        "torsional mode",
        "axial mode",
        "forward whirl",
        "backward whirl",
        "mixed whirl",
        "critical speed (r/min, ζ)",
        "crossing, ζ > 0.2 (AF < 2.5)",
        "excitation 1X (order 1)",
        "1X",
        "AF 2.5",
    ] {
        assert!(svg.has_text(label), "lacks {label}");
    }
}

#[test]
fn campbell_of_the_paper_system_shows_its_damping_range() {
    use gearbox_monitor::config::Config;
    use gearbox_monitor::model::campbell::{campbell, CampbellOptions};
    use gearbox_monitor::model::Rotor;
    let cfg = Config::default_builtin();
    let rotor = Rotor::from_config(&cfg.model).unwrap();
    let speeds: Vec<f64> = (0..12)
        .map(|i| units::rpm(1000.0 + 1200.0 * i as f64))
        .collect();
    let c = campbell(&rotor, &speeds, &CampbellOptions::default()).unwrap();
    let zs: Vec<f64> = c
        .curves
        .iter()
        .flat_map(|m| m.damping_ratio.iter().zip(&m.frequency))
        .filter(|(z, f)| z.is_finite() && f.is_finite())
        .map(|(z, _)| *z)
        .collect();
    let (zlo, zhi) = zs
        .iter()
        .fold((1.0f64, 0.0f64), |(a, b), &z| (a.min(z), b.max(z)));
    // Table 2's bearings: some modes lightly damped, some heavily.
    assert!(zlo < 0.1 && zhi > 0.4, "ζ from {zlo} to {zhi}");
    let criticals = c.critical_speeds(&[1.0]);
    let svg = parse(&campbell_svg(&c, &[1.0], &criticals).unwrap());
    let zmax = damping_scale_max(&c);
    let used: std::collections::BTreeSet<String> = svg.colours.iter().cloned().collect();
    for z in [zlo, zhi] {
        assert!(
            used.contains(&hex(damping_colour(z, zmax))),
            "ζ {z} not drawn"
        );
    }
    // Every critical speed (ζ ≤ 0.2) inside the plotted frequency range is labelled, no other
    // crossing is.
    let fmax = units::hz(frequency_axis_top(&c));
    let inside: Vec<_> = criticals.iter().filter(|cs| cs.frequency <= fmax).collect();
    assert!(inside.iter().any(|cs| is_critical(cs)) && inside.iter().any(|cs| !is_critical(cs)));
    for cs in inside {
        assert_eq!(
            svg.has_text(&critical_label(cs)),
            is_critical(cs),
            "crossing {cs:?}"
        );
    }
    assert!(svg.size == (1000.0, 700.0));
}

/// The early warning's chart of a real replay (a calibrated plant, a 10 % bearing-damping loss at
/// 22 s): its axes and legend, and what it draws agrees with what the detector said — at the time
/// of the alert the plotted S⁺ has reached the plotted h, before the onset it stays below it.
#[test]
fn the_residual_chart_shows_the_statistic_reach_its_threshold_at_the_alert() {
    use gearbox_monitor::config::Config;
    use gearbox_monitor::plot::residual::ResidualPlot;
    use gearbox_monitor::telemetry::plant::{Fault, TrueParameters};
    use gearbox_monitor::validation::{paper_profile, Bench, Run};
    let cfg = Config::default_builtin();
    let p = paper_profile(40.0);
    let b = Bench::new(&cfg, &cfg, None, p.low * 0.98, p.high * 1.02).unwrap();
    let truth = TrueParameters {
        excitation: 1.3,
        mesh_stiffness: 1.0,
        bearing_stiffness: 1.0,
        bearing_damping: 1.0,
    };
    let o = b
        .calibrate(&b.simulate(&Run::healthy(truth, p, 2)).unwrap(), 2)
        .unwrap();
    let band = b.calibrated(&o.stored).unwrap();
    let fault = Fault {
        time: 22.0,
        bearing_damping_factor: 0.9,
        bearing_stiffness_factor: 1.0,
    };
    let samples = b
        .simulate(&Run {
            fault: Some(fault),
            ..Run::healthy(truth, p, 3)
        })
        .unwrap();
    let r = b.monitor(&samples, &*band);
    let plot = ResidualPlot::from_replay("early warning", &r.evaluations, &r.detections);
    assert_eq!(plot.alerts.len(), 1, "{:?}", r.detections);
    let (raised, onset) = plot.alerts[0];
    let at = plot
        .points
        .iter()
        .find(|q| q.time >= raised)
        .expect("a point at the alert");
    assert!(at.up >= at.threshold, "{at:?}");
    assert!(
        plot.points
            .iter()
            .filter(|q| q.time < onset)
            .all(|q| q.up < q.threshold && q.down < q.threshold),
        "the statistic crossed h before the onset"
    );
    // The learning phase (250 measurements) is not drawn: no statistic then.
    assert!(plot.points.len() < r.evaluations.len() && plot.points.len() > 500);

    let svg = parse(&plot.to_svg(1000, 700).unwrap());
    let (x_axes, _) = svg.axes();
    assert_eq!(x_axes.into_iter().filter(|a| a.len() >= 4).count(), 2);
    assert_eq!(svg.unit_titles(), 4);
    for label in [
        "standardized residual",
        "S⁺ (up)",
        "−S⁻ (down)",
        "threshold ±h",
        "alert raised",
        "its estimated onset",
    ] {
        assert!(svg.has_text(label), "legend lacks {label}");
    }
}
