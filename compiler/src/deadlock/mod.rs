//! The deadlock analysis (docs/analysis.md): proves that no reachable state
//! of the untimed abstraction of a tool is a deadlock under the compiled
//! masks, or finds the shortest sequence of robot actions that reaches one;
//! finds wafers that can never finish; warns about deadlock patterns that
//! never forbid anything or that block all progress; and synthesises the
//! missing patterns ([`suggest`]).
//!
//! Two engines:
//!
//! * **explicit** ([`explicit`]): breadth-first search of every reachable
//!   canonical state (symmetric modules counted, not enumerated), exact;
//! * **decomposition** ([`decompose`]): for tools too large for that, one
//!   local model per robot with the rest of the tool as an environment that
//!   may fill and empty the modules it shares; sound for proving that the
//!   tool can always be drained (hence deadlock-free), with a directed
//!   global search to confirm what it finds.

pub mod auto;
pub mod budget;
pub mod compose;
pub mod decompose;
pub mod explicit;
pub mod model;
pub mod report;
pub mod suggest;
pub mod supervisor;
pub mod trace;

use crate::model::{Command, Tool};
use crate::program::Program;
use crate::Diagnostics;
use model::{Label, Model, Setup};
use std::collections::BTreeSet;

pub use report::describe_state;
pub use suggest::{suggest, Suggestion};
pub use trace::Trace;

/// How the analysis runs.
#[derive(Clone, Debug)]
pub struct Options {
    /// The explicit search is used when the estimated number of canonical
    /// states is at most this (and stops, falling back to decomposition, when
    /// it finds more).
    pub explicit_limit: usize,
    /// States the directed search of the decomposition may visit.
    pub search_limit: usize,
    /// Marked states the stuck-wafer check may visit.
    pub livelock_limit: usize,
    /// Also check every declared pattern (unused, blocking).
    pub pattern_checks: bool,
    /// Use the decomposition even where the explicit search would do (for
    /// cross-checking the two engines).
    pub force_decomposition: bool,
    /// Wall time and memory of the whole analysis (or `--suggest`).
    pub budget: budget::Budget,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            explicit_limit: 300_000,
            search_limit: 400_000,
            livelock_limit: 2_000_000,
            pattern_checks: true,
            force_decomposition: false,
            budget: budget::Budget::default(),
        }
    }
}

/// Which engine produced the result.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Method {
    /// Explicit search.
    Explicit {
        /// Reachable canonical states (with picks in flight where guards are unstable).
        states: usize,
        /// Of those, the states in which no pick is in flight.
        atomic_states: usize,
    },
    /// One local model per robot.
    Decomposed {
        /// Per robot: its name and the number of its reachable local states.
        local_states: Vec<(String, usize)>,
        /// Global states the directed search visited (0 when not needed).
        searched: usize,
    },
}

/// What kind of bad state a counterexample reaches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    /// A state with wafers from which no wafer can ever go back to the load port.
    Deadlock,
    /// A live state with a wafer that can never finish.
    StuckWafer,
    /// A state in which no wafer of the tool can move on (only new wafers can
    /// enter); found by the decomposition, not proved dead.
    Blocked,
}

/// How one step of a trace runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Phase {
    /// Issue the action and let it complete before the next step.
    Atomic,
    /// Issue the action; the steps up to its `complete` step run while it travels.
    Issue,
    /// The action issued earlier completes here.
    Complete,
}

/// One step of a counterexample: a concrete action.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Step {
    /// Action ID.
    pub action: u32,
    /// How it runs.
    pub phase: Phase,
    /// Step of the wafer the action moves (before the action).
    pub wafer_step: u8,
}

/// A path from the initial state to a bad state.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Counterexample {
    /// What is wrong with the final state.
    pub kind: Kind,
    /// The actions, in order.
    pub steps: Vec<Step>,
    /// The final state (concrete: module and arm slots as in [`model`]).
    pub state: Vec<u8>,
    /// For stuck wafers: the slots of the wafers that can never finish.
    pub stuck: Vec<usize>,
    /// The path is a shortest one (explicit search).
    pub shortest: bool,
    /// Bad states of this kind reachable in all (explicit search).
    pub count: usize,
    /// Deadlock patterns that forbid a pick in the final state, with the
    /// first such pick (action ID).
    pub forbidding: Vec<(u32, u32)>,
}

