//! `deadlock auto` (and `--masks auto`): the compiler synthesises the
//! tool's masks, the maximally permissive supervisor of the atomic abstract
//! model, and puts it into the program as a table (docs/analysis.md §11).
//!
//! The runtime evaluates the table on the *committed* state (every pick and
//! place in flight counted as done, `ctool_runtime::vm::committed_key`).
//! Read at the issue of each action, with each action applied there, every
//! run of the simulator is then a path of the atomic model (no pick in
//! flight, no unstable guard): a target in flight is reserved and an arm is
//! its robot's own, so nothing issued later can see the difference. In that
//! model every transition is a robot's decision, hence controllable, and
//! the largest set of states from which nothing bad can be forced is W, the
//! states from which the tool can be emptied (every wafer back in the load
//! port): no deadlock and no stuck wafer is reachable from such a state as
//! long as every action taken stays in W. The supervisor allows exactly the
//! actions into W. The spec's own deadlock patterns, if any, are kept as
//! further restrictions: the model evaluates them (on the committed state)
//! and the table forbids what they forbid, so the program needs no pattern
//! guards of its own.

use super::explicit::Graph;
use super::model::{Label, Model, Setup};
use crate::bytecode::{Instr, Op, Reason, SrcRef};
use crate::model::{Command, Tool};
use crate::program::Program;
use ctool_grammar::ast::{LineIndex, Span};
use ctool_program::supervisor::{Supervisor, SupervisorStats, Twins, MAX_KEY};
use ctool_program::{ModuleId, RobotId};
use petgraph::visit::EdgeRef;
use petgraph::Direction;
use std::collections::{BTreeMap, BTreeSet, VecDeque};

/// Why no table was made.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum AutoError {
    /// The state space is over the limit, or the budget ran out.
    TooLarge(String),
    /// The abstract state is longer than a table key may be.
    KeyTooLong(usize),
    /// From the initial state the tool cannot be emptied, whatever is masked.
    NotLive,
}

/// Synthesises the supervisor of `p` (lowered with the spec's patterns) and
/// returns the program that uses it: every pattern guard removed, a
/// `supervised` guard at the end of every pick and place the table can
/// forbid, the table, format version 2. `span` is where the masks were
/// asked for (`deadlock auto`, or the tool's name for `--masks auto`).
pub fn synthesise(tool: &Tool, p: &Program, src: &str, span: Span, limit: usize) -> Result<Program, AutoError> {
    let setup = Setup::new(tool, p);
    let key_len = p.modules.len() + 3 * p.robots.len();
    if key_len > MAX_KEY {
        return Err(AutoError::KeyTooLong(key_len));
    }
    let model = Model::global(p, &setup, false);
    // The estimate counts every combination; the reachable states are
    // often far fewer (3 clusters in a chain: 17.9 M estimated, 40 k
    // reachable), so the search itself decides, stopped at the limit; but
    // not where the estimate is a million times over it (the track: 10^17),
    // which no overcount seen comes near: the search would only spend the
    // budget that the compositional synthesis then needs.
    let estimate = super::estimate(p, &setup);
    if estimate > (limit as u128).saturating_mul(1_000_000) {
        return Err(AutoError::TooLarge(format!(
            "its abstract state space is estimated at {estimate} states, far over the limit of {limit}"
        )));
    }
    let g = Graph::explore(&model, model.initial(), limit);
    if g.truncated {
        return Err(AutoError::TooLarge(match super::budget::reason() {
            Some(why) => why,
            None => format!(
                "its abstract state space has more than {limit} reachable states (the limit; {estimate} estimated)"
            ),
        }));
    }
    let live = drainable(&model, &g);
    if !live[0] {
        return Err(AutoError::NotLive);
    }
    // Every physically valid action of a live state: allowed when the spec's
    // patterns allow it and it leads into W.
    let mut free = Model::global(p, &setup, false);
    free.disabled = (0..p.deadlocks.len() as u32).collect();
    let mut forbidden: BTreeMap<usize, BTreeSet<u32>> = BTreeMap::new();
    let mut reach = vec![false; g.len()];
    reach[0] = true;
    let mut queue = VecDeque::from([0usize]);
    let mut succ = Vec::new();
    let (mut pairs, mut by_pattern) = (0u64, 0u64);
    while let Some(i) = queue.pop_front() {
        let s = g.state(i);
        free.successors(s, &mut succ);
        for x in succ.drain(..) {
            let Label::Act(a) = x.label else { continue };
            let target = g.states.get_index_of(&x.state);
            let into_w = target.is_some_and(|t| live[t]);
            let ok = into_w && model.eval(s, a as usize).is_none();
            match (ok, target) {
                (true, Some(t)) => {
                    if !reach[t] {
                        reach[t] = true;
                        queue.push_back(t);
                    }
                }
                _ => {
                    pairs += 1;
                    by_pattern += u64::from(into_w);
                    forbidden.entry(i).or_default().insert(a);
                }
            }
        }
    }
    let classes: Vec<Vec<ModuleId>> =
        setup.classes.iter().map(|c| c.iter().map(|&m| ModuleId::from_index(m)).collect()).collect();
    let twins = twins(p, &classes);
    let mut rows: Vec<(&[u8], Vec<u32>)> =
        forbidden.iter().map(|(&i, set)| (&g.state(i)[..key_len], set.iter().copied().collect())).collect();
    rows.sort();
    let mut table = Supervisor {
        key_len: key_len as u32,
        classes,
        twins,
        keys: Vec::new(),
        offsets: vec![0],
        forbidden: Vec::new(),
        stats: SupervisorStats {
            explored_states: g.len() as u64,
            live_states: live.iter().filter(|&&l| l).count() as u64,
            reachable_states: reach.iter().filter(|&&r| r).count() as u64,
            forbidden_pairs: pairs,
            pattern_pairs: by_pattern,
        },
    };
    for (key, acts) in rows {
        table.keys.extend_from_slice(key);
        table.forbidden.extend(acts);
        table.offsets.push(table.forbidden.len() as u32);
    }
    Ok(install(p, table, src, span))
}

