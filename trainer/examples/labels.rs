//! What a teacher would choose where a trained network acts: runs one
//! episode under the network of a run folder and, at every decision with a
//! choice between simulated seconds FROM and TO, asks the rollout planner and
//! `lookahead` too; prints how often each (network, planner, lookahead)
//! triple of actions occurred.
//!
//! `cargo run --release -p ctool-trainer --example labels -- PROGRAM.json RUN FROM TO [SEED]`
//!
//! e.g. `examples/programs/radial.program.json runs/radial 200 3600 0` (dt 0.1 s,
//! episode length TO). Used for docs/results.md, "Distillation without PPO".

use ctool_program::{ActionId, Program};
use ctool_runtime::eval::run_episode;
use ctool_runtime::policy::{self, Policy};
use ctool_runtime::Env;
use ctool_trainer::policy::LoadedPolicy;
use std::collections::BTreeMap;
use std::sync::Arc;

const PLANNER: &str = "rollout:h=900,n=4,w=0,ev=on";

struct Probe {
    learner: Box<dyn Policy>,
    planner: Box<dyn Policy>,
    lookahead: Box<dyn Policy>,
    window: (f64, f64),
    tally: BTreeMap<(usize, usize, usize), usize>,
}

impl Policy for Probe {
    fn act(&mut self, env: &Env) -> ActionId {
        let a = self.learner.act(env);
        let t = env.time();
        if t >= self.window.0 && t < self.window.1 && env.mask().iter().filter(|&&m| m).count() > 1 {
            let key = (a.index(), self.planner.act(env).index(), self.lookahead.act(env).index());
            *self.tally.entry(key).or_default() += 1;
        }
        a
    }
    fn name(&self) -> &str {
        "labels"
    }
}

fn describe(p: &Program, k: usize) -> String {
    let x = &p.actions[k];
    let target = x.target.map_or("-".to_string(), |t| p.modules[t.index()].name.clone());
    format!("{} {:?} arm {} {target}", p.robots[x.robot.index()].name, x.command, x.arm)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 4 {
        eprintln!("usage: labels PROGRAM.json RUN FROM TO [SEED]");
        std::process::exit(2);
    }
    let json = std::fs::read_to_string(&args[0]).expect("the program file");
    let p = Arc::new(Program::from_json(&json).expect("a program"));
    let run = LoadedPolicy::load(std::path::Path::new(&args[1]), &p).expect("a run folder of this program");
    let window: (f64, f64) = (args[2].parse().expect("FROM in s"), args[3].parse().expect("TO in s"));
    let seed: u64 = args.get(4).map_or(0, |s| s.parse().expect("a seed"));
    let mut env = Env::new(p.clone(), run.env_config(&p, 0.1, window.1)).expect("an environment");
    let mut probe = Probe {
        learner: Box::new(run.policy()),
        planner: policy::by_name(PLANNER, &p, seed).expect("the planner"),
        lookahead: policy::by_name("lookahead", &p, seed).expect("lookahead"),
        window,
        tally: BTreeMap::new(),
    };
    let st = run_episode(&mut env, &mut probe, seed, |_| {});
    println!(
        "{} wafers in {} s (seed {seed}); decisions with a choice in [{}, {}) s:",
        st.wafers, window.1, window.0, window.1
    );
    let mut rows: Vec<_> = probe.tally.iter().collect();
    rows.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
    for ((l, pl, lk), n) in rows {
        println!(
            "{n:>7}  network: {:<28} planner: {:<28} lookahead: {}",
            describe(&p, *l),
            describe(&p, *pl),
            describe(&p, *lk)
        );
    }
}
