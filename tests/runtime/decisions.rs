//! The baselines' decisions on small hand-written tools where the best
//! decision is known (pre-positioning, the dual-arm swap, not filling the
//! last arm), and a whole-episode property of `greedy` and `lookahead` over
//! several tools and seeds: a robot never fills its last free arm with a
//! wafer it cannot deliver (the rule of `Greedy` in runtime/src/policy.rs).

use ctool_compiler::model::Command;
use ctool_compiler::Program;
use ctool_program::{ActionId, ModuleId, RobotId};
use ctool_runtime::eval::run_episode;
use ctool_runtime::policy::{Greedy, Lookahead, Policy};
use ctool_runtime::{Env, EnvConfig};
use std::sync::Arc;

fn root(rel: &str) -> String {
    format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn compile(src: &str) -> Arc<Program> {
    Arc::new(ctool_compiler::compile_source(src).unwrap_or_else(|d| panic!("{d:#?}")).program)
}

fn env(p: &Arc<Program>) -> Env {
    let mut cfg = EnvConfig::from_program(p);
    cfg.dt = 0.1;
    cfg.horizon = 1000.0;
    let mut e = Env::new(p.clone(), cfg).unwrap();
    e.reset(0);
    e
}

fn module(p: &Program, name: &str) -> ModuleId {
    ModuleId::from_index(p.modules.iter().position(|m| m.name == name).unwrap_or_else(|| panic!("no module {name}")))
}

/// The action of robot 0 `cmd arm target`.
fn action(p: &Program, cmd: Command, arm: u32, target: &str) -> ActionId {
    let t = module(p, target);
    let a = p
        .robot_actions(RobotId::from_index(0))
        .find(|&a| {
            p.actions[a].command == cmd
                && p.actions[a].target == Some(t)
                && (cmd == Command::Move || p.actions[a].arm == arm)
        })
        .unwrap_or_else(|| panic!("no action {cmd:?} arm {arm} {target}"));
    ActionId::from_index(a)
}

fn describe(p: &Program, a: ActionId) -> String {
    let x = p.action(a);
    let t = x.target.map_or("-".to_string(), |t| p.modules[t.index()].name.clone());
    format!("{:?} arm {} {t}", x.command, x.arm)
}

/// No-ops until the (only) robot is idle and `until` holds.
fn wait(e: &mut Env, until: impl Fn(&Env) -> bool) {
    for _ in 0..100_000 {
        if e.state().robots[0].remaining == 0.0 && until(e) {
            return;
        }
        let n = e.noop();
        e.step(n);
    }
    panic!("waited too long");
}

/// Takes `a` (which must be valid) and waits until the robot is idle again.
fn take(e: &mut Env, a: ActionId) {
    assert!(e.is_valid(a), "{} is masked", describe(e.program(), a));
    e.step(a);
    wait(e, |_| true);
}

fn assert_choice(pol: &mut dyn Policy, e: &Env, want: ActionId) {
    let got = pol.act(e);
    let p = e.program();
    assert_eq!(describe(p, got), describe(p, want), "{} at t = {:.1} s", pol.name(), e.time());
}

/// One single-arm robot, two chambers far apart. With a wafer in each
/// chamber and nothing deliverable, greedy waits where it is; lookahead
/// goes to the chamber that finishes first (the one loaded first), not the
/// one it stands at.
#[test]
fn lookahead_prepositions_at_the_module_that_finishes_first() {
    let p = compile(
        "tool preposition {
            handling 1.5 s
            loadport LP at (0, 0, 0)
            module PM.1 at (1000, 0, 0) process 30 s
            module PM.2 at (1000, 2000, 0) process 30 s
            robot R arms 1 speed 1000 mm/s at (0, 0, 0) {
                pick arm 1 from LP, PM.*
                place arm 1 into LP, PM.*
                move to LP, PM.*
            }
            recipe LP -> PM.* -> LP
        }",
    );
    let mut e = env(&p);
    take(&mut e, action(&p, Command::Pick, 1, "LP"));
    take(&mut e, action(&p, Command::Place, 1, "PM.2"));
    take(&mut e, action(&p, Command::Pick, 1, "LP"));
    take(&mut e, action(&p, Command::Place, 1, "PM.1"));
    let s = e.state();
    assert_eq!(s.robots[0].pos, p.modules[module(&p, "PM.1").index()].position);
    assert!(s.modules[module(&p, "PM.2").index()].remaining < s.modules[module(&p, "PM.1").index()].remaining);
    let (mut greedy, mut look) = (Greedy::new(&p), Lookahead::new(&p));
    assert_choice(&mut greedy, &e, e.noop());
    assert_choice(&mut look, &e, action(&p, Command::Move, 0, "PM.2"));
    // Once there it waits, then takes the wafer as soon as it is done.
    take(&mut e, action(&p, Command::Move, 0, "PM.2"));
    assert_choice(&mut look, &e, e.noop());
    wait(&mut e, |e| e.state().modules[module(&p, "PM.2").index()].remaining == 0.0);
    assert_choice(&mut look, &e, action(&p, Command::Pick, 1, "PM.2"));
    assert_choice(&mut greedy, &e, action(&p, Command::Pick, 1, "PM.2"));
}

