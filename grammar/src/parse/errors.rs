//! Syntax diagnostics: a pest error becomes one [`Diagnostic`] that says
//! what was found, what was expected, and (where a common mistake explains
//! it) how to fix it.

use super::Rule;
use crate::ast::Span;
use crate::codes;
use crate::diag::{did_you_mean, Diagnostic};
use crate::lex;

const STATEMENTS: &[&str] = &[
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
];

fn describe(rule: Rule) -> Vec<&'static str> {
    match rule {
        Rule::module_decl => return vec!["`loadport`", "`airlock`", "`module`", "`buffer`"],
        Rule::robot_decl => return vec!["`robot`"],
        Rule::settings_block => return vec!["`reward`", "`padding`", "`run`", "`options`"],
        _ => {}
    }
    let one: &'static str = match rule {
        Rule::kw_tool => "`tool`",
        Rule::kw_handling => "`handling`",
        Rule::kw_variation => "`variation`",
        Rule::kw_start => "`start`",
        Rule::kw_loadport => "`loadport`",
        Rule::kw_airlock => "`airlock`",
        Rule::kw_module => "`module`",
        Rule::kw_buffer => "`buffer`",
        Rule::kw_robot => "`robot`",
        Rule::kw_recipe => "`recipe`",
        Rule::kw_deadlock => "`deadlock`",
        Rule::kw_auto => "`auto`",
        Rule::kw_carrying => "`carrying`",
        Rule::kw_reward => "`reward`",
        Rule::kw_padding => "`padding`",
        Rule::kw_run => "`run`",
        Rule::kw_options => "`options`",
        Rule::kw_at => "`at`",
        Rule::kw_process => "`process`",
        Rule::kw_wafers => "`wafers`",
        Rule::kw_arms => "`arm`",
        Rule::kw_speed => "`speed`",
        Rule::kw_pick => "`pick`",
        Rule::kw_place => "`place`",
        Rule::kw_move => "`move`",
        Rule::kw_noop => "`noop`",
        Rule::kw_from => "`from`",
        Rule::kw_into => "`into`",
        Rule::kw_to => "`to`",
        Rule::kw_holding => "`holding`",
        Rule::kw_full => "`full`",
        Rule::kw_empty => "`empty`",
        Rule::kw_step => "`step`",
        Rule::kw_none => "`none`",
        Rule::lbrace => "`{`",
        Rule::rbrace => "`}`",
        Rule::lparen => "`(`",
        Rule::rparen => "`)`",
        Rule::lbracket => "`[`",
        Rule::rbracket => "`]`",
        Rule::comma => "`,`",
        Rule::arrow => "`->`",
        Rule::name | Rule::name_list => "a name",
        Rule::number | Rule::number_list => "a number",
        Rule::quantity => "a number with its unit",
        Rule::unit => "a unit",
        Rule::string => "a string",
        Rule::word | Rule::setting => "a setting name",
        Rule::position => "a position `(x, y, z)`",
        Rule::recipe_step => "a recipe step",
        Rule::EOI => "end of file",
        Rule::tool => "`tool`",
        Rule::handling => "`handling`",
        Rule::variation => "`variation`",
        Rule::start => "`start`",
        Rule::recipe => "`recipe`",
        Rule::deadlock => "`deadlock`",
        Rule::deadlock_auto => "`deadlock auto`",
        Rule::attr_at => "`at`",
        Rule::attr_process => "`process`",
        Rule::attr_wafers => "`wafers`",
        Rule::attr_arms => "`arms`",
        Rule::attr_speed => "`speed`",
        Rule::reach_pick => "`pick`",
        Rule::reach_place => "`place`",
        Rule::reach_move => "`move`",
        Rule::reach_noop => "`noop`",
        Rule::clause_holding => "`holding`",
        Rule::clause_empty => "`empty`",
        Rule::clause_carrying => "`carrying`",
        Rule::clause_full => "`full`",
        Rule::clause_step => "`step`",
        Rule::arm_list => "`arm`",
        _ => return Vec::new(),
    };
    vec![one]
}

/// The token at `pos` as shown to the user.
fn token_at(src: &str, pos: usize) -> String {
    let rest = &src[pos.min(src.len())..];
    if rest.is_empty() {
        return "end of file".into();
    }
    if rest.starts_with("->") {
        return "`->`".into();
    }
    let is_word = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '*' | '%' | '/');
    let first = rest.chars().next().unwrap();
    let tok: String = if is_word(first) || first == '-' || first == '+' {
        let mut s: String = first.to_string();
        s.extend(rest.chars().skip(1).take_while(|&c| is_word(c)));
        s
    } else {
        first.to_string()
    };
    format!("`{tok}`")
}

fn token_len(src: &str, pos: usize) -> usize {
    let rest = &src[pos.min(src.len())..];
    let Some(first) = rest.chars().next() else {
        return 0;
    };
    if rest.starts_with("->") {
        return 2;
    }
    let is_word = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '*' | '%' | '/');
    if is_word(first) || first == '-' || first == '+' {
        first.len_utf8() + rest.chars().skip(1).take_while(|&c| is_word(c)).map(char::len_utf8).sum::<usize>()
    } else {
        first.len_utf8()
    }
}

