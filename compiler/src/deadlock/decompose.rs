//! Decomposition (docs/analysis.md §4): one local model per robot, with the
//! rest of the tool as an environment, and a join of the local results.
//!
//! The local model of robot R keeps R's arms, the modules R picks from or
//! places into, and the modules and arms that R's deadlock guards read. Only
//! R acts; the environment may, at any moment, fill an empty module that
//! another robot places into (with a wafer of a step that robot can
//! deliver), empty a module that another robot picks from, and change the
//! arms of other robots that R's guards read. Every global path projects
//! onto a path of every local model, so the local reachable sets
//! over-approximate the projections of the global reachable states.
//!
//! A global state is *blocked* when it holds a wafer and no robot can do
//! anything but take a new wafer from the load port: no place, no pick from
//! a module, no pick in flight. If no blocked state is reachable, every
//! reachable state can be drained (docs/analysis.md §3): deadlock freedom and
//! no stuck wafers. A blocked state projects onto a locally reachable state
//! in which the robot is blocked, for every robot, consistently on the slots
//! they share; the join looks for such a combination. None: proved. One:
//! a candidate, which a directed search of the global model tries to reach.

use super::model::{EnvMove, Label, Model, Setup, Succ};
use super::{concretise, Analysis, Counterexample, Kind, Method, Options};
use crate::model::{Command, Tool};
use crate::program::Program;
use ctool_program::RobotId;
use indexmap::IndexSet;
use std::cmp::Reverse;
use std::collections::{BTreeMap, BTreeSet, BinaryHeap, HashSet};
use std::fmt::Write as _;

/// The input of the join: per robot, the slots it sees and its local states.
pub type OwnedTable = (Vec<usize>, Vec<Box<[u8]>>);
/// A table of the join: the slots a robot sees and its local states.
pub type Table<'r> = (Vec<usize>, Vec<&'r [u8]>);
/// One level of the backtracking: the slots assigned before, and the rows
/// indexed by their values there.
type Level<'r> = (Vec<usize>, std::collections::HashMap<Vec<u8>, Vec<&'r [u8]>>);

/// The local model of robot `r`.
pub fn local_model<'a>(p: &'a Program, s: &'a Setup, r: usize) -> Model<'a> {
    let mut m = Model::global(p, s, true);
    m.active = (0..s.n_rob).map(|x| x == r).collect();
    let (mods, arms) = view(p, s, r);
    // Who places into and picks from each module, other than r (the actions
    // by target, so that this is linear in the actions).
    let mut by_target: Vec<Vec<usize>> = vec![Vec::new(); p.modules.len()];
    for (i, a) in p.actions.iter().enumerate() {
        if let Some(t) = a.target {
            by_target[t.index()].push(i);
        }
    }
    for &md in &mods {
        let mut fill: BTreeSet<u8> = BTreeSet::new();
        let mut empty = false;
        for a in by_target[md].iter().map(|&i| &p.actions[i]) {
            if a.robot.index() == r {
                continue;
            }
            match a.command {
                Command::Place => {
                    let held = &s.arm_contents[2 * a.robot.index() + a.arm as usize - 1];
                    for &k in &p.modules[md].steps {
                        if k >= 2 && held.contains(&((k - 1) as u8)) {
                            fill.insert(k as u8);
                        }
                    }
                }
                Command::Pick => empty = true,
                _ => {}
            }
        }
        for step in fill {
            m.env.push(EnvMove::Fill { module: md, step });
        }
        if empty {
            m.env.push(EnvMove::Empty { module: md });
        }
    }
    for &slot in &arms {
        let (ro, _) = s.arm_of_slot(slot);
        if ro == r {
            continue;
        }
        m.env.push(EnvMove::Arm { slot, content: 0 });
        for &c in &s.arm_contents[slot - s.n_mod] {
            m.env.push(EnvMove::Arm { slot, content: c });
        }
    }
    // Wafer types: other robots' picks from the load port move its supply
    // cycle on, so the environment may set the cycle's position to any
    // value (an over-approximation: the next wafer can be of any type in
    // the mix). The slot is in no robot's view, so the join ignores it.
    let picks_lp = p
        .robot_actions(RobotId::from_index(r))
        .any(|a| p.actions[a].command == Command::Pick && p.actions[a].target == Some(p.loadport));
    if s.supply.len() > 1 && picks_lp {
        for pos in 0..s.supply.len() {
            m.env.push(EnvMove::Arm { slot: s.lp, content: pos as u8 });
        }
    }
    m
}

