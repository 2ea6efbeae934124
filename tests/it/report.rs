//! The interactive HTML report read as a browser and a reader would: one self-contained page
//! (plotly.js embedded once, no external src/href, no MathJax), every figure's plotly JSON with the
//! expected traces and values (Campbell colours = damping ratios, bands as closed polygons, replay
//! points split by alarm state), and tables carrying the numbers of the data — down to the pages
//! `campbell` and `replay` write.

use std::process::Command;

use gearbox_monitor::cli::campbell::critical_rows;
use gearbox_monitor::model::campbell::{Campbell, CriticalSpeed, ModeCurve};
use gearbox_monitor::model::modal::{EnergyShares, ModeKind, Whirl};
use gearbox_monitor::plot::amplitude::{AmplitudeChart, Band, Curve};
use gearbox_monitor::plot::calibration::{Marginal, PredictivePlot, SpeedBand, Trace};
use gearbox_monitor::plot::campbell::damping_scale_max;
use gearbox_monitor::plot::replay::{PlotPoint, ReplayPlot};
use gearbox_monitor::report::amplitude::amplitude_figure;
use gearbox_monitor::report::calibration::{
    marginals_figure, predictive_figure, traces_figure, HISTOGRAM_BINS,
};
use gearbox_monitor::report::campbell::{campbell_figure, points_name};
use gearbox_monitor::report::replay::replay_figures;
use gearbox_monitor::report::{Figure, Report, Section, Table};
use gearbox_monitor::units;
use serde_json::Value;

/// The traces of a figure's JSON.
fn data(f: &Figure) -> Vec<Value> {
    f.json()["data"].as_array().cloned().unwrap_or_default()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .map(|a| a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect())
        .unwrap_or_default()
}

fn named<'a>(d: &'a [Value], name: &str) -> &'a Value {
    d.iter()
        .find(|t| t["name"] == name)
        .unwrap_or_else(|| panic!("no trace `{name}`"))
}

/// The plotly JSON of every figure of a page, from its `Plotly.newPlot("id", {...});` calls.
fn page_figures(html: &str) -> Vec<Value> {
    let mut out = Vec::new();
    for (i, _) in html.match_indices("Plotly.newPlot(\"") {
        let rest = &html[i..];
        let start = rest.find(", ").unwrap() + 2;
        let end = rest.find(");\n</script>").unwrap();
        out.push(serde_json::from_str(&rest[start..end]).expect("figure JSON"));
    }
    out
}

/// The page without the contents of its `<script>` elements (plotly.js itself holds map
/// attributions with `href="https://…"` strings that are no part of the page).
fn markup(html: &str) -> String {
    let mut out = String::new();
    let mut rest = html;
    while let Some(i) = rest.find("<script") {
        out.push_str(&rest[..i]);
        let open_end = rest[i..].find('>').unwrap() + i + 1;
        out.push_str(&rest[i..open_end]);
        let close = rest[open_end..].find("</script>").unwrap() + open_end;
        rest = &rest[close..];
    }
    out.push_str(rest);
    out
}

fn amplitude_chart() -> AmplitudeChart {
    let x: Vec<f64> = (0..11).map(|i| 5600.0 + 50.0 * i as f64).collect();
    let mid: Vec<f64> = x.iter().map(|v| 1.0 + (v - 5600.0) / 1000.0).collect();
    AmplitudeChart {
        title: "test chart".into(),
        x_label: "pinion speed [r/min]".into(),
        y_label: "amplitude [µm]".into(),
        bands: vec![Band {
            label: "PCE interval bounds".into(),
            x: x.clone(),
            lower: mid.iter().map(|m| 0.9 * m).collect(),
            upper: mid.iter().map(|m| 1.1 * m).collect(),
        }],
        curves: vec![
            Curve {
                label: "PCE mean".into(),
                x: x.clone(),
                y: mid.clone(),
                dashed: false,
            },
            Curve {
                label: "MC mean".into(),
                x,
                y: mid,
                dashed: true,
            },
        ],
    }
}

