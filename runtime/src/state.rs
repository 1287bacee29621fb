//! The simulator state: what changes while an episode runs, as plain data.
//! The mask VM ([`crate::vm`]), the observation writer ([`crate::obs`]) and
//! the baselines read it; only the environment ([`crate::Env`]) writes it.

use ctool_program::{Command, ModuleId, Program, RobotId};
use serde::{Deserialize, Serialize};

/// A wafer on an arm or in a module: its ID (0 = none) and recipe step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Slot {
    /// Wafer ID (1-based, as the reference numbers them); 0 when empty.
    pub wafer: u32,
    /// The wafer's step (waypoint); 0 when empty.
    pub step: u32,
    /// Scrapped: it waited past a `residency ... scrap` limit; it still
    /// follows the recipe out of the tool but does not count.
    #[serde(default)]
    pub scrapped: bool,
}

impl Slot {
    /// True when a wafer is here.
    pub fn full(&self) -> bool {
        self.wafer != 0
    }
}

/// State of one module.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ModuleState {
    /// The wafer it holds.
    pub slot: Slot,
    /// Remaining process or pump time, s.
    pub remaining: f64,
    /// Time spent ready to pick, s.
    pub pending: f64,
    /// The robot whose pick or place in flight targets it (never the load port).
    pub reserved_by: Option<RobotId>,
    /// Seconds spent processing or pumping since reset.
    pub busy_time: f64,
    /// The wafer here has passed the module's residency limit (counted once).
    #[serde(default)]
    pub violated: bool,
    /// Wafers picked from it since its last cleaning (`clean`).
    #[serde(default)]
    pub since_clean: u32,
}

/// The robot's running action.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Running {
    /// Command (never no-op).
    pub command: Command,
    /// Arm (1-based; 0 for move).
    pub arm: u32,
    /// Target module.
    pub target: ModuleId,
    /// With wafer types, a pick from the load port reserves its wafer when
    /// issued (its ID; 0 otherwise): picks in flight at once then take the
    /// wafers, and so the types, in the order they were issued.
    #[serde(default)]
    pub wafer: u32,
}

/// State of one robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotState {
    /// Remaining busy time, s.
    pub remaining: f64,
    /// Position, mm (integer-truncated while travelling).
    pub pos: [f64; 3],
    /// The running action.
    pub action: Option<Running>,
    /// Wafers on arm 1 and arm 2.
    pub arms: [Slot; 2],
    /// Chose an action this round.
    pub selected: bool,
    /// Idle-move flag: a move was issued and no pick/place since.
    pub idle_flag: bool,
    /// Target of the last move.
    pub last_move: Option<ModuleId>,
    /// Command of the last completed pick or place.
    pub last_pick_place: Option<Command>,
    /// Seconds spent busy (travelling or handling) since reset.
    pub busy_time: f64,
}

impl RobotState {
    /// A robot at its start position, empty and idle.
    pub fn at(pos: [f64; 3]) -> Self {
        RobotState {
            remaining: 0.0,
            pos,
            action: None,
            arms: [Slot::default(); 2],
            selected: false,
            idle_flag: false,
            last_move: None,
            last_pick_place: None,
            busy_time: 0.0,
        }
    }
}

/// The full simulator state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Simulated time, s (accumulated by repeated addition, as the reference).
    pub time: f64,
    /// The robot whose turn it is.
    pub current: RobotId,
    /// Modules in declaration order.
    pub modules: Vec<ModuleState>,
    /// Unprocessed wafers left in the load port.
    pub before: u32,
    /// Finished wafers returned to the load port (the done count).
    pub after: u32,
    /// Robots in decision order.
    pub robots: Vec<RobotState>,
    /// Cumulative moving distance, mm (sum of truncated per-frame distances).
    pub moving_dist: u64,
    /// Sub-steps since reset.
    pub substeps: u64,
    /// Simulated time of the last pick or place that completed (a wafer
    /// changed hands), s; 0 before the first.
    #[serde(default)]
    pub last_handover: f64,
    /// When the load port handed out its last unprocessed wafer, s.
    #[serde(default)]
    pub supply_exhausted_at: Option<f64>,
    /// Finished wafers that waited past a residency limit since reset.
    #[serde(default)]
    pub residency_violations: u32,
    /// Scrapped wafers returned to the load port (not in `after`).
    #[serde(default)]
    pub scrapped: u32,
    /// With wafer types: finished wafers of each type (they sum to `after`);
    /// empty without types.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub done_by_type: Vec<u32>,
}

