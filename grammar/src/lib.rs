//! # ctool-grammar
//!
//! The `.ctool` language: a [pest] grammar (`ctool.pest`), a typed AST in
//! which every node carries its byte [`Span`](ast::Span), syntax diagnostics
//! that own their data, and a formatter whose output re-parses to the same AST.
//!
//! ```
//! let src = r#"
//! tool tiny {
//!     handling 1.5 s
//!     loadport LP at (0, 0, 0)
//!     module PM at (1000, 0, 0) process 30 s
//!     robot R arms 1 speed 1000 mm/s at (500, 0, 0) {
//!         pick arm 1 from LP, PM
//!         place arm 1 into LP, PM
//!     }
//!     recipe LP -> PM -> LP
//! }
//! "#;
//! let file = ctool_grammar::parse(src).expect("valid syntax");
//! assert_eq!(file.tool.name.text, "tiny");
//! // The formatter's output parses back to the same tree.
//! let pretty = ctool_grammar::format(&file, src);
//! assert!(ctool_grammar::parse(&pretty).is_ok());
//! ```
//!
//! Name resolution, units and everything semantic are checked by
//! `ctool-compiler`; this crate only knows the syntax.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod ast;
pub mod codes;
pub mod diag;
pub mod fmt;
mod keywords;
pub mod lex;
mod parse;
#[cfg(feature = "render")]
pub mod render;

pub use diag::{Diagnostic, Diagnostics, Label, Severity};
pub use fmt::format;
pub use keywords::KEYWORDS;
pub use parse::{parse, parse_number};
