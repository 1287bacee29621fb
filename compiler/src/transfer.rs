//! The transfer graph: which wafer moves the robots can make.
//!
//! Nodes are `(module, step)` pairs: a wafer that sits in `module` at recipe
//! step `step`. There is an edge `(M, k) -> (N, k + 1)` for every robot that
//! can pick from `M` and place into `N` (semantics §3.2: a place needs the
//! wafer's next step to be one that `N` serves; a pick has no step test).
//! This pass reports recipe steps that no robot connects (errors) and reach
//! clauses that no wafer can ever use (warnings).

use crate::codes;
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
            // Place targets by the step they serve, so the loop below visits
            // edges only (not every pick x place pair).
            let mut places_by_step: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
            for n in targets(tool, r, Command::Place) {
                for &k in &tool.modules[n].steps {
                    places_by_step.entry(k).or_default().push(n);
                }
            }
            for &m in &picks {
                for &k in source_steps(tool, m).iter() {
                    for &n in places_by_step.get(&(k + 1)).map_or(&[][..], Vec::as_slice) {
                        let e = edges.entry((nodes[&(m, k)], nodes[&(n, k + 1)])).or_default();
                        // Robots come in order, so a repeat is the last one.
                        if e.last() != Some(&r) {
                            e.push(r);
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
    let mut seen = vec![false; tool.modules.len()];
    for a in &tool.actions[tool.robots[r].actions.clone()] {
        if a.command == command {
            if let Some(t) = a.target {
                if !std::mem::replace(&mut seen[t], true) {
                    out.push(t);
                }
            }
        }
    }
    out
}

/// The steps a wafer picked from `m` can be at: the load port only hands out
/// unprocessed wafers (the first step of a recipe); other modules hold
/// wafers at any of their steps except the last step of a recipe.
pub fn source_steps(tool: &Tool, m: usize) -> Vec<u32> {
    let lp = tool.modules[m].kind == ModuleKind::LoadPort;
    tool.modules[m]
        .steps
        .iter()
        .copied()
        .filter(|&k| if lp { tool.is_first_step(k) } else { !tool.is_last_step(k) })
        .collect()
}

fn step_text(src: &str, tool: &Tool, k: u32) -> String {
    let s = tool.recipe[(k - 1) as usize].span;
    src[s.start..s.end].to_string()
}

/// Step `k` as the targets of a reach clause: `[PM.*, Etch]` is `PM.*, Etch`.
fn step_targets(src: &str, tool: &Tool, k: u32) -> String {
    let t = step_text(src, tool, k);
    t.strip_prefix('[').and_then(|t| t.strip_suffix(']')).map_or(t.clone(), |t| t.trim().to_string())
}

/// The robots that can move a wafer out of `(m, k)` (to any module of step
/// `k + 1`), in robot order.
fn movers_from(g: &TransferGraph, m: usize, k: u32) -> BTreeSet<usize> {
    let Some(&n) = g.nodes.get(&(m, k)) else { return BTreeSet::new() };
    g.graph.edges(n).flat_map(|e| e.weight().iter().copied()).collect()
}

/// The robots that can move a wafer into `(m, k)` (from any module of step
/// `k - 1`), in robot order.
fn movers_into(g: &TransferGraph, m: usize, k: u32) -> BTreeSet<usize> {
    let Some(&n) = g.nodes.get(&(m, k)) else { return BTreeSet::new() };
    g.graph.edges_directed(n, petgraph::Direction::Incoming).flat_map(|e| e.weight().iter().copied()).collect()
}

/// Runs the pass: errors for unconnected recipe steps, warnings for unusable
/// reach clauses. A clause that is unusable only because of an unconnected
/// step (a pick from step k, a place into step k + 1, when no robot connects
/// k and k + 1) gets no warning: the step's error already explains it.
pub fn check(tool: &Tool, g: &TransferGraph, src: &str) -> Diagnostics {
    let mut diags = Diagnostics::new();
    // A robot that can do nothing, where recipe steps are unserved, is their
    // likely cause: one error at the robot, not one per step. (A robot
    // with nothing to do beside robots that serve every step is allowed.)
    let any_unserved = tool.transitions().into_iter().any(|k| g.robots_between(k).is_empty());
    let idle: Vec<&crate::model::Robot> = tool
        .robots
        .iter()
        .filter(|r| any_unserved && tool.actions[r.actions.clone()].iter().all(|a| a.command == Command::NoOp))
        .collect();
    for r in &idle {
        diags.push(
            Diagnostic::error(
                codes::check::IDLE_ROBOT,
                format!("robot `{}` can do nothing: its body has no `pick`, `place` or `move`", r.name),
            )
            .with_primary(r.span, "no reach clause")
            .with_help(format!(
                "say what `{}` reaches, e.g. `pick arm 1 from LP, PM.*`, `place arm 1 into LP, PM.*` and `move to LP, \
                 PM.*`, or remove it (the recipe steps are checked once it has a body)",
                r.name
            )),
        );
    }
    let mut unserved = BTreeSet::new();
    for k in tool.transitions() {
        if !g.robots_between(k).is_empty() {
            continue;
        }
        if !idle.is_empty() {
            unserved.insert(k);
            continue;
        }
        unserved.insert(k);
        let from = &tool.recipe[(k - 1) as usize];
        let to = &tool.recipe[k as usize];
        // Robots that come closest: those that serve one side of the move.
        let mut pickers = Vec::new();
        let mut placers = Vec::new();
        for (r, robot) in tool.robots.iter().enumerate() {
            let picks = targets(tool, r, Command::Pick);
            let places = targets(tool, r, Command::Place);
            if picks.iter().any(|m| source_steps(tool, *m).contains(&k)) {
                pickers.push(robot.name.as_str());
            }
            if places.iter().any(|n| tool.modules[*n].steps.contains(&(k + 1))) {
                placers.push(robot.name.as_str());
            }
        }
        let from_text = step_text(src, tool, k);
        let to_text = step_text(src, tool, k + 1);
        let (from_targets, to_targets) = (step_targets(src, tool, k), step_targets(src, tool, k + 1));
        let help = match (pickers.first(), placers.first()) {
            (Some(p), Some(q)) if pickers.len() == 1 && placers.len() == 1 && p != q => format!(
                "give `{q}` `pick from {from_targets}`, or `{p}` `place into {to_targets}`, so that one robot makes the whole move"
            ),
            (Some(p), _) => format!(
                "`{p}` already picks from step {k}; give it `place into {to_targets}`, or give another robot both clauses"
            ),
            (None, Some(q)) => format!(
                "`{q}` already places into step {}; give it `pick from {from_targets}`, or give another robot both clauses",
                k + 1
            ),
            (None, None) => format!("give one robot `pick from {from_targets}` and `place into {to_targets}`"),
        };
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
                codes::check::UNSERVED_STEP,
                format!("no robot can move wafers from step {k} (`{from_text}`) to step {} (`{to_text}`)", k + 1),
            )
            .with_primary(to.span, format!("step {} is never reached: {closest}", k + 1))
            .with_label(from.span, format!("step {k}"))
            .with_help(help),
        );
    }

    // Unusable actions, one warning per (robot, command, pattern): `all`
    // holds every module the pattern gives the robot, `unused` those no
    // wafer can use.
    struct Group {
        all: Vec<usize>,
        unused: Vec<usize>,
        seen: BTreeSet<usize>,
        unused_set: BTreeSet<usize>,
    }
    let mut groups: IndexMap<(usize, Command, Span), Group> = IndexMap::new();
    for (r, _) in tool.robots.iter().enumerate() {
        // The steps this robot can pick wafers at, and the steps its places
        // serve: sets, so each action is checked in O(log n).
        let pick_steps: BTreeSet<u32> =
            targets(tool, r, Command::Pick).into_iter().flat_map(|p| source_steps(tool, p)).collect();
        let place_steps: BTreeSet<u32> =
            targets(tool, r, Command::Place).into_iter().flat_map(|n| tool.modules[n].steps.iter().copied()).collect();
        for a in &tool.actions[tool.robots[r].actions.clone()] {
            let Some(m) = a.target else { continue };
            let (usable, explained) = match a.command {
                Command::Pick => {
                    let steps = source_steps(tool, m);
                    let usable = steps.iter().any(|k| place_steps.contains(&(k + 1)));
                    (usable, steps.iter().any(|k| unserved.contains(k)))
                }
                Command::Place => {
                    let steps: Vec<u32> = tool.modules[m].steps.iter().copied().filter(|&k| k > 1).collect();
                    let usable = steps.iter().any(|&k| pick_steps.contains(&(k - 1)));
                    (usable, steps.iter().any(|k| unserved.contains(&(k - 1))))
                }
                _ => continue,
            };
            let e = groups.entry((r, a.command, a.span)).or_insert(Group {
                all: Vec::new(),
                unused: Vec::new(),
                seen: BTreeSet::new(),
                unused_set: BTreeSet::new(),
            });
            if e.seen.insert(m) {
                e.all.push(m);
            }
            if !usable && !explained && e.unused_set.insert(m) {
                e.unused.push(m);
            }
        }
    }
    for ((r, command, span), group) in groups {
        if group.unused.is_empty() {
            continue;
        }
        let robot = &tool.robots[r].name;
        let names: Vec<&str> = group.unused.iter().map(|&m| tool.modules[m].name.as_str()).collect();
        let written = &src[span.start..span.end];
        let kept: Vec<&str> = group
            .all
            .iter()
            .filter(|m| !group.unused_set.contains(m))
            .map(|&m| tool.modules[m].name.as_str())
            .collect();
        let fix = if written.contains('*') && !kept.is_empty() {
            format!("replace `{written}` with {}", list(&kept))
        } else {
            format!("remove `{written}` from this clause")
        };
        // The steps on either side of the unusable move, and the robots
        // that make that move instead.
        let mut others = BTreeSet::new();
        let mut steps = BTreeSet::new();
        for &m in &group.unused {
            if command == Command::Pick {
                for k in source_steps(tool, m) {
                    steps.insert(k + 1);
                    others.extend(movers_from(g, m, k));
                }
            } else {
                for &k in tool.modules[m].steps.iter().filter(|&&k| k > 1) {
                    steps.insert(k - 1);
                    others.extend(movers_into(g, m, k));
                }
            }
        }
        let others: Vec<&str> = others.iter().map(|&o| tool.robots[o].name.as_str()).collect();
        let step_list: Vec<String> = steps.iter().map(|&k| step_targets(src, tool, k)).collect();
        let steps_text = step_list.join(", ");
        let (msg, label, help) = match command {
            Command::Pick => (
                format!("`{robot}` can pick from {} but can place those wafers nowhere", list(&names)),
                match steps.iter().collect::<Vec<_>>().as_slice() {
                    [&k] => format!(
                        "`{robot}` cannot place into step {k} (`{}`), where these wafers go next",
                        step_text(src, tool, k)
                    ),
                    _ => format!("`{robot}` places into no module of the next step"),
                },
                if !others.is_empty() {
                    format!(
                        "{fix}: {} already move{} these wafers on",
                        list(&others),
                        if others.len() == 1 { "s" } else { "" }
                    )
                } else if steps_text.is_empty() {
                    fix
                } else {
                    format!("give `{robot}` `place into {steps_text}`, or {fix}")
                },
            ),
            _ => (
                format!("`{robot}` can place into {} but never holds a wafer that may go there", list(&names)),
                match steps.iter().collect::<Vec<_>>().as_slice() {
                    [&k] => format!(
                        "`{robot}` picks from no module of step {k} (`{}`), where these wafers come from",
                        step_text(src, tool, k)
                    ),
                    _ => format!("`{robot}` picks from no module of the step before"),
                },
                if !others.is_empty() {
                    format!(
                        "{fix}: {} already place{} these wafers",
                        list(&others),
                        if others.len() == 1 { "s" } else { "" }
                    )
                } else if steps_text.is_empty() {
                    fix
                } else {
                    format!("give `{robot}` `pick from {steps_text}`, or {fix}")
                },
            ),
        };
        diags.push(Diagnostic::warning(codes::check::UNUSED_ACTION, msg).with_primary(span, label).with_help(help));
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
