//! Quantities and units: numbers that carry a time, a speed or a percentage
//! are scaled to the canonical unit (s, mm/s, fraction); plain numbers and
//! whole numbers are checked.

use super::Resolver;
use crate::codes;
use ctool_grammar::ast;
use ctool_grammar::diag::{did_you_mean, Diagnostic};

/// What kind of physical quantity a number must carry.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Dim {
    Time,
    Speed,
    Percent,
}

impl Dim {
    fn what(self) -> &'static str {
        match self {
            Dim::Time => "a time",
            Dim::Speed => "a speed",
            Dim::Percent => "a percentage",
        }
    }
    /// What a unit of this dimension is called: "`sec` is not a time unit".
    fn unit_noun(self) -> &'static str {
        match self {
            Dim::Time => "a time unit",
            Dim::Speed => "a speed unit",
            Dim::Percent => "a percentage",
        }
    }
    /// The units of this dimension, for a sentence.
    fn units(self) -> &'static str {
        match self {
            Dim::Time => "`s`, `ms` or `min`",
            Dim::Speed => "`mm/s` or `m/s`",
            Dim::Percent => "`%`",
        }
    }
    fn example(self) -> &'static str {
        match self {
            Dim::Time => "`1.5 s` (units: `s`, `ms`, `min`)",
            Dim::Speed => "`1000 mm/s` (units: `mm/s`, `m/s`)",
            Dim::Percent => "`10 %`",
        }
    }
    /// Factor to the canonical unit (s, mm/s, fraction), if `unit` fits.
    fn factor(self, unit: &str) -> Option<f64> {
        match (self, unit) {
            (Dim::Time, "s") => Some(1.0),
            (Dim::Time, "ms") => Some(0.001),
            (Dim::Time, "min") => Some(60.0),
            (Dim::Speed, "mm/s") => Some(1.0),
            (Dim::Speed, "m/s") => Some(1000.0),
            (Dim::Percent, "%") => Some(0.01),
            _ => None,
        }
    }
}

fn unit_dim(unit: &str) -> Option<Dim> {
    [Dim::Time, Dim::Speed, Dim::Percent].into_iter().find(|d| d.factor(unit).is_some())
}

/// Every unit the language knows, for "did you mean".
const KNOWN_UNITS: &[&str] = &["s", "ms", "min", "mm/s", "m/s", "%"];

/// Scales a value to the canonical unit exactly: `1500 ms` is `1500 / 1000`
/// (correctly rounded), not `1500 * 0.001`.
fn scale(v: f64, unit: &str) -> f64 {
    match unit {
        "ms" => v / 1000.0,
        "%" => v / 100.0,
        "min" => v * 60.0,
        "m/s" => v * 1000.0,
        _ => v,
    }
}

