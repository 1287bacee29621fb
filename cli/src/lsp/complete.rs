//! Completion: units right after a number, setting keys and values inside a
//! settings block, otherwise keywords and the declared names (modules,
//! groups, robots, arms). Every item replaces the whole word before the
//! cursor, dots included, so that `Chamber1.` completes to `Chamber1.2`
//! whatever the editor thinks a word is.

use super::document::Document;
use super::hover::UNITS;
use super::index::Encoding;
use ctool_grammar::ast::{Item, SettingsKind};
use lsp_types::{CompletionItem, CompletionItemKind, CompletionList, CompletionTextEdit, Position, Range, TextEdit};
use std::collections::HashSet;

/// At most this many items go back; past it the list is filtered by the
/// typed prefix and marked incomplete, so the client asks again.
const MAX_ITEMS: usize = 500;

/// The keys of each settings block (docs/language.md §9) and the words a
/// key takes as its value.
pub const SETTINGS: &[(SettingsKind, &[&str])] = &[
    (SettingsKind::Run, &["horizon", "dt"]),
    (
        SettingsKind::Reward,
        &["completion", "progress", "idle_move", "prediction_move", "parallel_processing", "pending_time", "residency"],
    ),
    (SettingsKind::Padding, &["units", "robots"]),
    (SettingsKind::Options, &["selection", "pair_actions", "random_init_states"]),
];

/// The words of the settings that take one.
pub const SETTING_WORDS: &[(&str, &[&str])] =
    &[("selection", &["sequential", "free"]), ("pair_actions", &["on", "off"])];

fn is_name_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '.' || c == '*'
}

/// The start of the run of bytes before `end` that satisfy `f`.
fn run_start(line: &str, end: usize, f: impl Fn(char) -> bool) -> usize {
    line[..end].char_indices().rev().take_while(|&(_, c)| f(c)).last().map_or(end, |(i, _)| i)
}

/// Whether `before` (text up to a word on the same line) ends with a
/// number literal that a unit may follow.
fn ends_with_number(before: &str) -> bool {
    let t = before.trim_end_matches([' ', '\t']);
    let start = run_start(t, t.len(), |c| c.is_ascii_digit() || c == '.' || c == '_');
    let lit = &t[start..];
    if !lit.chars().any(|c| c.is_ascii_digit()) {
        return false;
    }
    let prev = t[..start].trim_end_matches(['+', '-']).chars().next_back();
    !prev.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == '*' || c == '.')
}

fn item(label: &str, kind: CompletionItemKind, detail: String, sort: char, range: Range) -> CompletionItem {
    CompletionItem {
        label: label.to_string(),
        kind: Some(kind),
        detail: Some(detail),
        sort_text: Some(format!("{sort}{label}")),
        filter_text: Some(label.to_string()),
        text_edit: Some(CompletionTextEdit::Edit(TextEdit { range, new_text: label.to_string() })),
        ..CompletionItem::default()
    }
}

/// The settings block whose braces hold `offset`, if any.
fn settings_block(doc: &Document, offset: usize) -> Option<SettingsKind> {
    let file = doc.file.as_ref()?;
    file.tool.items.iter().find_map(|i| match i {
        Item::Settings(b) if b.kind_span.end < offset && offset < b.span.end => Some(b.kind),
        _ => None,
    })
}

