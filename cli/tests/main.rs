//! `ctoolc`'s integration tests, in one test binary: each file is a module,
//! named after it (`cargo test -p ctoolc --test integration lsp::` runs
//! `lsp.rs`). docs/testing.md lists what each covers.

mod cli;
mod crash;
mod e2e;
mod gantt;
mod lsp;
mod train;
mod validation;
