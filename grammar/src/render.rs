//! Rendering of diagnostics with miette, for terminals and for snapshots.
//!
//! Bounded on any input: the source is indexed once (miette's own lookup
//! scans the file from its start for every diagnostic, quadratic on large
//! files), at most [`MAX_SHOWN`] diagnostics are rendered (then a count of
//! the rest), long messages and labels are shortened, and a diagnostic
//! whose source lines are very long is shown without its source excerpt.

use crate::ast::{LineIndex, Span};
use crate::{Diagnostic, Diagnostics, Severity};
use miette::{
    GraphicalReportHandler, GraphicalTheme, MietteError, MietteSpanContents, SourceCode, SourceSpan, SpanContents,
};
use serde::Serialize;
use std::sync::Arc;

/// Diagnostics rendered per file; the rest are counted.
pub const MAX_SHOWN: usize = 50;
/// Longest message or label shown, in characters.
const MAX_TEXT: usize = 1_000;
/// Longest help text shown, in characters (a counterexample's path is long).
const MAX_HELP: usize = 20_000;
/// Longest source line shown in an excerpt, in bytes.
const MAX_LINE: usize = 2_000;
/// Context lines miette shows around a label.
const CONTEXT: usize = 1;

/// A source file indexed by lines, read by miette in O(log n) per label.
#[derive(Debug)]
struct Indexed {
    name: String,
    src: Arc<str>,
    index: LineIndex,
}

impl Indexed {
    /// True when every line that an excerpt of `d` would show is short.
    fn short_lines(&self, d: &Diagnostic) -> bool {
        d.labels.iter().all(|l| {
            let first = self.index.line(l.span.start).saturating_sub(CONTEXT);
            let last = (self.index.line(l.span.end.max(l.span.start)) + CONTEXT).min(self.index.lines() - 1);
            (first..=last).all(|k| {
                let a = self.index.line_start(k, &self.src);
                let b = self.index.line_start(k + 1, &self.src);
                b - a <= MAX_LINE
            })
        })
    }
}

impl SourceCode for Indexed {
    fn read_span<'a>(
        &'a self,
        span: &SourceSpan,
        before: usize,
        after: usize,
    ) -> Result<Box<dyn SpanContents<'a> + 'a>, MietteError> {
        // miette's own reader on a window of whole lines around the span
        // (the same bytes it would look at), then the window's position in
        // the file added back: the same excerpt, without reading the file
        // from its start.
        let start = span.offset();
        let end = (start + span.len()).saturating_sub(1).max(start);
        let first = self.index.line(start).saturating_sub(before);
        let last = self.index.line(end.min(self.src.len())) + after + 2;
        let ws = self.index.line_start(first, &self.src);
        let we = self.index.line_start(last, &self.src).max(ws);
        let window = &self.src.as_bytes()[ws..we];
        if start < ws || start > we {
            return Err(MietteError::OutOfBounds);
        }
        let local = SourceSpan::new((start - ws).into(), span.len());
        let c = window.read_span(&local, before, after)?;
        let (data, off, len) = (c.data(), c.span().offset(), c.span().len());
        // miette counts the lines from the start of what it read.
        let contents = MietteSpanContents::new_named(
            self.name.clone(),
            &self.src.as_bytes()[ws + off..ws + off + len],
            SourceSpan::new((ws + off).into(), len),
            c.line() + first,
            c.column(),
            c.line_count() + first,
        )
        .with_language("ctool");
        debug_assert_eq!(contents.data(), data);
        Ok(Box::new(contents))
    }
}

/// `text` shortened to `max` characters.
fn clip_to(text: &str, max: usize) -> String {
    if text.len() <= max || text.chars().count() <= max {
        return text.to_string();
    }
    let head: String = text.chars().take(max).collect();
    format!("{head}… ({} characters in all)", text.chars().count())
}

fn clip(text: &str) -> String {
    clip_to(text, MAX_TEXT)
}

fn clip_help(text: &str) -> String {
    clip_to(text, MAX_HELP)
}

