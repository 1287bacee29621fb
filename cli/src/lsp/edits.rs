//! Edits: formatting (what `ctoolc fmt` prints) and the code action that
//! pastes the deadlock patterns `ctoolc check --suggest` proposes. Both
//! compute the new text and send the one edit that covers what differs, so
//! the editor keeps the cursor and undo history of the unchanged parts.

use super::document::{DeadlockState, Document};
use super::index::Encoding;
use ctool_compiler::deadlock::suggest;
use lsp_types::{CodeAction, CodeActionKind, Diagnostic, NumberOrString, TextEdit, WorkspaceEdit};
use std::collections::HashMap;

/// Why a document cannot be formatted.
#[derive(Debug, thiserror::Error)]
pub enum FormatError {
    /// The text does not parse.
    #[error("the document has syntax errors; fix them to format it")]
    Syntax,
}

/// The smallest edit that turns `old` into `new`: the common prefix and
/// suffix are kept (at character boundaries). `None` when they are equal.
pub fn minimal_edit(doc: &Document, new: &str, enc: Encoding) -> Option<TextEdit> {
    let old: &str = &doc.text;
    if old == new {
        return None;
    }
    let (a, b) = (old.as_bytes(), new.as_bytes());
    let mut pre = a.iter().zip(b).take_while(|(x, y)| x == y).count();
    while !(old.is_char_boundary(pre) && new.is_char_boundary(pre)) {
        pre -= 1;
    }
    let max_suf = (a.len() - pre).min(b.len() - pre);
    let mut suf = a.iter().rev().zip(b.iter().rev()).take(max_suf).take_while(|(x, y)| x == y).count();
    while !(old.is_char_boundary(a.len() - suf) && new.is_char_boundary(b.len() - suf)) {
        suf -= 1;
    }
    Some(TextEdit {
        range: doc.index.range(old, pre, a.len() - suf, enc),
        new_text: new[pre..b.len() - suf].to_string(),
    })
}

/// The edits of `textDocument/formatting`.
pub fn format(doc: &Document, enc: Encoding) -> Result<Vec<TextEdit>, FormatError> {
    let file = doc.file.as_ref().ok_or(FormatError::Syntax)?;
    let formatted = ctool_grammar::format(file, &doc.text);
    Ok(minimal_edit(doc, &formatted, enc).into_iter().collect())
}

/// The code action title.
pub const SUGGEST_TITLE: &str = "Insert the deadlock patterns `ctoolc check --suggest` proposes";

/// The quick fix for a document whose analysis proposes patterns: it pastes
/// them before the closing brace of the tool, as `check --suggest` says.
/// Nothing before the analysis and suggestion of this version are done.
pub fn suggest_action(doc: &Document, enc: Encoding, context: &[Diagnostic]) -> Option<CodeAction> {
    let DeadlockState::Done(r) = &doc.deadlock else { return None };
    let s = r.suggestion.as_ref()?;
    if s.patterns.is_empty() || !doc.text.contains('}') {
        return None;
    }
    let new = suggest::paste(&doc.text, &s.text());
    let edit = minimal_edit(doc, &new, enc)?;
    let is_deadlock =
        |d: &Diagnostic| matches!(&d.code, Some(NumberOrString::String(c)) if c.starts_with("ctool::deadlock::"));
    let diagnostics: Vec<Diagnostic> = if context.iter().any(is_deadlock) {
        context.iter().filter(|d| is_deadlock(d)).cloned().collect()
    } else {
        r.diagnostics.iter().filter(|d| d.severity == Some(lsp_types::DiagnosticSeverity::ERROR)).cloned().collect()
    };
    let n = s.patterns.iter().map(|p| p.text.matches("deadlock \"").count().max(1)).sum::<usize>();
    let title = format!(
        "{SUGGEST_TITLE} ({n} pattern{}{})",
        if n == 1 { "" } else { "s" },
        if s.verified { ", proved deadlock-free with them" } else { ", not proved with them" }
    );
    Some(CodeAction {
        title,
        kind: Some(CodeActionKind::QUICKFIX),
        diagnostics: (!diagnostics.is_empty()).then_some(diagnostics),
        edit: Some(WorkspaceEdit {
            changes: Some(HashMap::from([(doc.uri.clone(), vec![edit])])),
            ..Default::default()
        }),
        command: None,
        is_preferred: Some(s.verified),
        disabled: None,
        data: None,
    })
}
