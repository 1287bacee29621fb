//! The compositional synthesis of `deadlock auto` (docs/analysis.md §11):
//! for a tool whose global state space is beyond the exact supervisor's
//! limit, masks made of deadlock patterns that the decomposition proves,
//! each as narrow as the proof allows.
//!
//! The patterns are searched as `--suggest` searches them (§5), on the local
//! models of the decomposition; then each is narrowed by what the robot's
//! other arms carry (`suggest::narrow`): a step is dropped from its `carrying`
//! clause while the tool stays proved. The result is sound (the analysis
//! proves drainability under it, so no deadlock and no stuck wafer is
//! reachable) and *locally* maximal: no pattern can be left out, and none
//! can allow one more carried step, without losing the proof. It may forbid
//! more than the exact supervisor would: the local models over-approximate
//! what the other robots can do, and a pattern sees modules as full or
//! empty, not their wafers' steps.

use super::suggest;
use super::Options;
use crate::model::{DeadlockPattern, Tool};
use crate::program::Program;
use ctool_grammar::ast::Span;

/// What the compositional synthesis found.
#[derive(Clone, Debug, PartialEq)]
pub struct Compositional {
    /// The patterns, resolved, each spanning the `deadlock auto` statement.
    pub patterns: Vec<DeadlockPattern>,
    /// The same as `.ctool` text (to show, or to paste).
    pub text: String,
    /// Local states of the decomposition without and with them.
    pub local_states: (usize, usize),
    /// Candidate sets analysed.
    pub tried: usize,
}

/// Synthesises proved patterns for `tool` (whose own patterns are kept) and
/// returns them, or why none were found.
pub fn synthesise(tool: &Tool, p: &Program, src: &str, span: Span, opts: &Options) -> Result<Compositional, String> {
    // Every candidate is judged on the local models: where one is over the
    // search's limit already (one robot serving a long recipe: its local
    // model is the whole tool), no candidate can be proved.
    let setup = super::model::Setup::new(tool, p);
    let limit = suggest::LOCAL_LIMIT.min(opts.explicit_limit);
    let mut cache = suggest::Cache::new();
    if super::decompose::decompose_cached(p, &setup, tool.deadlocks.len(), limit, &mut cache).truncated {
        return Err(format!(
            "the compositional synthesis cannot help either: a local model of the decomposition has more than {limit} states"
        ));
    }
    let s = suggest::suggest_within_budget(tool, p, src, opts);
    if let Some(why) = super::budget::reason() {
        return Err(format!("the compositional synthesis stopped: {why}"));
    }
    if !s.verified {
        return Err(s.why_none.unwrap_or_else(|| {
            "the compositional synthesis found no deadlock patterns that the decomposition proves".to_string()
        }));
    }
    let text = s.text();
    let patterns = if text.is_empty() {
        Vec::new()
    } else {
        let f = crate::lower::front(&suggest::paste(src, &text))
            .ok_or("the synthesised patterns do not resolve (a bug)")?;
        f.tool.deadlocks[tool.deadlocks.len()..]
            .iter()
            .cloned()
            .map(|mut d| {
                d.span = span;
                d.holding.iter_mut().for_each(|a| a.span = span);
                d.full.iter_mut().chain(d.empty.iter_mut()).for_each(|m| m.span = span);
                d
            })
            .collect()
    };
    Ok(Compositional { patterns, text, local_states: (s.states_before, s.states_after), tried: s.tried })
}