/// Units that ctool does not have but a spec may well use.
enum Foreign {
    /// A length, with its name: positions are in mm and take no unit.
    Length(&'static str),
    /// A time or speed of another size: its name, and the factor to `to`,
    /// a unit that ctool has.
    Scaled { dim: Dim, name: &'static str, factor: f64, to: &'static str },
}

fn foreign(unit: &str) -> Option<Foreign> {
    let scaled = |dim, name, factor, to| Foreign::Scaled { dim, name, factor, to };
    Some(match unit.to_ascii_lowercase().as_str() {
        "mm" => Foreign::Length("millimetres"),
        "cm" => Foreign::Length("centimetres"),
        "m" => Foreign::Length("metres"),
        "km" => Foreign::Length("kilometres"),
        "um" => Foreign::Length("micrometres"),
        "in" | "inch" | "inches" => Foreign::Length("inches"),
        "ft" | "foot" | "feet" => Foreign::Length("feet"),
        "h" | "hr" | "hrs" | "hour" | "hours" => scaled(Dim::Time, "hours", 60.0, "min"),
        "d" | "day" | "days" => scaled(Dim::Time, "days", 1440.0, "min"),
        "us" | "usec" | "microsecond" | "microseconds" => scaled(Dim::Time, "microseconds", 0.001, "ms"),
        "cm/s" => scaled(Dim::Speed, "centimetres per second", 10.0, "mm/s"),
        "mm/min" => scaled(Dim::Speed, "millimetres per minute", 1.0 / 60.0, "mm/s"),
        "m/min" => scaled(Dim::Speed, "metres per minute", 1000.0 / 60.0, "mm/s"),
        "km/h" => scaled(Dim::Speed, "kilometres per hour", 1.0 / 3.6, "m/s"),
        _ => return None,
    })
}

/// `v` in a unit `factor` times smaller, for a suggestion: the value as
/// `{}` prints it when six significant digits hold it (then it is meant
/// exactly: `2 h` is `120 min`), otherwise four digits and `false`
/// (`1 km/h` is about `0.2778 m/s`).
fn converted(v: f64, factor: f64) -> (String, bool) {
    let significant = |x: f64, n: usize| -> f64 { format!("{x:.*e}", n - 1).parse().unwrap_or(x) };
    let x = v * factor;
    let (fine, coarse) = (significant(x, 12), significant(x, 6));
    if fine == coarse {
        (format!("{fine}"), true)
    } else {
        (format!("{}", significant(x, 4)), false)
    }
}

impl Resolver {
    /// A quantity in the canonical unit of `dim`, or an error.
    pub(super) fn quantity(&mut self, q: &ast::Quantity, dim: Dim, what: &str) -> Option<f64> {
        let Some(unit) = &q.unit else {
            let help = match dim {
                Dim::Percent => percent_without_unit(&q.number),
                _ => format!("write the unit after the number, e.g. {}", dim.example()),
            };
            self.err(
                Diagnostic::error(codes::resolve::MISSING_UNIT, format!("{what} needs a unit"))
                    .with_primary(q.span, format!("expected {}", dim.what()))
                    .with_help(help),
            );
            return None;
        };
        if dim.factor(&unit.text).is_some() {
            return Some(scale(q.number.value, &unit.text));
        }
        let d = bad_unit(&q.number, unit, dim, what);
        self.err(d);
        None
    }

    /// A plain number that must not carry a unit.
    pub(super) fn plain(&mut self, q: &ast::Quantity, what: &str) -> Option<f64> {
        if let Some(u) = &q.unit {
            self.err(
                Diagnostic::error(codes::resolve::UNEXPECTED_UNIT, format!("{what} takes no unit"))
                    .with_primary(u.span, "remove this unit")
                    .with_help(format!("write {what} as a plain number, e.g. `{}`", q.number.text)),
            );
            return None;
        }
        Some(q.number.value)
    }

    /// A non-negative integer (counts, arm numbers, step numbers).
    pub(super) fn integer(&mut self, n: &ast::Number, what: &str, min: u64) -> Option<u64> {
        let v = n.value;
        if v.fract() != 0.0 || v < min as f64 || v > u32::MAX as f64 {
            let range = if min == 0 { "a whole number >= 0" } else { "a whole number >= 1" };
            self.err(
                Diagnostic::error(codes::resolve::BAD_INTEGER, format!("{what} must be {range}"))
                    .with_primary(n.span, format!("`{}` is not allowed here", n.text))
                    .with_help(format!("write {what} as {range}, e.g. `{min}`")),
            );
            return None;
        }
        Some(v as u64)
    }

