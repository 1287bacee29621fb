//! The flow pass: the recipe starts and ends at the load port, every module it
//! names can be reached by a wafer from the load port and can send it on
//! towards the load port again, and every module serves some step.

use crate::codes;
use crate::model::{Command, ModuleKind, Tool};
use crate::transfer::{source_steps, targets, TransferGraph};
use ctool_grammar::{Diagnostic, Diagnostics};
use petgraph::visit::{Bfs, Reversed};
use std::collections::BTreeSet;

/// Runs the pass: [`shape`], then [`reach`] when the shape is right.
pub fn check(tool: &Tool, g: &TransferGraph, src: &str) -> Diagnostics {
    let mut diags = shape(tool, src);
    if !diags.has_errors() {
        diags.extend(reach(tool, g, src));
    }
    diags
}

/// The shape of the recipe (errors): it has a process step, starts and ends
/// at the load port and does not visit it in between; and every module
/// serves some step (warnings). The other graph checks assume the shape and
/// run only when this gives no error.
pub fn shape(tool: &Tool, src: &str) -> Diagnostics {
    let mut diags = Diagnostics::new();
    let lp = tool.loadport();
    let k_max = tool.recipe.len() as u32;
    let recipe_span = tool.recipe.first().map(|s| s.span.join(tool.recipe.last().unwrap().span));
    let step_text = |k: u32| {
        let s = tool.recipe[(k - 1) as usize].span;
        src[s.start..s.end].to_string()
    };
    let lp_name = &tool.modules[lp].name;

    let processing = tool.recipe.iter().any(|s| s.modules.iter().any(|&m| m != lp));
    if !processing {
        let n = tool.recipe.len();
        let example = tool.modules.iter().find(|m| m.kind != ModuleKind::LoadPort).map_or("PM", |m| m.name.as_str());
        diags.push(
            Diagnostic::error(codes::check::RECIPE_TOO_SHORT, "the recipe has no process step")
                .with_primary(
                    recipe_span.unwrap_or(tool.name_span),
                    format!("{n} step{}, {} the load port", if n == 1 { "" } else { "s" }, if n == 1 { "only" } else { "all" }),
                )
                .with_help(format!(
                    "a recipe runs from the load port through at least one module back to it, e.g. `{lp_name} -> {example} -> {lp_name}`"
                )),
        );
    }
    for (end, k) in tool.segments().into_iter().flat_map(|(f, l)| [("start", f), ("end", l)]) {
        if !processing || k == 0 || k_max < 2 && end == "end" {
            continue;
        }
        let step = &tool.recipe[(k - 1) as usize];
        if step.modules != [lp] {
            let (span, what) = if let Some(i) =
                step.modules.iter().position(|&m| m != lp).filter(|_| step.modules.contains(&lp))
            {
                let others: Vec<String> =
                    step.modules.iter().filter(|&&m| m != lp).map(|&m| format!("`{}`", tool.modules[m].name)).collect();
                (step.spans[i], format!("step {k} also lists {}", others.join(", ")))
            } else {
                (step.span, format!("step {k} is `{}`", step_text(k)))
            };
            let others: Vec<&str> =
                step.modules.iter().filter(|&&m| m != lp).map(|&m| tool.modules[m].name.as_str()).collect();
            let (it, its) = if others.len() == 1 { ("it", "its") } else { ("them", "their") };
            let others = list(&others);
            let help = match (end, step.modules.contains(&lp)) {
                ("start", true) => {
                    format!("remove {others} from this step; to visit {it}, give {it} a step of {its} own after `{lp_name} ->`")
                }
                ("start", false) => format!("begin the recipe with `{lp_name} ->`"),
                (_, true) => {
                    format!("remove {others} from this step; to visit {it}, give {it} a step of {its} own before `-> {lp_name}`")
                }
                _ => format!("end the recipe with `-> {lp_name}`"),
            };
            let message = if step.modules.contains(&lp) {
                let which = if end == "start" { "first" } else { "last" };
                format!("the {which} recipe step must be the load port `{lp_name}` alone")
            } else {
                format!("the recipe must {end} at the load port `{lp_name}`")
            };
            diags.push(Diagnostic::error(codes::check::RECIPE_ENDS, message).with_primary(span, what).with_help(help));
        }
    }
    for k in tool.segments().into_iter().flat_map(|(f, l)| f + 1..l) {
        let step = &tool.recipe[(k - 1) as usize];
        if let Some(i) = step.modules.iter().position(|&m| m == lp) {
            diags.push(
                Diagnostic::error(
                    codes::check::LOADPORT_MID_RECIPE,
                    format!("the load port `{lp_name}` is in step {k}"),
                )
                .with_primary(step.spans[i], "the load port can only be the first and the last step")
                .with_help("wafers return to the load port only when finished; remove it from this step"),
            );
        }
    }

    // Modules in no step: not worth a warning when the recipe has no
    // process step at all (that error names the real problem).
    for module in tool.modules.iter().filter(|_| processing) {
        if module.steps.is_empty() && module.kind != ModuleKind::LoadPort {
            diags.push(
                Diagnostic::warning(
                    codes::check::UNUSED_MODULE,
                    format!("{} `{}` is in no recipe step", module.kind.keyword(), module.name),
                )
                .with_primary(module.span, "no wafer ever comes here")
                .with_help("add it to a recipe step, or remove it"),
            );
        }
    }
    diags
}

