//! Synthesis of deadlock patterns (`ctoolc check --suggest`,
//! docs/analysis.md §5).
//!
//! Candidates are patterns of the reference's kind, "do not fill your last
//! free arm with a wafer whose next group, served by you, is full", for
//! every robot and every step of the wafers it picks, and their extensions
//! by the groups further downstream (the reference's ATM pattern is one).
//! Each candidate set is checked by pasting it into the source and running
//! the analysis again; among the sets that make the tool proved, the one
//! that removes the fewest reachable states is chosen (small sets are tried
//! exhaustively, larger ones greedily, then pruned).

use super::decompose;
use super::explicit;
use super::model::{Model, Setup};
use super::report::{module_list, state_text};
use super::{estimate, Options};
use crate::model::{Command, Tool};
use crate::program::Program;
use crate::transfer::TransferGraph;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

/// A candidate pattern: robot, the arms it must hold, the modules that must
/// be full, the step of the picked wafer.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Candidate {
    /// Robot index.
    pub robot: usize,
    /// Its arms (all of them).
    pub arms: Vec<u32>,
    /// Modules that must be full, ascending (empty for `never`).
    pub full: Vec<usize>,
    /// Step of the picked wafer.
    pub step: u32,
    /// 0: the reference's kind (the next group, served by the robot) or a
    /// pick of wafers the robot cannot place at all; 1: the next groups
    /// further downstream too; 2: another step's group; 3: found by the
    /// supervisor synthesis.
    pub tier: u8,
    /// Forbid the pick outright (the robot can place such wafers nowhere):
    /// one pattern per arm, each holding only that arm.
    pub never: bool,
    /// Patterns found by the supervisor synthesis: their text (one pattern
    /// per symmetric image), used instead of the fields above.
    pub custom: Option<String>,
    /// The steps the robot's other arms must carry (`carrying`; empty: any),
    /// found by narrowing a proved pattern (docs/analysis.md §5).
    pub carrying: Vec<u32>,
}

impl Candidate {
    /// The label: `VTM would fill its last arm (Airlock_Exit full)`.
    pub fn label(&self, tool: &Tool) -> String {
        let r = &tool.robots[self.robot];
        if self.never {
            return format!("{} cannot place step-{} wafers", r.name, self.step);
        }
        let full = module_list(tool, &self.full).join(", ");
        if r.arms == 1 {
            format!("{} would fill its only arm ({full} full)", r.name)
        } else {
            format!("{} would fill its last arm ({full} full)", r.name)
        }
    }
    /// The pattern(s) in `.ctool` syntax, indented for the tool block.
    pub fn text(&self, tool: &Tool) -> String {
        if let Some(t) = &self.custom {
            return t.clone();
        }
        let r = &tool.robots[self.robot];
        if self.never {
            return self
                .arms
                .iter()
                .map(|a| {
                    format!(
                        "    deadlock \"{}\" {{\n        holding {}.{a}\n        step {}\n    }}\n",
                        self.label(tool),
                        r.name,
                        self.step
                    )
                })
                .collect();
        }
        let holding: Vec<String> = self.arms.iter().map(|a| format!("{}.{a}", r.name)).collect();
        let carrying = if self.carrying.is_empty() {
            String::new()
        } else {
            let steps: Vec<String> = self.carrying.iter().map(u32::to_string).collect();
            format!("        carrying {}\n", steps.join(", "))
        };
        format!(
            "    deadlock \"{}\" {{\n        holding {}\n        full {}\n        step {}\n{carrying}    }}\n",
            self.label(tool),
            holding.join(", "),
            module_list(tool, &self.full).join(", "),
            self.step
        )
    }
}

/// One proposed pattern.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Proposed {
    /// The pattern, ready to paste into the tool block.
    pub text: String,
    /// Reachable picks it forbids (explicit: (state, pick) pairs; decomposition: local states).
    pub forbids: usize,
}

