//! The compiled program: everything the runtime and the trainer need, in one
//! self-contained, serialisable, versioned value. They consume it and never
//! re-derive anything from the `.ctool` source.

use crate::bound::ThroughputBound;
use crate::bytecode::MaskCode;
use crate::ids::{ActionId, ModuleId, RobotId};
use crate::model::{Clean, Command, ModuleKind, Options, Residency, RewardWeights, RunParams, StartState};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// Version of the program format; bumped on every incompatible change.
/// Version 2 added the supervisor table (`deadlock auto`), version 3
/// residency limits and cleaning, version 4 wafer types; a program that
/// uses none of them is written as version 1, byte for byte as before, so
/// that older readers and every recorded program hash stay valid.
pub const FORMAT_VERSION: u32 = 4;

/// The oldest format version this crate reads.
pub const OLDEST_FORMAT_VERSION: u32 = 1;

/// A compiled tool.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Program {
    /// [`FORMAT_VERSION`] when the program has a supervisor table, else 1
    /// (see [`Program::required_version`]).
    pub format_version: u32,
    /// SHA-256 (hex) of the program serialised with this field empty.
    pub hash: String,
    /// Tool name.
    pub tool: String,
    /// Time of every pick and every place, s.
    pub handling: f64,
    /// Process-time variation v: factors drawn from U[1 - v, 1 + v].
    pub variation: f64,
    /// Initial fill.
    pub start: StartState,
    /// Wafers in the load port at reset.
    pub wafers: u32,
    /// Modules in declaration order (their index is the module ID - 1).
    pub modules: Vec<ProgModule>,
    /// The load port.
    pub loadport: ModuleId,
    /// Robots in decision order.
    pub robots: Vec<ProgRobot>,
    /// Recipe: step k (1-based) is `recipe[k - 1]`, a list of modules.
    /// With wafer types, their recipes one after the other.
    pub recipe: Vec<Vec<ModuleId>>,
    /// Wafer types (format version 4; absent for one unnamed recipe).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub types: Vec<ProgType>,
    /// The load port's supply cycle: wafer `i` (1-based) is of type
    /// `mix[(i - 1) % mix.len()]` (absent without types).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mix: Vec<u32>,
    /// The action table in the reference order.
    pub actions: Vec<ProgAction>,
    /// Observation layout.
    pub observation: ObsLayout,
    /// Progress-potential constants (semantics §7.1).
    pub progress: Progress,
    /// Reward weights.
    pub reward: RewardWeights,
    /// Default run parameters.
    pub run: RunParams,
    /// Reference switches.
    pub options: Options,
    /// Deadlock patterns as declared (the bytecode refers to them by index).
    pub deadlocks: Vec<ProgDeadlock>,
    /// Mask programs.
    pub masks: MaskCode,
    /// The throughput bound (left out of the content hash: derived data).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bound: Option<ThroughputBound>,
}

/// A wafer type: a named recipe, steps `first..=last` of [`Program::recipe`].
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ProgType {
    /// Name.
    pub name: String,
    /// First step (the load port), 1-based.
    pub first: u32,
    /// Last step (the load port again).
    pub last: u32,
}

/// A module.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProgModule {
    /// Name.
    pub name: String,
    /// Kind.
    pub kind: ModuleKind,
    /// Position, mm.
    pub position: [f64; 3],
    /// Nominal process time, s.
    pub process_time: f64,
    /// Recipe steps it serves, ascending.
    pub steps: Vec<u32>,
    /// The same as a bitset (bit k = step k).
    pub step_bits: u64,
    /// `residency`: how long a finished wafer may wait to be picked
    /// (format version 3; absent, and the program unchanged, without it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub residency: Option<Residency>,
    /// `clean every N wafers for T` (format version 3; absent without it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clean: Option<Clean>,
}