    /// `what` is negative but must be >= 0.
    pub(super) fn negative(&mut self, q: &ast::Quantity, what: &str) {
        self.err(
            Diagnostic::error(codes::resolve::NEGATIVE, format!("{what} cannot be negative"))
                .with_primary(q.span, "negative")
                .with_help(format!("write {what} as a value >= 0")),
        );
    }
}

/// A percentage written without `%`: `variation 0.05` is most likely the
/// fraction 5 %, `variation 10` most likely 10 %.
fn percent_without_unit(n: &ast::Number) -> String {
    let v = n.value;
    if v != 0.0 && v.abs() < 1.0 {
        let (percent, _) = converted(v, 100.0);
        format!("a percentage takes `%`; the fraction `{}` is `{percent} %`", n.text)
    } else {
        format!("write the unit after the number: `{} %`", n.text)
    }
}

/// The error for a unit that does not fit `dim`: one of another kind, a
/// common unit that ctool does not have (with the value converted where
/// that is plain), or an unknown word (with the closest unit).
fn bad_unit(n: &ast::Number, unit: &ast::Ident, dim: Dim, what: &str) -> Diagnostic {
    let d = Diagnostic::error(codes::resolve::BAD_UNIT, format!("`{}` is not {}", unit.text, dim.unit_noun()));
    let usual = format!("{what} is {}, e.g. {}", dim.what(), dim.example());
    if let Some(other) = unit_dim(&unit.text) {
        return d.with_primary(unit.span, format!("this is {}", other.what())).with_help(usual);
    }
    match foreign(&unit.text) {
        Some(Foreign::Length(name)) => {
            let help = match (dim, unit.text.to_ascii_lowercase().as_str()) {
                (Dim::Time, "m") => format!("for minutes write `min`: `{} min`", n.text),
                (Dim::Speed, u @ ("mm" | "m")) => format!("a speed is a length per second: `{} {u}/s`", n.text),
                _ => format!(
                    "positions are in mm and take no unit; {what} is {}, which takes {}",
                    dim.what(),
                    dim.units()
                ),
            };
            d.with_primary(unit.span, format!("this is a length ({name})")).with_help(help)
        }
        Some(Foreign::Scaled { dim: of, name, factor, to }) if of == dim => {
            let (value, exact) = converted(n.value, factor);
            let about = if exact { "" } else { "about " };
            let kind = if dim == Dim::Time { "time" } else { "speed" };
            Diagnostic::error(codes::resolve::BAD_UNIT, format!("`{}` is not one of ctool's {kind} units", unit.text))
                .with_primary(unit.span, format!("{name}, which ctool has no unit for"))
                .with_help(format!("write {about}`{value} {to}`; {usual}"))
        }
        Some(Foreign::Scaled { dim: of, .. }) => {
            d.with_primary(unit.span, format!("this is {}", of.what())).with_help(usual)
        }
        None => {
            let alias = match unit.text.to_lowercase().as_str() {
                "sec" | "secs" | "second" | "seconds" => Some("s"),
                "msec" | "msecs" | "millisecond" | "milliseconds" => Some("ms"),
                "mins" | "minute" | "minutes" => Some("min"),
                "mm/sec" => Some("mm/s"),
                "m/sec" => Some("m/s"),
                "percent" | "pct" => Some("%"),
                _ => None,
            };
            let fits: Vec<&str> = KNOWN_UNITS.iter().copied().filter(|u| dim.factor(u).is_some()).collect();
            let alias = alias.filter(|a| fits.contains(a));
            let close = alias
                .map(str::to_string)
                .or_else(|| did_you_mean(&unit.text, fits.iter().copied()).map(|c| c.to_string()));
            let label = match close {
                Some(s) => format!("unknown unit; did you mean `{s}`?"),
                None => "unknown unit".to_string(),
            };
            d.with_primary(unit.span, label).with_help(usual)
        }
    }
}

#[cfg(test)]
mod tests {
    use ctool_grammar::Diagnostics;

    /// Resolves a small tool whose handling time is `q`.
    fn handling(q: &str) -> Result<f64, Diagnostics> {
        let src = format!(
            "tool t {{\n    handling {q}\n    loadport LP at (0, 0, 0)\n    module PM at (1000, 0, 0) process 30 s\n    recipe LP -> PM -> LP\n}}\n"
        );
        let file = ctool_grammar::parse(&src)?;
        super::super::resolve(&file).map(|(tool, _)| tool.handling)
    }

