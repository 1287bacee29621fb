//! The resolved tool: every name replaced by an index, every quantity in its
//! canonical unit (seconds, mm, mm/s, fractions), every wildcard expanded.
//! Spans point back into the `.ctool` source for diagnostics.

use ctool_grammar::ast::Span;
use serde::Serialize;
use std::ops::Range;

pub use ctool_program::model::{Clean, Command, ModuleKind, Options, Residency, RewardWeights, RunParams, StartState};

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
    /// `residency`: how long a finished wafer may wait to be picked.
    pub residency: Option<Residency>,
    /// `clean every N wafers for T`.
    pub clean: Option<Clean>,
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

/// A wafer type: a named recipe, whose steps are a contiguous block of the
/// tool's step numbers (docs/language.md §7.1).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WaferType {
    /// Its name (`recipe A: ...`).
    pub name: String,
    /// Where the name is written.
    pub span: Span,
    /// Its first step (the load port), 1-based.
    pub first: u32,
    /// Its last step (the load port again).
    pub last: u32,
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
    /// Modules that must be empty (`empty`).
    pub empty: Vec<ModuleRef>,
    /// Steps the wafers on the `holding` arms must be at (`carrying`; empty:
    /// any step).
    pub carrying: Vec<u32>,
    /// Robots it applies to (those named in `holding`), in first-mention order.
    pub robots: Vec<usize>,
    /// The whole pattern.
    pub span: Span,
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
    /// Recipe steps; step k is `recipe[k - 1]`. With wafer types, the
    /// recipes one after the other.
    pub recipe: Vec<Step>,
    /// Wafer types in declaration order (empty: one unnamed recipe).
    pub types: Vec<WaferType>,
    /// The load port's supply cycle: type indices, repeated (empty without types).
    pub mix: Vec<usize>,
    /// Deadlock patterns in declaration order.
    pub deadlocks: Vec<DeadlockPattern>,
    /// `deadlock auto`: the masks are synthesised (where it is written).
    pub deadlock_auto: Option<Span>,
    /// Reward weights.
    pub reward: RewardWeights,
    /// Observation padding.
    pub padding: Padding,
    /// Default run parameters.
    pub run: RunParams,
    /// Which of them the spec's `run` block writes (the others are defaults,
    /// which a command's own defaults may replace).
    #[serde(skip)]
    pub run_written: RunWritten,
    /// Reference switches.
    pub options: Options,
}

/// Which run parameters a spec writes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RunWritten {
    /// `run { dt ... }` is written.
    pub dt: bool,
    /// `run { horizon ... }` is written.
    pub horizon: bool,
}

impl Tool {
    /// The recipe of each wafer type as `(first, last)` steps: one segment
    /// `(1, K)` without types.
    pub fn segments(&self) -> Vec<(u32, u32)> {
        if self.types.is_empty() {
            vec![(1, self.recipe.len() as u32)]
        } else {
            self.types.iter().map(|t| (t.first, t.last)).collect()
        }
    }

    /// The steps `k` a wafer moves on from to `k + 1`: every step but the
    /// last of each recipe.
    pub fn transitions(&self) -> Vec<u32> {
        self.segments().into_iter().flat_map(|(f, l)| f..l).collect()
    }

    /// True when step `k` is the last step of a recipe (the wafer is finished).
    pub fn is_last_step(&self, k: u32) -> bool {
        self.segments().iter().any(|&(_, l)| l == k)
    }

    /// True when step `k` is the first step of a recipe (the supply).
    pub fn is_first_step(&self, k: u32) -> bool {
        self.segments().iter().any(|&(f, _)| f == k)
    }

    /// The share of the supply that passes step `k`: its type's share (1
    /// without types).
    pub fn step_share(&self, k: u32) -> f64 {
        match self.types.iter().position(|t| (t.first..=t.last).contains(&k)) {
            Some(t) => self.shares()[t],
            None => 1.0,
        }
    }

    /// Each type's share of the supply (one `1.0` without types).
    pub fn shares(&self) -> Vec<f64> {
        if self.types.is_empty() {
            return vec![1.0];
        }
        let n = self.mix.len().max(1) as f64;
        (0..self.types.len()).map(|t| self.mix.iter().filter(|&&x| x == t).count() as f64 / n).collect()
    }

    /// Index of the load port.
    pub fn loadport(&self) -> usize {
        self.modules.iter().position(|m| m.kind == ModuleKind::LoadPort).expect("resolved tools have a load port")
    }
}
