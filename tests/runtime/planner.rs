//! The rollout planner (`runtime::planner`): it never sees the episode's
//! future process-time draws, it is deterministic at any thread count, it
//! only takes valid actions, and it improves on a base policy that is known
//! to be suboptimal.

use ctool_program::ActionId;
use ctool_runtime::eval::run_episode;
use ctool_runtime::planner::{Base, Rollout, RolloutOptions};
use ctool_runtime::policy::{self, Greedy, Policy};
use ctool_runtime::{Env, EnvConfig};
use std::sync::Arc;

fn root(rel: &str) -> String {
    format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn compile(src: &str) -> Arc<ctool_compiler::Program> {
    Arc::new(ctool_compiler::compile_source(src).unwrap_or_else(|d| panic!("{d:#?}")).program)
}

fn example(name: &str) -> Arc<ctool_compiler::Program> {
    compile(&std::fs::read_to_string(root(&format!("examples/{name}.ctool"))).unwrap())
}

fn env(p: &Arc<ctool_compiler::Program>, dt: f64, horizon: f64) -> Env {
    let mut cfg = EnvConfig::from_program(p);
    cfg.dt = dt;
    cfg.horizon = horizon;
    Env::new(p.clone(), cfg).unwrap()
}

fn opts(base: Base, horizon: f64, samples: usize) -> RolloutOptions {
    RolloutOptions { base, horizon, samples, seed: 11, ..RolloutOptions::default() }
}

/// A policy that records every action the inner one takes and checks it is
/// valid (the cyclic scheduler's tests use it too).
pub(super) struct Checked<P> {
    pub(super) inner: P,
    pub(super) actions: Vec<ActionId>,
}

impl<P: Policy> Policy for Checked<P> {
    fn act(&mut self, env: &Env) -> ActionId {
        let a = self.inner.act(env);
        assert!(env.is_valid(a), "action {a:?} is masked at t = {}", env.time());
        self.actions.push(a);
        a
    }
    fn reset(&mut self, seed: u64) {
        self.inner.reset(seed)
    }
    fn name(&self) -> &str {
        self.inner.name()
    }
}

#[test]
fn options_parse_and_name_round_trip() {
    let o = RolloutOptions::parse("rollout", 5).unwrap();
    assert_eq!(o, RolloutOptions { seed: 5, ..RolloutOptions::default() });
    let o = RolloutOptions::parse("rollout:base=greedy,h=60,n=2,w=0.5,seed=3,moves=on", 0).unwrap();
    assert_eq!((o.base, o.horizon, o.samples, o.weight, o.seed, o.moves), (Base::Greedy, 60.0, 2, 0.5, 3, true));
    assert_eq!(RolloutOptions::parse(&o.name(), 0).unwrap(), o);
    assert!(!o.event && !o.name().contains("ev="));
    let e = RolloutOptions::parse("rollout:ev=on,w=0,h=600", 0).unwrap();
    assert!(e.event && e.name().ends_with(",ev=on"), "{}", e.name());
    assert_eq!(RolloutOptions::parse(&e.name(), 0).unwrap(), e);
    for bad in [
        "rollout:ev=maybe",
        "rollout:h=0",
        "rollout:n=0",
        "rollout:base=ppo",
        "rollout:depth=3",
        "rollouts",
        "rollout:w=-1",
    ] {
        assert!(RolloutOptions::parse(bad, 0).is_err(), "{bad}");
        assert!(policy::fits(bad, &example("radial")).is_err(), "{bad}");
    }
    let p = example("radial");
    assert!(policy::by_name("rollout:base=greedy,h=30,n=2", &p, 0).is_some());
    assert!(policy::by_name("rollout:n=x", &p, 0).is_none());
}

/// Steps `env` under greedy until the planner has a real choice (two or
/// more candidates), `skip` such decisions first.
fn advance_to_choice(env: &mut Env, p: &ctool_compiler::Program, skip: usize) {
    let mut g = Greedy::new(p);
    let mut seen = 0;
    loop {
        let r = env.current_robot();
        let n = p
            .robot_actions(r)
            .filter(|&a| env.mask()[a] && p.actions[a].command != ctool_program::Command::Move)
            .count();
        if n >= 2 {
            if seen == skip {
                return;
            }
            seen += 1;
        }
        let a = g.act(env);
        env.step(a);
        assert!(!env.ended());
    }
}

#[test]
fn the_planner_never_sees_the_episodes_future_draws() {
    let p = example("radial");
    let o = opts(Base::Greedy, 60.0, 3);
    let mut checked = 0;
    for skip in [0, 5, 20, 40, 80, 120] {
        let mut a = env(&p, 0.1, 3600.0);
        a.reset(3);
        advance_to_choice(&mut a, &p, skip);
        let snap = a.snapshot();
        // The same present with other future draws: a reseeded generator,
        // and the same state restored into an env of another episode seed.
        let mut b = env(&p, 0.1, 3600.0);
        b.reset(99);
        b.restore(&snap).unwrap();
        b.reseed_noise(12345, 7);
        let mut c = env(&p, 0.1, 3600.0);
        c.restore(&snap).unwrap();
        c.reseed_noise(777, 0);
        let da = Rollout::new(&p, o.clone()).act(&a);
        let mut pb = Rollout::new(&p, o.clone());
        pb.reset(99);
        let db = pb.act(&b);
        let dc = Rollout::new(&p, o.clone()).act(&c);
        assert_eq!(da, db, "decision {skip}");
        assert_eq!(da, dc, "decision {skip}");
        // The futures do differ: greedy from here sees other process times.
        let mut g = Greedy::new(&p);
        let (mut fa, mut fb) = (a.clone(), b.clone());
        for _ in 0..20_000 {
            let x = g.act(&fa);
            fa.step(x);
            let y = g.act(&fb);
            fb.step(y);
        }
        if fa.state() != fb.state() {
            checked += 1;
        }
    }
    assert!(checked >= 4, "the reseeded futures should differ ({checked})");
}

fn planned_episode(threads: usize, p: &Arc<ctool_compiler::Program>, o: &RolloutOptions) -> (u32, Vec<ActionId>, u64) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut e = env(p, 0.1, 300.0);
        let mut pol = Checked { inner: Rollout::new(p, o.clone()), actions: Vec::new() };
        let st = run_episode(&mut e, &mut pol, 4, |_| {});
        (st.wafers, pol.actions, pol.inner.stats().overrides)
    })
}

