//! # ctool-compiler
//!
//! Turns a parsed `.ctool` file into a checked, self-contained
//! [`Program`](program::Program). One pass per file, named after what it does;
//! each collects every error it finds instead of stopping at the first:
//!
//! * [`resolve`]: names, wildcards, units, numbers and arities; expands the
//!   robots' reach into the action list in the reference order.
//! * [`transfer`]: the transfer graph (petgraph); recipe steps no robot
//!   connects, reach clauses no wafer can use.
//! * [`flow`]: the recipe starts and ends at the load port (when it does
//!   not, the transfer and reachability checks are skipped: they would only
//!   report consequences); every module is reachable and can pass its
//!   wafers on.
//! * [`cycles`]: re-entrant cycles, as full paths `A -> B -> A`.
//! * [`ceiling`]: the throughput ceiling and its bottleneck.
//! * [`lower`]: the action table, observation layout, progress constants and
//!   the mask bytecode ([`bytecode`]).
//! * [`deadlock`]: the deadlock analysis of the compiled masks (proof or
//!   shortest counterexample, stuck wafers, pattern warnings, synthesis of
//!   patterns); run by [`analyse_source`], not by [`compile_source`], so that
//!   a tool that can deadlock can still be compiled and simulated.
//!
//! [`pipeline`] runs them in order (parse, resolve, limits, checks, ceiling,
//! lower, bound, then the analysis); this root only declares and re-exports.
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
//! let compiled = ctool_compiler::compile_source(src).expect("a valid tool");
//! let program = &compiled.program;
//! // no-op + 2 arms x 3 picks + 2 arms x 3 places + 3 moves
//! assert_eq!(program.actions.len(), 16);
//! assert_eq!(program.observation.len, 3 * 8 + 20 + 1);
//! // Two 30 s modules, 1.5 s pick + 1.5 s place each: 2 * 3600 / 33 wafers/h.
//! assert!((compiled.ceiling.wafers_per_hour - 218.18).abs() < 0.01);
//! // The program is self-contained and its hash is reproducible.
//! assert_eq!(program.hash, program.content_hash());
//! ```

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod bound;
pub mod ceiling;
pub mod codes;
pub mod cycles;
pub mod deadlock;
pub mod flow;
pub mod import;
pub mod limits;
pub mod lower;
pub mod model;
pub mod pipeline;
pub mod residency;
pub mod resolve;
pub mod transfer;

pub use ctool_grammar::{Diagnostic, Diagnostics};
pub use ctool_program::Program;
/// The program IR and its mask bytecode (the `ctool-program` crate).
pub use ctool_program::{bytecode, program};
pub use model::Tool;
pub use pipeline::{
    analyse_source, analyse_source_with, check_source, compile_source, compile_source_with, with_masks, Analysed,
    Checked, CompileOptions, Compiled, Masks,
};
