//! # ctool-compiler
//!
//! Turns a parsed `.ctool` file into a checked, resolved tool. The passes are
//! one per file, named after what they do; each collects every error it finds
//! instead of stopping at the first:
//!
//! * [`resolve`]: names, wildcards, units, numbers and arities; expands the
//!   robots' reach into the action list in the reference order.
//!
//! ```
//! let src = r#"
//! tool tiny {
//!     handling 1.5 s
//!     loadport LP at (0, 0, 0)
//!     module PM.1 at (1000, 0, 0) process 30 s
//!     module PM.2 at (1000, 500, 0) process 30 s
//!     robot R arms 2 speed 1000 mm/s at (500, 0, 0) {
//!         pick arm 1, 2 from LP, PM.*
//!         place arm 1, 2 into LP, PM.*
//!         move to LP, PM.*
//!     }
//!     recipe LP -> PM.* -> LP
//! }
//! "#;
//! let checked = ctool_compiler::check_source(src).expect("a valid tool");
//! let tool = &checked.tool;
//! assert_eq!(tool.modules.len(), 3);
//! // no-op + 2 arms x 3 picks + 2 arms x 3 places + 3 moves
//! assert_eq!(tool.actions.len(), 1 + 6 + 6 + 3);
//! assert_eq!(tool.recipe[1].modules, vec![1, 2]);
//! ```
//!
//! Later passes (graph checks, lowering to an action table and mask bytecode)
//! build on [`model::Tool`].

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod model;
pub mod resolve;

pub use ctool_grammar::{Diagnostic, Diagnostics};
pub use model::Tool;

/// A tool that passed every check, with the warnings found on the way.
#[derive(Clone, Debug)]
pub struct Checked {
    /// The resolved tool.
    pub tool: Tool,
    /// Warnings (never errors).
    pub warnings: Diagnostics,
}

/// Parses and checks a `.ctool` source text.
pub fn check_source(src: &str) -> Result<Checked, Diagnostics> {
    let file = ctool_grammar::parse(src)?;
    let (tool, warnings) = resolve::resolve(&file)?;
    Ok(Checked { tool, warnings })
}
