//! The resolved tool: every name replaced by an index, every quantity in its
//! canonical unit (seconds, mm, mm/s, fractions), every wildcard expanded.
//! Spans point back into the `.ctool` source for diagnostics.

use ctool_grammar::ast::Span;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// The kind of a module.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum ModuleKind {
    /// The wafer supply and sink (exactly one per tool).
    LoadPort,
    /// Processes after a place and pumps back after a pick.
    Airlock,
    /// A process module (the reference's `unit`).
    Process,
    /// A process module declared with `buffer` (default process time 0 s).
    Buffer,
}

impl ModuleKind {
    /// The `.ctool` keyword.
    pub fn keyword(self) -> &'static str {
        match self {
            ModuleKind::LoadPort => "loadport",
            ModuleKind::Airlock => "airlock",
            ModuleKind::Process => "module",
            ModuleKind::Buffer => "buffer",
        }
    }
    /// The reference JSON type (`loadport`, `airlock` or `unit`).
    pub fn reference_type(self) -> &'static str {
        match self {
            ModuleKind::LoadPort => "loadport",
            ModuleKind::Airlock => "airlock",
            ModuleKind::Process | ModuleKind::Buffer => "unit",
        }
    }
}

/// A module (load port, airlock, process module, buffer).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Module {
    /// Name as declared.
    pub name: String,
    /// Kind.
    pub kind: ModuleKind,
    /// Position in mm.
    pub position: [f64; 3],
    /// Nominal process time in s (0 for the load port).
    pub process_time: f64,
    /// Wafer supply (load port only, when given).
    pub wafers: Option<u32>,
    /// Recipe steps (1-based) that list this module, ascending.
    pub steps: Vec<u32>,
    /// Span of the name in its declaration.
    pub span: Span,
}

/// A transport robot.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Robot {
    /// Name as declared.
    pub name: String,
    /// Number of arms (1 or 2).
    pub arms: u32,
    /// Travel speed in mm/s.
    pub speed: f64,
    /// Start position in mm.
    pub position: [f64; 3],
    /// Span of the name in its declaration.
    pub span: Span,
    /// Its actions: a contiguous range of indices into [`Tool::actions`].
    pub actions: Range<usize>,
}

/// What an action does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Command {
    /// Do nothing this round.
    NoOp,
    /// Travel to a module and take its wafer.
    Pick,
    /// Travel to a module and put a wafer into it.
    Place,
    /// Travel to a module (pre-positioning).
    Move,
}

impl Command {
    /// The reference's name (`no_op`, `pick`, `place`, `move`).
    pub fn reference_name(self) -> &'static str {
        match self {
            Command::NoOp => "no_op",
            Command::Pick => "pick",
            Command::Place => "place",
            Command::Move => "move",
        }
    }
}

/// One concrete action `(robot, command, arm, target)`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Action {
    /// Index into [`Tool::robots`].
    pub robot: usize,
    /// What it does.
    pub command: Command,
    /// Arm number (1-based); 0 for `no_op` and `move`.
    pub arm: u32,
    /// Index into [`Tool::modules`]; `None` for `no_op`.
    pub target: Option<usize>,
    /// Span of the pattern (or name) that produced this action.
    pub span: Span,
    /// Span of the whole reach clause.
    pub clause: Span,
}

/// One recipe step: a module group.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Step {
    /// Indices into [`Tool::modules`], in expansion order.
    pub modules: Vec<usize>,
    /// For each module, the span of the pattern that named it.
    pub spans: Vec<Span>,
    /// The step as written.
    pub span: Span,
}

/// An arm named in a deadlock pattern.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ArmRef {
    /// Index into [`Tool::robots`].
    pub robot: usize,
    /// Arm number (1-based).
    pub arm: u32,
    /// Span of `ROBOT.ARM`.
    pub span: Span,
}

/// A module named in a deadlock pattern.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModuleRef {
    /// Index into [`Tool::modules`].
    pub module: usize,
    /// Span of the pattern that named it.
    pub span: Span,
}

/// A deadlock pattern: forbids a pick by one of its robots when every listed
/// module is full, every listed arm other than the picking arm holds a wafer,
/// and the picked wafer is at one of the listed steps (semantics §5).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DeadlockPattern {
    /// Optional label.
    pub label: Option<String>,
    /// Arms that must hold a wafer.
    pub holding: Vec<ArmRef>,
    /// Modules that must be full.
    pub full: Vec<ModuleRef>,
    /// Recipe steps (1-based) of the wafer to be picked.
    pub steps: Vec<u32>,
    /// Robots it applies to (those named in `holding`), in first-mention order.
    pub robots: Vec<usize>,
    /// The whole pattern.
    pub span: Span,
}

