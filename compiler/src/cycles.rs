//! The cycle pass: cycles of the module-transfer graph that wafers can travel
//! (re-entrant flows), reported as full paths `A -> B -> A`.
//!
//! One diagnostic per strongly connected component of the graph: its
//! shortest cycle in the message and labels, its other elementary cycles
//! (up to [`MAX_CYCLES`]) and their count in the help. A re-entrant recipe
//! typically has many cycles through the same few modules; one diagnostic
//! per cycle would bury the point.
//!
//! The load port is left out: every wafer leaves it and comes back, which is
//! not a cycle that can block. A cycle is a structural hint of a possible
//! circular wait; whether the deadlock patterns really prevent one is decided
//! by the deadlock analysis, so this pass only says which patterns mention
//! the cycle's modules.

use crate::codes;
use crate::model::Tool;
use crate::transfer::TransferGraph;
use ctool_grammar::{Diagnostic, Diagnostics};
use petgraph::algo::tarjan_scc;
use petgraph::graph::{DiGraph, NodeIndex};
use std::collections::{BTreeMap, BTreeSet};

/// At most this many cycles are listed; the rest are counted.
pub const MAX_CYCLES: usize = 20;

/// Counting the elementary cycles of one component stops after this many.
pub const COUNT_LIMIT: usize = 10_000;

/// A cycle of modules; the first module is repeated implicitly at the end.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Cycle {
    /// Module indices in travel order.
    pub modules: Vec<usize>,
    /// Deadlock patterns (indices) whose `full` set mentions a module of the cycle.
    pub mentioned_by: Vec<usize>,
}

/// A strongly connected component of the module-transfer graph that holds
/// at least one cycle.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Component {
    /// Its modules, in declaration order.
    pub modules: Vec<usize>,
    /// Its shortest cycle in travel order, starting at its first module in
    /// declaration order; among cycles of the same length, the one that
    /// starts at the earliest module, then the one found first.
    pub shortest: Vec<usize>,
    /// Its elementary cycles (up to [`MAX_CYCLES`]), each starting at its
    /// first module in declaration order, in the order found.
    pub cycles: Vec<Vec<usize>>,
    /// How many elementary cycles it has; counting stops above [`COUNT_LIMIT`].
    pub total: usize,
    /// Deadlock patterns (indices) whose `full` set mentions a module of the component.
    pub mentioned_by: Vec<usize>,
}

impl Component {
    /// True when [`total`](Self::total) is a lower bound.
    pub fn count_stopped(&self) -> bool {
        self.total > COUNT_LIMIT
    }
}

/// The module-level transfer graph without the load port: `(from, to)` pairs.
fn module_edges(tool: &Tool, g: &TransferGraph) -> BTreeSet<(usize, usize)> {
    let lp = tool.loadport();
    let mut edges = BTreeSet::new();
    for e in g.graph.edge_indices() {
        let (a, b) = g.graph.edge_endpoints(e).expect("edge");
        let (ma, mb) = (g.graph[a].0, g.graph[b].0);
        if ma != lp && mb != lp {
            edges.insert((ma, mb));
        }
    }
    edges
}

fn mentioned_by(tool: &Tool, modules: &[usize]) -> Vec<usize> {
    let set: BTreeSet<usize> = modules.iter().copied().collect();
    tool.deadlocks
        .iter()
        .enumerate()
        .filter(|(_, d)| d.full.iter().any(|f| set.contains(&f.module)))
        .map(|(i, _)| i)
        .collect()
}

/// The strongly connected components that hold a cycle, ordered by their
/// first module.
pub fn components(tool: &Tool, g: &TransferGraph) -> Vec<Component> {
    let edges = module_edges(tool, g);
    let mut mg: DiGraph<usize, ()> = DiGraph::new();
    let mut node: BTreeMap<usize, NodeIndex> = BTreeMap::new();
    for &(a, b) in &edges {
        for m in [a, b] {
            node.entry(m).or_insert_with(|| mg.add_node(m));
        }
    }
    for &(a, b) in &edges {
        mg.add_edge(node[&a], node[&b], ());
    }
    let mut sccs: Vec<Vec<usize>> = tarjan_scc(&mg)
        .into_iter()
        .map(|scc| {
            let mut v: Vec<usize> = scc.iter().map(|n| mg[*n]).collect();
            v.sort_unstable();
            v
        })
        .collect();
    sccs.sort();
    let mut out = Vec::new();
    for modules in sccs {
        let members: BTreeSet<usize> = modules.iter().copied().collect();
        if members.len() == 1 && !edges.contains(&(modules[0], modules[0])) {
            continue;
        }
        // Elementary cycles through each start, visiting only later modules,
        // so each cycle is found once (from its first module).
        let mut cycles = Vec::new();
        let mut total = 0usize;
        for &s in &members {
            let mut path = vec![s];
            let mut on_path = BTreeSet::from([s]);
            dfs(s, s, &members, &edges, &mut path, &mut on_path, &mut cycles, &mut total);
        }
        let shortest = shortest_cycle(&members, &edges);
        out.push(Component { mentioned_by: mentioned_by(tool, &modules), modules, shortest, cycles, total });
    }
    out
}