impl State {
    /// The state of `p` at reset, before any initial fill.
    pub fn initial(p: &Program) -> State {
        State {
            time: 0.0,
            current: RobotId(0),
            modules: vec![ModuleState::default(); p.modules.len()],
            before: p.wafers,
            after: 0,
            robots: p.robots.iter().map(|r| RobotState::at(r.position)).collect(),
            moving_dist: 0,
            substeps: 0,
            last_handover: 0.0,
            supply_exhausted_at: (p.wafers == 0).then_some(0.0),
            residency_violations: 0,
            scrapped: 0,
            done_by_type: vec![0; p.types.len()],
        }
    }

    /// The module `m`.
    pub fn module(&self, m: ModuleId) -> &ModuleState {
        &self.modules[m.index()]
    }

    /// The robot `r`.
    pub fn robot(&self, r: RobotId) -> &RobotState {
        &self.robots[r.index()]
    }

    /// `m` has a wafer to hand out: a finished wafer, or at the load port an
    /// unprocessed one (semantics §4.1 `ready_to_pick`).
    ///
    /// The load port is never reserved, so several robots may be picking
    /// from it at once: it is ready while it has more unprocessed wafers
    /// than picks in flight towards it. (The reference tests `before > 0`;
    /// its tools give the load port's picks to one robot, which cannot
    /// decide while its own pick is in flight, so the two agree there.)
    pub fn ready_to_pick(&self, p: &Program, m: ModuleId) -> bool {
        if m == p.loadport {
            return self.before > self.loadport_picks_in_flight(p);
        }
        let ms = self.module(m);
        ms.slot.full() && ms.remaining == 0.0
    }

    /// Picks from the load port issued and not yet completed.
    pub fn loadport_picks_in_flight(&self, p: &Program) -> u32 {
        let picking = |r: &RobotState| r.action.is_some_and(|a| a.command == Command::Pick && a.target == p.loadport);
        self.robots.iter().filter(|r| picking(r)).count() as u32
    }

    /// `m` can take a wafer: empty and idle, or at the load port a free slot
    /// (semantics §4.1 `ready_to_place`).
    pub fn ready_to_place(&self, p: &Program, m: ModuleId) -> bool {
        if m == p.loadport {
            return self.before + self.after + self.scrapped < p.wafers;
        }
        let ms = self.module(m);
        !ms.slot.full() && ms.remaining == 0.0
    }

    /// `m` holds a wafer (at the load port: an unprocessed one is left), the
    /// reference's `full` test of deadlock patterns.
    pub fn holds(&self, p: &Program, m: ModuleId) -> bool {
        if m == p.loadport {
            self.before > 0
        } else {
            self.module(m).slot.full()
        }
    }

    /// The step of the wafer a pick from `m` takes (the load port hands out
    /// step-1 wafers).
    pub fn pick_step(&self, p: &Program, m: ModuleId) -> u32 {
        if m == p.loadport && p.mix.is_empty() {
            1
        } else if m == p.loadport {
            // Picks in flight take the wafers before it.
            let id = p.wafers - self.before + 1 + self.loadport_picks_in_flight(p);
            p.first_step(p.wafer_type(id))
        } else {
            self.module(m).slot.step
        }
    }

    /// Wafers in modules and on arms.
    pub fn in_tool(&self, p: &Program) -> u32 {
        let lp = p.loadport.index();
        let in_modules = self.modules.iter().enumerate().filter(|(m, ms)| *m != lp && ms.slot.full()).count();
        let on_arms: usize = self.robots.iter().map(|r| r.arms.iter().filter(|a| a.full()).count()).sum();
        (in_modules + on_arms) as u32
    }
}
