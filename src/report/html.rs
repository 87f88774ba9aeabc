//! A self-contained HTML report: one file that opens in a browser offline (inline CSS, SVG
//! figures inline, no script, no external URL).
//!
//! Every piece of caller text (title, paragraphs, headings, cells, captions, raw JSON) is
//! escaped with [`escape_xml`], so it can never inject markup. The only markup taken from
//! outside is figure SVG, and only from this crate's own [`Figure`] and [`Grid`] (through
//! [`SvgSource`]), whose text is escaped in turn.

use super::plot::{Figure, Grid};
use super::{escape_xml, write_atomic, ReportError};
use std::fmt::Write;
use std::path::Path;

/// Something that renders to SVG markup produced by this crate.
pub trait SvgSource {
    /// The SVG document.
    fn svg(&self) -> Result<String, ReportError>;
}

impl SvgSource for Figure {
    fn svg(&self) -> Result<String, ReportError> {
        self.to_svg()
    }
}

impl SvgSource for Grid {
    fn svg(&self) -> Result<String, ReportError> {
        self.to_svg()
    }
}

/// A verdict badge in a table cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Badge {
    /// Green: the check passed / was certified.
    Pass,
    /// Red: the check failed / was refuted.
    Fail,
    /// Amber: could not be decided.
    Inconclusive,
    /// Grey: informational.
    Info,
}

impl Badge {
    fn class(self) -> &'static str {
        match self {
            Badge::Pass => "pass",
            Badge::Fail => "fail",
            Badge::Inconclusive => "inconclusive",
            Badge::Info => "info",
        }
    }
}

/// One table cell.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Cell {
    /// Left-aligned text.
    Text(String),
    /// A right-aligned number (tabular figures), with its display text.
    Num(String),
    /// A coloured badge with its text.
    Badge(Badge, String),
}

impl Cell {
    /// A text cell.
    pub fn text(s: impl Into<String>) -> Self {
        Cell::Text(s.into())
    }

    /// A number with `digits` significant digits (scientific notation below 10⁻³ or from
    /// 10⁶ on); non-finite values print as `NaN`, `+inf`, `-inf`.
    pub fn num(v: f64, digits: usize) -> Self {
        Cell::Num(format_sig(v, digits.clamp(1, 17)))
    }

    /// An integer.
    pub fn int(v: i64) -> Self {
        Cell::Num(v.to_string())
    }

    /// A badge.
    pub fn badge(b: Badge, s: impl Into<String>) -> Self {
        Cell::Badge(b, s.into())
    }
}

impl From<&str> for Cell {
    fn from(s: &str) -> Self {
        Cell::text(s)
    }
}
impl From<String> for Cell {
    fn from(s: String) -> Self {
        Cell::Text(s)
    }
}

/// `v` with `digits` significant digits (see [`Cell::num`]).
pub fn format_sig(v: f64, digits: usize) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 {
            "+inf".into()
        } else {
            "-inf".into()
        };
    }
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor() as i32;
    if !(-3..6).contains(&e) {
        format!("{:.*e}", digits.saturating_sub(1), v)
    } else {
        let decimals = (digits as i32 - 1 - e).max(0) as usize;
        format!("{v:.decimals$}")
    }
}

/// A table with a header row.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<Cell>>,
    caption: String,
}

impl Table {
    /// A table with this header.
    pub fn new<S: AsRef<str>>(header: &[S]) -> Self {
        Table {
            header: header.iter().map(|h| h.as_ref().to_owned()).collect(),
            rows: Vec::new(),
            caption: String::new(),
        }
    }

    /// A caption above the table.
    pub fn caption(mut self, s: impl Into<String>) -> Self {
        self.caption = s.into();
        self
    }

    /// Appends a row; errors when its length differs from the header's.
    pub fn row(&mut self, cells: Vec<Cell>) -> Result<&mut Self, ReportError> {
        if cells.len() != self.header.len() {
            return Err(ReportError::LengthMismatch {
                what: "table row",
                name: (self.rows.len() + 1).to_string(),
                expected: self.header.len(),
                got: cells.len(),
            });
        }
        self.rows.push(cells);
        Ok(self)
    }

    fn render(&self, s: &mut String) {
        s.push_str("<div class=\"table-wrap\"><table>\n");
        if !self.caption.is_empty() {
            let _ = writeln!(s, "<caption>{}</caption>", escape_xml(&self.caption));
        }
        s.push_str("<thead><tr>");
        for h in &self.header {
            let _ = write!(s, "<th scope=\"col\">{}</th>", escape_xml(h));
        }
        s.push_str("</tr></thead>\n<tbody>\n");
        for r in &self.rows {
            s.push_str("<tr>");
            for c in r {
                match c {
                    Cell::Text(t) => {
                        let _ = write!(s, "<td>{}</td>", escape_xml(t));
                    }
                    Cell::Num(t) => {
                        let _ = write!(s, "<td class=\"num\">{}</td>", escape_xml(t));
                    }
                    Cell::Badge(b, t) => {
                        let _ = write!(
                            s,
                            "<td><span class=\"badge {}\">{}</span></td>",
                            b.class(),
                            escape_xml(t)
                        );
                    }
                }
            }
            s.push_str("</tr>\n");
        }
        s.push_str("</tbody></table></div>\n");
    }
}

#[derive(Clone, Debug)]
enum Block {
    Section(String),
    Paragraph(String),
    Table(Table),
    Figure { svg: String, caption: String },
    Details { summary: String, body: String },
}