/// The shortest cycle of a strongly connected component (breadth-first from
/// each member in order; the first shortest wins).
fn shortest_cycle(members: &BTreeSet<usize>, edges: &BTreeSet<(usize, usize)>) -> Vec<usize> {
    let mut best: Option<Vec<usize>> = None;
    for &s in members {
        // Only cycles whose first module is `s`: visit later modules only.
        let mut parent: BTreeMap<usize, usize> = BTreeMap::new();
        let mut queue = std::collections::VecDeque::from([s]);
        let mut found = None;
        'bfs: while let Some(at) = queue.pop_front() {
            for &(_, b) in edges.range((at, 0)..=(at, usize::MAX)) {
                if !members.contains(&b) || b < s {
                    continue;
                }
                if b == s {
                    found = Some(at);
                    break 'bfs;
                }
                if b != s && !parent.contains_key(&b) {
                    parent.insert(b, at);
                    queue.push_back(b);
                }
            }
        }
        let Some(last) = found else { continue };
        let mut path = vec![last];
        while *path.last().unwrap() != s {
            let p = parent[path.last().unwrap()];
            path.push(p);
        }
        path.reverse();
        if best.as_ref().is_none_or(|b| path.len() < b.len()) {
            best = Some(path);
        }
    }
    best.expect("a component with a cycle")
}