#[test]
fn the_page_is_self_contained_with_plotly_embedded_once() {
    let mut r = Report::new("test <report> & more");
    r.figure(amplitude_figure(&amplitude_chart()))
        .figure_with_table(
            amplitude_figure(&amplitude_chart()),
            Table::new("t", &["a [m]"], vec![vec!["<b>1</b>".into()]]),
        )
        .paragraph("see https://example.org for nothing");
    let html = r.to_html();
    assert!(html.starts_with("<!doctype html>"));
    assert_eq!(
        html.matches("plotly.js v").count(),
        1,
        "plotly.js embedded once"
    );
    assert!(!html.contains("MathJax.loader"), "MathJax is not embedded");
    let m = markup(&html);
    for attr in ["src=", "href="] {
        for (i, _) in m.match_indices(attr) {
            let v = m[i + attr.len()..].trim_start_matches(['"', '\'']);
            assert!(
                !v.to_ascii_lowercase().starts_with("http"),
                "external {attr}{}",
                &v[..v.len().min(60)]
            );
        }
    }
    assert!(!m.contains("<script src"), "every script inline");
    // Text is escaped; the paragraph's URL is text, not a link.
    assert!(m.contains("test &lt;report&gt; &amp; more"));
    assert!(m.contains("<td>&lt;b&gt;1&lt;/b&gt;</td>"));
    assert!(m.contains("<th>a [m]</th>"));
    // Two figures, two plot divs, two newPlot calls with distinct ids; the row holds the table.
    assert_eq!(page_figures(&html).len(), 2);
    assert!(m.contains("id=\"figure-1\"") && m.contains("id=\"figure-2\""));
    assert_eq!(m.matches("<div class=\"row\">").count(), 1);
    assert_eq!(r.figures().len(), 2);
}

#[test]
fn amplitude_figure_draws_bands_as_polygons_and_curves_on_a_log_axis() {
    let c = amplitude_chart();
    let f = amplitude_figure(&c);
    assert_eq!(
        f.trace_names(),
        ["PCE interval bounds", "PCE mean", "MC mean"]
    );
    let j = f.json();
    assert_eq!(j["layout"]["yaxis"]["type"], "log");
    assert_eq!(j["layout"]["yaxis"]["title"]["text"], "amplitude [µm]");
    assert_eq!(
        j["layout"]["xaxis"]["title"]["text"],
        "pinion speed [r/min]"
    );
    let d = data(&f);
    let band = &d[0];
    assert_eq!(band["fill"], "toself");
    let (bx, by) = (floats(&band["x"]), floats(&band["y"]));
    // Upper edge forward, lower edge back: 2N vertices, both edges' values.
    assert_eq!(bx.len(), 2 * c.bands[0].x.len());
    assert_eq!(by[..11], c.bands[0].upper[..]);
    let lower_back: Vec<f64> = c.bands[0].lower.iter().rev().copied().collect();
    assert_eq!(by[11..], lower_back[..]);
    assert_eq!(floats(&d[1]["y"]), c.curves[0].y);
    assert_eq!(d[2]["line"]["dash"], "dash");
    assert!(d[1]["line"]["dash"].is_null());
    for t in &d {
        let h = t["hovertemplate"].as_str().unwrap();
        assert!(h.contains("r/min") && h.contains("µm"), "hover units: {h}");
    }
}

#[test]
fn amplitude_figure_leaves_out_what_a_log_axis_cannot_show() {
    let mut c = amplitude_chart();
    c.bands[0].lower[3] = -0.2; // a PCE undershoot
    c.curves[0].y[4] = 0.0;
    let d = data(&amplitude_figure(&c));
    assert_eq!(floats(&d[0]["x"]).len(), 21, "one vertex fewer");
    assert!(floats(&d[1]["y"])[4].is_nan(), "a gap, not a zero");
}

