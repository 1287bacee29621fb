//! # ctoolc
//!
//! The command-line front end of ctool, and the only crate that renders
//! diagnostics and reports. The library half holds the commands
//! ([`cmd`], one module each) so that the integration tests can run them
//! without spawning processes; `main.rs` only parses the command line,
//! dispatches and prints errors.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod args;
pub mod check;
pub mod cmd;
pub mod deadlock;
pub mod dump;
pub mod error;
pub mod gantt;
pub mod plot;
pub mod render;
pub mod report;
pub mod spec;
pub mod svg;

/// Process exit codes as `i32`, for the chart commands' entry points.
pub mod exit {
    /// Everything valid.
    pub const OK: i32 = crate::error::exit::OK as i32;
    /// The input was invalid (diagnostics were printed).
    pub const INVALID: i32 = crate::error::exit::INVALID as i32;
    /// Usage error: bad arguments, missing or unreadable file.
    pub const USAGE: i32 = crate::error::exit::USAGE as i32;
}