impl Counterexample {
    /// True when some step needs another action to complete while a pick travels.
    pub fn overlap(&self) -> bool {
        self.steps.iter().any(|s| s.phase != Phase::Atomic)
    }
}

/// How a declared pattern fared.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PatternUse {
    /// Reachable (state, pick) pairs in which it alone or with others forbids
    /// a pick that every other rule allows (explicit), or local states in
    /// which it does (decomposition).
    pub forbids: usize,
    /// Removing it makes some dead state live (explicit search only): the
    /// node of the shallowest such state is `blocks`.
    pub blocks: Option<Counterexample>,
    /// The tool cannot finish any wafer with it and can without it.
    pub kills: bool,
}

/// The result of the analysis of one tool.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// The engine.
    pub method: Method,
    /// Symmetry classes of modules (more than one module each).
    pub classes: Vec<Vec<usize>>,
    /// Picks whose guards are split into issue and completion.
    pub unstable: Vec<u32>,
    /// True when the tool is proved free of deadlocks and stuck wafers.
    pub proved: bool,
    /// True when no wafer can ever finish from the initial state.
    pub no_progress: bool,
    /// Deadlocks found (at most one: the shortest).
    pub deadlocks: Vec<Counterexample>,
    /// Stuck wafers or blocked states found (at most one).
    pub livelocks: Vec<Counterexample>,
    /// Per declared pattern.
    pub patterns: Vec<PatternUse>,
    /// The analysis could not decide (budget exhausted, or a candidate it
    /// could not confirm); the reason.
    pub undecided: Option<String>,
    /// Its diagnostics (errors for deadlocks and stuck wafers).
    pub diagnostics: Diagnostics,
    /// How permissive the masks are ([`supervisor::measure`]), or why
    /// that was not measured.
    pub masks: Result<supervisor::Permissiveness, String>,
    /// `pair_actions on` is the cause: the tool deadlocks (or makes no
    /// progress) with it and is proved without it.
    pub pair_rule_cause: bool,
}

impl Analysis {
    /// Nothing decided yet, for `setup` of `tool`.
    fn start(tool: &Tool, setup: &Setup) -> Analysis {
        Analysis {
            method: Method::Explicit { states: 0, atomic_states: 0 },
            classes: setup.classes.clone(),
            unstable: setup.unstable.iter().copied().collect(),
            proved: false,
            no_progress: false,
            deadlocks: Vec::new(),
            livelocks: Vec::new(),
            patterns: vec![PatternUse { forbids: 0, blocks: None, kills: false }; tool.deadlocks.len()],
            undecided: None,
            diagnostics: Diagnostics::new(),
            masks: Err("the global state space is too large for the explicit search (decomposition)".to_string()),
            pair_rule_cause: false,
        }
    }

    /// Every counterexample, deadlocks first.
    pub fn counterexamples(&self) -> impl Iterator<Item = &Counterexample> {
        self.deadlocks.iter().chain(&self.livelocks)
    }
}

/// Number of canonical states the explicit search may have to visit (an
/// upper bound, saturating).
pub fn estimate(p: &Program, s: &Setup) -> u128 {
    // The load port's slot holds the position in the supply cycle.
    let mut total: u128 = s.supply.len() as u128;
    let values = |m: usize| -> u128 { 1 + model::source_steps(p, m).len() as u128 };
    let mut seen = vec![false; s.n_mod];
    for c in &s.classes {
        let v = values(c[0]);
        let n = c.len() as u128;
        // multisets of size n over v values: C(n + v - 1, v - 1)
        let mut x: u128 = 1;
        for i in 0..(v - 1) {
            x = x * (n + v - 1 - i) / (i + 1);
        }
        total = total.saturating_mul(x);
        for &m in c {
            seen[m] = true;
        }
    }
    for (m, &seen) in seen.iter().enumerate() {
        if !seen && m != s.lp {
            total = total.saturating_mul(values(m));
        }
    }
    for (r, rb) in p.robots.iter().enumerate() {
        for arm in 1..=rb.arms {
            total = total.saturating_mul(1 + s.arm_contents[2 * r + arm as usize - 1].len() as u128);
        }
        if s.pair {
            total = total.saturating_mul(3);
        }
    }
    total.saturating_mul(1 + s.unstable.len() as u128)
}