fn replay_plot() -> ReplayPlot {
    let points = (0..20)
        .map(|i| PlotPoint {
            time: 0.5 * i as f64,
            speed: 5600.0 + 25.0 * i as f64,
            measured: if i >= 12 { 2.0 } else { 1.0 },
            lower: 0.8,
            upper: 1.2,
            threshold: 1.32,
            asserted: i >= 13,
            surrogate_id: if i < 5 { 1 } else { 2 },
        })
        .collect();
    ReplayPlot {
        title: "replay".into(),
        points,
        raised: vec![6.5],
        cleared: vec![],
        fault: Some(6.0),
    }
}

#[test]
fn replay_figures_split_points_by_alarm_state_and_mark_the_events() {
    let r = replay_plot();
    let figs = replay_figures(&r);
    assert_eq!(figs.len(), 2);
    assert_eq!(
        figs[0].trace_names(),
        [
            "predicted band",
            "alarm threshold",
            "measured",
            "measured, alarm on",
            "alarm raised",
            "alarm cleared",
            "fault injected"
        ]
    );
    let d = data(&figs[0]);
    assert_eq!(floats(&named(&d, "measured")["x"]).len(), 13);
    assert_eq!(floats(&named(&d, "measured, alarm on")["x"]).len(), 7);
    let raised = floats(&named(&d, "alarm raised")["x"]);
    assert_eq!(raised[..2], [6.5, 6.5]);
    assert!(raised[2].is_nan());
    assert_eq!(floats(&named(&d, "fault injected")["x"])[0], 6.0);
    // Over speed: the last surrogate's band only (15 points, both edges).
    let d = data(&figs[1]);
    assert_eq!(
        floats(&named(&d, "predicted band (surrogate 2)")["x"]).len(),
        30
    );
    let hover = named(&d, "measured")["hovertext"][0]
        .as_str()
        .unwrap()
        .to_string();
    assert!(
        hover.contains("r/min") && hover.contains("µm") && hover.contains(" s"),
        "{hover}"
    );
    assert_eq!(
        figs[1].json()["layout"]["xaxis"]["title"]["text"],
        "shaft speed [r/min]"
    );
}

/// Two modes over three speeds: a lateral one (forward, backward, forward) and a torsional one
/// (mixed whirl) that the tracker lost at the middle speed.
fn two_modes() -> (Campbell, Vec<CriticalSpeed>) {
    let lateral = EnergyShares {
        lateral: 0.9,
        torsional: 0.05,
        axial: 0.05,
    };
    let torsional = EnergyShares {
        lateral: 0.1,
        torsional: 0.8,
        axial: 0.1,
    };
    let c = Campbell {
        speeds: [1000.0, 2000.0, 3000.0].map(units::rpm).to_vec(),
        curves: vec![
            ModeCurve {
                frequency: [50.0, 51.0, 52.0].map(units::hz).to_vec(),
                damping_ratio: vec![0.02, 0.05, 0.08],
                whirl: vec![Whirl::Forward, Whirl::Backward, Whirl::Forward],
                shares: vec![lateral; 3],
            },
            ModeCurve {
                frequency: vec![units::hz(120.0), f64::NAN, units::hz(118.0)],
                damping_ratio: vec![0.31, f64::NAN, 0.25],
                whirl: vec![Whirl::Mixed; 3],
                shares: vec![torsional, EnergyShares::NAN, torsional],
            },
        ],
    };
    let cs = vec![CriticalSpeed {
        order: 2.0,
        mode: 0,
        speed: units::rpm(1515.0),
        frequency: units::hz(50.5),
        damping_ratio: 0.035,
        whirl: Whirl::Forward,
        kind: Some(ModeKind::Lateral),
    }];
    (c, cs)
}

