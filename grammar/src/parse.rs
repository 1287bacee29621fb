//! pest parser and the conversion of its parse tree into the typed AST.

mod errors;

use crate::ast::*;
use crate::codes;
use crate::diag::{Diagnostic, Diagnostics};
use crate::lex;
use errors::pest_error;
use pest::iterators::Pair;
use pest::Parser as _;

#[derive(pest_derive::Parser)]
#[grammar = "ctool.pest"]
struct CtoolParser;

/// Parses a `.ctool` source text into its AST, or returns every syntax
/// diagnostic found (an unterminated comment or string, the first parse
/// error, and every malformed number). A byte-order mark at the start is
/// allowed.
pub fn parse(src: &str) -> Result<File, Diagnostics> {
    // The mark becomes spaces of its byte length, so that every span is
    // still an offset into `src`.
    let unmarked;
    let src = match src.strip_prefix('\u{feff}') {
        Some(rest) => {
            unmarked = format!("{}{rest}", " ".repeat('\u{feff}'.len_utf8()));
            unmarked.as_str()
        }
        None => src,
    };
    lex::scan(src).map_err(|d| Diagnostics(vec![d]))?;
    let mut pairs = match CtoolParser::parse(Rule::file, src) {
        Ok(p) => p,
        Err(e) => return Err(Diagnostics(vec![pest_error(src, &e)])),
    };
    let file = pairs.next().expect("file rule");
    let mut b = Builder { errors: Diagnostics::new() };
    let tool = b.tool(file.into_inner().next().expect("tool"));
    if b.errors.is_empty() {
        Ok(File { tool })
    } else {
        Err(b.errors)
    }
}

/// The span of a node, from its first to the end of its last real token.
///
/// pest's span of a non-atomic rule that ends in a repetition (`name_list`,
/// `module_attr*`, ...) also covers the whitespace and comments skipped
/// before the repetition gave up; diagnostics and the formatter's blank-line
/// and trailing-comment logic want the end of the last token instead.
fn span_of(p: &Pair<'_, Rule>) -> Span {
    let s = p.as_span();
    Span::new(s.start(), token_end(p))
}

/// The end of the last token of `p`: atomic and compound-atomic rules end
/// where they end (a string at its closing quote); other rules end with
/// their last inner pair.
fn token_end(p: &Pair<'_, Rule>) -> usize {
    let atomic =
        matches!(p.as_rule(), Rule::name | Rule::number | Rule::unit | Rule::quantity | Rule::string | Rule::word);
    if atomic {
        return p.as_span().end();
    }
    match p.clone().into_inner().last() {
        Some(last) => token_end(&last),
        None => p.as_span().end(),
    }
}

struct Builder {
    errors: Diagnostics,
}

impl Builder {
    fn tool(&mut self, p: Pair<'_, Rule>) -> Tool {
        let span = span_of(&p);
        let mut name = None;
        let mut items = Vec::new();
        for c in p.into_inner() {
            match c.as_rule() {
                Rule::name => name = Some(ident(&c)),
                Rule::kw_tool | Rule::lbrace | Rule::rbrace => {}
                _ => items.push(self.item(c)),
            }
        }
        Tool { name: name.expect("tool name"), items, span }
    }

    fn item(&mut self, p: Pair<'_, Rule>) -> Item {
        let span = span_of(&p);
        match p.as_rule() {
            Rule::handling => {
                let q = p.into_inner().find(|c| c.as_rule() == Rule::quantity).expect("quantity");
                Item::Handling(Handling { value: self.quantity(q), span })
            }
            Rule::variation => {
                let q = p.into_inner().find(|c| c.as_rule() == Rule::quantity);
                Item::Variation(Variation { value: q.map(|q| self.quantity(q)), span })
            }
            Rule::start => {
                let full = p.into_inner().any(|c| c.as_rule() == Rule::kw_full);
                let state = if full { StartState::Full } else { StartState::Empty };
                Item::Start(Start { state, span })
            }
            Rule::module_decl => Item::Module(self.module(p)),
            Rule::robot_decl => Item::Robot(self.robot(p)),
            Rule::recipe => Item::Recipe(self.recipe(p)),
            Rule::mix => Item::Mix(self.mix(p)),
            Rule::deadlock => Item::Deadlock(self.deadlock(p)),
            Rule::deadlock_auto => Item::DeadlockAuto(span_of(&p)),
            Rule::settings_block => Item::Settings(self.settings(p)),
            r => unreachable!("unexpected item rule {r:?}"),
        }
    }

