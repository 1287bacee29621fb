//! Diagnostics that own their data: a code, a message, labelled spans and a
//! help line. They implement [`miette::Diagnostic`] so that the CLI can render
//! them; this crate never prints.

use crate::ast::Span;
use serde::Serialize;
use std::fmt;

/// How bad a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum Severity {
    /// The spec is rejected.
    Error,
    /// The spec is accepted but probably not what was meant.
    Warning,
    /// Extra information.
    Advice,
}

/// A span with a message.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Label {
    /// What is labelled.
    pub span: Span,
    /// The text next to it (may be empty).
    pub message: String,
    /// The primary label is the one the diagnostic is about.
    pub primary: bool,
}

/// One diagnostic about a `.ctool` file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Diagnostic {
    /// Stable code such as `ctool::syntax::unexpected`: one of [`crate::codes`]
    /// or of the compiler's `codes`.
    pub code: String,
    /// Error, warning or advice.
    pub severity: Severity,
    /// One-line summary.
    pub message: String,
    /// Labelled spans, primary first.
    pub labels: Vec<Label>,
    /// How to fix it.
    pub help: Option<String>,
}

impl Diagnostic {
    /// A new error with the given code and message.
    pub fn error(code: impl Into<String>, message: impl Into<String>) -> Self {
        Diagnostic {
            code: code.into(),
            severity: Severity::Error,
            message: message.into(),
            labels: Vec::new(),
            help: None,
        }
    }

    /// A new warning with the given code and message.
    pub fn warning(code: impl Into<String>, message: impl Into<String>) -> Self {
        Diagnostic { severity: Severity::Warning, ..Diagnostic::error(code, message) }
    }

    /// Adds the primary label.
    pub fn with_primary(mut self, span: Span, message: impl Into<String>) -> Self {
        self.labels.insert(0, Label { span, message: message.into(), primary: true });
        self
    }

    /// Adds a secondary label.
    pub fn with_label(mut self, span: Span, message: impl Into<String>) -> Self {
        self.labels.push(Label { span, message: message.into(), primary: false });
        self
    }

    /// Sets the help line.
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// True for errors.
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// The span of the primary label, if any.
    pub fn primary_span(&self) -> Option<Span> {
        self.labels.iter().find(|l| l.primary).or(self.labels.first()).map(|l| l.span)
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Diagnostic {}

impl miette::Diagnostic for Diagnostic {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(&self.code))
    }

    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
            Severity::Advice => miette::Severity::Advice,
        })
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.help.as_ref().map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        if self.labels.is_empty() {
            return None;
        }
        Some(Box::new(self.labels.iter().map(|l| {
            let text = if l.message.is_empty() { None } else { Some(l.message.clone()) };
            let span = miette::SourceSpan::new(l.span.start.into(), l.span.len());
            if l.primary {
                miette::LabeledSpan::new_primary_with_span(text, span)
            } else {
                miette::LabeledSpan::new_with_span(text, span)
            }
        })))
    }
}

/// Every diagnostic of one file, in the order they were found; the error type
/// of parsing and of the compiler passes.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl Diagnostics {
    /// No diagnostics.
    pub fn new() -> Self {
        Diagnostics(Vec::new())
    }
    /// Appends one.
    pub fn push(&mut self, d: Diagnostic) {
        self.0.push(d);
    }
    /// True when at least one is an error.
    pub fn has_errors(&self) -> bool {
        self.0.iter().any(Diagnostic::is_error)
    }
    /// Number of errors.
    pub fn error_count(&self) -> usize {
        self.0.iter().filter(|d| d.is_error()).count()
    }
    /// Iterates over them.
    pub fn iter(&self) -> std::slice::Iter<'_, Diagnostic> {
        self.0.iter()
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
    /// Number of diagnostics.
    pub fn len(&self) -> usize {
        self.0.len()
    }
    /// Appends all of `other`.
    pub fn extend(&mut self, other: Diagnostics) {
        self.0.extend(other.0);
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.error_count();
        write!(f, "{n} error{}", if n == 1 { "" } else { "s" })
    }
}

impl std::error::Error for Diagnostics {}

impl IntoIterator for Diagnostics {
    type Item = Diagnostic;
    type IntoIter = std::vec::IntoIter<Diagnostic>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.into_iter()
    }
}

