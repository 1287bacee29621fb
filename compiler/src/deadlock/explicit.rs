//! Explicit search of the abstract state graph (petgraph): every reachable
//! canonical state, its transitions, the states from which a wafer can still
//! go back to the load port, and the stuck-wafer product.

use super::model::{Label, Model, Succ, MARK, STEP};
use indexmap::IndexSet;
use petgraph::graph::{DiGraph, NodeIndex};
use petgraph::visit::EdgeRef;
use petgraph::Direction;
use std::collections::VecDeque;

/// An edge of the state graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edge {
    /// The transition.
    pub label: Label,
    /// It puts a wafer back into the load port.
    pub returned: bool,
}

/// The reachable part of the abstract state graph.
#[derive(Debug)]
pub struct Graph {
    /// States; node `i` of [`Self::graph`] is state `i`.
    pub states: IndexSet<Box<[u8]>>,
    /// The graph.
    pub graph: DiGraph<(), Edge>,
    /// Breadth-first parent and the transition from it (none for the initial state).
    pub parent: Vec<Option<(u32, Label)>>,
    /// Breadth-first depth.
    pub depth: Vec<u32>,
    /// The search stopped at the state limit.
    pub truncated: bool,
}

impl Graph {
    /// Explores everything reachable from `init`, up to `limit` states.
    pub fn explore(m: &Model<'_>, init: Box<[u8]>, limit: usize) -> Graph {
        let mut states = IndexSet::new();
        let mut graph = DiGraph::new();
        let init_len = init.len();
        states.insert(init);
        graph.add_node(());
        let mut parent = vec![None];
        let mut depth = vec![0];
        let mut truncated = false;
        let mut next = 0usize;
        let mut succ: Vec<Succ> = Vec::new();
        while next < states.len() {
            // Every state: states of a large tool are large, and 256 of them
            // can add gigabytes of successors.
            if super::budget::over(super::budget::bytes(states.len(), init_len, graph.edge_count()), "explicit search")
            {
                truncated = true;
                break;
            }
            let s = states.get_index(next).expect("state").clone();
            m.successors(&s, &mut succ);
            for x in succ.drain(..) {
                let id = match states.get_index_of(&x.state) {
                    Some(id) => id,
                    None => {
                        if states.len() >= limit {
                            truncated = true;
                            continue;
                        }
                        let (id, _) = states.insert_full(x.state);
                        graph.add_node(());
                        parent.push(Some((next as u32, x.label)));
                        depth.push(depth[next] + 1);
                        id
                    }
                };
                graph.add_edge(NodeIndex::new(next), NodeIndex::new(id), Edge { label: x.label, returned: x.returned });
            }
            next += 1;
        }
        Graph { states, graph, parent, depth, truncated }
    }

    /// Number of states.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// True when there is no state (never: the initial state is one).
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// The state of node `i`.
    pub fn state(&self, i: usize) -> &[u8] {
        self.states.get_index(i).expect("state")
    }

    /// The transitions from the initial state to state `i`.
    pub fn path_to(&self, mut i: usize) -> Vec<Label> {
        let mut out = Vec::new();
        while let Some((p, l)) = self.parent[i] {
            out.push(l);
            i = p as usize;
        }
        out.reverse();
        out
    }

    /// `live[i]`: from state `i` some sequence of transitions puts a wafer
    /// back into the load port.
    pub fn live(&self) -> Vec<bool> {
        let n = self.len();
        let mut live = vec![false; n];
        let mut queue = VecDeque::new();
        for e in self.graph.edge_references() {
            if e.weight().returned && !live[e.source().index()] {
                live[e.source().index()] = true;
                queue.push_back(e.source());
            }
        }
        while let Some(x) = queue.pop_front() {
            for e in self.graph.edges_directed(x, Direction::Incoming) {
                let s = e.source();
                if !live[s.index()] {
                    live[s.index()] = true;
                    queue.push_back(s);
                }
            }
        }
        live
    }
}

/// A wafer that can never finish: the state (node of the graph) and the slot
/// where the wafer is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StuckWafer {
    /// Node of the state graph.
    pub state: usize,
    /// Slot (module or arm) of the wafer.
    pub slot: usize,
}

