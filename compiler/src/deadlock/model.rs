//! The untimed abstract model of a tool (docs/analysis.md §2).
//!
//! A state is a byte vector: one slot per module (0 = empty, `k` = a wafer
//! at recipe step `k`), one slot per robot arm, and, when needed, one slot
//! per robot for the pair rule's last command and one for a pick in flight.
//! Bit 7 of a wafer slot marks one wafer (the stuck-wafer check follows it).
//!
//! Transitions are the picks and places that the compiled mask bytecode
//! allows, evaluated on the abstract state: robots and modules are idle (a
//! process, pump-back or travel always ends), nothing is reserved unless a
//! pick is in flight, and the load port hands out and takes back wafers
//! without limit. A pick whose deadlock guard reads state that another robot
//! can change while the pick travels (an *unstable* guard) is split into an
//! issue (guards evaluated) and a completion (the wafer moves), so that the
//! other robots may act in between, as in the simulator.
//!
//! Modules that the tool cannot tell apart (same steps, same actions of the
//! same robots and arms with the same mask programs, same deadlock patterns)
//! form a symmetry class; states are kept canonical by sorting the contents
//! of each class, so a class is counted, not enumerated.

use crate::bytecode::{DeadlockGuard, Instr, Op, Reason};
use crate::model::{Command, ModuleKind, StartState, Tool};
use crate::program::Program;
use ctool_program::interp::{self, GuardState};
use ctool_program::{ModuleId, RobotId};
use std::collections::{BTreeMap, BTreeSet};

/// The mark bit of a wafer slot.
pub const MARK: u8 = 0x80;
/// The step bits of a wafer slot.
pub const STEP: u8 = 0x7f;

/// What a transition does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Label {
    /// An atomic pick or place (action ID).
    Act(u32),
    /// A pick with an unstable guard is issued (the guards are evaluated).
    Issue(u32),
    /// That pick completes (the wafer moves onto the arm).
    Complete(u32),
    /// The environment of a local model (index into [`Model::env`]).
    Env(u32),
}

impl Label {
    /// The action ID, if any.
    pub fn action(self) -> Option<u32> {
        match self {
            Label::Act(a) | Label::Issue(a) | Label::Complete(a) => Some(a),
            Label::Env(_) => None,
        }
    }
}

/// One successor.
#[derive(Clone, Debug)]
pub struct Succ {
    /// The transition.
    pub label: Label,
    /// The canonical successor state.
    pub state: Box<[u8]>,
    /// A wafer went back to the load port.
    pub returned: bool,
    /// The marked wafer went back to the load port.
    pub marked_returned: bool,
}

/// A move of the environment of a local model: what the other robots may do
/// to the modules and arms that the analysed robot sees.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum EnvMove {
    /// Another robot places a wafer that is then at `step` into the empty `module`.
    Fill {
        /// Module index.
        module: usize,
        /// Step of the wafer after the place.
        step: u8,
    },
    /// Another robot picks the wafer from `module`.
    Empty {
        /// Module index.
        module: usize,
    },
    /// Another robot's arm (slot) changes to `content` (0 = empty).
    Arm {
        /// State slot of the arm.
        slot: usize,
        /// New content.
        content: u8,
    },
}

/// What the whole program looks like to the analysis, computed once.
#[derive(Clone, Debug)]
pub struct Setup {
    /// Index of the load port.
    pub lp: usize,
    /// Number of module slots (the load port's slot is always 0).
    pub n_mod: usize,
    /// Number of robots.
    pub n_rob: usize,
    /// Symmetry classes with more than one module, each ascending.
    pub classes: Vec<Vec<usize>>,
    /// Class of each module (`usize::MAX`: alone).
    pub class_of: Vec<usize>,
    /// Deadlock pattern of each source location, if it is one.
    pub src_pattern: Vec<Option<u32>>,
    /// Possible contents (steps) of each arm slot.
    pub arm_contents: Vec<Vec<u8>>,
    /// Pick actions whose deadlock guards are unstable (see the module docs).
    pub unstable: BTreeSet<u32>,
    /// Pick and place actions of each robot, in ID order.
    pub moves: Vec<Vec<u32>>,
    /// Per robot: its unstable picks, in ID order (a pending slot holds the
    /// index + 1 of one of them).
    pub pending: Vec<Vec<u32>>,
    /// The pair rule is on.
    pub pair: bool,
    /// Number of recipe steps.
    pub k_max: u32,
    /// The step of the wafer the load port hands out at each position of
    /// its supply cycle (`[1]` without wafer types). With several, the load
    /// port's slot holds the position of the next wafer.
    pub supply: Vec<u8>,
}

