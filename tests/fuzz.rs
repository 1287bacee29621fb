//! Property tests of the front end: whatever the input, `check_source` and
//! the renderer must not panic, every label must lie inside the source, and
//! whatever parses must survive the formatter (same AST, idempotent).
//!
//! Inputs: random bytes (lossy UTF-8), random printable text, random token
//! soup inside a `tool` block, and random mutations of the files in
//! `examples/` (byte ranges deleted, tokens inserted, lines duplicated or
//! swapped). Case counts are kept modest so the file runs in seconds.

use ctoolc::render::{render_all, Style};
use proptest::prelude::*;
use proptest::sample::select;
use serde_json::Value;

const EXAMPLES: [(&str, &str); 3] = [
    ("radial.ctool", include_str!("../examples/radial.ctool")),
    ("track.ctool", include_str!("../examples/track.ctool")),
    ("track-paper.ctool", include_str!("../examples/track-paper.ctool")),
];

/// Tokens inserted by the mutations and used by the token soup; a few are
/// multi-byte so that char boundaries matter.
const TOKENS: &[&str] = &[
    "{",
    "}",
    "(",
    ")",
    "[",
    "]",
    ",",
    "->",
    "-",
    ">",
    "*",
    ".",
    "0",
    "1",
    "1.5",
    "-3",
    "1.2.3",
    "1__0",
    "_",
    "s",
    "ms",
    "min",
    "mm/s",
    "m/s",
    "%",
    "sec",
    "module",
    "buffer",
    "airlock",
    "loadport",
    "robot",
    "recipe",
    "deadlock",
    "pick",
    "place",
    "move",
    "noop",
    "arm",
    "arms",
    "from",
    "into",
    "to",
    "at",
    "process",
    "wafers",
    "speed",
    "holding",
    "full",
    "step",
    "handling",
    "variation",
    "none",
    "start",
    "empty",
    "run",
    "reward",
    "padding",
    "options",
    "horizon",
    "dt",
    "units",
    "robots",
    "selection",
    "on",
    "off",
    "tool",
    "X",
    "R.1",
    "R.3",
    "PM.*",
    "P*x",
    "\"",
    "\"label\"",
    "//",
    "// c\n",
    "/*",
    "*/",
    "/* c */",
    "\n",
    " ",
    "\t",
    "é",
    "→",
    "\u{feff}",
    "\r\n",
    "2e3",
    "1.5e-3",
    "1e400",
    "1e-400",
    "1e",
    "1e3.5",
    ";",
    "PM-1",
    "\0",
    "\u{c}",
    "\u{a0}",
    "\u{200b}",
    "km/h",
    "h",
    "mm",
];

