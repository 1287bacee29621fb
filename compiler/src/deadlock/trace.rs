//! The replayable action list that `ctoolc check --trace FILE` writes
//! (format `ctool-deadlock-trace/1`, docs/analysis.md §6).

use super::model::{Setup, STEP};
use super::{Counterexample, Kind, Phase};
use crate::model::{Command, StartState, Tool};
use crate::program::Program;
use serde::{Deserialize, Serialize};

/// The format tag.
pub const FORMAT: &str = "ctool-deadlock-trace/1";

/// One action of a trace.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TraceAction {
    /// Action ID (the program's action table).
    pub id: u32,
    /// How it runs: `atomic` (issue it once every robot is idle and it is
    /// valid, then let it complete), `issue` (issue it; the following
    /// actions run while it travels) or `complete` (the issued action
    /// completes here; nothing to send).
    pub phase: Phase,
    /// Robot name.
    pub robot: String,
    /// `pick` or `place`.
    pub command: String,
    /// Arm (1-based).
    pub arm: u32,
    /// Target module.
    pub target: String,
    /// Step of the wafer it moves, before the action.
    pub wafer_step: u8,
    /// 1-based line of the reach clause target that enables it.
    pub line: u32,
    /// 1-based column.
    pub column: u32,
}

/// A wafer of the final state.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TraceWafer {
    /// Module name or `ROBOT.ARM`.
    pub at: String,
    /// Its recipe step.
    pub step: u8,
    /// It can never finish (stuck-wafer traces).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub stuck: bool,
}

/// A counterexample as a replayable list of actions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Always [`FORMAT`].
    pub format: String,
    /// Tool name.
    pub tool: String,
    /// Hash of the program the action IDs refer to.
    pub program_hash: String,
    /// What the final state is.
    pub kind: Kind,
    /// Initial state of the tool (`empty` or `full`).
    pub start: String,
    /// The path is a shortest one.
    pub shortest: bool,
    /// The actions, in order.
    pub actions: Vec<TraceAction>,
    /// The wafers of the final state (modules in declaration order, then arms).
    pub state: Vec<TraceWafer>,
}

fn line_col(lines: &ctool_grammar::ast::LineIndex, src: &str, offset: usize) -> (u32, u32) {
    let (l, c) = lines.line_col(src, offset);
    (u32::try_from(l).unwrap_or(u32::MAX), u32::try_from(c).unwrap_or(u32::MAX))
}

impl Trace {
    /// The trace of a counterexample.
    pub fn new(tool: &Tool, p: &Program, src: &str, cex: &Counterexample) -> Trace {
        let s = Setup::new(tool, p);
        let lines = ctool_grammar::ast::LineIndex::new(src);
        let actions = cex
            .steps
            .iter()
            .map(|st| {
                let a = &tool.actions[st.action as usize];
                let (line, column) = line_col(&lines, src, a.span.start);
                TraceAction {
                    id: st.action,
                    phase: st.phase,
                    robot: tool.robots[a.robot].name.clone(),
                    command: match a.command {
                        Command::Pick => "pick",
                        Command::Place => "place",
                        Command::Move => "move",
                        Command::NoOp => "no_op",
                    }
                    .to_string(),
                    arm: a.arm,
                    target: a.target.map_or(String::new(), |t| tool.modules[t].name.clone()),
                    wafer_step: st.wafer_step,
                    line,
                    column,
                }
            })
            .collect();
        let mut state = Vec::new();
        for m in 0..s.n_mod {
            if m != s.lp && cex.state[m] & STEP != 0 {
                state.push(TraceWafer {
                    at: tool.modules[m].name.clone(),
                    step: cex.state[m] & STEP,
                    stuck: cex.stuck.contains(&m),
                });
            }
        }
        for (r, rb) in tool.robots.iter().enumerate() {
            for arm in 1..=rb.arms {
                let slot = s.arm_slot(r, arm);
                if cex.state[slot] & STEP != 0 {
                    state.push(TraceWafer {
                        at: format!("{}.{arm}", rb.name),
                        step: cex.state[slot] & STEP,
                        stuck: cex.stuck.contains(&slot),
                    });
                }
            }
        }
        Trace {
            format: FORMAT.to_string(),
            tool: tool.name.clone(),
            program_hash: p.hash.clone(),
            kind: cex.kind,
            start: match tool.start {
                StartState::Empty => "empty",
                StartState::Full => "full",
            }
            .to_string(),
            shortest: cex.shortest,
            actions,
            state,
        }
    }

    /// Pretty JSON, with a final newline.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("traces serialise") + "\n"
    }

    /// Reads a trace, refusing other formats.
    pub fn from_json(text: &str) -> Result<Trace, TraceError> {
        let t: Trace = serde_json::from_str(text).map_err(|e| TraceError::Json(e.to_string()))?;
        if t.format != FORMAT {
            return Err(TraceError::Format(t.format));
        }
        Ok(t)
    }
}

/// Why a deadlock trace cannot be read.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TraceError {
    /// Not JSON of a trace (the message has serde's line and column).
    #[error("not a deadlock trace: {0}")]
    Json(String),
    /// Another format.
    #[error("trace format `{0}` is not `{FORMAT}`")]
    Format(String),
}
