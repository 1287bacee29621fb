//! The baselines' decisions on small hand-written tools where the best
//! decision is known (pre-positioning, the dual-arm swap, not filling the
//! last arm), and a whole-episode property of `greedy` and `lookahead` over
//! several tools and seeds: a robot never fills its last free arm with a
//! wafer it cannot deliver (the rule of `Greedy` in runtime/src/policy.rs).

use ctool_program::{ActionId, Command, ModuleId, Program, RobotId};
use ctool_runtime::eval::run_episode;
use ctool_runtime::policy::{Greedy, Lookahead, Policy};
use ctool_runtime::{Env, EnvConfig};
use std::sync::Arc;

/// A program of `runtime/tests/data/` (their `.ctool` files beside them;
/// `tests/emit.rs` keeps them current) or of `examples/programs/`.
fn program(rel: &str) -> Arc<Program> {
    let path = format!("{}/{rel}", env!("CARGO_MANIFEST_DIR"));
    Arc::new(Program::from_json(&std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))).unwrap())
}

fn data(stem: &str) -> Arc<Program> {
    program(&format!("tests/data/{stem}.program.json"))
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
    let p = data("preposition");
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

/// A dual-arm robot holding the next wafer while the chamber processes:
/// it must not fill its last arm from the load port (nothing could take
/// that wafer), and when the chamber is done it swaps: picks the finished
/// wafer with the free arm, then places the held one into the chamber just
/// emptied (before taking the finished one home).
#[test]
fn dual_arm_swap_and_last_arm_kept_free() {
    let p = data("swap");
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
/// take a wafer, not reserved by another robot), or when it is a swap
/// (another arm holds a wafer for the module picked from), or when nothing
/// runs at all (greedy's fallback). Counts the picks checked and the swaps.
struct LastArmRule<P> {
    inner: P,
    last_arm_picks: u64,
    picks: u64,
    swaps: u64,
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
        let frozen = s.robots.iter().all(|x| x.remaining == 0.0) && s.modules.iter().all(|m| m.remaining == 0.0);
        if frozen {
            return a;
        }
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
        // The swap: another arm holds a wafer for the module being emptied,
        // which this robot can place there right after the pick.
        let swap = s.robot(r).arms[..arms].iter().any(|x| {
            x.full()
                && p.modules[from.index()].steps.contains(&(x.step + 1))
                && p.robot_actions(r)
                    .any(|y| p.actions[y].command == Command::Place && p.actions[y].target == Some(from))
        });
        if swap {
            self.swaps += 1;
            return a;
        }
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
    for name in ["radial", "track"] {
        tools.push((name.to_string(), program(&format!("../examples/programs/{name}.program.json"))));
    }
    for stem in ["minimal", "swap", "radial-free"] {
        tools.push((stem.to_string(), data(stem)));
    }
    let (mut last_arm, mut swaps) = (0, 0);
    for (name, p) in &tools {
        for seed in 0..3 {
            for lookahead in [false, true] {
                let inner: Box<dyn Policy> =
                    if lookahead { Box::new(Lookahead::new(p)) } else { Box::new(Greedy::new(p)) };
                let mut cfg = EnvConfig::from_program(p);
                cfg.dt = 1.0;
                cfg.horizon = 1500.0;
                let mut e = Env::new(p.clone(), cfg).unwrap();
                let mut pol = LastArmRule { inner, last_arm_picks: 0, picks: 0, swaps: 0 };
                let st = run_episode(&mut e, &mut pol, seed, |_| {});
                assert_eq!(st.invalid_actions, 0, "{name}");
                assert_eq!(st.deadlocked_at, None, "{name} {} seed {seed}", pol.name());
                assert!(st.wafers > 0 && pol.picks > 0, "{name} {} seed {seed}: nothing moved", pol.name());
                last_arm += pol.last_arm_picks;
                if name == "radial" {
                    swaps += pol.swaps;
                }
            }
        }
    }
    assert!(last_arm > 1000, "the rule was exercised ({last_arm} last-arm picks)");
    assert!(swaps > 10, "radial's dual-arm swap was taken ({swaps} times)");
}

/// Greedy keeps a re-entrant module for the wafer coming back to it
/// (`runtime/tests/data/reentrant-steps`: LP -> PM.* -> Cool -> PM.* -> LP):
/// while a wafer at Cool (step 3) still needs a PM, a new wafer is not put
/// into a free PM although that place is legal; a wafer back from Cool goes
/// in first; once no wafer waits for the PMs' later step, the new one goes.
#[test]
fn greedy_keeps_a_reentrant_module_for_the_wafer_coming_back() {
    let p = data("reentrant-steps");
    let mut e = env(&p);
    let (pm1, cool) = (module(&p, "PM.1").index(), module(&p, "Cool").index());
    let is_place_into_pm = |a: ActionId| {
        let x = p.action(a);
        x.command == Command::Place && x.target.is_some_and(|t| p.modules[t.index()].name.starts_with("PM"))
    };
    take(&mut e, action(&p, Command::Pick, 1, "LP"));
    take(&mut e, action(&p, Command::Place, 1, "PM.1"));
    wait(&mut e, |e| e.state().modules[pm1].remaining == 0.0);
    take(&mut e, action(&p, Command::Pick, 1, "PM.1"));
    take(&mut e, action(&p, Command::Place, 1, "Cool"));
    take(&mut e, action(&p, Command::Pick, 1, "LP"));
    // A wafer at Cool (step 3), a new one on arm 1, both PMs free.
    assert!(e.state().modules[cool].slot.full());
    assert!(e.is_valid(action(&p, Command::Place, 1, "PM.1")) && e.is_valid(action(&p, Command::Place, 1, "PM.2")));
    let mut g = Greedy::new(&p);
    let a = g.act(&e);
    assert!(!is_place_into_pm(a), "greedy put the new wafer into a PM: {}", describe(&p, a));
    // The wafer back from Cool goes into a PM (its step 4).
    wait(&mut e, |e| e.state().modules[cool].remaining == 0.0);
    take(&mut e, action(&p, Command::Pick, 2, "Cool"));
    let a = g.act(&e);
    assert!(is_place_into_pm(a) && p.action(a).arm == 2, "{}", describe(&p, a));
    take(&mut e, a);
    // Nothing waits for a PM's step 4 now: the new wafer goes into the other PM.
    let a = g.act(&e);
    assert!(is_place_into_pm(a) && p.action(a).arm == 1, "{}", describe(&p, a));
}

/// The action of robot `robot` doing `cmd` with `arm` (ignored for moves) on `target`.
fn action_of(p: &Program, robot: &str, cmd: Command, arm: u32, target: &str) -> ActionId {
    let r = RobotId::from_index(p.robots.iter().position(|x| x.name == robot).unwrap());
    let t = module(p, target);
    let a = p
        .robot_actions(r)
        .find(|&a| {
            p.actions[a].command == cmd
                && p.actions[a].target == Some(t)
                && (cmd == Command::Move || p.actions[a].arm == arm)
        })
        .unwrap_or_else(|| panic!("no action {robot} {cmd:?} arm {arm} {target}"));
    ActionId::from_index(a)
}

/// Takes `a` at the first decision of its robot where it is valid (every
/// other decision a no-op).
fn take_when_valid(e: &mut Env, a: ActionId) {
    let r = e.program().action(a).robot;
    for _ in 0..200_000 {
        if e.current_robot() == r && e.is_valid(a) {
            e.step(a);
            return;
        }
        let n = e.noop();
        e.step(n);
    }
    panic!("{} never became valid", describe(e.program(), a));
}

/// Lookahead's second rule, on radial: the ATM holds a new wafer while the
/// entry airlock pumps back empty (after the VTM took the previous wafer
/// out); greedy waits at the load port, lookahead goes to the airlock.
#[test]
fn lookahead_goes_to_an_airlock_pumping_back_for_a_held_wafer() {
    let p = program("../examples/programs/radial.program.json");
    let mut e = env(&p);
    let ae = module(&p, "Airlock_Entry").index();
    for (robot, cmd, target) in [
        ("ATM", Command::Pick, "LoadPort"),
        ("ATM", Command::Place, "Airlock_Entry"),
        ("VTM", Command::Pick, "Airlock_Entry"),
        ("ATM", Command::Pick, "LoadPort"),
    ] {
        take_when_valid(&mut e, action_of(&p, robot, cmd, 1, target));
    }
    let atm = RobotId::from_index(0);
    for _ in 0..200_000 {
        if e.current_robot() == atm && e.state().robot(atm).remaining == 0.0 {
            break;
        }
        let n = e.noop();
        e.step(n);
    }
    let s = e.state();
    assert!(s.robot(atm).arms[0].full(), "the ATM holds the new wafer");
    assert!(!s.modules[ae].slot.full() && s.modules[ae].remaining > 0.0, "the entry airlock pumps back empty");
    assert_ne!(s.robot(atm).pos, p.modules[ae].position);
    let (mut greedy, mut look) = (Greedy::new(&p), Lookahead::new(&p));
    assert_choice(&mut greedy, &e, e.noop());
    assert_choice(&mut look, &e, action_of(&p, "ATM", Command::Move, 0, "Airlock_Entry"));
}