    fn module(&mut self, p: Pair<'_, Rule>) -> ModuleDecl {
        let span = span_of(&p);
        let mut inner = p.into_inner();
        let kw = inner.next().expect("kind");
        let kind = match kw.as_rule() {
            Rule::kw_loadport => ModuleKind::LoadPort,
            Rule::kw_airlock => ModuleKind::Airlock,
            Rule::kw_module => ModuleKind::Process,
            _ => ModuleKind::Buffer,
        };
        let name = ident(&inner.next().expect("name"));
        let mut attrs = Vec::new();
        for a in inner {
            let aspan = span_of(&a);
            let rule = a.as_rule();
            if rule == Rule::attr_clean {
                // clean every N wafers for T
                let parts: Vec<_> = a.into_inner().collect();
                let every = self.number(&parts[2]);
                let time = self.quantity(parts[5].clone());
                attrs.push(ModuleAttr::Clean { every, time, span: aspan });
                continue;
            }
            if rule == Rule::attr_residency {
                let mut parts = a.into_inner().skip(1);
                let limit = self.quantity(parts.next().expect("the limit"));
                let scrap = parts.next().map(|s| span_of(&s));
                attrs.push(ModuleAttr::Residency { limit, scrap, span: aspan });
                continue;
            }
            let v = a.into_inner().nth(1).expect("attribute value");
            attrs.push(match rule {
                Rule::attr_at => ModuleAttr::At(self.position(v), aspan),
                Rule::attr_process => ModuleAttr::Process(self.quantity(v), aspan),
                _ => ModuleAttr::Wafers(self.number(&v), aspan),
            });
        }
        ModuleDecl { kind, kind_span: span_of(&kw), name, attrs, span }
    }

    fn robot(&mut self, p: Pair<'_, Rule>) -> RobotDecl {
        let span = span_of(&p);
        let mut name = None;
        let mut attrs = Vec::new();
        let mut reach = Vec::new();
        let mut body_start = span.end;
        for c in p.into_inner() {
            let cspan = span_of(&c);
            match c.as_rule() {
                Rule::kw_robot | Rule::rbrace => {}
                Rule::lbrace => body_start = cspan.start,
                Rule::name => name = Some(ident(&c)),
                Rule::attr_arms => {
                    let v = c.into_inner().nth(1).expect("arms");
                    attrs.push(RobotAttr::Arms(self.number(&v), cspan));
                }
                Rule::attr_speed => {
                    let v = c.into_inner().nth(1).expect("speed");
                    attrs.push(RobotAttr::Speed(self.quantity(v), cspan));
                }
                Rule::attr_at => {
                    let v = c.into_inner().nth(1).expect("position");
                    attrs.push(RobotAttr::At(self.position(v), cspan));
                }
                _ => reach.push(self.reach(c)),
            }
        }
        RobotDecl { name: name.expect("robot name"), attrs, reach, span, body_span: Span::new(body_start, span.end) }
    }

    fn reach(&mut self, p: Pair<'_, Rule>) -> Reach {
        let span = span_of(&p);
        let kind = match p.as_rule() {
            Rule::reach_pick => ReachKind::Pick,
            Rule::reach_place => ReachKind::Place,
            Rule::reach_move => ReachKind::Move,
            _ => ReachKind::Noop,
        };
        let mut arms = None;
        let mut targets = Vec::new();
        for c in p.into_inner() {
            match c.as_rule() {
                Rule::arm_list => {
                    let list = c.into_inner().nth(1).expect("number list");
                    arms = Some(self.number_list(list));
                }
                Rule::name_list => targets = name_list(c),
                _ => {}
            }
        }
        Reach { kind, arms, targets, span }
    }

