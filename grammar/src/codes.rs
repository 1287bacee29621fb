//! Diagnostic codes in one place: every code of this crate's diagnostics is a
//! constant here, with its one-line meaning, and [`ALL`] lists them for the
//! documentation (docs/language.md, section 13). [`diagnostic_codes!`]
//! defines such constants and their table; the compiler defines its codes
//! with it too.
//!
//! [`diagnostic_codes!`]: crate::diagnostic_codes

/// A diagnostic code and its one-line meaning.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Code {
    /// The code, such as `ctool::syntax::unexpected`.
    pub code: &'static str,
    /// What it means, in one line.
    pub summary: &'static str,
}

impl Code {
    /// A code and its summary, without the whitespace around the summary
    /// (a doc comment's text starts with a space).
    pub const fn new(code: &'static str, summary: &'static str) -> Code {
        Code { code, summary: summary.trim_ascii() }
    }
}

/// Defines diagnostic codes: a module per family, a `pub const` per code
/// whose one-line doc comment is its meaning, and `ALL`, the table of every
/// code with that meaning as its [`Code::summary`].
///
/// ```
/// mod codes {
///     ctool_grammar::diagnostic_codes! {
///         /// Example codes.
///         mod example {
///             /// something is wrong
///             WRONG = "ctool::example::wrong";
///         }
///     }
/// }
/// assert_eq!(codes::example::WRONG, "ctool::example::wrong");
/// assert_eq!(codes::ALL[0].summary, "something is wrong");
/// ```
#[macro_export]
macro_rules! diagnostic_codes {
    ($(
        $(#[$family_doc:meta])*
        mod $family:ident {
            $(
                #[doc = $summary:literal]
                $name:ident = $code:literal;
            )*
        }
    )*) => {
        $(
            $(#[$family_doc])*
            pub mod $family {
                $(
                    #[doc = $summary]
                    pub const $name: &str = $code;
                )*
            }
        )*

        /// Every code defined here with its one-line meaning, family by family.
        pub const ALL: &[$crate::codes::Code] = &[$($($crate::codes::Code::new($family::$name, $summary),)*)*];
    };
}

crate::diagnostic_codes! {
    /// Syntax errors: the scan before parsing, the parser, and number literals.
    mod syntax {
        /// a `/*` with no closing `*/`
        UNTERMINATED_COMMENT = "ctool::syntax::unterminated-comment";
        /// a `"` with no closing `"` on the same line
        UNTERMINATED_STRING = "ctool::syntax::unterminated-string";
        /// the parser found a token it did not expect; the label lists what was expected
        UNEXPECTED = "ctool::syntax::unexpected";
        /// a keyword where a name goes (keywords are reserved)
        RESERVED_WORD = "ctool::syntax::reserved-word";
        /// the file holds no tool: nothing, or only whitespace and comments
        EMPTY_FILE = "ctool::syntax::empty-file";
        /// a number literal breaks the rules of §2.6 (two dots, misplaced `_`) or is out of range (not finite, or rounds to zero)
        BAD_NUMBER = "ctool::syntax::bad-number";
    }
}

#[cfg(test)]
mod tests {
    use super::ALL;

    #[test]
    fn codes_are_unique_and_well_formed() {
        let mut seen = std::collections::BTreeSet::new();
        for c in ALL {
            assert!(seen.insert(c.code), "`{}` is defined twice", c.code);
            assert!(c.code.starts_with("ctool::syntax::"), "`{}` is not a syntax code", c.code);
            assert!(!c.summary.is_empty() && !c.summary.contains('\n'), "`{}` needs a one-line summary", c.code);
        }
    }
}