/// What `--suggest` proposes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Suggestion {
    /// The patterns; empty when nothing is needed or nothing was found.
    pub patterns: Vec<Proposed>,
    /// Reachable states (explicit) or local states (decomposition) before.
    pub states_before: usize,
    /// The same with the patterns.
    pub states_after: usize,
    /// The tool was already proved; nothing to add.
    pub already_proved: bool,
    /// The patterns, pasted into the source, make the analysis prove the tool.
    pub verified: bool,
    /// Candidate sets that were analysed.
    pub tried: usize,
    /// The engine (`explicit` or `decomposition`).
    pub engine: &'static str,
    /// An example of a reachable state that the patterns remove (explicit).
    pub example_removed: Option<String>,
    /// Why no patterns were found, when that is known.
    pub why_none: Option<String>,
}

impl Suggestion {
    /// All proposed patterns as one block of text.
    pub fn text(&self) -> String {
        self.patterns.iter().map(|p| p.text.as_str()).collect()
    }
}

/// The source with `patterns` pasted before the closing brace of the tool.
pub fn paste(src: &str, patterns: &str) -> String {
    let pos = src.rfind('}').expect("a tool block");
    let before = src[..pos].trim_end();
    format!("{before}\n\n    // suggested by `ctoolc check --suggest`\n{patterns}{}", &src[pos..])
}

/// The candidate patterns of a tool, in a fixed order (robots in order,
/// then steps, then tiers).
pub fn candidates(tool: &Tool, p: &Program) -> Vec<Candidate> {
    let s = Setup::new(tool, p);
    let g = TransferGraph::build(tool);
    let lp = s.lp;
    let k_max = s.k_max;
    let mut out: Vec<Candidate> = Vec::new();
    let declared = |r: usize, k: u32, full: &BTreeSet<usize>, arms: usize| {
        tool.deadlocks.iter().any(|d| {
            let f: BTreeSet<usize> = d.full.iter().map(|x| x.module).collect();
            d.robots == [r] && d.steps == [k] && f == *full && d.holding.len() == arms
        })
    };
    for (r, rb) in tool.robots.iter().enumerate() {
        let mut src_steps = BTreeSet::new();
        let mut places: BTreeSet<usize> = BTreeSet::new();
        let mut to_lp = false;
        for a in &p.actions[p.robot_actions(ctool_program::RobotId::from_index(r))] {
            match (a.command, a.target) {
                (Command::Pick, Some(t)) => src_steps.extend(super::model::source_steps(p, t.index())),
                (Command::Place, Some(t)) if t.index() != lp => {
                    places.insert(t.index());
                }
                (Command::Place, Some(_)) => to_lp = true,
                _ => {}
            }
        }
        let arms: Vec<u32> = (1..=rb.arms).collect();
        let push = |c: Candidate, out: &mut Vec<Candidate>| {
            let full: BTreeSet<usize> = c.full.iter().copied().collect();
            if (c.never || !declared(r, c.step, &full, rb.arms as usize)) && !out.contains(&c) {
                out.push(c);
            }
        };
        for &k in &src_steps {
            let next: Vec<usize> = places.iter().copied().filter(|&m| p.modules[m].steps.contains(&(k + 1))).collect();
            if next.is_empty() {
                if !(to_lp && p.is_last_step(k + 1)) {
                    // It can place such wafers nowhere: never pick them.
                    push(
                        Candidate {
                            robot: r,
                            arms: arms.clone(),
                            full: Vec::new(),
                            step: k,
                            tier: 0,
                            never: true,
                            custom: None,
                            carrying: Vec::new(),
                        },
                        &mut out,
                    );
                }
                continue;
            }
            let mut full: BTreeSet<usize> = next.iter().copied().collect();
            let mut frontier: BTreeSet<usize> = full.clone();
            let mut step = k + 1;
            for level in 0..3u8 {
                if level > 0 {
                    // Extend by the modules the frontier passes its wafers to.
                    let mut nf = BTreeSet::new();
                    for &m in &frontier {
                        if let Some(&n) = g.nodes.get(&(m, step)) {
                            for e in g.graph.edges(n) {
                                let (to, _) = g.graph[petgraph::visit::EdgeRef::target(&e)];
                                if to != lp {
                                    nf.insert(to);
                                }
                            }
                        }
                    }
                    if nf.is_empty() || nf.iter().all(|m| full.contains(m)) {
                        break;
                    }
                    full.extend(nf.iter().copied());
                    frontier = nf;
                    step += 1;
                }
                let tier = level.min(1);
                push(
                    Candidate {
                        robot: r,
                        arms: arms.clone(),
                        full: full.iter().copied().collect(),
                        step: k,
                        tier,
                        never: false,
                        custom: None,
                        carrying: Vec::new(),
                    },
                    &mut out,
                );
            }
            // Another step's whole group.
            for t in 2..k_max {
                if t == k + 1 {
                    continue;
                }
                let group: Vec<usize> =
                    p.recipe[t as usize - 1].iter().map(|&m| m.index()).filter(|&m| m != lp).collect();
                if group.is_empty() {
                    continue;
                }
                push(
                    Candidate {
                        robot: r,
                        arms: arms.clone(),
                        full: group,
                        step: k,
                        tier: 2,
                        never: false,
                        custom: None,
                        carrying: Vec::new(),
                    },
                    &mut out,
                );
            }
        }
    }
    out
}

