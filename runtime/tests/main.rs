//! The runtime's integration tests, in one test binary: each file is a
//! module, named after it (`cargo test -p ctool-runtime --test integration
//! masks::`). docs/testing.md lists what each covers.

mod decisions;
mod masks;
mod policies;