/// The modules and arm slots robot `r` sees.
pub fn view(p: &Program, s: &Setup, r: usize) -> (Vec<usize>, Vec<usize>) {
    let mut mods = BTreeSet::new();
    let mut arms = BTreeSet::new();
    for arm in 1..=p.robots[r].arms {
        arms.insert(s.arm_slot(r, arm));
    }
    for a in p.robot_actions(RobotId::from_index(r)) {
        let act = &p.actions[a];
        if let (Command::Pick | Command::Place, Some(t)) = (act.command, act.target) {
            if t.index() != s.lp {
                mods.insert(t.index());
            }
        }
        for ins in p.masks.program(a) {
            if let crate::bytecode::Op::NotDeadlock { guard } = ins.op {
                let g = &p.masks.guards[guard as usize];
                for &f in g.full.iter().chain(&g.empty) {
                    if f.index() != s.lp {
                        mods.insert(f.index());
                    }
                }
                for &(ro, arm) in &g.holding {
                    arms.insert(s.arm_slot(ro.index(), arm));
                }
            }
        }
    }
    // Whole symmetry classes.
    // (Each class once: a module per member would be quadratic in its size.)
    let classes: BTreeSet<usize> = mods.iter().map(|&m| s.class_of[m]).filter(|&c| c != usize::MAX).collect();
    for c in classes {
        mods.extend(s.classes[c].iter().copied());
    }
    (mods.into_iter().collect(), arms.into_iter().collect())
}

/// The result of one local model.
#[derive(Clone, Debug)]
pub struct Local {
    /// The robot.
    pub robot: usize,
    /// Reachable local states.
    pub states: usize,
    /// Reachable local states in which the robot is blocked (no place, no
    /// pick from a module, nothing in flight).
    pub stuck: Vec<Box<[u8]>>,
    /// Of those, the ones in which it cannot even take a new wafer.
    pub terminal: Vec<Box<[u8]>>,
    /// Slots it sees (modules, arms, its pair and pending slots).
    pub slots: Vec<usize>,
    /// Per declared pattern: local states in which it forbids a pick of this robot.
    pub forbids: Vec<usize>,
    /// The exploration hit the limit.
    pub truncated: bool,
}

/// Explores the local model of robot `r`.
pub fn explore_local(p: &Program, s: &Setup, r: usize, n_patterns: usize, limit: usize) -> Local {
    let m = local_model(p, s, r);
    let (mods, arms) = view(p, s, r);
    let mut slots: Vec<usize> = mods.into_iter().chain(arms).collect();
    if s.pair {
        slots.push(s.pair_slot(r));
    }
    slots.push(s.pend_slot(r));
    // The initial state restricted to the view.
    let full = m.initial();
    let mut init = vec![0u8; s.len()];
    for &x in &slots {
        init[x] = full[x];
    }
    m.canonical(&mut init);
    let mut states: IndexSet<Box<[u8]>> = IndexSet::new();
    states.insert(init.into_boxed_slice());
    let mut next = 0;
    let mut succ: Vec<Succ> = Vec::new();
    let mut truncated = false;
    let mut stuck = Vec::new();
    let mut terminal = Vec::new();
    let mut forbids = vec![0usize; n_patterns];
    while next < states.len() {
        if super::budget::over(super::budget::bytes(states.len(), s.len(), 0), "local model") {
            truncated = true;
            break;
        }
        let st = states.get_index(next).expect("state").clone();
        if m.stuck(&st, r) {
            if m.terminal(&st, r) {
                terminal.push(st.clone());
            }
            stuck.push(st.clone());
        }
        if !m.busy(&st, r) {
            for &a in &s.moves[r] {
                for pi in m.forbidding_patterns(&st, a as usize) {
                    forbids[pi as usize] += 1;
                }
            }
        }
        m.successors(&st, &mut succ);
        for x in succ.drain(..) {
            if states.len() >= limit && !states.contains(&x.state) {
                truncated = true;
                continue;
            }
            states.insert(x.state);
        }
        next += 1;
    }
    Local { robot: r, states: states.len(), stuck, terminal, slots, forbids, truncated }
}