/// A robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProgRobot {
    /// Name.
    pub name: String,
    /// Arm count (1 or 2).
    pub arms: u32,
    /// Speed, mm/s.
    pub speed: f64,
    /// Start position, mm.
    pub position: [f64; 3],
    /// First action.
    pub first_action: ActionId,
    /// Number of actions (contiguous from `first_action`).
    pub action_count: u32,
}

/// One entry of the action table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProgAction {
    /// Action ID (its index).
    pub id: ActionId,
    /// The robot that takes it.
    pub robot: RobotId,
    /// Command.
    pub command: Command,
    /// Arm (1-based); 0 for no-op and move.
    pub arm: u32,
    /// Target module; `None` for no-op.
    pub target: Option<ModuleId>,
    /// 1-based source line of the pattern that produced it.
    pub line: u32,
    /// 1-based source column.
    pub column: u32,
}

/// A deadlock pattern as declared.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProgDeadlock {
    /// Label, if any.
    pub label: Option<String>,
    /// Arms `(robot, arm)` that must hold a wafer.
    pub holding: Vec<(RobotId, u32)>,
    /// Modules that must be full.
    pub full: Vec<ModuleId>,
    /// Steps of the picked wafer.
    pub steps: Vec<u32>,
    /// Robots it applies to.
    pub robots: Vec<RobotId>,
    /// 1-based source line.
    pub line: u32,
    /// Modules that must be empty (`empty`, format version 2).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub empty: Vec<ModuleId>,
    /// Steps of the wafers on the `holding` arms (`carrying`, format version 2).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub carrying: Vec<u32>,
}

/// Names of the 8 values of a module row (semantics §6.1).
pub const UNIT_FIELDS: [&str; 8] =
    ["remaining", "waypoint", "ready_to_pick", "ready_to_place", "wafer_id", "x", "y", "z"];

/// Names of the 20 values of a robot row (semantics §6.2).
pub const ROBOT_FIELDS: [&str; 20] = [
    "selected",
    "remaining",
    "cmd_no_op",
    "cmd_pick",
    "cmd_place",
    "cmd_move",
    "target_x",
    "target_y",
    "target_z",
    "x",
    "y",
    "z",
    "arm1_ready_to_pick",
    "arm2_ready_to_pick",
    "arm1_ready_to_place",
    "arm2_ready_to_place",
    "arm1_waypoint",
    "arm2_waypoint",
    "arm1_wafer_id",
    "arm2_wafer_id",
];

/// The reference observation layout (semantics §6, §11.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObsLayout {
    /// Values per module row (8).
    pub unit_width: u32,
    /// Values per robot row (20).
    pub robot_width: u32,
    /// Module rows including padding.
    pub unit_rows: u32,
    /// Robot rows including padding.
    pub robot_rows: u32,
    /// Offset of the first robot row.
    pub robot_offset: u32,
    /// Offset of the global time value.
    pub time_offset: u32,
    /// Total length.
    pub len: u32,
    /// round(1 / max process time of process modules, 4).
    pub time_scale: f64,
    /// round(1 / number of steps, 4).
    pub waypoint_scale: f64,
    /// round(1 / max module coordinate, 4).
    pub position_scale: f64,
    /// Wafer-ID scale (0.001).
    pub wafer_id_scale: f64,
    /// Factor of the time value (0.1: the reference's round(t / 10, 2)).
    pub time_value_scale: f64,
    /// With residency limits: offset of one value per module row after the
    /// time value, the time left before the module's limit as a fraction of
    /// it (absent, and the layout the reference's, without limits).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub residency_offset: Option<u32>,
    /// With cleaning: offset of one value per module row after the
    /// residency block, the share of its cleaning interval a module has
    /// used (wafers picked since its last cleaning / N; 0 without `clean`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clean_offset: Option<u32>,
    /// With wafer types: offset of one value per module row and two per
    /// robot row (its arms), the wafer's type as (type + 1) / types, 0 when
    /// empty (absent without types).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub type_offset: Option<u32>,
}