fn join_or(items: &[&str]) -> String {
    match items {
        [] => String::new(),
        [a] => a.to_string(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

pub(super) fn pest_error(src: &str, e: &pest::error::Error<Rule>) -> Diagnostic {
    use pest::error::{ErrorVariant, InputLocation};
    let pos = match e.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    };
    let mut expected: Vec<&str> = Vec::new();
    let mut rules: Vec<Rule> = Vec::new();
    if let ErrorVariant::ParsingError { positives, .. } = &e.variant {
        for r in positives {
            rules.push(*r);
            for d in describe(*r) {
                if !expected.contains(&d) {
                    expected.push(d);
                }
            }
        }
    }
    // Collapse the long lists into their meaning.
    let mut summary: Vec<String> = Vec::new();
    let stmt_kw: Vec<&str> = STATEMENTS.to_vec();
    let n_stmt = expected.iter().filter(|d| stmt_kw.iter().any(|k| **d == format!("`{k}`"))).count();
    let reach = ["`pick`", "`place`", "`move`", "`noop`"];
    let n_reach = expected.iter().filter(|d| reach.contains(d)).count();
    let mut rest: Vec<&str> = expected.clone();
    if n_stmt >= 4 {
        rest.retain(|d| !stmt_kw.iter().any(|k| *d == format!("`{k}`")));
        summary.push("a statement (`module`, `robot`, `recipe`, ...)".into());
    }
    if n_reach >= 3 {
        rest.retain(|d| !reach.contains(d));
        summary.push("a reach clause (`pick`, `place`, `move` or `noop`)".into());
    }
    summary.extend(rest.iter().map(|s| s.to_string()));
    let summary_refs: Vec<&str> = summary.iter().map(String::as_str).collect();
    if let Some(d) = empty_file(src) {
        return d;
    }
    if let Some((at, c)) = invisible_in_token(src, pos) {
        return invisible(at, c);
    }
    if let Some(c) = src[pos.min(src.len())..].chars().next().filter(|c| !c.is_ascii()) {
        return non_ascii(src, pos, c);
    }
    if src[pos.min(src.len())..].starts_with(';') {
        return semicolon(src, pos, &rules);
    }
    if let Some(d) = hyphen_in_name(src, pos) {
        return d;
    }
    if let Some(d) = foreign_punctuation(src, pos) {
        return d;
    }
    let found = token_at(src, pos);
    let len = token_len(src, pos).max(if pos < src.len() { 1 } else { 0 });
    let label =
        if summary.is_empty() { "unexpected here".to_string() } else { format!("expected {}", join_or(&summary_refs)) };
    let mut d = Diagnostic::error(codes::syntax::UNEXPECTED, format!("unexpected {found}"))
        .with_primary(Span::new(pos, pos + len), label);

    // What is really there, or else a help for the common mistakes: a
    // misspelt keyword, a missing `->` or `,`, an unclosed block.
    let word = found.trim_matches('`');
    let name_expected = rules.iter().any(|r| matches!(r, Rule::name | Rule::name_list | Rule::recipe_step));
    if name_expected && crate::KEYWORDS.contains(&word) {
        return reserved_word(src, Span::new(pos, pos + len), word);
    }
    // `inf` and `nan` are names to the grammar, but meant as numbers.
    let number_expected = rules.iter().any(|r| matches!(r, Rule::number | Rule::number_list | Rule::quantity));
    let unsigned = word.trim_start_matches(['+', '-']).to_ascii_lowercase();
    if number_expected && ["inf", "infinity", "nan"].contains(&unsigned.as_str()) {
        return Diagnostic::error(
            codes::syntax::BAD_NUMBER,
            format!("`{word}` is out of range: numbers must be finite"),
        )
        .with_primary(Span::new(pos, pos + len), "not a finite number")
        .with_help("write a finite number, such as `1000` or `1e6`");
    }
    if let Some(d) = unit_on_next_line(src, Span::new(pos, pos + len), word) {
        return d;
    }
    if word == "[" && lex::open_brackets(src, pos).iter().any(|b| b.0 == '[') {
        return d
            .with_help("brackets do not nest: a bracketed recipe step lists module names and patterns, `[A.*, B]`");
    }
    if let Some(help) = unit_after_bare_number(src, pos, word, &rules) {
        return Diagnostic::error(codes::syntax::UNEXPECTED, format!("unexpected unit {found}"))
            .with_primary(Span::new(pos, pos + len), "this number takes no unit")
            .with_help(help);
    }
    let kw_candidates: Vec<&str> = expected
        .iter()
        .filter(|d| d.starts_with('`') && d[1..].chars().next().is_some_and(|c| c.is_ascii_alphabetic()))
        .map(|d| d.trim_matches('`'))
        .collect();
    let open = lex::open_brackets(src, pos);
    let expects_close = rules.iter().any(|r| matches!(r, Rule::rbrace | Rule::rparen | Rule::rbracket));
    let is_word = word.chars().next().is_some_and(|c| c.is_ascii_alphabetic());
    let at_statement = n_stmt >= 4;
    if let Some(kw) = did_you_mean(word, kw_candidates.iter().copied()).filter(|_| found != "end of file") {
        d = d.with_help(format!("did you mean `{kw}`?"));
    } else if word == "," && rules.contains(&Rule::arrow) {
        d = d.with_help(unbracketed_step(src, pos));
    } else if forgot_arrow(src, pos, &rules, word) {
        d = d.with_help("recipe steps are separated by `->`; did you forget one?");
    } else if forgot_comma(src, pos, &rules, word) {
        d = d.with_help("the items of a list are separated by `,`; did you forget one?");
    } else if is_word && at_statement {
        let list: Vec<String> = STATEMENTS.iter().map(|s| format!("`{s}`")).collect();
        let refs: Vec<&str> = list.iter().map(String::as_str).collect();
        d = d.with_help(format!("`{word}` is not a statement; statements start with {}", join_or(&refs)));
    } else if !rules.is_empty() && rules.iter().all(|r| matches!(r, Rule::tool | Rule::kw_tool)) {
        d = d.with_help("a spec starts with `tool NAME { ... }`, one block that holds all its statements");
    } else if word == "tool" && rules == [Rule::EOI] {
        d = d.with_help("a file holds exactly one `tool` block; put each tool in a file of its own");
    } else if let (true, Some((c, at))) = (expects_close, unclosed(src, &open)) {
        let close = match c {
            '{' => '}',
            '(' => ')',
            _ => ']',
        };
        d = d
            .with_label(Span::new(at, at + 1), format!("this `{c}` is still open"))
            .with_help(format!("close the block with `{close}` before this point"));
    } else {
        d = d.with_help("see docs/language.md for the syntax of each statement");
    }
    d
}

/// A file with nothing but whitespace and comments: say so, and what a
/// spec starts with, instead of "unexpected end of file".
fn empty_file(src: &str) -> Option<Diagnostic> {
    let comments = lex::scan(src).map(|s| s.comments).unwrap_or_default();
    let mut at = 0;
    for c in &comments {
        if !src[at..c.span.start].trim_ascii().is_empty() {
            return None;
        }
        at = c.span.end;
    }
    if !src[at..].trim_ascii().is_empty() {
        return None;
    }
    let d = match comments.first() {
        None => Diagnostic::error(codes::syntax::EMPTY_FILE, "the file is empty")
            .with_primary(Span::new(src.len(), src.len()), "expected `tool NAME { ... }`"),
        Some(c) => Diagnostic::error(codes::syntax::EMPTY_FILE, "the file holds only comments")
            .with_primary(c.span, "only comments, no `tool NAME { ... }` block"),
    };
    Some(d.with_help(
        "a spec starts with `tool NAME {` and holds its statements (`handling`, the modules and \
                 robots, the `recipe`, ...) up to the closing `}`",
    ))
}

/// Where the token before `pos` ends, skipping whitespace and comments.
fn prev_token_end(src: &str, pos: usize) -> usize {
    let comments = lex::scan(src).map(|s| s.comments).unwrap_or_default();
    let mut end = pos.min(src.len());
    loop {
        end = src[..end].trim_end().len();
        match comments.iter().find(|c| c.span.start < end && end <= c.span.end) {
            Some(c) => end = c.span.start,
            None => return end,
        }
    }
}

/// The name-like word that ends at `end`.
fn word_before(src: &str, end: usize) -> &str {
    let is_name = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '*');
    let start = end - src[..end].chars().rev().take_while(|&c| is_name(c)).map(char::len_utf8).sum::<usize>();
    &src[start..end]
}

/// A keyword where a name goes: `module step at ...`, `robot to ...`, or a
/// list that a trailing `,` continues into the next clause.
fn reserved_word(src: &str, at: Span, word: &str) -> Diagnostic {
    let mut variant = word.to_string();
    variant[..1].make_ascii_uppercase();
    let rename = format!("rename it, e.g. `{variant}` or `{word}_1` (keywords are lowercase whole words)");
    let end = prev_token_end(src, at.start);
    let before = word_before(src, end);
    let help = if src[..end].ends_with(',') {
        let item = word_before(src, prev_token_end(src, end - 1));
        let item = if item.is_empty() { String::new() } else { format!(" after `{item}`") };
        format!("the `,`{item} asks for another name; if the list ends there, remove the `,`")
    } else if ["tool", "loadport", "airlock", "module", "buffer", "robot"].contains(&before) {
        rename
    } else {
        format!("a name must stand here; if it is meant to be `{word}`, {rename} where it is declared")
    };
    Diagnostic::error(codes::syntax::RESERVED_WORD, format!("`{word}` is a reserved word and cannot be a name"))
        .with_primary(at, "a keyword, not a name")
        .with_help(help)
}

/// `at (0 mm, 0, 0)`, `wafers 25 pcs`: a unit after a number that the
/// grammar reads bare (positions, counts, arm and step numbers), as the
/// help for `word` at `pos`.
fn unit_after_bare_number(src: &str, pos: usize, word: &str, rules: &[Rule]) -> Option<String> {
    const UNITS: &[&str] = &[
        "s", "ms", "min", "%", "mm", "cm", "m", "km", "um", "in", "ft", "h", "hr", "hours", "d", "days", "us", "sec",
        "seconds", "minutes", "pcs",
    ];
    let unit_like =
        UNITS.contains(&word.to_ascii_lowercase().as_str()) || (word.contains('/') && !word.starts_with('/'));
    if !unit_like || rules.contains(&Rule::unit) {
        return None;
    }
    let before = src[..pos].trim_end_matches([' ', '\t']);
    let number = &before[before.trim_end_matches(|c: char| c.is_ascii_alphanumeric() || "._+-".contains(c)).len()..];
    if !number.starts_with(|c: char| c.is_ascii_digit() || "+-.".contains(c)) {
        return None;
    }
    Some(if lex::open_brackets(src, pos).last().is_some_and(|b| b.0 == '(') {
        format!("positions are in millimetres and take no unit; remove `{word}`")
    } else {
        format!("counts, arm numbers and step numbers are plain numbers; remove `{word}`")
    })
}

/// A unit alone at the start of a line, after a line that ends with a
/// number: the line break ended the quantity (docs/language.md §2.8).
fn unit_on_next_line(src: &str, at: Span, word: &str) -> Option<Diagnostic> {
    const UNITS: &[&str] = &["s", "ms", "min", "%", "mm/s", "m/s"];
    if !UNITS.contains(&word) {
        return None;
    }
    let before = &src[..at.start];
    let gap = &before[before.trim_end_matches([' ', '\t', '\r', '\n']).len()..];
    if !gap.contains('\n') {
        return None;
    }
    let prev = before.trim_end_matches([' ', '\t', '\r', '\n']);
    let number = &prev[prev.trim_end_matches(|c: char| c.is_ascii_alphanumeric() || "._+-".contains(c)).len()..];
    if !number.starts_with(|c: char| c.is_ascii_digit() || "+-.".contains(c)) {
        return None;
    }
    Some(
        Diagnostic::error(codes::syntax::UNEXPECTED, format!("unexpected unit `{word}` at the start of a line"))
            .with_primary(at, "a unit must be on the same line as its number")
            .with_help(format!(
                "a line break ends the quantity: write `{number} {word}` on one line (docs/language.md, section 2.8)"
            )),
    )
}

/// The innermost of the brackets `open` at the error that is really never
/// closed: only when some bracket open there is still open at the end of
/// the file. A bracket that is closed later is not the cause of an error
/// inside it (`1e400`, `PM-1`, a stray `;`).
fn unclosed(src: &str, open: &[(char, usize)]) -> Option<(char, usize)> {
    let at_end = lex::open_brackets(src, src.len());
    if open.iter().any(|b| at_end.contains(b)) {
        open.last().copied()
    } else {
        None
    }
}

/// True when a list could continue with `,` at `pos` and what stands there
/// is another name or number on the same line as the item before it:
/// `pick from LP PM.1`. A keyword there starts the next clause instead
/// (`at (0, 0, 0 process 30 s`: the `)` is missing). After an arm list, `from` or `into` could follow
/// too (`pick arm 1, 2 LP`), and is the likelier omission.
fn forgot_comma(src: &str, pos: usize, rules: &[Rule], word: &str) -> bool {
    let item_like = word.chars().next().is_some_and(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '*'))
        && !crate::KEYWORDS.contains(&word);
    let keyword_expected = rules.iter().any(|r| matches!(r, Rule::kw_from | Rule::kw_into));
    if !rules.contains(&Rule::comma) || !item_like || keyword_expected {
        return false;
    }
    let before = &src[..pos.min(src.len())];
    let gap_start = before.trim_end().len();
    let prev = before[..gap_start].chars().next_back();
    gap_start < pos
        && !before[gap_start..].contains('\n')
        && prev.is_some_and(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '*'))
}