impl Setup {
    /// Slot of arm `arm` (1-based) of robot `r`.
    pub fn arm_slot(&self, r: usize, arm: u32) -> usize {
        self.n_mod + 2 * r + (arm as usize - 1)
    }
    /// Slot of robot `r`'s last pick/place command (pair rule).
    pub fn pair_slot(&self, r: usize) -> usize {
        self.n_mod + 2 * self.n_rob + r
    }
    /// Slot of robot `r`'s pick in flight (0 = none, else action ID index + 1
    /// into [`Self::pending_actions`]).
    pub fn pend_slot(&self, r: usize) -> usize {
        self.n_mod + 3 * self.n_rob + r
    }
    /// Length of a state.
    pub fn len(&self) -> usize {
        self.n_mod + 4 * self.n_rob
    }
    /// True when the setup describes no slot at all.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The step of the wafer the load port hands out next in state `v`
    /// (its slot holds the position in the supply cycle).
    pub fn loadport_step(&self, v: &[u8]) -> u8 {
        self.supply[v[self.lp] as usize % self.supply.len()]
    }
    /// The robot and arm of an arm slot.
    pub fn arm_of_slot(&self, slot: usize) -> (usize, u32) {
        let i = slot - self.n_mod;
        (i / 2, (i % 2) as u32 + 1)
    }

    /// Builds the setup of a program.
    pub fn new(tool: &Tool, p: &Program) -> Setup {
        let lp = p.loadport.index();
        let n_mod = p.modules.len();
        let n_rob = p.robots.len();
        let k_max = p.recipe.len() as u32;
        let src_pattern = p
            .masks
            .sources
            .iter()
            .map(|s| tool.deadlocks.iter().position(|d| (d.span.start, d.span.end) == s.span).map(|i| i as u32))
            .collect();
        let mut arm_contents = vec![Vec::new(); 2 * n_rob];
        let mut moves = vec![Vec::new(); n_rob];
        for a in &p.actions {
            let (Some(t), r) = (a.target, a.robot.index()) else { continue };
            match a.command {
                Command::Pick => {
                    moves[r].push(a.id.0);
                    let e: &mut Vec<u8> = &mut arm_contents[2 * r + (a.arm as usize - 1)];
                    for k in source_steps(p, t.index()) {
                        if !e.contains(&(k as u8)) {
                            e.push(k as u8);
                        }
                    }
                }
                Command::Place => moves[r].push(a.id.0),
                _ => {}
            }
        }
        for e in &mut arm_contents {
            e.sort_unstable();
        }
        let mut s = Setup {
            lp,
            n_mod,
            n_rob,
            classes: Vec::new(),
            class_of: vec![usize::MAX; n_mod],
            src_pattern,
            arm_contents,
            unstable: BTreeSet::new(),
            moves,
            pending: vec![Vec::new(); n_rob],
            pair: p.options.pair_actions,
            k_max,
            supply: if p.mix.is_empty() {
                vec![1]
            } else {
                p.mix.iter().map(|&t| p.first_step(t as usize) as u8).collect()
            },
        };
        s.unstable = unstable_picks(p, &s);
        for &a in &s.unstable {
            s.pending[p.actions[a as usize].robot.index()].push(a);
        }
        s.classes = symmetry_classes(p, lp);
        for (i, c) in s.classes.iter().enumerate() {
            for &m in c {
                s.class_of[m] = i;
            }
        }
        s
    }
}

/// The steps a wafer picked from `m` can be at (the load port hands out
/// wafers at the first step of their recipe only; no module holds a
/// finished wafer).
pub fn source_steps(p: &Program, m: usize) -> Vec<u32> {
    let lp = m == p.loadport.index();
    p.modules[m].steps.iter().copied().filter(|&k| if lp { p.is_first_step(k) } else { !p.is_last_step(k) }).collect()
}

