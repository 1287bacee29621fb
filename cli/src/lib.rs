//! # ctoolc
//!
//! The command-line front end of ctool, and the only crate that renders
//! diagnostics and reports. The library half holds the commands
//! ([`cmd`], one module each) so that the integration tests can run them
//! without spawning processes; `main.rs` only parses the command line,
//! dispatches and prints errors.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

/// `print!` to stdout that ignores a closed pipe (`ctoolc bench | head`)
/// instead of panicking as `print!` does.
#[macro_export]
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($arg)*);
    }};
}

/// `println!` to stdout that ignores a closed pipe, as [`out!`].
#[macro_export]
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

pub mod args;
pub mod chart;
pub mod check;
pub mod cmd;
pub mod deadlock;
pub mod dump;
pub mod error;
pub mod lsp;
pub mod page;
pub mod plot;
/// Diagnostics rendering: the grammar crate's renderer (shared with the
/// Python package, which does not depend on this crate).
pub use ctool_grammar::render;
pub mod report;
pub mod run_folder;
pub mod spec;
pub mod svg;
