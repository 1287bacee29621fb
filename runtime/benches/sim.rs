//! Criterion benchmarks of the simulator: one sub-step with the random
//! policy (observation and mask produced), and one mask evaluation.
//! `cargo bench -p ctool-runtime`; `ctoolc bench SPEC` prints the same
//! figures as sub-steps/s.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use ctool_runtime::policy::{Policy, RandomPolicy};
use ctool_runtime::{Env, EnvConfig};
use std::sync::Arc;

fn env(example: &str) -> Env {
    let path = format!("{}/../examples/programs/{example}.program.json", env!("CARGO_MANIFEST_DIR"));
    let p = Arc::new(ctool_program::Program::from_json(&std::fs::read_to_string(path).unwrap()).unwrap());
    let mut cfg = EnvConfig::from_program(&p);
    cfg.dt = 0.1;
    cfg.horizon = 1.0e9;
    let mut e = Env::new(p, cfg).unwrap();
    e.reset(1);
    e
}

fn bench(c: &mut Criterion) {
    for ex in ["radial", "track"] {
        let mut e = env(ex);
        let mut pol = RandomPolicy::new(1);
        let mut g = c.benchmark_group(ex);
        g.throughput(Throughput::Elements(1));
        g.bench_function("substep", |b| {
            b.iter(|| {
                let a = pol.act(&e);
                std::hint::black_box(e.step(a));
            })
        });
        g.bench_function("robot_mask", |b| b.iter(|| std::hint::black_box(e.recompute_mask())));
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
