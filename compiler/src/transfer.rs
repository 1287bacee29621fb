//! The transfer graph: which wafer moves the robots can make.
//!
//! Nodes are `(module, step)` pairs: a wafer that sits in `module` at recipe
//! step `step`. There is an edge `(M, k) -> (N, k + 1)` for every robot that
//! can pick from `M` and place into `N` (semantics §3.2: a place needs the
//! wafer's next step to be one that `N` serves; a pick has no step test).
//! This pass reports recipe steps that no robot connects (errors) and reach
//! clauses that no wafer can ever use (warnings).

use crate::model::{Command, ModuleKind, Tool};
use ctool_grammar::ast::Span;
use ctool_grammar::{Diagnostic, Diagnostics};
use indexmap::IndexMap;
use petgraph::graph::{DiGraph, NodeIndex};
use std::collections::{BTreeMap, BTreeSet};

/// The transfer graph of a tool.
#[derive(Debug, Clone)]
pub struct TransferGraph {
    /// Node weight `(module, step)`; edge weight: the robots that can make the move.
    pub graph: DiGraph<(usize, u32), Vec<usize>>,
    /// Node of each `(module, step)`.
    pub nodes: BTreeMap<(usize, u32), NodeIndex>,
    /// Number of recipe steps.
    pub steps: u32,
}

impl TransferGraph {
    /// Builds the graph of a resolved tool.
    pub fn build(tool: &Tool) -> Self {
        let k_max = tool.recipe.len() as u32;
        let mut graph = DiGraph::new();
        let mut nodes = BTreeMap::new();
        for (m, module) in tool.modules.iter().enumerate() {
            for &k in &module.steps {
                nodes.insert((m, k), graph.add_node((m, k)));
            }
        }
        let mut edges: BTreeMap<(NodeIndex, NodeIndex), Vec<usize>> = BTreeMap::new();
        for r in 0..tool.robots.len() {
            let picks = targets(tool, r, Command::Pick);
            let places = targets(tool, r, Command::Place);
            for &m in &picks {
                for &k in source_steps(tool, m, k_max).iter() {
                    for &n in &places {
                        if tool.modules[n].steps.contains(&(k + 1)) {
                            let e = edges.entry((nodes[&(m, k)], nodes[&(n, k + 1)])).or_default();
                            if !e.contains(&r) {
                                e.push(r);
                            }
                        }
                    }
                }
            }
        }
        for ((a, b), robots) in edges {
            graph.add_edge(a, b, robots);
        }
        TransferGraph { graph, nodes, steps: k_max }
    }

    /// Robots that can move a wafer from some module of step `k` to some
    /// module of step `k + 1`.
    pub fn robots_between(&self, k: u32) -> BTreeSet<usize> {
        let mut out = BTreeSet::new();
        for e in self.graph.edge_indices() {
            let (a, _) = self.graph.edge_endpoints(e).expect("edge");
            if self.graph[a].1 == k {
                out.extend(self.graph[e].iter().copied());
            }
        }
        out
    }
}

/// Modules that robot `r` has `command` actions on, in action order.
pub fn targets(tool: &Tool, r: usize, command: Command) -> Vec<usize> {
    let mut out = Vec::new();
    for a in &tool.actions[tool.robots[r].actions.clone()] {
        if a.command == command {
            if let Some(t) = a.target {
                if !out.contains(&t) {
                    out.push(t);
                }
            }
        }
    }
    out
}

/// The steps a wafer picked from `m` can be at: the load port only hands out
/// unprocessed wafers (step 1); other modules hold wafers at any of their
/// steps except the last step of the recipe.
pub fn source_steps(tool: &Tool, m: usize, k_max: u32) -> Vec<u32> {
    if tool.modules[m].kind == ModuleKind::LoadPort {
        return if tool.modules[m].steps.contains(&1) { vec![1] } else { Vec::new() };
    }
    tool.modules[m].steps.iter().copied().filter(|&k| k < k_max).collect()
}

fn step_text(src: &str, tool: &Tool, k: u32) -> String {
    let s = tool.recipe[(k - 1) as usize].span;
    src[s.start..s.end].to_string()
}

