//! The span-free vocabulary of a program: module kinds, commands, the start
//! state, reward weights, run parameters and reference switches. The
//! compiler's resolved tool and the program share these types.

use serde::{Deserialize, Serialize};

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

/// A residency (queue-time) limit: how long a finished wafer may wait in
/// its module before a robot's pick of it completes (docs/semantics.md,
/// "Residency limits").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Residency {
    /// The limit, s (> 0).
    pub limit: f64,
    /// A wafer that waits longer is scrapped (it still leaves the tool
    /// through the recipe but does not count); else it is only counted.
    pub scrap: bool,
}

/// Cleaning (purge): after every `every` wafers a module is cleaned for
/// `time` and takes no wafer meanwhile (docs/semantics.md, "Cleaning").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Clean {
    /// Wafers between two cleanings (>= 1).
    pub every: u32,
    /// Duration of a cleaning, s (> 0).
    pub time: f64,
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
    /// Penalty per residency violation (ctool only; absent from programs
    /// that leave it 0, so their bytes and hashes stay).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub residency: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl RewardWeights {
    /// Keys of the `reward` block.
    pub const KEYS: &'static [&'static str] =
        &["completion", "progress", "idle_move", "prediction_move", "parallel_processing", "pending_time", "residency"];

    /// Sets the weight named `key` (one of [`RewardWeights::KEYS`]; any
    /// other key sets `pending_time`).
    pub fn set(&mut self, key: &str, v: f64) {
        match key {
            "completion" => self.completion = v,
            "progress" => self.progress = v,
            "idle_move" => self.idle_move = v,
            "prediction_move" => self.prediction_move = v,
            "parallel_processing" => self.parallel_processing = v,
            "residency" => self.residency = v,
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
            residency: 0.0,
        }
    }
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
