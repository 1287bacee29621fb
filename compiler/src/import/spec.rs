//! The intermediate model between reading and emitting: what the reference
//! JSON says, already checked, with the JSON span of every value so that the
//! emitter can map the generated text back onto the JSON.

use ctool_grammar::ast::Span;

/// A number and where it was written.
#[derive(Clone, Copy, Debug)]
pub(super) struct Num {
    pub(super) v: f64,
    pub(super) span: Span,
}

/// A name or pattern, valid as `.ctool` text, and where it was written.
#[derive(Clone, Debug)]
pub(super) struct Str {
    pub(super) text: String,
    pub(super) span: Span,
}

/// A switch (`true`/`false` or a number) and where it was written.
#[derive(Clone, Copy, Debug)]
pub(super) struct Flag {
    pub(super) on: bool,
    pub(super) span: Span,
}

/// The type field of a `unit_list` entry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum UnitType {
    Unit,
    Airlock,
    LoadPort,
}

/// One entry of `unit_list`.
#[derive(Debug)]
pub(super) struct Unit {
    pub(super) name: String,
    pub(super) key_span: Span,
    pub(super) span: Span,
    pub(super) kind: UnitType,
    pub(super) pos: Vec<Num>,
    pub(super) pos_span: Span,
    pub(super) time: Num,
}

/// One entry of `transport_robot_list`.
#[derive(Debug)]
pub(super) struct Robot {
    pub(super) name: String,
    pub(super) key_span: Span,
    pub(super) span: Span,
    pub(super) arms: Num,
    pub(super) speed: Num,
    pub(super) pos: Vec<Num>,
    pub(super) pos_span: Span,
}

/// The command of an `action_list` entry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Cmd {
    NoOp,
    Pick,
    Place,
    Move,
}

/// One `[command, arm, [targets]]` entry of `action_list`.
#[derive(Debug)]
pub(super) struct Entry {
    pub(super) cmd: Cmd,
    pub(super) arm: Num,
    pub(super) targets: Vec<Str>,
    pub(super) span: Span,
}

/// The `action_list` entries of one robot, in order.
#[derive(Debug)]
pub(super) struct RobotActions {
    pub(super) name: String,
    pub(super) key_span: Span,
    pub(super) span: Span,
    pub(super) entries: Vec<Entry>,
}

/// One entry of `waypoint_list`: a recipe step.
#[derive(Debug)]
pub(super) struct Step {
    pub(super) k: u64,
    pub(super) key_span: Span,
    pub(super) items: Vec<Str>,
    pub(super) span: Span,
}

/// One entry of `deadlock`.
#[derive(Debug)]
pub(super) struct Deadlock {
    pub(super) holding: Vec<Str>,
    pub(super) holding_span: Span,
    pub(super) full: Vec<Str>,
    pub(super) full_span: Span,
    pub(super) steps: Vec<Num>,
    pub(super) steps_span: Span,
    pub(super) span: Span,
}

/// The entries of `args` (absent ones are `None`).
#[derive(Debug, Default)]
pub(super) struct Args {
    pub(super) handling: Option<Num>,
    pub(super) units_padding: Option<Num>,
    pub(super) robots_padding: Option<Num>,
    pub(super) horizon: Option<Num>,
    pub(super) random_init: Option<Num>,
    pub(super) pair: Option<Flag>,
    pub(super) start_full: Option<Flag>,
    pub(super) wafers: Option<Num>,
    pub(super) dt: Option<Num>,
    pub(super) sequential: Option<Flag>,
    pub(super) reward: Option<Span>,
    /// In the order of [`RewardWeights::KEYS`](crate::model::RewardWeights::KEYS).
    pub(super) weights: [Option<Num>; 6],
}

/// The whole file.
#[derive(Debug, Default)]
pub(super) struct Spec {
    /// The opening `{` of the file, for diagnostics about the file as a whole.
    pub(super) top_span: Span,
    pub(super) args_span: Option<Span>,
    pub(super) args: Args,
    pub(super) units_span: Option<Span>,
    pub(super) units: Vec<Unit>,
    pub(super) robots_span: Option<Span>,
    pub(super) robots: Vec<Robot>,
    pub(super) steps_span: Option<Span>,
    pub(super) steps: Vec<Step>,
    pub(super) actions_span: Option<Span>,
    pub(super) actions: Vec<RobotActions>,
    pub(super) deadlocks: Vec<Deadlock>,
}
