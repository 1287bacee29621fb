//! The workspace's integration tests, in one test binary (the whole
//! dependency graph is linked once, not once per file): each file is a
//! module, named after it (`cargo test -p ctool-tests --test integration
//! runtime::traces` runs `runtime/traces.rs`). docs/testing.md lists what
//! each covers.

/// A property test's case count: `default`, or `PROPTEST_CASES` for a long
/// run (docs/testing.md). The tests whose assertions depend on the cases
/// drawn keep a fixed seed and count instead.
pub(crate) fn proptest_cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

mod architecture;
mod auto_masks;
mod bound;
mod codes;
mod deadlock;
mod docs;
mod emit;
mod fixtures;
mod fuzz;
mod fuzz_run;
mod loadport;
mod suite;
mod supervisor;

mod runtime {
    mod baselines;
    mod cleaning;
    mod cyclic;
    mod deadlock_traces;
    mod goldens;
    mod log_replay;
    mod planner;
    mod properties;
    mod residency;
    mod traces;
    mod types;
}

mod trainer {
    mod behaviour;
    mod ppo;
}