impl ObsLayout {
    /// Offset of value `field` (0..8) of module row `m`.
    pub fn unit(&self, m: usize, field: usize) -> usize {
        m * self.unit_width as usize + field
    }
    /// Offset of value `field` (0..20) of robot row `r`.
    pub fn robot(&self, r: usize, field: usize) -> usize {
        self.robot_offset as usize + r * self.robot_width as usize + field
    }
    /// The name of the value at `offset`, e.g. `unit[Chamber1.1].waypoint`.
    pub fn field_name(&self, offset: usize, p: &Program) -> String {
        let uw = self.unit_width as usize;
        let rw = self.robot_width as usize;
        if offset < self.robot_offset as usize {
            let (row, f) = (offset / uw, offset % uw);
            let name = p.modules.get(row).map_or(format!("pad{row}"), |m| m.name.clone());
            format!("unit[{name}].{}", UNIT_FIELDS[f])
        } else if offset < self.time_offset as usize {
            let o = offset - self.robot_offset as usize;
            let (row, f) = (o / rw, o % rw);
            let name = p.robots.get(row).map_or(format!("pad{row}"), |r| r.name.clone());
            format!("robot[{name}].{}", ROBOT_FIELDS[f])
        } else if let Some(i) = self.type_offset.and_then(|r| offset.checked_sub(r as usize)) {
            let units = self.unit_rows as usize;
            if i < units {
                let name = p.modules.get(i).map_or(format!("pad{i}"), |m| m.name.clone());
                format!("unit[{name}].wafer_type")
            } else {
                let (row, arm) = ((i - units) / 2, (i - units) % 2 + 1);
                let name = p.robots.get(row).map_or(format!("pad{row}"), |r| r.name.clone());
                format!("robot[{name}].arm{arm}_wafer_type")
            }
        } else if let Some(row) = self.clean_offset.and_then(|r| offset.checked_sub(r as usize)) {
            let name = p.modules.get(row).map_or(format!("pad{row}"), |m| m.name.clone());
            format!("unit[{name}].clean_used")
        } else if let Some(row) = self.residency_offset.and_then(|r| offset.checked_sub(r as usize)) {
            let name = p.modules.get(row).map_or(format!("pad{row}"), |m| m.name.clone());
            format!("unit[{name}].residency_left")
        } else {
            "time".to_string()
        }
    }
}

/// Progress-potential constants (semantics §7.1), all in seconds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// p_k, k = 1..K (index k - 1): process time of the last module of step k.
    pub p: Vec<f64>,
    /// d_k, k = 1..K (d_1 = 0): travel time between the first modules of
    /// steps k - 1 and k, rounded to 5 decimals.
    pub d: Vec<f64>,
    /// AP_k, k = 0..K (running sums of p).
    pub ap: Vec<f64>,
    /// AM_k, k = 1..K (index k - 1; running sums of d).
    pub am: Vec<f64>,
    /// Value of a finished wafer: AP_K + AM_K.
    pub done_value: f64,
}

impl Program {
    /// Computes the content hash (SHA-256 of the JSON with an empty `hash`
    /// and no `bound`).
    pub fn content_hash(&self) -> String {
        let mut copy = self.clone();
        copy.hash = String::new();
        copy.bound = None;
        let bytes = serde_json::to_vec(&copy).expect("programs serialise");
        let digest = Sha256::digest(&bytes);
        digest.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Serialises to pretty JSON (byte-identical for identical programs).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("programs serialise")
    }

    /// Reads a program, refusing other format versions and wrong hashes.
    pub fn from_json(text: &str) -> Result<Program, ProgramError> {
        let v: serde_json::Value = serde_json::from_str(text).map_err(|e| ProgramError::Json(e.to_string()))?;
        let version = v.get("format_version").and_then(|x| x.as_u64()).unwrap_or(0);
        if !(OLDEST_FORMAT_VERSION as u64..=FORMAT_VERSION as u64).contains(&version) {
            return Err(ProgramError::Version(version));
        }
        let p: Program = serde_json::from_value(v).map_err(|e| ProgramError::Json(e.to_string()))?;
        let h = p.content_hash();
        if h != p.hash {
            return Err(ProgramError::Hash { stored: p.hash.clone(), computed: h });
        }
        Ok(p)
    }

