//! One interactive figure and the pieces every figure builder shares: colours, axes, layout,
//! filled bands and hover text.

use plotly::color::{Rgb, Rgba};
use plotly::common::{DashType, Fill, HoverOn, Line, Mode, Title};
use plotly::layout::{Axis, AxisType, HoverMode, Layout, Legend, Margin};
use plotly::{Configuration, Plot, Scatter};
use plotters::style::RGBColor;

/// A plotly chart with the heading shown above it.
#[derive(Clone)]
pub struct Figure {
    /// Heading above the chart.
    pub heading: String,
    /// The chart: traces, layout, configuration (boxed: a plot is large beside a table).
    pub plot: Box<Plot>,
    /// Height of the chart on the page [display px].
    pub height: u32,
}

impl Figure {
    /// A figure of `plot` under `heading`, `height` display pixels tall.
    pub fn new(heading: &str, plot: Plot, height: u32) -> Self {
        Figure {
            heading: heading.to_string(),
            plot: Box::new(plot),
            height,
        }
    }

    /// The plotly JSON of the chart (`data`, `layout`, `config`).
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_str(&self.plot.to_json()).unwrap_or(serde_json::Value::Null)
    }

    /// The names of its traces, in drawing order.
    pub fn trace_names(&self) -> Vec<String> {
        self.json()["data"]
            .as_array()
            .map(|d| {
                d.iter()
                    .map(|t| t["name"].as_str().unwrap_or("").to_string())
                    .collect()
            })
            .unwrap_or_default()
    }
}

/// A plotters colour as a plotly one.
pub fn rgb(c: RGBColor) -> Rgb {
    Rgb::new(c.0, c.1, c.2)
}

/// A plotters colour with opacity `a` as a plotly one.
pub fn rgba(c: RGBColor, a: f64) -> Rgba {
    Rgba::new(c.0, c.1, c.2, a)
}

/// The colours of the SVG plots.
pub const BLUE: RGBColor = RGBColor(31, 119, 180);
/// The colours of the SVG plots.
pub const RED: RGBColor = RGBColor(214, 39, 40);
/// The colours of the SVG plots.
pub const GREEN: RGBColor = RGBColor(44, 160, 44);
/// The colours of the SVG plots.
pub const ORANGE: RGBColor = RGBColor(255, 127, 14);
/// The colours of the SVG plots.
pub const GREY: RGBColor = RGBColor(90, 90, 90);
/// The colours of the SVG plots.
pub const BLACK: RGBColor = RGBColor(0, 0, 0);

/// A linear axis titled `title` (with its unit).
pub fn linear_axis(title: &str) -> Axis {
    Axis::new()
        .title(Title::from(title))
        .type_(AxisType::Linear)
        .show_grid(true)
        .zero_line(false)
        .auto_margin(true)
}

/// A logarithmic axis titled `title` (with its unit).
pub fn log_axis(title: &str) -> Axis {
    linear_axis(title).type_(AxisType::Log)
}

/// The layout every figure starts from: title, closest-point hover, the legend on the right.
pub fn base_layout(title: &str) -> Layout {
    Layout::new()
        .title(Title::from(title))
        .hover_mode(HoverMode::Closest)
        .legend(Legend::new().x(1.02).y(1.0))
        .margin(Margin::new().left(70).right(20).top(50).bottom(60))
}

/// A plot of `layout` with the page's configuration: responsive width, scroll zoom, no plotly logo
/// (its link would be the page's only external reference).
pub fn plot_with(layout: Layout) -> Plot {
    let mut p = Plot::new();
    p.set_layout(layout);
    p.set_configuration(
        Configuration::new()
            .responsive(true)
            .scroll_zoom(true)
            .display_logo(false),
    );
    p
}

/// The unit in brackets at the end of an axis label ("pinion speed [r/min]" → "r/min"); empty
/// without one.
pub fn unit_of(label: &str) -> &str {
    match (label.rfind('['), label.rfind(']')) {
        (Some(a), Some(b)) if a < b => &label[a + 1..b],
        _ => "",
    }
}

/// A hover template: `lines` joined by line breaks, `name` in the side box.
pub fn hover(lines: &[&str]) -> String {
    format!("{}<extra>%{{fullData.name}}</extra>", lines.join("<br>"))
}

/// A line trace named `name`.
pub fn line(
    name: &str,
    x: Vec<f64>,
    y: Vec<f64>,
    color: RGBColor,
    width: f64,
    dashed: bool,
) -> Box<Scatter<f64, f64>> {
    let mut l = Line::new().color(rgb(color)).width(width);
    if dashed {
        l = l.dash(DashType::Dash);
    }
    Scatter::new(x, y).name(name).mode(Mode::Lines).line(l)
}

/// A filled band between `lower` and `upper` over `x` as one closed polygon (one trace, one legend
/// entry); vertices that a log axis cannot show (≤ 0 or not finite) are left out when `log`.
/// Hovering a vertex says which edge it is, with the units `x_unit` and `y_unit`.
#[allow(clippy::too_many_arguments)]
pub fn band(
    name: &str,
    x: &[f64],
    lower: &[f64],
    upper: &[f64],
    color: RGBColor,
    alpha: f64,
    log: bool,
    (x_unit, y_unit): (&str, &str),
) -> Box<Scatter<f64, f64>> {
    let ok = |v: f64| v.is_finite() && (!log || v > 0.0);
    let mut px = Vec::new();
    let mut py = Vec::new();
    let mut text = Vec::new();
    for (&xi, &yi) in x.iter().zip(upper) {
        if xi.is_finite() && ok(yi) {
            px.push(xi);
            py.push(yi);
            text.push("upper");
        }
    }
    for (&xi, &yi) in x.iter().zip(lower).rev() {
        if xi.is_finite() && ok(yi) {
            px.push(xi);
            py.push(yi);
            text.push("lower");
        }
    }
    let tpl = hover(&[
        "%{text}",
        &format!("%{{x:.5g}} {x_unit}"),
        &format!("%{{y:.4g}} {y_unit}"),
    ]);
    Scatter::new(px, py)
        .name(name)
        .mode(Mode::Lines)
        .fill(Fill::ToSelf)
        .fill_color(rgba(color, alpha))
        .line(Line::new().color(rgba(color, alpha.max(0.5))).width(0.5))
        .hover_on(HoverOn::Points)
        .text_array(text.into_iter().map(String::from).collect())
        .hover_template(tpl)
}

/// The smallest and largest finite values of `v`; `(0, 1)` without any.
pub fn finite_span(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (a, b) = v
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if a <= b {
        (a, b)
    } else {
        (0.0, 1.0)
    }
}

/// Vertical segments at each of `xs` from `y0` to `y1`, as one trace (NaN between segments).
pub fn vertical_lines(xs: &[f64], (y0, y1): (f64, f64)) -> (Vec<f64>, Vec<f64>) {
    let mut x = Vec::with_capacity(3 * xs.len());
    let mut y = Vec::with_capacity(3 * xs.len());
    for &t in xs {
        x.extend([t, t, f64::NAN]);
        y.extend([y0, y1, f64::NAN]);
    }
    (x, y)
}