const SWAP: &str = "tool swap {
    handling 1.5 s
    loadport LP at (0, 0, 0)
    module PM at (1000, 0, 0) process 30 s
    robot R arms 2 speed 1000 mm/s at (500, 0, 0) {
        pick arm 1, 2 from LP, PM
        place arm 1, 2 into LP, PM
        move to LP, PM
    }
    recipe LP -> PM -> LP
}";

/// A dual-arm robot holding the next wafer while the chamber processes:
/// it must not fill its last arm from the load port (nothing could take
/// that wafer), and when the chamber is done it swaps: picks the finished
/// wafer with the free arm, then places the held one into the chamber just
/// emptied (before taking the finished one home).
#[test]
fn dual_arm_swap_and_last_arm_kept_free() {
    let p = compile(SWAP);
    let mut e = env(&p);
    take(&mut e, action(&p, Command::Pick, 1, "LP"));
    take(&mut e, action(&p, Command::Place, 1, "PM"));
    take(&mut e, action(&p, Command::Pick, 2, "LP"));
    let pm = module(&p, "PM").index();
    assert!(e.state().modules[pm].remaining > 0.0);
    assert!(e.is_valid(action(&p, Command::Pick, 1, "LP")), "the load port has wafers for the free arm");
    let (mut greedy, mut look) = (Greedy::new(&p), Lookahead::new(&p));
    assert_choice(&mut greedy, &e, e.noop());
    // Lookahead goes to the chamber it will unload.
    assert_choice(&mut look, &e, action(&p, Command::Move, 0, "PM"));
    wait(&mut e, |e| e.state().modules[pm].remaining == 0.0);
    for pol in [&mut greedy as &mut dyn Policy, &mut look] {
        assert_choice(pol, &e, action(&p, Command::Pick, 1, "PM"));
    }
    take(&mut e, action(&p, Command::Pick, 1, "PM"));
    assert!(e.is_valid(action(&p, Command::Place, 1, "LP")), "the finished wafer could go home first");
    for pol in [&mut greedy as &mut dyn Policy, &mut look] {
        assert_choice(pol, &e, action(&p, Command::Place, 2, "PM"));
    }
    take(&mut e, action(&p, Command::Place, 2, "PM"));
    for pol in [&mut greedy as &mut dyn Policy, &mut look] {
        assert_choice(pol, &e, action(&p, Command::Place, 1, "LP"));
    }
}

/// Checks the rule of `Greedy` at every decision of the wrapped policy: a
/// pick that fills the robot's last free arm is only chosen when the
/// wafer's next recipe step has a module, other than the one picked from,
/// that this robot can place into and that is free for it now (ready to
/// take a wafer, not reserved by another robot). Counts the picks checked.
struct LastArmRule<P> {
    inner: P,
    last_arm_picks: u64,
    picks: u64,
}