/// The outcome of analysing one candidate set.
#[derive(Clone, Debug)]
pub(super) struct Eval {
    pub(super) proved: bool,
    /// No wafer can finish from the initial state (explicit only).
    no_progress: bool,
    /// Lower is better; (0, 0) when proved.
    badness: (usize, usize),
    states: usize,
    forbids: Vec<usize>,
    explicit: bool,
    /// Explicit: the reachable states (for the removed example).
    keys: Option<Vec<Box<[u8]>>>,
}

/// Local states a local model may have while candidates are compared (a
/// candidate whose model is larger counts as not proved).
pub(super) const LOCAL_LIMIT: usize = 50_000;

pub(super) type Cache = BTreeMap<String, decompose::Local>;

pub(super) fn evaluate(
    tool: &Tool,
    src: &str,
    set: &[&Candidate],
    opts: &Options,
    keep_keys: bool,
    cache: &mut Cache,
) -> Option<Eval> {
    // Past the budget, a search's result is truncated: nothing to compare.
    if super::budget::reason().is_some() {
        return None;
    }
    let text: String = set.iter().map(|c| c.text(tool)).collect();
    let patched = if set.is_empty() { src.to_string() } else { paste(src, &text) };
    let c = crate::lower::front(&patched)?;
    let n_declared = tool.deadlocks.len();
    let setup = Setup::new(&c.tool, &c.program);
    let n_pat = c.tool.deadlocks.len();
    if estimate(&c.program, &setup) <= opts.explicit_limit as u128 {
        let m = Model::global(&c.program, &setup, true);
        let g = explicit::Graph::explore(&m, m.initial(), opts.explicit_limit);
        if !g.truncated {
            let live = g.live();
            let dead = (0..g.len()).filter(|&i| !live[i] && m.wafers(g.state(i)) > 0).count();
            let stuck = if dead == 0 && live[0] {
                explicit::stuck_wafers(&m, &g, &live, opts.livelock_limit).map_or(1, |v| v.len())
            } else {
                0
            };
            let bad = dead + stuck + (!live[0]) as usize;
            let uses = explicit::pattern_use(&m, &g, n_pat);
            let keys = keep_keys
                .then(|| g.states.iter().filter(|k| (0..setup.n_rob).all(|r| !m.busy(k, r))).cloned().collect());
            return Some(Eval {
                proved: bad == 0,
                no_progress: !live[0],
                badness: (bad, 0),
                // States with no pick in flight: comparable between models
                // whose unstable picks differ.
                states: (0..g.len()).filter(|&i| (0..setup.n_rob).all(|r| !m.busy(g.state(i), r))).count(),
                forbids: uses[n_declared..].iter().map(|u| u.0).collect(),
                explicit: true,
                keys,
            });
        }
    }
    let d = decompose::decompose_cached(&c.program, &setup, n_pat, LOCAL_LIMIT.min(opts.explicit_limit), cache);
    if super::budget::reason().is_some() {
        return None;
    }
    let first = if d.terminal.is_some() {
        2
    } else if d.blocked.is_some() || d.truncated || d.budget_exhausted {
        1
    } else {
        0
    };
    let forbids = (n_declared..n_pat).map(|pi| d.locals.iter().map(|l| l.forbids[pi]).sum()).collect();
    Some(Eval {
        proved: first == 0,
        no_progress: false,
        badness: (first, d.surviving),
        states: d.locals.iter().map(|l| l.states).sum(),
        forbids,
        explicit: false,
        keys: None,
    })
}

