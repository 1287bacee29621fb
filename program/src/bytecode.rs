//! Mask bytecode: the validity of each action as a short program of guards
//! over the simulator state (docs/bytecode.md).
//!
//! An action's program is a sequence of guards run in order; the first guard
//! that fails makes the action invalid and names the reason (the reference's
//! error code). A program whose guards all pass (an empty one included)
//! accepts the action. The turn rules (current robot, already selected) are
//! not part of the bytecode: the runtime applies them before running it.

use crate::ids::{ModuleId, RobotId};
use crate::supervisor::Supervisor;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// Why a guard rejects an action; the numbers are the reference's error codes
/// (semantics §11.4), plus `Reserved` for ctool's reservations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Reason {
    /// The robot is busy (`busy_transport`, 1).
    BusyTransport,
    /// The module is processing or pumping (`busy_unit`, 2).
    BusyUnit,
    /// The arm already holds a wafer (`occupied_transport`, 4).
    OccupiedTransport,
    /// The module holds a wafer, or the load port has no free slot (`occupied_unit`, 5).
    OccupiedUnit,
    /// The arm holds no wafer (`empty_transport`, 6).
    EmptyTransport,
    /// The module has no finished wafer (`empty_unit`, 7).
    EmptyUnit,
    /// The wafer's next step is not served by the module (`non_sequencial_waypoint`, 8).
    NonSequentialWaypoint,
    /// A deadlock pattern forbids the pick (`deadlock`, 10).
    Deadlock,
    /// The pair rule needs the other command (`pair_action_needed`, 14).
    PairActionNeeded,
    /// Another robot's pick or place in flight targets the module (ctool only).
    Reserved,
}

impl Reason {
    /// The reference's numeric error code (`Reserved`: 100).
    pub fn code(self) -> u8 {
        match self {
            Reason::BusyTransport => 1,
            Reason::BusyUnit => 2,
            Reason::OccupiedTransport => 4,
            Reason::OccupiedUnit => 5,
            Reason::EmptyTransport => 6,
            Reason::EmptyUnit => 7,
            Reason::NonSequentialWaypoint => 8,
            Reason::Deadlock => 10,
            Reason::PairActionNeeded => 14,
            Reason::Reserved => 100,
        }
    }
    /// The reference's name for the code.
    pub fn name(self) -> &'static str {
        match self {
            Reason::BusyTransport => "busy_transport",
            Reason::BusyUnit => "busy_unit",
            Reason::OccupiedTransport => "occupied_transport",
            Reason::OccupiedUnit => "occupied_unit",
            Reason::EmptyTransport => "empty_transport",
            Reason::EmptyUnit => "empty_unit",
            Reason::NonSequentialWaypoint => "non_sequencial_waypoint",
            Reason::Deadlock => "deadlock",
            Reason::PairActionNeeded => "pair_action_needed",
            Reason::Reserved => "reserved",
        }
    }
}