/// Initial fill.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StartState {
    /// Every module empty.
    Empty,
    /// Every non-loadport module holds a finished wafer.
    Full,
}

/// Reward weights (semantics §7).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RewardWeights {
    /// Per wafer returned to the load port (`reward_when_each_wafer_done`).
    pub completion: f64,
    /// Progress-potential difference (`reward_wafer_progressing`).
    pub progress: f64,
    /// Idle-move penalty (`penalty_idle_move`).
    pub idle_move: f64,
    /// Prediction-move bonus (`reward_for_prediction_move`).
    pub prediction_move: f64,
    /// Busy-module count bonus (`reward_parallel_processing`).
    pub parallel_processing: f64,
    /// Pending-time penalty (`penalty_pending_time`).
    pub pending_time: f64,
}

impl RewardWeights {
    /// Keys of the `reward` block.
    pub const KEYS: &'static [&'static str] =
        &["completion", "progress", "idle_move", "prediction_move", "parallel_processing", "pending_time"];

    pub(crate) fn set(&mut self, key: &str, v: f64) {
        match key {
            "completion" => self.completion = v,
            "progress" => self.progress = v,
            "idle_move" => self.idle_move = v,
            "prediction_move" => self.prediction_move = v,
            "parallel_processing" => self.parallel_processing = v,
            _ => self.pending_time = v,
        }
    }
}

impl Default for RewardWeights {
    fn default() -> Self {
        RewardWeights {
            completion: 1.0,
            progress: 0.01,
            idle_move: 0.0,
            prediction_move: 0.0,
            parallel_processing: 0.0,
            pending_time: 0.0,
        }
    }
}

/// Observation padding (semantics §11.2); `None` or 0 means no padding.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Padding {
    /// Number of module rows.
    pub units: Option<u32>,
    /// Number of robot rows.
    pub robots: Option<u32>,
    /// Where `units` was given.
    #[serde(skip)]
    pub units_span: Span,
    /// Where `robots` was given.
    #[serde(skip)]
    pub robots_span: Span,
}

/// Run parameters that commands use as defaults.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunParams {
    /// Episode length in s.
    pub horizon: f64,
    /// Time step in s; 0 selects the event-driven mode.
    pub dt: f64,
}

impl Default for RunParams {
    fn default() -> Self {
        RunParams { horizon: 1000.0, dt: 1.0 }
    }
}

/// Switches of the reference simulator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Options {
    /// Robots decide in declaration order (`selection sequential`).
    pub sequential: bool,
    /// The reference's pair rule (`pair_actions on`).
    pub pair_actions: bool,
    /// Random initial states (`random_init_states N`).
    pub random_init_states: u32,
}

impl Default for Options {
    fn default() -> Self {
        Options { sequential: true, pair_actions: false, random_init_states: 0 }
    }
}

/// A resolved tool.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Tool {
    /// The tool's name.
    pub name: String,
    /// Span of the name.
    pub name_span: Span,
    /// Time of every pick and every place, s.
    pub handling: f64,
    /// Process-time variation v (fraction): factors are drawn from U[1 - v, 1 + v].
    pub variation: f64,
    /// Initial fill.
    pub start: StartState,
    /// Wafers in the load port at reset.
    pub wafers: u32,
    /// Modules in declaration order.
    pub modules: Vec<Module>,
    /// Robots in declaration (= decision) order.
    pub robots: Vec<Robot>,
    /// Every action in the reference order: robots in order, each robot's
    /// no-op (first unless placed by `noop`), then its clauses, arms, targets.
    pub actions: Vec<Action>,
    /// Recipe steps; step k is `recipe[k - 1]`.
    pub recipe: Vec<Step>,
    /// Deadlock patterns in declaration order.
    pub deadlocks: Vec<DeadlockPattern>,
    /// Reward weights.
    pub reward: RewardWeights,
    /// Observation padding.
    pub padding: Padding,
    /// Default run parameters.
    pub run: RunParams,
    /// Reference switches.
    pub options: Options,
}

impl Tool {
    /// Index of the load port.
    pub fn loadport(&self) -> usize {
        self.modules.iter().position(|m| m.kind == ModuleKind::LoadPort).expect("resolved tools have a load port")
    }
}
