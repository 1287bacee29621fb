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

impl Resolver {
    /// A quantity in the canonical unit of `dim`, or an error.
    pub(super) fn quantity(&mut self, q: &ast::Quantity, dim: Dim, what: &str) -> Option<f64> {
        let Some(unit) = &q.unit else {
            self.err(
                Diagnostic::error(codes::resolve::MISSING_UNIT, format!("{what} needs a unit"))
                    .with_primary(q.span, format!("expected {}", dim.what()))
                    .with_help(format!("write the unit after the number, e.g. {}", dim.example())),
            );
            return None;
        };
        if dim.factor(&unit.text).is_some() {
            return Some(scale(q.number.value, &unit.text));
        }
        let mut d = Diagnostic::error(codes::resolve::BAD_UNIT, format!("`{}` is not {}", unit.text, dim.unit_noun()));
        d = match unit_dim(&unit.text) {
            Some(other) => d.with_primary(unit.span, format!("this is {}", other.what())).with_help(format!(
                "{what} is {}, e.g. {}",
                dim.what(),
                dim.example()
            )),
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
                let label = match alias.or_else(|| did_you_mean(&unit.text, fits.iter().copied())) {
                    Some(s) => format!("unknown unit; did you mean `{s}`?"),
                    None => "unknown unit".to_string(),
                };
                d.with_primary(unit.span, label).with_help(format!("{what} is {}, e.g. {}", dim.what(), dim.example()))
            }
        };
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

    #[test]
    fn exponents_scale_like_other_numbers() {
        assert_eq!(handling("2e3 s").unwrap(), 2000.0);
        assert_eq!(handling("1.5e-3 s").unwrap(), 0.0015);
        assert_eq!(handling("1.5e3 ms").unwrap(), 1.5);
        assert_eq!(handling("1e-1 min").unwrap(), 6.0);
    }
}
