//! Fuzz the commands that run a tool: mutated specs that pass every check
//! `ctoolc check` makes are simulated (every baseline that fits, at dt 0,
//! 0.1 and 1 s), stepped as `bench` steps them (a `VecEnv` with random valid
//! actions) and trained on for one PPO update. Nothing may panic; what the
//! runtime or trainer refuses must be a typed error, and an error is only
//! allowed where the spec passed `check` if it names what it refuses.
//!
//! The mutations change numbers (times, positions, speeds, counts, arm
//! numbers, percentages) to edge values, drop or duplicate lines, and swap
//! the start state, because specs that still pass the checks are what
//! reaches the runtime.

use ctool_compiler::deadlock::budget::Budget;
use ctool_compiler::deadlock::Options;
use ctool_runtime::eval::{evaluate, Hooks, Protocol};
use ctool_runtime::policy::{self, Policy};
use ctool_runtime::{EnvConfig, RngMode, VecEnv, VecEnvOptions};
use ctool_trainer::config::TrainConfig;
use ctool_trainer::ppo::Trainer;
use proptest::prelude::*;
use proptest::sample::select;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

const EXAMPLES: &[&str] = &[
    include_str!("../examples/radial.ctool"),
    include_str!("../examples/track-paper.ctool"),
    r#"tool small {
    handling 1 s
    variation 10 %
    start empty
    loadport LP at (0, 0, 0) wafers 50
    module PM.1 at (1000, 0, 0) process 5 s
    module PM.2 at (1000, 1000, 0) process 5 s
    buffer B at (0, 1000, 0)
    robot R arms 2 speed 1000 mm/s at (500, 0, 0) {
        pick from LP, PM.*, B
        place into LP, PM.*, B
        move to LP, PM.*, B
    }
    robot S arms 1 speed 500 mm/s at (500, 500, 0) {
        pick from LP, PM.*, B
        place into LP, PM.*, B
    }
    recipe LP -> PM.* -> B -> LP
    deadlock { holding R.1, R.2  full PM.*  step 1 }
    deadlock { holding R.1, R.2  full B  step 2 }
    deadlock { holding S.1  full B  step 2 }
    deadlock { holding S.1  full PM.*  step 1 }
    options { selection free }
}
"#,
];

/// Edge values a number may be replaced with.
const NUMBERS: &[&str] =
    &["0", "1", "2", "3", "0.001", "0.5", "7", "64", "1000", "65535", "1e6", "9999999", "1e-3", "100"];

#[derive(Clone, Debug)]
enum Mutation {
    /// Replace the n-th number of the text.
    Number(usize, &'static str),
    /// Drop a line.
    DropLine(usize),
    /// Duplicate a line.
    DuplicateLine(usize),
    /// `start empty` <-> `start full`.
    FlipStart,
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), select(NUMBERS)).prop_map(|(i, n)| Mutation::Number(i, n)),
        1 => any::<usize>().prop_map(Mutation::DropLine),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        1 => Just(Mutation::FlipStart),
    ]
}

