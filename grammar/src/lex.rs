//! A small scanner that runs before pest: it finds unterminated comments and
//! strings (which pest would report far from their cause) and answers "which
//! brackets are open at this byte" for the syntax diagnostics.

use crate::ast::Span;
use crate::codes;
use crate::diag::Diagnostic;

/// Comments and brackets found by [`scan`].
#[derive(Debug, Default)]
pub struct Scan {
    /// Every comment, `//` and `/* */`, in source order.
    pub comments: Vec<Comment>,
}

/// A comment with its span (delimiters included).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Comment {
    /// The comment's text including `//` or `/*` and `*/`.
    pub text: String,
    /// Where it is.
    pub span: Span,
    /// True for `/* */`.
    pub block: bool,
}

/// Scans `src` for comments; returns a diagnostic for an unterminated block
/// comment or string literal.
pub fn scan(src: &str) -> Result<Scan, Diagnostic> {
    let b = src.as_bytes();
    let mut out = Scan::default();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                let start = i;
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                out.comments.push(Comment {
                    text: src[start..i].trim_end().to_string(),
                    span: Span::new(start, i),
                    block: false,
                });
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                let start = i;
                match src[i + 2..].find("*/") {
                    Some(off) => {
                        i = i + 2 + off + 2;
                        out.comments.push(Comment {
                            text: src[start..i].to_string(),
                            span: Span::new(start, i),
                            block: true,
                        });
                    }
                    None => {
                        return Err(Diagnostic::error(
                            codes::syntax::UNTERMINATED_COMMENT,
                            "unterminated block comment",
                        )
                        .with_primary(Span::new(start, start + 2), "this comment is never closed")
                        .with_help("end the comment with `*/`"));
                    }
                }
            }
            b'"' => {
                let start = i;
                i += 1;
                while i < b.len() && b[i] != b'"' && b[i] != b'\n' {
                    i += 1;
                }
                if i >= b.len() || b[i] == b'\n' {
                    return Err(Diagnostic::error(codes::syntax::UNTERMINATED_STRING, "unterminated string")
                        .with_primary(Span::new(start, i), "this string is never closed")
                        .with_help("end the string with `\"` on the same line"));
                }
                i += 1;
            }
            _ => i += 1,
        }
    }
    Ok(out)
}

/// The brackets still open at byte `pos` (outermost first), skipping
/// comments and strings; each entry is the bracket character and its offset.
pub fn open_brackets(src: &str, pos: usize) -> Vec<(char, usize)> {
    let b = src.as_bytes();
    let end = pos.min(b.len());
    let mut stack = Vec::new();
    let mut i = 0;
    while i < end {
        match b[i] {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < end && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                i = src[i + 2..].find("*/").map_or(b.len(), |o| i + 2 + o + 2);
            }
            b'"' => {
                i += 1;
                while i < end && b[i] != b'"' && b[i] != b'\n' {
                    i += 1;
                }
                i += 1;
            }
            c @ (b'{' | b'(' | b'[') => {
                stack.push((c as char, i));
                i += 1;
            }
            c @ (b'}' | b')' | b']') => {
                let want = match c {
                    b'}' => '{',
                    b')' => '(',
                    _ => '[',
                };
                if stack.last().map(|s| s.0) == Some(want) {
                    stack.pop();
                }
                i += 1;
            }
            _ => i += 1,
        }
    }
    stack
}