/// One guard. Robot, module and arm operands are indices into the program's
/// tables (arms 1-based).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum Op {
    /// The robot has no action running (remaining time 0). Fails `BusyTransport`.
    RobotIdle {
        /// Robot.
        robot: RobotId,
    },
    /// Pair mode: a robot that holds exactly one wafer must do the other
    /// command of its last completed pick/place. Fails `PairActionNeeded`.
    PairRule {
        /// Robot.
        robot: RobotId,
        /// 0 = move, 1 = pick, 2 = place (the action's own command).
        command: u8,
    },
    /// The module is not processing or pumping. Fails `BusyUnit`.
    ModuleIdle {
        /// Module.
        module: ModuleId,
    },
    /// No other robot has a pick or place in flight at the module. Fails `Reserved`.
    Unreserved {
        /// Module.
        module: ModuleId,
    },
    /// The arm holds no wafer. Fails `OccupiedTransport`.
    ArmEmpty {
        /// Robot.
        robot: RobotId,
        /// Arm (1-based).
        arm: u32,
    },
    /// The arm holds a wafer. Fails `EmptyTransport`.
    ArmHolding {
        /// Robot.
        robot: RobotId,
        /// Arm (1-based).
        arm: u32,
    },
    /// The module has a finished wafer (load port: an unprocessed one). Fails `EmptyUnit`.
    ReadyToPick {
        /// Module.
        module: ModuleId,
    },
    /// The module is empty and idle (load port: a free slot). Fails `OccupiedUnit`.
    ReadyToPlace {
        /// Module.
        module: ModuleId,
    },
    /// The step after the arm's wafer's step is in `steps` (bit k = step k).
    /// Fails `NonSequentialWaypoint`.
    NextStepIn {
        /// Robot.
        robot: RobotId,
        /// Arm (1-based).
        arm: u32,
        /// Bitset of steps.
        steps: u64,
    },
    /// Deadlock guard `guard` of the program's table does not match. Fails `Deadlock`.
    NotDeadlock {
        /// Index into [`MaskCode::guards`].
        guard: u32,
    },
    /// The synthesised supervisor ([`MaskCode::supervisor`]) does not forbid
    /// the action in the committed state. Fails `Deadlock`.
    Supervised,
    /// Always fails (a rule that can never pass, found at compile time).
    Reject {
        /// The reason it fails.
        reason: Reason,
    },
}

impl Op {
    /// The reason this guard gives when it fails.
    pub fn reason(&self) -> Reason {
        match self {
            Op::RobotIdle { .. } => Reason::BusyTransport,
            Op::PairRule { .. } => Reason::PairActionNeeded,
            Op::ModuleIdle { .. } => Reason::BusyUnit,
            Op::Unreserved { .. } => Reason::Reserved,
            Op::ArmEmpty { .. } => Reason::OccupiedTransport,
            Op::ArmHolding { .. } => Reason::EmptyTransport,
            Op::ReadyToPick { .. } => Reason::EmptyUnit,
            Op::ReadyToPlace { .. } => Reason::OccupiedUnit,
            Op::NextStepIn { .. } => Reason::NonSequentialWaypoint,
            Op::NotDeadlock { .. } | Op::Supervised => Reason::Deadlock,
            Op::Reject { reason } => *reason,
        }
    }
    /// The mnemonic used in disassembly.
    pub fn mnemonic(&self) -> &'static str {
        match self {
            Op::RobotIdle { .. } => "robot_idle",
            Op::PairRule { .. } => "pair_rule",
            Op::ModuleIdle { .. } => "module_idle",
            Op::Unreserved { .. } => "unreserved",
            Op::ArmEmpty { .. } => "arm_empty",
            Op::ArmHolding { .. } => "arm_holding",
            Op::ReadyToPick { .. } => "ready_pick",
            Op::ReadyToPlace { .. } => "ready_place",
            Op::NextStepIn { .. } => "next_step_in",
            Op::NotDeadlock { .. } => "not_deadlock",
            Op::Supervised => "supervised",
            Op::Reject { .. } => "reject",
        }
    }
}

/// A lowered deadlock test for one pick action: it matches when every module
/// of `full` holds a wafer, every arm of `holding` holds a wafer, and (when
/// `steps` is given) the step of the wafer in `module` is in `steps`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DeadlockGuard {
    /// The deadlock pattern it was lowered from (index in declaration order).
    pub pattern: u32,
    /// Modules that must be full, ascending.
    pub full: Vec<ModuleId>,
    /// The same set as a bitset over modules (64 modules per word).
    pub full_bits: Vec<u64>,
    /// Arms `(robot, arm)` that must hold a wafer; the picking arm's number is
    /// already left out (semantics §5.1).
    pub holding: Vec<(RobotId, u32)>,
    /// Bitset of steps the picked wafer must be at; `None` when that holds
    /// for every wafer the module can hand out.
    pub steps: Option<u64>,
    /// The module picked from (whose wafer's step is tested).
    pub module: ModuleId,
    /// Modules that must be empty, ascending (`empty`; the load port never is).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub empty: Vec<ModuleId>,
    /// Bitset of the steps the wafers on the `holding` arms must be at
    /// (`carrying`); `None`: any step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub carrying: Option<u64>,
}

