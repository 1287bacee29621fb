//! The pipeline: parse -> resolve -> limits -> checks (transfer, flow,
//! cycles) -> ceiling -> lower -> bound ([`compile_source`]), then the
//! deadlock analysis ([`analyse_source`]). The passes that need a compiled
//! tool of their own (`--suggest`, `import`) call it here.

use crate::model::Tool;
use crate::{bound, ceiling, cycles, deadlock, flow, limits, lower, resolve, transfer};
use ctool_grammar::Diagnostics;
use ctool_program::Program;

/// A tool that passed name resolution, with the warnings found on the way.
#[derive(Clone, Debug)]
pub struct Checked {
    /// The resolved tool.
    pub tool: Tool,
    /// Warnings (never errors).
    pub warnings: Diagnostics,
}

/// Parses and resolves a `.ctool` source text (the first pass only).
pub fn check_source(src: &str) -> Result<Checked, Diagnostics> {
    let file = ctool_grammar::parse(src)?;
    let (tool, mut warnings) = resolve::resolve(&file)?;
    let limits = limits::check(&tool);
    if limits.has_errors() {
        warnings.extend(limits);
        return Err(warnings);
    }
    Ok(Checked { tool, warnings })
}

/// A compiled tool: the program, the ceiling and every warning.
#[derive(Clone, Debug)]
pub struct Compiled {
    /// The resolved tool (with spans, for diagnostics).
    pub tool: Tool,
    /// The program.
    pub program: Program,
    /// The throughput ceiling.
    pub ceiling: ceiling::Ceiling,
    /// Warnings and advice of every pass.
    pub warnings: Diagnostics,
}

/// Runs every pass on a source text. On failure returns every diagnostic
/// (errors and warnings) of the passes that ran.
pub fn compile_source(src: &str) -> Result<Compiled, Diagnostics> {
    let Checked { tool, warnings } = check_source(src)?;
    let mut diags = warnings;
    let g = transfer::TransferGraph::build(&tool);
    // A recipe of the wrong shape (not from the load port back to it) makes
    // every later check report consequences of that one mistake.
    let shape = flow::shape(&tool, src);
    if shape.has_errors() {
        diags.extend(shape);
        return Err(diags);
    }
    diags.extend(transfer::check(&tool, &g, src));
    diags.extend(shape);
    diags.extend(flow::reach(&tool, &g, src));
    diags.extend(flow::supply(&tool));
    if diags.has_errors() {
        return Err(diags);
    }
    diags.extend(cycles::check(&tool, &g));
    let ceiling = ceiling::compute(&tool, &g, src);
    let mut program = lower::lower(&tool, src);
    // Derived data, outside the content hash; `None` for recipes it does not model.
    program.bound = bound::compute(&tool, &g, src).ok();
    if let Some(b) = &program.bound {
        diags.extend(flow::horizon(&tool, b));
    }
    Ok(Compiled { tool, program, ceiling, warnings: diags })
}

/// A compiled tool with its deadlock analysis.
#[derive(Clone, Debug)]
pub struct Analysed {
    /// The compiled tool.
    pub compiled: Compiled,
    /// The analysis; its diagnostics hold the errors for deadlocks found.
    pub analysis: deadlock::Analysis,
}

/// Runs every pass, then the deadlock analysis ([`deadlock::analyse`]): what
/// `ctoolc check` does. `Err` only when the tool does not compile; the
/// deadlocks the analysis finds are errors in `analysis.diagnostics`.
pub fn analyse_source(src: &str, opts: &deadlock::Options) -> Result<Analysed, Diagnostics> {
    let compiled = compile_source(src)?;
    let analysis = deadlock::analyse(&compiled.tool, &compiled.program, src, opts);
    Ok(Analysed { compiled, analysis })
}