/// Proposes patterns that make the tool proved (docs/analysis.md §5).
pub fn suggest(tool: &Tool, p: &Program, src: &str, opts: &Options) -> Suggestion {
    let _budget = super::budget::start(opts.budget);
    let mut out = suggest_within_budget(tool, p, src, opts);
    if let Some(why) = super::budget::reason() {
        // Whatever was found before the budget ran out is reported as is,
        // but nothing found later can be claimed.
        if !out.verified {
            out.why_none = Some(format!(
                "stopped, not proved within budget: {why}; raise it with `--budget SECONDS` or `--memory MIB`"
            ));
        }
    }
    out
}

pub(super) fn suggest_within_budget(tool: &Tool, _p: &Program, src: &str, opts: &Options) -> Suggestion {
    let p = _p;
    let pool = candidates(tool, p);
    let mut cache = Cache::new();
    let mut tried = 0;
    let base = evaluate(tool, src, &[], opts, true, &mut cache).expect("the tool compiles");
    tried += 1;
    let engine = if base.explicit { "explicit" } else { "decomposition" };
    let mut out = Suggestion {
        patterns: Vec::new(),
        states_before: base.states,
        states_after: base.states,
        already_proved: base.proved,
        verified: base.proved,
        tried: 0,
        engine,
        example_removed: None,
        why_none: None,
    };
    // Patterns cannot undo the pair rule: name it instead of searching.
    if !base.proved && p.options.pair_actions && super::without_pair_rule_proved(tool, p, opts) {
        out.why_none = Some(
            "the cause is `options { pair_actions on }`: without it the tool is proved, and no deadlock pattern can \
             undo the pair rule; turn it off"
                .to_string(),
        );
        return out;
    }
    if base.proved {
        out.tried = tried;
        return out;
    }
    if base.no_progress {
        out.tried = tried;
        out.why_none = Some(
            "no wafer can finish even now: patterns can only be added, so first relax or remove the ones that stop every wafer"
                .to_string(),
        );
        return out;
    }
    // Score: (states removed, number of patterns, picks forbidden).
    let score = |e: &Eval, n: usize| (base.states.saturating_sub(e.states), n, e.forbids.iter().sum::<usize>());
    let mut best: Option<(Vec<usize>, Eval)> = None;
    // Small candidate sets, exhaustively: first from tiers 0 and 1, then
    // from all tiers.
    if base.explicit {
        for (max_tier, max_size) in [(1u8, 3usize), (2, 2)] {
            if best.is_some() {
                break;
            }
            let sub: Vec<usize> = (0..pool.len()).filter(|&i| pool[i].tier <= max_tier).collect();
            if sub.len() > 40 {
                continue;
            }
            for size in 1..=max_size.min(sub.len()) {
                if best.is_some() && size > 2 {
                    break;
                }
                let mut idx: Vec<usize> = (0..size).collect();
                loop {
                    let chosen: Vec<usize> = idx.iter().map(|&i| sub[i]).collect();
                    let set: Vec<&Candidate> = chosen.iter().map(|&i| &pool[i]).collect();
                    tried += 1;
                    if let Some(e) = evaluate(tool, src, &set, opts, false, &mut cache) {
                        if e.proved && best.as_ref().is_none_or(|(bi, be)| score(&e, size) < score(be, bi.len())) {
                            best = Some((chosen, e));
                        }
                    }
                    // Next combination of `size` out of `sub.len()`.
                    let mut i = size;
                    let mut advanced = false;
                    while i > 0 {
                        i -= 1;
                        if idx[i] < sub.len() - size + i {
                            idx[i] += 1;
                            for j in i + 1..size {
                                idx[j] = idx[j - 1] + 1;
                            }
                            advanced = true;
                            break;
                        }
                    }
                    if !advanced {
                        break;
                    }
                }
            }
        }
    }
    // The maximally permissive supervisor, expressed as patterns.
    let mut pool = pool;
    if best.is_none() && base.explicit {
        let sup = supervisor(tool, p, src, opts);
        if let Err(why) = &sup {
            out.why_none = Some(why.clone());
        }
        if let Ok(sup) = sup {
            let first = pool.len();
            pool.extend(sup);
            let idx: Vec<usize> = (first..pool.len()).collect();
            let set: Vec<&Candidate> = idx.iter().map(|&i| &pool[i]).collect();
            tried += 1;
            if let Some(e) = evaluate(tool, src, &set, opts, false, &mut cache) {
                if e.proved {
                    // Drop what the others make unnecessary.
                    let mut idx = idx;
                    let mut e = e;
                    for k in (0..idx.len()).rev() {
                        let without: Vec<usize> =
                            idx.iter().copied().enumerate().filter(|&(j, _)| j != k).map(|x| x.1).collect();
                        let set: Vec<&Candidate> = without.iter().map(|&j| &pool[j]).collect();
                        tried += 1;
                        if let Some(e2) = evaluate(tool, src, &set, opts, false, &mut cache) {
                            if e2.proved {
                                idx = without;
                                e = e2;
                            }
                        }
                    }
                    best = Some((idx, e));
                }
            }
        }
    }
    // Greedy: add the candidate that lowers the badness most (then removes
    // the fewest states) until proved; then drop what is not needed. First
    // with the patterns of the reference's kind only, then with extensions,
    // then with every candidate.
    for max_tier in [0u8, 1, 2] {
        if best.is_some() {
            break;
        }
        let mut chosen: Vec<usize> = Vec::new();
        let mut current = base.clone();
        while !current.proved {
            let mut pick: Option<(usize, Eval)> = None;
            for i in 0..pool.len() {
                if chosen.contains(&i) || pool[i].tier > max_tier {
                    continue;
                }
                let mut set: Vec<&Candidate> = chosen.iter().map(|&j| &pool[j]).collect();
                set.push(&pool[i]);
                tried += 1;
                let Some(e) = evaluate(tool, src, &set, opts, false, &mut cache) else { continue };
                let key = (e.badness, base.states.saturating_sub(e.states));
                if pick.as_ref().is_none_or(|(_, pe)| key < (pe.badness, base.states.saturating_sub(pe.states))) {
                    pick = Some((i, e));
                }
            }
            let Some((i, e)) = pick else { break };
            if e.badness >= current.badness && !e.proved {
                break; // no candidate helps
            }
            chosen.push(i);
            current = e;
        }
        if current.proved {
            for k in (0..chosen.len()).rev() {
                let without: Vec<usize> =
                    chosen.iter().copied().enumerate().filter(|&(j, _)| j != k).map(|x| x.1).collect();
                let set: Vec<&Candidate> = without.iter().map(|&j| &pool[j]).collect();
                tried += 1;
                if let Some(e) = evaluate(tool, src, &set, opts, false, &mut cache) {
                    if e.proved {
                        chosen = without;
                        current = e;
                    }
                }
            }
            best = Some((chosen, current));
        }
    }
    let Some((mut idx, e)) = best else {
        out.tried = tried;
        return out;
    };
    idx.sort_unstable();
    // Each pattern as narrow as the proof allows: what the other arms carry.
    narrow(tool, p, src, opts, &mut pool, &idx, &mut cache, &mut tried);
    out.tried = tried;
    // Re-evaluate the final set, for its states and the removed example.
    let set: Vec<&Candidate> = idx.iter().map(|&i| &pool[i]).collect();
    let fin = evaluate(tool, src, &set, opts, true, &mut cache).unwrap_or(e);
    // A candidate may be several patterns (one per arm, or per symmetric
    // image): its count is the sum of theirs.
    let mut k = 0;
    out.patterns = set
        .iter()
        .map(|c| {
            let text = c.text(tool);
            let n = text.matches("deadlock \"").count();
            let forbids = fin.forbids.iter().skip(k).take(n).sum();
            k += n;
            Proposed { text, forbids }
        })
        .collect();
    out.states_after = fin.states;
    out.verified = fin.proved;
    if let (Some(before), Some(after)) = (&base.keys, &fin.keys) {
        let after: BTreeSet<&[u8]> = after.iter().map(|k| &k[..]).collect();
        let s = Setup::new(tool, p);
        // Breadth-first order: the first missing state is a shallowest one.
        if let Some(k) = before.iter().find(|k| !after.contains(&k[..])) {
            let mut t = String::new();
            let _ = write!(t, "{}", state_text(tool, &s, k));
            out.example_removed = Some(t);
        }
    }
    out
}