/// The states of `g` from which a state with no wafer in the tool (and no
/// pick in flight) can be reached (W).
pub fn drainable(m: &Model<'_>, g: &Graph) -> Vec<bool> {
    let mut live = vec![false; g.len()];
    let mut queue = VecDeque::new();
    for (i, l) in live.iter_mut().enumerate() {
        let s = g.state(i);
        if m.wafers(s) == 0 && (0..m.s.n_rob).all(|r| !m.busy(s, r)) {
            *l = true;
            queue.push_back(i);
        }
    }
    while let Some(x) = queue.pop_front() {
        for e in g.graph.edges_directed(petgraph::graph::NodeIndex::new(x), Direction::Incoming) {
            let y = e.source().index();
            if !live[y] {
                live[y] = true;
                queue.push_back(y);
            }
        }
    }
    live
}

/// Per action, its images on the modules of its target's class.
fn twins(p: &Program, classes: &[Vec<ModuleId>]) -> Vec<Option<Twins>> {
    let mut by_key: BTreeMap<(RobotId, Command, u32, ModuleId), Vec<u32>> = BTreeMap::new();
    for a in &p.actions {
        if let Some(t) = a.target {
            by_key.entry((a.robot, a.command, a.arm, t)).or_default().push(a.id.0);
        }
    }
    p.actions
        .iter()
        .map(|a| {
            let t = a.target?;
            let class = classes.iter().position(|c| c.contains(&t))?;
            let key = (a.robot, a.command, a.arm, t);
            let nth = by_key[&key].iter().position(|&x| x == a.id.0)?;
            let actions = classes[class]
                .iter()
                .map(|&m| by_key.get(&(a.robot, a.command, a.arm, m)).and_then(|v| v.get(nth)).copied())
                .collect::<Option<Vec<u32>>>()?;
            Some(Twins { class: class as u32, actions })
        })
        .collect()
}

/// The program with the table in place of the pattern guards.
fn install(p: &Program, table: Supervisor, src: &str, span: Span) -> Program {
    let mut q = p.clone();
    let (l, c) = LineIndex::new(src).line_col(src, span.start);
    let (line, column) = (u32::try_from(l).unwrap_or(u32::MAX), u32::try_from(c).unwrap_or(u32::MAX));
    let sup_src = q.masks.sources.len() as u32;
    q.masks.sources.push(SrcRef { span: (span.start, span.end), line, column, what: "deadlock auto".to_string() });
    // Actions the table can forbid, with every twin of one (so that the
    // programs of symmetric modules stay images of each other).
    let mut guarded: BTreeSet<u32> = table.forbidden.iter().copied().collect();
    for t in table.twins.iter().flatten() {
        if t.actions.iter().any(|a| guarded.contains(a)) {
            guarded.extend(t.actions.iter().copied());
        }
    }
    let mut code = Vec::with_capacity(q.masks.code.len());
    let mut entry = vec![0u32];
    for a in 0..q.actions.len() {
        for ins in p.masks.program(a) {
            match ins.op {
                Op::NotDeadlock { .. } | Op::Reject { reason: Reason::Deadlock } => {}
                _ => code.push(ins.clone()),
            }
        }
        if guarded.contains(&(a as u32)) {
            code.push(Instr { op: Op::Supervised, src: sup_src });
        }
        entry.push(code.len() as u32);
    }
    q.masks.code = code;
    q.masks.entry = entry;
    q.masks.guards.clear();
    q.masks.supervisor = Some(table);
    q.format_version = q.required_version();
    q.hash = q.content_hash();
    q
}