    fn mix(&mut self, p: Pair<'_, Rule>) -> Mix {
        let span = span_of(&p);
        let mut entries = Vec::new();
        for e in p.into_inner().filter(|c| c.as_rule() == Rule::mix_entry) {
            let mut inner = e.into_inner();
            let name = ident(&inner.next().expect("name"));
            let count = inner.next().map(|n| self.number(&n));
            entries.push((name, count));
        }
        Mix { entries, span }
    }

    fn recipe(&mut self, p: Pair<'_, Rule>) -> Recipe {
        let span = span_of(&p);
        let inner: Vec<Pair<'_, Rule>> = p.into_inner().collect();
        let name = inner.iter().position(|c| c.as_rule() == Rule::colon).map(|i| ident(&inner[i - 1]));
        let steps = inner
            .into_iter()
            .filter(|c| c.as_rule() == Rule::recipe_step)
            .map(|s| {
                let sspan = span_of(&s);
                let mut patterns = Vec::new();
                let mut bracketed = false;
                for c in s.into_inner() {
                    match c.as_rule() {
                        Rule::name => patterns.push(ident(&c)),
                        Rule::name_list => {
                            bracketed = true;
                            patterns = name_list(c);
                        }
                        _ => {}
                    }
                }
                RecipeStep { patterns, bracketed, span: sspan }
            })
            .collect();
        Recipe { name, steps, span }
    }

    fn deadlock(&mut self, p: Pair<'_, Rule>) -> Deadlock {
        let span = span_of(&p);
        let mut label = None;
        let mut clauses = Vec::new();
        for c in p.into_inner() {
            let cspan = span_of(&c);
            match c.as_rule() {
                Rule::string => {
                    let inner = c.into_inner().next().expect("string inner");
                    label = Some(StringLit { text: inner.as_str().to_string(), span: cspan });
                }
                Rule::clause_holding => {
                    let l = c.into_inner().nth(1).expect("names");
                    clauses.push(DeadlockClause::Holding(name_list(l), cspan));
                }
                Rule::clause_full => {
                    let l = c.into_inner().nth(1).expect("names");
                    clauses.push(DeadlockClause::Full(name_list(l), cspan));
                }
                Rule::clause_step => {
                    let l = c.into_inner().nth(1).expect("numbers");
                    clauses.push(DeadlockClause::Step(self.number_list(l), cspan));
                }
                Rule::clause_empty => {
                    let l = c.into_inner().nth(1).expect("names");
                    clauses.push(DeadlockClause::Empty(name_list(l), cspan));
                }
                Rule::clause_carrying => {
                    let l = c.into_inner().nth(1).expect("numbers");
                    clauses.push(DeadlockClause::Carrying(self.number_list(l), cspan));
                }
                _ => {}
            }
        }
        Deadlock { label, clauses, span }
    }

    fn settings(&mut self, p: Pair<'_, Rule>) -> SettingsBlock {
        let span = span_of(&p);
        let mut inner = p.into_inner();
        let kw = inner.next().expect("kind");
        let kind = match kw.as_rule() {
            Rule::kw_reward => SettingsKind::Reward,
            Rule::kw_padding => SettingsKind::Padding,
            Rule::kw_run => SettingsKind::Run,
            _ => SettingsKind::Options,
        };
        let mut entries = Vec::new();
        for s in inner.filter(|c| c.as_rule() == Rule::setting) {
            let sspan = span_of(&s);
            let mut it = s.into_inner();
            let key = ident(&it.next().expect("key"));
            let v = it.next().expect("value");
            let value = if v.as_rule() == Rule::quantity {
                SettingValue::Quantity(self.quantity(v))
            } else {
                SettingValue::Word(ident(&v))
            };
            entries.push(Setting { key, value, span: sspan });
        }
        SettingsBlock { kind, kind_span: span_of(&kw), entries, span }
    }

