//! Rendering of diagnostics with miette, for terminals and for snapshots.

use ctool_grammar::ast::Span;
use ctool_grammar::{Diagnostic, Diagnostics, Severity};
use miette::{GraphicalReportHandler, GraphicalTheme, NamedSource};
use serde::Serialize;

/// How to render.
#[derive(Clone, Copy, Debug)]
pub struct Style {
    /// ANSI colours.
    pub color: bool,
    /// Wrap width in columns.
    pub width: usize,
}

impl Style {
    /// No colour, fixed width: what the snapshot tests use.
    pub const PLAIN: Style = Style { color: false, width: 100 };
}

/// Renders one diagnostic against its source file.
pub fn render(diag: &Diagnostic, file_name: &str, src: &str, style: Style) -> String {
    let theme = if style.color { GraphicalTheme::unicode() } else { GraphicalTheme::unicode_nocolor() };
    let handler = GraphicalReportHandler::new_themed(theme).with_width(style.width);
    let report = miette::Report::new(diag.clone())
        .with_source_code(NamedSource::new(file_name, src.to_string()).with_language("ctool"));
    let mut out = String::new();
    handler.render_report(&mut out, report.as_ref()).expect("writing to a String cannot fail");
    out
}

/// Renders every diagnostic, errors and warnings in the order found.
pub fn render_all(diags: &Diagnostics, file_name: &str, src: &str, style: Style) -> String {
    diags.iter().map(|d| render(d, file_name, src, style)).collect::<Vec<_>>().join("\n")
}

pub use ctool_grammar::ast::line_col;

/// A diagnostic as JSON for `--format json`.
#[derive(Serialize)]
pub struct JsonDiagnostic {
    /// Stable code.
    pub code: String,
    /// `error`, `warning` or `advice`.
    pub severity: &'static str,
    /// Summary.
    pub message: String,
    /// How to fix it.
    pub help: Option<String>,
    /// Labelled locations.
    pub labels: Vec<JsonLabel>,
}

/// A labelled location in JSON.
#[derive(Serialize)]
pub struct JsonLabel {
    /// Label text.
    pub message: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// Byte range.
    pub span: [usize; 2],
    /// The primary label.
    pub primary: bool,
}

impl JsonDiagnostic {
    /// Converts a diagnostic, resolving spans to lines and columns.
    pub fn new(d: &Diagnostic, src: &str) -> Self {
        JsonDiagnostic {
            code: d.code.clone(),
            severity: match d.severity {
                Severity::Error => "error",
                Severity::Warning => "warning",
                Severity::Advice => "advice",
            },
            message: d.message.clone(),
            help: d.help.clone(),
            labels: d
                .labels
                .iter()
                .map(|l| {
                    let Span { start, end } = l.span;
                    let (line, column) = line_col(src, start);
                    JsonLabel { message: l.message.clone(), line, column, span: [start, end], primary: l.primary }
                })
                .collect(),
        }
    }
}