#[test]
fn campbell_colours_are_the_damping_ratios_and_criticals_say_speed_frequency_damping() {
    let (c, cs) = two_modes();
    let f = campbell_figure(&c, &[2.0], &cs);
    let d = data(&f);
    let zmax = damping_scale_max(&c);
    let groups = [
        (ModeKind::Lateral, Whirl::Forward, "circle"),
        (ModeKind::Lateral, Whirl::Backward, "circle-open"),
        (ModeKind::Torsional, Whirl::Mixed, "triangle-up-open-dot"),
    ];
    let mut seen = 0;
    for (kind, whirl, symbol) in groups {
        let t = named(&d, &points_name(kind, whirl));
        assert_eq!(t["marker"]["symbol"], symbol);
        assert_eq!(t["marker"]["cmin"], 0.0);
        assert_eq!(t["marker"]["cmax"].as_f64().unwrap(), zmax);
        let (x, y, z) = (
            floats(&t["x"]),
            floats(&t["y"]),
            floats(&t["marker"]["color"]),
        );
        assert_eq!(x.len(), z.len());
        // Each point's colour value is the damping ratio of the mode at that speed and frequency.
        for ((&n, &hz), &zeta) in x.iter().zip(&y).zip(&z) {
            let found = c.curves.iter().any(|m| {
                (0..c.speeds.len()).any(|k| {
                    (units::to_rpm(c.speeds[k]) - n).abs() < 1e-9
                        && (units::to_hz(m.frequency[k]) - hz).abs() < 1e-9
                        && m.damping_ratio[k] == zeta
                })
            });
            assert!(found, "point ({n}, {hz}) coloured {zeta}");
        }
        seen += x.len();
    }
    assert_eq!(seen, 5, "every finite mode point, once");
    assert_eq!(
        d.iter()
            .filter(|t| t["marker"]["showscale"] == true)
            .count(),
        1,
        "one colour bar"
    );
    let crit = named(&d, "critical speed");
    assert_eq!(floats(&crit["x"]), [1515.0]);
    let hover = crit["hovertext"][0].as_str().unwrap();
    assert!(
        hover.starts_with("1515 r/min, 50.50 Hz, ζ 0.035"),
        "{hover}"
    );
    assert!(named(&d, "excitation 2X")["line"]["dash"] == "dash");
    let j = f.json();
    assert_eq!(
        j["layout"]["xaxis"]["title"]["text"],
        "pinion speed [r/min]"
    );
    assert_eq!(
        j["layout"]["yaxis"]["title"]["text"],
        "damped natural frequency [Hz]"
    );
}

#[test]
fn calibration_figures_hold_every_draw_and_walker() {
    let draws: Vec<f64> = (0..500).map(|i| 0.95 + 0.1 * (i as f64 / 499.0)).collect();
    let marginals = vec![
        Marginal {
            name: "excitation factor [-]".into(),
            draws: draws.clone(),
            prior: (0.5, 2.0),
            truth: Some(1.0),
        },
        Marginal {
            name: "noise σ of ln amplitude [-]".into(),
            draws: draws.iter().map(|d| d / 50.0).collect(),
            prior: (0.0, 0.5),
            truth: None,
        },
    ];
    let f = marginals_figure("marginals", &marginals);
    let d = data(&f);
    let bars: Vec<&Value> = d.iter().filter(|t| t["type"] == "bar").collect();
    assert_eq!(bars.len(), 2);
    for b in &bars {
        assert_eq!(floats(&b["x"]).len(), HISTOGRAM_BINS);
        assert_eq!(
            floats(&b["y"]).iter().sum::<f64>(),
            500.0,
            "every draw binned"
        );
    }
    assert_eq!(bars[1]["xaxis"], "x2");
    let j = f.json();
    assert_eq!(
        j["layout"]["xaxis2"]["title"]["text"],
        "noise σ of ln amplitude [-]"
    );
    assert_eq!(j["layout"]["grid"]["columns"], 2);
    assert_eq!(
        d.iter().filter(|t| t["showlegend"] == true).count(),
        3,
        "prior range, posterior draws, true value: one legend entry each"
    );
    let traces = vec![
        Trace {
            name: "ln excitation factor (cond. mean) [-]".into(),
            walkers: vec![vec![0.0, 0.1, 0.2]; 8],
        },
        Trace {
            name: "ln noise σ [-]".into(),
            walkers: vec![vec![-3.9; 3]; 8],
        },
    ];
    let t = traces_figure("chains", &traces);
    assert_eq!(data(&t).len(), 16);
    assert_eq!(t.trace_names()[7], "walker 8");
    let p = PredictivePlot {
        title: "predictive".into(),
        bands: vec![SpeedBand {
            label: "calibrated band (posterior predictive)".into(),
            speed: vec![5600.0, 6100.0],
            lower: vec![1.0, 1.1],
            upper: vec![1.2, 1.3],
        }],
        samples: vec![(5700.0, 1.1), (5800.0, 1.15)],
        bin_means: vec![(5750.0, 1.12)],
    };
    let f = predictive_figure(&p);
    assert_eq!(
        f.trace_names(),
        [
            "calibrated band (posterior predictive)",
            "measured samples",
            "bin means"
        ]
    );
    assert_eq!(floats(&data(&f)[1]["y"]), [1.1, 1.15]);
}