/// Picks whose deadlock guards read a module that another robot places
/// into, or an arm of another robot: the guard may change while the pick
/// travels.
fn unstable_picks(p: &Program, s: &Setup) -> BTreeSet<u32> {
    let mut placers: BTreeMap<usize, BTreeSet<RobotId>> = BTreeMap::new();
    for a in &p.actions {
        if let (Command::Place, Some(t)) = (a.command, a.target) {
            placers.entry(t.index()).or_default().insert(a.robot);
        }
    }
    let mut out = BTreeSet::new();
    for a in &p.actions {
        if a.command != Command::Pick {
            continue;
        }
        for ins in p.masks.program(a.id.index()) {
            if let Op::NotDeadlock { guard } = ins.op {
                let g = &p.masks.guards[guard as usize];
                let others_place = g.full.iter().chain(&g.empty).any(|&m| {
                    m.index() != s.lp && placers.get(&m.index()).is_some_and(|rs| rs.iter().any(|&r| r != a.robot))
                });
                let others_arm = g.holding.iter().any(|&(r, _)| r != a.robot);
                if others_place || others_arm {
                    out.insert(a.id.0);
                }
            }
        }
    }
    out
}

/// Maps an op through the module permutation `sigma`.
fn map_op(op: &Op, sigma: &dyn Fn(ModuleId) -> ModuleId) -> Op {
    match *op {
        Op::ModuleIdle { module } => Op::ModuleIdle { module: sigma(module) },
        Op::Unreserved { module } => Op::Unreserved { module: sigma(module) },
        Op::ReadyToPick { module } => Op::ReadyToPick { module: sigma(module) },
        Op::ReadyToPlace { module } => Op::ReadyToPlace { module: sigma(module) },
        ref o => o.clone(),
    }
}

fn guards_match(a: &DeadlockGuard, b: &DeadlockGuard, sigma: &dyn Fn(ModuleId) -> ModuleId) -> bool {
    let image = |v: &[ModuleId]| {
        let mut x: Vec<ModuleId> = v.iter().map(|&m| sigma(m)).collect();
        x.sort_unstable();
        x
    };
    let sorted = |v: &[ModuleId]| {
        let mut x = v.to_vec();
        x.sort_unstable();
        x
    };
    a.pattern == b.pattern
        && image(&a.full) == sorted(&b.full)
        && image(&a.empty) == sorted(&b.empty)
        && a.holding == b.holding
        && a.steps == b.steps
        && a.carrying == b.carrying
        && sigma(a.module) == b.module
}

fn programs_match(p: &Program, x: &[Instr], y: &[Instr], sigma: &dyn Fn(ModuleId) -> ModuleId) -> bool {
    x.len() == y.len()
        && x.iter().zip(y).all(|(i, j)| match (&i.op, &j.op) {
            (Op::NotDeadlock { guard: g }, Op::NotDeadlock { guard: h }) => {
                guards_match(&p.masks.guards[*g as usize], &p.masks.guards[*h as usize], sigma)
            }
            (a, b) => map_op(a, sigma) == *b,
        })
}

