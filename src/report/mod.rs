//! The interactive HTML report (`report.html`): the figures of the SVG plots as plotly.js charts
//! (hover values, zoom, pan, legend toggles) beside the summary tables the subcommands print, in one
//! self-contained page: plotly.js is embedded once, nothing is fetched when the page is viewed.
//! Display-only code, like `plot`: pure functions returning Strings (the CLI writes the file);
//! engineering units are fine here.

pub mod amplitude;
pub mod calibration;
pub mod campbell;
pub mod figure;
mod page;
pub mod polar;
pub mod replay;

pub use figure::Figure;

/// A table of strings; units belong in the header cells ("n [r/min]").
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// Caption above the table.
    pub caption: String,
    /// Column headers, with units.
    pub header: Vec<String>,
    /// Rows, each as long as the header.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// A table from a caption, headers and rows.
    pub fn new(caption: &str, header: &[&str], rows: Vec<Vec<String>>) -> Self {
        Table {
            caption: caption.to_string(),
            header: header.iter().map(|h| h.to_string()).collect(),
            rows,
        }
    }

    /// A two-column table of names and values.
    pub fn key_values(caption: &str, pairs: Vec<(String, String)>) -> Self {
        Table {
            caption: caption.to_string(),
            header: vec!["quantity".into(), "value".into()],
            rows: pairs.into_iter().map(|(k, v)| vec![k, v]).collect(),
        }
    }
}

/// One block of the page.
#[derive(Clone)]
pub enum Section {
    /// An interactive chart with its heading.
    Figure(Figure),
    /// A summary table.
    Table(Table),
    /// A paragraph of plain text.
    Paragraph(String),
    /// A heading that starts a new part of the page.
    Heading(String),
    /// Blocks side by side where the window is wide enough, stacked where it is not (a figure and
    /// its summary table).
    Row(Vec<Section>),
}

/// A report: a title and its sections, in order.
#[derive(Clone, Default)]
pub struct Report {
    /// Page title and top heading.
    pub title: String,
    /// The blocks of the page.
    pub sections: Vec<Section>,
}

impl Report {
    /// An empty report titled `title`.
    pub fn new(title: &str) -> Self {
        Report {
            title: title.to_string(),
            sections: Vec::new(),
        }
    }

    /// Appends a section.
    pub fn push(&mut self, s: Section) -> &mut Self {
        self.sections.push(s);
        self
    }

    /// Appends a figure.
    pub fn figure(&mut self, f: Figure) -> &mut Self {
        self.push(Section::Figure(f))
    }

    /// Appends a table.
    pub fn table(&mut self, t: Table) -> &mut Self {
        self.push(Section::Table(t))
    }

    /// Appends a paragraph.
    pub fn paragraph(&mut self, text: &str) -> &mut Self {
        self.push(Section::Paragraph(text.to_string()))
    }

    /// Appends a heading.
    pub fn heading(&mut self, text: &str) -> &mut Self {
        self.push(Section::Heading(text.to_string()))
    }

    /// Appends a figure with a table beside it.
    pub fn figure_with_table(&mut self, f: Figure, t: Table) -> &mut Self {
        self.push(Section::Row(vec![Section::Figure(f), Section::Table(t)]))
    }

    /// Every figure of the report, in page order (rows included).
    pub fn figures(&self) -> Vec<&Figure> {
        fn walk<'a>(s: &'a [Section], out: &mut Vec<&'a Figure>) {
            for x in s {
                match x {
                    Section::Figure(f) => out.push(f),
                    Section::Row(r) => walk(r, out),
                    _ => {}
                }
            }
        }
        let mut out = Vec::new();
        walk(&self.sections, &mut out);
        out
    }

    /// The whole page: one self-contained HTML document with plotly.js embedded once.
    pub fn to_html(&self) -> String {
        page::render(self)
    }
}