    fn quantity(&mut self, p: Pair<'_, Rule>) -> Quantity {
        let span = span_of(&p);
        let mut inner = p.into_inner();
        let number = self.number(&inner.next().expect("number"));
        let unit = inner.next().map(|u| ident(&u));
        Quantity { number, unit, span }
    }

    fn position(&mut self, p: Pair<'_, Rule>) -> Position {
        let span = span_of(&p);
        let coords = p.into_inner().filter(|c| c.as_rule() == Rule::number).map(|c| self.number(&c)).collect();
        Position { coords, span }
    }

    fn number_list(&mut self, p: Pair<'_, Rule>) -> Vec<Number> {
        p.into_inner().filter(|c| c.as_rule() == Rule::number).map(|c| self.number(&c)).collect()
    }

    fn number(&mut self, p: &Pair<'_, Rule>) -> Number {
        let text = p.as_str().to_string();
        let span = span_of(p);
        let value = match number_value(&text) {
            Ok(v) => v,
            Err(bad) => {
                self.errors.push(bad_number(&text, span, bad));
                0.0
            }
        };
        Number { text, value, span }
    }
}

/// Parses a numeric literal: an optional sign, digits with at most one `.`,
/// `_` separators between digits, and an optional exponent (`2e3`,
/// `1.5e-3`). `None` for a malformed literal and for one whose value is not
/// finite or underflows to zero.
pub fn parse_number(text: &str) -> Option<f64> {
    number_value(text).ok()
}

/// Why a literal is not a number.
#[derive(Clone, Copy, Debug, PartialEq)]
enum BadNumber {
    /// Two dots, a misplaced `_`, an exponent with a `.`.
    Malformed,
    /// Too large to be finite (`1e400`).
    TooLarge,
    /// Not zero as written, but zero as a float (`1e-400`): reading it as 0
    /// would silently change what the spec says.
    TooSmall,
}

fn number_value(text: &str) -> Result<f64, BadNumber> {
    let body = text.strip_prefix(['+', '-']).unwrap_or(text);
    let (mantissa, exponent) = match body.find(['e', 'E']) {
        Some(i) => (&body[..i], Some(&body[i + 1..])),
        None => (body, None),
    };
    if !digits_ok(mantissa, true) {
        return Err(BadNumber::Malformed);
    }
    if let Some(e) = exponent {
        if !digits_ok(e.strip_prefix(['+', '-']).unwrap_or(e), false) {
            return Err(BadNumber::Malformed);
        }
    }
    let cleaned: String = text.chars().filter(|&c| c != '_').collect();
    let cleaned = cleaned.strip_prefix('+').unwrap_or(&cleaned);
    let v: f64 = cleaned.parse().map_err(|_| BadNumber::Malformed)?;
    if !v.is_finite() {
        Err(BadNumber::TooLarge)
    } else if v == 0.0 && mantissa.contains(|c: char| matches!(c, '1'..='9')) {
        Err(BadNumber::TooSmall)
    } else {
        Ok(v)
    }
}

/// Digits with `_` only between two digits, and at most one `.` where
/// `dot` allows it.
fn digits_ok(s: &str, dot: bool) -> bool {
    !s.is_empty()
        && !s.starts_with('_')
        && !s.ends_with('_')
        && !s.contains("__")
        && !s.contains("._")
        && !s.contains("_.")
        && s.matches('.').count() <= usize::from(dot)
}

/// A number as a headline quotes it: whole when short, else its first
/// characters and its length (a 400-digit number is no headline).
fn quoted_number(text: &str) -> String {
    const SHOWN: usize = 16;
    let n = text.chars().count();
    if n <= 2 * SHOWN {
        format!("`{text}`")
    } else {
        format!("`{}…` ({n} characters)", text.chars().take(SHOWN).collect::<String>())
    }
}

