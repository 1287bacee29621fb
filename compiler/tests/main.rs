//! The compiler's integration tests, in one test binary: each file is a
//! module, named after it (`cargo test -p ctool-compiler --test integration
//! lowering::`). docs/testing.md lists what each covers.

mod bound;
mod deadlock;
mod import;
mod lowering;
mod program;
mod random_tools;
mod reference_order;
