//! The reserved words of the language, for tools that write `.ctool` text
//! (such as the importer) and must not produce a keyword where a name goes.

/// The keywords of the `.ctool` grammar, in the order of `ctool.pest`; none of
/// them can be a name. `arm` and `arms` are spellings of one keyword. The
/// setting keys (`horizon`, `dt`, ...) are not reserved.
///
/// The tests below check this list against the `kw_*` rules of `ctool.pest`
/// and against what the parser really rejects as a name.
pub const KEYWORDS: &[&str] = &[
    "tool",
    "handling",
    "variation",
    "start",
    "loadport",
    "airlock",
    "module",
    "buffer",
    "robot",
    "recipe",
    "deadlock",
    "reward",
    "padding",
    "run",
    "options",
    "at",
    "process",
    "wafers",
    "arms",
    "arm",
    "speed",
    "pick",
    "place",
    "move",
    "noop",
    "from",
    "into",
    "to",
    "holding",
    "full",
    "empty",
    "step",
    "carrying",
    "none",
    "auto",
    "residency",
    "scrap",
    "clean",
    "every",
    "for",
    "mix",
];

#[cfg(test)]
mod tests {
    use super::KEYWORDS;
    use std::collections::BTreeSet;

    const GRAMMAR: &str = include_str!("ctool.pest");

    /// The words of the `kw_*` rules of the grammar, and the rules that its
    /// `keyword` rule lists.
    fn grammar_keywords() -> (BTreeSet<String>, BTreeSet<String>, BTreeSet<String>) {
        let mut words = BTreeSet::new();
        let mut rules = BTreeSet::new();
        for line in GRAMMAR.lines().map(str::trim) {
            let Some((rule, body)) = line.split_once('=') else { continue };
            let rule = rule.trim();
            if !rule.starts_with("kw_") {
                continue;
            }
            rules.insert(rule.to_string());
            // The quoted words of the rule: `("arms" | "arm") ~ !ident_char`.
            words.extend(body.split('"').skip(1).step_by(2).map(str::to_string));
        }
        let start = GRAMMAR.find("\nkeyword = _{").expect("a `keyword` rule");
        let end = start + GRAMMAR[start..].find("\n}").expect("the end of the `keyword` rule");
        let listed = GRAMMAR[start..end]
            .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .filter(|w| w.starts_with("kw_"))
            .map(str::to_string)
            .collect();
        (words, rules, listed)
    }

    #[test]
    fn the_list_is_the_grammars_keywords() {
        let (words, rules, listed) = grammar_keywords();
        let ours: BTreeSet<String> = KEYWORDS.iter().map(|k| k.to_string()).collect();
        assert_eq!(ours.len(), KEYWORDS.len(), "KEYWORDS lists a word twice");
        assert_eq!(ours, words, "KEYWORDS differs from the words of the `kw_*` rules of ctool.pest");
        assert_eq!(rules, listed, "the `keyword` rule of ctool.pest must list every `kw_*` rule");
    }

    fn tool_with_module(name: &str) -> String {
        format!(
            "tool t {{\n    handling 1 s\n    loadport LP at (0, 0, 0)\n    module {name} at (1, 0, 0) process 1 s\n}}\n"
        )
    }

    #[test]
    fn no_keyword_parses_as_a_name() {
        for kw in KEYWORDS {
            assert!(crate::parse(&tool_with_module(kw)).is_err(), "`{kw}` parsed as a module name");
            assert!(crate::parse(&format!("tool {kw} {{ }}")).is_err(), "`{kw}` parsed as a tool name");
        }
    }

    #[test]
    fn other_words_parse_as_names() {
        // Keywords count only as whole words, and the setting keys are not reserved.
        let words = KEYWORDS
            .iter()
            .flat_map(|kw| [format!("{kw}s"), format!("{kw}1"), format!("{kw}_x"), format!("{kw}.1"), format!("_{kw}")])
            .filter(|w| !KEYWORDS.contains(&w.as_str()))
            .chain(["horizon", "dt", "units", "robots", "selection", "PM"].map(String::from));
        for w in words {
            assert!(crate::parse(&tool_with_module(&w)).is_ok(), "`{w}` did not parse as a module name");
            assert!(crate::parse(&format!("tool {w} {{ }}")).is_ok(), "`{w}` did not parse as a tool name");
        }
    }
}