impl<P: Policy> Policy for LastArmRule<P> {
    fn act(&mut self, env: &Env) -> ActionId {
        let a = self.inner.act(env);
        let p = env.program();
        let act = p.action(a);
        assert!(env.is_valid(a), "{}: masked action {}", self.inner.name(), describe(p, a));
        if act.command != Command::Pick {
            return a;
        }
        self.picks += 1;
        let r = act.robot;
        let s = env.state();
        let arms = p.robot(r).arms as usize;
        let held = s.robot(r).arms[..arms].iter().filter(|x| x.full()).count();
        if held + 1 < arms {
            return a;
        }
        self.last_arm_picks += 1;
        let from = act.target.expect("picks have targets");
        let next = s.pick_step(p, from) + 1;
        let deliverable = p.robot_actions(r).any(|x| {
            let pl = &p.actions[x];
            pl.command == Command::Place
                && pl.target.is_some_and(|t| {
                    t != from
                        && p.modules[t.index()].steps.contains(&next)
                        && s.ready_to_place(p, t)
                        && s.module(t).reserved_by.is_none_or(|b| b == r)
                })
        });
        assert!(
            deliverable,
            "{} at t = {:.1} s: robot {} fills its last arm ({}) with a step-{} wafer nothing can take",
            self.inner.name(),
            env.time(),
            p.robot(r).name,
            describe(p, a),
            next - 1
        );
        a
    }
    fn reset(&mut self, seed: u64) {
        self.inner.reset(seed)
    }
    fn name(&self) -> &str {
        self.inner.name()
    }
}

/// Over whole episodes of several tools (single- and dual-arm robots, one
/// to nine robots, sequential and free selection) and seeds: `greedy` and
/// `lookahead` never fill a last arm with a wafer they cannot deliver, never
/// choose a masked action and never deadlock. (`random` is uniform by design;
/// `paper-track` moves wafers in pairs by the reference's rules.)
#[test]
fn greedy_and_lookahead_never_fill_the_last_arm_with_an_undeliverable_wafer() {
    let mut tools: Vec<(String, Arc<Program>)> = Vec::new();
    for f in ["examples/radial.ctool", "examples/track.ctool", "tests/fixtures/pass/minimal.ctool"] {
        tools.push((f.to_string(), compile(&std::fs::read_to_string(root(f)).unwrap())));
    }
    tools.push(("swap".into(), compile(SWAP)));
    let radial = std::fs::read_to_string(root("examples/radial.ctool")).unwrap();
    let free = radial.replacen("start empty", "start empty\n    options { selection free }", 1);
    tools.push(("radial, selection free".into(), compile(&free)));
    let mut last_arm = 0;
    for (name, p) in &tools {
        for seed in 0..3 {
            for lookahead in [false, true] {
                let inner: Box<dyn Policy> =
                    if lookahead { Box::new(Lookahead::new(p)) } else { Box::new(Greedy::new(p)) };
                let mut cfg = EnvConfig::from_program(p);
                cfg.dt = 1.0;
                cfg.horizon = 1500.0;
                let mut e = Env::new(p.clone(), cfg).unwrap();
                let mut pol = LastArmRule { inner, last_arm_picks: 0, picks: 0 };
                let st = run_episode(&mut e, &mut pol, seed, |_| {});
                assert_eq!(st.invalid_actions, 0, "{name}");
                assert_eq!(st.deadlocked_at, None, "{name} {} seed {seed}", pol.name());
                assert!(st.wafers > 0 && pol.picks > 0, "{name} {} seed {seed}: nothing moved", pol.name());
                last_arm += pol.last_arm_picks;
            }
        }
    }
    assert!(last_arm > 1000, "the rule was exercised ({last_arm} last-arm picks)");
}
