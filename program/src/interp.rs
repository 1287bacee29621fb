//! The one interpreter of the mask bytecode (docs/bytecode.md). The
//! runtime's mask VM runs it on the simulator state, the compiler's deadlock
//! model on the abstract state; each says, through [`GuardState`], what the
//! guards read, and the rules of every guard are written here once.

use crate::bytecode::{DeadlockGuard, Instr, Op, Reason};
use crate::ids::{ModuleId, RobotId};
use crate::program::Program;

/// What the guards read from a state.
pub trait GuardState {
    /// The robot has no action running.
    fn robot_idle(&self, r: RobotId) -> bool;
    /// Wafers the robot holds.
    fn held(&self, r: RobotId) -> u32;
    /// The command of its last pick or place: 0 none, 1 pick, 2 place.
    fn last_pick_place(&self, r: RobotId) -> u8;
    /// The module is not processing or pumping.
    fn module_idle(&self, m: ModuleId) -> bool;
    /// No robot other than `acting` has a transfer in flight to `m`.
    fn unreserved(&self, m: ModuleId, acting: RobotId) -> bool;
    /// The arm (1-based) holds a wafer.
    fn arm_full(&self, r: RobotId, arm: u32) -> bool;
    /// The step of the wafer on the arm (0 when empty).
    fn arm_step(&self, r: RobotId, arm: u32) -> u32;
    /// `m` has a wafer to hand out (load port: an unprocessed one).
    fn ready_to_pick(&self, m: ModuleId) -> bool;
    /// `m` can take a wafer (load port: a free slot).
    fn ready_to_place(&self, m: ModuleId) -> bool;
    /// `m` holds a wafer: the `full` test of deadlock patterns.
    fn holds(&self, m: ModuleId) -> bool;
    /// `m` holds no wafer: the `empty` test (the load port never is).
    fn is_empty(&self, m: ModuleId) -> bool;
    /// The step of the wafer a pick from `m` takes.
    fn pick_step(&self, m: ModuleId) -> u32;
    /// The supervisor table forbids action `a` here.
    fn supervisor_forbids(&self, p: &Program, a: usize) -> bool;
    /// Deadlock pattern `pattern` is switched off (the analysis's models
    /// without a pattern); never in the simulator.
    fn pattern_off(&self, _pattern: u32) -> bool {
        false
    }
    /// A `reject deadlock` from source location `src` is waived (its
    /// pattern is switched off); never in the simulator.
    fn reject_waived(&self, _src: u32) -> bool {
        false
    }
}

/// True when guard `ins` of action `a` passes in `s`.
#[inline(always)]
pub fn guard<S: GuardState>(p: &Program, s: &S, a: usize, ins: &Instr) -> bool {
    match ins.op {
        Op::RobotIdle { robot } => s.robot_idle(robot),
        Op::PairRule { robot, command } => s.held(robot) != 1 || (command != 0 && s.last_pick_place(robot) == command),
        Op::ModuleIdle { module } => s.module_idle(module),
        Op::Unreserved { module } => s.unreserved(module, p.actions[a].robot),
        Op::ArmEmpty { robot, arm } => !s.arm_full(robot, arm),
        Op::ArmHolding { robot, arm } => s.arm_full(robot, arm),
        Op::ReadyToPick { module } => s.ready_to_pick(module),
        Op::ReadyToPlace { module } => s.ready_to_place(module),
        Op::NextStepIn { robot, arm, steps } => {
            let w = s.arm_step(robot, arm) + 1;
            w < 64 && steps >> w & 1 == 1
        }
        Op::NotDeadlock { guard } => {
            let g = &p.masks.guards[guard as usize];
            s.pattern_off(g.pattern) || !deadlock_matches(g, s)
        }
        Op::Supervised => !s.supervisor_forbids(p, a),
        Op::Reject { reason } => reason == Reason::Deadlock && s.reject_waived(ins.src),
    }
}

/// Runs the program of action `a`; `Err` names the first failing guard.
#[inline]
pub fn eval<S: GuardState>(p: &Program, s: &S, a: usize) -> Result<(), Reason> {
    for ins in p.masks.program(a) {
        if !guard(p, s, a, ins) {
            return Err(ins.op.reason());
        }
    }
    Ok(())
}

/// The index (in the action's program) of the first guard that fails.
#[inline]
pub fn first_failing<S: GuardState>(p: &Program, s: &S, a: usize) -> Option<usize> {
    p.masks.program(a).iter().position(|ins| !guard(p, s, a, ins))
}

/// True when deadlock guard `g` matches (forbids) in `s`.
#[inline]
pub fn deadlock_matches<S: GuardState>(g: &DeadlockGuard, s: &S) -> bool {
    if !g.full.iter().all(|&m| s.holds(m)) {
        return false;
    }
    if !g.holding.iter().all(|&(r, a)| s.arm_full(r, a)) {
        return false;
    }
    if !g.empty.iter().all(|&m| s.is_empty(m)) {
        return false;
    }
    if let Some(bits) = g.carrying {
        let at = |r: RobotId, a: u32| {
            let w = s.arm_step(r, a);
            w < 64 && bits >> w & 1 == 1
        };
        if !g.holding.iter().all(|&(r, a)| at(r, a)) {
            return false;
        }
    }
    match g.steps {
        None => true,
        Some(bits) => {
            let w = s.pick_step(g.module);
            w < 64 && bits >> w & 1 == 1
        }
    }
}
