//! Measures the rollout planner on a compiled program, one episode at a
//! time (the planner itself uses every core):
//!
//! `cargo run --release -p ctool-runtime --example rollout -- PROGRAM.json POLICY DT HORIZON SEEDS...`
//!
//! e.g. `examples/programs/radial.program.json rollout:base=lookahead,h=120,n=4 0.1 3600 0 1 2`.
//! Prints per episode: wafers, UPEH, wall time and the planner's counters.

use ctool_runtime::eval::run_episode;
use ctool_runtime::planner::{Rollout, RolloutOptions};
use ctool_runtime::policy::{self, Policy};
use ctool_runtime::{Env, EnvConfig};
use std::sync::Arc;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 5 {
        eprintln!("usage: rollout PROGRAM.json POLICY DT HORIZON SEED...");
        std::process::exit(2);
    }
    let json = std::fs::read_to_string(&args[0]).expect("the program file");
    let p = Arc::new(ctool_program::Program::from_json(&json).expect("a program"));
    let dt: f64 = args[2].parse().expect("dt");
    let horizon: f64 = args[3].parse().expect("horizon");
    let mut cfg = EnvConfig::from_program(&p);
    cfg.dt = dt;
    cfg.horizon = horizon;
    for seed in args[4..].iter().map(|s| s.parse::<u64>().expect("seed")) {
        let mut env = Env::new(p.clone(), cfg.clone()).expect("env");
        let t0 = Instant::now();
        if args[1].starts_with("rollout") {
            let o = RolloutOptions::parse(&args[1], 0).expect("rollout options");
            let mut pol = Rollout::new(&p, o);
            let st = run_episode(&mut env, &mut pol, seed, |_| {});
            let wall = t0.elapsed().as_secs_f64();
            let s = pol.stats();
            println!(
                "{} seed {seed}: {} wafers, UPEH {:.1}, wall {wall:.1} s, decisions {} ({:.0}/s), planned {} ({:.1}/s), \
                 overrides {}, continuations {}, continuation sub-steps {:.3e}",
                pol.name(),
                st.wafers,
                st.upeh,
                s.decisions,
                s.decisions as f64 / wall,
                s.planned,
                s.planned as f64 / wall,
                s.overrides,
                s.continuations,
                s.substeps as f64
            );
        } else {
            let mut pol = policy::by_name(&args[1], &p, seed).expect("a baseline");
            let st = run_episode(&mut env, &mut pol, seed, |_| {});
            let wall = t0.elapsed().as_secs_f64();
            println!("{} seed {seed}: {} wafers, UPEH {:.1}, wall {wall:.2} s", args[1], st.wafers, st.upeh);
        }
    }
}
