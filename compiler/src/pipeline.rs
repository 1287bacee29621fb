//! The pipeline: parse -> resolve -> limits -> checks (transfer, flow,
//! cycles) -> ceiling -> lower -> bound ([`compile_source`]), then the
//! deadlock analysis ([`analyse_source`]). The passes that need a compiled
//! tool of their own (`--suggest`, `import`) call it here.

use crate::model::Tool;
use crate::{bound, ceiling, cycles, deadlock, flow, limits, lower, residency, resolve, transfer};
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

thread_local! {
    /// How often this thread ran the front end.
    static RUNS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// How many times this thread has run the front end ([`check_source`]) and
/// the deadlock analysis ([`deadlock::analyse`]): the tests use it to check
/// that a spec goes through each once.
#[doc(hidden)]
pub fn runs() -> (usize, usize) {
    (RUNS.with(|r| r.get()), deadlock::analyses())
}

/// Parses and resolves a `.ctool` source text (the first pass only).
pub fn check_source(src: &str) -> Result<Checked, Diagnostics> {
    RUNS.with(|r| r.set(r.get() + 1));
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
    /// For `deadlock auto` on a tool too large for the exact supervisor: the
    /// patterns of the compositional synthesis, which [`Compiled::tool`]
    /// holds after its own (docs/analysis.md §11).
    pub compositional: Option<deadlock::compose::Compositional>,
}

/// Which masks a compiled program uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Masks {
    /// The masks the spec declares: its deadlock patterns, or the
    /// synthesised supervisor where it says `deadlock auto`.
    #[default]
    Spec,
    /// The synthesised supervisor, as if the spec said `deadlock auto`
    /// (`--masks auto`); the spec's patterns are dropped ([`with_masks`]).
    Auto,
}

/// The source text that compiles with `masks`: for [`Masks::Auto`], the
/// text without its deadlock patterns and with `deadlock auto` as the
/// tool's last statement (unless it has it); for [`Masks::Spec`], the text
/// itself. The commands compile, check and store (in run folders) this
/// text, so that what `--masks auto` means is written down.
pub fn with_masks(src: &str, masks: Masks) -> Result<String, Diagnostics> {
    if masks == Masks::Spec {
        return Ok(src.to_string());
    }
    let file = ctool_grammar::parse(src)?;
    let mut cut: Vec<(usize, usize)> = Vec::new();
    let mut has_auto = false;
    for item in &file.tool.items {
        match item {
            ctool_grammar::ast::Item::Deadlock(d) => {
                // The whole lines of the pattern, when nothing else is on them.
                let bytes = src.as_bytes();
                let mut start = d.span.start;
                while start > 0 && matches!(bytes[start - 1], b' ' | b'\t') {
                    start -= 1;
                }
                let mut end = d.span.end;
                while end < bytes.len() && matches!(bytes[end], b' ' | b'\t' | b'\r') {
                    end += 1;
                }
                if end < bytes.len() && bytes[end] == b'\n' && (start == 0 || bytes[start - 1] == b'\n') {
                    end += 1;
                } else {
                    (start, end) = (d.span.start, d.span.end);
                }
                cut.push((start, end));
            }
            ctool_grammar::ast::Item::DeadlockAuto(_) => has_auto = true,
            _ => {}
        }
    }
    let close = file.tool.span.end.saturating_sub(1);
    let mut out = String::with_capacity(src.len() + 20);
    let mut at = 0;
    for (s, e) in cut {
        out.push_str(&src[at..s]);
        at = e;
    }
    if has_auto {
        out.push_str(&src[at..]);
    } else {
        // Before the tool's closing brace, on a line of its own.
        let line_start = src[..close].rfind('\n').map_or(0, |i| i + 1);
        let head = if src[line_start..close].trim().is_empty() { line_start } else { close };
        out.push_str(&src[at..head.max(at)]);
        if !out.ends_with('\n') {
            out.push('\n');
        }
        out.push_str("    deadlock auto\n");
        out.push_str(&src[head.max(at)..]);
    }
    Ok(out)
}

impl Masks {
    /// Parses `spec` or `auto` (the CLI's and Python's spelling).
    pub fn parse(s: &str) -> Option<Masks> {
        match s {
            "spec" => Some(Masks::Spec),
            "auto" => Some(Masks::Auto),
            _ => None,
        }
    }
}

/// How a spec is compiled.
#[derive(Clone, Debug, Default)]
pub struct CompileOptions {
    /// The budget of the mask synthesis (default: 10 s, 1 GiB).
    pub budget: deadlock::budget::Budget,
}

/// Runs every pass on a source text. On failure returns every diagnostic
/// (errors and warnings) of the passes that ran.
pub fn compile_source(src: &str) -> Result<Compiled, Diagnostics> {
    compile_source_with(src, &CompileOptions::default())
}

/// [`compile_source`] with options.
pub fn compile_source_with(src: &str, opts: &CompileOptions) -> Result<Compiled, Diagnostics> {
    compile_checked(check_source(src)?, src, opts)
}