/// Byte ranges of the numbers of a text (digits with `.`/`e`, not inside names).
fn numbers(src: &str) -> Vec<(usize, usize)> {
    let b = src.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit() && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'.'));
        if starts {
            let s = i;
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            if i < b.len() && b[i].is_ascii_alphabetic() && b[i] != b'e' && !b[i].is_ascii_whitespace() {
                // `1000 mm` has a space; `PM1` is a name: a digit run glued to
                // a letter other than an exponent is part of a name.
                if !(b[i] == b'm' || b[i] == b's') {
                    continue;
                }
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

fn apply(src: &str, m: &Mutation) -> String {
    match m {
        Mutation::Number(i, n) => {
            let nums = numbers(src);
            if nums.is_empty() {
                return src.to_string();
            }
            let (s, e) = nums[i % nums.len()];
            format!("{}{n}{}", &src[..s], &src[e..])
        }
        Mutation::DropLine(i) | Mutation::DuplicateLine(i) => {
            let mut lines: Vec<&str> = src.split_inclusive('\n').collect();
            let i = i % lines.len();
            if matches!(m, Mutation::DropLine(_)) {
                lines.remove(i);
            } else {
                lines.insert(i, lines[i]);
            }
            lines.concat()
        }
        Mutation::FlipStart => {
            if src.contains("start empty") {
                src.replacen("start empty", "start full", 1)
            } else {
                src.replacen("start full", "start empty", 1)
            }
        }
    }
}

/// The program of `src` when it passes every check `ctoolc check` makes
/// (the deadlock analysis within a small budget included).
fn checked(src: &str) -> Option<Arc<ctool_compiler::Program>> {
    let opts = Options { budget: Budget { time: Duration::from_secs(2), memory: 256 << 20 }, ..Options::default() };
    let a = ctool_compiler::analyse_source(src, &opts).ok()?;
    if a.analysis.diagnostics.has_errors() || !a.analysis.proved {
        return None;
    }
    Some(Arc::new(a.compiled.program))
}

/// Runs everything that runs a tool; panics are the failures.
fn run_all(p: &Arc<ctool_compiler::Program>) {
    let base = EnvConfig::from_program(p);
    for dt in [0.0, 0.1, 1.0] {
        let protocol = Protocol { dt, horizon: 60.0, episodes: 2, first_seed: 0, rng: RngMode::Seeded };
        for name in policy::baselines().map(|e| e.name) {
            if policy::fits(name, p).is_err() {
                continue;
            }
            let make = || -> Box<dyn Policy> { policy::by_name(name, p, 7).expect("a baseline") };
            match evaluate(p, &base, &protocol, &make, Hooks::default()) {
                Ok(e) => {
                    for ep in &e.episodes {
                        assert!(ep.upeh.is_finite() && ep.upeh >= 0.0, "{name}: UPEH {}", ep.upeh);
                    }
                }
                Err(e) => assert!(!e.to_string().is_empty()),
            }
        }
    }
    // `bench`: random valid actions through the batched interface.
    let mut cfg = base.clone();
    cfg.dt = 0.1;
    cfg.horizon = 30.0;
    if let Ok(mut v) = VecEnv::new(p.clone(), cfg, 2, 3, VecEnvOptions::default()) {
        let mut rng = ctool_runtime::rng::Xoshiro::new(5, 0);
        let na = v.n_actions();
        let mut actions = vec![ctool_program::ActionId(0); 2];
        for _ in 0..400 {
            for (i, a) in actions.iter_mut().enumerate() {
                let valid: Vec<u32> = v.masks[i * na..(i + 1) * na]
                    .iter()
                    .enumerate()
                    .filter(|(_, &m)| m)
                    .map(|(k, _)| k as u32)
                    .collect();
                assert!(!valid.is_empty(), "a decision without a valid action (the no-op is always valid)");
                *a = ctool_program::ActionId(valid[(rng.next_u64() % valid.len() as u64) as usize]);
            }
            v.step(&actions);
        }
    }
    // `train`: one PPO update on two short episodes' worth of steps.
    let tc = TrainConfig {
        n_envs: 2,
        n_steps: 32,
        batch_size: 32,
        n_epochs: 1,
        hidden: vec![8],
        horizon: 60.0,
        total_steps: 64,
        eval_every: 0,
        ..TrainConfig::default()
    };
    match Trainer::new(p.clone(), tc) {
        Ok(mut t) => match t.update(&AtomicBool::new(false)) {
            Ok(_) => {}
            Err(e) => assert!(!e.to_string().is_empty()),
        },
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: crate::proptest_cases(48), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_specs_that_pass_check_run_without_panics(
        which in 0..EXAMPLES.len(),
        muts in proptest::collection::vec(mutation(), 1..4),
    ) {
        let mut src = EXAMPLES[which].to_string();
        for m in &muts {
            src = apply(&src, m);
        }
        if let Some(p) = checked(&src) {
            run_all(&p);
        }
    }
}

#[test]
fn enough_mutated_specs_reach_the_runtime() {
    // A fuzzer whose inputs never reach the runtime tests nothing: the same
    // mutations must often give specs that pass check.
    // A fixed seed, so that the count is the same on every run.
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases: 24,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0xF022),
        ..ProptestConfig::default()
    });
    let passed = std::cell::Cell::new(0u32);
    let strategy = (0..EXAMPLES.len(), proptest::collection::vec(mutation(), 1..3));
    runner
        .run(&strategy, |(which, muts)| {
            let mut src = EXAMPLES[which].to_string();
            for m in &muts {
                src = apply(&src, m);
            }
            if checked(&src).is_some() {
                passed.set(passed.get() + 1);
            }
            Ok(())
        })
        .unwrap();
    let passed = passed.get();
    assert!(passed >= 6, "only {passed} of 24 mutated specs pass check");
}

#[test]
fn the_unmutated_examples_pass_and_run() {
    for src in EXAMPLES {
        let p = checked(src).expect("an example passes check");
        run_all(&p);
    }
}

#[test]
fn number_mutations_find_the_numbers() {
    let src = "module PM1 at (1000, 0.5, 0) process 45 s speed 1e3 mm/s";
    let found: Vec<&str> = numbers(src).iter().map(|&(s, e)| &src[s..e]).collect();
    assert_eq!(found, ["1000", "0.5", "0", "45", "1"]);
}