    /// The one error of a small tool with `statement` added, as its code,
    /// primary label and help.
    fn error(statement: &str) -> (String, String, String) {
        let src = format!(
            "tool t {{\n    handling 1 s\n    loadport LP at (0, 0, 0)\n    module PM at (1000, 0, 0) process 30 s\n    recipe LP -> PM -> LP\n    {statement}\n}}\n"
        );
        let file = ctool_grammar::parse(&src).expect("valid syntax");
        let d = super::super::resolve(&file).expect_err(statement).0;
        assert_eq!(d.len(), 1, "{statement}: {d:?}");
        let label = d[0].labels.iter().find(|l| l.primary).expect("a primary label").message.clone();
        (d[0].code.clone(), label, d[0].help.clone().expect("a help line"))
    }

    fn speed(q: &str) -> String {
        format!("robot R arms 1 speed {q} at (0, 0, 0) {{\n    }}")
    }

    #[test]
    fn a_length_is_not_a_time_or_a_speed() {
        let (code, label, help) = error("module PM.2 at (0, 1, 0) process 30 mm");
        assert_eq!(code, crate::codes::resolve::BAD_UNIT);
        assert_eq!(label, "this is a length (millimetres)");
        assert_eq!(
            help,
            "positions are in mm and take no unit; a process time is a time, which takes `s`, `ms` or `min`"
        );
        for q in ["30 m", "30 M"] {
            let (_, label, help) = error(&format!("run {{\n        dt {q}\n    }}"));
            assert!(label.contains("metres") && help.contains("`30 min`"), "{label} / {help}");
        }
        let (_, _, help) = error(&speed("1000 mm"));
        assert!(help.contains("`1000 mm/s`"), "{help}");
        let (_, _, help) = error(&speed("2 m"));
        assert!(help.contains("`2 m/s`"), "{help}");
    }

    #[test]
    fn common_units_that_ctool_lacks_are_converted() {
        for (statement, want) in [
            ("module PM.2 at (0, 1, 0) process 1 h", "write `60 min`"),
            ("module PM.2 at (0, 1, 0) process 2 hours", "write `120 min`"),
            ("module PM.2 at (0, 1, 0) process 1.5 hr", "write `90 min`"),
            ("run {\n        horizon 1 d\n    }", "write `1440 min`"),
            ("module PM.2 at (0, 1, 0) process 500 us", "write `0.5 ms`"),
            (&speed("50 cm/s"), "write `500 mm/s`"),
            (&speed("90 mm/min"), "write `1.5 mm/s`"),
            (&speed("100 mm/min"), "write about `1.667 mm/s`"),
            (&speed("3.6 km/h"), "write `1 m/s`"),
            (&speed("1 km/h"), "write about `0.2778 m/s`"),
            (&speed("12 m/min"), "write `200 mm/s`"),
            (&speed("2 m/min"), "write about `33.33 mm/s`"),
        ] {
            let (code, _, help) = error(statement);
            assert_eq!(code, crate::codes::resolve::BAD_UNIT);
            assert!(help.starts_with(want), "{statement}: {help}");
        }
        // Of the wrong kind, they are named as such.
        let (_, label, _) = error(&speed("5 h"));
        assert_eq!(label, "this is a time");
    }

    #[test]
    fn a_percentage_without_its_unit() {
        for (value, want) in [("0.05", "`5 %`"), ("0.07", "`7 %`"), ("0.125", "`12.5 %`"), ("10", "`10 %`")] {
            let (code, _, help) = error(&format!("variation {value}"));
            assert_eq!(code, crate::codes::resolve::MISSING_UNIT);
            assert!(help.contains(want), "{value}: {help}");
        }
    }

    #[test]
    fn unknown_units_still_get_the_closest_one() {
        let (_, label, _) = error("module PM.2 at (0, 1, 0) process 30 sec");
        assert_eq!(label, "unknown unit; did you mean `s`?");
        let (_, label, _) = error("module PM.2 at (0, 1, 0) process 30 mm/s");
        assert_eq!(label, "this is a speed");
    }

    #[test]
    fn exponents_scale_like_other_numbers() {
        assert_eq!(handling("2e3 s").unwrap(), 2000.0);
        assert_eq!(handling("1.5e-3 s").unwrap(), 0.0015);
        assert_eq!(handling("1.5e3 ms").unwrap(), 1.5);
        assert_eq!(handling("1e-1 min").unwrap(), 6.0);
    }
}