/// The steps of the wafers robot `r`'s arms can hold: those of the wafers
/// it picks.
fn held_steps(p: &Program, r: usize) -> BTreeSet<u32> {
    let mut steps = BTreeSet::new();
    for a in &p.actions[p.robot_actions(ctool_program::RobotId::from_index(r))] {
        if let (Command::Pick, Some(t)) = (a.command, a.target) {
            steps.extend(super::model::source_steps(p, t.index()));
        }
    }
    steps
}

/// Narrows each chosen pattern of the robot's whole arm set: a step is
/// dropped from what its other arms may carry while the set stays proved
/// (ascending steps; the first drop that fails keeps that step).
#[allow(clippy::too_many_arguments)]
pub(super) fn narrow(
    tool: &Tool,
    p: &Program,
    src: &str,
    opts: &Options,
    pool: &mut [Candidate],
    chosen: &[usize],
    cache: &mut Cache,
    tried: &mut usize,
) {
    for &i in chosen {
        let c = &pool[i];
        if c.never || c.custom.is_some() || c.arms.len() < 2 {
            continue;
        }
        let all: Vec<u32> = held_steps(p, c.robot).into_iter().collect();
        let mut keep = all.clone();
        for &s in &all {
            if keep.len() == 1 || super::budget::reason().is_some() {
                break;
            }
            let trial: Vec<u32> = keep.iter().copied().filter(|&x| x != s).collect();
            pool[i].carrying = trial.clone();
            let set: Vec<&Candidate> = chosen.iter().map(|&j| &pool[j]).collect();
            *tried += 1;
            if evaluate(tool, src, &set, opts, false, cache).is_some_and(|e| e.proved) {
                keep = trial;
            }
        }
        pool[i].carrying = if keep.len() == all.len() { Vec::new() } else { keep };
    }
}