/// True when a recipe could continue with `->` at `pos` and what stands
/// there is another recipe step (a name, pattern or `[`) on the same line:
/// the arrow between two steps is missing. On a new line the word is more
/// likely the start of a mistyped statement.
fn forgot_arrow(src: &str, pos: usize, rules: &[Rule], word: &str) -> bool {
    let step_like =
        word.starts_with('[') || word.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_' || c == '*');
    if !rules.contains(&Rule::arrow) || !step_like {
        return false;
    }
    let before = &src[..pos.min(src.len())];
    let gap_start = before.trim_end().len();
    !before[gap_start..].contains('\n')
}

/// A non-ASCII character where pest expected a token: names and keywords
/// are ASCII, so say that instead of listing what was expected.
fn non_ascii(src: &str, pos: usize, c: char) -> Diagnostic {
    let is_name = |c: char| c.is_alphanumeric() || matches!(c, '_' | '.' | '*');
    // The whole word around the character, e.g. `Kämmer`.
    let start = src[..pos].char_indices().rev().take_while(|&(_, c)| is_name(c)).last().map_or(pos, |(i, _)| i);
    let end = pos + src[pos..].chars().take_while(|&c| is_name(c)).map(char::len_utf8).sum::<usize>();
    let end = end.max(pos + c.len_utf8());
    let word = &src[start..end];
    let mut d = Diagnostic::error(codes::syntax::UNEXPECTED, format!("unexpected non-ASCII character `{c}`"))
        .with_primary(Span::new(pos, pos + c.len_utf8()), "not an ASCII character");
    let rule = "names and keywords are ASCII (letters, digits, `_`, `.`)";
    d = match c {
        '\u{2192}' | '\u{2013}' | '\u{2014}' | '\u{2212}' => {
            d.with_help(format!("{rule}; write the arrow between recipe steps as `->`"))
        }
        _ if src[..start].trim_end_matches([' ', '\t']).ends_with(|ch: char| ch.is_ascii_digit()) => {
            d.with_help("units are ASCII too: `s`, `ms`, `min`, `mm/s`, `m/s` or `%`")
        }
        _ if c.is_alphanumeric() && word.chars().count() > 1 => {
            d.with_help(format!("{rule}; rename `{word}` using ASCII letters only"))
        }
        _ => d.with_help(format!("{rule}; remove `{c}` or move it into a comment or string")),
    };
    d
}