/// Looks for a combination of one row per table that agrees on shared
/// slots and has a wafer somewhere. Tables hold canonical states, so a
/// symmetry class holds a wafer exactly when its first module does: only
/// those slots (and arms) are forced non-empty in turn, each time after
/// pruning the tables by arc consistency. `budget` bounds the backtracking.
pub fn join(tables: &[OwnedTable], s: &Setup, budget: &mut u64) -> Option<Vec<u8>> {
    let mut force_slots: Vec<usize> = (0..s.n_mod)
        .filter(|&m| m != s.lp && (s.class_of[m] == usize::MAX || s.classes[s.class_of[m]][0] == m))
        .collect();
    force_slots.extend(s.n_mod..s.n_mod + 2 * s.n_rob);
    let pairs = sharing_pairs(tables);
    for force in force_slots {
        if !tables.iter().any(|(slots, _)| slots.contains(&force)) {
            continue;
        }
        let mut t: Vec<Table<'_>> = tables
            .iter()
            .map(|(slots, rows)| {
                let rows = rows.iter().map(|r| &r[..]).filter(|r| !slots.contains(&force) || r[force] != 0).collect();
                (slots.clone(), rows)
            })
            .collect();
        if !arc_consistent(&mut t, &pairs) {
            continue;
        }
        if let Some(sol) = search(&t, force, s.len(), budget) {
            return Some(sol);
        }
        if *budget == 0 {
            return None;
        }
    }
    None
}

/// Pairs of tables `(i, j)` with the slots they share.
pub fn sharing_pairs<T>(tables: &[(Vec<usize>, T)]) -> Vec<(usize, usize, Vec<usize>)> {
    let mut out = Vec::new();
    for i in 0..tables.len() {
        for j in 0..tables.len() {
            if i != j {
                let shared: Vec<usize> = tables[i].0.iter().copied().filter(|x| tables[j].0.contains(x)).collect();
                if !shared.is_empty() {
                    out.push((i, j, shared));
                }
            }
        }
    }
    out
}