/// The completion items at `pos`.
pub fn complete(doc: &Document, pos: Position, enc: Encoding) -> CompletionList {
    let text: &str = &doc.text;
    let offset = doc.offset(pos, enc);
    let line_start = text[..offset].rfind(['\n', '\r']).map_or(0, |i| i + 1);
    let line = &text[line_start..offset];
    let word = run_start(line, line.len(), is_name_char);
    let unit_start = run_start(line, line.len(), |c| c.is_ascii_alphabetic() || c == '/' || c == '%');
    let at = |i: usize| doc.index.position(text, line_start + i, enc);
    let cursor = at(line.len());
    let mut items = Vec::new();
    let unit_context = ends_with_number(&line[..unit_start]);
    if unit_context {
        let range = Range { start: at(unit_start), end: cursor };
        for u in UNITS {
            let detail = format!("{} (x {} {})", u.long, u.factor, u.si).trim_end().to_string();
            items.push(item(u.name, CompletionItemKind::UNIT, detail, '0', range));
        }
    }
    let range = Range { start: at(word), end: cursor };
    let typed = &line[word..];
    let block = settings_block(doc, offset);
    let mut incomplete = false;
    if let Some(kind) = block {
        let previous_word = line[..word].split_whitespace().next_back().unwrap_or("");
        match SETTING_WORDS.iter().find(|(k, _)| *k == previous_word) {
            Some((key, words)) => {
                for w in *words {
                    items.push(item(w, CompletionItemKind::ENUM_MEMBER, format!("value of `{key}`"), '0', range));
                }
            }
            None => {
                let keys = SETTINGS.iter().find(|(k, _)| *k == kind).map_or(&[][..], |x| x.1);
                for k in keys {
                    let detail = format!("setting of `{}`", kind.keyword());
                    items.push(item(k, CompletionItemKind::PROPERTY, detail, '1', range));
                }
            }
        }
    } else {
        let names = doc.known_names.clone();
        // A long list is cut to what the typed prefix matches before it is
        // built: a tool of many thousand modules must not cost a second.
        let total = ctool_grammar::KEYWORDS.len() + names.modules.len() + 3 * names.robots.len();
        let lower = typed.to_ascii_lowercase();
        let keep = |label: &str| total <= MAX_ITEMS || label.to_ascii_lowercase().starts_with(&lower);
        for kw in ctool_grammar::KEYWORDS.iter().filter(|k| keep(k)) {
            items.push(item(kw, CompletionItemKind::KEYWORD, "keyword".to_string(), '3', range));
        }
        let mut groups: Vec<String> = Vec::new();
        let mut seen: HashSet<&str> = HashSet::new();
        for m in &names.modules {
            if keep(m) {
                items.push(item(m, CompletionItemKind::MODULE, "module".to_string(), '2', range));
            }
            if let Some(dot) = m.rfind('.') {
                let g = &m[..=dot];
                if seen.insert(g) {
                    groups.push(format!("{g}*"));
                }
            }
        }
        for g in groups.iter().filter(|g| keep(g)) {
            items.push(item(g, CompletionItemKind::FOLDER, "group (wildcard)".to_string(), '2', range));
        }
        for (r, arms) in &names.robots {
            if keep(r) {
                items.push(item(r, CompletionItemKind::CLASS, "robot".to_string(), '2', range));
            }
            for k in 1..=*arms {
                let label = format!("{r}.{k}");
                if keep(&label) {
                    items.push(item(&label, CompletionItemKind::FIELD, format!("arm {k} of `{r}`"), '2', range));
                }
            }
        }
        for t in names.types.iter().filter(|t| keep(t)) {
            items.push(item(t, CompletionItemKind::TYPE_PARAMETER, "wafer type".to_string(), '2', range));
        }
        incomplete = total > MAX_ITEMS;
    }
    if items.len() > MAX_ITEMS {
        items.truncate(MAX_ITEMS);
        incomplete = true;
    }
    CompletionList { is_incomplete: incomplete, items }
}

#[cfg(test)]
mod tests {
    use super::ends_with_number;

    #[test]
    fn a_unit_follows_numbers_not_names() {
        assert!(ends_with_number("    process 30 "));
        assert!(ends_with_number("    handling 1.5"));
        assert!(ends_with_number("speed -2_000 "));
        assert!(!ends_with_number("    module PM.1 "));
        assert!(!ends_with_number("    recipe LP "));
        assert!(!ends_with_number("step1 "));
    }
}

#[cfg(test)]
mod settings_tests {
    use super::{SETTINGS, SETTING_WORDS};

    #[test]
    fn the_setting_keys_are_the_compilers() {
        for (kind, keys) in SETTINGS {
            for key in *keys {
                let value = match (*kind, *key) {
                    (_, k) if SETTING_WORDS.iter().any(|(w, _)| *w == k) => {
                        SETTING_WORDS.iter().find(|(w, _)| *w == k).map_or("", |x| x.1[0]).to_string()
                    }
                    (ctool_grammar::ast::SettingsKind::Run, _) => "10 s".to_string(),
                    _ => "0".to_string(),
                };
                let src = format!(
                    "tool t {{\n    handling 1 s\n    loadport LP at (0, 0, 0)\n    module PM at (1000, 0, 0) process 1 s\n    \
                     robot R arms 1 speed 1 m/s at (0, 0, 0) {{\n        pick from LP, PM\n        place into LP, PM\n    }}\n    \
                     recipe LP -> PM -> LP\n    {} {{ {key} {value} }}\n}}\n",
                    kind.keyword()
                );
                let r = ctool_compiler::compile_source(&src);
                assert!(r.is_ok(), "`{key} {value}` in `{}`: {:?}", kind.keyword(), r.err());
            }
        }
        for (key, words) in SETTING_WORDS {
            for w in *words {
                let src = format!(
                    "tool t {{\n    handling 1 s\n    loadport LP at (0, 0, 0)\n    module PM at (1000, 0, 0) process 1 s\n    \
                     robot R arms 1 speed 1 m/s at (0, 0, 0) {{\n        pick from LP, PM\n        place into LP, PM\n    }}\n    \
                     recipe LP -> PM -> LP\n    options {{ {key} {w} }}\n}}\n"
                );
                assert!(ctool_compiler::compile_source(&src).is_ok(), "`{key} {w}`");
            }
        }
    }
}