/// Turns a path of canonical transitions into concrete actions, replaying it
/// on a concrete state. Returns the steps and the final concrete state.
pub fn concretise(m: &Model<'_>, init: &[u8], path: &[Label], canonical_states: &[Box<[u8]>]) -> (Vec<Step>, Vec<u8>) {
    let p = m.p;
    let mut c = init.to_vec();
    let mut steps = Vec::new();
    for (i, &l) in path.iter().enumerate() {
        let want = &canonical_states[i + 1];
        let a = l.action().expect("global paths have actions") as usize;
        let act = &p.actions[a];
        let class = act.target.map(|t| m.s.class_of[t.index()]).unwrap_or(usize::MAX);
        let mut candidates: Vec<usize> = vec![a];
        if class != usize::MAX {
            for b in &p.actions {
                if b.robot == act.robot && b.command == act.command && b.arm == act.arm && b.id.index() != a {
                    if let Some(t) = b.target {
                        if m.s.class_of[t.index()] == class {
                            candidates.push(b.id.index());
                        }
                    }
                }
            }
        }
        let mut done = false;
        for &b in &candidates {
            let Some((next, step)) = raw_step(m, &c, l, b) else { continue };
            let mut canon = next.clone();
            m.canonical(&mut canon);
            if canon[..] == want[..] {
                let phase = match l {
                    Label::Issue(_) => Phase::Issue,
                    Label::Complete(_) => Phase::Complete,
                    _ => Phase::Atomic,
                };
                steps.push(Step { action: b as u32, phase, wafer_step: step });
                c = next;
                done = true;
                break;
            }
        }
        assert!(done, "a canonical transition has a concrete image");
    }
    (steps, c)
}

/// One transition on a concrete (non-canonical) state, with action `b` in
/// place of the label's action.
fn raw_step(m: &Model<'_>, c: &[u8], l: Label, b: usize) -> Option<(Vec<u8>, u8)> {
    let p = m.p;
    let act = &p.actions[b];
    let r = act.robot.index();
    let t = (act.target?).index();
    let lp = m.s.lp;
    let arm = m.s.arm_slot(r, act.arm);
    let mut v = c.to_vec();
    let moved = |v: &[u8]| {
        if act.command == Command::Pick {
            if t == lp {
                m.s.loadport_step(v)
            } else {
                v[t] & model::STEP
            }
        } else {
            v[arm] & model::STEP
        }
    };
    match l {
        Label::Complete(_) => {
            let pend = v[m.s.pend_slot(r)];
            if pend == 0 || m.pending[r][pend as usize - 1] as usize != b {
                return None;
            }
            let step = moved(&v);
            v[m.s.pend_slot(r)] = 0;
            m.apply(&mut v, b);
            Some((v, step))
        }
        Label::Issue(_) => {
            if m.eval(c, b).is_some() {
                return None;
            }
            let i = m.pending[r].iter().position(|&x| x as usize == b)?;
            let step = moved(&v);
            v[m.s.pend_slot(r)] = i as u8 + 1;
            Some((v, step))
        }
        Label::Act(_) => {
            if m.eval(c, b).is_some() || m.busy(c, r) {
                return None;
            }
            let step = moved(&v);
            m.apply(&mut v, b);
            Some((v, step))
        }
        Label::Env(_) => None,
    }
}

/// The patterns forbidding some pick in state `s`, each with its first such
/// pick.
fn forbidding(m: &Model<'_>, s: &[u8]) -> Vec<(u32, u32)> {
    let mut out: Vec<(u32, u32)> = Vec::new();
    for r in 0..m.s.n_rob {
        if m.busy(s, r) {
            continue;
        }
        for &a in &m.s.moves[r] {
            for pi in m.forbidding_patterns(s, a as usize) {
                if !out.iter().any(|&(q, _)| q == pi) {
                    out.push((pi, a));
                }
            }
        }
    }
    out.sort_unstable();
    out
}