/// True for a character that cannot be seen: a control character other
/// than the tab and the line breaks, a space other than the ASCII one, or a
/// zero-width character.
fn is_invisible(c: char) -> bool {
    const ZERO_WIDTH: &[char] = &['\u{00ad}', '\u{180e}', '\u{200b}', '\u{200c}', '\u{200d}', '\u{2060}', '\u{feff}'];
    (c.is_control() && !matches!(c, '\t' | '\n' | '\r'))
        || (!c.is_ascii() && c.is_whitespace())
        || ZERO_WIDTH.contains(&c)
}

/// The first invisible character of the token at `pos`: pest stops at the
/// start of a word (`modu\0le`) as well as at the character itself.
fn invisible_in_token(src: &str, pos: usize) -> Option<(usize, char)> {
    let rest = &src[pos.min(src.len())..];
    for (i, c) in rest.char_indices() {
        if is_invisible(c) {
            return Some((pos + i, c));
        }
        let comment = rest[i..].starts_with("//") || rest[i..].starts_with("/*");
        if c.is_ascii_whitespace() || c == '"' || comment || !c.is_ascii() {
            return None;
        }
    }
    None
}

/// The name of an invisible character, if it has a common one.
fn invisible_name(c: char) -> Option<&'static str> {
    const C0: [&str; 32] = [
        "NUL", "SOH", "STX", "ETX", "EOT", "ENQ", "ACK", "BEL", "BS", "HT", "LF", "VT", "FF", "CR", "SO", "SI", "DLE",
        "DC1", "DC2", "DC3", "DC4", "NAK", "SYN", "ETB", "CAN", "EM", "SUB", "ESC", "FS", "GS", "RS", "US",
    ];
    Some(match c {
        '\u{0}'..='\u{1f}' => C0[c as usize],
        '\u{7f}' => "DEL",
        '\u{a0}' => "no-break space",
        '\u{ad}' => "soft hyphen",
        '\u{2002}' => "en space",
        '\u{2003}' => "em space",
        '\u{2009}' => "thin space",
        '\u{200b}' => "zero-width space",
        '\u{200c}' => "zero-width non-joiner",
        '\u{200d}' => "zero-width joiner",
        '\u{2028}' => "line separator",
        '\u{2029}' => "paragraph separator",
        '\u{202f}' => "narrow no-break space",
        '\u{2060}' => "word joiner",
        '\u{3000}' => "ideographic space",
        '\u{feff}' => "byte-order mark",
        _ => return None,
    })
}