/// Where an instruction came from in the `.ctool` source.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SrcRef {
    /// Byte range.
    pub span: (usize, usize),
    /// 1-based line.
    pub line: u32,
    /// 1-based column.
    pub column: u32,
    /// What it is: `pick clause`, `deadlock "label"`, `robot VTM`, `recipe`.
    pub what: String,
}

/// One instruction with its source location.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Instr {
    /// The guard.
    #[serde(flatten)]
    pub op: Op,
    /// Index into [`MaskCode::sources`].
    pub src: u32,
}

/// The mask programs of every action.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MaskCode {
    /// All instructions; action `a` runs `code[entry[a]..entry[a + 1]]`.
    pub code: Vec<Instr>,
    /// Start offsets, one per action plus the end.
    pub entry: Vec<u32>,
    /// Deadlock guards referenced by `NotDeadlock`.
    pub guards: Vec<DeadlockGuard>,
    /// Source locations referenced by instructions.
    pub sources: Vec<SrcRef>,
    /// The supervisor table that `Supervised` reads (format version 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub supervisor: Option<Supervisor>,
}

impl MaskCode {
    /// The program of action `a`.
    pub fn program(&self, a: usize) -> &[Instr] {
        &self.code[self.entry[a] as usize..self.entry[a + 1] as usize]
    }
}

/// Names used by the disassembler.
pub struct Names<'a> {
    /// Module names.
    pub modules: &'a [String],
    /// Robot names.
    pub robots: &'a [String],
}

fn steps_text(bits: u64) -> String {
    let v: Vec<String> = (0..64).filter(|k| bits >> k & 1 == 1).map(|k| k.to_string()).collect();
    format!("{{{}}}", v.join(", "))
}

/// Operands of an instruction as text.
pub fn operands(op: &Op, code: &MaskCode, n: &Names<'_>) -> String {
    let m = |i: ModuleId| n.modules[i.index()].clone();
    let r = |i: RobotId| n.robots[i.index()].clone();
    match op {
        Op::RobotIdle { robot } => r(*robot),
        Op::PairRule { robot, command } => {
            format!("{} {}", r(*robot), ["move", "pick", "place"].get(*command as usize).unwrap_or(&"?"))
        }
        Op::ModuleIdle { module }
        | Op::Unreserved { module }
        | Op::ReadyToPick { module }
        | Op::ReadyToPlace { module } => m(*module),
        Op::ArmEmpty { robot, arm } | Op::ArmHolding { robot, arm } => format!("{}.{arm}", r(*robot)),
        Op::NextStepIn { robot, arm, steps } => format!("{}.{arm} {}", r(*robot), steps_text(*steps)),
        Op::NotDeadlock { guard } => {
            let g = &code.guards[*guard as usize];
            let full: Vec<String> = g.full.iter().map(|&i| m(i)).collect();
            let holding: Vec<String> = g.holding.iter().map(|&(ro, a)| format!("{}.{a}", r(ro))).collect();
            let steps = g.steps.map_or(String::new(), |b| format!(" step of {} in {}", m(g.module), steps_text(b)));
            format!("#{} full {{{}}} holding {{{}}}{steps}", g.pattern + 1, full.join(", "), holding.join(", "))
        }
        Op::Supervised => match &code.supervisor {
            Some(t) => format!("table of {} states", t.len()),
            None => "no table".to_string(),
        },
        Op::Reject { reason } => reason.name().to_string(),
    }
}

/// Disassembles one action's program, one instruction per line, each with
/// the source location it came from.
pub fn disassemble_action(code: &MaskCode, a: usize, n: &Names<'_>, out: &mut String) {
    let start = code.entry[a] as usize;
    for (i, ins) in code.program(a).iter().enumerate() {
        let src = &code.sources[ins.src as usize];
        let text = format!("{:<12} {}", ins.op.mnemonic(), operands(&ins.op, code, n));
        let _ = writeln!(out, "  {:04}  {:<64} ; {}:{} {}", start + i, text, src.line, src.column, src.what);
    }
    let _ = writeln!(out, "        accept");
}