/// A copy of `d` with its texts shortened; without labels when `excerpt` is false.
fn bounded(d: &Diagnostic, excerpt: bool) -> Diagnostic {
    let mut d = d.clone();
    d.message = clip(&d.message);
    d.help = d.help.as_deref().map(clip_help);
    if excerpt {
        for l in &mut d.labels {
            l.message = clip(&l.message);
        }
    } else {
        d.labels.clear();
    }
    d
}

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

fn render_with(diag: &Diagnostic, source: &Arc<Indexed>, style: Style) -> String {
    let theme = if style.color { GraphicalTheme::unicode() } else { GraphicalTheme::unicode_nocolor() };
    let handler = GraphicalReportHandler::new_themed(theme).with_width(style.width).with_context_lines(CONTEXT);
    let excerpt = source.short_lines(diag);
    let mut d = bounded(diag, excerpt);
    if !excerpt {
        // Say where it is and what its labels say, since the excerpt
        // (and with it every label) is left out.
        let primary = diag.labels.iter().position(|l| l.primary).unwrap_or(0);
        let mut lines: Vec<String> = Vec::new();
        for (i, l) in diag.labels.iter().enumerate() {
            let (line, col) = source.index.line_col(&source.src, l.span.start);
            let what = if l.message.is_empty() { String::new() } else { format!(": {}", clip(&l.message)) };
            let note = if i == primary { " (the source line is too long to show)" } else { "" };
            lines.push(format!("at {}:{line}:{col}{what}{note}", source.name));
        }
        if primary > 0 && primary < lines.len() {
            let first = lines.remove(primary);
            lines.insert(0, first);
        }
        if !lines.is_empty() {
            let at = lines.join("\n");
            d.help = Some(match d.help {
                Some(h) => format!("{h}\n{at}"),
                None => at,
            });
        }
    }
    let report = miette::Report::new(d).with_source_code(Arc::clone(source));
    let mut out = String::new();
    handler.render_report(&mut out, report.as_ref()).expect("writing to a String cannot fail");
    out
}

fn indexed(file_name: &str, src: &str) -> Arc<Indexed> {
    Arc::new(Indexed { name: file_name.to_string(), src: Arc::from(src), index: LineIndex::new(src) })
}

/// Renders one diagnostic against its source file.
pub fn render(diag: &Diagnostic, file_name: &str, src: &str, style: Style) -> String {
    render_with(diag, &indexed(file_name, src), style)
}

/// Renders the diagnostics, errors and warnings in the order found: the
/// first [`MAX_SHOWN`], then a line counting the rest.
pub fn render_all(diags: &Diagnostics, file_name: &str, src: &str, style: Style) -> String {
    let source = indexed(file_name, src);
    let mut parts: Vec<String> = diags.iter().take(MAX_SHOWN).map(|d| render_with(d, &source, style)).collect();
    let rest: Vec<&Diagnostic> = diags.iter().skip(MAX_SHOWN).collect();
    if !rest.is_empty() {
        let errors = rest.iter().filter(|d| d.is_error()).count();
        parts.push(format!(
            "… and {} more diagnostic{} not shown ({errors} error{}, {} warning{} or advice); fix the first ones and check again\n",
            rest.len(),
            if rest.len() == 1 { "" } else { "s" },
            if errors == 1 { "" } else { "s" },
            rest.len() - errors,
            if rest.len() - errors == 1 { "" } else { "s" },
        ));
    }
    parts.join("\n")
}

pub use crate::ast::line_col;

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
        JsonDiagnostic::with_index(d, src, &LineIndex::new(src))
    }

    /// As [`JsonDiagnostic::new`] with an index of `src` built once.
    pub fn with_index(d: &Diagnostic, src: &str, index: &LineIndex) -> Self {
        JsonDiagnostic {
            code: d.code.clone(),
            severity: match d.severity {
                Severity::Error => "error",
                Severity::Warning => "warning",
                Severity::Advice => "advice",
            },
            message: clip(&d.message),
            help: d.help.as_deref().map(clip_help),
            labels: d
                .labels
                .iter()
                .map(|l| {
                    let Span { start, end } = l.span;
                    let (line, column) = index.line_col(src, start);
                    JsonLabel { message: clip(&l.message), line, column, span: [start, end], primary: l.primary }
                })
                .collect(),
        }
    }
}