/// An invisible character where a token should be: quoting it would show
/// nothing, so it is named by its code point.
fn invisible(at: usize, c: char) -> Diagnostic {
    let point = format!("U+{:04X}", c as u32);
    let named = match invisible_name(c) {
        Some(name) => format!("{point} ({name})"),
        None => point,
    };
    let (kind, help) = if c == '\u{feff}' {
        ("invisible character", "a byte-order mark may only be the very first character of the file; remove this one")
    } else if c.is_control() {
        (
            "control character",
            "remove it: outside comments and strings a spec holds only visible characters, spaces, tabs and \
             line breaks",
        )
    } else if c.is_whitespace() {
        ("invisible character", "replace it with an ordinary space")
    } else {
        ("invisible character", "remove it; it does not show, but it is not whitespace")
    };
    Diagnostic::error(codes::syntax::UNEXPECTED, format!("unexpected {kind} {named}"))
        .with_primary(Span::new(at, at + c.len_utf8()), format!("{kind} {named}"))
        .with_help(help)
}

/// A `;` where a token should be: statements (and clauses) need no
/// separator, and list items are separated by `,`.
fn semicolon(src: &str, pos: usize, rules: &[Rule]) -> Diagnostic {
    let after = src[pos + 1..].trim_start_matches([' ', '\t']);
    let item_follows = after.starts_with(|c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '*'))
        && !crate::KEYWORDS.iter().any(|k| {
            after
                .strip_prefix(k)
                .is_some_and(|r| !r.starts_with(|c: char| c.is_ascii_alphanumeric() || "_.*".contains(c)))
        });
    let help = if rules.contains(&Rule::comma) && item_follows {
        "the items of a list are separated by `,`, not `;`"
    } else {
        "remove the `;`: statements need no separator, each one ends where the next begins (the canonical \
         layout writes one per line)"
    };
    Diagnostic::error(codes::syntax::UNEXPECTED, "unexpected `;`")
        .with_primary(Span::new(pos, pos + 1), "`;` is not used in .ctool")
        .with_help(help)
}

