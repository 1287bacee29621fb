//! # ctoolc
//!
//! The command-line front end of ctool, and the only crate that renders
//! diagnostics. The library half holds the commands so that the integration
//! tests can run them without spawning processes.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod chart;
pub mod check;
pub mod deadlock;
pub mod dump;
pub mod gantt;
pub mod page;
pub mod plot;
pub mod render;
pub mod report;
pub mod sim;
pub mod svg;
pub mod train;

/// Process exit codes.
pub mod exit {
    /// Everything valid.
    pub const OK: i32 = 0;
    /// A spec was invalid (diagnostics were printed).
    pub const INVALID: i32 = 1;
    /// Usage error: bad arguments, missing or unreadable file.
    pub const USAGE: i32 = 2;
}