/// A pattern of the supervisor synthesis: robot, held arms, full modules,
/// step.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct SupPattern {
    robot: usize,
    holding: BTreeSet<u32>,
    full: BTreeSet<usize>,
    step: u8,
}

/// Does `pat` forbid pick `a` in state `st` (semantics §5.1, with the
/// picked module dropped from `full` as the compiler does)?
fn sup_matches(p: &Program, s: &Setup, pat: &SupPattern, st: &[u8], a: usize) -> bool {
    let act = &p.actions[a];
    if act.robot.index() != pat.robot || act.command != Command::Pick {
        return false;
    }
    let t = act.target.expect("target").index();
    let w = if t == s.lp { s.loadport_step(st) } else { st[t] & super::model::STEP };
    w == pat.step
        && pat.full.iter().all(|&f| f == t || st[f] != 0)
        && pat.holding.iter().all(|&y| y == act.arm || st[s.arm_slot(pat.robot, y)] != 0)
}

/// The symmetric images of a pattern (its `full` set permuted within each
/// symmetry class); `None` when there would be more than 8.
fn sup_images(s: &Setup, pat: &SupPattern) -> Option<Vec<SupPattern>> {
    sup_images_of(&s.classes, pat)
}

fn sup_images_of(classes: &[Vec<usize>], pat: &SupPattern) -> Option<Vec<SupPattern>> {
    let mut images = vec![pat.clone()];
    for c in classes {
        let k = c.iter().filter(|m| pat.full.contains(m)).count();
        if k == 0 || k == c.len() {
            continue;
        }
        let mut subsets: Vec<Vec<usize>> = Vec::new();
        let n = c.len();
        for mask in 0u32..(1 << n.min(20)) {
            if mask.count_ones() as usize == k {
                subsets.push((0..n).filter(|i| mask >> i & 1 == 1).map(|i| c[i]).collect());
            }
        }
        let mut next = Vec::new();
        for img in &images {
            for sub in &subsets {
                let mut q = img.clone();
                for m in c {
                    q.full.remove(m);
                }
                q.full.extend(sub.iter().copied());
                if !next.contains(&q) {
                    next.push(q);
                }
            }
        }
        images = next;
        if images.len() > 8 {
            return None;
        }
    }
    Some(images)
}