/// Punctuation that other configuration languages use: `#` comments and
/// `key: value` or `key = value`.
fn foreign_punctuation(src: &str, pos: usize) -> Option<Diagnostic> {
    let c = src[pos.min(src.len())..].chars().next().filter(|c| matches!(c, '#' | ':' | '='))?;
    let d = Diagnostic::error(codes::syntax::UNEXPECTED, format!("unexpected `{c}`"));
    let at = Span::new(pos, pos + 1);
    if c == '#' {
        return Some(
            d.with_primary(at, "`#` does not start a comment")
                .with_help("comments start with `//` and run to the end of the line, or stand between `/*` and `*/`"),
        );
    }
    let word = word_before(src, prev_token_end(src, pos));
    let help = if word.starts_with(|c: char| c.is_ascii_alphabetic()) {
        format!("write the value right after `{word}`, with no `{c}` in between")
    } else {
        format!("remove the `{c}`: a keyword or setting is followed directly by its value")
    };
    Some(d.with_primary(at, format!("`{c}` is not used in .ctool")).with_help(help))
}

/// `module PM-1 ...`: a `-` inside a name, which the parser reads as the
/// name `PM` followed by the number `-1`.
fn hyphen_in_name(src: &str, pos: usize) -> Option<Diagnostic> {
    let is_name = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '*');
    let rest = &src[pos.min(src.len())..];
    if !rest.starts_with('-') || rest.starts_with("->") || !rest[1..].starts_with(is_name) {
        return None;
    }
    let start = pos - src[..pos].chars().rev().take_while(|&c| is_name(c)).map(char::len_utf8).sum::<usize>();
    let starts_name = src[start..pos].starts_with(|c: char| c.is_ascii_alphabetic() || matches!(c, '_' | '*'));
    // After a number and its unit (`1 m/s-2`) the word is not a name.
    if !starts_name || src[..start].ends_with('/') {
        return None;
    }
    // The whole word, every `-` in it included: `PM-1-a`.
    let mut end = pos;
    while let Some(c) = src[end..].chars().next() {
        let hyphen = c == '-' && !src[end..].starts_with("->") && src[end + 1..].starts_with(is_name);
        if !is_name(c) && !hyphen {
            break;
        }
        end += 1;
    }
    let word = &src[start..end];
    let (under, dot) = (word.replace('-', "_"), word.replace('-', "."));
    Some(
        Diagnostic::error(codes::syntax::UNEXPECTED, format!("`{word}` is not a name: a name cannot contain `-`"))
            .with_primary(Span::new(pos, pos + 1), "`-` is not allowed in a name")
            .with_help(format!("names are ASCII letters, digits, `_` and `.`; write `{under}` or `{dot}`")),
    )
}

/// `recipe LP -> PM.1, PM.2 -> LP`: a comma after a recipe step. The step
/// was meant to list several modules, which takes brackets.
fn unbracketed_step(src: &str, pos: usize) -> String {
    let is_name = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '*');
    let before = src[..pos].trim_end();
    let first = &before[before.trim_end_matches(is_name).len()..];
    let after = src[pos + 1..].trim_start();
    let second = &after[..after.len() - after.trim_start_matches(is_name).len()];
    if first.is_empty() || second.is_empty() {
        "a recipe step that lists several modules is written in brackets, e.g. `[PM.1, PM.2]`".to_string()
    } else {
        format!("a recipe step that lists several modules is written in brackets: `[{first}, {second}]`")
    }
}

#[cfg(test)]
mod tests {
    use crate::diag::Diagnostic;

    /// The one syntax error of `src`.
    fn error(src: &str) -> Diagnostic {
        let mut d = crate::parse(src).expect_err(src).0;
        assert_eq!(d.len(), 1, "{src}");
        d.remove(0)
    }

    /// A tool block with `body` after its `handling` statement.
    fn tool(body: &str) -> String {
        format!("tool t {{\n    handling 1.5 s\n{body}\n}}\n")
    }

    fn still_open(d: &Diagnostic) -> Option<usize> {
        d.labels.iter().find(|l| l.message.contains("is still open")).map(|l| l.span.start)
    }

    #[test]
    fn the_open_bracket_hint_needs_a_bracket_that_is_never_closed() {
        for body in [
            "    module PM-1 at (0, 0, 0)",
            "    handling 1.5 s;",
            "    robot R arms 1 {\n        pick from LP PM\n    }",
            "    module PM at (0 mm, 0, 0)",
            "    loadport LP at (0, 0, 0) \0",
            "    run { horizon 1000 s dt }",
        ] {
            let src = tool(body);
            assert_eq!(still_open(&error(&src)), None, "{src}");
        }
        // The robot's `{` is never closed: the last `}` closes it and the
        // tool's is left open. The hint names the innermost one.
        let src = tool("    robot R arms 1 {\n        noop\n    recipe LP -> LP");
        assert_eq!(still_open(&error(&src)), src.find("1 {").map(|i| i + 2));
        let src = tool("    recipe LP -> [PM.1, PM.2 -> LP");
        assert_eq!(still_open(&error(&src)), src.find('['));
        let src = tool("    module PM at (1000, 0, 0 process 30 s\n    module PM.2 at (0, 0, 0)");
        assert_eq!(still_open(&error(&src)), src.find('('));
    }