/// `cases` per property, unless `PROPTEST_CASES` asks for another number
/// (e.g. `PROPTEST_CASES=20000` for a long fuzzing run).
fn config(cases: u32) -> ProptestConfig {
    let cases = crate::proptest_cases(cases);
    ProptestConfig {
        cases,
        // Failures are printed with their minimal input; no regression file
        // is written next to the sources.
        failure_persistence: None,
        max_shrink_iters: 2048,
        ..ProptestConfig::default()
    }
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Removes every span (named or a tuple variant's) from a serialised AST.
fn strip_spans(v: &mut Value) {
    fn is_span(v: &Value) -> bool {
        v.as_object().is_some_and(|m| {
            m.len() == 2 && m.get("start").is_some_and(Value::is_u64) && m.get("end").is_some_and(Value::is_u64)
        })
    }
    match v {
        Value::Object(m) => {
            m.retain(|k, _| k != "span" && !k.ends_with("_span"));
            m.values_mut().for_each(strip_spans);
        }
        Value::Array(a) => {
            a.retain(|x| !is_span(x));
            a.iter_mut().for_each(strip_spans);
        }
        _ => {}
    }
}

fn ast_without_spans(f: &ctool_grammar::ast::File) -> Value {
    let mut v = serde_json::to_value(f).expect("the AST serialises");
    strip_spans(&mut v);
    v
}

/// Checks, renders and (when it parses) formats `src`; panics on any broken
/// invariant.
fn exercise(src: &str, format: bool) {
    let out = ctoolc::check::check_source(src);
    if out.ok() {
        assert!(!out.diagnostics.has_errors(), "a valid tool with errors");
    } else {
        assert!(out.diagnostics.has_errors(), "rejected without an error");
    }
    for d in out.diagnostics.iter() {
        assert!(!d.labels.is_empty(), "`{}` has no label", d.code);
        for l in &d.labels {
            assert!(
                l.span.start <= l.span.end
                    && l.span.end <= src.len()
                    && src.is_char_boundary(l.span.start)
                    && src.is_char_boundary(l.span.end),
                "`{}` has a label outside the source or inside a character: {:?} (len {})",
                d.code,
                l.span,
                src.len()
            );
        }
    }
    // The open-bracket hint is only given for a bracket that is never closed.
    if out.diagnostics.iter().any(|d| d.labels.iter().any(|l| l.message.ends_with("is still open"))) {
        assert!(
            !ctool_grammar::lex::open_brackets(src, src.len()).is_empty(),
            "an open-bracket hint, but every bracket is closed"
        );
    }
    if !out.diagnostics.is_empty() {
        let text = render_all(&out.diagnostics, "fuzz.ctool", src, Style::PLAIN);
        assert!(!text.is_empty());
        // (A source with a raw ESC byte is echoed as it is.)
        if !src.contains('\u{1b}') {
            assert!(!text.contains('\u{1b}'), "ANSI codes in the plain rendering");
        }
        let colored = render_all(&out.diagnostics, "fuzz.ctool", src, Style { color: true, width: 60 });
        assert!(!colored.is_empty());
    }
    if format {
        if let Ok(file) = ctool_grammar::parse(src) {
            let once = ctool_grammar::format(&file, src);
            let again = ctool_grammar::parse(&once).unwrap_or_else(|d| {
                panic!(
                    "the formatted text does not parse:\n{}\n--- formatted\n{once}",
                    render_all(&d, "formatted.ctool", &once, Style::PLAIN)
                )
            });
            assert!(
                ast_without_spans(&file) == ast_without_spans(&again),
                "the formatted text parses to another AST\n--- formatted\n{once}"
            );
            let twice = ctool_grammar::format(&again, &once);
            assert!(once == twice, "formatting is not idempotent\n--- once\n{once}\n--- twice\n{twice}");
        }
    }
}

// ---------------------------------------------------------- random input

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn random_bytes_do_not_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        exercise(&String::from_utf8_lossy(&bytes), true);
    }

    #[test]
    fn random_printable_text_does_not_panic(s in "[ -~\t\n]{0,600}") {
        exercise(&s, true);
    }

    #[test]
    fn random_unicode_does_not_panic(s in "\\PC{0,300}") {
        exercise(&s, true);
    }

    #[test]
    fn random_tool_bodies_do_not_panic(
        toks in proptest::collection::vec(select(TOKENS), 0..120),
        seps in proptest::collection::vec(select(&[" ", " ", "\n", ""][..]), 120),
        close in any::<bool>(),
    ) {
        let mut s = String::from("tool t {\n");
        for (t, sep) in toks.iter().zip(seps) {
            s.push_str(t);
            s.push_str(sep);
        }
        if close {
            s.push_str("\n}\n");
        }
        exercise(&s, true);
    }
}

// -------------------------------------------------- mutations of examples

#[derive(Clone, Debug)]
enum Mutation {
    /// Delete `len` bytes from a position (both moved to char boundaries).
    Delete(usize, usize),
    /// Insert tokens at a position (moved to a char boundary).
    Insert(usize, Vec<&'static str>),
    /// Duplicate a line.
    DuplicateLine(usize),
    /// Swap two lines.
    SwapLines(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1usize..64).prop_map(|(at, len)| Mutation::Delete(at, len)),
        (any::<usize>(), proptest::collection::vec(select(TOKENS), 1..4)).prop_map(|(at, t)| Mutation::Insert(at, t)),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
    ]
}

fn apply(src: &str, m: &Mutation) -> String {
    match m {
        Mutation::Delete(at, len) => {
            let start = floor_char_boundary(src, at % (src.len() + 1));
            let end = floor_char_boundary(src, start.saturating_add(*len));
            format!("{}{}", &src[..start], &src[end..])
        }
        Mutation::Insert(at, toks) => {
            let at = floor_char_boundary(src, at % (src.len() + 1));
            // Tokens separated by spaces, as a person would type them.
            let text = toks.join(" ");
            format!("{} {text} {}", &src[..at], &src[at..])
        }
        Mutation::DuplicateLine(i) => {
            let mut lines: Vec<&str> = src.split_inclusive('\n').collect();
            if lines.is_empty() {
                return src.to_string();
            }
            let i = i % lines.len();
            lines.insert(i, lines[i]);
            lines.concat()
        }
        Mutation::SwapLines(a, b) => {
            let mut lines: Vec<&str> = src.split_inclusive('\n').collect();
            if lines.is_empty() {
                return src.to_string();
            }
            let (a, b) = (a % lines.len(), b % lines.len());
            lines.swap(a, b);
            lines.concat()
        }
    }
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn mutated_examples_do_not_panic(
        which in 0..EXAMPLES.len(),
        muts in proptest::collection::vec(mutation(), 1..5),
    ) {
        let mut src = EXAMPLES[which].1.to_string();
        for m in &muts {
            src = apply(&src, m);
        }
        exercise(&src, true);
    }
}

