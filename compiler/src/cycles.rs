//! The cycle pass: cycles of the module-transfer graph that wafers can travel
//! (re-entrant flows), reported as the full path `A -> B -> A`.
//!
//! The load port is left out: every wafer leaves it and comes back, which is
//! not a cycle that can block. A cycle is a structural hint of a possible
//! circular wait; whether the deadlock patterns really prevent one is decided
//! by the deadlock analysis, so this pass only says which patterns mention
//! the cycle's modules.

use crate::model::Tool;
use crate::transfer::TransferGraph;
use ctool_grammar::{Diagnostic, Diagnostics};
use petgraph::algo::tarjan_scc;
use petgraph::graph::{DiGraph, NodeIndex};
use std::collections::{BTreeMap, BTreeSet};

/// At most this many cycles are listed; the rest are counted.
pub const MAX_CYCLES: usize = 20;

/// A cycle of modules; the first module is repeated implicitly at the end.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Cycle {
    /// Module indices in travel order.
    pub modules: Vec<usize>,
    /// Deadlock patterns (indices) whose `full` set mentions a module of the cycle.
    pub mentioned_by: Vec<usize>,
}

/// Finds the elementary cycles (up to [`MAX_CYCLES`]) and the total count.
pub fn find(tool: &Tool, g: &TransferGraph) -> (Vec<Cycle>, usize) {
    let lp = tool.loadport();
    // Module-level graph without the load port.
    let mut mg: DiGraph<usize, ()> = DiGraph::new();
    let mut node: BTreeMap<usize, NodeIndex> = BTreeMap::new();
    let mut edges: BTreeSet<(usize, usize)> = BTreeSet::new();
    for e in g.graph.edge_indices() {
        let (a, b) = g.graph.edge_endpoints(e).expect("edge");
        let (ma, mb) = (g.graph[a].0, g.graph[b].0);
        if ma != lp && mb != lp {
            edges.insert((ma, mb));
        }
    }
    for &(a, b) in &edges {
        for m in [a, b] {
            node.entry(m).or_insert_with(|| mg.add_node(m));
        }
    }
    for &(a, b) in &edges {
        mg.add_edge(node[&a], node[&b], ());
    }
    let mut cycles = Vec::new();
    let mut total = 0usize;
    let mut sccs = tarjan_scc(&mg);
    for scc in &mut sccs {
        scc.sort_by_key(|n| mg[*n]);
    }
    sccs.sort_by_key(|scc| mg[scc[0]]);
    for scc in sccs {
        let members: BTreeSet<usize> = scc.iter().map(|n| mg[*n]).collect();
        if members.len() == 1 {
            let m = *members.iter().next().unwrap();
            if edges.contains(&(m, m)) {
                total += 1;
                if cycles.len() < MAX_CYCLES {
                    cycles.push(vec![m]);
                }
            }
            continue;
        }
        // Elementary cycles through each start, visiting only larger modules,
        // so each cycle is found once (from its smallest module).
        for &s in &members {
            let mut path = vec![s];
            let mut on_path = BTreeSet::from([s]);
            dfs(s, s, &members, &edges, &mut path, &mut on_path, &mut cycles, &mut total);
        }
    }
    let out = cycles
        .into_iter()
        .map(|modules| {
            let set: BTreeSet<usize> = modules.iter().copied().collect();
            let mentioned_by = tool
                .deadlocks
                .iter()
                .enumerate()
                .filter(|(_, d)| d.full.iter().any(|f| set.contains(&f.module)))
                .map(|(i, _)| i)
                .collect();
            Cycle { modules, mentioned_by }
        })
        .collect();
    (out, total)
}

#[allow(clippy::too_many_arguments)]
fn dfs(
    start: usize,
    at: usize,
    members: &BTreeSet<usize>,
    edges: &BTreeSet<(usize, usize)>,
    path: &mut Vec<usize>,
    on_path: &mut BTreeSet<usize>,
    out: &mut Vec<Vec<usize>>,
    total: &mut usize,
) {
    // Bound the work on pathological graphs: counting stops at a large number.
    if *total > 10_000 {
        return;
    }
    for &(a, b) in edges.range((at, 0)..=(at, usize::MAX)) {
        debug_assert_eq!(a, at);
        if !members.contains(&b) || b < start {
            continue;
        }
        if b == start {
            if path.len() > 1 || a == b {
                *total += 1;
                if out.len() < MAX_CYCLES {
                    out.push(path.clone());
                }
            }
        } else if !on_path.contains(&b) {
            path.push(b);
            on_path.insert(b);
            dfs(start, b, members, edges, path, on_path, out, total);
            on_path.remove(&b);
            path.pop();
        }
    }
}

/// Runs the pass: one warning per cycle that no deadlock pattern mentions,
/// one advice per cycle that some pattern mentions.
pub fn check(tool: &Tool, g: &TransferGraph) -> Diagnostics {
    let mut diags = Diagnostics::new();
    let (cycles, total) = find(tool, g);
    for c in &cycles {
        let mut names: Vec<&str> = c.modules.iter().map(|&m| tool.modules[m].name.as_str()).collect();
        names.push(names[0]);
        let path = names.join(" -> ");
        let mut d = if c.mentioned_by.is_empty() {
            Diagnostic::warning("ctool::check::cycle", format!("wafers can travel in a cycle: {path}"))
                .with_help("re-entrant flows can deadlock; no deadlock pattern mentions these modules: add one (`ctoolc check --suggest` will propose them once the deadlock analysis exists)")
        } else {
            let which: Vec<String> = c
                .mentioned_by
                .iter()
                .map(|&i| tool.deadlocks[i].label.as_ref().map_or(format!("#{}", i + 1), |l| format!("\"{l}\"")))
                .collect();
            let mut d = Diagnostic::warning("ctool::check::cycle", format!("wafers can travel in a cycle: {path}"))
                .with_help(format!("deadlock pattern{} {} mention{} these modules; whether they prevent a circular wait is not proved by this check", if which.len() == 1 { "" } else { "s" }, which.join(", "), if which.len() == 1 { "s" } else { "" }));
            d.severity = ctool_grammar::Severity::Advice;
            d
        };
        for (i, &m) in c.modules.iter().enumerate() {
            let label = format!("{}. {}", i + 1, tool.modules[m].name);
            d = if i == 0 {
                d.with_primary(tool.modules[m].span, label)
            } else {
                d.with_label(tool.modules[m].span, label)
            };
        }
        diags.push(d);
    }
    if total > cycles.len() {
        diags.push(
            Diagnostic::warning(
                "ctool::check::many-cycles",
                format!("{} more cycles are not listed", total - cycles.len()),
            )
            .with_primary(tool.name_span, format!("{total} cycles in all"))
            .with_help("the recipe visits the same modules many times; check that this is intended"),
        );
    }
    diags
}