impl<'a> IntoIterator for &'a Diagnostics {
    type Item = &'a Diagnostic;
    type IntoIter = std::slice::Iter<'a, Diagnostic>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

/// The longest name (in characters) that [`did_you_mean`] compares.
pub const SUGGEST_MAX_CHARS: usize = 128;

/// The closest candidate to `name`, if it is close enough to be a plausible
/// typo: a high Jaro-Winkler similarity, or (for short names, where that
/// measure is too strict) one edit away by Damerau-Levenshtein: one letter
/// added, dropped, replaced or two neighbours swapped (`VMT` for `VTM`).
/// Names of one or two characters only match by a swap (`MP` for `PM`),
/// so that `A` does not suggest `B`. Comparison ignores case; the closest
/// by edit distance wins, then the most similar; candidates that tie are
/// all kept, in their order (picking one of `PM.1` and `PM.2` for `PM.3`
/// would name a module the user may not mean). Names longer than
/// [`SUGGEST_MAX_CHARS`] are never compared: no typo makes a name that
/// long, and the edit distance is quadratic in the length (a 5 MB name took
/// seconds against a dozen candidates).
pub fn did_you_mean<'a, I>(name: &str, candidates: I) -> Option<Closest<'a>>
where
    I: IntoIterator<Item = &'a str>,
{
    if name.len() > 4 * SUGGEST_MAX_CHARS || name.chars().count() > SUGGEST_MAX_CHARS {
        return None;
    }
    let name = name.to_lowercase();
    let mut best: Option<(usize, f64, Vec<&str>)> = None;
    for c in candidates {
        if c.len() > 4 * SUGGEST_MAX_CHARS || c.chars().count() > SUGGEST_MAX_CHARS {
            continue;
        }
        let lc = c.to_lowercase();
        let score = strsim::jaro_winkler(&name, &lc);
        let dist = strsim::damerau_levenshtein(&name, &lc);
        let short = name.chars().count().min(lc.chars().count());
        let swapped = dist == 1 && name.chars().count() == lc.chars().count() && {
            let (mut a, mut b): (Vec<char>, Vec<char>) = (name.chars().collect(), lc.chars().collect());
            a.sort_unstable();
            b.sort_unstable();
            a == b
        };
        let close = score > 0.8 || (dist == 1 && (short >= 3 || swapped));
        if !close {
            continue;
        }
        match &mut best {
            Some((bd, bs, names)) if dist == *bd && score == *bs => {
                if !names.contains(&c) {
                    names.push(c);
                }
            }
            Some((bd, bs, _)) if dist > *bd || dist == *bd && score < *bs => {}
            _ => best = Some((dist, score, vec![c])),
        }
    }
    best.map(|(_, _, names)| Closest(names))
}

/// What [`did_you_mean`] found: the closest name, or the names that are
/// equally close. Its `Display` is made to sit between backticks:
/// `` format!("did you mean `{c}`?") `` reads "did you mean `PM.1`?" or
/// "did you mean `PM.1` or `PM.2`?".
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Closest<'a>(pub Vec<&'a str>);

impl<'a> Closest<'a> {
    /// The names, in the candidates' order (at least one).
    pub fn names(&self) -> &[&'a str] {
        &self.0
    }
    /// The names with `suffix` after each (`PM*` for prefixes), formatted as
    /// the `Display` does.
    pub fn with_suffix(&self, suffix: &str) -> String {
        self.0.iter().map(|n| format!("{n}{suffix}")).collect::<Vec<_>>().join("` or `")
    }
}

impl std::fmt::Display for Closest<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0.join("` or `"))
    }
}

#[cfg(test)]
mod tests {
    use super::did_you_mean;

    /// The names found, for comparisons.
    fn dym<'a>(name: &str, c: impl IntoIterator<Item = &'a str>) -> Option<Vec<&'a str>> {
        did_you_mean(name, c).map(|c| c.0)
    }

    #[test]
    fn suggests_plausible_typos() {
        assert_eq!(dym("VMT", ["ATM", "VTM"]), Some(vec!["VTM"]));
        assert_eq!(dym("PN.", ["LP", "PM.", "PM."]), Some(vec!["PM."]));
        assert_eq!(dym("PM.3", ["LP", "PM.1", "PM.2"]), Some(vec!["PM.1", "PM.2"]));
        assert_eq!(dym("modle", ["module", "robot"]), Some(vec!["module"]));
        assert_eq!(dym("MP", ["PM", "LP"]), Some(vec!["PM"]));
        assert_eq!(dym("vtm", ["VTM"]), Some(vec!["VTM"]));
        assert_eq!(dym("Chamber2", ["Loader", "Chamber1"]), Some(vec!["Chamber1"]));
    }

    #[test]
    fn rejects_unrelated_names() {
        assert_eq!(dym("A", ["B", "C"]), None);
        assert_eq!(dym("LP", ["PM", "R"]), None);
        assert_eq!(dym("XYZ", ["VTM", "ATM"]), None);
        assert_eq!(dym("sec", ["s", "ms", "min", "mm/s", "m/s", "%"]), None);
        assert_eq!(dym("Robot", ["LP", "PM.1"]), None);
        assert_eq!(dym("foo", ["horizon", "dt"]), None);
    }

    #[test]
    fn long_names_are_not_compared() {
        let long = "N".repeat(super::SUGGEST_MAX_CHARS);
        let typo = format!("{}M", &long[1..]);
        assert_eq!(dym(&typo, [long.as_str()]), Some(vec![long.as_str()]));
        // One character more and neither side is compared; a 5 MB name
        // returns at once instead of after seconds of edit distances.
        let longer = format!("{long}N");
        assert_eq!(dym(&longer, [long.as_str()]), None);
        assert_eq!(dym(&long, [longer.as_str()]), None);
        let huge = "N".repeat(5_000_000);
        let t0 = std::time::Instant::now();
        assert_eq!(dym(&huge, ["PM1", "LoadPort", "NNNN"]), None);
        assert!(t0.elapsed().as_secs_f64() < 0.5);
    }
}