/// The stuck-wafer check on the product of the state graph with one marked
/// wafer: for every live state, every wafer in it, whether the marked wafer
/// can ever go back to the load port. Returns the stuck wafers of the
/// shallowest such state (first slot first), `None` when the product would
/// exceed `limit` states.
pub fn stuck_wafers(m: &Model<'_>, g: &Graph, live: &[bool], limit: usize) -> Option<Vec<StuckWafer>> {
    let n_slots = m.s.n_mod + 2 * m.s.n_rob;
    let mut states: IndexSet<Box<[u8]>> = IndexSet::new();
    let mut seeds: Vec<(usize, usize, usize)> = Vec::new(); // (marked id, node, slot)
                                                            // Every wafer of every live state is a seed; the product decides.
    let mut order: Vec<usize> = (0..g.len()).filter(|&i| live[i]).collect();
    order.sort_by_key(|&i| (g.depth[i], i));
    for &i in &order {
        let s = g.state(i);
        for slot in 0..n_slots {
            if s[slot] == 0 || slot == m.s.lp {
                continue;
            }
            // One representative per class and content.
            if slot < m.s.n_mod {
                let c = m.s.class_of[slot];
                if c != usize::MAX {
                    let first = m.s.classes[c].iter().position(|&o| s[o] == s[slot]).expect("self");
                    if m.s.classes[c][first] != slot {
                        continue;
                    }
                }
            }
            let mut v = s.to_vec();
            v[slot] |= MARK;
            m.canonical(&mut v);
            let (id, _) = states.insert_full(v.into_boxed_slice());
            seeds.push((id, i, slot));
            if states.len() > limit {
                return None;
            }
        }
    }
    // Forward closure with reverse adjacency.
    let mut rev: Vec<Vec<u32>> = vec![Vec::new(); states.len()];
    let mut good = vec![false; states.len()];
    let mut next = 0;
    let mut succ = Vec::new();
    let len = g.states.first().map_or(0, |s| s.len());
    while next < states.len() {
        if next.is_multiple_of(256)
            && super::budget::over(
                super::budget::bytes(states.len(), len, rev.iter().map(Vec::len).sum::<usize>() / 8),
                "stuck-wafer check",
            )
        {
            return None;
        }
        let s = states.get_index(next).expect("state").clone();
        m.successors(&s, &mut succ);
        for x in succ.drain(..) {
            if x.marked_returned {
                good[next] = true;
                continue;
            }
            if !x.state.iter().any(|&b| b & MARK != 0 && b & STEP != 0) {
                continue;
            }
            let (id, new) = states.insert_full(x.state);
            if new {
                if states.len() > limit {
                    return None;
                }
                rev.push(Vec::new());
                good.push(false);
            }
            rev[id].push(next as u32);
        }
        next += 1;
    }
    let mut queue: VecDeque<usize> = (0..states.len()).filter(|&i| good[i]).collect();
    while let Some(x) = queue.pop_front() {
        for &p in &rev[x] {
            if !good[p as usize] {
                good[p as usize] = true;
                queue.push_back(p as usize);
            }
        }
    }
    let mut out: Vec<StuckWafer> = Vec::new();
    for &(id, node, slot) in &seeds {
        if !good[id] {
            if let Some(first) = out.first() {
                if first.state != node {
                    break;
                }
            }
            out.push(StuckWafer { state: node, slot });
        }
    }
    Some(out)
}

/// Counts, in every state of the graph, the picks that a deadlock pattern
/// forbids although every other rule allows them: `(pattern, count)` per
/// declared pattern, plus one example state for each.
pub fn pattern_use(m: &Model<'_>, g: &Graph, n_patterns: usize) -> Vec<(usize, Option<usize>)> {
    let mut out = vec![(0usize, None); n_patterns];
    for i in 0..g.len() {
        let s = g.state(i);
        for r in 0..m.s.n_rob {
            if !m.active[r] || m.busy(s, r) {
                continue;
            }
            for &a in &m.s.moves[r] {
                for pi in m.forbidding_patterns(s, a as usize) {
                    let e = &mut out[pi as usize];
                    e.0 += 1;
                    if e.1.is_none() {
                        e.1 = Some(i);
                    }
                }
            }
        }
    }
    out
}