/// Why the supervisor synthesis fails when patterns cannot say what is needed.
const EXPRESS: &str = "the picks that must be forbidden depend on more than deadlock patterns can test (which modules \
     are full and which of the picking robot's own arms are loaded): for example on another robot's arm, which a pattern \
     cannot name when the arm numbers coincide (semantics section 5.1), or on the steps of the wafers on the arms";

/// The maximally permissive way to keep the tool out of dead states by
/// forbidding picks (places cannot be forbidden), written as deadlock
/// patterns. One round: the largest set W of reachable states from which a
/// wafer can always still go back to the load port without leaving W, and
/// which no place leaves; then, for every pick that leaves W, the most
/// specific pattern that forbids it, generalised while it forbids no more
/// picks that stay in W. Patterns cannot tell every state apart (they see
/// which modules are full and which arms hold a wafer, not the wafers'
/// steps), so a pattern may forbid more than needed: the rounds repeat on
/// the tool with the patterns so far until it is proved (at most 12).
/// `None` when W loses the initial state.
fn supervisor(tool: &Tool, p0: &Program, src: &str, opts: &Options) -> Result<Vec<Candidate>, String> {
    // The symmetry classes of the tool as declared: every pattern comes with
    // all its images under them.
    let classes = Setup::new(tool, p0).classes;
    let mut found: Vec<SupPattern> = Vec::new();
    // Metered: a large tool has hundreds of thousands of forbidden pairs, and
    // each generalisation step scans the allowed ones (`suggest` words the
    // reason when the budget runs out).
    let spent = || super::budget::over(0, "pattern synthesis from the supervisor");
    for _round in 0..12 {
        if spent() {
            return Err("the budget ran out".to_string());
        }
        let text = sup_text(tool, &classes, &found).ok_or_else(|| EXPRESS.to_string())?;
        let patched = if found.is_empty() { src.to_string() } else { paste(src, &text) };
        let c = crate::lower::front(&patched).ok_or_else(|| "the patterns do not compile".to_string())?;
        let p = &c.program;
        let s = Setup::new(&c.tool, p);
        let m = Model::global(p, &s, true);
        let g = explicit::Graph::explore(&m, m.initial(), opts.explicit_limit);
        if g.truncated {
            return Err("the state space is too large".to_string());
        }
        let (in_w, forbidden, allowed) = super::supervisor::synthesise(p, &g);
        if !in_w[0] {
            return Err(if found.is_empty() {
                "whatever picks are forbidden, some sequence of places leads to a dead state (places cannot be forbidden)"
                    .to_string()
            } else {
                EXPRESS.to_string()
            });
        }
        if forbidden.is_empty() {
            break;
        }
        let covers = |pat: &SupPattern, pairs: &[(usize, usize)]| -> Option<usize> {
            let imgs = sup_images(&s, pat)?;
            Some(pairs.iter().filter(|&&(st, a)| imgs.iter().any(|q| sup_matches(p, &s, q, g.state(st), a))).count())
        };
        let before = found.len();
        for &(st, a) in &forbidden {
            if spent() {
                return Err("the budget ran out".to_string());
            }
            let state = g.state(st);
            let act = &p.actions[a];
            let r = act.robot.index();
            let t = act.target.expect("target").index();
            let mut pat = SupPattern {
                robot: r,
                holding: (1..=p.robots[r].arms).filter(|&y| y == act.arm || state[s.arm_slot(r, y)] != 0).collect(),
                full: (0..s.n_mod).filter(|&f| f != s.lp && f != t && state[f] != 0).collect(),
                step: if t == s.lp { s.loadport_step(state) } else { state[t] & super::model::STEP },
            };
            if found.iter().any(|q| q == &pat) {
                continue;
            }
            let Some(base) = covers(&pat, &allowed) else { continue };
            // Generalise: drop full modules, then held arms, while it forbids
            // no more of the picks that stay in W.
            let fulls: Vec<usize> = pat.full.iter().copied().collect();
            for f in fulls {
                let mut q = pat.clone();
                q.full.remove(&f);
                if covers(&q, &allowed).is_some_and(|n| n <= base) {
                    pat = q;
                }
            }
            let arms: Vec<u32> = pat.holding.iter().copied().filter(|&y| y != act.arm).collect();
            for y in arms {
                let mut q = pat.clone();
                q.holding.remove(&y);
                if covers(&q, &allowed).is_some_and(|n| n <= base) {
                    pat = q;
                }
            }
            if !found.contains(&pat) {
                found.push(pat);
            }
        }
        if found.len() == before {
            return Err(EXPRESS.to_string());
        }
    }
    found.sort();
    let out = found
        .iter()
        .map(|pat| Candidate {
            robot: pat.robot,
            arms: pat.holding.iter().copied().collect(),
            full: pat.full.iter().copied().collect(),
            step: pat.step as u32,
            tier: 3,
            never: false,
            custom: sup_text(tool, &classes, std::slice::from_ref(pat)),
            carrying: Vec::new(),
        })
        .collect();
    Ok(out)
}

/// The text of supervisor patterns, each with its symmetric images.
fn sup_text(tool: &Tool, classes: &[Vec<usize>], pats: &[SupPattern]) -> Option<String> {
    let mut text = String::new();
    for pat in pats {
        let rb = &tool.robots[pat.robot];
        for q in sup_images_of(classes, pat)? {
            let holding: Vec<String> = q.holding.iter().map(|y| format!("{}.{y}", rb.name)).collect();
            let full: Vec<usize> = q.full.iter().copied().collect();
            let label = if full.is_empty() {
                format!("{} must not pick step-{} wafers (holding {})", rb.name, q.step, holding.join(", "))
            } else {
                format!(
                    "{} must not pick step-{} wafers while {} full (holding {})",
                    rb.name,
                    q.step,
                    module_list(tool, &full).join(", "),
                    holding.join(", ")
                )
            };
            let _ = write!(text, "    deadlock \"{label}\" {{\n        holding {}\n", holding.join(", "));
            if !full.is_empty() {
                let _ = writeln!(text, "        full {}", module_list(tool, &full).join(", "));
            }
            let _ = write!(text, "        step {}\n    }}\n", q.step);
        }
    }
    Some(text)
}