/// Every module of a step can be reached from the load port and can pass
/// its wafers on towards the load port again (errors). Assumes the shape
/// that [`shape`] checks.
pub fn reach(tool: &Tool, g: &TransferGraph, src: &str) -> Diagnostics {
    let mut diags = Diagnostics::new();
    let lp = tool.loadport();
    let step_text = |k: u32| {
        let s = tool.recipe[(k - 1) as usize].span;
        src[s.start..s.end].to_string()
    };

    // The robots that pick from step `k` (Pick) or place into it (Place).
    let robots_with = |command: Command, k: u32| -> Vec<&str> {
        (0..tool.robots.len())
            .filter(|&r| {
                targets(tool, r, command).iter().any(|&m| match command {
                    Command::Pick => source_steps(tool, m).contains(&k),
                    _ => tool.modules[m].steps.contains(&k),
                })
            })
            .map(|r| tool.robots[r].name.as_str())
            .collect()
    };

    // Reachability from (load port, first step) and co-reachability to
    // (load port, last step), of each recipe.
    let mut fwd = BTreeSet::new();
    let mut bwd = BTreeSet::new();
    for (f, l) in tool.segments() {
        let mut bfs = Bfs::new(&g.graph, g.nodes[&(lp, f)]);
        while let Some(n) = bfs.next(&g.graph) {
            fwd.insert(g.graph[n]);
        }
        let rev = Reversed(&g.graph);
        let mut bfs = Bfs::new(rev, g.nodes[&(lp, l)]);
        while let Some(n) = bfs.next(rev) {
            bwd.insert(g.graph[n]);
        }
    }
    // A step no robot connects is reported by the transfer pass; report
    // per-module problems only where the step itself is connected, so one
    // mistake gives one diagnostic.
    for k in tool.segments().into_iter().flat_map(|(f, l)| f + 1..l) {
        let step = &tool.recipe[(k - 1) as usize];
        let any_reached = step.modules.iter().any(|&m| fwd.contains(&(m, k)));
        let any_leaves = step.modules.iter().any(|&m| bwd.contains(&(m, k)));
        for (i, &m) in step.modules.iter().enumerate() {
            let name = &tool.modules[m].name;
            if any_reached && !fwd.contains(&(m, k)) {
                diags.push(
                    Diagnostic::error(
                        codes::check::UNREACHABLE_MODULE,
                        format!("wafers can never reach `{name}` at step {k}"),
                    )
                    .with_primary(step.spans[i], format!("no robot places step-{} wafers into `{name}`", k - 1))
                    .with_label(tool.modules[m].span, "declared here")
                    .with_help(match robots_with(Command::Pick, k - 1).as_slice() {
                        [] => format!(
                            "give a robot that picks from step {} (`{}`) a `place into {name}` clause",
                            k - 1,
                            step_text(k - 1)
                        ),
                        rs => format!(
                            "add `{name}` to a `place into` clause of {}, which pick{} from step {} (`{}`)",
                            list(rs),
                            if rs.len() == 1 { "s" } else { "" },
                            k - 1,
                            step_text(k - 1)
                        ),
                    }),
                );
            } else if any_leaves && fwd.contains(&(m, k)) && !bwd.contains(&(m, k)) {
                diags.push(
                    Diagnostic::error(
                        codes::check::DEAD_END_MODULE,
                        format!("wafers placed into `{name}` at step {k} can never leave"),
                    )
                    .with_primary(step.spans[i], format!("no robot picks from `{name}` and places into step {}", k + 1))
                    .with_label(tool.modules[m].span, "declared here")
                    .with_help(match robots_with(Command::Place, k + 1).as_slice() {
                        [] => format!(
                            "give a robot that places into step {} (`{}`) a `pick from {name}` clause",
                            k + 1,
                            step_text(k + 1)
                        ),
                        rs => format!(
                            "add `{name}` to a `pick from` clause of {}, which place{} into step {} (`{}`)",
                            list(rs),
                            if rs.len() == 1 { "s" } else { "" },
                            k + 1,
                            step_text(k + 1)
                        ),
                    }),
                );
            }
        }
    }
    diags
}