/// Characters that may not stand outside comments and strings, with what
/// the error must call them.
const STRAY: &[(char, &str)] = &[
    ('\0', "U+0000"),
    ('\u{1}', "U+0001"),
    ('\u{c}', "U+000C"),
    ('\u{7f}', "U+007F"),
    ('\u{a0}', "U+00A0"),
    ('\u{200b}', "U+200B"),
    ('\u{feff}', "U+FEFF"),
];

proptest! {
    #![proptest_config(config(256))]

    /// A control or invisible character inserted anywhere in an example is
    /// accepted (in a comment or string) or named by its code point.
    #[test]
    fn stray_characters_are_named(which in 0..EXAMPLES.len(), at in any::<usize>(), c in select(STRAY)) {
        let src = EXAMPLES[which].1;
        let at = floor_char_boundary(src, at % (src.len() + 1));
        let src = format!("{}{}{}", &src[..at], c.0, &src[at..]);
        let out = ctoolc::check::check_source(&src);
        for d in out.diagnostics.iter().filter(|d| d.code == ctool_grammar::codes::syntax::UNEXPECTED) {
            prop_assert!(d.message.contains(c.1), "{:?} at {at}: {}", c.0, d.message);
        }
        exercise(&src, true);
    }

    /// Whitespace and comments alone (with or without a byte-order mark)
    /// are an empty file, not "unexpected end of file".
    #[test]
    fn blank_files_are_empty_files(
        parts in proptest::collection::vec(select(&[" ", "\n", "\t", "\r\n", "// c\n", "/* c */", "/* a\nb */"][..]), 0..12),
        bom in any::<bool>(),
    ) {
        let src = format!("{}{}", if bom { "\u{feff}" } else { "" }, parts.concat());
        let out = ctoolc::check::check_source(&src);
        let codes: Vec<&str> = out.diagnostics.iter().map(|d| d.code.as_str()).collect();
        prop_assert_eq!(codes, vec![ctool_grammar::codes::syntax::EMPTY_FILE]);
        exercise(&src, true);
    }
}

/// A byte-order mark and Windows line endings change nothing: every example
/// checks with the same actions and formats to the same text.
#[test]
fn byte_order_mark_and_crlf_change_nothing() {
    for (name, src) in EXAMPLES {
        let windows = format!("\u{feff}{}", src.replace('\n', "\r\n"));
        let (a, b) = (ctoolc::check::check_source(src), ctoolc::check::check_source(&windows));
        assert!(b.ok(), "{name} with a BOM and CRLF is rejected");
        assert_eq!(a.tool.map(|t| t.actions.len()), b.tool.map(|t| t.actions.len()), "{name}");
        let formatted = ctool_grammar::format(&ctool_grammar::parse(&windows).unwrap(), &windows);
        assert!(formatted == *src, "{name}: the BOM/CRLF text does not format to the example");
        exercise(&windows, true);
    }
}

/// The mutations themselves keep the text valid UTF-8 and change it.
#[test]
fn mutations_respect_char_boundaries() {
    let src = "tool é {\n    → x\n}\n";
    for at in 0..src.len() + 3 {
        for len in 0..6 {
            let _ = apply(src, &Mutation::Delete(at, len));
        }
        let _ = apply(src, &Mutation::Insert(at, vec!["é"]));
    }
    assert_eq!(apply(src, &Mutation::SwapLines(0, 2)), "}\n    → x\ntool é {\n");
    assert_eq!(apply(src, &Mutation::DuplicateLine(1)), "tool é {\n    → x\n    → x\n}\n");
}

/// Every example passes `exercise` unmutated (a sanity check of the harness).
#[test]
fn examples_pass_the_harness() {
    for (name, src) in EXAMPLES {
        assert!(ctoolc::check::check_source(src).ok(), "{name}");
        exercise(src, true);
    }
}