/// Builds the counterexample for node `i` of an explicit graph.
fn explicit_cex(
    m: &Model<'_>,
    g: &explicit::Graph,
    i: usize,
    kind: Kind,
    count: usize,
    stuck: Vec<usize>,
) -> Counterexample {
    let path = g.path_to(i);
    // The canonical states along the path.
    let mut nodes = vec![i];
    let mut x = i;
    while let Some((p, _)) = g.parent[x] {
        nodes.push(p as usize);
        x = p as usize;
    }
    nodes.reverse();
    let canon: Vec<Box<[u8]>> = nodes.iter().map(|&n| g.state(n).to_vec().into_boxed_slice()).collect();
    let (steps, state) = concretise(m, g.state(0), &path, &canon);
    // Map the stuck slots (canonical) to the concrete state: same content in
    // the same class.
    let canon_state = g.state(i);
    let mut stuck_concrete = Vec::new();
    for slot in stuck {
        let want = canon_state[slot];
        let c = if slot < m.s.n_mod { m.s.class_of[slot] } else { usize::MAX };
        let found = if c == usize::MAX {
            slot
        } else {
            *m.s.classes[c].iter().find(|&&o| state[o] == want && !stuck_concrete.contains(&o)).unwrap_or(&slot)
        };
        stuck_concrete.push(found);
    }
    let forbidding = forbidding(m, &state);
    Counterexample { kind, steps, state, stuck: stuck_concrete, shortest: true, count, forbidding }
}

/// Result of one explicit run.
struct ExplicitRun {
    graph: explicit::Graph,
    live: Vec<bool>,
    dead: Vec<usize>,
}

fn run_explicit(m: &Model<'_>, limit: usize) -> Option<ExplicitRun> {
    let g = explicit::Graph::explore(m, m.initial(), limit);
    if g.truncated {
        return None;
    }
    let live = g.live();
    let mut dead: Vec<usize> = (0..g.len()).filter(|&i| !live[i] && m.wafers(g.state(i)) > 0).collect();
    dead.sort_by_key(|&i| (g.depth[i], i));
    Some(ExplicitRun { graph: g, live, dead })
}

