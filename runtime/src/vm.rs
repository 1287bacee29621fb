//! The mask VM: runs an action's compiled guard program (docs/bytecode.md)
//! against a state. It reads only the program and the state.

use crate::state::State;
use ctool_program::bytecode::{Op, Reason};
use ctool_program::supervisor::MAX_KEY;
use ctool_program::{Command, Program};

/// Runs the program of action `a`; `Err` names the first failing guard.
/// The turn rules (current robot, already selected) are the caller's business.
#[inline]
pub fn eval(p: &Program, s: &State, a: usize) -> Result<(), Reason> {
    let code = &p.masks;
    let lo = code.entry[a] as usize;
    let hi = code.entry[a + 1] as usize;
    let acting = p.actions[a].robot;
    for ins in &code.code[lo..hi] {
        let ok = match ins.op {
            Op::RobotIdle { robot } => s.robot(robot).remaining == 0.0,
            Op::PairRule { robot, command } => {
                let r = s.robot(robot);
                let held = r.arms[0].full() as u32 + r.arms[1].full() as u32;
                let want = match command {
                    1 => Some(Command::Pick),
                    2 => Some(Command::Place),
                    _ => None,
                };
                held != 1 || (want.is_some() && want == r.last_pick_place)
            }
            Op::ModuleIdle { module } => s.module(module).remaining == 0.0,
            Op::Unreserved { module } => s.module(module).reserved_by.is_none_or(|by| by == acting),
            Op::ArmEmpty { robot, arm } => !s.robot(robot).arms[(arm - 1) as usize].full(),
            Op::ArmHolding { robot, arm } => s.robot(robot).arms[(arm - 1) as usize].full(),
            Op::ReadyToPick { module } => s.ready_to_pick(p, module),
            Op::ReadyToPlace { module } => s.ready_to_place(p, module),
            Op::NextStepIn { robot, arm, steps } => {
                let w = s.robot(robot).arms[(arm - 1) as usize].step + 1;
                w < 64 && steps >> w & 1 == 1
            }
            Op::NotDeadlock { guard } => !deadlock_matches(p, s, guard as usize),
            Op::Supervised => match &code.supervisor {
                Some(sup) => {
                    let mut buf = [0u8; MAX_KEY];
                    let key = committed_key(p, s, &mut buf[..sup.key_len as usize]);
                    !sup.forbids(key, a)
                }
                None => true,
            },
            Op::Reject { .. } => false,
        };
        if !ok {
            return Err(ins.op.reason());
        }
    }
    Ok(())
}

fn deadlock_matches(p: &Program, s: &State, g: usize) -> bool {
    let guard = &p.masks.guards[g];
    if !guard.full.iter().all(|&m| s.holds(p, m)) {
        return false;
    }
    if !guard.holding.iter().all(|&(r, a)| s.robot(r).arms[(a - 1) as usize].full()) {
        return false;
    }
    if !guard.empty.iter().all(|&m| !s.module(m).slot.full()) {
        return false;
    }
    if let Some(bits) = guard.carrying {
        let at = |r: ctool_program::RobotId, a: u32| {
            let w = s.robot(r).arms[(a - 1) as usize].step;
            w < 64 && bits >> w & 1 == 1
        };
        if !guard.holding.iter().all(|&(r, a)| at(r, a)) {
            return false;
        }
    }
    match guard.steps {
        None => true,
        Some(bits) => {
            let w = s.pick_step(p, guard.module);
            w < 64 && bits >> w & 1 == 1
        }
    }
}

/// Writes the committed abstract state of `s` into `key` (docs/bytecode.md,
/// "Supervisor table"): the state once every pick and place in flight has
/// completed. Wafers are read by step; the load port's byte stays 0.
pub fn committed_key<'k>(p: &Program, s: &State, key: &'k mut [u8]) -> &'k [u8] {
    let (n_mod, n_rob) = (p.modules.len(), p.robots.len());
    let lp = p.loadport.index();
    key.fill(0);
    let step = |x: u32| x.min(255) as u8;
    for (m, ms) in s.modules.iter().enumerate() {
        if m != lp && ms.slot.full() {
            key[m] = step(ms.slot.step);
        }
    }
    let code = |c: Option<Command>| match c {
        Some(Command::Pick) => 1,
        Some(Command::Place) => 2,
        _ => 0,
    };
    for (r, rs) in s.robots.iter().enumerate() {
        for arm in 0..2 {
            if rs.arms[arm].full() {
                key[n_mod + 2 * r + arm] = step(rs.arms[arm].step);
            }
        }
        if p.options.pair_actions {
            key[n_mod + 2 * n_rob + r] = code(rs.last_pick_place);
        }
    }
    // Picks and places in flight: their targets are reserved and their arms
    // their own, so they commute with one another (docs/analysis.md §11).
    for (r, rs) in s.robots.iter().enumerate() {
        let Some(run) = rs.action else { continue };
        let (t, arm) = (run.target.index(), n_mod + 2 * r + (run.arm as usize).saturating_sub(1));
        match run.command {
            Command::Pick => {
                key[arm] = if t == lp { 1 } else { std::mem::take(&mut key[t]) };
            }
            Command::Place => {
                let w = std::mem::take(&mut key[arm]);
                if t != lp {
                    key[t] = w.saturating_add(1);
                }
            }
            _ => continue,
        }
        if p.options.pair_actions {
            key[n_mod + 2 * n_rob + r] = code(Some(run.command));
        }
    }
    key
}
