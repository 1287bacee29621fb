//! ctool-compiler
#![warn(missing_docs)]
#![forbid(unsafe_code)]