/// The modules an action's mask program mentions: its target, the modules
/// of its ops and of its deadlock guards. Swapping two modules changes the
/// program of no other action.
fn mentioned(p: &Program, a: usize) -> Vec<usize> {
    let mut out: Vec<usize> = p.actions[a].target.map(|t| t.index()).into_iter().collect();
    for ins in p.masks.program(a) {
        match ins.op {
            Op::ModuleIdle { module }
            | Op::Unreserved { module }
            | Op::ReadyToPick { module }
            | Op::ReadyToPlace { module } => out.push(module.index()),
            Op::NotDeadlock { guard } => {
                let g = &p.masks.guards[guard as usize];
                out.push(g.module.index());
                out.extend(g.full.iter().chain(&g.empty).map(|m| m.index()));
            }
            _ => {}
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The actions whose programs mention each module (see [`mentioned`]).
fn actions_mentioning(p: &Program) -> Vec<Vec<u32>> {
    let mut by_module = vec![Vec::new(); p.modules.len()];
    for a in 0..p.actions.len() {
        for m in mentioned(p, a) {
            by_module[m].push(a as u32);
        }
    }
    by_module
}

/// True when swapping modules `m1` and `m2` maps the tool onto itself: every
/// action onto an action of the same robot, command and arm whose mask
/// program is the image of the original (deadlock guards included). Only
/// the actions whose programs mention `m1` or `m2` can change: the others
/// are their own images.
fn swappable(
    p: &Program,
    m1: usize,
    m2: usize,
    by_key: &BTreeMap<(RobotId, Command, u32, ModuleId), Vec<u32>>,
    mentioning: &[Vec<u32>],
) -> bool {
    if p.modules[m1].steps != p.modules[m2].steps || p.modules[m1].steps.is_empty() {
        return false;
    }
    let (a1, a2) = (ModuleId::from_index(m1), ModuleId::from_index(m2));
    let sigma = move |m: ModuleId| {
        if m == a1 {
            a2
        } else if m == a2 {
            a1
        } else {
            m
        }
    };
    let mut keys = BTreeSet::new();
    for &a in mentioning[m1].iter().chain(&mentioning[m2]) {
        let x = &p.actions[a as usize];
        if let Some(t) = x.target {
            keys.insert((x.robot, x.command, x.arm, t));
        }
    }
    for key in keys {
        let (r, c, arm, t) = key;
        let ids = &by_key[&key];
        let Some(images) = by_key.get(&(r, c, arm, sigma(t))) else { return false };
        if images.len() != ids.len() {
            return false;
        }
        for (&a, &b) in ids.iter().zip(images) {
            if !programs_match(p, p.masks.program(a as usize), p.masks.program(b as usize), &sigma) {
                return false;
            }
        }
    }
    true
}

/// The symmetry classes (more than one module), in declaration order of
/// their first module. Metered by the analysis budget: when it runs out,
/// the remaining modules stay alone (less reduction, the same answers).
fn symmetry_classes(p: &Program, lp: usize) -> Vec<Vec<usize>> {
    // A supervisor table is keyed by the classes it was synthesised with.
    if let Some(sup) = &p.masks.supervisor {
        return sup.classes.iter().map(|c| c.iter().map(|m| m.index()).collect()).collect();
    }
    let mut by_key: BTreeMap<(RobotId, Command, u32, ModuleId), Vec<u32>> = BTreeMap::new();
    for a in &p.actions {
        if let Some(t) = a.target {
            by_key.entry((a.robot, a.command, a.arm, t)).or_default().push(a.id.0);
        }
    }
    let mentioning = actions_mentioning(p);
    let mut classes: Vec<Vec<usize>> = Vec::new();
    for m in 0..p.modules.len() {
        if m == lp || p.modules[m].steps.is_empty() || p.modules[m].kind == ModuleKind::LoadPort {
            continue;
        }
        if super::budget::over(0, "symmetry classes") {
            break;
        }
        match classes.iter_mut().find(|c| swappable(p, c[0], m, &by_key, &mentioning)) {
            Some(c) => c.push(m),
            None => classes.push(vec![m]),
        }
    }
    classes.retain(|c| c.len() > 1);
    classes
}

/// The abstract model: which robots act, which environment moves exist,
/// which deadlock patterns are switched off.
#[derive(Clone, Debug)]
pub struct Model<'a> {
    /// The program.
    pub p: &'a Program,
    /// Shared setup.
    pub s: &'a Setup,
    /// Robots whose actions are transitions.
    pub active: Vec<bool>,
    /// Use the issue/complete split for unstable picks.
    pub two_phase: bool,
    /// Deadlock patterns whose guards are ignored (by index).
    pub disabled: BTreeSet<u32>,
    /// Environment moves (local models only).
    pub env: Vec<EnvMove>,
    /// Pending-pick table: per robot, its unstable picks (slot value i + 1).
    pub pending: Vec<Vec<u32>>,
}

impl<'a> Model<'a> {
    /// The model of the whole tool: every robot acts, no environment.
    pub fn global(p: &'a Program, s: &'a Setup, two_phase: bool) -> Self {
        let pending = if two_phase { s.pending.clone() } else { vec![Vec::new(); s.n_rob] };
        Model { p, s, active: vec![true; s.n_rob], two_phase, disabled: BTreeSet::new(), env: Vec::new(), pending }
    }

    /// The initial state (canonical).
    pub fn initial(&self) -> Box<[u8]> {
        let mut v = vec![0u8; self.s.len()];
        if self.p.start == StartState::Full {
            let mut filled = 0usize;
            for (m, md) in self.p.modules.iter().enumerate() {
                if m != self.s.lp {
                    if let Some(&k) = md.steps.first() {
                        v[m] = k as u8;
                        filled += 1;
                    }
                }
            }
            // The fill takes wafers from the supply cycle too.
            v[self.s.lp] = (filled.min(self.p.wafers as usize) % self.s.supply.len()) as u8;
        }
        self.canonical(&mut v);
        v.into_boxed_slice()
    }

    /// Modules targeted by a pick in flight: they keep their identity.
    fn pinned(&self, s: &[u8]) -> Vec<usize> {
        let mut out = Vec::new();
        if !self.two_phase {
            return out;
        }
        for r in 0..self.s.n_rob {
            let v = s[self.s.pend_slot(r)];
            if v > 0 {
                let a = self.pending[r][v as usize - 1];
                if let Some(t) = self.p.actions[a as usize].target {
                    out.push(t.index());
                }
            }
        }
        out
    }

    /// Sorts the contents of every symmetry class (pinned modules stay).
    pub fn canonical(&self, v: &mut [u8]) {
        let pinned = self.pinned(v);
        for c in &self.s.classes {
            let free: Vec<usize> = c.iter().copied().filter(|m| !pinned.contains(m)).collect();
            let mut vals: Vec<u8> = free.iter().map(|&m| v[m]).collect();
            vals.sort_unstable_by(|a, b| b.cmp(a));
            for (&m, x) in free.iter().zip(vals) {
                v[m] = x;
            }
        }
    }

    /// For every module: whether it is the first module of its class with
    /// its content (the representative that transitions use); modules in no
    /// class and pinned modules always are. One pass over the classes per
    /// state (a test per module would be quadratic in a class's size).
    fn representatives(&self, s: &[u8], pinned: &[usize]) -> Vec<bool> {
        let mut rep = vec![true; self.s.n_mod];
        for class in &self.s.classes {
            let mut seen = [false; 256];
            for &o in class {
                if pinned.contains(&o) {
                    continue;
                }
                rep[o] = !std::mem::replace(&mut seen[s[o] as usize], true);
            }
        }
        rep
    }

    fn pattern_of(&self, ins: &Instr) -> Option<u32> {
        match ins.op {
            Op::NotDeadlock { guard } => Some(self.p.masks.guards[guard as usize].pattern),
            Op::Reject { reason: Reason::Deadlock } => self.s.src_pattern[ins.src as usize],
            _ => None,
        }
    }

    /// Evaluates one guard; `true` = passes (the program crate's one
    /// interpreter, on the abstract state: see [`Abstract`]).
    fn guard(&self, s: &[u8], a: usize, ins: &Instr) -> bool {
        interp::guard(self.p, &Abstract { m: self, s }, a, ins)
    }

    /// Runs action `a`'s program on `s`: `None` when it passes, else the
    /// index (in the action's program) of the first failing guard.
    pub fn eval(&self, s: &[u8], a: usize) -> Option<usize> {
        interp::first_failing(self.p, &Abstract { m: self, s }, a)
    }

    /// The deadlock patterns whose guards forbid action `a` in `s` although
    /// every other guard passes (empty when the action is valid or fails for
    /// another reason).
    pub fn forbidding_patterns(&self, s: &[u8], a: usize) -> Vec<u32> {
        let mut pats = Vec::new();
        for ins in self.p.masks.program(a) {
            let pat = self.pattern_of(ins);
            if self.guard(s, a, ins) {
                continue;
            }
            match pat {
                Some(pi) => {
                    if !pats.contains(&pi) {
                        pats.push(pi);
                    }
                }
                None => return Vec::new(),
            }
        }
        pats
    }

    /// Applies the effect of action `a` (pick or place) to `v`; returns
    /// `(returned, marked_returned)`.
    pub(crate) fn apply(&self, v: &mut [u8], a: usize) -> (bool, bool) {
        let act = &self.p.actions[a];
        let r = act.robot.index();
        let t = act.target.expect("picks and places have targets").index();
        let arm = self.s.arm_slot(r, act.arm);
        let mut ret = (false, false);
        match act.command {
            Command::Pick => {
                if t == self.s.lp {
                    // The next wafer of the supply cycle.
                    v[arm] = self.s.loadport_step(v);
                    v[t] = ((v[t] as usize + 1) % self.s.supply.len()) as u8;
                } else {
                    v[arm] = v[t];
                    v[t] = 0;
                }
                if self.s.pair {
                    v[self.s.pair_slot(r)] = 1;
                }
            }
            Command::Place => {
                let w = v[arm];
                if t == self.s.lp {
                    ret = (true, w & MARK != 0);
                } else {
                    v[t] = ((w & STEP) + 1) | (w & MARK);
                }
                v[arm] = 0;
                if self.s.pair {
                    v[self.s.pair_slot(r)] = 2;
                }
            }
            _ => {}
        }
        ret
    }

    /// Every successor of `s` (canonical), in a fixed order: robots in
    /// order, their actions in ID order, then completions, then the
    /// environment.
    pub fn successors(&self, s: &[u8], out: &mut Vec<Succ>) {
        out.clear();
        let pinned = self.pinned(s);
        let rep = self.representatives(s, &pinned);
        for r in 0..self.s.n_rob {
            if !self.active[r] {
                continue;
            }
            let pend = if self.two_phase { s[self.s.pend_slot(r)] } else { 0 };
            if pend > 0 {
                let a = self.pending[r][pend as usize - 1];
                let mut v = s.to_vec();
                v[self.s.pend_slot(r)] = 0;
                let (returned, marked_returned) = self.apply(&mut v, a as usize);
                self.canonical(&mut v);
                out.push(Succ { label: Label::Complete(a), state: v.into_boxed_slice(), returned, marked_returned });
                continue;
            }
            for &a in &self.s.moves[r] {
                let act = &self.p.actions[a as usize];
                let t = act.target.expect("target").index();
                if t != self.s.lp && !rep[t] {
                    continue;
                }
                if self.eval(s, a as usize).is_some() {
                    continue;
                }
                let mut v = s.to_vec();
                if let Some(i) = self.pending[r].iter().position(|&x| x == a) {
                    v[self.s.pend_slot(r)] = i as u8 + 1;
                    self.canonical(&mut v);
                    out.push(Succ {
                        label: Label::Issue(a),
                        state: v.into_boxed_slice(),
                        returned: false,
                        marked_returned: false,
                    });
                    continue;
                }
                let (returned, marked_returned) = self.apply(&mut v, a as usize);
                self.canonical(&mut v);
                out.push(Succ { label: Label::Act(a), state: v.into_boxed_slice(), returned, marked_returned });
            }
        }
        for (i, e) in self.env.iter().enumerate() {
            let mut v = s.to_vec();
            match *e {
                EnvMove::Fill { module, step } => {
                    if v[module] != 0 || pinned.contains(&module) || !rep[module] {
                        continue;
                    }
                    v[module] = step;
                }
                EnvMove::Empty { module } => {
                    if v[module] == 0 || pinned.contains(&module) || !rep[module] {
                        continue;
                    }
                    v[module] = 0;
                }
                EnvMove::Arm { slot, content } => {
                    if v[slot] == content {
                        continue;
                    }
                    v[slot] = content;
                }
            }
            self.canonical(&mut v);
            out.push(Succ {
                label: Label::Env(i as u32),
                state: v.into_boxed_slice(),
                returned: false,
                marked_returned: false,
            });
        }
    }

    /// True when robot `r` has a pick in flight.
    pub fn busy(&self, s: &[u8], r: usize) -> bool {
        self.two_phase && s[self.s.pend_slot(r)] != 0
    }

    /// Robot `r` can do nothing that moves a wafer already in the tool: no
    /// pick in flight, no place and no pick from a module other than the
    /// load port is valid (the drain of docs/analysis.md §3).
    pub fn stuck(&self, s: &[u8], r: usize) -> bool {
        if self.busy(s, r) {
            return false;
        }
        self.s.moves[r].iter().all(|&a| {
            let act = &self.p.actions[a as usize];
            (act.command == Command::Pick && act.target == Some(ModuleId::from_index(self.s.lp)))
                || self.eval(s, a as usize).is_some()
        })
    }

    /// Robot `r` can do nothing at all (not even take a new wafer).
    pub fn terminal(&self, s: &[u8], r: usize) -> bool {
        !self.busy(s, r) && self.s.moves[r].iter().all(|&a| self.eval(s, a as usize).is_some())
    }

    /// Number of wafers in the tool (modules and arms).
    pub fn wafers(&self, s: &[u8]) -> usize {
        let lp = self.s.lp;
        s[..self.s.n_mod + 2 * self.s.n_rob].iter().enumerate().filter(|&(i, &x)| i != lp && x != 0).count()
    }
}

/// An abstract state as the bytecode interpreter reads it (the readings of
/// docs/analysis.md §2: processes and pump-backs always end, the load port
/// always hands out and takes back wafers, nothing is reserved but by a pick
/// in flight).
struct Abstract<'m, 'a, 's> {
    m: &'m Model<'a>,
    s: &'s [u8],
}

impl GuardState for Abstract<'_, '_, '_> {
    fn robot_idle(&self, r: RobotId) -> bool {
        !self.m.two_phase || self.s[self.m.s.pend_slot(r.index())] == 0
    }
    fn held(&self, r: RobotId) -> u32 {
        let st = self.m.s;
        (self.s[st.arm_slot(r.index(), 1)] != 0) as u32 + (self.s[st.arm_slot(r.index(), 2)] != 0) as u32
    }
    fn last_pick_place(&self, r: RobotId) -> u8 {
        self.s[self.m.s.pair_slot(r.index())]
    }
    fn module_idle(&self, _m: ModuleId) -> bool {
        true
    }
    fn unreserved(&self, module: ModuleId, acting: RobotId) -> bool {
        let (m, st) = (self.m, self.m.s);
        !m.two_phase
            || (0..st.n_rob).all(|r| {
                let v = self.s[st.pend_slot(r)];
                r == acting.index()
                    || v == 0
                    || m.p.actions[m.pending[r][v as usize - 1] as usize].target != Some(module)
            })
    }
    fn arm_full(&self, r: RobotId, arm: u32) -> bool {
        self.s[self.m.s.arm_slot(r.index(), arm)] != 0
    }
    fn arm_step(&self, r: RobotId, arm: u32) -> u32 {
        (self.s[self.m.s.arm_slot(r.index(), arm)] & STEP) as u32
    }
    fn ready_to_pick(&self, m: ModuleId) -> bool {
        m.index() == self.m.s.lp || self.s[m.index()] != 0
    }
    fn ready_to_place(&self, m: ModuleId) -> bool {
        m.index() == self.m.s.lp || self.s[m.index()] == 0
    }
    fn holds(&self, m: ModuleId) -> bool {
        m.index() == self.m.s.lp || self.s[m.index()] != 0
    }
    fn is_empty(&self, m: ModuleId) -> bool {
        m.index() != self.m.s.lp && self.s[m.index()] == 0
    }
    fn pick_step(&self, m: ModuleId) -> u32 {
        if m.index() == self.m.s.lp {
            self.m.s.loadport_step(self.s) as u32
        } else {
            (self.s[m.index()] & STEP) as u32
        }
    }
    // The table is keyed by the committed state, which is the abstract
    // state itself (docs/analysis.md §11).
    fn supervisor_forbids(&self, p: &Program, a: usize) -> bool {
        p.masks.supervisor.as_ref().is_some_and(|sup| sup.forbids(&self.s[..sup.key_len as usize], a))
    }
    fn pattern_off(&self, pattern: u32) -> bool {
        self.m.disabled.contains(&pattern)
    }
    fn reject_waived(&self, src: u32) -> bool {
        self.m.s.src_pattern[src as usize].is_some_and(|pi| self.m.disabled.contains(&pi))
    }
}
