//! Moving diagnostics about the imported `.ctool` text back onto the JSON.
//!
//! Two maps compose: the formatter's layout of the generated text differs
//! from the generated text only in whitespace, so the non-blank bytes of the
//! two align one to one ([`Align`]); the generator records, for each piece
//! of its text, the JSON span it came from.

use ctool_grammar::ast::Span;
use ctool_grammar::diag::Diagnostic;

/// The non-blank bytes of the formatted text and where each is in the
/// generated text.
#[derive(Clone, Debug, Default)]
pub(super) struct Align {
    formatted: Vec<usize>,
    generated: Vec<usize>,
}

impl Align {
    /// Aligns `formatted` with `generated`; `None` when they differ in more
    /// than whitespace.
    pub(super) fn new(formatted: &str, generated: &str) -> Option<Align> {
        let pos = |s: &str| -> Vec<usize> {
            s.bytes().enumerate().filter(|(_, b)| !b.is_ascii_whitespace()).map(|(i, _)| i).collect()
        };
        let (f, g) = (pos(formatted), pos(generated));
        let (fb, gb) = (formatted.as_bytes(), generated.as_bytes());
        let same = f.len() == g.len() && f.iter().zip(&g).all(|(&i, &j)| fb[i] == gb[j]);
        same.then_some(Align { formatted: f, generated: g })
    }

    /// `s` (a span of the formatted text) in the generated text: from its
    /// first non-blank byte to its last.
    fn span(&self, s: Span) -> Span {
        let first = self.formatted.partition_point(|&i| i < s.start);
        let end = self.formatted.partition_point(|&i| i < s.end);
        if first >= end {
            // A blank or empty span: the point where it starts.
            let at = self.generated.get(first).copied().or(self.generated.last().map(|&g| g + 1)).unwrap_or(0);
            return Span::new(at, at);
        }
        Span::new(self.generated[first], self.generated[end - 1] + 1)
    }
}

/// The whole map from the formatted text to the JSON.
#[derive(Clone, Debug)]
pub(super) struct SpanMap {
    /// `None`: the text is the generated text itself.
    pub(super) align: Option<Align>,
    /// Pieces of the generated text and the JSON spans they came from.
    pub(super) pieces: Vec<(Span, Span)>,
    /// Where a label that falls outside every piece goes.
    pub(super) fallback: Span,
}

impl SpanMap {
    /// A span of the imported text as a span of the JSON.
    pub(super) fn span(&self, s: Span) -> Span {
        let g = self.align.as_ref().map_or(s, |a| a.span(s));
        lookup(&self.pieces, g).unwrap_or(self.fallback)
    }

    /// The diagnostic with its labels on the JSON, saying where it was found.
    pub(super) fn remap(&self, d: Diagnostic) -> Diagnostic {
        let message = if d.is_error() {
            format!("the JSON describes an invalid tool: {}", d.message)
        } else {
            format!("in the imported tool: {}", d.message)
        };
        const NOTE: &str = "found when checking the .ctool text generated from the JSON; fix the JSON";
        let help = Some(match d.help {
            Some(h) if has_position(&h) => format!(
                "{h} (found when checking the .ctool text generated from the JSON, which `ctoolc import` writes: \
                 the line:column positions are in it; fix the JSON)"
            ),
            Some(h) => format!("{h} ({NOTE})"),
            None => NOTE.to_string(),
        });
        let labels = d
            .labels
            .into_iter()
            .map(|mut l| {
                l.span = self.span(l.span);
                l
            })
            .collect();
        Diagnostic { message, labels, help, ..d }
    }
}

/// True when `s` holds a `LINE:COLUMN` position.
fn has_position(s: &str) -> bool {
    let b = s.as_bytes();
    (1..b.len().saturating_sub(1)).any(|i| b[i] == b':' && b[i - 1].is_ascii_digit() && b[i + 1].is_ascii_digit())
}

/// The JSON span of the smallest generated piece containing `s` (or, failing
/// that, overlapping it; for an empty `s`, containing its point).
fn lookup(map: &[(Span, Span)], s: Span) -> Option<Span> {
    map.iter()
        .filter(|(g, _)| g.start <= s.start && s.end <= g.end)
        .min_by_key(|(g, _)| g.len())
        .or_else(|| map.iter().filter(|(g, _)| g.start < s.end && s.start < g.end).min_by_key(|(g, _)| g.len()))
        .map(|(_, j)| *j)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignment_skips_whitespace_and_refuses_other_changes() {
        let a = Align::new("a ->\n    b", "a -> b").unwrap();
        assert_eq!(a.span(Span::new(0, 1)), Span::new(0, 1));
        assert_eq!(a.span(Span::new(9, 10)), Span::new(5, 6));
        assert_eq!(a.span(Span::new(2, 10)), Span::new(2, 6));
        assert_eq!(a.span(Span::new(4, 6)), Span::new(5, 5));
        assert!(Align::new("a -> c", "a -> b").is_none());
    }
}
