//! The page around the figures: HTML, CSS and the one embedded copy of plotly.js.

use std::fmt::Write as _;

use super::{Report, Section, Table};

/// Readable and plain: system fonts, a light grid, tables in monospace digits.
const CSS: &str = "
body { font-family: system-ui, -apple-system, 'Segoe UI', Roboto, sans-serif; margin: 1.5rem auto;
       max-width: 1500px; padding: 0 1rem; color: #222; background: #fff; line-height: 1.4; }
h1 { font-size: 1.5rem; margin-bottom: 0.3rem; }
h2 { font-size: 1.2rem; margin: 1.6rem 0 0.5rem; border-bottom: 1px solid #ddd; }
h3 { font-size: 1rem; margin: 0.4rem 0; }
p { max-width: 75rem; }
.row { display: flex; flex-wrap: wrap; gap: 1.2rem; align-items: flex-start; }
.row > .figure { flex: 1 1 640px; min-width: 0; }
.row > .table { flex: 0 1 auto; max-width: 100%; }
.figure { margin: 0.8rem 0; }
.plot { width: 100%; border: 1px solid #e4e4e4; border-radius: 4px; }
.table { margin: 0.8rem 0; overflow-x: auto; }
table { border-collapse: collapse; font-size: 0.88rem; font-variant-numeric: tabular-nums; }
caption { text-align: left; font-weight: 600; padding: 0.2rem 0; }
th, td { border: 1px solid #ddd; padding: 0.2rem 0.5rem; text-align: right; white-space: nowrap; }
th { background: #f3f5f8; }
td:first-child, th:first-child { text-align: left; }
tr:nth-child(even) td { background: #fafbfc; }
footer { margin-top: 2rem; font-size: 0.8rem; color: #777; }
";

/// plotly.js alone, as one `<script>` element: the crate's embedded sources without MathJax,
/// which no figure here needs.
fn plotly_script() -> String {
    let all = plotly::Plot::offline_js_sources();
    let end = all
        .find("</script>")
        .map_or(all.len(), |i| i + "</script>".len());
    all[..end].trim_start().to_string()
}

/// Each chart is drawn while the page is parsed, before the tables beside it exist; once the page
/// has its final layout, every chart is fitted to its box (window resizes are plotly's own).
const FIT_ON_LOAD: &str = "<script>window.addEventListener('load', function () {\n  \
    document.querySelectorAll('.js-plotly-plot').forEach(function (d) { Plotly.Plots.resize(d); });\n\
    });</script>";

/// `s` with the five HTML special characters escaped.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// The page of `r`.
pub fn render(r: &Report) -> String {
    let mut body = String::new();
    let mut n = 0;
    for s in &r.sections {
        section(&mut body, s, &mut n);
    }
    format!(
        "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{title}</title>\n<style>{CSS}</style>\n{js}\n</head>\n<body>\n<h1>{title}</h1>\n\
         {body}{FIT_ON_LOAD}\n<footer>gearbox_monitor {version}: interactive report (plotly.js embedded; works \
         offline). Hover for values, drag to zoom, double-click to reset, click a legend entry to \
         hide its trace.</footer>\n</body>\n</html>\n",
        title = escape(&r.title),
        js = plotly_script(),
        version = env!("CARGO_PKG_VERSION"),
    )
}

fn section(out: &mut String, s: &Section, n: &mut usize) {
    match s {
        Section::Figure(f) => {
            *n += 1;
            let id = format!("figure-{n}");
            let _ = write!(
                out,
                "<div class=\"figure\">\n<h3>{}</h3>\n<div class=\"plot\" style=\"height:{}px\">{}</div>\n</div>\n",
                escape(&f.heading),
                f.height,
                f.plot.to_inline_html(Some(&id))
            );
        }
        Section::Table(t) => table(out, t),
        Section::Paragraph(p) => {
            let _ = writeln!(out, "<p>{}</p>", escape(p));
        }
        Section::Heading(h) => {
            let _ = writeln!(out, "<h2>{}</h2>", escape(h));
        }
        Section::Row(items) => {
            out.push_str("<div class=\"row\">\n");
            for x in items {
                section(out, x, n);
            }
            out.push_str("</div>\n");
        }
    }
}

fn table(out: &mut String, t: &Table) {
    out.push_str("<div class=\"table\"><table>\n");
    if !t.caption.is_empty() {
        let _ = writeln!(out, "<caption>{}</caption>", escape(&t.caption));
    }
    out.push_str("<thead><tr>");
    for h in &t.header {
        let _ = write!(out, "<th>{}</th>", escape(h));
    }
    out.push_str("</tr></thead>\n<tbody>\n");
    for row in &t.rows {
        out.push_str("<tr>");
        for c in row {
            let _ = write!(out, "<td>{}</td>", escape(c));
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</tbody></table></div>\n");
}