fn bad_number(text: &str, span: Span, bad: BadNumber) -> Diagnostic {
    let shown = quoted_number(text);
    let out_of_range = || Diagnostic::error(codes::syntax::BAD_NUMBER, format!("the number {shown} is out of range"));
    match bad {
        BadNumber::Malformed => {
            let help = if text.contains(['e', 'E']) {
                "write a decimal number such as `45`, `1.5` or `1_000`; an exponent is a whole number: \
                 `2e3`, `1.5e-3`"
            } else {
                "write a decimal number such as `45`, `1.5` or `1_000`"
            };
            Diagnostic::error(codes::syntax::BAD_NUMBER, format!("invalid number {shown}"))
                .with_primary(span, "not a number")
                .with_help(help)
        }
        BadNumber::TooLarge => out_of_range().with_primary(span, "too large for a 64-bit float").with_help(
            "no value ctool reads comes near it: times are at most 1e7 s, coordinates ±1e7 mm, speeds \
                 1e9 mm/s, the wafer supply 10,000,000 (docs/language.md, `ctool::limits::too-large`)",
        ),
        BadNumber::TooSmall => out_of_range()
            .with_primary(span, "too close to zero: as a 64-bit float it would be 0")
            .with_help("write `0` if zero is meant; the smallest positive 64-bit float is about 5e-324"),
    }
}

fn ident(p: &Pair<'_, Rule>) -> Ident {
    Ident { text: p.as_str().to_string(), span: span_of(p) }
}

fn name_list(p: Pair<'_, Rule>) -> Vec<Ident> {
    p.into_inner().filter(|c| c.as_rule() == Rule::name).map(|c| ident(&c)).collect()
}

#[cfg(test)]
mod tests {
    use super::{number_value, BadNumber};

    #[test]
    fn numbers_with_exponents() {
        for (text, want) in [
            ("2e3", 2000.0),
            ("1.5e-3", 0.0015),
            ("2E+3", 2000.0),
            ("-1e2", -100.0),
            (".5e1", 5.0),
            ("5.e1", 50.0),
            ("1_000e1_0", 1e13),
            ("0e0", 0.0),
            ("0.0e-400", 0.0),
            ("1e-320", 1e-320),
        ] {
            assert_eq!(number_value(text), Ok(want), "{text}");
        }
        for text in ["1e3.5", "1e3_", "1_e3", "1e_3", "1e+_3", "1e", "1e-"] {
            assert_eq!(number_value(text), Err(BadNumber::Malformed), "{text}");
        }
    }

    #[test]
    fn numbers_out_of_range() {
        let digits = format!("1{}", "0".repeat(400));
        for text in ["1e400", "-1e400", "1E309", "2e99999999999999999999", digits.as_str()] {
            assert_eq!(number_value(text), Err(BadNumber::TooLarge), "{text}");
        }
        for text in ["1e-400", "-2.5e-999", "0.001e-324"] {
            assert_eq!(number_value(text), Err(BadNumber::TooSmall), "{text}");
        }
    }

    #[test]
    fn out_of_range_is_said_and_exponents_are_formatted_verbatim() {
        let tool = |q: &str| format!("tool t {{\n    handling {q}\n    run {{\n        dt 1.5e-3 s\n    }}\n}}\n");
        let d = crate::parse(&tool("1e400 s")).expect_err("1e400 is out of range").0;
        assert_eq!(d.len(), 1);
        assert!(d[0].message.contains("out of range"), "{d:?}");
        assert!(d[0].help.as_deref().is_some_and(|h| h.contains("times are at most 1e7 s")), "{d:?}");
        // A 400-digit number is not echoed whole.
        let long = format!("1{}", "0".repeat(400));
        let d = crate::parse(&tool(&format!("{long} s"))).expect_err("out of range").0;
        assert_eq!(d[0].message, "the number `1000000000000000…` (401 characters) is out of range");
        let src = tool("2e3s");
        let file = crate::parse(&src).expect("2e3s parses");
        let out = crate::format(&file, &src);
        assert!(out.contains("handling 2e3 s\n") && out.contains("dt 1.5e-3 s\n"), "{out}");
        assert_eq!(crate::format(&crate::parse(&out).unwrap(), &out), out);
    }
}