#[test]
fn deterministic_at_any_thread_count_and_always_valid() {
    let p = example("radial");
    let o = opts(Base::Lookahead, 40.0, 3);
    let one = planned_episode(1, &p, &o);
    let two = planned_episode(2, &p, &o);
    let three = planned_episode(3, &p, &o);
    assert_eq!(one, two);
    assert_eq!(one, three);
    assert!(one.2 > 0, "the planner should override its base somewhere");
    // Event-driven continuations (of an episode at dt 0.1 s) alike.
    let ev = RolloutOptions { event: true, weight: 0.0, horizon: 200.0, ..o };
    let one = planned_episode(1, &p, &ev);
    assert_eq!(one, planned_episode(2, &p, &ev));
    assert!(one.0 > 0);
}

/// Two single-stage chambers far apart on either side of the load port: a
/// robot that never pre-positions (greedy) waits beside the chamber it just
/// served while the other one finishes, then travels 20 s to it.
const FAR_APART: &str = r#"
tool far_apart {
    handling 1 s
    variation 10 %
    start empty
    loadport LP at (0, 0, 0) wafers 1000
    module East at (10000, 0, 0) process 30 s
    module West at (-10000, 0, 0) process 30 s
    robot R arms 2 speed 1000 mm/s at (0, 0, 0) {
        pick arm 1, 2 from LP, East, West
        place arm 1, 2 into LP, East, West
        move to LP, East, West
    }
    recipe LP -> [East, West] -> LP
}
"#;

#[test]
fn the_planner_beats_its_base_where_the_base_is_suboptimal() {
    let p = compile(FAR_APART);
    let mut base_total = 0;
    let mut plan_total = 0;
    for seed in 0..2 {
        let mut e = env(&p, 0.5, 900.0);
        base_total += run_episode(&mut e, &mut Greedy::new(&p), seed, |_| {}).wafers;
        let o = RolloutOptions { moves: true, ..opts(Base::Greedy, 60.0, 2) };
        let mut pol = Checked { inner: Rollout::new(&p, o), actions: Vec::new() };
        let mut e = env(&p, 0.5, 900.0);
        plan_total += run_episode(&mut e, &mut pol, seed, |_| {}).wafers;
    }
    assert!(plan_total as f64 >= 1.05 * base_total as f64, "planner {plan_total} vs greedy {base_total}");
}
