//! The mask VM: runs an action's compiled guard program (docs/bytecode.md)
//! against a state. It reads only the program and the state.

use crate::state::State;
use ctool_program::bytecode::{Op, Reason};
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
    match guard.steps {
        None => true,
        Some(bits) => {
            let w = s.pick_step(p, guard.module);
            w < 64 && bits >> w & 1 == 1
        }
    }
}