fn list(items: &[&str]) -> String {
    let quoted: Vec<String> = items.iter().map(|s| format!("`{s}`")).collect();
    match quoted.len() {
        0 => String::new(),
        1 => quoted[0].clone(),
        n => format!("{} and {}", quoted[..n - 1].join(", "), quoted[n - 1]),
    }
}

/// `start full` puts a wafer from the load port into every module a recipe
/// step lists (semantics §3.4); with fewer wafers some modules start empty
/// (the reference runs such a tool, so it is a warning, not an error), and
/// the deadlock analysis, which starts from the full tool, proves another
/// start than the one simulated.
pub fn supply(tool: &Tool) -> Diagnostics {
    let mut d = Diagnostics::new();
    if tool.start != crate::model::StartState::Full {
        return d;
    }
    let filled = tool.modules.iter().filter(|m| m.kind != ModuleKind::LoadPort && !m.steps.is_empty()).count();
    let Some(lp) = tool.modules.iter().find(|m| m.kind == ModuleKind::LoadPort) else { return d };
    if (tool.wafers as usize) < filled {
        d.push(
            Diagnostic::warning(
                codes::check::START_FULL_SUPPLY,
                format!(
                    "`start full` fills {filled} modules, but the load port `{}` holds {} wafer{}",
                    lp.name,
                    tool.wafers,
                    if tool.wafers == 1 { "" } else { "s" }
                ),
            )
            .with_primary(
                lp.span,
                format!("{} wafer{} for {filled} modules", tool.wafers, if tool.wafers == 1 { "" } else { "s" }),
            )
            .with_help(format!(
                "the fill leaves the last modules empty, and the deadlock analysis starts from the full tool, not from \
                 that state: write `wafers {filled}` or more on `{}`, or `start empty`",
                lp.name
            )),
        );
    }
    d
}

/// A run horizon in which no wafer can finish: the earliest return to the
/// load port (the bound's, with every process at its shortest draw) comes
/// after it, so every episode of the spec's `run` block counts 0 wafers.
pub fn horizon(tool: &Tool, bound: &ctool_program::ThroughputBound) -> Diagnostics {
    let mut d = Diagnostics::new();
    let h = tool.run.horizon;
    if bound.first_done_s.is_finite() && bound.first_done_s > h {
        d.push(
            Diagnostic::warning(
                codes::check::NO_WAFER_IN_HORIZON,
                format!(
                    "no wafer can finish within the run's horizon of {h} s: the first can return at {:.1} s at the earliest",
                    bound.first_done_s
                ),
            )
            .with_primary(tool.name_span, "every episode of this tool's `run` block ends with 0 wafers")
            .with_help(format!(
                "make the horizon well longer than {:.0} s (`run {{ horizon ... }}`), or check the process and handling \
                 times and their units",
                bound.first_done_s.ceil()
            )),
        );
    }
    d
}
