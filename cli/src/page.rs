//! The HTML shell of the pages `ctoolc` writes (`gantt`, `plot` and `report`
//! with an `.html` output): one self-contained page (no network, no
//! libraries) with a shared stylesheet and script, helpers for the body's
//! headings and notes, and where the text goes.

use crate::svg::escape_into;
use std::fmt::Write as _;
use std::path::Path;

/// The stylesheet of every page: text, headings, notes, tables and
/// side-by-side charts (`div.pair`).
pub const CSS: &str = concat!(
    "body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;margin:16px;color:#222;background:#fff}\n",
    "h1{font-size:20px}h2{font-size:17px;margin-top:28px}p.note{color:#555;font-size:13px}\n",
    "svg{max-width:100%;height:auto;display:block}\n",
    "table{border-collapse:collapse;font-size:13px}td,th{padding:3px 10px;border-bottom:1px solid #ddd;text-align:right}td:first-child,th:first-child,.t{text-align:left}\n",
    ".pair{display:grid;grid-template-columns:repeat(auto-fit,minmax(820px,1fr));gap:16px}pre{font-size:12px;background:#f6f6f6;padding:8px;overflow-x:auto}\n",
);

/// The inline script of every page: hovering a bar of a Gantt chart
/// highlights every bar of its wafer (pages without charts carry it too:
/// the report holds charts, and one shell keeps the pages alike).
pub const HIGHLIGHT_JS: &str = r#"document.querySelectorAll('svg.gantt').forEach(function (svg) {
  svg.addEventListener('mouseover', function (e) {
    var w = e.target.getAttribute && e.target.getAttribute('data-w');
    if (!w) return;
    svg.classList.add('focus');
    svg.querySelectorAll('[data-w="' + w + '"]').forEach(function (el) { el.classList.add('hl'); });
  });
  svg.addEventListener('mouseout', function () {
    svg.classList.remove('focus');
    svg.querySelectorAll('.hl').forEach(function (el) { el.classList.remove('hl'); });
  });
});"#;

/// A self-contained HTML page: `body` (HTML: headings, tables, SVG
/// fragments) under `title`, with [`CSS`] and [`HIGHLIGHT_JS`].
pub fn html_page(title: &str, body: &str) -> String {
    let mut o = String::with_capacity(body.len() + 2048);
    o.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>");
    escape_into(&mut o, title);
    o.push_str("</title>\n");
    style(&mut o, CSS);
    o.push_str("</head>\n<body>\n");
    o.push_str(body);
    o.push('\n');
    script(&mut o, HIGHLIGHT_JS);
    o.push_str("</body>\n</html>\n");
    o
}

/// Appends a `<style>` element.
fn style(o: &mut String, css: &str) {
    o.push_str("<style>\n");
    o.push_str(css);
    o.push_str("</style>\n");
}

/// Appends a `<script>` element.
fn script(o: &mut String, js: &str) {
    o.push_str("<script>\n");
    o.push_str(js);
    o.push_str("\n</script>\n");
}

/// Appends a heading (or any element of plain text): `<tag>text</tag>`, the
/// text escaped.
pub fn heading(o: &mut String, tag: &str, text: &str) {
    let _ = write!(o, "<{tag}>");
    escape_into(o, text);
    let _ = writeln!(o, "</{tag}>");
}

/// Appends a note: a `<p class="note">` around `html` (not escaped).
pub fn note(o: &mut String, html: &str) {
    o.push_str("<p class=\"note\">");
    o.push_str(html);
    o.push_str("</p>\n");
}

/// Whether an output path asks for a page (`.html` or `.htm`) rather than SVG.
pub fn is_html(output: Option<&Path>) -> bool {
    output.is_some_and(|p| p.extension().is_some_and(|e| e == "html" || e == "htm"))
}
