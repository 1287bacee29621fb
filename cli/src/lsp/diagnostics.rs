//! The compiler's diagnostics as LSP diagnostics: the primary label gives the
//! range, the secondary labels become related locations (the other span of
//! a duplicate, the pattern of a cycle), the help line follows the message.
//! A deadlock counterexample adds one related location per action, in order.

use super::index::{Encoding, LineIndex};
use ctool_compiler::deadlock::{self, Analysis, Counterexample};
use ctool_compiler::model::Tool;
use ctool_grammar::ast::Span;
use ctool_grammar::{Diagnostic, Severity};
use lsp_types::{
    DiagnosticRelatedInformation, DiagnosticSeverity, DiagnosticTag, Location, NumberOrString, Range, Uri,
};

/// The source name LSP clients show next to each diagnostic.
pub const SOURCE: &str = "ctool";

/// Codes whose finding is code that does nothing (shown faded by editors).
const UNNECESSARY: &[&str] =
    &["ctool::check::unused-module", "ctool::check::unused-action", "ctool::deadlock::unused-pattern"];

/// What a conversion needs to know about the document.
#[derive(Clone, Copy)]
pub struct Target<'a> {
    /// The document.
    pub uri: &'a Uri,
    /// Its text.
    pub text: &'a str,
    /// Its line index.
    pub index: &'a LineIndex,
    /// The negotiated position encoding.
    pub encoding: Encoding,
}

impl Target<'_> {
    /// The range of a byte span.
    pub fn range(&self, span: Span) -> Range {
        self.index.range(self.text, span.start, span.end, self.encoding)
    }

    fn location(&self, span: Span) -> Location {
        Location { uri: self.uri.clone(), range: self.range(span) }
    }
}

fn severity(s: Severity) -> DiagnosticSeverity {
    match s {
        Severity::Error => DiagnosticSeverity::ERROR,
        Severity::Warning => DiagnosticSeverity::WARNING,
        Severity::Advice => DiagnosticSeverity::INFORMATION,
    }
}

/// One diagnostic. `extra` is appended to the related locations.
pub fn convert(d: &Diagnostic, t: Target<'_>, extra: Vec<DiagnosticRelatedInformation>) -> lsp_types::Diagnostic {
    let primary = d.labels.iter().find(|l| l.primary).or(d.labels.first());
    let range = t.range(primary.map_or(Span::default(), |l| l.span));
    let mut message = d.message.clone();
    if let Some(l) = primary.filter(|l| !l.message.is_empty()) {
        message.push_str(": ");
        message.push_str(&l.message);
    }
    if let Some(h) = &d.help {
        message.push_str("\nhelp: ");
        message.push_str(h);
    }
    let mut related: Vec<DiagnosticRelatedInformation> = d
        .labels
        .iter()
        .filter(|l| primary.is_none_or(|p| !std::ptr::eq(*l, p)))
        .map(|l| DiagnosticRelatedInformation {
            location: t.location(l.span),
            message: if l.message.is_empty() { d.message.clone() } else { l.message.clone() },
        })
        .collect();
    related.extend(extra);
    lsp_types::Diagnostic {
        range,
        severity: Some(severity(d.severity)),
        code: Some(NumberOrString::String(d.code.clone())),
        code_description: None,
        source: Some(SOURCE.to_string()),
        message,
        related_information: (!related.is_empty()).then_some(related),
        tags: UNNECESSARY.contains(&d.code.as_str()).then(|| vec![DiagnosticTag::UNNECESSARY]),
        data: None,
    }
}

/// Every diagnostic of a compile (no counterexamples there).
pub fn convert_all<'a>(diags: impl IntoIterator<Item = &'a Diagnostic>, t: Target<'_>) -> Vec<lsp_types::Diagnostic> {
    diags.into_iter().map(|d| convert(d, t, Vec::new())).collect()
}

/// The actions of a counterexample as related locations, numbered as in the
/// help text, each at the reach clause target that enables it.
fn steps(tool: &Tool, cex: &Counterexample, t: Target<'_>) -> Vec<DiagnosticRelatedInformation> {
    cex.steps
        .iter()
        .enumerate()
        .filter_map(|(i, s)| {
            let a = tool.actions.get(s.action as usize)?;
            Some(DiagnosticRelatedInformation {
                location: t.location(a.span),
                message: format!("counterexample action {}: {}", i + 1, deadlock::report::step_text(tool, s)),
            })
        })
        .collect()
}

/// The diagnostics of a deadlock analysis. A diagnostic about a
/// counterexample keeps its labels that are not on the path (the patterns
/// that forbid a pick in the final state) and gets the path as related
/// locations in order.
pub fn convert_analysis(tool: &Tool, a: &Analysis, t: Target<'_>) -> Vec<lsp_types::Diagnostic> {
    use ctool_compiler::codes::deadlock as codes;
    let mut cexs = a.counterexamples();
    a.diagnostics
        .iter()
        .map(|d| {
            let is_cex = [codes::REACHABLE, codes::STUCK_WAFER, codes::BLOCKED].contains(&d.code.as_str());
            match is_cex.then(|| cexs.next()).flatten() {
                Some(cex) => {
                    let on_path: Vec<Span> =
                        cex.steps.iter().filter_map(|s| tool.actions.get(s.action as usize)).map(|a| a.span).collect();
                    let mut d = d.clone();
                    let primary = d.primary_span();
                    d.labels.retain(|l| l.primary || !on_path.contains(&l.span) || Some(l.span) == primary);
                    convert(&d, t, steps(tool, cex, t))
                }
                None => convert(d, t, Vec::new()),
            }
        })
        .collect()
}