/// Removes rows with no partner in some other table; false if a table
/// becomes empty.
pub fn arc_consistent(t: &mut [Table<'_>], pairs: &[(usize, usize, Vec<usize>)]) -> bool {
    loop {
        let mut changed = false;
        for (i, j, shared) in pairs {
            let proj: HashSet<Vec<u8>> = t[*j].1.iter().map(|r| shared.iter().map(|&x| r[x]).collect()).collect();
            let before = t[*i].1.len();
            t[*i].1.retain(|r| proj.contains(&shared.iter().map(|&x| r[x]).collect::<Vec<u8>>()));
            if t[*i].1.is_empty() {
                return false;
            }
            changed |= t[*i].1.len() != before;
        }
        if !changed {
            return true;
        }
    }
}

/// Backtracking over the tables, starting with one that sees `first` and
/// then always the table sharing the most slots with those placed; rows are
/// looked up by their values on the slots already assigned.
fn search(t: &[Table<'_>], first: usize, len: usize, budget: &mut u64) -> Option<Vec<u8>> {
    let n = t.len();
    let mut order: Vec<usize> = Vec::new();
    let mut placed = vec![false; len];
    let start = (0..n).find(|&i| t[i].0.contains(&first)).unwrap_or(0);
    let mut used = vec![false; n];
    let mut next = Some(start);
    while let Some(i) = next {
        used[i] = true;
        order.push(i);
        for &x in &t[i].0 {
            placed[x] = true;
        }
        next =
            (0..n).filter(|&j| !used[j]).max_by_key(|&j| (t[j].0.iter().filter(|&&x| placed[x]).count(), Reverse(j)));
    }
    // For each table in order: the slots assigned before it, and its rows
    // indexed by their values there.
    let mut seen = vec![false; len];
    let mut levels: Vec<Level<'_>> = Vec::new();
    for &i in &order {
        let prior: Vec<usize> = t[i].0.iter().copied().filter(|&x| seen[x]).collect();
        let mut index: std::collections::HashMap<Vec<u8>, Vec<&[u8]>> = std::collections::HashMap::new();
        for r in &t[i].1 {
            index.entry(prior.iter().map(|&x| r[x]).collect()).or_default().push(r);
        }
        for &x in &t[i].0 {
            seen[x] = true;
        }
        levels.push((prior, index));
    }
    let mut assign = vec![0u8; len];
    fn rec(
        levels: &[Level<'_>],
        t: &[Table<'_>],
        order: &[usize],
        k: usize,
        assign: &mut Vec<u8>,
        budget: &mut u64,
    ) -> bool {
        if k == levels.len() {
            return true;
        }
        let (prior, index) = &levels[k];
        let key: Vec<u8> = prior.iter().map(|&x| assign[x]).collect();
        let Some(rows) = index.get(&key) else { return false };
        for r in rows {
            if *budget == 0 {
                return false;
            }
            *budget -= 1;
            for &x in &t[order[k]].0 {
                assign[x] = r[x];
            }
            if rec(levels, t, order, k + 1, assign, budget) {
                return true;
            }
        }
        false
    }
    if rec(&levels, t, &order, 0, &mut assign, budget) {
        Some(assign)
    } else {
        None
    }
}

/// Everything the decomposition computes, for the analysis and for the
/// synthesis.
#[derive(Clone, Debug)]
pub struct Decomposition {
    /// One per robot.
    pub locals: Vec<Local>,
    /// A consistent terminal combination (a deadlock candidate).
    pub terminal: Option<Vec<u8>>,
    /// A consistent blocked combination (when there is no terminal one).
    pub blocked: Option<Vec<u8>>,
    /// The join ran out of budget.
    pub budget_exhausted: bool,
    /// A local model hit its limit.
    pub truncated: bool,
    /// Blocked local states with a wafer, summed over the robots (a measure
    /// of how far from proved the tool is).
    pub surviving: usize,
}

/// What a local model depends on: the robot's mask programs (guards
/// spelled out), the symmetry classes and the limit.
fn local_key(p: &Program, s: &Setup, r: usize, limit: usize) -> String {
    let mut k = format!("{r} {limit} {:?} {:?}", s.classes, s.unstable);
    for a in p.robot_actions(RobotId::from_index(r)) {
        for ins in p.masks.program(a) {
            match ins.op {
                crate::bytecode::Op::NotDeadlock { guard } => {
                    let _ = write!(k, " {:?}", p.masks.guards[guard as usize]);
                }
                ref op => {
                    let _ = write!(k, " {op:?}");
                }
            }
        }
        k.push('|');
    }
    k
}

/// Runs every local model and the joins.
pub fn decompose(p: &Program, s: &Setup, n_patterns: usize, limit: usize) -> Decomposition {
    decompose_cached(p, s, n_patterns, limit, &mut BTreeMap::new())
}

/// [`decompose`], reusing local models from `cache` (keyed by what they
/// depend on): adding a pattern for one robot changes only its own model.
pub fn decompose_cached(
    p: &Program,
    s: &Setup,
    n_patterns: usize,
    limit: usize,
    cache: &mut BTreeMap<String, Local>,
) -> Decomposition {
    let locals: Vec<Local> = (0..s.n_rob)
        .map(|r| {
            let key = local_key(p, s, r, limit);
            let mut l = cache.entry(key).or_insert_with(|| explore_local(p, s, r, n_patterns, limit)).clone();
            l.forbids.resize(n_patterns, 0);
            l
        })
        .collect();
    let truncated = locals.iter().any(|l| l.truncated);
    let mut budget: u64 = 2_000_000;
    let tables = |terminal: bool| -> Vec<OwnedTable> {
        locals.iter().map(|l| (l.slots.clone(), if terminal { l.terminal.clone() } else { l.stuck.clone() })).collect()
    };
    let terminal = join(&tables(true), s, &mut budget);
    let blocked = if terminal.is_some() { None } else { join(&tables(false), s, &mut budget) };
    // Blocked local states with a wafer: how far from proved the tool is.
    let surviving = locals
        .iter()
        .map(|l| l.stuck.iter().filter(|r| l.slots.iter().any(|&x| x < s.n_mod + 2 * s.n_rob && r[x] != 0)).count())
        .sum();
    Decomposition { locals, terminal, blocked, budget_exhausted: budget == 0, truncated, surviving }
}

/// Heuristic distance from `s` to `target`: differing class multisets and slots.
fn distance(m: &Model<'_>, s: &[u8], target: &[u8]) -> u32 {
    let mut d = 0;
    for i in 0..(m.s.n_mod + 2 * m.s.n_rob) {
        if s[i] != target[i] {
            d += 1;
        }
    }
    d
}

/// Best-first search of the global (atomic) model from the initial state
/// towards `target`; stops at the first state that is terminal (for a
/// terminal target) or blocked, with a wafer. Returns the node path and the
/// number of states visited.
#[allow(clippy::type_complexity)]
pub fn directed_search(
    m: &Model<'_>,
    target: &[u8],
    terminal: bool,
    limit: usize,
) -> (Option<(Vec<Label>, Vec<Box<[u8]>>)>, usize) {
    let init = m.initial();
    let mut states: IndexSet<Box<[u8]>> = IndexSet::new();
    let mut parent: Vec<Option<(u32, Label)>> = vec![None];
    states.insert(init.clone());
    let mut heap = BinaryHeap::new();
    heap.push(Reverse((distance(m, &init, target), 0u32, 0usize)));
    let mut succ = Vec::new();
    let bad =
        |s: &[u8]| m.wafers(s) > 0 && (0..m.s.n_rob).all(|r| if terminal { m.terminal(s, r) } else { m.stuck(s, r) });
    while let Some(Reverse((_, depth, i))) = heap.pop() {
        if super::budget::over(super::budget::bytes(states.len(), init.len(), heap.len()), "directed search") {
            return (None, states.len());
        }
        let s = states.get_index(i).expect("state").clone();
        if bad(&s) {
            let mut path = Vec::new();
            let mut nodes = vec![s.clone()];
            let mut x = i;
            while let Some((p, l)) = parent[x] {
                path.push(l);
                x = p as usize;
                nodes.push(states.get_index(x).expect("state").clone());
            }
            path.reverse();
            nodes.reverse();
            return (Some((path, nodes)), states.len());
        }
        if states.len() >= limit {
            continue;
        }
        m.successors(&s, &mut succ);
        for x in succ.drain(..) {
            if states.contains(&x.state) {
                continue;
            }
            let h = distance(m, &x.state, target);
            let (id, _) = states.insert_full(x.state);
            parent.push(Some((i as u32, x.label)));
            heap.push(Reverse((h, depth + 1, id)));
        }
    }
    (None, states.len())
}

/// A path of the global model: its labels and the states along it.
pub type Path = (Vec<Label>, Vec<Box<[u8]>>);

/// Breadth-first search of the global (atomic) model for a dead state (a
/// wafer in the tool, no action possible), up to `limit` states: the
/// shortest way to deadlock a tool too large to decide, when there is a
/// short one.
pub fn shortest_deadlock(m: &Model<'_>, limit: usize) -> (Option<Path>, usize) {
    let init = m.initial();
    let mut states: IndexSet<Box<[u8]>> = IndexSet::new();
    let mut parent: Vec<Option<(u32, Label)>> = vec![None];
    states.insert(init.clone());
    let mut succ = Vec::new();
    let dead = |s: &[u8]| m.wafers(s) > 0 && (0..m.s.n_rob).all(|r| m.terminal(s, r));
    // `states` in insertion order is the queue.
    let mut next = 0;
    while next < states.len() {
        if super::budget::over(super::budget::bytes(states.len(), init.len(), 0), "breadth-first search") {
            break;
        }
        let i = next;
        next += 1;
        let s = states.get_index(i).expect("state").clone();
        if dead(&s) {
            let mut path = Vec::new();
            let mut nodes = vec![s.clone()];
            let mut x = i;
            while let Some((p, l)) = parent[x] {
                path.push(l);
                x = p as usize;
                nodes.push(states.get_index(x).expect("state").clone());
            }
            path.reverse();
            nodes.reverse();
            return (Some((path, nodes)), states.len());
        }
        if states.len() >= limit {
            continue;
        }
        m.successors(&s, &mut succ);
        for x in succ.drain(..) {
            if !states.contains(&x.state) {
                states.insert(x.state);
                parent.push(Some((i as u32, x.label)));
            }
        }
    }
    (None, states.len())
}

/// Best-first search of the global (atomic) model for a first wafer that
/// goes back to the load port: `Some(true)` found, `Some(false)` the whole
/// reachable state space has none, `None` the limit was reached first.
pub fn progress_search(m: &Model<'_>, limit: usize) -> (Option<bool>, usize) {
    let init = m.initial();
    let k = m.s.k_max as i64;
    let h = |s: &[u8]| -> i64 {
        let top = s[..m.s.n_mod + 2 * m.s.n_rob].iter().map(|&x| (x & super::model::STEP) as i64).max().unwrap_or(0);
        k - top
    };
    let mut states: IndexSet<Box<[u8]>> = IndexSet::new();
    states.insert(init.clone());
    let mut heap = BinaryHeap::new();
    heap.push(Reverse((h(&init), 0u32, 0usize)));
    let mut succ = Vec::new();
    while let Some(Reverse((_, depth, i))) = heap.pop() {
        if super::budget::over(super::budget::bytes(states.len(), init.len(), heap.len()), "progress search") {
            return (None, states.len());
        }
        let s = states.get_index(i).expect("state").clone();
        m.successors(&s, &mut succ);
        if succ.iter().any(|x| x.returned) {
            return (Some(true), states.len());
        }
        for x in succ.drain(..) {
            if states.contains(&x.state) {
                continue;
            }
            if states.len() >= limit {
                return (None, states.len());
            }
            let hv = h(&x.state);
            let (id, _) = states.insert_full(x.state);
            heap.push(Reverse((hv, depth + 1, id)));
        }
    }
    (Some(false), states.len())
}

/// The decomposition engine of [`super::analyse`].
pub fn analyse(tool: &Tool, p: &Program, s: &Setup, opts: &Options, a: &mut Analysis) {
    let d = decompose(p, s, tool.deadlocks.len(), opts.explicit_limit);
    let local_states = d.locals.iter().map(|l| (p.robots[l.robot].name.clone(), l.states)).collect();
    for (pi, u) in a.patterns.iter_mut().enumerate() {
        u.forbids = d.locals.iter().map(|l| l.forbids[pi]).sum();
    }
    let mut searched = 0;
    if d.truncated {
        // Too large to decide: a short deadlock may still be found.
        let m = Model::global(p, s, false);
        let (found, n) = shortest_deadlock(&m, opts.search_limit);
        searched = n;
        match found {
            Some((path, nodes)) => {
                let (steps, state) = concretise(&m, &nodes[0], &path, &nodes);
                let forbidding = super::forbidding(&m, &state);
                a.deadlocks.push(Counterexample {
                    kind: Kind::Deadlock,
                    steps,
                    state,
                    stuck: Vec::new(),
                    shortest: true,
                    count: 0,
                    forbidding,
                });
            }
            None => {
                a.undecided = Some(format!(
                    "a local model has more than {} states, and a breadth-first search of {n} global states found no \
                     deadlock",
                    opts.explicit_limit
                ))
            }
        }
    } else if d.budget_exhausted {
        a.undecided = Some("the join of the local models ran out of budget".to_string());
    } else if let Some((target, terminal)) =
        d.terminal.as_ref().map(|t| (t, true)).or(d.blocked.as_ref().map(|b| (b, false)))
    {
        let m = Model::global(p, s, false);
        let (found, n) = directed_search(&m, target, terminal, opts.search_limit);
        searched = n;
        match found {
            Some((path, nodes)) => {
                let (steps, state) = concretise(&m, &nodes[0], &path, &nodes);
                let forbidding = super::forbidding(&m, &state);
                let cex = Counterexample {
                    kind: if terminal { Kind::Deadlock } else { Kind::Blocked },
                    steps,
                    state,
                    stuck: Vec::new(),
                    shortest: false,
                    count: 0,
                    forbidding,
                };
                if terminal {
                    a.deadlocks.push(cex);
                } else {
                    a.livelocks.push(cex);
                }
            }
            None => {
                let what = super::report::state_text(tool, s, target);
                a.undecided = Some(format!(
                    "the local models admit a {} state ({what}), but a directed search of {n} global states did not reach one",
                    if terminal { "dead" } else { "blocked" }
                ));
            }
        }
    } else {
        // Drainable from every reachable state; can a first wafer finish?
        let m = Model::global(p, s, false);
        let (found, n) = progress_search(&m, opts.search_limit);
        searched = n;
        match found {
            Some(true) => a.proved = true,
            Some(false) => a.no_progress = true,
            None => {
                a.undecided = Some(format!(
                    "no blocked state is reachable, but a search of {n} global states found no wafer that finishes"
                ))
            }
        }
    }
    a.method = Method::Decomposed { local_states, searched };
}