thread_local! {
    static ANALYSES: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// How many times this thread has run [`analyse`] (for the tests, through
/// `pipeline::runs`).
pub(crate) fn analyses() -> usize {
    ANALYSES.with(|a| a.get())
}

/// Analyses a compiled tool. `tool` and `src` give names and spans for the
/// diagnostics.
pub fn analyse(tool: &Tool, p: &Program, src: &str, opts: &Options) -> Analysis {
    ANALYSES.with(|a| a.set(a.get() + 1));
    let _budget = budget::start(opts.budget);
    let setup = Setup::new(tool, p);
    let mut a = Analysis::start(tool, &setup);
    let explicit_ok = !opts.force_decomposition && estimate(p, &setup) <= opts.explicit_limit as u128;
    let done = explicit_ok && analyse_explicit(tool, p, &setup, opts, &mut a);
    if !done && budget::reason().is_none() {
        decompose::analyse(tool, p, &setup, opts, &mut a);
    }
    if let Some(why) = budget::reason().filter(|_| !a.proved) {
        // A budget that ran out decides nothing that was not decided
        // before it did (a counterexample found stays found).
        if a.deadlocks.is_empty() && a.livelocks.is_empty() {
            a.no_progress = false;
        }
        a.undecided = Some(format!(
            "not proved within budget: {why} (raise it with `--budget SECONDS` or `--memory MIB`, or check with \
             `--no-deadlock`; a smaller tool or more deadlock patterns also shrink the search)"
        ));
    }
    let failed = !a.deadlocks.is_empty() || !a.livelocks.is_empty() || a.no_progress;
    if failed && p.options.pair_actions && budget::reason().is_none() {
        a.pair_rule_cause = without_pair_rule_proved(tool, p, opts);
    }
    a.diagnostics = report::diagnostics(tool, p, &setup, src, &a);
    a
}

/// The same program without the pair rule (its guards dropped, its setting
/// off) is proved by the explicit search: then the rule is what deadlocks
/// the tool, not a missing pattern.
pub(crate) fn without_pair_rule_proved(tool: &Tool, p: &Program, opts: &Options) -> bool {
    let mut q = p.clone();
    q.options.pair_actions = false;
    let mut code = Vec::with_capacity(q.masks.code.len());
    let mut entry = vec![0u32];
    for a in 0..q.actions.len() {
        code.extend(
            p.masks.program(a).iter().filter(|i| !matches!(i.op, crate::bytecode::Op::PairRule { .. })).cloned(),
        );
        entry.push(code.len() as u32);
    }
    q.masks.code = code;
    q.masks.entry = entry;
    let setup = Setup::new(tool, &q);
    if estimate(&q, &setup) > opts.explicit_limit as u128 {
        return false;
    }
    let mut b = Analysis::start(tool, &setup);
    let quick = Options { pattern_checks: false, ..opts.clone() };
    analyse_explicit(tool, &q, &setup, &quick, &mut b) && b.proved
}

/// The explicit engine; false when the state space is too large.
fn analyse_explicit(tool: &Tool, p: &Program, setup: &Setup, opts: &Options, a: &mut Analysis) -> bool {
    let two = Model::global(p, setup, true);
    let Some(run) = run_explicit(&two, opts.explicit_limit) else { return false };
    let atomic_states =
        (0..run.graph.len()).filter(|&i| (0..setup.n_rob).all(|r| !two.busy(run.graph.state(i), r))).count();
    a.method = Method::Explicit { states: run.graph.len(), atomic_states };
    a.masks = match &p.masks.supervisor {
        Some(t) => Ok(supervisor::Permissiveness::of_table(&t.stats)),
        None => supervisor::measure(p, setup, tool.deadlocks.len(), opts.explicit_limit, &run.graph),
    };
    a.no_progress = !run.live[0];
    // Counterexamples prefer paths without overlapping actions: the atomic
    // model (no pick in flight) is a part of the two-phase one.
    let atomic = Model::global(p, setup, false);
    let atomic_run = if setup.unstable.is_empty() || (run.dead.is_empty() && !a.no_progress) {
        None
    } else {
        run_explicit(&atomic, opts.explicit_limit)
    };
    // The counterexample for dead state `i` of the two-phase graph: the same
    // state in the atomic graph when it is there, else the shallowest
    // atomic dead state, else the two-phase path.
    let dead_cex = |i: usize, count: usize| -> Counterexample {
        if let Some(r2) = &atomic_run {
            if let Some(j) = r2.graph.states.get_index_of(run.graph.state(i)) {
                return explicit_cex(&atomic, &r2.graph, j, Kind::Deadlock, count, Vec::new());
            }
        }
        explicit_cex(&two, &run.graph, i, Kind::Deadlock, count, Vec::new())
    };
    if !run.dead.is_empty() {
        let cex = match atomic_run.as_ref().and_then(|r2| r2.dead.first().map(|&j| (r2, j))) {
            Some((r2, j)) => explicit_cex(&atomic, &r2.graph, j, Kind::Deadlock, run.dead.len(), Vec::new()),
            None => dead_cex(run.dead[0], run.dead.len()),
        };
        a.deadlocks.push(cex);
    }
    // Stuck wafers in live states.
    let mut livelock_checked = true;
    if run.dead.is_empty() && !a.no_progress {
        // Drainable everywhere (docs/analysis.md §3): no wafer can be stuck,
        // no product with a marked wafer needed (a synthesised table keeps
        // every reachable state drainable by construction).
        let stuck = if auto::drainable(&two, &run.graph).iter().all(|&d| d) {
            Some(Vec::new())
        } else {
            explicit::stuck_wafers(&two, &run.graph, &run.live, opts.livelock_limit)
        };
        match stuck {
            None => livelock_checked = false,
            Some(stuck) if !stuck.is_empty() => {
                let node = stuck[0].state;
                let mut chosen = None;
                if !setup.unstable.is_empty() {
                    if let Some(r2) = run_explicit(&atomic, opts.explicit_limit) {
                        if let Some(st) = explicit::stuck_wafers(&atomic, &r2.graph, &r2.live, opts.livelock_limit) {
                            if let Some(f) = st.first() {
                                let slots = st.iter().map(|x| x.slot).collect();
                                chosen = Some(explicit_cex(&atomic, &r2.graph, f.state, Kind::StuckWafer, 1, slots));
                            }
                        }
                    }
                }
                let slots = stuck.iter().map(|x| x.slot).collect();
                a.livelocks
                    .push(chosen.unwrap_or_else(|| explicit_cex(&two, &run.graph, node, Kind::StuckWafer, 1, slots)));
            }
            Some(_) => {}
        }
    }
    if !livelock_checked {
        a.undecided = Some(format!(
            "the stuck-wafer check would visit more than {} marked states; only deadlocks were checked",
            opts.livelock_limit
        ));
    }
    // A proof needs the searches to have run to their end within the budget.
    a.proved = a.deadlocks.is_empty()
        && a.livelocks.is_empty()
        && !a.no_progress
        && livelock_checked
        && budget::reason().is_none();
    if opts.pattern_checks && !tool.deadlocks.is_empty() && p.masks.supervisor.is_none() {
        for (pi, (count, _)) in explicit::pattern_use(&two, &run.graph, tool.deadlocks.len()).into_iter().enumerate() {
            a.patterns[pi].forbids = count;
        }
        // Blocking patterns: only where something is wrong.
        if !run.dead.is_empty() || a.no_progress {
            let dead_keys: BTreeSet<&[u8]> = run.dead.iter().map(|&i| run.graph.state(i)).collect();
            for (pi, twin) in twins(tool).into_iter().enumerate() {
                // A pattern with an identical twin never blocks or kills
                // alone (the twin forbids the same picks): no search needed.
                if twin {
                    continue;
                }
                let mut m = Model::global(p, setup, true);
                m.disabled.insert(pi as u32);
                let Some(r2) = run_explicit(&m, opts.explicit_limit) else { continue };
                a.patterns[pi].kills = a.no_progress && r2.live[0];
                // It blocks when every dead state of the full model is live
                // without it: it alone keeps them from progress.
                let all_live = !run.dead.is_empty()
                    && dead_keys.iter().all(|k| r2.graph.states.get_index_of(*k).is_some_and(|i| r2.live[i]));
                if all_live {
                    a.patterns[pi].blocks = Some(dead_cex(run.dead[0], 1));
                }
            }
        }
    }
    true
}

/// Per declared pattern: another pattern forbids exactly the same picks
/// (same arms held, modules full and steps, whatever the order or label).
fn twins(tool: &Tool) -> Vec<bool> {
    let key = |d: &crate::model::DeadlockPattern| {
        let mut holding: Vec<(usize, u32)> = d.holding.iter().map(|h| (h.robot, h.arm)).collect();
        let mut full: Vec<usize> = d.full.iter().map(|f| f.module).collect();
        let mut steps = d.steps.clone();
        holding.sort_unstable();
        holding.dedup();
        full.sort_unstable();
        full.dedup();
        steps.sort_unstable();
        steps.dedup();
        (holding, full, steps)
    };
    let keys: Vec<_> = tool.deadlocks.iter().map(key).collect();
    (0..keys.len()).map(|i| keys.iter().enumerate().any(|(j, k)| j != i && *k == keys[i])).collect()
}

/// The name of an action for people: `VTM pick arm 2 Chamber1.1`.
pub fn action_text(tool: &Tool, a: usize) -> String {
    let act = &tool.actions[a];
    let robot = &tool.robots[act.robot].name;
    let target = act.target.map_or(String::new(), |t| tool.modules[t].name.clone());
    match act.command {
        Command::NoOp => format!("{robot} no-op"),
        Command::Move => format!("{robot} move to {target}"),
        Command::Pick => format!("{robot} pick arm {} {target}", act.arm),
        Command::Place => format!("{robot} place arm {} {target}", act.arm),
    }
}
