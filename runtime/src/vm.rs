//! The mask VM: runs an action's compiled guard program (docs/bytecode.md)
//! against the current state.

use crate::env::{Env, NONE};
use ctool_program::bytecode::{Op, Reason};
use ctool_program::model::Command;

/// Runs the program of action `a`; `Err` names the first failing guard.
/// The turn rules are the caller's business.
#[inline]
pub fn eval(env: &Env, a: usize) -> Result<(), Reason> {
    let code = &env.p.masks;
    let lo = code.entry[a] as usize;
    let hi = code.entry[a + 1] as usize;
    let s = &env.s;
    let lp = env.p.loadport as usize;
    let acting = env.p.actions[a].robot;
    for ins in &code.code[lo..hi] {
        let ok = match ins.op {
            Op::RobotIdle { robot } => s.robots[robot as usize].remaining == 0.0,
            Op::PairRule { robot, command } => {
                let r = &s.robots[robot as usize];
                let held = r.arms[0].full() as u32 + r.arms[1].full() as u32;
                let want = match command {
                    1 => Some(Command::Pick),
                    2 => Some(Command::Place),
                    _ => None,
                };
                held != 1 || (want.is_some() && want == r.last_pick_place)
            }
            Op::ModuleIdle { module } => s.modules[module as usize].remaining == 0.0,
            Op::Unreserved { module } => {
                let by = s.modules[module as usize].reserved_by;
                by == NONE || by == acting
            }
            Op::ArmEmpty { robot, arm } => !s.robots[robot as usize].arms[(arm - 1) as usize].full(),
            Op::ArmHolding { robot, arm } => s.robots[robot as usize].arms[(arm - 1) as usize].full(),
            Op::ReadyToPick { module } => {
                let m = module as usize;
                if m == lp {
                    s.before > 0
                } else {
                    let ms = &s.modules[m];
                    ms.slot.full() && ms.remaining == 0.0
                }
            }
            Op::ReadyToPlace { module } => {
                let m = module as usize;
                if m == lp {
                    s.before + s.after < env.p.wafers
                } else {
                    let ms = &s.modules[m];
                    !ms.slot.full() && ms.remaining == 0.0
                }
            }
            Op::NextStepIn { robot, arm, steps } => {
                let w = s.robots[robot as usize].arms[(arm - 1) as usize].step + 1;
                w < 64 && steps >> w & 1 == 1
            }
            Op::NotDeadlock { guard } => !deadlock_matches(env, guard as usize),
            Op::Reject { .. } => false,
        };
        if !ok {
            return Err(ins.op.reason());
        }
    }
    Ok(())
}

fn deadlock_matches(env: &Env, g: usize) -> bool {
    let guard = &env.p.masks.guards[g];
    let s = &env.s;
    let lp = env.p.loadport as usize;
    let full = guard.full.iter().all(|&m| {
        let m = m as usize;
        if m == lp {
            s.before > 0
        } else {
            s.modules[m].slot.full()
        }
    });
    if !full {
        return false;
    }
    if !guard.holding.iter().all(|&(r, a)| s.robots[r as usize].arms[(a - 1) as usize].full()) {
        return false;
    }
    match guard.steps {
        None => true,
        Some(bits) => {
            let m = guard.module as usize;
            let w = if m == lp { 1 } else { s.modules[m].slot.step };
            w < 64 && bits >> w & 1 == 1
        }
    }
}