    #[test]
    fn a_missing_comma_in_a_list_is_named() {
        let d = error(&tool("    robot R arms 1 {\n        pick from LP PM\n    }"));
        assert!(d.help.as_deref().is_some_and(|h| h.contains("separated by `,`")), "{d:?}");
        // After an arm list, the missing word is more likely `from`.
        let d = error(&tool("    robot R arms 1 {\n        pick arm 1 LP\n    }"));
        assert!(!d.help.as_deref().is_some_and(|h| h.contains("separated by `,`")), "{d:?}");
    }

    /// The message of the one error of `src`, with the text of its primary
    /// label and its help.
    fn said(src: &str) -> (String, String, String) {
        let d = error(src);
        assert_eq!(still_open(&d), None, "{src}: {d:?}");
        let primary = d.labels.iter().find(|l| l.primary).expect("a primary label");
        (d.message.clone(), primary.message.clone(), d.help.clone().unwrap_or_default())
    }

    #[test]
    fn control_and_invisible_characters_are_named() {
        for (body, point) in [
            ("    loadport LP at (0, 0, 0)\0", "U+0000 (NUL)"),
            ("    modu\0le PM at (0, 0, 0)", "U+0000 (NUL)"),
            ("    module PM\u{7}1 at (0, 0, 0)", "U+0007 (BEL)"),
            ("    module PM at (0, 0, 0) \u{c}", "U+000C (FF)"),
            ("    module PM at (0, 0, 0)\u{7f}", "U+007F (DEL)"),
            ("    module PM at (0, 0, 0)\u{85}", "U+0085"),
            ("    module\u{a0}PM at (0, 0, 0)", "U+00A0 (no-break space)"),
            ("    module PM\u{200b}.1 at (0, 0, 0)", "U+200B (zero-width space)"),
            ("    \u{feff}module PM at (0, 0, 0)", "U+FEFF (byte-order mark)"),
        ] {
            let src = tool(body);
            let (message, label, help) = said(&src);
            assert!(message.contains(point) && label.contains(point), "{src:?}: {message} / {label}");
            assert!(!help.is_empty());
        }
        // Inside comments and strings they are text.
        assert!(crate::parse("tool t { // a\u{0}b\n}\n").is_ok());
    }

    #[test]
    fn a_semicolon_is_named() {
        for body in ["    loadport LP at (0, 0, 0);", "    recipe LP -> PM;", "    run { dt 1 s; }"] {
            let (message, _, help) = said(&tool(body));
            assert_eq!(message, "unexpected `;`");
            assert!(help.contains("no separator"), "{body}: {help}");
        }
        let (_, _, help) = said(&tool("    robot R arms 1 {\n        pick from LP; PM\n    }"));
        assert!(help.contains("separated by `,`"), "{help}");
    }

    #[test]
    fn a_hyphen_in_a_name_is_named() {
        for (src, word, fix) in [
            (tool("    module PM-1 at (0, 0, 0)"), "PM-1", "`PM_1` or `PM.1`"),
            (tool("    robot TR-1 arms 1 {\n    }"), "TR-1", "`TR_1` or `TR.1`"),
            (tool("    recipe LP -> PM-1 -> LP"), "PM-1", "`PM_1` or `PM.1`"),
            (tool("    recipe LP->Etch-A-2->LP"), "Etch-A-2", "`Etch_A_2` or `Etch.A.2`"),
            (tool("    robot R arms 1 {\n        pick from LP, PM-*\n    }"), "PM-*", "`PM_*` or `PM.*`"),
            ("tool my-tool {\n}\n".to_string(), "my-tool", "`my_tool` or `my.tool`"),
        ] {
            let (message, label, help) = said(&src);
            assert!(message.contains(&format!("`{word}` is not a name")), "{src}: {message}");
            assert!(label.contains('-') && help.contains(fix), "{src}: {help}");
        }
        // A minus after a number is not in a name.
        let (message, ..) = said(&tool("    module PM at (1000-500, 0, 0)"));
        assert!(!message.contains("not a name"), "{message}");
    }

    #[test]
    fn a_byte_order_mark_and_crlf_line_endings_are_accepted() {
        let src = "// a tool\ntool t {\n    handling 1.5 s\n    /* two\n       lines */\n    recipe LP -> PM -> LP // the route\n}\n";
        let plain = crate::parse(src).expect("valid");
        let windows = format!("\u{feff}{}", src.replace('\n', "\r\n"));
        let marked = crate::parse(&windows).expect("a BOM and CRLF are accepted");
        assert_eq!(plain.tool.items.len(), marked.tool.items.len());
        // The spans point into the text as given, the mark included.
        let handling = marked.tool.items[0].span();
        assert_eq!(&windows[handling.start..handling.end], "handling 1.5 s");
        // The canonical layout has neither.
        assert_eq!(crate::format(&marked, &windows), crate::format(&plain, src));
    }

