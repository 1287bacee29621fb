//! The flow pass: the recipe starts and ends at the load port, every module it
//! names can be reached by a wafer from the load port and can send it on
//! towards the load port again, and every module serves some step.

use crate::model::{ModuleKind, Tool};
use crate::transfer::TransferGraph;
use ctool_grammar::{Diagnostic, Diagnostics};
use petgraph::visit::{Bfs, Reversed};
use std::collections::BTreeSet;

/// Runs the pass.
pub fn check(tool: &Tool, g: &TransferGraph, src: &str) -> Diagnostics {
    let mut diags = Diagnostics::new();
    let lp = tool.loadport();
    let k_max = tool.recipe.len() as u32;
    let recipe_span = tool.recipe.first().map(|s| s.span.join(tool.recipe.last().unwrap().span));
    let step_text = |k: u32| {
        let s = tool.recipe[(k - 1) as usize].span;
        src[s.start..s.end].to_string()
    };
    let lp_name = &tool.modules[lp].name;
    let mut shape_ok = true;

    if tool.recipe.len() < 3 {
        diags.push(
            Diagnostic::error("ctool::check::recipe-too-short", "the recipe has no process step")
                .with_primary(recipe_span.unwrap_or(tool.name_span), format!("{} step{}", tool.recipe.len(), if tool.recipe.len() == 1 { "" } else { "s" }))
                .with_help(format!("a recipe runs from the load port through at least one module back to it: `{lp_name} -> ... -> {lp_name}`")),
        );
        shape_ok = false;
    }
    for (end, k) in [("start", 1u32), ("end", k_max)] {
        if k == 0 || tool.recipe.len() < 2 && end == "end" {
            continue;
        }
        let step = &tool.recipe[(k - 1) as usize];
        if step.modules != [lp] {
            let what = if step.modules.contains(&lp) {
                format!("step {k} also lists other modules")
            } else {
                format!("step {k} is `{}`", step_text(k))
            };
            diags.push(
                Diagnostic::error(
                    "ctool::check::recipe-ends",
                    format!("the recipe must {end} at the load port `{lp_name}`"),
                )
                .with_primary(step.span, what)
                .with_help(if end == "start" {
                    format!("begin the recipe with `{lp_name} ->`")
                } else {
                    format!("end the recipe with `-> {lp_name}`")
                }),
            );
            shape_ok = false;
        }
    }
    for k in 2..k_max {
        let step = &tool.recipe[(k - 1) as usize];
        if let Some(i) = step.modules.iter().position(|&m| m == lp) {
            diags.push(
                Diagnostic::error(
                    "ctool::check::loadport-mid-recipe",
                    format!("the load port `{lp_name}` is in step {k}"),
                )
                .with_primary(step.spans[i], "the load port can only be the first and the last step")
                .with_help("wafers return to the load port only when finished; remove it from this step"),
            );
            shape_ok = false;
        }
    }

    for (m, module) in tool.modules.iter().enumerate() {
        if module.steps.is_empty() && module.kind != ModuleKind::LoadPort {
            diags.push(
                Diagnostic::warning(
                    "ctool::check::unused-module",
                    format!("{} `{}` is in no recipe step", module.kind.keyword(), module.name),
                )
                .with_primary(module.span, "no wafer ever comes here")
                .with_help("add it to a recipe step, or remove it"),
            );
        }
        let _ = m;
    }
    if !shape_ok {
        return diags;
    }

    // Reachability from (load port, 1) and co-reachability to (load port, K).
    let start = g.nodes[&(lp, 1)];
    let goal = g.nodes[&(lp, k_max)];
    let mut fwd = BTreeSet::new();
    let mut bfs = Bfs::new(&g.graph, start);
    while let Some(n) = bfs.next(&g.graph) {
        fwd.insert(g.graph[n]);
    }
    let mut bwd = BTreeSet::new();
    let rev = Reversed(&g.graph);
    let mut bfs = Bfs::new(rev, goal);
    while let Some(n) = bfs.next(rev) {
        bwd.insert(g.graph[n]);
    }
    // A step no robot connects is reported by the transfer pass; report
    // per-module problems only where the step itself is connected, so one
    // mistake gives one diagnostic.
    for k in 2..k_max {
        let step = &tool.recipe[(k - 1) as usize];
        let any_reached = step.modules.iter().any(|&m| fwd.contains(&(m, k)));
        let any_leaves = step.modules.iter().any(|&m| bwd.contains(&(m, k)));
        for (i, &m) in step.modules.iter().enumerate() {
            let name = &tool.modules[m].name;
            if any_reached && !fwd.contains(&(m, k)) {
                diags.push(
                    Diagnostic::error(
                        "ctool::check::unreachable-module",
                        format!("wafers can never reach `{name}` at step {k}"),
                    )
                    .with_primary(step.spans[i], format!("no robot places step-{} wafers into `{name}`", k - 1))
                    .with_label(tool.modules[m].span, "declared here")
                    .with_help(format!(
                        "give a robot that picks from step {} (`{}`) a `place into {name}` clause",
                        k - 1,
                        step_text(k - 1)
                    )),
                );
            } else if any_leaves && fwd.contains(&(m, k)) && !bwd.contains(&(m, k)) {
                diags.push(
                    Diagnostic::error(
                        "ctool::check::dead-end-module",
                        format!("wafers placed into `{name}` at step {k} can never leave"),
                    )
                    .with_primary(step.spans[i], format!("no robot picks from `{name}` and places into step {}", k + 1))
                    .with_label(tool.modules[m].span, "declared here")
                    .with_help(format!(
                        "give a robot that places into step {} (`{}`) a `pick from {name}` clause",
                        k + 1,
                        step_text(k + 1)
                    )),
                );
            }
        }
    }
    diags
}