#[test]
fn the_critical_speed_rows_carry_the_numbers() {
    let (_, cs) = two_modes();
    let rows = critical_rows(&cs);
    assert_eq!(rows.len(), 1);
    let (order, r) = &rows[0];
    assert_eq!(*order, 2.0);
    assert_eq!(
        r[..6],
        ["1", "1515", "50.50", "0.035", "forward", "lateral"]
    );
    assert_eq!(r[6], "", "the paper lists order 1 only");
    let html = Report {
        title: "t".into(),
        sections: vec![Section::Table(Table::new(
            "c",
            &["n [r/min]"],
            vec![vec![r[1].clone()]],
        ))],
    }
    .to_html();
    assert!(html.contains("<td>1515</td>"));
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gearbox_monitor"))
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!(
        "gearbox_monitor_report_{}_{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn campbell_writes_a_report_with_its_critical_speeds() {
    let out = tmp("campbell");
    let o = bin()
        .args(["campbell", "--speed-range", "1000:14000:8", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("report.html"));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let csv = std::fs::read_to_string(out.join("critical_speeds.csv")).unwrap();
    let speeds: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    assert!(!speeds.is_empty());
    // The table has every critical speed; the figure rings each at its speed.
    for n in &speeds {
        assert!(
            html.contains(&format!("<td>{n:.0}</td>")),
            "{n:.0} r/min in the table"
        );
    }
    let figs = page_figures(&html);
    assert_eq!(figs.len(), 1);
    let crit = figs[0]["data"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"] == "critical speed")
        .unwrap();
    let x = floats(&crit["x"]);
    assert_eq!(x.len(), speeds.len());
    for (a, b) in x.iter().zip(&speeds) {
        assert!((a - b).abs() < 1e-3, "{a} vs {b}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn replay_writes_a_report_with_its_alarms() {
    let out = tmp("replay");
    let input = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/sample.mcap");
    let o = bin()
        .args(["replay", "--input", input, "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    // Each alarm printed ("at 7.16 s, 6003 r/min: measured 1.824 µm > threshold 1.558 µm") is a
    // row of the alarms table.
    let alarms: Vec<&str> = stdout.lines().filter(|l| l.starts_with("  at ")).collect();
    assert!(!alarms.is_empty(), "{stdout}");
    for a in alarms {
        let t = a["  at ".len()..].split(' ').next().unwrap();
        assert!(html.contains(&format!("<td>{t}</td>")), "alarm at {t} s");
    }
    let figs = page_figures(&html);
    // Against time, against speed, and the early warning's residuals and statistics.
    assert_eq!(figs.len(), 3);
    let names: Vec<&str> = figs[2]["data"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|t| t["name"].as_str())
        .collect();
    for n in [
        "standardized residual",
        "S⁺ (up)",
        "−S⁻ (down)",
        "threshold h",
    ] {
        assert!(names.contains(&n), "{names:?}");
    }
    assert!(out.join("residual.svg").exists());
    let count = |name: &str| -> usize {
        figs[0]["data"]
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["name"] == name)
            .map_or(0, |t| floats(&t["x"]).len())
    };
    let predictions = std::fs::read_to_string(out.join("predictions.csv")).unwrap();
    assert_eq!(
        count("measured") + count("measured, alarm on"),
        predictions.lines().count() - 1,
        "every measurement drawn once"
    );
    let _ = std::fs::remove_dir_all(&out);
}