/// The passes after [`check_source`] on the tool it resolved from `src`.
pub fn compile_checked(checked: Checked, src: &str, opts: &CompileOptions) -> Result<Compiled, Diagnostics> {
    let Checked { mut tool, warnings } = checked;
    let mut diags = warnings;
    let mut compositional = None;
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
    diags.extend(residency::check(&tool));
    if diags.has_errors() {
        return Err(diags);
    }
    diags.extend(cycles::check(&tool, &g));
    let ceiling = ceiling::compute(&tool, &g, src);
    let mut program = lower::lower(&tool, src);
    if let Some(span) = tool.deadlock_auto {
        if tool.options.random_init_states > 0 {
            diags.push(
                ctool_grammar::Diagnostic::error(
                    crate::codes::deadlock::AUTO_RANDOM_STARTS,
                    "synthesised masks cannot be used with `random_init_states`",
                )
                .with_primary(span, "synthesis asked for here")
                .with_help(
                    "the supervisor is synthesised from the tool's start state; a random start may lie outside \
                     it. Remove `random_init_states` from `options`, or write deadlock patterns instead",
                ),
            );
            return Err(diags);
        }
        let _budget = deadlock::budget::start(opts.budget);
        let dopts = deadlock::Options { budget: opts.budget, ..deadlock::Options::default() };
        match deadlock::auto::synthesise(&tool, &program, src, span, dopts.explicit_limit) {
            Ok(p) => program = p,
            // Too large for the exact supervisor: patterns the decomposition
            // proves, unless the budget is already spent.
            Err(e @ (deadlock::auto::AutoError::TooLarge(_) | deadlock::auto::AutoError::KeyTooLong(_)))
                if deadlock::budget::reason().is_none() =>
            {
                match deadlock::compose::synthesise(&tool, &program, src, span, &dopts) {
                    Ok(c) => {
                        tool.deadlocks.extend(c.patterns.iter().cloned());
                        program = lower::lower(&tool, src);
                        compositional = Some(c);
                    }
                    Err(more) => {
                        let mut d = auto_error(e, span);
                        d.message = format!("{}; {more}", d.message);
                        diags.push(d);
                        return Err(diags);
                    }
                }
            }
            Err(e) => {
                diags.push(auto_error(e, span));
                return Err(diags);
            }
        }
    }
    // Derived data, outside the content hash; `None` for recipes it does not model.
    program.bound = bound::compute(&tool, &g, src).ok();
    if let Some(b) = &program.bound {
        diags.extend(flow::horizon(&tool, b));
    }
    Ok(Compiled { tool, program, ceiling, warnings: diags, compositional })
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
    analyse_source_with(src, &CompileOptions { budget: opts.budget }, opts)
}

/// [`analyse_source`] with compile options.
pub fn analyse_source_with(
    src: &str,
    copts: &CompileOptions,
    opts: &deadlock::Options,
) -> Result<Analysed, Diagnostics> {
    let compiled = compile_source_with(src, copts)?;
    let analysis = deadlock::analyse(&compiled.tool, &compiled.program, src, opts);
    Ok(Analysed { compiled, analysis })
}

/// The diagnostic for a supervisor that could not be synthesised.
fn auto_error(e: deadlock::auto::AutoError, span: ctool_grammar::ast::Span) -> ctool_grammar::Diagnostic {
    use crate::codes::deadlock::{AUTO_NOT_LIVE, AUTO_TOO_LARGE};
    use ctool_grammar::Diagnostic;
    match e {
        deadlock::auto::AutoError::TooLarge(why) => {
            // Only a run-out budget can be raised; the state limit is fixed.
            let budget = deadlock::budget::reason().is_some();
            let help = format!(
                "the synthesis needs the tool's whole abstract state space; write deadlock patterns instead \
                 (`ctoolc check --suggest` proposes some){}",
                if budget { ", or raise the budget with `--budget SECONDS`" } else { "" }
            );
            Diagnostic::error(AUTO_TOO_LARGE, format!("the masks cannot be synthesised for this tool: {why}"))
                .with_primary(span, "synthesis asked for here")
                .with_help(help)
        }
        deadlock::auto::AutoError::KeyTooLong(n) => Diagnostic::error(
            AUTO_TOO_LARGE,
            format!("the masks cannot be synthesised for this tool: its abstract state has {n} slots, over the table's {}", ctool_program::supervisor::MAX_KEY),
        )
        .with_primary(span, "synthesis asked for here")
        .with_help("write deadlock patterns instead (`ctoolc check --suggest` proposes some)"),
        deadlock::auto::AutoError::NotLive => Diagnostic::error(
            AUTO_NOT_LIVE,
            "no masks can keep this tool from deadlocking: from the initial state, no order of robot actions empties it",
        )
        .with_primary(span, "synthesis asked for here")
        .with_help(
            "run `ctoolc check` without `deadlock auto` to see a deadlock trace; the recipe or the reach of \
             the robots is the cause, not the schedule",
        ),
    }
}
