//! The records of a `ctool-log/1` log, one type per kind of line: the
//! [`Header`], an [`EventLine`] per event and the [`FooterLine`]. The writer
//! ([`EventLog`](super::EventLog)) serialises them and the reader
//! ([`parse`](super::parse)) deserialises them, so the two cannot drift apart.
//!
//! Fields the writer always writes but older or hand-written logs may lack
//! default when read (`#[serde(default)]`), as the Gantt reader always
//! allowed.

use crate::rng::RngMode;
use ctool_program::Command;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// A module as the header describes it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModuleEntry {
    /// Name.
    pub name: String,
    /// `loadport`, `airlock`, `buffer` or `module` (the `.ctool` keyword).
    pub kind: String,
    /// Recipe steps it serves (1-based).
    #[serde(default)]
    pub steps: Vec<u32>,
    /// Nominal process time, s.
    #[serde(default)]
    pub process_time: f64,
}

/// A robot as the header describes it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotEntry {
    /// Name.
    pub name: String,
    /// Number of arms.
    pub arms: u32,
}

/// The header (line 1): the program, the tool layout and the run settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// [`FORMAT`](super::FORMAT).
    pub format: String,
    /// The compiled program's content hash.
    #[serde(default)]
    pub program_hash: Option<String>,
    /// Tool name.
    pub tool: String,
    /// Policy name.
    #[serde(default)]
    pub policy: String,
    /// Episode seed.
    #[serde(default)]
    pub seed: u64,
    /// Time step, s (0 = event-driven).
    #[serde(default)]
    pub dt: f64,
    /// Episode length, s.
    pub horizon: f64,
    /// Variation generator.
    #[serde(default)]
    pub rng: Option<RngMode>,
    /// Process-time variation v.
    #[serde(default)]
    pub variation: f64,
    /// Handling time of a pick or place, s (older logs lack it).
    #[serde(default)]
    pub handling: Option<f64>,
    /// Modules in declaration order.
    pub modules: Vec<ModuleEntry>,
    /// Robots in decision order.
    pub robots: Vec<RobotEntry>,
    /// Recipe: per step (step k is entry k - 1), its module indices.
    pub recipe: Vec<Vec<u32>>,
    /// Number of actions in the action table.
    #[serde(default)]
    pub actions: u32,
    /// With wafer types: each type's name and steps (absent without types).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub types: Vec<ctool_program::ProgType>,
    /// With wafer types: the load port's supply cycle, type indices; wafer
    /// `i` is of type `mix[(i - 1) % mix.len()]`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mix: Vec<u32>,
}

/// A robot command as logged (no-ops are not logged).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Cmd {
    /// Pick a wafer.
    Pick,
    /// Place a wafer.
    Place,
    /// Move without a wafer change.
    Move,
}

impl Cmd {
    /// The logged command of a program command; `None` for a no-op.
    pub fn of(c: Command) -> Option<Cmd> {
        match c {
            Command::NoOp => None,
            Command::Pick => Some(Cmd::Pick),
            Command::Place => Some(Cmd::Place),
            Command::Move => Some(Cmd::Move),
        }
    }
}

/// One event line: when, in which sub-step, and what (`ev` names the kind).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EventLine<'a> {
    /// Time, s (`issue`: before its sub-step; the others: after it).
    #[serde(default)]
    pub t: f64,
    /// Sub-step index, from 0.
    #[serde(default)]
    pub i: u64,
    /// The event.
    #[serde(flatten, borrow)]
    pub event: EventRecord<'a>,
}

/// What an event line records; robots and modules by name.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "ev", rename_all = "lowercase")]
pub enum EventRecord<'a> {
    /// A robot starts an action.
    Issue {
        /// Robot name.
        #[serde(borrow)]
        robot: Cow<'a, str>,
        /// Action ID.
        #[serde(default)]
        action: u32,
        /// Command.
        command: Cmd,
        /// Arm (0 for moves).
        #[serde(default)]
        arm: u32,
        /// Target module name.
        #[serde(borrow)]
        target: Option<Cow<'a, str>>,
        /// How long the robot stays busy (travel + handling), s.
        duration: f64,
    },
    /// A robot's action completes: the wafer changes hands.
    Complete {
        /// Robot name.
        #[serde(borrow)]
        robot: Cow<'a, str>,
        /// Command.
        command: Cmd,
        /// Arm (0 for moves).
        #[serde(default)]
        arm: u32,
        /// Target module name.
        #[serde(borrow)]
        target: Cow<'a, str>,
        /// Wafer (`None` for a move).
        #[serde(default)]
        wafer: Option<u32>,
    },
    /// A module starts processing, or an airlock pumping back.
    Process {
        /// Module name.
        #[serde(borrow)]
        module: Cow<'a, str>,
        /// Wafer (`None` when an airlock pumps back empty).
        #[serde(default)]
        wafer: Option<u32>,
        /// Duration, s.
        duration: f64,
    },
    /// A finished wafer returned to the load port.
    Done {
        /// Wafer.
        #[serde(default)]
        wafer: u32,
    },
    /// A finished wafer waited past its module's residency limit.
    Residency {
        /// Module name.
        #[serde(borrow)]
        module: Cow<'a, str>,
        /// Wafer.
        wafer: u32,
        /// How long it had waited, s.
        waited: f64,
        /// The module scraps it (it will not count).
        #[serde(default)]
        scrapped: bool,
    },
    /// A scrapped wafer returned to the load port (not counted).
    Scrap {
        /// Wafer.
        #[serde(default)]
        wafer: u32,
    },
    /// A module starts its cleaning.
    Clean {
        /// Module name.
        #[serde(borrow)]
        module: Cow<'a, str>,
        /// Duration, s.
        duration: f64,
    },
}

/// The `ev` tags, in the order of [`EventRecord`]'s variants.
pub const EVENT_TAGS: [&str; 7] = ["issue", "complete", "process", "done", "residency", "scrap", "clean"];

/// The totals of the episode (missing fields read as 0).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Footer {
    /// Wafers returned to the load port.
    pub wafers: u32,
    /// Simulated time at the end, s.
    pub time: f64,
    /// Sub-steps.
    pub substeps: u64,
    /// Robot travel, mm.
    pub moving_dist: u64,
    /// Sum of rewards.
    pub reward_sum: f64,
    /// Residency violations (tools with residency limits only).
    #[serde(skip_serializing_if = "is_zero")]
    pub residency_violations: u32,
    /// Scrapped wafers returned to the load port.
    #[serde(skip_serializing_if = "is_zero")]
    pub scrapped: u32,
}

fn is_zero(x: &u32) -> bool {
    *x == 0
}

/// The last line: `"footer": true` and the totals.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FooterLine {
    /// Always `true`: what tells the footer from an event.
    pub footer: bool,
    /// The totals.
    #[serde(flatten)]
    pub totals: Footer,
}
