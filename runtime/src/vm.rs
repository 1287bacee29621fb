//! The mask VM: runs an action's compiled guard program (docs/bytecode.md)
//! against a state, with the program crate's one interpreter
//! (`ctool_program::interp`, which the compiler's deadlock model runs on
//! the abstract state). It reads only the program and the state.

use crate::state::State;
use ctool_program::bytecode::Reason;
use ctool_program::interp::{self, GuardState};
use ctool_program::supervisor::MAX_KEY;
use ctool_program::{Command, ModuleId, Program, RobotId};

/// Runs the program of action `a`; `Err` names the first failing guard.
/// The turn rules (current robot, already selected) are the caller's business.
#[inline]
pub fn eval(p: &Program, s: &State, a: usize) -> Result<(), Reason> {
    interp::eval(p, &Sim { p, s }, a)
}

/// The simulator state as the bytecode interpreter reads it.
struct Sim<'a> {
    p: &'a Program,
    s: &'a State,
}

impl GuardState for Sim<'_> {
    #[inline]
    fn robot_idle(&self, r: RobotId) -> bool {
        self.s.robot(r).remaining == 0.0
    }
    #[inline]
    fn held(&self, r: RobotId) -> u32 {
        let rs = self.s.robot(r);
        rs.arms[0].full() as u32 + rs.arms[1].full() as u32
    }
    #[inline]
    fn last_pick_place(&self, r: RobotId) -> u8 {
        match self.s.robot(r).last_pick_place {
            Some(Command::Pick) => 1,
            Some(Command::Place) => 2,
            _ => 0,
        }
    }
    #[inline]
    fn module_idle(&self, m: ModuleId) -> bool {
        self.s.module(m).remaining == 0.0
    }
    #[inline]
    fn unreserved(&self, m: ModuleId, acting: RobotId) -> bool {
        self.s.module(m).reserved_by.is_none_or(|by| by == acting)
    }
    #[inline]
    fn arm_full(&self, r: RobotId, arm: u32) -> bool {
        self.s.robot(r).arms[(arm - 1) as usize].full()
    }
    #[inline]
    fn arm_step(&self, r: RobotId, arm: u32) -> u32 {
        self.s.robot(r).arms[(arm - 1) as usize].step
    }
    #[inline]
    fn ready_to_pick(&self, m: ModuleId) -> bool {
        self.s.ready_to_pick(self.p, m)
    }
    #[inline]
    fn ready_to_place(&self, m: ModuleId) -> bool {
        self.s.ready_to_place(self.p, m)
    }
    #[inline]
    fn holds(&self, m: ModuleId) -> bool {
        self.s.holds(self.p, m)
    }
    #[inline]
    fn is_empty(&self, m: ModuleId) -> bool {
        !self.s.module(m).slot.full()
    }
    #[inline]
    fn pick_step(&self, m: ModuleId) -> u32 {
        self.s.pick_step(self.p, m)
    }
    fn supervisor_forbids(&self, p: &Program, a: usize) -> bool {
        match &p.masks.supervisor {
            Some(sup) => {
                let mut buf = [0u8; MAX_KEY];
                let key = committed_key(p, self.s, &mut buf[..sup.key_len as usize]);
                sup.forbids(key, a)
            }
            None => false,
        }
    }
}

/// Writes the committed abstract state of `s` into `key` (docs/bytecode.md,
/// "Supervisor table"): the state once every pick and place in flight has
/// completed. Wafers are read by step; the load port's byte is 0, or with
/// wafer types the position of the next wafer in the supply cycle.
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
                key[arm] = if t != lp {
                    std::mem::take(&mut key[t])
                } else if p.mix.is_empty() {
                    1
                } else {
                    // With types the pick reserved its wafer when issued.
                    step(p.first_step(p.wafer_type(run.wafer)))
                };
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
    if !p.mix.is_empty() {
        let next = p.wafers - s.before + s.loadport_picks_in_flight(p);
        key[lp] = (next as usize % p.mix.len()) as u8;
    }
    key
}