/// The report being built. Blocks appear in the order they are added; [`HtmlReport::section`]
/// starts a new `<section>` with a heading.
#[derive(Clone, Debug)]
pub struct HtmlReport {
    title: String,
    blocks: Vec<Block>,
}

const CSS: &str = "\
:root{--fg:#1d1d1f;--muted:#5f6368;--line:#d9dce1;--bg:#fff;--alt:#f6f7f9}\
*{box-sizing:border-box}\
body{margin:0;background:var(--bg);color:var(--fg);\
font:15px/1.5 'DejaVu Sans',system-ui,-apple-system,'Segoe UI',Roboto,Arial,sans-serif}\
main{max-width:1180px;margin:0 auto;padding:24px 28px 64px}\
h1{font-size:26px;margin:8px 0 16px}h2{font-size:20px;margin:36px 0 10px;\
padding-bottom:4px;border-bottom:1px solid var(--line)}\
p{margin:8px 0;max-width:80ch}\
.table-wrap{overflow-x:auto;margin:12px 0}\
table{border-collapse:collapse;font-size:13px}\
caption{text-align:left;color:var(--muted);padding:4px 0}\
th,td{padding:5px 10px;border-bottom:1px solid var(--line);text-align:left;vertical-align:top}\
thead th{background:var(--alt);border-bottom:2px solid #b9bec7;vertical-align:bottom}\
tbody tr:nth-child(even){background:#fafbfc}\
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}\
.badge{display:inline-block;padding:1px 8px;border-radius:10px;font-size:12px;font-weight:bold;\
letter-spacing:.02em}\
.badge.pass{background:#d7f2e3;color:#0b5d33}.badge.fail{background:#fbdada;color:#8a1111}\
.badge.inconclusive{background:#fdeccc;color:#7a4b00}.badge.info{background:#e8eaed;color:#3c4043}\
figure{margin:16px 0}figure svg{max-width:100%;height:auto;border:1px solid var(--line)}\
figcaption{color:var(--muted);font-size:14px;margin-top:4px;max-width:80ch}\
details{margin:12px 0;border:1px solid var(--line);border-radius:4px;padding:6px 10px}\
summary{cursor:pointer;font-weight:bold}\
pre{overflow-x:auto;font:12px/1.4 'DejaVu Sans Mono',ui-monospace,Menlo,Consolas,monospace}\
footer{color:var(--muted);font-size:12px;margin-top:40px}";

impl HtmlReport {
    /// An empty report with a title (the `<title>` and the `<h1>`).
    pub fn new(title: impl Into<String>) -> Self {
        HtmlReport {
            title: title.into(),
            blocks: Vec::new(),
        }
    }

    /// Starts a new section with this heading.
    pub fn section(&mut self, heading: impl Into<String>) -> &mut Self {
        self.blocks.push(Block::Section(heading.into()));
        self
    }

    /// A paragraph of plain text (escaped; blank lines are not interpreted).
    pub fn paragraph(&mut self, text: impl Into<String>) -> &mut Self {
        self.blocks.push(Block::Paragraph(text.into()));
        self
    }

    /// A table.
    pub fn table(&mut self, t: Table) -> &mut Self {
        self.blocks.push(Block::Table(t));
        self
    }

    /// A figure rendered now from `fig`, embedded inline, with a caption.
    pub fn figure(
        &mut self,
        fig: &dyn SvgSource,
        caption: impl Into<String>,
    ) -> Result<&mut Self, ReportError> {
        let svg = fig.svg()?;
        self.blocks.push(Block::Figure {
            svg,
            caption: caption.into(),
        });
        Ok(self)
    }

    /// A collapsed `<details>` block showing `body` verbatim (escaped), e.g. raw JSON.
    pub fn details(&mut self, summary: impl Into<String>, body: impl Into<String>) -> &mut Self {
        self.blocks.push(Block::Details {
            summary: summary.into(),
            body: body.into(),
        });
        self
    }

    /// The complete HTML document.
    pub fn to_html(&self) -> String {
        let mut s = String::with_capacity(256 * 1024);
        let t = escape_xml(&self.title);
        let _ = write!(
            s,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <title>{t}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<main>\n<h1>{t}</h1>\n"
        );
        let mut open = false;
        for b in &self.blocks {
            match b {
                Block::Section(h) => {
                    if open {
                        s.push_str("</section>\n");
                    }
                    let _ = writeln!(s, "<section>\n<h2>{}</h2>", escape_xml(h));
                    open = true;
                }
                Block::Paragraph(p) => {
                    let _ = writeln!(s, "<p>{}</p>", escape_xml(p));
                }
                Block::Table(tb) => tb.render(&mut s),
                Block::Figure { svg, caption } => {
                    s.push_str("<figure>\n");
                    s.push_str(svg.trim_end());
                    if !caption.is_empty() {
                        let _ = write!(s, "\n<figcaption>{}</figcaption>", escape_xml(caption));
                    }
                    s.push_str("\n</figure>\n");
                }
                Block::Details { summary, body } => {
                    let _ = writeln!(
                        s,
                        "<details>\n<summary>{}</summary>\n<pre>{}</pre>\n</details>",
                        escape_xml(summary),
                        escape_xml(body)
                    );
                }
            }
        }
        if open {
            s.push_str("</section>\n");
        }
        let _ = write!(
            s,
            "<footer>Generated by gtrack {}. Self-contained: no scripts, no external \
             resources.</footer>\n</main>\n</body>\n</html>\n",
            env!("CARGO_PKG_VERSION")
        );
        s
    }

    /// Writes the document to `path` with [`write_atomic`].
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), ReportError> {
        write_atomic(path, self.to_html().as_bytes())
    }
}
