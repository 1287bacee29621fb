//! One open document: its text, line index, syntax tree and symbols, rebuilt
//! on every change on the server's thread (parsing is linear), and the
//! results of the compiler and of the deadlock analysis, which the workers
//! deliver later for the version they were given.

use super::diagnostics::{self, Target};
use super::index::{Encoding, LineIndex};
use super::symbols::Symbols;
use ctool_compiler::deadlock::Suggestion;
use ctool_compiler::Compiled;
use ctool_grammar::ast::{File, Span};
use ctool_grammar::{Diagnostic, Diagnostics};
use lsp_types::{Range, TextDocumentContentChangeEvent, Uri};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;

/// A text this long (bytes) is a large document.
const LARGE: usize = 1 << 20;

/// What the compiler (every pass of `ctoolc check` but the deadlock
/// analysis) says about one version.
#[derive(Clone, Debug, Default)]
pub struct Checked {
    /// The compiled tool, when it has no errors.
    pub compiled: Option<Arc<Compiled>>,
    /// Every diagnostic, converted.
    pub diagnostics: Vec<lsp_types::Diagnostic>,
    /// True when one of them is an error (the analysis never runs then).
    pub has_errors: bool,
}

/// A diagnostic for a bug of ours: the compiler panicked on this text.
fn internal_error(what: &str) -> Diagnostics {
    Diagnostics(vec![Diagnostic::error("ctool::internal", format!("the {what} failed on this text (a bug in ctool)"))
        .with_primary(Span::new(0, 0), "")
        .with_help("please report it with the file")])
}

/// Runs the compiler on a text (on a worker thread: it is the slow part).
pub fn check(t: Target<'_>) -> Checked {
    let (compiled, diags) = match catch_unwind(AssertUnwindSafe(|| ctool_compiler::compile_source(t.text))) {
        Ok(Ok(c)) => {
            let w = c.warnings.clone();
            (Some(Arc::new(c)), w)
        }
        Ok(Err(d)) => (None, d),
        Err(_) => (None, internal_error("compiler")),
    };
    Checked { compiled, has_errors: diags.has_errors(), diagnostics: diagnostics::convert_all(&diags, t) }
}

/// The deadlock analysis of one version of a document.
#[derive(Clone, Debug, Default)]
pub struct DeadlockResult {
    /// Its diagnostics, converted.
    pub diagnostics: Vec<lsp_types::Diagnostic>,
    /// True when the tool is proved free of deadlocks.
    pub proved: bool,
    /// What `check --suggest` proposes (filled in after the analysis).
    pub suggestion: Option<Arc<Suggestion>>,
    /// The suggestion failed (no quick fix will come).
    pub suggestion_failed: bool,
}

/// Where the deadlock analysis of the current version stands.
#[derive(Clone, Debug, Default)]
pub enum DeadlockState {
    /// Not asked for yet (the document changed and has not been saved or
    /// left idle since), or impossible (the document has errors).
    #[default]
    NotRun,
    /// Asked for (saved, or idle long enough) before the compiler was done.
    Wanted,
    /// Sent to the worker.
    Queued,
    /// Finished.
    Done(DeadlockResult),
}

/// The declared names of a document.
#[derive(Clone, Debug, Default)]
pub struct KnownNames {
    /// Modules in declaration order.
    pub modules: Vec<String>,
    /// Robots and their arm counts (0 when not written as a whole number).
    pub robots: Vec<(String, u32)>,
    /// Wafer types (named recipes).
    pub types: Vec<String>,
}

/// An open document.
pub struct Document {
    /// Its URI.
    pub uri: Uri,
    /// The client's version number.
    pub version: i32,
    /// The text.
    pub text: Arc<str>,
    /// Line starts of the text.
    pub index: Arc<LineIndex>,
    /// The syntax tree, when the text parses.
    pub file: Option<File>,
    /// Declarations and references (empty when the text does not parse).
    pub symbols: Symbols,
    /// The names of the last version that parsed, for completion while the
    /// text does not.
    pub known_names: Arc<KnownNames>,
    /// The compiler's result for this version; `None` while it runs.
    pub checked: Option<Checked>,
    /// The deadlock analysis of this version.
    pub deadlock: DeadlockState,
    /// A new text not parsed yet (see [`Document::apply`]).
    unparsed: Option<String>,
}

impl Document {
    /// Opens a document and parses it; [`Document::checked`] is already
    /// there when it does not parse, else the compiler must run.
    pub fn new(uri: Uri, version: i32, text: String, encoding: Encoding) -> Document {
        let mut d = Document {
            uri,
            version,
            text: Arc::from(""),
            index: Arc::new(LineIndex::new("")),
            file: None,
            symbols: Symbols::default(),
            known_names: Arc::default(),
            checked: None,
            deadlock: DeadlockState::NotRun,
            unparsed: None,
        };
        d.set_text(text, version, encoding);
        d
    }