    /// The lowest format version that can hold this program: 4 with wafer
    /// types, 3 with a
    /// residency limit or cleaning (a reader of version 2 would ignore
    /// them), 2 with a
    /// supervisor table or a pattern with `empty` or `carrying`, else 1.
    pub fn required_version(&self) -> u32 {
        let v2_pattern = self.deadlocks.iter().any(|d| !d.empty.is_empty() || !d.carrying.is_empty());
        if !self.types.is_empty() {
            4
        } else if self.modules.iter().any(|m| m.residency.is_some() || m.clean.is_some()) {
            3
        } else if self.masks.supervisor.is_some() || v2_pattern {
            2
        } else {
            1
        }
    }

    /// Number of wafer types (1 for one unnamed recipe).
    pub fn type_count(&self) -> usize {
        self.types.len().max(1)
    }

    /// The type of wafer `id` (1-based; 0 without types).
    pub fn wafer_type(&self, id: u32) -> usize {
        if self.mix.is_empty() {
            0
        } else {
            self.mix[(id.max(1) as usize - 1) % self.mix.len()] as usize
        }
    }

    /// The step a wafer of type `t` is created at (1 without types).
    pub fn first_step(&self, t: usize) -> u32 {
        self.types.get(t).map_or(1, |x| x.first)
    }

    /// The type a wafer at step `k` is of (0 without types).
    pub fn step_type(&self, k: u32) -> usize {
        self.types.iter().position(|x| (x.first..=x.last).contains(&k)).unwrap_or(0)
    }

    /// True when step `k` is the last step of a recipe: a wafer placed
    /// there is finished.
    pub fn is_last_step(&self, k: u32) -> bool {
        if self.types.is_empty() {
            k as usize == self.recipe.len()
        } else {
            self.types.iter().any(|x| x.last == k)
        }
    }

    /// True when step `k` is the first step of a recipe (the supply).
    pub fn is_first_step(&self, k: u32) -> bool {
        if self.types.is_empty() {
            k == 1
        } else {
            self.types.iter().any(|x| x.first == k)
        }
    }

    /// Indices of the actions of robot `r` (contiguous).
    pub fn robot_actions(&self, r: RobotId) -> std::ops::Range<usize> {
        let rb = &self.robots[r.index()];
        let first = rb.first_action.index();
        first..first + rb.action_count as usize
    }

    /// The action `a`.
    pub fn action(&self, a: ActionId) -> &ProgAction {
        &self.actions[a.index()]
    }

    /// The module `m`.
    pub fn module(&self, m: ModuleId) -> &ProgModule {
        &self.modules[m.index()]
    }

    /// The robot `r`.
    pub fn robot(&self, r: RobotId) -> &ProgRobot {
        &self.robots[r.index()]
    }

    /// Every robot id, in decision order.
    pub fn robot_ids(&self) -> impl Iterator<Item = RobotId> + '_ {
        (0..self.robots.len()).map(RobotId::from_index)
    }

    /// Every module id, in declaration order.
    pub fn module_ids(&self) -> impl Iterator<Item = ModuleId> + '_ {
        (0..self.modules.len()).map(ModuleId::from_index)
    }
}

/// Why a program file cannot be used.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ProgramError {
    /// Not valid JSON for a program.
    #[error("not a ctool program: {0}")]
    Json(String),
    /// Written by another format version.
    #[error(
        "program format version {0} is not supported (this ctool reads versions {OLDEST_FORMAT_VERSION} to {FORMAT_VERSION}); recompile the spec"
    )]
    Version(u64),
    /// The content does not match its hash (edited or corrupted).
    #[error("program content does not match its hash (stored {stored}, computed {computed}); recompile the spec")]
    Hash {
        /// Hash in the file.
        stored: String,
        /// Hash of the content.
        computed: String,
    },
}