/// Runs the pass: errors for unconnected recipe steps, warnings for unusable
/// reach clauses.
pub fn check(tool: &Tool, g: &TransferGraph, src: &str) -> Diagnostics {
    let mut diags = Diagnostics::new();
    let k_max = g.steps;
    for k in 1..k_max {
        if !g.robots_between(k).is_empty() {
            continue;
        }
        let from = &tool.recipe[(k - 1) as usize];
        let to = &tool.recipe[k as usize];
        // Robots that come closest: those that serve one side of the move.
        let mut pickers = Vec::new();
        let mut placers = Vec::new();
        for (r, robot) in tool.robots.iter().enumerate() {
            let picks = targets(tool, r, Command::Pick);
            let places = targets(tool, r, Command::Place);
            if picks.iter().any(|m| source_steps(tool, *m, k_max).contains(&k)) {
                pickers.push(robot.name.as_str());
            }
            if places.iter().any(|n| tool.modules[*n].steps.contains(&(k + 1))) {
                placers.push(robot.name.as_str());
            }
        }
        let from_text = step_text(src, tool, k);
        let to_text = step_text(src, tool, k + 1);
        let mut help = String::new();
        if let Some(r) = pickers.first() {
            help = format!(
                "`{r}` already picks from step {k}; give it `place into {to_text}`, or give another robot both clauses"
            );
        } else if let Some(r) = placers.first() {
            help = format!(
                "`{r}` already places into step {}; give it `pick from {from_text}`, or give another robot both clauses",
                k + 1
            );
        }
        if help.is_empty() {
            help = format!("give one robot `pick from {from_text}` and `place into {to_text}`");
        }
        let closest = match (pickers.is_empty(), placers.is_empty()) {
            (true, true) => "no robot picks from the first or places into the second".to_string(),
            _ => {
                let mut parts = Vec::new();
                if !pickers.is_empty() {
                    parts.push(format!(
                        "{} pick{} from step {k}",
                        list(&pickers),
                        if pickers.len() == 1 { "s" } else { "" }
                    ));
                }
                if !placers.is_empty() {
                    parts.push(format!(
                        "{} place{} into step {}",
                        list(&placers),
                        if placers.len() == 1 { "s" } else { "" },
                        k + 1
                    ));
                }
                parts.join("; ")
            }
        };
        diags.push(
            Diagnostic::error(
                "ctool::check::unserved-step",
                format!("no robot can move wafers from step {k} (`{from_text}`) to step {} (`{to_text}`)", k + 1),
            )
            .with_primary(to.span, format!("step {} is never reached: {closest}", k + 1))
            .with_label(from.span, format!("step {k}"))
            .with_help(help),
        );
    }

    // Unusable actions, one warning per (robot, command, pattern).
    let mut unused: IndexMap<(usize, Command, Span), Vec<usize>> = IndexMap::new();
    for (r, _) in tool.robots.iter().enumerate() {
        let picks = targets(tool, r, Command::Pick);
        let places = targets(tool, r, Command::Place);
        for a in &tool.actions[tool.robots[r].actions.clone()] {
            let Some(m) = a.target else { continue };
            let usable = match a.command {
                Command::Pick => source_steps(tool, m, k_max)
                    .iter()
                    .any(|k| places.iter().any(|n| tool.modules[*n].steps.contains(&(k + 1)))),
                Command::Place => tool.modules[m]
                    .steps
                    .iter()
                    .any(|&k| k > 1 && picks.iter().any(|p| source_steps(tool, *p, k_max).contains(&(k - 1)))),
                _ => true,
            };
            if !usable {
                let e = unused.entry((r, a.command, a.span)).or_default();
                if !e.contains(&m) {
                    e.push(m);
                }
            }
        }
    }
    for ((r, command, span), modules) in unused {
        let robot = &tool.robots[r].name;
        let names: Vec<&str> = modules.iter().map(|&m| tool.modules[m].name.as_str()).collect();
        let (msg, help) = match command {
            Command::Pick => (
                format!("`{robot}` can pick from {} but can place those wafers nowhere", list(&names)),
                "add a `place into` clause for the step that follows, or remove the target from this clause",
            ),
            _ => (
                format!("`{robot}` can place into {} but never holds a wafer that may go there", list(&names)),
                "add a `pick from` clause for the step that precedes, or remove the target from this clause",
            ),
        };
        diags.push(
            Diagnostic::warning("ctool::check::unused-action", msg)
                .with_primary(span, "no wafer can use these actions")
                .with_help(help),
        );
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