/// Finds the elementary cycles of every component (up to [`MAX_CYCLES`] in
/// all) and their total count.
pub fn find(tool: &Tool, g: &TransferGraph) -> (Vec<Cycle>, usize) {
    let mut cycles = Vec::new();
    let mut total = 0;
    for c in components(tool, g) {
        total += c.total;
        for modules in c.cycles {
            if cycles.len() < MAX_CYCLES {
                let mentioned_by = mentioned_by(tool, &modules);
                cycles.push(Cycle { modules, mentioned_by });
            }
        }
    }
    (cycles, total)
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
    if *total > COUNT_LIMIT {
        return;
    }
    for &(a, b) in edges.range((at, 0)..=(at, usize::MAX)) {
        debug_assert_eq!(a, at);
        if !members.contains(&b) || b < start {
            continue;
        }
        if b == start {
            *total += 1;
            if out.len() < MAX_CYCLES {
                out.push(path.clone());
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

/// `A -> B -> A`.
fn path_text(tool: &Tool, modules: &[usize]) -> String {
    let mut names: Vec<&str> = modules.iter().map(|&m| tool.modules[m].name.as_str()).collect();
    names.push(names[0]);
    names.join(" -> ")
}

/// Runs the pass: for each strongly connected component with a cycle, a
/// warning when no deadlock pattern mentions its modules, an advice when
/// some pattern does.
pub fn check(tool: &Tool, g: &TransferGraph) -> Diagnostics {
    let mut diags = Diagnostics::new();
    // Synthesised masks keep every cycle from closing into a deadlock
    // (proved by the deadlock analysis): no advice to write patterns.
    if tool.deadlock_auto.is_some() {
        return diags;
    }
    for c in components(tool, g) {
        let message = format!("wafers can travel in a cycle: {}", path_text(tool, &c.shortest));
        let mut help = if c.mentioned_by.is_empty() {
            "re-entrant flows can deadlock, and no deadlock pattern mentions these modules; add one that forbids \
             the pick that would close the cycle (docs/language.md, section 8)"
                .to_string()
        } else {
            let which: Vec<String> = c
                .mentioned_by
                .iter()
                .map(|&i| tool.deadlocks[i].label.as_ref().map_or(format!("#{}", i + 1), |l| format!("\"{l}\"")))
                .collect();
            let one = which.len() == 1;
            format!(
                "deadlock pattern{} {} mention{} these modules; whether {} a circular wait is not proved by this check",
                if one { "" } else { "s" },
                which.join(", "),
                if one { "s" } else { "" },
                if one { "it prevents" } else { "they prevent" },
            )
        };
        if c.total > 1 {
            let others: Vec<&Vec<usize>> = c.cycles.iter().filter(|p| **p != c.shortest).collect();
            let count = if c.count_stopped() { format!("more than {COUNT_LIMIT}") } else { c.total.to_string() };
            let names: Vec<&str> = c.modules.iter().map(|&m| tool.modules[m].name.as_str()).collect();
            let listed = if c.total - 1 > others.len() {
                format!("here are {} others", others.len())
            } else {
                "the others are".to_string()
            };
            help.push_str(&format!("\n{} form {count} cycles; the shortest is shown above, {listed}:", list(&names)));
            for p in &others {
                help.push_str(&format!("\n  {}", path_text(tool, p)));
            }
            if c.total - 1 > others.len() {
                let rest = c.total - 1 - others.len();
                let rest = if c.count_stopped() { "many".to_string() } else { rest.to_string() };
                help.push_str(&format!("\n  ... and {rest} more"));
            }
        }
        let mut d = Diagnostic::warning(codes::check::CYCLE, message).with_help(help);
        if !c.mentioned_by.is_empty() {
            d.severity = ctool_grammar::Severity::Advice;
        }
        for (i, &m) in c.shortest.iter().enumerate() {
            let label = format!("{}. {}", i + 1, tool.modules[m].name);
            d = if i == 0 {
                d.with_primary(tool.modules[m].span, label)
            } else {
                d.with_label(tool.modules[m].span, label)
            };
        }
        // Where each pattern that mentions the component does so.
        for &i in &c.mentioned_by {
            if let Some(f) = tool.deadlocks[i].full.iter().find(|f| c.modules.contains(&f.module)) {
                d = d.with_label(f.span, "mentioned by this deadlock pattern");
            }
        }
        diags.push(d);
    }
    diags
}

/// `` `A`, `B` and `C` ``.
fn list(items: &[&str]) -> String {
    let quoted: Vec<String> = items.iter().map(|s| format!("`{s}`")).collect();
    match quoted.len() {
        0 => String::new(),
        1 => quoted[0].clone(),
        n => format!("{} and {}", quoted[..n - 1].join(", "), quoted[n - 1]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tool(recipe: &str) -> Tool {
        let src = format!(
            "tool t {{
                handling 1 s
                loadport LP at (0, 0, 0)
                module A.1 at (1000, 0, 0) process 20 s
                module A.2 at (1000, 500, 0) process 20 s
                buffer C at (1200, 0, 0) process 5 s
                module B at (2000, 0, 0) process 20 s
                buffer D at (2200, 0, 0) process 5 s
                robot R arms 2 speed 1000 mm/s at (500, 0, 0) {{
                    pick from LP, A.*, B, C, D
                    place into LP, A.*, B, C, D
                }}
                recipe {recipe}
            }}"
        );
        crate::pipeline::check_source(&src).expect("valid").tool
    }

    fn names(t: &Tool, ms: &[usize]) -> Vec<String> {
        ms.iter().map(|&m| t.modules[m].name.clone()).collect()
    }

    #[test]
    fn one_component_per_scc_with_its_shortest_cycle() {
        let t = tool("LP -> A.* -> C -> A.* -> LP");
        let g = TransferGraph::build(&t);
        let cs = components(&t, &g);
        assert_eq!(cs.len(), 1);
        let c = &cs[0];
        assert_eq!(names(&t, &c.modules), ["A.1", "A.2", "C"]);
        assert_eq!(names(&t, &c.shortest), ["A.1", "C"]);
        // A.1 -> C -> A.1 and A.2 -> C -> A.2; A.1 -> C -> A.2 -> C -> A.1 repeats `C`.
        assert_eq!(c.total, 2);
        assert_eq!(c.cycles.len(), 2);
        // `find` still lists every elementary cycle.
        let (cycles, total) = find(&t, &g);
        assert_eq!(total, 2);
        assert_eq!(cycles.iter().map(|c| names(&t, &c.modules)).collect::<Vec<_>>(), [["A.1", "C"], ["A.2", "C"]]);
        assert_eq!(check(&t, &g).len(), 1);
    }

    #[test]
    fn separate_loops_are_separate_components() {
        let t = tool("LP -> A.1 -> C -> A.1 -> B -> D -> B -> LP");
        let g = TransferGraph::build(&t);
        let cs = components(&t, &g);
        assert_eq!(cs.iter().map(|c| names(&t, &c.shortest)).collect::<Vec<_>>(), [["A.1", "C"], ["B", "D"]]);
        let d = check(&t, &g);
        assert_eq!(d.len(), 2);
        assert!(d.iter().all(|d| d.severity == ctool_grammar::Severity::Warning));
    }

    #[test]
    fn a_module_in_two_consecutive_steps_is_a_self_loop() {
        let t = tool("LP -> B -> B -> LP");
        let g = TransferGraph::build(&t);
        let cs = components(&t, &g);
        assert_eq!(cs.len(), 1);
        assert_eq!(names(&t, &cs[0].shortest), ["B"]);
        assert_eq!(cs[0].total, 1);
        let d = check(&t, &g);
        assert_eq!(d.0[0].message, "wafers can travel in a cycle: B -> B");
        assert!(!d.0[0].help.as_ref().unwrap().contains("form"), "one cycle: no list");
    }

    #[test]
    fn no_reentry_no_cycle() {
        let t = tool("LP -> A.* -> C -> B -> LP");
        let g = TransferGraph::build(&t);
        assert!(components(&t, &g).is_empty());
        assert!(check(&t, &g).is_empty());
    }
}
