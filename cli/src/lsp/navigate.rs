//! Go to definition, find references and the document outline.

use super::document::Document;
use super::index::Encoding;
use super::symbols::Sym;
use ctool_grammar::ast::{Item, Span};
use lsp_types::{DocumentSymbol, Location, SymbolInformation, SymbolKind};

fn locations(doc: &Document, spans: &[Span], enc: Encoding) -> Vec<Location> {
    spans.iter().map(|&s| Location { uri: doc.uri.clone(), range: doc.range(s, enc) }).collect()
}

/// The symbol under byte `offset`.
pub fn symbol_at(doc: &Document, offset: usize) -> Option<Sym> {
    doc.symbols.at(offset).map(|o| o.sym.clone())
}

/// Where the symbol under `offset` is declared (several places for a group).
pub fn definition(doc: &Document, offset: usize, enc: Encoding) -> Vec<Location> {
    let Some(sym) = symbol_at(doc, offset) else { return Vec::new() };
    let tool = doc.file.as_ref().map_or(Span::default(), |f| f.tool.name.span);
    locations(doc, &doc.symbols.definitions(&sym, tool), enc)
}

/// Every reference to the symbol under `offset`.
pub fn references(doc: &Document, offset: usize, include_declaration: bool, enc: Encoding) -> Vec<Location> {
    let Some(sym) = symbol_at(doc, offset) else { return Vec::new() };
    let mut spans = doc.symbols.references(&sym, include_declaration);
    if include_declaration && sym == Sym::Tool {
        spans = doc.file.iter().map(|f| f.tool.name.span).collect();
    }
    locations(doc, &spans, enc)
}

/// Builds outline entries of one document.
struct Outline<'a> {
    doc: &'a Document,
    enc: Encoding,
}

impl Outline<'_> {
    /// One entry; `spans` is the whole range and the part to select (the name).
    #[allow(deprecated)] // `deprecated` is a required field of the protocol type
    fn entry(
        &self,
        name: String,
        detail: Option<String>,
        kind: SymbolKind,
        spans: (Span, Span),
        children: Vec<DocumentSymbol>,
    ) -> DocumentSymbol {
        DocumentSymbol {
            name: if name.is_empty() { "?".to_string() } else { name },
            detail,
            kind,
            tags: None,
            deprecated: None,
            range: self.doc.range(spans.0, self.enc),
            selection_range: self.doc.range(spans.1, self.enc),
            children: (!children.is_empty()).then_some(children),
        }
    }
}

/// The outline: the tool with its modules, robots (with their reach
/// clauses), recipe (with its steps), deadlock patterns and settings blocks.
pub fn document_symbols(doc: &Document, enc: Encoding) -> Vec<DocumentSymbol> {
    let Some(file) = &doc.file else { return Vec::new() };
    let o = Outline { doc, enc };
    let src: &str = &doc.text;
    let text = |s: Span| src.get(s.start..s.end).unwrap_or("").to_string();
    let mut children = Vec::new();
    let mut patterns = 0;
    for item in &file.tool.items {
        let entry = match item {
            Item::Module(m) => {
                let detail = Some(m.kind.keyword().to_string());
                o.entry(m.name.text.clone(), detail, SymbolKind::OBJECT, (m.span, m.name.span), Vec::new())
            }
            Item::Robot(r) => {
                let clauses = r
                    .reach
                    .iter()
                    .map(|c| o.entry(text(c.span), None, SymbolKind::METHOD, (c.span, c.span), Vec::new()))
                    .collect();
                let detail = Some("robot".to_string());
                o.entry(r.name.text.clone(), detail, SymbolKind::CLASS, (r.span, r.name.span), clauses)
            }
            Item::Recipe(r) => {
                let steps = r
                    .steps
                    .iter()
                    .enumerate()
                    .map(|(k, s)| {
                        let name = format!("{}: {}", k + 1, text(s.span));
                        o.entry(name, None, SymbolKind::ENUM_MEMBER, (s.span, s.span), Vec::new())
                    })
                    .collect();
                let first = r.name.as_ref().map_or(r.steps.first().map_or(r.span, |s| s.span), |n| n.span);
                let detail = Some(format!("{} steps", r.steps.len()));
                let name = r.name.as_ref().map_or("recipe".to_string(), |n| format!("recipe {}", n.text));
                o.entry(name, detail, SymbolKind::EVENT, (r.span, first), steps)
            }
            Item::Deadlock(d) => {
                patterns += 1;
                let (name, sel) = match &d.label {
                    Some(l) => (l.text.clone(), l.span),
                    None => (format!("deadlock #{patterns}"), d.span),
                };
                let detail = Some("deadlock pattern".to_string());
                o.entry(name, detail, SymbolKind::STRUCT, (d.span, sel), Vec::new())
            }
            Item::DeadlockAuto(span) => {
                let detail = Some("synthesised masks".to_string());
                o.entry("deadlock auto".to_string(), detail, SymbolKind::STRUCT, (*span, *span), Vec::new())
            }
            Item::Settings(b) => {
                let detail = Some("settings".to_string());
                o.entry(b.kind.keyword().to_string(), detail, SymbolKind::PROPERTY, (b.span, b.kind_span), Vec::new())
            }
            Item::Mix(m) => {
                let detail = Some("supply cycle of wafer types".to_string());
                o.entry("mix".to_string(), detail, SymbolKind::PROPERTY, (m.span, m.span), Vec::new())
            }
            Item::Handling(_) | Item::Variation(_) | Item::Start(_) => continue,
        };
        children.push(entry);
    }
    let t = &file.tool;
    vec![o.entry(t.name.text.clone(), Some("tool".to_string()), SymbolKind::NAMESPACE, (t.span, t.name.span), children)]
}

/// The outline as a flat list, for clients without hierarchical symbols.
#[allow(deprecated)] // `deprecated` is a required field of the protocol type
pub fn flatten(doc: &Document, symbols: Vec<DocumentSymbol>, container: Option<String>) -> Vec<SymbolInformation> {
    let mut out = Vec::new();
    for s in symbols {
        out.push(SymbolInformation {
            name: s.name.clone(),
            kind: s.kind,
            tags: None,
            deprecated: None,
            location: Location { uri: doc.uri.clone(), range: s.range },
            container_name: container.clone(),
        });
        if let Some(c) = s.children {
            out.extend(flatten(doc, c, Some(s.name)));
        }
    }
    out
}