    #[test]
    fn a_keyword_as_a_name_is_a_reserved_word() {
        use crate::codes::syntax::RESERVED_WORD;
        let robot = |clauses: &str| tool(&format!("    robot R arms 1 {{\n{clauses}\n    }}"));
        for (src, word, hint) in [
            (tool("    module step at (0, 0, 0)"), "step", "`Step` or `step_1`"),
            (tool("    module /* a comment */ step at (0, 0, 0)"), "step", "`Step` or `step_1`"),
            (tool("    robot to arms 1 {\n    }"), "to", "`To` or `to_1`"),
            (tool("    loadport at (0, 0, 0)"), "at", "`At` or `at_1`"),
            ("tool module {\n}\n".to_string(), "module", "`Module` or `module_1`"),
            (tool("    recipe LP -> step -> LP"), "step", "a name must stand here"),
            (tool("    deadlock {\n        holding R.1\n        full step 1\n    }"), "step", "a name must stand here"),
            (robot("        pick from LP,\n        move to LP"), "move", "the `,` after `LP`"),
            (robot("        pick from LP, // and\n        place into LP"), "place", "remove the `,`"),
        ] {
            let d = error(&src);
            assert_eq!(d.code, RESERVED_WORD, "{src}");
            assert_eq!(d.message, format!("`{word}` is a reserved word and cannot be a name"), "{src}");
            assert!(d.help.as_deref().is_some_and(|h| h.contains(hint)), "{src}: {:?}", d.help);
        }
    }

    #[test]
    fn an_empty_file_says_what_a_spec_starts_with() {
        use crate::codes::syntax::EMPTY_FILE;
        for src in ["", "  \n\t\r\n", "// TODO\n", "/* a */ // b\n\n", "\u{feff}", "\u{feff}// c\r\n"] {
            let d = error(src);
            assert_eq!(d.code, EMPTY_FILE, "{src:?}");
            assert!(d.help.as_deref().is_some_and(|h| h.contains("tool NAME {")), "{src:?}");
            let primary = d.primary_span().unwrap();
            assert!(primary.end <= src.len() && src.is_char_boundary(primary.start), "{src:?}");
        }
        let d = error("module PM at (0, 0, 0)\n");
        assert_eq!(d.code, crate::codes::syntax::UNEXPECTED);
        assert!(d.help.as_deref().is_some_and(|h| h.contains("starts with `tool NAME { ... }`")), "{d:?}");
        let d = error("tool a {\n}\ntool b {\n}\n");
        assert!(d.help.as_deref().is_some_and(|h| h.contains("exactly one `tool` block")), "{d:?}");
    }

    #[test]
    fn a_unit_after_a_bare_number_is_named() {
        for (body, hint) in [
            ("    loadport LP at (0 mm, 0, 0)", "positions are in millimetres"),
            ("    loadport LP at (0, 0, 0mm)", "positions are in millimetres"),
            ("    loadport LP at (0, 0, 0) wafers 25 pcs", "plain numbers; remove `pcs`"),
            ("    robot R arms 2 s speed 1 m/s {\n    }", "plain numbers; remove `s`"),
            ("    deadlock {\n        holding R.1\n        step 2 s\n    }", "remove `s`"),
        ] {
            let src = tool(body);
            let (message, label, help) = said(&src);
            assert!(message.starts_with("unexpected unit"), "{src}: {message}");
            assert_eq!(label, "this number takes no unit");
            assert!(help.contains(hint), "{src}: {help}");
        }
        // A missing `from` is not a unit.
        let (message, ..) = said(&tool("    robot R arms 1 {\n        pick arm 1 LP\n    }"));
        assert_eq!(message, "unexpected `LP`");
    }

    #[test]
    fn comments_and_assignments_of_other_languages_are_named() {
        let (message, _, help) = said(&tool("    # the load port\n    loadport LP at (0, 0, 0)"));
        assert_eq!(message, "unexpected `#`");
        assert!(help.contains("`//`"), "{help}");
        for (body, c, word) in [
            ("    variation: 10 %", ':', "variation"),
            ("    module PM at (0, 0, 0) process = 30 s", '=', "process"),
            ("    run {\n        dt = 1 s\n    }", '=', "dt"),
        ] {
            let (message, _, help) = said(&tool(body));
            assert_eq!(message, format!("unexpected `{c}`"));
            assert!(help.contains(&format!("right after `{word}`, with no `{c}`")), "{body}: {help}");
        }
    }

    #[test]
    fn infinity_and_nan_are_not_numbers() {
        for (body, word) in [
            ("    module PM at (0, 0, 0) process inf s", "inf"),
            ("    module PM at (0, 0, 0) process -inf s", "-inf"),
            ("    module PM at (inf, 0, 0)", "inf"),
            ("    loadport LP at (0, 0, 0) wafers NaN", "NaN"),
        ] {
            let d = error(&tool(body));
            assert_eq!(d.code, crate::codes::syntax::BAD_NUMBER, "{body}");
            assert_eq!(d.message, format!("`{word}` is out of range: numbers must be finite"));
        }
        // Where a name goes, `inf` is one.
        assert!(crate::parse(&tool("    module inf at (0, 0, 0)")).is_ok());
    }
}