    /// Applies the changes of a `didChange` (whole texts, or ranges for a
    /// client that sends them anyway); [`Document::parse`] must follow, so
    /// that several changes in a row are parsed once.
    pub fn apply(&mut self, version: i32, changes: Vec<TextDocumentContentChangeEvent>, encoding: Encoding) {
        // A whole text replaces everything before it: no copy of the old one.
        let last_full = changes.iter().rposition(|c| c.range.is_none());
        let mut text = match (last_full, self.unparsed.take()) {
            (Some(_), _) => String::new(),
            (None, Some(t)) => t,
            (None, None) => self.text.to_string(),
        };
        for c in changes.into_iter().skip(last_full.unwrap_or(0)) {
            match c.range {
                None => text = c.text,
                Some(r) => {
                    let ix = LineIndex::new(&text);
                    let a = ix.offset(&text, r.start, encoding);
                    let b = ix.offset(&text, r.end, encoding).max(a);
                    text.replace_range(a..b, &c.text);
                }
            }
        }
        self.version = version;
        self.unparsed = Some(text);
    }

    /// True when the text (the one not parsed yet, if any) is large.
    pub fn is_large(&self) -> bool {
        self.unparsed.as_ref().map_or(self.text.len(), String::len) > LARGE
    }

    /// Parses the text of the last [`Document::apply`], if not yet done.
    pub fn parse(&mut self, encoding: Encoding) {
        if let Some(text) = self.unparsed.take() {
            self.set_text(text, self.version, encoding);
        }
    }

    fn set_text(&mut self, text: String, version: i32, encoding: Encoding) {
        // Freeing the trees of a large document takes a noticeable part of
        // a second; another thread does it while this one parses.
        if self.text.len() > LARGE {
            let old = (self.file.take(), std::mem::take(&mut self.symbols), self.checked.take());
            // Without a thread the closure, and the trees with it, are dropped here.
            let _ = std::thread::Builder::new().name("ctool-drop".into()).spawn(move || drop(old));
        }
        self.version = version;
        self.index = Arc::new(LineIndex::new(&text));
        self.text = Arc::from(text);
        self.deadlock = DeadlockState::NotRun;
        self.checked = None;
        let src: &str = &self.text;
        let parsed = catch_unwind(AssertUnwindSafe(|| ctool_grammar::parse(src)))
            .unwrap_or_else(|_| Err(internal_error("parser")));
        match parsed {
            Err(d) => {
                self.file = None;
                self.symbols = Symbols::default();
                let diagnostics = diagnostics::convert_all(&d, self.target(encoding));
                self.checked = Some(Checked { compiled: None, diagnostics, has_errors: true });
            }
            Ok(file) => {
                self.symbols = Symbols::new(&file, src);
                self.known_names = Arc::new(KnownNames {
                    modules: self.symbols.modules.iter().map(|m| m.name.clone()).collect(),
                    robots: self.symbols.robots.iter().map(|r| (r.name.clone(), r.arms.map_or(0, |a| a.0))).collect(),
                    types: self.symbols.types.clone(),
                });
                self.file = Some(file);
            }
        }
    }

    /// What diagnostic conversions need.
    pub fn target(&self, encoding: Encoding) -> Target<'_> {
        Target { uri: &self.uri, text: &self.text, index: &self.index, encoding }
    }

    /// The compiled tool of this version (none while the compiler runs, or
    /// when the tool has errors).
    pub fn compiled(&self) -> Option<&Compiled> {
        self.checked.as_ref().and_then(|c| c.compiled.as_deref())
    }

    /// The byte offset of a position.
    pub fn offset(&self, pos: lsp_types::Position, encoding: Encoding) -> usize {
        self.index.offset(&self.text, pos, encoding)
    }

    /// The range of a byte span.
    pub fn range(&self, span: Span, encoding: Encoding) -> Range {
        self.index.range(&self.text, span.start, span.end, encoding)
    }

    /// Every diagnostic to publish: the compiler's and, once it has run on
    /// this version, the deadlock analysis's. `None` while the compiler runs.
    pub fn all_diagnostics(&self) -> Option<Vec<lsp_types::Diagnostic>> {
        let mut v = self.checked.as_ref()?.diagnostics.clone();
        if let DeadlockState::Done(r) = &self.deadlock {
            v.extend(r.diagnostics.iter().cloned());
        }
        Some(v)
    }
}
