//! The maximally permissive supervisor of the abstract model, and how far a
//! tool's masks are from it (docs/analysis.md §10, "How permissive the masks
//! are").
//!
//! On the explicit graph of every state reachable with the tool's deadlock
//! patterns switched off, W is the largest set of states such that from
//! every state of W a wafer can still go back to the load port without
//! leaving W, and no uncontrollable transition leaves W. Picks (atomic, or
//! the issue of a pick in flight) are controllable, as the pattern language
//! can forbid them; places and completions are not. W is a greatest fixed
//! point: remove the states that cannot reach a return inside W, then the
//! states with an uncontrollable transition out of W, until nothing
//! changes. A pick is *safe* in a state of W when it leads into W: the
//! supervisor allows exactly the safe picks, and any mask that allows an
//! unsafe one lets some sequence of places and completions reach a state
//! from which no wafer can return (or a state outside W, from which that
//! can be forced).
//!
//! [`measure`] compares the tool's masks with it: over the states reachable
//! with the tool's masks, the (state, pick) pairs its patterns forbid, how
//! many of them are safe (over-restriction), and whether any allowed
//! transition leaves W. Pairs are counted on the canonical graph: a
//! symmetry class of modules is counted once, not per module.

use super::explicit::Graph;
use super::model::{Label, Model, Setup};
use crate::model::Command;
use crate::program::Program;
use petgraph::graph::NodeIndex;
use petgraph::visit::EdgeRef;
use petgraph::Direction;
use std::collections::VecDeque;

/// A transition the masks can forbid: a pick, or the issue of a pick in flight.
pub fn controllable(p: &Program, l: Label) -> bool {
    match l {
        Label::Issue(_) => true,
        Label::Act(a) => p.actions[a as usize].command == Command::Pick,
        _ => false,
    }
}

/// W on `g` (see the module docs), and the controllable transitions out of
/// states of W: those that leave W (forbidden) and those that stay
/// (allowed), as (state node, action).
#[allow(clippy::type_complexity)]
pub fn synthesise(p: &Program, g: &Graph) -> (Vec<bool>, Vec<(usize, usize)>, Vec<(usize, usize)>) {
    let n = g.len();
    let mut in_w = vec![true; n];
    loop {
        // The states of W from which a return is reachable inside W.
        let mut live = vec![false; n];
        let mut queue = VecDeque::new();
        for e in g.graph.edge_references() {
            let (a, b) = (e.source().index(), e.target().index());
            if e.weight().returned && in_w[a] && in_w[b] && !live[a] {
                live[a] = true;
                queue.push_back(a);
            }
        }
        while let Some(x) = queue.pop_front() {
            for e in g.graph.edges_directed(NodeIndex::new(x), Direction::Incoming) {
                let y = e.source().index();
                if in_w[y] && in_w[x] && !live[y] {
                    live[y] = true;
                    queue.push_back(y);
                }
            }
        }
        let mut changed = false;
        for i in 0..n {
            if in_w[i] && !live[i] {
                in_w[i] = false;
                changed = true;
            }
        }
        for e in g.graph.edge_references() {
            let (a, b) = (e.source().index(), e.target().index());
            if in_w[a] && !in_w[b] && !controllable(p, e.weight().label) {
                in_w[a] = false;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    let mut forbidden = Vec::new();
    let mut allowed = Vec::new();
    for e in g.graph.edge_references() {
        let (a, b) = (e.source().index(), e.target().index());
        if !in_w[a] || !controllable(p, e.weight().label) {
            continue;
        }
        let act = e.weight().label.action().expect("an action") as usize;
        if in_w[b] {
            allowed.push((a, act));
        } else {
            forbidden.push((a, act));
        }
    }
    (in_w, forbidden, allowed)
}

/// How the tool's masks compare with the supervisor.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Permissiveness {
    /// Canonical states reachable with the tool's masks.
    pub reachable_states: usize,
    /// Canonical states reachable with the deadlock patterns switched off.
    pub unrestricted_states: usize,
    /// Of those, the states of W.
    pub supervisor_states: usize,
    /// Reachable (state, pick) pairs that the tool's deadlock patterns
    /// forbid although every other rule allows them.
    pub forbidden: usize,
    /// Of those, the safe ones (the supervisor allows them): over-restriction.
    pub forbidden_safe: usize,
    /// Reachable transitions the masks allow that leave W (0 for a tool
    /// without deadlocks).
    pub allowed_unsafe: usize,
    /// The masks allow exactly the supervisor's transitions in every
    /// reachable state: nothing safe is forbidden, nothing unsafe allowed,
    /// and the initial state is in W.
    pub maximal: bool,
    /// The masks are a synthesised table (`deadlock auto`): the numbers are
    /// of the atomic model it was synthesised on, where any pick or place
    /// may be forbidden (docs/analysis.md §11).
    pub synthesised: bool,
}

impl Permissiveness {
    /// The numbers of a synthesised table (`deadlock auto`): on the atomic
    /// model it was synthesised on, it forbids only unsafe actions and
    /// allows every safe one (docs/analysis.md §11).
    pub fn of_table(t: &ctool_program::SupervisorStats) -> Self {
        Permissiveness {
            reachable_states: t.reachable_states as usize,
            unrestricted_states: t.explored_states as usize,
            supervisor_states: t.live_states as usize,
            forbidden: t.forbidden_pairs as usize,
            forbidden_safe: t.pattern_pairs as usize,
            allowed_unsafe: 0,
            maximal: t.pattern_pairs == 0,
            synthesised: true,
        }
    }
}

/// Measures the masks of program `p` (see the module docs), given `gt`, the
/// explored graph of the two-phase model with the tool's masks; `Err` with
/// the reason when the state space without the patterns is over `limit`
/// states or the budget ran out.
pub fn measure(
    p: &Program,
    setup: &Setup,
    n_patterns: usize,
    limit: usize,
    gt: &Graph,
) -> Result<Permissiveness, String> {
    let mut free = Model::global(p, setup, true);
    free.disabled = (0..n_patterns as u32).collect();
    let gf = Graph::explore(&free, free.initial(), limit);
    if gf.truncated {
        return Err(match super::budget::reason() {
            Some(why) => format!("not measured within budget: {why}"),
            None => format!("the state space without the deadlock patterns is over {limit} states"),
        });
    }
    let (in_w, _, _) = synthesise(p, &gf);
    let masked = Model::global(p, setup, true);
    let (mut forbidden, mut forbidden_safe, mut allowed_unsafe) = (0, 0, 0);
    for i in 0..gt.len() {
        let s = gt.state(i);
        // Every transition the masks allow is one of the unrestricted
        // model's: the patterns only forbid.
        let x = gf.states.get_index_of(s).expect("a masked state is reachable without the patterns");
        for e in gf.graph.edges_directed(NodeIndex::new(x), Direction::Outgoing) {
            let label = e.weight().label;
            let into_w = in_w[e.target().index()];
            let allowed = match label.action() {
                Some(a) if controllable(p, label) => masked.eval(s, a as usize).is_none(),
                _ => true,
            };
            if allowed {
                allowed_unsafe += usize::from(!into_w);
            } else {
                forbidden += 1;
                forbidden_safe += usize::from(into_w);
            }
        }
    }
    let supervisor_states = in_w.iter().filter(|&&w| w).count();
    Ok(Permissiveness {
        reachable_states: gt.len(),
        unrestricted_states: gf.len(),
        supervisor_states,
        forbidden,
        forbidden_safe,
        allowed_unsafe,
        maximal: in_w[0] && forbidden_safe == 0 && allowed_unsafe == 0,
        synthesised: false,
    })
}
