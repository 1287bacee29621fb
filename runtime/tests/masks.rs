//! The mask VM (`runtime/src/vm.rs`) against a plain evaluation of the rules
//! of semantics §4.2 and §5.1, written directly against the state, on every
//! state of episodes of the compiled examples and of a tool with every
//! option on (the pair rule): for every action, the VM accepts exactly what
//! the rules accept and names the first rule that fails, in the order the
//! bytecode tests them. The runtime's own test, so that mutation testing of
//! the runtime builds nothing else (docs/testing.md).

use ctool_program::bytecode::Reason;
use ctool_program::{Command, Program};
use ctool_runtime::policy::{Greedy, Lookahead, Policy, RandomPolicy};
use ctool_runtime::{vm, Env, EnvConfig};
use std::collections::BTreeMap;
use std::sync::Arc;

fn load(path: &str) -> Arc<Program> {
    let path = format!("{}/{path}", env!("CARGO_MANIFEST_DIR"));
    Arc::new(Program::from_json(&std::fs::read_to_string(path).unwrap()).unwrap())
}

fn programs() -> Vec<(&'static str, Arc<Program>)> {
    vec![
        ("radial", load("../examples/programs/radial.program.json")),
        ("track", load("../examples/programs/track.program.json")),
        ("track-paper", load("../examples/programs/track-paper.program.json")),
        // The pair rule on (runtime/tests/data/pair-actions.ctool, compiled;
        // tests/emit.rs keeps it current).
        ("pair-actions", load("tests/data/pair-actions.program.json")),
        // A re-entrant recipe whose deadlock guards keep a step set (the
        // chambers hand out wafers of steps 2 and 4; one pattern is for step
        // 2 only): runtime/tests/data/reentrant-steps.ctool.
        ("reentrant-steps", load("tests/data/reentrant-steps.program.json")),
    ]
}

/// The rules, in the order the bytecode tests them (the turn rules, the
/// caller's business, aside).
fn rules(env: &Env, a: usize) -> Result<(), Reason> {
    let p = env.program();
    let s = env.state();
    let act = &p.actions[a];
    let r = act.robot.index();
    let rs = &s.robots[r];
    let lp = p.loadport.index();
    if act.command == Command::NoOp {
        return Ok(());
    }
    if rs.remaining != 0.0 {
        return Err(Reason::BusyTransport);
    }
    if p.options.pair_actions {
        let held = rs.arms.iter().filter(|x| x.full()).count();
        if held == 1 && Some(act.command) != rs.last_pick_place {
            return Err(Reason::PairActionNeeded);
        }
    }
    if act.command == Command::Move {
        return Ok(());
    }
    let m = act.target.unwrap().index();
    let ms = &s.modules[m];
    if m != lp && ms.remaining != 0.0 {
        return Err(Reason::BusyUnit);
    }
    if m != lp && ms.reserved_by.is_some_and(|by| by.index() != r) {
        return Err(Reason::Reserved);
    }
    let arm = &rs.arms[(act.arm - 1) as usize];
    if act.command == Command::Pick {
        if arm.full() {
            return Err(Reason::OccupiedTransport);
        }
        let ready = if m == lp { s.before > 0 } else { ms.slot.full() };
        if !ready {
            return Err(Reason::EmptyUnit);
        }
        let w = if m == lp { 1 } else { ms.slot.step };
        for d in &p.deadlocks {
            if !d.robots.iter().any(|ro| ro.index() == r) {
                continue;
            }
            let full =
                d.full.iter().all(|&f| if f.index() == lp { s.before > 0 } else { s.modules[f.index()].slot.full() });
            let holding = d
                .holding
                .iter()
                .filter(|&&(_, arm_no)| arm_no != act.arm)
                .all(|&(ro, arm_no)| s.robots[ro.index()].arms[(arm_no - 1) as usize].full());
            if full && holding && d.steps.contains(&w) {
                return Err(Reason::Deadlock);
            }
        }
        Ok(())
    } else {
        if !arm.full() {
            return Err(Reason::EmptyTransport);
        }
        let ready = if m == lp { s.before + s.after < p.wafers } else { !ms.slot.full() };
        if !ready {
            return Err(Reason::OccupiedUnit);
        }
        if !p.modules[m].steps.contains(&(arm.step + 1)) {
            return Err(Reason::NonSequentialWaypoint);
        }
        Ok(())
    }
}

/// Runs `pol` for an episode, checking every action at every sub-step;
/// returns the number of (state, action) pairs checked and of the reasons
/// seen.
fn walk(name: &str, p: &Arc<Program>, pol: &mut dyn Policy, seed: u64, seen: &mut BTreeMap<Reason, u64>) -> u64 {
    let mut cfg = EnvConfig::from_program(p);
    cfg.dt = 1.0;
    cfg.horizon = 600.0;
    let mut env = Env::new(p.clone(), cfg).unwrap();
    env.reset(seed);
    pol.reset(seed);
    let mut checked = 0;
    loop {
        for a in 0..p.actions.len() {
            let want = rules(&env, a);
            let got = vm::eval(p, env.state(), a);
            assert_eq!(got, want, "{name}: action {a} ({:?}) at t = {}", p.actions[a], env.time());
            if let Err(r) = got {
                *seen.entry(r).or_default() += 1;
            }
            // The mask is the VM's verdict for the current robot's actions.
            let turn = p.actions[a].robot == env.current_robot();
            if turn && !env.state().robots[p.actions[a].robot.index()].selected {
                assert_eq!(env.mask()[a], got.is_ok(), "{name}: mask of action {a}");
            }
            checked += 1;
        }
        let r = env.step(pol.act(&env));
        if r.terminated || r.truncated {
            return checked;
        }
    }
}

#[test]
fn the_vm_accepts_exactly_what_the_rules_accept() {
    for (name, p) in programs() {
        let mut seen = BTreeMap::new();
        let mut n = 0;
        for seed in 0..2 {
            n += walk(name, &p, &mut RandomPolicy::new(seed), seed, &mut seen);
        }
        n += walk(name, &p, &mut Greedy::new(&p), 0, &mut seen);
        n += walk(name, &p, &mut Lookahead::new(&p), 1, &mut seen);
        assert!(n > 10_000, "{name}: {n}");
        eprintln!("{name}: {n} checks, failures by reason code {seen:?}");
    }
}

/// Every kind of guard fails somewhere in these episodes (else the check
/// above would say nothing about it): busy robot and module, arms full and
/// empty, modules empty and full, the recipe order, deadlock patterns,
/// reservations (track, several robots at a module) and the pair rule.
#[test]
fn every_guard_is_exercised() {
    let mut seen = BTreeMap::new();
    for (name, p) in programs() {
        for seed in 0..2 {
            walk(name, &p, &mut RandomPolicy::new(seed), seed, &mut seen);
        }
        walk(name, &p, &mut Lookahead::new(&p), 1, &mut seen);
    }
    for r in [
        Reason::BusyTransport,
        Reason::BusyUnit,
        Reason::OccupiedTransport,
        Reason::OccupiedUnit,
        Reason::EmptyTransport,
        Reason::EmptyUnit,
        Reason::NonSequentialWaypoint,
        Reason::Deadlock,
        Reason::PairActionNeeded,
        Reason::Reserved,
    ] {
        assert!(seen.get(&r).is_some_and(|&n| n > 0), "{r:?} never failed: {seen:?}");
    }
}
